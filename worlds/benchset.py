"""The 3D benchmark world set: seeded generated worlds that nobody tuned on, plus the cases.

:func:`benchmark_specs` draws, from one seed, the parameters of ``n`` generated worlds: the
combine rule alternates (``max``, ``sum``), 6-24 peaks, 0-12 threats (cylinders and spheres;
about half of the worlds have some full-height cylinders, which give a provable lower bound),
start and goal heights drawn over most of the box height.  The ``sum`` worlds use lower peaks
(60 m to ``clip(3000 m / n_peaks, 120, 220)``) so that the summed terrain stays under the box top.  :func:`benchmark_world` builds one
world from its spec; ``{"case": name}`` specs are the built-in cases.  The specs are plain JSON
(they go into the set's manifest), so a world can be rebuilt from the manifest alone.
"""

from __future__ import annotations

from typing import cast

import numpy as np

from worlds.model import World3D

__all__ = ["benchmark_specs", "benchmark_world", "spec_label"]


def benchmark_specs(n_generated: int = 38, seed: int = 2026, cases=("case1", "case2")) -> list[dict]:
    """Specs of the benchmark set: the cases first, then ``n_generated`` generated worlds."""
    gen = np.random.default_rng(seed)
    specs: list[dict] = [{"case": c} for c in cases]
    for i in range(n_generated):
        combine = "max" if i % 2 == 0 else "sum"
        params = {
            "combine": combine,
            "sphere_fraction": round(float(gen.uniform(0.2, 0.5)), 3),
            "full_height_fraction": float(gen.choice([0.0, 0.5])),
            "start_z": [0.05, 0.6],
            "goal_z": [0.05, 0.8],
            "lift_ends": True,
        }
        n_peaks = int(gen.integers(6, 25))
        if combine == "sum":
            params["height_m"] = [60.0, float(np.clip(3000.0 / n_peaks, 120.0, 220.0))]
        specs.append(
            {
                "gen": {
                    "n_peaks": n_peaks,
                    "n_threats": int(gen.integers(0, 13)),
                    "seed": int(seed * 10 + i),
                    "params": params,
                }
            }
        )
    return specs


def spec_label(spec: dict) -> str:
    """A short file-name safe label, e.g. ``g07-sum-p12-t5``."""
    if "case" in spec:
        return spec["case"]
    g = spec["gen"]
    tag = g.get("label") or f"s{g['seed']}"
    return f"{tag}-{g.get('params', {}).get('combine', 'max')}-p{g['n_peaks']}-t{g['n_threats']}"


def benchmark_world(spec: dict) -> World3D:
    """The world of one spec (``{"case": name}`` or ``{"gen": {n_peaks, n_threats, seed,
    params}}``, params passed to :func:`worlds.generate.generate_peaks3d`)."""
    if "case" in spec:
        from worlds.cases import case

        return cast(World3D, case(spec["case"]))
    from worlds.generate import generate_peaks3d

    g = spec["gen"]
    params = {k: (tuple(v) if isinstance(v, list) else v) for k, v in g.get("params", {}).items()}
    return generate_peaks3d(int(g["n_peaks"]), int(g["n_threats"]), rng=int(g["seed"]), **params)
