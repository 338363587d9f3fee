"""B-spline properties: identical to scipy's BSpline, clamped ends, partition of unity, bounds."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.interpolate import BSpline

from planner.paths.bspline import ClampedBSpline, basis_matrix, clamped_uniform_knots, polyline_length

coords = st.floats(-500, 500, allow_nan=False, allow_infinity=False)


@st.composite
def control_polygons(draw, dim=3):
    n = draw(st.integers(4, 14))
    degree = draw(st.integers(1, 3)) if draw(st.booleans()) else 3
    P = draw(arrays(float, (n, dim), elements=coords))
    return degree, P


@given(control_polygons(), st.integers(0, 3))
def test_matches_scipy_values_and_derivatives(case, deriv):
    degree, P = case
    spline = ClampedBSpline(len(P), degree)
    u = np.linspace(0.0, 1.0, 57)
    ref = BSpline(spline.knots, P, degree)(u, nu=deriv)
    got = spline.evaluate(P, u, deriv=deriv)
    scale = 1.0 + np.abs(P).max() * (spline.n_spans * degree) ** deriv
    np.testing.assert_allclose(got, ref, atol=1e-9 * scale, rtol=1e-9)


@given(control_polygons())
def test_clamped_ends_partition_of_unity_and_convex_hull(case):
    degree, P = case
    spline = ClampedBSpline(len(P), degree)
    u = spline.params(7)
    B = spline.design(u)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-12)
    assert B.min() >= -1e-15
    C = spline.evaluate(P, u)
    np.testing.assert_allclose(C[0], P[0], atol=1e-9)
    np.testing.assert_allclose(C[-1], P[-1], atol=1e-9)
    assert np.all(C >= P.min(axis=0) - 1e-9) and np.all(C <= P.max(axis=0) + 1e-9)


@given(arrays(float, (5, 7, 3), elements=coords))
def test_population_evaluation_equals_one_by_one(P):
    spline = ClampedBSpline(7)
    u = spline.params(9)
    batch = spline.evaluate(P, u)
    assert batch.shape == (5, u.size, 3)
    for s in range(5):
        np.testing.assert_allclose(batch[s], spline.evaluate(P[s], u), atol=1e-9)


@given(arrays(float, (8, 3), elements=st.floats(-100, 100)))
def test_speed_bound_holds_on_every_span(P):
    spline = ClampedBSpline(8)
    per = 40
    speed = np.linalg.norm(spline.evaluate(P, spline.params(per), deriv=1), axis=1)
    bound = spline.speed_bound_per_span(P)
    for j in range(spline.n_spans):
        assert speed[j * per:(j + 1) * per + 1].max() <= bound[j] * (1 + 1e-12) + 1e-9


def test_arc_length_of_a_straight_line_and_a_smooth_curve():
    spline = ClampedBSpline(6)
    P = np.linspace([0.0, 0.0, 0.0], [30.0, 40.0, 120.0], 6)
    assert spline.arc_length(P) == pytest.approx(130.0, rel=1e-12)
    Q = np.array([[0, 0, 0], [10, 30, 5], [40, 35, 0], [60, 0, 10], [90, 10, 0], [100, 40, 0]], float)
    dense = polyline_length(spline.evaluate(Q, np.linspace(0, 1, 200001)))
    assert spline.arc_length(Q, n_gauss=16) == pytest.approx(dense, rel=1e-8)
    assert polyline_length(spline.evaluate(Q, spline.params(4))) <= dense


def test_knots_and_bad_arguments():
    t = clamped_uniform_knots(6, 3)
    np.testing.assert_allclose(t, [0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1])
    with pytest.raises(ValueError, match="at least 4 control points"):
        clamped_uniform_knots(3, 3)
    with pytest.raises(ValueError, match="knot range"):
        basis_matrix([1.5], t, 3)
    with pytest.raises(ValueError, match="expected 6 control points"):
        ClampedBSpline(6).evaluate(np.zeros((5, 3)), [0.5])
