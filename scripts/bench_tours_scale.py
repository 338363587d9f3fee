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
    shared TSP instance; IBSO's times come from the traces of (g), (h) and (f);
(c) the TSP local search's design choices (the 3-opt move ``or3``, the kick, the neighbour-list
    length) at a fixed CPU budget (``--choice-cpu`` s of process time per run, ``--choice-runs``
    seeds) on generated instances (``--tune``: uniform and clustered, 1,000-2,500 cities), gaps to
    the best tour any run found there; the defaults are chosen here;
(u) an instance nobody tuned on (``--unseen``, generated): IBSO, IBSO without ``or3`` and
    fast-tsp, ``--runs`` runs of ``--time`` s each, and fast-tsp once at ``--ref-time`` s as part
    of the reference (the best tour any run found).

(g) also runs IBSO without the 3-opt move (``or3=False, lk=0``: 2-opt + Or-opt only, the ablation) at the same time.  A part
whose runs are not in ``OUT/runs/`` keeps its previous table (``OUT/*.csv``), so parts can be
refreshed one at a time from different checkouts.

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
TUNE = "gen-uniform-1000-s1,gen-uniform-2000-s2,gen-clustered-1200-s3,gen-clustered-2500-s4"
#: (c): label -> IBSO options, every choice spelled out (independent of the shipped defaults)
VARIANTS = {
    "2-opt + Or-opt, swap kick, 8 neighbours (before)": {"or3": False, "lk": 0, "kick": "swap", "k_2opt": 8},
    "+ or3, swap kick, 8": {"or3": True, "lk": 0, "kick": "swap", "k_2opt": 8},
    "+ or3, bridge kick, 8": {"or3": True, "lk": 0, "kick": "bridge", "k_2opt": 8},
    "+ or3, bridge kick, 12": {"or3": True, "lk": 0, "kick": "bridge", "k_2opt": 12},
    "+ or3 + lk 6, bridge kick, 12 (the default)": {"or3": True, "lk": 6, "kick": "bridge", "k_2opt": 12},
    "+ or3 + lk 6, near kick, 12": {"or3": True, "lk": 6, "kick": "near", "k_2opt": 12},
    "2-opt + Or-opt, bridge kick, 12 (no or3, no lk)": {"or3": False, "lk": 0, "kick": "bridge", "k_2opt": 12},
}


def task_cpu(seed, shared, name, cpu_s, hyper):
    """One IBSO TSP run stopped after ``cpu_s`` of process time (the machine's load matters less)."""
    from planner.tours import kernels
    from planner.tours.solve import solve

    inst = _instance(shared, name)
    if kernels.available():
        kernels.warm_up()
    cpu0 = time.process_time()
    r = solve(inst, "ibso", 1, "minsum", rng=seed, evals=10**9,
              callback=lambda s: time.process_time() - cpu0 >= cpu_s, **hyper)
    return {"value": r.value, "n_evals": r.n_evals, "cpu_s": time.process_time() - cpu0,
            "wall_time_s": r.wall_time_s, "valid": sorted(c for x in r.routes for c in x) == list(range(1, inst.dimension))}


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
            tsp(f"g_{name}_noor3_t{T:g}", name, args.runs, {"or3": False, "lk": 0})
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
    if "c" in parts:
        for name in args.tune.split(","):
            for v, hyper in enumerate(VARIANTS.values()):
                for r in range(args.choice_runs):
                    specs.append((f"c_{name}_v{v}_cpu{args.choice_cpu:g}_r{r}", task_cpu,
                                  dict(shared=sh, name=name, cpu_s=args.choice_cpu, hyper=hyper), r))
    if "u" in parts:
        name = args.unseen
        tsp(f"u_{name}_numba_t{T:g}", name, args.runs)
        tsp(f"u_{name}_noor3_t{T:g}", name, args.runs, {"or3": False, "lk": 0})
        if _available("fast_tsp"):
            for r in range(args.runs):
                specs.append((f"u_{name}_fasttsp_t{T:g}_r{r}", task_fasttsp, dict(shared=sh, name=name, time_limit_s=T), r))
            specs.append((f"u_{name}_fasttsp_t{args.ref_time:g}_r0", task_fasttsp,
                          dict(shared=sh, name=name, time_limit_s=args.ref_time), 0))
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
        no3 = _runs(by_key, f"g_{name}_noor3_t{T:g}", args.runs)
        py = _runs(by_key, f"g_{name}_python_t{T:g}", args.python_runs)
        ft = _runs(by_key, f"g_{name}_fasttsp_t{T:g}", args.runs)
        if not nb:
            continue
        g = _dist([_gap(v, ref) for v in _vals(nb)])
        g3 = _dist([_gap(v, ref) for v in _vals(no3)])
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
            "without_or3_median_gap_%": g3["median"], "without_or3_worst_gap_%": g3["worst"],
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
    note = (f"IBSO {args.runs} runs x {T:g} s wall with numba (`without_or3`: the same without the 3-opt move and the LK chains), "
            f"{args.python_runs} on the Python fallback; "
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


def _table_c(by_key, args):
    """(c): per generated instance and variant, the median gap to the best tour any run found."""
    rows = []
    for name in args.tune.split(","):
        recs = {v: _runs(by_key, f"c_{name}_v{v}_cpu{args.choice_cpu:g}", args.choice_runs)
                for v in range(len(VARIANTS))}
        allv = [x for rs in recs.values() for x in _vals(rs)]
        if not allv:
            continue
        ref = min(allv)
        for v, label in enumerate(VARIANTS):
            if not recs[v]:
                continue
            g = _dist([_gap(x, ref) for x in _vals(recs[v])])
            rows.append({"instance": name, "variant": label, "runs": len(recs[v]), "median_gap_%": g["median"],
                         "worst_gap_%": g["worst"],
                         "evals_per_cpu_s": float(np.mean([r["result"]["n_evals"] / r["result"]["cpu_s"]
                                                           for r in recs[v]])),
                         "cpu_s": float(np.mean([r["result"]["cpu_s"] for r in recs[v]])),
                         "wall_s": float(np.mean([r["result"]["wall_time_s"] for r in recs[v]]))})
    summary = []
    for label in VARIANTS:
        sel = [r for r in rows if r["variant"] == label]
        if sel:
            gaps = [r["median_gap_%"] for r in sel]
            summary.append({"variant": label, "instances": len(sel), "mean_of_median_gaps_%": float(np.mean(gaps)),
                            "worst_median_gap_%": float(np.max(gaps)),
                            "evals_per_cpu_s": float(np.mean([r["evals_per_cpu_s"] for r in sel]))})
    return rows, summary


def _table_u(by_key, args):
    """(u): the unseen instance; the reference is the best tour any run there found."""
    name, T = args.unseen, args.time
    groups = {"IBSO": f"u_{name}_numba_t{T:g}", "IBSO without or3 and lk": f"u_{name}_noor3_t{T:g}",
              "fast-tsp": f"u_{name}_fasttsp_t{T:g}"}
    recs = {k: _runs(by_key, v, args.runs) for k, v in groups.items()}
    long = by_key.get(f"u_{name}_fasttsp_t{args.ref_time:g}_r0")
    allv = [x for rs in recs.values() for x in _vals(rs)] + ([long["result"]["value"]] if long else [])
    if not allv:
        return []
    ref = min(allv)
    rows = []
    for label, rs in recs.items():
        if rs:
            g = _dist([_gap(x, ref) for x in _vals(rs)])
            rows.append({"instance": name, "solver": label, "time_s": T, "runs": len(rs), "reference": ref,
                         "median_gap_%": g["median"], "worst_gap_%": g["worst"],
                         "cpu_s": float(np.mean([r["result"]["cpu_s"] for r in rs]))})
    if long:
        rows.append({"instance": name, "solver": "fast-tsp", "time_s": args.ref_time, "runs": 1, "reference": ref,
                     "median_gap_%": _gap(long["result"]["value"], ref), "worst_gap_%": _gap(long["result"]["value"], ref),
                     "cpu_s": long["result"]["cpu_s"]})
    return rows


def _load_csv(path: Path) -> list[dict]:
    """Rows of a table written earlier (numbers and booleans parsed back; empty cells None)."""
    import csv

    if not path.is_file():
        return []

    def parse(v):
        if v == "":
            return None
        if v in ("True", "False"):
            return v == "True"
        for f in (int, float):
            try:
                return f(v)
            except ValueError:
                pass
        return v

    with path.open() as fh:
        return [{k: parse(v) for k, v in row.items()} for row in csv.DictReader(fh)]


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


def _growth(by_key, names, dims, args, out: Path, old: list):
    """Time to 1 % and 0.5 % over the best known against n, per solver; rows + the plot.  A cell
    without runs here keeps its value from ``old`` (the stored growth table), rows too."""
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

    def key(r):
        return (r["instance"], int(r["m"]), r["objective"], float(r["pct"]))

    stored = {key(r): r for r in old}
    for r in rows:
        for col, v in stored.get(key(r), {}).items():
            if r.get(col) is None and v is not None:
                r[col] = v
    have = {key(r) for r in rows}
    rows += [dict(r) for k, r in stored.items() if k not in have]
    rows.sort(key=lambda r: (r["n"], r["instance"], r["m"], r["objective"], -r["pct"]))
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
    p.add_argument("--tune", default=TUNE, help="(c) generated instances, comma list")
    p.add_argument("--choice-cpu", type=float, default=6.0, help="(c) CPU s per run")
    p.add_argument("--choice-runs", type=int, default=2)
    p.add_argument("--unseen", default="gen-clustered-1500-s99", help="(u) generated instance")
    p.add_argument("--ref-time", type=float, default=60.0, help="(u) fast-tsp's long run, s")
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
    c_rows, c_sum = _table_c(by_key, args)
    u_rows = _table_u(by_key, args)
    files, kept = ["scale.md"], []
    for stem, rows in (("tsp_large", g_rows), ("tsp_small", h_rows), ("mtsp", f_rows), ("mtsp_summary", f_sum),
                       ("tsp_choices", c_rows), ("tsp_choices_summary", c_sum), ("tsp_unseen", u_rows)):
        if rows:
            atomic_write_text(out / f"{stem}.csv", _csv(rows))
            files.append(f"{stem}.csv")
        elif _load_csv(out / f"{stem}.csv"):  # no runs of that part here: its stored table stays
            kept.append(stem)
            files.append(f"{stem}.csv")
    if "tsp_large" in kept:  # the stored table (its note is not stored: counts only)
        g_rows = _load_csv(out / "tsp_large.csv")
        g_md = f"## (g) TSP past 1,000 cities ({args.time:g} s)\n\n(kept from `tsp_large.csv`)\n\n{_md(g_rows)}"
    if "tsp_small" in kept:
        h_rows = _load_csv(out / "tsp_small.csv")
        h_md = f"## (h) TSP up to {args.small_max_n} cities ({args.time:g} s)\n\n(kept from `tsp_small.csv`)\n\n" + _md(
            h_rows)
    if "mtsp" in kept:
        f_rows, f_sum = _load_csv(out / "mtsp.csv"), _load_csv(out / "mtsp_summary.csv")
    c_rows = c_rows or _load_csv(out / "tsp_choices.csv")
    c_sum = c_sum or _load_csv(out / "tsp_choices_summary.csv")
    u_rows = u_rows or _load_csv(out / "tsp_unseen.csv")
    sections += [md for rows, md in ((g_rows, g_md), (h_rows, h_md)) if rows]  # parts this folder holds
    if c_rows:
        sections.append(f"## (c) TSP design choices on generated instances\n\nIBSO stopped at {args.choice_cpu:g} s "
                        f"of CPU time, {args.choice_runs} seeds per cell; gap of the median run to the best tour any "
                        f"run found on that instance.\n\n{_md(c_sum)}\n{_md(c_rows)}")
    if u_rows:
        sections.append(f"## (u) TSP on an instance nobody tuned on\n\nGap to the best tour any run found there "
                        f"(fast-tsp's {args.ref_time:g} s run included); same invocation.\n\n{_md(u_rows)}")
    if f_rows:
        runs_txt = (f"{args.mtsp_runs} run(s) per case" if args.minsum_runs is None else
                    f"{args.mtsp_runs} run(s) per min-max case, {args.minsum_runs} per min-sum case")
        sections.append(f"## (f) MTSP against LKH-3: summary\n\n{runs_txt}, {args.time:g} s up "
                        f"to 150 cities, {args.long_time:g} s above; gap of the median over LKH-3's best known "
                        f"(`../shared/mtsp/BEST_KNOWN.md`).\n\n{_md(f_sum)}")
        sections.append(f"## (f) MTSP against LKH-3: every case\n\n{_md(f_rows)}")
    if any(k.startswith(("g_", "h_", "w_")) for k in by_key) or (out / "growth.csv").is_file():
        files += _write_growth(by_key, all_names, all_dims, args, out, sections)
    atomic_write_text(out / "scale.md", "\n".join(sections))
    write_manifest(out, "scripts/bench_tours_scale.py", vars(args), args.seed,
                   {"files": files, "kept_from_earlier_runs": kept})
    print(f"wrote {out / 'scale.md'}")
    return 0


def _write_growth(by_key, all_names, all_dims, args, out: Path, sections: list) -> list:
    w_rows = _growth(by_key, all_names, all_dims, args, out, _load_csv(out / "growth.csv"))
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
