"""Ant colony optimization for continuous domains (ACO_R).

Reference: Socha, K. and Dorigo, M. (2008). Ant colony optimization for continuous
domains. European Journal of Operational Research 185(3), 1155-1173.

Update rule: an archive of the ``k`` best solutions ``s_1..s_k`` (sorted by cost)
is the pheromone.  Solution ``l`` (rank, 1-based) has the weight::

    w_l = exp(-(l - 1)^2 / (2 q^2 k^2)) / (q k sqrt(2 pi))

Each of the ``pop_size`` ants picks a guide ``l`` with probability
``w_l / sum(w)`` and samples every coordinate ``i`` from a Gaussian kernel
``N(s_l^i, sigma_l^i)`` with::

    sigma_l^i = xi * sum_e |s_e^i - s_l^i| / (k - 1)

then the ants' solutions join the archive and the worst are dropped, keeping
``k``.  One evaluation per ant.  ``q`` small favours the best solutions; ``xi``
large slows convergence.  Samples outside the box are projected onto it.
Socha & Dorigo use ``k = 50``, ``q = 1e-4``, ``xi = 0.85`` with 2 ants; with a
larger colony a larger ``q`` keeps the guides diverse (default 0.1).
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register

__all__ = ["ACOR", "archive_weights", "kernel_sample", "best_of"]


def archive_weights(k: int, q: float) -> np.ndarray:
    """Selection probabilities of the ranks ``1..k``, shape ``(k,)``, summing to 1."""
    ranks = np.arange(k, dtype=float)
    w = np.exp(-(ranks**2) / (2.0 * (q * k) ** 2))
    return w / w.sum()


def best_of(k: int, *pairs) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` best rows of the stacked ``(X, F)`` pairs, sorted best first (stable).

    Parameters
    ----------
    k : int
    *pairs : tuple of (ndarray (n_i, dim), ndarray (n_i,))

    Returns
    -------
    X : ndarray, shape (k, dim)
    F : ndarray, shape (k,)
    """
    X = np.concatenate([x for x, _ in pairs])
    F = np.concatenate([f for _, f in pairs])
    keep = np.argsort(F, kind="stable")[:k]
    return X[keep], F[keep]


def kernel_sample(S: np.ndarray, p: np.ndarray, n: int, xi: float, rng: np.random.Generator) -> np.ndarray:
    """``n`` samples from the Gaussian kernel of the sorted archive ``S``.

    Parameters
    ----------
    S : ndarray, shape (k, dim)
        Archive, best first (``k >= 2``).
    p : ndarray, shape (k,)
        Guide probabilities.
    n : int
        Number of samples.
    xi : float
        Spread factor.

    Returns
    -------
    ndarray, shape (n, dim)
    """
    k = S.shape[0]
    guide = rng.choice(k, size=n, p=p)
    mu = S[guide]
    sigma = xi * np.abs(S[None, :, :] - mu[:, None, :]).sum(axis=1) / (k - 1)
    return mu + sigma * rng.standard_normal(mu.shape)


@register("aco-r")
class ACOR(Optimizer):
    """Socha & Dorigo's ACO_R.

    Parameters
    ----------
    pop_size : int
        Ants (new solutions) per iteration.
    archive_size : int
        ``k``, solutions kept as pheromone (>= 2).
    q : float
        Locality of the guide selection.
    xi : float
        Kernel spread (convergence speed).
    """

    def __init__(self, pop_size: int = 50, archive_size: int = 50, q: float = 0.1, xi: float = 0.85):
        if pop_size < 1:
            raise InputError("aco-r: pop_size must be >= 1")
        if archive_size < 2:
            raise InputError("aco-r: archive_size must be >= 2")
        if q <= 0 or xi <= 0:
            raise InputError("aco-r: q and xi must be positive")
        self.pop_size = int(pop_size)
        self.archive_size = int(archive_size)
        self.q, self.xi = float(q), float(xi)

    def _search(self, problem, rng):
        k = self.archive_size
        S = initial_population(problem, k, rng)
        FS = yield S
        S, FS = best_of(k, (S, FS))
        p = archive_weights(k, self.q)
        while True:
            X = np.clip(kernel_sample(S, p, self.pop_size, self.xi, rng), problem.lb, problem.ub)
            F = yield X
            S, FS = best_of(k, (S, FS), (X, F))
            self._end_iteration(FS)
