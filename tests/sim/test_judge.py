"""judge() and check_plan() on hand-made flight logs and plans: no simulator involved."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from kernel.files import InputError
from planner.paths.plan import BSplinePlan, WaypointPlan
from sim.flightlog import FlightLog, load_flight_log
from sim.judge import ENDPOINT_TOLERANCE_M, certify_plan, check_plan, judge
from worlds import geometry
from worlds.model import Circle, Sphere, World2D, World3D

from .conftest import clamped_knots

BALL = Sphere(100, 100, 60, 10)
WORLD = World3D(name="ball", bounds_min=(0, 0, 0), bounds_max=(200, 200, 150), peaks=(),
                threats=(BALL,), start=(10, 100, 90), goal=(190, 100, 90), safe_distance_m=5.0)
DT = 1 / 240


def _plan(world, ctrl) -> BSplinePlan:
    ctrl = np.asarray(ctrl, float)
    return BSplinePlan(world=world, control_points=ctrl, knots=clamped_knots(len(ctrl)),
                       feasible=True)


SAFE = _plan(WORLD, np.linspace(WORLD.start, WORLD.goal, 4))  # 20 m over the ball


def _log(world, positions, reference=None, every=4, **kw) -> FlightLog:
    """A perfect flight along ``positions``: measured clearance = analytic, no mesh error."""
    pos = np.asarray(positions, float)
    steps = np.arange(0, len(pos), every)
    fields = dict(follower="pointmass", plan_kind="path3d", world=world.name, speed_mps=10.0,
                  vehicle_radius_m=0.5, dt_s=DT, probe_range_m=12.5, spacing_m=float("nan"),
                  terrain_method="", mesh_error_bound_global_m=0.0, build_time_s=0.0,
                  wall_time_s=1.0, cpu_time_s=1.0, n_ray_fallbacks=0, path_length_m=180.0,
                  t=np.arange(len(pos)) * DT, position=pos,
                  reference=pos if reference is None else np.asarray(reference, float),
                  contact_checked=np.ones(len(pos), bool), contact_step=np.zeros(0, int),
                  contact_position=np.zeros((0, 3)), sample_step=steps,
                  clearance_sim=np.minimum(geometry.clearance(world, pos[steps]), 12.5),
                  mesh_bound=np.zeros(steps.size))
    fields["clearance_sim"][fields["clearance_sim"] >= 12.5] = np.inf  # beyond the probe
    fields.update(kw)
    return FlightLog(**fields)


def _flown(plan, n=4000):
    return plan.curve(np.linspace(0, 1, n))


def test_a_perfect_flight_of_a_safe_plan_passes_and_survives_a_file(tmp_path):
    lg = _log(WORLD, _flown(SAFE))
    rep = judge(WORLD, SAFE, lg)
    assert rep.passed and rep.plan_passed and rep.flight_passed, rep.reason
    assert rep.planned_min_clearance_m == pytest.approx(20.0, abs=1e-3)
    assert rep.planned_clearance_lower_bound_m >= WORLD.safe_distance_m
    assert rep.tracking_tolerance_m == 0.5 and rep.goal_distance_m < 1e-9
    again = judge(WORLD, SAFE, load_flight_log(lg.save(tmp_path / "flight.npz")))
    assert again.to_dict() == rep.to_dict()


def test_a_contact_fails_the_flight():
    pos = _flown(SAFE)
    lg = _log(WORLD, pos, contact_step=np.array([1000, 1001]),
              contact_position=pos[[1000, 1001]])
    rep = judge(WORLD, SAFE, lg)
    assert not rep.passed and rep.plan_passed and not rep.flight_passed
    assert rep.contacts == 2 and "contact in 2 steps" in rep.reason
    assert rep.first_violation["cause"] == "contact"
    assert rep.first_violation["t"] == pytest.approx(1000 * DT)


def test_a_clearance_dip_between_the_samples_fails():
    # the flight dips to 2 m over the ball for 3 steps between two measurements, which see 20 m
    pos = _flown(SAFE)
    top = int(np.argmin(np.abs(pos[:, 0] - 100)))
    top -= top % 4
    pos = pos.copy()
    pos[top + 1:top + 4, 2] = BALL.z + BALL.r + 2.0
    lg = _log(WORLD, pos)
    assert lg.clearance_sim.min() > 15  # the measured samples never see the dip
    rep = judge(WORLD, SAFE, lg, tracking_tolerance_m=100)
    assert not rep.passed and "analytic clearance of the flown positions" in rep.reason
    assert rep.first_violation["cause"] == "analytic clearance"


def test_a_dip_between_two_steps_fails_by_the_lipschitz_bound():
    # two steps either side of the ball, 40 m apart, both 10 m clear: the chord goes through it
    world = dataclasses.replace(WORLD, start=(10, 100, 60), goal=(190, 100, 60))
    plan = _plan(world, [(10, 100, 60), (80, 100, 60), (120, 100, 60), (190, 100, 60)])
    pos = np.array([(80, 100, 60.0), (120, 100, 60.0)])
    lg = _log(world, pos, every=1)
    assert np.all(geometry.clearance(world, pos) >= 9.99)
    rep = judge(world, plan, lg, tracking_tolerance_m=1e3)
    assert not rep.flight_passed and "analytic clearance" in rep.reason
    assert rep.min_clearance_analytic_between_steps_m < 0


def test_a_flight_that_never_reaches_the_goal_fails():
    ref = _flown(SAFE)
    pos = ref.copy()
    pos[len(pos) // 2:] = pos[len(pos) // 2]  # stuck half way, safe
    rep = judge(WORLD, SAFE, _log(WORLD, pos, reference=ref))
    assert not rep.passed and rep.plan_passed
    assert "tracking error" in rep.reason and "from the goal" in rep.reason
    assert rep.goal_distance_m == pytest.approx(90.0, abs=1.0)


def test_a_log_from_another_world_is_an_input_error():
    other = dataclasses.replace(WORLD, name="other")
    with pytest.raises(InputError, match="flight log"):
        judge(other, SAFE, _log(WORLD, _flown(SAFE)))


# ------------------------------------------------------------------- the plan's own rules
def test_plan_rules_start_goal_box_and_clearance():
    assert check_plan(WORLD, SAFE).passed
    off_goal = _plan(WORLD, np.linspace(WORLD.start, (190, 120, 90), 4))
    pc = check_plan(WORLD, off_goal)
    assert not pc.passed and pc.goal_error_m == pytest.approx(20) and "world's goal" in \
        pc.problems[0]
    nearly = _plan(WORLD, np.linspace(WORLD.start, np.add(WORLD.goal, (0, 0, 0.5 *
                                                                      ENDPOINT_TOLERANCE_M)), 4))
    assert check_plan(WORLD, nearly).passed                      # within the stated tolerance
    high = _plan(WORLD, [WORLD.start, (70, 100, 400), (130, 100, 400), WORLD.goal])
    assert any("box" in p for p in check_plan(WORLD, high).problems)
    low = _plan(WORLD, [WORLD.start, (70, 100, 62), (130, 100, 62), WORLD.goal])
    pc = check_plan(WORLD, low)
    assert not pc.passed and "< d_s" in pc.problems[-1] and pc.min_clearance_m < 5


def test_a_plan_inside_d_s_fails_even_when_it_claims_feasible_and_flies_perfectly():
    # 4.7 m over the ball: d_s - r = 4.5 <= 4.7 < d_s = 5
    z = BALL.z + BALL.r + 4.7
    world = dataclasses.replace(WORLD, start=(10, 100, z), goal=(190, 100, z))
    plan = _plan(world, np.linspace(world.start, world.goal, 4))
    assert plan.feasible  # the claim: never believed
    rep = judge(world, plan, _log(world, _flown(plan)))
    assert rep.flight_passed and not rep.plan_passed and not rep.passed
    assert "plan: clearance 4.700 m < d_s 5 m" in rep.reason


def test_certification_needs_the_dense_check_not_the_control_points():
    # a curve whose control points all clear the ball by far, but which grazes it between them
    z = BALL.z + BALL.r + 3.0
    world = dataclasses.replace(WORLD, start=(10, 100, z), goal=(190, 100, z))
    plan = _plan(world, [world.start, (60, 100, z), (140, 100, z), world.goal])
    assert np.all(geometry.clearance(world, plan.control_points) > 5)
    ok, c_min, lower = certify_plan(world, plan)
    assert not ok and c_min == pytest.approx(3.0, abs=1e-3) and lower <= c_min


def test_invalid_knots_and_points_cannot_be_judged():
    bad = dataclasses.replace(SAFE, knots=np.linspace(0, 1, SAFE.knots.size))
    with pytest.raises(InputError, match="knots"):
        check_plan(WORLD, bad)
    nan = dataclasses.replace(SAFE, control_points=np.where(np.eye(4, 3) > 0, np.nan,
                                                            SAFE.control_points))
    with pytest.raises(InputError, match="finite"):
        check_plan(WORLD, nan)


def test_2d_plans_are_checked_exactly_per_segment():
    world = World2D(name="a", bounds_min=(0, 0), bounds_max=(60, 40), obstacles=(Circle(30, 20, 5),),
                    start=(2, 20), goal=(58, 20), safe_distance_m=1.0)
    through = WaypointPlan(world=world, waypoints=[world.start, world.goal])
    assert not check_plan(world, through).passed
    around = WaypointPlan(world=world, waypoints=[world.start, (30, 27), world.goal])
    pc = check_plan(world, around)
    assert pc.passed and pc.min_clearance_m == pytest.approx(
        geometry.segment_clearance_2d(world, np.array([world.start, (30, 27)]),
                                      np.array([(30, 27), world.goal])).min())


def test_the_report_states_the_mesh_bound_it_used_and_where():
    flown = _flown(SAFE)
    base = _log(WORLD, flown)
    bound = np.full(base.sample_step.size, 0.01)
    k = base.sample_step.size // 3
    bound[k] = 0.08  # a loose tile under one sample, within the probe range of the ball
    base.clearance_sim[k] = min(base.clearance_sim[k], 12.0)
    rep = judge(WORLD, SAFE, _log(WORLD, flown, mesh_bound=bound,
                                  clearance_sim=base.clearance_sim))
    assert rep.mesh_error_bound_m == pytest.approx(0.08)
    assert rep.mesh_error_bound_at == pytest.approx(flown[base.sample_step[k]].tolist())
