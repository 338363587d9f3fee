"""``ibso plan SUBCOMMAND``: the planner layer's command face.

Subcommands live in their own modules (imported lazily), each exposing
``add_arguments(parser)`` and ``run(args) -> int``:

* ``function`` - one optimizer on one benchmark function (``planner.commands.function``)
* ``compare``  - all optimizers on the 10 functions at a small budget, a table
* ``path2d``   - the paper's SE-line 2D obstacle-avoidance model (``planner.commands.path2d``)
* ``path3d``   - a cubic B-spline UAV path over a peak/threat world (``planner.commands.path3d``)
* ``export``   - a 3D plan as CSV, GeoJSON, QGroundControl .plan or QGC WPL 110
"""

from __future__ import annotations

import argparse
import importlib

from kernel.cli import ArgumentParser, guarded, setup_logging

SUBCOMMANDS = {
    "function": ("planner.commands.function", "one optimizer on one benchmark function"),
    "compare": ("planner.commands.compare", "all optimizers on the 10 benchmark functions, a table"),
    "path2d": ("planner.commands.path2d", "2D obstacle-avoidance path (SE-line model)"),
    "path3d": ("planner.commands.path3d", "3D UAV path as a cubic B-spline"),
    "export": ("planner.commands.export", "export a 3D plan: csv, geojson, qgc-plan, qgc-wpl"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(prog="ibso plan", description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    for name, (module, help_) in SUBCOMMANDS.items():
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name != module:
                raise
            continue  # not built yet
        p = sub.add_parser(name, help=help_, description=help_)
        p.add_argument("--quiet", action="store_true", help="no progress on stderr")
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging(getattr(args, "quiet", False))
    return args._run(args)
