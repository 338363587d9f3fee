"""Mission benchmark: plan and fly generated missions, lengths against the straight-line bound.

Every mission is generated (:func:`planner.missions.generate_mission`, targets 15-80 m above the
terrain, at least 30 m apart) on a built-in or a generated world, planned by
:func:`planner.missions.plan_mission` at the default budgets and flown by the point mass
(:func:`sim.mission.verify_mission`).  Recorded per mission: plan wall and CPU time, total and
longest length, the straight-line MTSP bound (the same solver and budget over straight-line
distances: no leg is shorter than its chord, so it bounds the min-sum mission from below up to
the heuristic solver's own gap; for min-max it bounds the longest route), legs planned, whether
every leg of the final tour was straight in the cost phase (terrain did not bind), the
verification verdict and the flown separation.

The *target* set is the issue's: 20 targets, 3 vehicles on case2, planned with ``--jobs 2``,
flown with the point mass and the quadrotor.

    nice -n 10 .venv/bin/python scripts/bench_missions.py --out results/missions [--only grid|target]

One JSON record per mission under ``OUT/runs/`` (resumable; not committed), ``missions.csv``
and ``summary.md`` (the tables of docs/missions.md).
"""
from __future__ import annotations

import argparse
import csv
import logging
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

from batchrun import make_tasks, run_batch  # noqa: E402

from kernel.files import atomic_write_text  # noqa: E402

log = logging.getLogger("bench_missions")

#: generated worlds: (name, n_peaks, n_threats, generator parameters, seed)
GENERATED = {"gen-rough": (10, 3, {}, 11),
             "gen-low": (6, 0, {"height_m": (40.0, 120.0), "sigma_m": (40.0, 80.0)}, 12)}
GRID = [(5, 1), (10, 2), (20, 3)]
LARGE = [(50, 5)]
LARGE_WORLDS = ("case2", "gen-rough")
WORLDS = ("case1", "case2", "gen-rough", "gen-low")
#: what fitted in the time on the shared machine (2026-12-15): the full grid's keys and seeds,
#: a subset run (``--only fitted``)
FITTED = ["grid_case1_5_1_minsum", "grid_case1_5_1_minmax", "grid_case1_10_2_minsum",
          "grid_case1_10_2_minmax", "grid_case1_20_3_minsum", "grid_case1_20_3_minmax",
          "grid_case2_10_2_minmax", "grid_gen-rough_10_2_minsum", "grid_gen-rough_10_2_minmax",
          "grid_gen-low_10_2_minsum", "grid_gen-low_10_2_minmax", "grid_gen-rough_20_3_minsum",
          "grid_gen-low_20_3_minsum", "grid_gen-low_5_1_minsum", "grid_case2_50_5_minsum"]


def make_world(name: str):
    import worlds
    from worlds.generate import generate_peaks3d

    if name in GENERATED:
        n_peaks, n_threats, params, seed = GENERATED[name]
        w = generate_peaks3d(n_peaks, n_threats, rng=seed, **params)
        import dataclasses

        return dataclasses.replace(w, name=name)
    return worlds.case(name)


def _cpu() -> float:
    """CPU seconds of this process and its finished children (the leg workers)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def run_mission(seed: int, world: str, targets: int, vehicles: int, objective: str,
                jobs: int = 1, followers: tuple = ("pointmass",), altitude=None) -> dict:
    from planner.missions import generate_mission, plan_mission
    from planner.missions.plan import check_mission_plan
    from sim.mission import verify_mission

    w = make_world(world)
    extra = {} if altitude is None else {"altitude_m": tuple(altitude)}
    mission = generate_mission(w, targets, vehicles, rng=seed, objective=objective,
                               name=f"{world}-{targets}-{vehicles}-{objective}", **extra)
    cpu0, t0 = _cpu(), time.perf_counter()
    plan = plan_mission(mission, seed=seed, jobs=jobs)
    plan_wall, plan_cpu = time.perf_counter() - t0, _cpu() - cpu0
    d = plan.to_dict()
    checked = check_mission_plan(d)
    route_edges = [(min(a, b), max(a, b)) for r in plan.routes
                   for a, b in zip([0] + [t + 1 for t in r], [t + 1 for t in r] + [0])]
    straight = [plan.planned[e] and abs(plan.cost_matrix_m[e] - np.linalg.norm(
        mission.points()[e[0]] - mission.points()[e[1]])) < 1e-6 for e in route_edges]
    rec = {"world": world, "targets": targets, "vehicles": vehicles, "objective": objective,
           "jobs": jobs, "plan_wall_s": plan_wall, "plan_cpu_s": plan_cpu,
           "feasible": d["feasible"], "total_length_m": d["total_length_m"],
           "longest_m": d["longest_m"], "lower_bound_total_m": d["lower_bound_total_m"],
           "lower_bound_longest_m": d["lower_bound_longest_m"],
           "tour_cost_total_m": d["tour_cost_total_m"],
           "tour_cost_longest_m": d["tour_cost_longest_m"],
           "legs_total": d["legs_total"], "legs_planned": d["legs_planned"],
           "lazy_passes": d["lazy_passes"], "route_legs_straight": int(sum(straight)),
           "route_legs": len(straight), "makespan_s": d["deconfliction"]["makespan_s"],
           "planned_separation_m": d["deconfliction"]["min_separation_planned_m"]}
    for f in followers:
        t1 = time.perf_counter()
        report, _, _ = verify_mission(checked, f)
        rec[f"verified_{f}"] = bool(report["passed"])
        rec[f"reason_{f}"] = report["reason"]
        rec[f"min_separation_{f}_m"] = report["min_separation_m"]
        rec[f"reached_{f}"] = report["n_reached"]
        rec[f"verify_wall_s_{f}"] = time.perf_counter() - t1
        rec[f"pass_speed_min_{f}_mps"] = report.get("target_pass_speed_min_mps")
        rec[f"pass_speed_median_{f}_mps"] = report.get("target_pass_speed_median_mps")
    return rec


def specs(only: str | None):
    out = []
    if only in (None, "grid", "fitted"):  # the small missions of every world first, the 50-target last
        cells = [(w, k, m) for w in WORLDS for (k, m) in GRID]
        cells += [(w, k, m) for w in LARGE_WORLDS for (k, m) in LARGE]
        for world, k, m in cells:
            for obj in ("minsum", "minmax"):
                out.append((f"grid_{world}_{k}_{m}_{obj}", run_mission,
                            dict(world=world, targets=k, vehicles=m, objective=obj)))
    if only in (None, "open"):  # targets 150-250 m above low hills: straight legs clear
        for i, (k, m) in enumerate([(10, 2), (20, 3)]):
            out.append((f"open_gen-low_{k}_{m}_minsum", run_mission,
                        dict(world="gen-low", targets=k, vehicles=m, objective="minsum",
                             altitude=[150.0, 250.0]), 200 + i))
    if only in (None, "target"):
        for r in range(3):
            out.append((f"target_case2_20_3_minsum_{r}", run_mission,
                        dict(world="case2", targets=20, vehicles=3, objective="minsum", jobs=2,
                             followers=["pointmass", "quadrotor"]), 100 + r))
    return out


def _q(values, q):
    v = np.asarray([x for x in values if x is not None], float)
    return float(np.quantile(v, q)) if v.size else float("nan")


def _dist(values) -> str:
    return f"{_q(values, 0.5):.1f} / {_q(values, 0.95):.1f} / {max(values):.1f}"


def _m(value) -> str:
    """A distance, or '-' for one vehicle (no pair to separate: inf, stored as null)."""
    return "-" if value is None else f"{value:.2f}"


def summarize(records: list[dict], out: Path) -> None:
    rows = [r["result"] | {"key": r["key"], "seed": r["seed"]} for r in records]
    fields = sorted({k for r in rows for k in r})
    lines = []
    with open(out / "missions.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    lines += ["# Mission benchmark", "",
              f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.platform()}, "
              f"Python {platform.python_version()}, 2 shared cores (load average at the end "
              f"{load}). Gap = length / straight-line MTSP bound - 1 (min-sum: total, min-max: "
              "longest route). 'open' = every leg of the final routes was a straight segment "
              "in the cost phase (the terrain did not bind).", ""]
    grid = sorted((r for r in rows if r["key"].startswith(("grid_", "open_"))),
                  key=lambda r: (r["world"], r["targets"], r["objective"]))
    lines += ["## Missions", "",
              "| world | targets | vehicles | objective | plan wall s | plan CPU s | total m | "
              "longest m | bound m | gap % | open legs | legs planned | verified (point mass) "
              "| min separation m |", "|" + "---|" * 14]
    for r in grid:
        value, bound = ((r["total_length_m"], r["lower_bound_total_m"]) if r["objective"] == "minsum"
                        else (r["longest_m"], r["lower_bound_longest_m"]))
        r["gap_pct"] = 100 * (value / bound - 1)
        name = r["world"] + (" (high targets)" if r["key"].startswith("open_") else "")
        lines.append(f"| {name} | {r['targets']} | {r['vehicles']} | {r['objective']} | "
                     f"{r['plan_wall_s']:.1f} | {r['plan_cpu_s']:.1f} | "
                     f"{r['total_length_m']:.0f} | {r['longest_m']:.0f} | {bound:.0f} | "
                     f"{r['gap_pct']:.1f} | {r['route_legs_straight']}/{r['route_legs']} | "
                     f"{r['legs_planned']}/{r['legs_total']} | "
                     f"{'yes' if r['verified_pointmass'] else 'NO'} | "
                     f"{_m(r['min_separation_pointmass_m'])} |")
    lines += ["", "## Distributions (median / p95 / worst)", "",
              "| set | missions | verified | gap % | plan wall s | plan CPU s |",
              "|---|---|---|---|---|---|"]
    for label, sel in (("all", grid),
                       ("min-sum", [r for r in grid if r["objective"] == "minsum"]),
                       ("min-max", [r for r in grid if r["objective"] == "minmax"]),
                       ("min-sum, open", [r for r in grid if r["objective"] == "minsum"
                                          and r["route_legs_straight"] == r["route_legs"]]),
                       ("built-in worlds", [r for r in grid if r["world"].startswith("case")]),
                       ("generated worlds", [r for r in grid if r["world"].startswith("gen")])):
        if not sel:
            lines.append(f"| {label} | 0 | - | - | - | - |")
            continue
        ok = sum(r["verified_pointmass"] for r in sel)
        lines.append(f"| {label} | {len(sel)} | {ok}/{len(sel)} | {_dist([r['gap_pct'] for r in sel])} | "
                     f"{_dist([r['plan_wall_s'] for r in sel])} | "
                     f"{_dist([r['plan_cpu_s'] for r in sel])} |")
    target = [r for r in rows if r["key"].startswith("target_")]
    lines += ["", "## Target: 20 targets, 3 vehicles, case2, --jobs 2", "",
              "| seed | plan wall s | plan CPU s (all processes) | total m | bound m | gap % | "
              "point mass | quadrotor | min separation m (quadrotor) |", "|" + "---|" * 9]
    for r in target:
        lines.append(f"| {r['seed']} | {r['plan_wall_s']:.1f} | {r['plan_cpu_s']:.1f} | "
                     f"{r['total_length_m']:.0f} | {r['lower_bound_total_m']:.0f} | "
                     f"{100 * (r['total_length_m'] / r['lower_bound_total_m'] - 1):.1f} | "
                     f"{'pass' if r['verified_pointmass'] else 'FAIL'} | "
                     f"{'pass' if r['verified_quadrotor'] else 'FAIL'} | "
                     f"{_m(r['min_separation_quadrotor_m'])} |")
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "results" / "missions")
    p.add_argument("--only", choices=("grid", "target", "fitted", "open"), default=None)
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--summary-only", action="store_true", help="tables from the stored runs")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    logging.getLogger("planner").setLevel(logging.WARNING)
    logging.getLogger("sim").setLevel(logging.WARNING)
    all_tasks = make_tasks(specs(None), seed=args.seed)
    if not args.summary_only:
        chosen = ({s[0] for s in specs(args.only)} if args.only != "fitted"
                  else set(FITTED) | {s[0] for s in specs("target")})
        run_batch([t for t in all_tasks if t.key in chosen], args.out / "runs", progress_every=1)
    from batchrun import load_records

    done = [r for r in load_records(args.out / "runs")]
    summarize(done, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
