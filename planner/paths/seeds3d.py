"""Corridor seeds for the 3D path search, and distinct corridors among everything it evaluated.

The global search (IBSO) chooses which side of each peak and threat the path takes; its start
population decides which corridors it sees at all.  This module gives it one seed per *detour*
of every obstacle that interferes with the straight start-goal line: left of it, right of it
and over it (threats: cylinders and spheres; peaks: around at the height of the line, or over
the summit), each a start -> via point -> goal polyline turned into a control polygon and lifted
``2 d_s`` above the terrain; and one seed per *altitude slice* (:func:`slice_routes`): the exact
2D shortest path around the obstacles' cross-sections at the line's height plus an offset
(0, 40, 80, 140 m), which combines the choices for all obstacles at once.  The best seeds by
cost replace up to half of the start population.  Nothing here decides the route: the seeds
only widen the start, and the slice routes are also starts of the multi-start polish
(:mod:`planner.paths.refine3d`).

Corridor signature
    For each such obstacle, the side of the curve at its closest horizontal approach to the
    obstacle's centre (-1 right, +1 left, 0 over: nearer than the obstacle's footprint).  Two
    curves with different signatures are in different corridors (a coarse, conservative
    reading of homotopy: curves with the same signature may still differ).
    :meth:`CorridorMixin.distinct_candidates` returns the best evaluated curve of each of the
    ``k`` best signatures, for a multi-start local polish.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = ["interfering_obstacles", "corridor_seeds", "slice_routes", "fit_route", "CorridorMixin"]


def _line(world):
    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    dh = (g - s)[:2]
    dh = dh / max(np.linalg.norm(dh), 1e-12)
    side = np.array([-dh[1], dh[0]])
    return s, g, dh, side


def interfering_obstacles(world, reach_m: float = 60.0) -> list[dict]:
    """Obstacles near the straight start-goal line: ``kind``, ``index``, centre ``xy``,
    footprint ``radius_m`` (threat: ``r + d_s``; peak: where it drops below the line's height
    minus ``2 d_s``), ``top_m``, and ``t`` (fraction along the line of the closest approach)."""
    s, g, dh, side = _line(world)
    ds = float(world.safe_distance_m)
    seg = g[:2] - s[:2]
    L2 = max(float(seg @ seg), 1e-12)
    out = []
    for i, th in enumerate(world.threats):
        c = np.array([th.x, th.y])
        t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
        base = s + t * (g - s)
        dist = float(np.linalg.norm(c - base[:2]))
        top = th.z_max if th.type == "cylinder" else th.z + th.r
        low = th.z_min if th.type == "cylinder" else th.z - th.r
        if dist < th.r + ds + reach_m and low - ds < base[2] < top + ds + reach_m:
            out.append(
                {"kind": "threat", "index": i, "xy": c, "radius_m": th.r + ds, "top_m": float(top), "t": t}
            )
    for i, pk in enumerate(world.peaks):
        c = np.array([pk.x, pk.y])
        t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
        base = s + t * (g - s)
        level = max(base[2] - 2.0 * ds, 1.0)
        if pk.h <= level:
            continue
        sig = max(pk.sx / np.sqrt(world.k1), pk.sy / np.sqrt(world.k2))
        foot = sig * np.sqrt(np.log(pk.h / level))
        if float(np.linalg.norm(c - base[:2])) < foot + reach_m:
            out.append(
                {"kind": "peak", "index": i, "xy": c, "radius_m": float(foot), "top_m": float(pk.h), "t": t}
            )
    return out


def corridor_seeds(world, n_ctrl: int, clearance_m: float = 15.0) -> tuple[np.ndarray, list]:
    """One control polygon per detour (left, right, over) of every interfering obstacle.

    Returns
    -------
    ctrl : ndarray, shape (K, n_ctrl + 2, 3)
        Start and goal included, inside the box, every control point at least ``d_s`` above
        the terrain below it.
    labels : list of str
        ``"threat 2 left"``, ``"peak 0 over"``, ...
    """
    from worlds.geometry import terrain_height

    s, g, dh, side = _line(world)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    ds = float(world.safe_distance_m)
    polys, labels = [], []
    frac = np.linspace(0.0, 1.0, n_ctrl + 2)[1:-1]
    for ob in interfering_obstacles(world):
        base = s + ob["t"] * (g - s)
        vias = {}
        for name, sgn in (("left", 1.0), ("right", -1.0)):
            xy = ob["xy"] + sgn * side * (ob["radius_m"] + clearance_m)
            vias[name] = np.array([xy[0], xy[1], base[2]])
        z_over = ob["top_m"] + ds + clearance_m
        if z_over < hi[2] - ds:
            vias["over"] = np.array([ob["xy"][0], ob["xy"][1], z_over])
        for name, v in vias.items():
            # the curve stays inside the control polygon's hull: push the via point outward
            v = base + 1.3 * (v - base)
            a, b = np.linalg.norm(v - s), np.linalg.norm(g - v)
            f = a / (a + b)
            pts = np.array(
                [s + (q / f) * (v - s) if q <= f else v + ((q - f) / (1 - f)) * (g - v) for q in frac]
            )
            pts = np.clip(pts, lo, hi)
            ground = terrain_height(world, pts[:, :2])
            pts[:, 2] = np.clip(np.maximum(pts[:, 2], ground + 2.0 * ds), lo[2], hi[2])
            polys.append(np.vstack([s, pts, g]))
            labels.append(f"{ob['kind']} {ob['index']} {name}")
    if not polys:
        return np.zeros((0, n_ctrl + 2, 3)), []
    return np.array(polys), labels


class CorridorMixin:
    """Mixed into :class:`~planner.paths.path3d.Path3DProblem` (``class P(CorridorMixin,
    Path3DProblem)``; a mixin, so that this module does not import the one that uses it):
    corridor seeds in the start population and an archive of every evaluated candidate (for
    :meth:`distinct_candidates`).

    Parameters
    ----------
    world, n_ctrl, **options
        As for ``Path3DProblem``.
    seeds : bool
        Put corridor seeds into the start population (the best of them by cost, up to half of
        the population, replacing uniform members).
    """

    # provided by the host class (Path3DProblem), declared for the type checker only
    world: Any
    n_ctrl: int
    B: np.ndarray
    encode: Callable[..., np.ndarray]
    decode: Callable[..., np.ndarray]

    def __init__(self, world, n_ctrl=None, seeds: bool = True, **options):
        super().__init__(world, n_ctrl=n_ctrl, **options)  # type: ignore[call-arg]
        self.use_seeds = bool(seeds)
        self.obstacles = interfering_obstacles(world)
        self._arch_X: list[np.ndarray] = []
        self._arch_F: list[np.ndarray] = []
        self.seed_labels: list[str] = []
        self.n_seed_evals = 0
        self._routes: list | None = None

    def routes(self) -> list:
        """:func:`slice_routes` of the world (computed once)."""
        if self._routes is None:
            self._routes = slice_routes(self.world)
        return self._routes

    def corridor_starts(self, k: int, n_ctrl: int) -> list[np.ndarray]:
        """Starts for a multi-start polish: the best evaluated candidates of the 2nd to
        ``k``-th corridor signatures (the 1st is the search's best) and every slice route
        fitted with ``n_ctrl`` interior control points."""
        out = self.distinct_candidates(k)[1:]
        return out + [fit_route(self.world, r, n_ctrl) for r in self.routes()]

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        X = super().initial_population(n, rng)  # type: ignore[misc]
        if not self.use_seeds or n < 2:
            return X
        ctrl, labels = corridor_seeds(self.world, self.n_ctrl)
        routes = self.routes()
        if routes:
            ctrl = np.concatenate([ctrl, np.array([fit_route(self.world, r, self.n_ctrl) for r in routes])])
            labels = labels + [f"slice {i}" for i in range(len(routes))]
        if not labels:
            return X
        S = self.encode(ctrl)
        F = self._terms(S)["cost"]  # counted by the problem, reported as seed evaluations
        self.n_seed_evals += S.shape[0]
        keep = np.argsort(F, kind="stable")[: max(1, n // 2)]
        X[n - keep.size :] = S[keep]
        self.seed_labels = [labels[i] for i in keep]
        return X

    def _terms(self, X):
        terms = super()._terms(X)
        self._arch_X.append(np.array(X, float))
        self._arch_F.append(np.array(terms["cost"], float))
        return terms

    # ------------------------------------------------------------------ corridors
    def signature(self, X) -> np.ndarray:
        """Corridor signatures ``(S, n_obstacles)`` in {-1, 0, +1} (see the module text)."""
        X = np.atleast_2d(np.asarray(X, float))
        if not self.obstacles:
            return np.zeros((X.shape[0], 0), int)
        pts = (self.B @ self.decode(X))[..., :2]  # (S, m, 2)
        _, _, dh, side = _line(self.world)
        out = np.empty((X.shape[0], len(self.obstacles)), int)
        for j, ob in enumerate(self.obstacles):
            rel = pts - ob["xy"]
            dist = np.linalg.norm(rel, axis=2)
            k = dist.argmin(axis=1)
            r = rel[np.arange(X.shape[0]), k]
            sgn = np.where(r @ side > 0, 1, -1)
            out[:, j] = np.where(dist[np.arange(X.shape[0]), k] < ob["radius_m"], 0, -sgn)
        return out

    def distinct_candidates(self, k: int, pool: int = 400) -> list[np.ndarray]:
        """Control polygons of the best evaluated candidate of each of the ``k`` best
        corridor signatures (best first); looks at the ``pool`` best evaluations."""
        if not self._arch_X:
            return []
        X = np.concatenate(self._arch_X)
        F = np.concatenate(self._arch_F)
        order = np.argsort(F, kind="stable")[:pool]
        sig = self.signature(X[order])
        out, seen = [], set()
        for row, i in zip(sig, order):
            key = tuple(row)
            if key in seen:
                continue
            seen.add(key)
            out.append(self.decode(X[i]))
            if len(out) >= k:
                break
        return out


def slice_routes(world, lifts_m=(0.0, 40.0, 80.0, 140.0), spacing_m: float = 10.0) -> list:
    """Start-goal routes, one per altitude offset: the exact 2D shortest path
    (:mod:`planner.paths.exact2d`) around the horizontal cross-sections of the obstacles at the
    straight line's height plus the offset (each cross-section taken as a circle: a threat
    ``r + d_s``, a peak the circle around its ellipse where it rises above that height minus
    ``d_s``), flown at that height (the offset ramps in and out over the first and last
    quarter).  Different offsets give different corridors (higher: fewer, smaller obstacles);
    routes are only starts, the local polish and the certification decide.

    Returns
    -------
    list of ndarray (k, 3)
        Polylines from start to goal (duplicates removed).
    """
    from planner.paths.exact2d import shortest_path

    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    ds = float(world.safe_distance_m)
    seg = g[:2] - s[:2]
    L2 = max(float(seg @ seg), 1e-12)
    routes, seen = [], set()
    for lift in lifts_m:
        cs: list[np.ndarray] = []
        rs: list[float] = []
        for th in world.threats:
            c = np.array([th.x, th.y])
            t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
            z = s[2] + t * (g[2] - s[2]) + lift
            top = th.z_max if th.type == "cylinder" else th.z + th.r
            low = th.z_min if th.type == "cylinder" else th.z - th.r
            if low - ds <= z <= top + ds:
                rr = th.r if th.type == "cylinder" else np.sqrt(max(th.r**2 - (z - th.z) ** 2, 0.0))
                cs.append(c)
                rs.append(rr + ds)
        for pk in world.peaks:
            c = np.array([pk.x, pk.y])
            t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
            level = s[2] + t * (g[2] - s[2]) + lift - ds
            if pk.h <= max(level, 1.0):
                continue
            sig = max(pk.sx / np.sqrt(world.k1), pk.sy / np.sqrt(world.k2))
            cs.append(c)
            rs.append(sig * np.sqrt(np.log(pk.h / max(level, 1.0))) + ds)
        C, R = np.array(cs, float).reshape(-1, 2), np.array(rs, float)
        free = (np.linalg.norm(C - s[:2], axis=1) > R) & (np.linalg.norm(C - g[:2], axis=1) > R)
        try:
            p2 = shortest_path(s[:2], g[:2], C[free], R[free], spacing_m=spacing_m)
        except ValueError:
            continue
        if not np.isfinite(p2.length_m):
            continue
        xy = np.clip(p2.polyline, lo[:2], hi[:2])
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        t = arc / max(arc[-1], 1e-12)
        z = s[2] + t * (g[2] - s[2]) + lift * np.minimum(1.0, np.minimum(4 * t, 4 * (1 - t)))
        route = np.column_stack([xy, np.clip(z, lo[2], hi[2])])
        key = tuple(
            np.round(route[len(route) // 4 :: max(1, len(route) // 4), :2] / 20.0).astype(int).ravel()
        )
        if key in seen:
            continue
        seen.add(key)
        routes.append(route)
    return routes


def fit_route(world, route: np.ndarray, n_ctrl: int, n_samples: int = 200) -> np.ndarray:
    """A control polygon ``(n_ctrl + 2, 3)`` whose curve follows ``route`` (least squares at
    equal arc length, ends pinned), every control point lifted ``2 d_s`` above the terrain."""
    from planner.paths.bspline import ClampedBSpline
    from worlds.geometry import terrain_height

    route = np.asarray(route, float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))])
    u = np.linspace(0.0, 1.0, n_samples)
    target = np.column_stack([np.interp(u * arc[-1], arc, route[:, k]) for k in range(3)])
    sp = ClampedBSpline(n_ctrl + 2, 3)
    B = sp.design(u)
    rhs = target - np.outer(B[:, 0], route[0]) - np.outer(B[:, -1], route[-1])
    inner, *_ = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    inner = np.clip(inner, lo, hi)
    ground = terrain_height(world, inner[:, :2])
    inner[:, 2] = np.clip(np.maximum(inner[:, 2], ground + 2.0 * float(world.safe_distance_m)), lo[2], hi[2])
    return np.vstack([route[:1], inner, route[-1:]])
