"""Node error of the clearance field (worlds.field) on the 3D benchmark set -> results/worlds/field_nodes.md/.json.

For every world, the field's value minus the exact terrain distance
(``worlds.geometry.terrain_clearance``) at the band nodes above the terrain whose value is in
the planner-relevant range ``[0, cap_m)`` (``cap_m = d_s + 5``, below ``2 d_s``): every such
node on ``max`` worlds; a seeded sample of ``--sum-sample`` nodes on ``sum`` worlds (the exact
``sum`` distance costs ~0.7 ms per point).  Counts of nodes with error above ``NODE_TOL_M``
(optimistic side: field farther than the truth), max error, and the build's CPU time.
Resumable: one JSON per world under ``--cache``.

    /tmp/tools/heavy .venv/bin/python scripts/field_nodes.py --out results/worlds
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kernel.files import atomic_write_json, atomic_write_text  # noqa: E402


def measure(spec, sum_sample: int, builds_n: int = 2, seed: int = 0) -> dict:
    from worlds import geometry
    from worlds.benchset import benchmark_world, spec_label
    from worlds.field import NODE_TOL_M, ClearanceField

    w = benchmark_world(spec)
    builds = []
    for _ in range(builds_n):
        t = time.process_time()
        f = ClearanceField(w)
        builds.append(time.process_time() - t)
    v = f.values.reshape(-1)
    idx = np.flatnonzero((v >= 0) & (v < f.cap_m - 1e-3))
    n_rel = int(idx.size)
    if w.combine == "sum" and idx.size > sum_sample:
        idx = np.sort(np.random.default_rng(seed).choice(idx, sum_sample, replace=False))
    nx, ny, nz = f.shape
    i, r = np.divmod(idx, ny * nz)
    j, k = np.divmod(r, nz)
    P = f.origin + f.h * np.column_stack([i, j, k])
    ex = geometry.terrain_clearance(w, P, max_distance=f.cap_m + 1.0)[0]
    keep = ex < f.cap_m  # the node's true value is inside the clipped range
    e = v[idx][keep] - ex[keep]
    Pk, dk = P[keep], ex[keep]
    far = dk >= f.h * np.sqrt(3)  # every corner of a cell around a point at d >= 2 h sqrt 3
    mid = far & (np.abs(dk - w.safe_distance_m) <= f.h * np.sqrt(3))
    worst = np.argsort(-e)[:5]
    return {
        "world": spec_label(spec),
        "combine": w.combine,
        "h_m": round(f.h, 3),
        "build_cpu_s": round(min(builds), 3),
        "relevant_nodes": n_rel,
        "checked": int(e.size),
        "over_tol": int((e > NODE_TOL_M).sum()),
        "over_tol_share": float((e > NODE_TOL_M).mean()) if e.size else 0.0,
        "over_0.05_m": int((e > 0.05).sum()),
        "over_0.05_far": int((e[far] > 0.05).sum()),
        "max_m": float(e.max()) if e.size else 0.0,
        "max_far_m": float(e[far].max()) if far.any() else 0.0,
        "over_tol_far": int((e[far] > NODE_TOL_M).sum()),
        "max_near_ds_m": float(e[mid].max()) if mid.any() else 0.0,
        "min_m": float(e.min()) if e.size else 0.0,
        "p99.9_m": float(np.percentile(e, 99.9)) if e.size else 0.0,
        "worst": [[*map(float, Pk[q]), float(dk[q]), float(e[q])] for q in worst],
    }


def md_table(rows):
    cols = [c for c in rows[0] if c != "worst"]
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        out.append(
            "| " + " | ".join(f"{r[c]:.3g}" if isinstance(r[c], float) else str(r[c]) for c in cols) + " |"
        )
    return "\n".join(out) + "\n"


def main(argv=None):
    from worlds.benchset import benchmark_specs, spec_label
    from worlds.field import NODE_TOL_M

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/worlds"))
    ap.add_argument("--cache", type=Path, default=None, help="per-world JSON (resume)")
    ap.add_argument("--generated", type=int, default=8, help="generated worlds of the set")
    ap.add_argument("--sum-sample", type=int, default=8000)
    ap.add_argument("--name", default="field_nodes", help="output file stem")
    ap.add_argument("--builds", type=int, default=2, help="builds per world (CPU time: the best)")
    args = ap.parse_args(argv)
    cache = args.cache or args.out / "field_nodes_cache"
    cache.mkdir(parents=True, exist_ok=True)
    rows = []
    for spec in benchmark_specs()[: 2 + args.generated]:
        fp = cache / f"{spec_label(spec)}.json"
        if fp.exists():
            rows.append(json.loads(fp.read_text()))
            continue
        r = measure(spec, args.sum_sample, args.builds)
        atomic_write_json(fp, r)
        rows.append(r)
        print(r["world"], r["over_tol"], f"{r['max_m']:.3f}", r["build_cpu_s"], flush=True)
    summ = {}
    for comb in ("max", "sum"):
        rs = [r for r in rows if r["combine"] == comb]
        if rs:
            b = np.array([r["build_cpu_s"] for r in rs])
            summ[comb] = {
                "worlds": len(rs),
                "checked": sum(r["checked"] for r in rs),
                "over_tol": sum(r["over_tol"] for r in rs),
                "over_0.05_m": sum(r.get("over_0.05_m", 0) for r in rs),
                "over_0.05_far": sum(r.get("over_0.05_far", 0) for r in rs),
                "max_m": max(r["max_m"] for r in rs),
                "over_tol_far": sum(r["over_tol_far"] for r in rs),
                "max_far_m": max(r["max_far_m"] for r in rs),
                "max_near_ds_m": max(r["max_near_ds_m"] for r in rs),
                "build_cpu_median_s": float(np.median(b)),
                "build_cpu_p95_s": float(np.percentile(b, 95)),
                "build_cpu_max_s": float(b.max()),
            }
    res = {
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "node_tol_m": NODE_TOL_M,
        "rows": rows,
        "summary": summ,
    }
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / f"{args.name}.json", res)
    md = [
        f"# Clearance field: node error on the benchmark set\n\n{res['date']}; CPU times on a "
        f"shared machine (best of {args.builds} build(s)).  Node value minus exact terrain distance at band "
        f"nodes above the terrain with exact distance below cap_m (every node on max worlds, "
        f"{args.sum_sample} sampled on sum worlds); `over_tol`: error > NODE_TOL_M = "
        f"{NODE_TOL_M} m (optimistic side); `_far`: nodes with exact distance >= h sqrt 3 "
        "(the only corners of the cells around points at d >= 2 h sqrt 3); `max_near_ds_m`: "
        "nodes within h sqrt 3 of d_s.\n",
        "## Summary\n",
        md_table([{"combine": c, **s} for c, s in summ.items()]),
        "## Per world\n",
        md_table(rows),
    ]
    atomic_write_text(args.out / f"{args.name}.md", "\n".join(md))
    print(f"wrote {args.out / args.name}.md")


if __name__ == "__main__":
    main()
