"""The COCO/bbob runner on a tiny budget: COCO's data format, read back by cocopp; resuming."""
from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cocoex")  # the bench extra; CI installs only the test extra
cocopp = pytest.importorskip("cocopp")

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
for _name in ("batchrun", "bench_functions", "bench_bbob"):  # scripts/ is not a package
    if _name not in sys.modules:
        _spec = importlib.util.spec_from_file_location(_name, SCRIPTS / f"{_name}.py")
        sys.modules[_name] = importlib.util.module_from_spec(_spec)
        _spec.loader.exec_module(sys.modules[_name])
bench = sys.modules["bench_bbob"]

TINY = ["--optimizers", "ibso,pso", "--dims", "2,3", "--functions", "1,21", "--instances", "1-2",
        "--budget", "20", "--no-cocopp", "--quiet"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bbob")
    assert bench.main(TINY + ["--out", str(out)]) == 0
    return out


def test_cocopp_reads_the_data_with_the_budget_spent(tiny):
    for opt in ("ibso", "pso"):
        dsl = cocopp.load(str(tiny / "data" / opt))
        cells = {(ds.funcId, ds.dim) for ds in dsl}
        assert cells == {(1, 2), (1, 3), (21, 2), (21, 3)}
        for ds in dsl:
            assert sorted(ds.instancenumbers) == [1, 2]
            assert max(ds.maxevals) == 20 * ds.dim  # the whole budget, never more
    assert not list((tiny / "data").glob("*/.tmp-*"))  # no scratch folder left


def test_summary_and_records_agree(tiny):
    summary = json.loads((tiny / "summary.json").read_text())
    assert set(summary["ecdf"]) == {"2", "3"}
    rec = json.loads((tiny / "runs" / "ibso_f01_d02.json").read_text())
    inst = rec["result"]["instances"]
    assert set(inst) == {"1", "2"} and all(i["evals"] == 40 for i in inst.values())
    # the best-so-far trace falls, and its last value is the best found
    for i in inst.values():
        d = [t[1] for t in i["trace"]]
        assert d == sorted(d, reverse=True) and d[-1] == pytest.approx(i["best_minus_fopt"])
    md = (tiny / "summary.md").read_text()
    assert "## D = 2: all functions" in md and "| 3 | pso | 1, 21 | 1-2 | 20 |" in md


def test_an_interrupted_batch_resumes_without_rerunning(tiny):
    stamp = {p: p.stat().st_mtime_ns for p in (tiny / "runs").glob("*.json")}
    assert bench.main(TINY + ["--out", str(tiny)]) == 0
    assert {p: p.stat().st_mtime_ns for p in (tiny / "runs").glob("*.json")} == stamp


def test_bad_arguments_are_one_line_errors(tmp_path, capsys):
    assert bench.main(["--dims", "7", "--out", str(tmp_path)]) == 2
    assert bench.main(["--optimizers", "nope", "--out", str(tmp_path)]) == 2
    assert bench.main(["--instances", "0-3", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(e.startswith("ibso: error: bench_bbob") for e in err)


def test_records_rebuilt_from_coco_data_give_the_same_solved_fractions(tiny):
    """The summary of an archive without runs/ (COCO's .dat files alone) is the runs' summary."""
    runs = bench.load_records(tiny / "runs")
    rebuilt = bench.records_from_coco(tiny / "data", set())
    assert {r["key"] for r in rebuilt} == {r["key"] for r in runs}
    by_key = {r["key"]: r for r in rebuilt}
    budgets = [1, 2, 5, 10, 20]
    for rec in runs:
        dim = rec["kwargs"]["dim"]
        other = by_key[rec["key"]]
        assert other["kwargs"]["budget_per_dim"] == rec["kwargs"]["budget_per_dim"]
        for i, inst in rec["result"]["instances"].items():
            mine = bench.solved_fraction(inst["trace"], [m * dim for m in budgets])
            theirs = bench.solved_fraction(other["result"]["instances"][i]["trace"],
                                           [m * dim for m in budgets])
            assert np.array_equal(mine, theirs)


def test_ecdf_area_is_the_mean_fraction_over_log_budgets():
    grid = bench.log_grid(1000)
    assert grid[0] == 1 and grid[-1] == 1000 and len(grid) == 31
    assert bench.ecdf_area(np.full(grid.size, 0.4), grid) == pytest.approx(0.4)
    step = (grid >= 10).astype(float)  # everything solved from 10 D on: 2 of 3 decades
    assert bench.ecdf_area(step, grid) == pytest.approx(2 / 3, abs=0.02)
