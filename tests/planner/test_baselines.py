"""Per-algorithm checks of the baselines' pure update rules and documented settings."""
from __future__ import annotations

import numpy as np
import pytest

from planner import FunctionProblem, Termination, minimize
from planner.optimizers import create
from planner.optimizers.aco_r import archive_weights, best_of, kernel_sample
from planner.optimizers.ant_lion import normalized_walks, shrink_ratio
from planner.optimizers.bas import BAS_PRESETS, bas_move, random_directions
from planner.optimizers.bee_colony import abc_fitness, neighbour_moves
from planner.optimizers.pso import pso_velocity
from planner.optimizers.sooty_tern import stoa_move


def rng(seed=0):
    return np.random.default_rng(seed)


def sphere(X):
    return np.sum(X ** 2, axis=1)


# ------------------------------------------------------------------ BAS
def test_random_directions_are_unit_and_symmetric():
    B = random_directions(20_000, 4, rng())
    assert B.shape == (20_000, 4)
    assert np.allclose(np.linalg.norm(B, axis=1), 1.0)
    assert np.all(np.abs(B.mean(axis=0)) < 0.02)  # u ~ U(-1, 1), not U(0, 1)


def test_bas_moves_towards_the_better_antenna_and_stays_on_ties():
    X = np.zeros((3, 2))
    B = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    f_left = np.array([1.0, 5.0, np.inf])   # left antenna at X + d B
    f_right = np.array([2.0, 3.0, np.inf])
    new = bas_move(X, B, f_left, f_right, 0.5)
    assert np.allclose(new, [[0.5, 0.0], [0.0, -0.5], [0.0, 0.0]])


def test_bas_presets_and_validation():
    assert create("bas", preset="paper").step0 == 1.0
    assert create("bas", preset="paper").relative is False
    assert create("bas").relative is True and create("bas").step0 == BAS_PRESETS["relative"]["step0"]
    assert create("bas", preset="paper", eta=0.9).eta == 0.9
    with pytest.raises(ValueError, match="preset"):
        create("bas", preset="nope")
    with pytest.raises(ValueError):
        create("bas-swarm", pop_size=0)


def test_paper_preset_cannot_cross_the_box_but_the_relative_default_can():
    # the spec's warning: step 1 decaying by 0.95 travels at most 20 units in total
    p = FunctionProblem(lambda X: np.sum((X - 90.0) ** 2, axis=1), np.full(2, -100.0),
                        np.full(2, 100.0))
    start_far = minimize(p, "bas", 3000, rng=0, preset="paper")
    relative = minimize(p, "bas", 3000, rng=0)
    assert relative.f < 1e-3 < start_far.f


def test_bas_swarm_costs_three_evaluations_per_beetle_and_iteration():
    p = FunctionProblem(sphere, np.full(3, -1.0), np.full(3, 1.0))
    res = minimize(p, "bas-swarm", Termination(max_iter=5), rng=0, pop_size=7)
    assert np.all(np.diff(res.history.n_evals) == 21)


# ------------------------------------------------------------------ PSO
def test_pso_velocity_is_clamped_and_zero_without_forces():
    r = rng(1)
    X, P = r.normal(size=(50, 3)), r.normal(size=(50, 3))
    V = r.normal(size=(50, 3)) * 10
    v_max = np.array([0.1, 1.0, 10.0])
    out = pso_velocity(V, X, P, P[0], 0.9, 2.0, 2.0, v_max, r)
    assert np.all(np.abs(out) <= v_max)
    assert np.array_equal(pso_velocity(V, X, P, P[0], 0.0, 0.0, 0.0, v_max, r), np.zeros_like(V))


def test_pso_pulls_to_the_personal_and_global_best():
    r = rng(2)
    X = np.zeros((1000, 1))
    out = pso_velocity(np.zeros_like(X), X, X + 1.0, np.array([1.0]), 0.5, 2.0, 2.0,
                       np.array([100.0]), r)
    assert np.all(out >= 0) and out.mean() == pytest.approx(2.0, abs=0.1)  # E = c1/2 + c2/2


# ------------------------------------------------------------------ ABC
def test_abc_fitness_is_decreasing_in_cost():
    F = np.array([-3.0, -1.0, 0.0, 1.0, 10.0, np.inf])
    fit = abc_fitness(F)
    assert np.all(np.diff(fit) < 0) and fit[-1] == 0.0
    assert fit[2] == 1.0 and fit[0] == 4.0


def test_neighbour_moves_change_one_coordinate_with_a_partner():
    r = rng(3)
    X = r.normal(size=(2, 6))
    idx = np.array([0, 1] * 200)
    V, j = neighbour_moves(X, idx, r)
    changed = V != X[idx]
    assert np.all(changed.sum(axis=1) <= 1)
    rows = np.arange(idx.size)
    # with two sources the partner is always the other one: v - x = phi (x - x_other), |phi| <= 1
    delta = V[rows, j] - X[idx, j]
    span = X[idx, j] - X[1 - idx, j]
    assert np.all(np.abs(delta) <= np.abs(span) + 1e-12)
    assert np.all(j >= 0) and np.all(j < 6)


def test_gabc_term_vanishes_with_C_zero_and_pulls_to_gbest_otherwise():
    X = rng(4).normal(size=(5, 3))
    idx = np.arange(5).repeat(100)
    plain, _ = neighbour_moves(X, idx, rng(9))
    guided0, _ = neighbour_moves(X, idx, rng(9), gbest=X[0], C=0.0)
    assert np.allclose(plain, guided0)
    far = np.full(3, 50.0)
    guided, _ = neighbour_moves(X, idx, rng(9), gbest=far, C=1.5)
    assert np.mean(guided) > np.mean(plain) + 5.0


def test_abc_spends_two_evaluations_per_source_plus_at_most_one_scout():
    p = FunctionProblem(sphere, np.full(2, -1.0), np.full(2, 1.0))
    res = minimize(p, "abc", Termination(max_iter=60), rng=0, pop_size=10, limit=3)
    steps = set(np.diff(res.history.n_evals).tolist())
    assert steps <= {10, 11} and 11 in steps  # limit 3 makes scouts appear


# ------------------------------------------------------------------ ALO
def test_shrink_ratio_schedule():
    assert shrink_ratio(0.0) == 1.0 and shrink_ratio(0.1) == 1.0
    prog = np.linspace(0.0, 1.0, 501)
    I = np.array([shrink_ratio(t) for t in prog])
    assert np.all(np.diff(I) >= 0)
    assert shrink_ratio(1.0) == pytest.approx(1.0 + 1e6)
    assert shrink_ratio(0.5) == pytest.approx(1.0 + 100 * 0.5)


def test_normalized_walks_fill_the_box_around_their_centre():
    r = rng(5)
    c = np.tile([[2.0, -3.0]], (4000, 1))
    h = np.array([1.0, 0.5])
    for pos in (0, 1, 10, 20):
        W = normalized_walks(c, h, 20, pos, r)
        assert np.all(W >= c - h - 1e-12) and np.all(W <= c + h + 1e-12)
    W = normalized_walks(c, h, 20, 20, r)
    assert W.min(axis=0) == pytest.approx(c[0] - h) and W.max(axis=0) == pytest.approx(c[0] + h)
    assert np.allclose(W.mean(axis=0), c[0], atol=0.05)


# ------------------------------------------------------------------ STOA
def test_stoa_move_is_the_best_when_at_the_best_without_avoidance():
    best = np.array([1.0, -2.0, 3.0])
    X = np.tile(best, (10, 1))
    assert np.allclose(stoa_move(X, best, 0.0, rng(6)), X)
    # spiral factor u exp(v l) cos(2 pi l), l in [-1, 1], bounded by e
    Y = stoa_move(np.zeros((1000, 3)) + 1.0, np.zeros(3), 2.0, rng(6))
    assert np.all(np.abs(Y) <= 2.0 * np.e + 1e-12)


# ------------------------------------------------------------------ ACO_R
def test_archive_weights_sum_to_one_and_favour_the_best():
    p = archive_weights(50, 0.1)
    assert p.sum() == pytest.approx(1.0) and np.all(np.diff(p) < 0)
    assert archive_weights(50, 1e-4)[0] == pytest.approx(1.0)  # Socha's q: the best only


def test_kernel_sample_collapses_on_a_uniform_archive_and_spreads_otherwise():
    S = np.tile([[1.0, 2.0]], (5, 1))
    assert np.allclose(kernel_sample(S, archive_weights(5, 0.5), 30, 0.85, rng(7)), S[0])
    S = np.array([[0.0], [1.0]])
    draws = kernel_sample(S, np.array([1.0, 0.0]), 20_000, 0.85, rng(7))
    assert draws.mean() == pytest.approx(0.0, abs=0.02)
    assert draws.std() == pytest.approx(0.85, rel=0.03)  # xi * |s_2 - s_1| / (k - 1)


def test_best_of_merges_and_keeps_the_k_best_sorted():
    A, FA = np.arange(6.0).reshape(3, 2), np.array([5.0, 1.0, 3.0])
    B, FB = -np.arange(4.0).reshape(2, 2), np.array([2.0, 0.5])
    X, F = best_of(3, (A, FA), (B, FB))
    assert np.array_equal(F, [0.5, 1.0, 2.0])
    assert np.array_equal(X, [B[1], A[1], B[0]])
