"""Generate the 2D map benchmark set: world files + manifest with each map's exact optimum.

    .venv/bin/python scripts/make_maps2d.py                      # results/path2d/maps (220 maps)
    .venv/bin/python scripts/make_maps2d.py --per-family 4 --out /tmp/maps

Map ``k`` of family ``f`` (``worlds.mapset2d.FAMILIES``, index ``i``) is drawn from
``numpy.random.default_rng(root + 1000 i + k)`` by ``worlds.mapset2d.generate_family2d``; a draw
is kept only if the exact optimum (``planner.paths.exact2d``) is finite and stays inside the
rectangle and the SE-line encoding (D = 30) reaches a collision-free path
(``planner.paths.path2d.encoding_optimum``) within ``MAX_ENCODING_GAP`` = 1 % of the exact
optimum, otherwise the next draw of the same stream is taken
(the manifest records the seed and the draw).  The first half of each family is the ``tune``
split (defaults are chosen there), the second half ``test`` (held out).  Output: one world JSON
per map and ``manifest.json`` (family, split, seed, draw, sha256, n_obstacles, d_s, |SE|, exact
optimum, encoding optimum and its gap).
"""
from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

from kernel.cli import guarded, setup_logging
from kernel.files import InputError, atomic_write_json
from planner.paths.exact2d import shortest_path_world
from planner.paths.path2d import SELineProblem, encoding_optimum
from worlds.io import to_dict
from worlds.mapset2d import FAMILIES, MANIFEST_KIND, file_sha256, generate_family2d

log = logging.getLogger("make_maps2d")
REPO = Path(__file__).resolve().parents[1]
DEFAULT_OUT = REPO / "results" / "path2d" / "maps"
MAX_DRAWS = 50
#: a draw whose SE-line encoding cannot come within this many percent of the exact optimum is
#: redrawn: there the gap measures the model (D = 30 lines), not the optimizer (for example an
#: obstacle straight ahead of S within 0.5 m forces the first segment sideways at ~80 degrees)
MAX_ENCODING_GAP = 1.0


def make_map(family: str, seed: int, name: str):
    """The kept draw of one map: (world, exact, encoding optimum, draw index)."""
    gen = np.random.default_rng(seed)
    for draw in range(MAX_DRAWS):
        w = generate_family2d(family, gen, name=name)
        ex = shortest_path_world(w)
        if not (np.isfinite(ex.length_m) and ex.inside_bounds):
            continue
        enc = encoding_optimum(SELineProblem(w, 30), ex)
        if enc.feasible and enc.length_m <= ex.length_m * (1 + MAX_ENCODING_GAP / 100):
            return w, ex, enc, draw
    raise InputError(f"make_maps2d: {name}: no usable draw in {MAX_DRAWS}")


def map_seed(root: int, family: str, k: int) -> int:
    return int(root) + 1000 * FAMILIES.index(family) + int(k)


def build(out: Path, per_family: int, root: int) -> dict:
    entries = []
    out.mkdir(parents=True, exist_ok=True)
    for fam in FAMILIES:
        for k in range(per_family):
            name = f"{fam}-{k:03d}"
            seed = map_seed(root, fam, k)
            t0 = time.perf_counter()
            w, ex, enc, draw = make_map(fam, seed, name)
            path = atomic_write_json(out / f"{name}.json", to_dict(w), indent=None)
            se = float(np.hypot(*np.subtract(w.goal, w.start)))
            entries.append({"name": name, "family": fam,
                            "split": "tune" if k < per_family // 2 else "test",
                            "seed": seed, "draw": draw, "file": path.name,
                            "sha256": file_sha256(path), "n_obstacles": len(w.obstacles),
                            "safe_distance_m": w.safe_distance_m, "se_length_m": se,
                            "optimum_m": ex.length_m, "encoding_optimum_m": enc.length_m,
                            "encoding_gap_percent": 100 * (enc.length_m / ex.length_m - 1),
                            "detour_percent": 100 * (ex.length_m / se - 1)})
            log.info("%s: %d circles, d_s %.2f, optimum %.3f m (+%.1f %% over |SE|), encoding "
                     "+%.3f %%, draw %d, %.2f s", name, len(w.obstacles), w.safe_distance_m,
                     ex.length_m, entries[-1]["detour_percent"],
                     entries[-1]["encoding_gap_percent"], draw, time.perf_counter() - t0)
    manifest = {"kind": MANIFEST_KIND, "schema_version": 1, "root_seed": root,
                "per_family": per_family, "families": list(FAMILIES), "n_lines": 30,
                "max_encoding_gap_percent": MAX_ENCODING_GAP,
                "generator": "worlds.mapset2d.generate_family2d (scripts/make_maps2d.py)",
                "maps": entries}
    atomic_write_json(out / "manifest.json", manifest)
    return manifest


@guarded
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--per-family", type=int, default=44, help="maps per family")
    ap.add_argument("--seed", type=int, default=12_000, help="root seed")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    setup_logging(args.quiet)
    if args.per_family < 2:
        raise InputError("--per-family must be >= 2")
    m = build(args.out, args.per_family, args.seed)
    gaps = np.array([e["encoding_gap_percent"] for e in m["maps"]])
    print(f"{args.out}: {len(m['maps'])} maps; encoding gap mean {gaps.mean():.3f} %, "
          f"max {gaps.max():.3f} %")
    return 0


if __name__ == "__main__":
    sys.exit(main())
