"""Map families for the 2D benchmark set, and the set's manifest (load and validate).

Each family draws a 100 m x 100 m circles2d world from one ``numpy.random.Generator``
(``generate_family2d(family, rng)``; same seed, same world).  Start S lies in the left strip
(x in [3, 12] m) and goal E in the right strip (x in [88, 97] m), both at a random height in
[10, 90] m, so the start-goal line runs at up to about 45 degrees; ``d_s`` is 0 in a fifth of the
maps and uniform in [0, 2] m otherwise.  Families (5 to 30 circles in every one):

* ``clutter`` - 5-20 circles of radius 4-12 m near the start-goal line (offsets N(0, 12 m)),
  one of them on the line; grown circles (``r + d_s``) at least 1 m apart;
* ``dense`` - 20-30 circles of radius 3-8 m anywhere in [10, 90]^2, grown circles at least
  0.5 m apart, one on the line;
* ``narrow`` - 2-4 pairs of circles straddling the line with a gap of 0.3-1.5 m between the
  grown circles (a narrow corridor near the straight line), plus clutter, 6-18 circles;
* ``wall`` - a wall of overlapping circles (radius 3-6 m) across the map, tilted up to 20
  degrees from the perpendicular of the x axis, with one opening of 1-4 m between the grown
  circles at a random height in [15, 85] m, plus up to 6 clutter circles;
* ``near_end`` - the start, the goal or both within 0.05-0.5 m (beyond ``d_s``) of a circle of
  radius 4-10 m lying towards the other end, plus clutter, 5-20 circles.

Every world is checked by :func:`worlds.io.from_dict` (start and goal ``d_s`` clear), and the
straight start-goal segment is blocked (closer than ``d_s`` to a circle).  Whether the world is
solvable by a given path model is for the caller to decide (``scripts/make_maps2d.py`` keeps a
draw only if the exact optimum stays inside the rectangle and the SE-line encoding reaches a
collision-free path, otherwise it draws again from the same stream).

The set lives in a folder with one world file per map and ``manifest.json``
(:func:`load_map_set` reads and validates it).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kernel.files import InputError, read_json
from worlds.model import Circle, World2D

__all__ = ["FAMILIES", "generate_family2d", "MapEntry", "load_map_set", "file_sha256", "MANIFEST_KIND"]

FAMILIES = ("clutter", "dense", "narrow", "wall", "near_end")
SIZE_M = 100.0
MANIFEST_KIND = "mapset2d"
_MAX_TRIES = 500


def _endpoints(gen):
    S = np.array([gen.uniform(3, 12), gen.uniform(10, 90)])
    E = np.array([gen.uniform(88, 97), gen.uniform(10, 90)])
    return S, E


def _safe_distance(gen) -> float:
    return 0.0 if gen.random() < 0.2 else round(float(gen.uniform(0.0, 2.0)), 3)


class _Placer:
    """Circles placed one by one under gap rules between grown circles and to S and E."""

    def __init__(self, S, E, ds):
        self.S, self.E, self.ds = S, E, ds
        self.circles: list[tuple[float, float, float]] = []

    def ok(self, x, y, r, gap, end_gap=1.0, overlap_ok=()):
        for e in (self.S, self.E):
            if np.hypot(x - e[0], y - e[1]) < r + self.ds + end_gap:
                return False
        for k, (cx, cy, cr) in enumerate(self.circles):
            if k in overlap_ok:
                continue
            if np.hypot(x - cx, y - cy) < r + cr + 2 * self.ds + gap:
                return False
        return True

    def add(self, x, y, r):
        self.circles.append((float(x), float(y), float(r)))

    def try_add(self, gen, draw, gap, tries=200, end_gap=1.0) -> bool:
        for _ in range(tries):
            x, y, r = draw()
            if self.ok(x, y, r, gap, end_gap):
                self.add(x, y, r)
                return True
        return False


def _on_line(gen, S, E, t_range=(0.2, 0.8)):
    return S + gen.uniform(*t_range) * (E - S)


def _clutter(gen, P, n, r_range, sigma=12.0, gap=1.0):
    S, E = P.S, P.E
    u = (E - S) / np.hypot(*(E - S))
    nrm = np.array([-u[1], u[0]])

    def draw():
        c = S + gen.uniform(0.1, 0.9) * (E - S) + nrm * gen.normal(0.0, sigma)
        return c[0], c[1], gen.uniform(*r_range)

    while len(P.circles) < n:
        if not P.try_add(gen, draw, gap):
            return False
    return True


def _family_clutter(gen, P):
    n = int(gen.integers(5, 21))
    r_range = (4.0, 12.0)
    P.try_add(gen, lambda: (*_on_line(gen, P.S, P.E), gen.uniform(*r_range)), 1.0)
    return _clutter(gen, P, n, r_range)


def _family_dense(gen, P):
    n = int(gen.integers(20, 31))
    r_range = (3.0, 8.0)
    P.try_add(gen, lambda: (*_on_line(gen, P.S, P.E), gen.uniform(*r_range)), 0.5)
    draw = lambda: (gen.uniform(10, 90), gen.uniform(10, 90), gen.uniform(*r_range))
    while len(P.circles) < n:
        if not P.try_add(gen, draw, 0.5):
            return False
    return True


def _family_narrow(gen, P):
    S, E = P.S, P.E
    L = np.hypot(*(E - S))
    u = (E - S) / L
    nrm = np.array([-u[1], u[0]])
    n_pairs = int(gen.integers(2, 5))
    ts = np.sort(gen.uniform(0.2, 0.8, n_pairs))
    for t in ts:
        gap = gen.uniform(0.3, 1.5)
        off = gen.uniform(-6.0, 6.0)  # the gap's centre, off the line
        r1, r2 = gen.uniform(4.0, 9.0, 2)
        mid = S + t * L * u + off * nrm
        c1 = mid + nrm * (gap / 2 + P.ds + r1)
        c2 = mid - nrm * (gap / 2 + P.ds + r2)
        if not (P.ok(*c1, r1, 1.0) and P.ok(*c2, r2, 1.0)):
            continue
        P.add(*c1, r1)
        # the pair's own gap is narrow; to the others the usual rule
        if not P.ok(*c2, r2, 1.0, overlap_ok=(len(P.circles) - 1,)):
            P.circles.pop()
            continue
        P.add(*c2, r2)
    if len(P.circles) < 4:
        return False
    n = max(len(P.circles), int(gen.integers(6, 19)))
    return _clutter(gen, P, n, (3.0, 8.0), sigma=15.0)


def _family_wall(gen, P):
    r = gen.uniform(3.0, 6.0)
    x0 = gen.uniform(35.0, 65.0)
    tilt = np.deg2rad(gen.uniform(-20.0, 20.0))
    v = np.array([np.sin(tilt), np.cos(tilt)])  # along the wall
    base = np.array([x0, 0.0])
    width = gen.uniform(1.0, 4.0)  # between the grown circles of the opening
    u0 = gen.uniform(15.0, 85.0) / np.cos(tilt)  # the opening's centre along the wall
    spacing = 1.6 * r
    g = r + P.ds  # grown radius
    # circles below the opening, from the opening outwards, then above it
    span = (SIZE_M + 2 * g) / np.cos(tilt)
    below = np.arange(u0 - width / 2 - g, -2 * g / np.cos(tilt), -spacing)
    above = np.arange(u0 + width / 2 + g, span, spacing)
    for s in np.concatenate([below, above]):
        c = base + s * v
        if any(np.hypot(*(c - e)) < g + 1.0 for e in (P.S, P.E)):
            return False
        P.add(c[0], c[1], r)
    if len(P.circles) > 30:
        return False
    n_extra = min(int(gen.integers(0, 7)), 30 - len(P.circles))
    draw = lambda: (gen.uniform(10, 90), gen.uniform(10, 90), gen.uniform(3.0, 8.0))
    for _ in range(n_extra):
        P.try_add(gen, draw, 1.0)
    return len(P.circles) >= 5


def _family_near_end(gen, P):
    S, E = P.S, P.E
    which = gen.choice(["start", "goal", "both"], p=[0.4, 0.4, 0.2])
    ends = {"start": [(S, E)], "goal": [(E, S)], "both": [(S, E), (E, S)]}[str(which)]
    for a, b in ends:
        r = gen.uniform(4.0, 10.0)
        ang = np.arctan2(*(b - a)[::-1]) + np.deg2rad(gen.uniform(-40.0, 40.0))
        d = r + P.ds + gen.uniform(0.05, 0.5)
        c = a + d * np.array([np.cos(ang), np.sin(ang)])
        if not P.ok(c[0], c[1], r, 1.0, end_gap=0.0):
            return False
        P.add(c[0], c[1], r)
    n = int(gen.integers(5, 21))
    return _clutter(gen, P, n, (4.0, 10.0))


_BUILDERS = {
    "clutter": _family_clutter,
    "dense": _family_dense,
    "narrow": _family_narrow,
    "wall": _family_wall,
    "near_end": _family_near_end,
}


def generate_family2d(family: str, rng=None, name: str | None = None) -> World2D:
    """One random world of a family (see the module docstring).

    Parameters
    ----------
    family : one of :data:`FAMILIES`
    rng : int, numpy.random.Generator or None
        Same seed, same world; a Generator is advanced (a second call draws the next world).
    name : str, optional
        The world's name (default ``<family>-<seed>``).
    """
    from worlds.geometry import segment_clearance_2d
    from worlds.io import from_dict, to_dict

    if family not in _BUILDERS:
        raise InputError(f"generate_family2d: family must be one of {', '.join(FAMILIES)}, got {family!r}")
    seed = int(rng) if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) else None
    gen = np.random.default_rng(rng)
    for _ in range(_MAX_TRIES):
        S, E = _endpoints(gen)
        ds = _safe_distance(gen)
        P = _Placer(S, E, ds)
        if not _BUILDERS[family](gen, P) or not 5 <= len(P.circles) <= 30:
            continue
        world = World2D(
            name=name or f"{family}-{seed if seed is not None else 'rng'}",
            bounds_min=(0.0, 0.0),
            bounds_max=(SIZE_M, SIZE_M),
            obstacles=tuple(Circle(*c) for c in P.circles),
            start=(float(S[0]), float(S[1])),
            goal=(float(E[0]), float(E[1])),
            safe_distance_m=ds,
            generator={"seed": seed, "params": {"family": family}},
        )
        if segment_clearance_2d(world, S[None], E[None])[0] >= ds:
            continue  # the straight line is free: too easy
        try:
            checked = from_dict(to_dict(world), source="generated world")
        except InputError:
            continue
        if not isinstance(checked, World2D):  # cannot happen: a 2D world reads back as one
            raise TypeError(f"generate_family2d: {family} world read back as {checked.kind}")
        return checked
    raise InputError(f"generate_family2d: no valid {family} world in {_MAX_TRIES} tries")


# ------------------------------------------------------------------------- the set
@dataclass(frozen=True)
class MapEntry:
    """One map of the set: its world and the references stored in the manifest."""

    name: str
    family: str
    split: str
    seed: int
    draw: int
    world: World2D
    optimum_m: float
    encoding_optimum_m: float
    file: Path


def file_sha256(path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def load_map_set(folder, split: str | None = None, families=None) -> list[MapEntry]:
    """Read and validate a map set: ``folder/manifest.json`` and every world file it names.

    Checks the manifest's fields, each file's sha256, that each file is a valid circles2d world
    and that the references are finite and consistent (encoding optimum >= exact optimum >=
    |SE|).  Raises :class:`InputError` naming the file and the field.

    Parameters
    ----------
    split : "tune", "test" or None (all)
    families : iterable of family names, optional
    """
    from worlds.io import load

    folder = Path(folder)
    mpath = folder / "manifest.json"
    m = read_json(mpath, "map-set manifest")
    if not isinstance(m, dict) or m.get("kind") != MANIFEST_KIND:
        raise InputError(f"{mpath}: field 'kind' must be {MANIFEST_KIND!r}")
    maps = m.get("maps")
    if not isinstance(maps, list) or not maps:
        raise InputError(f"{mpath}: field 'maps' must be a non-empty list")
    out = []
    for i, e in enumerate(maps):
        where = f"{mpath}: maps[{i}]"
        if not isinstance(e, dict):
            raise InputError(f"{where}: must be an object")
        for key in (
            "name",
            "family",
            "split",
            "seed",
            "draw",
            "file",
            "sha256",
            "optimum_m",
            "encoding_optimum_m",
        ):
            if key not in e:
                raise InputError(f"{where}.{key}: missing")
        if e["family"] not in FAMILIES:
            raise InputError(f"{where}.family: must be one of {', '.join(FAMILIES)}")
        if e["split"] not in ("tune", "test"):
            raise InputError(f"{where}.split: must be 'tune' or 'test'")
        if (split is not None and e["split"] != split) or (
            families is not None and e["family"] not in families
        ):
            continue
        f = folder / str(e["file"])
        if not f.is_file():
            raise InputError(f"{where}.file: {f} does not exist")
        if file_sha256(f) != e["sha256"]:
            raise InputError(f"{where}.sha256: does not match {f}")
        world = load(f)
        if not isinstance(world, World2D):
            raise InputError(f"{f}: field 'kind' must be 'circles2d'")
        opt, enc = e["optimum_m"], e["encoding_optimum_m"]
        se = float(np.hypot(*np.subtract(world.goal, world.start)))
        if not (isinstance(opt, (int, float)) and np.isfinite(opt) and opt >= se * (1 - 1e-12)):
            raise InputError(f"{where}.optimum_m: must be finite and >= |SE| = {se:.6g}")
        if not (isinstance(enc, (int, float)) and np.isfinite(enc) and enc >= opt * (1 - 1e-9)):
            raise InputError(f"{where}.encoding_optimum_m: must be finite and >= optimum_m")
        out.append(
            MapEntry(
                str(e["name"]),
                e["family"],
                e["split"],
                int(e["seed"]),
                int(e["draw"]),
                world,
                float(opt),
                float(enc),
                f,
            )
        )
    return out
