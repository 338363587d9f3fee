"""``ibso mission plan|generate``: the planner layer's mission commands.

* ``ibso mission plan MISSION.json --out DIR [--seed S] [--jobs N]`` plans the mission
  (:func:`planner.missions.plan_mission`) and writes ``DIR/mission.json``, ``DIR/top.png``,
  ``DIR/view3d.png``, ``DIR/vehicle-<v>.plan`` (QGroundControl, one per vehicle) and
  ``DIR/manifest.json``.  Exit 0 when every route is certified, 1 when one is not (still
  written, ``feasible: false``), 2 on bad input.
* ``ibso mission generate --world W --targets K --vehicles M --seed S --out FILE`` writes a
  random valid mission file.

(``ibso mission verify`` flies a plan: :mod:`sim.cli`.)
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from kernel.cli import finite, guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write_text
from planner.commands.path3d import positive_int

log = logging.getLogger(__name__)

EXIT_INFEASIBLE = 1


def _check_seed(seed: int) -> None:
    if seed < 0:
        raise InputError(f"--seed must be >= 0, got {seed}")


def build_plan_parser() -> argparse.ArgumentParser:
    from planner.missions.legs import DEFAULT_LEG_EVALS
    from planner.missions.plan import SMOOTH_FACTOR

    p = argparse.ArgumentParser(
        prog="ibso mission plan", description="plan a multi-vehicle mission: routes, 3D legs, take-off times"
    )
    p.add_argument("mission", type=Path, help="mission file (JSON, schema_version 1)")
    p.add_argument("--out", required=True, type=Path, help="output folder")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--jobs", type=positive_int, default=1, help="worker processes for the legs (default 1)")
    p.add_argument(
        "--scheduler",
        default=None,
        help="Dask scheduler address (tcp://host:8786) for the legs (the dask extra)",
    )
    p.add_argument(
        "--leg-evals",
        type=positive_int,
        default=DEFAULT_LEG_EVALS,
        help=f"evaluation budget per planned leg (default {DEFAULT_LEG_EVALS})",
    )
    p.add_argument(
        "--smooth-evals",
        type=positive_int,
        default=None,
        help=f"evaluation budget per pinned leg of the smooth routes (default {SMOOTH_FACTOR} x --leg-evals)",
    )
    p.add_argument(
        "--polish",
        action="store_true",
        help="free legs get the 3D planner's polish stage after the search (more CPU)",
    )
    p.add_argument("--no-plots", action="store_true", help="no PNG figures")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def write_plan_outputs(plan, out: Path, plots: bool = True) -> list[Path]:
    """``mission.json``, the figures and one QGroundControl plan per vehicle of a
    :class:`planner.missions.planfile.MissionPlan`; the file written is read back and checked
    (:meth:`MissionPlan.from_dict`) before anything is drawn from it."""
    from kernel.files import atomic_write_json
    from planner.missions.planfile import MissionPlan, vehicle_qgc_plan

    written = [atomic_write_json(out / "mission.json", plan.to_dict())]
    plan = MissionPlan.from_dict(json.loads(written[0].read_text()), str(written[0]))  # a self-check
    for v, legs in enumerate(plan.vehicle_legs):
        qgc = vehicle_qgc_plan(legs, cruise_speed_mps=plan.mission.speed_mps)
        written.append(atomic_write_text(out / f"vehicle-{v}.plan", json.dumps(qgc, indent=1) + "\n"))
    if plots:
        from planner.plotting.missions import save_mission_figures

        written += save_mission_figures(plan, out)
    return written


def _report(plan, out: Path) -> None:
    d = plan.to_dict()
    for veh in d["vehicles"]:
        print(
            f"vehicle {veh['vehicle']}: {len(veh['route'])} targets "
            f"{' '.join(veh['route_names'])}: {veh['length_m']:.1f} m, take-off "
            f"{veh['takeoff_s']:.1f} s, {'certified' if veh['feasible'] else 'NOT CERTIFIED'}"
        )
    gap = 100 * (d["total_length_m"] / d["lower_bound_total_m"] - 1)
    print(
        f"mission {plan.mission.name}: total {d['total_length_m']:.1f} m (straight-line MTSP bound "
        f"{d['lower_bound_total_m']:.1f} m, +{gap:.1f} %), longest {d['longest_m']:.1f} m, "
        f"{d['legs_planned']}/{d['legs_total']} legs planned, planned in "
        f"{d['wall_time_s']:.1f} s -> {out / 'mission.json'}"
    )


@guarded
def plan_main(argv=None) -> int:
    from planner.missions import load_mission, plan_mission

    args = build_plan_parser().parse_args(argv)
    setup_logging(args.quiet)
    _check_seed(args.seed)
    if args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out: {args.out} exists and is not a folder")
    mission = load_mission(args.mission)
    log.info(
        "mission: %s on %s: %d targets, %d vehicles, %s",
        mission.name,
        mission.world.name,
        mission.n_targets,
        mission.vehicles,
        mission.objective,
    )
    plan = plan_mission(
        mission,
        seed=args.seed,
        jobs=args.jobs,
        leg_evals=args.leg_evals,
        scheduler=args.scheduler,
        polish=args.polish,
        smooth_evals=args.smooth_evals,
    )
    files = write_plan_outputs(plan, args.out, plots=not args.no_plots)
    write_manifest(
        args.out,
        "ibso mission plan",
        vars(args),
        seed=args.seed,
        extra={"outputs": sorted(p.name for p in files), "feasible": plan.feasible},
    )
    _report(plan, args.out)
    if not plan.feasible:
        print("ibso: warning: a route is NOT certified (feasible: false)", file=sys.stderr)
        return EXIT_INFEASIBLE
    return 0


def build_generate_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="ibso mission generate", description="write a random valid mission file")
    p.add_argument(
        "--world", required=True, help="built-in case name or world file (stored in the mission as given)"
    )
    p.add_argument("--targets", required=True, type=positive_int, help="number of targets")
    p.add_argument("--vehicles", required=True, type=positive_int, help="number of vehicles")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--objective", choices=("minsum", "minmax"), default="minsum")
    p.add_argument("--separation", type=finite(strict=False), default=5.0, help="separation (m), default 5")
    p.add_argument("--speed", type=finite(), default=10.0, help="cruise speed (m/s), default 10")
    p.add_argument(
        "--altitude",
        default="15,80",
        help="LO,HI: targets and depot this many metres above the terrain (default 15,80)",
    )
    p.add_argument("--embed-world", action="store_true", help="write the world object inline")
    p.add_argument("--out", required=True, type=Path, help="mission file to write")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


@guarded
def generate_main(argv=None) -> int:
    from planner.missions.mission import generate_mission, resolve_world, save_mission

    args = build_generate_parser().parse_args(argv)
    setup_logging(args.quiet)
    _check_seed(args.seed)
    if args.out.is_dir():
        raise InputError(f"--out: {args.out} is a folder; give a file name")
    try:
        lo, hi = (float(v) for v in args.altitude.split(","))
    except ValueError:
        raise InputError(f"--altitude: expected LO,HI in metres, got {args.altitude!r}") from None
    if not 0 <= lo <= hi:
        raise InputError(f"--altitude: need 0 <= LO <= HI, got {args.altitude!r}")
    world = resolve_world(args.world, "--world")
    ref = args.world
    if not args.embed_world and Path(args.world).exists():  # relative to the mission file
        import os

        ref = os.path.relpath(Path(args.world).resolve(), args.out.resolve().parent)
    mission = generate_mission(
        world,
        args.targets,
        args.vehicles,
        rng=args.seed,
        objective=args.objective,
        separation_m=args.separation,
        speed_mps=args.speed,
        altitude_m=(lo, hi),
        world_ref=None if args.embed_world else ref,
        name=args.out.stem,
    )
    save_mission(mission, args.out, embed_world=args.embed_world)
    print(
        f"mission {mission.name}: {mission.n_targets} targets, {mission.vehicles} vehicles on "
        f"{world.name} -> {args.out}"
    )
    return 0
