"""Flight verification: fly a plan in PyBullet (:mod:`sim.fly`), then judge the flight
(:mod:`sim.judge`, numpy only; the pass rule is stated there).

:func:`verify` is the two in one call, the plan's structure checked first (a plan that cannot be
a path is an :class:`kernel.files.InputError` before anything is built).  A saved flight
(:meth:`sim.flightlog.FlightLog.save`) is judged again with :func:`sim.judge.judge`.
"""

from __future__ import annotations

from dataclasses import replace

from sim.flightlog import FlightLog
from sim.fly import DEFAULT_RADIUS_M, fly, resolve_follower
from sim.judge import ANALYTIC_TOLERANCE_M, FlightReport, check_plan, judge

__all__ = ["verify", "FlightReport", "FlightLog", "DEFAULT_RADIUS_M", "ANALYTIC_TOLERANCE_M"]


def _checked_world(world, plan):
    from planner.paths.plan import Plan

    if not isinstance(plan, Plan):
        raise TypeError(f"verify: expected a plan object (planner.paths.plan), got {type(plan).__name__}")
    return plan.world if world is None else world


def verify(
    world,
    plan,
    follower: str = "pointmass",
    *,
    tracking_tolerance_m: float | None = None,
    endpoints=None,
    keep_log: bool = True,
    **flight,
) -> FlightReport:
    """Fly ``plan`` over ``world`` with a follower and judge the flight.

    Parameters
    ----------
    world : World3D, World2D or None
        The world to fly in; None: the world stored in the plan (``plan.world``).
    plan : BSplinePlan or WaypointPlan
        A plan object (:mod:`planner.paths.plan`; ``load_plan("plan.json")``).
    follower : {"pointmass", "quadrotor", "ground"}
        2D plans are always flown by the ground robot (``pointmass`` is accepted and mapped).
    tracking_tolerance_m : float, optional
        See :func:`sim.judge.judge` (default: the vehicle's radius).
    endpoints : (start, goal), optional
        Where the plan must start and end (default the world's start and goal).
    keep_log : bool
        Keep the flight log (``report.log``) for plots and saving.
    **flight
        Keyword arguments of :func:`sim.fly.fly` (speed, mesh, probes, follower parameters).

    Returns
    -------
    FlightReport
    """
    world = _checked_world(world, plan)
    resolve_follower(world, follower, flight.get("vehicle_radius_m"))
    check_plan(world, plan, endpoints)  # raises before flying when the plan cannot be a path at all
    lg = fly(world, plan, follower, **flight)
    report = judge(world, plan, lg, tracking_tolerance_m=tracking_tolerance_m, endpoints=endpoints)
    return report if keep_log else replace(report, log=None)
