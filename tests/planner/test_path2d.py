"""The SE-line model: frame, bounds, a known path's length and intersections, the kernel against
the independent worlds.geometry check, the encoding optimum, and planned paths being clear."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from kernel.files import InputError
from planner.paths.exact2d import shortest_path_world
from planner.paths.path2d import SEFrame, SELineProblem, check_path, plan_path2d
from worlds.model import Circle, World2D

coord = st.floats(-500, 500, allow_nan=False)


def _world(seed=3, n=10, ds=1.0):
    rng = np.random.default_rng(seed)
    obs = tuple(Circle(float(x), float(y), float(r))
                for (x, y), r in zip(rng.uniform(15, 85, (n, 2)), rng.uniform(3, 9, n)))
    return World2D(f"rand{seed}", (0, 0), (100, 100), obs, (2, 3), (97, 95), ds)


@given(coord, coord, coord, coord, st.lists(st.tuples(coord, coord), min_size=1, max_size=8))
def test_frame_round_trip_and_axis(sx, sy, ex, ey, pts):
    if np.hypot(ex - sx, ey - sy) < 1e-3:
        return
    f = SEFrame.from_points((sx, sy), (ex, ey))
    P = np.array(pts)
    assert np.allclose(f.to_world(f.to_local(P)), P, atol=1e-9)
    assert np.allclose(f.to_local([sx, sy]), [0, 0], atol=1e-9)
    assert np.allclose(f.to_local([ex, ey]), [f.length_m, 0], atol=1e-9)
    # a rotation: distances are kept
    Q = f.to_local(P)
    assert np.allclose(np.hypot(*(Q - Q[0]).T), np.hypot(*(P - P[0]).T), atol=1e-8)


def test_bounds_are_the_rectangle_on_each_line():
    w = _world()
    pr = SELineProblem(w, 30)
    assert np.all(pr.lb < 0) and np.all(pr.ub > 0)
    for X in (pr.lb, pr.ub):
        W = pr.decode(X)[1:-1]
        on_edge = np.isclose(W, 0, atol=1e-9) | np.isclose(W, 100, atol=1e-9)
        assert on_edge.any(axis=1).all()          # each end lies on the rectangle boundary
        assert np.all((W >= -1e-9) & (W <= 100 + 1e-9))
    # the waypoints stand on the perpendiculars at x'_i = i |SE| / 31
    Q = pr.frame.to_local(pr.decode(np.linspace(-5, 5, 30)))
    assert np.allclose(Q[1:-1, 0], np.arange(1, 31) * pr.frame.length_m / 31)


@pytest.mark.parametrize("y, expected_hits", [(0.0, 2), (3.0, 2), (30.0, 0), (12.5, 0), (6.2, 4)])
def test_known_one_line_path_length_and_intersections(y, expected_hits):
    # S = (0, 0), E = (40, 0), one line at x = 20, circle of radius 5 (+ d_s = 1) at (20, 0)
    w = World2D("one", (-50, -50), (90, 50), (Circle(20.0, 0.0, 5.0),), (0, 0), (40, 0), 1.0)
    pr = SELineProblem(w, n_lines=1, mu=0.5, penalty="paper")
    t = pr.evaluate_terms(np.array([[y]]))
    L = 2 * np.hypot(20.0, y)
    assert t["length_m"][0] == pytest.approx(L)
    # segment S-E1 at distance 20 y / L/2 from the centre: crosses the grown circle twice
    # when that is below 6, once when E1 itself is inside
    dist = 20 * y / np.hypot(20, y)
    hits = 2 if y < 6 else (4 if dist < 6 else 0)
    assert hits == expected_hits
    assert t["n_intersections"][0] == expected_hits
    assert t["fitness_paper"][0] == pytest.approx(L * (1 + 0.5 * expected_hits))
    assert pr.evaluate(np.array([[y]]))[0] == pytest.approx(L * (1 + 0.5 * expected_hits))
    assert (t["min_clearance_m"][0] >= 1.0) == (expected_hits == 0)


def test_depth_penalty_is_continuous_inside_and_zero_outside():
    w = World2D("one", (-50, -50), (90, 50), (Circle(20.0, 0.0, 5.0),), (0, 0), (40, 0), 1.0)
    pr = SELineProblem(w, n_lines=1, mu=0.5, penalty="depth", depth_weight=10.0)
    ys = np.array([[0.0], [1.0], [2.0], [30.0]])
    t = pr.evaluate_terms(ys)
    assert np.all(np.diff(t["violation_m"][:3]) < 0)        # shrinking as E1 moves out
    assert t["violation_m"][3] == 0.0
    assert np.allclose(t["cost"], t["fitness_paper"] + 10.0 * t["violation_m"])


def test_kernel_agrees_with_the_independent_geometry_check():
    w = _world(7, n=14)
    pr = SELineProblem(w, 30)
    rng = np.random.default_rng(0)
    X = pr.initial_population(40, rng) + rng.normal(0, 2, (40, 30))
    X = np.clip(X, pr.lb, pr.ub)
    t = pr.evaluate_terms(X)
    for i in range(len(X)):
        c = check_path(w, pr.decode(X[i]))
        assert c["n_intersections"] == t["n_intersections"][i]
        assert c["min_clearance_m"] == pytest.approx(t["min_clearance_m"][i], abs=1e-9)
        assert c["length_m"] == pytest.approx(t["length_m"][i])
    # the pruned cost (only nearby segment-circle pairs) equals the full one
    assert np.array_equal(pr.evaluate(X), t["cost"])


def test_encode_inverts_decode_and_initial_population_is_in_bounds():
    pr = SELineProblem(_world(), 30)
    rng = np.random.default_rng(1)
    X = pr.initial_population(25, rng)
    assert X.shape == (25, 30)
    assert np.all((X >= pr.lb) & (X <= pr.ub))
    for x in X[:5]:
        assert np.allclose(pr.encode(pr.decode(x)), x, atol=1e-9)
    assert not np.allclose(X[0], X[1])


@pytest.fixture(scope="module")
def plan4():
    return plan_path2d(_world(4), "ibso", 3000, rng=5)


def test_encoding_optimum_is_feasible_and_above_the_exact_optimum(plan4):
    w, exact, eo = plan4.world, plan4.optimum, plan4.encoding
    assert exact.length_m == pytest.approx(shortest_path_world(w).length_m)
    assert eo.feasible
    assert check_path(w, eo.waypoints)["feasible"]
    assert exact.length_m <= eo.length_m <= exact.length_m * 1.01
    # and it is a local optimum: nudging any waypoint either collides or lengthens the path
    pr = SELineProblem(w, 30)
    for i in range(30):
        for s in (-1e-3, 1e-3):
            x = eo.x.copy()
            x[i] += s
            t = pr.evaluate_terms(x[None])
            assert t["min_clearance_m"][0] < w.safe_distance_m or t["length_m"][0] >= eo.length_m - 1e-9


def test_plans_are_reproducible_and_never_shorter_than_the_optimum(plan4):
    a = plan4
    b = plan_path2d(a.world, "ibso", 3000, rng=5, reference=False)
    assert np.array_equal(a.waypoints, b.waypoints)
    # the plain optimizer: seeds differ (with the corridor stages both may reach the optimum)
    c = plan_path2d(a.world, "ibso", 3000, rng=5, reference=False, corridors=False)
    e = plan_path2d(a.world, "ibso", 3000, rng=6, reference=False, corridors=False)
    assert not np.array_equal(c.waypoints, e.waypoints) and c.result.n_evals == 3000
    assert a.result.n_evals + a.polish_evals <= 3000 and a.result.seed == 5
    if a.feasible:
        assert a.length_m >= a.optimum_length_m * (1 - 1e-9)
    d = a.to_dict()
    assert d["kind"] == "path2d" and len(d["waypoints"]) == 32
    assert d["waypoints"][0] == list(a.world.start) and d["waypoints"][-1] == list(a.world.goal)
    assert d["gap_percent"] == pytest.approx(100 * (a.length_m / a.optimum_length_m - 1))
    assert d["encoding_optimum_m"] == pytest.approx(a.encoding.length_m)


def test_bad_model_settings_are_input_errors():
    w = _world()
    for kw in ({"n_lines": 0}, {"mu": -1.0}, {"penalty": "x"}, {"init": "x"}):
        with pytest.raises(InputError):
            SELineProblem(w, **kw)


@pytest.mark.parametrize("name", ["2d-a", "2d-b"])
def test_planned_paths_on_the_cases_are_collision_free(name):
    from worlds import geometry
    from worlds.cases import case

    w = case(name)
    plan = plan_path2d(w, "ibso", 20000, rng=1, reference=False)
    W = plan.waypoints
    # independent check: exact segment clearance from worlds.geometry, and a dense sampling
    assert geometry.segment_clearance_2d(w, W[:-1], W[1:]).min() >= w.safe_distance_m - 1e-9
    t = np.linspace(0, 1, 200)[:, None, None]
    dense = (W[:-1] + t * (W[1:] - W[:-1])).reshape(-1, 2)
    assert geometry.clearance_2d(w, dense).min() >= w.safe_distance_m - 1e-9
    assert plan.feasible


def test_polish_never_worsens_a_feasible_path_and_counts_its_evaluations(plan4):
    from planner.paths.path2d import polish

    w = plan4.world
    pr = SELineProblem(w, 30)
    x0 = pr.encode(plan4.waypoints)
    t0 = pr.evaluate_terms(x0[None])
    x1, n = polish(pr, x0)
    t1 = pr.evaluate_terms(x1[None])
    assert n > 0
    assert np.all((x1 >= pr.lb) & (x1 <= pr.ub))
    if t0["min_clearance_m"][0] >= w.safe_distance_m:
        assert t1["min_clearance_m"][0] >= w.safe_distance_m - 1e-9
        assert t1["length_m"][0] <= t0["length_m"][0] + 1e-12
    # from the encoding optimum's own neighbourhood it lands on (about) the encoding optimum
    x2, _ = polish(pr, plan4.encoding.x + 0.05)
    assert pr.evaluate_terms(x2[None])["length_m"][0] == pytest.approx(plan4.encoding.length_m,
                                                                        rel=1e-4)
