"""Integration with the real planner on the built-in worlds: an IBSO plan on case1 passes in
both followers; ``ibso run`` plans, flies and writes its outputs."""
from __future__ import annotations

import json

import pytest

from sim.cli import run_main
from sim.verify import verify

EVALS = 3000


@pytest.fixture(scope="module")
def case1_plan():
    from planner.paths.path3d import plan_path
    from worlds import case

    world = case("case1")
    plan = plan_path(world, "ibso", evals=EVALS, rng=1)
    assert plan.feasible
    return world, plan.to_plan()


@pytest.mark.parametrize("follower", ["pointmass", "quadrotor"])
def test_ibso_plan_on_case1_passes(case1_plan, follower):
    world, plan = case1_plan
    rep = verify(world, plan, follower, speed_mps=15.0, accel_mps2=4.0, spacing_m=5.0)
    assert rep.passed, rep.reason
    assert rep.contacts == 0 and rep.first_violation is None
    assert rep.planned_min_clearance_m >= world.safe_distance_m - 1e-3
    assert rep.planned_min_clearance_m == pytest.approx(plan.min_clearance_m, abs=0.05)
    assert rep.max_discrepancy_m <= rep.discrepancy_bound_m
    assert rep.n_beyond_probe < rep.n_samples  # the closest approach was measured by the probe
    assert abs(rep.min_clearance_sim_m - rep.min_clearance_analytic_m) <= rep.discrepancy_bound_m


def test_run_plans_flies_and_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    code = run_main(["--world", "case1", "--evals", str(EVALS), "--seed", "1", "--out", str(out),
                     "--followers", "pointmass", "--speed", "15", "--spacing", "5", "--quiet"])
    assert code == 0
    text = capsys.readouterr().out
    assert "case1" in text and "PASS" in text and str(out) in text
    assert (out / "plan" / "plan.json").is_file()
    report = json.loads((out / "verify-pointmass" / "report.json").read_text())
    assert report["passed"] is True
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["command"] == "ibso run" and manifest["seed"] == 1 and manifest["passed"]


def test_run_rejects_unknown_worlds_and_2d_worlds(capsys):
    assert run_main(["--world", "no-such-world", "--quiet"]) == 2
    assert "no-such-world" in capsys.readouterr().err
    assert run_main(["--world", "2d-a", "--quiet"]) == 2
    assert "2D" in capsys.readouterr().err
