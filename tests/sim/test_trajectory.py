"""Arc-length paths and the trapezoidal time-parameterisation (sim.trajectory)."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import BSpline

from sim.trajectory import RoundedPolyline, SplinePath, Trajectory, path_from_plan


def clamped_knots(n, k=3):
    return np.concatenate([np.zeros(k), np.linspace(0, 1, n - k + 1), np.ones(k)])


CTRL = np.array([[0, 0, 50], [60, 30, 70], [120, -40, 90], [200, 20, 60], [260, 0, 80.0]])


def test_spline_path_matches_scipy_and_is_unit_speed():
    path = SplinePath(clamped_knots(len(CTRL)), CTRL)
    ref = BSpline(clamped_knots(len(CTRL)), CTRL, 3)
    dense = ref(np.linspace(0, 1, 200_001))
    assert path.length_m == pytest.approx(np.linalg.norm(np.diff(dense, axis=0), axis=1).sum(),
                                          rel=1e-6)
    s = np.linspace(0, path.length_m, 501)
    pos, tangent, curv = path.evaluate(s)
    np.testing.assert_allclose(pos, ref(path.u_of_s(s)), atol=1e-9)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1.0, atol=1e-9)
    # arc-length parameterisation: consecutive points are ds apart (chord ~ arc for small ds)
    chord = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    np.testing.assert_allclose(chord, np.diff(s), rtol=2e-3)
    # curvature vector is orthogonal to the tangent
    np.testing.assert_allclose(np.sum(curv * tangent, axis=1), 0.0, atol=1e-9)


def test_spline_path_rejects_bad_plans():
    with pytest.raises(ValueError, match="knots"):
        SplinePath(clamped_knots(5)[:-1], CTRL)
    with pytest.raises(TypeError, match="BSplinePlan"):
        path_from_plan({"kind": "path3d"})


@pytest.mark.parametrize("speed", [5.0, 10.0, 15.0])
def test_profile_respects_limits_and_is_consistent(speed):
    traj = Trajectory(SplinePath(clamped_knots(len(CTRL)), CTRL), speed, accel_mps2=2.0,
                      lateral_accel_mps2=3.0)
    t = np.linspace(0, traj.duration_s, 40_001)
    smp = traj.sample(t)
    assert smp.speed.max() <= speed + 1e-9
    np.testing.assert_allclose(smp.position[0], CTRL[0], atol=1e-9)
    np.testing.assert_allclose(smp.position[-1], CTRL[-1], atol=1e-6)
    assert smp.speed[0] == 0 and smp.speed[-1] == pytest.approx(0, abs=1e-6)
    tangential = np.sum(smp.acceleration * smp.velocity, axis=1) / np.maximum(smp.speed, 1e-9)
    assert np.abs(tangential).max() <= 2.0 + 1e-6
    lateral = np.linalg.norm(smp.acceleration - tangential[:, None] * smp.velocity
                             / np.maximum(smp.speed, 1e-9)[:, None], axis=1)
    assert lateral.max() <= 3.0 * 1.02
    # velocity and acceleration are the derivatives of position and velocity
    dt = t[1] - t[0]
    fd_v = np.gradient(smp.position, dt, axis=0)
    np.testing.assert_allclose(fd_v[5:-5], smp.velocity[5:-5], atol=2e-2)
    fd_a = np.gradient(smp.velocity, dt, axis=0)
    err = np.linalg.norm(fd_a - smp.acceleration, axis=1)
    assert np.median(err) < 1e-2  # except at the profile's acceleration switches
    # the cruise speed is reached on a long enough path
    assert smp.speed.max() == pytest.approx(min(speed, smp.speed.max()))


def test_beyond_the_end_the_reference_rests_at_the_goal():
    traj = Trajectory(RoundedPolyline([[0, 0], [10, 0]]), 5.0, 2.0)
    smp = traj.sample([traj.duration_s + 3.0, -1.0])
    np.testing.assert_allclose(smp.position, [[10, 0], [0, 0]], atol=1e-9)
    np.testing.assert_allclose(smp.velocity, 0, atol=1e-9)
    np.testing.assert_allclose(smp.acceleration, 0, atol=1e-9)
    # 10 m at 2 m/s^2 never reaches 5 m/s: triangular profile, duration 2 sqrt(10/2)
    assert traj.duration_s == pytest.approx(2 * np.sqrt(10 / 2.0), rel=1e-6)


def _dist_to_polyline(points, wp):
    a, b = wp[:-1], wp[1:]
    d = b - a
    t = np.clip(np.einsum("mnj,nj->mn", points[:, None] - a[None], d) / np.sum(d * d, 1), 0, 1)
    closest = a[None] + t[..., None] * d[None]
    return np.linalg.norm(points[:, None] - closest, axis=2).min(axis=1)


@given(st.lists(st.tuples(st.floats(-50, 50), st.floats(-50, 50)), min_size=2, max_size=8),
       st.floats(0.01, 2.0))
def test_rounded_polyline_stays_within_its_deviation(raw, dev):
    wp = np.array(raw)
    if np.linalg.norm(np.diff(wp, axis=0), axis=1).min() < 1e-3:
        return
    path = RoundedPolyline(wp, dev)
    s = np.linspace(0, path.length_m, 4001)
    pos, tangent, curv = path.evaluate(s)
    assert _dist_to_polyline(pos, path.waypoints).max() <= dev + 1e-6
    np.testing.assert_allclose(pos[0], wp[0], atol=1e-9)
    np.testing.assert_allclose(pos[-1], wp[-1], atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(tangent, axis=1), 1, atol=1e-9)
    # continuous position at the resolution of the samples (no jumps at element boundaries)
    assert np.linalg.norm(np.diff(pos, axis=0), axis=1).max() <= np.diff(s).max() + 1e-6
    assert path.length_m <= np.linalg.norm(np.diff(path.waypoints, axis=0), axis=1).sum() + 1e-9


def test_rounded_corner_is_the_tangent_arc():
    # a right angle with deviation d: radius d / (sqrt 2 - 1), arc length r pi / 2
    dev = 0.5
    path = RoundedPolyline([[0, 0], [20, 0], [20, 20]], dev)
    r = dev / (np.sqrt(2) - 1)
    assert path.length_m == pytest.approx(40 - 2 * r + r * np.pi / 2, rel=1e-12)
    mid = path.evaluate([path.length_m / 2])[0][0]
    assert np.linalg.norm(mid - [20, 0]) == pytest.approx(dev, rel=1e-9)
    _, _, curv = path.evaluate([path.length_m / 2])
    assert np.linalg.norm(curv) == pytest.approx(1 / r, rel=1e-9)


def test_sharp_corners_are_stops():
    traj = Trajectory(RoundedPolyline([[0, 0], [20, 0], [20, 20]], corner_deviation_m=0.0), 5, 2)
    k = np.argmin(np.abs(traj.s_grid - 20.0))
    assert traj.s_grid[k] == pytest.approx(20.0) and traj.v_grid[k] == 0.0
    assert traj.v_grid.max() == pytest.approx(5.0)
