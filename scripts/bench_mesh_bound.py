"""Terrain mesh error bound against spacing, both combine rules, before and after (issue 13).

* before: the regular grid (``worlds.mesh.terrain_mesh``) and its stated bound
  (``height_error_bound``: metres at the creases between peaks for ``combine="max"``);
* after: the tight adaptive mesh (``worlds.terrain_mesh.adaptive_terrain``: crease vertices and
  local refinement to a 0.1 m two-sided bound) on the same base spacing.

For each: stated bound (two-sided and below), where the largest bound is, the measured height
error on random points plus points inside the faces of largest bound (creases), faces, vertices,
build time (CPU and wall), and for the tight mesh at 2 m the PyBullet load time (CPU and wall,
cut into bodies within PyBullet's direct limits).  Worlds: case1 and case2 with their own
``max`` and with ``sum``, and 6 generated worlds (10 peaks, seeds 0-5) at 2 m for the
distribution.

Usage: ``nice python scripts/bench_mesh_bound.py [--quick] [--out results/worlds]``
-> ``mesh_bound.json``, ``mesh_bound.md``.
"""
from __future__ import annotations

import argparse
import dataclasses
import platform
import time
from pathlib import Path

import numpy as np

import worlds
from kernel.files import atomic_write_json, atomic_write_text
from worlds import geometry, mesh
from worlds.generate import generate_peaks3d
from worlds.terrain_mesh import adaptive_terrain


def _timed(fn):
    c, t = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c, time.perf_counter() - t


def _crease_points(tm, rng, n_max=20_000):
    """Random points inside the faces with the largest bounds (where peaks meet)."""
    top = np.argsort(tm.face_bound_m)[-n_max:]
    p = tm.vertices[tm.faces[top]][:, :, :2]
    w = rng.dirichlet(np.ones(3), size=len(top))
    return np.einsum("fk,fkd->fd", w, p)


def measure(w, spacing, rng, n_pts, load=False) -> list[dict]:
    rows = []
    lo, hi = np.array(w.bounds_min[:2]), np.array(w.bounds_max[:2])
    pts = rng.uniform(lo, hi, (n_pts, 2))
    m, cpu, wall = _timed(lambda: mesh.terrain_mesh(w, spacing))
    err = mesh.mesh_height(w, spacing, pts) - geometry.terrain_height(w, pts)
    rows.append({"mesh": "grid (before)", "faces": len(m.faces), "vertices": len(m.vertices),
                 "build_cpu_s": cpu, "build_wall_s": wall,
                 "bound_m": float(mesh.height_error_bound(w, spacing)),
                 "bound_below_m": float(mesh.height_error_bound_below(w, spacing)),
                 "where_xy": None, "max_abs_error_m": float(np.abs(err).max()),
                 "max_below_m": float(max(0.0, -err.min()))})
    tm, cpu, wall = _timed(lambda: adaptive_terrain(w, spacing))
    P = np.vstack([pts, _crease_points(tm, rng)])
    err = tm.height(P) - geometry.terrain_height(w, P)
    row = {"mesh": "tight (after)", "faces": len(tm.faces), "vertices": len(tm.vertices),
           "build_cpu_s": cpu, "build_wall_s": wall, "bound_m": tm.bound_m,
           "bound_below_m": tm.bound_below_m, "where_xy": list(tm.where_xy),
           "max_abs_error_m": float(np.abs(err).max()), "max_below_m": float(max(0.0, -err.min())),
           "levels": np.bincount(tm.levels.ravel()).tolist()}
    if load:
        from sim.scene import Simulation

        with Simulation() as sim:
            (bodies, method), cpu, wall = _timed(lambda: sim.add_terrain_chunks(tm))
        row.update({"load_cpu_s": cpu, "load_wall_s": wall, "bodies": len(bodies),
                    "load_method": method})
    rows.append(row)
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/worlds"))
    ap.add_argument("--quick", action="store_true", help="fewer points and spacings (a smoke run)")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(2026)
    n_pts = 20_000 if args.quick else 100_000
    spacings = (5.0, 2.0) if args.quick else (10.0, 5.0, 2.0, 1.0)
    with open("/proc/loadavg") as fh:
        load_before = fh.read().split()[0]
    res = {"machine": platform.platform(), "python": platform.python_version(),
           "numpy": np.__version__, "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
           "load_average_1min": float(load_before), "target_m": 0.1, "cases": [], "generated": []}
    for name in ("case1", "case2"):
        for combine in ("max", "sum"):
            w = dataclasses.replace(worlds.case(name), combine=combine)
            for spacing in spacings:
                for r in measure(w, spacing, rng, n_pts, load=spacing == 2.0):
                    res["cases"].append({"case": name, "combine": combine, "spacing_m": spacing, **r})
                    print(res["cases"][-1], flush=True)
    for seed in range(2 if args.quick else 6):
        for combine in ("max", "sum"):
            w = dataclasses.replace(generate_peaks3d(10, 3, seed), combine=combine)
            for r in measure(w, 2.0, rng, n_pts // 4):
                res["generated"].append({"seed": seed, "combine": combine, **r})
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(args.out / "mesh_bound.json", res)
    atomic_write_text(args.out / "mesh_bound.md", to_markdown(res))
    print(to_markdown(res))


def _stats(v):
    v = np.asarray(v, dtype=float)
    return f"{np.median(v):.3f} / {np.quantile(v, 0.95):.3f} / {v.max():.3f}"


def to_markdown(res) -> str:
    out = [f"# terrain mesh error bound\n\n{res['date_utc']} UTC, {res['machine']}, Python "
           f"{res['python']}, numpy {res['numpy']}; target {res['target_m']:g} m; load average "
           f"{res['load_average_1min']:g} on 2 shared cores when it started (wall times are "
           "inflated by it; CPU times are the process's own)\n",
           "## bound against spacing, before (regular grid) and after (tight mesh)\n",
           "| case | combine | spacing (m) | mesh | faces | vertices | stated bound (m) | "
           "bound below (m) | largest at (x, y) | measured max abs (m) | measured max below (m) | "
           "build CPU (s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        at = "-" if r["where_xy"] is None else f"({r['where_xy'][0]:.1f}, {r['where_xy'][1]:.1f})"
        out.append(f"| {r['case']} | {r['combine']} | {r['spacing_m']:g} | {r['mesh']} | "
                   f"{r['faces']:,} | {r['vertices']:,} | {r['bound_m']:.3f} | "
                   f"{r['bound_below_m']:.3f} | {at} | {r['max_abs_error_m']:.3f} | "
                   f"{r['max_below_m']:.4f} | {r['build_cpu_s']:.2f} |")
    out += ["\n## tight mesh at 2 m: build and PyBullet load\n",
            "| case | combine | faces | vertices | bodies | build CPU (s) | build wall (s) | "
            "load CPU (s) | load wall (s) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in res["cases"]:
        if "load_cpu_s" in r:
            out.append(f"| {r['case']} | {r['combine']} | {r['faces']:,} | {r['vertices']:,} | "
                       f"{r['bodies']} | {r['build_cpu_s']:.2f} | {r['build_wall_s']:.2f} | "
                       f"{r['load_cpu_s']:.2f} | {r['load_wall_s']:.2f} |")
    n = len({g["seed"] for g in res["generated"]})
    out += [f"\n## generated worlds at 2 m ({n} worlds, 10 peaks): median / p95 / worst\n",
            "| combine | mesh | stated bound (m) | measured max abs (m) | faces (thousands) | "
            "build CPU (s) |", "|---|---|---|---|---|---|"]
    for combine in ("max", "sum"):
        for kind in ("grid (before)", "tight (after)"):
            g = [r for r in res["generated"] if r["combine"] == combine and r["mesh"] == kind]
            if g:
                out.append(f"| {combine} | {kind} | {_stats([r['bound_m'] for r in g])} | "
                           f"{_stats([r['max_abs_error_m'] for r in g])} | "
                           f"{_stats([r['faces'] / 1000 for r in g])} | "
                           f"{_stats([r['build_cpu_s'] for r in g])} |")
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    main()
