"""Seeded world generators that always return valid worlds.

``generate_peaks3d(n_peaks, n_threats, rng, **params)`` and
``generate_circles2d(n_obstacles, rng, **params)`` draw every number from one
``numpy.random.Generator`` (``rng`` normalised once), so the same seed gives the
same world; the parameters and the seed are stored in ``world.generator``.

Guarantees and overlap rules (3D)
---------------------------------
* peak 0 stands on the straight start-goal segment (at a random fraction in
  [0.3, 0.7]) and is taller than the segment there by at least ``d_s``, so the
  straight line is blocked; the other peaks are placed freely (peaks may
  overlap: the terrain is their max or sum);
* threats do not overlap one another (centre gap >= r_a + r_b + 2 d_s) and keep
  their axis at least ``r + d_s + 20 m`` (horizontally) from start and goal;
* every peak and threat top stays at or below ``z_max - 2 d_s`` (with
  ``combine="sum"`` the summed terrain too: its grid maximum plus the slope bound
  times half the grid diagonal), except *full-height* cylinders (a fraction
  ``full_height_fraction`` of the cylinders, from the box floor to the box top),
  which keep an extra ``full_height_gap_m`` from every other threat; so a feasible
  path always exists: climb vertically from the start to ``z_max - d_s``, cross
  above everything, around the (disjoint, separated) full-height cylinders,
  descend to the goal;
* start and goal heights are drawn as fractions ``start_z``, ``goal_z`` of
  ``z_max`` (ranges); with ``lift_ends`` a drawn end below ``1.5 d_s`` above the
  terrain is raised to that height (otherwise such a draw is redrawn);
* start and goal are at least ``d_s`` clear of everything (checked by
  :func:`worlds.io.from_dict`); a draw that fails a check is redrawn from the
  same stream (at most ``max_tries`` times).

Guarantees and overlap rules (2D)
---------------------------------
* circles lie inside the bounds with a gap of at least ``2 d_s + gap`` to the
  edges and to one another, so the free space is connected; circle 0 sits on
  the start-goal segment, so the straight line is blocked;
* start and goal are at least ``d_s + gap`` clear of every circle.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from kernel.files import InputError
from worlds.model import Circle, Cylinder, Peak, Sphere, World2D, World3D

__all__ = ["generate_peaks3d", "generate_circles2d", "PEAKS3D_DEFAULTS", "CIRCLES2D_DEFAULTS"]

PEAKS3D_DEFAULTS = dict(
    bounds_max=(500.0, 500.0, 500.0),
    height_m=(200.0, 380.0),
    sigma_m=(40.0, 90.0),
    k1=1.0,
    k2=1.0,
    combine="max",
    threat_radius_m=(20.0, 40.0),
    threat_top_m=(250.0, 460.0),
    sphere_fraction=0.25,
    safe_distance_m=10.0,
    start=None,
    goal=None,
    max_tries=200,
    start_z=(0.3, 0.45),
    goal_z=(0.5, 0.7),
    full_height_fraction=0.0,
    full_height_gap_m=10.0,
    lift_ends=False,
)
CIRCLES2D_DEFAULTS = dict(
    bounds_max=(10.0, 10.0),
    radius=(0.4, 1.2),
    safe_distance_m=0.0,
    gap=0.1,
    start=None,
    goal=None,
    max_tries=200,
)


def _params(defaults: dict, params: dict, what: str) -> dict:
    unknown = set(params) - set(defaults)
    if unknown:
        raise InputError(
            f"{what}: unknown parameter(s) {', '.join(sorted(unknown))}; "
            f"allowed: {', '.join(sorted(defaults))}"
        )
    out = dict(defaults)
    out.update(params)
    return out


def _seed_of(rng):
    return int(rng) if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) else None


def _jsonable(p: dict) -> dict:
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in p.items()}


def generate_peaks3d(n_peaks: int, n_threats: int, rng=None, **params) -> World3D:
    """A random valid peaks3d world (see the module docstring for the rules).

    Parameters
    ----------
    n_peaks : int >= 1
    n_threats : int >= 0
    rng : int, numpy.random.Generator or None
    **params
        Overrides of :data:`PEAKS3D_DEFAULTS` (ranges are ``(low, high)``).
    """
    from kernel.limits import MAX_PEAKS, MAX_THREATS, check_limit
    from worlds.geometry import clearance, terrain_height

    check_limit(int(n_peaks), MAX_PEAKS, "--peaks", "peaks")
    check_limit(int(n_threats), MAX_THREATS, "--threats", "threats")
    from worlds.io import from_dict, to_dict

    if n_peaks < 1 or n_threats < 0:
        raise InputError(
            f"generate_peaks3d: need n_peaks >= 1 and n_threats >= 0, got {n_peaks}, {n_threats}"
        )
    p = _params(PEAKS3D_DEFAULTS, params, "generate_peaks3d")
    seed = _seed_of(rng)
    gen = np.random.default_rng(rng)
    ds = float(p["safe_distance_m"])
    bx, by, bz = map(float, p["bounds_max"])
    top_limit = bz - 2.0 * ds
    if p["height_m"][1] > top_limit or p["threat_top_m"][1] > top_limit:
        raise InputError(
            f"generate_peaks3d: height_m and threat_top_m must stay <= z_max - 2 d_s = {top_limit:g}"
        )
    for _ in range(int(p["max_tries"])):
        start = np.array(
            p["start"]
            if p["start"] is not None
            else [gen.uniform(0.02, 0.1) * bx, gen.uniform(0.02, 0.1) * by, gen.uniform(*p["start_z"]) * bz]
        )
        goal = np.array(
            p["goal"]
            if p["goal"] is not None
            else [gen.uniform(0.85, 0.95) * bx, gen.uniform(0.85, 0.95) * by, gen.uniform(*p["goal_z"]) * bz]
        )
        t0 = gen.uniform(0.3, 0.7)
        on_line = start + t0 * (goal - start)
        peaks = []
        for i in range(n_peaks):
            sx, sy = gen.uniform(*p["sigma_m"], size=2)  # type: ignore[call-overload]
            if i == 0:
                lo_h = max(p["height_m"][0], on_line[2] + 2.0 * ds)
                h = gen.uniform(lo_h, max(lo_h, p["height_m"][1]))
                cx, cy = on_line[:2]
            else:
                h = gen.uniform(*p["height_m"])
                cx, cy = gen.uniform(0.0, bx), gen.uniform(0.0, by)
            peaks.append(Peak(float(cx), float(cy), float(h), float(sx), float(sy)))
        threats = _draw_threats(gen, n_threats, p, start, goal, bx, by, bz, ds)
        if threats is None:
            continue
        if p["lift_ends"] or p["combine"] == "sum":
            probe = World3D(
                name="probe",
                bounds_min=(0.0, 0.0, 0.0),
                bounds_max=(bx, by, bz),
                peaks=tuple(peaks),
                threats=(),
                start=tuple(start),
                goal=tuple(goal),
                k1=float(p["k1"]),
                k2=float(p["k2"]),
                combine=p["combine"],
            )
            ground = terrain_height(probe, np.array([start[:2], goal[:2]]))
            for end, g, given in ((start, ground[0], p["start"]), (goal, ground[1], p["goal"])):
                if given is None and p["lift_ends"]:
                    end[2] = min(max(end[2], g + 1.5 * ds), bz - ds)
            if p["combine"] == "sum" and _sum_top_bound(probe) > top_limit:
                continue
        world = World3D(
            name=f"peaks3d-{seed if seed is not None else 'rng'}",
            bounds_min=(0.0, 0.0, 0.0),
            bounds_max=(bx, by, bz),
            peaks=tuple(peaks),
            threats=threats,
            start=tuple(map(float, start)),  # type: ignore[arg-type]
            goal=tuple(map(float, goal)),  # type: ignore[arg-type]
            safe_distance_m=ds,
            k1=float(p["k1"]),
            k2=float(p["k2"]),
            combine=p["combine"],
            generator={"seed": seed, "params": _jsonable({"n_peaks": n_peaks, "n_threats": n_threats, **p})},
        )
        line = start + np.linspace(0.0, 1.0, 400)[:, None] * (goal - start)
        if clearance(world, line, max_distance=2 * ds).min() >= ds:
            continue
        try:
            return cast(World3D, from_dict(to_dict(world), source="generated world"))
        except InputError:
            continue
    raise InputError(f"generate_peaks3d: no valid world in {p['max_tries']} tries; relax the parameters")


def _sum_top_bound(world: World3D, spacing_m: float = 5.0) -> float:
    """An upper bound of the terrain height over the box: the maximum on a grid plus the
    slope bound times half the grid cell diagonal (the terrain is Lipschitz)."""
    from worlds.geometry import max_slope, terrain_height

    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    gx = np.arange(lo[0], hi[0] + spacing_m, spacing_m)
    gy = np.arange(lo[1], hi[1] + spacing_m, spacing_m)
    xy = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1).reshape(-1, 2)
    top = float(terrain_height(world, xy).max()) if world.peaks else 0.0
    return top + max_slope(world) * spacing_m * np.sqrt(2.0) / 2.0


def _draw_threats(gen, n, p, start, goal, bx, by, bz, ds):
    threats, placed = [], []
    full_gap = float(p["full_height_gap_m"])
    for _ in range(n):
        for _attempt in range(100):
            r = gen.uniform(*p["threat_radius_m"])
            x, y = gen.uniform(r, bx - r), gen.uniform(r, by - r)
            top = gen.uniform(*p["threat_top_m"])
            sphere = gen.uniform() < p["sphere_fraction"]
            # (no draw when the fraction is 0: default worlds stay what they were)
            full = not sphere and p["full_height_fraction"] > 0 and gen.uniform() < p["full_height_fraction"]
            far_ends = all(np.hypot(x - e[0], y - e[1]) >= r + ds + 20.0 for e in (start, goal))
            apart = all(
                np.hypot(x - q[0], y - q[1]) >= r + q[2] + 2.0 * ds + (full_gap if (full or q[3]) else 0.0)
                for q in placed
            )
            if far_ends and apart and (not sphere or top - 2 * r > ds):
                break
        else:
            return None
        placed.append((x, y, r, full))
        threats.append(
            Sphere(float(x), float(y), float(top - r), float(r))
            if sphere
            else Cylinder(float(x), float(y), float(r), 0.0, float(bz if full else top))
        )
    return tuple(threats)


def generate_circles2d(n_obstacles: int, rng=None, **params) -> World2D:
    """A random valid circles2d world (see the module docstring for the rules).

    Parameters
    ----------
    n_obstacles : int >= 1
    rng : int, numpy.random.Generator or None
    **params
        Overrides of :data:`CIRCLES2D_DEFAULTS`.
    """
    from worlds.geometry import segment_clearance_2d
    from worlds.io import from_dict, to_dict

    if n_obstacles < 1:
        raise InputError(f"generate_circles2d: need n_obstacles >= 1, got {n_obstacles}")
    p = _params(CIRCLES2D_DEFAULTS, params, "generate_circles2d")
    seed = _seed_of(rng)
    gen = np.random.default_rng(rng)
    bx, by = map(float, p["bounds_max"])
    ds, gap = float(p["safe_distance_m"]), float(p["gap"])
    sep = 2.0 * ds + gap
    for _ in range(int(p["max_tries"])):
        start = np.array(
            p["start"]
            if p["start"] is not None
            else [gen.uniform(0.03, 0.1) * bx, gen.uniform(0.03, 0.1) * by]
        )
        goal = np.array(
            p["goal"] if p["goal"] is not None else [gen.uniform(0.9, 0.97) * bx, gen.uniform(0.9, 0.97) * by]
        )
        circles: list[Circle] = []
        for i in range(n_obstacles):
            for _attempt in range(200):
                r = gen.uniform(*p["radius"])
                if i == 0:
                    x, y = start + gen.uniform(0.35, 0.65) * (goal - start)
                else:
                    x, y = gen.uniform(r + sep, bx - r - sep), gen.uniform(r + sep, by - r - sep)
                inside = r + sep <= x <= bx - r - sep and r + sep <= y <= by - r - sep
                ends = all(np.hypot(x - e[0], y - e[1]) >= r + ds + gap for e in (start, goal))
                apart = all(np.hypot(x - c.x, y - c.y) >= r + c.r + sep for c in circles)
                if inside and ends and apart:
                    circles.append(Circle(float(x), float(y), float(r)))
                    break
            else:
                break
        if len(circles) < n_obstacles:
            continue
        world = World2D(
            name=f"circles2d-{seed if seed is not None else 'rng'}",
            bounds_min=(0.0, 0.0),
            bounds_max=(bx, by),
            obstacles=tuple(circles),
            start=tuple(map(float, start)),  # type: ignore[arg-type]
            goal=tuple(map(float, goal)),  # type: ignore[arg-type]
            safe_distance_m=ds,
            generator={"seed": seed, "params": _jsonable({"n_obstacles": n_obstacles, **p})},
        )
        if segment_clearance_2d(world, start[None], goal[None])[0] >= ds:
            continue
        try:
            return cast(World2D, from_dict(to_dict(world), source="generated world"))
        except InputError:
            continue
    raise InputError(f"generate_circles2d: no valid world in {p['max_tries']} tries; relax the parameters")
