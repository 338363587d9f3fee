"""The OMPL benchmark's validity check is sound: a state it passes keeps d_s by the exact
clearance, and so does every point of an edge that OMPL's motion check passes at the
benchmark's resolution (the Lipschitz rule)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from worlds import geometry
from worlds.field import ClearanceField
from worlds.generate import generate_peaks3d

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
if "bench_ompl3d" not in sys.modules:  # scripts/ is not a package: load by path
    _spec = importlib.util.spec_from_file_location("bench_ompl3d", SCRIPTS / "bench_ompl3d.py")
    sys.modules["bench_ompl3d"] = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(sys.modules["bench_ompl3d"])
bench = sys.modules["bench_ompl3d"]


def small_world(combine: str):
    """A 200 m box, steep and broad peaks and threats (as in tests/worlds/test_field.py)."""
    return generate_peaks3d(6, 3, 3, combine=combine, bounds_max=(200.0, 200.0, 200.0),
                            height_m=(60.0, 140.0), sigma_m=(15.0, 40.0),
                            threat_radius_m=(8.0, 15.0), threat_top_m=(80.0, 180.0),
                            safe_distance_m=5.0)


@pytest.fixture(scope="module")
def fields():
    # a coarse grid (h = 2 m at d_s = 5 m) makes the field's error as large as it gets
    return {c: ClearanceField(small_world(c), spacing_m=2.0) for c in ("max", "sum")}


def near_surface(w, rng, n):
    """Points from just inside to a few d_s above the terrain, and around the threats."""
    lo, hi = np.asarray(w.bounds_min, float), np.asarray(w.bounds_max, float)
    xy = lo[:2] + rng.random((n, 2)) * (hi[:2] - lo[:2])
    z = geometry.terrain_height(w, xy) + rng.uniform(-1.0, 3 * w.safe_distance_m, n)
    p = np.column_stack([xy, z])
    return p[(p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2])]


@pytest.mark.parametrize("combine", ["max", "sum"])
def test_a_state_the_check_passes_keeps_the_safe_distance(fields, combine):
    f = fields[combine]
    w = f.world
    ok, need = bench.validity(w, f)
    rng = np.random.default_rng(11)
    p = np.vstack([near_surface(w, rng, 3000),
                   np.asarray(w.bounds_min) + rng.random((1000, 3)) * np.subtract(w.bounds_max, w.bounds_min)])
    passed = np.array([ok(*q) for q in p.tolist()])
    exact = geometry.clearance(w, p)
    assert passed.sum() > 500 and (~passed).sum() > 500       # the sample straddles the threshold
    assert exact[passed].min() >= w.safe_distance_m
    # and the check is not vacuous: it passes most states well clear of the threshold
    assert passed[exact >= need + 2 * f.h].mean() > 0.95


def test_an_edge_the_motion_check_passes_keeps_the_safe_distance(fields):
    pytest.importorskip("ompl")
    f = fields["max"]
    w = f.world
    ok, _ = bench.validity(w, f)
    ss = bench.setup(w, f, "", 0)
    ss.setup()  # as solve() does: the resolution takes effect here
    si = ss.getSpaceInformation()
    assert si.getStateSpace().getLongestValidSegmentLength() == pytest.approx(bench.RESOLUTION_M)
    rng = np.random.default_rng(12)
    a = near_surface(w, rng, 2000)
    a = a[[ok(*q) for q in a.tolist()]][:300]
    d = rng.normal(size=a.shape)
    b = a + d / np.linalg.norm(d, axis=1, keepdims=True) * rng.uniform(3.0, 40.0, (len(a), 1))
    b = np.clip(b, w.bounds_min, w.bounds_max)
    sa, sb = si.allocState(), si.allocState()
    n_pass = n_fail = 0
    for p, q in zip(a, b):
        for i in range(3):
            sa[i], sb[i] = float(p[i]), float(q[i])
        t = np.linspace(0.0, 1.0, int(np.linalg.norm(q - p) / 0.05) + 2)[:, None]
        exact = geometry.clearance(w, p + t * (q - p))
        if si.checkMotion(sa, sb):
            n_pass += 1
            assert exact.min() >= w.safe_distance_m, (p, q, exact.min())
        else:
            n_fail += 1
    assert n_pass > 50 and n_fail > 50
