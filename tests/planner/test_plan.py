"""Plan objects (planner.paths.plan): round trips of both kinds, versions, kinds and the checks
on load (one InputError naming the file and the field)."""
from __future__ import annotations

import json

import numpy as np
import pytest

import worlds
from kernel.files import InputError
from planner.core.result import History
from planner.paths.bspline import ClampedBSpline
from planner.paths.plan import (
    SCHEMA_VERSION,
    BSplinePlan,
    WaypointPlan,
    knot_problem,
    load_plan,
    plan_from_dict,
)


@pytest.fixture(scope="module")
def plan3d() -> BSplinePlan:
    w = worlds.case("case1")
    ctrl = np.linspace(w.start, w.goal, 5)
    ctrl[1:-1, 2] += 40.0
    history = History(np.array([10, 20]), np.array([np.inf, 812.5]), np.array([900.0, 850.0]))
    return BSplinePlan(world=w, control_points=ctrl, knots=ClampedBSpline(5).knots, degree=3,
                       length_m=800.0, min_clearance_m=12.5, clearance_lower_bound_m=12.0,
                       feasible=True, optimizer="pso", seed=4, n_evals=20, wall_time_s=0.5,
                       history=history, info={"n_ctrl": 3, "terms": {"length": 800.0}})


@pytest.fixture(scope="module")
def plan2d() -> WaypointPlan:
    w = worlds.case("2d-a")
    W = np.array([w.start, (np.add(w.start, w.goal) / 2 + 3), w.goal], float)
    return WaypointPlan(world=w, waypoints=W, length_m=float(np.linalg.norm(np.diff(W, axis=0),
                                                                              axis=1).sum()),
                        min_clearance_m=0.5, feasible=False, optimizer="ibso", seed=1,
                        info={"gap_percent": 1.5, "model": {"n_lines": 1}})


def _same(a, b):
    assert type(a) is type(b) and a.world == b.world
    for name in ("length_m", "min_clearance_m", "feasible", "optimizer", "seed", "n_evals",
                 "wall_time_s"):
        assert getattr(a, name) == getattr(b, name), name
    assert a.info == b.info


@pytest.mark.parametrize("which", ["plan3d", "plan2d"])
def test_plans_round_trip_through_files(request, tmp_path, which):
    plan = request.getfixturevalue(which)
    d = json.loads(json.dumps(plan.to_dict()))
    assert d["schema_version"] == SCHEMA_VERSION and d["kind"] == plan.kind
    path = plan.save(tmp_path / "plan.json")
    back = load_plan(path)
    _same(back, plan)
    assert back.to_dict() == d
    if isinstance(plan, BSplinePlan):
        np.testing.assert_array_equal(back.control_points, plan.control_points)
        np.testing.assert_array_equal(back.knots, plan.knots)
        np.testing.assert_array_equal(back.history.best, plan.history.best)  # inf survives
        assert back.clearance_lower_bound_m == 12.0
    else:
        np.testing.assert_array_equal(back.waypoints, plan.waypoints)
        assert back.history is None


def test_the_curve_starts_and_ends_at_the_end_control_points(plan3d):
    a, b = plan3d.endpoints
    np.testing.assert_allclose(a, plan3d.control_points[0], atol=1e-9)
    np.testing.assert_allclose(b, plan3d.control_points[-1], atol=1e-9)
    dense = plan3d.dense_points(1.0)
    assert np.linalg.norm(np.diff(dense, axis=0), axis=1).max() <= 1.0


def test_old_files_without_schema_version_load_and_newer_versions_do_not(plan3d):
    d = plan3d.to_dict()
    del d["schema_version"]
    _same(plan_from_dict(d, "old.json"), plan3d)
    for bad in (2, "1", 1.0):
        with pytest.raises(InputError, match=r"new\.json: field 'schema_version'"):
            plan_from_dict({**plan3d.to_dict(), "schema_version": bad}, "new.json")


def test_a_wrong_kind_is_an_error(tmp_path, plan3d, plan2d):
    path = plan2d.save(tmp_path / "p2.json")
    with pytest.raises(InputError, match=r"p2\.json: field 'kind': expected 'path3d'"):
        load_plan(path, kind="path3d")
    with pytest.raises(InputError, match="field 'kind'"):
        BSplinePlan.from_dict(plan2d.to_dict(), "x")
    for kind in ("tour", None, 3):
        with pytest.raises(InputError, match="field 'kind'"):
            plan_from_dict({**plan3d.to_dict(), "kind": kind}, "x")
    d = plan3d.to_dict()
    del d["kind"]
    with pytest.raises(InputError, match="field 'kind': missing"):
        plan_from_dict(d, "x")
    # a 3D plan over a 2D world
    with pytest.raises(InputError, match="field 'world'"):
        plan_from_dict({**plan3d.to_dict(), "world": worlds.to_dict(plan2d.world)}, "x")


@pytest.mark.parametrize("knots, what", [
    ([0, 0, 0, 0, 0.5, 1, 1, 1], "len"),                     # one short
    ([0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9, 1.0], "clamped"),  # uniform, unclamped
    ([0, 0, 0, 0, 0.6, 0.4, 1, 1, 1], "non-decreasing"),
    ([1, 1, 1, 1, 1, 1, 1, 1, 1], "positive range"),
    ([0, 0, 0, 0, None, 1, 1, 1, 1], "finite"),
])
def test_invalid_knots_are_refused_on_load(plan3d, knots, what):
    with pytest.raises(InputError, match=f"p.json: field 'knots': .*{what}"):
        plan_from_dict({**plan3d.to_dict(), "knots": knots}, "p.json")


@pytest.mark.parametrize("field, value", [
    ("control_points", [[0, 0, 0]] * 3),            # too few for degree 3
    ("control_points", [[0, 0, float("nan")]] * 5),
    ("control_points", [[0, 0, 1e300]] * 5),
    ("control_points", [[0, 0, 10**400]] * 5),
    ("control_points", "abc"),
    ("degree", "3"),
    ("degree", True),
    ("world", "case1"),
    ("world", [1, 2]),
    ("feasible", "yes"),
    ("seed", 1.5),
    ("length_m", "long"),
    ("history", {"n_evals": 3}),
])
def test_bad_fields_give_one_line_naming_file_and_field(plan3d, field, value):
    with pytest.raises(InputError) as exc:
        plan_from_dict({**plan3d.to_dict(), field: value}, "p.json")
    msg = str(exc.value)
    assert msg.startswith("p.json") and field in msg and "\n" not in msg


def test_bad_waypoints_are_refused(plan2d):
    for W in ([[0, 0]], [[0, 0, 0], [1, 1, 1]], [[0, 0], [float("inf"), 1]]):
        with pytest.raises(InputError, match="field 'waypoints'"):
            plan_from_dict({**plan2d.to_dict(), "waypoints": W}, "p.json")


def test_knot_problem_accepts_the_planners_knots():
    for n in (4, 5, 9):
        assert knot_problem(ClampedBSpline(n).knots, n, 3) is None
    assert "len" in knot_problem(ClampedBSpline(5).knots, 6, 3)


@pytest.mark.parametrize("knots", [list(np.linspace(0, 1, 9)),           # unclamped
                                   [0, 0, 0, 0, 0.7, 0.3, 1, 1, 1]])     # decreasing
def test_plan_export_refuses_invalid_knots_and_writes_nothing(tmp_path, capsys, plan3d, knots):
    from ibso.main import main as ibso

    path = tmp_path / "plan.json"
    path.write_text(json.dumps({**plan3d.to_dict(), "knots": knots}))
    out = tmp_path / "m.plan"
    assert ibso(["plan", "export", str(path), "--format", "qgc-plan", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ibso: error:") and "knots" in err and "\n" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]
