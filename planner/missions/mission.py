"""Mission files: a world, a depot, targets, a fleet and an objective (JSON, ``schema_version`` 1).

Format (every field is checked on load; a failure is one line ``FILE: FIELD: problem``)::

    {"schema_version": 1,
     "name": "survey",                          # optional
     "world": "case2",                          # a case name, a world file path (relative to
                                                #   the mission file) or a world object
     "depot": [20, 40, 220],                    # take-off and landing point
     "targets": [[100, 60, 250], {"name": "mast", "position": [300, 80, 330]}, ...],
     "vehicles": 3,                             # m >= 1, at most the number of targets
     "objective": "minsum",                     # or "minmax"
     "separation_m": 5,                         # optional, default 5: centre-to-centre distance
     "speed_mps": 10}                           # optional, default 10: cruise speed

The depot and every target must lie strictly inside the world box and at least the world's
``safe_distance_m`` from the terrain and every threat (the planner keeps that clearance along
every path, so a closer target cannot be reached); a target inside the terrain, inside a threat,
outside the box or too close is an input error naming the target.  Targets must be at least
``MIN_GAP_M`` apart and from the depot.  Targets given as bare ``[x, y, z]`` are named
``T1, T2, ...`` (1-based); :func:`to_dict` always writes the object form, so a mission
round-trips exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kernel.files import InputError, atomic_write_json, read_json
from worlds.io import Reader
from worlds.model import World3D

__all__ = [
    "Target",
    "Mission",
    "from_dict",
    "to_dict",
    "load_mission",
    "save_mission",
    "generate_mission",
    "resolve_world",
    "xyz",
    "SCHEMA_VERSION",
    "OBJECTIVES",
]

SCHEMA_VERSION = 1
OBJECTIVES = ("minsum", "minmax")
DEFAULT_SEPARATION_M = 5.0
DEFAULT_SPEED_MPS = 10.0
MIN_GAP_M = 1.0
_REQUIRED = {"schema_version", "world", "depot", "targets", "vehicles", "objective"}
_OPTIONAL = {"name", "separation_m", "speed_mps"}


@dataclass(frozen=True)
class Target:
    """A point to visit: ``name`` and ``position`` (x, y, z) in metres."""

    name: str
    position: tuple[float, float, float]


@dataclass(frozen=True)
class Mission:
    """A validated mission (see the module docstring for the file format).

    Attributes
    ----------
    world : World3D
    depot : tuple of 3 floats
    targets : tuple of Target
    vehicles : int
    objective : {"minsum", "minmax"}
    separation_m, speed_mps : float
    name : str
    world_ref : str or None
        How the file named the world (a case name or a path as written); None for an embedded
        world object.  Only used to write the file back the way it was given.
    """

    world: World3D
    depot: tuple[float, float, float]
    targets: tuple[Target, ...]
    vehicles: int
    objective: str
    separation_m: float = DEFAULT_SEPARATION_M
    speed_mps: float = DEFAULT_SPEED_MPS
    name: str = "mission"
    world_ref: str | None = field(default=None, compare=False)

    @property
    def n_targets(self) -> int:
        return len(self.targets)

    def points(self) -> np.ndarray:
        """Depot then targets, shape ``(1 + K, 3)``: node 0 is the depot, node ``i`` target i-1."""
        return np.array([self.depot] + [t.position for t in self.targets], dtype=float)


def xyz(v) -> tuple[float, float, float]:
    """Three floats from any sequence of three numbers."""
    return float(v[0]), float(v[1]), float(v[2])


def resolve_world(spec, source: str = "mission", base_dir: Path | None = None) -> World3D:
    """A 3D world from a case name, a world file path or a world object (dict)."""
    import worlds
    from worlds.io import from_dict as world_from_dict

    if isinstance(spec, dict):
        world = world_from_dict(spec, source=f"{source}: world")
    elif isinstance(spec, str) and spec:
        if spec in worlds.CASE_NAMES:
            world = worlds.case(spec)
        else:
            path = Path(spec)
            if not path.is_absolute() and base_dir is not None:
                path = base_dir / path
            if not path.exists():
                raise InputError(
                    f"{source}: world: {spec!r} is neither a built-in case "
                    f"({', '.join(worlds.CASE_NAMES)}) nor an existing world file"
                )
            world = worlds.load(path)
    else:
        raise InputError(
            f"{source}: world: must be a case name, a world file path or a world "
            f"object, got {type(spec).__name__}"
        )
    if not isinstance(world, World3D):
        raise InputError(
            f"{source}: world: {getattr(world, 'name', spec)!r} is a 2D world; "
            "missions need a 3D (peaks3d) world"
        )
    return world


def _check_point(r: Reader, world: World3D, p, path: str, label: str) -> None:
    """Inside the box (strictly) and at least d_s from terrain and threats, or fail naming it."""
    from worlds import geometry

    lo, hi = np.asarray(world.bounds_min), np.asarray(world.bounds_max)
    q = np.asarray(p, float)
    if np.any(q <= lo) or np.any(q >= hi):
        r.fail(
            path,
            f"{label} {list(p)} lies outside the world box (or on its walls) [{lo.tolist()}, {hi.tolist()}]",
        )
    det = geometry.clearance_details(world, q[None])
    ground = float(geometry.terrain_height(world, q[None, :2])[0])
    if q[2] <= ground:
        r.fail(path, f"{label} {list(p)} lies inside the terrain (ground at {ground:.1f} m)")
    if det.threat[0] <= 0:
        td, _ = geometry.threat_clearance(world, q[None])
        j = int(np.argmin(td[0]))
        r.fail(path, f"{label} {list(p)} lies inside threat {j} ({world.threats[j].type})")
    d_s = float(world.safe_distance_m)
    if det.distance[0] < d_s:
        what = "the terrain" if det.nearest[0] < 0 else f"threat {int(det.nearest[0])}"
        r.fail(
            path,
            f"{label} {list(p)} is {det.distance[0]:.2f} m from {what}, closer than the "
            f"world's safe_distance_m = {d_s:g} m, so no safe path can reach it",
        )


def _read_targets(r: Reader, world: World3D, raw) -> list[Target]:
    """``targets``: bare ``[x, y, z]`` (named ``T1, T2, ...``) or ``{"name", "position"}``,
    names unique, every point checked by :func:`_check_point`."""
    raw = r.lst(raw, "targets")
    if not raw:
        r.fail("targets", "must hold at least one target")
    targets: list[Target] = []
    names: set[str] = set()
    for i, t in enumerate(raw):
        path = f"targets[{i}]"
        if isinstance(t, dict):
            r.obj(t, path, {"name", "position"})
            tname = t["name"]
            if not isinstance(tname, str) or not tname:
                r.fail(f"{path}.name", "must be a non-empty string")
            pos = r.vec(t["position"], f"{path}.position", 3)
        else:
            tname, pos = f"T{i + 1}", r.vec(t, path, 3)
        if tname in names:
            r.fail(f"{path}.name", f"target name {tname!r} is used twice")
        names.add(tname)
        _check_point(r, world, pos, path, f"target {tname!r} at")
        targets.append(Target(tname, xyz(pos)))
    return targets


def _check_gaps(r: Reader, depot, targets: list[Target]) -> None:
    """Targets at least ``MIN_GAP_M`` apart and from the depot (the closest pair is named)."""
    pts = np.array([depot] + [t.position for t in targets])
    gap = np.linalg.norm(pts[:, None] - pts[None], axis=2) + np.eye(len(pts)) * 1e9
    a, b = sorted(int(k) for k in np.unravel_index(int(np.argmin(gap)), gap.shape))
    if gap[a, b] < MIN_GAP_M:
        first = "the depot" if a == 0 else f"target {targets[a - 1].name!r}"
        r.fail(
            f"targets[{b - 1}]",
            f"target {targets[b - 1].name!r} is {gap[a, b]:.3f} m from "
            f"{first}; targets must be at least {MIN_GAP_M:g} m apart and from the depot",
        )


def from_dict(d: Any, source: str = "<dict>", base_dir: Path | None = None) -> Mission:
    """Validate a mission object and build the :class:`Mission` (InputError naming the field)."""
    r = Reader(source)
    if not isinstance(d, dict):
        r.fail("", "a mission must be a JSON object")
    r.obj(d, "", _REQUIRED, _OPTIONAL)
    sv = d["schema_version"]
    if isinstance(sv, bool) or sv != SCHEMA_VERSION:
        r.fail("schema_version", f"must be {SCHEMA_VERSION}, got {sv!r}")
    name = d.get("name", Path(source).stem if source != "<dict>" else "mission")
    if not isinstance(name, str) or not name:
        r.fail("name", "must be a non-empty string")
    world = resolve_world(d["world"], source, base_dir)
    depot = r.vec(d["depot"], "depot", 3)
    _check_point(r, world, depot, "depot", "the depot")
    targets = _read_targets(r, world, d["targets"])
    _check_gaps(r, depot, targets)
    m = d["vehicles"]
    if isinstance(m, bool) or not isinstance(m, int) or m < 1:
        r.fail("vehicles", f"must be an integer >= 1, got {m!r}")
    if m > len(targets):
        r.fail(
            "vehicles",
            f"{m} vehicles for {len(targets)} targets: every vehicle visits at "
            "least one target, so at most one vehicle per target",
        )
    objective = r.choice(d["objective"], "objective", OBJECTIVES)
    sep = r.num(d.get("separation_m", DEFAULT_SEPARATION_M), "separation_m", ge=0)
    speed = r.num(d.get("speed_mps", DEFAULT_SPEED_MPS), "speed_mps", gt=0)
    ref = d["world"] if isinstance(d["world"], str) else None
    return Mission(
        world=world,
        depot=xyz(depot),
        targets=tuple(targets),
        vehicles=m,
        objective=objective,
        separation_m=sep,
        speed_mps=speed,
        name=name,
        world_ref=ref,
    )


def to_dict(mission: Mission, embed_world: bool = False) -> dict:
    """The JSON object of ``mission``; :func:`from_dict` inverts it.  The world is written the
    way the file gave it (case name or path) unless ``embed_world`` or it came as an object."""
    from worlds.io import to_dict as world_to_dict

    world = (
        mission.world_ref
        if mission.world_ref is not None and not embed_world
        else world_to_dict(mission.world)
    )
    return {
        "schema_version": SCHEMA_VERSION,
        "name": mission.name,
        "world": world,
        "depot": [float(v) for v in mission.depot],
        "targets": [{"name": t.name, "position": [float(v) for v in t.position]} for t in mission.targets],
        "vehicles": int(mission.vehicles),
        "objective": mission.objective,
        "separation_m": float(mission.separation_m),
        "speed_mps": float(mission.speed_mps),
    }


def load_mission(path) -> Mission:
    """Read and validate a mission file (InputError naming the file and the field)."""
    path = Path(path)
    return from_dict(read_json(path, "mission file"), source=str(path), base_dir=path.parent)


def save_mission(mission: Mission, path, embed_world: bool = False) -> Path:
    return atomic_write_json(path, to_dict(mission, embed_world))


def _check_generate_args(n_targets, vehicles, objective) -> None:
    if isinstance(n_targets, bool) or not isinstance(n_targets, int) or n_targets < 1:
        raise InputError(f"--targets must be a positive integer, got {n_targets!r}")
    if isinstance(vehicles, bool) or not isinstance(vehicles, int) or not 1 <= vehicles <= n_targets:
        raise InputError(f"--vehicles must be an integer in 1..{n_targets}, got {vehicles!r}")
    if objective not in OBJECTIVES:
        raise InputError(f"--objective must be one of {', '.join(OBJECTIVES)}, got {objective!r}")


def _draw_points(world: World3D, n: int, gen, altitude_m, min_gap_m: float, max_tries: int) -> list:
    """``n`` points at ``altitude_m`` above the terrain, ``d_s + 2`` m clear of everything and
    ``min_gap_m`` apart horizontally; a draw that fails is redrawn from the same stream."""
    from worlds import geometry

    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    pad = float(world.safe_distance_m) + 2.0
    pts: list[np.ndarray] = []
    tries = 0
    while len(pts) < n:
        tries += 1
        if tries > max_tries:
            raise InputError(
                f"mission generate: could not place {n - 1} targets "
                f"{min_gap_m:g} m apart in world {world.name!r} after {max_tries} "
                "draws; ask for fewer targets"
            )
        xy = lo[:2] + pad + gen.random(2) * (hi[:2] - lo[:2] - 2 * pad)
        ground = float(geometry.terrain_height(world, xy[None])[0])
        z = max(ground, lo[2]) + gen.uniform(*altitude_m)
        p = np.array([xy[0], xy[1], z])
        if z >= hi[2] - pad or float(geometry.clearance(world, p[None])[0]) < pad:
            continue
        if pts and min(math.dist(p[:2], q[:2]) for q in pts) < min_gap_m:
            continue
        pts.append(np.round(p, 2))
    return pts


def generate_mission(
    world: World3D,
    n_targets: int,
    vehicles: int,
    rng=None,
    objective: str = "minsum",
    separation_m: float = DEFAULT_SEPARATION_M,
    speed_mps: float = DEFAULT_SPEED_MPS,
    altitude_m: tuple = (15.0, 80.0),
    min_gap_m: float = 30.0,
    world_ref: str | None = None,
    name: str = "mission",
    max_tries: int = 10000,
) -> Mission:
    """A random valid mission: depot and targets at ``altitude_m`` (a range) above the terrain,
    at least ``d_s + 2 m`` clear of everything and ``min_gap_m`` apart (horizontally).

    The depot is drawn first, then each target; a draw that fails a check is redrawn from the
    same stream, so the same seed gives the same mission.
    """
    from planner.optimizers.base import normalize_rng

    _check_generate_args(n_targets, vehicles, objective)
    gen, _ = normalize_rng(rng)
    pts = _draw_points(world, n_targets + 1, gen, altitude_m, min_gap_m, max_tries)
    targets = tuple(Target(f"T{i + 1}", xyz(p)) for i, p in enumerate(pts[1:]))
    return Mission(
        world=world,
        depot=xyz(pts[0]),
        targets=targets,
        vehicles=vehicles,
        objective=objective,
        separation_m=float(separation_m),
        speed_mps=float(speed_mps),
        name=name,
        world_ref=world_ref,
    )
