"""``ibso tour validate|solve``: exit codes, JSON, written files."""
from __future__ import annotations

import json

import pytest

from ibso.main import main as ibso_main
from planner.commands.tour import main


@pytest.fixture()
def m4(data_dir):
    return data_dir / "tsplib" / "m4_upper_row.tsp"


def test_validate_exit_codes(m4, data_dir, tmp_path, capsys):
    assert main(["validate", str(m4), str(data_dir / "tsplib" / "m4.tour")]) == 0
    assert "length 14" in capsys.readouterr().out
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"routes": [[1, 2, 2, 7]]}))
    assert main(["validate", str(m4), str(bad)]) == 1
    out = capsys.readouterr().out
    assert "INVALID" in out and "outside 1..4: 7" in out and "2 (2x)" in out
    assert main(["validate", str(m4), str(tmp_path / "none.tour")]) == 2
    assert main(["validate", str(data_dir / "tsplib" / "bad" / "bad_number.tsp"),
                 str(data_dir / "tsplib" / "m4.tour")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 2 and "bad_number.tsp:7: NODE_COORD_SECTION: '1.2.3' is not a number" in err


def test_validate_json_report(m4, data_dir, capsys):
    code = main(["validate", str(m4), str(data_dir / "tsplib" / "m4.tour"), "--json",
                 "--optimum", "13"])
    rep = json.loads(capsys.readouterr().out)
    assert code == 0
    assert {"valid", "errors", "length", "longest", "routes", "optimum", "gap_percent"} <= set(rep)
    assert rep["valid"] and rep["length"] == 14 and rep["gap_percent"] == pytest.approx(100 / 13)


def test_mtsp_validate_wrong_route_count(m4, tmp_path, capsys):
    p = tmp_path / "r.json"
    p.write_text(json.dumps({"routes": [[2], [3, 4]]}))
    assert main(["validate", str(m4), str(p), "--salesmen", "2", "--objective", "minmax"]) == 0
    assert main(["validate", str(m4), str(p), "--salesmen", "3", "--json"]) == 1
    rep = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert "2 routes, expected 3" in rep["errors"]


@pytest.mark.parametrize("salesmen,suffix", [(1, ".tour"), (2, ".tour"), (2, ".json")])
def test_solve_writes_a_valid_tour_png_and_manifest(data_dir, tmp_path, capsys, salesmen, suffix):
    inst = data_dir / "tsplib" / "euc5.tsp"
    out = tmp_path / "run" / f"sol{suffix}"
    code = ibso_main(["tour", "solve", str(inst), "--optimizer", "ibso", "--seed", "1",
                      "--evals", "20", "--salesmen", str(salesmen), "--out", str(out), "--quiet"])
    assert code == 0
    assert out.exists() and out.with_suffix(".png").exists()
    manifest = json.loads((out.parent / "manifest.json").read_text())
    assert manifest["seed"] == 1 and manifest["n_evals"] == 20
    capsys.readouterr()
    assert main(["validate", str(inst), str(out), "--salesmen", str(salesmen)]) == 0


def test_solve_bad_input_exits_2(data_dir, tmp_path):
    assert main(["solve", str(data_dir / "tsplib" / "bad" / "bad_number.tsp"), "--evals", "5",
                 "--out", str(tmp_path / "x.tour")]) == 2
    assert not (tmp_path / "x.tour").exists()
