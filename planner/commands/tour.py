"""``ibso tour validate|solve``: the TSP/MTSP command face (thin wrappers over the library).

``ibso tour validate INSTANCE TOUR [--salesmen M --depot 1 --objective minsum|minmax]
[--min-size K --max-size K --optimum V] [--json]`` exits 0 when the solution is valid, 1 when it
is not (every reason listed), 2 when an input cannot be read.

``ibso tour solve INSTANCE [--salesmen M --objective minsum|minmax] --optimizer ibso|pso|aco|local-search
--seed S [--time-limit T | --evals N] --out TOUR`` writes the tour (TSPLIB ``.tour``; for MTSP the
LKH-3 form with depot copies, or ``{"routes": ...}`` when TOUR ends in ``.json``), a PNG next to
it and ``manifest.json`` in its folder.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path

from kernel.cli import ArgumentParser, count, fail, finite, guarded, setup_logging, write_manifest
from kernel.files import InputError, atomic_write, atomic_write_json
from kernel.limits import MAX_EVALS, MAX_TIME_S
from planner.tours.tsplib import TsplibError, format_tour, read_tsp
from planner.tours.validate import (
    gap_percent,
    known_value,
    read_solution,
    solution_problems,
    validate_routes,
)

__all__ = ["main", "validate_main", "solve_main", "build_parser"]

log = logging.getLogger(__name__)
EXIT_VALID, EXIT_INVALID, EXIT_UNREADABLE = 0, 1, 2


def _positive_int(text: str) -> int:
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {v}")
    return v


def _positive_float(text: str) -> float:
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def build_parser() -> argparse.ArgumentParser:
    parser = ArgumentParser(prog="ibso tour", description="TSP/MTSP: validate and solve")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    v = sub.add_parser("validate", help="check a tour or MTSP route set, print its length and gap")
    v.add_argument("instance", type=Path, help="TSPLIB .tsp file")
    v.add_argument("tour", type=Path, help='TSPLIB .tour, LKH-3 MTSP tour or JSON {"routes": ...}')
    v.add_argument(
        "--salesmen",
        type=_positive_int,
        default=None,
        help="expected number of routes (default: from the file)",
    )
    v.add_argument("--depot", type=_positive_int, default=1, help="1-based depot (default 1)")
    v.add_argument("--objective", choices=("minsum", "minmax"), default="minsum")
    v.add_argument("--min-size", type=_positive_int, default=None, help="fewest cities per route")
    v.add_argument("--max-size", type=_positive_int, default=None, help="most cities per route")
    v.add_argument("--optimum", type=finite(0.0), default=None, help="reference value for the gap")
    v.add_argument("--json", action="store_true", help="print a JSON report")
    s = sub.add_parser("solve", help="solve a TSP or MTSP and write the tour and a PNG")
    s.add_argument("instance", type=Path, help="TSPLIB .tsp file")
    s.add_argument("--salesmen", type=_positive_int, default=1)
    s.add_argument("--objective", choices=("minsum", "minmax"), default="minsum")
    s.add_argument("--optimizer", choices=("ibso", "pso", "aco", "local-search"), default="ibso")
    s.add_argument("--seed", type=count(0), default=None)
    g = s.add_mutually_exclusive_group()
    g.add_argument("--time-limit", type=finite(0.0, MAX_TIME_S), default=None, help="seconds")
    g.add_argument(
        "--evals", type=count(1, MAX_EVALS, "evaluations"), default=None, help="exact evaluation budget"
    )
    s.add_argument("--out", type=Path, required=True, help="tour file to write (.tour or .json)")
    s.add_argument("--no-plot", action="store_true", help="do not write the PNG")
    s.add_argument("--json", action="store_true", help="print a JSON summary")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return parser


def validate_main(args) -> int:
    try:
        inst = read_tsp(args.instance)
        routes = read_solution(args.tour, inst, args.salesmen, args.depot)
        if args.depot > inst.dimension:
            raise InputError(f"--depot {args.depot} outside 1..{inst.dimension}")
        v = validate_routes(
            inst,
            routes,
            args.salesmen,
            args.depot,
            args.objective,
            args.min_size,
            args.max_size,
            args.optimum,
        )
        extra = solution_problems(args.tour, inst)
        if extra:  # readable, but not a tour of this instance: invalid (exit 1), not unreadable
            v = dataclasses.replace(v, valid=False, errors=extra + list(v.errors))
    except (InputError, TsplibError, OSError, UnicodeDecodeError) as exc:
        if args.json:
            print(json.dumps({"valid": False, "errors": [" ".join(str(exc).split())], "unreadable": True}))
        return fail(" ".join(str(exc).split()), EXIT_UNREADABLE)
    if args.json:
        print(json.dumps(v.to_dict()))
        return EXIT_VALID if v.valid else EXIT_INVALID
    head = (
        f"{'valid' if v.valid else 'INVALID'}: {args.tour} for {inst.name} "
        f"({inst.dimension} cities, {len(v.routes)} route{'s' if len(v.routes) != 1 else ''})"
    )
    print(head)
    for e in v.errors:
        print(f"  - {e}")
    if v.length is not None:
        parts = [f"length {v.length}"]
        if len(v.routes) > 1:
            parts.append(f"longest {v.longest}")
        if v.optimum is not None:
            kind = "optimum" if v.salesmen == 1 else "best known"
            parts.append(
                f"{kind} {v.optimum:g} ({v.objective})" if v.salesmen > 1 else f"{kind} {v.optimum:g}"
            )
            if v.gap_percent is not None:
                parts.append(f"gap {v.gap_percent:.2f} %")
        print("  " + ", ".join(parts))
    return EXIT_VALID if v.valid else EXIT_INVALID


def solve_main(args) -> int:
    from planner.tours.solve import solve

    setup_logging(args.quiet)
    out = args.out
    if out.is_dir():  # checked before the work, not after it
        raise InputError(f"--out: {out} is a folder; give a tour file (.tour or .json)")
    if out.parent.exists() and not out.parent.is_dir():
        raise InputError(f"--out: {out.parent} is not a folder")
    inst = read_tsp(args.instance)
    budget = {}
    if args.time_limit is not None:
        budget["time_limit_s"] = args.time_limit
    if args.evals is not None:
        budget["evals"] = args.evals
    log.info(
        "solving %s (%d cities, %d salesmen, %s) with %s",
        inst.name,
        inst.dimension,
        args.salesmen,
        args.objective,
        args.optimizer,
    )
    res = solve(inst, args.optimizer, args.salesmen, args.objective, rng=args.seed, **budget)
    out = args.out
    routes1 = [[c + 1 for c in r] for r in res.routes]
    comment = f"{res.optimizer} seed {res.seed} length {res.length}" + (
        f" longest {res.longest} salesmen {res.salesmen}" if res.salesmen > 1 else ""
    )
    if out.suffix.lower() == ".json":
        atomic_write_json(
            out,
            {
                "instance": inst.name,
                "salesmen": res.salesmen,
                "depot": 1,
                "objective": res.objective,
                "routes": routes1,
                "length": res.length,
                "longest": res.longest,
            },
        )
    else:
        n = inst.dimension
        seq = [1]
        for k, r in enumerate(routes1):
            if k:
                seq.append(n + k)
            seq.extend(r)
        text = format_tour([seq], f"{inst.name}.{res.length}.tour", comment)
        atomic_write(out, lambda p: p.write_text(text, encoding="utf-8"))
    files = [out.name]
    if not args.no_plot:
        from planner.plotting.tours import plot_routes

        fig = plot_routes(inst, res.routes, res.depot, title=f"{inst.name} {res.optimizer}: {comment}")
        png = out.with_suffix(".png")
        atomic_write(png, lambda p: fig.savefig(p, dpi=110, format="png"))
        import matplotlib.pyplot as plt

        plt.close(fig)
        files.append(png.name)
    ref = known_value(inst.name, res.salesmen, res.objective)
    gap = gap_percent(res.value, ref)
    write_manifest(
        out.parent,
        "ibso tour solve",
        vars(args) | {"out": str(out)},
        res.seed,
        {
            "files": files,
            "value": res.value,
            "length": res.length,
            "longest": res.longest,
            "n_evals": res.n_evals,
            "wall_time_s": res.wall_time_s,
            "reference": ref,
            "gap_percent": gap,
        },
    )
    summary = {
        "instance": inst.name,
        "optimizer": res.optimizer,
        "salesmen": res.salesmen,
        "objective": res.objective,
        "value": res.value,
        "length": res.length,
        "longest": res.longest,
        "reference": ref,
        "gap_percent": gap,
        "n_evals": res.n_evals,
        "wall_time_s": round(res.wall_time_s, 3),
        "out": str(out),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        gap_txt = f" (reference {ref}, gap {gap:.2f} %)" if gap is not None else ""
        print(
            f"{res.optimizer} {inst.name}: {res.objective} {res.value}{gap_txt}, "
            f"{res.n_evals} evaluations, {res.wall_time_s:.2f} s -> {out}"
        )
    return 0


@guarded
def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.command == "validate":
        return validate_main(args)
    return solve_main(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
