"""``ibso plan compare``: every registry optimizer on the 10 benchmark functions, one table.

    ibso plan compare --evals 20000 --runs 3 --dim 30 [--functions ...] [--optimizers ...] [--seed 0]

Prints a markdown table of the median best per function and optimizer, with the mean
rank (rank per function by median, ties averaged).  Run ``r`` of every optimizer and
function uses the same child ``r`` of one ``SeedSequence(--seed)`` (f7's noise too), so
the comparison is paired and reproducible.  ``random`` is left out unless named.  The
default budget is small (a quick look, not the paper protocol: see
``scripts/bench_functions.py``).  ``--out DIR`` also writes ``compare.md``,
``runs.csv`` and ``manifest.json`` there.
"""

from __future__ import annotations

import argparse
import csv
import io
import logging
import math
import time
from pathlib import Path

import numpy as np

from kernel.files import InputError
from kernel.limits import MAX_EVALS
from planner.commands.function import make_optimizer, parse_int

log = logging.getLogger(__name__)

DEFAULT_EVALS = 10_000
DEFAULT_RUNS = 3


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--evals", default=str(DEFAULT_EVALS), help=f"evaluations per run (default {DEFAULT_EVALS:,})"
    )
    p.add_argument("--runs", default=str(DEFAULT_RUNS), help=f"runs per cell (default {DEFAULT_RUNS})")
    p.add_argument("--dim", default="30", help="number of variables (default 30)")
    p.add_argument("--functions", nargs="+", default=None, help="names or f1..f10 (default all 10)")
    p.add_argument("--optimizers", nargs="+", default=None, help="registry names (default all but random)")
    p.add_argument("--seed", default="0", help="root seed of the SeedSequence (default 0)")
    p.add_argument("--out", type=Path, default=None, help="also write the table and runs here")


def run_seeds(root: int, runs: int) -> list[int]:
    """Integer seeds of ``runs`` children of ``SeedSequence(root)``."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence(root).spawn(runs)]


def compare(functions, optimizers, dim: int, evals: int, runs: int, seed: int = 0) -> dict:
    """Best cost of every run, ``{function: {optimizer: [best per run]}}``, plus wall times.

    Parameters
    ----------
    functions : list of BenchmarkFunction
    optimizers : list of str
        Registry names (default hyper-parameters).
    dim, evals, runs, seed : int

    Returns
    -------
    dict
        ``best[f][o]`` (list of float), ``seconds[o]`` (total), ``seeds`` (list of int).
    """
    from planner import minimize

    seeds = run_seeds(seed, runs)
    best: dict[str, dict[str, list[float]]] = {f.name: {o: [] for o in optimizers} for f in functions}
    seconds = {o: 0.0 for o in optimizers}
    for o in optimizers:
        t0 = time.perf_counter()
        for f in functions:
            for s in seeds:
                res = minimize(f.problem(dim, noise_seed=s), o, evals, rng=s)
                best[f.name][o].append(res.f)
        seconds[o] = time.perf_counter() - t0
        log.info("compare: %s done in %.1f s", o, seconds[o])
    return {"best": best, "seconds": seconds, "seeds": seeds}


def rank_table(best: dict) -> tuple[dict, dict]:
    """Median per cell and rank per function by median (1 = best, ties averaged).

    Returns
    -------
    median : dict ``{function: {optimizer: float}}``
    ranks : dict ``{function: {optimizer: float}}``
    """
    from scipy.stats import rankdata

    median, ranks = {}, {}
    for f, row in best.items():
        names = list(row)
        med = np.array([np.median(row[o]) for o in names])
        median[f] = dict(zip(names, med.tolist()))
        ranks[f] = dict(zip(names, rankdata(med, method="average").tolist()))
    return median, ranks


def markdown(best: dict, title: str) -> str:
    """The comparison as a markdown table (rows functions, columns optimizers)."""
    median, ranks = rank_table(best)
    functions = list(best)
    names = list(best[functions[0]])
    lines = [title, "", "| function | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for f in functions:
        cells = []
        for o in names:
            v = median[f][o]
            text = "inf" if not math.isfinite(v) else ("0" if v == 0 else f"{v:.3g}")
            cells.append(f"**{text}**" if ranks[f][o] == min(ranks[f].values()) else text)
        lines.append(f"| {f} | " + " | ".join(cells) + " |")
    mean_rank = {o: float(np.mean([ranks[f][o] for f in functions])) for o in names}
    lines.append("| mean rank | " + " | ".join(f"{mean_rank[o]:.2f}" for o in names) + " |")
    return "\n".join(lines)


def run(args) -> int:
    from planner.core.functions import FUNCTIONS, get_function
    from planner.optimizers.registry import names as registry_names

    evals = parse_int(args.evals, "--evals", high=MAX_EVALS)
    runs = parse_int(args.runs, "--runs")
    seed = parse_int(args.seed, "--seed", low=0)
    try:
        functions = [get_function(n) for n in args.functions] if args.functions else list(FUNCTIONS)
    except KeyError as exc:
        raise InputError(f"--functions: {exc.args[0]}") from None
    dim = parse_int(args.dim, "--dim", low=max(f.min_dim for f in functions))
    optimizers = args.optimizers or [n for n in registry_names() if n != "random"]
    for o in optimizers:  # fail on a bad name or a budget below one population before running
        opt = make_optimizer(o, None, None, {})
        pop = getattr(opt, "pop_size", 1)
        if isinstance(pop, int) and pop > evals:
            raise InputError(f"--evals: {evals} is below {o}'s population of {pop}")
    out = compare(functions, optimizers, dim, evals, runs, seed)
    title = (
        f"Median best of {runs} runs, D = {dim}, {evals:,} evaluations per run, "
        f"root seed {seed} (bold: best per function; rank by median)"
    )
    table = markdown(out["best"], title)
    print(table)
    if args.out is not None:
        _write(args, out, table)
    return 0


def _write(args, out: dict, table: str) -> None:
    from kernel.cli import write_manifest
    from kernel.files import atomic_write_text

    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["function", "optimizer", "run", "seed", "best"])
    for f, row in out["best"].items():
        for o, vals in row.items():
            for r, (s, v) in enumerate(zip(out["seeds"], vals)):
                w.writerow([f, o, r, s, repr(float(v))])
    atomic_write_text(args.out / "runs.csv", buf.getvalue())
    atomic_write_text(args.out / "compare.md", table + "\n")
    write_manifest(
        args.out,
        "ibso plan compare",
        {k: v for k, v in vars(args).items() if not k.startswith("_")},
        seed=args.seed,
        extra={"seconds": out["seconds"], "seeds": out["seeds"]},
    )
