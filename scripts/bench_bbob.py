#!/usr/bin/env python
"""Registry optimizers and outside references on COCO's ``bbob`` suite, in COCO's data format.

Reference: Hansen, N., Auger, A., Ros, R., Mersmann, O., Tusar, T., Brockhoff, D. (2021).
COCO: a platform for comparing continuous optimizers in a black-box setting.
Optimization Methods and Software 36(1), 114-144 (``coco-experiment``, ``cocopp``: the bench
extra).

    nice .venv/bin/python scripts/bench_bbob.py --dims 2,5,10 --instances 1-5 --jobs 2
    .venv/bin/python scripts/bench_bbob.py --quick --out /tmp/bbob       # a smoke test

One task is one (optimizer, dimension, function) with all its instances: a COCO observer
writes the standard ``.info``/``.dat``/``.tdat`` files into a scratch folder, which is renamed
to ``OUT/data/<optimizer>/<task>`` when the task is complete, and ``batchrun`` stores the
task's summary as ``OUT/runs/<task>.json`` (an interrupted batch resumes; ``--jobs`` or
``--scheduler`` run tasks in parallel).  Every run gets ``--budget`` x D evaluations.
Afterwards ``OUT/summary.md`` (ECDF of (function, instance, target) pairs solved against
the budget, per function group, targets of the issue) and, unless ``--no-cocopp``,
``cocopp``'s figures and tables under ``OUT/ppdata``.

The ECDF here is the fraction of the 51 targets ``f - f_opt <= 10^k``, k = 2, 1.8, ..., -8
(COCO's default), reached within a budget, over every function and instance run; cocopp's
own ECDFs add simulated restarts and bootstrapping, so the two agree in order, not digit for
digit.
"""
from __future__ import annotations

import argparse
import logging
import os
import platform
import shutil
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from batchrun import add_batch_arguments, load_records, make_tasks, run_batch  # noqa: E402

from kernel.cli import guarded, setup_logging, write_manifest  # noqa: E402
from kernel.files import InputError, atomic_write_json, atomic_write_text  # noqa: E402
from planner import Problem, minimize  # noqa: E402

log = logging.getLogger("bench_bbob")

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "results" / "bbob"

#: registry optimizers: label -> (registry name, hyper-parameters)
#: (the ``-no-restart`` and ``-ds0.5`` rows were run before the local phase existed: they are the
#: swarm alone, ``local=0``, as their hyper-parameters say)
OURS = {"ibso": ("ibso", {}), "ibso-paper": ("ibso", {"preset": "paper"}),
        "ibso-no-local": ("ibso", {"local": 0.0}),
        "ibso-no-restart": ("ibso", {"restart": None, "local": 0.0}),
        "ibso-ds0.5": ("ibso", {"diff_scale": 0.5, "local": 0.0}),
        "pso": ("pso", {}),
        "abc": ("abc", {}), "stoa": ("stoa", {}), "alo": ("alo", {}),
        "bas-swarm": ("bas-swarm", {})}
PEERS = ("de", "ipop-cma-es", "mealpy-pso")
ALL = tuple(OURS) + PEERS
#: ablation rows, run only when asked for by name (the swarm alone; its diff_scale and restart)
ABLATION = ("ibso-no-local", "ibso-no-restart", "ibso-ds0.5")
#: what --optimizers all runs
DEFAULT = tuple(o for o in ALL if o not in ABLATION)
#: COCO's five bbob function groups
GROUPS = {"separable": range(1, 6), "moderate": range(6, 10), "ill-conditioned": range(10, 15),
          "multimodal": range(15, 20), "weakly-structured": range(20, 25)}
#: COCO's default targets f - f_opt = 10^k
TARGET_EXPONENTS = np.linspace(2.0, -8.0, 51)
#: the issue's ECDF rivals (IBSO ahead of each past 10^3 D)
ECDF_RIVALS = ("pso", "abc", "stoa", "alo", "de")


def parse_range(text: str, low: int, high: int, what: str) -> list[int]:
    """``"1-5,7"`` -> ``[1, 2, 3, 4, 5, 7]`` inside ``[low, high]``."""
    out = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        a, _, b = part.partition("-")
        try:
            lo, hi = int(a), int(b or a)
        except ValueError:
            raise InputError(f"bench_bbob: --{what}: not a number or range: {part!r}") from None
        if not (low <= lo <= hi <= high):
            raise InputError(f"bench_bbob: --{what}: {part!r} outside {low}-{high}")
        out.extend(range(lo, hi + 1))
    if not out:
        raise InputError(f"bench_bbob: --{what}: empty")
    return sorted(set(out))


# ----------------------------------------------------------------- one task
class CocoProblem(Problem):
    """A COCO problem as a planner :class:`~planner.core.problem.Problem` (its box, row by row).

    Refuses evaluations beyond ``budget`` (cost inf, not passed to COCO) and keeps the
    best-so-far trace as (evaluation index, f) pairs at every improvement.
    """

    def __init__(self, coco_problem, budget: int):
        super().__init__(coco_problem.lower_bounds, coco_problem.upper_bounds, name=coco_problem.id)
        self.cp, self.budget = coco_problem, int(budget)
        self.n, self.best = 0, np.inf
        self.trace: list[tuple[int, float]] = []

    def _evaluate(self, X):
        F = np.full(X.shape[0], np.inf)
        k = min(X.shape[0], self.budget - self.n)
        if k <= 0:
            return F
        cp = self.cp
        F[:k] = [cp(x) for x in X[:k]]
        run = np.minimum.accumulate(np.concatenate(([self.best], F[:k])))  # best so far
        for i in np.flatnonzero(run[1:] < run[:-1]):
            self.trace.append((self.n + int(i) + 1, float(run[i + 1])))
        self.best = float(run[-1])
        self.n += k
        return F

    def one(self, x) -> float:
        return float(self.evaluate(np.asarray(x, dtype=float)[None, :])[0])

    def batch(self, X) -> np.ndarray:
        return self.evaluate(np.atleast_2d(X))


def run_ipop_cma(problem: CocoProblem, budget: int, seed: int) -> dict:
    """IPOP-CMA-ES as pycma's users run it on bbob (Auger & Hansen 2005): start uniform in
    [-4, 4]^D (COCO's proposal), sigma0 = 2, restart with a doubled population whenever pycma
    stops, until the budget is spent; unbounded (bbob is defined everywhere)."""
    import cma

    rng = np.random.default_rng(seed)
    lam0 = 4 + int(3 * np.log(problem.n_var))
    k = 0
    while problem.n < budget:
        x0 = rng.uniform(-4.0, 4.0, problem.n_var)
        es = cma.CMAEvolutionStrategy(x0, 2.0, {"popsize": lam0 * 2 ** k, "verbose": -9,
                                                "seed": int(rng.integers(1, 2**31 - 1)),
                                                "maxfevals": budget - problem.n})
        while not es.stop() and problem.n < budget:
            X = es.ask()
            F = problem.batch(np.asarray(X))
            if problem.n >= budget:  # the last batch may be cut: nothing left to learn for
                break
            es.tell(X, F.tolist())
        k += 1
    return {"restarts": k - 1}


def run_peer(label: str, problem: CocoProblem, budget: int, seed: int) -> dict:
    if label == "ipop-cma-es":
        return run_ipop_cma(problem, budget, seed)
    from bench_functions import _run_de, _run_mealpy_pso

    # the functions benchmark's runners take (problem, budget, seed) and count through their
    # own wrapper, which calls problem.evaluate: our budget guard sees the same evaluations
    runner = {"de": _run_de, "mealpy-pso": _run_mealpy_pso}[label]
    _, info = runner(problem, budget, seed)
    return info


def run_task(seed: int, optimizer: str, dim: int, function: int, instances: list[int],
             budget_per_dim: int, data_dir: str) -> dict:
    """Every instance of one function and dimension; COCO data into ``data_dir/<key>``."""
    import cocoex

    key = f"{optimizer}_f{function:02d}_d{dim:02d}"
    data_dir = REPO / data_dir  # relative to the checkout (absolute paths stay absolute)
    final = data_dir / optimizer / key
    scratch = data_dir / optimizer / f".tmp-{key}-{os.getpid()}"
    for old in scratch.parent.glob(f".tmp-{key}-*"):  # an interrupted attempt
        shutil.rmtree(old, ignore_errors=True)
    scratch.mkdir(parents=True)
    budget = int(budget_per_dim) * dim
    seeds = np.random.SeedSequence(seed).spawn(len(instances))
    out = {"budget": budget, "instances": {}}
    cwd = os.getcwd()
    os.chdir(scratch)  # COCO writes under ./exdata/<result_folder>
    try:
        cocoex.log_level("warning")
        suite = cocoex.Suite("bbob", "", f"dimensions:{dim} function_indices:{function} "
                                         f"instance_indices:{','.join(map(str, instances))}")
        observer = cocoex.Observer("bbob", f"result_folder: {key} algorithm_name: {optimizer} "
                                           f"algorithm_info: \"ibso-planner bench_bbob "
                                           f"budget_per_dim={int(budget_per_dim)}\"")
        for cp, ss in zip(suite, seeds):
            cp.observe_with(observer)
            problem = CocoProblem(cp, budget)
            iseed = int(ss.generate_state(1)[0])
            t0 = time.process_time()
            if optimizer in OURS:
                name, hyper = OURS[optimizer]
                minimize(problem, name, budget, rng=iseed, **hyper)
                info = {}
            else:
                info = run_peer(optimizer, problem, budget, iseed)
            fopt = cocoex.BareProblem("bbob", function, dim, cp.id_instance).best_value()
            out["instances"][str(cp.id_instance)] = {
                "evals": problem.n, "cpu_s": time.process_time() - t0, "fopt": fopt,
                "best_minus_fopt": problem.best - fopt, "info": info,
                "trace": [(n, f - fopt) for n, f in problem.trace]}
            cp.free()
        observer_folder = Path(observer.result_folder)
        del observer, suite
    finally:
        os.chdir(cwd)
    produced = scratch / observer_folder
    shutil.rmtree(final, ignore_errors=True)
    os.replace(produced, final)
    shutil.rmtree(scratch, ignore_errors=True)
    return out


# ------------------------------------------------------------------ summary
def solved_fraction(trace, budgets) -> np.ndarray:
    """Fraction of the 51 targets reached within each budget, shape ``(len(budgets),)``."""
    if not trace:
        return np.zeros(len(budgets))
    n = np.array([t[0] for t in trace])
    d = np.array([t[1] for t in trace])
    out = []
    for b in budgets:
        m = n <= b
        best = d[m].min() if m.any() else np.inf
        out.append(np.mean(best <= 10.0 ** TARGET_EXPONENTS))
    return np.array(out)


def records_from_coco(data_dir: Path, have: set) -> list[dict]:
    """Records rebuilt from COCO's own files for the (optimizer, D, function) cells that have
    no ``runs/`` record (e.g. an archive kept from an earlier session).

    The ``.dat`` file of a run logs the evaluation at which each of COCO's fine target levels
    was first reached (20 per decade, a superset of the 51 targets here), so the trace rebuilt
    from it gives the same solved fractions as the run's own trace.  ``cpu_s`` is unknown
    (``None``); ``budget_per_dim`` is read from the ``budget_per_dim=`` the runner writes into
    the ``.info`` comment, or for older data the evaluations spent / D rounded up to 1, 2 or 5
    x 10^k (scipy's DE can stop before its budget when its population has collapsed).
    """
    out = []
    for info in sorted(data_dir.glob("*/*/*.info")):
        opt = info.parent.parent.name
        if opt.startswith("."):
            continue
        text = info.read_text(encoding="utf-8").splitlines()
        head = [ln for ln in text if ln.startswith("suite")]
        rows = [ln for ln in text if ln and not ln.startswith(("suite", "%"))]
        if not head or not rows:
            continue
        fields = dict(kv.split(" = ", 1) for kv in head[0].split(", "))
        fn, dim = int(fields["funcId"]), int(fields["DIM"])
        if (opt, dim, fn) in have:
            continue
        dat_name, *runs = [t.strip() for t in rows[0].split(",")]
        said = [ln.split("budget_per_dim=")[1].split()[0] for ln in text if "budget_per_dim=" in ln]
        ids = [int(r.split(":")[0]) for r in runs]
        spent = [int(r.split(":")[1].split("|")[0]) for r in runs]
        blocks, cur = [], None
        for ln in (info.parent / dat_name).read_text(encoding="utf-8").splitlines():
            if ln.startswith("%"):
                cur = []
                blocks.append(cur)
            elif ln.strip() and cur is not None:
                cols = ln.split()
                cur.append((int(cols[0]), float(cols[2])))
        if len(blocks) != len(ids):
            raise InputError(f"bench_bbob: {info}: {len(ids)} runs listed, {len(blocks)} in {dat_name}")
        inst = {str(i): {"evals": e, "cpu_s": None, "trace": tr,
                         "best_minus_fopt": min((d for _, d in tr), default=np.inf)}
                for i, e, tr in zip(ids, spent, blocks)}
        out.append({"key": info.parent.name, "from_coco": True,
                    "kwargs": {"optimizer": opt, "dim": dim, "function": fn, "instances": ids,
                               "budget_per_dim": int(said[0]) if said else _nice_ceil(max(spent) / dim)},
                    "result": {"instances": inst}})
    return out


def _nice_ceil(x: float) -> int:
    """The smallest of 1, 2, 5, 10, 20, 50, ... that is >= ``x``."""
    k = 1
    while True:
        for m in (1, 2, 5):
            if m * k >= x - 1e-9:
                return m * k
        k *= 10


def ecdf_table(records, dims, optimizers, multipliers, functions=None):
    """{dim: {optimizer: fraction at each budget multiplier}} over functions and instances."""
    table = {}
    for dim in dims:
        table[dim] = {}
        for opt in optimizers:
            fr = [solved_fraction(inst["trace"], [m * dim for m in multipliers])
                  for rec in records
                  if rec["kwargs"]["optimizer"] == opt and rec["kwargs"]["dim"] == dim
                  and (functions is None or rec["kwargs"]["function"] in functions)
                  for inst in rec["result"]["instances"].values()]
            if fr:
                table[dim][opt] = np.mean(fr, axis=0)
    return table


#: the checkpoints of the tables: budgets 10^3 D and 10^4 D
CHECKPOINTS = (1000, 10000)
#: points per decade of the log-budget grid (ECDF area, "every budget past 10^3 D")
PER_DECADE = 10


def log_grid(top: float) -> np.ndarray:
    """Budget multipliers ``10^(i / PER_DECADE)`` from 1 to ``top`` (``top`` included)."""
    k = int(np.floor(np.log10(top) * PER_DECADE + 1e-9))
    return np.unique(np.append(10.0 ** (np.arange(k + 1) / PER_DECADE), top))


def ecdf_area(curve: np.ndarray, mults: np.ndarray) -> float:
    """Area under the ECDF over log10(budget / D) from 1 D to ``mults[-1]`` D, divided by its
    width: the fraction solved averaged over log-uniform budgets (1: everything at 1 D)."""
    x = np.log10(mults)
    return float(np.sum(0.5 * (curve[1:] + curve[:-1]) * np.diff(x)) / (x[-1] - x[0]))


def checkpoint_tables(records, dim, opts, budget) -> tuple[list[str], dict]:
    """Fraction solved and ECDF area at 10^3 D and 10^4 D, over all functions and per group."""
    cols = {"all": None, **{g: list(fs) for g, fs in GROUPS.items()}}
    res: dict = {}
    for o in opts:
        res[o] = {}
        for c, fs in cols.items():
            res[o][c] = {}
            for m in CHECKPOINTS:
                if m > budget[o, dim]:
                    continue
                grid = log_grid(m)
                t = ecdf_table(records, [dim], [o], list(grid), fs)[dim]
                if o in t:
                    res[o][c][m] = {"solved": float(t[o][-1]), "area": ecdf_area(t[o], grid)}

    def cell(o, c, what):
        v = [res[o][c].get(m, {}).get(what) for m in CHECKPOINTS]
        return " / ".join("-" if x is None else f"{x:.3f}" for x in v)

    key = {o: max((res[o]["all"].get(m, {}).get("area", -1) for m in CHECKPOINTS)) for o in opts}
    order = sorted(opts, key=lambda o: -key[o])
    lines = []
    for what, title in (("solved", "fraction of (function, instance, target) triples solved"),
                        ("area", "ECDF area (the fraction solved averaged over log-uniform "
                                 "budgets from 1 D)")):
        lines += [f"Checkpoints (D = {dim}): {title}, at 10^3 D / 10^4 D (`-`: past that "
                  "optimizer's budget):", "",
                  "| optimizer | " + " | ".join(cols) + " |", "|---|" + "---|" * len(cols)]
        lines += [f"| {o} | " + " | ".join(cell(o, c, what) for c in cols) + " |" for o in order]
        lines.append("")
    return lines, res


def target_lines(records, dim, opts, budget, checkpoints) -> tuple[list[str], dict]:
    """The issue's two bbob targets at ``dim``, each stated as met or missed."""
    if "ibso" not in opts:
        return [], {}
    top = budget["ibso", dim]
    grid = [m for m in log_grid(top) if m >= 1000]
    out: dict = {"budgets": [float(grid[0]), float(grid[-1])] if grid else [], "ahead_of": {}}
    lines = []
    if grid:
        t = ecdf_table(records, [dim], [o for o in opts if budget[o, dim] >= top], grid)[dim]
        for r in ECDF_RIVALS:
            if r in t and "ibso" in t:
                gap = t["ibso"] - t[r]
                out["ahead_of"][r] = {"ahead": bool(gap.min() > 0), "min_gap": float(gap.min())}
        missing = [r for r in ECDF_RIVALS if r not in out["ahead_of"]]
        ok = bool(out["ahead_of"]) and not missing and all(v["ahead"] for v in out["ahead_of"].values())
        detail = ", ".join(f"{r} {'yes' if v['ahead'] else '**no**'} (smallest lead {v['min_gap']:+.3f})"
                           for r, v in out["ahead_of"].items())
        lines.append(f"* Target (D = {dim}): IBSO's ECDF strictly above PSO, ABC, STOA, ALO and DE "
                     f"at every budget from 10^3 D to {top:g} D ({len(grid)} log-spaced budgets): "
                     f"**{'met' if ok else 'missed'}**; {detail}"
                     + (f"; not run to that budget: {', '.join(missing)}" if missing else "") + ".")
    cma = {}
    for m in CHECKPOINTS:
        if m <= top and ("ipop-cma-es", dim) in budget and budget["ipop-cma-es", dim] >= m:
            cma[m] = [g for g in GROUPS
                      if checkpoints["ibso"][g].get(m, {}).get("solved", -1)
                      > checkpoints["ipop-cma-es"][g].get(m, {}).get("solved", 2)]
    out["groups_ibso_ahead_of_cma"] = {str(m): v for m, v in cma.items()}
    if cma:
        met = any(cma.values())
        lines.append(f"* Target (D = {dim}): IBSO ahead of IPOP-CMA-ES (fraction solved) on at least "
                     f"one of the five function groups: **{'met' if met else 'missed'}**; "
                     + "; ".join(f"at {m:g} D: {', '.join(v) or 'none'}" for m, v in cma.items()) + ".")
    return lines + [""], out


def summary_markdown(records, args) -> tuple[str, dict]:
    """Tables from every stored task: ECDF per dimension, per function group, targets, CPU time."""
    order = {o: i for i, o in enumerate(ALL)}
    opts = sorted({r["kwargs"]["optimizer"] for r in records}, key=lambda o: order.get(o, 99))
    dims = sorted({r["kwargs"]["dim"] for r in records})
    budget: dict = {}
    for r in records:  # the largest budget a cell of (optimizer, D) was run with
        k = (r["kwargs"]["optimizer"], r["kwargs"]["dim"])
        budget[k] = max(budget.get(k, 0), r["kwargs"]["budget_per_dim"])
    lines = ["# bbob through COCO: what was run", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs shared with other "
             f"jobs; Python {platform.python_version()}, numpy {np.__version__}; summary written "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.", "",
             "| D | optimizer | functions | instances | budget / D |", "|---|---|---|---|---|"]
    for dim in dims:
        for o in opts:
            sel = [r for r in records if r["kwargs"]["optimizer"] == o and r["kwargs"]["dim"] == dim]
            if sel:
                fns = sorted(r["kwargs"]["function"] for r in sel)
                inst = sorted({i for r in sel for i in r["kwargs"]["instances"]})
                lines.append(f"| {dim} | {o} | {_span(fns)} | {_span(inst)} | {budget[o, dim]} |")
    lines += ["", "Fraction of (function, instance, target) triples solved, targets "
              "f - f_opt <= 10^k for k = 2, 1.8, ..., -8 (51, COCO's), against the evaluations "
              "spent / D (`-`: past that optimizer's budget).", ""]
    result: dict = {"ecdf": {}, "groups": {}, "checkpoints": {}, "targets": {}, "runs": {}}
    for dim in dims:
        top = max(b for (o, d), b in budget.items() if d == dim)
        mults = [m for m in (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000, 2000, 5000, 10000) if m <= top]
        here = [o for o in opts if (o, dim) in budget]
        t = ecdf_table(records, [dim], here, mults)[dim]
        result["ecdf"][dim] = {"multipliers": mults, **{o: v.tolist() for o, v in t.items()}}
        lines += [f"## D = {dim}: all functions", "",
                  "| optimizer | " + " | ".join(f"{m}D" for m in mults) + " |",
                  "|---|" + "---|" * len(mults)]
        final = {o: t[o][max(i for i, m in enumerate(mults) if m <= budget[o, dim])] for o in t}
        for o in sorted(t, key=lambda o: -final[o]):
            lines.append(f"| {o} | " + " | ".join(
                f"{v:.3f}" if m <= budget[o, dim] else "-" for v, m in zip(t[o], mults)) + " |")
        lines.append("")
        gb = budget.get(("ibso", dim), max(budget[o, dim] for o in here))
        full = [o for o in here if budget[o, dim] >= gb]
        groups = {g: ecdf_table(records, [dim], full, [gb], list(fs))[dim] for g, fs in GROUPS.items()}
        result["groups"][dim] = {"budget": gb, **{g: {o: float(v[0]) for o, v in groups[g].items()}
                                                 for g in GROUPS}}
        lines += [f"Per function group at {gb} x D (`-`: run with a smaller budget):", "",
                  "| optimizer | " + " | ".join(GROUPS) + " |", "|---|" + "---|" * len(GROUPS)]
        for o in sorted(t, key=lambda o: -final[o]):
            lines.append(f"| {o} | " + " | ".join(
                f"{groups[g][o][0]:.3f}" if o in groups[g] else "-" for g in GROUPS) + " |")
        lines.append("")
        ck_lines, ck = checkpoint_tables(records, dim, here, budget)
        result["checkpoints"][dim] = ck
        lines += ck_lines
        tl, tr = target_lines(records, dim, here, budget, ck)
        result["targets"][dim] = tr
        lines += tl
    lines += ["## CPU time", "", "CPU time per evaluation, COCO's own call included (process time; the machine was "
              "shared, so compare within this table only):", "",
              "| optimizer | evaluations | CPU s | us / evaluation |", "|---|---|---|---|"]
    for o in opts:
        inst = [i for r in records if r["kwargs"]["optimizer"] == o and not r.get("from_coco")
                for i in r["result"]["instances"].values()]
        if not inst:
            continue
        ev, cs = sum(i["evals"] for i in inst), sum(i["cpu_s"] for i in inst)
        result["runs"][o] = {"evals": ev, "cpu_s": cs, "n_runs": len(inst)}
        lines.append(f"| {o} | {ev} | {cs:.1f} | {1e6 * cs / max(ev, 1):.2f} |")
    lines.append("")
    return "\n".join(lines), result


def _span(values) -> str:
    """``[1, 2, 3, 5]`` -> ``"1-3, 5"``."""
    out, start = [], None
    values = sorted(values)
    for i, v in enumerate(values):
        if start is None:
            start = v
        if i + 1 == len(values) or values[i + 1] != v + 1:
            out.append(f"{start}-{v}" if v != start else f"{v}")
            start = None
    return ", ".join(out)


def run_cocopp(data_dir: Path, out_dir: Path, optimizers) -> tuple[list[str], str | None]:
    """cocopp's figures and tables (SVG) for the optimizers that have data.

    Returns the folders read and the name of the comparison folder cocopp made under
    ``out_dir`` (it names it after the algorithms and the time).
    """
    import cocopp

    folders = [str(data_dir / o) for o in optimizers if (data_dir / o).is_dir()
               and any((data_dir / o).glob("*/*.info"))]
    if not folders:
        return [], None
    before = {p.name for p in out_dir.iterdir()} if out_dir.is_dir() else set()
    cocopp.genericsettings.figure_file_formats = ["svg"]
    cocopp.main(["-o", str(out_dir)] + folders)
    made = sorted((p for p in out_dir.iterdir() if p.is_dir() and p.name not in before),
                  key=lambda p: p.stat().st_mtime)
    return folders, (made[-1].name if made else None)


def unpack_archives(data_dir: Path) -> None:
    """Unpack ``data/<optimizer>.tgz`` into ``data/<optimizer>/`` where that folder is missing."""
    import tarfile

    for tgz in sorted(data_dir.glob("*.tgz")) if data_dir.is_dir() else []:
        if not (data_dir / tgz.name[: -len(".tgz")]).is_dir():
            with tarfile.open(tgz) as tar:
                tar.extractall(data_dir, filter="data")


def archive_data(data_dir: Path, optimizers) -> list[str]:
    """``data/<optimizer>.tgz`` from each optimizer's COCO folders (what the repository keeps;
    cocopp reads the archives as they are).  Written atomically."""
    import tarfile

    from kernel.files import atomic_write

    made = []
    for o in optimizers:
        folder = data_dir / o
        subs = sorted(p for p in folder.glob("*") if p.is_dir() and not p.name.startswith(".")) \
            if folder.is_dir() else []
        if not subs:
            continue

        def write(path, subs=subs, o=o):
            with tarfile.open(path, "w:gz") as tar:
                for sub in subs:
                    tar.add(sub, arcname=f"{o}/{sub.name}")

        atomic_write(data_dir / f"{o}.tgz", write)
        made.append(f"{o}.tgz")
    return made


def cocopp_links(out: Path, sub: str | None, dims) -> str:
    """Markdown links to cocopp's aggregated ECDF figures (all functions, per group)."""
    if sub is None:
        return ""
    base = out / "ppdata" / sub
    groups = {"noiselessall": "all functions", "separ": "separable", "lcond": "moderate",
              "hcond": "ill-conditioned", "multi": "multimodal", "mult2": "weakly structured"}
    lines = ["## cocopp figures", "", "cocopp's report: `ppdata/index.html`; its ECDFs "
             "(runtime distributions over all targets, with simulated restarts):", "",
             "| D | " + " | ".join(groups.values()) + " |", "|---|" + "---|" * len(groups)]
    for d in dims:
        cells = []
        for key in groups:
            f = base / f"pprldmany_{d:02d}D_{key}.svg"
            cells.append(f"[svg](ppdata/{sub}/{f.name})" if f.is_file() else "-")
        lines.append(f"| {d} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


# -------------------------------------------------------------------- CLI
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--optimizers", default="all", help="comma-separated labels (" + ", ".join(ALL) + ")")
    p.add_argument("--dims", default="2,5,10", help="dimensions among 2,3,5,10,20,40 (default 2,5,10)")
    p.add_argument("--functions", default="1-24", help="bbob function numbers (default 1-24)")
    p.add_argument("--instances", default="1-5", help="instance numbers (default 1-5)")
    p.add_argument("--budget", type=int, default=1000,
                   help="evaluations per run / D (default 1000; COCO's examples go to 10^4 D)")
    p.add_argument("--budget-of", action="append", default=[], metavar="OPTIMIZER=MULT",
                   help="another budget / D for one optimizer (repeatable), e.g. mealpy-pso=1000")
    p.add_argument("--report-only", action="store_true",
                   help="no runs: summarise every task stored under OUT/runs (all invocations)")
    p.add_argument("--seed", type=int, default=2026, help="root seed")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    p.add_argument("--quick", action="store_true",
                   help="smoke test: f1, f15 at D = 2, instance 1, ibso and pso, 50 x D")
    p.add_argument("--no-cocopp", action="store_true", help="skip cocopp's post-processing")
    p.add_argument("--quiet", action="store_true")
    add_batch_arguments(p)
    return p


def resolve(args) -> None:
    if args.quick:
        args.dims, args.functions, args.instances = "2", "1,15", "1"
        args.budget = min(args.budget, 50)
        if args.optimizers == "all":
            args.optimizers = "ibso,pso"
    if args.budget < 1:
        raise InputError("bench_bbob: --budget must be >= 1")
    args.dims = [d for d in parse_range(args.dims, 2, 40, "dims")]
    bad = [d for d in args.dims if d not in (2, 3, 5, 10, 20, 40)]
    if bad:
        raise InputError(f"bench_bbob: --dims: bbob has D in 2, 3, 5, 10, 20, 40, not {bad}")
    args.functions = parse_range(args.functions, 1, 24, "functions")
    args.instance_text = args.instances
    args.instances = parse_range(args.instances, 1, 15, "instances")
    opts = list(DEFAULT) if args.optimizers == "all" else [s.strip() for s in args.optimizers.split(",")
                                                       if s.strip()]
    for o in opts:
        if o not in ALL:
            raise InputError(f"bench_bbob: --optimizers: unknown {o!r}; known: {', '.join(ALL)}")
    mods = {"ipop-cma-es": "cma", "mealpy-pso": "mealpy", "de": "scipy"}
    args.skipped = []
    for o in list(opts):
        try:
            __import__(mods.get(o, "numpy"))
        except ImportError:
            args.skipped.append(o)
    args.optimizers = [o for o in opts if o not in args.skipped]
    args.budget_of = dict(_budget_override(t) for t in args.budget_of)


def _budget_override(text: str) -> tuple[str, int]:
    name, _, mult = text.partition("=")
    if name not in ALL or not mult.strip().isdigit() or int(mult) < 1:
        raise InputError(f"bench_bbob: --budget-of: expected OPTIMIZER=MULT with a known optimizer "
                         f"and MULT >= 1, got {text!r}")
    return name, int(mult)


def build_specs(args, data_dir: Path) -> list[tuple]:
    try:  # stored relative to the checkout, so that a copy of the results resumes elsewhere
        data_dir = data_dir.relative_to(REPO)
    except ValueError:
        pass
    specs = []
    for dim in args.dims:
        for fn in args.functions:
            for opt in args.optimizers:
                # stream by (dim, function): every optimizer meets the same seeds on a cell
                kwargs = {"optimizer": opt, "dim": dim, "function": fn, "instances": args.instances,
                          "budget_per_dim": args.budget_of.get(opt, args.budget),
                          "data_dir": str(data_dir)}
                specs.append((f"{opt}_f{fn:02d}_d{dim:02d}", run_task, kwargs,
                              100 * dim + fn))
    return specs


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.quiet)
    try:
        import cocoex  # noqa: F401
    except ImportError:
        raise InputError("bench_bbob: needs coco-experiment (pip install 'ibso-planner[bench]')") from None
    resolve(args)
    out = Path(args.out).resolve()
    data_dir = out / "data"
    tasks = make_tasks(build_specs(args, data_dir), seed=args.seed)
    t0 = time.perf_counter()
    if not args.report_only:
        run_batch(tasks, out / "runs", jobs=args.jobs, scheduler=args.scheduler)
    # the summary covers every task stored, from this and earlier invocations
    records = load_records(out / "runs") if (out / "runs").is_dir() else []
    unpack_archives(data_dir)  # a fresh checkout has only data/<optimizer>.tgz
    records += records_from_coco(data_dir, {(r["kwargs"]["optimizer"], r["kwargs"]["dim"],
                                             r["kwargs"]["function"]) for r in records})
    if not records:
        raise InputError(f"bench_bbob: no stored tasks under {out / 'runs'}")
    md, result = summary_markdown(records, args)
    if args.skipped:
        md += f"\nSkipped (not installed): {', '.join(args.skipped)}.\n"
    folders, sub = [], None
    if args.no_cocopp and (out / "ppdata").is_dir():  # link the last report cocopp made
        made = sorted((p for p in (out / "ppdata").iterdir() if p.is_dir()),
                      key=lambda p: p.stat().st_mtime)
        if made:
            sub = made[-1].name
            md += "\n" + cocopp_links(out, sub, sorted({r["kwargs"]["dim"] for r in records}))
    if not args.no_cocopp:
        have = sorted({r["kwargs"]["optimizer"] for r in records},
                      key=lambda o: ALL.index(o) if o in ALL else 99)
        folders, sub = run_cocopp(data_dir, out / "ppdata", have)
        md += ("\n" + cocopp_links(out, sub, sorted({r["kwargs"]["dim"] for r in records}))
               + "\nRead by cocopp from " + ", ".join(f"`data/{Path(f).name}`" for f in folders)
               + ".\n")
    have = sorted({r["kwargs"]["optimizer"] for r in records},
                  key=lambda o: ALL.index(o) if o in ALL else 99)
    archives = archive_data(data_dir, have)
    md += ("\nCOCO data: `data/<optimizer>.tgz` (" + ", ".join(archives) + "); cocopp reads them "
           "as they are, e.g. `python -m cocopp data/ibso.tgz data/ipop-cma-es.tgz`.\n")
    atomic_write_text(out / "summary.md", md)
    atomic_write_json(out / "summary.json", result)
    write_manifest(out, "scripts/bench_bbob.py",
                   {k: v for k, v in vars(args).items() if k != "out"} | {"out": str(out)},
                   seed=args.seed, extra={"n_tasks": len(tasks), "wall_s": time.perf_counter() - t0,
                                          "cocopp_folders": folders})
    if not args.quiet:
        print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
