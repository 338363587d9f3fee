"""``ibso plan path2d``: plan a 2D obstacle-avoidance path with the paper's SE-line model.

    ibso plan path2d --world 2d-a --optimizer ibso --evals 20000 --seed 1 --out DIR

writes ``DIR/plan.json`` (the agreed 2D plan format, with the exact optimum, the gap and the
encoding optimum), ``DIR/path2d.png`` (map, path, exact optimum, perpendicular lines),
``DIR/convergence.png`` and ``DIR/manifest.json``.  A thin layer over
:func:`planner.paths.path2d.plan_path2d`.
"""

from __future__ import annotations

import argparse
import json
import logging
from pathlib import Path

from kernel.cli import count
from kernel.files import InputError
from kernel.limits import MAX_EVALS, MAX_N_LINES
from planner.paths.path2d import (
    DEFAULT_EVALS,
    DEPTH_WEIGHT_DEFAULT,
    INIT_DEFAULT,
    MU_DEFAULT,
    PENALTY_DEFAULT,
    plan_path2d,
    write_plan2d,
)

log = logging.getLogger(__name__)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--world", required=True, help="a built-in 2D case (2d-a, 2d-b) or a world JSON file (kind circles2d)"
    )
    p.add_argument("--optimizer", default="ibso", help="registry name (default: ibso)")
    p.add_argument(
        "--evals",
        type=count(1, MAX_EVALS, "evaluations"),
        default=DEFAULT_EVALS,
        help=f"exact evaluation budget (default: {DEFAULT_EVALS})",
    )
    p.add_argument("--seed", type=count(0), default=0, help="random seed (default: 0)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument(
        "--n-lines",
        type=count(2, MAX_N_LINES, "lines"),
        default=30,
        help="perpendicular lines D (default: 30)",
    )
    p.add_argument(
        "--mu",
        type=float,
        default=MU_DEFAULT,
        help=f"intersection penalty of L (1 + mu sum alpha) (default: {MU_DEFAULT})",
    )
    p.add_argument(
        "--penalty",
        choices=("depth", "paper"),
        default=PENALTY_DEFAULT,
        help="optimizer cost: the paper's fitness plus a penetration-depth term "
        "(depth, default) or the paper's fitness alone (paper)",
    )
    p.add_argument(
        "--depth-weight",
        type=float,
        default=DEPTH_WEIGHT_DEFAULT,
        help=f"cost per metre of penetration (default: {DEPTH_WEIGHT_DEFAULT})",
    )
    p.add_argument(
        "--init",
        choices=("smooth", "uniform"),
        default=INIT_DEFAULT,
        help=f"optimizers' starting paths (default: {INIT_DEFAULT})",
    )
    p.add_argument(
        "--hyper",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="optimizer hyper-parameter, repeatable (e.g. pop_size=50, preset=paper)",
    )
    p.add_argument(
        "--polish",
        action="store_true",
        help="refine the optimizer's best path with SLSQP (its evaluations are added)",
    )
    p.add_argument(
        "--corridors",
        default="on",
        metavar="SPEC",
        help="corridor stages around the optimizer (planner.paths.corridors2d): on "
        "(default), off (the plain optimizer, the paper's protocol), or "
        "overrides such as graph_seeds=off,rounds=1",
    )
    p.add_argument("--no-plots", action="store_true", help="write plan.json and manifest only")


def parse_hyper(items: list[str]) -> dict:
    """``["pop_size=50", "preset=paper"]`` -> ``{"pop_size": 50, "preset": "paper"}``."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise InputError(f"--hyper: expected KEY=VALUE, got {item!r}")
        try:
            out[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            out[key.strip()] = value
    return out


def load_world2d(spec: str):
    """A built-in case name or a world file -> World2D (InputError otherwise)."""
    from worlds.model import World2D

    path = Path(spec)
    if path.suffix or path.exists():
        from worlds.io import load

        if not path.exists():
            raise InputError(f"--world: file {spec} does not exist")
        world = load(path)
    else:
        from worlds.cases import CASE_NAMES, case

        if spec not in CASE_NAMES:
            raise InputError(f"--world: {spec!r} is neither a file nor a case ({', '.join(CASE_NAMES)})")
        world = case(spec)
    if not isinstance(world, World2D):
        raise InputError(f"--world: {spec} is a {world.kind} world; path2d needs circles2d")
    return world


def run(args: argparse.Namespace) -> int:
    if args.evals < 1:
        raise InputError(f"--evals must be >= 1, got {args.evals}")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    out = args.out
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {out} exists and is not a folder")
    world = load_world2d(args.world)
    hyper = parse_hyper(args.hyper)
    from planner.paths.corridors2d import CorridorSettings

    settings = CorridorSettings.parse(args.corridors)
    corridors = False if settings == CorridorSettings.off() else settings
    log.info("path2d: planning on %s with %s, %d evaluations", world.name, args.optimizer, args.evals)
    try:
        plan = plan_path2d(
            world,
            args.optimizer,
            args.evals,
            args.seed,
            args.n_lines,
            mu=args.mu,
            penalty=args.penalty,
            depth_weight=args.depth_weight,
            init=args.init,
            polish_result=args.polish,
            corridors=corridors,
            **hyper,
        )
    except TypeError as exc:  # an unknown hyper-parameter of the optimizer class
        raise InputError(f"--hyper: {exc}") from None
    enc = plan.encoding
    if enc is None:  # cannot happen: plan_path2d computes it (reference=True)
        raise RuntimeError("path2d: the plan has no encoding optimum")
    cmd_args = {k: v for k, v in vars(args).items() if not k.startswith("_")}
    figures = []
    if not args.no_plots:
        from planner.plotting.path2d import save_plan_figures

        out.mkdir(parents=True, exist_ok=True)
        figures = [p.name for p in save_plan_figures(plan.to_plan(), out)]
    path = write_plan2d(plan, out, command_args=cmd_args, files=figures)
    gap = plan.gap_percent
    print(
        f"{path}: length {plan.length_m:.3f} m, "
        f"optimum {plan.optimum_length_m:.3f} m (gap {gap:.3f} %), "
        f"encoding optimum {enc.length_m:.3f} m, "
        f"min clearance {plan.min_clearance_m:.3f} m, "
        f"{'feasible' if plan.feasible else 'COLLIDES'}, "
        f"{plan.result.n_evals + (plan.polish_evals or 0)} evaluations, "
        f"{plan.wall_time_s:.2f} s"
    )
    return 0
