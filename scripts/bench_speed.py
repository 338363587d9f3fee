#!/usr/bin/env python
"""Speed per evaluation, side by side: IBSO (both presets), our PSO and mealpy's PSO.

    nice .venv/bin/python scripts/bench_speed.py --out results/speed --reps 7

The optimizers take turns in one process (rep 1 of each, then rep 2, ...), so they meet
the same machine load, on the sphere in D = 30 with the same evaluation budget (mealpy's
``OriginalPSO``, population 50, through the functions benchmark's counting wrapper: its users
call it with a Python objective).  Per run: CPU seconds (``time.process_time``) and wall
seconds per evaluation, and the final best, so speed and quality are read together.
``--before REV`` also runs IBSO as it was at git revision ``REV`` (its module loaded from
``git show``, registered as ``ibso-before``; the shared base loop is today's), so a speed-up is
measured against the code it replaces in the same process.  ``--profile`` adds cProfile's
top functions (by own time) of three default-IBSO runs to ``OUT/profile.txt``.  Writes
``OUT/speed.md``, ``OUT/speed.json`` and ``OUT/manifest.json``.
"""
from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
from bench_functions import _run_mealpy_pso  # noqa: E402

from kernel.cli import guarded, write_manifest  # noqa: E402
from kernel.files import InputError, atomic_write_json, atomic_write_text  # noqa: E402
from planner import minimize  # noqa: E402
from planner.core.functions import get_function  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
#: label -> (registry name, hyper-parameters); None: mealpy
OPTIMIZERS = {"ibso": ("ibso", {}), "ibso-paper": ("ibso", {"preset": "paper"}),
              "pso": ("pso", {}), "mealpy-pso": None}


def load_before(rev: str) -> None:
    """Register IBSO's module as of git revision ``rev`` under the name ``ibso-before``."""
    import subprocess
    import types

    try:
        src = subprocess.run(["git", "-C", str(REPO), "show", f"{rev}:planner/optimizers/ibso.py"],
                             capture_output=True, text=True, check=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError) as exc:
        raise InputError(f"bench_speed: --before {rev}: cannot read planner/optimizers/ibso.py "
                         f"at that revision ({exc})") from None
    src = src.replace('@register("ibso")', '@register("ibso-before")')
    mod = types.ModuleType("ibso_before")
    exec(compile(src, f"ibso.py@{rev}", "exec"), mod.__dict__)
    OPTIMIZERS["ibso-before"] = ("ibso-before", {})


def profile_ibso(dim: int, evals: int, seed: int, top: int = 25) -> str:
    """cProfile of three default-IBSO runs on the sphere: the top functions by own time."""
    import cProfile
    import io
    import pstats

    problem = get_function("sphere").problem(dim)
    prof = cProfile.Profile()
    prof.enable()
    for s in range(3):
        minimize(problem, "ibso", evals, rng=seed + s)
    prof.disable()
    buf = io.StringIO()
    pstats.Stats(prof, stream=buf).strip_dirs().sort_stats("tottime").print_stats(top)
    return (f"# cProfile: default IBSO, sphere, D = {dim}, {evals} evaluations, 3 runs "
            f"(seeds {seed}-{seed + 2}); cProfile's own overhead inflates the times\n\n"
            + buf.getvalue())


def one_run(label: str, dim: int, evals: int, seed: int) -> dict:
    problem = get_function("sphere").problem(dim)
    c0, w0 = time.process_time(), time.perf_counter()
    if OPTIMIZERS[label] is None:
        counted, _ = _run_mealpy_pso(problem, evals, seed)
        n, best = counted.n, counted.best
    else:
        name, hyper = OPTIMIZERS[label]
        res = minimize(problem, name, evals, rng=seed, **hyper)
        n, best = res.n_evals, res.f
    return {"cpu_us": 1e6 * (time.process_time() - c0) / n,
            "wall_us": 1e6 * (time.perf_counter() - w0) / n, "best": float(best), "evals": n}


@guarded
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--dim", type=int, default=30)
    ap.add_argument("--evals", type=int, default=80_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--optimizers", default=",".join(OPTIMIZERS))
    ap.add_argument("--profile", action="store_true", help="also write OUT/profile.txt (cProfile)")
    ap.add_argument("--before", default=None, metavar="REV",
                    help="also time IBSO as of this git revision (label ibso-before)")
    args = ap.parse_args(argv)
    labels = [s.strip() for s in args.optimizers.split(",") if s.strip()]
    if args.before:
        load_before(args.before)
        labels.insert(1, "ibso-before")
    bad = [s for s in labels if s not in OPTIMIZERS]
    if bad or args.reps < 1 or args.evals < 100 or args.dim < 1:
        raise InputError(f"bench_speed: unknown optimizer(s) {bad} or --reps < 1, --evals < 100")
    runs = {o: [] for o in labels}
    load = os.getloadavg()
    for rep in range(args.reps):
        for o in labels:
            runs[o].append(one_run(o, args.dim, args.evals, args.seed + rep))
    stats = {}
    for o, rs in runs.items():
        cpu = np.array([r["cpu_us"] for r in rs])
        wall = np.array([r["wall_us"] for r in rs])
        best = np.array([r["best"] for r in rs])
        stats[o] = {"cpu_us_median": float(np.median(cpu)), "cpu_us_p95": float(np.percentile(cpu, 95)),
                    "cpu_us_worst": float(cpu.max()), "wall_us_median": float(np.median(wall)),
                    "best_median": float(np.median(best)), "best_worst": float(best.max()),
                    "runs": rs}
    ref = stats.get("mealpy-pso")
    load_end = os.getloadavg()
    lines = [f"# Speed per evaluation: sphere, D = {args.dim}, {args.evals} evaluations, "
             f"{args.reps} interleaved runs each", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} logical CPUs shared with other jobs "
             f"(load average {load[0]:.1f} at the start, {load_end[0]:.1f} at the end); Python "
             f"{platform.python_version()}, numpy {np.__version__}; "
             f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}.  CPU time is "
             "`time.process_time`; the ratio is mealpy's median CPU us/eval over this row's.", "",
             "| optimizer | CPU us/eval median | p95 | worst | wall us/eval median | "
             "mealpy-pso / this (CPU) | final best median | worst |",
             "|---|---|---|---|---|---|---|---|"]
    for o, s in stats.items():
        ratio = "-" if ref is None else f"{ref['cpu_us_median'] / s['cpu_us_median']:.1f}x"
        lines.append(f"| {o} | {s['cpu_us_median']:.2f} | {s['cpu_us_p95']:.2f} | "
                     f"{s['cpu_us_worst']:.2f} | {s['wall_us_median']:.2f} | {ratio} | "
                     f"{s['best_median']:.3g} | {s['best_worst']:.3g} |")
    lines.append("")
    if ref is not None and "ibso" in stats:
        r = ref["cpu_us_median"] / stats["ibso"]["cpu_us_median"]
        lines.append(f"Target: the default IBSO >= 25x mealpy's PSO per evaluation: "
                     f"{'met' if r >= 25 else '**missed**'} ({r:.1f}x).")
        lines.append("")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.profile:
        atomic_write_text(args.out / "profile.txt", profile_ibso(args.dim, args.evals, args.seed))
    atomic_write_text(args.out / "speed.md", "\n".join(lines))
    atomic_write_json(args.out / "speed.json", {"load_start": load, "load_end": load_end, **stats})
    write_manifest(args.out, "scripts/bench_speed.py", {k: str(v) for k, v in vars(args).items()},
                   seed=args.seed)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
