"""3D path benchmarks -> results/path3d/ (CSV + markdown + PNG).

Sections (``--sections``, default all, run in this order):

* ``a``   the paper's protocol: IBSO vs PSO vs ACO_R on case1 and case2, 20 runs of 50
          iterations each (population = each optimizer's default; evaluations reported beside);
* ``b``   equal evaluation budgets for every registry optimizer (default budget);
* ``ref`` reference optimum per case (:mod:`planner.paths.reference3d`), cached in reference.json;
          the band starts from the grid route and from the best routes of sections a and b;
* ``d``   generated worlds (fixed seeds);
* ``e``   scaling: plan time, evaluations to feasibility and success against peaks, threats and
          control points;
* ``f``   larger budgets (10 000 and 20 000 evaluations) for IBSO and PSO on both cases.

The OMPL comparison (once section ``c`` here) is ``scripts/bench_ompl3d.py``.

Every plan run is one task of ``scripts/batchrun.py`` (one JSON per run under ``runs/``, so an
interrupted benchmark resumes).  Run niced; ``--runs``/``--worlds`` shrink the protocol when CPU
is scarce (the README says what was run).

    nice .venv/bin/python scripts/bench_path3d.py --out results/path3d
"""
from __future__ import annotations

import argparse
import json
import logging
import platform
import sys
import time
from pathlib import Path

import numpy as np

from batchrun import add_batch_arguments, make_tasks, run_batch

from kernel.cli import setup_logging
from kernel.files import atomic_write, atomic_write_json, atomic_write_text

log = logging.getLogger("bench_path3d")

PAPER_OPTIMIZERS = ("ibso", "pso", "aco-r")
PRECISE = {"reference_m", "relaxed_lower_m", "bracket_m"}   # columns printed with 2 decimals


# ------------------------------------------------------------------------------- worlds
def make_world(spec: dict):
    """``{"case": name}`` or ``{"gen": {"n_peaks", "n_threats", "seed"}}`` -> World3D."""
    import worlds

    if "case" in spec:
        return worlds.case(spec["case"])
    g = spec["gen"]
    from worlds.generate import generate_peaks3d

    return generate_peaks3d(g["n_peaks"], g["n_threats"], rng=g["seed"])


def world_label(spec: dict) -> str:
    if "case" in spec:
        return spec["case"]
    g = spec["gen"]
    return f"gen-p{g['n_peaks']}-t{g['n_threats']}-s{g['seed']}"


# --------------------------------------------------------------------------------- tasks
def run_plan(seed: int, world: dict, optimizer: str, evals: int | None = None,
             max_iter: int | None = None, n_ctrl: int | None = None,
             hyper: dict | None = None) -> dict:
    """One plan; returns a JSON-able record (route included for the reference and plots)."""
    from planner import Termination
    from planner.paths.path3d import plan_curve, plan_path

    w = make_world(world)
    budget = Termination(max_iter=max_iter) if max_iter else evals
    plan = plan_path(w, optimizer, evals=budget, rng=seed, n_ctrl=n_ctrl, **(hyper or {}))
    d = plan.to_dict()
    route = plan_curve(d, np.linspace(0.0, 1.0, 201))
    return {"world": world_label(world), "optimizer": optimizer, "seed": seed,
            "n_ctrl": plan.extra["n_ctrl"], "length_m": plan.length_m, "feasible": plan.feasible,
            "min_clearance_m": plan.min_clearance_m, "wall_time_s": plan.wall_time_s,
            "n_evals": plan.n_evals, "n_iter": plan.extra["n_iter"],
            "evals_to_best": plan.extra["evals_to_best"],
            "iter_to_best": plan.extra["iter_to_best"],
            "evals_to_feasible": plan.extra["evals_to_feasible"],
            "history": d["history"], "route": np.round(route, 3).tolist(),
            "control_points": d["control_points"]}


# ------------------------------------------------------------------------------ tables
def _fmt(v, nd=1):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{v:.{nd}f}" if isinstance(v, (float, np.floating)) else str(v)


def summarize(records: list[dict], keys: tuple[str, ...], ref: dict | None = None) -> list[dict]:
    """One row per group: best/median/mean/std of feasible lengths, feasible runs, times."""
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        groups.setdefault(tuple(r[k] for k in keys), []).append(r)
    rows = []
    for g, rs in groups.items():
        L = np.array([r["length_m"] for r in rs if r["feasible"] and r["length_m"] is not None])
        row = dict(zip(keys, g))
        row["runs"] = len(rs)
        if any("solved" in r for r in rs):
            row["solved"] = int(sum(bool(r.get("solved")) for r in rs))
        row.update(feasible=int(sum(bool(r["feasible"]) for r in rs)),
                   best_m=float(L.min()) if L.size else None,
                   median_m=float(np.median(L)) if L.size else None,
                   mean_m=float(L.mean()) if L.size else None,
                   std_m=float(L.std(ddof=1)) if L.size > 1 else None,
                   time_s=float(np.median([r["wall_time_s"] for r in rs])))
        for k in ("n_evals", "evals_to_best", "iter_to_best", "evals_to_feasible"):
            vals = [r[k] for r in rs if r.get(k) is not None]
            if vals:
                row[f"{k}_median"] = float(np.median(vals))
        if ref and row.get("world") in ref and row["median_m"] is not None:
            row["gap_median_pct"] = 100 * (row["median_m"] / ref[row["world"]]["length_m"] - 1)
            row["gap_best_pct"] = 100 * (row["best_m"] / ref[row["world"]]["length_m"] - 1)
        rows.append(row)
    return rows


def write_table(rows: list[dict], out: Path, name: str, title: str, note: str = "") -> str:
    import csv
    import io

    cols = list(dict.fromkeys(k for r in rows for k in r))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in cols})
    atomic_write_text(out / f"{name}.csv", buf.getvalue())
    md = [f"### {title}", "", note, ""] if note else [f"### {title}", ""]
    md.append("| " + " | ".join(cols) + " |")
    md.append("|" + "---|" * len(cols))
    for r in rows:
        md.append("| " + " | ".join(_fmt(r.get(k), 2 if k.startswith("gap") or k in PRECISE else 1)
                                    for k in cols)
                  + " |")
    text = "\n".join(md) + "\n"
    atomic_write_text(out / f"{name}.md", text)
    return text


def save_fig(fig, path: Path) -> None:
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110))


# ----------------------------------------------------------------------------- sections
def section_tasks(args) -> dict[str, list]:
    """(key, func, kwargs, stream) specs per section."""
    cases = [{"case": c} for c in ("case1", "case2")]
    specs: dict[str, list] = {"a": [], "b": [], "d": [], "e": [], "f": []}
    for c in cases:
        for opt in PAPER_OPTIMIZERS:
            for r in range(args.runs):
                specs["a"].append((f"a-{c['case']}-{opt}-r{r}", run_plan,
                                   {"world": c, "optimizer": opt, "max_iter": 50}, r))
        from planner.optimizers.registry import names

        for opt in names():
            for r in range(args.runs_b):
                specs["b"].append((f"b-{c['case']}-{opt}-r{r}", run_plan,
                                   {"world": c, "optimizer": opt, "evals": args.evals}, 100 + r))
        for opt in ("ibso", "pso"):
            for ev in (10_000, 20_000):
                for r in range(args.runs_f):
                    specs["f"].append((f"f-{c['case']}-{opt}-{ev}-r{r}", run_plan,
                                       {"world": c, "optimizer": opt, "evals": ev}, 600 + r))
    for s in range(args.worlds):
        wspec = {"gen": {"n_peaks": 10, "n_threats": 4, "seed": 1000 + s}}
        specs["d"].append((f"d-{world_label(wspec)}-ibso", run_plan,
                           {"world": wspec, "optimizer": "ibso", "evals": args.evals}, 300 + s))
    for r in range(args.runs_e):
        for n_p in (6, 12, 24, 48):
            wspec = {"gen": {"n_peaks": n_p, "n_threats": 4, "seed": 2000 + r}}
            specs["e"].append((f"e-peaks-{world_label(wspec)}", run_plan,
                               {"world": wspec, "optimizer": "ibso", "evals": args.evals}, 400 + r))
        for n_t in (0, 8, 16):
            wspec = {"gen": {"n_peaks": 12, "n_threats": n_t, "seed": 2000 + r}}
            specs["e"].append((f"e-threats-{world_label(wspec)}", run_plan,
                               {"world": wspec, "optimizer": "ibso", "evals": args.evals}, 400 + r))
        for case in ("case2", "case1"):
            for n_c in (3, 4, 6, 8):
                for opt in ("ibso", "pso"):
                    specs["e"].append((f"e-ctrl-{case}-n{n_c}-{opt}-r{r}", run_plan,
                                       {"world": {"case": case}, "optimizer": opt,
                                        "evals": args.evals, "n_ctrl": n_c}, 500 + r))
    return specs


def report_a(recs, out, ref):
    rows = summarize(recs, ("world", "optimizer"), ref)
    text = write_table(rows, out, "paper_protocol", "(a) Paper protocol: 50 iterations per run",
                       "Lengths of certified-feasible runs (m); evaluations differ per optimizer "
                       "(shown), gaps against the reference optimum.")
    from planner.plotting.convergence import plot_convergence
    from planner.plotting.path3d import plot_length_boxes

    for case in ("case1", "case2"):
        curves = {o: [(np.array(r["history"]["n_evals"]),
                       np.array([np.inf if v is None else v for v in r["history"]["best"]]))
                      for r in recs if r["world"] == case and r["optimizer"] == o]
                  for o in PAPER_OPTIMIZERS}
        save_fig(plot_convergence(curves, title=f"{case}: best cost, 50 iterations"),
                 out / f"convergence_{case}.png")
        finals = {o: [r["length_m"] for r in recs if r["world"] == case and r["optimizer"] == o
                      and r["feasible"]] for o in PAPER_OPTIMIZERS}
        save_fig(plot_length_boxes(finals, f"{case}: feasible path lengths (paper protocol)"),
                 out / f"boxes_{case}.png")
    return text


def report_routes(recs, out, ref):
    """Top-down figure per case: the best route of each optimizer and the reference."""
    import worlds
    from planner.plotting.path3d import plot_routes_top

    for case in ("case1", "case2"):
        routes = {}
        for opt in PAPER_OPTIMIZERS:
            rs = [r for r in recs if r["world"] == case and r["optimizer"] == opt and r["feasible"]]
            if rs:
                b = min(rs, key=lambda r: r["length_m"])
                routes[f"{opt} best {b['length_m']:.1f} m"] = np.asarray(b["route"])
        if ref and case in ref:
            routes[f"reference {ref[case]['length_m']:.1f} m"] = np.asarray(ref[case]["points"])
        save_fig(plot_routes_top(worlds.case(case), routes), out / f"routes_{case}.png")


def compute_reference(recs: list[dict], out: Path, force: bool) -> dict:
    import worlds
    from planner.paths.reference3d import reference_length

    path = out / "reference.json"
    cache = json.loads(path.read_text()) if path.exists() else {}
    for case in ("case1", "case2"):
        if case in cache and not force:
            continue
        feas = sorted((r for r in recs if r["world"] == case and r["feasible"]),
                      key=lambda r: r["length_m"])
        extra = [np.asarray(r["route"]) for r in feas[:2]]
        t0 = time.perf_counter()
        ref = reference_length(worlds.case(case), extra_routes=extra)
        cache[case] = {**ref.to_dict(), "time_s": time.perf_counter() - t0,
                       "extra_routes": [f"{r['optimizer']} seed {r['seed']} ({r['length_m']:.2f} m)"
                                        for r in feas[:2]]}
        atomic_write_json(path, cache)
        log.info("reference %s: %.2f m in [%.2f, %.2f]", case, ref.length_m, ref.lower_m,
                 ref.length_m)
    return cache


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/path3d"))
    p.add_argument("--sections", default="a,b,ref,d,e,f")
    p.add_argument("--runs", type=int, default=20, help="runs per optimizer in (a)")
    p.add_argument("--runs-b", type=int, default=3, help="runs per optimizer in (b)")
    p.add_argument("--worlds", type=int, default=20, help="generated worlds in (d)")
    p.add_argument("--runs-e", type=int, default=3, help="seeds per point in (e)")
    p.add_argument("--runs-f", type=int, default=3, help="runs per budget in (f)")
    p.add_argument("--evals", type=int, default=None, help="budget of (b), (d), (e)")
    p.add_argument("--force-reference", action="store_true")
    p.add_argument("--seed", type=int, default=2026, help="root seed of all runs")
    p.add_argument("--quiet", action="store_true")
    add_batch_arguments(p)
    args = p.parse_args(argv)
    setup_logging(args.quiet)
    from planner.paths.path3d import DEFAULT_EVALS

    args.evals = args.evals or DEFAULT_EVALS
    out = args.out
    out.mkdir(parents=True, exist_ok=True)
    sections = args.sections.split(",")
    specs = section_tasks(args)
    tasks = make_tasks([s for k in "abdef" for s in specs[k]], seed=args.seed)
    by_sec = {k: [t for t in tasks if t.key.startswith(f"{k}-")] for k in "abdef"}
    results: dict[str, list] = {}
    md = [f"## 3D path benchmarks\n\nMachine: {platform.processor() or platform.machine()}, "
          f"Python {platform.python_version()}, 2 shared cores; "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.\n"]
    ref = json.loads((out / "reference.json").read_text()) if (out / "reference.json").exists() else {}
    for sec in sections:
        if sec == "ref":
            ref = compute_reference(results.get("a", []) + results.get("b", []), out,
                                    args.force_reference)
            rows = [{"world": k, "reference_m": v["length_m"], "relaxed_lower_m": v["lower_m"],
                     "bracket_m": v["bracket_width_m"], "start": v.get("start", ""),
                     "time_s": v.get("time_s")} for k, v in ref.items()]
            md.append(write_table(rows, out, "reference", "Reference optimum"))
            continue
        t0 = time.perf_counter()
        if sec in ("d", "e"):
            try:
                import worlds.generate  # noqa: F401
            except ImportError:
                md.append(f"### ({sec})\n\nworlds.generate is not available: section skipped.\n")
                continue
        recs = [r["result"] for r in run_batch(by_sec[sec], out / "runs", jobs=args.jobs,
                                                 scheduler=args.scheduler)]
        results[sec] = recs
        log.info("section %s: %d runs in %.0f s", sec, len(recs), time.perf_counter() - t0)
    # tables (after all runs so that gaps use the reference)
    for sec in sections:
        recs = results.get(sec)
        if not recs:
            continue
        if sec == "a":
            md.append(report_a(recs, out, ref))
            report_routes(recs, out, ref)
        elif sec == "b":
            md.append(write_table(summarize(recs, ("world", "optimizer"), ref), out,
                                  "equal_budget", f"(b) Equal budgets: {args.evals} evaluations"))
        elif sec == "d":
            rows = summarize(recs, ("optimizer",))
            per = [{"world": r["world"], "length_m": r["length_m"], "feasible": r["feasible"],
                    "min_clearance_m": r["min_clearance_m"], "time_s": r["wall_time_s"]}
                   for r in recs]
            write_table(per, out, "generated_runs", "(d) per world")
            md.append(write_table(rows, out, "generated", f"(d) {len(recs)} generated worlds "
                                  "(10 peaks, 4 threats), IBSO, default budget"))
        elif sec == "f":
            for r in recs:
                r["budget"] = r["n_evals"]
            rows = summarize(recs, ("world", "optimizer", "budget", "n_ctrl"), ref)
            md.append(write_table(rows, out, "budgets", "(f) Larger budgets (IBSO and PSO)"))
        elif sec == "e":
            for r in recs:
                parts = r["world"].split("-")
                r["peaks"] = int(parts[1][1:]) if r["world"].startswith("gen") else "case2"
                r["threats"] = int(parts[2][1:]) if r["world"].startswith("gen") else "case2"
            gen = [r for r in recs if r["world"].startswith("gen")]
            ctrl = [r for r in recs if not r["world"].startswith("gen")]
            md.append(write_table(summarize(gen, ("peaks", "threats")), out, "scaling_worlds",
                                  "(e) Scaling with peaks and threats (IBSO, default budget)"))
            md.append(write_table(summarize(ctrl, ("world", "n_ctrl", "optimizer"), ref), out,
                                  "scaling_ctrl", "(e) Interior control points"))
    atomic_write_text(out / f"summary_{'_'.join(sections)}.md", "\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
