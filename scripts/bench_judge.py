"""Fly, then judge, on real plans: do planner plans still pass the stricter rules, by what margin,
and what does judging cost next to flying?

For each built-in 3D case and seed, an IBSO plan at path3d's default budget is flown by each
follower (``sim.fly.fly``, 10 m/s, 2 m mesh) and judged (``sim.judge.judge``, timed alone, CPU
time); the flight log is saved, loaded and judged again, which must give the same report.
Writes ``results/sim/judge.csv`` (one row per flight) and ``results/sim/judge.md``.

    nice -n 10 .venv/bin/python scripts/bench_judge.py [--seeds 3] [--out results/sim]
"""
from __future__ import annotations

import argparse
import csv
import io
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from kernel.files import atomic_write_text

FIELDS = ("world", "seed", "follower", "passed", "plan_passed", "flight_passed",
          "planned_min_clearance_m", "planned_clearance_lower_bound_m",
          "min_clearance_analytic_m", "min_clearance_analytic_between_steps_m",
          "required_clearance_m", "safe_distance_m", "vehicle_radius_m", "tracking_max_m", "tracking_tolerance_m", "goal_distance_m",
          "contacts", "n_steps", "fly_cpu_s", "judge_cpu_s", "rejudged_identical")


def run(seeds: int, quiet: bool) -> list[dict]:
    from planner.paths.path3d import plan_path
    from sim.flightlog import load_flight_log
    from sim.fly import fly
    from sim.judge import judge
    from worlds import case

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("case1", "case2"):
            world = case(name)
            for seed in range(1, seeds + 1):
                plan = plan_path(world, "ibso", rng=seed).to_plan()
                for follower in ("pointmass", "quadrotor"):
                    t0 = time.process_time()
                    lg = fly(world, plan, follower, speed_mps=10.0, spacing_m=2.0)
                    t1 = time.process_time()
                    rep = judge(world, plan, lg)
                    t2 = time.process_time()
                    again = judge(world, plan, load_flight_log(lg.save(Path(tmp) / "f.npz")))
                    row = {k: getattr(rep, k) for k in FIELDS if hasattr(rep, k)}
                    row.update(world=name, seed=seed, fly_cpu_s=t1 - t0, judge_cpu_s=t2 - t1,
                               rejudged_identical=again.to_dict() == rep.to_dict())
                    rows.append(row)
                    if not quiet:
                        print(f"{name} seed {seed} {follower}: {'PASS' if rep.passed else 'FAIL'} "
                              f"fly {t1 - t0:.2f} s judge {t2 - t1:.3f} s CPU", file=sys.stderr)
    return rows


def _q(values) -> str:
    v = np.asarray(values, float)
    return f"{np.median(v):.4g} / {np.percentile(v, 95):.4g} / {v.max():.4g}"


def summary(rows: list[dict]) -> str:
    n = len(rows)
    ratio = [r["judge_cpu_s"] / r["fly_cpu_s"] for r in rows]
    margin = [r["min_clearance_analytic_between_steps_m"]
              - (r["safe_distance_m"] - r["vehicle_radius_m"]) for r in rows]
    plan_margin = [r["planned_clearance_lower_bound_m"] - r["safe_distance_m"] for r in rows]
    track = [r["tracking_max_m"] / r["tracking_tolerance_m"] for r in rows]
    lines = ["# Fly, then judge: IBSO plans on case1 and case2 (scripts/bench_judge.py)", "",
             "Median / p95 / worst over all flights (seeds x followers), CPU time on a shared "
             "2-core machine (loaded: wall times are not reported).", "",
             "| quantity | value |", "|---|---|",
             f"| flights | {n} |",
             f"| passed | {sum(r['passed'] for r in rows)}/{n} |",
             f"| plan re-certified | {sum(r['plan_passed'] for r in rows)}/{n} |",
             f"| re-judged from the saved log, identical report | "
             f"{sum(r['rejudged_identical'] for r in rows)}/{n} |",
             f"| judge CPU time (s) | {_q([r['judge_cpu_s'] for r in rows])} |",
             f"| fly CPU time (s) | {_q([r['fly_cpu_s'] for r in rows])} |",
             f"| judge / fly CPU time | {_q(ratio)} |",
             f"| tracking max / tolerance (r) | {_q(track)} |",
             f"| flown: analytic clearance between steps minus d_s - r (m) | {_q(margin)} |",
             f"| plan: proven clearance lower bound minus d_s (m) | {_q(plan_margin)} |", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--out", type=Path, default=Path("results/sim"))
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    rows = run(args.seeds, args.quiet)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})
    atomic_write_text(args.out / "judge.csv", buf.getvalue())
    atomic_write_text(args.out / "judge.md", summary(rows))
    print(summary(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
