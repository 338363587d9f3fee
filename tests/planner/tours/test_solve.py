"""Solvers return valid tours, respect budgets exactly, reproduce with a seed, and find optima."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from planner.tours.solve import solve
from planner.tours.tsplib import Instance, read_tsp
from planner.tours.validate import route_lengths, validate_routes


@pytest.fixture(scope="module")
def inst():
    rng = np.random.default_rng(11)
    return Instance.from_coords(rng.uniform(0, 500, (18, 2)).round(), name="rand18")


def _valid(inst, res):
    v = validate_routes(inst, [[c + 1 for c in r] for r in res.routes], salesmen=res.salesmen,
                        objective=res.objective)
    assert v.valid, v.errors
    assert (v.length, v.longest) == (res.length, res.longest)
    assert res.route_lengths == route_lengths(inst.weights, res.routes).tolist()


CASES = [(opt, m, obj) for opt in ("ibso", "pso", "aco")
         for m, obj in ((1, "minsum"), (3, "minsum"), (3, "minmax"))]


@pytest.mark.parametrize("optimizer,m,objective", CASES)
def test_valid_exact_budget_and_reproducible(inst, optimizer, m, objective):
    evals = 60
    a = solve(inst, optimizer, m, objective, rng=7, evals=evals)
    _valid(inst, a)
    assert a.n_evals == evals and a.stop_reason == "max_evals"
    assert a.history.n_evals[-1] == evals
    assert np.all(np.diff(a.history.best) <= 0)
    if optimizer == "ibso":  # the baselines' best may need an empty-route repair afterwards
        assert a.value == a.f == a.history.best.min()
    b = solve(inst, optimizer, m, objective, rng=7, evals=evals)
    assert a.routes == b.routes and np.array_equal(a.history.best, b.history.best)


def test_ibso_finds_the_brute_force_optimum():
    rng = np.random.default_rng(2)
    small = Instance.from_coords(rng.uniform(0, 100, (9, 2)), name="rand9")
    D = small.weights
    best = min(D[0, p[0]] + sum(D[a, b] for a, b in zip(p, p[1:])) + D[p[-1], 0]
               for p in itertools.permutations(range(1, 9)))
    for seed in range(3):
        assert solve(small, "ibso", rng=seed, evals=40).length == best


def test_ibso_beats_the_plain_baselines_at_equal_evaluations(inst):
    ib = solve(inst, "ibso", rng=1, evals=100).length
    assert ib < solve(inst, "pso", rng=1, evals=100).length
    assert ib <= solve(inst, "aco", rng=1, evals=100).length


def test_ablation_switches_still_give_valid_tours(inst):
    r = solve(inst, "ibso", rng=3, evals=50, levy=False, bee_search=False, scout=False,
              disturbance=False, pop_size=2)
    _valid(inst, r)


def test_bad_arguments_are_input_errors(inst):
    from kernel.files import InputError
    with pytest.raises(InputError, match="optimizer"):
        solve(inst, "ga", evals=10)
    with pytest.raises(InputError, match="salesmen"):
        solve(inst, salesmen=18, evals=10)
    with pytest.raises(InputError, match="unknown IBSO option"):
        solve(inst, evals=10, popsize=3)


def test_optimum_on_the_papers_small_instances(shared_dir):
    for name, optimum in (("burma14", 3323), ("bayg29", 1610)):
        inst = read_tsp(shared_dir / "tsplib" / f"{name}.tsp")
        assert solve(inst, "ibso", rng=0, evals=200).length == optimum
