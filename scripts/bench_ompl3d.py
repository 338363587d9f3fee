"""OMPL's asymptotically optimal planners against IBSO on worlds of the set -> results/path3d/ompl3d.*

Issue 11, deliverable 3.  OMPL is set up as its users would: ``RealVectorStateSpace(3)`` over
the box, the path-length objective, a per-state validity check on the clearance field
(:meth:`worlds.field.ClearanceField.point_checker`, pure-Python floats), OMPL's discrete motion
check at resolution ``r``, and OMPL's ``PathSimplifier`` afterwards (a variant of every planner:
the same run, its path simplified, the simplification's CPU time added).  The Lipschitz rule makes
the check sound: a state is valid when its field clearance is ``>= d_s + r/2 + e``, ``e`` the
field's optimistic bound at ``d_s``, so every point of an edge checked at spacing ``r`` keeps
``d_s`` (clearance is 1-Lipschitz; ``tests/scripts/test_bench_ompl3d.py`` checks it).  Every
returned path is re-certified with the exact clearance (``polyline_feasible``); only certified
paths count.  Limits are CPU seconds of the process (a termination condition on
``time.process_time``): the machine is shared, a wall-clock limit would measure the others' load.

IBSO is run as ``ibso plan path3d`` runs it (default budget, control points and every stage),
10 seeds per world; its CPU time per plan excludes the clearance field, whose build (once per
world, cached) is reported apart.  Gaps are against the set's certified references
(``results/path3d/worldset``), beside the proven lower bounds.

Worlds: the 40 worlds of the set.  The cells run in groups (:data:`GROUPS`), in an order fixed
before the runs: (a) InformedRRT* at 5 s on all 40 (the target's cell); (b) SORRT*, BIT* and
RRT* at 5 s on the first 12 (set order: the first 6 ``max`` worlds, which are case1, case2 and 4
generated ones, and the first 6 ``sum`` worlds); (c) every planner at 1 s on all 40; (d) the 20 s
cells on the first 2 of each rule (``--runs-long`` runs each, said in the tables).  Runs go into
a jsonl file; a chunk stops at ``--max-cpu-min`` and the next call resumes; ``--shard k/n``
splits the worlds between processes.  Every OMPL row records the field's node tolerance and the
validity threshold it ran with (rows without them ran before f53b02d with 0.05 m, see
:data:`OLD_NODE_TOL_M`); the tables say per cell how many runs there are at which tolerance.

    nice .venv/bin/python scripts/bench_ompl3d.py --part checks   # validity-check costs
    nice .venv/bin/python scripts/bench_ompl3d.py --part ompl --max-cpu-min 25   # repeat until done
    nice .venv/bin/python scripts/bench_ompl3d.py --part ibso
    .venv/bin/python scripts/bench_ompl3d.py --part report
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from kernel.files import atomic_write, atomic_write_json, atomic_write_text  # noqa: E402

PLANNERS = ("InformedRRTstar", "BITstar", "RRTstar", "SORRTstar")
SHORT = {"InformedRRTstar": "InformedRRT*", "BITstar": "BIT*", "RRTstar": "RRT*", "SORRTstar": "SORRT*"}
TIMES = (1.0, 5.0, 20.0)
RESOLUTION_M = 1.0
SIMPLIFY_MAX_S = 1.0
N_PER_RULE, N_LONG_PER_RULE = 6, 2
# rows written before they carried ``node_tol_m`` ran at commits before f53b02d, whose field
# assumed a 0.05 m node error everywhere (validity threshold 0.3-0.5 m lower than with 0.35 m)
OLD_NODE_TOL_M = 0.05
WORLDSET = REPO / "results" / "path3d" / "worldset"


# ------------------------------------------------------------------------------ worlds
def set_worlds(worldset: Path = WORLDSET) -> list[dict]:
    """The set's worlds in order: label, file, combine, reference and proven lower bound."""
    man = json.loads((worldset / "manifest.json").read_text())
    out = []
    for w in man["worlds"]:
        ref = worldset / "refs" / f"{w['label']}.json"
        if not ref.exists():
            continue
        out.append({"label": w["label"], "file": str(worldset / w["file"]), "combine": w["combine"],
                    "reference_m": float(json.loads(ref.read_text())["length_m"]),
                    "proven_lower_m": float(w["proven_lower_m"])})
    return out


def subset(worlds_: list[dict], n_per_rule: int = N_PER_RULE) -> list[dict]:
    """The first ``n_per_rule`` worlds of each combine rule, in set order (a rule fixed before
    any result was seen)."""
    out, count = [], {"max": 0, "sum": 0}
    for w in worlds_:
        if count[w["combine"]] < n_per_rule:
            count[w["combine"]] += 1
            out.append(w)
    return out


# ------------------------------------------------------------------------------ validity
def validity(world, field):
    """``(ok(x, y, z) -> bool, threshold_m)``: field clearance ``>= d_s + r/2 + e(d_s)``.

    The start and goal are also valid when their *exact* clearance is ``>= d_s + r/2`` (the
    same Lipschitz rule without the field's error): the field test is sufficient, not necessary,
    and a start a few centimetres short of ``need`` would otherwise make the problem unsolvable
    for OMPL (as on s20266), which is not what a user would accept.
    """
    from worlds.geometry import clearance

    d_s = float(world.safe_distance_m)
    need = d_s + RESOLUTION_M / 2 + field.optimistic_bound_at(d_s)
    ok = field.point_checker(need)
    ends = np.array([world.start, world.goal], float)
    exact = clearance(world, ends)
    extra = {tuple(map(float, p)) for p, c in zip(ends, exact) if c >= d_s + RESOLUTION_M / 2 and not ok(*p)}
    if not extra:
        return ok, need

    def ok_or_end(x: float, y: float, z: float) -> bool:
        return ok(x, y, z) or (x, y, z) in extra

    return ok_or_end, need


def setup(world, field, planner: str, seed: int):
    """A ``SimpleSetup`` as an OMPL user writes it (seeded OMPL RNG)."""
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LOG_NONE)
    ou.RNG.setSeed(int(seed) + 1)
    ok, _ = validity(world, field)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    space = ob.RealVectorStateSpace(3)
    bounds = ob.RealVectorBounds(3)
    for i in range(3):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    ss.setStateValidityChecker(lambda s: ok(s[0], s[1], s[2]))
    si = ss.getSpaceInformation()
    # OMPL's resolution is a fraction of the space's extent: r metres between checked states
    si.setStateValidityCheckingResolution(RESOLUTION_M / space.getMaximumExtent())
    start, goal = space.allocState(), space.allocState()
    for i in range(3):
        start[i], goal[i] = float(world.start[i]), float(world.goal[i])
    ss.setStartAndGoalStates(start, goal, 1e-6)
    ss.setOptimizationObjective(ob.PathLengthOptimizationObjective(si))
    if planner:
        ss.setPlanner(getattr(og, planner)(si))
    return ss


def path_points(path) -> np.ndarray:
    return np.array([[path.getState(i)[k] for k in range(3)] for i in range(path.getStateCount())])


def certify_points(world, pts: np.ndarray) -> tuple[float, bool, float]:
    """(length, certified by the exact clearance, proven clearance lower bound)."""
    from planner.paths.reference3d import polyline_feasible

    ok, lb = polyline_feasible(world, pts)
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()), bool(ok), float(lb)


def run_ompl(world, field, planner: str, time_s: float, seed: int) -> dict:
    """One run: solve under a CPU-time limit, then ``PathSimplifier.simplify`` on a copy."""
    from ompl import base as ob
    from ompl import geometric as og

    ss = setup(world, field, planner, seed)
    si = ss.getSpaceInformation()
    c0 = time.process_time()
    t0 = time.perf_counter()
    ptc = ob.PlannerTerminationCondition(lambda: time.process_time() - c0 >= time_s)
    status = ss.solve(ptc)
    cpu = time.process_time() - c0
    rec = {"planner": planner, "time_s": time_s, "seed": seed, "cpu_s": cpu,
           "node_tol_m": float(field.node_tol_m), "threshold_m": float(validity(world, field)[1]),
           "wall_s": time.perf_counter() - t0, "motions": int(si.getCheckedMotionCount()),
           "solved": bool(status) and bool(ss.haveExactSolutionPath())}
    if not rec["solved"]:
        return rec
    path = ss.getSolutionPath()
    L, ok, lb = certify_points(world, path_points(path))
    rec.update(length_m=L, certified=ok, clearance_lb_m=lb, states=int(path.getStateCount()))
    pdef = ss.getProblemDefinition()
    simp = og.PathGeometric(path)
    c1 = time.process_time()
    ps = og.PathSimplifier(si, pdef.getGoal(), pdef.getOptimizationObjective())
    ps.simplify(simp, SIMPLIFY_MAX_S)
    rec["simplify_cpu_s"] = time.process_time() - c1
    L, ok, lb = certify_points(world, path_points(simp))
    rec.update(simp_length_m=L, simp_certified=ok, simp_clearance_lb_m=lb)
    return rec


def run_ibso(world, seed: int) -> dict:
    """One plan as ``ibso plan path3d`` makes it (defaults, every stage), field timed apart."""
    from planner.paths.path3d import DEFAULT_EVALS, DEFAULT_N_CTRL, plan_path
    from worlds.field import field_for

    c0 = time.process_time()
    field_for(world)  # cached per world: only the first plan of a world pays it
    field_cpu = time.process_time() - c0
    c0, t0 = time.process_time(), time.perf_counter()
    plan = plan_path(world, "ibso", evals=DEFAULT_EVALS, rng=seed, n_ctrl=DEFAULT_N_CTRL, stages=None)
    return {"planner": "IBSO", "seed": seed, "cpu_s": time.process_time() - c0,
            "wall_s": time.perf_counter() - t0, "field_cpu_s": field_cpu, "solved": True,
            "length_m": float(plan.length_m), "certified": bool(plan.feasible)}


# ------------------------------------------------------------------------------ jobs
# Cell groups in the order they run (fixed before the runs of each round): (a) the target's cell,
# InformedRRT* at 5 s, on every world; (b) the other planners at 5 s on the first 12 worlds;
# (c) every planner at 1 s on every world; (d) InformedRRT* at 20 s, then the others, on 4 worlds.
GROUPS = {
    "a": ("all", [("InformedRRTstar", 5.0)]),
    "b": ("first", [(p, 5.0) for p in ("SORRTstar", "BITstar", "RRTstar")]),
    "c": ("all", [(p, 1.0) for p in PLANNERS]),
    "d": ("long", [("InformedRRTstar", 20.0)] + [(p, 20.0) for p in ("SORRTstar", "BITstar", "RRTstar")]),
}


def ompl_jobs(
    sets: dict[str, list[dict]], runs: int, runs_long: int, groups: str = "abcd", shard: tuple[int, int] = (0, 1)
) -> list[tuple[str, dict, str, float, int]]:
    """(key, world, planner, time, seed) in priority order; ``sets`` maps "all", "first" and
    "long" to their worlds; ``shard = (k, n)`` keeps the worlds whose index in "all" is k mod n
    (so two processes never share a world)."""
    index = {w["label"]: i for i, w in enumerate(sets["all"])}
    out = []
    for g in groups:
        which, cells_ = GROUPS[g]
        for pl, t in cells_:
            for w in sets[which]:
                if index[w["label"]] % shard[1] != shard[0]:
                    continue
                for s in range(runs_long if t >= 20.0 else runs):
                    out.append((f"{w['label']}|{pl}|{t:g}|{s}", w, pl, t, s))
    return out


def read_rows(path: Path) -> list[dict]:
    if not path.exists():
        return []
    return [json.loads(ln) for ln in path.read_text().splitlines() if ln.strip()]


def append_row(path: Path, row: dict) -> None:
    with path.open("a") as fh:
        fh.write(json.dumps(row) + "\n")


def commit() -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def part_ompl(args, sets) -> None:
    import worlds
    from worlds.field import field_for

    raw = args.out / "ompl3d_runs.jsonl"
    done = {r["key"] for r in read_rows(raw)}
    c_start = time.process_time()
    loaded: dict = {}
    k, n = (int(v) for v in args.shard.split("/"))
    for key, wd, pl, t, s in ompl_jobs(sets, args.runs, args.runs_long, args.groups, (k, n)):
        if key in done:
            continue
        if time.process_time() - c_start + t > 60 * args.max_cpu_min:
            print("chunk limit reached; run again to resume", flush=True)
            return
        if wd["label"] not in loaded:
            loaded.clear()  # one world at a time in memory
            w = worlds.load(wd["file"])
            loaded[wd["label"]] = (w, field_for(w))
        w, f = loaded[wd["label"]]
        r = {**run_ompl(w, f, pl, t, s), "world": wd["label"], "key": key, "commit": commit()}
        append_row(raw, r)
        print(key, r.get("length_m"), r.get("certified"), r.get("simp_length_m"), flush=True)


def part_ibso(args, worlds_) -> None:
    import worlds

    raw = args.out / "ompl3d_ibso.jsonl"
    done = {r["key"] for r in read_rows(raw)}
    k, n = (int(v) for v in args.shard.split("/"))
    for i, wd in enumerate(worlds_):
        if i % n != k:
            continue
        w = None
        for s in range(args.runs):
            key = f"{wd['label']}|IBSO|{s}"
            if key in done:
                continue
            w = w or worlds.load(wd["file"])
            r = {**run_ibso(w, s), "world": wd["label"], "key": key, "commit": commit()}
            append_row(raw, r)
            print(key, r["length_m"], r["certified"], f"{r['cpu_s']:.2f}s", flush=True)


# ------------------------------------------------------------------------------ checks
def part_checks(args, short) -> None:
    """What the validity check costs from Python, per world of the 20 s group."""
    from ompl import base as ob

    import worlds
    from worlds.field import field_for

    rows = []
    for wd in short:
        w = worlds.load(wd["file"])
        c0 = time.process_time()
        f = field_for(w)
        build = time.process_time() - c0
        ok, _ = validity(w, f)
        lo, hi = np.asarray(w.bounds_min, float), np.asarray(w.bounds_max, float)
        P = lo + np.random.default_rng(0).random((100_000, 3)) * (hi - lo)
        pl = P.tolist()
        c0 = time.process_time()
        for x, y, z in pl:
            ok(x, y, z)
        scalar = len(pl) / (time.process_time() - c0)
        # the same checks called by OMPL (C++ -> Python callback per state)
        ss = setup(w, f, "", 0)
        si = ss.getSpaceInformation()
        st = si.allocState()
        n_cb = 20_000
        c0 = time.process_time()
        for x, y, z in pl[:n_cb]:
            st[0], st[1], st[2] = x, y, z
            si.isValid(st)
        via_py = n_cb / (time.process_time() - c0)
        # an edge check with numpy: one vectorised call per 50-state edge
        c0 = time.process_time()
        for a in range(0, len(P), 50):
            f.clearance(P[a:a + 50])
        vec50 = len(P) / (time.process_time() - c0)
        c0 = time.process_time()
        f.clearance(P)
        bulk = len(P) / (time.process_time() - c0)
        # how much of a 5 s InformedRRT* run is the Python check: count the checks
        count = [0]

        def counted(s, _ok=ok, count=count):
            count[0] += 1
            return _ok(s[0], s[1], s[2])

        ss = setup(w, f, "InformedRRTstar", 0)
        ss.setStateValidityChecker(counted)
        c0 = time.process_time()
        ss.solve(ob.PlannerTerminationCondition(lambda c0=c0: time.process_time() - c0 >= 5.0))
        cpu = time.process_time() - c0
        rows.append({"world": wd["label"], "field_build_cpu_s": build,
                     "scalar_checks_per_s": scalar, "scalar_checks_per_s_via_ompl": via_py,
                     "numpy_50_point_edges_points_per_s": vec50, "numpy_bulk_points_per_s": bulk,
                     "irrt_5s_checks": count[0],
                     "irrt_5s_check_share_pct": 100 * count[0] / scalar / cpu})
        print(rows[-1], flush=True)
    atomic_write_json(args.out / "ompl3d_checks.json",
                      {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                       "commit": commit(), "rows": rows})


# ------------------------------------------------------------------------------ report
def cells(ompl_rows: list[dict], ibso_rows: list[dict], worlds_: list[dict]) -> list[dict]:
    """One row per world, method and time: runs, certified, gap distribution, CPU."""
    ref = {w["label"]: w for w in worlds_}
    groups: dict[tuple, list] = {}
    for r in ompl_rows:
        for simp in (False, True):
            name = SHORT[r["planner"]] + (" + simplify" if simp else "")
            groups.setdefault((r["world"], name, r["time_s"]), []).append((r, simp))
    for r in ibso_rows:
        groups.setdefault((r["world"], "IBSO", None), []).append((r, False))
    out = []
    for (wk, name, t), rs in groups.items():
        L, cpu, n_solved = [], [], 0
        tol_n: dict[float, int] = {}
        for r, _ in rs:
            t_ = float(r.get("node_tol_m", OLD_NODE_TOL_M))
            tol_n[t_] = tol_n.get(t_, 0) + 1
        for r, simp in rs:
            c = r["cpu_s"] + (r.get("simplify_cpu_s", 0.0) if simp else 0.0)
            cpu.append(c)
            if not r["solved"]:
                continue
            n_solved += 1
            if r["simp_certified" if simp else "certified"]:
                L.append(r["simp_length_m" if simp else "length_m"])
        L_ = np.array(L)
        g = 100 * (L_ / ref[wk]["reference_m"] - 1)
        lo = 100 * (L_ / ref[wk]["proven_lower_m"] - 1)
        row = {"world": wk, "combine": ref[wk]["combine"], "method": name, "limit_s": t,
               "runs": len(rs), "solved": n_solved, "certified": len(L),
               "node_tol_m": "/".join(f"{v:g}" for v in sorted(tol_n)) if name != "IBSO" else "-",
               "runs_at_tol": " + ".join(f"{n} @{v:g}" for v, n in sorted(tol_n.items())) + " m",
               "gap_median_pct": float(np.median(g)) if len(L) else None,
               "gap_p95_pct": float(np.percentile(g, 95)) if len(L) else None,
               "gap_worst_pct": float(g.max()) if len(L) else None,
               "gap_best_pct": float(g.min()) if len(L) else None,
               "over_lower_median_pct": float(np.median(lo)) if len(L) else None,
               "cpu_median_s": float(np.median(cpu)), "cpu_worst_s": float(np.max(cpu))}
        if name == "IBSO":
            row["field_cpu_s"] = float(max(r["field_cpu_s"] for r, _ in rs))
        out.append(row)
    order = {w["label"]: i for i, w in enumerate(worlds_)}
    mo = ["IBSO"] + [SHORT[p] + s for p in PLANNERS for s in ("", " + simplify")]
    out.sort(key=lambda r: (order[r["world"]], r["limit_s"] or 0, mo.index(r["method"])))
    return out


def fmt(v, nd=2) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def table(rows: list[dict], cols: list[str], heads: list[str] | None = None) -> str:
    heads = heads or cols
    out = ["| " + " | ".join(heads) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append("| " + " | ".join(fmt(r.get(c)) for c in cols) + " |")
    return "\n".join(out) + "\n"


def runs_at(cell: dict | None) -> str:
    """``"10 @0.35 m"``: a cell's run count and the field node tolerance it ran with."""
    if cell is None:
        return "not run"
    return cell["runs_at_tol"]


def verdicts(cell_rows: list[dict], worlds_: list[dict]) -> list[dict]:
    """Per world: IBSO's median against InformedRRT*'s (raw and simplified) at 5 s; the time
    half (IBSO's median CPU per plan, and with the world's field build) beside it."""
    get = {(r["world"], r["method"], r["limit_s"]): r for r in cell_rows}
    out = []
    for w in worlds_:
        ib = get.get((w["label"], "IBSO", None))
        ir = get.get((w["label"], "InformedRRT*", 5.0))
        irs = get.get((w["label"], "InformedRRT* + simplify", 5.0))
        five = [r for r in cell_rows if r["world"] == w["label"] and r["limit_s"] == 5.0
                and r["gap_median_pct"] is not None]
        best5 = min(five, key=lambda r: r["gap_median_pct"]) if five else None

        def cmp(o, ib=ib):
            if o is None or ib is None:
                return "not run"
            if o["gap_median_pct"] is None or ib["gap_median_pct"] is None:
                return "-"
            return "met" if ib["gap_median_pct"] <= o["gap_median_pct"] else "**not met**"

        row = {"world": w["label"], "combine": w["combine"], "time_2s": "not run",
               "irrt_runs": runs_at(ir), "vs_irrt": cmp(ir), "vs_irrt_simplify": cmp(irs),
               "best5": f"{best5['method']} {fmt(best5['gap_median_pct'])}" if best5 else "not run"}
        if ib is not None:
            cold = ib["cpu_median_s"] + (ib.get("field_cpu_s") or 0.0)
            row.update(ibso_gap=ib["gap_median_pct"], ibso_cpu=ib["cpu_median_s"], ibso_cpu_worst=ib["cpu_worst_s"],
                       field_cpu=ib.get("field_cpu_s"), ibso_cpu_cold=cold,
                       ibso_cert=f"{ib['certified']}/{ib['runs']}",
                       time_2s=("met" if cold <= 2.0 else "**not met**" if ib["cpu_median_s"] > 2.0
                                else "**not met** with the field, met without"))
        if ir is not None:
            row.update(irrt5=ir["gap_median_pct"], irrt_cert=f"{ir['certified']}/{ir['runs']}",
                       irrt5s=irs["gap_median_pct"] if irs else None)
            if ib is not None and ir["gap_median_pct"] is not None and ib["gap_median_pct"] is not None:
                row["margin"] = ir["gap_median_pct"] - ib["gap_median_pct"]
                if irs is not None and irs["gap_median_pct"] is not None:
                    row["margin_s"] = irs["gap_median_pct"] - ib["gap_median_pct"]
        out.append(row)
    return out


def verdict_counts(ver: list[dict]) -> list[dict]:
    """How many worlds meet each half of the target, of how many measured."""
    n = len(ver)
    out = []
    for key, what in (("vs_irrt", "IBSO median <= InformedRRT* 5 s median"),
                      ("vs_irrt_simplify", "IBSO median <= InformedRRT* + simplify 5 s median"),
                      ("time_2s", "IBSO median CPU per plan + field build <= 2 s")):
        vals = [v.get(key, "not run") for v in ver]
        out.append({"criterion": what, "worlds": n, "measured": sum(x != "not run" for x in vals),
                    "met": sum(x == "met" for x in vals), "not_met": sum(x.startswith("**not met") for x in vals),
                    "not_run": sum(x == "not run" for x in vals)})
    m = [v["margin"] for v in ver if "margin" in v]
    ms = [v["margin_s"] for v in ver if "margin_s" in v]
    ibt = [v["ibso_cpu"] for v in ver if "ibso_cpu" in v]
    out.append({"criterion": "smallest margin, InformedRRT* 5 s gap - IBSO gap (points of %)",
                "worlds": n, "measured": len(m), "met": fmt(min(m)) if m else "-", "not_met": "", "not_run": ""})
    out.append({"criterion": "smallest margin, InformedRRT* + simplify 5 s gap - IBSO gap (points of %)",
                "worlds": n, "measured": len(ms), "met": fmt(min(ms)) if ms else "-", "not_met": "", "not_run": ""})
    out.append({"criterion": "IBSO median CPU per plan <= 2 s (field cached)", "worlds": n, "measured": len(ibt),
                "met": sum(t <= 2.0 for t in ibt), "not_met": sum(t > 2.0 for t in ibt), "not_run": n - len(ibt)})
    return out


def coverage(cell_rows: list[dict], worlds_: list[dict]) -> list[dict]:
    """Per world and cell: runs and node tolerance (raw rows; the simplified share them)."""
    get = {(r["world"], r["method"], r["limit_s"]): r for r in cell_rows}
    out = []
    for w in worlds_:
        row = {"world": w["label"], "combine": w["combine"]}
        for pl in PLANNERS:
            for t in TIMES:
                row[f"{SHORT[pl]} {t:g} s"] = runs_at(get.get((w["label"], SHORT[pl], t)))
        ib = get.get((w["label"], "IBSO", None))
        row["IBSO"] = "not run" if ib is None else f"{ib['runs']} seeds"
        out.append(row)
    return out


def group_rows(cell_rows: list[dict], worlds_: list[dict], labels: list[str]) -> list[dict]:
    """Per method and limit over the worlds in ``labels``: median and worst of the per-world
    medians, pooled certified count."""
    out = []
    keys = []
    for r in cell_rows:
        k = (r["method"], r["limit_s"])
        if r["world"] in labels and k not in keys:
            keys.append(k)
    for m, t in keys:
        rs = [r for r in cell_rows if r["world"] in labels and (r["method"], r["limit_s"]) == (m, t)]
        med = [r["gap_median_pct"] for r in rs if r["gap_median_pct"] is not None]
        out.append({"method": m, "limit_s": t, "worlds": len(rs),
                    "certified": f"{sum(r['certified'] for r in rs)}/{sum(r['runs'] for r in rs)}",
                    "median_of_medians": float(np.median(med)) if med else None,
                    "worst_median": float(np.max(med)) if med else None,
                    "worst_run": float(max(r["gap_worst_pct"] for r in rs if r["gap_worst_pct"] is not None))
                    if med else None,
                    "cpu_median_s": float(np.median([r["cpu_median_s"] for r in rs]))})
    return out


def plot(cell_rows: list[dict], panels: list[tuple[str, list[str]]], out: Path) -> None:
    """Gap against CPU time: per panel (world group) and method, the median over the group's
    worlds of the per-world median gap, with a bar from the best to the worst world."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    cols = 2 if len(panels) > 2 else len(panels)
    rows = -(-len(panels) // cols)
    fig = Figure(figsize=(4.8 * cols, 4.2 * rows + 0.6))
    styles = {"IBSO": ("k", "s", "-")}
    colours = dict(zip(PLANNERS, ("tab:blue", "tab:orange", "tab:green", "tab:red")))
    for pl in PLANNERS:
        styles[SHORT[pl]] = (colours[pl], "o", "-")
        styles[SHORT[pl] + " + simplify"] = (colours[pl], "^", ":")
    floor = 0.005
    handles: dict = {}
    for n, (title, labels) in enumerate(panels):
        ax = fig.add_subplot(rows, cols, n + 1)
        for mi, (m, (c, mk, ls)) in enumerate(styles.items()):
            pts = []
            for t in sorted({r["limit_s"] or 0 for r in cell_rows if r["method"] == m}):
                rs = [r for r in cell_rows if r["method"] == m and (r["limit_s"] or 0) == t
                      and r["world"] in labels and r["gap_median_pct"] is not None]
                if len(rs) < len(labels):
                    continue  # a point only where every world of the panel has the cell
                g = np.maximum([r["gap_median_pct"] for r in rs], floor)
                # methods side by side around their time (the bars would hide each other)
                x = float(np.median([r["cpu_median_s"] for r in rs])) * 1.035 ** (mi - 4)
                pts.append((x, float(np.median(g)), float(g.min()), float(g.max())))
            if not pts:
                continue
            x, y, lo, hi = map(np.array, zip(*pts))
            h = ax.errorbar(x, y, yerr=[y - lo, hi - y], color=c, marker=mk, ls=ls,
                            lw=2 if m == "IBSO" else 1, ms=5, capsize=2, label=m)
            handles[m] = h
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(0.2, 30)
        ax.xaxis.set_major_locator(FixedLocator([0.25, 0.5, 1, 2, 5, 10, 20]))
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_xlabel("CPU s per run (IBSO: per plan, field apart)")
        ax.set_ylabel("gap over certified reference (%)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", lw=0.3)
        ax.axvline(2.0, color="grey", lw=0.6, ls="--")
    fig.legend([handles[m] for m in styles if m in handles], [m for m in styles if m in handles],
               loc="lower center", ncol=5, fontsize=7)
    fig.suptitle("median over the worlds of each world's median gap; bars: best to worst world; "
                 f"gaps below {floor} % drawn at {floor} %", fontsize=8)
    fig.tight_layout(rect=(0, 0.1 / rows, 1, 1 - 0.04 / rows))
    atomic_write(out, lambda p: fig.savefig(p, format="png", dpi=100))


def part_report(args, worlds_, short, long_) -> None:
    ompl_rows = read_rows(args.out / "ompl3d_runs.jsonl")
    ibso_rows = read_rows(args.out / "ompl3d_ibso.jsonl")
    cr = cells(ompl_rows, ibso_rows, worlds_)
    ver = verdicts(cr, worlds_)
    max_l = [w["label"] for w in worlds_ if w["combine"] == "max"]
    sum_l = [w["label"] for w in worlds_ if w["combine"] == "sum"]
    first_l = [w["label"] for w in short]
    long_l = [w["label"] for w in long_]
    commits = sorted({r.get("commit", "?") for r in ompl_rows}), sorted({r.get("commit", "?") for r in ibso_rows})
    tol_n: dict = {}
    for r in ompl_rows:
        k = float(r.get("node_tol_m", OLD_NODE_TOL_M))
        tol_n[k] = tol_n.get(k, 0) + 1
    thr = sorted({round(r["threshold_m"] - 10.0, 2) for r in ompl_rows if "threshold_m" in r})
    checks = json.loads((args.out / "ompl3d_checks.json").read_text()) if (args.out / "ompl3d_checks.json").exists() else None
    md = [f"# OMPL against IBSO on the {len(worlds_)} worlds of the set (issue 11.3)\n",
          f"Written {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} by `scripts/bench_ompl3d.py`; "
          f"{platform.machine()}, Python {platform.python_version()}, {os.cpu_count()} cores shared by the team. "
          f"OMPL runs at commit(s) {', '.join(commits[0])}, IBSO at {', '.join(commits[1])}. "
          f"Gaps in % over the set's certified reference; CPU seconds per run "
          f"(IBSO: per plan, without the clearance field, whose build is the `field_cpu` column). "
          f"Motion-check resolution {RESOLUTION_M} m; `+ simplify` = OMPL's `PathSimplifier.simplify` "
          f"(at most {SIMPLIFY_MAX_S} s) on the same run's path. "
          "Field node tolerance of the OMPL runs (it sets the validity threshold `d_s + r/2 + e`): "
          + ", ".join(f"{n} runs at {k:g} m" for k, n in sorted(tol_n.items()))
          + f" (rows recording it: threshold - d_s = {', '.join(f'{v:g}' for v in thr) or '-'} m; the 0.05 m rows "
          "ran before f53b02d, with a threshold 0.3-0.5 m lower (2.5 m or 2 m field), which can only shorten OMPL's paths). "
          "`not run` = the cell was not run (machine time).\n",
          "## Worlds\n",
          table([{**w, "first_12": "yes" if w["label"] in first_l else "no",
                  "in_20s": "yes" if w["label"] in long_l else "no"} for w in worlds_],
                ["label", "combine", "reference_m", "proven_lower_m", "first_12", "in_20s"]),
          "\n## Verdict counts\n",
          "The target: IBSO's median (10 seeds, `ibso plan path3d` defaults) no longer than InformedRRT*'s "
          "median at 5 s (10 runs), on every world; and IBSO at <= 2 s.\n",
          table(verdict_counts(ver), ["criterion", "worlds", "measured", "met", "not_met", "not_run"]),
          "\n## Verdict\n",
          "Per world: median gaps; `IRRT* runs` = runs of the 5 s cell and the node tolerance they ran with; "
          "`margin` = InformedRRT*'s median gap minus IBSO's (points of %); `2 s` = IBSO's median CPU per "
          "plan plus the world's field build (once per world, cached after).\n",
          table(ver, ["world", "combine", "ibso_gap", "ibso_cpu", "ibso_cpu_worst", "field_cpu", "ibso_cpu_cold",
                      "ibso_cert", "irrt_runs", "irrt5", "irrt5s", "irrt_cert", "margin", "margin_s", "best5",
                      "vs_irrt", "vs_irrt_simplify", "time_2s"],
                ["world", "combine", "IBSO gap", "IBSO cpu s", "IBSO cpu worst", "field cpu s",
                 "IBSO cpu + field s", "IBSO cert", "IRRT* runs",
                 "IRRT* 5 s gap", "IRRT*+simpl. 5 s gap", "IRRT* cert", "margin", "margin simpl.",
                 "best at 5 s", "IBSO <= IRRT* 5 s", "IBSO <= IRRT*+simpl. 5 s", "2 s"]),
          "\n## Coverage\n",
          "Runs per world and cell and the field node tolerance they ran with (`+ simplify` rows are the "
          "same runs).\n"]
    cov = coverage(cr, worlds_)
    md += [table(cov, list(cov[0])), "\n## Groups\n",
           "Per method and limit over a group of worlds: the number of worlds the cell was run on, the "
           "pooled certified count, the median and worst of the per-world median gaps, the worst run.\n"]
    cols = ["method", "limit_s", "worlds", "certified", "median_of_medians", "worst_median", "worst_run",
            "cpu_median_s"]
    for title, labels in ((f"{len(max_l)} max worlds", max_l), (f"{len(sum_l)} sum worlds", sum_l),
                          (f"The first {len(first_l)} worlds", first_l),
                          (f"{len(long_l)} worlds with 20 s cells", long_l)):
        md += [f"\n### {title}\n", table(group_rows(cr, worlds_, labels), cols)]
    md += ["\n## Cells\n",
           table(cr, ["world", "method", "limit_s", "runs", "node_tol_m", "solved", "certified", "gap_median_pct",
                      "gap_p95_pct", "gap_worst_pct", "gap_best_pct", "over_lower_median_pct",
                      "cpu_median_s", "cpu_worst_s"])]
    if checks:
        md += ["\n## Validity check\n",
               f"Measured {checks['date']} at {checks['commit']}: the per-state check in Python; "
               "the same through OMPL's `SpaceInformation.isValid` (C++ -> Python); the field's numpy "
               "query on 50-point edges and in bulk; the checks of one 5 s InformedRRT* run and the "
               "share of its CPU time they take (checks / scalar rate / CPU).\n",
               table(checks["rows"], list(checks["rows"][0]))]
    atomic_write_text(args.out / "ompl3d.md", "\n".join(md))
    atomic_write_json(args.out / "ompl3d.json", {"cells": cr, "verdict": ver, "counts": verdict_counts(ver),
                                                "worlds": worlds_, "first": first_l, "long": long_l})
    plot(cr, [(f"{len(max_l)} max worlds", max_l), (f"{len(sum_l)} sum worlds", sum_l),
              (f"the first {len(first_l)} worlds", first_l), (f"{len(long_l)} worlds with 20 s cells", long_l)],
         args.out / "ompl3d_gap_time.png")
    print("wrote", args.out / "ompl3d.md")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=REPO / "results" / "path3d")
    ap.add_argument("--part", choices=("ompl", "ibso", "checks", "report"), required=True)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--runs-long", type=int, default=10, help="runs per 20 s cell (fewer are said in the tables)")
    ap.add_argument("--groups", default="abcd", help="cell groups to run, in this order (see GROUPS)")
    ap.add_argument("--shard", default="0/1", help="k/n: only the worlds whose set index is k mod n")
    ap.add_argument("--max-cpu-min", type=float, default=25.0, help="CPU minutes per call (ompl part)")
    args = ap.parse_args(argv)
    worlds_ = set_worlds()
    short = subset(worlds_)
    long_ = subset(short, N_LONG_PER_RULE)
    sets = {"all": worlds_, "first": short, "long": long_}
    args.out.mkdir(parents=True, exist_ok=True)
    if args.part == "ompl":
        import ompl  # noqa: F401  (fails early: pip install '.[ompl]')

        part_ompl(args, sets)
    elif args.part == "ibso":
        part_ibso(args, worlds_)
    elif args.part == "checks":
        part_checks(args, long_)
    else:
        part_report(args, worlds_, short, long_)
    return 0


if __name__ == "__main__":
    sys.exit(main())
