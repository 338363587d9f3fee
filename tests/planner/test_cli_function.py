"""``ibso plan function`` and ``ibso plan compare``: JSON fields, budgets, one-line errors."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from planner.commands.plan import main


def run_json(capsys, *argv):
    assert main(["function", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_json_fields_and_exact_budget(capsys):
    out = run_json(capsys, "--name", "rastrigin", "--dim", "6", "--evals", "1500", "--seed", "3")
    for key in ("best", "x", "n_evals", "n_iter", "wall_time_s", "seed", "optimizer", "function"):
        assert key in out
    assert out["function"] == "rastrigin" and out["optimizer"] == "ibso" and out["seed"] == 3
    assert out["n_evals"] == 1500 and len(out["x"]) == 6 and out["n_iter"] >= 1
    # the reported best is the function's value at the reported x
    from planner.core.functions import get_function
    assert get_function("rastrigin")(np.array([out["x"]]))[0] == pytest.approx(out["best"])
    again = run_json(capsys, "--name", "f8", "--dim", "6", "--evals", "1500", "--seed", "3")
    assert again["best"] == out["best"] and again["x"] == out["x"]


def test_iterations_presets_pop_size_and_set(capsys):
    out = run_json(capsys, "--name", "sphere", "--dim", "5", "--iters", "4", "--preset", "paper")
    assert out["n_iter"] == 4 and out["n_evals"] == 100 + 4 * 500 and out["preset"] == "paper"
    out = run_json(capsys, "--name", "sphere", "--dim", "5", "--evals", "900", "--pop-size", "12",
                   "--set", "levy=false", "--set", "omega=3")
    assert out["n_evals"] == 900
    out = run_json(capsys, "--name", "ackley", "--dim", "5", "--evals", "700", "--optimizer", "pso")
    assert out["optimizer"] == "pso" and out["n_evals"] == 700


def test_human_summary(capsys):
    assert main(["function", "--name", "f1", "--dim", "3", "--evals", "300"]) == 0
    text = capsys.readouterr().out
    assert "sphere" in text and "300 evaluations" in text and len(text.splitlines()) == 1


@pytest.mark.parametrize("argv", [
    ["--name", "nope"], ["--name", "f1", "--optimizer", "nope"], ["--name", "f1", "--evals", "0"],
    ["--name", "f1", "--evals", "-5"], ["--name", "f1", "--evals", "nan"],
    ["--name", "f1", "--evals", "1.5"], ["--name", "f1", "--iters", "0"],
    ["--name", "f1", "--time-limit", "nan"], ["--name", "f1", "--pop-size", "50", "--evals", "10"],
    ["--name", "f1", "--pop-size", "1"], ["--name", "f1", "--set", "bogus=1"],
    ["--name", "f1", "--set", "novalue"], ["--name", "f1", "--preset", "nope"],
    ["--name", "f1", "--optimizer", "pso", "--set", "zzz=2"], ["--name", "f1", "--dim", "0"],
    ["--name", "rosenbrock", "--dim", "1"], ["--name", "f1", "--seed", "-1"],
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv):
    assert main(["function", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("ibso: error:") and len(err.splitlines()) == 1


def test_console_script_once():
    exe = Path(sys.executable).with_name("ibso")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "ibso"]
    proc = subprocess.run(cmd + ["plan", "function", "--name", "griewank", "--dim", "4",
                                 "--evals", "400", "--seed", "1", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["function"] == "griewank" and out["n_evals"] == 400
    bad = subprocess.run(cmd + ["plan", "function", "--name", "f1", "--evals", "0"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_compare_table_and_files(capsys, tmp_path):
    argv = ["compare", "--evals", "300", "--runs", "2", "--dim", "4", "--functions", "f1", "f8",
            "--optimizers", "ibso", "random", "--seed", "5", "--out", str(tmp_path / "cmp")]
    assert main(argv) == 0
    table = capsys.readouterr().out
    rows = [l for l in table.splitlines() if l.startswith("| ")]
    assert rows[0].split("|")[2:4] == [" ibso ", " random "]
    assert [r.split("|")[1].strip() for r in rows[1:]] == ["sphere", "rastrigin", "mean rank"]
    ranks = [float(v) for v in rows[-1].split("|")[2:4]]
    assert sum(ranks) == pytest.approx(3.0)
    for name in ("compare.md", "runs.csv", "manifest.json"):
        assert (tmp_path / "cmp" / name).exists()
    csv_rows = (tmp_path / "cmp" / "runs.csv").read_text().splitlines()
    assert len(csv_rows) == 1 + 2 * 2 * 2
    assert main(argv) == 0 and capsys.readouterr().out == table  # same seed, same table


@pytest.mark.parametrize("argv", [["--optimizers", "nope"], ["--functions", "f99"],
                                  ["--evals", "0"], ["--runs", "0"], ["--evals", "10"]])
def test_compare_bad_input(capsys, argv):
    assert main(["compare", "--dim", "3", *argv]) == 2
    assert capsys.readouterr().err.startswith("ibso: error:")
