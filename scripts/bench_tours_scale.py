"""TSP and MTSP at scale with the compiled local search (issue 16): tables and the cost-of-growth plot.

Parts (``--parts g,h,f,w``), every run one resumable JSON under ``OUT/runs/`` (``batchrun``):

(g) TSP past 1,000 cities: IBSO with numba (``--runs`` runs of ``--time`` s), IBSO on the Python
    fallback (``accel="python"``, ``--python-runs`` runs: the measured reason for numba) and
    fast-tsp (bench extra, ``--runs`` runs) at the same wall time, in the same invocation;
(h) TSP no regression: IBSO ``--runs`` x ``--time`` s on every shared instance up to
    ``--small-max-n`` cities (optimal in every run?);
(f) MTSP against LKH-3's best known: m in ``--m``, both objectives, every instance with a best
    known value, ``--mtsp-runs`` runs of ``--time`` s up to 150 cities and ``--long-time`` s above;
    min-max with ``p_route`` in ``--p-route`` (each a full set of runs, so the choice is measured
    over every instance and m);
(w) cost of growth: fast-tsp at a ladder of time limits and OR-Tools (guided local search on the
    distance matrix, ``RegisterTransitMatrix``, with a solution callback for its trace) on every
    shared TSP instance; IBSO's times come from the traces of (g), (h) and (f).

Writes ``OUT/scale.md`` (tables), ``OUT/*.csv`` and ``OUT/growth.png``.  Run it niced, in chunks
(``--instances``) if needed::

    /tmp/tools/heavy .venv/bin/python scripts/bench_tours_scale.py --out results/tours/fast --parts g
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np
from batchrun import make_tasks, run_batch
from bench_tours import _available, _closed_length, _csv, _dist, _gap, _instance, _md, _time_to, task_solve

from kernel.cli import guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write_text
from planner.tours.tsplib import read_tsp
from planner.tours.validate import known_value

log = logging.getLogger("bench_tours_scale")
REPO = Path(__file__).resolve().parents[1]
LADDER = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0)


def task_fasttsp(seed, shared, name, time_limit_s):
    import fast_tsp

    W = _instance(shared, name).weights
    t0, cpu0 = time.perf_counter(), time.process_time()
    tour = fast_tsp.find_tour(W.tolist(), duration_seconds=time_limit_s, max_threads=1)
    return {"value": _closed_length(W, tour), "wall_time_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - cpu0, "valid": sorted(tour) == list(range(len(W)))}


def task_ortools_trace(seed, shared, name, time_limit_s):
    """OR-Tools routing, one vehicle, guided local search on the matrix; (wall s, best) trace."""
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    W = _instance(shared, name).weights
    n = len(W)
    t0, cpu0 = time.perf_counter(), time.process_time()
    manager = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    routing.SetArcCostEvaluatorOfAllVehicles(routing.RegisterTransitMatrix(W.tolist()))
    trace: list = []
    routing.AddAtSolutionCallback(
        lambda: trace.append((round(time.perf_counter() - t0, 4), 0.0, int(routing.CostVar().Value()))))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    params.time_limit.FromMilliseconds(int(1000 * time_limit_s))
    sol = routing.SolveWithParameters(params)
    value = int(sol.ObjectiveValue()) if sol is not None else None
    return {"value": value, "wall_time_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - cpu0, "trace": trace}


def _names(shared: Path, wanted: str | None) -> tuple[list[str], dict]:
    names = [p.stem for p in (shared / "tsplib").glob("*.tsp")]
    dims = {n: read_tsp(shared / "tsplib" / f"{n}.tsp").dimension for n in names}
    names.sort(key=lambda s: (dims[s], s))
    if wanted:
        names = [n for n in names if n in wanted.split(",")]
    return names, dims


def _specs(args, names, dims, sh) -> list:
    parts, specs = set(args.parts.split(",")), []
    T = args.time

    def tsp(key, name, runs, hyper=None, t=T):
        for r in range(runs):
            specs.append((f"{key}_r{r}", task_solve, dict(shared=sh, name=name, optimizer="ibso", salesmen=1,
                                                          objective="minsum", time_limit_s=t, hyper=hyper), r))

    large = [n for n in names if dims[n] >= 1000]
    if "g" in parts:
        for name in large:
            tsp(f"g_{name}_numba_t{T:g}", name, args.runs)
            tsp(f"g_{name}_python_t{T:g}", name, args.python_runs, {"accel": "python"})
            if _available("fast_tsp"):
                for r in range(args.runs):
                    specs.append((f"g_{name}_fasttsp_t{T:g}_r{r}", task_fasttsp,
                                  dict(shared=sh, name=name, time_limit_s=T), r))
    if "h" in parts:
        for name in names:
            if dims[name] <= args.small_max_n:
                tsp(f"h_{name}_t{T:g}", name, args.runs)
    if "f" in parts:
        for name in names:
            t = T if dims[name] <= 150 else args.long_time
            for m in (int(v) for v in args.m.split(",")):
                if m > dims[name] - 2 or (dims[name] > args.mtsp_max_n):
                    continue
                for obj in args.objectives.split(","):
                    if m != 2 and known_value(name, m, obj) is None:
                        continue
                    for pr, sf in _variants(args, obj):
                        hyper = None if pr is None else {"p_route": pr, **({} if sf is None else {"scout_fresh": sf})}
                        tag = _tag(pr, sf)
                        for r in range(_mtsp_runs(args, obj)):
                            specs.append((f"f_{name}_m{m}_{obj}{tag}_t{t:g}_r{r}", task_solve,
                                          dict(shared=sh, name=name, optimizer="ibso", salesmen=m, objective=obj,
                                               time_limit_s=t, hyper=hyper), r))
    if "w" in parts:
        for name in names:
            if _available("fast_tsp"):
                for t in args.ladder:
                    specs.append((f"w_{name}_fasttsp_t{t:g}", task_fasttsp,
                                  dict(shared=sh, name=name, time_limit_s=t), 0))
            if _available("ortools"):
                specs.append((f"w_{name}_ortools_t{T:g}", task_ortools_trace,
                              dict(shared=sh, name=name, time_limit_s=T), 0))
    return specs


def _variants(args, objective: str) -> list:
    """(p_route, scout_fresh) of the min-max runs (None: the default); min-sum: one, (None, None)."""
    if objective == "minsum":
        return [(None, None)]
    sfs = [None if v == "-" else float(v) for v in args.scout_fresh.split(",")]
    return [(float(p), sf) for p in args.p_route.split(",") for sf in sfs]


def _tag(pr, sf) -> str:
    return ("" if pr is None else f"_p{pr:g}") + ("" if sf is None else f"_sf{sf:g}")


def _mtsp_runs(args, objective: str) -> int:
    """Runs per MTSP case: ``--mtsp-runs``, for min-sum ``--minsum-runs`` when given."""
    return args.mtsp_runs if objective == "minmax" or args.minsum_runs is None else args.minsum_runs


def _runs(by_key, prefix, runs):
    return [by_key[k] for k in (f"{prefix}_r{r}" for r in range(runs)) if k in by_key]


def _vals(recs):
    return [r["result"]["value"] for r in recs]


def _median_time(recs, ref, pct):
    """Median over the runs of the wall time to ``pct`` % over ``ref``: inf when the median run never
    got there, None without runs."""
    t = [_time_to(r["result"].get("trace"), ref, pct) for r in recs]
    return float(np.median([np.inf if x is None else x for x in t])) if t else None


def _table_g(by_key, names, dims, args):
    rows, T = [], args.time
    for name in (n for n in names if dims[n] >= 1000):
        ref = known_value(name)
        nb = _runs(by_key, f"g_{name}_numba_t{T:g}", args.runs)
        py = _runs(by_key, f"g_{name}_python_t{T:g}", args.python_runs)
        ft = _runs(by_key, f"g_{name}_fasttsp_t{T:g}", args.runs)
        if not nb:
            continue
        g = _dist([_gap(v, ref) for v in _vals(nb)])
        gp = _dist([_gap(v, ref) for v in _vals(py)])
        gf = _dist([_gap(v, ref) for v in _vals(ft)])
        ev_nb = np.mean([r["result"]["n_evals"] / r["result"]["cpu_s"] for r in nb])
        # a rate needs more than the first local optimum (the fallback may not finish it in time)
        ok_py = [r for r in py if r["result"]["n_evals"] >= 100]
        ev_py = np.mean([r["result"]["n_evals"] / r["result"]["cpu_s"] for r in ok_py]) if ok_py else None
        rows.append({
            "instance": name, "n": dims[name], "optimum": ref, "runs": len(nb),
            "numba_median_gap_%": g["median"], "numba_worst_gap_%": g["worst"],
            "numba_evals_per_cpu_s": float(ev_nb),
            "numba_cpu_s": float(np.mean([r["result"]["cpu_s"] for r in nb])),
            "compile_s": float(np.max([r["result"].get("compile_s") or 0.0 for r in nb])),
            "python_runs": len(py), "python_median_gap_%": gp["median"],
            "python_evals": float(np.mean([r["result"]["n_evals"] for r in py])) if py else None,
            "python_cpu_s": float(np.mean([r["result"]["cpu_s"] for r in py])) if py else None,
            "python_evals_per_cpu_s": None if ev_py is None else float(ev_py),
            "speed_up": None if not ev_py else float(ev_nb / ev_py),
            "fasttsp_runs": len(ft), "fasttsp_median_gap_%": gf["median"],
            "fasttsp_cpu_s": float(np.mean([r["result"]["cpu_s"] for r in ft])) if ft else None,
            "numba<=fasttsp": None if not ft else bool(np.median(_vals(nb)) <= np.median(_vals(ft))),
            "valid": all(r["result"]["valid"] for r in nb + py)})
    ok = sum(r["numba_median_gap_%"] <= 0.5 for r in rows)
    cmp_ = [r for r in rows if r["numba<=fasttsp"] is not None]
    note = (f"IBSO {args.runs} runs x {T:g} s wall with numba, {args.python_runs} on the Python fallback; "
            f"fast-tsp {args.runs} runs x {T:g} s (1 thread); same invocation, machine shared (`*_cpu_s`: CPU "
            f"a run got). `speed_up`: evaluations per CPU second, numba over Python (none when the fallback did not get "
            f"past its first local optimum). `compile_s`: the first `warm_up()` of the invocation, before the clock "
            f"starts (loading numba's disk cache; a first compilation takes ~20-25 s).\n\n"
            f"Median <= 0.5 % on {ok}/{len(rows)}; no worse than fast-tsp (medians) on "
            f"{sum(r['numba<=fasttsp'] for r in cmp_)}/{len(cmp_)}.\n\n")
    return rows, f"## (g) TSP past 1,000 cities ({T:g} s)\n\n{note}{_md(rows)}"


def _table_h(by_key, names, dims, args):
    rows, T = [], args.time
    for name in names:
        recs = _runs(by_key, f"h_{name}_t{T:g}", args.runs)
        if not recs or dims[name] > args.small_max_n:
            continue
        ref = known_value(name)
        v = _vals(recs)
        rows.append({"instance": name, "n": dims[name], "optimum": ref, "runs": len(v),
                     "optimal_runs": sum(x == ref for x in v), "worst": max(v),
                     "median_time_to_opt_s": _median_time(recs, ref, 0.0),
                     "cpu_s": float(np.mean([r["result"]["cpu_s"] for r in recs]))})
    ok = sum(r["optimal_runs"] == r["runs"] for r in rows)
    note = f"IBSO {args.runs} runs x {T:g} s wall per instance. Optimal in every run on {ok}/{len(rows)}.\n\n"
    return rows, f"## (h) TSP up to {args.small_max_n} cities ({T:g} s)\n\n{note}{_md(rows)}"


def _table_f(by_key, names, dims, args):
    rows = []
    for name in names:
        t = args.time if dims[name] <= 150 else args.long_time
        for m in (int(v) for v in args.m.split(",")):
            for obj in ("minsum", "minmax"):
                ref = known_value(name, m, obj)
                for pr, sf in _variants(args, obj):
                    tag = _tag(pr, sf)
                    recs = _runs(by_key, f"f_{name}_m{m}_{obj}{tag}_t{t:g}", _mtsp_runs(args, obj))
                    if not recs:
                        continue
                    v = _vals(recs)
                    g = _dist([_gap(x, ref) for x in v]) if ref else {"median": None, "worst": None}
                    rows.append({"instance": name, "n": dims[name], "m": m, "objective": obj,
                                 "p_route": pr, "scout_fresh": "-" if sf is None else sf, "time_s": t, "lkh3": ref,
                                 "runs": len(v), "best": min(v),
                                 "median": float(np.median(v)), "median_gap_%": g["median"],
                                 "worst_gap_%": g["worst"],
                                 "time_to_1%_s": _median_time(recs, ref, 1.0) if ref else None,
                                 "time_to_0.5%_s": _median_time(recs, ref, 0.5) if ref else None,
                                 "cpu_s": float(np.mean([r["result"]["cpu_s"] for r in recs])),
                                 "evals_per_cpu_s": float(np.mean([r["result"]["n_evals"] / r["result"]["cpu_s"]
                                                                   for r in recs])),
                                 "valid": all(r["result"]["valid"] for r in recs)})
    return rows


def _summary_f(rows, args):
    out = []
    for obj in ("minsum", "minmax"):
        for pr, sf in _variants(args, obj):
            sft = "-" if sf is None else sf
            for m in (int(v) for v in args.m.split(",")):
                for lo, hi in ((0, 150), (151, 10**6)):
                    sel = [r for r in rows if r["objective"] == obj and r["p_route"] == pr and r["m"] == m
                           and r["scout_fresh"] == sft
                           and lo <= r["n"] <= hi and r["median_gap_%"] is not None]
                    if not sel:
                        continue
                    g = [r["median_gap_%"] for r in sel]
                    worst = max(sel, key=lambda r: r["median_gap_%"])
                    out.append({"objective": obj, "p_route": pr, "scout_fresh": sft, "m": m,
                                "n": f"{lo}-{hi}" if hi < 10**6 else f">{lo - 1}",
                                "cases": len(sel), "runs": sum(r["runs"] for r in sel),
                                "within_0.5%": sum(x <= 0.5 for x in g), "within_1%": sum(x <= 1.0 for x in g),
                                "worst_run_within_0.5%": sum(r["worst_gap_%"] <= 0.5 for r in sel),
                                "worst_run_within_1%": sum(r["worst_gap_%"] <= 1.0 for r in sel),
                                "median_gap_%": float(np.median(g)),
                                "p95_gap_%": float(np.percentile(g, 95)), "worst_gap_%": worst["median_gap_%"],
                                "worst_instance": worst["instance"]})
    return out


def _growth(by_key, names, dims, args, out: Path):
    """Time to 1 % and 0.5 % over the best known against n, per solver; rows + the plot."""
    rows, T = [], args.time
    for name in names:
        ref = known_value(name)
        if ref is None:
            continue
        n = dims[name]
        ib = (_runs(by_key, f"g_{name}_numba_t{T:g}", args.runs) or _runs(by_key, f"h_{name}_t{T:g}", args.runs))
        for pct in (1.0, 0.5):
            row = {"instance": name, "n": n, "m": 1, "objective": "tsp", "pct": pct,
                   "ibso_s": _median_time(ib, ref, pct) if ib else None}
            ft = [(t, by_key.get(f"w_{name}_fasttsp_t{t:g}")) for t in args.ladder]
            hit = [t for t, rec in ft if rec and rec["result"]["value"] <= ref * (1 + pct / 100)]
            row["fasttsp_s"] = min(hit) if hit else (np.inf if any(rec for _, rec in ft) else None)
            ort = by_key.get(f"w_{name}_ortools_t{T:g}")
            t_ort = _time_to(ort["result"]["trace"], ref, pct) if ort else None
            row["ortools_s"] = None if not ort else (np.inf if t_ort is None else t_ort)
            row["ibso_mtsp_s"] = None
            rows.append(row)
        for m in (int(v) for v in args.m.split(",")):
            for obj in ("minsum", "minmax"):
                refm = known_value(name, m, obj)
                t = T if n <= 150 else args.long_time
                tag = "" if obj == "minsum" else f"_p{float(args.p_route.split(',')[0]):g}"
                recs = _runs(by_key, f"f_{name}_m{m}_{obj}{tag}_t{t:g}", _mtsp_runs(args, obj))
                if refm is None or not recs:
                    continue
                for pct in (1.0, 0.5):
                    rows.append({"instance": name, "n": n, "m": m, "objective": obj, "pct": pct,
                                 "ibso_s": None, "fasttsp_s": None, "ortools_s": None,
                                 "ibso_mtsp_s": _median_time(recs, refm, pct)})
    rows = [r for r in rows if any(r[k] is not None for k in ("ibso_s", "fasttsp_s", "ortools_s", "ibso_mtsp_s"))
            or (r["m"] == 1 and by_key.get(f"w_{r['instance']}_ortools_t{T:g}"))]
    _plot_growth(rows, out / "growth.png", T)
    return rows


def _plot_growth(rows, path: Path, T: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    styles = {"ibso_s": ("IBSO (TSP)", "o", "C0"), "fasttsp_s": ("fast-tsp (TSP)", "s", "C1"),
              "ortools_s": ("OR-Tools GLS (TSP)", "^", "C2")}
    for ax, pct in zip(axes, (1.0, 0.5)):
        for col, (label, mk, c) in styles.items():
            pts = [(r["n"], r[col]) for r in rows if r["pct"] == pct and r["m"] == 1]
            got = [(n, max(t, 1e-3)) for n, t in pts if t is not None and np.isfinite(t)]
            miss = [n for n, t in pts if t is not None and not np.isfinite(t)]
            if got:
                ax.plot(*zip(*sorted(got)), mk + "-", color=c, label=label, ms=5, lw=1)
            if miss:
                ax.plot(miss, [2 * T] * len(miss), mk, color=c, mfc="none", ms=6)
        for obj, mk in (("minsum", "v"), ("minmax", "D")):
            pts = [(r["n"], r["ibso_mtsp_s"]) for r in rows if r["pct"] == pct and r.get("objective") == obj]
            got = [(n, max(t, 1e-3)) for n, t in pts if t is not None and np.isfinite(t)]
            if got:
                ax.plot(*zip(*got), mk, color="C3" if obj == "minsum" else "C4", ms=4, alpha=0.6,
                        label=f"IBSO MTSP {obj} (m = 2-20)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(10, 4000)
        ax.axhline(2 * T, color="0.6", lw=0.6, ls=":")
        ax.set_xlabel("cities n")
        ax.set_title(f"time to {pct:g} % over the best known")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("wall s (hollow markers on the dotted line: not reached)")
    axes[1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--shared", default=str(REPO.parent / "shared"))
    p.add_argument("--parts", default="g,h,f,w")
    p.add_argument("--time", type=float, default=10.0, help="seconds per run (TSP; MTSP <= 150 cities)")
    p.add_argument("--long-time", type=float, default=60.0, help="MTSP seconds above 150 cities")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--python-runs", type=int, default=1)
    p.add_argument("--mtsp-runs", type=int, default=1)
    p.add_argument("--objectives", default="minsum,minmax", help="(f) MTSP objectives to run")
    p.add_argument("--minsum-runs", type=int, default=None, help="min-sum MTSP runs (default: --mtsp-runs)")
    p.add_argument("--small-max-n", type=int, default=280)
    p.add_argument("--mtsp-max-n", type=int, default=442)
    p.add_argument("--m", default="2,3,5,10,20")
    p.add_argument("--p-route", default="0.2,0.5", help="min-max p_route values (first: the default)")
    p.add_argument("--scout-fresh", default="-",
                   help="min-max scout_fresh values, '-' the default (each a full set of runs)")
    p.add_argument("--ladder", default=",".join(f"{t:g}" for t in LADDER),
                   help="(w) fast-tsp time limits, comma list")
    p.add_argument("--instances", default=None)
    p.add_argument("--seed", type=int, default=2027)
    p.add_argument("--quiet", action="store_true")
    return p


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    args.ladder = [float(v) for v in args.ladder.split(",")]
    setup_logging(args.quiet)
    shared = Path(args.shared)
    if not (shared / "tsplib").is_dir():
        raise InputError(f"--shared {shared}: no tsplib folder")
    names, dims = _names(shared, args.instances)
    out = args.out
    tasks = make_tasks(_specs(args, names, dims, str(shared)), seed=args.seed)
    t0 = time.perf_counter()
    records = run_batch(tasks, out / "runs", jobs=1, progress_every=10)
    log.info("%d runs in %.0f s", len(records), time.perf_counter() - t0)
    # tables over everything stored (all instances, whatever this invocation ran)
    all_names, all_dims = _names(shared, None)
    by_key = {}
    for f in sorted((out / "runs").glob("*.json")):
        import json

        rec = json.loads(f.read_text())
        by_key[rec["key"]] = rec
    sections = [f"# TSP / MTSP at scale, compiled local search ({time.strftime('%Y-%m-%d', time.gmtime())})\n",
                "2 CPU cores shared with the other engineers' jobs; every run single-threaded, niced, wall-clock "
                "limits (`cpu_s` is what a run got).\n"]
    g_rows, g_md = _table_g(by_key, all_names, all_dims, args)
    h_rows, h_md = _table_h(by_key, all_names, all_dims, args)
    f_rows = _table_f(by_key, all_names, all_dims, args)
    f_sum = _summary_f(f_rows, args)
    files = ["scale.md"]
    for stem, rows in (("tsp_large", g_rows), ("tsp_small", h_rows), ("mtsp", f_rows), ("mtsp_summary", f_sum)):
        if rows:
            atomic_write_text(out / f"{stem}.csv", _csv(rows))
            files.append(f"{stem}.csv")
    sections += [md for rows, md in ((g_rows, g_md), (h_rows, h_md)) if rows]  # parts this folder holds
    if f_rows:
        runs_txt = (f"{args.mtsp_runs} run(s) per case" if args.minsum_runs is None else
                    f"{args.mtsp_runs} run(s) per min-max case, {args.minsum_runs} per min-sum case")
        sections.append(f"## (f) MTSP against LKH-3: summary\n\n{runs_txt}, {args.time:g} s up "
                        f"to 150 cities, {args.long_time:g} s above; gap of the median over LKH-3's best known "
                        f"(`../shared/mtsp/BEST_KNOWN.md`).\n\n{_md(f_sum)}")
        sections.append(f"## (f) MTSP against LKH-3: every case\n\n{_md(f_rows)}")
    if any(k.startswith(("g_", "h_", "w_")) for k in by_key):  # no TSP runs here: no growth plot
        files += _write_growth(by_key, all_names, all_dims, args, out, sections)
    atomic_write_text(out / "scale.md", "\n".join(sections))
    write_manifest(out, "scripts/bench_tours_scale.py", vars(args), args.seed, {"files": files})
    print(f"wrote {out / 'scale.md'}")
    return 0


def _write_growth(by_key, all_names, all_dims, args, out: Path, sections: list) -> list:
    w_rows = _growth(by_key, all_names, all_dims, args, out)
    atomic_write_text(out / "growth.csv", _csv(w_rows))
    sections.append("## (w) Cost of growth\n\nWall seconds to 1 % / 0.5 % over the best known (`growth.png`); "
                    "IBSO: median over its runs of (g)/(h) (None if a run never got there); fast-tsp: the shortest "
                    f"time limit of {', '.join(f'{t:g}' for t in args.ladder)} s whose tour got there; OR-Tools: first "
                    "solution-callback time within the gap, one run.\n\n"
                    + _md([{k: v for k, v in r.items() if k not in ("m", "objective", "ibso_mtsp_s")}
                           for r in w_rows if r["m"] == 1]))
    return ["growth.csv", "growth.png"]


if __name__ == "__main__":
    sys.exit(main())
