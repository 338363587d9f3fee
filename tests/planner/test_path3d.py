"""3D path encoding, cost and certification; planning a built-in case end to end."""
from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from kernel.files import InputError
from planner.paths.path3d import Path3DProblem, certify, plan_path, write_plan
from planner.paths.plan import load_plan
from worlds import geometry
from worlds.model import Cylinder, Peak, Sphere, World3D


def mountain_world(**kw) -> World3D:
    """One tall peak in the middle of the straight start-goal line."""
    return World3D(name="mountain", bounds_min=(0, 0, 0), bounds_max=(200, 200, 200),
                   peaks=(Peak(100, 100, 150, 25, 25),), threats=(), start=(10, 100, 40),
                   goal=(190, 100, 40), safe_distance_m=5.0, **kw)


def gap_world() -> World3D:
    """Two tall cylinders with a 40 m gap on the start-goal line."""
    return World3D(name="gap", bounds_min=(0, 0, 0), bounds_max=(200, 200, 100), peaks=(),
                   threats=(Cylinder(100, 70, 30, 0, 100), Cylinder(100, 170, 30, 0, 100)),
                   start=(10, 120, 50), goal=(190, 120, 50), safe_distance_m=5.0)


@given(arrays(float, (4, 18), elements=st.floats(-1e3, 1e3)), st.integers(2, 6))
def test_encoding_pins_start_goal_and_stays_in_the_box(raw, n):
    world = mountain_world()
    prob = Path3DProblem(world, n_ctrl=n)
    X = np.clip(np.resize(raw, (4, prob.n_var)), prob.lb, prob.ub)
    ctrl = prob.decode(X)
    assert ctrl.shape == (4, n + 2, 3)
    np.testing.assert_array_equal(ctrl[:, 0], np.broadcast_to(world.start, (4, 3)))
    np.testing.assert_array_equal(ctrl[:, -1], np.broadcast_to(world.goal, (4, 3)))
    np.testing.assert_allclose(prob.encode(ctrl), X)           # inverse map
    pts = prob.B @ ctrl                                        # the curve: convex hull of the box
    assert np.all(pts >= np.asarray(world.bounds_min) - 1e-9)
    assert np.all(pts <= np.asarray(world.bounds_max) + 1e-9)
    # the encoding of any polygon lands in the box
    Y = prob.encode(np.resize(raw, (4, n + 2, 3)))
    assert np.all(Y >= prob.lb) and np.all(Y <= prob.ub)


def test_initial_population_is_in_bounds_and_reproducible():
    prob = Path3DProblem(mountain_world())
    A = prob.initial_population(30, np.random.default_rng(3))
    B = prob.initial_population(30, np.random.default_rng(3))
    np.testing.assert_array_equal(A, B)
    assert A.shape == (30, prob.n_var)
    assert np.all(A >= prob.lb) and np.all(A <= prob.ub)


def straight(world, n=4):
    return np.linspace(world.start, world.goal, n + 2)


def test_straight_line_through_a_mountain_is_infeasible_and_penalised():
    world = mountain_world()
    prob = Path3DProblem(world, n_ctrl=4)
    line = straight(world)
    cert = certify(world, line)
    assert not cert.feasible and cert.min_clearance_m < 0
    over = line.copy()
    over[1:-1, 2] = 200.0                                      # fly far above the summit
    assert certify(world, over).feasible
    terms = prob.evaluate_terms(prob.encode(np.stack([line, over])))
    assert terms["violation"][0] > 0 and terms["violation"][1] == 0
    assert terms["cost"][0] > terms["cost"][1]                 # the penalty outweighs the detour
    assert terms["length"][0] < terms["length"][1]


def test_penalty_grows_with_the_violation():
    world = mountain_world()
    prob = Path3DProblem(world, n_ctrl=4)
    polys = []
    for z in (60.0, 100.0, 140.0, 175.0):                      # lift the middle progressively
        P = straight(world)
        P[1:-1, 2] = z
        polys.append(P)
    terms = prob.evaluate_terms(prob.encode(np.stack(polys)))
    viol = terms["violation_area"]
    assert np.all(np.diff(viol[viol > 0]) < 0)
    assert np.all(np.diff(terms["cost"][:3]) < 0)


def test_path_threading_a_gap_is_feasible():
    world = gap_world()
    cert = certify(world, straight(world))
    assert cert.feasible
    # clearance of the gap line: 120 is 20 m from both cylinder surfaces; the nearest sample
    # is within 1 m (spacing <= 2 m) of the gap's centre, where the clearance is < 20.01 m
    assert 20.0 - 1e-6 <= cert.min_clearance_m < 20.01
    assert cert.lower_bound_m >= world.safe_distance_m


@given(arrays(float, (6, 3), elements=st.floats(-200.0, 200.0)), st.integers(0, 2),
       st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_the_certificate_arc_bound_is_never_below_the_arc_length(ctrl, span, a, b):
    """The bound certify uses between two samples of one knot span (speed bound or the
    piece's Bezier control polygon) is at least the arc length (fine quadrature)."""
    from planner.paths.bspline import ClampedBSpline
    from planner.paths.path3d import _piece_arc_bound

    spline = ClampedBSpline(6, 3)
    m = spline.n_spans
    lo, hi = sorted((a, b))
    u = (span + np.array([lo, hi])) / m
    fine = np.linspace(u[0], u[1], 2001)
    arc = np.linalg.norm(np.diff(spline.evaluate(ctrl, fine), axis=0), axis=1).sum()
    bound = _piece_arc_bound(u, spline.evaluate(ctrl, u), spline.evaluate(ctrl, u, deriv=1),
                             spline.speed_bound_per_span(ctrl), m)
    assert bound[0] >= arc - 1e-9 * max(1.0, arc)


def test_dense_check_catches_a_violation_between_optimizer_samples():
    """A thin sphere placed between two optimizer samples: the samples see nothing, the
    certification does."""
    base = gap_world()
    prob = Path3DProblem(base, n_ctrl=4, spacing_m=40.0)
    ctrl = straight(base)
    pts = prob.B @ ctrl
    j = int(np.argmax(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    mid = (pts[j] + pts[j + 1]) / 2
    half = np.linalg.norm(pts[j + 1] - pts[j]) / 2
    r = half - base.safe_distance_m - 1.0
    assert r > 1.0
    world = World3D(name="needle", bounds_min=base.bounds_min, bounds_max=base.bounds_max,
                    peaks=(), threats=base.threats + (Sphere(*mid, r),), start=base.start,
                    goal=base.goal, safe_distance_m=base.safe_distance_m)
    d_samples = geometry.clearance(world, pts)
    assert d_samples.min() >= world.safe_distance_m            # every optimizer sample is clear
    assert half - r > world.safe_distance_m
    cert = certify(world, ctrl)
    assert not cert.feasible
    assert cert.min_clearance_m < 0                            # a sample inside the sphere


def test_plan_case1_small_budget_is_feasible_and_the_file_loads_back(tmp_path):
    import worlds

    world = worlds.case("case1")
    plan = plan_path(world, "pso", evals=1200, rng=7)
    assert plan.feasible
    assert plan.min_clearance_m >= world.safe_distance_m
    straight_len = np.linalg.norm(np.subtract(world.goal, world.start))
    assert straight_len < plan.length_m < 1.6 * straight_len
    assert plan.n_evals == 1200
    path = write_plan(plan, tmp_path)
    d = load_plan(path)
    assert d.kind == "path3d" and d.feasible is True and d.seed == 7
    assert d.world == world
    np.testing.assert_allclose(d.control_points, plan.control_points)
    np.testing.assert_allclose(d.control_points[0], world.start)
    again = plan_path(world, "pso", evals=1200, rng=7)           # same seed, same plan
    np.testing.assert_array_equal(again.control_points, plan.control_points)
    cert = certify(world, d.control_points)
    assert cert.feasible and cert.min_clearance_m == pytest.approx(d.min_clearance_m)


def test_load_plan_rejects_bad_files_naming_the_field(tmp_path):
    bad = tmp_path / "p.json"
    bad.write_text(json.dumps({"kind": "tour"}))
    with pytest.raises(InputError, match="kind"):
        load_plan(bad)
    import worlds

    w = worlds.to_dict(worlds.case("case1"))
    bad.write_text(json.dumps({"kind": "path3d", "world": w, "degree": 3, "knots": [0, 1],
                               "control_points": [[0, 0, 0]] * 5, "length_m": 1,
                               "min_clearance_m": 1, "feasible": True}))
    with pytest.raises(InputError, match="knots"):
        load_plan(bad)
    bad.write_text("{not json")
    with pytest.raises(InputError, match="invalid JSON"):
        load_plan(bad)


def test_bad_inputs_raise():
    with pytest.raises(InputError, match="n_ctrl"):
        Path3DProblem(mountain_world(), n_ctrl=1)
    with pytest.raises(InputError, match="evals"):
        plan_path(mountain_world(), "random", evals=0)


def test_reference_band_brackets_the_exact_detour_around_a_sphere():
    """Shortest path around a sphere inflated by d_s: two tangents and a great-circle arc."""
    from planner.paths.reference3d import elastic_band, polyline_feasible

    r, d_s = 30.0, 5.0
    world = World3D(name="ball", bounds_min=(0, 0, 0), bounds_max=(300, 200, 300), peaks=(),
                    threats=(Sphere(150, 100, 150, r),), start=(20, 100, 150),
                    goal=(280, 100, 150), safe_distance_m=d_s)
    A, B, O = (np.asarray(p, float) for p in (world.start, world.goal, (150, 100, 150)))
    R = r + d_s
    a, b = np.linalg.norm(A - O), np.linalg.norm(B - O)
    theta = np.arccos(np.dot(A - O, B - O) / (a * b))
    exact = (np.sqrt(a * a - R * R) + np.sqrt(b * b - R * R)
             + R * (theta - np.arccos(R / a) - np.arccos(R / b)))
    route = np.array([A, (150, 160, 150), B])                  # one side of the sphere
    up = elastic_band(world, route, n_vertices=100, margin_m=0.1)  # > ell^2 / (8 R) = 0.026
    lo = elastic_band(world, up, n_vertices=100, margin_m=0.0)
    L_up = np.linalg.norm(np.diff(up, axis=0), axis=1).sum()
    L_lo = np.linalg.norm(np.diff(lo, axis=0), axis=1).sum()
    assert polyline_feasible(world, up)[0]
    assert L_lo <= exact + 1e-6 < L_up + 1e-6
    assert L_up - exact < 0.002 * exact


def test_a_plan_the_fast_field_passes_but_the_exact_rule_fails_is_not_feasible(monkeypatch):
    """The optimizer sees a fast field that reads every point clear; the straight line it then
    returns cuts through the mountain, and only the exact certification may say so."""
    from worlds import field as wfield

    world = mountain_world()
    monkeypatch.setattr(wfield.ClearanceField, "clearance",
                        lambda self, points: np.full(np.asarray(points).shape[0], 1e3))
    # the search alone (the stages after it would repair the path with the exact clearance)
    plan = plan_path(world, "ibso", evals=400, rng=0, stages=())
    assert plan.terms["min_clearance"] >= world.safe_distance_m     # the field said: clear
    ctrl = plan.control_points
    exact = geometry.clearance(world, plan.curve(np.linspace(0, 1, 400)))
    assert exact.min() < world.safe_distance_m                      # the truth: it is not
    assert not plan.feasible and not certify(world, ctrl).feasible


def test_field_and_exact_costs_agree_within_the_field_bound():
    world = mountain_world()
    fast = Path3DProblem(world, clearance="field")
    slow = Path3DProblem(world, clearance="exact")
    X = fast.initial_population(40, np.random.default_rng(5))
    a, b = fast.evaluate_terms(X), slow.evaluate_terms(X)
    np.testing.assert_allclose(a["length"], b["length"])
    # the smallest sampled clearance: within the field's Lipschitz bound (terrain) or exact
    bound = fast.field.h * np.sqrt(3) / 2 + fast.field.node_tol_m
    clipped = np.clip(b["min_clearance"], -fast.field.below_m, fast.field.cap_m)
    assert np.all(np.abs(a["min_clearance"] - clipped) <= bound + 1e-9)
