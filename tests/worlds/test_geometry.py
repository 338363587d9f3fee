"""Analytic geometry against brute-force references; signs inside/outside threats; 2D."""
from __future__ import annotations

import functools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from worlds import geometry as g
from worlds import reference
from worlds.model import Circle, Cylinder, Peak, Sphere, World2D, World3D

PEAKS = (Peak(150, 150, 250, 50, 60), Peak(300, 320, 300, 40, 70), Peak(400, 100, 200, 80, 30),
         Peak(200, 220, 180, 30, 90), Peak(100, 350, 350, 15, 120), Peak(380, 420, 220, 150, 20))


def world(combine="max", threats=()):
    return World3D(name="t", bounds_min=(0, 0, 0), bounds_max=(500, 500, 500), peaks=PEAKS,
                   threats=threats, start=(5, 5, 100), goal=(495, 495, 400), combine=combine)


def brute_terrain_distance(w, P):
    """Dense surface samples (2 m grid) + Nelder-Mead polishing from the 6 nearest samples."""
    return reference.brute_terrain_distance(w, P, grid_m=2.0)


def points_above(w, n, rng, max_height=80.0):
    P = rng.uniform([0, 0, 0], [500, 500, 1], (n * 40, 3))
    Z = g.terrain_height(w, P[:, :2])
    P[:, 2] = Z + rng.uniform(0.0, max_height, len(P))
    return P[:n]


@pytest.mark.parametrize("combine", ["max", "sum"])
def test_terrain_distance_matches_brute_force(combine):
    w = world(combine)
    P = points_above(w, 30, np.random.default_rng(3))
    d, vertical, foot = g.terrain_clearance(w, P)
    ref = brute_terrain_distance(w, P)
    # ours is the distance to a real surface point, so it can only beat the reference from below
    assert np.max(np.abs(d - ref)) < 1e-3
    np.testing.assert_allclose(np.linalg.norm(P - foot, axis=1), d, atol=1e-9)
    np.testing.assert_allclose(g.terrain_height(w, foot[:, :2]), foot[:, 2], atol=1e-9)
    assert np.all(d <= vertical + 1e-12)


def test_max_distance_values_below_are_exact_above_are_lower_bounds():
    w = world(threats=(Cylinder(250, 100, 30, 0, 400), Sphere(100, 400, 150, 40)))
    P = np.random.default_rng(5).uniform([0, 0, 0], [500, 500, 450], (3000, 3))
    exact = g.clearance(w, P)
    fast = g.clearance(w, P, max_distance=40.0)
    below = exact < 40.0
    assert below.sum() > 100 and (~below).sum() > 100
    np.testing.assert_allclose(fast[below], exact[below], atol=1e-9)
    assert np.all(fast[~below] <= exact[~below] + 1e-9)
    assert np.all(fast[~below] >= 40.0 - 1e-5)


def test_cylinder_signed_distance_and_nearest_point():
    cyl = Cylinder(100, 100, 20, 50, 150)
    w = World3D(name="c", bounds_min=(0, 0, 0), bounds_max=(500, 500, 500), peaks=(),
                threats=(cyl,), start=(5, 5, 5), goal=(400, 400, 400))
    cases = {(100, 100, 100): -20.0,          # on the axis, mid height: nearest is the side
             (110, 100, 140): -10.0,          # near the top cap
             (130, 100, 100): 10.0,           # beside the side
             (100, 100, 170): 20.0,           # above the top cap
             (100, 100, 30): 20.0,            # below the bottom cap
             (123, 100, 154): 5.0}            # beyond the rim: (3, 4) -> 5
    P = np.array(list(cases), float)
    det = g.clearance_details(w, P)
    expected = np.array(list(cases.values()))
    np.testing.assert_allclose(det.threat, expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(P - det.nearest_point, axis=1), np.abs(expected))
    assert np.all(det.nearest == 0) or np.all(det.distance <= det.terrain)


@given(st.floats(-60, 60), st.floats(-60, 60), st.floats(0, 300))
def test_threat_distance_vs_dense_surface_samples(dx, dy, z):
    cyl = Cylinder(200, 200, 25, 40, 220)
    sph = Sphere(200, 200, 150, 30)
    p = np.array([[200 + dx, 200 + dy, z]])
    for t in (cyl, sph):
        w = World3D(name="c", bounds_min=(0, 0, 0), bounds_max=(500, 500, 500), peaks=(),
                    threats=(t,), start=(5, 5, 5), goal=(400, 400, 400))
        d = g.threat_clearance(w, p)[0][0, 0]
        brute = _surface_tree(t).query(p[0])[0]
        assert abs(abs(d) - brute) < 0.3          # sample spacing ~0.3 m
        if isinstance(t, Cylinder):
            inside = np.hypot(dx, dy) < t.r and t.z_min < z < t.z_max
        else:
            inside = np.linalg.norm(p[0] - (t.x, t.y, t.z)) < t.r
        assert (d < 0) == inside or abs(d) < 1e-9


@functools.cache
def _surface_tree(t):
    return cKDTree(_surface_samples(t))


def _surface_samples(t, step=0.25):
    if isinstance(t, Cylinder):
        th = np.arange(0, 2 * np.pi, step / t.r)
        zs = np.arange(t.z_min, t.z_max + 1e-9, step)
        TH, ZZ = np.meshgrid(th, zs)
        side = np.column_stack([t.x + t.r * np.cos(TH).ravel(), t.y + t.r * np.sin(TH).ravel(), ZZ.ravel()])
        rr = np.arange(0, t.r + 1e-9, step)
        R, TH2 = np.meshgrid(rr, th)
        disk = np.column_stack([t.x + (R * np.cos(TH2)).ravel(), t.y + (R * np.sin(TH2)).ravel()])
        caps = [np.column_stack([disk, np.full(len(disk), z)]) for z in (t.z_min, t.z_max)]
        return np.vstack([side, *caps])
    th = np.arange(0, 2 * np.pi, step / t.r)
    ph = np.arange(0, np.pi + 1e-9, step / t.r)
    TH, PH = np.meshgrid(th, ph)
    return np.column_stack([t.x + t.r * (np.cos(TH) * np.sin(PH)).ravel(),
                            t.y + t.r * (np.sin(TH) * np.sin(PH)).ravel(), t.z + t.r * np.cos(PH).ravel()])


def test_inside_terrain_negative_and_bounded_by_depth():
    w = world()
    xy = np.random.default_rng(2).uniform(0, 500, (500, 2))
    Z = g.terrain_height(w, xy)
    keep = Z > 20
    P = np.column_stack([xy[keep], Z[keep] - 10.0])
    d = g.clearance(w, P)
    assert np.all(d < 0) and np.all(-d <= 10.0 + 1e-12)


def test_details_nearest_obstacle_and_vertical():
    w = world(threats=(Cylinder(250, 100, 30, 0, 400),))
    P = np.array([[250, 100, 200.0], [250, 140, 200.0], [150, 150, 300.0]])
    det = g.clearance_details(w, P)
    assert list(det.nearest) == [0, 0, g.TERRAIN]
    np.testing.assert_allclose(det.vertical, P[:, 2] - g.terrain_height(w, P[:, :2]))
    np.testing.assert_allclose(det.distance, np.minimum(det.terrain, det.threat))
    np.testing.assert_allclose(g.clearance(w, P), det.distance, atol=1e-9)


def test_terrain_gradient_matches_finite_differences():
    for combine in ("max", "sum"):
        w = world(combine)
        xy = np.random.default_rng(1).uniform(0, 500, (200, 2))
        h = 1e-5
        fd = np.column_stack([(g.terrain_height(w, xy + [h, 0]) - g.terrain_height(w, xy - [h, 0])) / (2 * h),
                              (g.terrain_height(w, xy + [0, h]) - g.terrain_height(w, xy - [0, h])) / (2 * h)])
        np.testing.assert_allclose(g.terrain_gradient(w, xy), fd, atol=1e-5)
        assert np.all(np.linalg.norm(fd, axis=1) <= g.max_slope(w) + 1e-6)


# ----------------------------------------------------------------------------- 2D
W2 = World2D(name="m", bounds_min=(0, 0), bounds_max=(10, 10),
             obstacles=(Circle(5, 5, 1.5), Circle(2, 8, 1.0)), start=(0.5, 0.5), goal=(9.5, 9.5))


def test_clearance_2d_signs_and_values():
    P = np.array([[5, 5], [5, 7], [2, 8.5], [9, 1]])
    d, k = g.clearance_2d(W2, P, return_index=True)
    np.testing.assert_allclose(d, [-1.5, 0.5, -0.5, np.hypot(4, 4) - 1.5])
    assert list(k) == [0, 0, 1, 0]


@given(st.lists(st.floats(0, 10), min_size=4, max_size=4))
def test_segment_clearance_and_intersections_vs_dense_sampling(c):
    P0, P1 = np.array([c[:2]]), np.array([c[2:]])
    t = np.linspace(0, 1, 20001)[:, None]
    pts = P0 + t * (P1 - P0)
    dense = g.clearance_2d(W2, pts)
    exact = g.segment_clearance_2d(W2, P0, P1)[0]
    assert exact <= dense.min() + 1e-12
    assert dense.min() - exact <= np.linalg.norm(P1 - P0) / 20000 + 1e-9
    centers = np.array([[o.x, o.y] for o in W2.obstacles])
    radii = np.array([o.r for o in W2.obstacles])
    n = g.segment_circle_intersections(P0, P1, centers, radii)[0]
    # crossings of the boundary seen in the samples (sign changes) equal the count, unless tangent
    sgn_changes = 0
    for j in range(len(radii)):
        dj = np.linalg.norm(pts - centers[j], axis=1) - radii[j]
        if np.min(np.abs(dj)) > 1e-6:
            sgn_changes += int(np.count_nonzero(np.diff(np.sign(dj)) != 0))
        else:
            sgn_changes = None
            break
    if sgn_changes is not None:
        assert n == sgn_changes


def test_segment_circle_intersections_known():
    centers, radii = np.array([[0.0, 0.0]]), np.array([1.0])
    P0 = np.array([[-2, 0], [0, 0], [-2, 1], [-2, 2], [0.5, 0.0]], float)
    P1 = np.array([[2, 0], [2, 0], [2, 1], [2, 2], [0.6, 0.0]], float)
    assert list(g.segment_circle_intersections(P0, P1, centers, radii)) == [2, 1, 1, 0, 0]
