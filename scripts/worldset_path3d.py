"""The 3D benchmark world set -> results/path3d/worldset/ (world files, references, manifest).

The worlds come from :func:`worlds.benchset.benchmark_specs` (one root seed; the built-in cases
are two of them).  For each world: its file ``worlds/<label>.json``; its certified reference
length (:func:`planner.paths.reference3d.reference_length`: 10 m grid route (20 m on ``sum``
worlds, whose exact clearance is ~50x slower) + projected elastic band of 400 vertices moved with
the fast clearance field, certified with the exact clearance by Lipschitz bisection) with the band's relaxed lower estimate; a proven lower
bound (:func:`planner.paths.reference3d.proven_lower_bound`).  The case references are the ones
of ``results/path3d/reference.json`` (same method, plus the benchmark's best routes as starts).
``--extra-routes FILE.json`` (``{label: [route (k, 3), ...]}``) adds band starts, e.g. the
shortest routes a benchmark found; a reference only ever gets shorter and stays certified.

Per-world references are cached under ``refs/`` (an interrupted run resumes).

    nice .venv/bin/python scripts/worldset_path3d.py --out results/path3d/worldset
    nice .venv/bin/python scripts/worldset_path3d.py --out results/path3d/holdout --n 14 --seed 3031 --no-cases
"""
from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from kernel.cli import setup_logging, write_manifest
from kernel.files import InputError, atomic_write_json, atomic_write_text

log = logging.getLogger("worldset_path3d")


def world_reference(world, extra_routes=()) -> dict:
    from planner.paths.reference3d import proven_lower_bound, reference_length

    t0, c0 = time.perf_counter(), time.process_time()
    from worlds.field import field_for

    # the sum rule's exact clearance is ~50x slower: a coarser grid route there; the bands move
    # with the fast field (its optimistic error added to their targets), and the result is
    # certified with the exact clearance
    coarse = world.combine == "sum"
    try:
        ref = reference_length(world, grid_spacings=(20.0,) if coarse else (10.0,),
                               extra_routes=extra_routes, field=field_for(world))
    except InputError:
        if not coarse:
            raise
        # a 20 m lattice can miss a narrow free passage: the 10 m one
        ref = reference_length(world, grid_spacings=(10.0,), extra_routes=extra_routes,
                               field=field_for(world))
    lb, kind = proven_lower_bound(world)
    d = {k: (None if isinstance(v, float) and not np.isfinite(v) else v)
         for k, v in ref.to_dict().items()}
    d["points"] = np.round(ref.points, 4).tolist()
    return {**d, "proven_lower_m": lb, "proven_lower_kind": kind,
            "time_s": time.perf_counter() - t0, "cpu_s": time.process_time() - c0}


def _f(v) -> str:
    return "-" if v is None or not np.isfinite(v) else f"{v:.2f}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=Path, default=Path("results/path3d/worldset"))
    p.add_argument("--n", type=int, default=38, help="generated worlds (plus case1, case2)")
    p.add_argument("--seed", type=int, default=2026)
    p.add_argument("--no-cases", action="store_true",
                   help="generated worlds only (e.g. a holdout batch with another --seed)")
    p.add_argument("--extra-routes", type=Path, default=None)
    p.add_argument("--only", default=None, help="comma-separated labels to (re)compute")
    p.add_argument("--recompute", action="store_true",
                   help="recompute every reference (the shorter certified one is kept)")
    p.add_argument("--quiet", action="store_true")
    args = p.parse_args(argv)
    setup_logging(args.quiet)
    import worlds
    from planner.paths.reference3d import proven_lower_bound
    from worlds.benchset import benchmark_specs, benchmark_world, spec_label

    out = args.out
    (out / "worlds").mkdir(parents=True, exist_ok=True)
    (out / "refs").mkdir(parents=True, exist_ok=True)
    extra = json.loads(args.extra_routes.read_text()) if args.extra_routes else {}
    only = set(args.only.split(",")) if args.only else None
    case_refs_path = Path("results/path3d/reference.json")
    case_refs = json.loads(case_refs_path.read_text()) if case_refs_path.exists() else {}
    rows = []
    cases = () if args.no_cases else ("case1", "case2")
    for spec in benchmark_specs(args.n, args.seed, cases=cases):
        label = spec_label(spec)
        w = benchmark_world(spec)
        worlds.save(w, out / "worlds" / f"{label}.json")
        ref_path = out / "refs" / f"{label}.json"
        old = json.loads(ref_path.read_text()) if ref_path.exists() else None
        if "case" in spec and label in case_refs and old is None:
            lb, kind = proven_lower_bound(w)
            old = {**case_refs[label], "proven_lower_m": lb, "proven_lower_kind": kind,
                   "cpu_s": None, "source": str(case_refs_path)}
            atomic_write_json(ref_path, old)
        routes = [np.asarray(r, float) for r in extra.get(label, [])]
        if only and label not in only:
            if old is None:
                continue                  # not asked for, not computed yet: left out
        elif old is None or only or routes or args.recompute:
            if (routes or args.recompute) and old is not None:
                routes.append(np.asarray(old["points"], float))
            try:
                new = world_reference(w, routes)
            except InputError as e:  # no route on either lattice: the world is left out
                log.warning("%s: left out (%s)", label, e)
                continue
            if old is not None and old["length_m"] <= new["length_m"]:
                log.info("%s: kept %.2f m (new %.2f m)", label, old["length_m"], new["length_m"])
            else:
                old = new
                atomic_write_json(ref_path, new)
                log.info("%s: reference %.2f m (relaxed %s, proven lower %.2f %s) in %.0f s",
                         label, new["length_m"], _f(new["lower_m"]), new["proven_lower_m"],
                         new["proven_lower_kind"], new["time_s"])
        n_sph = sum(t.type == "sphere" for t in w.threats)
        n_full = sum(t.type == "cylinder" and t.z_max >= w.bounds_max[2] for t in w.threats)
        rows.append({"label": label, "file": f"worlds/{label}.json", "spec": spec,
                     "combine": w.combine, "peaks": len(w.peaks), "threats": len(w.threats),
                     "spheres": n_sph, "full_height_cylinders": n_full,
                     "start_z_m": w.start[2], "goal_z_m": w.goal[2],
                     "straight_m": float(np.linalg.norm(np.subtract(w.goal, w.start))),
                     "reference_m": old["length_m"], "relaxed_lower_m": old["lower_m"],
                     "proven_lower_m": old["proven_lower_m"],
                     "proven_lower_kind": old["proven_lower_kind"], "ref_start": old.get("start"),
                     "ref_cpu_s": old.get("cpu_s")})
    md = ["| world | combine | peaks | threats (spheres, full-height) | start z | goal z | "
          "straight m | reference m | relaxed lower m | proven lower m | proven by |",
          "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['label']} | {r['combine']} | {r['peaks']} | {r['threats']} "
                  f"({r['spheres']}, {r['full_height_cylinders']}) | {r['start_z_m']:.0f} | "
                  f"{r['goal_z_m']:.0f} | {r['straight_m']:.1f} | {r['reference_m']:.2f} | "
                  f"{_f(r['relaxed_lower_m'])} | {r['proven_lower_m']:.2f} | "
                  f"{r['proven_lower_kind']} |")
    atomic_write_text(out / "worldset.md", "\n".join(md) + "\n")
    write_manifest(out, "scripts/worldset_path3d.py", vars(args), seed=args.seed,
                   extra={"n_generated": args.n, "cases": list(cases), "worlds": rows})
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
