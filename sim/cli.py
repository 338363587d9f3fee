"""``ibso verify`` and ``ibso run``: the simulation layer's command face.

* ``ibso verify PLAN.json --follower pointmass|quadrotor|ground --speed 10 --out DIR`` flies a
  3D or 2D plan (in the plan's own world, or ``--world``) and writes ``report.json``,
  ``flight.npz`` (the flight log), ``clearance.png``, ``tracking.png`` and ``manifest.json`` into
  DIR.  ``--judge DIR/flight.npz`` judges a saved flight again without flying.  Exit 0 when the
  verification passes, 1 when it fails, 2 on bad input.
* ``ibso run [--world case2] [--out DIR] [--seed 1] [--evals N]`` plans with IBSO
  (:func:`planner.paths.path3d.plan_path`), writes the plan, verifies it with the point mass and the
  quadrotor and prints one summary.  Without ``--out`` it writes into a fresh temporary directory
  and prints its path.  Exit 0 when the plan is feasible and both flights pass, 1 otherwise.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import tempfile
import time
from pathlib import Path

from kernel.cli import ArgumentParser, count, finite, guarded, run_folder, setup_logging, write_manifest
from kernel.files import InputError, atomic_write, atomic_write_json
from kernel.limits import MAX_EVALS

__all__ = ["verify_main", "run_main", "mission_verify_main", "write_report", "load_plan_file"]

log = logging.getLogger(__name__)

EXIT_FAILED = 1
RUN_DEFAULT_WORLD = "case2"
RUN_DEFAULT_EVALS = 6000


def load_plan_file(path):
    """Read a ``plan.json`` (3D or 2D) into a plan object; :class:`InputError` naming the file
    and field."""
    from planner.paths.plan import load_plan

    return load_plan(path)


def _save_figure(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    atomic_write(path, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def write_report(report, out_dir, flight_log: bool = True) -> list[Path]:
    """``report.json``, ``flight.npz`` (with ``flight_log``), ``clearance.png`` and
    ``tracking.png`` into ``out_dir``."""
    from sim.plotting import plot_clearance, plot_tracking

    out_dir = Path(out_dir)
    paths = [atomic_write_json(out_dir / "report.json", report.to_dict())]
    if report.log is not None and flight_log:
        paths.append(report.log.save(out_dir / "flight.npz"))
    if report.log is not None:
        for name, plot in (("clearance.png", plot_clearance), ("tracking.png", plot_tracking)):
            _save_figure(plot(report), out_dir / name)
            paths.append(out_dir / name)
    return paths


def _summary_line(report) -> str:
    verdict = "PASS" if report.passed else "FAIL"
    return (
        f"{report.follower:<9} {verdict}  clearance sim {report.min_clearance_sim_m:8.3f} m  "
        f"analytic {report.min_clearance_analytic_m:8.3f} m  planned "
        f"{report.planned_min_clearance_m:8.3f} m  need >= {report.required_clearance_m:.3f} m  "
        f"|sim-analytic| <= {report.max_discrepancy_m:.3f} m (bound "
        f"{report.discrepancy_bound_m:.3f})  contacts {report.contacts}  tracking RMS "
        f"{report.tracking_rms_m * 100:.2f} cm, max {report.tracking_max_m:.3f} m (tolerance "
        f"{report.tracking_tolerance_m:g} m)  {report.real_time_factor:.0f}x real time"
    )


def _add_flight_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--speed", type=finite(), default=10.0, help="cruise speed (m/s), default 10")
    p.add_argument("--accel", type=finite(), default=3.0, help="acceleration limit (m/s^2), default 3")
    p.add_argument("--spacing", type=finite(), default=None, help="terrain mesh spacing (m), default 2")
    p.add_argument(
        "--accuracy",
        type=finite(),
        default=None,
        help="instead of --spacing: the global mesh height error bound to reach (m)",
    )
    p.add_argument("--heightfield", action="store_true", help="terrain as a heightfield")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def _flight_kwargs(args) -> dict:
    kw = {
        "speed_mps": args.speed,
        "accel_mps2": args.accel,
        "spacing_m": args.spacing,
        "heightfield": args.heightfield,
    }
    if args.accuracy is not None:
        kw["accuracy_m"] = args.accuracy
    return kw


def build_verify_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(prog="ibso verify", description=__doc__.split("\n")[0])
    p.add_argument("plan", type=Path, help="plan.json of ibso plan path3d / path2d")
    p.add_argument(
        "--follower",
        choices=("pointmass", "quadrotor", "ground"),
        default=None,
        help="vehicle (default pointmass for 3D plans, ground for 2D plans)",
    )
    p.add_argument("--radius", type=float, default=None, help="vehicle safety radius (m)")
    p.add_argument(
        "--world",
        default=None,
        help="fly in this world (built-in case or world file; default the plan's own)",
    )
    p.add_argument(
        "--tracking-tolerance",
        type=float,
        default=None,
        help="largest allowed distance from the reference (m; default the radius)",
    )
    p.add_argument(
        "--judge",
        type=Path,
        default=None,
        metavar="LOG",
        help="judge this saved flight log (flight.npz) again instead of flying",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="folder for report.json, flight.npz, PNGs and manifest.json (nothing written without)",
    )
    _add_flight_options(p)
    return p


def _positive_or_none(args, name: str) -> None:
    value = getattr(args, name.replace("-", "_"))
    if value is not None and not (math.isfinite(value) and value > 0):
        raise InputError(f"--{name} must be a positive number, got {value}")


@guarded
def verify_main(argv=None) -> int:
    from sim.flightlog import load_flight_log
    from sim.judge import judge
    from sim.verify import verify

    args = build_verify_parser().parse_args(argv)
    setup_logging(args.quiet)
    for name in ("radius", "tracking-tolerance"):
        _positive_or_none(args, name)
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise InputError(f"--out: {args.out} exists and is not a folder")
    plan = load_plan_file(args.plan)
    world = plan.world if args.world is None else _load_world(args.world)
    if args.judge is not None:
        report = judge(world, plan, load_flight_log(args.judge), tracking_tolerance_m=args.tracking_tolerance)
    else:
        follower = args.follower or ("ground" if plan.kind == "path2d" else "pointmass")
        report = verify(
            world,
            plan,
            follower,
            vehicle_radius_m=args.radius,
            tracking_tolerance_m=args.tracking_tolerance,
            **_flight_kwargs(args),
        )
    if args.out is not None:
        write_report(report, args.out, flight_log=args.judge is None)
        write_manifest(args.out, "ibso verify", vars(args), extra={"passed": report.passed})
    print(_summary_line(report))
    if not report.passed:
        print(f"verification FAILED: {report.reason}; first violation {report.first_violation}")
    return 0 if report.passed else EXIT_FAILED


def build_run_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="ibso run",
        description="plan a 3D path with IBSO, then fly it with the point mass and the quadrotor in PyBullet",
    )
    p.add_argument(
        "--world",
        default=RUN_DEFAULT_WORLD,
        help=f"built-in case name or world file (default {RUN_DEFAULT_WORLD})",
    )
    p.add_argument(
        "--out", type=Path, default=None, help="output folder (default: a fresh temporary directory, printed)"
    )
    p.add_argument("--seed", type=count(0), default=1, help="planner seed (default 1)")
    p.add_argument(
        "--evals",
        type=count(1, MAX_EVALS, "evaluations"),
        default=RUN_DEFAULT_EVALS,
        help=f"planner evaluation budget (default {RUN_DEFAULT_EVALS})",
    )
    p.add_argument(
        "--followers",
        default="pointmass,quadrotor",
        help="comma-separated followers (default pointmass,quadrotor)",
    )
    _add_flight_options(p)
    return p


def _load_world(spec: str):
    from worlds import cases, io

    if spec in cases.CASE_NAMES:
        return cases.case(spec)
    path = Path(spec)
    if not path.exists():
        raise InputError(
            f"--world: {spec!r} is neither a built-in case "
            f"({', '.join(cases.CASE_NAMES)}) nor an existing file"
        )
    return io.load(path)


@guarded
def run_main(argv=None) -> int:
    from planner.paths.path3d import plan_path, write_plan
    from planner.plotting.path3d import save_plan_figures
    from sim.verify import verify
    from worlds.model import World3D

    args = build_run_parser().parse_args(argv)
    setup_logging(args.quiet)
    if args.evals < 1:
        raise InputError(f"--evals must be a positive integer, got {args.evals}")
    followers = [f.strip() for f in args.followers.split(",") if f.strip()]
    if not followers:
        raise InputError(f"--followers: no follower given in {args.followers!r} (pointmass, quadrotor)")
    for f in followers:
        if f not in ("pointmass", "quadrotor"):
            raise InputError(f"--followers: unknown follower {f!r} (pointmass, quadrotor)")
    flight = _flight_kwargs(args)
    world = _load_world(args.world)
    if not isinstance(world, World3D):
        raise InputError(
            f"--world: {args.world!r} is a 2D world; ibso run plans 3D paths "
            "(use ibso plan path2d, then ibso verify)"
        )
    scratch = args.out is None
    out = args.out if not scratch else Path(tempfile.mkdtemp(prefix="ibso-run-"))
    with run_folder(out, "ibso run", vars(args), scratch=scratch):
        t0 = time.perf_counter()
        log.info("run: planning %s with IBSO, %d evaluations, seed %d", world.name, args.evals, args.seed)
        plan = plan_path(world, "ibso", evals=args.evals, rng=args.seed)
        plan_file = write_plan(plan, out / "plan")
        flown = plan.to_plan()
        save_plan_figures(flown, out / "plan")
        reports = []
        for f in followers:
            log.info("run: flying the plan with the %s", f)
            rep = verify(world, flown, f, **flight)
            write_report(rep, out / f"verify-{f}")
            reports.append(rep)
        ok = bool(plan.feasible) and all(r.passed for r in reports)
        write_manifest(
            out,
            "ibso run",
            vars(args),
            seed=args.seed,
            extra={
                "passed": ok,
                "plan": str(plan_file.relative_to(out)),
                "reports": [f"verify-{r.follower}/report.json" for r in reports],
            },
        )
    print(
        f"ibso run: {world.name}, IBSO {plan.n_evals} evaluations (seed {args.seed}): length "
        f"{plan.length_m:.2f} m, min clearance {plan.min_clearance_m:.3f} m "
        f"(d_s {world.safe_distance_m:g} m), {'feasible' if plan.feasible else 'INFEASIBLE'}, "
        f"planned in {plan.wall_time_s:.2f} s"
    )
    for r in reports:
        print("  " + _summary_line(r))
    print(f"{'OK' if ok else 'FAILED'} in {time.perf_counter() - t0:.1f} s; outputs in {out}")
    return 0 if ok else EXIT_FAILED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(verify_main())


def build_mission_verify_parser() -> argparse.ArgumentParser:
    from sim.mission import TARGET_TOLERANCE_M

    p = argparse.ArgumentParser(
        prog="ibso mission verify",
        description="fly every vehicle of a planned mission in one PyBullet scene and judge it",
    )
    p.add_argument("plan", type=Path, help="mission.json of ibso mission plan")
    p.add_argument("--follower", choices=("pointmass", "quadrotor"), default="pointmass")
    p.add_argument(
        "--out", type=Path, default=None, help="folder for report.json (and with --animate, fleet.gif)"
    )
    p.add_argument("--spacing", type=finite(), default=None, help="terrain mesh spacing (m), default 2")
    p.add_argument(
        "--tolerance",
        type=finite(),
        default=TARGET_TOLERANCE_M,
        help=f"target reach tolerance (m), default {TARGET_TOLERANCE_M:g}",
    )
    p.add_argument("--animate", action="store_true", help="write OUT/fleet.gif (needs --out)")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


@guarded
def mission_verify_main(argv=None) -> int:
    from planner.missions.planfile import load_mission_plan
    from sim.mission import verify_mission

    args = build_mission_verify_parser().parse_args(argv)
    setup_logging(args.quiet)
    if args.animate and args.out is None:
        raise InputError("--animate: needs --out (the folder for fleet.gif)")
    plan = load_mission_plan(args.plan)
    report, flog, reports = verify_mission(
        plan, args.follower, spacing_m=args.spacing, target_tolerance_m=args.tolerance, source=str(args.plan)
    )
    if args.out is not None:
        atomic_write_json(args.out / "report.json", report)
        outputs = ["report.json"]
        if args.animate:
            from planner.plotting.missions import animate_fleet

            animate_fleet(plan, flog.t, flog.position, args.out / "fleet.gif")
            outputs.append("fleet.gif")
        write_manifest(
            args.out,
            "ibso mission verify",
            vars(args),
            extra={"passed": report["passed"], "outputs": outputs},
        )
    for rep in reports:
        print(_summary_line(rep))
    print(
        f"mission {'PASS' if report['passed'] else 'FAIL'}: {report['n_reached']}/"
        f"{report['n_targets']} targets within {report['target_tolerance_m']:g} m, min "
        f"separation {report['min_separation_m']:.2f} m (>= {report['separation_m']:g}), fleet "
        f"{report['fleet_duration_s']:.0f} s simulated in {report['fleet_wall_time_s']:.1f} s"
    )
    if not report["passed"]:
        print(f"verification FAILED: {report['reason']}")
    return 0 if report["passed"] else EXIT_FAILED
