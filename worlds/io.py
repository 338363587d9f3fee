"""World files: JSON with a ``schema_version``, validated field by field.

``to_dict``/``from_dict`` convert between a world and the plain JSON object;
``load``/``save`` read and write files (atomically).  Every validation failure
raises :class:`kernel.files.InputError` with one line naming the file and
the field path, for example::

    case.json: terrain.peaks[3].sx: must be > 0, got -2

The format is documented field by field in the README (section "Worlds").
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from kernel.files import InputError, atomic_write_json, read_json
from kernel.limits import MAX_COORD_M, MAX_OBSTACLES, MAX_PEAKS, MAX_THREATS
from worlds.model import Circle, Cylinder, Peak, Sphere, World2D, World3D

__all__ = ["SCHEMA_VERSION", "KINDS", "to_dict", "from_dict", "load", "save", "Reader"]

SCHEMA_VERSION = 1
KINDS = ("peaks3d", "circles2d")

_TOP_KEYS = {
    "peaks3d": {
        "required": {
            "schema_version",
            "kind",
            "bounds",
            "terrain",
            "threats",
            "start",
            "goal",
            "safe_distance_m",
        },
        "optional": {"name", "generator"},
    },
    "circles2d": {
        "required": {"schema_version", "kind", "bounds", "obstacles", "start", "goal", "safe_distance_m"},
        "optional": {"name", "generator"},
    },
}
_PEAK_KEYS = ("x", "y", "h", "sx", "sy")
_CYL_KEYS = ("x", "y", "r", "z_min", "z_max")
_SPH_KEYS = ("x", "y", "z", "r")
_CIRCLE_KEYS = ("x", "y", "r")


# ----------------------------------------------------------------------------- to_dict
def _vec(v) -> list[float]:
    return [float(c) for c in v]


def to_dict(world: World3D | World2D) -> dict:
    """The JSON object of ``world`` (schema version 1); ``from_dict`` inverts it exactly."""
    gen = world.generator or {"seed": None, "params": {}}
    common_head = {
        "schema_version": SCHEMA_VERSION,
        "kind": world.kind,
        "name": world.name,
        "bounds": {"min": _vec(world.bounds_min), "max": _vec(world.bounds_max)},
    }
    common_tail = {
        "start": _vec(world.start),
        "goal": _vec(world.goal),
        "safe_distance_m": float(world.safe_distance_m),
        "generator": {"seed": gen.get("seed"), "params": dict(gen.get("params", {}))},
    }
    if isinstance(world, World3D):
        threats = []
        for t in world.threats:
            keys = _CYL_KEYS if isinstance(t, Cylinder) else _SPH_KEYS
            threats.append({"type": t.type, **{k: float(getattr(t, k)) for k in keys}})
        body = {
            "terrain": {
                "combine": world.combine,
                "k1": float(world.k1),
                "k2": float(world.k2),
                "peaks": [{k: float(getattr(p, k)) for k in _PEAK_KEYS} for p in world.peaks],
            },
            "threats": threats,
        }
    elif isinstance(world, World2D):
        body = {"obstacles": [{k: float(getattr(c, k)) for k in _CIRCLE_KEYS} for c in world.obstacles]}
    else:
        raise TypeError(f"to_dict: not a world: {type(world).__name__}")
    return {**common_head, **body, **common_tail}


# ----------------------------------------------------------------------------- validation
class Reader:
    """Typed access to a JSON object with error messages ``source: field.path: problem``.

    Public: other file formats built on worlds (mission files) validate with it, so that
    every input error has the same one-line form.  ``fail(path, message)`` raises
    :class:`kernel.files.InputError`; ``obj``, ``num``, ``vec``, ``lst`` and ``choice`` check
    one value and return it."""

    def __init__(self, source: str):
        self.source = source

    def fail(self, path: str, message: str):
        raise InputError(f"{self.source}: {path}: {message}" if path else f"{self.source}: {message}")

    def obj(self, value, path: str, required: set | tuple, optional: set | tuple = ()) -> dict:
        if not isinstance(value, dict):
            self.fail(path, f"must be an object, got {_type(value)}")
        for key in value:
            if key not in required and key not in optional:
                allowed = ", ".join(sorted(set(required) | set(optional)))
                self.fail(_join(path, key), f"unknown key (allowed: {allowed})")
        for key in required:
            if key not in value:
                self.fail(_join(path, key), "missing")
        return value

    def num(self, value, path: str, gt: float | None = None, ge: float | None = None) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(path, f"must be a number, got {_type(value)}")
        try:
            x = float(value)
        except OverflowError:  # an integer too large for a float
            self.fail(
                path,
                f"must be a number of magnitude <= {MAX_COORD_M:g}, got a "
                f"{len(str(abs(value)))}-digit integer",
            )
        if not math.isfinite(x):
            self.fail(path, f"must be finite, got {value}")
        if abs(x) > MAX_COORD_M:
            self.fail(path, f"magnitude {x:.3g} is above the limit of {MAX_COORD_M:g} (kernel.limits)")
        if gt is not None and not x > gt:
            self.fail(path, f"must be > {_fmt(gt)}, got {_fmt(x)}")
        if ge is not None and not x >= ge:
            self.fail(path, f"must be >= {_fmt(ge)}, got {_fmt(x)}")
        return x

    def vec(self, value, path: str, n: int) -> tuple[float, ...]:
        if not isinstance(value, list):
            self.fail(path, f"must be a list of {n} numbers, got {_type(value)}")
        if len(value) != n:
            self.fail(path, f"must have {n} numbers, got {len(value)}")
        return tuple(self.num(v, f"{path}[{i}]") for i, v in enumerate(value))

    def lst(self, value, path: str, max_len: int | None = None) -> list:
        if not isinstance(value, list):
            self.fail(path, f"must be a list, got {_type(value)}")
        if max_len is not None and len(value) > max_len:
            self.fail(path, f"{len(value):,} entries is above the limit of {max_len:,} (kernel.limits)")
        return value

    def choice(self, value, path: str, choices) -> str:
        if value not in choices:
            self.fail(path, f"must be one of {', '.join(map(repr, choices))}, got {value!r}")
        return value


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _type(value) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), type(value).__name__
    )


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(float(x))


def _read_bounds(r: Reader, d: dict, dim: int) -> tuple[tuple, tuple]:
    b = r.obj(d["bounds"], "bounds", {"min", "max"})
    lo, hi = r.vec(b["min"], "bounds.min", dim), r.vec(b["max"], "bounds.max", dim)
    for i in range(dim):
        if not lo[i] < hi[i]:
            r.fail(f"bounds.max[{i}]", f"must be > bounds.min[{i}] = {_fmt(lo[i])}, got {_fmt(hi[i])}")
    return lo, hi


def _read_generator(r: Reader, d: dict) -> dict:
    if "generator" not in d:
        return {"seed": None, "params": {}}
    g = r.obj(d["generator"], "generator", set(), {"seed", "params"})
    seed = g.get("seed")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        r.fail("generator.seed", f"must be an integer or null, got {_type(seed)}")
    params = g.get("params", {})
    if not isinstance(params, dict):
        r.fail("generator.params", f"must be an object, got {_type(params)}")
    return {"seed": seed, "params": params}


def _read_endpoints(r: Reader, d: dict, lo, hi, dim: int):
    points = {}
    for key in ("start", "goal"):
        p = r.vec(d[key], key, dim)
        for i in range(dim):
            if not lo[i] <= p[i] <= hi[i]:
                r.fail(
                    f"{key}[{i}]",
                    f"must lie inside the bounds [{_fmt(lo[i])}, {_fmt(hi[i])}], got {_fmt(p[i])}",
                )
        points[key] = p
    return points["start"], points["goal"]


def _check_endpoints_clear(r: Reader, world) -> None:
    """Start and goal must be at least d_s clear of every obstacle (terrain and threats)."""
    from worlds import geometry

    pts = np.array([world.start, world.goal], dtype=float)
    if isinstance(world, World3D):
        det = geometry.clearance_details(world, pts)
        dist, nearest = det.distance, det.nearest
        names = ["terrain" if n < 0 else f"threats[{n}]" for n in nearest]
    else:
        dist, nearest = geometry.clearance_2d(world, pts, return_index=True)
        names = [f"obstacles[{n}]" for n in nearest]
    for key, dd, name in zip(("start", "goal"), dist, names):
        if not dd >= world.safe_distance_m - 1e-9:
            r.fail(
                key,
                f"must be at least safe_distance_m = {_fmt(world.safe_distance_m)} clear of "
                f"every obstacle, but is {dd:.3f} m from {name}",
            )


def from_dict(d: Any, source: str = "<dict>") -> World3D | World2D:
    """Validate a JSON object and build the world; raises ``InputError`` naming ``source`` and the field."""
    r = Reader(source)
    if not isinstance(d, dict):
        r.fail("", f"the top level must be an object, got {_type(d)}")
    if "schema_version" not in d:
        r.fail("schema_version", "missing")
    sv = d["schema_version"]
    if isinstance(sv, bool) or sv != SCHEMA_VERSION:
        r.fail("schema_version", f"must be {SCHEMA_VERSION}, got {sv!r}")
    if "kind" not in d:
        r.fail("kind", "missing")
    kind = r.choice(d["kind"], "kind", KINDS)
    keys = _TOP_KEYS[kind]
    r.obj(d, "", keys["required"], keys["optional"])
    name = d.get("name", Path(source).stem if source != "<dict>" else "world")
    if not isinstance(name, str) or not name:
        r.fail("name", f"must be a non-empty string, got {_type(name)}")
    dim = 3 if kind == "peaks3d" else 2
    lo, hi = _read_bounds(r, d, dim)
    ds = r.num(d["safe_distance_m"], "safe_distance_m", ge=0)
    start, goal = _read_endpoints(r, d, lo, hi, dim)
    generator = _read_generator(r, d)
    world: World3D | World2D
    if kind == "peaks3d":
        world = World3D(
            name=name,
            bounds_min=lo,
            bounds_max=hi,
            start=start,
            goal=goal,
            safe_distance_m=ds,
            generator=generator,
            **_read_terrain(r, d),
            threats=_read_threats(r, d),
        )
    else:
        world = World2D(
            name=name,
            bounds_min=lo,
            bounds_max=hi,
            start=start,
            goal=goal,
            safe_distance_m=ds,
            generator=generator,
            obstacles=_read_circles(r, d),
        )
    _check_endpoints_clear(r, world)
    return world


def _read_terrain(r: Reader, d: dict) -> dict:
    t = r.obj(d["terrain"], "terrain", {"combine", "k1", "k2", "peaks"})
    combine = r.choice(t["combine"], "terrain.combine", ("max", "sum"))
    k1 = r.num(t["k1"], "terrain.k1", gt=0)
    k2 = r.num(t["k2"], "terrain.k2", gt=0)
    peaks = []
    for i, p in enumerate(r.lst(t["peaks"], "terrain.peaks", MAX_PEAKS)):
        path = f"terrain.peaks[{i}]"
        r.obj(p, path, set(_PEAK_KEYS))
        vals = {k: r.num(p[k], f"{path}.{k}", gt=0 if k in ("h", "sx", "sy") else None) for k in _PEAK_KEYS}
        peaks.append(Peak(**vals))
    return {"combine": combine, "k1": k1, "k2": k2, "peaks": tuple(peaks)}


def _read_threats(r: Reader, d: dict) -> tuple:
    threats: list[Cylinder | Sphere] = []
    for i, t in enumerate(r.lst(d["threats"], "threats", MAX_THREATS)):
        path = f"threats[{i}]"
        if not isinstance(t, dict):
            r.fail(path, f"must be an object, got {_type(t)}")
        if "type" not in t:
            r.fail(f"{path}.type", "missing")
        typ = r.choice(t["type"], f"{path}.type", ("cylinder", "sphere"))
        keys = _CYL_KEYS if typ == "cylinder" else _SPH_KEYS
        r.obj(t, path, set(keys) | {"type"})
        vals = {k: r.num(t[k], f"{path}.{k}", gt=0 if k == "r" else None) for k in keys}
        if typ == "cylinder":
            if not vals["z_max"] > vals["z_min"]:
                r.fail(f"{path}.z_max", f"must be > z_min = {_fmt(vals['z_min'])}, got {_fmt(vals['z_max'])}")
            threats.append(Cylinder(**vals))
        else:
            threats.append(Sphere(**vals))
    return tuple(threats)


def _read_circles(r: Reader, d: dict) -> tuple:
    circles = []
    for i, c in enumerate(r.lst(d["obstacles"], "obstacles", MAX_OBSTACLES)):
        path = f"obstacles[{i}]"
        r.obj(c, path, set(_CIRCLE_KEYS))
        circles.append(
            Circle(**{k: r.num(c[k], f"{path}.{k}", gt=0 if k == "r" else None) for k in _CIRCLE_KEYS})
        )
    return tuple(circles)


# ----------------------------------------------------------------------------- files
def load(path) -> World3D | World2D:
    """Read and validate a world file (JSON)."""
    path = Path(path)
    source = str(path)
    d = read_json(path, "world file")
    return from_dict(d, source=source)


def save(world: World3D | World2D, path) -> Path:
    """Write ``world`` as JSON atomically; returns the path."""
    return atomic_write_json(path, to_dict(world), indent=1)
