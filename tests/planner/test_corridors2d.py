"""Corridor stages around the SE-line optimizer (planner.paths.corridors2d)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from kernel.files import InputError
from planner.paths.corridors2d import STAGES, CorridorSettings, SideSignature, corridor_candidates, shorten
from planner.paths.exact2d import shortest_path_world
from planner.paths.path2d import SELineProblem, check_path, plan_path2d
from worlds.model import Circle, World2D

# five circles around the straight line: the corridor that stays nearest to it (weaving between
# the circles near x = 65) is about 5 % longer than the optimum, which swings wider
TRAP = World2D("trap", (0, 0), (100, 100),
               tuple(Circle(*c) for c in [(71.4, 63.5, 5.1), (68.2, 46.5, 9.8), (32.4, 58.3, 9.4),
                                          (66.1, 39.3, 6.2), (65.1, 57.9, 6.3)]),
               (5.0, 50.0), (95.0, 50.0), 0.5)


@pytest.fixture(scope="module")
def trap():
    p = SELineProblem(TRAP, 30)
    return p, shortest_path_world(TRAP)


def test_the_trap_map_best_corridor_is_not_the_one_nearest_the_straight_line(trap):
    p, ex = trap
    X, lengths = corridor_candidates(p, 6)
    assert len(X) >= 2 and np.all(np.diff(lengths) >= -1e-9)     # shortest first
    sig = SideSignature(p)
    sides = sig.of(X)
    assert len({s.tobytes() for s in sides}) == len(X)            # distinct corridors
    best = sig.of(p.encode(ex.polyline))[0]
    near = int(np.argmin(np.abs(X).mean(axis=1)))
    assert not np.array_equal(sides[near], best)
    x, _ = shorten(p, X[near], 200)
    c = check_path(TRAP, p.decode(x))
    assert c["feasible"] and c["length_m"] > 1.02 * ex.length_m


def test_a_seeded_small_budget_plan_finds_the_best_corridor(trap):
    _, ex = trap
    plan = plan_path2d(TRAP, "ibso", 2000, rng=7, reference=False)
    assert plan.feasible
    assert plan.length_m <= 1.01 * ex.length_m
    assert plan.result.n_evals + plan.polish_evals <= 2000
    stages = plan.hyper["corridors"]["stages"]
    assert set(STAGES) <= set(stages) and stages["graph_seeds"]["corridors"] >= 2


@pytest.mark.parametrize("off", STAGES + ("all",))
def test_a_stage_switched_off_still_gives_a_valid_collision_free_plan(off):
    s = CorridorSettings.off() if off == "all" else replace(CorridorSettings(), **{off: False})
    plan = plan_path2d(TRAP, "ibso", 800, rng=3, reference=False, corridors=s)
    W = plan.waypoints
    assert plan.feasible and check_path(TRAP, W)["feasible"]
    assert np.array_equal(W[0], TRAP.start) and np.array_equal(W[-1], TRAP.goal)
    assert plan.result.n_evals + (plan.polish_evals or 0) <= 800
    assert plan.hyper["corridors"]["stages"][off]["on"] is False if off != "all" else True


def test_the_stages_act(trap):
    """Each switch changes what runs: its evaluations are zero when off, positive when on."""
    p, _ = trap
    from planner.paths.corridors2d import corridor_search
    on = corridor_search(p, "ibso", 800, rng=1)
    for stage in ("lamarck", "polish"):
        off = corridor_search(p, "ibso", 800, rng=1,
                              settings=replace(CorridorSettings(), **{stage: False}))
        assert on.stages[stage]["evals"] > 0 and off.stages[stage]["evals"] == 0
    assert on.stages["graph_seeds"]["corridors"] >= 2
    nog = corridor_search(p, "ibso", 800, rng=1,
                          settings=replace(CorridorSettings(), graph_seeds=False))
    assert "corridors" not in nog.stages["graph_seeds"]


def test_shorten_keeps_to_its_budget_and_never_lengthens_a_collision_free_path(trap):
    p, ex = trap
    x0 = p.encode(ex.polyline) * 1.05                 # a wider path in the best corridor
    t0 = p.evaluate_terms(x0[None])
    for cap in (5, 17, 60):
        x, n = shorten(p, x0, 200, max_evals=cap)
        assert n <= cap
        t = p.evaluate_terms(x[None])
        if t0["min_clearance_m"][0] >= TRAP.safe_distance_m:
            assert t["length_m"][0] <= t0["length_m"][0] + 1e-12
    x, n = shorten(p, x0, 200)
    assert check_path(TRAP, p.decode(x))["feasible"]
    assert check_path(TRAP, p.decode(x))["length_m"] <= 1.01 * ex.length_m


def test_side_signature_tells_above_from_below():
    w = World2D("one", (0, 0), (100, 100), (Circle(50, 50, 10),), (5.0, 50.0), (95.0, 50.0), 0.0)
    p = SELineProblem(w, 30)
    sig = SideSignature(p)
    bump = 15 * np.sin(np.pi * p.x_local / p.frame.length_m)
    up, down = sig.of(np.vstack([bump, -bump]))
    assert up.tolist() == [True] and down.tolist() == [False]
    Q = np.column_stack([np.r_[0, p.x_local, p.frame.length_m], np.r_[0, bump, 0]])
    assert sig.of_polyline(Q).tolist() == [True]


def test_settings_parse_and_reject():
    s = CorridorSettings.parse("lamarck=off,rounds=1,seed_share=0.25")
    assert not s.lamarck and s.rounds == 1 and s.seed_share == 0.25 and s.graph_seeds
    assert CorridorSettings.parse("off") == CorridorSettings.off()
    assert CorridorSettings.parse("on") == CorridorSettings()
    for bad in ("lamarck", "speed=3", "rounds=0", "lamarck=maybe", "rounds=x", "seed_share=2"):
        with pytest.raises(InputError):
            CorridorSettings.parse(bad)
