"""OMPL's asymptotically optimal planners against IBSO on 3D worlds -> results/path3d/ompl3d.*

Set up as an OMPL user would: ``RealVectorStateSpace(3)`` over the box, the path-length
objective, a cheap per-state validity check (the fast field ``worlds.field``, a pure-Python
trilinear lookup plus closed-form threats, a few hundred thousand checks/s) and OMPL's discrete
motion check at resolution ``r``.  The Lipschitz rule makes that sound: a state is valid when
its field clearance is ``>= d_s + r / 2 + e``, ``e`` the field's optimistic bound at ``d_s``
(clearance is 1-Lipschitz, and every point of an edge is within ``r / 2`` of a checked state).
Every returned path is re-certified with the exact clearance (``polyline_feasible``); only
certified paths count.  Planners: InformedRRT*, BIT*, RRT*, SORRT* (PRM* grows its roadmap in a second thread, which
deadlocks on the Python termination callback; the binding has no
ABIT*/AIT*/EIT*); limits of 1, 5, 20 s of CPU time (a termination condition on
``time.process_time``; the machine is shared, so wall time would measure other users' load).

IBSO is run on the same worlds at budgets 1000, 3000 (the default) and 10000 evaluations with
the same field in its cost.  Gaps are against the reference: ``results/path3d/reference.json``
for case1/case2 (certified), else the shortest certified path any method found here (stated).

    nice .venv/bin/python scripts/bench_ompl3d.py --out results/path3d
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kernel.files import atomic_write, atomic_write_json, atomic_write_text  # noqa: E402

PLANNERS = ("InformedRRTstar", "BITstar", "RRTstar", "SORRTstar")
RESOLUTION_M = 1.0


def world_specs(n_gen: int):
    specs = [{"case": "case1"}, {"case": "case2"}]
    for i in range(n_gen):
        specs.append({"gen": {"n_peaks": 12, "n_threats": 4, "seed": 100 + i,
                              "combine": "max" if i % 2 == 0 else "sum"}})
    return specs


def make_world(spec):
    import worlds
    from worlds.generate import generate_peaks3d

    if "case" in spec:
        return worlds.case(spec["case"])
    g = spec["gen"]
    return generate_peaks3d(g["n_peaks"], g["n_threats"], g["seed"], combine=g["combine"])


def label(spec):
    if "case" in spec:
        return spec["case"]
    g = spec["gen"]
    return f"gen-{g['combine']}-p{g['n_peaks']}-t{g['n_threats']}-s{g['seed']}"


def run_ompl(w, planner: str, time_s: float, seed: int) -> dict:
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    from planner.paths.reference3d import polyline_feasible
    from worlds.field import field_for

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)
    f = field_for(w)
    need = w.safe_distance_m + RESOLUTION_M / 2 + f.optimistic_bound_at(w.safe_distance_m)
    ok = f.point_checker(need)
    lo, hi = np.asarray(w.bounds_min, float), np.asarray(w.bounds_max, float)
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: ok(s[0], s[1], s[2]))
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(RESOLUTION_M / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i in range(3):
        start[i], goal[i] = float(w.start[i]), float(w.goal[i])
    ss.setStartAndGoalStates(start, goal, 1e-6)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    ss.setPlanner(getattr(og, planner)(si))
    # the limit is CPU time of this process (the machine is shared: wall time would measure
    # the other users' load); IBSO is timed the same way
    t0, c0 = time.perf_counter(), time.process_time()
    ptc = ob.PlannerTerminationCondition(lambda: time.process_time() - c0 >= time_s)
    status = ss.solve(ptc)
    rec = {"planner": planner, "time_s": time_s, "seed": seed,
           "wall_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0,
           "solved": bool(status) and bool(ss.haveExactSolutionPath())}
    if not rec["solved"]:
        return {**rec, "length_m": None, "feasible": False}
    path = ss.getSolutionPath()
    pts = np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])
    okc, lb = polyline_feasible(w, pts)
    return {**rec, "length_m": float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()),
            "feasible": bool(okc), "clearance_lower_bound_m": float(lb)}


def run_ibso(w, evals: int, seed: int) -> dict:
    from planner.paths.path3d import plan_path
    from worlds.field import field_for

    field_for(w)                                   # built once per world, not timed
    t0, c0 = time.perf_counter(), time.process_time()
    plan = plan_path(w, "ibso", evals=evals, rng=seed)
    return {"planner": "IBSO", "evals": evals, "seed": seed, "wall_s": time.perf_counter() - t0,
            "cpu_s": time.process_time() - c0, "solved": True, "length_m": plan.length_m,
            "feasible": plan.feasible}


def references(path: Path) -> dict:
    if path.exists():
        d = json.loads(path.read_text())
        return {k: v["length_m"] for k, v in d.items() if isinstance(v, dict) and "length_m" in v}
    return {}


def summarize(records, refs):
    """Per world and method: runs, certified, median/p95/worst gap, median time."""
    best_known = {}
    for r in records:
        if r["feasible"]:
            best_known[r["world"]] = min(best_known.get(r["world"], np.inf), r["length_m"])
    rows = []
    keys = []
    for r in records:
        k = (r["world"], r["method"])
        if k not in keys:
            keys.append(k)
    for wk, m in keys:
        rs = [r for r in records if (r["world"], r["method"]) == (wk, m)]
        ref = refs.get(wk, best_known.get(wk))
        src = "reference" if wk in refs else "best found"
        L = np.array([r["length_m"] for r in rs if r["feasible"]])
        gap = 100 * (L / ref - 1) if L.size else np.array([])
        t = np.array([r["cpu_s"] for r in rs])
        rows.append({"world": wk, "method": m, "runs": len(rs),
                     "solved": int(sum(r["solved"] for r in rs)),
                     "certified": int(L.size),
                     "median_m": float(np.median(L)) if L.size else None,
                     "gap_median_pct": float(np.median(gap)) if L.size else None,
                     "gap_p95_pct": float(np.percentile(gap, 95)) if L.size else None,
                     "gap_worst_pct": float(gap.max()) if L.size else None,
                     "time_median_s": float(np.median(t)), "yardstick": src,
                     "yardstick_m": float(ref) if ref is not None else None})
    return rows


def md_table(rows):
    cols = list(rows[0])
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join("-" if r[c] is None else (f"{r[c]:.2f}" if isinstance(r[c], float)
                                                              else str(r[c])) for c in cols) + " |")
    return "\n".join(out) + "\n"


def plot(rows, out: Path):
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    worlds_ = []
    for r in rows:
        if r["world"] not in worlds_:
            worlds_.append(r["world"])
    fig = Figure(figsize=(4.2 * min(3, len(worlds_)), 3.4 * int(np.ceil(len(worlds_) / 3))))
    for n, wk in enumerate(worlds_):
        ax = fig.add_subplot(int(np.ceil(len(worlds_) / 3)), min(3, len(worlds_)), n + 1)
        rs = [r for r in rows if r["world"] == wk and r["gap_median_pct"] is not None]
        methods = []
        for r in rs:
            base = r["method"].split(" ")[0]
            if base not in methods:
                methods.append(base)
        for m in methods:
            pts = sorted((r["time_median_s"], r["gap_median_pct"]) for r in rs
                         if r["method"].split(" ")[0] == m)
            x, y = zip(*pts)
            ax.plot(x, np.maximum(y, 1e-3), "o-" if m != "IBSO" else "s-", lw=2 if m == "IBSO" else 1,
                    label=m)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time per run (s, median)")
        ax.set_ylabel("median gap (%)")
        ax.set_title(wk, fontsize=8)
        ax.grid(True, which="both", lw=0.3)
        if n == 0:
            ax.legend(fontsize=6)
    fig.tight_layout()
    atomic_write(out, lambda p: fig.savefig(p, format="png", dpi=100))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/path3d"))
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--times", type=float, nargs="+", default=[1.0, 5.0, 20.0])
    ap.add_argument("--long-worlds", type=int, default=2,
                    help="worlds (first ones) that get the times above 5 s")
    ap.add_argument("--long-runs", type=int, default=10, help="runs of the times above 5 s")
    ap.add_argument("--gen", type=int, default=2, help="generated worlds besides case1/case2")
    ap.add_argument("--planners", nargs="+", default=list(PLANNERS))
    ap.add_argument("--only", nargs="+", default=None, help="world labels to run (default all)")
    ap.add_argument("--long-planners", nargs="+", default=None,
                    help="planners of the times above 1 s (default all)")
    ap.add_argument("--ibso-evals", type=int, nargs="+", default=[1000, 3000, 10000])
    args = ap.parse_args(argv)
    import ompl  # noqa: F401  (fails early: pip install '.[ompl]')

    args.out.mkdir(parents=True, exist_ok=True)
    raw = args.out / "ompl3d_runs.jsonl"
    done = set()
    records = []
    if raw.exists():
        for line in raw.read_text().splitlines():
            r = json.loads(line)
            records.append(r)
            done.add(r["key"])
    specs = world_specs(args.gen)
    t_all = time.perf_counter()
    for wi, spec in enumerate(specs):
        wk = label(spec)
        if args.only and wk not in args.only:
            continue
        w = make_world(spec)
        jobs = []
        for ev in args.ibso_evals:
            for s in range(args.runs):
                jobs.append((f"{wk}|IBSO {ev}|{s}", lambda s=s, ev=ev, w=w: run_ibso(w, ev, s), f"IBSO {ev}"))
        for t in args.times:
            if t > 5 and wi >= args.long_worlds:
                continue
            n = args.runs if t <= 5 else args.long_runs
            for pl in args.planners:
                if t > 1 and args.long_planners and pl not in args.long_planners:
                    continue
                for s in range(n):
                    jobs.append((f"{wk}|{pl} {t:g}s|{s}",
                                 lambda s=s, pl=pl, t=t, w=w: run_ompl(w, pl, t, s), f"{pl} {t:g}s"))
        for key, fn, method in jobs:
            if key in done:
                continue
            r = {**fn(), "world": wk, "method": method, "key": key}
            records.append(r)
            with raw.open("a") as fh:
                fh.write(json.dumps(r) + "\n")
            print(key, r.get("length_m"), r["feasible"], f"{r['wall_s']:.2f}s", flush=True)
    refs = references(args.out / "reference.json")
    rows = summarize(records, refs)
    res = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
           "machine": f"{platform.machine()}, Python {platform.python_version()}, load "
                      f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores",
           "resolution_m": RESOLUTION_M, "rows": rows, "wall_s": time.perf_counter() - t_all}
    atomic_write_json(args.out / "ompl3d.json", res)
    atomic_write_text(args.out / "ompl3d.md",
                      f"# OMPL vs IBSO, fast validity check\n\n{res['date']}, {res['machine']}; "
                      f"motion-check resolution {RESOLUTION_M} m; lengths of certified paths; "
                      "times are CPU seconds per run (median).\n\n## Gaps\n\n" + md_table(rows))
    plot(rows, args.out / "ompl3d_gap_time.png")
    print("wrote", args.out / "ompl3d.md")


if __name__ == "__main__":
    main()
