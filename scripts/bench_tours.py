"""TSP/MTSP benchmark: the paper's protocol, all shared TSPLIB instances, MTSP against LKH-3.

Parts (``--parts a,b,c``):

(a) the paper's protocol (Tables 5-7): burma14, bayg29, dantzig42, ``--runs`` runs of IBSO, PSO and
    ACO at ``--paper-time`` seconds each (best, mean, relative error, time and iterations to the
    best); MTSP with 5 salesmen on burma14, bayg29, dantzig42 for the three, both objectives;
(b) every shared TSPLIB instance: IBSO (``--tsp-runs`` runs of ``--time-limit`` s), OR-Tools
    guided local search at the same time limit, elkai (LKH) and fast-tsp as references (bench
    extra, imported here only, skipped when absent); all on this machine in this run;
(c) MTSP, 5 salesmen, both objectives, IBSO at ``--mtsp-time`` s on every shared instance, against
    the LKH-3 best-known values;
(e) IBSO on the paper's three TSPs at ``--paper-evals`` evaluations per run (seeded, so the table
    is reproducible on any machine, whatever its load);
(f) MTSP at scale (issue 16): m in ``--scale-m`` (default 3,5,10; 2 and 20 when asked), both
    objectives, every shared instance up to ``--scale-max-n`` cities, ``--scale-runs`` runs of
    ``--scale-time`` s, against LKH-3's best known (m = 2 has none: values only);
(d) design choices at a fixed CPU budget (``--choice-cpu`` s of process time per run, so the
    machine's load matters less) on generated uniform instances: min-sum MTSP on the transformed
    graph against the route-set search, the TSP swarm size past 1,000 cities, and the min-max
    antenna mix (``p_route``) and its phase 2 (shorten the total below the longest route);
(g) TSP past 1,000 cities: IBSO ``--tsp-runs`` runs of ``--time-limit`` s against fast-tsp at the
    same time limit (bench extra).

(a), (b), (c), (e) write ``OUT/summary.md``; (d), (f) and (g) write ``OUT/scale.md`` (so either set can
be refreshed alone), each with its CSV files and a per-run trace of (time, best) for time-to-gap.

Every run is one JSON under ``OUT/runs/`` (resumable, see ``batchrun``); the tables go to
``OUT/*.csv`` and ``OUT/summary.md``, plots to ``OUT/*.png``.  Run it niced::

    nice -n 10 .venv/bin/python scripts/bench_tours.py --out results/tours
"""
from __future__ import annotations

import argparse
import csv
import io
import logging
import platform
import sys
import time
from pathlib import Path

import numpy as np
from batchrun import make_tasks, run_batch

from kernel.cli import guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write, atomic_write_text
from planner.tours.solve import solve
from planner.tours.tsplib import read_tsp
from planner.tours.validate import known_value, validate_routes

log = logging.getLogger("bench_tours")
REPO = Path(__file__).resolve().parents[1]
PAPER = ("burma14", "bayg29", "dantzig42")


def _instance(shared: str, name: str):
    if name.startswith("gen-"):
        return generated_instance(name)
    return read_tsp(Path(shared) / "tsplib" / f"{name}.tsp")


def generated_instance(name: str):
    """``gen-KIND-N-sSEED``: ``uniform`` (integer points in [0, 10^4]^2) or ``clustered`` (DIMACS
    challenge style: n/10 centres uniform in the square, points normal around a random centre with
    sigma 10^4 / sqrt(n), clipped, rounded); fixed by the name."""
    from planner.tours.tsplib import Instance

    _, kind, n, seed = name.split("-")
    n, rng = int(n), np.random.default_rng(int(seed[1:]))
    if kind == "uniform":
        xy = rng.uniform(0, 10**4, (n, 2))
    elif kind == "clustered":
        centres = rng.uniform(0, 10**4, (max(1, n // 10), 2))
        xy = centres[rng.integers(len(centres), size=n)] + rng.normal(0, 10**4 / np.sqrt(n), (n, 2))
        xy = np.clip(xy, 0, 10**4)
    else:
        raise InputError(f"{name}: unknown generated instance kind {kind!r}")
    return Instance.from_coords(xy.round(), name=name)


def _thin(hist, k: int = 150) -> dict:
    hist = hist.to_dict()
    n = len(hist["n_evals"])
    idx = np.unique(np.linspace(0, n - 1, min(n, k)).round().astype(int)) if n else []
    return {key: [hist[key][i] for i in idx] for key in hist}


def task_solve(seed, shared, name, optimizer, salesmen, objective, time_limit_s, evals=None, hyper=None):
    from planner.tours import kernels, routes

    inst = _instance(shared, name)
    trace: list = []
    # numba compiles (or loads from its disk cache) before the clock starts: reported apart
    compile_s = kernels.warm_up() + routes.warm_up() if kernels.available() else None

    def record(solver):  # (wall s, CPU s, best) whenever the best improves
        if not trace or solver.best_f < trace[-1][2]:
            trace.append((round(solver.elapsed(), 4), round(time.process_time() - cpu0, 4),
                          float(solver.best_f)))

    cpu0 = time.process_time()
    r = solve(inst, optimizer, salesmen, objective, rng=seed, time_limit_s=time_limit_s,
              evals=evals, callback=record, **(hyper or {}))
    cpu_s = time.process_time() - cpu0
    v = validate_routes(inst, [[c + 1 for c in x] for x in r.routes], salesmen=salesmen,
                        objective=objective)
    return {"value": r.value, "length": r.length, "longest": r.longest, "valid": v.valid,
            "n_evals": r.n_evals, "n_iter": r.n_iter, "wall_time_s": r.wall_time_s, "cpu_s": cpu_s,
            "iter_to_best": r.iter_to_best, "time_to_best_s": r.time_to_best_s,
            "evals_to_best": r.evals_to_best, "history": _thin(r.history), "trace": trace,
            "compile_s": compile_s,
            "routes": r.routes if name in ("pcb442", "eil51", "kroA100") else None}


def _generated(n: int):
    """A uniform random instance (integer coordinates in [0, 1000]^2), fixed by ``n``."""
    from planner.tours.tsplib import Instance

    xy = np.random.default_rng(7000 + n).uniform(0, 1000, (n, 2)).round()
    return Instance.from_coords(xy, name=f"uniform{n}")


def task_choice(seed, n, salesmen, objective, cpu_s, hyper):
    """One IBSO run on a generated instance, stopped after ``cpu_s`` of process time."""
    inst = _generated(n)
    cpu0 = time.process_time()
    r = solve(inst, "ibso", salesmen, objective, rng=seed, evals=10**9,
              callback=lambda s: time.process_time() - cpu0 >= cpu_s, **hyper)
    return {"value": r.value, "length": r.length, "longest": r.longest, "n_evals": r.n_evals,
            "cpu_s": time.process_time() - cpu0, "wall_time_s": r.wall_time_s}


#: (d): label -> (objective, cases (n, m), hyper-parameter variants)
CHOICES = {
    "minsum_space": ("minsum", [(100, 10), (150, 20)],
                     {"transformed graph": {}, "route sets": {"routes": True}}),
    "tsp_swarm": ("minsum", [(1500, 1), (3000, 1)],
                  {"2 beetles + 1 onlooker": {}, "1 beetle": {"pop_size": 1}}),
    "minmax_phase2": ("minmax", [(150, 5), (400, 10)],
                      {"with phase 2": {}, "without": {"balance": False}}),
    "minmax_antenna": ("minmax", [(150, 5), (400, 10)],
                       {"p_route 0.5": {}, "p_route 0.2": {"p_route": 0.2},
                        "p_route 0.8": {"p_route": 0.8}}),
}


def _closed_length(W, tour) -> int:
    t = np.asarray(tour, dtype=int)
    return int(W[t, np.roll(t, -1)].sum())


def task_ortools(seed, shared, name, time_limit_s):
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    W = _instance(shared, name).weights
    n = len(W)
    t0, cpu0 = time.perf_counter(), time.process_time()
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    Wl = W.tolist()
    def transit(i, j):  # kept referenced for the whole solve
        return Wl[manager.IndexToNode(i)][manager.IndexToNode(j)]

    cb = routing.RegisterTransitCallback(transit)
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    params.time_limit.FromMilliseconds(int(1000 * time_limit_s))
    sol = routing.SolveWithParameters(params)
    if sol is None:
        return {"value": None, "wall_time_s": time.perf_counter() - t0, "valid": False,
                "status": int(routing.status())}
    idx, tour = routing.Start(0), []
    while not routing.IsEnd(idx):
        tour.append(manager.IndexToNode(idx))
        idx = sol.Value(routing.NextVar(idx))
    return {"value": _closed_length(W, tour), "wall_time_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - cpu0, "valid": sorted(tour) == list(range(n))}


def task_elkai(seed, shared, name, runs):
    import elkai

    W = _instance(shared, name).weights
    t0, cpu0 = time.perf_counter(), time.process_time()
    tour = elkai.DistanceMatrix(W.tolist()).solve_tsp(runs=runs)[:-1]
    return {"value": _closed_length(W, tour), "wall_time_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - cpu0, "valid": sorted(tour) == list(range(len(W)))}


def task_fasttsp(seed, shared, name, time_limit_s):
    import fast_tsp

    W = _instance(shared, name).weights
    t0, cpu0 = time.perf_counter(), time.process_time()
    tour = fast_tsp.find_tour(W.tolist(), duration_seconds=time_limit_s, max_threads=1)
    return {"value": _closed_length(W, tour), "wall_time_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - cpu0, "valid": sorted(tour) == list(range(len(W)))}


def _available(module: str) -> bool:
    try:
        __import__(module)
        return True
    except ImportError:
        log.warning("%s is not installed (bench extra): its column stays empty", module)
        return False


# ------------------------------------------------------------------------------------- tables

def _csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    return buf.getvalue()


def _md(rows: list[dict], cols: list[str] | None = None) -> str:
    if not rows:
        return "(no rows)\n"
    cols = cols or list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
    return "\n".join(out) + "\n"


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.2f}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def _gap(v, ref):
    return None if ref in (None, 0) or v is None else 100.0 * (v - ref) / ref


def _summarize(records, ref):
    vals = np.array([r["result"]["value"] for r in records], dtype=float)
    res = [r["result"] for r in records]
    return {"runs": len(vals), "best": int(vals.min()), "mean": float(vals.mean()),
            "worst": int(vals.max()), "ref": ref, "best_gap_%": _gap(vals.min(), ref),
            "mean_gap_%": _gap(vals.mean(), ref),
            "hits": int((vals <= ref).sum()) if ref is not None else None,
            "all_valid": all(x["valid"] for x in res),
            "mean_time_to_best_s": float(np.mean([x["time_to_best_s"] for x in res])),
            "mean_iter_to_best": float(np.mean([x["iter_to_best"] for x in res])),
            "mean_evals": float(np.mean([x["n_evals"] for x in res])),
            "mean_cpu_s": float(np.mean([x.get("cpu_s", np.nan) for x in res]))}


def _plot_convergence(records, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PAPER), figsize=(4.2 * len(PAPER), 3.6))
    for ax, name in zip(np.atleast_1d(axes), PAPER):
        ref = known_value(name)
        for opt, colour in (("ibso", "C0"), ("pso", "C1"), ("aco", "C2")):
            runs = [r for r in records if r["key"].startswith("a_") and r["kwargs"]["name"] == name
                    and r["kwargs"].get("optimizer") == opt and r["kwargs"].get("salesmen") == 1]
            for k, r in enumerate(runs[:5]):
                h = r["result"]["history"]
                ax.plot(np.maximum(h["n_evals"], 1), 100 * (np.asarray(h["best"]) - ref) / ref,
                        color=colour, lw=0.8, alpha=0.7, label=opt.upper() if k == 0 else None)
        ax.set_xscale("log")
        ax.set_title(f"{name} (optimum {ref})", fontsize=9)
        ax.set_xlabel("evaluations")
        ax.set_ylabel("gap to optimum (%)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def _plot_tour(shared, rec, path: Path) -> None:
    import matplotlib.pyplot as plt

    from planner.plotting.tours import plot_routes

    kw, res = rec["kwargs"], rec["result"]
    inst = _instance(shared, kw["name"])
    fig = plot_routes(inst, res["routes"], 0, title=(
        f"{kw['name']} IBSO {kw['time_limit_s']:g} s: {kw['objective']} {res['value']} "
        f"(m = {kw['salesmen']})"))
    atomic_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def _dist(vals) -> dict:
    v = np.asarray([x for x in vals if x is not None], dtype=float)
    if not v.size:
        return {"median": None, "p95": None, "worst": None}
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "worst": float(v.max())}


def _time_to(trace, ref, pct, col=0):
    """First time (wall s by default) the best was within ``pct`` % of ``ref``; None if never."""
    for row in trace or []:
        if row[2] <= ref * (1 + pct / 100.0):
            return row[col]
    return None


def _median_time(recs, ref, pct):
    """Median wall time to ``pct`` % over ``ref`` over the runs (None if a run never got there)."""
    t = [_time_to(r["result"].get("trace"), ref, pct) for r in recs]
    return None if any(x is None for x in t) else float(np.median(t))


def _choices(by_key, args, out, files) -> list[str]:
    rows = []
    for label, (obj, cases, variants) in CHOICES.items():
        for n, m in cases:
            vals = {}
            for vname in variants:
                keys = [f"d_{label}_{n}_m{m}_{vname.replace(' ', '-')}_c{args.choice_cpu:g}_r{r}"
                        for r in range(args.choice_runs)]
                vals[vname] = [by_key[k]["result"] for k in keys if k in by_key]
            ref = min((x["value"] for v in vals.values() for x in v), default=None)
            for vname, res in vals.items():
                if not res:
                    continue
                g = [_gap(x["value"], ref) for x in res]
                rows.append({"choice": label, "objective": obj, "n": n, "m": m, "variant": vname,
                             "runs": len(res), "median_%_over_best_seen": _dist(g)["median"],
                             "worst_%_over_best_seen": _dist(g)["worst"],
                             "evals": float(np.mean([x["n_evals"] for x in res])),
                             "cpu_s": float(np.mean([x["cpu_s"] for x in res]))})
    atomic_write_text(out / "choices.csv", _csv(rows))
    files["choices"] = "choices.csv"
    note = (f"Generated uniform instances (`uniform<n>`, integer coordinates in [0, 1000]^2), "
            f"{args.choice_runs} seeds x {args.choice_cpu:g} CPU s per variant; the gap is over "
            "the best value any variant found on that case.\n\n")
    return [f"## (d) Design choices at a fixed CPU budget\n\n{note}{_md(rows)}"]


def _scale_mtsp(by_key, names, dims, ms, objs, args, out, files) -> list[str]:
    rows, summary = [], []
    for m in ms:
        for obj in objs:
            gaps = []
            for name in names:
                keys = [f"f_{name}_m{m}_{obj}_t{args.scale_time:g}_r{r}" for r in range(args.scale_runs)]
                recs = [by_key[k] for k in keys if k in by_key]
                if not recs:
                    continue
                ref = known_value(name, m, obj)
                vals = [r["result"]["value"] for r in recs]
                g = [_gap(v, ref) for v in vals]
                tt1 = [_time_to(r["result"].get("trace"), ref, 1.0) if ref else None for r in recs]
                row = {"instance": name, "n": dims[name], "m": m, "objective": obj, "lkh3": ref,
                       "runs": len(vals), "best": min(vals), "median": float(np.median(vals)),
                       "worst": max(vals), "median_gap_%": _dist(g)["median"],
                       "worst_gap_%": _dist(g)["worst"],
                       "time_to_1%_s": _dist(tt1)["median"] if all(t is not None for t in tt1) else None,
                       "evals": float(np.mean([r["result"]["n_evals"] for r in recs])),
                       "cpu_s": float(np.mean([r["result"]["cpu_s"] for r in recs])),
                       "valid": all(r["result"]["valid"] for r in recs)}
                rows.append(row)
                if ref is not None:
                    gaps.append((name, dims[name], row["median_gap_%"]))
            if gaps:
                d = _dist([x[2] for x in gaps])
                summary.append({"m": m, "objective": obj, "instances": len(gaps),
                                "within_0.5%": sum(x[2] <= 0.5 for x in gaps),
                                "within_1%": sum(x[2] <= 1.0 for x in gaps),
                                "median_gap_%": d["median"], "p95_gap_%": d["p95"],
                                "worst_gap_%": d["worst"],
                                "worst_instance": max(gaps, key=lambda x: x[2])[0]})
    atomic_write_text(out / "scale_mtsp.csv", _csv(rows))
    atomic_write_text(out / "scale_mtsp_summary.csv", _csv(summary))
    files["scale_mtsp"], files["scale_mtsp_summary"] = "scale_mtsp.csv", "scale_mtsp_summary.csv"
    note = (f"IBSO {args.scale_runs} run(s) x {args.scale_time:g} s wall per case, instances up to "
            f"{args.scale_max_n} cities; gaps over LKH-3's best known (`../shared/mtsp/BEST_KNOWN.md`, "
            "integer TSPLIB distances, depot = node 1, every salesman >= 1 city), per instance the "
            "median over runs. A wall-clock limit on a loaded machine: `cpu_s` is what a run got.\n\n")
    return [f"## (f) MTSP at scale: summary ({args.scale_time:g} s)\n\n{note}{_md(summary)}",
            f"## (f) MTSP at scale: every case ({args.scale_time:g} s)\n\n{_md(rows)}"]


def _scale_tsp(by_key, large, dims, args, out, files) -> list[str]:
    rows = []
    for name in large:
        ref = known_value(name)
        recs = [by_key[k] for k in (f"g_{name}_ibso_t{args.time_limit:g}_r{r}"
                                    for r in range(args.tsp_runs)) if k in by_key]
        if not recs:
            continue
        vals = [r["result"]["value"] for r in recs]
        g = _dist([_gap(v, ref) for v in vals])
        fast = by_key.get(f"g_{name}_fasttsp_t{args.time_limit:g}")
        fv = fast["result"]["value"] if fast else None
        rows.append({"instance": name, "n": dims[name], "optimum": ref, "runs": len(vals),
                     "ibso_median_gap_%": g["median"], "ibso_worst_gap_%": g["worst"],
                     "ibso_best_gap_%": _gap(min(vals), ref),
                     "ibso_time_to_1%_s": _median_time(recs, ref, 1.0),
                     "ibso_time_to_0.5%_s": _median_time(recs, ref, 0.5),
                     "ibso_cpu_s": float(np.mean([r["result"]["cpu_s"] for r in recs])),
                     "ibso_evals": float(np.mean([r["result"]["n_evals"] for r in recs])),
                     "fasttsp_gap_%": _gap(fv, ref),
                     "fasttsp_cpu_s": fast["result"].get("cpu_s") if fast else None,
                     "ibso_median<=fasttsp": None if fv is None else bool(np.median(vals) <= fv),
                     "valid": all(r["result"]["valid"] for r in recs)})
    atomic_write_text(out / "scale_tsp.csv", _csv(rows))
    files["scale_tsp"] = "scale_tsp.csv"
    cmp_ = [r for r in rows if r["ibso_median<=fasttsp"] is not None]
    note = (f"IBSO {args.tsp_runs} runs x {args.time_limit:g} s wall; fast-tsp (C++ 2-opt/Or-opt, "
            f"1 thread) {args.time_limit:g} s, one run, same machine, same invocation. "
            f"IBSO median <= 0.5 % on {sum(r['ibso_median_gap_%'] <= 0.5 for r in rows)}/{len(rows)}; "
            f"no worse than fast-tsp on {sum(r['ibso_median<=fasttsp'] for r in cmp_)}/{len(cmp_)}.\n\n")
    return [f"## (g) TSP past 1,000 cities ({args.time_limit:g} s)\n\n{note}{_md(rows)}"]


# ------------------------------------------------------------------------------------- main

def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, required=True, help="result folder (e.g. results/tours)")
    p.add_argument("--shared", default=str(REPO.parent / "shared"), help="the ../shared folder")
    p.add_argument("--parts", default="a,e,b,c")
    p.add_argument("--runs", type=int, default=20, help="(a) runs per instance and optimizer")
    p.add_argument("--paper-time", type=float, default=1.0, help="(a) seconds per run")
    p.add_argument("--mtsp-paper-runs", type=int, default=5, help="(a) MTSP runs")
    p.add_argument("--paper-evals", type=int, default=1000, help="(e) IBSO evaluations per run")
    p.add_argument("--time-limit", type=float, default=10.0, help="(b) seconds per TSP run")
    p.add_argument("--tsp-runs", type=int, default=3, help="(b) IBSO runs per instance")
    p.add_argument("--mtsp-time", type=float, default=10.0, help="(c) seconds per MTSP run")
    p.add_argument("--mtsp-runs", type=int, default=1, help="(c) runs per instance, objective")
    p.add_argument("--salesmen", type=int, default=5)
    p.add_argument("--choice-cpu", type=float, default=2.0, help="(d) CPU s per run")
    p.add_argument("--choice-runs", type=int, default=2, help="(d) seeds per variant")
    p.add_argument("--scale-m", default="3,5,10", help="(f) salesmen, comma list")
    p.add_argument("--scale-max-n", type=int, default=150, help="(f) largest instance")
    p.add_argument("--scale-time", type=float, default=10.0, help="(f) seconds per run")
    p.add_argument("--scale-runs", type=int, default=1, help="(f) runs per case")
    p.add_argument("--scale-objectives", default="minmax,minsum", help="(f) objectives")
    p.add_argument("--instances", default=None, help="comma list (default: all shared)")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--quiet", action="store_true")
    return p


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.quiet)
    shared = Path(args.shared)
    if not (shared / "tsplib").is_dir():
        raise InputError(f"--shared {shared}: no tsplib folder")
    names = sorted((p.stem for p in (shared / "tsplib").glob("*.tsp")),
                   key=lambda s: (read_tsp(shared / "tsplib" / f"{s}.tsp").dimension, s))
    if args.instances:
        names = [n for n in names if n in args.instances.split(",")]
    parts = set(args.parts.split(","))
    out = args.out
    runs_dir = out / "runs"
    specs = []
    sh = str(shared)
    if "a" in parts:
        for name in PAPER:
            for opt in ("ibso", "pso", "aco"):
                for r in range(args.runs):
                    specs.append((f"a_{name}_{opt}_r{r}", task_solve,
                                  dict(shared=sh, name=name, optimizer=opt, salesmen=1,
                                       objective="minsum", time_limit_s=args.paper_time), r))
                for obj in ("minsum", "minmax"):
                    for r in range(args.mtsp_paper_runs):
                        specs.append((f"a_{name}_{opt}_m{args.salesmen}_{obj}_r{r}", task_solve,
                                      dict(shared=sh, name=name, optimizer=opt,
                                           salesmen=args.salesmen, objective=obj,
                                           time_limit_s=args.paper_time), r))
    if "e" in parts:  # the paper's TSPs at a fixed evaluation budget: reproducible anywhere
        for name in PAPER:
            for r in range(args.runs):
                specs.append((f"e_{name}_ibso_r{r}", task_solve,
                              dict(shared=sh, name=name, optimizer="ibso", salesmen=1,
                                   objective="minsum", time_limit_s=None,
                                   evals=args.paper_evals), r))
    refs = []
    if "b" in parts:
        have = {m: _available(m) for m in ("ortools", "elkai", "fast_tsp")}
        for name in names:
            for r in range(args.tsp_runs):
                specs.append((f"b_{name}_ibso_r{r}", task_solve,
                              dict(shared=sh, name=name, optimizer="ibso", salesmen=1,
                                   objective="minsum", time_limit_s=args.time_limit), r))
            if have["ortools"]:
                refs.append((f"b_{name}_ortools", task_ortools,
                             dict(shared=sh, name=name, time_limit_s=args.time_limit), 0))
            if have["elkai"]:
                runs = 10 if read_tsp(shared / "tsplib" / f"{name}.tsp").dimension <= 200 else 1
                refs.append((f"b_{name}_elkai", task_elkai, dict(shared=sh, name=name, runs=runs),
                             0))
            if have["fast_tsp"]:
                refs.append((f"b_{name}_fasttsp", task_fasttsp,
                             dict(shared=sh, name=name, time_limit_s=args.time_limit), 0))
    if "c" in parts:
        for name in names:
            for obj in ("minsum", "minmax"):
                if known_value(name, args.salesmen, obj) is None:
                    continue
                for r in range(args.mtsp_runs):
                    specs.append((f"c_{name}_m{args.salesmen}_{obj}_r{r}", task_solve,
                                  dict(shared=sh, name=name, optimizer="ibso",
                                       salesmen=args.salesmen, objective=obj,
                                       time_limit_s=args.mtsp_time), r))
    dims = {n: read_tsp(shared / "tsplib" / f"{n}.tsp").dimension for n in names}
    scale_m = [int(v) for v in args.scale_m.split(",")]
    scale_objs = args.scale_objectives.split(",")
    if "f" in parts:
        for m in scale_m:
            for name in names:
                if dims[name] > args.scale_max_n or m > dims[name] - 2:
                    continue
                for obj in scale_objs:
                    for r in range(args.scale_runs):
                        specs.append((f"f_{name}_m{m}_{obj}_t{args.scale_time:g}_r{r}", task_solve,
                                      dict(shared=sh, name=name, optimizer="ibso", salesmen=m,
                                           objective=obj, time_limit_s=args.scale_time), r))
    if "d" in parts:
        for label, (obj, cases, variants) in CHOICES.items():
            for n, m in cases:
                for vname, hyper in variants.items():
                    for r in range(args.choice_runs):
                        specs.append((f"d_{label}_{n}_m{m}_{vname.replace(' ', '-')}_c{args.choice_cpu:g}_r{r}",
                                      task_choice, dict(n=n, salesmen=m, objective=obj,
                                                        cpu_s=args.choice_cpu, hyper=hyper), r))
    large = [n for n in names if dims[n] >= 1000]
    if "g" in parts:
        have_fast = _available("fast_tsp")
        for name in large:
            for r in range(args.tsp_runs):
                specs.append((f"g_{name}_ibso_t{args.time_limit:g}_r{r}", task_solve,
                              dict(shared=sh, name=name, optimizer="ibso", salesmen=1,
                                   objective="minsum", time_limit_s=args.time_limit), r))
            if have_fast:
                refs.append((f"g_{name}_fasttsp_t{args.time_limit:g}", task_fasttsp,
                             dict(shared=sh, name=name, time_limit_s=args.time_limit), 0))
    tasks = make_tasks(specs + refs, seed=args.seed)
    t0 = time.perf_counter()
    records = run_batch(tasks, runs_dir, jobs=1, progress_every=10)
    by_key = {r["key"]: r for r in records}
    files: dict[str, str] = {}
    sections = [f"# TSP / MTSP benchmark ({time.strftime('%Y-%m-%d', time.gmtime())})\n",
                f"Machine: {platform.machine()} {platform.processor() or ''}, Python "
                f"{platform.python_version()}, {platform.platform()}; 2 CPU cores shared with "
                "other jobs, every run single-threaded and niced, wall-clock time limits.\n"]

    def emit(stem, rows, title, cols=None, note=""):
        atomic_write_text(out / f"{stem}.csv", _csv(rows))
        files[stem] = f"{stem}.csv"
        sections.append(f"## {title}\n\n{note}{_md(rows, cols)}")

    if "a" in parts:
        rows, rows_m, run_rows = [], [], []
        for name in PAPER:
            for opt in ("ibso", "pso", "aco"):
                recs = [by_key[f"a_{name}_{opt}_r{r}"] for r in range(args.runs)]
                s = _summarize(recs, known_value(name))
                rows.append({"instance": name, "optimizer": opt.upper(), **s})
                run_rows += [{"instance": name, "optimizer": opt, "run": k,
                              **{key: v for key, v in rec["result"].items()
                                 if key not in ("history", "routes")}}
                             for k, rec in enumerate(recs)]
                for obj in ("minsum", "minmax"):
                    recs = [by_key[f"a_{name}_{opt}_m{args.salesmen}_{obj}_r{r}"]
                            for r in range(args.mtsp_paper_runs)]
                    s = _summarize(recs, known_value(name, args.salesmen, obj))
                    rows_m.append({"instance": name, "m": args.salesmen, "objective": obj,
                                   "optimizer": opt.upper(), **s})
        cols = ["instance", "optimizer", "runs", "best", "mean", "worst", "ref", "best_gap_%",
                "mean_gap_%", "hits", "mean_time_to_best_s", "mean_iter_to_best", "mean_evals",
                "mean_cpu_s", "all_valid"]
        emit("paper_tsp", rows, f"(a) Paper protocol, TSP ({args.runs} runs x {args.paper_time:g} s)",
             cols, "`ref` = published optimum; gaps are the relative error in %; `hits` = runs "
                   "that reached it.\n\n")
        atomic_write_text(out / "paper_tsp_runs.csv", _csv(run_rows))
        emit("paper_mtsp", rows_m, f"(a) Paper protocol, MTSP m = {args.salesmen} "
             f"({args.mtsp_paper_runs} runs x {args.paper_time:g} s)",
             ["instance", "m", "objective"] + cols[1:],
             "`ref` = LKH-3 best-known value (min-sum: total length, min-max: longest route).\n\n")
        _plot_convergence(list(by_key.values()), out / "paper_convergence.png")
    if "e" in parts:
        rows = []
        for name in PAPER:
            recs = [by_key[f"e_{name}_ibso_r{r}"] for r in range(args.runs)]
            rows.append({"instance": name, "optimizer": "IBSO", "evals": args.paper_evals,
                         **_summarize(recs, known_value(name))})
        emit("paper_tsp_evals", rows, f"(a') IBSO on the paper's TSPs, {args.runs} runs x "
             f"{args.paper_evals} evaluations (seeded: reproducible bit for bit on any machine)",
             None, "")
    if "b" in parts:
        rows = []
        for name in names:
            n = read_tsp(shared / "tsplib" / f"{name}.tsp").dimension
            ref = known_value(name)
            recs = [by_key[f"b_{name}_ibso_r{r}"] for r in range(args.tsp_runs)]
            s = _summarize(recs, ref)
            row = {"instance": name, "n": n, "optimum": ref, "ibso_best": s["best"],
                   "ibso_mean": s["mean"], "ibso_best_gap_%": s["best_gap_%"],
                   "ibso_mean_gap_%": s["mean_gap_%"], "ibso_time_to_best_s":
                   s["mean_time_to_best_s"], "ibso_cpu_s": s["mean_cpu_s"],
                   "ibso_valid": s["all_valid"]}
            for tool in ("ortools", "elkai", "fasttsp"):
                rec = by_key.get(f"b_{name}_{tool}")
                val = rec["result"]["value"] if rec else None
                row[f"{tool}"] = val
                row[f"{tool}_gap_%"] = _gap(val, ref)
                row[f"{tool}_s"] = rec["result"]["wall_time_s"] if rec else None
                row[f"{tool}_cpu_s"] = rec["result"].get("cpu_s") if rec else None
            o = row["ortools"]
            row["ibso_mean<=ortools"] = None if o is None else bool(s["mean"] <= o)
            row["ibso_mean<ortools"] = None if o is None else bool(s["mean"] < o)
            rows.append(row)
        cmp_ = [r for r in rows if r["ortools"] is not None]
        le = sum(r["ibso_mean<=ortools"] for r in cmp_)
        lt = sum(r["ibso_mean<ortools"] for r in cmp_)
        ok = [r for r in rows if r["n"] <= 442 and r["ibso_mean_gap_%"] is not None]
        note = (f"IBSO: {args.tsp_runs} runs x {args.time_limit:g} s; OR-Tools: guided local "
                f"search, PATH_CHEAPEST_ARC start, {args.time_limit:g} s; elkai: LKH, 10 runs (1 above "
                f"200 cities); "
                f"fast-tsp: {args.time_limit:g} s, 1 thread.\n\n"
                f"IBSO mean <= OR-Tools on {le}/{len(cmp_)} instances, strictly better on "
                f"{lt}/{len(cmp_)}; mean gap <= 0.5 % on "
                f"{sum(r['ibso_mean_gap_%'] <= 0.5 for r in ok)}/{len(ok)} instances.\n\n")
        emit("tsplib", rows, "(b) All shared TSPLIB instances, one machine, one run", None, note)
    if "c" in parts:
        rows = []
        for name in names:
            n = read_tsp(shared / "tsplib" / f"{name}.tsp").dimension
            for obj in ("minsum", "minmax"):
                ref = known_value(name, args.salesmen, obj)
                if ref is None:
                    continue
                recs = [by_key[f"c_{name}_m{args.salesmen}_{obj}_r{r}"]
                        for r in range(args.mtsp_runs)]
                s = _summarize(recs, ref)
                rows.append({"instance": name, "n": n, "m": args.salesmen, "objective": obj,
                             "lkh3": ref, "ibso_best": s["best"], "ibso_mean": s["mean"],
                             "best_gap_%": s["best_gap_%"], "mean_gap_%": s["mean_gap_%"],
                             "time_to_best_s": s["mean_time_to_best_s"], "cpu_s": s["mean_cpu_s"],
                             "evals": s["mean_evals"], "valid": s["all_valid"]})
        small = [r for r in rows if r["n"] <= 100]
        note = (f"IBSO {args.mtsp_runs} run(s) x {args.mtsp_time:g} s per instance and objective; "
                "LKH-3 best-known values from `../shared/mtsp/BEST_KNOWN.md` (integer TSPLIB "
                "distances, depot = node 1, every salesman >= 1 city).\n\n"
                f"Within 1 % of LKH-3 (n <= 100): "
                f"{sum(r['mean_gap_%'] <= 1.0 for r in small)}/{len(small)}.\n\n")
        emit("mtsp_lkh3", rows, f"(c) MTSP m = {args.salesmen} against LKH-3", None, note)
        pick = by_key.get(f"c_eil51_m{args.salesmen}_minmax_r0")
        if pick and pick["result"].get("routes"):
            _plot_tour(shared, pick, out / "mtsp_eil51_minmax.png")
    pick = by_key.get("b_pcb442_ibso_r0")
    if pick and pick["result"].get("routes"):
        _plot_tour(shared, pick, out / "tsp_pcb442.png")
    wall = (f"Total benchmark wall time this invocation: "
            f"{time.perf_counter() - t0:.0f} s (runs already stored were not repeated).\n")
    written = []
    if parts & {"a", "b", "c", "e"}:
        sections.append(wall)
        atomic_write_text(out / "summary.md", "\n".join(sections))
        written.append("summary.md")
    if parts & {"d", "f", "g"}:
        scale = [f"# TSP / MTSP at scale ({time.strftime('%Y-%m-%d', time.gmtime())})\n",
                 sections[1]]
        if "d" in parts:
            scale += _choices(by_key, args, out, files)
        if "f" in parts:
            scale += _scale_mtsp(by_key, names, dims, scale_m, scale_objs, args, out, files)
        if "g" in parts:
            scale += _scale_tsp(by_key, large, dims, args, out, files)
        scale.append(wall)
        atomic_write_text(out / "scale.md", "\n".join(scale))
        written.append("scale.md")
    write_manifest(out, "scripts/bench_tours.py", vars(args), args.seed,
                   {"files": sorted(files.values()) + written})
    print(f"wrote {', '.join(str(out / w) for w in written)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
