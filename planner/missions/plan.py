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
   With ``polish`` a planned leg is the search followed by the 3D planner's ``polish`` stage;
   every leg uses the world's one clearance field, built before the leg workers fork
   (:func:`worlds.field.field_for` keys its cache on the geometry alone).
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
from dataclasses import dataclass

import numpy as np

from planner.missions.legs import DEFAULT_LEG_EVALS, reverse_leg, run_tasks
from planner.missions.mission import Mission
from planner.missions.planfile import MissionPlan
from planner.missions.routes import join_legs, route_edges, solve_routes, target_tangents
from planner.missions.schedule import Schedule, deconflict, timed_route
from planner.paths.plan import BSplinePlan
from worlds.field import field_for

__all__ = ["plan_mission", "MissionPlan", "leg_seed", "INFEASIBLE_FACTOR"]

log = logging.getLogger(__name__)

INFEASIBLE_FACTOR = 10.0
#: free legs polished after the search (see plan_mission); off: on the tune set it shortened
#: missions by 0.0-0.1 % (median) for 30-60 % more CPU, less than a larger search budget
DEFAULT_POLISH = False
#: evaluations per pinned leg of the smooth routes (step 4; there are only K + m of them), as
#: a multiple of the evaluations per free leg
SMOOTH_FACTOR = 1


def leg_seed(seed: int, i: int, j: int, attempt: int = 0) -> int:
    """The seed of leg ``(i, j)``: independent of the order and the process it runs in."""
    return int(np.random.SeedSequence([int(seed), int(i), int(j), int(attempt)]).generate_state(1)[0])


def _objective_value(routes, C, objective) -> float:
    lens = [sum(C[a, b] for a, b in zip([0] + r, r + [0])) for r in routes]
    return float(sum(lens) if objective == "minsum" else max(lens))


def _knn_edges(D: np.ndarray, k: int) -> set:
    out = set()
    for i in range(len(D)):
        for j in np.argsort(D[i])[1 : k + 1]:
            out.add((min(i, int(j)), max(i, int(j))))
    return out


@dataclass
class LegCosts:
    """The cost phase (step 2): leg costs, which are planned, the free legs, the last routes."""

    D: np.ndarray  # (N, N) m: straight-line distances (the lower bound of every leg)
    C: np.ndarray  # (N, N) m: planned legs exact, the others their straight-line bound
    planned: np.ndarray  # bool (N, N)
    free: dict  # (i, j), i < j -> the free leg plan i -> j
    routes: list  # the last tour over C (nodes 1..K per vehicle)
    lower_routes: list  # the tour over the straight-line distances
    n_planned: int
    passes: int

    def leg(self, a: int, b: int) -> BSplinePlan:
        """The free leg from node ``a`` to node ``b``."""
        return self.free[(a, b)] if a < b else reverse_leg(self.free[(b, a)])


def lazy_leg_costs(
    mission: Mission,
    seed: int,
    runner: tuple,
    leg_evals: int,
    tour_evals: int | None,
    neighbours: int,
    all_legs_max_k: int,
    optimizer: str,
    max_passes: int,
    polish: bool,
) -> LegCosts:
    """Plan the legs that can be in a good tour (see the module text); ``runner`` is
    ``(jobs, scheduler)`` of :func:`planner.missions.legs.run_tasks`."""
    P = mission.points()
    N = len(P)
    D = np.linalg.norm(P[:, None] - P[None], axis=2)
    m, objective = mission.vehicles, mission.objective
    lower_routes = solve_routes(D, m, objective, seed, tour_evals)
    costs = LegCosts(D, D.copy(), np.eye(N, dtype=bool), {}, [], lower_routes, 0, 0)
    penalty = INFEASIBLE_FACTOR * float(D.max())

    def plan_batch(edges) -> None:
        todo = sorted(e for e in set(edges) if not costs.planned[e])
        tasks = [
            dict(
                world=mission.world,
                a=P[i],
                b=P[j],
                evals=leg_evals,
                seed=leg_seed(seed, i, j),
                optimizer=optimizer,
                polish=polish,
            )
            for i, j in todo
        ]
        for (i, j), plan in zip(todo, run_tasks(tasks, *runner)):
            costs.free[(i, j)] = plan
            costs.C[i, j] = costs.C[j, i] = plan.length_m if plan.feasible else penalty + plan.length_m
            costs.planned[i, j] = costs.planned[j, i] = True
        costs.n_planned += len(todo)
        costs.passes += 1
        costs.routes = solve_routes(costs.C, m, objective, seed, tour_evals)

    if mission.n_targets <= all_legs_max_k:
        plan_batch((i, j) for i in range(N) for j in range(i + 1, N))
    else:
        plan_batch(set(route_edges(lower_routes)) | _knn_edges(D, neighbours))
    while costs.passes < max_passes:
        need = [e for e in route_edges(costs.routes) if not costs.planned[e]]
        if not need:
            break
        plan_batch(need)
    return costs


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
    polish: bool = DEFAULT_POLISH,
    smooth_evals: int | None = None,
) -> MissionPlan:
    """Plan ``mission`` (see the module text); the same seed gives the same plan for any
    ``jobs`` (worker processes) or Dask ``scheduler`` address.  ``polish``: free legs get the
    3D planner's ``polish`` stage after the search (:func:`planner.missions.legs.plan_leg`);
    ``leg_evals`` is the budget of each free leg in step 2, ``smooth_evals`` that of each pinned
    leg in step 4 (default :data:`SMOOTH_FACTOR` times ``leg_evals``)."""
    t0 = time.perf_counter()
    cpu0 = time.process_time()
    field_for(mission.world)  # once, before any worker forks (they inherit it)
    t_field = time.perf_counter()
    runner = (jobs, scheduler)
    costs = lazy_leg_costs(
        mission,
        seed,
        runner,
        leg_evals,
        tour_evals,
        neighbours,
        all_legs_max_k,
        optimizer,
        max_passes,
        polish,
    )
    t_costs = time.perf_counter()
    log.info(
        "mission: %d legs planned in %d passes (%.1f s)", costs.n_planned, costs.passes, t_costs - t_field
    )
    smooth = SMOOTH_FACTOR * int(leg_evals) if smooth_evals is None else int(smooth_evals)
    vehicle_legs = _smooth_routes(mission, costs.routes, costs.leg, seed, runner, smooth, optimizer)
    t_smooth = time.perf_counter()
    curves, sched = _join_and_schedule(mission, vehicle_legs)
    stats = _stats(costs, leg_evals, optimizer, jobs, polish)
    stats["smooth_evals"] = smooth
    stats.update(
        field_build_s=t_field - t0,
        leg_cost_time_s=t_costs - t_field,
        smooth_time_s=t_smooth - t_costs,
        cpu_time_s_main=time.process_time() - cpu0,
    )
    return MissionPlan(
        mission=mission,
        routes=[[int(t) - 1 for t in r] for r in costs.routes],
        vehicle_legs=vehicle_legs,
        curves=curves,
        schedule=sched.to_dict(),
        seed=int(seed),
        wall_time_s=time.perf_counter() - t0,
        cost_matrix_m=costs.C,
        planned=costs.planned,
        stats=stats,
    )


def _join_and_schedule(mission: Mission, vehicle_legs: list) -> tuple[list, Schedule]:
    """One curve per vehicle (its legs joined, step 4) and the take-off times (step 5)."""
    depot_world = dataclasses.replace(mission.world, start=mission.depot, goal=mission.depot)
    curves = [join_legs(legs, depot_world) for legs in vehicle_legs]
    trajs = [timed_route(c, mission.speed_mps) for c in curves]
    return curves, deconflict(trajs, mission.separation_m, mission.speed_mps)


def _stats(costs: LegCosts, leg_evals: int, optimizer: str, jobs: int, polish: bool) -> dict:
    C, D, lower = costs.C, costs.D, costs.lower_routes
    N = len(C)
    return {
        "lower_bound_total_m": _objective_value(lower, D, "minsum"),
        "lower_bound_longest_m": _objective_value(lower, D, "minmax"),
        "lower_bound_routes": [[int(t) - 1 for t in r] for r in lower],
        "legs_total": N * (N - 1) // 2,
        "legs_planned": costs.n_planned,
        "legs_straight": sum(1 for p in costs.free.values() if p.optimizer == "straight"),
        "lazy_passes": costs.passes,
        "tour_cost_total_m": _objective_value(costs.routes, C, "minsum"),
        "tour_cost_longest_m": _objective_value(costs.routes, C, "minmax"),
        "leg_evals": leg_evals,
        "leg_polish": bool(polish),
        "optimizer": optimizer,
        "jobs": jobs,
    }


def _smooth_routes(mission, routes, leg, seed, runner: tuple, leg_evals, optimizer):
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
    plans = run_tasks(jobs_list, *runner)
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
        for i, p in zip(bad, run_tasks(retry, *runner)):
            if p.feasible:
                plans[i] = p
    vehicle_legs: list[list[BSplinePlan]] = [[] for _ in routes]
    for (v, _), p in zip(where, plans):
        vehicle_legs[v].append(p)
    return vehicle_legs
