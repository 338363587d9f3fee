"""The planned mission as an object, and ``mission.json`` (``kind: mission-plan``, ``schema_version`` 1).

:class:`MissionPlan` is what :func:`planner.missions.plan.plan_mission` returns and what the
simulator (:func:`sim.mission.verify_mission`), the figures and the exports take:

* ``mission`` (:class:`planner.missions.mission.Mission`, world included), ``routes`` (per
  vehicle the target indices, 0-based, in visiting order), ``vehicle_legs`` (per vehicle the leg
  plans, :class:`planner.paths.plan.BSplinePlan`, in flying order), ``curves`` (per vehicle the
  joined route plan), ``takeoff_s`` (per vehicle), ``schedule`` (the deconfliction record);
* :meth:`MissionPlan.to_dict` is ``mission.json``; :meth:`MissionPlan.from_dict` checks one
  (:class:`kernel.files.InputError` naming the file and the field) and inverts it, and
  :func:`load_mission_plan` reads one.  A vehicle's ``takeoff_s`` in the file is the one flown
  (editing it re-times the flight); the duplicated top-level ``separation_m`` and ``speed_mps``
  must agree with the mission's.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from kernel.files import InputError
from planner.missions.mission import Mission
from planner.missions.mission import from_dict as mission_from_dict
from planner.missions.mission import to_dict as mission_to_dict
from planner.missions.schedule import DEFAULT_ACCEL_MPS2, DEFAULT_LATERAL_ACCEL_MPS2
from planner.paths.plan import BSplinePlan

__all__ = ["MissionPlan", "load_mission_plan", "vehicle_qgc_plan", "KIND", "SCHEMA_VERSION"]

KIND = "mission-plan"
SCHEMA_VERSION = 1

_PLAN_FIELDS = (
    "mission",
    "vehicles",
    "speed_mps",
    "accel_mps2",
    "lateral_accel_mps2",
    "separation_m",
    "objective",
    "total_length_m",
    "longest_m",
    "deconfliction",
    "seed",
    "wall_time_s",
    "cost_matrix_m",
    "leg_planned",
)
_VEHICLE_FIELDS = ("route", "path", "legs", "takeoff_s", "length_m", "feasible")
#: written from the plan's own fields (the rest of a file's keys are kept as ``stats``)
_DERIVED = set(_PLAN_FIELDS) | {"schema_version", "kind", "feasible"}


@dataclass
class MissionPlan:
    """A planned mission (see the module text); ``to_dict()`` is ``mission.json``."""

    mission: Mission
    routes: list  # per vehicle: target indices (0-based) in visiting order
    vehicle_legs: list  # per vehicle: leg plans (BSplinePlan) in flying order
    curves: list  # per vehicle: the joined route plan (BSplinePlan)
    schedule: dict  # the deconfliction record (planner.missions.schedule.Schedule.to_dict)
    seed: int
    wall_time_s: float
    cost_matrix_m: np.ndarray
    planned: np.ndarray  # bool (K+1, K+1): leg planned (exact cost)
    stats: dict = field(default_factory=dict)
    accel_mps2: float = DEFAULT_ACCEL_MPS2
    lateral_accel_mps2: float = DEFAULT_LATERAL_ACCEL_MPS2

    @property
    def lengths_m(self) -> list[float]:
        return [float(c.length_m) for c in self.curves]

    @property
    def feasible(self) -> bool:
        return all(bool(c.feasible) for c in self.curves)

    @property
    def takeoff_s(self) -> list[float]:
        return [float(t) for t in self.schedule["takeoff_s"]]

    @property
    def n_vehicles(self) -> int:
        return len(self.routes)

    def to_dict(self) -> dict:
        m = self.mission
        lengths = self.lengths_m
        return {
            "schema_version": SCHEMA_VERSION,
            "kind": KIND,
            "mission": mission_to_dict(m, embed_world=True),
            "objective": m.objective,
            "seed": self.seed,
            "wall_time_s": self.wall_time_s,
            "feasible": self.feasible,
            "total_length_m": float(sum(lengths)),
            "longest_m": float(max(lengths)),
            "separation_m": float(m.separation_m),
            "speed_mps": float(m.speed_mps),
            "accel_mps2": float(self.accel_mps2),
            "lateral_accel_mps2": float(self.lateral_accel_mps2),
            "deconfliction": self.schedule,
            "vehicles": [self._vehicle_dict(v) for v in range(self.n_vehicles)],
            "cost_matrix_m": np.asarray(self.cost_matrix_m).tolist(),
            "leg_planned": np.asarray(self.planned).astype(bool).tolist(),
            **self.stats,
        }

    def _vehicle_dict(self, v: int) -> dict:
        route, curve = self.routes[v], self.curves[v]
        return {
            "vehicle": v,
            "route": [int(t) for t in route],
            "route_names": [self.mission.targets[t].name for t in route],
            "length_m": float(curve.length_m),
            "feasible": bool(curve.feasible),
            "min_clearance_m": float(curve.min_clearance_m),
            "takeoff_s": float(self.schedule["takeoff_s"][v]),
            "duration_s": float(self.schedule["duration_s"][v]),
            "path": curve.to_dict(),
            "legs": [leg.to_dict() for leg in self.vehicle_legs[v]],
        }

    @classmethod
    def from_dict(cls, d, source: str = "mission.json") -> MissionPlan:
        """Check a ``mission.json`` object and build the plan (InputError naming the file and
        the field); a :class:`MissionPlan` is returned as it is."""
        if isinstance(d, MissionPlan):
            return d
        _check_head(d, source)
        mission = mission_from_dict(d["mission"], source=f"{source}: mission")
        for key, value in (("separation_m", mission.separation_m), ("speed_mps", mission.speed_mps)):
            if d[key] != value:
                raise InputError(f"{source}: {key}: {d[key]!r} differs from mission.{key} = {value!r}")
        if not isinstance(d["vehicles"], list) or len(d["vehicles"]) != mission.vehicles:
            raise InputError(f"{source}: vehicles: must be a list of {mission.vehicles} vehicles")
        vehicles = [_read_vehicle(veh, v, mission, source) for v, veh in enumerate(d["vehicles"])]
        schedule = d["deconfliction"]
        if not isinstance(schedule, dict) or "duration_s" not in schedule:
            raise InputError(f"{source}: deconfliction: must be an object with duration_s")
        schedule = dict(schedule, takeoff_s=[t for _, _, _, t in vehicles])
        return cls(
            mission=mission,
            routes=[r for r, _, _, _ in vehicles],
            vehicle_legs=[legs for _, legs, _, _ in vehicles],
            curves=[c for _, _, c, _ in vehicles],
            schedule=schedule,
            seed=d["seed"],
            wall_time_s=d["wall_time_s"],
            cost_matrix_m=np.asarray(d["cost_matrix_m"], float),
            planned=np.asarray(d["leg_planned"], bool),
            stats={k: v for k, v in d.items() if k not in _DERIVED},
            accel_mps2=_positive(d["accel_mps2"], f"{source}: accel_mps2"),
            lateral_accel_mps2=_positive(d["lateral_accel_mps2"], f"{source}: lateral_accel_mps2"),
        )


def _check_head(d, source: str) -> None:
    if not isinstance(d, dict) or d.get("kind") != KIND:
        raise InputError(f"{source}: kind: must be {KIND!r} (a mission.json of ibso mission plan)")
    if d.get("schema_version") != SCHEMA_VERSION:
        raise InputError(
            f"{source}: schema_version: must be {SCHEMA_VERSION}, got {d.get('schema_version')!r}"
        )
    for key in _PLAN_FIELDS:
        if key not in d:
            raise InputError(f"{source}: {key}: missing")


def _positive(x, source: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not np.isfinite(x) or x <= 0:
        raise InputError(f"{source}: must be a positive number, got {x!r}")
    return float(x)


def _read_vehicle(veh, v: int, mission: Mission, source: str) -> tuple:
    """``(route, legs, path, takeoff_s)`` of ``vehicles[v]``, checked."""
    where = f"{source}: vehicles[{v}]"
    for key in _VEHICLE_FIELDS:
        if not isinstance(veh, dict) or key not in veh:
            raise InputError(f"{where}.{key}: missing")
    route = veh["route"]
    bad = [
        t for t in route if isinstance(t, bool) or not isinstance(t, int) or not 0 <= t < mission.n_targets
    ]
    if not isinstance(route, list) or bad:
        raise InputError(
            f"{where}.route: target indices must be integers in 0..{mission.n_targets - 1}"
            + (f", got {bad[0]!r}" if bad else "")
        )
    path = _as_plan(veh["path"], f"{where}.path")
    if not isinstance(veh["legs"], list):
        raise InputError(f"{where}.legs: must be a list of leg plans")
    legs = [_as_plan(leg, f"{where}.legs[{k}]") for k, leg in enumerate(veh["legs"])]
    takeoff = veh["takeoff_s"]
    if isinstance(takeoff, bool) or not isinstance(takeoff, (int, float)) or not takeoff >= 0:
        raise InputError(f"{where}.takeoff_s: must be a number >= 0, got {takeoff!r}")
    return list(route), legs, path, float(takeoff)


def _as_plan(p, source: str) -> BSplinePlan:
    plan = p if isinstance(p, BSplinePlan) else BSplinePlan.from_dict(p, source)
    assert isinstance(plan, BSplinePlan)  # from_dict checked the kind
    return plan


def load_mission_plan(path) -> MissionPlan:
    """Read and check ``mission.json`` (InputError naming the file and the field)."""
    from kernel.files import read_json

    return MissionPlan.from_dict(read_json(path, "mission plan"), source=str(path))


def vehicle_qgc_plan(
    legs: list, spacing_m: float = 25.0, origin=None, cruise_speed_mps: float = 10.0
) -> dict:
    """A QGroundControl ``.plan`` of one vehicle from its leg plans in flying order: the
    waypoints of each leg in turn (every target is a waypoint), written by
    :func:`planner.paths.exports.to_qgc_plan` leg by leg."""
    from planner.paths.exports import DEFAULT_ORIGIN, to_qgc_plan

    origin = DEFAULT_ORIGIN if origin is None else origin
    parts = [to_qgc_plan(leg, spacing_m, origin, cruise_speed_mps=cruise_speed_mps) for leg in legs]
    items = [
        item for i, q in enumerate(parts) for item in q["mission"]["items"][1 if i else 0 :]
    ]  # a leg starts where the last ended
    for k, item in enumerate(items):
        item["doJumpId"] = k + 1
    out = parts[0]
    out["mission"]["items"] = items
    return out
