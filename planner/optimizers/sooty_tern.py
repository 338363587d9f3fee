"""Sooty tern optimization algorithm (STOA).

Reference: Dhiman, G. and Kaur, A. (2019). STOA: A bio-inspired based optimization
algorithm for industrial engineering problems. Engineering Applications of
Artificial Intelligence 82, 148-174.

Update rule, per tern ``x`` and the best position ``x_best`` (element-wise):

* collision avoidance ``C = S_A x`` with ``S_A = C_f - C_f t / T``, ``C_f = 2``;
* convergence towards the best ``M = C_B (x_best - x)``, ``C_B = 0.5 rand``;
* ``D = C + M``;
* spiral attack ``x <- x_best + D * u exp(v l) cos(2 pi l)``, ``l ~ U(-1, 1)``,
  ``u = v = 1``, then projection onto the box.

[decide] The printed attack equation multiplies by ``P_bst`` instead of adding it
and uses a radius ``u exp(k v)`` with ``k in [0, 2 pi]`` (up to e^(2 pi) = 535);
taken literally it is neither translation invariant nor bounded.  We use the
additive spiral of the authors' published code (the form shared with the whale
optimizer), with the paper's ``C_f``, ``C_B``, ``u`` and ``v``.  One evaluation
per tern per iteration; ``t / T`` is the budget progress.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register

__all__ = ["STOA", "stoa_move"]


def stoa_move(
    X: np.ndarray, best: np.ndarray, s_a: float, rng: np.random.Generator, u: float = 1.0, v: float = 1.0
) -> np.ndarray:
    """One STOA position update (unrepaired).

    Parameters
    ----------
    X : ndarray, shape (n, dim)
    best : ndarray, shape (dim,)
    s_a : float
        Collision-avoidance factor ``S_A`` of this iteration.
    u, v : float
        Spiral constants.

    Returns
    -------
    ndarray, shape (n, dim)
    """
    c_b = 0.5 * rng.random(X.shape)
    D = s_a * X + c_b * (best - X)
    ell = rng.uniform(-1.0, 1.0, X.shape)
    return best + D * (u * np.exp(v * ell) * np.cos(2.0 * np.pi * ell))


@register("stoa")
class STOA(Optimizer):
    """Dhiman & Kaur's sooty tern optimizer.

    Parameters
    ----------
    pop_size : int
        Number of terns.
    c_f : float
        Initial collision-avoidance factor (decreases linearly to 0).
    u, v : float
        Spiral constants.
    """

    def __init__(self, pop_size: int = 50, c_f: float = 2.0, u: float = 1.0, v: float = 1.0):
        if pop_size < 1:
            raise InputError("stoa: pop_size must be >= 1")
        self.pop_size = int(pop_size)
        self.c_f, self.u, self.v = float(c_f), float(u), float(v)

    def _search(self, problem, rng):
        X = initial_population(problem, self.pop_size, rng)
        F = yield X
        while True:
            best = self.best_x if self.best_x is not None else X[0]  # all costs infinite
            s_a = self.c_f * (1.0 - self.progress())
            X = np.clip(stoa_move(X, best, s_a, rng, self.u, self.v), problem.lb, problem.ub)
            F = yield X
            self._end_iteration(F)
