"""Benchmark of the worlds layer -> results/worlds/ (bench.json, bench.md, bench.png).

* clearance throughput (points/s) on the built-in 3D cases: random points in the box and
  path-like points (samples around the reference shortest path), exact and with
  ``max_distance = 2 d_s + 50``;
* accuracy of the terrain distance against a brute-force reference (1 m surface grid +
  Nelder-Mead polishing from the 6 nearest samples) for points 0-80 m above the terrain;
* terrain mesh build time, measured height error (200k random points) and the bound, at
  5, 2 and 1 m spacing for the 500 m worlds.

Usage: ``nice python scripts/bench_worlds.py [--quick] [--out results/worlds]``
"""
from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

import worlds
from worlds import geometry, mesh, reference, search
from kernel.files import atomic_write, atomic_write_json, atomic_write_text


def best_time(fn, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def mesh_error(w, spacing, pts):
    return mesh.mesh_height(w, spacing, pts) - geometry.terrain_height(w, pts)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/worlds"))
    ap.add_argument("--quick", action="store_true", help="fewer points (a smoke run)")
    ap.add_argument("--cases-only", action="store_true", help="only the case checks (cases.md)")
    args = ap.parse_args(argv)
    if args.cases_only:
        args.out.mkdir(parents=True, exist_ok=True)
        print(case_checks(args.out))
        return
    rng = np.random.default_rng(2026)
    n_tp = 20_000 if args.quick else 100_000
    n_acc = 20 if args.quick else 100
    res = {"machine": platform.platform(), "processor": platform.processor() or platform.machine(),
           "python": platform.python_version(), "numpy": np.__version__,
           "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
           "throughput": [], "accuracy": [], "mesh": []}
    for name in ("case1", "case2"):
        w = worlds.case(name)
        ref = search.grid_shortest_path(w, 12.5)
        box = rng.uniform(w.bounds_min, w.bounds_max, (n_tp, 3))
        along = search._resample(ref.points, ref.length_m / n_tp)[:n_tp]
        path_like = along + rng.normal(0.0, 15.0, along.shape)
        for label, P in (("random in box", box), ("around a path (sigma 15 m)", path_like)):
            for md in (None, 2 * w.safe_distance_m + 50):
                t = best_time(lambda: geometry.clearance(w, P, max_distance=md))
                res["throughput"].append({"case": name, "points": label, "max_distance_m": md,
                                          "n": len(P), "seconds": t, "points_per_s": len(P) / t})
        P = rng.uniform(w.bounds_min, w.bounds_max, (n_acc * 50, 3))
        Z = geometry.terrain_height(w, P[:, :2])
        P[:, 2] = Z + rng.uniform(0.0, 80.0, len(P))
        P = P[:n_acc]
        d, _, _ = geometry.terrain_clearance(w, P)
        t = time.perf_counter()
        b = reference.brute_terrain_distance(w, P, grid_m=1.0)
        res["accuracy"].append({"case": name, "n": n_acc, "max_abs_error_m": float(np.abs(d - b).max()),
                                "max_ours_minus_ref_m": float((d - b).max()),
                                "brute_force_seconds": time.perf_counter() - t})
        pts = rng.uniform(0, 500, (200_000, 2))
        mesh.terrain_mesh(w, 50.0)          # warm-up (imports trimesh)
        for spacing in (5.0, 2.0, 1.0):
            t = time.perf_counter()
            m = mesh.terrain_mesh(w, spacing)
            build = time.perf_counter() - t
            err = mesh_error(w, spacing, pts)
            res["mesh"].append({"case": name, "spacing_m": spacing, "n_faces": len(m.faces),
                                "build_seconds": build, "max_abs_error_m": float(np.abs(err).max()),
                                "max_below_m": float(max(0.0, -err.min())),
                                "bound_m": mesh.height_error_bound(w, spacing),
                                "bound_below_m": mesh.height_error_bound_below(w, spacing)})
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "bench.json", res)
    atomic_write_text(args.out / "bench.md", to_markdown(res))
    plot(res, args.out / "bench.png")
    print(to_markdown(res))


def case_checks(out: Path, spacing: float = 10.0) -> str:
    """Reference shortest paths of case1/case2 and the effect of removing each obstacle."""
    import dataclasses

    rows = []
    for name in ("case1", "case2"):
        w = worlds.case(name)
        s, g = np.array(w.start), np.array(w.goal)
        line = s + np.linspace(0, 1, 4001)[:, None] * (g - s)
        base = search.grid_shortest_path(w, spacing)
        rec = {"case": name, "straight_m": float(np.linalg.norm(g - s)),
               "straight_min_clearance_m": float(geometry.clearance(w, line).min()),
               "reference_m": base.length_m, "grid_m": base.grid_length_m, "removed": []}
        for kind in ("peaks", "threats"):
            items = getattr(w, kind)
            for i in range(len(items)):
                r = search.grid_shortest_path(dataclasses.replace(w, **{kind: items[:i] + items[i + 1:]}), spacing)
                rec["removed"].append({"what": f"{kind[:-1]} {i}", "reference_m": r.length_m,
                                       "grid_m": r.grid_length_m})
        rows.append(rec)
    atomic_write_json(out / "cases.json", rows)
    md = [f"# built-in cases: reference shortest paths (grid {spacing:g} m + taut string)\n"]
    for r in rows:
        md.append(f"## {r['case']}: straight {r['straight_m']:.1f} m (min clearance "
                  f"{r['straight_min_clearance_m']:.1f} m), reference path {r['reference_m']:.1f} m, "
                  f"grid optimum {r['grid_m']:.1f} m\n")
        md += ["| removed | reference (m) | change (m) | grid optimum change (m) |", "|---|---|---|---|"]
        for x in r["removed"]:
            md.append(f"| {x['what']} | {x['reference_m']:.1f} | {x['reference_m'] - r['reference_m']:+.1f} | "
                      f"{x['grid_m'] - r['grid_m']:+.1f} |")
        md.append("")
    text = "\n".join(md) + "\n"
    atomic_write_text(out / "cases.md", text)
    return text


def to_markdown(res) -> str:
    out = [f"# worlds benchmark\n\n{res['date_utc']} UTC, {res['machine']}, Python {res['python']}, "
           f"numpy {res['numpy']} (2 shared cores; times are best of 3)\n",
           "## clearance throughput\n", "| case | points | max_distance (m) | points/s |", "|---|---|---|---|"]
    for r in res["throughput"]:
        md = "exact" if r["max_distance_m"] is None else f"{r['max_distance_m']:g}"
        out.append(f"| {r['case']} | {r['points']} | {md} | {r['points_per_s']:,.0f} |")
    out += ["\n## terrain distance vs brute force (points 0-80 m above the terrain)\n",
            "| case | points | max abs error (m) | max (ours - reference) (m) |", "|---|---|---|---|"]
    for r in res["accuracy"]:
        out.append(f"| {r['case']} | {r['n']} | {r['max_abs_error_m']:.2e} | {r['max_ours_minus_ref_m']:.2e} |")
    out += ["\n## terrain mesh (500 x 500 m)\n",
            "| case | spacing (m) | faces | build (s) | max abs error (m) | bound (m) | max below (m) | bound below (m) |",
            "|---|---|---|---|---|---|---|---|"]
    for r in res["mesh"]:
        out.append(f"| {r['case']} | {r['spacing_m']:g} | {r['n_faces']:,} | {r['build_seconds']:.3f} | "
                   f"{r['max_abs_error_m']:.3f} | {r['bound_m']:.3f} | {r['max_below_m']:.4f} | "
                   f"{r['bound_below_m']:.4f} |")
    return "\n".join(out) + "\n"


def plot(res, path):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    ax1, ax2 = fig.add_subplot(121), fig.add_subplot(122)
    labels = [f"{r['case']}\n{r['points'].split(' (')[0]}\n"
              f"{'exact' if r['max_distance_m'] is None else 'md=' + format(r['max_distance_m'], 'g')}"
              for r in res["throughput"]]
    ax1.bar(range(len(labels)), [r["points_per_s"] for r in res["throughput"]])
    ax1.set_xticks(range(len(labels)), labels, fontsize=6)
    ax1.set_ylabel("clearance points / s")
    for name, mk in (("case1", "o"), ("case2", "s")):
        rows = [r for r in res["mesh"] if r["case"] == name]
        sp = [r["spacing_m"] for r in rows]
        ax2.loglog(sp, [r["max_abs_error_m"] for r in rows], mk + "-", label=f"{name} measured |err|")
        ax2.loglog(sp, [r["bound_m"] for r in rows], mk + "--", label=f"{name} bound")
        ax2.loglog(sp, [max(r["max_below_m"], 1e-6) for r in rows], mk + ":", label=f"{name} measured below")
    ax2.set_xlabel("mesh spacing (m)")
    ax2.set_ylabel("height error (m)")
    ax2.legend(fontsize=6)
    fig.tight_layout()
    atomic_write(path, lambda p: fig.savefig(p, format="png", dpi=110))


if __name__ == "__main__":
    main()
