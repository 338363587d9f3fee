"""The fast clearance field against the exact geometry: its stated error bound, threats, memory."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from worlds import geometry
from worlds.field import ClearanceField, grid_shape
from worlds.generate import generate_peaks3d


def small_world(combine: str, seed: int):
    """A 200 m box with steep and broad peaks (both kinds of error) and a few threats."""
    return generate_peaks3d(6, 3, seed, combine=combine, bounds_max=(200.0, 200.0, 200.0),
                            height_m=(60.0, 140.0), sigma_m=(15.0, 40.0),
                            threat_radius_m=(8.0, 15.0), threat_top_m=(80.0, 180.0),
                            safe_distance_m=5.0)


@pytest.fixture(scope="module")
def fields():
    return {c: ClearanceField(small_world(c, 3), spacing_m=2.0) for c in ("max", "sum")}


@settings(max_examples=15, deadline=None)
@given(combine=st.sampled_from(["max", "sum"]), seed=st.integers(0, 2**31 - 1),
       lift_lo=st.sampled_from([-6.0, -1.0, 0.0, 3.0, 8.0]))
def test_terrain_field_is_within_its_bound_of_the_exact_distance(fields, combine, seed, lift_lo):
    f = fields[combine]
    w = f.world
    rng = np.random.default_rng(seed)
    lo, hi = np.array(w.bounds_min), np.array(w.bounds_max)
    xy = lo[:2] + rng.random((200, 2)) * (hi[:2] - lo[:2])
    z = geometry.terrain_height(w, xy) + rng.uniform(lift_lo, lift_lo + 20.0, 200)
    p = np.column_stack([xy, z])
    p = p[(p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2])]
    exact = geometry.terrain_clearance(w, p)[0]
    F = f.terrain(p)
    D = np.clip(exact, -f.below_m, f.cap_m)
    pess, opt = f.error_bound(exact)
    lip = f.h * np.sqrt(3) / 2 + f.node_tol_near_m
    # everywhere (above, near and below the terrain): never optimistic by more than the
    # Lipschitz bound; inside, the exact value's magnitude is only a lower bound of the depth,
    # so the truth (and the field) may be deeper than it
    assert np.all(F - D <= lip + 1e-6)
    above = exact >= 0
    assert np.all(F[above] - D[above] <= opt[above] + 1e-6)
    # both sides once every cell corner is above the surface (d >= h sqrt(3))
    far = exact >= f.h * np.sqrt(3)
    assert np.all(F[far] - D[far] >= -pess[far] - 1e-6)
    # deep inside stays negative
    deep = exact < -lip
    assert np.all(F[deep] < 0)


def test_semiconcave_bound_is_tighter_than_lipschitz_near_the_safe_distance(fields):
    f = fields["max"]
    pess, opt = f.error_bound(np.array([f.h * 5, f.h * 10]))
    assert opt[0] < pess[0] and opt[1] < opt[0]


def steep_max_world(seed: int):
    """A 160 m box crowded with 14 steep, close peaks (``max``): many medial surfaces and steep
    walls, where a node's own foot estimate lands in the wrong basin."""
    return generate_peaks3d(14, 0, seed, combine="max", bounds_max=(160.0, 160.0, 200.0),
                            height_m=(60.0, 160.0), sigma_m=(8.0, 25.0),
                            threat_top_m=(80.0, 170.0), safe_distance_m=10.0)


@pytest.mark.parametrize("seed", [2])
def test_band_nodes_are_upper_bounds_within_the_stated_node_error(seed):
    f = ClearanceField(steep_max_world(seed))
    v = f.values.reshape(-1)
    nx, ny, nz = f.shape
    idx = np.flatnonzero((v > 0) & (v < f.cap_m - 1e-3))
    i, r = np.divmod(idx, ny * nz)
    j, k = np.divmod(r, nz)
    exact = geometry.terrain_clearance(f.world, f.origin + f.h * np.column_stack([i, j, k]),
                                       max_distance=f.cap_m + 1.0)[0]
    keep = exact < f.cap_m
    e, d = v[idx][keep] - exact[keep], exact[keep]
    assert np.all(e >= -2e-3)  # a distance to a point on or under the surface (exact: 1e-3)
    far = d >= f.h * np.sqrt(3)
    near_ds = np.abs(d - f.world.safe_distance_m) <= f.h * np.sqrt(3)
    assert near_ds.sum() > 10_000 and (~far).sum() > 10_000
    assert e[far].max() <= f.node_tol_m
    assert e[~far].max() <= f.node_tol_near_m
    # and the points a planner tests at d_s are within the stated bound
    rng = np.random.default_rng(seed)
    w = f.world
    xy = rng.random((20000, 2)) * 160.0
    z = geometry.terrain_height(w, xy) + rng.uniform(0.0, 20.0, xy.shape[0])
    p = np.column_stack([xy, z])[z <= 200.0]
    ex = geometry.terrain_clearance(w, p)[0]
    s = np.abs(ex - w.safe_distance_m) <= 1.0
    assert np.all(f.terrain(p[s]) - ex[s] <= f.error_bound(ex[s])[1] + 1e-6)


def test_threats_are_exact_and_combined_by_min(fields):
    f = fields["max"]
    w = f.world
    rng = np.random.default_rng(0)
    p = np.asarray(w.bounds_min) + rng.random((2000, 3)) * (np.asarray(w.bounds_max) - w.bounds_min)
    td, _ = geometry.threat_clearance(w, p)
    np.testing.assert_allclose(f.threats(p), td.min(axis=1), rtol=0, atol=1e-9)
    np.testing.assert_allclose(f.clearance(p), np.minimum(f.terrain(p), td.min(axis=1)))


def test_gradient_matches_finite_differences(fields):
    f = fields["sum"]
    w = f.world
    rng = np.random.default_rng(1)
    xy = 20 + rng.random((200, 2)) * 160
    p = np.column_stack([xy, geometry.terrain_height(w, xy) + rng.uniform(2, 12, 200)])
    v, g = f.clearance_and_gradient(p)
    eps = 1e-4
    fd = np.column_stack([(f.clearance(p + eps * e) - f.clearance(p - eps * e)) / (2 * eps)
                          for e in np.eye(3)])
    # the interpolant is piecewise trilinear: compare away from cell faces only
    frac = np.abs(((p - f.origin) / f.h) % 1.0 - 0.5) < 0.45
    ok = frac.all(axis=1)
    np.testing.assert_allclose(g[ok], fd[ok], atol=1e-5)
    np.testing.assert_allclose(v, f.clearance(p))


def test_points_above_the_grid_read_the_cap(fields):
    f = fields["max"]
    p = np.array([[100.0, 100.0, f.z_top + 1.0]])
    assert f.terrain(p)[0] == f.cap_m


@pytest.mark.parametrize("combine", ["max", "sum"])
def test_a_500_m_box_fits_the_memory_budget_at_the_default_spacing(combine):
    w = dataclasses.replace(generate_peaks3d(24, 4, 7), combine=combine)   # shape only
    h, shape = grid_shape(w)
    assert h == w.safe_distance_m / 4 and 4 * np.prod(shape) <= 200e6
    h2, shape2 = grid_shape(w, spacing_m=2.0)                  # and at 2 m
    assert h2 == 2.0 and 4 * np.prod(shape2) <= 200e6
    # a 2 km box keeps the budget by coarsening
    big = dataclasses.replace(w, bounds_max=(2000.0, 2000.0, 500.0))
    h, shape = grid_shape(big, spacing_m=2.0)
    assert h > 2.0 and 4 * np.prod(shape) <= 200e6


def test_the_field_uses_the_grid_it_announces(fields):
    f = fields["sum"]
    h, shape = grid_shape(f.world, spacing_m=f.h)
    assert f.shape[:2] == shape[:2] and f.shape[2] <= shape[2]


def test_the_scalar_checker_agrees_with_the_vectorized_query(fields):
    for f in fields.values():
        w = f.world
        rng = np.random.default_rng(2)
        p = np.asarray(w.bounds_min) + rng.random((3000, 3)) * (np.asarray(w.bounds_max) - w.bounds_min)
        thr = w.safe_distance_m + 0.5
        ok = f.point_checker(thr)
        c = f.clearance(p)
        decided = np.abs(c - thr) > 1e-6          # float32 ties aside
        got = np.array([ok(*q) for q in p])
        np.testing.assert_array_equal(got[decided], (c >= thr)[decided])


def test_the_interpolation_bound_leaves_out_exactly_the_node_tolerance(fields):
    f = fields["max"]
    d = np.array([2.0, 10.0, 30.0])
    full, part = f.error_bound(d)[1], f.error_bound(d, nodes=False)[1]
    e = np.where(d >= 2 * f.h * np.sqrt(3), f.node_tol_m, f.node_tol_near_m)
    np.testing.assert_allclose(full - part, e)
    assert f.optimistic_bound_at(10.0, nodes=False) == pytest.approx(part[1])
