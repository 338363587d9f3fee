"""Mission planning: joined routes, deconfliction, and a small mission planned end to end."""
from __future__ import annotations

import json

import numpy as np
import pytest

import worlds
from planner.missions.legs import LegProblem, leg_world, plan_leg, run_tasks, straight_leg
from planner.missions.planfile import MissionPlan
from planner.missions.routes import join_legs
from planner.missions.schedule import deconflict, min_separation
from planner.paths.bspline import basis_matrix
from planner.paths.path3d import certify
from planner.paths.trajectory import SplinePath, Trajectory
from worlds.field import field_key


@pytest.fixture(scope="module")
def case2():
    return worlds.case("case2")


def test_joined_legs_are_the_legs_one_after_another(case2):
    a, b, c = (300.0, 60.0, 400.0), (350.0, 120.0, 420.0), (420.0, 60.0, 400.0)
    legs = [straight_leg(case2, a, b), plan_leg(case2, b, c, evals=200, seed=1,
                                                tangent_start=(1.0, 0.0, 0.0))]
    curve = join_legs(legs, legs[0].world)
    assert curve.knot_problem() is None
    u = np.linspace(0.0, 1.0, 41)
    for i, leg in enumerate(legs):
        assert np.allclose(curve.curve((i + u) / 2), leg.curve(u), atol=1e-9)
    assert np.allclose(curve.curve([0.5])[0], b)
    assert SplinePath(curve.knots, curve.control_points).length_m == pytest.approx(
        sum(leg.length_m for leg in legs), rel=1e-3)


def _straight(a, b, speed=10.0):
    ctrl = np.linspace(a, b, 5)
    knots = np.concatenate([[0.0] * 3, np.linspace(0, 1, 3), [1.0] * 3])
    return Trajectory(SplinePath(knots, ctrl), speed)


def test_take_off_delays_separate_two_vehicles_crossing_at_the_same_time():
    t1 = _straight((0.0, 0.0, 100.0), (200.0, 0.0, 100.0))
    t2 = _straight((100.0, -100.0, 100.0), (100.0, 100.0, 100.0))
    tracks = [t.sample(np.arange(0, t.duration_s, 0.05)).position for t in (t1, t2)]
    assert min_separation(tracks, [0, 0]) < 1.0          # they meet in the middle
    s = deconflict([t1, t2], separation_m=5.0, speed_mps=10.0)
    assert s.min_separation_m >= s.required_m >= 5.0
    assert sorted(s.takeoff_s)[0] == 0.0 and max(s.takeoff_s) > 0.0


def test_every_leg_of_a_world_uses_the_one_clearance_field(case2):
    from worlds.field import ClearanceField

    ab = leg_world(case2, (50.0, 50.0, 200.0), (150.0, 200.0, 250.0))
    cd = leg_world(case2, (300.0, 60.0, 400.0), (420.0, 60.0, 400.0))
    assert LegProblem(ab).field is LegProblem(cd).field is not None
    assert field_key(ab) == field_key(cd) == field_key(case2)
    # what makes sharing right: the field does not depend on the start and the goal
    f, g = ClearanceField(ab, spacing_m=8.0), ClearanceField(cd, spacing_m=8.0)
    assert np.array_equal(f.values, g.values)


def test_a_polished_leg_is_certified_and_no_longer(case2):
    a, b = (50.0, 50.0, 200.0), (150.0, 200.0, 250.0)
    raw = plan_leg(case2, a, b, evals=200, seed=3, try_straight=False)
    polished = plan_leg(case2, a, b, evals=200, seed=3, try_straight=False, polish=True)
    assert polished.feasible and certify(polished.world, polished.control_points).feasible
    assert polished.length_m <= raw.length_m + 1e-9
    assert np.array_equal(polished.control_points[[0, -1]], raw.control_points[[0, -1]])


def test_leg_tasks_do_not_depend_on_the_number_of_processes(case2):
    tasks = [dict(world=case2, a=(50.0, 50.0, 200.0), b=(150.0, 200.0, 250.0), evals=150, seed=s,
                  try_straight=False) for s in (1, 2)]
    one, two = run_tasks(tasks, 1), run_tasks(tasks, 2)
    assert all(np.array_equal(p.control_points, q.control_points) for p, q in zip(one, two))


def test_a_small_mission_visits_every_target_once_on_smooth_certified_routes(small_mission):
    mission, raw = small_mission
    plan = MissionPlan.from_dict(raw)
    visited = sorted(t for r in plan.routes for t in r)
    assert visited == [0, 1, 2, 3]
    assert all(plan.routes)
    assert plan.feasible and sum(plan.lengths_m) >= plan.stats["lower_bound_total_m"] - 1e-6
    for route, path, legs in zip(plan.routes, plan.curves, plan.vehicle_legs):
        n = len(legs)
        nodes = [mission.depot] + [mission.targets[t].position for t in route] + [mission.depot]
        assert np.allclose(path.curve(np.arange(n + 1) / n), nodes, atol=1e-6)
        knots, ctrl = path.knots, path.control_points
        for k in range(1, n):   # the tangent direction is continuous at every target
            eps = 1e-7
            left = basis_matrix([k / n - eps], knots, 3, 1) @ ctrl
            right = basis_matrix([k / n + eps], knots, 3, 1) @ ctrl
            cos = float(left[0] @ right[0] / np.linalg.norm(left) / np.linalg.norm(right))
            assert cos > 1 - 1e-6
    assert plan.schedule["min_separation_planned_m"] >= mission.separation_m


def test_a_mission_plan_file_round_trips_and_names_a_bad_field(small_mission):
    from kernel.files import InputError

    raw = json.loads(json.dumps(small_mission[1]))
    plan = MissionPlan.from_dict(raw)
    assert json.loads(json.dumps(plan.to_dict())) == raw
    assert plan.takeoff_s == [v["takeoff_s"] for v in raw["vehicles"]]
    bad = dict(raw, speed_mps=raw["speed_mps"] + 1)
    with pytest.raises(InputError, match=r"^m\.json: speed_mps: .* differs from mission\.speed_mps"):
        MissionPlan.from_dict(bad, "m.json")
    bad = json.loads(json.dumps(raw))
    bad["vehicles"][1]["route"] = [0, 9]
    with pytest.raises(InputError, match=r"^m\.json: vehicles\[1\]\.route: "):
        MissionPlan.from_dict(bad, "m.json")
