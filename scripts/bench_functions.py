"""The paper's Table 3 protocol: every optimizer on the 10 benchmark functions, two protocols.

* ``paper``: population 100, 200 iterations, whatever evaluations that costs each
  algorithm (reported beside the results; BAS has a single beetle).
* ``fair``: one equal evaluation budget (80,000) for every algorithm, each at its
  own default settings, plus outside references: scipy's ``differential_evolution``
  (evaluations counted exactly), CMA-ES (``cma``, with restarts until the budget
  is spent), mealpy's original PSO and niapy's ABC (bench extra).

Runs go through ``batchrun`` (one JSON per run under ``OUT/runs/``, resumable,
``--jobs``/``--scheduler``).  Output in ``OUT``: ``runs.csv`` (every run),
``tables.md`` (best, worst, mean, std, rank by mean, evaluations; mean ranks;
targets; speed), ``convergence.csv`` (median/IQR bands), ``convergence_*.png``
and ``boxes_*.png``, ``summary.json`` and ``manifest.json``.

    nice .venv/bin/python scripts/bench_functions.py --jobs 2           # the full table
    .venv/bin/python scripts/bench_functions.py --quick --out /tmp/q    # a smoke test
"""
from __future__ import annotations

import argparse
import csv
import io
import json
import logging
import os
import platform
import sys
import time
from pathlib import Path

# One BLAS thread per run: runs are parallel already (--jobs), and on a shared machine a
# threaded 30x30 eigendecomposition (CMA-ES) was measured 20x slower than a single thread.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from batchrun import add_batch_arguments, make_tasks, run_batch
from planner import Problem, Termination, minimize
from planner.core.functions import function_names, get_function
from planner.optimizers import names as registry_names
from kernel.cli import guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write, atomic_write_json, atomic_write_text

log = logging.getLogger("bench_functions")

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "results" / "functions"

#: our optimizers: label -> (registry name, hyper-parameters); "ibso-paper" is the paper preset
OURS = {"ibso": ("ibso", {}), "ibso-paper": ("ibso", {"preset": "paper"}),
        "pso": ("pso", {}), "bas": ("bas", {}), "bas-swarm": ("bas-swarm", {}),
        "abc": ("abc", {}), "gabc": ("gabc", {}), "alo": ("alo", {}), "stoa": ("stoa", {}),
        "aco-r": ("aco-r", {})}
#: single-agent algorithms: no population to set in the paper protocol
NO_POPULATION = {"bas"}
PEERS = ("de", "cma-es", "mealpy-pso", "niapy-abc")
#: the paper preset runs on a per-iteration schedule (5 x 100 x 200 = 100,000 evaluations in the
#: paper protocol), so it is left out of ``fair``; it runs in ``shifted`` and ``rotated``
PAPER_ONLY = {"ibso-paper"}
#: the issue's target: IBSO first among these (fair protocol, mean over runs)
TARGET_RIVALS = ("pso", "bas", "bas-swarm", "abc", "alo", "stoa")
HISTORY_POINTS = 60


# ----------------------------------------------------------------- one run
class Counted:
    """Counts evaluations exactly, refuses any beyond ``budget`` (cost inf), keeps best-so-far."""

    def __init__(self, problem, budget: int):
        self.problem, self.budget = problem, int(budget)
        self.n = 0
        self.best = np.inf
        self.rows: list[tuple[int, float]] = []

    def batch(self, X) -> np.ndarray:
        """Costs of ``X (S, D)``; rows beyond the budget are not evaluated."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        F = np.full(X.shape[0], np.inf)
        k = min(X.shape[0], self.budget - self.n)
        if k > 0:
            F[:k] = self.problem.evaluate(X[:k])
            self.n += k
            self.best = min(self.best, float(F[:k].min()))
            self.rows.append((self.n, self.best))
        return F

    def one(self, x) -> float:
        return float(self.batch(np.asarray(x, dtype=float)[None, :])[0])


def _thin(n_evals, best, n_points=HISTORY_POINTS) -> dict:
    """At most ``n_points`` history rows, log-spaced, always keeping the last."""
    n_evals, best = np.asarray(n_evals), np.asarray(best, dtype=float)
    if n_evals.size > n_points:
        idx = np.unique(np.geomspace(1, n_evals.size, n_points).astype(int) - 1)
        n_evals, best = n_evals[idx], best[idx]
    return {"n_evals": n_evals.astype(int).tolist(),
            "best": [float(v) if np.isfinite(v) else None for v in best]}


def _divisor_near(budget: int, target: int) -> int:
    """The divisor of ``budget`` (>= 5) closest to ``target`` (smaller on ties)."""
    divs = [d for d in range(5, budget + 1) if budget % d == 0] or [budget]
    return min(divs, key=lambda d: (abs(d - target), d))


def _run_de(problem, budget, seed):
    from scipy.optimize import differential_evolution

    counted = Counted(problem, budget)
    S = _divisor_near(budget, 15 * problem.n_var)  # scipy's default popsize 15 per variable
    init = problem.lb + np.random.default_rng(seed).random((S, problem.n_var)) * problem.width
    differential_evolution(lambda X: counted.batch(X.T), list(zip(problem.lb, problem.ub)),
                           init=init, maxiter=budget // S - 1, popsize=1, tol=0.0, atol=0.0,
                           polish=False, vectorized=True, updating="deferred", seed=seed)
    return counted, {"population": S}


def _run_cma(problem, budget, seed):
    """CMA-ES, restarted from a random point whenever it stops, until the budget is spent.

    Bounds: the cost of the point clipped into the box, plus a penalty on the
    clipping distance told to CMA-ES only (cma's own per-solution transform costs
    more than the objective here).
    """
    import cma

    counted = Counted(problem, budget)
    rng = np.random.default_rng(seed)
    lb, ub, w = problem.lb, problem.ub, problem.width
    restarts = 0
    while counted.n < budget:
        x0 = lb + rng.random(problem.n_var) * w
        es = cma.CMAEvolutionStrategy(x0, 0.3 * float(w.mean()), {
            "seed": int(rng.integers(1, 2**31 - 1)), "verbose": -9,
            "maxfevals": budget - counted.n})
        while not es.stop() and counted.n < budget:
            X = np.asarray(es.ask())
            C = np.clip(X, lb, ub)
            F = counted.batch(C)
            if np.isinf(F).any() and counted.n >= budget:
                break
            penalty = np.sum(((X - C) / w) ** 2, axis=1) * (1.0 + np.abs(F))
            es.tell(list(X), (F + penalty).tolist())
        restarts += 1
    return counted, {"starts": restarts}


def _run_mealpy_pso(problem, budget, seed, pop_size=50):
    from mealpy import PSO, FloatVar

    counted = Counted(problem, budget)
    spec = {"obj_func": counted.one, "bounds": FloatVar(lb=problem.lb.tolist(), ub=problem.ub.tolist()),
            "minmax": "min", "log_to": None}
    model = PSO.OriginalPSO(epoch=max(1, budget // pop_size - 1), pop_size=pop_size)
    model.solve(spec, seed=seed)
    return counted, {"population": pop_size}


def _run_niapy_abc(problem, budget, seed, pop_size=50):
    from niapy.algorithms.basic import ArtificialBeeColonyAlgorithm
    from niapy.problems import Problem as NiaProblem
    from niapy.task import Task

    counted = Counted(problem, budget)

    class Wrapped(NiaProblem):
        def _evaluate(self, x):
            return counted.one(x)

    task = Task(problem=Wrapped(dimension=problem.n_var, lower=problem.lb, upper=problem.ub),
                max_evals=budget)
    limit = (pop_size // 2) * problem.n_var  # Karaboga & Basturk's SN * D, as ours
    ArtificialBeeColonyAlgorithm(population_size=pop_size, limit=limit, seed=seed).run(task)
    return counted, {"population": pop_size, "limit": limit}


PEER_RUNNERS = {"de": _run_de, "cma-es": _run_cma, "mealpy-pso": _run_mealpy_pso,
                "niapy-abc": _run_niapy_abc}


class Shifted(Problem):
    """``f(x - s)``: the same function with its optimum moved by ``s`` (a centre-bias check)."""

    def __init__(self, base: Problem, shift: np.ndarray):
        super().__init__(base.lb, base.ub, name=f"{base.name}-shifted", optimum=base.optimum)
        self.base, self.shift = base, np.asarray(shift, dtype=float)

    def _evaluate(self, X):
        return self.base.evaluate(X - self.shift)


def run_one(seed: int, protocol: str, optimizer: str, function: str, dim: int, evals: int,
            pop_size: int, iters: int) -> dict:
    """One run; the batch task.  Returns best, evaluations, seconds and a thinned history."""
    # the f7 noise stream is a child of the run's seed, independent of the optimizer's stream
    problem = get_function(function).problem(dim, noise_seed=np.random.SeedSequence(seed, spawn_key=(1,)))
    if protocol == "shifted":  # optimum moved by up to a quarter of the box width per coordinate
        shift_rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(2,)))
        problem = Shifted(problem, shift_rng.uniform(-0.25, 0.25, dim) * problem.width)
    elif protocol == "rotated":  # optimum off the origin and the centre, coordinates rotated
        problem = get_function(function).shifted_rotated(
            dim, np.random.SeedSequence(seed, spawn_key=(3,)),
            noise_seed=np.random.SeedSequence(seed, spawn_key=(1,)))
    t0 = time.perf_counter()
    if optimizer in OURS:
        name, hyper = OURS[optimizer]
        hyper = dict(hyper)
        if protocol == "paper":
            budget = Termination(max_iter=iters)
            if optimizer not in NO_POPULATION:
                hyper["pop_size"] = pop_size
        else:
            budget = evals
        res = minimize(problem, name, budget, rng=seed, **hyper)
        out = {"best": res.f, "evals": res.n_evals, "n_iter": res.n_iter,
               "seconds": res.wall_time_s, "history": _thin(res.history.n_evals, res.history.best)}
    else:
        if protocol == "paper":
            raise InputError(f"bench_functions: {optimizer} runs only with an evaluation budget")
        counted, info = PEER_RUNNERS[optimizer](problem, evals, seed)
        seconds = time.perf_counter() - t0
        n_ev, best = zip(*counted.rows) if counted.rows else ((0,), (np.inf,))
        out = {"best": counted.best, "evals": counted.n, "n_iter": None, "seconds": seconds,
               "history": _thin(n_ev, best), "info": info}
    out["best"] = float(out["best"])
    return out


# ------------------------------------------------------------ the batch
def peer_available(name: str) -> bool:
    module = {"de": "scipy.optimize", "cma-es": "cma", "mealpy-pso": "mealpy",
              "niapy-abc": "niapy"}[name]
    try:
        __import__(module)
        return True
    except ImportError:
        return False


def build_specs(args) -> list[tuple]:
    specs = []  # run-major: an interrupted batch has whole runs of every cell done
    for protocol in args.protocols:
        for r in range(args.runs):
            for opt in args.optimizers:
                if (opt in PEERS and protocol == "paper") or (opt in PEERS and r >= args.peer_runs):
                    continue
                if opt in PAPER_ONLY and protocol == "fair":
                    continue
                for fn in args.functions:
                    key = f"{protocol}__{opt}__{fn}__r{r:02d}"
                    kwargs = {"protocol": protocol, "optimizer": opt, "function": fn,
                              "dim": args.dim, "evals": args.evals, "pop_size": args.paper_pop,
                              "iters": args.paper_iters}
                    specs.append((key, run_one, kwargs, r))
    return specs


def rows_of(records) -> list[dict]:
    rows = []
    for rec in records:
        kw, res = rec["kwargs"], rec["result"]
        rows.append({"protocol": kw["protocol"], "optimizer": kw["optimizer"],
                     "function": kw["function"], "run": rec["stream"], "seed": rec["seed"],
                     "best": res["best"], "evals": res["evals"], "n_iter": res["n_iter"],
                     "seconds": res["seconds"], "history": res["history"]})
    return rows


#: the statistic each protocol ranks by (below 1e-8 a mean says little: the rotated protocol
#: ranks by the median)
RANK_STAT = {"paper": "mean", "fair": "mean", "shifted": "mean", "rotated": "median"}


def summarize(rows, protocol: str, functions, optimizers) -> dict:
    """Per function and optimizer: best, worst, mean, std, median, p95, mean evals and seconds,
    rank by :data:`RANK_STAT` of the protocol."""
    stat = RANK_STAT[protocol]
    table = {}
    for fn in functions:
        stats = {}
        for opt in optimizers:
            sel = [r for r in rows if r["protocol"] == protocol and r["optimizer"] == opt
                   and r["function"] == fn]
            if not sel:
                continue
            b = np.array([r["best"] for r in sel], dtype=float)
            stats[opt] = {"n_runs": len(sel), "best": float(b.min()), "worst": float(b.max()),
                          "mean": float(b.mean()), "std": float(b.std(ddof=1)) if b.size > 1 else 0.0,
                          "median": float(np.median(b)), "p95": float(np.percentile(b, 95)),
                          "evals": float(np.mean([r["evals"] for r in sel])),
                          "seconds": float(np.mean([r["seconds"] for r in sel]))}
        means = {o: s[stat] for o, s in stats.items()}
        for o in stats:  # competition rank: ties share the better rank
            stats[o]["rank"] = 1 + sum(m < means[o] for m in means.values())
        table[fn] = stats
    return table


def mean_ranks(table, optimizers) -> dict[str, float]:
    out = {}
    for o in optimizers:
        ranks = [t[o]["rank"] for t in table.values() if o in t]
        if ranks:
            out[o] = float(np.mean(ranks))
    return out


def targets(table, functions, stat: str = "mean") -> dict:
    """IBSO first among the named rivals (ties count as first), and IBSO vs DE (strictly lower
    ``stat``: mean or median)."""
    first, beats_de, ties_de, have_de = [], [], [], False
    for fn in functions:
        t = table.get(fn, {})
        if "ibso" not in t:
            continue
        rivals = [t[o][stat] for o in TARGET_RIVALS if o in t]
        if rivals and t["ibso"][stat] <= min(rivals):
            first.append(fn)
        if "de" in t:
            have_de = True
            if t["ibso"][stat] < t["de"][stat]:
                beats_de.append(fn)
            elif t["ibso"][stat] == t["de"][stat]:
                ties_de.append(fn)
    return {"ibso_first_among_rivals": first, "n_first": len(first),
            "rivals": [o for o in TARGET_RIVALS if any(o in table.get(fn, {}) for fn in functions)],
            "ibso_beats_de": beats_de if have_de else None, "n_beats_de": len(beats_de) if have_de else None,
            "ties_de": ties_de, "n_functions": len(functions), "stat": stat}


def measure_speed(dim: int, evals: int, reps: int, seed: int) -> list[dict]:
    """Wall seconds per run at ``evals`` evaluations on the sphere, interleaved in this process.

    ibso, pso and mealpy's PSO take turns (rep 1 of each, then rep 2, ...), so that
    they meet the same machine load; never cached, always measured afresh.
    """
    opts = ["ibso", "pso"] + (["mealpy-pso"] if peer_available("mealpy-pso") else [])
    opts = [o for o in opts if o in PEERS or OURS[o][0] in registry_names()]
    times = {o: [] for o in opts}
    for rep in range(reps):
        for o in opts:
            rec = run_one(seed + rep, "fair", o, "sphere", dim, evals, 0, 0)
            times[o].append(rec["seconds"] / rec["evals"])
    ref = np.median(times["mealpy-pso"]) if "mealpy-pso" in times else None
    out = []
    for o in opts:
        per = float(np.median(times[o]))
        out.append({"optimizer": o, "runs": reps, "dim": dim, "evals": evals,
                    "median_seconds": per * evals, "us_per_eval": 1e6 * per,
                    "mealpy_over_this": float(ref / per) if ref is not None else None})
    return out


# ------------------------------------------------------------------ output
def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and not np.isfinite(v):
        return "inf"
    return f"{v:.3e}" if isinstance(v, float) else str(v)


def kept_rows(path: Path, protocols, rerun) -> list[dict]:
    """Rows of ``path`` (an earlier ``runs.csv``) for the optimizers this batch does not run, in
    the batch's protocols (``--keep-others``: re-run one optimizer, keep its rivals' runs).
    Their histories are not in the file, so plots need every optimizer re-run."""
    if not path.is_file():
        raise InputError(f"bench_functions: {path}: --keep-others needs an earlier runs.csv there")
    rows = []
    with path.open(newline="", encoding="utf-8") as fh:
        for i, r in enumerate(csv.DictReader(fh), start=2):
            if r.get("protocol") not in protocols or r.get("optimizer") in rerun:
                continue
            try:
                rows.append({"protocol": r["protocol"], "optimizer": r["optimizer"],
                             "function": r["function"], "run": int(r["run"]), "seed": int(r["seed"]),
                             "best": float(r["best"]), "evals": int(r["evals"]),
                             "n_iter": int(r["n_iter"]) if r["n_iter"] else None,
                             "seconds": float(r["seconds"]), "history": None})
            except (KeyError, TypeError, ValueError) as exc:
                raise InputError(f"bench_functions: {path}: line {i}: {exc}") from None
    return rows


def write_csv(rows, path: Path) -> None:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["protocol", "optimizer", "function", "run", "seed", "best", "evals", "n_iter", "seconds"])
    for r in rows:
        w.writerow([r["protocol"], r["optimizer"], r["function"], r["run"], r["seed"],
                    repr(float(r["best"])), r["evals"], "" if r["n_iter"] is None else r["n_iter"],
                    f"{r['seconds']:.6f}"])
    atomic_write_text(path, buf.getvalue())


def markdown(summary: dict, args) -> str:
    lines = [f"# Benchmark functions: D = {args.dim}, {args.runs} runs per cell "
             f"({min(args.runs, args.peer_runs)} for the outside references)", "",
             f"Machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
             f"{args.n_cpus} logical CPUs shared with other jobs (wall times are noisy); "
             f"Python {platform.python_version()}, numpy {np.__version__}; "
             f"date {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.", ""]
    for protocol in args.protocols:
        table = summary[protocol]["table"]
        opts = [o for o in args.optimizers if any(o in t for t in table.values())]
        if protocol == "paper":
            lines += [f"## Protocol `paper`: population {args.paper_pop}, {args.paper_iters} "
                      "iterations (evaluations differ per algorithm)", ""]
        elif protocol == "fair":
            lines += [f"## Protocol `fair`: {args.evals} evaluations for every algorithm", ""]
        elif protocol == "shifted":
            lines += [f"## Protocol `shifted`: {args.evals} evaluations, every optimum moved by "
                      "s ~ U(-0.25, 0.25) x box width per coordinate (seeded per run)", ""]
        else:
            lines += [f"## Protocol `rotated`: {args.evals} evaluations, f(R (x - o) + x*): the "
                      "optimum o moved 10-40 % of the half-width off the centre in every "
                      "coordinate, a random rotation R (both seeded per run); ranks by median", ""]
        ranks = summary[protocol]["mean_ranks"]
        st = RANK_STAT[protocol]
        lines += [f"Mean rank (by {st}) over the functions (1 = best):", "",
                  "| optimizer | " + " | ".join(opts) + " |",
                  "|---|" + "---|" * len(opts),
                  "| mean rank | " + " | ".join(f"{ranks.get(o, float('nan')):.2f}" for o in opts) + " |",
                  ""]
        tg = summary[protocol]["targets"]
        if "ibso" in opts:
            lines.append(f"Target: IBSO first ({st}; ties count) among {', '.join(tg['rivals'])} on "
                         f"**{tg['n_first']}/{tg['n_functions']}** functions (target >= 8/10): "
                         f"{', '.join(tg['ibso_first_among_rivals']) or 'none'}.")
            if tg["n_beats_de"] is not None:
                lines.append(f"Target: IBSO's {st} below scipy DE's on **{tg['n_beats_de']}/"
                             f"{tg['n_functions']}** functions (target >= 6/10): "
                             f"{', '.join(tg['ibso_beats_de']) or 'none'}"
                             + (f"; ties: {', '.join(tg['ties_de'])}" if tg["ties_de"] else "") + ".")
            lines.append("")
        for fn in args.functions:
            stats = table.get(fn, {})
            if not stats:
                continue
            f = get_function(fn)
            lines += [f"### {f.alias} {fn} [{f.lower:g}, {f.upper:g}]^{args.dim}", "",
                      "| optimizer | best | worst | mean | std | rank | evals | s/run | median | p95 |",
                      "|---|---|---|---|---|---|---|---|---|---|"]
            for o in sorted(stats, key=lambda o: (stats[o]["rank"], opts.index(o))):
                s = stats[o]
                lines.append(f"| {o} | {_fmt(s['best'])} | {_fmt(s['worst'])} | {_fmt(s['mean'])} | "
                             f"{_fmt(s['std'])} | {s['rank']} | {s['evals']:.0f} | {s['seconds']:.2f} | "
                             f"{_fmt(s['median'])} | {_fmt(s['p95'])} |")
            lines.append("")
    sp = summary.get("speed") or []
    if sp:
        lines += [f"## Speed: wall seconds per run at {args.evals} evaluations, sphere, D = {args.dim} "
                  f"(median of {args.speed_runs} interleaved runs in one process)", "",
                  "| optimizer | runs | median s/run | us/eval | mealpy-pso us/eval / this |",
                  "|---|---|---|---|---|"]
        for s in sp:
            ratio = "-" if s["mealpy_over_this"] is None else f"{s['mealpy_over_this']:.1f}x"
            lines.append(f"| {s['optimizer']} | {s['runs']} | {s['median_seconds']:.3f} | "
                         f"{s['us_per_eval']:.2f} | {ratio} |")
        lines.append("")
    if args.skipped:
        lines += [f"Skipped (not installed): {', '.join(args.skipped)}.", ""]
    return "\n".join(lines)


def rival_lines(table, functions, stat: str) -> list[str]:
    """Per function, IBSO against the best of the target rivals: who, by how much."""
    rows = []
    for fn in functions:
        t = table.get(fn, {})
        rivals = {o: t[o][stat] for o in TARGET_RIVALS if o in t}
        if "ibso" not in t or not rivals:
            continue
        best = min(rivals, key=lambda o: rivals[o])
        mine, theirs = t["ibso"][stat], rivals[best]
        ratio = "tie" if mine == theirs else (f"{mine / theirs:.3g}" if theirs > 0 else "inf")
        verdict = "first" if mine <= theirs else "behind"
        rows.append(f"| {get_function(fn).alias} {fn} | {mine:.2e} | {best} | {theirs:.2e} | "
                    f"{ratio} | {verdict} |")
    if not rows:
        return []
    return [f"IBSO against the best target rival per function ({stat}s; ratio = IBSO / rival, "
            "below 1 is better):", "",
            "| function | ibso | best rival | its " + stat + " | ratio | ibso |",
            "|---|---|---|---|---|---|"] + rows + [""]


def overview(summary: dict, args) -> str:
    """Compact tables: mean final best (rank) per function and optimizer, per protocol."""
    md = markdown(summary, args)
    head = md.split("\n## ", 1)[0]
    lines = [head.strip(), ""]
    for protocol in args.protocols:
        table = summary[protocol]["table"]
        opts = [o for o in args.optimizers if any(o in t for t in table.values())]
        part = md.split(f"## Protocol `{protocol}`", 1)[1].split("\n### ", 1)[0]
        st = RANK_STAT[protocol]
        lines += [f"## Protocol `{protocol}`" + part.split("\n", 1)[0], "",
                  f"{st.capitalize()} of the final best over the runs (rank by {st}):", "",
                  "| function | " + " | ".join(opts) + " |", "|---|" + "---|" * len(opts)]
        for fn in args.functions:
            t = table.get(fn, {})
            cells = [f"{t[o][st]:.2e} ({t[o]['rank']})" if o in t else "-" for o in opts]
            lines.append(f"| {get_function(fn).alias} {fn} | " + " | ".join(cells) + " |")
        ev = [np.mean([t[o]["evals"] for t in table.values() if o in t]) for o in opts]
        lines.append("| evaluations/run | " + " | ".join(f"{e:.0f}" for e in ev) + " |")
        ranks = summary[protocol]["mean_ranks"]
        lines.append("| **mean rank** | " + " | ".join(f"**{ranks[o]:.2f}**" for o in opts) + " |")
        rest = part.split("\n", 1)[1]
        targets_lines = [ln for ln in rest.splitlines() if ln.startswith("Target")]
        lines += [""] + targets_lines + [""]
        lines += rival_lines(table, args.functions, st)
    if "## Speed" in md:
        lines.append("## Speed" + md.split("## Speed", 1)[1].split("\nSkipped", 1)[0])
    return "\n".join(lines).rstrip() + "\n"


def write_plots(rows, args, out: Path) -> tuple[list[Path], str]:
    from planner.plotting.convergence import curve_band, plot_convergence, plot_final_boxes

    import matplotlib.pyplot as plt

    paths, band = [], io.StringIO()
    w = csv.writer(band, lineterminator="\n")
    w.writerow(["protocol", "optimizer", "function", "n_evals", "median", "q25", "q75"])
    for protocol in args.protocols:
        for fn in args.functions:
            curves, finals = {}, {}
            for opt in args.optimizers:
                sel = [r for r in rows if r["protocol"] == protocol and r["optimizer"] == opt
                       and r["function"] == fn]
                if not sel:
                    continue
                curves[opt] = [(np.array(r["history"]["n_evals"]),
                                np.array([np.inf if v is None else v for v in r["history"]["best"]]))
                               for r in sel]
                finals[opt] = [r["best"] for r in sel]
                grid, med, q25, q75 = curve_band(curves[opt], n_points=40)
                for g, m, a, b in zip(grid, med, q25, q75):
                    w.writerow([protocol, opt, fn, int(round(g)), repr(float(m)), repr(float(a)),
                                repr(float(b))])
            if not curves:
                continue
            f = get_function(fn)
            title = f"{f.alias} {fn}, D = {args.dim}, protocol {protocol}"
            for kind, fig in (("convergence", plot_convergence(curves, title)),
                              ("boxes", plot_final_boxes(finals, title))):
                path = out / f"{kind}_{protocol}_{fn}.png"
                atomic_write(path, lambda p, fig=fig: fig.savefig(p, format="png", dpi=110))
                plt.close(fig)
                paths.append(path)
    return paths, band.getvalue()


# -------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=20, help="independent runs per cell (default 20)")
    p.add_argument("--peer-runs", type=int, default=5,
                   help="runs per cell for the (slow, Python-loop) outside references (default 5)")
    p.add_argument("--speed-runs", type=int, default=3,
                   help="interleaved timing runs of ibso, pso and mealpy-pso on the sphere (default 3; 0: none)")
    p.add_argument("--evals", type=int, default=80_000, help="fair-protocol budget (default 80000)")
    p.add_argument("--dim", type=int, default=30, help="dimension D (default 30)")
    p.add_argument("--paper-pop", type=int, default=100, help="paper-protocol population (100)")
    p.add_argument("--paper-iters", type=int, default=200, help="paper-protocol iterations (200)")
    p.add_argument("--functions", default="all", help="comma-separated names or f1..f10, or all")
    p.add_argument("--optimizers", default="all",
                   help="comma-separated labels (ours: " + ", ".join(OURS) + "; peers: "
                   + ", ".join(PEERS) + "), or all")
    p.add_argument("--protocol", choices=("paper", "fair", "both", "shifted", "rotated"),
                   default="both",
                   help="both = paper and fair; shifted = the fair budget with every optimum moved "
                        "off the centre; rotated = shifted off the origin and the centre and "
                        "rotated, ranked by median (write each to its own --out)")
    p.add_argument("--seed", type=int, default=2026, help="root seed of the batch")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--quick", action="store_true",
                   help="smoke test: sphere and rastrigin, ibso and pso (+de), 2 runs, D = 10, "
                        "2000 evaluations, paper protocol 20 x 10 iterations")
    p.add_argument("--no-plots", action="store_true", help="tables only")
    p.add_argument("--keep-others", action="store_true",
                   help="keep the runs of the optimizers not in --optimizers from OUT/runs.csv "
                        "(re-run one optimizer's rows; implies --no-plots)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_batch_arguments(p)
    return p


def resolve(args) -> None:
    if args.quick:
        args.runs, args.evals, args.dim = min(args.runs, 2), min(args.evals, 2000), min(args.dim, 10)
        args.paper_pop, args.paper_iters = min(args.paper_pop, 20), min(args.paper_iters, 10)
        if args.functions == "all":
            args.functions = "sphere,rastrigin"
        if args.optimizers == "all":
            args.optimizers = "ibso,pso,de"
    if args.quick:
        args.peer_runs, args.speed_runs = min(args.peer_runs, 1), min(args.speed_runs, 1)
    if args.speed_runs < 0:
        raise InputError("bench_functions: --speed-runs must be >= 0")
    for field in ("runs", "peer_runs", "evals", "dim", "paper_pop", "paper_iters"):
        if getattr(args, field) < 1:
            raise InputError(f"bench_functions: --{field.replace('_', '-')} must be >= 1")
    if args.dim < 2:
        raise InputError("bench_functions: --dim must be >= 2 (rosenbrock)")
    fns = function_names() if args.functions == "all" else [
        get_function(s).name for s in args.functions.split(",") if s.strip()]
    known = [o for o in OURS if OURS[o][0] in registry_names()] + list(PEERS)
    opts = known if args.optimizers == "all" else [s.strip() for s in args.optimizers.split(",") if s.strip()]
    for o in opts:
        if o not in OURS and o not in PEERS:
            raise InputError(f"bench_functions: unknown optimizer {o!r}; known: {', '.join(known)}")
    args.skipped = [o for o in opts if o in PEERS and not peer_available(o)]
    args.optimizers = [o for o in opts if o not in args.skipped]
    args.functions = fns
    args.protocols = ["paper", "fair"] if args.protocol == "both" else [args.protocol]
    import os
    args.n_cpus = os.cpu_count()


def _git_commit() -> str | None:
    """The checkout's HEAD (the code the cached runs were made with may be older)."""
    import subprocess

    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.quiet)
    resolve(args)
    out = Path(args.out)
    tasks = make_tasks(build_specs(args), seed=args.seed)
    if not tasks:
        raise InputError("bench_functions: nothing to run (check --protocol and --optimizers)")
    t0 = time.perf_counter()
    kept = kept_rows(out / "runs.csv", args.protocols, set(args.optimizers)) if args.keep_others else []
    records = run_batch(tasks, out / "runs", jobs=args.jobs, scheduler=args.scheduler)
    rows = rows_of(records) + kept
    if kept:  # the tables list every optimizer present, ours first as in OURS / PEERS
        order = list(OURS) + list(PEERS)
        have = set(args.optimizers) | {r["optimizer"] for r in kept}
        args.optimizers = [o for o in order if o in have]
        args.no_plots = True
    summary = {}
    for protocol in args.protocols:
        table = summarize(rows, protocol, args.functions, args.optimizers)
        summary[protocol] = {"table": table, "mean_ranks": mean_ranks(table, args.optimizers),
                             "targets": targets(table, args.functions, RANK_STAT[protocol])}
    summary["speed"] = measure_speed(args.dim, args.evals, args.speed_runs, args.seed) \
        if args.speed_runs else []
    write_csv(rows, out / "runs.csv")
    md = markdown(summary, args)
    atomic_write_text(out / "tables.md", md + "\n")
    atomic_write_text(out / "overview.md", overview(summary, args))
    atomic_write_json(out / "summary.json", summary)
    pngs = []
    if not args.no_plots:
        pngs, band = write_plots(rows, args, out)
        atomic_write_text(out / "convergence.csv", band)
    write_manifest(out, "scripts/bench_functions.py",
                   {k: v for k, v in vars(args).items() if k not in {"out"}} | {"out": str(out)},
                   seed=args.seed, extra={"n_tasks": len(tasks), "wall_s": time.perf_counter() - t0,
                                          "git_commit": _git_commit(),
                                          "files": ["runs.csv", "tables.md", "overview.md", "summary.json"]
                                          + ([] if args.no_plots else ["convergence.csv"])
                                          + [p.name for p in pngs]})
    if not args.quiet:
        log.info("bench_functions: wrote %s", out)
    print(overview(summary, args) if not args.quick else md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
