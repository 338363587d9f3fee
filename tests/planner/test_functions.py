"""The 10 benchmark functions: optimum values and locations, shapes, hand-computed values."""
from __future__ import annotations

import math

import numpy as np
import pytest

from planner.core.functions import FUNCTIONS, function_names, get_function

BOUNDS = {"sphere": 100, "schwefel222": 10, "schwefel12": 100, "schwefel221": 100,
          "rosenbrock": 30, "step": 100, "quartic": 1.28, "rastrigin": 5.12, "ackley": 32,
          "griewank": 600}

# values at a point away from the optimum, computed by hand from the textbook formulas
KNOWN = [
    ("sphere", [1.0, 2.0], 5.0),
    ("schwefel222", [1.0, -2.0], 3.0 + 2.0),
    ("schwefel12", [1.0, 2.0], 1.0 + 9.0),
    ("schwefel221", [1.0, -3.0], 3.0),
    ("rosenbrock", [0.0, 0.0], 1.0),
    ("rosenbrock", [-1.0, 1.0], 4.0),
    ("step", [0.6, -1.4], 2.0),
    ("step", [0.49, -0.5], 0.0),
    ("quartic", [1.0, 1.0], 1.0 + 2.0),
    ("rastrigin", [1.0, 1.0], 2.0),
    ("rastrigin", [0.5, 0.0], 0.25 + 10.0 + 10.0),
    ("ackley", [1.0, 1.0], 20.0 * (1.0 - math.exp(-0.2))),
    ("griewank", [0.0, 1.0], 1.0 / 4000.0 + 1.0 - math.cos(1.0 / math.sqrt(2.0))),
]


def test_ten_functions_in_paper_order_with_aliases():
    assert function_names() == list(BOUNDS)
    for i, f in enumerate(FUNCTIONS, start=1):
        assert get_function(f"f{i}") is f
        assert get_function(f.name.upper()) is f
        assert f.upper == BOUNDS[f.name] and f.lower == -BOUNDS[f.name]
    with pytest.raises(KeyError, match="unknown function"):
        get_function("f11")


@pytest.mark.parametrize("f", FUNCTIONS, ids=lambda f: f.name)
@pytest.mark.parametrize("dim", [2, 30])
def test_value_at_the_optimum_is_the_optimum(f, dim):
    x = f.location(dim)
    assert f(x[None, :])[0] == pytest.approx(f.optimum, abs=1e-12)
    # moving away from the optimum never helps (check a few random nearby points)
    rng = np.random.default_rng(0)
    X = x + rng.uniform(-1, 1, size=(50, dim)) * 0.1 * f.upper
    assert np.all(f(X) >= f.optimum - 1e-12)


@pytest.mark.parametrize("name, x, value", KNOWN)
def test_known_values(name, x, value):
    assert get_function(name)(np.array([x]))[0] == pytest.approx(value, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("f", FUNCTIONS, ids=lambda f: f.name)
def test_shapes_and_row_independence(f):
    rng = np.random.default_rng(1)
    X = rng.uniform(f.lower, f.upper, size=(7, 30))
    F = f(X)
    assert F.shape == (7,) and np.all(np.isfinite(F))
    # vectorized rows equal one-at-a-time evaluation
    assert np.allclose(F, [f(x[None, :])[0] for x in X], rtol=1e-13, atol=0)
    p = f.problem(30)
    assert p.n_var == 30 and np.all(p.lb == f.lower) and np.all(p.ub == f.upper)
    assert p.evaluate(X).shape == (7,)
    assert p.optimum == 0.0 and p.name == f.name


def test_quartic_noise_is_seeded_and_in_unit_interval():
    f = get_function("f7")
    X = np.zeros((1000, 30))
    a, b = f.problem(30, noise_seed=5), f.problem(30, noise_seed=5)
    Fa, Fb = a.evaluate(X), b.evaluate(X)
    assert np.array_equal(Fa, Fb)
    assert np.all((Fa >= 0) & (Fa < 1)) and Fa.std() > 0.2  # uniform noise, std ~ 0.29
    assert not np.array_equal(Fa, f.problem(30, noise_seed=6).evaluate(X))
    assert np.array_equal(f(X), np.zeros(1000))  # the noise-free part without an rng


def test_dimension_is_validated():
    with pytest.raises(ValueError, match="dim"):
        get_function("rosenbrock").problem(1)
    with pytest.raises(ValueError, match="dim"):
        get_function("sphere").problem(2.5)


@pytest.mark.parametrize("f", FUNCTIONS, ids=lambda f: f.name)
def test_shifted_rotated_optimum_is_where_it_says(f):
    p = f.shifted_rotated(7, rng=11)
    p.noise_rng = None  # f7: compare noise-free values
    centre, half = 0.5 * (p.lb + p.ub), 0.5 * p.width
    off = np.abs(p.x_opt - centre) / half
    # every coordinate 10-40 % of the half-width off the centre: neither at the origin (the
    # centre of these boxes) nor near a bound
    assert np.all(off >= 0.1) and np.all(off <= 0.4) and np.all(p.x_opt != 0)
    R = p.rotation
    assert np.allclose(R @ R.T, np.eye(7)) and np.linalg.det(R) == pytest.approx(1.0)
    assert not np.allclose(R, np.eye(7))
    f_opt = p.evaluate(p.x_opt[None, :])[0]
    assert f_opt == pytest.approx(f.optimum, abs=1e-12)
    rng = np.random.default_rng(0)
    X = np.clip(p.x_opt + rng.normal(scale=0.05, size=(300, 7)) * half, p.lb, p.ub)
    F = p.evaluate(X)
    assert np.all(F >= f_opt - 1e-12)
    assert np.mean(F > f_opt + 1e-12) > 0.5  # (step is flat near its optimum, not everywhere)
    # the unrotated, unshifted problem is not minimal there
    assert f.problem(7).evaluate(p.x_opt[None, :])[0] > f_opt + 1e-9


def test_shifted_rotated_instances_are_seeded():
    f = FUNCTIONS[0]
    a, b, c = f.shifted_rotated(5, rng=3), f.shifted_rotated(5, rng=3), f.shifted_rotated(5, rng=4)
    assert np.array_equal(a.x_opt, b.x_opt) and np.array_equal(a.rotation, b.rotation)
    assert not np.array_equal(a.x_opt, c.x_opt)
    s = f.shifted_rotated(5, rng=3, rotate=False)
    assert np.array_equal(s.rotation, np.eye(5)) and s.name == "sphere-shifted"
