"""``ibso plan export PLAN.json --format csv|geojson|qgc-plan|qgc-wpl --out FILE``.

Writes FILE atomically and records the export in ``manifest.json`` of FILE's folder: a new
manifest when there is none, otherwise the existing one (e.g. the plan's own) keeps its content
and gains an entry in its ``exports`` list.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

from kernel.files import InputError, atomic_write_json

log = logging.getLogger(__name__)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from planner.paths.exports import FORMATS

    parser.add_argument("plan", type=Path, help="a plan.json written by ibso plan path3d")
    parser.add_argument("--format", required=True, choices=FORMATS, help="output format")
    parser.add_argument(
        "--origin",
        default=None,
        help="LAT,LON,ALT of the world origin (degrees, degrees, m AMSL); "
        "default PX4 SITL home 47.397742,8.545594,488",
    )
    parser.add_argument(
        "--spacing", type=float, default=25.0, help="waypoint spacing along the curve in metres (default 25)"
    )
    parser.add_argument(
        "--frame",
        type=int,
        default=3,
        choices=(0, 3),
        help="QGC altitude frame: 3 relative to home (default), 0 AMSL",
    )
    parser.add_argument("--out", required=True, type=Path, help="output file")


def run(args: argparse.Namespace) -> int:
    from kernel.cli import write_manifest
    from planner.paths.exports import DEFAULT_ORIGIN, export_plan, parse_origin
    from planner.paths.plan import BSplinePlan, load_plan

    origin = DEFAULT_ORIGIN if args.origin is None else parse_origin(args.origin)
    if args.out.is_dir():
        raise InputError(f"--out: {args.out} is a folder; give a file name")
    plan = load_plan(args.plan, kind="path3d")
    if not isinstance(plan, BSplinePlan):  # cannot happen: a path3d plan is a BSplinePlan
        raise InputError(f"{args.plan}: field 'kind': expected a B-spline plan, got {type(plan).__name__}")
    # the folder's manifest is checked before anything is written (an error leaves no file)
    manifest = args.out.parent / "manifest.json"
    old = None
    if manifest.exists() or manifest.is_symlink():
        if not manifest.is_file():
            raise InputError(f"{manifest}: exists and is not a file; not overwriting it")
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
        except (json.JSONDecodeError, UnicodeDecodeError, RecursionError):
            old = None
        if not isinstance(old, dict):
            raise InputError(f"{manifest}: exists but is not a JSON object; not overwriting it")
    path = export_plan(plan, args.format, args.out, spacing_m=args.spacing, origin=origin, frame=args.frame)
    entry = {
        "command": "ibso plan export",
        "plan": str(args.plan),
        "format": args.format,
        "file": path.name,
        "origin": list(origin),
        "spacing_m": args.spacing,
        "frame": args.frame,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if old is not None:
        old.setdefault("exports", []).append(entry)
        atomic_write_json(manifest, old)
    else:
        write_manifest(
            path.parent,
            "ibso plan export",
            {k: v for k, v in vars(args).items() if not k.startswith("_")},
            extra={"exports": [entry]},
        )
    log.info("export: %s -> %s", args.format, path)
    return 0
