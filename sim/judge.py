"""Judge a flight (:func:`judge` -> :class:`FlightReport`): numpy only, no simulator.

The verdict has two parts, and both must pass.

**The plan, against the world it is flown in** (:func:`check_plan`; its own ``feasible``,
``min_clearance_m`` and other claims are never used):

* it starts at the world's start and ends at its goal, each within :data:`ENDPOINT_TOLERANCE_M`;
* it stays inside the world's box (to 1 mm; a B-spline whose control points are inside is inside
  by the convex hull, otherwise its dense sampling is checked);
* its knots are valid (clamped, non-decreasing, ``len(control_points) + degree + 1`` of them, no
  interior knot repeated more than ``degree`` times) and its points are finite;
* it is **re-certified** by the exact clearance rule (:func:`certify_plan`): a 3D curve is
  sampled and bisected until every piece is proven to keep ``d_s`` (clearance is 1-Lipschitz;
  the arc between two parameters is bounded by the hodograph's convex hull, see
  :meth:`planner.paths.plan.BSplinePlan.speed_bound`) or a sample below ``d_s`` disproves it (a
  piece that cannot be proven within the depth limit fails too); a 2D polyline is checked
  exactly per segment.  A plan inside ``d_s`` fails as a plan, whatever the flight does.

**The flight** (the :class:`sim.flightlog.FlightLog` of :func:`sim.fly.fly`):

* no contact with an obstacle;
* at every measurement, the measured centre clearance at least ``d_s - r - e`` with ``e`` the
  terrain mesh error bound that applies there (``required_clearance_m`` is the threshold at the
  tightest sample, ``mesh_error_bound_m`` the largest local bound among the samples within the
  probe range, and ``mesh_error_bound_at`` the flown position [x, y, z] where it applies);
* the analytic clearance of the flown positions at least ``d_s - r`` (to 2 mm) at every physics
  step *and between steps* (exact per segment in 2D; in 3D the Lipschitz bound
  ``(c_k + c_{k+1} - |p_{k+1} - p_k|) / 2``);
* the tracking error at most the tracking tolerance (default: r, the allowance the clearance rule
  gives to tracking) at every step, and the flight ends within it of the goal.

All clearances are centre clearances, the quantity the planner constrains to be at least d_s.
The sim-vs-analytic discrepancy is reported against ``e + 2 mm`` (``discrepancy_within_bound``).
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field, fields

import numpy as np

from kernel.files import InputError
from sim.flightlog import FlightLog
from worlds.model import World2D

__all__ = [
    "judge",
    "check_plan",
    "certify_plan",
    "FlightReport",
    "PlanCheck",
    "ENDPOINT_TOLERANCE_M",
    "ANALYTIC_TOLERANCE_M",
]

log = logging.getLogger(__name__)

ENDPOINT_TOLERANCE_M = 0.01  # a plan starts and ends this close to the world's start and goal
BOX_TOLERANCE_M = 1e-3
ANALYTIC_TOLERANCE_M = 2e-3  # worlds.geometry's terrain distance accuracy (1e-3) and float slack
CERTIFY_TOLERANCE_M = 1e-3  # accuracy of worlds.geometry.clearance, taken off every bound
CERTIFY_SPACING_M = 2.0
CERTIFY_MAX_LEVELS = 40
CERTIFY_MAX_SAMPLES = 10**6
TOLERANCE_2D_M = 1e-9


@dataclass(frozen=True)
class PlanCheck:
    """The verdict on a plan alone.

    Attributes
    ----------
    passed : bool
    problems : list of str
        What fails (empty when it passes).
    min_clearance_m : float
        Smallest clearance found along the plan (an upper bound of the true minimum).
    lower_bound_m : float
        Proven lower bound of its clearance (``-inf`` when nothing could be proven).
    start_error_m, goal_error_m : float
        Distance of the plan's ends from the world's start and goal.
    """

    passed: bool
    problems: list[str]
    min_clearance_m: float
    lower_bound_m: float
    start_error_m: float
    goal_error_m: float


def certify_plan(
    world, plan, spacing_m: float = CERTIFY_SPACING_M, max_levels: int = CERTIFY_MAX_LEVELS
) -> tuple[bool, float, float]:
    """Prove or disprove ``clearance >= d_s`` along the whole plan (see the module text).

    Returns
    -------
    feasible : bool
    min_clearance_m : float
        Smallest clearance at the final samples.
    lower_bound_m : float
        Proven lower bound along the whole plan.
    """
    from worlds import geometry

    d_s = float(world.safe_distance_m)
    if isinstance(world, World2D):
        W = plan.waypoints
        c = float(geometry.segment_clearance_2d(world, W[:-1], W[1:]).min())
        return c >= d_s - TOLERANCE_2D_M, c, c
    speed = plan.speed_bound()
    u = np.linspace(0.0, 1.0, int(min(max(math.ceil(speed / spacing_m), 2), 10**6)) + 1)
    d = geometry.clearance(world, plan.curve(u))
    lb = np.array([-np.inf])
    for _ in range(max_levels + 1):
        lb = (d[:-1] + d[1:] - np.diff(u) * speed) / 2 - CERTIFY_TOLERANCE_M
        bad = lb < d_s
        # a sample within the tolerance of d_s can never be proven (bisection only shrinks the
        # arc term): stop there, as at a sample below d_s or at the sample limit
        if not bad.any() or d.min() < d_s + CERTIFY_TOLERANCE_M or u.size > CERTIFY_MAX_SAMPLES:
            break
        mid = (u[:-1][bad] + u[1:][bad]) / 2
        u = np.concatenate([u, mid])
        d = np.concatenate([d, geometry.clearance(world, plan.curve(mid))])
        order = np.argsort(u, kind="stable")
        u, d = u[order], d[order]
    lower = float(min(lb.min(), d.min()))
    return bool(d.min() >= d_s and lower >= d_s), float(d.min()), lower


def _box_problem(world, plan) -> str | None:
    lo = np.asarray(world.bounds_min, float) - BOX_TOLERANCE_M
    hi = np.asarray(world.bounds_max, float) + BOX_TOLERANCE_M
    pts = plan.waypoints if isinstance(world, World2D) else plan.control_points
    if np.all((pts >= lo) & (pts <= hi)):
        return None  # the convex hull of the points holds the path
    if not isinstance(world, World2D):
        pts = plan.dense_points(1.0)
    out = np.maximum(lo - pts, pts - hi).max(axis=1)
    if out.max() <= 0:
        return None
    i = int(np.argmax(out))
    return f"leaves the world's box by {out[i]:.3f} m at ({', '.join(f'{v:.1f}' for v in pts[i])})"


def _endpoints(world, endpoints) -> tuple[np.ndarray, np.ndarray]:
    a, b = (world.start, world.goal) if endpoints is None else endpoints
    return np.asarray(a, float), np.asarray(b, float)


def check_plan(world, plan, endpoints=None) -> PlanCheck:
    """The plan's verdict against ``world`` (see the module text).

    ``endpoints``: the points the plan must start and end at (default the world's start and
    goal; a mission's route starts and ends at its depot).

    Raises
    ------
    InputError
        When the plan cannot be a path at all (invalid knots, non-finite points).
    """
    if not isinstance(world, plan.world_type):
        raise InputError(
            f"world: a {plan.kind} plan needs a {plan.world_type.__name__}, got {type(world).__name__}"
        )
    pts = plan.waypoints if isinstance(world, World2D) else plan.control_points
    if not np.all(np.isfinite(pts)):
        raise InputError("plan: its points must be finite")
    if not isinstance(world, World2D):
        knots = plan.knot_problem()
        if knots:
            raise InputError(f"plan: field 'knots': {knots}")
    problems = []
    start, goal = _endpoints(world, endpoints)
    a, b = plan.endpoints
    start_err = float(np.linalg.norm(a - start))
    goal_err = float(np.linalg.norm(b - goal))
    what = "the world's" if endpoints is None else "the required"
    if start_err > ENDPOINT_TOLERANCE_M:
        problems.append(f"starts {start_err:.3f} m from {what} start (tolerance {ENDPOINT_TOLERANCE_M:g} m)")
    if goal_err > ENDPOINT_TOLERANCE_M:
        problems.append(f"ends {goal_err:.3f} m from {what} goal (tolerance {ENDPOINT_TOLERANCE_M:g} m)")
    box = _box_problem(world, plan)
    if box:
        problems.append(box)
    ok, c_min, lower = certify_plan(world, plan)
    if not ok:
        d_s = float(world.safe_distance_m)
        problems.append(
            f"clearance {c_min:.3f} m < d_s {d_s:g} m"
            if c_min < d_s
            else f"clearance not provable >= d_s {d_s:g} m (proven {lower:.3f} m)"
        )
    return PlanCheck(not problems, problems, c_min, lower, start_err, goal_err)


@dataclass(frozen=True)
class FlightReport:
    """The verdict and the measurements of one verification flight (see the module text).

    ``to_dict()`` gives the JSON report (without the time series: ``log`` and the per-sample
    ``analytic_at_samples`` and ``required_at_samples``).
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
    mesh_error_bound_at: list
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
    min_clearance_analytic_between_steps_m: float = float("nan")
    plan_passed: bool = True
    plan_problems: list = field(default_factory=list)
    planned_clearance_lower_bound_m: float = float("nan")
    plan_start_error_m: float = 0.0
    plan_goal_error_m: float = 0.0
    endpoint_tolerance_m: float = ENDPOINT_TOLERANCE_M
    flight_passed: bool = True
    tracking_tolerance_m: float = float("nan")
    goal_distance_m: float = float("nan")
    contact_steps_checked: int = 0
    log: FlightLog | None = field(default=None, repr=False, compare=False)
    analytic_at_samples: np.ndarray | None = field(default=None, repr=False, compare=False)
    required_at_samples: np.ndarray | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        skip = ("log", "analytic_at_samples", "required_at_samples")
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in skip}
        return {k: (float(v) if isinstance(v, (np.floating, float)) else v) for k, v in out.items()}


def _flown_analytic(world, lg: FlightLog) -> tuple[np.ndarray, float, float, int]:
    """Analytic clearance of the flown positions.

    Returns
    -------
    at_samples : ndarray, shape (M,)
        Exact, at the measurement samples.
    point_min : float
        Smallest over every step.
    between_min : float
        Smallest lower bound over every piece between two steps (2D: exact per segment; 3D:
        ``(c_k + c_{k+1} - |p_{k+1} - p_k|) / 2``, clearance being 1-Lipschitz).
    first_low : int
        First step of a piece below ``d_s - r`` (less 2 mm); -1 when none.
    """
    from worlds import geometry

    d_s, r = float(world.safe_distance_m), lg.vehicle_radius_m
    pos = np.vstack([lg.position, lg.position[-1:]])  # one step at rest: K pieces for K steps
    if isinstance(world, World2D):
        at_samples = geometry.clearance_2d(world, lg.sample_position[:, :2])
        c = geometry.clearance_2d(world, pos[:, :2])
        seg = geometry.segment_clearance_2d(world, pos[:-1, :2], pos[1:, :2])
    else:
        at_samples = geometry.clearance(world, lg.sample_position)
        c = geometry.clearance(world, pos)
        step = np.linalg.norm(np.diff(pos, axis=0), axis=1)
        seg = (c[:-1] + c[1:] - step) / 2
    low = np.flatnonzero(seg < d_s - r - ANALYTIC_TOLERANCE_M)
    return at_samples, float(c.min()), float(seg.min()), int(low[0]) if low.size else -1


def _first_violation(lg: FlightLog, margin: np.ndarray, analytic_step: int):
    candidates = []
    bad = np.flatnonzero(margin < 0)
    if bad.size:
        k = lg.sample_step[bad[0]]
        candidates.append((lg.t[k], lg.position[k], "clearance"))
    if analytic_step >= 0:
        candidates.append((lg.t[analytic_step], lg.position[analytic_step], "analytic clearance"))
    if lg.contact_step.size:
        candidates.append((lg.t[lg.contact_step[0]], lg.contact_position[0], "contact"))
    if not candidates:
        return None
    t_v, p_v, what = min(candidates, key=lambda c: c[0])
    return {"t": float(t_v), "position": [float(v) for v in p_v], "cause": what}


def _goal_distance(goal: np.ndarray, lg: FlightLog) -> float:
    return float(np.linalg.norm(lg.position[-1, : goal.size] - goal))


def _flight_problems(
    lg: FlightLog, sim_c, need, margin, tight, analytic_min, analytic_step, err, goal_dist, tol_track, d_s
) -> list[str]:
    problems = []
    if lg.contact_step.size:
        problems.append(f"contact in {lg.contact_step.size} steps")
    n_bad = int((margin < 0).sum())
    if n_bad:
        problems.append(
            f"measured clearance {sim_c[tight]:.3f} m < required {need[tight]:.3f} m in {n_bad} samples"
        )
    if analytic_step >= 0:
        problems.append(
            f"analytic clearance of the flown positions {analytic_min:.3f} m < d_s - "
            f"r = {d_s - lg.vehicle_radius_m:.3f} m"
        )
    if err.max() > tol_track:
        problems.append(f"tracking error {err.max():.3f} m > tolerance {tol_track:g} m")
    if not goal_dist <= tol_track:
        problems.append(f"the flight ends {goal_dist:.3f} m from the goal (tolerance {tol_track:g} m)")
    return problems


def judge(
    world, plan, lg: FlightLog, tracking_tolerance_m: float | None = None, endpoints=None
) -> FlightReport:
    """The verdict on ``plan`` flown as ``lg`` in ``world`` (see the module text).

    Parameters
    ----------
    world : World3D or World2D
        The world the plan was flown in.
    plan : BSplinePlan or WaypointPlan
    lg : FlightLog
    tracking_tolerance_m : float, optional
        Largest allowed distance from the reference (default: the vehicle's radius r).
    endpoints : (start, goal), optional
        Where the plan must start and end (default the world's start and goal).

    Returns
    -------
    FlightReport
    """
    if lg.world != world.name or lg.plan_kind != plan.kind:
        raise InputError(
            f"flight log: field 'world': flown in {lg.world!r} with a "
            f"{lg.plan_kind} plan, judged against {world.name!r} and a {plan.kind}"
        )
    pc = check_plan(world, plan, endpoints)
    d_s, r = float(world.safe_distance_m), lg.vehicle_radius_m
    tol_track = r if tracking_tolerance_m is None else float(tracking_tolerance_m)
    sim_c, local = lg.clearance_sim, lg.mesh_bound
    finite = np.isfinite(sim_c)
    analytic, analytic_min, between_min, analytic_step = _flown_analytic(world, lg)
    # beyond the probe range the measurement says "at least the range": a lower bound to check
    disc = np.where(
        finite,
        np.abs(sim_c - analytic),
        np.maximum(lg.probe_range_m - np.where(finite, lg.probe_range_m, analytic), 0),
    )
    near = finite | (analytic < lg.probe_range_m)
    at = int(np.flatnonzero(near)[np.argmax(local[near])]) if near.any() else int(np.argmin(analytic))
    bound = float(local[at])
    need = d_s - r - local  # per-sample pass threshold
    margin = np.where(finite, sim_c - need, np.inf)
    tight = int(np.argmin(margin))
    err = lg.tracking_error
    goal_dist = _goal_distance(_endpoints(world, endpoints)[1], lg)
    flight = _flight_problems(
        lg, sim_c, need, margin, tight, between_min, analytic_step, err, goal_dist, tol_track, d_s
    )
    passed = pc.passed and not flight
    min_sim = float(sim_c[finite].min()) if finite.any() else float("inf")
    if passed:
        reason = (
            f"plan certified (clearance >= {pc.lower_bound_m:.3f} m, d_s {d_s:g}); no "
            f"contact; measured clearance {min_sim:.3f} m, tightest sample "
            f"{sim_c[tight]:.3f} m >= required {need[tight]:.3f} m (d_s {d_s:g} - r {r:g} - "
            f"local mesh bound {local[tight]:.3g}); tracking <= {err.max():.3f} m "
            f"(tolerance {tol_track:g} m)"
        )
    else:
        reason = "; ".join([f"plan: {p}" for p in pc.problems] + flight)
    return _report(
        world,
        plan,
        lg,
        pc,
        passed=passed,
        reason=reason,
        flight_ok=not flight,
        required=float(need[tight]),
        min_sim=min_sim,
        analytic=analytic,
        analytic_min=analytic_min,
        between_min=between_min,
        max_disc=float(disc.max(initial=0.0)),
        disc_ok=bool(np.all(disc <= local + ANALYTIC_TOLERANCE_M + 1e-12)),
        bound=bound,
        bound_at=lg.sample_position[at].tolist(),
        first=_first_violation(lg, margin, analytic_step),
        err=err,
        tol_track=tol_track,
        goal_dist=goal_dist,
        need=need,
    )


def _report(
    world,
    plan,
    lg: FlightLog,
    pc: PlanCheck,
    *,
    passed,
    reason,
    flight_ok,
    required,
    min_sim,
    analytic,
    analytic_min,
    between_min,
    max_disc,
    disc_ok,
    bound,
    bound_at,
    first,
    err,
    tol_track,
    goal_dist,
    need,
) -> FlightReport:
    duration, wall, cpu = lg.duration_s, lg.wall_time_s, lg.cpu_time_s
    report = FlightReport(
        passed=bool(passed),
        reason=reason,
        follower=lg.follower,
        plan_kind=plan.kind,
        world=world.name,
        speed_mps=lg.speed_mps,
        vehicle_radius_m=lg.vehicle_radius_m,
        safe_distance_m=float(world.safe_distance_m),
        required_clearance_m=required,
        min_clearance_sim_m=min_sim,
        min_clearance_analytic_m=analytic_min,
        min_clearance_analytic_between_steps_m=between_min,
        planned_min_clearance_m=pc.min_clearance_m,
        max_discrepancy_m=max_disc,
        discrepancy_bound_m=float(bound + ANALYTIC_TOLERANCE_M),
        discrepancy_within_bound=disc_ok,
        mesh_error_bound_m=bound,
        mesh_error_bound_global_m=lg.mesh_error_bound_global_m,
        mesh_error_bound_at=bound_at,
        spacing_m=None if math.isnan(lg.spacing_m) else lg.spacing_m,
        terrain_method=lg.terrain_method or None,
        contacts=int(lg.contact_step.size),
        first_violation=first,
        tracking_rms_m=float(np.sqrt(np.mean(err**2))),
        tracking_max_m=float(err.max()),
        duration_s=float(duration),
        wall_time_s=wall,
        real_time_factor=float(duration / wall) if wall > 0 else float("inf"),
        cpu_time_s=cpu,
        real_time_factor_cpu=float(duration / cpu) if cpu > 0 else float("inf"),
        build_time_s=lg.build_time_s,
        path_length_m=lg.path_length_m,
        n_steps=lg.n_steps,
        n_samples=int(lg.sample_step.size),
        n_beyond_probe=int((~np.isfinite(lg.clearance_sim)).sum()),
        n_ray_fallbacks=lg.n_ray_fallbacks,
        probe_range_m=lg.probe_range_m,
        plan_passed=pc.passed,
        plan_problems=list(pc.problems),
        planned_clearance_lower_bound_m=pc.lower_bound_m,
        plan_start_error_m=pc.start_error_m,
        plan_goal_error_m=pc.goal_error_m,
        flight_passed=bool(flight_ok),
        tracking_tolerance_m=tol_track,
        goal_distance_m=goal_dist,
        contact_steps_checked=int(lg.contact_checked.sum()),
        log=lg,
        analytic_at_samples=analytic,
        required_at_samples=need,
    )
    log.info("judge: %s %s: %s", lg.follower, "PASS" if passed else "FAIL", reason)
    return report
