"""``ibso plan path3d`` and ``ibso plan export``: outputs, manifests, exit codes."""
from __future__ import annotations

import json

import numpy as np

from ibso.main import main as ibso
from planner.paths.path3d import certify


def test_plan_then_export(tmp_path, capsys):
    out = tmp_path / "run"
    code = ibso(["plan", "path3d", "--world", "case1", "--optimizer", "pso", "--evals", "900",
                 "--seed", "3", "--out", str(out), "--quiet"])
    assert code == 0
    for name in ("plan.json", "path3d.png", "top.png", "convergence.png", "manifest.json"):
        assert (out / name).stat().st_size > 0
    plan = json.loads((out / "plan.json").read_text())
    for key in ("schema_version", "kind", "world", "degree", "knots", "control_points",
                "length_m", "min_clearance_m", "feasible", "optimizer", "seed", "n_evals",
                "wall_time_s", "history"):
        assert key in plan
    assert plan["optimizer"] == "pso" and plan["seed"] == 3 and plan["n_evals"] == 900
    from worlds import from_dict
    cert = certify(from_dict(plan["world"]), np.asarray(plan["control_points"]))
    assert cert.feasible == plan["feasible"]
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["seed"] == 3 and "plan.json" in manifest["outputs"]

    geo = tmp_path / "run" / "route.geojson"
    assert ibso(["plan", "export", str(out / "plan.json"), "--format", "geojson",
                 "--origin", "47.1,8.2,500", "--out", str(geo)]) == 0
    g = json.loads(geo.read_text())
    assert g["geometry"]["type"] == "LineString"
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["command"] == "ibso plan path3d"          # the plan's manifest is kept
    assert manifest["exports"][-1]["file"] == "route.geojson"


def test_infeasible_best_exits_zero_and_says_so(tmp_path, capsys):
    # five random control polygons do not clear case1 (seeded), and no stage repairs them:
    # reported, not hidden
    out = tmp_path / "bad"
    code = ibso(["plan", "path3d", "--world", "case1", "--optimizer", "random", "--evals", "5",
                 "--n-ctrl", "3", "--seed", "1", "--stages", "none", "--out", str(out),
                 "--no-plots", "--quiet"])
    assert code == 0
    plan = json.loads((out / "plan.json").read_text())
    err = capsys.readouterr().err
    assert plan["feasible"] is False and plan["min_clearance_m"] < plan["safe_distance_m"]
    assert "NOT feasible" in err


def test_bad_inputs_give_one_line_errors(tmp_path, capsys):
    from worlds import save
    from worlds.model import Circle, World2D

    flat = tmp_path / "flat.json"
    save(World2D("flat", (0, 0), (10, 10), (Circle(5, 5, 1),), (1, 1), (9, 9)), flat)
    cases = [
        ["--world", "nowhere", "--evals", "10"],
        ["--world", str(tmp_path / "missing.json"), "--evals", "10"],
        ["--world", str(flat), "--evals", "10"],
        ["--world", "case1", "--optimizer", "nope", "--evals", "10"],
    ]
    for extra in cases:
        code = ibso(["plan", "path3d", *extra, "--out", str(tmp_path / "o")])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and err[0].startswith("ibso: error:"), (extra, err)
    # argparse errors are one line too (no usage block), exit 2
    assert ibso(["plan", "path3d", "--world", "case1", "--evals", "0",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ibso: error:") and "--evals" in err[0], err
    bad = tmp_path / "w.json"
    bad.write_text("{")
    assert ibso(["plan", "path3d", "--world", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert ibso(["plan", "export", str(bad), "--format", "csv", "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "o").exists()
