"""IBSO: convergence on the sphere, every switch matters, schedules, presets, pure update rules."""
from __future__ import annotations

import numpy as np
import pytest

from planner import FunctionProblem, Termination, minimize
from planner.core.functions import get_function
from planner.optimizers import create
from planner.optimizers.ibso import (
    CSA,
    IBSO,
    PRESETS,
    antennae,
    bas_move,
    best_of,
    best_per_source,
    difference_directions,
    disturbance_amplitude,
    greedy_select,
    local_offspring,
    neighbour_search,
    onlooker_sources,
    random_directions,
    repair,
    step_schedule,
    swarm_only,
)
from planner.optimizers.levy import levy


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sphere_30d_below_1e6_within_80k_evaluations(seed):
    res = minimize(get_function("sphere").problem(30), "ibso", 80_000, rng=seed)
    assert res.n_evals == 80_000
    assert res.f < 1e-6


#: a value different from the default for every public knob of the default preset
CHANGED = {"pop_size": 12, "diff_scale": 0.5, "antenna": 1.0, "beta": 1.9, "omega": 1.0,
           "levy": False, "disturbance": False, "bee_search": False, "onlooker": False,
           "greedy": False, "antenna_select": False, "elite": False, "repair": "clip", "restart": 5,
           "local": 0.5}


def test_every_knob_of_the_default_preset_is_listed_here():
    assert set(CHANGED) == set(PRESETS["hybrid"])
    assert all(CHANGED[k] != PRESETS["hybrid"][k] for k in CHANGED)


def _runs_differ(problem, budget, knob):
    a = create("ibso")
    ra = a.run(problem, budget, rng=4)
    b = create("ibso", **{knob: CHANGED[knob]})
    rb = b.run(problem, budget, rng=4)
    return (not np.array_equal(ra.history.best, rb.history.best) or not np.array_equal(ra.x, rb.x)
            or a.n_restarts != b.n_restarts)


@pytest.mark.parametrize("knob", sorted(CHANGED))
def test_every_knob_changes_a_run_under_the_default_preset(knob):
    # D = 2 rastrigin with 10 beetles stalls within the 4,500 evaluations of the swarm phase, so
    # the restart acts;
    # a sphere centred on a corner of the box sends moves out of it, so the repair acts
    stalls = get_function("rastrigin").problem(2)
    corner = FunctionProblem(lambda X: ((X - 0.999) ** 2).sum(axis=1), -np.ones(4), np.ones(4))
    assert _runs_differ(stalls, 6_000, knob) or _runs_differ(corner, 2_000, knob)


def test_hyper_reports_only_what_is_in_effect():
    h = create("ibso").hyper()
    assert set(h) == set(PRESETS["hybrid"]) | {"preset"} and h["preset"] == "hybrid"
    h = create("ibso", levy=False, disturbance=False).hyper()
    assert "beta" not in h and "omega" not in h
    assert "elite" not in create("ibso", bee_search=False, onlooker=False).hyper()
    hp = create("ibso", preset="paper").hyper()
    assert set(hp) == set(PRESETS["paper"]) | {"preset"} and "diff_scale" not in hp
    assert create("ibso", preset="tuned").preset == "hybrid"  # the older name still works


@pytest.mark.parametrize("knob", ["step0", "d0", "eta", "step_min", "levy_raw", "scout", "limit",
                                  "adapt_step", "diff_direction"])
def test_knobs_that_would_change_nothing_are_refused(knob):
    with pytest.raises(ValueError, match="ibso"):
        IBSO(**{knob: 1})


def test_the_restart_fires_on_a_stalled_swarm():
    flat = FunctionProblem(lambda X: np.ones(X.shape[0]), -np.ones(3), np.ones(3), name="flat")
    opt = create("ibso", pop_size=4, restart=5, local=0.0)
    res = opt.run(flat, Termination(max_iter=23), rng=0)
    # no improvement ever: iteration 1 sets the reference, 2-6 stall and iteration 6 restarts;
    # then again after iterations 12 and 18 (23 iterations: 3 restarts)
    assert opt.n_restarts == 3
    assert res.n_evals == 4 + 23 * 20 + 3 * 4  # starts, iterations, one new swarm per restart
    # a stalled local search: D = 2 rastrigin, 10 beetles, 20,000 evaluations
    opt = create("ibso")
    res = opt.run(get_function("rastrigin").problem(2), 20_000, rng=1)
    assert opt.n_restarts >= 1


def test_restart_none_never_restarts():
    flat = FunctionProblem(lambda X: np.ones(X.shape[0]), -np.ones(3), np.ones(3), name="flat")
    opt = create("ibso", pop_size=4, restart=None)
    opt.run(flat, Termination(max_iter=30), rng=0)
    assert opt.n_restarts == 0


def test_same_seed_same_result_and_seeds_differ():
    p = get_function("ackley").problem(12)
    a, b = (minimize(p, "ibso", 4_000, rng=7) for _ in range(2))
    c = minimize(p, "ibso", 4_000, rng=8)
    assert np.array_equal(a.x, b.x) and a.f == b.f
    assert not np.array_equal(a.x, c.x)


def test_budget_exact_and_population_in_bounds():
    p = get_function("schwefel222").problem(8)
    opt = create("ibso")
    opt.setup(p, Termination(max_evals=1_237), rng=0)
    while not opt.done:
        X = opt.ask()
        assert np.all(X >= p.lb) and np.all(X <= p.ub)
        opt.tell(p.evaluate(X))
    assert opt.n_evals == 1_237


def test_disturbance_schedule_decays():
    t = np.linspace(0, 1, 101)
    for omega in (1.0, 2.0, 3.0):
        a = disturbance_amplitude(t, omega)
        assert a[0] == pytest.approx(1.0) and a[-1] == pytest.approx(0.0, abs=1e-15)
        assert np.all(np.diff(a) <= 1e-15)
    # a larger omega damps the middle of the run more (the paper's Fig. 7)
    assert disturbance_amplitude(0.5, 3.0) < disturbance_amplitude(0.5, 2.0) < disturbance_amplitude(0.5, 1.0)


def test_step_schedule_reaches_step_min_at_the_end_of_any_budget():
    assert step_schedule(0.2, 0.0, 0, 1e-8, 0.95) == pytest.approx(0.2)
    assert step_schedule(0.2, 1.0, 999, 1e-8, 0.95) == pytest.approx(1e-8)
    assert step_schedule(1.0, 0.3, 10, None, 0.95) == pytest.approx(0.95 ** 10)  # the paper's decay


def test_paper_preset_runs_with_its_values_and_the_onlooker_bees():
    opt = create("ibso", preset="paper")
    assert (opt.pop_size, opt.step0, opt.d0, opt.eta, opt.omega, opt.beta) == (100, 1.0, 3.0, 0.95, 2.0, 2.0)
    assert opt.onlooker and opt.evals_per_iteration() == 500
    res = opt.run(get_function("sphere").problem(30), Termination(max_iter=200), rng=0)
    assert res.n_iter == 200 and res.n_evals == 100 + 200 * 500
    assert np.isfinite(res.f)


def test_iteration_and_time_budgets_drive_the_schedules():
    p = get_function("sphere").problem(5)
    res = minimize(p, "ibso", Termination(max_iter=30), rng=0, restart=None, local=0.0)
    assert res.n_iter == 30 and res.n_evals == 20 + 30 * 100
    # the local phase takes the last quarter of the iterations: 22 swarm iterations (22 x 100
    # evaluations: progress 22/30 < 0.75), then 8 of the ES (8 x 8: lambda = 4 + floor(3 ln 5))
    res = minimize(p, "ibso", Termination(max_iter=30), rng=0, restart=None, local=0.25)
    assert res.n_iter == 30 and res.n_evals == 20 + 23 * 100 + 7 * local_offspring(5)
    res = minimize(p, "ibso", Termination(max_time_s=0.2), rng=0)
    assert res.stop_reason == "max_time"


@pytest.mark.parametrize("bad", [{"preset": "nope"}, {"foo": 1}, {"beta": 3.0}, {"pop_size": 1},
                                 {"preset": "paper", "eta": 1.5}, {"preset": "paper", "step0": -1},
                                 {"repair": "wrap"}, {"omega": 0}, {"restart": 0},
                                 {"diff_scale": 0}, {"preset": "paper", "restart": 5},
                                 {"local": 1.0}, {"local": -0.1}, {"preset": "paper", "local": 0.2}])
def test_bad_hyper_parameters_rejected(bad):
    with pytest.raises(ValueError, match="ibso"):
        IBSO(**bad)


# ------------------------------------------------------------------ pure update rules
def test_random_directions_are_unit_and_cover_every_orthant():
    B = random_directions(np.random.default_rng(0), 5_000, 3)
    assert np.allclose(np.linalg.norm(B, axis=1), 1.0)
    assert len({tuple(s) for s in np.sign(B).astype(int)}) == 8  # U(-1, 1), not U(0, 1)


def test_antennae_are_symmetric_at_distance_d():
    rng = np.random.default_rng(1)
    X, B = rng.normal(size=(4, 6)), random_directions(rng, 4, 6)
    XL, XR = antennae(X, B, 3.0)
    assert np.allclose((XL + XR) / 2, X)
    assert np.allclose(np.linalg.norm(XL - XR, axis=1), 3.0)


def test_bas_move_goes_towards_the_lower_antenna():
    X = np.zeros((2, 3))
    B = np.tile([[1.0, 0.0, 0.0]], (2, 1))
    FL, FR = np.array([1.0, 5.0]), np.array([2.0, 4.0])  # beetle 0: left better, beetle 1: right
    Xn = bas_move(X, B, FL, FR, 0.5)
    assert np.allclose(Xn, [[0.5, 0, 0], [-0.5, 0, 0]])
    L = np.array([[2.0, 1.0, 1.0], [3.0, 1.0, 1.0]])
    assert np.allclose(bas_move(X, B, FL, FR, 0.5, L=L), [[1.0, 0, 0], [-1.5, 0, 0]])
    r = np.array([1.0, -1.0])
    assert np.allclose(bas_move(X, B, FL, FR, 0.5, r=r), [[1.0, 0, 0], [-1.0, 0, 0]])
    # equal antennae: no BAS move
    assert np.allclose(bas_move(X, B, FL, FL, 0.5), 0.0)


def test_raw_levy_at_beta_two_freezes_the_move():
    rng = np.random.default_rng(0)
    X, B = np.zeros((50, 30)), random_directions(rng, 50, 30)
    FL, FR = np.zeros(50), np.ones(50)
    Xn = bas_move(X, B, FL, FR, 1.0, L=levy(rng, (50, 30), 2.0, raw=True))
    assert np.abs(Xn).max() < 1e-5
    assert np.abs(bas_move(X, B, FL, FR, 1.0, L=levy(rng, (50, 30), 2.0))).max() > 0.1


def test_neighbour_search_moves_one_coordinate_relative_to_another_source():
    rng = np.random.default_rng(2)
    X = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 3.0, 4.0]])
    for _ in range(20):
        V = neighbour_search(X, rng)
        changed = V != X
        assert np.all(changed.sum(axis=1) == 1)  # exactly one coordinate, partner != self
        j = np.argmax(changed, axis=1)
        spread = np.abs(X[0] - X[1])[j]
        assert np.all(np.abs(V[[0, 1], j] - X[[0, 1], j]) <= spread + 1e-12)
    V = neighbour_search(X, rng, idx=np.array([1, 1, 1]))
    assert V.shape == (3, 4)
    # gbest guidance pulls towards best: with identical sources only the guidance term moves
    Xs = np.ones((3, 2))
    V = neighbour_search(Xs, rng, best=np.zeros(2))
    assert np.all(V <= 1.0) and np.any(V < 1.0)


def test_greedy_select_keeps_only_strict_improvements():
    X, V = np.zeros((3, 2)), np.ones((3, 2))
    Xn, Fn, better = greedy_select(X, np.array([1.0, 1.0, 1.0]), V, np.array([0.5, 1.0, 2.0]))
    assert better.tolist() == [True, False, False]
    assert Xn[:, 0].tolist() == [1.0, 0.0, 0.0] and Fn.tolist() == [0.5, 1.0, 1.0]


def test_repair_stays_in_the_box():
    lb, ub = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    Xold = np.array([[0.0, 0.5]])
    Xn = np.array([[3.0, -7.0]])
    assert np.allclose(repair(Xn, Xold, lb, ub, "clip"), [[1.0, -1.0]])
    assert np.allclose(repair(Xn, Xold, lb, ub, "midpoint"), [[0.5, -0.25]])


def test_difference_directions_are_unit_with_the_pair_length():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(6, 4))
    B, length = difference_directions(X, rng)
    assert np.allclose(np.linalg.norm(B, axis=1), 1.0) and length.shape == (6, 1)
    assert np.all(length > 0)
    B, length = difference_directions(np.ones((4, 3)), rng)  # a collapsed swarm
    assert np.allclose(np.linalg.norm(B, axis=1), 1.0) and np.all(length == 0)


def test_auto_swarm_size_follows_the_evaluation_budget():
    p = get_function("sphere").problem(4)
    for evals, n in [(5_000, 10), (40_000, 10), (80_000, 20), (400_000, 40)]:
        opt = create("ibso").setup(p, Termination(max_evals=evals), rng=0)
        assert opt.swarm_size() == n and opt.evals_per_iteration() == 5 * n
        assert opt.ask().shape == (n, 4)
    assert create("ibso", pop_size=7).setup(p, 100, rng=0).swarm_size() == 7


def test_best_of_takes_the_cheapest_candidate_and_the_earlier_on_ties():
    X0, X1, X2 = np.zeros((3, 2)), np.ones((3, 2)), np.full((3, 2), 2.0)
    X, F = best_of(X0, np.array([1.0, 1.0, 1.0]), X1, np.array([0.5, 1.0, 3.0]),
                   X2, np.array([0.7, 0.2, 1.0]))
    assert F.tolist() == [0.5, 0.2, 1.0]
    assert X[:, 0].tolist() == [1.0, 2.0, 0.0]  # row 2: a tie keeps the first (old) point


def test_onlookers_prefer_good_sources_by_rank():
    n = 5
    order = np.array([3, 0, 4, 1, 2])  # beetle 3 best, beetle 2 worst
    cum = np.cumsum(np.arange(n, 0, -1, dtype=float)) / (n * (n + 1) / 2)
    idx = onlooker_sources(order, cum, np.random.default_rng(0))
    assert idx.shape == (n,) and set(idx) <= set(range(n))
    many = np.concatenate([onlooker_sources(order, cum, np.random.default_rng(s)) for s in range(400)])
    counts = np.bincount(many, minlength=n) / many.size
    assert counts[3] == pytest.approx(5 / 15, abs=0.03) and counts[2] == pytest.approx(1 / 15, abs=0.02)


def test_best_per_source_keeps_one_winner_per_source():
    idx = np.array([0, 0, 1, 2, 2])
    FV = np.array([0.4, 0.3, 9.0, 0.8, 0.1])
    sel, src = best_per_source(idx, FV, np.array([1.0, 1.0, 0.5]))
    assert dict(zip(src.tolist(), sel.tolist())) == {0: 1, 2: 4}  # source 1's candidate is worse


def test_csa_converges_on_a_sphere_and_lengthens_its_step_on_a_slope():
    rng = np.random.default_rng(0)
    lb, ub = np.full(10, -1e9), np.full(10, 1e9)
    es = CSA(np.ones(10), 1.0, 10)
    for _ in range(400):
        Y = es.ask(rng, lb, ub)
        es.tell(Y, (Y**2).sum(axis=1))
    assert (es.m**2).sum() < 1e-12 and es.sigma < 1e-5  # linear convergence, the step with it
    es = CSA(np.zeros(10), 1.0, 10)
    for _ in range(100):
        Y = es.ask(rng, lb, ub)
        es.tell(Y, Y[:, 0])
    assert es.sigma > 100.0 and es.m[0] < -100.0  # a slope: the step grows, the mean runs down it


def test_the_local_phase_takes_its_share_of_the_budget_and_restarts_when_converged():
    p = get_function("sphere").problem(5)
    opt = create("ibso", local=0.25)  # 8,000 evaluations: 10 beetles, 50 per swarm iteration
    res = opt.run(p, 8_000, rng=3)
    steps = np.diff(res.history.n_evals)
    lam = local_offspring(5)
    first = int(np.argmax(steps == lam))  # the first ES iteration
    assert np.all(steps[first:-1] % lam == 0) and not np.any(steps[:first] == lam)
    assert 0.75 * 8_000 <= res.history.n_evals[first] < 0.75 * 8_000 + 50  # no earlier than 3/4
    assert res.f < 1e-20  # the sphere to its floor; after it, restarts with doubled offspring
    assert opt.n_local_restarts >= 1 and lam * 2 in steps[first:]
    again = opt.n_local_restarts
    opt.run(p, 8_000, rng=3)  # a second run counts its own restarts, not the sum of both
    assert opt.n_local_restarts == again
    assert create("ibso", local=0.0).run(p, 8_000, rng=3).n_iter == 8_000 // 50 - 1  # swarm only


def test_swarm_only_pins_the_path_planners_to_the_swarm():
    assert swarm_only("ibso", {}) == {"local": 0.0}
    assert swarm_only("ibso", {"preset": "tuned", "pop_size": 9}) == {"preset": "tuned", "pop_size": 9, "local": 0.0}
    assert swarm_only("ibso", {"local": 0.3}) == {"local": 0.3}  # the caller's choice stands
    assert swarm_only("ibso", {"preset": "paper"}) == {"preset": "paper"}
    assert swarm_only("pso", {}) == {}
    assert swarm_only(IBSO, {}) == {"local": 0.0}  # the class, as well as its registry name
