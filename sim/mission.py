"""Fly a planned mission: every vehicle in one PyBullet scene at the same time.

:func:`verify_mission` takes a ``mission.json`` dict of :mod:`planner.missions.plan` (checked by
:func:`planner.missions.plan.check_mission_plan`, paths as plan objects) and

* **flies the fleet together** (:func:`fly_fleet`): one :class:`sim.scene.Simulation` with the
  world's collision scene; each vehicle (a follower of :mod:`sim.followers`) enters the scene at
  the depot at its take-off time, flies its route curve with the planner's trajectory
  (:func:`planner.missions.schedule.timed_route`, the timing the deconfliction used) and leaves
  the scene ``HOLD_S`` after its arrival; one physics step of 240 Hz moves all airborne vehicles.
  The positions of every vehicle at every step are recorded;
* **separation**: the smallest centre distance between two airborne vehicles at any step must
  be at least the mission's ``separation_m``;
* **targets**: every target must be passed within ``target_tolerance_m`` (default 1 m, centre to
  target) by the vehicle whose route holds it, and the routes must hold every target once (the
  speed at each pass is reported: the vehicles do not stop at targets);
* **each vehicle** gets the judgement of ``ibso verify`` (:func:`sim.verify.verify`: contacts,
  measured and analytic clearance against ``d_s - r`` and the mesh bound) on its route, flown by
  the same follower with the same trajectory.  That flight is separate from the fleet flight:
  the vehicles do not interact unless they touch, which the separation rule excludes, so it is
  the same motion; the fleet flight itself is judged for what needs the fleet (separation and
  target passes).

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
    """Positions of every vehicle at every physics step of a fleet flight.

    Attributes
    ----------
    t : ndarray, shape (K,)
    position : ndarray, shape (K, M, 3)
        NaN while a vehicle is not airborne (before take-off, after leaving).
    reference : ndarray, shape (K, M, 3)
    wall_time_s, cpu_time_s : float
    """

    t: np.ndarray
    position: np.ndarray
    reference: np.ndarray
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


def _trajectories(plan: dict):
    from planner.missions.schedule import timed_route

    speed = float(plan["speed_mps"])
    return [timed_route(v["path"], speed, float(plan["accel_mps2"]),
                        float(plan["lateral_accel_mps2"])) for v in plan["vehicles"]]


def fly_fleet(world, plan: dict, follower: str = "pointmass", radius_m: float | None = None,
              spacing_m: float | None = None, hold_s: float | None = None) -> FleetLog:
    """Fly every vehicle of a mission plan in one scene (see the module text)."""
    from planner.missions.schedule import HOLD_S

    hold = HOLD_S if hold_s is None else float(hold_s)
    trajs = _trajectories(plan)
    takeoff = [float(v["takeoff_s"]) for v in plan["vehicles"]]
    M = len(trajs)
    with Simulation() as sim:
        sim.add_world(world, spacing_m=spacing_m)
        dt = sim.dt_s
        first = [int(round(t0 / dt)) for t0 in takeoff]
        last = [f + int(math.ceil((tr.duration_s + hold) / dt)) for f, tr in zip(first, trajs)]
        n_steps = max(last) + 1
        ref = np.full((n_steps, M, 3), np.nan)
        vel, acc = np.zeros((n_steps, M, 3)), np.zeros((n_steps, M, 3))
        for v, tr in enumerate(trajs):
            s = tr.sample((np.arange(first[v], last[v] + 1) - first[v]) * dt)
            ref[first[v]:last[v] + 1, v] = s.position
            vel[first[v]:last[v] + 1, v] = s.velocity
            acc[first[v]:last[v] + 1, v] = s.acceleration
        r = min(0.5, 0.5 * float(world.safe_distance_m)) if radius_m is None else radius_m
        vehicles = [make_follower(follower, r) for _ in range(M)]
        pos = np.full((n_steps, M, 3), np.nan)
        rp, rv, ra = ref.tolist(), vel.tolist(), acc.tolist()
        active: list[int] = []
        wall0, cpu0 = time.perf_counter(), time.process_time()
        for k in range(n_steps):
            for v in range(M):
                if k == first[v]:
                    vehicles[v].spawn(sim, ref[k, v])
                    active.append(v)
                elif k == last[v]:
                    pb.removeBody(vehicles[v].body, physicsClientId=sim.cid)
                    active.remove(v)
            for v in active:
                st = vehicles[v].state()
                pos[k, v] = st.position
                vehicles[v].apply_control(st, rp[k][v], rv[k][v], ra[k][v])
            sim.step()
            for v in active:
                vehicles[v]._t += dt  # the follower's clock (Follower.advance steps the scene)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    return FleetLog(np.arange(n_steps) * dt, pos, ref, wall, cpu)


def _targets_reached(plan: dict, flog: FleetLog, tolerance_m: float) -> list[dict]:
    targets = plan["mission"]["targets"]
    out = []
    for v, veh in enumerate(plan["vehicles"]):
        P = flog.position[:, v]
        ok = ~np.isnan(P[:, 0])
        Q, T = P[ok], flog.t[ok]
        for t in veh["route"]:
            q = np.asarray(targets[t]["position"], float)
            d = np.linalg.norm(Q - q, axis=1)
            i = int(np.argmin(d))
            a, b = max(i - 1, 0), min(i + 1, len(Q) - 1)
            speed = float(np.linalg.norm(Q[b] - Q[a]) / max(T[b] - T[a], 1e-12))
            out.append({"target": int(t), "name": targets[t]["name"], "vehicle": v,
                        "distance_m": float(d[i]), "t": float(T[i]), "speed_mps": speed,
                        "reached": bool(d[i] <= tolerance_m)})
    return sorted(out, key=lambda e: e["target"])


def verify_mission(plan: dict, follower: str = "pointmass", spacing_m: float | None = None,
                   target_tolerance_m: float = TARGET_TOLERANCE_M, radius_m: float | None = None,
                   source: str = "mission.json", judge_vehicles: bool = True):
    """Fly and judge a mission plan; returns ``(report dict, FleetLog, vehicle reports)``.

    ``judge_vehicles=False`` skips the per-vehicle ``ibso verify`` judgement (the fleet rules
    only: separation and targets); such a report never passes.
    """
    from planner.missions.mission import from_dict as mission_from_dict
    from planner.missions.plan import check_mission_plan
    from sim.verify import verify

    plan = check_mission_plan(plan, source)
    mission = mission_from_dict(plan["mission"], source=f"{source}: mission")
    world = mission.world
    t0 = time.perf_counter()
    flog = fly_fleet(world, plan, follower, radius_m, spacing_m)
    sep = flog.separation()
    k = int(np.argmin(sep))
    min_sep = float(sep[k])
    targets = _targets_reached(plan, flog, target_tolerance_m)
    K = len(plan["mission"]["targets"])
    visited = sorted(e["target"] for e in targets)
    reports = [verify(world, veh["path"], follower, speed_mps=mission.speed_mps,
                      accel_mps2=float(plan["accel_mps2"]),
                      lateral_accel_mps2=float(plan["lateral_accel_mps2"]),
                      vehicle_radius_m=radius_m, spacing_m=spacing_m,
                      endpoints=(mission.depot, mission.depot))
               for veh in plan["vehicles"]] if judge_vehicles else []
    reasons = [f"vehicle {v}: {rep.reason}" for v, rep in enumerate(reports) if not rep.passed]
    if not judge_vehicles:
        reasons.append("the vehicles were not judged one by one (judge_vehicles=False)")
    missed = [e["name"] for e in targets if not e["reached"]]
    if missed:
        reasons.append(f"targets not reached within {target_tolerance_m:g} m: "
                       f"{', '.join(missed)}")
    if visited != list(range(K)):
        reasons.append(f"the routes visit targets {visited}, not each of 0..{K - 1} once")
    if not min_sep >= mission.separation_m:
        near = [v for v in range(flog.position.shape[1]) if not np.isnan(flog.position[k, v, 0])]
        reasons.append(f"separation {min_sep:.3f} m < {mission.separation_m:g} m at t = "
                       f"{flog.t[k]:.2f} s (airborne vehicles {near})")
    passed = not reasons
    reason = "; ".join(reasons) if reasons else (
        f"{len(reports)} vehicles pass; {K} targets reached within {target_tolerance_m:g} m; "
        f"separation {min_sep:.2f} m >= {mission.separation_m:g} m")
    fleet_s = float(flog.t[-1])
    report = {"passed": passed, "reason": reason, "follower": follower,
              "vehicles": [r.to_dict() for r in reports], "targets_reached": targets,
              "n_targets": K, "n_reached": int(sum(e["reached"] for e in targets)),
              "target_pass_speed_min_mps": min(e["speed_mps"] for e in targets),
              "target_pass_speed_median_mps": float(np.median([e["speed_mps"] for e in targets])),
              "target_tolerance_m": float(target_tolerance_m),
              "min_separation_m": min_sep, "separation_m": float(mission.separation_m),
              "min_separation_t": float(flog.t[k]) if math.isfinite(min_sep) else None,
              "fleet_duration_s": fleet_s, "fleet_wall_time_s": flog.wall_time_s,
              "fleet_cpu_time_s": flog.cpu_time_s,
              "fleet_real_time_factor": fleet_s / flog.wall_time_s if flog.wall_time_s else None,
              "wall_time_s": time.perf_counter() - t0}
    log.info("mission verify: %s: %s", "PASS" if passed else "FAIL", reason)
    return report, flog, reports
