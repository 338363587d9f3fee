"""Fast clearance field (worlds.field) against the exact geometry -> results/worlds/field.md/.json.

Sections: build (CPU time, grid, memory; 500 m boxes of both combine rules and a 2 km box),
throughput (points/s, one core, CPU time, best of 3), error (the field against the exact
distance at points near the terrain, by distance band, with the stated bound; node errors over
band nodes), plan time (``plan_path`` with ``clearance="field"`` and ``"exact"``, default
budget, the field's build counted separately), figures (``save_plan_figures`` per plan).

    nice .venv/bin/python scripts/bench_field.py --out results/worlds
"""
from __future__ import annotations

import argparse
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from kernel.files import atomic_write_json, atomic_write_text  # noqa: E402


def worlds_list():
    import worlds
    from worlds.generate import generate_peaks3d

    # sum worlds with the world set's peak heights (60 m to clip(3000 m / n, 120, 220)): the
    # generator keeps the summed terrain under the box top, which taller peaks cannot
    out = [("case1", worlds.case("case1")), ("case2", worlds.case("case2")),
           ("gen-sum-p12-s1", generate_peaks3d(12, 4, 1, combine="sum", height_m=(60.0, 220.0))),
           ("gen-max-p24-s3", generate_peaks3d(24, 8, 3, combine="max")),
           ("gen-sum-p24-s4", generate_peaks3d(24, 8, 4, combine="sum", height_m=(60.0, 125.0)))]
    return out


def big_world():
    """A 2 km box: 48 peaks of the same kind (the generator's sizes), 500 m tall."""
    from worlds.generate import generate_peaks3d

    return generate_peaks3d(48, 8, 5, bounds_max=(2000.0, 2000.0, 500.0))


def cpu(fn, reps=3):
    best, out = np.inf, None
    for _ in range(reps):
        t = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t)
    return best, out


def near_points(w, n, rng, lo_m=-5.0, hi_m=30.0):
    from worlds import geometry

    lo, hi = np.asarray(w.bounds_min, float), np.asarray(w.bounds_max, float)
    xy = lo[:2] + rng.random((n, 2)) * (hi[:2] - lo[:2])
    p = np.column_stack([xy, geometry.terrain_height(w, xy) + rng.uniform(lo_m, hi_m, n)])
    return p[(p[:, 2] >= lo[2]) & (p[:, 2] <= hi[2])]


def section_build(rows_w, big):
    from worlds.field import ClearanceField

    rows = []
    for name, w in rows_w + [("2km-max-p48", big)]:
        t, f = cpu(lambda w=w: ClearanceField(w), reps=2 if name != "2km-max-p48" else 1)
        rows.append({"world": name, "combine": w.combine, "box_m": w.bounds_max[0] - w.bounds_min[0],
                     "h_m": round(f.h, 3), "grid": "x".join(map(str, f.shape)),
                     "band_nodes": f.n_band, "MB": round(f.nbytes / 1e6, 1), "build_cpu_s": round(t, 3)})
    return rows


def section_throughput(rows_w):
    from worlds import geometry
    from worlds.field import field_for

    rows = []
    rng = np.random.default_rng(0)
    for name, w in rows_w:
        f = field_for(w)
        lo, hi = np.asarray(w.bounds_min, float), np.asarray(w.bounds_max, float)
        box = lo + rng.random((1_000_000, 3)) * (hi - lo)
        near = near_points(w, 1_000_000, rng)
        for label, P in (("random in box", box), ("near terrain (-5..30 m)", near)):
            t, _ = cpu(lambda f=f, P=P: f.clearance(P))
            q = P[:5000]
            te, _ = cpu(lambda w=w, q=q: geometry.clearance(w, q, max_distance=w.safe_distance_m + 5),
                        reps=1)
            rows.append({"world": name, "combine": w.combine, "points": label,
                         "threats": len(w.threats), "field_Mpts_s": round(P.shape[0] / t / 1e6, 2),
                         "exact_kpts_s": round(q.shape[0] / te / 1e3, 1),
                         "speedup": round((P.shape[0] / t) / (q.shape[0] / te), 0)})
    return rows


def section_error(rows_w, n=20000):
    from worlds import geometry
    from worlds.field import field_for

    rows, node_rows = [], []
    rng = np.random.default_rng(1)
    for name, w in rows_w:
        f = field_for(w)
        P = near_points(w, n, rng)
        ex = geometry.terrain_clearance(w, P)[0]
        F = f.terrain(P)
        D = np.clip(ex, -f.below_m, f.cap_m)
        pess, opt = f.error_bound(ex)
        err = F - D
        for lo_d, hi_d in ((0.0, f.h * np.sqrt(3)), (f.h * np.sqrt(3), 8.0), (8.0, 12.0),
                           (12.0, f.cap_m)):
            s = (ex >= lo_d) & (ex < hi_d)
            if not s.any():
                continue
            far = s & (ex >= f.h * np.sqrt(3))
            rows.append({"world": name, "combine": w.combine, "d_m": f"{lo_d:.1f}-{hi_d:.1f}",
                         "points": int(s.sum()),
                         "median_abs_m": float(np.median(np.abs(err[s]))),
                         "p95_abs_m": float(np.percentile(np.abs(err[s]), 95)),
                         "max_optimistic_m": float(max(err[s].max(), 0.0)),
                         "max_pessimistic_m": float(max(-err[s].min(), 0.0)),
                         "bound_optimistic_m": float(opt[s].min()),
                         "over_bound": int((err[s] > opt[s] + 1e-9).sum()
                                           + (far.any() and (err[far] < -pess[far] - 1e-9).sum()))})
        # node errors: band nodes above the terrain, against the exact distance
        v = f.values.reshape(-1)
        idx = np.flatnonzero((v > f.h * np.sqrt(3)) & (v < f.cap_m - 1e-3))
        idx = rng.choice(idx, min(20000, idx.size), replace=False)
        nx, ny, nz = f.shape
        i, r = np.divmod(idx, ny * nz)
        j, k = np.divmod(r, nz)
        nodes = f.origin + f.h * np.column_stack([i, j, k])
        e = v[idx] - geometry.terrain_clearance(w, nodes)[0]
        node_rows.append({"world": name, "combine": w.combine, "nodes": int(idx.size),
                          "p50_m": float(np.median(e)), "p99_m": float(np.percentile(e, 99)),
                          "p99.9_m": float(np.percentile(e, 99.9)), "max_m": float(e.max()),
                          "min_m": float(e.min()), "share_over_0.01_m": float((e > 0.01).mean())})
    return rows, node_rows


def section_plans(rows_w, seeds, exact_seeds):
    from planner.paths.path3d import plan_path
    from planner.plotting.path3d import save_plan_figures
    from worlds import field as wfield

    rows, fig_times = [], []
    for name, w in rows_w[:3]:
        wfield._cached.cache_clear()
        t = time.process_time()
        wfield.field_for(w)
        build = time.process_time() - t
        for mode, ss in (("field", seeds), ("exact", exact_seeds)):
            for s in ss:
                t = time.process_time()
                w0 = time.perf_counter()
                plan = plan_path(w, "ibso", rng=s, problem_options={"clearance": mode})
                rows.append({"world": name, "combine": w.combine, "clearance": mode, "seed": s,
                             "plan_cpu_s": time.process_time() - t,
                             "wall_s": time.perf_counter() - w0,
                             "field_build_cpu_s": build if mode == "field" else 0.0,
                             "length_m": plan.length_m, "feasible": plan.feasible})
                if mode == "field":
                    pl = plan.to_plan()
                    d = tempfile.mkdtemp()
                    t = time.process_time()
                    save_plan_figures(pl, d)
                    fig_times.append(time.process_time() - t)
    return rows, fig_times


def summarize_plans(rows):
    out = []
    keys = sorted({(r["world"], r["combine"], r["clearance"]) for r in rows},
                  key=lambda k: (k[0], k[2] != "exact"))
    for wk, comb, mode in keys:
        rs = [r for r in rows if (r["world"], r["combine"], r["clearance"]) == (wk, comb, mode)]
        t = np.array([r["plan_cpu_s"] for r in rs])
        L = np.array([r["length_m"] for r in rs if r["feasible"]])
        out.append({"world": wk, "combine": comb, "clearance": mode, "runs": len(rs),
                    "feasible": int(sum(r["feasible"] for r in rs)),
                    "plan_cpu_median_s": float(np.median(t)), "plan_cpu_max_s": float(t.max()),
                    "field_build_cpu_s": float(rs[0]["field_build_cpu_s"]),
                    "length_median_m": float(np.median(L)) if L.size else None})
    return out


def md_table(rows, fmt=None):
    if not rows:
        return "(none)\n"
    cols = list(rows[0])
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = []
        for c in cols:
            v = r[c]
            if isinstance(v, float):
                cells.append(f"{v:.2e}" if (v != 0 and abs(v) < 1e-2) else f"{v:.3f}")
            else:
                cells.append("-" if v is None else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results/worlds"))
    ap.add_argument("--seeds", type=int, default=5, help="plans per world with the field")
    ap.add_argument("--exact-seeds", type=int, default=2, help="plans per world, exact clearance")
    args = ap.parse_args(argv)
    import os

    ws = worlds_list()
    t0 = time.perf_counter()
    res = {"machine": f"{platform.machine()}, Python {platform.python_version()}, numpy "
                      f"{np.__version__}, load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores",
           "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    res["build"] = section_build(ws, big_world())
    res["throughput"] = section_throughput(ws)
    res["error"], res["nodes"] = section_error(ws)
    plans, figs = section_plans(ws, list(range(1, args.seeds + 1)),
                                list(range(1, args.exact_seeds + 1)))
    res["plans"] = plans
    res["plan_summary"] = summarize_plans(plans)
    res["figures"] = {"plans": len(figs), "median_cpu_s": float(np.median(figs)),
                      "max_cpu_s": float(np.max(figs)), "first_cpu_s": float(figs[0])}
    res["wall_s"] = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "field.json", res)
    md = [f"# Clearance field (worlds.field)\n\n{res['date']}, {res['machine']}; CPU times "
          "(time.process_time) on a shared machine.\n",
          "## Build\n", md_table(res["build"]),
          "## Throughput\n\nOne call on 1,000,000 points (field) or 5,000 points (exact, "
          "max_distance = d_s + 5 m), best of 3, CPU time.\n", md_table(res["throughput"]),
          "## Error against the exact distance\n\nField terrain value minus the exact distance "
          "(clipped to the field's range) at points 5 m below to 30 m above the terrain, by "
          "exact distance band; `bound_optimistic_m` is the stated bound at the band's far end "
          "(smallest in the band); `over_bound` counts points outside the stated bound.\n",
          md_table(res["error"]),
          "## Node error\n\nNode value minus the exact distance at band nodes above "
          "h sqrt(3) (20,000 sampled per world).\n", md_table(res["nodes"]),
          "## Plan time\n\n`plan_path(world, 'ibso')` at the default budget; `plan_cpu` "
          "includes the exact certification; the field is built once per world "
          "(`field_build_cpu_s`, not in `plan_cpu`).\n", md_table(res["plan_summary"]),
          "## Figures\n\n`save_plan_figures` per plan (three PNGs), CPU time.\n",
          md_table([{"plans": res["figures"]["plans"],
                     "first_in_process_s": res["figures"]["first_cpu_s"],
                     "median_s": res["figures"]["median_cpu_s"],
                     "max_s": res["figures"]["max_cpu_s"]}])]
    atomic_write_text(args.out / "field.md", "\n".join(md))
    print(f"wrote {args.out / 'field.md'} in {res['wall_s']:.0f} s")


if __name__ == "__main__":
    main()
