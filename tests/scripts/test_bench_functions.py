"""The 10-function benchmark script: a tiny --quick-style batch and its summaries."""
from __future__ import annotations

import csv
import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
for _name in ("batchrun", "bench_functions"):  # scripts/ is not a package: load by path
    if _name not in sys.modules:
        _spec = importlib.util.spec_from_file_location(_name, SCRIPTS / f"{_name}.py")
        sys.modules[_name] = importlib.util.module_from_spec(_spec)
        _spec.loader.exec_module(sys.modules[_name])
bench = sys.modules["bench_functions"]

from planner.plotting.convergence import best_on_grid, curve_band  # noqa: E402

TINY = ["--optimizers", "pso,bas", "--functions", "sphere,step", "--runs", "2", "--dim", "4",
        "--evals", "600", "--paper-pop", "10", "--paper-iters", "8", "--speed-runs", "0",
        "--quiet"]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    assert bench.main(TINY + ["--out", str(out)]) == 0
    return out


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_csv_has_every_run_and_matches_the_run_files(tiny):
    rows = read_csv(tiny / "runs.csv")
    assert len(rows) == 2 * 2 * 2 * 2  # protocols x optimizers x functions x runs
    for r in rows:
        rec = json.loads((tiny / "runs" / f"{r['protocol']}__{r['optimizer']}__{r['function']}"
                          f"__r{int(r['run']):02d}.json").read_text())
        assert int(r["seed"]) == rec["seed"]
        assert float(r["best"]) == rec["result"]["best"]
        assert int(r["evals"]) == rec["result"]["evals"]
        if r["protocol"] == "fair":
            assert int(r["evals"]) == 600
        else:
            assert int(r["n_iter"]) == 8 and 0 < int(r["evals"]) < 600
    # the paper protocol costs each algorithm what it costs: PSO 10 particles x (1 + 8)
    pso = {int(r["evals"]) for r in rows if r["protocol"] == "paper" and r["optimizer"] == "pso"}
    assert pso == {90}
    # run r of every optimizer shares its seed (common random numbers), runs differ
    seeds = {(r["run"], r["seed"]) for r in rows}
    assert len({s for _, s in seeds}) == 2 == len(seeds)


def table_rows(md: str, heading: str):
    block = md.split(heading, 1)[1].split("\n\n", 2)[1]
    return [line.strip("|").split("|") for line in block.splitlines()[2:]]


def test_markdown_tables_agree_with_the_csv(tiny):
    md = (tiny / "tables.md").read_text()
    rows = read_csv(tiny / "runs.csv")
    for protocol in ("paper", "fair"):
        part = md.split(f"## Protocol `{protocol}`", 1)[1].split("## Protocol", 1)[0]
        for fn, alias in (("sphere", "f1"), ("step", "f6")):
            cells = table_rows(part, f"### {alias} {fn}")
            assert {c[0].strip() for c in cells} == {"pso", "bas"}
            means = {}
            for c in cells:
                opt = c[0].strip()
                b = np.array([float(r["best"]) for r in rows if r["protocol"] == protocol
                              and r["optimizer"] == opt and r["function"] == fn])
                best, worst, mean = (float(c[i]) for i in (1, 2, 3))
                assert best == pytest.approx(b.min(), rel=1e-3, abs=1e-300)
                assert worst == pytest.approx(b.max(), rel=1e-3, abs=1e-300)
                assert mean == pytest.approx(b.mean(), rel=1e-3, abs=1e-300)
                means[opt] = (b.mean(), int(c[5]))
            best_opt = min(means, key=lambda o: means[o][0])
            assert means[best_opt][1] == 1
    assert "Mean rank" in md and "Machine:" in md
    ov = (tiny / "overview.md").read_text()
    for protocol in ("paper", "fair"):
        part = ov.split(f"## Protocol `{protocol}`", 1)[1].split("## Protocol", 1)[0]
        line = next(ln for ln in part.splitlines() if ln.startswith("| f1 sphere"))
        cols = [c.strip() for c in line.strip("|").split("|")][1:]
        b = {o: np.mean([float(r["best"]) for r in rows if r["protocol"] == protocol
                         and r["optimizer"] == o and r["function"] == "sphere"])
             for o in ("pso", "bas")}
        header = next(ln for ln in part.splitlines() if ln.startswith("| function"))
        order = [c.strip() for c in header.strip("|").split("|")][1:]
        for o, cell in zip(order, cols):
            assert float(cell.split(" (")[0]) == pytest.approx(b[o], rel=1e-2)


def test_summary_plots_manifest_and_resume(tiny):
    summary = json.loads((tiny / "summary.json").read_text())
    assert set(summary["fair"]["table"]) == {"sphere", "step"}
    for protocol in ("paper", "fair"):
        assert (tiny / f"convergence_{protocol}_sphere.png").stat().st_size > 1000
        assert (tiny / f"boxes_{protocol}_step.png").stat().st_size > 1000
    manifest = json.loads((tiny / "manifest.json").read_text())
    assert manifest["n_tasks"] == 16 and "runs.csv" in manifest["files"]
    before = {p.name: p.stat().st_mtime_ns for p in (tiny / "runs").glob("*.json")}
    csv_before = (tiny / "runs.csv").read_text()
    assert bench.main(TINY + ["--out", str(tiny), "--no-plots"]) == 0
    after = {p.name: p.stat().st_mtime_ns for p in (tiny / "runs").glob("*.json")}
    assert after == before  # nothing ran again
    assert (tiny / "runs.csv").read_text() == csv_before


def test_bad_arguments_fail_with_one_line(tmp_path, capsys):
    assert bench.main(["--optimizers", "nope", "--out", str(tmp_path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown optimizer 'nope'" in err[0]
    assert bench.main(["--functions", "f99", "--out", str(tmp_path), "--quiet"]) == 2
    assert bench.main(["--runs", "0", "--out", str(tmp_path), "--quiet"]) == 2
    assert not (tmp_path / "runs.csv").exists()


def test_peer_reference_counts_evaluations_exactly():
    from planner.core.functions import get_function

    problem = get_function("sphere").problem(3)
    counted = bench.Counted(problem, 10)
    F = counted.batch(np.ones((7, 3)))
    assert np.all(F == 3.0) and counted.n == 7
    F = counted.batch(np.zeros((7, 3)))
    assert counted.n == 10 and np.all(F[:3] == 0.0) and np.all(np.isinf(F[3:]))
    assert counted.one(np.ones(3)) == np.inf and counted.n == 10
    assert bench._divisor_near(80_000, 450) == 400
    rec = bench.run_one(3, "fair", "de", "sphere", 3, 500, 0, 0)
    assert rec["evals"] == 500 and rec["history"]["n_evals"][-1] == 500


def test_targets_count_ties_as_first_and_ranks_share():
    rows = [{"protocol": "fair", "optimizer": o, "function": fn, "best": v, "evals": 1,
             "seconds": 0.0}
            for o, fn, v in [("ibso", "a", 0.0), ("pso", "a", 0.0), ("de", "a", 0.0),
                             ("ibso", "b", 1.0), ("pso", "b", 2.0), ("de", "b", 0.5),
                             ("ibso", "c", 3.0), ("pso", "c", 1.0), ("de", "c", 5.0)]]
    table = bench.summarize(rows, "fair", ["a", "b", "c"], ["ibso", "pso", "de"])
    assert table["a"]["ibso"]["rank"] == table["a"]["pso"]["rank"] == 1
    assert table["b"]["de"]["rank"] == 1 and table["b"]["pso"]["rank"] == 3
    t = bench.targets(table, ["a", "b", "c"])
    assert t["ibso_first_among_rivals"] == ["a", "b"]
    assert t["ibso_beats_de"] == ["c"] and t["ties_de"] == ["a"]
    ranks = bench.mean_ranks(table, ["ibso", "pso", "de"])
    assert ranks["ibso"] == pytest.approx((1 + 2 + 2) / 3)


def test_convergence_bands_are_step_functions_of_the_history():
    e, b = np.array([10, 20, 40]), np.array([5.0, 3.0, 1.0])
    assert np.array_equal(best_on_grid(e, b, [5, 10, 19, 20, 39, 40, 100]),
                          [np.inf, 5.0, 5.0, 3.0, 3.0, 1.0, 1.0])
    runs = [(e, b), (e, b * 2), (e, b * 3)]
    grid, med, q25, q75 = curve_band(runs, n_points=20)
    assert grid[0] == 10 and grid[-1] == 40
    assert np.all(q25 <= med) and np.all(med <= q75)
    assert med[-1] == pytest.approx(2.0) and np.all(np.diff(med) <= 0)


def test_quick_mode_is_tiny():
    args = bench.build_parser().parse_args(["--quick"])
    bench.resolve(args)
    assert args.functions == ["sphere", "rastrigin"]
    assert args.optimizers[:2] == ["ibso", "pso"] and len(args.optimizers) <= 3
    assert (args.runs, args.evals, args.dim, args.peer_runs) == (2, 2000, 10, 1)
    assert args.paper_pop * args.paper_iters <= 200 and args.protocols == ["paper", "fair"]


def test_keep_others_reruns_one_optimizer_and_keeps_the_rivals_runs(tmp_path):
    import shutil

    args = ["--functions", "sphere", "--runs", "2", "--dim", "4", "--evals", "600",
            "--protocol", "rotated", "--speed-runs", "0", "--no-plots", "--quiet"]
    out = tmp_path / "rot"
    assert bench.main(args + ["--optimizers", "pso,bas", "--out", str(out)]) == 0
    before = {(r["optimizer"], r["run"]): r["best"] for r in read_csv(out / "runs.csv")}
    shutil.rmtree(out / "runs")  # as in the repository: runs.csv only
    assert bench.main(args + ["--optimizers", "pso", "--keep-others", "--out", str(out)]) == 0
    after = {(r["optimizer"], r["run"]): r["best"] for r in read_csv(out / "runs.csv")}
    assert after == before  # pso re-run (same seeds, same runs), bas kept from the file
    table = json.loads((out / "summary.json").read_text())["rotated"]["table"]["sphere"]
    assert set(table) == {"pso", "bas"}
    with pytest.raises(bench.InputError, match="runs.csv"):
        bench.kept_rows(tmp_path / "missing.csv", ["rotated"], {"pso"})
