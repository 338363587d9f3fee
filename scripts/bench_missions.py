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

The *tune* set plans 24 generated missions (4 worlds, 10 and 20 targets, both objectives) at
every leg budget and with and without the polish of free legs, without flying them: the
defaults of :func:`planner.missions.plan_mission` are chosen from its table.

The *target* set is the issue's: 20 targets, 3 vehicles on case2, planned with ``--jobs 2``,
flown with the point mass and the quadrotor.

    /tmp/tools/heavy .venv/bin/python scripts/bench_missions.py --out results/missions \
        [--only grid|open|target|tune] [--match 'grid_case1_*']   # resumable chunks

One JSON record per mission under ``OUT/runs/`` (resumable; not committed), ``missions.csv``
and ``summary.md`` (the tables of docs/missions.md).
"""
from __future__ import annotations

import argparse
import csv
import fnmatch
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
#: the leg budget / polish study (plan only): missions (world, K, m, objective, replicate) and
#: configurations (evaluations per leg in the cost phase, polish of free legs, evaluations per
#: pinned leg in the smoothing), each mission planned with every configuration
TUNE_MISSIONS = [(w, k, m, obj, r) for w in WORLDS for (k, m) in ((10, 2), (20, 3))
                 for obj, r in (("minsum", 0), ("minsum", 1), ("minmax", 0))]
TUNE_CONFIGS = [(500, True, 500), (1000, True, 1000), (1500, True, 1500), (3000, True, 3000),
                (1500, False, 1500), (3000, False, 3000), (1500, False, 6000), (1500, True, 6000)]
#: the configuration the tuning compares against (the defaults before it)
TUNE_REFERENCE = (1500, False, 1500)


def _tune_key(world, k, m, obj, r, config) -> str:
    evals, polish, smooth = config
    tail = "" if smooth == evals else f"_s{smooth}"
    return f"tune_{world}_{k}_{m}_{obj}_{r}_e{evals}_{'pol' if polish else 'nopol'}{tail}"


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
                jobs: int = 1, followers: tuple = ("pointmass",), altitude=None,
                leg_evals: int | None = None, polish: bool | None = None, cli: bool = False,
                smooth_evals: int | None = None) -> dict:
    """Generate, plan and fly one mission (``followers=()``: plan only); one record.

    In-process plans (``cli=False``) reuse the world's clearance field (built before the timer
    starts, timed apart in ``field_build_s``); ``cli=True`` times ``ibso mission plan`` in a
    fresh process (field build, leg workers, figures and files included), as a user runs it."""
    from planner.missions import generate_mission

    w = make_world(world)
    extra = {} if altitude is None else {"altitude_m": tuple(altitude)}
    mission = generate_mission(w, targets, vehicles, rng=seed, objective=objective,
                               name=f"{world}-{targets}-{vehicles}-{objective}", **extra)
    if cli:
        rec, checked = _plan_record_cli(mission, seed, jobs)
    else:
        rec, checked = _plan_record(mission, seed, jobs, leg_evals, polish, smooth_evals)
    rec.update(world=world, targets=targets, vehicles=vehicles, objective=objective)
    for f in followers:
        rec.update(_verify_record(checked, f))
    return rec


def _plan_record(mission, seed: int, jobs: int, leg_evals, polish, smooth_evals=None) -> tuple[dict, dict]:
    from planner.missions import plan_mission
    from worlds.field import field_for

    t0 = time.process_time()
    field_for(mission.world)
    field_cpu = time.process_time() - t0
    opts = {k: v for k, v in (("leg_evals", leg_evals), ("polish", polish), ("smooth_evals", smooth_evals))
            if v is not None}
    cpu0, t0 = _cpu(), time.perf_counter()
    d = plan_mission(mission, seed=seed, jobs=jobs, **opts).to_dict()
    rec, checked = _record_of(d, mission, jobs, time.perf_counter() - t0, _cpu() - cpu0)
    rec["field_cpu_s_if_built"] = field_cpu  # 0 when an earlier task of this process built it
    return rec, checked


def _plan_record_cli(mission, seed: int, jobs: int) -> tuple[dict, dict]:
    import resource
    import subprocess
    import tempfile

    from kernel.files import read_json
    from planner.missions import save_mission

    def children_cpu() -> float:
        r = resource.getrusage(resource.RUSAGE_CHILDREN)
        return r.ru_utime + r.ru_stime

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mission.json"
        save_mission(mission, path, embed_world=mission.world_ref is None)
        cmd = [sys.executable, "-m", "ibso", "mission", "plan", str(path), "--out", str(Path(tmp) / "out"),
               "--seed", str(seed), "--jobs", str(jobs), "--quiet"]
        env = dict(os.environ, PYTHONPATH=str(REPO))
        cpu0, t0 = children_cpu(), time.perf_counter()
        subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL)
        wall, cpu = time.perf_counter() - t0, children_cpu() - cpu0
        d = read_json(Path(tmp) / "out" / "mission.json")
    return _record_of(d, mission, jobs, wall, cpu)


def _record_of(d: dict, mission, jobs: int, plan_wall: float, plan_cpu: float) -> tuple[dict, dict]:
    from planner.missions import MissionPlan

    P = mission.points()
    C = np.asarray(d["cost_matrix_m"])
    planned = np.asarray(d["leg_planned"])
    route_edges = [(min(a, b), max(a, b)) for v in d["vehicles"]
                   for a, b in zip([0] + [t + 1 for t in v["route"]], [t + 1 for t in v["route"]] + [0])]
    straight = [planned[e] and abs(C[e] - np.linalg.norm(P[e[0]] - P[e[1]])) < 1e-6 for e in route_edges]
    rec = {"jobs": jobs, "plan_wall_s": plan_wall, "plan_cpu_s": plan_cpu,
           "leg_evals": d["leg_evals"], "leg_polish": d["leg_polish"],
           "smooth_evals": d.get("smooth_evals", d["leg_evals"]),
           "field_build_s": d["field_build_s"], "leg_cost_time_s": d["leg_cost_time_s"],
           "smooth_time_s": d["smooth_time_s"],
           "route_legs_straight": int(sum(straight)), "route_legs": len(straight),
           "makespan_s": d["deconfliction"]["makespan_s"],
           "planned_separation_m": d["deconfliction"]["min_separation_planned_m"]}
    for k in ("feasible", "total_length_m", "longest_m", "lower_bound_total_m", "lower_bound_longest_m",
              "tour_cost_total_m", "tour_cost_longest_m", "legs_total", "legs_planned", "lazy_passes"):
        rec[k] = d[k]
    return rec, MissionPlan.from_dict(d)


def _verify_record(checked: dict, follower: str) -> dict:
    from sim.mission import verify_mission

    t1 = time.perf_counter()
    report, _, _ = verify_mission(checked, follower)
    f = follower
    return {f"verified_{f}": bool(report["passed"]), f"reason_{f}": report["reason"],
            f"min_separation_{f}_m": report["min_separation_m"], f"reached_{f}": report["n_reached"],
            f"verify_wall_s_{f}": time.perf_counter() - t1,
            f"pass_speed_min_{f}_mps": report.get("target_pass_speed_min_mps"),
            f"pass_speed_median_{f}_mps": report.get("target_pass_speed_median_mps")}


def specs(only: str | None):
    out = []
    if only in (None, "grid"):  # the small missions of every world first, the 50-target last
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
    if only in (None, "tune"):  # plan only: the same missions at every leg budget / polish
        for i, (world, k, m, obj, r) in enumerate(TUNE_MISSIONS):
            for config in TUNE_CONFIGS:
                evals, polish, smooth = config
                opts = dict(leg_evals=evals, polish=polish)
                if smooth != evals:
                    opts["smooth_evals"] = smooth
                out.append((_tune_key(world, k, m, obj, r, config), run_mission,
                            dict(world=world, targets=k, vehicles=m, objective=obj, followers=[], **opts),
                            300 + i))
    if only in (None, "target"):
        for r in range(5):
            out.append((f"target_case2_20_3_minsum_{r}", run_mission,
                        dict(world="case2", targets=20, vehicles=3, objective="minsum", jobs=2,
                             followers=["pointmass", "quadrotor"], cli=True), 100 + r))
    return out


def _q(values, q):
    v = np.asarray([x for x in values if x is not None], float)
    return float(np.quantile(v, q)) if v.size else float("nan")


def _dist(values) -> str:
    return f"{_q(values, 0.5):.1f} / {_q(values, 0.95):.1f} / {max(values):.1f}"


def _m(value) -> str:
    """A distance, or '-' for one vehicle (no pair to separate: inf, stored as null)."""
    return "-" if value is None else f"{value:.2f}"


def _gap(r: dict) -> float:
    """Length over the straight-line bound - 1, in % (min-sum: total, min-max: longest)."""
    value, bound = ((r["total_length_m"], r["lower_bound_total_m"]) if r["objective"] == "minsum"
                    else (r["longest_m"], r["lower_bound_longest_m"]))
    return 100 * (value / bound - 1)


def _open(r: dict) -> bool:
    return r["route_legs_straight"] == r["route_legs"]


def _missions_table(grid: list[dict]) -> list[str]:
    lines = ["## Missions", "",
             "| world | targets | vehicles | objective | plan wall s | plan CPU s | total m | "
             "longest m | bound m | gap % | open legs | legs planned | verified (point mass) "
             "| min separation m |", "|" + "---|" * 14]
    for r in grid:
        bound = r["lower_bound_total_m"] if r["objective"] == "minsum" else r["lower_bound_longest_m"]
        name = r["world"] + (" (high targets)" if r["key"].startswith("open_") else "")
        lines.append(f"| {name} | {r['targets']} | {r['vehicles']} | {r['objective']} | "
                     f"{r['plan_wall_s']:.1f} | {r['plan_cpu_s']:.1f} | "
                     f"{r['total_length_m']:.0f} | {r['longest_m']:.0f} | {bound:.0f} | "
                     f"{_gap(r):.1f} | {r['route_legs_straight']}/{r['route_legs']} | "
                     f"{r['legs_planned']}/{r['legs_total']} | "
                     f"{'yes' if r['verified_pointmass'] else 'NO'} | "
                     f"{_m(r['min_separation_pointmass_m'])} |")
    return lines


def _distributions_table(grid: list[dict]) -> list[str]:
    lines = ["## Distributions (median / p95 / worst)", "",
             "| set | missions | verified | gap % | plan wall s | plan CPU s |", "|---|---|---|---|---|---|"]
    sets = (("all", grid),
            ("min-sum", [r for r in grid if r["objective"] == "minsum"]),
            ("min-max", [r for r in grid if r["objective"] == "minmax"]),
            ("min-sum, open", [r for r in grid if r["objective"] == "minsum" and _open(r)]),
            ("min-sum, terrain binds", [r for r in grid if r["objective"] == "minsum" and not _open(r)]),
            ("built-in worlds", [r for r in grid if r["world"].startswith("case")]),
            ("generated worlds", [r for r in grid if r["world"].startswith("gen")]))
    for label, sel in sets:
        if not sel:
            lines.append(f"| {label} | 0 | - | - | - | - |")
            continue
        ok = sum(r["verified_pointmass"] for r in sel)
        lines.append(f"| {label} | {len(sel)} | {ok}/{len(sel)} | {_dist([_gap(r) for r in sel])} | "
                     f"{_dist([r['plan_wall_s'] for r in sel])} | "
                     f"{_dist([r['plan_cpu_s'] for r in sel])} |")
    return lines


def _target_table(target: list[dict]) -> list[str]:
    lines = ["## Target: 20 targets, 3 vehicles, case2, --jobs 2", "",
             "| seed | plan wall s | plan CPU s (all processes) | field build s | total m | bound m | "
             "gap % | point mass | quadrotor | min separation m (quadrotor) |", "|" + "---|" * 10]
    for r in target:
        lines.append(f"| {r['seed']} | {r['plan_wall_s']:.1f} | {r['plan_cpu_s']:.1f} | "
                     f"{r['field_build_s']:.1f} | "
                     f"{r['total_length_m']:.0f} | {r['lower_bound_total_m']:.0f} | {_gap(r):.1f} | "
                     f"{'pass' if r['verified_pointmass'] else 'FAIL'} | "
                     f"{'pass' if r['verified_quadrotor'] else 'FAIL'} | "
                     f"{_m(r['min_separation_quadrotor_m'])} |")
    if target:
        lines += ["", "## Target distribution (median / p95 / worst over the seeds)", "",
                  "| missions | plan wall s | plan CPU s | gap % | verified (both followers) |",
                  "|---|---|---|---|---|",
                  f"| {len(target)} | {_dist([r['plan_wall_s'] for r in target])} | "
                  f"{_dist([r['plan_cpu_s'] for r in target])} | {_dist([_gap(r) for r in target])} | "
                  f"{sum(r['verified_pointmass'] and r['verified_quadrotor'] for r in target)}/{len(target)} |"]
    return lines


def _tune_table(tune: list[dict]) -> list[str]:
    """Per configuration: gaps, CPU, and the length paired with the reference configuration."""
    def mission_of(r):
        return r["key"].rsplit("_e", 1)[0]

    def config_of(r):
        return (int(r["leg_evals"]), bool(r["leg_polish"]), int(r.get("smooth_evals") or r["leg_evals"]))

    ref = {mission_of(r): r for r in tune if config_of(r) == TUNE_REFERENCE}
    e, p, sm = TUNE_REFERENCE
    lines = ["## Leg budget and polish (plan only, median / p95 / worst)", "",
             "| evaluations per leg (costs) | polish | evaluations per pinned leg (smoothing) | missions "
             "| feasible | gap % | plan CPU s | length / length of the reference - 1, % |",
             "|---|---|---|---|---|---|---|---|"]
    for config in TUNE_CONFIGS:
        sel = [r for r in tune if config_of(r) == config]
        if not sel:
            continue
        paired = [100 * (_value(r) / _value(ref[mission_of(r)]) - 1) for r in sel if mission_of(r) in ref]
        lines.append(f"| {config[0]} | {'yes' if config[1] else 'no'} | {config[2]} | {len(sel)} | "
                     f"{sum(bool(r['feasible']) for r in sel)}/{len(sel)} | {_dist([_gap(r) for r in sel])} | "
                     f"{_dist([r['plan_cpu_s'] for r in sel])} | "
                     f"{_signed_dist(paired) if paired else '-'} |")
    lines += ["", f"Reference: {e} evaluations per leg, {'with' if p else 'no'} polish, {sm} per pinned "
              "leg (the defaults before the study). Length: total for min-sum, longest route for "
              "min-max; paired per mission."]
    return lines


def _sets(rows: list[dict]) -> list[tuple[str, list[dict]]]:
    return [("all", rows),
            ("min-sum", [r for r in rows if r["objective"] == "minsum"]),
            ("min-max", [r for r in rows if r["objective"] == "minmax"]),
            ("min-sum, open", [r for r in rows if r["objective"] == "minsum" and _open(r)]),
            ("min-sum, terrain binds", [r for r in rows if r["objective"] == "minsum" and not _open(r)]),
            ("built-in worlds", [r for r in rows if r["world"].startswith("case")]),
            ("generated worlds", [r for r in rows if r["world"].startswith("gen")])]


def _tune_gaps(tune: list[dict]) -> list[str]:
    """The gap distribution of the tune missions at the default configuration (plan only)."""
    sel = [r for r in tune if (int(r["leg_evals"]), bool(r["leg_polish"]),
                               int(r.get("smooth_evals") or r["leg_evals"])) == TUNE_REFERENCE]
    lines = ["## Tune missions at the default configuration: gap (median / p95 / worst)", "",
             "| set | missions | gap % | plan CPU s |", "|---|---|---|---|"]
    for label, rows in _sets(sel):
        lines.append(f"| {label} | {len(rows)} | " + (f"{_dist([_gap(r) for r in rows])} | "
                     f"{_dist([r['plan_cpu_s'] for r in rows])} |" if rows else "- | - |"))
    return lines


def _value(r: dict) -> float:
    return r["total_length_m"] if r["objective"] == "minsum" else r["longest_m"]


def _signed_dist(values) -> str:
    return f"{_q(values, 0.5):+.1f} / {_q(values, 0.95):+.1f} / {max(values):+.1f}"


def summarize(records: list[dict], out: Path) -> None:
    rows = [r["result"] | {"key": r["key"], "seed": r["seed"]} for r in records]
    fields = sorted({k for r in rows for k in r})
    with open(out / "missions.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    lines = ["# Mission benchmark", "",
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {platform.platform()}, "
             f"Python {platform.python_version()}, 2 shared cores (load average at the end "
             f"{load}). Gap = length / straight-line MTSP bound - 1 (min-sum: total, min-max: "
             "longest route). 'open' = every leg of the final routes was a straight segment "
             "in the cost phase (the terrain did not bind).", ""]
    grid = sorted((r for r in rows if r["key"].startswith(("grid_", "open_"))),
                  key=lambda r: (r["world"], r["targets"], r["objective"]))
    lines += _missions_table(grid) + [""] + _distributions_table(grid) + [""]
    lines += _target_table([r for r in rows if r["key"].startswith("target_")]) + [""]
    tune = [r for r in rows if r["key"].startswith("tune_")]
    lines += _tune_table(tune) + [""] + _tune_gaps(tune)
    atomic_write_text(out / "summary.md", "\n".join(lines) + "\n")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "results" / "missions")
    p.add_argument("--only", choices=("grid", "target", "open", "tune"), default=None)
    p.add_argument("--match", default="*",
                   help="only the task keys matching one of these comma-separated globs (chunks of a part)")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--summary-only", action="store_true", help="tables from the stored runs")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    logging.getLogger("planner").setLevel(logging.WARNING)
    logging.getLogger("sim").setLevel(logging.WARNING)
    all_tasks = make_tasks(specs(None), seed=args.seed)
    if not args.summary_only:
        globs = args.match.split(",")
        chosen = {s[0] for s in specs(args.only) if any(fnmatch.fnmatchcase(s[0], g) for g in globs)}
        run_batch([t for t in all_tasks if t.key in chosen], args.out / "runs", progress_every=1)
    from batchrun import load_records

    done = [r for r in load_records(args.out / "runs")]
    summarize(done, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
