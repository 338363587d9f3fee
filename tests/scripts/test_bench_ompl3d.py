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


def fake_worlds(n):
    return [{"label": f"w{i}", "combine": ("max", "sum")[i % 2], "reference_m": 100.0, "proven_lower_m": 99.0}
            for i in range(n)]


def test_shards_split_the_worlds_and_keep_the_cell_order():
    ws = fake_worlds(7)
    sets = {"all": ws, "first": ws[:4], "long": ws[:2]}
    whole = bench.ompl_jobs(sets, 3, 2)
    parts = [bench.ompl_jobs(sets, 3, 2, shard=(k, 2)) for k in range(2)]
    assert sorted(j[0] for j in whole) == sorted(j[0] for p in parts for j in p)
    assert not {j[1]["label"] for j in parts[0]} & {j[1]["label"] for j in parts[1]}
    # the target's cell (InformedRRT* at 5 s, every world) comes first, the 20 s cells last
    first = [j for j in whole if (j[2], j[3]) == ("InformedRRTstar", 5.0)]
    assert whole[: len(first)] == first and len(first) == 7 * 3
    assert all(j[3] == 20.0 for j in whole[-2 * 2 * 4:])
    assert sum(j[3] == 20.0 for j in whole) == 2 * 2 * 4  # runs_long runs on the 2 long worlds


def test_the_verdict_says_not_met_and_not_run():
    ws = fake_worlds(3)

    def orow(w, L, tol=None):
        r = {"world": w, "planner": "InformedRRTstar", "time_s": 5.0, "cpu_s": 5.0, "solved": True,
             "length_m": L, "certified": True, "simp_length_m": L - 0.5, "simp_certified": True,
             "simplify_cpu_s": 0.02}
        return r if tol is None else {**r, "node_tol_m": tol}

    def irow(w, L):
        return {"world": w, "cpu_s": 0.5, "field_cpu_s": 1.0, "length_m": L, "certified": True, "solved": True}

    ompl = [orow("w0", 101.0), orow("w1", 100.2, 0.35)]
    ibso = [irow("w0", 100.1), irow("w1", 100.4), irow("w2", 100.0)]
    ver = {v["world"]: v for v in bench.verdicts(bench.cells(ompl, ibso, ws), ws)}
    assert ver["w0"]["vs_irrt"] == "met" and ver["w0"]["irrt_runs"] == "1 @0.05 m"
    assert ver["w1"]["vs_irrt"].startswith("**not met") and ver["w1"]["irrt_runs"] == "1 @0.35 m"
    assert ver["w2"]["vs_irrt"] == "not run" and ver["w2"]["irrt_runs"] == "not run"
    assert ver["w0"]["time_2s"] == "met"  # 0.5 s plan + 1.0 s field
    counts = bench.verdict_counts(list(ver.values()))[0]
    assert (counts["measured"], counts["met"], counts["not_met"], counts["not_run"]) == (2, 1, 1, 1)
