"""Missions in the simulator: a fleet plans and verifies; vehicles sent to meet fail on separation;
the mission commands' exit codes."""
from __future__ import annotations

import copy
import json

import pytest


@pytest.fixture(scope="module")
def mission_plan(small_mission):
    return small_mission[1]


def test_a_four_target_two_vehicle_mission_verifies(mission_plan, tmp_path):
    from planner.missions import MissionPlan
    from planner.plotting.missions import animate_fleet
    from sim.mission import verify_mission

    report, flog, _ = verify_mission(mission_plan, "pointmass", spacing_m=5.0)
    gif = animate_fleet(MissionPlan.from_dict(mission_plan), flog.t, flog.position,
                        tmp_path / "fleet.gif", max_frames=4)
    assert gif.read_bytes()[:4] == b"GIF8"
    assert report["passed"], report["reason"]
    assert report["n_reached"] == 4 and len(report["vehicles"]) == 2
    assert all(v["passed"] for v in report["vehicles"])
    assert report["min_separation_m"] >= mission_plan["separation_m"]
    assert all(e["distance_m"] <= report["target_tolerance_m"] for e in report["targets_reached"])
    assert flog.position.shape[1] == 2


def test_vehicles_sent_to_the_same_place_at_the_same_time_fail_on_separation(mission_plan):
    from sim.mission import verify_mission

    clash = copy.deepcopy(mission_plan)
    for v in clash["vehicles"]:
        v["takeoff_s"] = 0.0            # both leave the depot together
    report, _, _ = verify_mission(clash, "pointmass", spacing_m=5.0, judge_vehicles=False)
    assert not report["passed"]
    assert "separation" in report["reason"]
    assert report["min_separation_m"] < 1.0


def test_commands_exit_2_on_bad_input(tmp_path, capsys):
    from ibso.main import main

    bad = {"schema_version": 1, "world": "case2", "depot": [20, 40, 250],
           "targets": [[205, 225, 200]], "vehicles": 1, "objective": "minsum"}
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad))
    assert main(["mission", "plan", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"ibso: error: {path}: targets[0]: target 'T1'") and "terrain" in err
    assert "\n" not in err and not (tmp_path / "out").exists()
    assert main(["mission", "verify", str(path)]) == 2
    assert "kind" in capsys.readouterr().err


def test_generate_then_plan_from_the_command_line(tmp_path):
    from ibso.main import main

    f = tmp_path / "m.json"
    assert main(["mission", "generate", "--world", "case1", "--targets", "2", "--vehicles", "1",
                 "--seed", "5", "--out", str(f), "--quiet"]) == 0
    out = tmp_path / "plan"
    assert main(["mission", "plan", str(f), "--out", str(out), "--leg-evals", "100",
                 "--no-plots", "--quiet"]) == 0
    d = json.loads((out / "mission.json").read_text())
    assert d["kind"] == "mission-plan" and len(d["vehicles"]) == 1
    qgc = json.loads((out / "vehicle-0.plan").read_text())
    assert qgc["fileType"] == "Plan" and len(qgc["mission"]["items"]) >= 3
