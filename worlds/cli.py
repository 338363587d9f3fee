"""``ibso world COMMAND``: built-in cases, generators, plots, exports, checks.

* ``case NAME --out FILE``                       write a built-in world file
* ``generate --peaks N --threats M --seed S --out FILE`` (or ``--kind circles2d --obstacles N``)
* ``show FILE --png OUT``                        top-down (or 2D) map, plus ``--view 3d``
* ``export FILE --format obj|stl|glb|urdf|geojson --spacing 2 --out DIR``
* ``check FILE``                                 validate and print a summary

Every file command writes only where the user points; folders get a
``manifest.json``.  Errors are one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from kernel.cli import ArgumentParser, count, guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write
from kernel.limits import MAX_OBSTACLES, MAX_PEAKS, MAX_THREATS
from worlds.model import World2D, World3D

__all__ = ["main", "build_parser", "summary"]


def build_parser() -> argparse.ArgumentParser:
    from worlds.cases import CASE_NAMES
    from worlds.mesh import FORMATS

    parser = ArgumentParser(prog="ibso world", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = sub.add_parser("case", help="write a built-in world file")
    p.add_argument("name", choices=CASE_NAMES)
    p.add_argument("--out", type=Path, required=True, help="world file to write (.json)")
    p = sub.add_parser("generate", help="generate a random valid world")
    p.add_argument("--kind", choices=("peaks3d", "circles2d"), default="peaks3d")
    p.add_argument("--peaks", type=count(0, MAX_PEAKS, "peaks"), default=8)
    p.add_argument("--threats", type=count(0, MAX_THREATS, "threats"), default=4)
    p.add_argument("--obstacles", type=count(0, MAX_OBSTACLES, "obstacles"), default=8)
    p.add_argument("--seed", type=count(0), required=True)
    p.add_argument("--safe-distance", type=float, default=None, help="d_s (m)")
    p.add_argument("--out", type=Path, required=True)
    p = sub.add_parser("show", help="plot a world to PNG")
    p.add_argument("file", type=Path)
    p.add_argument("--png", type=Path, required=True)
    p.add_argument("--view", choices=("top", "3d"), default="top")
    p = sub.add_parser("export", help="export meshes (3D) or GeoJSON (2D)")
    p.add_argument("file", type=Path)
    p.add_argument("--format", choices=FORMATS, required=True)
    p.add_argument("--spacing", type=float, default=2.0, help="terrain grid spacing (m)")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p = sub.add_parser("check", help="validate a world file and print a summary")
    p.add_argument("file", type=Path)
    for s in sub.choices.values():
        s.add_argument("--quiet", action="store_true")
    return parser


def summary(world) -> str:
    """A few lines describing a world (for ``check``)."""
    from worlds import geometry

    lines = [
        f"{world.name}: {world.kind}, bounds {list(world.bounds_min)} .. {list(world.bounds_max)}, "
        f"d_s = {world.safe_distance_m:g} m"
    ]
    s, g = np.array(world.start), np.array(world.goal)
    line = s + np.linspace(0.0, 1.0, 2001)[:, None] * (g - s)
    if world.kind == "peaks3d":
        c_end = geometry.clearance(world, np.array([s, g]))
        c_line = geometry.clearance(world, line).min()
        lines.append(
            f"terrain: {len(world.peaks)} peaks, combine={world.combine}, "
            f"k1={world.k1:g}, k2={world.k2:g}, max slope {geometry.max_slope(world):.2f}"
        )
        n_cyl = sum(t.type == "cylinder" for t in world.threats)
        lines.append(f"threats: {n_cyl} cylinders, {len(world.threats) - n_cyl} spheres")
    else:
        c_end = geometry.clearance_2d(world, np.array([s, g]))
        c_line = geometry.segment_clearance_2d(world, s[None], g[None])[0]
        lines.append(f"obstacles: {len(world.obstacles)} circles")
    lines.append(
        f"start {list(world.start)} clearance {c_end[0]:.2f} m; goal {list(world.goal)} "
        f"clearance {c_end[1]:.2f} m"
    )
    lines.append(
        f"straight line: length {np.linalg.norm(g - s):.2f} m, min clearance {c_line:.2f} m "
        f"({'blocked' if c_line < world.safe_distance_m else 'free'})"
    )
    return "\n".join(lines)


def _check_out_file(path: Path, suffix: str) -> None:
    if path.exists() and path.is_dir():
        raise InputError(f"--out {path}: is a directory, expected a file")
    if path.suffix.lower() != suffix:
        raise InputError(f"--out {path}: expected a {suffix} file")


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(args.quiet)
    from worlds import io

    if args.command == "case":
        from worlds.cases import case

        _check_out_file(args.out, ".json")
        io.save(case(args.name), args.out)
        _say(args, f"wrote {args.out}")
    elif args.command == "generate":
        from worlds.generate import generate_circles2d, generate_peaks3d

        _check_out_file(args.out, ".json")
        extra = {} if args.safe_distance is None else {"safe_distance_m": args.safe_distance}
        world: World3D | World2D
        if args.kind == "peaks3d":
            world = generate_peaks3d(args.peaks, args.threats, args.seed, **extra)
        else:
            world = generate_circles2d(args.obstacles, args.seed, **extra)
        io.save(world, args.out)
        _say(args, f"wrote {args.out}")
    elif args.command == "show":
        from worlds.plotting import plot_world, plot_world_3d

        world = io.load(args.file)
        _check_out_file(args.png, ".png")
        fig = plot_world_3d(world) if args.view == "3d" and isinstance(world, World3D) else plot_world(world)
        atomic_write(args.png, lambda p: fig.savefig(p, format="png", dpi=110))
        _say(args, f"wrote {args.png}")
    elif args.command == "export":
        from worlds.mesh import export

        world = io.load(args.file)
        if not args.spacing > 0:
            raise InputError(f"--spacing: must be > 0, got {args.spacing:g}")
        if args.out.exists() and not args.out.is_dir():
            raise InputError(f"--out {args.out}: exists and is not a folder")
        files = export(world, args.format, args.out, args.spacing)
        write_manifest(
            args.out,
            "ibso world export",
            vars(args) | {"file": str(args.file)},
            extra={"files": [f.name for f in files]},
        )
        _say(args, "wrote " + ", ".join(str(f) for f in files))
    else:
        print(summary(io.load(args.file)))
    return 0


def _say(args, text: str) -> None:
    if not args.quiet:
        print(text, file=sys.stderr)
