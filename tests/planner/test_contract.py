"""Contract tests over the whole optimizer registry.

Every registered optimizer must: stay in the box, spend an evaluation budget
exactly (also budgets that are not a multiple of its population), give the same
result for the same seed and different results for different seeds, behave the
same driven by hand (ask/tell) as through ``run``, beat random search on the
sphere at equal budget, keep consistent history arrays, and honour the
iteration, stall and target terminations.  Small dimensions and budgets keep
the whole module fast.
"""
from __future__ import annotations

import numpy as np
import pytest

from planner import FunctionProblem, Termination, minimize
from planner.optimizers import create, names

ALL = names()
SEARCHERS = [n for n in ALL if n != "random"]


class Recorder(FunctionProblem):
    """A problem that keeps every population it evaluated."""

    def __init__(self, func, lb, ub, name="recorded"):
        super().__init__(func, lb, ub, name=name)
        self.batches: list[np.ndarray] = []

    def _evaluate(self, X):
        self.batches.append(X.copy())
        return super()._evaluate(X)

    @property
    def evaluated(self) -> np.ndarray:
        return np.concatenate(self.batches) if self.batches else np.empty((0, self.n_var))


def sphere(X):
    return np.sum((X - 1.0) ** 2, axis=1)


def shifted_sphere(dim=5):
    # asymmetric box, optimum off-centre: bound handling and centre bias both show
    return Recorder(sphere, np.full(dim, -3.0), np.full(dim, 7.0), name="sphere")


def test_registry_holds_the_agreed_baselines():
    for name in ("bas", "bas-swarm", "pso", "abc", "gabc", "alo", "stoa", "aco-r", "random"):
        assert name in ALL


@pytest.mark.parametrize("name", ALL)
def test_stays_in_bounds(name):
    p = shifted_sphere()
    res = minimize(p, name, 1500, rng=3)
    X = p.evaluated
    assert X.shape[0] == 1500
    assert np.all(X >= p.lb) and np.all(X <= p.ub)
    assert np.all(res.x >= p.lb) and np.all(res.x <= p.ub)


@pytest.mark.parametrize("budget", [1, 7, 1003])
@pytest.mark.parametrize("name", ALL)
def test_budget_is_spent_exactly(name, budget):
    p = shifted_sphere()
    res = minimize(p, name, budget, rng=0)
    assert res.n_evals == budget
    assert p.evaluated.shape[0] == budget
    assert res.stop_reason == "max_evals"
    # the reported best is the best of what was really evaluated
    assert res.f == pytest.approx(sphere(p.evaluated).min())


@pytest.mark.parametrize("name", ALL)
def test_same_seed_same_result(name):
    a = minimize(shifted_sphere(), name, 800, rng=11)
    b = minimize(shifted_sphere(), name, 800, rng=11)
    c = minimize(shifted_sphere(), name, 800, rng=np.random.default_rng(11))
    for other in (b, c):
        assert np.array_equal(a.x, other.x)
        assert a.f == other.f
        assert np.array_equal(a.history.best, other.history.best)
        assert np.array_equal(a.history.n_evals, other.history.n_evals)
    assert a.seed == 11 and c.seed is None


@pytest.mark.parametrize("name", ALL)
def test_different_seeds_differ(name):
    a = minimize(shifted_sphere(), name, 600, rng=1)
    b = minimize(shifted_sphere(), name, 600, rng=2)
    assert not np.array_equal(a.x, b.x)


@pytest.mark.parametrize("name", ALL)
def test_ask_tell_by_hand_equals_run(name):
    budget = 701
    run = create(name).run(shifted_sphere(), budget, rng=5)
    p = shifted_sphere()
    opt = create(name).setup(p, Termination(max_evals=budget), rng=5)
    n_batches = 0
    while not opt.done:
        X = opt.ask()
        opt.tell(sphere(X))
        n_batches += 1
    hand = opt.result()
    assert n_batches >= 1
    assert np.array_equal(hand.x, run.x) and hand.f == run.f
    assert hand.n_evals == run.n_evals == budget
    assert np.array_equal(hand.history.best, run.history.best)


@pytest.mark.parametrize("name", SEARCHERS)
def test_beats_random_search_on_the_sphere(name):
    budget, seeds = 3000, range(3)
    ours = np.median([minimize(shifted_sphere(8), name, budget, rng=s).f for s in seeds])
    rand = np.median([minimize(shifted_sphere(8), "random", budget, rng=s).f for s in seeds])
    assert ours < rand


@pytest.mark.parametrize("name", ALL)
def test_history_is_consistent(name):
    res = minimize(shifted_sphere(), name, 1234, rng=4)
    h = res.history
    assert len(h) >= 1
    assert h.n_evals.shape == h.best.shape == h.mean.shape
    assert np.all(np.diff(h.n_evals) > 0)
    assert np.all(np.diff(h.best) <= 0)
    assert h.n_evals[-1] == res.n_evals
    assert h.best[-1] == res.f
    assert 1 <= res.evals_to_best <= res.n_evals
    # every mean is of a kept population, so it is never below the best so far
    finite = np.isfinite(h.mean)
    assert np.all(h.mean[finite] >= h.best[finite] - 1e-12)


@pytest.mark.parametrize("name", ALL)
def test_max_iter_termination(name):
    res = minimize(shifted_sphere(), name, Termination(max_iter=4), rng=0)
    assert res.stop_reason == "max_iter"
    assert res.n_iter == 4
    assert len(res.history) == 4


@pytest.mark.parametrize("name", ALL)
def test_stall_termination(name):
    flat = Recorder(lambda X: np.full(X.shape[0], 3.0), np.zeros(4), np.ones(4), name="flat")
    res = minimize(flat, name, Termination(stall_iter=3, max_evals=200_000), rng=0)
    assert res.stop_reason == "stall"
    assert res.n_iter == 4  # the first iteration sets the best, three more without gain
    assert res.n_evals < 200_000


@pytest.mark.parametrize("name", ALL)
def test_target_termination(name):
    p = shifted_sphere(2)
    res = minimize(p, name, Termination(target=0.5, max_evals=200_000), rng=0)
    assert res.stop_reason == "target"
    assert res.f <= 0.5
    # it stopped at the batch that reached the target
    assert res.n_evals == p.evaluated.shape[0] < 200_000


@pytest.mark.parametrize("name", ALL)
def test_callback_can_stop(name):
    calls = []
    res = minimize(shifted_sphere(), name, 10_000, rng=0,
                   callback=lambda opt: calls.append(opt.n_evals) or len(calls) >= 3)
    assert res.stop_reason == "callback"
    assert len(calls) == 3 and res.n_evals == calls[-1]


@pytest.mark.parametrize("name", ALL)
def test_nan_and_infinite_costs_are_survived(name):
    def spiky(X):
        F = sphere(X)
        F[X[:, 0] > 4.0] = np.nan
        F[X[:, 1] > 4.0] = np.inf
        return F

    p = Recorder(spiky, np.full(3, -3.0), np.full(3, 7.0))
    res = minimize(p, name, 500, rng=0)
    assert np.isfinite(res.f) and res.n_evals == 500
    assert res.x[0] <= 4.0 and res.x[1] <= 4.0


@pytest.mark.parametrize("name", ALL)
def test_all_infinite_costs_give_a_result(name):
    p = Recorder(lambda X: np.full(X.shape[0], np.inf), np.zeros(3), np.ones(3))
    res = minimize(p, name, 300, rng=0)
    assert res.n_evals == 300 and res.f == np.inf
    assert res.x.shape == (3,)


@pytest.mark.parametrize("name", ALL)
def test_ask_tell_misuse_raises(name):
    p = shifted_sphere()
    opt = create(name).setup(p, 100, rng=0)
    X = opt.ask()
    with pytest.raises(RuntimeError):
        opt.ask()
    with pytest.raises(ValueError):
        opt.tell(np.zeros(X.shape[0] + 1))
    opt.tell(sphere(X))
    with pytest.raises(RuntimeError):
        opt.tell(sphere(X))


# ------------------------------------------------------------------ tour solvers
# The permutation solvers (planner.tours.registry) keep the same contract on the same core
# Termination / Result / History: exact budgets, seeding, history, every stop reason.
from planner.tours.problem import TourProblem  # noqa: E402
from planner.tours.registry import create as create_tour  # noqa: E402
from planner.tours.registry import names as tour_names  # noqa: E402

TOUR_SOLVERS = tour_names()
TOUR_KINDS = [(1, "minsum"), (3, "minsum"), (3, "minmax")]


def tour_problem(m=1, objective="minsum", n=40, seed=5):
    xy = np.random.default_rng(seed).uniform(0, 1000, (n, 2))
    D = np.rint(np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))).astype(np.int64)
    return TourProblem(D, m, objective, name=f"rand{n}")


def _partition(p, res):
    assert len(res.routes) == p.salesmen and all(res.routes)
    assert sorted(c for r in res.routes for c in r) == [c for c in range(p.n) if c != p.depot]
    assert res.route_lengths == p.route_lengths(res.routes).tolist()
    assert res.f == p.value(res.routes)


def test_tour_registry_holds_the_solvers():
    assert {"ibso", "pso", "aco", "local-search"} <= set(TOUR_SOLVERS)


@pytest.mark.parametrize("budget", [1, 7, 103])
@pytest.mark.parametrize("m,objective", TOUR_KINDS)
@pytest.mark.parametrize("name", TOUR_SOLVERS)
def test_tour_budget_is_spent_exactly(name, m, objective, budget):
    p = tour_problem(m, objective)
    res = create_tour(name).run(p, budget, rng=0)
    assert res.n_evals == budget and res.stop_reason == "max_evals"
    assert res.history.n_evals[-1] == budget
    _partition(p, res)
    # the result is the best evaluated (the plain baselines may repair an empty route after)
    assert res.f <= res.history.best[-1]
    if name in ("ibso", "local-search"):
        assert res.f == res.history.best[-1]
    assert 1 <= res.evals_to_best <= budget


@pytest.mark.parametrize("m,objective", TOUR_KINDS)
@pytest.mark.parametrize("name", TOUR_SOLVERS)
def test_tour_same_seed_same_result_different_seeds_differ(name, m, objective):
    p = tour_problem(m, objective)
    a = create_tour(name).run(p, 60, rng=11)
    b = create_tour(name).run(p, 60, rng=11)
    c = create_tour(name).run(p, 60, rng=np.random.default_rng(11))
    for other in (b, c):
        assert other.routes == a.routes and other.f == a.f
        assert np.array_equal(other.x, a.x)
        assert np.array_equal(other.history.best, a.history.best)
        assert np.array_equal(other.history.n_evals, a.history.n_evals)
    assert a.seed == 11 and c.seed is None
    d = create_tour(name).run(p, 60, rng=12)
    assert (d.routes, d.history.best.tolist()) != (a.routes, a.history.best.tolist())


@pytest.mark.parametrize("name", TOUR_SOLVERS)
def test_tour_history_is_consistent(name):
    res = create_tour(name).run(tour_problem(3, "minmax"), 150, rng=4)
    h = res.history
    assert h.n_evals.shape == h.best.shape == h.mean.shape
    assert np.all(np.diff(h.n_evals) > 0) and np.all(np.diff(h.best) <= 0)
    assert h.n_evals[-1] == res.n_evals and len(h) >= res.n_iter
    finite = np.isfinite(h.mean)
    assert np.all(h.mean[finite] >= h.best[finite])


@pytest.mark.parametrize("name", TOUR_SOLVERS)
def test_tour_max_iter_stall_target_callback_time(name):
    p = tour_problem()
    res = create_tour(name).run(p, Termination(max_iter=3), rng=0)
    assert (res.stop_reason, res.n_iter, len(res.history)) == ("max_iter", 3, 3)
    res = create_tour(name).run(p, Termination(stall_iter=2, max_evals=100_000), rng=0)
    assert res.stop_reason == "stall" and res.n_evals < 100_000
    target = create_tour(name).run(p, 20, rng=1).f
    res = create_tour(name).run(p, Termination(target=target, max_evals=100_000), rng=1)
    assert res.stop_reason == "target" and res.f <= target and res.n_evals < 100_000
    calls = []
    res = create_tour(name).run(p, 100_000, rng=0, callback=lambda s: calls.append(1) or len(calls) >= 2)
    assert res.stop_reason == "callback" and res.n_iter == 2
    res = create_tour(name).run(p, Termination(max_time_s=0.05, max_evals=10**9), rng=0)
    assert res.stop_reason == "max_time"
