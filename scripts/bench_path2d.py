"""The paper's Tables 9-10 on the SE-line model, at the paper's iterations and at equal budgets.

Protocols (all on the SE-line model with D = 30 lines, ``planner.paths.path2d``):

* ``paper`` (Tables 9-10): 600 iterations each - IBSO with 50 beetles, step 1, d = 2 (the
  ``paper`` preset), the tuned IBSO with 50 beetles, PSO with 200 particles and learning factors
  c1 = c2 = 2, ABC with 40 bees, and gABC (gbest-guided ABC, Zhu & Kwong 2010) with 40 bees as a
  stand-in for the paper's "improved ABC" [58], which is not in our copy of the paper; on the
  cases ``2d-a`` and ``2d-b``.  The evaluations that costs differ per algorithm (reported).
* ``equal``: every algorithm at one evaluation budget (``--evals``, default 20,000) on 2d-a,
  2d-b and 20 generated worlds (``worlds.generate.generate_circles2d``, seeds 0..19).
* ``ibso+polish``: the tuned IBSO followed by ``planner.paths.path2d.polish`` (SLSQP on the length
  under the clearance constraints, from IBSO's best; its evaluations and time are added).
* ``model``: the tuned IBSO on the first generated worlds under variants of the model: the
  paper's penalty with mu in {0.1, 0.5, 1, 5}, the added depth term, smooth vs uniform starting
  paths - the measurements behind the defaults (paired: same worlds, same seeds).

Every run's path is re-checked independently (``worlds.geometry`` segment clearance and
intersection counts); gaps are to the exact optimum (``planner.paths.exact2d``) and to the best the
encoding reaches (``planner.paths.path2d.encoding_optimum``).  Runs go through ``batchrun`` (one
JSON per run under ``OUT/runs/``, resumable).  Output in ``OUT`` (default ``results/path2d``):
``runs.csv``, ``references.csv``, ``tables.md``, ``summary.json``, ``cases.png``,
``convergence.png``, ``manifest.json``.

    nice .venv/bin/python scripts/bench_path2d.py                       # the committed tables
    .venv/bin/python scripts/bench_path2d.py --quick --out /tmp/p2d     # a smoke test
"""
from __future__ import annotations

import os

# one BLAS thread: the machine is shared, and SLSQP (encoding optimum, polish) is many times
# slower with oversubscribed BLAS threads; must be set before numpy is imported
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import csv
import io
import json
import logging
import platform
import sys
import time
from pathlib import Path

import numpy as np

from batchrun import add_batch_arguments, make_tasks, run_batch
from planner import Termination, minimize
from planner.paths.exact2d import shortest_path_world
from planner.paths.path2d import (DEPTH_WEIGHT_DEFAULT, INIT_DEFAULT, MU_DEFAULT, PENALTY_DEFAULT,
                            SELineProblem, check_path, encoding_optimum, polish)
from kernel.cli import guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write, atomic_write_json, atomic_write_text

log = logging.getLogger("bench_path2d")

REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "results" / "path2d"

#: label -> (registry name, hyper-parameters)
ALGOS = {
    "ibso-paper": ("ibso", {"preset": "paper", "pop_size": 50, "step0": 1.0, "d0": 2.0}),
    "ibso": ("ibso", {"pop_size": 50}),
    "pso": ("pso", {"pop_size": 200, "c1": 2.0, "c2": 2.0}),
    "abc": ("abc", {"pop_size": 40}),
    "gabc": ("gabc", {"pop_size": 40}),
    "ibso+polish": ("ibso", {"pop_size": 50}),
    "ibso+corridors": ("ibso", {}),
}
#: labels run with the corridor stages at their defaults (planner.paths.corridors2d) and the
#: default budget of plan_path2d in the paper protocol (they have no iteration count)
CORRIDORS = {"ibso+corridors"}
#: labels whose best path is refined by planner.paths.path2d.polish (SLSQP) after the run
POLISHED = {"ibso+polish"}
CASES = ("2d-a", "2d-b")
N_GENERATED = 20
GEN_OBSTACLES = 12
PAPER_ITER = 600
#: the cases get this many times --runs-equal runs at the equal budget
CASE_RUNS_FACTOR = 20
HISTORY_POINTS = 40
#: model variants of the ``model`` protocol: label -> SELineProblem keywords
VARIANTS = {
    "depth mu=1 (default)": {"penalty": "depth", "mu": 1.0},
    "depth mu=0.1": {"penalty": "depth", "mu": 0.1},
    "paper penalty mu=1": {"penalty": "paper", "mu": 1.0},
    "paper penalty mu=0.1": {"penalty": "paper", "mu": 0.1},
    "paper penalty mu=0.5": {"penalty": "paper", "mu": 0.5},
    "paper penalty mu=5": {"penalty": "paper", "mu": 5.0},
    "uniform start": {"penalty": "depth", "init": "uniform"},
}
#: the model every run uses unless a variant overrides it (explicit, so that a change of the
#: library defaults re-runs the batch instead of reusing runs made under other settings)
BASE_MODEL = {"mu": MU_DEFAULT, "penalty": PENALTY_DEFAULT, "init": INIT_DEFAULT,
              "depth_weight": DEPTH_WEIGHT_DEFAULT}


# ----------------------------------------------------------------------- worlds
def generator_source() -> str:
    """``"worlds.generate"`` when the worlds package has its generator, else ``"fallback"``."""
    try:
        from worlds.generate import generate_circles2d  # noqa: F401
    except ModuleNotFoundError:
        return "fallback"
    return "worlds.generate"


def _fallback_circles2d(seed: int):
    """Stand-in generator, used only while ``worlds.generate`` is missing: 12 circles with
    radii U(4, 10) m and centres U(15, 85)^2 in a 100 m square, S and E jittered near opposite
    corners, d_s = 1 m, circles that would cover S or E (plus d_s) redrawn; overlaps allowed."""
    from worlds.model import Circle, World2D

    rng = np.random.default_rng(seed)
    S = tuple(float(v) for v in rng.uniform(2, 10, 2))
    E = tuple(float(v) for v in rng.uniform(90, 98, 2))
    circles = []
    while len(circles) < GEN_OBSTACLES:
        (x, y), r = rng.uniform(15, 85, 2), float(rng.uniform(4, 10))
        if min(np.hypot(x - S[0], y - S[1]), np.hypot(x - E[0], y - E[1])) > r + 2.0:
            circles.append(Circle(float(x), float(y), r))
    return World2D(f"fallback-{seed}", (0.0, 0.0), (100.0, 100.0), tuple(circles), S, E, 1.0,
                   generator={"seed": seed, "params": {"fallback": True}})


def world_of(spec: str, source: str | None = None):
    """``"2d-a"`` / ``"2d-b"`` or ``"gen-<seed>"`` -> World2D."""
    if spec.startswith("gen-"):
        if (source or generator_source()) == "fallback":
            return _fallback_circles2d(int(spec[4:]))
        from worlds.generate import generate_circles2d
        return generate_circles2d(GEN_OBSTACLES, int(spec[4:]))
    from worlds.cases import case
    return case(spec)


def references(spec: str, source: str) -> dict:
    """Exact optimum and encoding optimum of one world (D = 30)."""
    w = world_of(spec, source)
    t0 = time.perf_counter()
    ex = shortest_path_world(w)
    t_exact = time.perf_counter() - t0
    t0 = time.perf_counter()
    enc = encoding_optimum(SELineProblem(w, 30), ex)
    t_enc = time.perf_counter() - t0
    se = float(np.hypot(*(np.subtract(w.goal, w.start))))
    return {"world": spec, "source": source if spec.startswith("gen-") else "worlds.cases",
            "n_obstacles": len(w.obstacles), "safe_distance_m": w.safe_distance_m,
            "se_length_m": se, "optimum_m": ex.length_m, "optimum_inside_bounds": ex.inside_bounds,
            "graph_nodes": ex.n_nodes, "encoding_optimum_m": enc.length_m,
            "encoding_feasible": enc.feasible,
            "encoding_gap_percent": 100 * (enc.length_m / ex.length_m - 1),
            "exact_time_s": t_exact, "encoding_time_s": t_enc}


# ---------------------------------------------------------------------- one run
def run_one(seed: int, world: str, algo: str, evals: int | None = None,
            iterations: int | None = None, model: dict = BASE_MODEL,
            source: str | None = None) -> dict:
    """One optimizer run on one world: the batch task (JSON-able record)."""
    w = world_of(world, source)
    problem = SELineProblem(w, 30, **model)
    name, hyper = ALGOS[algo]
    term = Termination(max_evals=evals) if evals else Termination(max_iter=iterations)
    if algo in CORRIDORS:
        from planner.paths.corridors2d import corridor_search
        from planner.paths.path2d import DEFAULT_EVALS
        cs = corridor_search(problem, name, evals or DEFAULT_EVALS, rng=seed, **hyper)
        res = cs.result
    else:
        res = minimize(problem, name, term, rng=seed, **hyper)
    x, polish_evals = res.x, 0
    t_polish = 0.0
    if algo in CORRIDORS:
        x, polish_evals = cs.x, cs.polish_evals
    if algo in POLISHED:
        t0 = time.perf_counter()
        x, polish_evals = polish(problem, x)
        t_polish = time.perf_counter() - t0
    W = problem.decode(x)
    chk = check_path(w, W)
    terms = problem.evaluate_terms(x[None])
    h = res.history
    idx = np.unique(np.linspace(0, len(h) - 1, min(HISTORY_POINTS, len(h))).astype(int))
    return {"length_m": chk["length_m"], "feasible": chk["feasible"],
            "min_clearance_m": chk["min_clearance_m"], "n_intersections": chk["n_intersections"],
            "fitness_paper": float(terms["fitness_paper"][0]), "cost": float(res.f),
            "n_evals": res.n_evals + polish_evals, "n_iter": res.n_iter,
            "polish_evals": polish_evals, "wall_time_s": res.wall_time_s + t_polish,
            "waypoints": W.tolist(),
            "history": {"n_evals": h.n_evals[idx].tolist(), "best": h.best[idx].tolist()}}


# ---------------------------------------------------------------------- tables
def _fmt(v, nd=2):
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "-"
    return f"{v:.{nd}f}"


def _stats(rows, ref):
    L = np.array([r["length_m"] for r in rows])
    feas = np.array([r["feasible"] for r in rows])
    gaps = 100 * (L / np.array([ref[r["world"]]["optimum_m"] for r in rows]) - 1)
    fg = gaps[feas]
    return {"runs": len(rows), "feasible": int(feas.sum()),
            "best_m": float(L[feas].min()) if feas.any() else None,
            "mean_m": float(L[feas].mean()) if feas.any() else None,
            "std_m": float(L[feas].std()) if feas.any() else None,
            "worst_m": float(L[feas].max()) if feas.any() else None,
            "gap_best": float(fg.min()) if fg.size else None,
            "gap_mean": float(fg.mean()) if fg.size else None,
            "gap_median": float(np.median(fg)) if fg.size else None,
            "gap_max": float(fg.max()) if fg.size else None,
            "time_mean_s": float(np.mean([r["wall_time_s"] for r in rows])),
            "evals_mean": float(np.mean([r["n_evals"] for r in rows]))}


def build_tables(records, ref, args) -> tuple[str, dict]:
    out = io.StringIO()
    summary = {"paper": {}, "equal": {}, "equal_generated": {}, "paper_generated": {},
               "model": {}}
    p = lambda s="": print(s, file=out)
    p("# SE-line model: the paper's Tables 9-10 (reconstructed)")
    p()
    p(f"Machine: {platform.processor() or platform.machine()}, {platform.system()}, Python "
      f"{platform.python_version()}; 2 CPU cores shared with other jobs (times are noisy: compare "
      f"them as ratios within a table). Date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
    p()
    p("Gaps are to the exact optimum (tangent graph, circles grown by d_s); collision-free = the "
      "independent worlds.geometry check (no segment closer than d_s). Lengths, gaps and std are "
      "over collision-free runs.")
    by = {}
    for rec in records:
        k = rec["kwargs"]
        by.setdefault((k["protocol"], k["world"], k["algo"], k.get("variant", "")), []).append(
            {**rec["result"], "world": k["world"]})
    # references
    p()
    p("## References per world (D = 30)")
    p()
    p("| world | obstacles | d_s (m) | abs(SE) (m) | exact optimum (m) | inside box | encoding optimum (m) "
      "| encoding gap % | exact time (s) | encoding time (s) |")
    p("|---|---|---|---|---|---|---|---|---|---|")
    for wname, r in ref.items():
        p(f"| {wname} | {r['n_obstacles']} | {_fmt(r['safe_distance_m'])} | {_fmt(r['se_length_m'])} "
          f"| {_fmt(r['optimum_m'], 3)} | {'yes' if r['optimum_inside_bounds'] else 'NO'} "
          f"| {_fmt(r['encoding_optimum_m'], 3)} | {_fmt(r['encoding_gap_percent'], 3)} "
          f"| {_fmt(r['exact_time_s'], 3)} | {_fmt(r['encoding_time_s'], 3)} |")
    enc_gaps = np.array([r["encoding_gap_percent"] for r in ref.values()])
    p()
    p(f"Encoding gap over {len(enc_gaps)} worlds: mean {_fmt(float(enc_gaps.mean()), 3)} %, "
      f"max {_fmt(float(enc_gaps.max()), 3)} %.")
    summary["encoding_gap_percent"] = {"mean": float(enc_gaps.mean()), "max": float(enc_gaps.max())}

    head = ("| algorithm | runs | collision-free | best (m) | mean (m) | std (m) | worst (m) "
            "| best gap % | mean gap % | evals/run | time/run (s) |")
    sep = "|---|---|---|---|---|---|---|---|---|---|---|"

    def row(label, s):
        return (f"| {label} | {s['runs']} | {s['feasible']}/{s['runs']} | {_fmt(s['best_m'])} "
                f"| {_fmt(s['mean_m'])} | {_fmt(s['std_m'])} | {_fmt(s['worst_m'])} "
                f"| {_fmt(s['gap_best'], 3)} | {_fmt(s['gap_mean'], 3)} | {s['evals_mean']:.0f} "
                f"| {_fmt(s['time_mean_s'])} |")

    def case_table(protocol, case, title):
        p()
        p(title)
        p()
        p(head)
        p(sep)
        for algo in ALGOS:
            rows = by.get((protocol, case, algo, ""), [])
            if rows:
                s = _stats(rows, ref)
                summary[protocol][f"{case}/{algo}"] = s
                p(row(algo, s))

    cases = [c for c in CASES if c in ref]
    for i, case in enumerate(cases):
        case_table("paper", case, f"## Table {9 + i}: {case}, {args.paper_iter} iterations "
                                  f"({args.runs_paper} runs)")
    p()
    p(f"## Equal budget: {args.evals} evaluations per run ({args.runs_equal} runs per world)")
    for case in cases:
        case_table("equal", case, f"### {case} ({CASE_RUNS_FACTOR * args.runs_equal} runs)")
    gen = [w for w in ref if w.startswith("gen-")]
    for protocol, title in (("equal", f"{args.evals} evaluations per run"),
                            ("paper", f"paper protocol, {args.paper_iter} iterations")):
        rows_by_algo = {a: [r for w in gen for r in by.get((protocol, w, a, ""), [])]
                        for a in ALGOS}
        if not any(rows_by_algo.values()):
            continue
        p()
        p(f"## {len(gen)} generated worlds ({GEN_OBSTACLES} circles each, seeds 0..{len(gen) - 1}, "
          f"from {args.generator}): {title}")
        p()
        p("| algorithm | runs | collision-free | best gap % | median gap % | mean gap % | worst gap % "
          "| mean gap to encoding optimum % | evals/run | time/run (s) |")
        p("|---|---|---|---|---|---|---|---|---|---|")
        for algo, rows in rows_by_algo.items():
            if not rows:
                continue
            s = _stats(rows, ref)
            enc = [100 * (r["length_m"] / ref[r["world"]]["encoding_optimum_m"] - 1)
                   for r in rows if r["feasible"]]
            s["gap_to_encoding_mean"] = float(np.mean(enc)) if enc else None
            summary[f"{protocol}_generated"][algo] = s
            p(f"| {algo} | {s['runs']} | {s['feasible']}/{s['runs']} | {_fmt(s['gap_best'], 3)} "
              f"| {_fmt(s['gap_median'], 3)} | {_fmt(s['gap_mean'], 3)} | {_fmt(s['gap_max'], 3)} "
              f"| {_fmt(s['gap_to_encoding_mean'], 3)} | {s['evals_mean']:.0f} "
              f"| {_fmt(s['time_mean_s'])} |")
    model_rows = {k[3]: [] for k in by if k[0] == "model"}
    for k, rows in by.items():
        if k[0] == "model":
            model_rows[k[3]] += rows
    if model_rows:
        n_w = len({r["world"] for rows in model_rows.values() for r in rows})
        p()
        p(f"## Model variants: tuned IBSO, {args.evals} evaluations, {n_w} generated worlds x "
          f"{args.runs_model} runs")
        p()
        p("| variant | runs | collision-free | mean gap % | median gap % | worst gap % |")
        p("|---|---|---|---|---|---|")
        for label in VARIANTS:
            rows = model_rows.get(label)
            if not rows:
                continue
            s = _stats(rows, ref)
            summary["model"][label] = s
            p(f"| {label} | {s['runs']} | {s['feasible']}/{s['runs']} | {_fmt(s['gap_mean'], 3)} "
              f"| {_fmt(s['gap_median'], 3)} | {_fmt(s['gap_max'], 3)} |")
    # targets: per case over its runs; on the generated worlds (one run each) the mean gap over
    # the worlds and the share of worlds within 0.25 %
    summary["targets"] = {}
    p()
    p("## Targets: collision-free in every run, mean gap <= 0.5 %, best gap <= 0.25 %, "
      "<= 1 s per run")
    p()
    p("| algorithm | protocol | world(s) | runs | collision-free | mean gap % | best gap % "
      "| time/run (s) | met |")
    p("|---|---|---|---|---|---|---|---|---|")
    for algo in ("ibso", "ibso+polish", *CORRIDORS):
        for protocol in ("equal", "paper"):
            for case in cases:
                tg = summary[protocol].get(f"{case}/{algo}")
                if not tg:
                    continue
                ok = (tg["feasible"] == tg["runs"] and tg["gap_mean"] is not None
                      and tg["gap_mean"] <= 0.5 and tg["gap_best"] <= 0.25
                      and tg["time_mean_s"] <= 1.0)
                summary["targets"][f"{algo}/{protocol}/{case}"] = {**tg, "met": bool(ok)}
                p(f"| {algo} | {protocol} | {case} | {tg['runs']} | {tg['feasible']}/{tg['runs']} "
                  f"| {_fmt(tg['gap_mean'], 3)} | {_fmt(tg['gap_best'], 3)} "
                  f"| {_fmt(tg['time_mean_s'])} | {'yes' if ok else 'no'} |")
            tg = summary[f"{protocol}_generated"].get(algo)
            if tg:
                rows = [r for w in gen for r in by.get((protocol, w, algo, ""), [])]
                gaps = np.array([100 * (r["length_m"] / ref[r["world"]]["optimum_m"] - 1)
                                 for r in rows if r["feasible"]])
                within = int(np.sum(gaps <= 0.25))
                ok = (tg["feasible"] == tg["runs"] and tg["gap_mean"] <= 0.5
                      and tg["time_mean_s"] <= 1.0)
                summary["targets"][f"{algo}/{protocol}/generated"] = {
                    **tg, "worlds_within_0.25": within, "met": bool(ok)}
                p(f"| {algo} | {protocol} | {len(gen)} generated | {tg['runs']} "
                  f"| {tg['feasible']}/{tg['runs']} | {_fmt(tg['gap_mean'], 3)} "
                  f"| {within}/{len(gen)} worlds <= 0.25 | {_fmt(tg['time_mean_s'])} "
                  f"| {'yes' if ok else 'no'} |")
    return out.getvalue(), summary


# ------------------------------------------------------------------------ plots
def _case_axes(ref, height: float):
    """(pyplot, figure, axes, cases) for one panel per case, or None without cases."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cases = [c for c in CASES if c in ref]
    if not cases:
        return None
    fig, axes = plt.subplots(1, len(cases), figsize=(7 * len(cases), height), squeeze=False)
    return plt, fig, axes[0], cases


def _save(plt, fig, path: Path) -> None:
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110))
    plt.close(fig)


def plot_cases(records, ref, path: Path) -> None:
    from planner.paths.plan import WaypointPlan
    from planner.plotting.path2d import plot_plan2d

    panels = _case_axes(ref, 7)
    if panels is None:
        return
    plt, fig, axes, cases = panels
    colors = dict(zip(ALGOS, ["tab:orange", "tab:red", "tab:blue", "tab:brown", "tab:olive",
                              "tab:pink", "tab:green"]))
    for ax, case in zip(axes, cases):
        w = world_of(case)
        ex = shortest_path_world(w)
        plan = WaypointPlan(world=w, waypoints=[w.start, w.goal], length_m=0.0, optimizer="",
                            info={"model": {"n_lines": 30}, "optimum_path": ex.to_dict()})
        plot_plan2d(plan, ax=ax, show_lines=True, show_plan=False)
        for algo in ALGOS:
            rows = [r for r in records if r["kwargs"]["protocol"] == "paper"
                    and r["kwargs"]["world"] == case and r["kwargs"]["algo"] == algo]
            ok = [r["result"] for r in rows if r["result"]["feasible"]]
            if not ok:
                continue
            best = min(ok, key=lambda r: r["length_m"])
            W = np.asarray(best["waypoints"])
            ax.plot(W[:, 0], W[:, 1], "-", color=colors[algo], lw=1.2,
                    label=f"{algo} best {best['length_m']:.2f} m")
        ax.legend(fontsize=7, loc="best")
        ax.set_title(f"{case}: best collision-free path per algorithm (paper protocol)")
    _save(plt, fig, path)


def plot_convergence(records, ref, path: Path) -> None:
    panels = _case_axes(ref, 4.5)
    if panels is None:
        return
    plt, fig, axes, cases = panels
    for ax, case in zip(axes, cases):
        opt = ref[case]["optimum_m"]
        for algo in (a for a in ALGOS if a not in POLISHED):   # polished runs: same history
            rows = [r["result"] for r in records if r["kwargs"]["protocol"] == "equal"
                    and r["kwargs"]["world"] == case and r["kwargs"]["algo"] == algo]
            if not rows:
                continue
            grid = np.linspace(0, rows[0]["n_evals"], 60)
            curves = np.array([np.interp(grid, r["history"]["n_evals"],
                                         np.minimum(r["history"]["best"], 10 * opt))
                               for r in rows])
            ax.plot(grid, 100 * (np.median(curves, axis=0) / opt - 1), label=algo)
        ax.set_yscale("log")
        ax.set_xlabel("evaluations")
        ax.set_ylabel("median best cost over optimum (%)")
        ax.set_title(f"{case}: equal budget")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    _save(plt, fig, path)



# ------------------------------------------------------------------ the map set
MAPSET = REPO / "results" / "path2d" / "maps"
#: label -> (registry name, hyper-parameters, corridor stages: a CorridorSettings.parse spec)
MAPSET_ALGOS = {
    "ibso": ("ibso", {}, "on"),
    "ibso-plain": ("ibso", {}, "off"),
    "ibso-paper": ("ibso", {"preset": "paper", "pop_size": 50, "step0": 1.0, "d0": 2.0}, "off"),
    "pso": ("pso", {"pop_size": 200, "c1": 2.0, "c2": 2.0}, "off"),
    "pso+corridors": ("pso", {"pop_size": 200, "c1": 2.0, "c2": 2.0}, "on"),
    "abc": ("abc", {"pop_size": 40}, "off"),
    "abc+corridors": ("abc", {"pop_size": 40}, "on"),
    "gabc": ("gabc", {"pop_size": 40}, "off"),
    "gabc+corridors": ("gabc", {"pop_size": 40}, "on"),
}
#: stage ablations of the default (held-out split): label -> (spec, evaluations or None for the
#: default budget)
MAPSET_ABLATIONS = {
    "ibso, graph_seeds off": ("graph_seeds=off", None),
    "ibso, lamarck off": ("lamarck=off", None),
    "ibso, niching off": ("niching=off", None),
    "ibso, polish off": ("polish=off", None),
    "ibso, only polish (no graph seeds, lamarck, niching)":
        ("graph_seeds=off,lamarck=off,niching=off", None),
    "no swarm (graph seeds, lamarck, polish only)": ("swarm=off", None),
    "ibso, graph_seeds off, rounds=4": ("graph_seeds=off,rounds=4", None),
    "ibso, graph_seeds off, rounds=4, 20000 evals": ("graph_seeds=off,rounds=4", 20_000),
}
#: candidate settings tried on the tune split (label -> (spec, evaluations))
MAPSET_TUNING = {
    "20000 evals (rounds=2, n_keep=3, n_corridors=6)": ("rounds=2,n_keep=3,n_corridors=6", 20_000),
    "10000 evals": ("rounds=2,n_keep=3,n_corridors=6", 10_000),
    "5000 evals": ("rounds=2,n_keep=3,n_corridors=6", 5_000),
    "5000 evals, rounds=1": ("rounds=1,n_keep=3,n_corridors=6", 5_000),
    "5000 evals, n_keep=1": ("rounds=2,n_keep=1,n_corridors=6", 5_000),
}
_MAPS_CACHE: dict = {}


def _map(name: str):
    if not _MAPS_CACHE:
        from worlds.mapset2d import load_map_set
        _MAPS_CACHE.update({m.name: m for m in load_map_set(MAPSET)})
    return _MAPS_CACHE[name]


def run_map(seed: int, map: str, optimizer: str, hyper: dict, spec: str, evals: int) -> dict:
    """One plan on one map of the set (the map-set batch task; JSON-able record)."""
    from planner.paths.corridors2d import CorridorSettings, corridor_search

    m = _map(map)
    problem = SELineProblem(m.world, 30, **BASE_MODEL)
    settings = CorridorSettings.parse(spec)
    c0, t0 = time.process_time(), time.perf_counter()
    stages = {}
    if settings == CorridorSettings.off():
        res = minimize(problem, optimizer, int(evals), rng=seed, **hyper)
        x, n_evals = res.x, res.n_evals
    else:
        cs = corridor_search(problem, optimizer, int(evals), rng=seed, settings=settings, **hyper)
        x, n_evals, stages = cs.x, cs.result.n_evals + cs.polish_evals, cs.stages
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    chk = check_path(m.world, problem.decode(x))
    return {"length_m": chk["length_m"], "feasible": chk["feasible"],
            "min_clearance_m": chk["min_clearance_m"],
            "gap_percent": 100 * (chk["length_m"] / m.optimum_m - 1),
            "gap_to_encoding_percent": 100 * (chk["length_m"] / m.encoding_optimum_m - 1),
            "n_evals": int(n_evals), "cpu_s": cpu, "wall_s": wall,
            "stages": {k: {kk: vv for kk, vv in v.items() if kk in ("evals", "time_s", "corridors")}
                       for k, v in stages.items()}}


def _gap_stats(rows) -> dict:
    feas = np.array([r["feasible"] for r in rows])
    g = np.array([r["gap_percent"] for r in rows])[feas]
    cpu = np.array([r["cpu_s"] for r in rows])
    out = {"runs": len(rows), "feasible": int(feas.sum()),
           "evals_mean": float(np.mean([r["n_evals"] for r in rows])),
           "cpu_mean_s": float(cpu.mean()), "cpu_p95_s": float(np.percentile(cpu, 95)),
           "cpu_max_s": float(cpu.max()),
           "wall_mean_s": float(np.mean([r["wall_s"] for r in rows]))}
    if g.size:
        ge = np.array([r["gap_to_encoding_percent"] for r in rows])[feas]
        out.update(gap_mean=float(g.mean()), gap_median=float(np.median(g)),
                   gap_to_encoding_mean=float(ge.mean()),
                   gap_p95=float(np.percentile(g, 95)), gap_max=float(g.max()),
                   within_0_5=float(np.mean(g <= 0.5)))
    return out


_GAP_HEAD = ("| {first} | runs | collision-free | mean gap % | median gap % | p95 gap % | worst gap % "
             "| within 0.5 % | mean gap to encoding optimum % | evals/run | CPU s/plan (mean) "
             "| CPU s (p95) | wall s (mean) |")
_GAP_SEP = "|---|---|---|---|---|---|---|---|---|---|---|---|---|"


def _gap_row(label, s) -> str:
    f = lambda k, nd=3: _fmt(s.get(k), nd)
    w = s.get("within_0_5")
    return (f"| {label} | {s['runs']} | {s['feasible']}/{s['runs']} | {f('gap_mean')} "
            f"| {f('gap_median')} | {f('gap_p95')} | {f('gap_max')} "
            f"| {'-' if w is None else f'{100 * w:.0f} %'} | {f('gap_to_encoding_mean')} "
            f"| {s['evals_mean']:.0f} "
            f"| {f('cpu_mean_s', 2)} | {f('cpu_p95_s', 2)} | {f('wall_mean_s', 2)} |")


def mapset_tables(records, maps, args) -> tuple[str, dict]:
    from planner.paths.corridors2d import CorridorSettings

    out = io.StringIO()
    p = lambda s="": print(s, file=out)
    by = {}
    for rec in records:
        k = rec["kwargs"]
        by.setdefault((k["group"], k["label"]), []).append(
            {**rec["result"], "map": k["map"], "family": maps[k["map"]].family,
             "split": maps[k["map"]].split})
    summary = {"defaults": CorridorSettings().to_dict(), "evals": args.evals}
    n_t = sum(m.split == "tune" for m in maps.values())
    p("# SE-line model on the map set (results/path2d/maps)")
    p()
    p(f"Machine: {platform.processor() or platform.machine()}, {platform.system()}, Python "
      f"{platform.python_version()}; 2 CPU cores shared with the other engineers' jobs (load "
      f"average {args.load_average}): CPU time per plan (time.process_time) is the speed "
      f"figure, wall time is noisier. Date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.")
    p()
    p(f"{len(maps)} maps ({n_t} tune, {len(maps) - n_t} held-out test), one run per map and "
      f"configuration ({args.default_seeds} for the default IBSO), each map its own seeds, the "
      "same for every configuration (paired). Gaps are to the exact optimum; collision-free = "
      "the independent worlds.geometry check; gap statistics over the collision-free runs. "
      f"Default corridor settings: {CorridorSettings().to_dict()}.")
    fams = sorted({m.family for m in maps.values()})
    enc = np.array([m.encoding_optimum_m / m.optimum_m * 100 - 100 for m in maps.values()])
    p()
    p(f"The encoding's own optimum (D = 30, SLSQP from the exact path) is {enc.mean():.3f} % above "
      f"the exact optimum on average (median {np.median(enc):.3f} %, worst {enc.max():.3f} %): "
      "the floor of every optimizer's gap in this model.")
    for group, title in (("main", f"All maps, {args.evals} evaluations (equal budget)"),):
        p()
        p(f"## {title}")
        p()
        p(_GAP_HEAD.format(first="algorithm"))
        p(_GAP_SEP)
        summary[group] = {}
        for label in MAPSET_ALGOS:
            rows = by.get((group, label))
            if rows:
                s = summary[group][label] = _gap_stats(rows)
                p(_gap_row(label, s))
        for split in ("tune", "test"):
            p()
            p(f"### {split} split only")
            p()
            p(_GAP_HEAD.format(first="algorithm"))
            p(_GAP_SEP)
            for label in MAPSET_ALGOS:
                rows = [r for r in by.get((group, label), []) if r["split"] == split]
                if rows:
                    s = summary[group][f"{label}/{split}"] = _gap_stats(rows)
                    p(_gap_row(label, s))
        p()
        p("### Per family")
        p()
        p(_GAP_HEAD.format(first="family / algorithm"))
        p(_GAP_SEP)
        for fam in fams:
            for label in MAPSET_ALGOS:
                rows = [r for r in by.get((group, label), []) if r["family"] == fam]
                if rows:
                    s = summary[group][f"{label}/{fam}"] = _gap_stats(rows)
                    p(_gap_row(f"{fam} / {label}", s))
    abl = {label: by[("ablation", label)] for label in MAPSET_ABLATIONS if ("ablation", label) in by}
    if abl:
        p()
        p(f"## Stage ablations of the default IBSO, held-out test split, {args.evals} evaluations")
        p()
        p(_GAP_HEAD.format(first="configuration"))
        p(_GAP_SEP)
        summary["ablation"] = {}
        base = [r for r in by.get(("main", "ibso"), []) if r["split"] == "test"]
        if base:
            p(_gap_row("ibso, all stages (default)", _gap_stats(base)))
        for label, rows in abl.items():
            s = summary["ablation"][label] = _gap_stats(rows)
            p(_gap_row(label, s))
    tun = {label: by[("tune", label)] for label in MAPSET_TUNING if ("tune", label) in by}
    if tun:
        p()
        p("## Tuning: IBSO with the stages, tune split (the defaults were chosen here)")
        p()
        p(_GAP_HEAD.format(first="settings"))
        p(_GAP_SEP)
        summary["tuning"] = {}
        for label, rows in tun.items():
            s = summary["tuning"][label] = _gap_stats(rows)
            p(_gap_row(label, s))
    s = summary.get("main", {}).get("ibso")
    if s:
        summary["targets"] = t = {
            "collision_free": s["feasible"] == s["runs"],
            "gap_mean_le_0.3": s.get("gap_mean", np.inf) <= 0.3,
            "gap_p95_le_1": s.get("gap_p95", np.inf) <= 1.0,
            "gap_max_le_2": s.get("gap_max", np.inf) <= 2.0,
            "cpu_le_0.5_s": s["cpu_mean_s"] <= 0.5}
        p()
        p("## Targets (default IBSO with the stages, all maps)")
        p()
        p("| target | measured | met |")
        p("|---|---|---|")
        p(f"| 100 % collision-free | {s['feasible']}/{s['runs']} | {'yes' if t['collision_free'] else 'no'} |")
        p(f"| mean gap <= 0.3 % | {_fmt(s.get('gap_mean'), 3)} % | {'yes' if t['gap_mean_le_0.3'] else 'no'} |")
        p(f"| p95 gap <= 1 % | {_fmt(s.get('gap_p95'), 3)} % | {'yes' if t['gap_p95_le_1'] else 'no'} |")
        p(f"| worst gap <= 2 % | {_fmt(s.get('gap_max'), 3)} % | {'yes' if t['gap_max_le_2'] else 'no'} |")
        p(f"| <= 0.5 s per plan | CPU mean {_fmt(s['cpu_mean_s'])} s, p95 {_fmt(s['cpu_p95_s'])} s, "
          f"max {_fmt(s['cpu_max_s'])} s; wall mean {_fmt(s['wall_mean_s'])} s "
          f"| {'yes (mean CPU)' if t['cpu_le_0.5_s'] else 'no'} |")
    return out.getvalue(), summary


def main_mapset(args) -> int:
    """``--mapset``: the map-set protocols (main, ablation, tune) into ``OUT/mapset``."""
    from worlds.mapset2d import load_map_set

    out = args.out / "mapset"
    if args.evals is None:
        from planner.paths.path2d import DEFAULT_EVALS
        args.evals = DEFAULT_EVALS
    maps = {m.name: m for m in load_map_set(MAPSET)}
    names = list(maps)
    if args.quick:
        names = names[::44]
        args.evals = 2000
    groups = set(args.groups.split(","))
    specs = []
    for i, name in enumerate(names):
        m = maps[name]
        if "main" in groups:
            for label, (opt, hyper, spec) in MAPSET_ALGOS.items():
                for r in range(args.default_seeds if label == "ibso" else 1):
                    specs.append((f"main_{name}_{label}" + (f"_s{r}" if r else ""), _map_task,
                                  {"group": "main", "label": label, "map": name,
                                   "optimizer": opt, "hyper": hyper, "spec": spec,
                                   "evals": args.evals}, i + 1000 * r))
        if "ablation" in groups and m.split == "test":
            for label, (spec, ev) in MAPSET_ABLATIONS.items():
                specs.append((f"ablation_{name}_{label.replace(' ', '').replace(',', '_')}"
                              .replace("(", "").replace(")", ""), _map_task,
                              {"group": "ablation", "label": label, "map": name,
                               "optimizer": "ibso", "hyper": {}, "spec": spec,
                               "evals": ev or args.evals}, i))
        if ("tune" in groups and m.split == "tune"
                and int(name.rsplit("-", 1)[1]) % args.tune_every == 0):
            for label, (spec, ev) in MAPSET_TUNING.items():
                key = "".join(ch for ch in label.split(" (")[0] if ch.isalnum() or ch in "=_")
                specs.append((f"tune_{name}_{key}", _map_task,
                              {"group": "tune", "label": label, "map": name, "optimizer": "ibso",
                               "hyper": {}, "spec": spec, "evals": ev}, i))
    # the same stream per map: every configuration sees the same seed on a map (paired)
    tasks = make_tasks(specs, seed=args.seed)
    t0 = time.perf_counter()
    records = run_batch(tasks, out / "runs", jobs=args.jobs, scheduler=args.scheduler)
    args.load_average = " / ".join(f"{v:.1f}" for v in os.getloadavg())
    text, summary = mapset_tables(records, maps, args)
    atomic_write_text(out / "tables.md", text)
    atomic_write_json(out / "summary.json", summary)
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["group", "label", "map", "family", "split", "seed", "length_m", "feasible",
                 "min_clearance_m", "gap_percent", "gap_to_encoding_percent", "n_evals", "cpu_s",
                 "wall_s"])
    for rec in records:
        k, r = rec["kwargs"], rec["result"]
        wr.writerow([k["group"], k["label"], k["map"], maps[k["map"]].family,
                     maps[k["map"]].split, rec["seed"], f"{r['length_m']:.6f}", r["feasible"],
                     f"{r['min_clearance_m']:.6f}", f"{r['gap_percent']:.6f}",
                     f"{r['gap_to_encoding_percent']:.6f}", r["n_evals"], f"{r['cpu_s']:.4f}",
                     f"{r['wall_s']:.4f}"])
    atomic_write_text(out / "runs.csv", buf.getvalue())
    write_manifest(out, "scripts/bench_path2d.py --mapset",
                   {k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()},
                   seed=args.seed, extra={"total_seconds": time.perf_counter() - t0,
                                          "algorithms": MAPSET_ALGOS,
                                          "ablations": MAPSET_ABLATIONS, "tuning": MAPSET_TUNING})
    print(text)
    return 0


def _map_task(seed: int, group: str, label: str, **kwargs) -> dict:
    """Batch entry of the map set: ``group``/``label`` name the task, not the run."""
    return run_map(seed, **kwargs)



# ------------------------------------------------------------------------- main
def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    ap.add_argument("--seed", type=int, default=2026, help="root seed of the batch")
    ap.add_argument("--evals", type=int, default=None,
                    help="equal-budget evaluations per run (default 20,000; the map-set "
                         "protocols: planner.paths.path2d.DEFAULT_EVALS)")
    ap.add_argument("--runs-paper", type=int, default=10, help="runs per case, paper protocol")
    ap.add_argument("--runs-equal", type=int, default=1,
                    help="runs per world and algorithm, equal budget (cases get "
                         f"{CASE_RUNS_FACTOR}x as many)")
    ap.add_argument("--runs-paper-generated", type=int, default=1,
                    help="runs per generated world and algorithm, paper protocol")
    ap.add_argument("--runs-model", type=int, default=3, help="runs per world, model variants")
    ap.add_argument("--generated", type=int, default=N_GENERATED, help="generated worlds")
    ap.add_argument("--model-worlds", type=int, default=8, help="generated worlds, model variants")
    ap.add_argument("--quick", action="store_true", help="a smoke test: tiny budgets")
    ap.add_argument("--mapset", action="store_true",
                    help="the map-set protocols (results/path2d/maps) into OUT/mapset")
    ap.add_argument("--default-seeds", type=int, default=3,
                    help="runs (seeds) per map of the default IBSO in the map-set main group")
    ap.add_argument("--tune-every", type=int, default=2,
                    help="tuning runs on every n-th map of the tune split (default 2)")
    ap.add_argument("--groups", default="main,ablation,tune",
                    help="map-set groups to run: main, ablation, tune (comma-separated)")
    ap.add_argument("--quiet", action="store_true")
    add_batch_arguments(ap)
    return ap


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.quiet)
    if args.mapset:
        return main_mapset(args)
    if args.evals is None:
        args.evals = 20_000
    if args.quick:
        args.evals, args.runs_paper, args.generated, args.model_worlds = 2000, 2, 2, 1
        args.runs_model = 1
    if args.evals < 1 or args.runs_paper < 0 or args.generated < 0:
        raise InputError("--evals must be >= 1, --runs-paper and --generated >= 0")
    out = args.out
    worlds = list(CASES) + [f"gen-{i}" for i in range(args.generated)]
    paper_iter = args.paper_iter = 20 if args.quick else PAPER_ITER
    source = args.generator = generator_source()
    if args.generated:
        log.info("bench_path2d: generated worlds from %s", source)
    specs = []
    for w in worlds:
        n_eq = args.runs_equal * (CASE_RUNS_FACTOR if w in CASES else 1)
        src = {} if w in CASES else {"source": source}
        for algo in ALGOS:
            for r in range(args.runs_paper if w in CASES else args.runs_paper_generated):
                specs.append((f"paper_{w}_{algo}_{r}", _task,
                              {"protocol": "paper", "world": w, "algo": algo,
                               "iterations": paper_iter, "model": BASE_MODEL, **src}, r))
            for r in range(n_eq):
                specs.append((f"equal_{w}_{algo}_{r}", _task,
                              {"protocol": "equal", "world": w, "algo": algo,
                               "evals": args.evals, "model": BASE_MODEL, **src}, 100 + r))
    for i in range(min(args.model_worlds, args.generated)):
        for vi, (label, model) in enumerate(VARIANTS.items()):
            for r in range(args.runs_model):
                specs.append((f"model_gen-{i}_v{vi}_{r}", _task,
                              {"protocol": "model", "world": f"gen-{i}", "algo": "ibso",
                               "variant": label, "model": {**BASE_MODEL, **model},
                               "evals": args.evals,
                               "source": source}, 200 + r))
    tasks = make_tasks(specs, seed=args.seed)
    t0 = time.perf_counter()
    ref_path = out / "references.json"
    ref = {}
    if ref_path.is_file():
        ref = {r["world"]: r for r in json.loads(ref_path.read_text())}
    for w in worlds:
        want = "worlds.cases" if w in CASES else source
        if w not in ref or ref[w].get("source", "worlds.cases") != want:
            ref[w] = references(w, source)
            log.info("bench_path2d: %s optimum %.3f m, encoding optimum %.3f m", w,
                     ref[w]["optimum_m"], ref[w]["encoding_optimum_m"])
    atomic_write_json(ref_path, list(ref.values()))
    records = run_batch(tasks, out / "runs", jobs=args.jobs, scheduler=args.scheduler)
    text, summary = build_tables(records, ref, args)
    atomic_write_text(out / "tables.md", text)
    atomic_write_json(out / "summary.json", summary)
    _write_csv(out / "runs.csv", records, ref)
    _write_ref_csv(out / "references.csv", ref)
    plot_cases(records, ref, out / "cases.png")
    plot_convergence(records, ref, out / "convergence.png")
    write_manifest(out, "scripts/bench_path2d.py", {k: (str(v) if isinstance(v, Path) else v)
                                                     for k, v in vars(args).items()},
                   seed=args.seed, extra={"total_seconds": time.perf_counter() - t0,
                                          "algorithms": ALGOS})
    print(text)
    return 0


def _task(seed: int, protocol: str, variant: str = "", **kwargs) -> dict:
    """Batch entry: the labels ``protocol``/``variant`` are part of the task, not of the run."""
    return run_one(seed, **kwargs)


def _write_csv(path: Path, records, ref) -> None:
    buf = io.StringIO()
    wr = csv.writer(buf)
    wr.writerow(["protocol", "variant", "world", "algorithm", "seed", "length_m", "feasible",
                 "min_clearance_m", "n_intersections", "fitness_paper", "gap_percent",
                 "gap_to_encoding_percent", "n_evals", "n_iter", "wall_time_s"])
    for rec in records:
        k, r = rec["kwargs"], rec["result"]
        rf = ref[k["world"]]
        wr.writerow([k["protocol"], k.get("variant", ""), k["world"], k["algo"], rec["seed"],
                     f"{r['length_m']:.6f}", r["feasible"], f"{r['min_clearance_m']:.6f}",
                     r["n_intersections"], f"{r['fitness_paper']:.6f}",
                     f"{100 * (r['length_m'] / rf['optimum_m'] - 1):.6f}",
                     f"{100 * (r['length_m'] / rf['encoding_optimum_m'] - 1):.6f}",
                     r["n_evals"], r["n_iter"], f"{r['wall_time_s']:.4f}"])
    atomic_write_text(path, buf.getvalue())


def _write_ref_csv(path: Path, ref) -> None:
    buf = io.StringIO()
    keys = list(dict.fromkeys(k for r in ref.values() for k in r))
    wr = csv.DictWriter(buf, fieldnames=keys)
    wr.writeheader()
    for r in ref.values():
        wr.writerow(r)
    atomic_write_text(path, buf.getvalue())


if __name__ == "__main__":
    sys.exit(main())
