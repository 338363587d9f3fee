"""Core abstractions: Problem, Termination, History/Result, normalize_rng, registry, minimize."""
from __future__ import annotations

import json

import numpy as np
import pytest

from planner import FunctionProblem, History, Problem, Termination, as_termination, minimize
from planner.optimizers import create, get, normalize_rng, register
from planner.optimizers.base import clip_to_bounds, initial_population, uniform_population


def square_sum(X):
    return np.sum(X ** 2, axis=1)


# ------------------------------------------------------------------ Problem
@pytest.mark.parametrize("lb, ub", [([0.0, 1.0], [1.0]), ([], []), ([0.0, np.inf], [1.0, 2.0]),
                                    ([1.0, 0.0], [1.0, 1.0]), ([[0.0]], [[1.0]])])
def test_problem_rejects_bad_bounds(lb, ub):
    with pytest.raises(ValueError, match="named"):
        FunctionProblem(square_sum, lb, ub, name="named")


def test_problem_bounds_are_read_only_floats():
    p = FunctionProblem(square_sum, [0, -1], [2, 1])
    assert p.lb.dtype == float and p.n_var == 2
    assert np.array_equal(p.width, [2.0, 2.0])
    with pytest.raises(ValueError):
        p.lb[0] = 5.0


def test_evaluate_shapes_and_nan_as_worst():
    p = FunctionProblem(lambda X: np.where(X[:, 0] > 0, np.nan, X[:, 1]), [-1, -1], [1, 1])
    F = p.evaluate([[0.5, 0.2], [-0.5, 0.3]])
    assert F.shape == (2,)
    assert F[0] == np.inf and F[1] == pytest.approx(0.3)
    assert p.evaluate([-0.5, 0.7]).shape == (1,)  # one point as a 1-D vector
    with pytest.raises(ValueError, match=r"\(S, 2\)"):
        p.evaluate(np.zeros((3, 3)))


def test_default_terms_and_decode():
    p = FunctionProblem(square_sum, [-1, -1], [1, 1])
    terms = p.evaluate_terms([[0.5, 0.5]])
    assert set(terms) == {"cost"} and terms["cost"][0] == pytest.approx(0.5)
    assert np.array_equal(p.decode([0.1, 0.2]), [0.1, 0.2])


def test_base_problem_is_abstract_and_helpers_respect_the_box():
    p = FunctionProblem(square_sum, [0, 10], [1, 20])
    X = uniform_population(p, 200, np.random.default_rng(0))
    assert X.shape == (200, 2) and np.all(X >= p.lb) and np.all(X < p.ub)
    C = clip_to_bounds(np.array([[-5.0, 50.0], [0.5, 15.0]]), p)
    assert np.array_equal(C, [[0.0, 20.0], [0.5, 15.0]])
    assert "n_var=2" in repr(p)
    assert issubclass(FunctionProblem, Problem)


def test_initial_population_uses_the_problems_own_starts_when_it_has_them():
    p = FunctionProblem(square_sum, [0, 10], [1, 20])
    same = initial_population(p, 5, np.random.default_rng(3))
    assert np.array_equal(same, uniform_population(p, 5, np.random.default_rng(3)))
    p.initial_population = lambda n, rng: np.tile([0.25, 12.0], (n, 1))
    assert np.array_equal(initial_population(p, 4, np.random.default_rng(3)), np.tile([0.25, 12.0], (4, 1)))


# --------------------------------------------------------------- Termination
@pytest.mark.parametrize("kwargs", [{}, {"max_evals": 0}, {"max_iter": 2.5}, {"stall_iter": -1},
                                    {"max_time_s": 0.0}, {"max_time_s": np.inf},
                                    {"max_evals": 10, "stall_tol": -1.0}])
def test_termination_rejects_bad_limits(kwargs):
    with pytest.raises(ValueError, match="termination"):
        Termination(**kwargs)


def test_termination_reason_order_and_limits():
    t = Termination(max_evals=100, max_iter=10, stall_iter=3, target=0.0)
    assert t.reason(50, 5, 0.0, 0, 1.0) is None
    assert t.reason(100, 5, 0.0, 0, 1.0) == "max_evals"
    assert t.reason(50, 10, 0.0, 0, 1.0) == "max_iter"
    assert t.reason(50, 5, 0.0, 3, 1.0) == "stall"
    assert t.reason(100, 10, 0.0, 3, -1.0) == "target"  # success wins over every limit
    assert Termination(max_time_s=1.0).reason(0, 0, 1.5, 0, 1.0) == "max_time"


def test_termination_combination_takes_the_tighter_limits():
    a = Termination(max_evals=100, target=1.0)
    b = Termination(max_evals=50, max_iter=7, stall_iter=4, stall_tol=0.1, target=2.0)
    c = a | b
    assert (c.max_evals, c.max_iter, c.stall_iter, c.stall_tol, c.target) == (50, 7, 4, 0.1, 2.0)
    assert (b | a) == c


def test_as_termination():
    assert as_termination(500) == Termination(max_evals=500)
    assert as_termination({"max_iter": 3}) == Termination(max_iter=3)
    t = Termination(stall_iter=2)
    assert as_termination(t) is t
    for bad in (True, 2.5, "100", None):
        with pytest.raises(TypeError):
            as_termination(bad)


# ------------------------------------------------------------ History/Result
def test_history_round_trips_through_json_with_infinities():
    h = History(np.array([10, 20, 30]), np.array([np.inf, 2.0, 1.5]), np.array([np.inf, 3.0, 2.0]))
    d = json.loads(json.dumps(h.to_dict(), allow_nan=False))
    assert d["best"][0] is None
    back = History.from_dict(d)
    assert len(back) == 3
    assert np.array_equal(back.n_evals, h.n_evals)
    assert np.array_equal(back.best, h.best) and np.array_equal(back.mean, h.mean)


def test_result_to_dict_is_json_and_matches_the_run():
    p = FunctionProblem(square_sum, [-2, -2], [2, 2], name="sq")
    res = minimize(p, "random", 250, rng=7, batch=100)
    d = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert d["problem"] == "sq" and d["optimizer"] == "random"
    assert d["n_evals"] == 250 and d["seed"] == 7 and d["stop_reason"] == "max_evals"
    assert d["best"] == pytest.approx(float(square_sum(np.array([d["x"]]))[0]))
    assert d["history"]["n_evals"] == [100, 200, 250]  # last row: the cut final batch
    assert History.from_dict(d["history"]).best[-1] == pytest.approx(res.f)
    assert res.n_iter == 2 and res.wall_time_s >= 0


def test_result_terms_come_from_problems_that_have_them():
    class Terms(FunctionProblem):
        def _evaluate_terms(self, X):
            return {"length": X[:, 0] * 2.0, "violation": X[:, 1] * 0.0}

    res = minimize(Terms(square_sum, [0, 0], [1, 1]), "random", 50, rng=0)
    assert set(res.terms) == {"length", "violation"}
    assert res.terms["length"] == pytest.approx(2.0 * res.x[0])


# ------------------------------------------------------------------- rng
def test_normalize_rng():
    g, seed = normalize_rng(5)
    assert seed == 5 and g.random() == np.random.default_rng(5).random()
    own = np.random.default_rng(1)
    assert normalize_rng(own) == (own, None)
    g, seed = normalize_rng(np.int64(3))
    assert seed == 3
    g, seed = normalize_rng(None)
    assert isinstance(g, np.random.Generator) and seed is None
    g, seed = normalize_rng(np.random.SeedSequence(9))
    assert seed is None and g.random() == np.random.default_rng(np.random.SeedSequence(9)).random()
    with pytest.raises(ValueError):
        normalize_rng(-1)
    for bad in (True, 1.5, "3"):
        with pytest.raises(TypeError):
            normalize_rng(bad)


# ------------------------------------------------------- registry/minimize
def test_registry_errors():
    with pytest.raises(KeyError, match="unknown optimizer 'nope'"):
        get("nope")
    with pytest.raises(ValueError, match="registered twice"):
        register("pso")(type("Other", (get("random"),), {}))
    opt = create("random", batch=3)
    assert opt.name == "random" and opt.batch == 3 and "batch=3" in repr(opt)


def test_minimize_errors():
    p = FunctionProblem(square_sum, [0], [1])
    with pytest.raises(ValueError, match="budget"):
        minimize(p, "random")
    with pytest.raises(KeyError):
        minimize(p, "nope", 10)
    with pytest.raises(ValueError, match="options"):
        minimize(p, create("random"), 10, batch=5)
    with pytest.raises(TypeError):
        minimize(p, "random", 10, no_such_option=1)
    with pytest.raises(ValueError, match="batch"):
        minimize(p, "random", 10, batch=0)


def test_minimize_accepts_an_instance_and_a_dict_budget():
    p = FunctionProblem(square_sum, [-1], [1])
    res = minimize(p, create("random", batch=4), {"max_iter": 3}, rng=0)
    assert res.n_evals == 12 and res.n_iter == 3 and res.stop_reason == "max_iter"


def test_result_before_any_evaluation_raises():
    opt = create("random").setup(FunctionProblem(square_sum, [0], [1]), 10, rng=0)
    with pytest.raises(RuntimeError, match="nothing has been evaluated"):
        opt.result()
    assert opt.progress() == 0.0
    opt.tell(square_sum(opt.ask()))
    assert opt.progress() == 1.0 and opt.done
    with pytest.raises(RuntimeError, match="stopped"):
        opt.ask()
