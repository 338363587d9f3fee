"""The "must fail" corpus (issue 13): plans that an independent dense check finds infeasible
must all FAIL ``ibso verify`` (exit 1, a reason), never PASS.  Kept cheap: the point mass, a
200 m world, a coarse mesh.

The independent check here is deliberately simple and separate from sim.judge: the plan's curve
sampled densely (samples under 10 cm apart), the analytic clearance of every sample, the end
points and the box.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from planner.paths.plan import BSplinePlan
from sim.cli import verify_main
from worlds import geometry

from .conftest import clamped_knots

FLIGHT = ["--follower", "pointmass", "--speed", "15", "--accel", "4", "--spacing", "5", "--quiet"]


def _plan(world, ctrl) -> BSplinePlan:
    ctrl = np.asarray(ctrl, float)
    return BSplinePlan(world=world, control_points=ctrl, knots=clamped_knots(len(ctrl)),
                       feasible=True, min_clearance_m=world.safe_distance_m + 1)  # false claims


def _safe(world):
    return [world.start, (40, 20, 60), (100, 100, 95), (170, 150, 80), (185, 180, 45), world.goal]


def dense_verdict(world, plan) -> list[str]:
    """Why an independent dense check rejects ``plan`` (empty: it accepts it)."""
    u = np.linspace(0, 1, 40_001)
    pts = plan.curve(u)
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() < 0.1
    why = []
    if geometry.clearance(world, pts).min() < world.safe_distance_m:
        why.append("clearance")
    if np.linalg.norm(pts[0] - world.start) > 0.01 or np.linalg.norm(pts[-1] - world.goal) > 0.01:
        why.append("ends")
    if np.any(pts < np.asarray(world.bounds_min)) or np.any(pts > np.asarray(world.bounds_max)):
        why.append("box")
    return why


def _lowered(world, k: int):
    """The safe plan with control point k moved down until the dense clearance is 4.75 m:
    inside d_s = 5 m, yet above d_s - r = 4.5 m (the old rule for the flown centre)."""
    ctrl = np.asarray(_safe(world), float)

    def clearance(drop):
        c = ctrl.copy()
        c[k, 2] -= drop
        return geometry.clearance(world, _plan(world, c).curve(np.linspace(0, 1, 4001))).min()

    lo, hi = 0.0, 60.0
    for _ in range(24):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if clearance(mid) > 4.75 else (lo, mid)
    c = ctrl.copy()
    c[k, 2] -= lo
    return c


@pytest.fixture(scope="module")
def corpus(hills):
    other = dataclasses.replace(hills, start=(40, 10, 30), goal=(190, 150, 40))
    line = np.linspace(hills.start, hills.goal, 4)
    # grazes the cylinder (150, 50, r 12) 3 m off its side: the control points clear it by far
    graze = [hills.start, (120, 20, 40), (165 + 3.0, 40, 40), (170, 120, 40), (185, 180, 45),
             hills.goal]
    safe = np.asarray(_safe(hills), float)
    off_goal = safe.copy()
    off_goal[-1] += (0, -25, 10)
    high = safe.copy()
    high[2, 2] = 400.0                  # the box ends at z = 150
    theirs = np.asarray(_safe(other), float)
    return {
        "through a mountain": _plan(hills, line),
        "grazing a threat between samples": _plan(hills, graze),
        "off the goal": _plan(hills, off_goal),
        "outside the box": _plan(hills, high),
        "another world's plan": _plan(hills, theirs),  # made for `other`, stored with `hills`
        "a control point moved down": _plan(hills, _lowered(hills, 2)),
    }


def test_the_safe_plan_passes_both_checks(hills, tmp_path):
    plan = _plan(hills, _safe(hills))
    assert dense_verdict(hills, plan) == []
    path = plan.save(tmp_path / "plan.json")
    assert verify_main([str(path), *FLIGHT]) == 0


@pytest.mark.parametrize("name", ["through a mountain", "grazing a threat between samples",
                                  "off the goal", "outside the box", "another world's plan",
                                  "a control point moved down"])
def test_every_plan_of_the_corpus_fails_verify(hills, corpus, tmp_path, capsys, name):
    plan = corpus[name]
    assert dense_verdict(hills, plan), f"{name}: the dense check must reject it"
    path = plan.save(tmp_path / "plan.json")
    out = tmp_path / "out"
    assert verify_main([str(path), *FLIGHT, "--out", str(out)]) == 1
    text = capsys.readouterr().out
    assert "FAIL" in text and "verification FAILED" in text
    report = json.loads((out / "report.json").read_text())
    assert report["passed"] is False and report["plan_passed"] is False and report["reason"]
