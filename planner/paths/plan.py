"""Plans as objects: the artifact a planner writes (``plan.json``) and verification flies.

Two kinds on one small base, :class:`Plan`:

* :class:`BSplinePlan` (``kind = "path3d"``) - a clamped B-spline: ``control_points (n, 3)``,
  ``knots (n + degree + 1,)``, ``degree``;
* :class:`WaypointPlan` (``kind = "path2d"``) - a polyline: ``waypoints (m, 2)``.

Both carry the world they were planned for, what the planner claims about them (``length_m``,
``min_clearance_m``, ``feasible``: claims that verification re-checks and never trusts), how they
were obtained (``optimizer``, ``seed``, ``n_evals``, ``wall_time_s``, ``history``) and ``info``:
every other field of the file, written and read back unchanged (the 2D references, the
optimizer's settings, ...).

File rules (``schema_version`` :data:`SCHEMA_VERSION`)
    ``to_dict`` writes ``schema_version`` and ``kind`` first, then the fields under the same
    names as before plans had a version, so older readers keep working.  ``from_dict`` checks
    every field it uses and raises :class:`kernel.files.InputError` with one line naming the
    file and the field.  A file *without* ``schema_version`` is read as version 1: every plan
    written before the field existed has exactly the version-1 layout.  A newer or unknown
    version is refused.  ``kind`` is required (every plan file this project ever wrote has
    it); an unknown kind, or a kind other than the one asked for (``load_plan(path,
    kind="path3d")``), is an error.  Knots must be clamped (first and last ``degree + 1``
    equal), non-decreasing, of count ``n + degree + 1``, spanning a positive range, no interior
    knot repeated more than ``degree`` times; control
    points and waypoints finite and within :data:`MAX_COORD_M` of the origin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, NoReturn

import numpy as np

from kernel.files import InputError, atomic_write_json, read_json
from planner.core.result import History
from worlds.model import World2D, World3D

__all__ = [
    "SCHEMA_VERSION",
    "KINDS",
    "MAX_COORD_M",
    "Plan",
    "BSplinePlan",
    "WaypointPlan",
    "plan_from_dict",
    "load_plan",
    "knot_problem",
]

SCHEMA_VERSION = 1
#: coordinates beyond this (m) are not a plan of any world (and overflow the geometry)
MAX_COORD_M = 1e9
_CORE = (
    "schema_version",
    "kind",
    "world",
    "length_m",
    "min_clearance_m",
    "feasible",
    "optimizer",
    "seed",
    "n_evals",
    "wall_time_s",
    "history",
)


def knot_problem(knots: np.ndarray, n_ctrl: int, degree: int) -> str | None:
    """What is wrong with a knot vector for ``n_ctrl`` control points of ``degree`` (None: valid).

    Valid: ``n_ctrl + degree + 1`` finite values, non-decreasing, clamped (the first and the
    last ``degree + 1`` equal), spanning a positive range, no interior knot repeated more than
    ``degree`` times (the curve would break there).
    """
    knots = np.asarray(knots, dtype=float)
    need = n_ctrl + degree + 1
    if knots.shape != (need,):
        return f"must have len(control_points) + degree + 1 = {need} values, got {knots.size}"
    if not np.all(np.isfinite(knots)):
        return "must be finite"
    if np.any(np.diff(knots) < 0):
        return "must be non-decreasing"
    if np.ptp(knots[: degree + 1]) != 0 or np.ptp(knots[-degree - 1 :]) != 0:
        return f"must be clamped (the first and the last {degree + 1} values equal)"
    if not knots[-1] > knots[0]:
        return "must span a positive range"
    inner = knots[degree + 1 : -degree - 1]
    if inner.size:
        _, counts = np.unique(inner, return_counts=True)
        if counts.max() > degree:
            return f"an interior knot repeated more than degree = {degree} times"
    return None


class _Fields:
    """Field readers for one plan dict: each failure is one InputError naming file and field."""

    def __init__(self, d: dict, source: str):
        self.d, self.source = d, source

    def fail(self, name: str, what: str) -> NoReturn:
        raise InputError(f"{self.source}: field {name!r}: {what}")

    def has(self, name: str) -> bool:
        return name in self.d and self.d[name] is not None

    def number(self, name: str, default=None, finite: bool = False) -> float | None:
        if not self.has(name):
            return default
        v = self.d[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            self.fail(name, f"must be a number, got {type(v).__name__}")
        try:
            v = float(v)
        except OverflowError:
            self.fail(name, "number too large")
        if finite and not math.isfinite(v):
            self.fail(name, "must be finite")
        return v

    def integer(self, name: str, lo: int | None = None, hi: int | None = None) -> int | None:
        if not self.has(name):
            return None
        v = self.d[name]
        if isinstance(v, bool) or not isinstance(v, int):
            self.fail(name, f"must be an integer, got {type(v).__name__}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            self.fail(name, f"must lie in [{lo}, {hi}], got {v}")
        return int(v)

    def points(self, name: str, dim: int, at_least: int) -> np.ndarray:
        if name not in self.d:
            self.fail(name, "missing")
        try:
            P = np.asarray(self.d[name], dtype=float)
        except (TypeError, ValueError, OverflowError):
            self.fail(name, f"must be a list of [{', '.join('xyz'[:dim])}] numbers")
        if P.ndim != 2 or P.shape[1] != dim or P.shape[0] < at_least:
            self.fail(name, f"must be a list of at least {at_least} [{', '.join('xyz'[:dim])}] points")
        if not np.all(np.isfinite(P)):
            self.fail(name, "must be finite")
        if np.abs(P).max() > MAX_COORD_M:
            self.fail(name, f"coordinates beyond {MAX_COORD_M:g} m")
        return P


@dataclass(frozen=True, kw_only=True)
class Plan:
    """What every plan has (see the module text); use :class:`BSplinePlan` or
    :class:`WaypointPlan`.

    Attributes
    ----------
    world : World3D or World2D
        The world the plan was made for (verification flies it in the world it is given).
    length_m, min_clearance_m : float
        The planner's figures.
    feasible : bool
        The planner's claim (never trusted by verification).
    optimizer : str or None
    seed : int or None
    n_evals : int or None
    wall_time_s : float or None
    history : History or None
    info : dict
        Every other field of the plan file, kept unchanged.
    """

    kind: ClassVar[str] = ""
    world_type: ClassVar[type] = object

    world: Any
    length_m: float = float("nan")
    min_clearance_m: float = float("nan")
    feasible: bool = False
    optimizer: str | None = None
    seed: int | None = None
    n_evals: int | None = None
    wall_time_s: float | None = None
    history: History | None = None
    info: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------------ files
    def _geometry_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """The ``plan.json`` content (JSON types only)."""
        from worlds.io import to_dict as world_to_dict

        out: dict[str, Any] = {
            "schema_version": SCHEMA_VERSION,
            "kind": self.kind,
            "world": world_to_dict(self.world),
            **self._geometry_dict(),
            "length_m": float(self.length_m),
            "min_clearance_m": float(self.min_clearance_m),
            "feasible": bool(self.feasible),
            "optimizer": self.optimizer,
            "seed": self.seed,
            "n_evals": None if self.n_evals is None else int(self.n_evals),
            "wall_time_s": (None if self.wall_time_s is None else float(self.wall_time_s)),
            "history": None if self.history is None else self.history.to_dict(),
        }
        for k, v in self.info.items():
            out.setdefault(k, v)
        return out

    def save(self, path) -> Path:
        """Write the plan to ``path`` atomically; returns the path."""
        return atomic_write_json(path, self.to_dict())

    @classmethod
    def from_dict(cls, d: dict, source: str = "plan") -> Plan:
        """Read and check a plan dict of this class's kind (see the module text)."""
        plan = plan_from_dict(d, source)
        if not isinstance(plan, cls):
            raise InputError(f"{source}: field 'kind': expected {cls.kind!r}, got {plan.kind!r}")
        return plan

    @classmethod
    def _read(cls, f: _Fields, world, common: dict) -> Plan:
        raise NotImplementedError

    # --------------------------------------------------------------- geometry
    @property
    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """First and last point of the path."""
        raise NotImplementedError

    def dense_points(self, spacing_m: float = 0.25) -> np.ndarray:
        """Points along the path at most about ``spacing_m`` apart, ends included."""
        raise NotImplementedError


@dataclass(frozen=True, kw_only=True)
class BSplinePlan(Plan):
    """A 3D plan: a clamped B-spline.

    Attributes
    ----------
    control_points : ndarray, shape (n, 3)
        Start and goal included.
    knots : ndarray, shape (n + degree + 1,)
    degree : int
    clearance_lower_bound_m : float or None
        The planner's proven lower bound of the clearance (a claim, like ``feasible``).
    """

    kind: ClassVar[str] = "path3d"
    world_type: ClassVar[type] = World3D

    control_points: np.ndarray
    knots: np.ndarray
    degree: int = 3
    clearance_lower_bound_m: float | None = None

    def __post_init__(self):
        ctrl = np.asarray(self.control_points, dtype=float)
        knots = np.asarray(self.knots, dtype=float)
        object.__setattr__(self, "control_points", ctrl)
        object.__setattr__(self, "knots", knots)
        if ctrl.ndim != 2 or ctrl.shape[1] != 3 or ctrl.shape[0] < self.degree + 1:
            raise ValueError(
                f"BSplinePlan: control_points must have shape (n >= {self.degree + 1}, 3), got {ctrl.shape}"
            )

    def _geometry_dict(self) -> dict[str, Any]:
        out = {
            "degree": int(self.degree),
            "knots": self.knots.tolist(),
            "control_points": self.control_points.tolist(),
        }
        if self.clearance_lower_bound_m is not None:
            out["clearance_lower_bound_m"] = float(self.clearance_lower_bound_m)
        return out

    @classmethod
    def _read(cls, f: _Fields, world, common: dict) -> BSplinePlan:
        degree = f.integer("degree", 1, 10)
        if degree is None:
            return f.fail("degree", "missing")
        ctrl = f.points("control_points", 3, degree + 1)
        if "knots" not in f.d:
            f.fail("knots", "missing")
        try:
            knots = np.asarray(f.d["knots"], dtype=float)
        except (TypeError, ValueError, OverflowError):
            f.fail("knots", "must be a list of numbers")
        problem = knot_problem(knots, ctrl.shape[0], degree)
        if problem:
            f.fail("knots", problem)
        return cls(
            world=world,
            control_points=ctrl,
            knots=knots,
            degree=degree,
            clearance_lower_bound_m=f.number("clearance_lower_bound_m"),
            **common,
        )

    def knot_problem(self) -> str | None:
        """What is wrong with this plan's knots (None: valid); see :func:`knot_problem`."""
        return knot_problem(self.knots, self.control_points.shape[0], int(self.degree))

    def curve(self, u) -> np.ndarray:
        """Points at normalised parameters ``u (m,)`` in [0, 1] (mapped onto the knot range)
        -> ``(m, 3)``."""
        from planner.paths.bspline import basis_matrix

        u = np.clip(np.atleast_1d(np.asarray(u, dtype=float)), 0.0, 1.0)
        t0, t1 = float(self.knots[0]), float(self.knots[-1])
        t = np.clip(t0 + u * (t1 - t0), t0, t1)
        return basis_matrix(t, self.knots, int(self.degree)) @ self.control_points

    @property
    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        ends = self.curve(np.array([0.0, 1.0]))
        return ends[0], ends[1]

    def speed_bound(self) -> float:
        """An upper bound of ``|dC/du|`` for the normalised parameter ``u`` in [0, 1]: the
        largest derivative control point ``p (P_{i+1} - P_i) / (t_{i+p+1} - t_{i+1})`` (the
        hodograph's convex hull), times the knot range."""
        p, t, P = int(self.degree), self.knots, self.control_points
        den = t[p + 1 : -1] - t[1 : -p - 1]
        steps = np.linalg.norm(np.diff(P, axis=0), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(den > 0, p * steps / np.where(den > 0, den, 1.0), 0.0)
        return float(q.max(initial=0.0) * (t[-1] - t[0]))

    def dense_points(self, spacing_m: float = 0.25) -> np.ndarray:
        # uniform in u with du * speed_bound <= spacing: no two neighbours further apart
        n = int(min(max(math.ceil(self.speed_bound() / spacing_m), 2), 2_000_000))
        return self.curve(np.linspace(0.0, 1.0, n + 1))


@dataclass(frozen=True, kw_only=True)
class WaypointPlan(Plan):
    """A 2D plan: a polyline through ``waypoints (m, 2)``, start and goal included."""

    kind: ClassVar[str] = "path2d"
    world_type: ClassVar[type] = World2D

    waypoints: np.ndarray

    def __post_init__(self):
        W = np.asarray(self.waypoints, dtype=float)
        object.__setattr__(self, "waypoints", W)
        if W.ndim != 2 or W.shape[1] != 2 or W.shape[0] < 2:
            raise ValueError(f"WaypointPlan: waypoints must have shape (m >= 2, 2), got {W.shape}")

    def _geometry_dict(self) -> dict[str, Any]:
        return {"waypoints": self.waypoints.tolist()}

    @classmethod
    def _read(cls, f: _Fields, world, common: dict) -> WaypointPlan:
        return cls(world=world, waypoints=f.points("waypoints", 2, 2), **common)

    @property
    def endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        return self.waypoints[0], self.waypoints[-1]

    def dense_points(self, spacing_m: float = 0.25) -> np.ndarray:
        W = self.waypoints
        seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
        parts = [W[:1]]
        for a, b, ell in zip(W[:-1], W[1:], seg):
            k = int(min(max(math.ceil(ell / spacing_m), 1), 1_000_000))
            parts.append(a + np.linspace(0.0, 1.0, k + 1)[1:, None] * (b - a))
        return np.vstack(parts)


KINDS: dict[str, type[Plan]] = {"path3d": BSplinePlan, "path2d": WaypointPlan}


def _read_world(d: dict, source: str, cls: type[Plan]):
    from worlds.io import from_dict as world_from_dict

    if "world" not in d:
        raise InputError(f"{source}: field 'world': missing")
    if not isinstance(d["world"], dict):
        raise InputError(f"{source}: field 'world': must be a world object, got {type(d['world']).__name__}")
    world = world_from_dict(d["world"], source=f"{source}: world")
    if not isinstance(world, cls.world_type):
        raise InputError(
            f"{source}: field 'world': a {cls.kind} plan needs a "
            f"{cls.world_type.__name__}, got a {world.kind} world"
        )
    return world


def plan_from_dict(d, source: str = "plan") -> Plan:
    """The plan of a ``plan.json`` dict, of the class its ``kind`` names (checked; see the
    module text).

    Raises
    ------
    InputError
        One line naming ``source`` and the field.
    """
    if not isinstance(d, dict):
        raise InputError(f"{source}: a plan must be a JSON object, got {type(d).__name__}")
    f = _Fields(d, source)
    version = f.integer("schema_version", 1, 10**6)
    if version is not None and version != SCHEMA_VERSION:
        f.fail("schema_version", f"unsupported version {version} (this reader knows {SCHEMA_VERSION})")
    if "kind" not in d:
        f.fail("kind", f"missing (one of {', '.join(KINDS)})")
    cls = KINDS.get(d["kind"]) if isinstance(d["kind"], str) else None
    if cls is None:
        return f.fail("kind", f"must be one of {', '.join(KINDS)}, got {d['kind']!r}")
    world = _read_world(d, source, cls)
    feasible = d.get("feasible", False)
    if not isinstance(feasible, bool):
        f.fail("feasible", f"must be true or false, got {feasible!r}")
    optimizer = d.get("optimizer")
    if optimizer is not None and not isinstance(optimizer, str):
        f.fail("optimizer", "must be a string")
    history = None
    if f.has("history"):
        try:
            history = History.from_dict(d["history"])
        except (TypeError, ValueError, KeyError, OverflowError):
            f.fail("history", "must hold n_evals, best and mean lists")
    common = {
        "length_m": f.number("length_m", default=float("nan")),
        "min_clearance_m": f.number("min_clearance_m", default=float("nan")),
        "feasible": feasible,
        "optimizer": optimizer,
        "seed": f.integer("seed"),
        "n_evals": f.integer("n_evals", 0),
        "wall_time_s": f.number("wall_time_s"),
        "history": history,
        "info": {
            k: v
            for k, v in d.items()
            if k not in _CORE
            and k not in ("degree", "knots", "control_points", "clearance_lower_bound_m", "waypoints")
        },
    }
    return cls._read(f, world, common)


def load_plan(path, kind: str | None = None) -> Plan:
    """Read and check a ``plan.json``: a :class:`BSplinePlan` or a :class:`WaypointPlan`.

    Parameters
    ----------
    path : path-like
    kind : {"path3d", "path2d"} or None
        Require this kind (an InputError naming ``kind`` otherwise).
    """
    path = Path(path)
    plan = plan_from_dict(read_json(path, "plan"), str(path))
    if kind is not None and plan.kind != kind:
        raise InputError(f"{path}: field 'kind': expected {kind!r}, got {plan.kind!r}")
    return plan
