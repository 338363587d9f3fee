"""Fly a planned mission: every vehicle in one PyBullet scene at the same time.

:func:`verify_mission` takes a :class:`planner.missions.planfile.MissionPlan` (what
``plan_mission`` returns, or :func:`planner.missions.planfile.load_mission_plan` reads from a
``mission.json``; a dict is checked into one) and

* **flies the fleet together** (:func:`fly_fleet`): one :class:`sim.scene.Simulation` with the
  world's collision scene; each vehicle (a follower of :mod:`sim.followers`) enters the scene at
  the depot at its take-off time, flies its route curve with the planner's trajectory
  (:func:`planner.missions.schedule.timed_route`, the timing the deconfliction used) and leaves
  the scene ``HOLD_S`` after its arrival; one physics step of 240 Hz moves all airborne vehicles.
  Each vehicle is recorded by a :class:`sim.fly.Recorder`, exactly as ``ibso verify`` records a
  single flight (contacts with the obstacles, clearance probes at 60 Hz, positions);
* **each vehicle** is judged from its own record of that flight by :func:`sim.judge.judge`, the
  judgement of ``ibso verify`` (the plan re-certified, contacts, measured and analytic clearance
  against ``d_s - r`` and the mesh bound, tracking), with the depot as both endpoints;
* **separation**: the smallest centre distance between two airborne vehicles at any step must
  be at least the mission's ``separation_m`` (vehicle-vehicle contact is not an obstacle
  contact; the separation rule excludes it);
* **targets**: every target must be passed within ``target_tolerance_m`` (default 1 m, centre to
  target) by the vehicle whose route holds it, and the routes must hold every target once (the
  speed at each pass is reported: the vehicles do not stop at targets).

Passed when every vehicle passes, every target is reached and the separation holds.
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from sim._pybullet import pb
from sim.followers import make_follower
from sim.scene import Simulation

__all__ = ["FleetLog", "fly_fleet", "verify_mission", "TARGET_TOLERANCE_M"]

log = logging.getLogger(__name__)

TARGET_TOLERANCE_M = 1.0


@dataclass(frozen=True)
class FleetLog:
    """A fleet flight: every vehicle's position at every physics step, and each vehicle's own
    :class:`sim.flightlog.FlightLog` (its airborne steps, as :func:`sim.fly.fly` records them).

    Attributes
    ----------
    t : ndarray, shape (K,)
    position : ndarray, shape (K, M, 3)
        NaN while a vehicle is not airborne (before take-off, after leaving).
    vehicles : list of FlightLog
        Per vehicle, judged by :func:`sim.judge.judge`.
    first_step : list of int
        The global step of each vehicle's take-off.
    wall_time_s, cpu_time_s : float
        Of the whole fleet loop (the vehicles' logs carry the same figures).
    """

    t: np.ndarray
    position: np.ndarray
    vehicles: list
    first_step: list
    wall_time_s: float
    cpu_time_s: float

    def separation(self) -> np.ndarray:
        """Smallest centre distance between two airborne vehicles at each step (inf if < 2)."""
        P = self.position
        M = P.shape[1]
        best = np.full(P.shape[0], np.inf)
        for a in range(M):
            for b in range(a + 1, M):
                d = np.linalg.norm(P[:, a] - P[:, b], axis=1)
                best = np.fmin(best, np.where(np.isnan(d), np.inf, d))
        return best


@dataclass
class _Fleet:
    """What the step loop of :func:`fly_fleet` needs of each vehicle (references and steps)."""

    refs: list  # per vehicle: the sampled trajectory (position, velocity, acceleration)
    probe: list  # per vehicle: probe range (m)
    first: list  # per vehicle: global step of the take-off
    n_own: list  # per vehicle: airborne steps (flight and hold)
    n_steps: int


def _fleet_timing(plan, trajs, dt: float, hold: float) -> _Fleet:
    from sim.fly import default_probe_range

    first = [int(round(t / dt)) for t in plan.takeoff_s]
    n_own = [int(math.ceil((tr.duration_s + hold) / dt)) + 1 for tr in trajs]
    refs = [tr.sample(np.arange(n) * dt) for tr, n in zip(trajs, n_own)]
    n_steps = max(f + n for f, n in zip(first, n_own)) + 1
    probe = [default_probe_range(plan.mission.world, tr.path) for tr in trajs]
    return _Fleet(refs, probe, first, n_own, n_steps)


def fly_fleet(
    plan,
    follower: str = "pointmass",
    radius_m: float | None = None,
    spacing_m: float | None = None,
    hold_s: float | None = None,
    measure_hz: float = 60.0,
) -> FleetLog:
    """Fly every vehicle of a mission plan (a :class:`planner.missions.planfile.MissionPlan`)
    in one scene of its world (see the module text).

    Each airborne vehicle is recorded by a :class:`sim.fly.Recorder` (contacts, clearance
    probes at ``measure_hz``, positions) exactly as :func:`sim.fly.fly` records one vehicle;
    one physics step moves them all.
    """
    from planner.missions.schedule import HOLD_S, timed_route
    from sim.fly import flight_log, resolve_follower

    world = plan.mission.world
    follower, r = resolve_follower(world, follower, radius_m)
    speed = float(plan.mission.speed_mps)
    trajs = [timed_route(c, speed, plan.accel_mps2, plan.lateral_accel_mps2) for c in plan.curves]
    with Simulation() as sim:
        scene = sim.add_world(world, spacing_m=spacing_m)
        fleet = _fleet_timing(plan, trajs, sim.dt_s, HOLD_S if hold_s is None else float(hold_s))
        every = max(1, int(round(1.0 / (sim.dt_s * measure_hz))))
        wall0, cpu0 = time.perf_counter(), time.process_time()
        pos, done = _step_fleet(sim, scene, fleet, follower, r, every)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        logs = [
            flight_log(
                sim,
                scene,
                world,
                "path3d",
                follower,
                speed,
                r,
                fleet.refs[v].position,
                done[v],
                fleet.probe[v],
                trajs[v].path.length_m,
                wall,
                cpu,
            )
            for v in range(len(trajs))
        ]
    return FleetLog(np.arange(fleet.n_steps) * sim.dt_s, pos, logs, fleet.first, wall, cpu)


def _step_fleet(sim, scene, fleet: _Fleet, follower: str, r: float, every: int) -> tuple:
    """The step loop: each vehicle enters at its take-off step, is recorded while airborne and
    leaves the scene after its hold; returns positions ``(n_steps, M, 3)`` (NaN on the ground)
    and each vehicle's record."""
    from sim.fly import Recorder

    M, dt = len(fleet.refs), sim.dt_s
    vehicles = [make_follower(follower, r) for _ in range(M)]
    rec: list = [None] * M
    done: list = [None] * M
    pos = np.full((fleet.n_steps, M, 3), np.nan)
    active: list[int] = []
    for k in range(fleet.n_steps):
        for v in range(M):
            ref = fleet.refs[v]
            if k == fleet.first[v]:
                vehicles[v].spawn(sim, ref.position[0])
                rec[v] = Recorder(
                    sim,
                    vehicles[v],
                    scene.obstacle_bodies,
                    (ref.position, ref.velocity, ref.acceleration),
                    every,
                    max(fleet.probe[v] - r, 1e-3),
                )
                active.append(v)
            elif v in active and k == fleet.first[v] + fleet.n_own[v]:  # landed: leaves the scene
                done[v] = rec[v].finish()
                pb.removeBody(vehicles[v].body, physicsClientId=sim.cid)
                active.remove(v)
        for v in active:
            rec[v].step(k - fleet.first[v])
            pos[k, v] = rec[v].rec.positions[k - fleet.first[v]]
        sim.step()
        for v in active:
            vehicles[v]._t += dt  # the follower's clock (Follower.advance steps the scene)
    return pos, done


def _targets_reached(plan, flog: FleetLog, tolerance_m: float) -> list[dict]:
    targets = plan.mission.targets
    out = []
    for v, route in enumerate(plan.routes):
        P = flog.position[:, v]
        ok = ~np.isnan(P[:, 0])
        Q, T = P[ok], flog.t[ok]
        for t in route:
            d = np.linalg.norm(Q - np.asarray(targets[t].position, float), axis=1)
            i = int(np.argmin(d))
            a, b = max(i - 1, 0), min(i + 1, len(Q) - 1)
            speed = float(np.linalg.norm(Q[b] - Q[a]) / max(T[b] - T[a], 1e-12))
            out.append(
                {
                    "target": int(t),
                    "name": targets[t].name,
                    "vehicle": v,
                    "distance_m": float(d[i]),
                    "t": float(T[i]),
                    "speed_mps": speed,
                    "reached": bool(d[i] <= tolerance_m),
                }
            )
    return sorted(out, key=lambda e: e["target"])


def verify_mission(
    plan,
    follower: str = "pointmass",
    spacing_m: float | None = None,
    target_tolerance_m: float = TARGET_TOLERANCE_M,
    radius_m: float | None = None,
    source: str = "mission.json",
    judge_vehicles: bool = True,
):
    """Fly and judge a mission plan; returns ``(report dict, FleetLog, vehicle reports)``.

    ``plan`` is a :class:`planner.missions.planfile.MissionPlan` (a ``mission.json`` dict is
    checked into one by :meth:`MissionPlan.from_dict`, errors naming ``source``; the loader is
    :func:`planner.missions.planfile.load_mission_plan`).  ``judge_vehicles=False`` skips the
    per-vehicle ``ibso verify`` judgement (the fleet rules only: separation and targets); such
    a report never passes.
    """
    from planner.missions.planfile import MissionPlan
    from sim.judge import judge

    plan = MissionPlan.from_dict(plan, source)
    mission = plan.mission
    t0 = time.perf_counter()
    flog = fly_fleet(plan, follower, radius_m, spacing_m)
    targets = _targets_reached(plan, flog, target_tolerance_m)
    depot = (mission.depot, mission.depot)
    reports = (
        [judge(mission.world, c, lg, endpoints=depot) for c, lg in zip(plan.curves, flog.vehicles)]
        if judge_vehicles
        else []
    )
    sep = flog.separation()
    closest = (int(np.argmin(sep)), float(sep.min()))  # step and distance of the closest approach
    reasons = _fleet_reasons(plan, flog, closest, targets, reports, judge_vehicles, target_tolerance_m)
    report = _report(plan, flog, closest, targets, reports, reasons, follower, target_tolerance_m)
    report["wall_time_s"] = time.perf_counter() - t0
    log.info("mission verify: %s: %s", "PASS" if report["passed"] else "FAIL", report["reason"])
    return report, flog, reports


def _fleet_reasons(plan, flog, closest, targets, reports, judged: bool, tolerance_m: float) -> list[str]:
    """Why the mission fails (empty when it passes)."""
    K = plan.mission.n_targets
    reasons = [f"vehicle {v}: {rep.reason}" for v, rep in enumerate(reports) if not rep.passed]
    if not judged:
        reasons.append("the vehicles were not judged one by one (judge_vehicles=False)")
    missed = [e["name"] for e in targets if not e["reached"]]
    if missed:
        reasons.append(f"targets not reached within {tolerance_m:g} m: {', '.join(missed)}")
    visited = sorted(e["target"] for e in targets)
    if visited != list(range(K)):
        reasons.append(f"the routes visit targets {visited}, not each of 0..{K - 1} once")
    (k, min_sep), sep_m = closest, plan.mission.separation_m
    if not min_sep >= sep_m:
        near = [v for v in range(flog.position.shape[1]) if not np.isnan(flog.position[k, v, 0])]
        reasons.append(
            f"separation {min_sep:.3f} m < {sep_m:g} m at t = {flog.t[k]:.2f} s (airborne vehicles {near})"
        )
    return reasons


def _report(plan, flog, closest, targets, reports, reasons, follower: str, tolerance_m: float) -> dict:
    K, sep_m = plan.mission.n_targets, float(plan.mission.separation_m)
    k, min_sep = closest
    reason = (
        "; ".join(reasons)
        if reasons
        else (
            f"{len(reports)} vehicles pass; {K} targets reached within {tolerance_m:g} m; "
            f"separation {min_sep:.2f} m >= {sep_m:g} m"
        )
    )
    fleet_s = float(flog.t[-1])
    speeds = [e["speed_mps"] for e in targets]
    return {
        "passed": not reasons,
        "reason": reason,
        "follower": follower,
        "vehicles": [r.to_dict() for r in reports],
        "targets_reached": targets,
        "n_targets": K,
        "n_reached": int(sum(e["reached"] for e in targets)),
        "target_pass_speed_min_mps": min(speeds),
        "target_pass_speed_median_mps": float(np.median(speeds)),
        "target_tolerance_m": float(tolerance_m),
        "min_separation_m": min_sep,
        "separation_m": sep_m,
        "min_separation_t": float(flog.t[k]) if math.isfinite(min_sep) else None,
        "fleet_duration_s": fleet_s,
        "fleet_wall_time_s": flog.wall_time_s,
        "fleet_cpu_time_s": flog.cpu_time_s,
        "fleet_real_time_factor": fleet_s / flog.wall_time_s if flog.wall_time_s else None,
    }
