"""Benchmark of the simulation layer -> ``results/sim/``.

Measures, on a built-in world with IBSO plans from several seeds:

1. real-time factor of each follower (the whole verification loop at 240 Hz: control, physics,
   contact checks, clearance probes at 60 Hz; and with the probes at 1 Hz, to show their cost);
2. tracking error (RMS, max) of each follower at 5, 10 and 15 m/s;
3. sim-vs-analytic clearance discrepancy against the terrain mesh spacing (5, 2, 1 m), with the
   stated bound, in every run;
4. world build time (terrain mesh + threats into PyBullet) per spacing.

Medians over the runs (one plan per seed).  Wall times are noisy on a shared machine: compare
them within one run of this script.

    nice -n 10 .venv/bin/python scripts/bench_sim.py                # full, a few minutes
    nice -n 10 .venv/bin/python scripts/bench_sim.py --quick --out /tmp/bench-sim
"""
from __future__ import annotations

import argparse
import csv
import io
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from kernel.files import atomic_write, atomic_write_json, atomic_write_text

TARGETS = {"rtf_pointmass": 50.0, "rtf_quadrotor": 15.0, "quad_rms_10": 0.15}


def _median(values):
    return float(statistics.median(values)) if values else float("nan")


def _log(msg: str, quiet: bool) -> None:
    if not quiet:
        print(msg, file=sys.stderr, flush=True)


def run(args) -> dict:
    from planner.paths.path3d import plan_path
    from sim.scene import Simulation
    from sim.verify import verify
    from worlds import cases

    world = cases.case(args.world)
    seeds = list(range(1, args.runs + 1))
    plans = []
    for seed in seeds:
        t0 = time.perf_counter()
        plan = plan_path(world, "ibso", evals=args.evals, rng=seed)
        plans.append(plan.to_plan())
        _log(f"plan seed {seed}: {plan.length_m:.1f} m, clearance {plan.min_clearance_m:.3f} m, "
             f"feasible {plan.feasible}, {time.perf_counter() - t0:.1f} s", args.quiet)

    flights = []  # one row per (follower, speed, spacing, seed, measure_hz)

    def fly(plan, seed, follower, speed, spacing, measure_hz=60.0):
        rep = verify(world, plan, follower, speed_mps=speed, spacing_m=spacing,
                     measure_hz=measure_hz, keep_log=False)
        row = {"follower": follower, "speed_mps": speed, "spacing_m": spacing, "seed": seed,
               "measure_hz": measure_hz, **{k: getattr(rep, k) for k in (
                   "passed", "tracking_rms_m", "tracking_max_m", "real_time_factor",
                   "real_time_factor_cpu",
                   "duration_s", "wall_time_s", "min_clearance_sim_m", "min_clearance_analytic_m",
                   "planned_min_clearance_m", "max_discrepancy_m", "discrepancy_bound_m",
                   "discrepancy_within_bound", "mesh_error_bound_m", "mesh_error_bound_global_m", "contacts", "n_samples", "n_beyond_probe",
                   "n_ray_fallbacks", "build_time_s", "terrain_method", "path_length_m")}}
        flights.append(row)
        _log(f"  {follower:<9} {speed:>4g} m/s spacing {spacing:g} m probes {measure_hz:g} Hz "
             f"seed {seed}: rms {row['tracking_rms_m'] * 100:.2f} cm, "
             f"{row['real_time_factor']:.0f}x, discrepancy {row['max_discrepancy_m']:.4f} <= "
             f"{row['discrepancy_bound_m']:.4f}, {'PASS' if row['passed'] else 'FAIL'}",
             args.quiet)
        return row

    base_spacing = 2.0
    for seed, plan in zip(seeds, plans):
        for follower in ("pointmass", "quadrotor"):
            for speed in args.speeds:
                fly(plan, seed, follower, speed, base_spacing)
            fly(plan, seed, follower, 10.0, base_spacing, measure_hz=1.0)
        for spacing in args.spacings:
            if spacing != base_spacing:
                fly(plan, seed, "pointmass", 10.0, spacing)

    probes = terrain_probes(world, args)
    builds = []
    for spacing in args.spacings:
        for _ in range(args.runs):
            with Simulation() as sim:
                info = sim.add_world(world, spacing_m=spacing)
            builds.append({"spacing_m": spacing, "build_time_s": info.build_time_s,
                           "n_vertices": info.n_vertices, "n_triangles": info.n_triangles,
                           "terrain_method": info.terrain_method,
                           "mesh_error_bound_m": info.mesh_error_bound_m})
        _log(f"build {spacing:g} m: {builds[-1]['n_vertices']} vertices "
             f"({builds[-1]['terrain_method']}), median "
             f"{_median([b['build_time_s'] for b in builds if b['spacing_m'] == spacing]):.2f} s",
             args.quiet)
    res = summarize(args, world, plans, flights, builds)
    res["terrain_probes"] = probes
    n_in, n_all = sum(t["within_bound"] for t in probes), sum(t["n_points"] for t in probes)
    res["targets"]["terrain probe points within the bound"] = (n_in, f"{n_all}/{n_all}",
                                                               n_in == n_all)
    return res


def terrain_probes(world, args) -> list[dict]:
    """Sim vs analytic terrain distance at random points 1..15 m above the terrain (the flights
    above mostly pass threats, whose primitives are exact), one row per spacing."""
    import pybullet as pb

    from sim.scene import Simulation
    from worlds import geometry

    rng = np.random.default_rng(2024)
    lo, hi = np.array(world.bounds_min[:2]) + 20, np.array(world.bounds_max[:2]) - 20
    xy = rng.uniform(lo, hi, size=(args.n_probes, 2))
    pts = np.column_stack([xy, geometry.terrain_height(world, xy) + rng.uniform(1, 15, len(xy))])
    analytic = geometry.clearance_details(world, pts).terrain
    rows = []
    for spacing in args.spacings:
        with Simulation() as sim:
            info = sim.add_world(world, spacing_m=spacing)
            shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.05, physicsClientId=sim.cid)
            probe = pb.createMultiBody(0, shape, basePosition=[0, 0, -50], physicsClientId=sim.cid)
            measured = np.empty(len(pts))
            t0 = time.perf_counter()
            for i, p in enumerate(pts):
                pb.resetBasePositionAndOrientation(probe, p.tolist(), [0, 0, 0, 1],
                                                   physicsClientId=sim.cid)
                measured[i] = sim.closest_distance(probe, [info.terrain_body], 17.5) + 0.05
            per_query = (time.perf_counter() - t0) / len(pts)
        diff = np.abs(measured - analytic)
        local = info.error_bound_near(pts, 17.5)
        rows.append({"spacing_m": spacing, "n_points": len(pts),
                     "mesh_error_bound_m": info.mesh_error_bound_m,
                     "median_local_bound_m": float(np.median(local)),
                     "max_abs_diff_m": float(np.nanmax(diff)),
                     "median_abs_diff_m": float(np.nanmedian(diff)),
                     "max_diff_over_local_bound": float(np.nanmax(diff / (local + 2e-3))),
                     "within_bound": int(np.sum(diff <= local + 2e-3)),
                     "query_ms": per_query * 1e3})
        _log(f"terrain probes {spacing:g} m: max |sim - analytic| {rows[-1]['max_abs_diff_m']:.4f}"
             f" m, bound {info.mesh_error_bound_m:.4f} m, {rows[-1]['within_bound']}/{len(pts)}"
             f" within, {per_query * 1e3:.2f} ms/query", args.quiet)
    return rows


def summarize(args, world, plans, flights, builds) -> dict:
    def sel(**kw):
        return [f for f in flights if all(f[k] == v for k, v in kw.items())]

    rtf = {}
    for follower in ("pointmass", "quadrotor"):
        rtf[follower] = {
            "probes_60hz": _median([f["real_time_factor"] for f in sel(
                follower=follower, speed_mps=10.0, spacing_m=2.0, measure_hz=60.0)]),
            "probes_1hz": _median([f["real_time_factor"] for f in sel(
                follower=follower, speed_mps=10.0, spacing_m=2.0, measure_hz=1.0)]),
            "cpu_probes_60hz": _median([f["real_time_factor_cpu"] for f in sel(
                follower=follower, speed_mps=10.0, spacing_m=2.0, measure_hz=60.0)]),
            "cpu_probes_1hz": _median([f["real_time_factor_cpu"] for f in sel(
                follower=follower, speed_mps=10.0, spacing_m=2.0, measure_hz=1.0)]),
        }
    tracking = []
    for follower in ("pointmass", "quadrotor"):
        for speed in args.speeds:
            rows = sel(follower=follower, speed_mps=speed, spacing_m=2.0, measure_hz=60.0)
            tracking.append({"follower": follower, "speed_mps": speed,
                             "rms_m": _median([r["tracking_rms_m"] for r in rows]),
                             "max_m": max(r["tracking_max_m"] for r in rows),
                             "passed": f"{sum(r['passed'] for r in rows)}/{len(rows)}"})
    discrepancy = []
    for spacing in args.spacings:
        rows = sel(follower="pointmass", speed_mps=10.0, spacing_m=spacing, measure_hz=60.0)
        b = [x for x in builds if x["spacing_m"] == spacing]
        discrepancy.append({
            "spacing_m": spacing,
            "mesh_error_bound_m": max(r["mesh_error_bound_m"] for r in rows),
            "mesh_error_bound_global_m": rows[0]["mesh_error_bound_global_m"],
            "discrepancy_bound_m": max(r["discrepancy_bound_m"] for r in rows),
            "max_discrepancy_m": max(r["max_discrepancy_m"] for r in rows),
            "median_discrepancy_m": _median([r["max_discrepancy_m"] for r in rows]),
            "within_bound": f"{sum(r['discrepancy_within_bound'] for r in rows)}/{len(rows)}",
            "n_vertices": b[0]["n_vertices"], "terrain_method": b[0]["terrain_method"],
            "build_time_s": _median([x["build_time_s"] for x in b]),
            "rtf_pointmass": _median([r["real_time_factor"] for r in rows])})
    quad10 = next(t for t in tracking if t["follower"] == "quadrotor" and t["speed_mps"] == 10.0)
    targets = {
        "pointmass >= 50x real time (wall)": (rtf["pointmass"]["probes_60hz"], ">= 50",
                                              rtf["pointmass"]["probes_60hz"] >= 50),
        "pointmass >= 50x real time (CPU)": (rtf["pointmass"]["cpu_probes_60hz"], ">= 50",
                                             rtf["pointmass"]["cpu_probes_60hz"] >= 50),
        "quadrotor >= 15x real time (wall)": (rtf["quadrotor"]["probes_60hz"], ">= 15",
                                              rtf["quadrotor"]["probes_60hz"] >= 15),
        "quadrotor >= 15x real time (CPU)": (rtf["quadrotor"]["cpu_probes_60hz"], ">= 15",
                                             rtf["quadrotor"]["cpu_probes_60hz"] >= 15),
        "quadrotor tracking RMS <= 0.15 m at 10 m/s": (quad10["rms_m"], "<= 0.15",
                                                       quad10["rms_m"] <= 0.15),
        "discrepancy within the bound in every run": (
            sum(f["discrepancy_within_bound"] for f in flights), f"{len(flights)}/{len(flights)}",
            all(f["discrepancy_within_bound"] for f in flights)),
    }
    return {"world": world.name, "runs": args.runs, "evals": args.evals,
            "plans": [{"seed": p["seed"], "length_m": p["length_m"],
                       "min_clearance_m": p["min_clearance_m"], "feasible": p["feasible"]}
                      for p in plans],
            "rtf": rtf, "tracking": tracking, "discrepancy": discrepancy, "targets": targets,
            "flights": flights, "builds": builds,
            "machine": {"platform": platform.platform(), "python": platform.python_version(),
                        "cpus": os.cpu_count(),
                        "load_avg_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
                        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}}


def markdown(res: dict) -> str:
    m = res["machine"]
    lines = [f"# Simulation benchmark ({res['world']}, {res['runs']} IBSO plans of "
             f"{res['evals']} evaluations, seeds 1..{res['runs']})", "",
             f"{m['date_utc']}, {m['platform']}, {m['cpus']} CPUs shared (1-min load "
             f"{m['load_avg_1min']:.1f} at the end), Python {m['python']}. Medians over the plans.", "",
             "Plans: " + ", ".join(f"seed {p['seed']}: {p['length_m']:.1f} m, clearance "
                                   f"{p['min_clearance_m']:.2f} m" for p in res["plans"]), "",
             "## Real-time factor (10 m/s, 2 m mesh)", "",
             "Simulated time / wall time of the whole flight loop, and / the process's CPU time "
             "(less sensitive to the other jobs sharing the 2 cores).", "",
             "| follower | wall, probes 60 Hz | wall, probes 1 Hz | CPU, probes 60 Hz "
             "| CPU, probes 1 Hz |", "|---|---|---|---|---|"]
    for f, r in res["rtf"].items():
        lines.append(f"| {f} | {r['probes_60hz']:.0f}x | {r['probes_1hz']:.0f}x | "
                     f"{r['cpu_probes_60hz']:.0f}x | {r['cpu_probes_1hz']:.0f}x |")
    lines += ["", "## Tracking error (2 m mesh)", "",
              "| follower | speed (m/s) | RMS (m) | max (m) | verifications passed |",
              "|---|---|---|---|---|"]
    for t in res["tracking"]:
        lines.append(f"| {t['follower']} | {t['speed_mps']:g} | {t['rms_m']:.4f} | "
                     f"{t['max_m']:.4f} | {t['passed']} |")
    lines += ["", "## Sim vs analytic clearance against the mesh spacing (point mass, 10 m/s)", "",
              "Local bound: the largest per-tile height error bound within the probe's reach of "
              "the flight's near samples (max over the runs); global: the whole mesh's.", "",
              "| spacing (m) | vertices | method | build (s) | global bound (m) | local bound (m) "
              "| stated bound (m) | max discrepancy (m) | within bound | RTF |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for d in res["discrepancy"]:
        lines.append(f"| {d['spacing_m']:g} | {d['n_vertices']} | {d['terrain_method']} | "
                     f"{d['build_time_s']:.2f} | {d['mesh_error_bound_global_m']:.3f} | "
                     f"{d['mesh_error_bound_m']:.4f} | "
                     f"{d['discrepancy_bound_m']:.4f} | {d['max_discrepancy_m']:.4f} | "
                     f"{d['within_bound']} | {d['rtf_pointmass']:.0f}x |")
    lines += ["", "## Terrain distance at random points 1-15 m above the terrain", "",
              "| spacing (m) | points | global bound (m) | median local bound (m) | max abs diff (m) "
              "| median abs diff (m) | max diff / local bound | within local bound | ms/query |",
              "|---|---|---|---|---|---|---|---|---|"]
    for t in res.get("terrain_probes", []):
        lines.append(f"| {t['spacing_m']:g} | {t['n_points']} | {t['mesh_error_bound_m']:.3f} | "
                     f"{t['median_local_bound_m']:.4f} | {t['max_abs_diff_m']:.4f} | "
                     f"{t['median_abs_diff_m']:.4f} | {t['max_diff_over_local_bound']:.2f} | "
                     f"{t['within_bound']}/{t['n_points']} | {t['query_ms']:.2f} |")
    lines += ["", "## Targets", "", "| target | measured | wanted | met |", "|---|---|---|---|"]
    for name, (value, want, ok) in res["targets"].items():
        v = f"{value:.3f}" if isinstance(value, float) else str(value)
        lines.append(f"| {name} | {v} | {want} | {'yes' if ok else 'NO'} |")
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def plot(res: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), constrained_layout=True)
    ax = axes[0]
    names = list(res["rtf"])
    x = np.arange(len(names))
    ax.bar(x - 0.2, [res["rtf"][n]["probes_60hz"] for n in names], 0.4, label="wall clock")
    ax.bar(x + 0.2, [res["rtf"][n]["cpu_probes_60hz"] for n in names], 0.4, label="CPU time")
    for i, target in enumerate(50 if n == "pointmass" else 15 for n in names):
        ax.hlines(target, i - 0.45, i + 0.45, color="k", ls="--")
    ax.set_xticks(x, names)
    ax.set_ylabel("real-time factor")
    ax.set_title("RTF, probes at 60 Hz (dashed: target)")
    ax.legend()
    ax = axes[1]
    for f, c in (("pointmass", "tab:orange"), ("quadrotor", "tab:blue")):
        rows = [t for t in res["tracking"] if t["follower"] == f]
        ax.plot([t["speed_mps"] for t in rows], [t["rms_m"] * 100 for t in rows], "o-", color=c,
                label=f)
    ax.axhline(15, color="k", ls="--", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("speed (m/s)")
    ax.set_ylabel("tracking RMS (cm)")
    ax.legend()
    ax.set_title("tracking error (dashed: 15 cm)")
    ax = axes[2]
    d = res["discrepancy"]
    sp = [x["spacing_m"] for x in d]
    ax.plot(sp, [x["max_discrepancy_m"] for x in d], "o-", label="max |sim - analytic|")
    ax.plot(sp, [x["discrepancy_bound_m"] for x in d], "k--", label="stated bound")
    ax.set_xlabel("mesh spacing (m)")
    ax.set_ylabel("m")
    ax.set_yscale("log")
    ax.legend()
    ax.set_title("clearance discrepancy")
    atomic_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--world", default="case2")
    p.add_argument("--runs", type=int, default=3, help="plans (seeds 1..runs), default 3")
    p.add_argument("--evals", type=int, default=None, help="planner budget (default path3d's)")
    p.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "results" / "sim")
    p.add_argument("--probes", dest="n_probes", type=int, default=1000,
                   help="random terrain probe points per spacing (default 1000)")
    p.add_argument("--quick", action="store_true", help="1 run, speeds 10, spacings 5 (smoke)")
    p.add_argument("--quiet", action="store_true")
    p.add_argument("--replot", action="store_true",
                   help="only redraw bench_sim.png and bench_sim.md from --out/bench_sim.json")
    args = p.parse_args(argv)
    args.speeds = [10.0] if args.quick else [5.0, 10.0, 15.0]
    args.spacings = [5.0, 2.0] if args.quick else [5.0, 2.0, 1.0]
    if args.quick:
        args.runs = 1
        args.n_probes = min(args.n_probes, 100)
    if args.evals is None:
        from planner.paths.path3d import DEFAULT_EVALS

        args.evals = DEFAULT_EVALS
    out = args.out
    if args.replot:  # redraw the figure and the markdown from an earlier run's JSON
        import json

        res = json.loads((out / "bench_sim.json").read_text(encoding="utf-8"))
        plot(res, out / "bench_sim.png")
        atomic_write_text(out / "bench_sim.md", markdown(res))
        return 0
    t0 = time.perf_counter()
    res = run(args)
    res["bench_wall_time_s"] = time.perf_counter() - t0
    atomic_write_json(out / "bench_sim.json", res)
    write_csv(out / "flights.csv", res["flights"])
    write_csv(out / "builds.csv", res["builds"])
    atomic_write_text(out / "bench_sim.md", markdown(res))
    plot(res, out / "bench_sim.png")
    print(markdown(res))
    return 0


if __name__ == "__main__":
    sys.exit(main())
