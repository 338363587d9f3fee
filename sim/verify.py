"""Flight verification: fly a plan in PyBullet and hold the measured clearance against the analytic.

A plan (a :mod:`planner.paths.plan` object, e.g. ``load_plan("plan.json")``) is time-parameterised
(:mod:`sim.trajectory`), flown by a follower (:mod:`sim.followers`) through the world's collision
scene (:mod:`sim.scene`) at 240 Hz, and measured:

* **contacts** - after every physics step, PyBullet's contact points of the vehicle body with the
  obstacle bodies (terrain, threats, 2D cylinders) at distance <= 1 mm (steps with contact
  counted; after the solver's correction a body pushed along an obstacle sits a few micrometres
  off it, so "<= 0" would miss it).
  A step is skipped only when the last measured surface distance minus the distance travelled
  since (less 5 cm) proves that the body cannot touch anything;
* **measured clearance** - at ``measure_hz``, the distance from the vehicle's centre to the nearest
  obstacle surface: ``getClosestPoints`` of the vehicle's sphere (radius r) with a distance cap
  ``probe_range_m`` (then centre clearance = surface distance + r).  Nothing within the cap means
  "at least the cap"; a query with too many triangle pairs in range is distrusted and replaced by
  ray casts (:meth:`sim.scene.Simulation.ray_clearance`), as is the whole measurement when the
  flight never comes within the cap;
* **analytic clearance** of the same flown positions (:func:`worlds.geometry.clearance`, or
  :func:`worlds.geometry.clearance_2d` for 2D), and ``max_discrepancy_m`` between the two;
* **planned clearance** - the analytic d_min of the planned path itself (densely sampled 3D
  curve, exact per segment for a 2D polyline);
* **tracking** - the distance of the vehicle from its reference at every step.

Pass rule: no contact, the analytic clearance of every flown sample at least ``d_s - r`` (to
2 mm), and at every sample the measured clearance at least
``d_s - r - e``, with ``e`` the terrain mesh's height error bound that applies there: the largest
bound of the terrain tiles (:class:`sim.scene.ErrorTiles`) within the probe's reach of the sample
(the global :func:`worlds.mesh.height_error_bound` is dominated by the creases between peaks,
where the mesh bridges the kink of ``max``; elsewhere it is far smaller).  All clearances are
centre clearances (the quantity the planner constrains to be at least d_s), so the vehicle's
safety radius r is the allowance for tracking (and, in 2D, corner smoothing), and ``e`` the
allowance for the terrain mesh standing in for the analytic terrain.  ``required_clearance_m``
is the threshold at the tightest sample; ``mesh_error_bound_m`` the largest local bound among
the samples that come within the probe range; the sim-vs-analytic discrepancy must stay within
``e + 2 mm`` at every sample (``discrepancy_within_bound``).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, fields

import numpy as np

from kernel.files import InputError
from sim._pybullet import pb
from sim.followers import make_follower
from sim.scene import Simulation
from sim.trajectory import RoundedPolyline, Trajectory, path_from_plan
from worlds.model import World2D

__all__ = ["verify", "FlightReport", "FlightLog", "DEFAULT_RADIUS_M"]

log = logging.getLogger(__name__)

DEFAULT_RADIUS_M = {"pointmass": 0.5, "quadrotor": 0.5, "ground": 0.25}
ANALYTIC_TOLERANCE_M = 2e-3  # worlds.geometry's terrain distance accuracy (1e-3) and float slack
CONTACT_SLACK_M = 0.05  # contact checks resume this far before a measured surface distance
CONTACT_TOUCH_M = 1e-3  # a contact point this close counts: the solver leaves touching bodies
#                         a few micrometres apart, so "distance <= 0" would miss a body sliding
#                         along an obstacle


@dataclass(frozen=True)
class FlightLog:
    """Time series of one flight.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Step times (s).
    position, reference : ndarray, shape (K, 3)
        Vehicle centre and reference position.
    tracking_error : ndarray, shape (K,)
    sample_t : ndarray, shape (M,)
        Times of the clearance measurements.
    sample_position : ndarray, shape (M, 3)
    clearance_sim, clearance_analytic : ndarray, shape (M,)
        Measured (``inf`` = beyond the probe range) and analytic centre clearances.
    required : ndarray, shape (M,)
        Pass threshold at each sample, ``d_s - r - local mesh bound``.
    """

    t: np.ndarray
    position: np.ndarray
    reference: np.ndarray
    tracking_error: np.ndarray
    sample_t: np.ndarray
    sample_position: np.ndarray
    clearance_sim: np.ndarray
    clearance_analytic: np.ndarray
    required: np.ndarray


@dataclass(frozen=True)
class FlightReport:
    """The verdict and the measurements of one verification flight (see the module docstring).

    ``to_dict()`` gives the JSON report (without the time series in ``log``).
    """

    passed: bool
    reason: str
    follower: str
    plan_kind: str
    world: str
    speed_mps: float
    vehicle_radius_m: float
    safe_distance_m: float
    required_clearance_m: float
    min_clearance_sim_m: float
    min_clearance_analytic_m: float
    planned_min_clearance_m: float
    max_discrepancy_m: float
    discrepancy_bound_m: float
    discrepancy_within_bound: bool
    mesh_error_bound_m: float
    mesh_error_bound_global_m: float
    spacing_m: float | None
    terrain_method: str | None
    contacts: int
    first_violation: dict | None
    tracking_rms_m: float
    tracking_max_m: float
    duration_s: float
    wall_time_s: float
    real_time_factor: float
    cpu_time_s: float
    real_time_factor_cpu: float
    build_time_s: float
    path_length_m: float
    n_steps: int
    n_samples: int
    n_beyond_probe: int
    n_ray_fallbacks: int
    probe_range_m: float
    log: FlightLog | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "log"}
        return {k: (float(v) if isinstance(v, (np.floating, float)) else v) for k, v in out.items()}


def _plan_world(world, plan):
    from planner.paths.plan import Plan

    if not isinstance(plan, Plan):
        raise TypeError(f"verify: expected a plan object (planner.paths.plan), got "
                        f"{type(plan).__name__}")
    world = plan.world if world is None else world
    if not isinstance(world, plan.world_type):
        raise InputError(f"world: a {plan.kind} plan needs a {plan.world_type.__name__}, got "
                         f"{type(world).__name__}")
    return world


def _planned_min_clearance(world, path, spacing_m: float = 0.25) -> float:
    """Analytic d_min of the planned path: exact per segment for a 2D polyline's waypoints, the
    minimum over a dense sampling (every ``spacing_m``) for a 3D curve."""
    from worlds import geometry

    if isinstance(path, RoundedPolyline):
        wp = path.waypoints
        return float(geometry.segment_clearance_2d(world, wp[:-1], wp[1:]).min())
    s = np.linspace(0.0, path.length_m, max(int(path.length_m / spacing_m), 2) + 1)
    pos, _, _ = path.evaluate(s)
    return float(np.min(geometry.clearance(world, pos, max_distance=4 * world.safe_distance_m + 50)))


def _analytic_clearance(world, points: np.ndarray) -> np.ndarray:
    from worlds import geometry

    if isinstance(world, World2D):
        return geometry.clearance_2d(world, points[:, :2])
    return geometry.clearance(world, points)


def verify(world, plan, follower: str = "pointmass", speed_mps: float = 10.0,
           accel_mps2: float = 3.0, lateral_accel_mps2: float | None = 4.0,
           vehicle_radius_m: float | None = None, spacing_m: float | None = None,
           accuracy_m: float | None = None, heightfield: bool = False,
           measure_hz: float = 60.0, probe_range_m: float | None = None, settle_s: float = 1.0,
           corner_deviation_m: float = 0.05, follower_params: dict | None = None,
           keep_log: bool = True) -> FlightReport:
    """Fly ``plan`` over ``world`` with a follower and report the measured clearance.

    Parameters
    ----------
    world : World3D, World2D or None
        None: the world stored in the plan (``plan.world``).
    plan : BSplinePlan or WaypointPlan
        A plan object (:mod:`planner.paths.plan`; ``load_plan("plan.json")``).
    follower : {"pointmass", "quadrotor", "ground"}
        2D plans are always flown by the ground robot (``pointmass`` is accepted and mapped).
    speed_mps, accel_mps2, lateral_accel_mps2 : float
        Trajectory limits (see :class:`sim.trajectory.Trajectory`).
    vehicle_radius_m : float, optional
        Safety radius r (default per follower, at most half of d_s when d_s > 0).
    spacing_m, accuracy_m, heightfield
        Terrain mesh (see :meth:`sim.scene.Simulation.add_world`).
    measure_hz : float
        Rate of the clearance measurements (at most the physics rate).
    probe_range_m : float, optional
        Distance cap of the closest-point queries, centre to surface (default
        ``min(max(d_s, planned d_min), 2 d_s) + 2.5 m`` for terrain worlds, so the flight's
        closest approach is measured by closest points; 1000 m for 2D worlds, whose cylinders are
        cheap primitives).
    settle_s : float
        Extra time flown holding the goal after the trajectory ends.
    corner_deviation_m : float
        Corner rounding of 2D polylines.
    follower_params : dict, optional
        Keyword arguments of the follower's class.
    keep_log : bool
        Attach the time series (``report.log``) for plots.

    Returns
    -------
    FlightReport
    """
    world = _plan_world(world, plan)
    is_2d = isinstance(world, World2D)
    if is_2d and follower in ("pointmass", "ground"):
        follower = "ground"
    elif is_2d:
        raise InputError(f"follower: a 2D plan is flown by the ground robot, not {follower!r}")
    elif follower == "ground":
        raise InputError("follower: the ground robot flies 2D plans only; use pointmass or "
                         "quadrotor for a 3D plan")
    d_s = float(world.safe_distance_m)
    if vehicle_radius_m is None:
        vehicle_radius_m = DEFAULT_RADIUS_M.get(follower, 0.5)
        if d_s > 0:
            vehicle_radius_m = min(vehicle_radius_m, 0.5 * d_s)
    if not measure_hz > 0:
        raise InputError(f"measure_hz must be positive, got {measure_hz}")
    path = path_from_plan(plan, corner_deviation_m)
    traj = Trajectory(path, speed_mps, accel_mps2, lateral_accel_mps2)
    vehicle = make_follower(follower, vehicle_radius_m, **(follower_params or {}))
    r = vehicle.radius_m
    planned = _planned_min_clearance(world, path)
    if probe_range_m is None:  # a few metres above the distances of interest, never huge
        probe_range_m = 1000.0 if is_2d else min(max(d_s, planned), 2 * d_s) + 2.5

    with Simulation() as sim:
        scene = sim.add_world(world, spacing_m=spacing_m, accuracy_m=accuracy_m,
                              heightfield=heightfield)
        dt = sim.dt_s
        n_steps = int(math.ceil((traj.duration_s + settle_s) / dt)) + 1
        ref = traj.sample(np.arange(n_steps) * dt)
        ref_pos = ref.position
        ref_vel, ref_acc = ref.velocity, ref.acceleration
        if is_2d:  # the plane of the ground robot
            z = np.full((n_steps, 1), vehicle.height_m)
            ref_pos = np.hstack([ref_pos, z])
            ref_vel = np.hstack([ref_vel, np.zeros((n_steps, 1))])
            ref_acc = np.hstack([ref_acc, np.zeros((n_steps, 1))])
        body = vehicle.spawn(sim, ref_pos[0])
        obstacles = scene.obstacle_bodies
        obstacle_set = set(obstacles)
        every = max(1, int(round(1.0 / (dt * measure_hz))))
        rp, rv, ra = ref_pos.tolist(), ref_vel.tolist(), ref_acc.tolist()
        positions = np.empty((n_steps, 3))
        sample_idx, sample_sim = [], []
        contact_steps = 0
        first_contact = None
        cid = sim.cid
        cap = max(probe_range_m - r, 1e-3)
        wall0, cpu0 = time.perf_counter(), time.process_time()
        free = 0.0  # distance the body can surely move before it could touch anything

        def contacts_at(k):
            nonlocal contact_steps, first_contact
            touching = [c for c in pb.getContactPoints(bodyA=body, physicsClientId=cid)
                        if c[2] in obstacle_set and c[8] <= CONTACT_TOUCH_M]
            if touching:
                contact_steps += 1
                if first_contact is None:
                    first_contact = (k * dt, np.array(touching[0][5]))

        prev = None
        for k in range(n_steps):
            st = vehicle.state()
            positions[k] = st.position
            if prev is not None:
                # contacts of the last step; skipped while the last measured surface distance
                # minus the distance travelled since proves that nothing can be touched
                free -= math.dist(st.position, prev)
                if free <= 0.0:
                    contacts_at(k)
            prev = st.position
            if k % every == 0:
                d = sim.closest_distance(body, obstacles, cap)
                sample_idx.append(k)
                sample_sim.append(d + r)
                if np.isnan(d):  # distrusted: check contacts until the next measurement
                    d = 0.0
                free = min(d, cap) - CONTACT_SLACK_M
            vehicle.apply_control(st, rp[k], rv[k], ra[k])
            vehicle.advance()
        contacts_at(n_steps)
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        sample_idx = np.array(sample_idx)
        sample_pos = positions[sample_idx]
        sim_c = np.array(sample_sim)
        # distrusted closest-point results (nan): ray casts from the same positions (static scene)
        bad = np.flatnonzero(np.isnan(sim_c))
        for i in bad:
            sim_c[i] = sim.ray_clearance(sample_pos[i], obstacles, max_range_m=10 * probe_range_m,
                                         start_offset_m=r + 1e-3)
        analytic = _analytic_clearance(world, sample_pos)
        n_rays = len(bad)
        finite = np.isfinite(sim_c)
        if not finite.any():  # never within the probe range: measure at the closest approach
            i = int(np.argmin(analytic))
            sim_c[i] = sim.ray_clearance(sample_pos[i], obstacles, max_range_m=1e4,
                                         start_offset_m=r + 1e-3)
            n_rays += 1
            finite = np.isfinite(sim_c)

    # the mesh error bound that applies at each sample: terrain tiles within the probe's reach
    local = scene.error_bound_near(sample_pos, probe_range_m)
    tol = local + ANALYTIC_TOLERANCE_M
    # beyond the probe range the measurement says "at least the range": a lower bound to check
    disc = np.where(finite, np.abs(sim_c - analytic),
                    np.maximum(probe_range_m - np.where(finite, probe_range_m, analytic), 0.0))
    max_disc = float(disc.max(initial=0.0))
    disc_ok = bool(np.all(disc <= tol + 1e-12))
    near = finite | (analytic < probe_range_m)
    bound = float(local[near].max()) if near.any() else float(local[int(np.argmin(analytic))])
    need = d_s - r - local  # per-sample pass threshold
    margin = np.where(np.isfinite(sim_c), sim_c - need, np.inf)
    tight = int(np.argmin(margin))
    required = float(need[tight])
    min_sim = float(sim_c[finite].min()) if finite.any() else float("inf")
    t_steps = np.arange(n_steps) * dt
    err = np.linalg.norm(positions - ref_pos, axis=1)
    violations = np.flatnonzero(margin < 0)
    # where e_local is large (a crease bridged by the mesh) the measured threshold is lax: the
    # flown positions must also keep d_s - r from the analytic obstacles themselves
    need_analytic = d_s - r - ANALYTIC_TOLERANCE_M
    analytic_violations = np.flatnonzero(analytic < need_analytic)
    candidates = []
    if violations.size:
        i = violations[0]
        candidates.append((t_steps[sample_idx[i]], sample_pos[i], "clearance"))
    if analytic_violations.size:
        i = analytic_violations[0]
        candidates.append((t_steps[sample_idx[i]], sample_pos[i], "analytic clearance"))
    if first_contact is not None:
        candidates.append((first_contact[0], first_contact[1], "contact"))
    first = None
    if candidates:
        t_v, p_v, what = min(candidates, key=lambda c: c[0])
        first = {"t": float(t_v), "position": [float(v) for v in p_v], "cause": what}
    passed = contact_steps == 0 and violations.size == 0 and analytic_violations.size == 0
    if passed:
        reason = (f"no contact; measured clearance {min_sim:.3f} m, tightest sample "
                  f"{sim_c[tight]:.3f} m >= required {required:.3f} m (d_s {d_s:g} - r {r:g} - "
                  f"local mesh bound {local[tight]:.3g})")
    else:
        parts = []
        if contact_steps:
            parts.append(f"contact in {contact_steps} steps")
        if violations.size:
            parts.append(f"measured clearance {sim_c[tight]:.3f} m < required {required:.3f} m "
                         f"in {violations.size} samples")
        if analytic_violations.size:
            parts.append(f"analytic clearance of the flown positions {analytic.min():.3f} m < "
                         f"d_s - r = {d_s - r:.3f} m in {analytic_violations.size} samples")
        reason = "; ".join(parts)
    duration = n_steps * dt
    report = FlightReport(
        passed=bool(passed), reason=reason, follower=follower, plan_kind=plan.kind,
        world=world.name, speed_mps=float(speed_mps), vehicle_radius_m=r, safe_distance_m=d_s,
        required_clearance_m=float(required), min_clearance_sim_m=min_sim,
        min_clearance_analytic_m=float(analytic.min()), planned_min_clearance_m=planned,
        max_discrepancy_m=max_disc, discrepancy_bound_m=float(bound + ANALYTIC_TOLERANCE_M),
        discrepancy_within_bound=disc_ok, mesh_error_bound_m=bound,
        mesh_error_bound_global_m=float(scene.mesh_error_bound_m), spacing_m=scene.spacing_m,
        terrain_method=scene.terrain_method, contacts=int(contact_steps), first_violation=first,
        tracking_rms_m=float(np.sqrt(np.mean(err**2))), tracking_max_m=float(err.max()),
        duration_s=float(duration), wall_time_s=float(wall),
        real_time_factor=float(duration / wall) if wall > 0 else float("inf"),
        cpu_time_s=float(cpu),
        real_time_factor_cpu=float(duration / cpu) if cpu > 0 else float("inf"),
        build_time_s=float(scene.build_time_s), path_length_m=float(path.length_m),
        n_steps=int(n_steps), n_samples=int(len(sample_idx)), n_beyond_probe=int((~finite).sum()),
        n_ray_fallbacks=int(n_rays), probe_range_m=float(probe_range_m),
        log=FlightLog(t_steps, positions, ref_pos, err, t_steps[sample_idx], sample_pos, sim_c,
                      analytic, need) if keep_log else None)
    log.info("verify: %s %s: %s", follower, "PASS" if passed else "FAIL", reason)
    return report
