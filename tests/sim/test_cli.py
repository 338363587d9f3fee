"""``ibso verify`` and ``ibso run``: outputs and exit codes (0 pass, 1 failed verification, 2 bad
input)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from ibso.main import main as ibso_main
from sim.cli import verify_main

from .conftest import polyline_plan, spline_plan


def _write(tmp_path, name, plan):
    path = tmp_path / name
    if not isinstance(plan, dict):
        plan = plan.to_dict()
    path.write_text(json.dumps(plan), encoding="utf-8")
    return path


def test_verify_passing_2d_plan_writes_report_pngs_manifest(tmp_path, arena, capsys):
    plan = _write(tmp_path, "plan.json", polyline_plan(
        arena, [arena.start, (12, 30), (30, 30), (40, 24), (50, 22), arena.goal]))
    out = tmp_path / "out"
    code = ibso_main(["verify", str(plan), "--speed", "5", "--out", str(out), "--quiet"])
    assert code == 0
    report = json.loads((out / "report.json").read_text())
    assert report["passed"] is True and report["follower"] == "ground"
    for name in ("clearance.png", "tracking.png", "manifest.json"):
        assert (out / name).stat().st_size > 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["command"] == "ibso verify" and manifest["passed"] is True
    assert "PASS" in capsys.readouterr().out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "plan.json"]  # nothing else


def test_verify_failing_plan_exits_1(tmp_path, hills, capsys):
    plan = _write(tmp_path, "line.json",
                  spline_plan(hills, np.linspace(hills.start, hills.goal, 4)))
    code = verify_main([str(plan), "--follower", "pointmass", "--speed", "15", "--spacing", "5",
                        "--quiet"])
    assert code == 1
    out = capsys.readouterr().out
    assert "FAIL" in out and "first violation" in out


@pytest.mark.parametrize("content, message", [
    (None, "cannot read"),
    ("{not json", "invalid JSON"),
    ('{"kind": "tour", "world": {}}', "'kind'"),
    ('{"kind": "path3d"}', "'world'"),
    ('[1, 2]', "JSON object"),
])
def test_verify_bad_input_exits_2_with_one_line(tmp_path, capsys, content, message):
    path = tmp_path / "plan.json"
    if content is not None:
        path.write_text(content, encoding="utf-8")
    assert verify_main([str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ibso: error:") and message in err and "\n" not in err
    assert str(path) in err


def test_verify_bad_world_and_options_exit_2(tmp_path, hills, capsys):
    plan = spline_plan(hills, np.linspace(hills.start, hills.goal, 4)).to_dict()
    bad_world = _write(tmp_path, "bw.json", {**plan, "world": {**plan["world"], "kind": "moon"}})
    assert verify_main([str(bad_world), "--quiet"]) == 2
    assert "kind" in capsys.readouterr().err
    good = _write(tmp_path, "ok.json", plan)
    assert verify_main([str(good), "--speed", "-3", "--quiet"]) == 2
    assert "--speed" in capsys.readouterr().err
    assert verify_main([str(good), "--follower", "ground", "--quiet"]) == 2
    assert "ground robot" in capsys.readouterr().err


def test_verify_saves_the_flight_and_judge_judges_it_again_without_flying(tmp_path, arena,
                                                                          monkeypatch, capsys):
    plan = _write(tmp_path, "plan.json", polyline_plan(
        arena, [arena.start, (12, 30), (30, 30), (40, 24), (50, 22), arena.goal]))
    out = tmp_path / "out"
    assert verify_main([str(plan), "--speed", "5", "--out", str(out), "--quiet"]) == 0
    first = json.loads((out / "report.json").read_text())
    assert (out / "flight.npz").stat().st_size > 0

    def no_flying(*a, **k):
        raise AssertionError("--judge must not fly")

    import importlib

    for name in ("sim.fly", "sim.verify"):
        monkeypatch.setattr(importlib.import_module(name), "fly", no_flying)
    again = tmp_path / "again"
    assert verify_main([str(plan), "--judge", str(out / "flight.npz"), "--out", str(again),
                        "--quiet"]) == 0
    second = json.loads((again / "report.json").read_text())
    assert second == first
    assert not (again / "flight.npz").exists()
    # a stricter tracking tolerance turns the same flight into a FAIL, with the reason
    assert verify_main([str(plan), "--judge", str(out / "flight.npz"), "--tracking-tolerance",
                        "1e-6", "--quiet"]) == 1
    assert "tracking error" in capsys.readouterr().out


@pytest.mark.parametrize("content", [b"not a zip", None])
def test_judge_of_a_bad_log_exits_2_with_one_line(tmp_path, arena, capsys, content):
    plan = _write(tmp_path, "plan.json", polyline_plan(arena, [arena.start, arena.goal]))
    log = tmp_path / "flight.npz"
    if content is not None:
        log.write_bytes(content)
    assert verify_main([str(plan), "--judge", str(log), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ibso: error:") and str(log) in err and "\n" not in err


def test_run_without_a_follower_is_a_usage_error(tmp_path, capsys):
    out = tmp_path / "run"
    assert ibso_main(["run", "--followers", ",", "--out", str(out), "--quiet"]) == 2
    assert "--followers" in capsys.readouterr().err
    assert not out.exists()  # refused before any work
