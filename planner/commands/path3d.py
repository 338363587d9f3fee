"""``ibso plan path3d``: plan a cubic B-spline UAV path over a peak/threat world.

Writes ``OUT/plan.json``, ``OUT/path3d.png``, ``OUT/top.png``, ``OUT/convergence.png`` and
``OUT/manifest.json``.  An infeasible best is written and reported (exit 0, ``feasible: false``,
a message on stderr); bad worlds, names and budgets give a one-line error and exit 2.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from kernel.cli import count
from kernel.files import InputError
from kernel.limits import MAX_EVALS, MAX_N_CTRL

log = logging.getLogger(__name__)


def resolve_world(spec: str):
    """A 3D world from a built-in case name or a world file path."""
    import worlds

    if spec in worlds.CASE_NAMES:
        world = worlds.case(spec)
    elif Path(spec).suffix or Path(spec).exists():
        world = worlds.load(spec)
    else:
        raise InputError(
            f"--world: {spec!r} is neither a built-in case "
            f"({', '.join(worlds.CASE_NAMES)}) nor an existing file"
        )
    from worlds.model import World3D

    if not isinstance(world, World3D):
        raise InputError(f"--world: {spec!r} is a 2D world; path3d needs a 3D (peaks3d) world")
    return world


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from planner.paths.path3d import DEFAULT_EVALS, DEFAULT_N_CTRL

    parser.add_argument("--world", required=True, help="case1, case2, or a world JSON file")
    parser.add_argument("--optimizer", default="ibso", help="registry name (default ibso)")
    parser.add_argument(
        "--evals",
        type=count(1, MAX_EVALS, "evaluations"),
        default=DEFAULT_EVALS,
        help=f"evaluation budget (default {DEFAULT_EVALS})",
    )
    parser.add_argument("--seed", type=count(0), default=0, help="random seed (default 0)")
    parser.add_argument(
        "--n-ctrl",
        type=count(1, MAX_N_CTRL, "control points"),
        default=DEFAULT_N_CTRL,
        help=f"interior control points (default {DEFAULT_N_CTRL})",
    )
    parser.add_argument(
        "--pop-size",
        type=positive_int,
        default=None,
        help="population size (optimizer's default when omitted)",
    )
    parser.add_argument(
        "--stages",
        default=None,
        help="stages around the search, comma-separated (seeds, polish, "
        "multistart, refine; default seeds,multistart,refine; 'none' for the search alone)",
    )
    parser.add_argument("--no-plots", action="store_true", help="write plan.json only")
    parser.add_argument("--out", required=True, type=Path, help="output folder")


def run(args: argparse.Namespace) -> int:
    from kernel.cli import write_manifest
    from planner.optimizers.registry import names
    from planner.paths.path3d import plan_path, write_plan

    if args.optimizer not in names():
        raise InputError(f"--optimizer: unknown optimizer {args.optimizer!r}; known: {', '.join(names())}")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    if args.n_ctrl < 2:
        raise InputError(f"--n-ctrl must be >= 2, got {args.n_ctrl}")
    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out: {args.out} exists and is not a folder")
    world = resolve_world(args.world)
    hyper = {} if args.pop_size is None else {"pop_size": args.pop_size}
    log.info("path3d: %s on %s, %d evaluations, seed %d", args.optimizer, world.name, args.evals, args.seed)
    stages = None if args.stages is None else ("" if args.stages == "none" else args.stages)
    plan = plan_path(
        world, args.optimizer, evals=args.evals, rng=args.seed, n_ctrl=args.n_ctrl, stages=stages, **hyper
    )
    path = write_plan(plan, args.out)
    if not args.no_plots:
        from planner.plotting.path3d import save_plan_figures

        save_plan_figures(plan.to_plan(), args.out)
    write_manifest(
        args.out,
        "ibso plan path3d",
        {k: v for k, v in vars(args).items() if not k.startswith("_")},
        seed=args.seed,
        extra={"outputs": sorted(p.name for p in args.out.iterdir() if p.name != "manifest.json")},
    )
    if plan.feasible:
        log.info(
            "path3d: feasible, length %.2f m, min clearance %.3f m (d_s %.1f m), %.2f s -> %s",
            plan.length_m,
            plan.min_clearance_m,
            world.safe_distance_m,
            plan.wall_time_s,
            path,
        )
    else:
        print(
            f"ibso: warning: the best path found is NOT feasible (min clearance "
            f"{plan.min_clearance_m:.3f} m < d_s {world.safe_distance_m:g} m, or not provable); "
            f"written with feasible: false to {path}",
            file=sys.stderr,
        )
    return 0
