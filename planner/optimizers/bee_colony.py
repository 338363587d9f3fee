"""Artificial bee colony (ABC) and gbest-guided ABC (GABC).

References: Karaboga, D. (2005). An idea based on honey bee swarm for numerical
optimization. Technical report TR06, Erciyes University.  Karaboga, D. and
Basturk, B. (2007). A powerful and efficient algorithm for numerical function
optimization: artificial bee colony (ABC) algorithm. J. Global Optimization 39,
459-471.  Zhu, G. and Kwong, S. (2010). Gbest-guided artificial bee colony
algorithm for numerical function optimization. Applied Mathematics and
Computation 217(7), 3166-3173.

Update rule: a colony of ``pop_size`` bees tends ``SN = pop_size // 2`` food
sources ``x_i``.  Every move changes ONE random coordinate ``j``::

    v_ij = x_ij + phi_ij (x_ij - x_kj),   phi ~ U(-1, 1), k != i random    (ABC)
    v_ij = x_ij + phi_ij (x_ij - x_kj) + psi_ij (y_j - x_ij),
                                          psi ~ U(0, C), y = best source  (GABC)

and ``v_i`` replaces ``x_i`` only if it is better (greedy), else the source's
trial counter grows.  Employed bees: one move per source.  Onlooker bees: ``SN``
moves at sources drawn with probability proportional to the fitness
``1 / (1 + f)`` (``1 + |f|`` for ``f < 0``).  Scout: the source whose trial count
exceeds ``limit`` the most is abandoned for a uniform random one (at most one per
cycle, as in Karaboga's code).  Evaluations per cycle: ``2 SN`` (+1 with a scout).

[decide] Onlookers are evaluated as one array: several onlookers that pick the
same source all start from it, and the best of their candidates is the one kept.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register

__all__ = ["ABC", "GABC", "abc_fitness", "neighbour_moves"]


def abc_fitness(F: np.ndarray) -> np.ndarray:
    """Karaboga's fitness of costs ``F`` (shape ``(n,)``): larger is better."""
    F = np.asarray(F, dtype=float)
    with np.errstate(divide="ignore", over="ignore"):
        fit = np.where(F >= 0, 1.0 / (1.0 + np.abs(F)), 1.0 + np.abs(F))
    return np.where(np.isfinite(F), fit, 0.0)


def neighbour_moves(
    X: np.ndarray, idx: np.ndarray, rng: np.random.Generator, gbest: np.ndarray | None = None, C: float = 1.5
):
    """One-coordinate neighbour candidates of the sources ``X[idx]``.

    Parameters
    ----------
    X : ndarray, shape (SN, dim)
        Food sources (``SN >= 2``).
    idx : ndarray of int, shape (m,)
        Which source each candidate starts from.
    gbest : ndarray, shape (dim,), optional
        Best source; when given the GABC term ``psi (y_j - x_ij)`` is added.
    C : float
        Upper bound of ``psi ~ U(0, C)``.

    Returns
    -------
    V : ndarray, shape (m, dim)
        Candidates, equal to ``X[idx]`` except in one coordinate (unrepaired).
    j : ndarray of int, shape (m,)
        The changed coordinate of each candidate.
    """
    SN, dim = X.shape
    m = idx.size
    # a partner k != i, uniform over the other sources
    k = rng.integers(0, SN - 1, size=m)
    k = k + (k >= idx)
    j = rng.integers(0, dim, size=m)
    rows = np.arange(m)
    V = X[idx].copy()
    xij = V[rows, j]
    phi = rng.uniform(-1.0, 1.0, size=m)
    V[rows, j] = xij + phi * (xij - X[k, j])
    if gbest is not None:
        psi = rng.uniform(0.0, C, size=m)
        V[rows, j] += psi * (gbest[j] - xij)
    return V, j


@register("abc")
class ABC(Optimizer):
    """Karaboga's artificial bee colony.

    Parameters
    ----------
    pop_size : int
        Colony size (employed + onlooker bees); ``pop_size // 2`` food sources.
    limit : int or None
        Abandonment limit; ``None`` means Karaboga & Basturk's ``SN * dim``.
    """

    _guided = False

    def __init__(self, pop_size: int = 50, limit: int | None = None, C: float = 1.5):
        if pop_size < 4:
            raise InputError(f"{self.name}: pop_size must be >= 4 (two food sources)")
        if limit is not None and limit < 1:
            raise InputError(f"{self.name}: limit must be >= 1")
        if C < 0:
            raise InputError(f"{self.name}: C must be >= 0")
        self.pop_size = int(pop_size)
        self.limit = None if limit is None else int(limit)
        self.C = float(C)

    def _candidates(self, X, FX, idx, rng):
        gbest = X[np.argmin(FX)] if self._guided else None
        V, _ = neighbour_moves(X, idx, rng, gbest=gbest, C=self.C)
        return np.clip(V, self.problem.lb, self.problem.ub)

    def _search(self, problem, rng):
        SN = self.pop_size // 2
        limit = self.limit if self.limit is not None else SN * problem.n_var
        X = initial_population(problem, SN, rng)
        FX = yield X
        FX = FX.copy()
        trials = np.zeros(SN, dtype=int)
        all_src = np.arange(SN)
        while True:
            # employed bees: one candidate per source, greedy
            V = self._candidates(X, FX, all_src, rng)
            FV = yield V
            better = FV < FX
            X[better], FX[better] = V[better], FV[better]
            trials = np.where(better, 0, trials + 1)
            # onlooker bees: sources by fitness-proportional selection
            fit = abc_fitness(FX)
            p = fit / fit.sum() if fit.sum() > 0 else np.full(SN, 1.0 / SN)
            idx = rng.choice(SN, size=SN, p=p)
            V = self._candidates(X, FX, idx, rng)
            FV = yield V
            order = np.lexsort((FV, idx))  # by source, then cost
            first = np.ones(order.size, dtype=bool)
            first[1:] = idx[order][1:] != idx[order][:-1]
            best_of = order[first]  # best candidate per chosen source
            src = idx[best_of]
            better = FV[best_of] < FX[src]
            won = src[better]
            X[won], FX[won] = V[best_of[better]], FV[best_of[better]]
            chosen = np.zeros(SN, dtype=bool)
            chosen[src] = True
            improved = np.zeros(SN, dtype=bool)
            improved[won] = True
            trials = np.where(improved, 0, trials + (chosen & ~improved))
            # scout: abandon the most exhausted source beyond the limit
            worst = int(np.argmax(trials))
            if trials[worst] > limit:
                x_new = initial_population(problem, 1, rng)
                f_new = yield x_new
                X[worst], FX[worst] = x_new[0], f_new[0]
                trials[worst] = 0
            self._end_iteration(FX)


@register("gabc")
class GABC(ABC):
    """Gbest-guided ABC (Zhu & Kwong 2010): ABC moves pulled towards the best source.

    Parameters as :class:`ABC`; ``C`` (default 1.5, the paper's best value) bounds
    the guidance coefficient ``psi ~ U(0, C)``.
    """

    _guided = True
