"""Plan a mission: leg costs, routes (MTSP), one smooth certified curve per vehicle, take-off times.

Steps of :func:`plan_mission` (``K`` targets, node 0 the depot, node ``i`` target ``i - 1``):

1. **Lower bound.**  ``D[i, j]`` = straight-line distance: no leg is shorter.  The MTSP over
   ``D`` (same solver, same budget) is the straight-line lower bound of the min-sum mission
   (up to the heuristic solver's own gap), reported as ``lower_bound_total_m``.
2. **Lazy leg costs.**  The cost matrix starts at ``D``; a leg is *planned* (straight when the
   segment is certified clear, else the 3D planner) only when it can be in a good tour: the first
   batch is every edge of the tour over ``D`` plus each node's ``neighbours`` nearest edges
   (every edge when ``K <= all_legs_max_k``); then the tour is solved again over the current
   costs (planned legs exact, the others still at their lower bound) and every unplanned edge it
   uses is planned, until the tour uses planned legs only.  Each pass plans at least one new leg,
   so this ends; batches run in parallel with ``jobs``.  An uncertifiable leg costs
   ``INFEASIBLE_FACTOR`` times the largest straight distance, so tours avoid it where they can.
3. **Routes** from the last tour.
4. **Smooth routes.**  Each leg of a route is planned again with its end tangents pinned to the
   pass-through tangents at its targets (:func:`planner.missions.routes.target_tangents`),
   warm-started from the free leg; a leg that does not certify is retried with another seed, twice
   the budget and a shorter lead.  The legs are joined into one curve per vehicle
   (:func:`planner.missions.routes.join_legs`).
5. **Deconfliction** by take-off delays (:mod:`planner.missions.schedule`).
"""

from __future__ import annotations

import dataclasses
import logging
import time
from dataclasses import dataclass, field

import numpy as np

from planner.missions.legs import DEFAULT_LEG_EVALS, reverse_leg, run_tasks, shared_field
from planner.missions.mission import Mission
from planner.missions.mission import to_dict as mission_to_dict
from planner.missions.routes import join_legs, route_edges, solve_routes, target_tangents
from planner.missions.schedule import DEFAULT_ACCEL_MPS2, DEFAULT_LATERAL_ACCEL_MPS2, deconflict, timed_route
from planner.paths.plan import BSplinePlan

__all__ = ["plan_mission", "MissionPlan", "leg_seed", "INFEASIBLE_FACTOR"]

log = logging.getLogger(__name__)

INFEASIBLE_FACTOR = 10.0
KIND = "mission-plan"
SCHEMA_VERSION = 1


def leg_seed(seed: int, i: int, j: int, attempt: int = 0) -> int:
    """The seed of leg ``(i, j)``: independent of the order and the process it runs in."""
    return int(np.random.SeedSequence([int(seed), int(i), int(j), int(attempt)]).generate_state(1)[0])


@dataclass
class MissionPlan:
    """The planned mission: ``to_dict()`` is ``mission.json``."""

    mission: Mission
    routes: list  # per vehicle: target indices (0-based) in visiting order
    vehicle_legs: list  # per vehicle: leg plan dicts in flying order
    curves: list  # per vehicle: the joined route plan dict
    schedule: dict
    seed: int
    wall_time_s: float
    cost_matrix_m: np.ndarray
    planned: np.ndarray  # bool (K+1, K+1): leg planned (exact cost)
    stats: dict = field(default_factory=dict)

    @property
    def lengths_m(self) -> list[float]:
        return [float(c.length_m) for c in self.curves]

    @property
    def feasible(self) -> bool:
        return all(bool(c.feasible) for c in self.curves)

    def to_dict(self) -> dict:
        m = self.mission
        vehicles = []
        for v, (route, legs, curve) in enumerate(zip(self.routes, self.vehicle_legs, self.curves)):
            vehicles.append(
                {
                    "vehicle": v,
                    "route": [int(t) for t in route],
                    "route_names": [m.targets[t].name for t in route],
                    "length_m": float(curve.length_m),
                    "feasible": bool(curve.feasible),
                    "min_clearance_m": float(curve.min_clearance_m),
                    "takeoff_s": float(self.schedule["takeoff_s"][v]),
                    "duration_s": float(self.schedule["duration_s"][v]),
                    "path": curve.to_dict(),
                    "legs": [leg.to_dict() for leg in legs],
                }
            )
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
            "accel_mps2": DEFAULT_ACCEL_MPS2,
            "lateral_accel_mps2": DEFAULT_LATERAL_ACCEL_MPS2,
            "deconfliction": self.schedule,
            "vehicles": vehicles,
            "cost_matrix_m": np.asarray(self.cost_matrix_m).tolist(),
            "leg_planned": np.asarray(self.planned).astype(bool).tolist(),
            **self.stats,
        }


def _objective_value(routes, C, objective) -> float:
    lens = [sum(C[a, b] for a, b in zip([0] + r, r + [0])) for r in routes]
    return float(sum(lens) if objective == "minsum" else max(lens))


def _knn_edges(D: np.ndarray, k: int) -> set:
    out = set()
    for i in range(len(D)):
        for j in np.argsort(D[i])[1 : k + 1]:
            out.add((min(i, int(j)), max(i, int(j))))
    return out


def plan_mission(
    mission: Mission,
    seed: int = 0,
    jobs: int = 1,
    leg_evals: int = DEFAULT_LEG_EVALS,
    tour_evals: int | None = None,
    neighbours: int = 3,
    all_legs_max_k: int = 6,
    optimizer: str = "ibso",
    max_passes: int = 50,
    scheduler: str | None = None,
) -> MissionPlan:
    """Plan ``mission`` (see the module text); the same seed gives the same plan for any
    ``jobs`` (worker processes) or Dask ``scheduler`` address."""
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    P = mission.points()
    N = len(P)
    world = mission.world
    D = np.linalg.norm(P[:, None] - P[None], axis=2)
    C = D.copy()
    planned = np.eye(N, dtype=bool)
    free: dict[tuple[int, int], BSplinePlan] = {}
    m, objective = mission.vehicles, mission.objective
    lower_routes = solve_routes(D, m, objective, seed, tour_evals)
    t_field = time.perf_counter()
    shared_field(world)  # once, before any worker forks (they inherit it)
    field_s = time.perf_counter() - t_field
    penalty = INFEASIBLE_FACTOR * float(D.max())

    def plan_batch(edges) -> int:
        todo = sorted(e for e in set(edges) if not planned[e])
        tasks = [
            dict(world=world, a=P[i], b=P[j], evals=leg_evals, seed=leg_seed(seed, i, j), optimizer=optimizer)
            for i, j in todo
        ]
        for (i, j), plan in zip(todo, run_tasks(tasks, jobs, scheduler)):
            free[(i, j)] = plan
            C[i, j] = C[j, i] = plan.length_m if plan.feasible else penalty + plan.length_m
            planned[i, j] = planned[j, i] = True
        return len(todo)

    if mission.n_targets <= all_legs_max_k:
        first = {(i, j) for i in range(N) for j in range(i + 1, N)}
    else:
        first = set(route_edges(lower_routes)) | _knn_edges(D, neighbours)
    n_planned = plan_batch(first)
    passes = 1
    routes = solve_routes(C, m, objective, seed, tour_evals)
    while passes < max_passes:
        need = [e for e in route_edges(routes) if not planned[e]]
        if not need:
            break
        n_planned += plan_batch(need)
        passes += 1
        routes = solve_routes(C, m, objective, seed, tour_evals)
    leg_time = time.perf_counter() - t0
    log.info(
        "mission: %d of %d legs planned in %d passes (%.1f s)", n_planned, N * (N - 1) // 2, passes, leg_time
    )

    def leg(a: int, b: int) -> BSplinePlan:
        return free[(a, b)] if a < b else reverse_leg(free[(b, a)])

    vehicle_legs = _smooth_routes(mission, routes, leg, seed, (jobs, scheduler), leg_evals, optimizer)
    depot_world = dataclasses.replace(world, start=mission.depot, goal=mission.depot)
    curves = [join_legs(legs, depot_world) for legs in vehicle_legs]
    trajs = [timed_route(c, mission.speed_mps) for c in curves]
    sched = deconflict(trajs, mission.separation_m, mission.speed_mps)
    straight = sum(1 for p in free.values() if p.optimizer == "straight")
    lb_value = _objective_value(lower_routes, D, "minsum")
    lb_longest = _objective_value(lower_routes, D, "minmax")
    stats = {
        "lower_bound_total_m": lb_value,
        "lower_bound_longest_m": lb_longest,
        "lower_bound_routes": [[int(t) - 1 for t in r] for r in lower_routes],
        "legs_total": N * (N - 1) // 2,
        "legs_planned": n_planned,
        "legs_straight": straight,
        "lazy_passes": passes,
        "tour_cost_total_m": _objective_value(routes, C, "minsum"),
        "tour_cost_longest_m": _objective_value(routes, C, "minmax"),
        "leg_evals": leg_evals,
        "optimizer": optimizer,
        "jobs": jobs,
        "leg_cost_time_s": leg_time,
        "field_build_s": field_s,
        "cpu_time_s_main": time.process_time() - cpu0,
    }
    wall = time.perf_counter() - t0
    return MissionPlan(
        mission=mission,
        routes=[[int(t) - 1 for t in r] for r in routes],
        vehicle_legs=vehicle_legs,
        curves=curves,
        schedule=sched.to_dict(),
        seed=int(seed),
        wall_time_s=wall,
        cost_matrix_m=C,
        planned=planned,
        stats=stats,
    )


def _smooth_routes(mission, routes, leg, seed, jobs: tuple, leg_evals, optimizer):
    """Every leg of every route again, with pinned pass-through tangents (retries included)."""
    P = mission.points()
    world = mission.world
    jobs_list, where = [], []
    for v, r in enumerate(routes):
        nodes = [0] + list(r) + [0]
        tang = target_tangents(nodes, leg)
        for k, (a, b) in enumerate(zip(nodes[:-1], nodes[1:])):
            warm = leg(a, b).control_points[1:-1]
            jobs_list.append(
                dict(
                    world=world,
                    a=P[a],
                    b=P[b],
                    evals=leg_evals,
                    seed=leg_seed(seed, a, b, 1),
                    optimizer=optimizer,
                    tangent_start=tang.get(a),
                    tangent_goal=tang.get(b),
                    warm=warm if len(warm) == 3 else None,
                )
            )
            where.append((v, k))
    plans = run_tasks(jobs_list, *jobs)
    for attempt in (2, 3):
        bad = [i for i, p in enumerate(plans) if not p.feasible]
        if not bad:
            break
        retry = []
        for i in bad:
            kw = dict(jobs_list[i])
            kw.update(
                seed=leg_seed(seed, *where[i], attempt),
                evals=2 * leg_evals,
                lead_m=0.3 * float(mission.world.safe_distance_m) / attempt,
            )
            retry.append(kw)
        for i, p in zip(bad, run_tasks(retry, *jobs)):
            if p.feasible:
                plans[i] = p
    vehicle_legs: list[list[BSplinePlan]] = [[] for _ in routes]
    for (v, _), p in zip(where, plans):
        vehicle_legs[v].append(p)
    return vehicle_legs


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
)
_VEHICLE_FIELDS = ("route", "path", "legs", "takeoff_s", "length_m", "feasible")


def check_mission_plan(d, source: str = "mission.json") -> dict:
    """Check a ``mission.json`` object (InputError naming the file and the field) and return it
    with every vehicle's ``path`` and ``legs`` as :class:`BSplinePlan` objects (plans already
    given as objects are kept)."""
    from kernel.files import InputError
    from planner.missions.mission import from_dict as mission_from_dict

    if not isinstance(d, dict) or d.get("kind") != KIND:
        raise InputError(f"{source}: kind: must be {KIND!r} (a mission.json of ibso mission plan)")
    if d.get("schema_version") != SCHEMA_VERSION:
        raise InputError(
            f"{source}: schema_version: must be {SCHEMA_VERSION}, got {d.get('schema_version')!r}"
        )
    for key in _PLAN_FIELDS:
        if key not in d:
            raise InputError(f"{source}: {key}: missing")
    mission = mission_from_dict(d["mission"], source=f"{source}: mission")
    if not isinstance(d["vehicles"], list) or len(d["vehicles"]) != mission.vehicles:
        raise InputError(f"{source}: vehicles: must be a list of {mission.vehicles} vehicles")
    out = dict(d, vehicles=[])
    for v, veh in enumerate(d["vehicles"]):
        for key in _VEHICLE_FIELDS:
            if not isinstance(veh, dict) or key not in veh:
                raise InputError(f"{source}: vehicles[{v}].{key}: missing")
        bad = [
            t
            for t in veh["route"]
            if isinstance(t, bool) or not isinstance(t, int) or not 0 <= t < mission.n_targets
        ]
        if bad:
            raise InputError(
                f"{source}: vehicles[{v}].route: target indices must be integers in "
                f"0..{mission.n_targets - 1}, got {bad[0]!r}"
            )
        where = f"{source}: vehicles[{v}]"
        path = _as_plan(veh["path"], f"{where}.path")
        legs = [_as_plan(leg, f"{where}.legs[{k}]") for k, leg in enumerate(veh["legs"])]
        out["vehicles"].append(dict(veh, path=path, legs=legs))
    return out


def _as_plan(p, source: str) -> BSplinePlan:
    plan = p if isinstance(p, BSplinePlan) else BSplinePlan.from_dict(p, source)
    assert isinstance(plan, BSplinePlan)  # from_dict checked the kind
    return plan


def load_mission_plan(path) -> dict:
    """Read and check ``mission.json`` (InputError naming the file and the field)."""
    from kernel.files import read_json

    return check_mission_plan(read_json(path, "mission plan"), source=str(path))


def vehicle_qgc_plan(
    vehicle: dict, spacing_m: float = 25.0, origin=None, cruise_speed_mps: float = 10.0
) -> dict:
    """A QGroundControl ``.plan`` of one vehicle (a ``vehicles`` entry with plan objects): the
    waypoints of each leg in turn (every target is a waypoint), written by
    :func:`planner.paths.exports.to_qgc_plan` leg by leg."""
    from planner.paths.exports import DEFAULT_ORIGIN, to_qgc_plan

    origin = DEFAULT_ORIGIN if origin is None else origin
    parts = [
        to_qgc_plan(leg, spacing_m, origin, cruise_speed_mps=cruise_speed_mps) for leg in vehicle["legs"]
    ]
    items = [
        item for i, q in enumerate(parts) for item in q["mission"]["items"][1 if i else 0 :]
    ]  # a leg starts where the last ended
    for k, item in enumerate(items):
        item["doJumpId"] = k + 1
    out = parts[0]
    out["mission"]["items"] = items
    return out
