"""Fly a plan in PyBullet and record what happened (:func:`fly` -> :class:`sim.flightlog.FlightLog`).

No verdict here: :func:`sim.judge.judge` decides from the log (numpy only).

A plan (:mod:`planner.paths.plan`) is time-parameterised (:mod:`sim.trajectory`), flown by a
follower (:mod:`sim.followers`) through the world's collision scene (:mod:`sim.scene`) at
240 Hz, and measured:

* **contacts** - after every physics step, PyBullet's contact points of the vehicle body with the
  obstacle bodies at distance <= 1 mm (after the solver's correction a body pushed along an
  obstacle sits a few micrometres off it, so "<= 0" would miss it).  A step is skipped only when
  the last measured surface distance minus the distance travelled since (less 5 cm) proves that
  the body cannot touch anything; the log says which steps were checked;
* **measured clearance** - at ``measure_hz``, the distance from the vehicle's centre to the
  nearest obstacle surface: ``getClosestPoints`` of the vehicle's sphere (radius r) with a
  distance cap ``probe_range_m`` (centre clearance = surface distance + r).  Nothing within the
  cap means "at least the cap" (``inf``); a query with too many triangle pairs in range is
  distrusted and replaced by ray casts (:meth:`sim.scene.Simulation.ray_clearance`), as is the
  whole measurement when the flight never comes within the cap;
* **the mesh error bound that applies at each measurement** - the largest bound of the terrain
  tiles within the probe's reach (:meth:`sim.scene.SceneInfo.error_bound_near`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from kernel.files import InputError
from kernel.limits import MAX_FLIGHT_STEPS
from sim._pybullet import pb
from sim.flightlog import FlightLog
from sim.followers import GroundRobot, make_follower
from sim.scene import Simulation
from sim.trajectory import RoundedPolyline, Trajectory, path_from_plan
from worlds.model import World2D

__all__ = ["fly", "DEFAULT_RADIUS_M", "resolve_follower", "Recorder", "flight_log", "default_probe_range"]

DEFAULT_RADIUS_M = {"pointmass": 0.5, "quadrotor": 0.5, "ground": 0.25}
CONTACT_SLACK_M = 0.05  # contact checks resume this far before a measured surface distance
CONTACT_TOUCH_M = 1e-3  # a contact point this close counts: the solver leaves touching bodies
#                         a few micrometres apart, so "distance <= 0" would miss a body sliding
#                         along an obstacle


def resolve_follower(world, follower: str, vehicle_radius_m: float | None) -> tuple[str, float]:
    """The follower that flies ``world``'s plans and its safety radius r (default per follower,
    at most half of d_s when d_s > 0)."""
    if isinstance(world, World2D):
        if follower not in ("pointmass", "ground"):
            raise InputError(f"follower: a 2D plan is flown by the ground robot, not {follower!r}")
        follower = "ground"
    elif follower == "ground":
        raise InputError(
            "follower: the ground robot flies 2D plans only; use pointmass or quadrotor for a 3D plan"
        )
    d_s = float(world.safe_distance_m)
    if vehicle_radius_m is None:
        vehicle_radius_m = DEFAULT_RADIUS_M.get(follower, 0.5)
        if d_s > 0:
            vehicle_radius_m = min(vehicle_radius_m, 0.5 * d_s)
    return follower, float(vehicle_radius_m)


def _planned_min_clearance(world, path, spacing_m: float = 0.25) -> float:
    """Analytic d_min of the path to fly (sets the probe range): exact per segment for a 2D
    polyline's waypoints, the minimum over a dense sampling for a 3D curve."""
    from worlds import geometry

    if isinstance(path, RoundedPolyline):
        wp = path.waypoints
        return float(geometry.segment_clearance_2d(world, wp[:-1], wp[1:]).min())
    s = np.linspace(0.0, path.length_m, max(int(path.length_m / spacing_m), 2) + 1)
    pos, _, _ = path.evaluate(s)
    return float(np.min(geometry.clearance(world, pos, max_distance=4 * world.safe_distance_m + 50)))


def _reference(traj: Trajectory, n_steps: int, dt: float, height_m: float | None):
    ref = traj.sample(np.arange(n_steps) * dt)
    pos, vel, acc = ref.position, ref.velocity, ref.acceleration
    if height_m is not None:  # the plane of the ground robot
        zeros = np.zeros((n_steps, 1))
        pos = np.hstack([pos, np.full((n_steps, 1), height_m)])
        vel, acc = np.hstack([vel, zeros]), np.hstack([acc, zeros])
    return pos, vel, acc


@dataclass
class _Record:
    """What the step loop collects."""

    n_steps: int
    positions: np.ndarray = field(init=False)
    checked: np.ndarray = field(init=False)
    contact_step: list = field(default_factory=list)
    contact_position: list = field(default_factory=list)
    sample_step: list = field(default_factory=list)
    sample_sim: list = field(default_factory=list)

    def __post_init__(self):
        self.positions = np.empty((self.n_steps, 3))
        self.checked = np.zeros(self.n_steps, dtype=bool)


def _contacts(rec: _Record, k: int, body: int, obstacles: set, cid: int) -> None:
    k = min(k, rec.n_steps - 1)
    rec.checked[k] = True
    for c in pb.getContactPoints(bodyA=body, physicsClientId=cid):
        if c[2] in obstacles and c[8] <= CONTACT_TOUCH_M:
            rec.contact_step.append(k)
            rec.contact_position.append(c[5])
            return


class Recorder:
    """One vehicle's measurements, one physics step at a time: :func:`fly` records one vehicle,
    :func:`sim.mission.fly_fleet` several in one scene (the caller steps the physics).

    ``step(k)`` reads the state of local step ``k``, checks contacts and measures clearance as
    described in the module text, and applies the controls; ``finish()`` checks the contacts of
    the last step and returns the record.
    """

    def __init__(self, sim, vehicle, obstacles, ref, every: int, cap: float):
        self.sim, self.vehicle, self.body = sim, vehicle, vehicle.body
        self.obstacles, self.obstacle_set = list(obstacles), set(obstacles)
        self.rp, self.rv, self.ra = (a.tolist() for a in ref)
        self.rec = _Record(len(self.rp))
        self.every, self.cap = every, cap
        self.free = 0.0  # distance the body can surely move before it could touch anything
        self.prev = None

    def step(self, k: int) -> None:
        rec, vehicle = self.rec, self.vehicle
        st = vehicle.state()
        rec.positions[k] = st.position
        if self.prev is not None:
            # contacts of the last step; skipped while the last measured surface distance
            # minus the distance travelled since proves that nothing can be touched
            self.free -= math.dist(st.position, self.prev)
            if self.free <= 0.0:
                _contacts(rec, k, self.body, self.obstacle_set, self.sim.cid)
        self.prev = st.position
        if k % self.every == 0:
            d = self.sim.closest_distance(self.body, self.obstacles, self.cap)
            rec.sample_step.append(k)
            rec.sample_sim.append(d + vehicle.radius_m)
            if np.isnan(d):  # distrusted: check contacts until the next measurement
                d = 0.0
            self.free = min(d, self.cap) - CONTACT_SLACK_M
        vehicle.apply_control(st, self.rp[k], self.rv[k], self.ra[k])

    def finish(self) -> _Record:
        _contacts(self.rec, self.rec.n_steps, self.body, self.obstacle_set, self.sim.cid)
        return self.rec


def _step_loop(sim, vehicle, body, obstacles, ref, every: int, cap: float) -> _Record:
    flight = Recorder(sim, vehicle, obstacles, ref, every, cap)
    for k in range(flight.rec.n_steps):
        flight.step(k)
        vehicle.advance()
    return flight.finish()


def _fill_distrusted(
    sim, world, obstacles, pos: np.ndarray, sim_c: np.ndarray, r: float, probe_range_m: float
) -> int:
    """Ray casts where closest points were distrusted (nan), and at the closest approach when
    nothing came within the probe range; returns the number of ray fallbacks."""
    from worlds import geometry

    bad = np.flatnonzero(np.isnan(sim_c))
    for i in bad:  # the scene is static: casting afterwards from the same positions is the same
        sim_c[i] = sim.ray_clearance(
            pos[i], obstacles, max_range_m=10 * probe_range_m, start_offset_m=r + 1e-3
        )
    n_rays = len(bad)
    if not np.isfinite(sim_c).any():
        analytic = (
            geometry.clearance_2d(world, pos[:, :2])
            if isinstance(world, World2D)
            else geometry.clearance(world, pos)
        )
        j = int(np.argmin(analytic))
        sim_c[j] = sim.ray_clearance(pos[j], obstacles, max_range_m=1e4, start_offset_m=r + 1e-3)
        n_rays += 1
    return n_rays


def fly(
    world,
    plan,
    follower: str = "pointmass",
    speed_mps: float = 10.0,
    accel_mps2: float = 3.0,
    lateral_accel_mps2: float | None = 4.0,
    vehicle_radius_m: float | None = None,
    spacing_m: float | None = None,
    accuracy_m: float | None = None,
    heightfield: bool = False,
    measure_hz: float = 60.0,
    probe_range_m: float | None = None,
    settle_s: float = 1.0,
    corner_deviation_m: float = 0.05,
    follower_params: dict | None = None,
) -> FlightLog:
    """Fly ``plan`` over ``world`` with a follower in PyBullet and record the flight.

    Parameters
    ----------
    world : World3D or World2D
    plan : BSplinePlan or WaypointPlan
    follower : {"pointmass", "quadrotor", "ground"}
        2D plans are always flown by the ground robot (``pointmass`` is accepted and mapped).
    speed_mps, accel_mps2, lateral_accel_mps2 : float
        Trajectory limits (see :class:`sim.trajectory.Trajectory`).
    vehicle_radius_m : float, optional
        Safety radius r (see :func:`resolve_follower`).
    spacing_m, accuracy_m, heightfield
        Terrain mesh (see :meth:`sim.scene.Simulation.add_world`).
    measure_hz : float
        Rate of the clearance measurements (at most the physics rate).
    probe_range_m : float, optional
        Distance cap of the closest-point queries, centre to surface (default
        ``min(max(d_s, planned d_min), 2 d_s) + 2.5 m`` for terrain worlds, so that the
        flight's closest approach is measured by closest points; 1000 m for 2D worlds, whose
        cylinders are cheap primitives).
    settle_s : float
        Extra time flown holding the goal after the trajectory ends.
    corner_deviation_m : float
        Corner rounding of 2D polylines.
    follower_params : dict, optional
        Keyword arguments of the follower's class.

    Returns
    -------
    FlightLog
    """
    follower, radius = resolve_follower(world, follower, vehicle_radius_m)
    if not (math.isfinite(measure_hz) and measure_hz > 0):
        raise InputError(f"measure_hz must be a positive number, got {measure_hz}")
    path = path_from_plan(plan, corner_deviation_m)
    traj = Trajectory(path, speed_mps, accel_mps2, lateral_accel_mps2)
    steps = (traj.duration_s + settle_s) / Simulation().dt_s  # refuse before building a scene
    if steps > MAX_FLIGHT_STEPS:
        raise InputError(
            f"--speed {speed_mps:g}: a {traj.duration_s:.3g} s flight is {steps:.3g} "
            f"physics steps, above the limit of {MAX_FLIGHT_STEPS:,} (kernel.limits)"
        )
    vehicle = make_follower(follower, radius, **(follower_params or {}))
    r = vehicle.radius_m
    if probe_range_m is None:  # a few metres above the distances of interest, never huge
        probe_range_m = default_probe_range(world, path)
    with Simulation() as sim:
        scene = sim.add_world(world, spacing_m=spacing_m, accuracy_m=accuracy_m, heightfield=heightfield)
        dt = sim.dt_s
        n_steps = int(math.ceil((traj.duration_s + settle_s) / dt)) + 1
        ref = _reference(traj, n_steps, dt, vehicle.height_m if isinstance(vehicle, GroundRobot) else None)
        body = vehicle.spawn(sim, ref[0][0])
        every = max(1, int(round(1.0 / (dt * measure_hz))))
        wall0, cpu0 = time.perf_counter(), time.process_time()
        rec = _step_loop(sim, vehicle, body, scene.obstacle_bodies, ref, every, max(probe_range_m - r, 1e-3))
        wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
        return flight_log(
            sim,
            scene,
            world,
            plan.kind,
            follower,
            speed_mps,
            r,
            ref[0],
            rec,
            probe_range_m,
            path.length_m,
            wall,
            cpu,
        )


def default_probe_range(world, path) -> float:
    """The probe range of a flight along ``path`` (see :func:`fly`)."""
    if isinstance(world, World2D):
        return 1000.0
    d_s = float(world.safe_distance_m)
    return min(max(d_s, _planned_min_clearance(world, path)), 2 * d_s) + 2.5


def flight_log(
    sim,
    scene,
    world,
    plan_kind: str,
    follower: str,
    speed_mps: float,
    r: float,
    reference: np.ndarray,
    rec: _Record,
    probe_range_m: float,
    path_length_m: float,
    wall: float,
    cpu: float,
) -> FlightLog:
    """The :class:`FlightLog` of a recorded flight (ray casts where closest points were
    distrusted: the scene must still be open)."""
    sample_step = np.array(rec.sample_step, dtype=int)
    sample_pos = rec.positions[sample_step]
    sim_c = np.array(rec.sample_sim, dtype=float)
    n_rays = _fill_distrusted(sim, world, scene.obstacle_bodies, sample_pos, sim_c, r, probe_range_m)
    return FlightLog(
        follower=follower,
        plan_kind=plan_kind,
        world=world.name,
        speed_mps=float(speed_mps),
        vehicle_radius_m=float(r),
        dt_s=float(sim.dt_s),
        probe_range_m=float(probe_range_m),
        spacing_m=float("nan") if scene.spacing_m is None else float(scene.spacing_m),
        terrain_method=scene.terrain_method or "",
        mesh_error_bound_global_m=float(scene.mesh_error_bound_m),
        build_time_s=float(scene.build_time_s),
        wall_time_s=float(wall),
        cpu_time_s=float(cpu),
        n_ray_fallbacks=int(n_rays),
        path_length_m=float(path_length_m),
        t=np.arange(rec.n_steps) * sim.dt_s,
        position=rec.positions,
        reference=reference,
        contact_checked=rec.checked,
        contact_step=np.array(rec.contact_step, dtype=int),
        contact_position=np.array(rec.contact_position, dtype=float).reshape(-1, 3),
        sample_step=sample_step,
        clearance_sim=sim_c,
        mesh_bound=np.asarray(scene.error_bound_near(sample_pos, probe_range_m), dtype=float),
    )
