"""The 3D benchmark world set and the generator options it uses."""
from __future__ import annotations

import numpy as np

from worlds.benchset import benchmark_specs, benchmark_world, spec_label
from worlds.generate import _sum_top_bound, generate_peaks3d
from worlds.geometry import clearance, terrain_height


def test_specs_cover_the_issue_ranges_and_are_seeded():
    specs = benchmark_specs()
    assert specs == benchmark_specs() and specs != benchmark_specs(seed=1)
    assert len(specs) >= 40 and {"case": "case1"} in specs and {"case": "case2"} in specs
    gen = [s["gen"] for s in specs if "gen" in s]
    assert {g["params"]["combine"] for g in gen} == {"max", "sum"}
    assert all(6 <= g["n_peaks"] <= 24 and 0 <= g["n_threats"] <= 12 for g in gen)
    assert len({spec_label(s) for s in specs}) == len(specs)


def test_full_height_cylinders_and_lifted_ends():
    w = generate_peaks3d(8, 6, rng=4, full_height_fraction=1.0, sphere_fraction=0.0,
                         start_z=(0.0, 0.05), goal_z=(0.9, 0.95), lift_ends=True)
    top = w.bounds_max[2]
    assert all(t.type == "cylinder" and t.z_max == top for t in w.threats)
    for i, a in enumerate(w.threats):                   # kept apart: the plane stays connected
        for b in w.threats[i + 1:]:
            assert np.hypot(a.x - b.x, a.y - b.y) >= a.r + b.r + 2 * w.safe_distance_m + 10.0
    ground = terrain_height(w, np.array([w.start[:2]]))[0]
    assert w.start[2] >= ground + 1.5 * w.safe_distance_m - 1e-9    # raised above the terrain
    assert clearance(w, np.array([w.start, w.goal])).min() >= w.safe_distance_m


def test_sum_worlds_stay_under_the_top_limit():
    spec = next(s for s in benchmark_specs() if "gen" in s
                and s["gen"]["params"]["combine"] == "sum")
    w = benchmark_world(spec)
    assert w.combine == "sum"
    bound = _sum_top_bound(w)
    assert bound <= w.bounds_max[2] - 2 * w.safe_distance_m
    xy = np.random.default_rng(0).uniform(0, 500, (20000, 2))
    assert terrain_height(w, xy).max() <= bound                 # the bound bounds


def test_default_threats_stay_below_the_top_limit():
    w = generate_peaks3d(6, 6, rng=7)
    limit = w.bounds_max[2] - 2 * w.safe_distance_m
    assert all((t.z_max if t.type == "cylinder" else t.z + t.r) <= limit + 1e-9
               for t in w.threats)
