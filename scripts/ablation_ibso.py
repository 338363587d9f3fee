#!/usr/bin/env python
"""IBSO ablation: each mechanism off in turn, and the step/antenna/beta/omega/pop settings.

    nice .venv/bin/python scripts/ablation_ibso.py --out results/ablation --seeds 10

Runs every configuration of :data:`CONFIGS` on the 10 benchmark functions (D = 30,
80,000 evaluations by default).  Seed ``s`` of every configuration and function is the
same child of one ``SeedSequence(--seed)`` (common random numbers: differences between
configurations are paired).  One JSON file per run under ``OUT/runs/`` makes an
interrupted batch resume where it stopped.  Writes ``OUT/runs.csv`` (every run),
``OUT/ablation.md`` (the table) and ``OUT/summary.json``.

Choice rule for the default: rank the configurations on each function by their median
best (below 1e-8 a mean says little); the default is the configuration with the best mean
rank over the 10 functions, and a paired Wilcoxon signed-rank test per function (p < 0.05)
counts where a variant is significantly better or worse than its reference: ``hybrid`` for
the hybrid rows, ``paper`` for the paper rows (each row changes one thing from it).
``--rotated`` runs the functions shifted off the origin and the box centre and rotated
(:meth:`planner.core.functions.BenchmarkFunction.shifted_rotated`, one instance per seed).
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from kernel.cli import guarded, write_manifest
from kernel.files import InputError, atomic_write_json, atomic_write_text
from planner import minimize
from planner.core.functions import FUNCTIONS, get_function
from planner.optimizers.levy import mantegna_sigma

#: name -> (preset, overrides, what it tests); every `hybrid` row changes one thing from the
#: default `hybrid`, every `paper` row one thing from `paper`
CONFIGS: dict[str, tuple[str, dict, str]] = {
    "hybrid": ("hybrid", {}, "the default (DE/bee-colony swarm, then the ES end phase)"),
    "paper": ("paper", {}, "the reconstruction of the paper (beta = 2 as the Gaussian limit, "
              "onlooker bees on)"),
    "paper-no-onlooker": ("paper", {"onlooker": False}, "the paper without the onlooker bees "
                          "(employed bees only)"),
    "paper-beta1.5": ("paper", {"beta": 1.5}, "the paper with Mantegna's beta = 1.5"),
    "no-local": ("hybrid", {"local": 0.0}, "no ES end phase: the swarm spends the whole budget"),
    "no-restart": ("hybrid", {"restart": None}, "never restart a stalled swarm"),
    "restart10": ("hybrid", {"restart": 10}, "restart after 10 stalled iterations (default 40)"),
    "no-levy": ("hybrid", {"levy": False}, "no Levy factor (plain BAS move)"),
    "no-disturbance": ("hybrid", {"disturbance": False}, "no sinusoidal disturbance"),
    "no-bee_search": ("hybrid", {"bee_search": False, "onlooker": False},
                    "no bee-colony search at all (employed and onlooker)"),
    "no-onlooker": ("hybrid", {"onlooker": False}, "employed bees only"),
    "diff0.5": ("hybrid", {"diff_scale": 0.5}, "step 0.5 x the difference length (default 0.3)"),
    "beta2": ("hybrid", {"beta": 2.0}, "beta = 2 as the Gaussian limit"),
    "pop50": ("hybrid", {"pop_size": 50}, "N = 50"),
    "omega1": ("hybrid", {"omega": 1.0}, "disturbance exponent 1"),
    "antenna1": ("hybrid", {"antenna": 1.0}, "antenna length = step (default 2 x step)"),
    "no-elite": ("hybrid", {"elite": False}, "no gbest guidance in the bee search"),
    "no-greedy": ("hybrid", {"greedy": False}, "beetle moves accepted unconditionally"),
    "no-antenna_select": ("hybrid", {"antenna_select": False}, "never move to the better antenna"),
    "clip": ("hybrid", {"repair": "clip"}, "bound repair by clipping (default midpoint)"),
}


def child_seeds(root: int, n: int) -> list[int]:
    """``n`` integer seeds, children of ``SeedSequence(root)``."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(root).spawn(n)]


def run_one(task: dict) -> dict:
    """One run; ``task`` has config, function, seed_index, seed, dim, evals."""
    preset, over, _ = CONFIGS[task["config"]]
    fn = get_function(task["function"])
    if task.get("rotated"):
        problem = fn.shifted_rotated(task["dim"], np.random.SeedSequence(task["seed"], spawn_key=(3,)),
                                     noise_seed=task["seed"])
    else:
        problem = fn.problem(task["dim"], noise_seed=task["seed"])
    t0 = time.perf_counter()
    res = minimize(problem, "ibso", task["evals"], rng=task["seed"], preset=preset, **over)
    return {**task, "best": res.f, "n_evals": res.n_evals, "n_iter": res.n_iter,
            "evals_to_best": res.evals_to_best, "wall_time_s": time.perf_counter() - t0}


def run_file(out: Path, task: dict) -> Path:
    safe = task["config"].replace("+", "plus_").replace("-", "minus_")
    return out / "runs" / f"{safe}__{task['function']}__{task['seed_index']:03d}.json"


def run_batch(tasks: list[dict], out: Path, jobs: int, quiet: bool) -> list[dict]:
    """Run what is missing (one file per run), then load every run."""
    todo = [t for t in tasks if not run_file(out, t).exists()]
    done = 0

    def save(rec):
        nonlocal done
        atomic_write_json(run_file(out, rec), rec)
        done += 1
        if not quiet and (done % 20 == 0 or done == len(todo)):
            print(f"ablation: {done}/{len(todo)} runs", file=sys.stderr, flush=True)

    if jobs > 1:
        with ProcessPoolExecutor(max_workers=jobs) as ex:
            for rec in ex.map(run_one, todo, chunksize=4):
                save(rec)
    else:
        for t in todo:
            save(run_one(t))
    return [json.loads(run_file(out, t).read_text()) for t in tasks]


def ranks_by_median(table: dict[str, dict[str, np.ndarray]], configs, functions):
    """Rank (1 = best median, ties averaged) of every config on every function."""
    from scipy.stats import rankdata

    R = {}
    for f in functions:
        means = np.array([np.median(table[c][f]) for c in configs])
        R[f] = dict(zip(configs, rankdata(means, method="average")))
    return R


def reference_of(config: str) -> str:
    """The row a configuration is compared with: its preset's default row."""
    return "paper" if CONFIGS[config][0] == "paper" else "hybrid"


def paired_tests(table, configs, functions, alpha: float = 0.05):
    """Per config: functions where it is significantly better / worse than its reference."""
    from scipy.stats import wilcoxon

    out = {}
    for c in configs:
        better, worse = [], []
        base = reference_of(c)
        if c != base and base in table:
            for f in functions:
                a, b = table[c][f], table[base][f]
                diff = a - b
                if np.all(diff == 0) or a.size < 5:
                    continue
                p = wilcoxon(a, b, zero_method="zsplit").pvalue
                if p < alpha:
                    (better if np.median(diff) < 0 or np.mean(diff) < 0 else worse).append(f)
        out[c] = {"better": better, "worse": worse}
    return out


def fmt(v: float) -> str:
    if not math.isfinite(v):
        return "inf"
    return "0" if v == 0 else f"{v:.2e}"


def write_tables(records: list[dict], out: Path, args) -> dict:
    configs = [c for c in CONFIGS if any(r["config"] == c for r in records)]
    functions = [f.name for f in FUNCTIONS if any(r["function"] == f.name for r in records)]
    table = {c: {f: np.array([r["best"] for r in records if r["config"] == c and r["function"] == f])
                 for f in functions} for c in configs}
    R = ranks_by_median(table, configs, functions)
    mean_rank = {c: float(np.mean([R[f][c] for f in functions])) for c in configs}
    ref = "hybrid / paper"
    tests = paired_tests(table, configs, functions)
    secs = {c: float(np.mean([r["wall_time_s"] for r in records if r["config"] == c])) for c in configs}

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["config", "function", "seed_index", "seed", "dim", "evals", "best", "n_evals",
                "n_iter", "evals_to_best", "wall_time_s"])
    for r in records:
        w.writerow([r["config"], r["function"], r["seed_index"], r["seed"], r["dim"], r["evals"],
                    repr(float(r["best"])), r["n_evals"], r["n_iter"], r["evals_to_best"],
                    f"{r['wall_time_s']:.4f}"])
    atomic_write_text(out / "runs.csv", buf.getvalue())

    n_seeds = len({r["seed_index"] for r in records})
    kind = "shifted and rotated" if args.rotated else "as defined (optima at the origin)"
    lines = [f"# IBSO ablation (D = {args.dim}, {args.evals:,} evaluations, {n_seeds} seeds, "
             f"functions {kind})", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs, "
             f"{platform.platform()}, Python {platform.python_version()}; "
             f"date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; root seed {args.seed}.",
             "", "Median best over the seeds (lower is better); rank per function by median, "
             "`mean rank` over the functions.  `sig. better / worse`: functions where a paired "
             "Wilcoxon signed-rank test (p < 0.05) says the variant differs from its reference "
             "(`hybrid` for the hybrid rows, `paper` for the paper rows).", "",
             "| config | " + " | ".join(functions) + " | mean rank | sig. better | sig. worse | s/run |",
             "|---" * (len(functions) + 5) + "|"]
    for c in sorted(configs, key=lambda c: mean_rank[c]):
        cells = [fmt(float(np.median(table[c][f]))) for f in functions]
        lines.append(f"| {c} | " + " | ".join(cells) + f" | {mean_rank[c]:.2f} | "
                     f"{len(tests[c]['better'])} | {len(tests[c]['worse'])} | {secs[c]:.2f} |")
    lines += ["", "Mean best:", "",
              "| config | " + " | ".join(functions) + " |", "|---" * (len(functions) + 1) + "|"]
    for c in configs:
        lines.append(f"| {c} | " + " | ".join(fmt(float(np.mean(table[c][f]))) for f in functions)
                     + " |")
    lines += ["", "Configurations:", ""]
    for c in configs:
        preset, over, what = CONFIGS[c]
        detail = ", ".join(f"{k}={v}" for k, v in over.items()) or "-"
        lines.append(f"- `{c}`: preset `{preset}`, {detail}: {what}.")
    lines += ["", "Significant differences from the reference row:", ""]
    for c in configs:
        if tests[c]["better"] or tests[c]["worse"]:
            lines.append(f"- `{c}` (vs `{reference_of(c)}`): better on {', '.join(tests[c]['better']) or 'none'}; "
                         f"worse on {', '.join(tests[c]['worse']) or 'none'}.")
    lines += ["", "Levy degeneracy: Mantegna's sigma_u at beta = 2 through the raw formula is "
              f"{mantegna_sigma(2.0, raw=True):.3e} (at beta = 1.5 it is {mantegna_sigma(1.5):.4f}), "
              "so the paper's beta = 2 taken literally multiplies every beetle move by about 1e-8; "
              "`paper` reads beta = 2 as the Gaussian limit (standard normal factors).", ""]
    atomic_write_text(out / "ablation.md", "\n".join(lines))
    summary = {"mean_rank": mean_rank, "reference": ref, "rank_by": "median", "tests_vs_reference": tests,
               "seconds_per_run": secs,
               "mean": {c: {f: float(np.mean(table[c][f])) for f in functions} for c in configs},
               "median": {c: {f: float(np.median(table[c][f])) for f in functions} for c in configs},
               "best_config": min(mean_rank, key=mean_rank.get),
               "sigma_u_raw_beta2": mantegna_sigma(2.0, raw=True)}
    atomic_write_json(out / "summary.json", summary)
    return summary


def shift_check(out: Path, optimizers: list[str], seeds: list[int], dim: int, evals: int) -> Path:
    """Centre-bias check: the same functions with the optimum moved off the origin.

    An optimizer that is drawn to the centre of the box (the origin here) looks far
    better on the unshifted functions than it is; moving the optimum exposes it.
    Writes ``OUT/shift_check.md`` (mean best over ``seeds``).
    """
    from planner import FunctionProblem

    cases = [("sphere", 37.0), ("rastrigin", 1.7), ("ackley", 11.0), ("griewank", 210.0)]
    lines = [f"# Centre-bias check (D = {dim}, {evals:,} evaluations, {len(seeds)} seeds)", "",
             "Mean best on each function as defined (optimum at the origin) and shifted "
             "(optimum moved to `shift` in every coordinate, same box).", "",
             "| function | shift | " + " | ".join(optimizers) + " |",
             "|---" * (len(optimizers) + 2) + "|"]
    for name, sh in cases:
        fn = get_function(name)
        for shift in (0.0, sh):
            prob = FunctionProblem(lambda X, f=fn, s=shift: f(X - s), np.full(dim, fn.lower),
                                   np.full(dim, fn.upper), name=f"{name}+{shift}")
            cells = [fmt(float(np.mean([minimize(prob, o, evals, rng=s).f for s in seeds])))
                     for o in optimizers]
            lines.append(f"| {name} | {shift:g} | " + " | ".join(cells) + " |")
    return atomic_write_text(out / "shift_check.md", "\n".join(lines) + "\n")


@guarded
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="output folder")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--evals", type=int, default=80_000)
    ap.add_argument("--dim", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0, help="root SeedSequence")
    ap.add_argument("--configs", nargs="*", default=None, help=f"subset of: {' '.join(CONFIGS)}")
    ap.add_argument("--functions", nargs="*", default=None, help="subset of the 10 functions")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes")
    ap.add_argument("--rotated", action="store_true",
                    help="the functions shifted off the origin and the box centre, and rotated")
    ap.add_argument("--report-only", action="store_true",
                    help="only rebuild the tables from the run files already present")
    ap.add_argument("--shift-check", nargs="*", default=None, metavar="OPTIMIZER",
                    help="also run the centre-bias check with these optimizers "
                         "(default ibso stoa pso abc alo) on 3 seeds")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    if args.seeds < 1 or args.evals < 1 or args.dim < 2 or args.jobs < 1:
        raise InputError("--seeds, --evals, --jobs must be >= 1 and --dim >= 2")
    configs = args.configs or list(CONFIGS)
    bad = [c for c in configs if c not in CONFIGS]
    if bad:
        raise InputError(f"--configs: unknown {', '.join(bad)}; known: {', '.join(CONFIGS)}")
    functions = [get_function(f).name for f in (args.functions or [f.name for f in FUNCTIONS])]
    seeds = child_seeds(args.seed, args.seeds)
    tasks = [{"config": c, "function": f, "seed_index": i, "seed": s, "dim": args.dim,
              "evals": args.evals, "rotated": args.rotated}
             for c in configs for f in functions for i, s in enumerate(seeds)]
    if args.report_only:
        records = [json.loads(run_file(args.out, t).read_text()) for t in tasks
                   if run_file(args.out, t).exists()]
        if not records:
            raise InputError(f"--report-only: no run files under {args.out / 'runs'}")
        # only configurations with every function and seed done (paired comparisons)
        count = {c: sum(r["config"] == c for r in records) for c in configs}
        full = len(functions) * len(seeds)
        records = [r for r in records if count[r["config"]] == full]
    else:
        records = run_batch(tasks, args.out, args.jobs, args.quiet)
    summary = write_tables(records, args.out, args)
    write_manifest(args.out, "scripts/ablation_ibso.py", vars(args), seed=args.seed,
                   extra={"n_runs": len(records)})
    if args.shift_check is not None:
        shift_check(args.out, args.shift_check or ["ibso", "stoa", "pso", "abc", "alo"],
                    seeds[:3], args.dim, args.evals)
    if not args.quiet:
        print((args.out / "ablation.md").read_text())
        print(f"best mean rank: {summary['best_config']}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
