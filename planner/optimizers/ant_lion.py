"""Ant lion optimizer (ALO).

Reference: Mirjalili, S. (2015). The ant lion optimizer. Advances in Engineering
Software 83, 80-98.

Update rule: ``N`` antlions (the archive of good positions) and ``N`` ants.  In
iteration ``t`` every ant walks randomly around an antlion chosen by roulette
wheel and around the elite (the best antlion); each walk is a cumulative sum of
+-1 steps, min-max normalised into a box around its antlion that shrinks as
``1 / I``::

    c = antlion - w / (2 I),  d = antlion + w / (2 I),   w = ub - lb
    I = 1 + 10^k t / T,  k = 0 (t <= 0.1 T), 2 (> 0.1 T), 3 (> 0.5 T),
                          4 (> 0.75 T), 5 (> 0.9 T), 6 (> 0.95 T)
    ant = (R_antlion + R_elite) / 2

then the ants are evaluated and the best ``N`` of antlions and ants become the
new antlions (an antlion "catches" a fitter ant).  One evaluation per ant.

[decide] Mirjalili's code walks ``T`` steps per ant, dimension and iteration (cost
``O(N D T)`` per iteration, quadratic in the budget); here each walk has
``walk_steps`` steps and is read at the step ``ceil(progress * walk_steps)``,
which keeps the shape of the search at a bounded cost.  The shrinking box is
centred on the antlion with the box half-width (Mirjalili's ``lb / I`` and
``ub / I`` for the symmetric boxes he uses); the roulette wheel weights the
antlions by rank, ``N - rank``, since ``1 / f`` (his code) fails for ``f <= 0``.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.aco_r import best_of
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register

__all__ = ["ALO", "shrink_ratio", "normalized_walks"]


def shrink_ratio(progress: float) -> float:
    """Mirjalili's ratio ``I`` at budget progress ``t / T`` in [0, 1]."""
    k = 0
    for threshold, exponent in ((0.1, 2), (0.5, 3), (0.75, 4), (0.9, 5), (0.95, 6)):
        if progress > threshold:
            k = exponent
    return 1.0 + (10.0**k) * progress if k else 1.0


def normalized_walks(
    centers: np.ndarray, half_width: np.ndarray, n_steps: int, position: int, rng: np.random.Generator
) -> np.ndarray:
    """Random walks min-max normalised into ``[c - h, c + h]``, read at ``position``.

    Parameters
    ----------
    centers : ndarray, shape (n, dim)
        Centre of each walk's box (the antlion).
    half_width : ndarray, shape (dim,)
        Half-width of the box.
    n_steps : int
        Steps of each walk.
    position : int
        Step to read, ``0 <= position <= n_steps``.

    Returns
    -------
    ndarray, shape (n, dim)
    """
    n, dim = centers.shape
    dtype = np.int8 if n_steps < 127 else np.int32  # small integers: the walk is the hot loop
    steps = rng.integers(0, 2, size=(n_steps, n, dim), dtype=dtype) * dtype(2) - dtype(1)
    walk = np.cumsum(steps, axis=0, dtype=dtype)
    a = np.minimum(walk.min(axis=0), 0)  # the walk starts at 0
    b = np.maximum(walk.max(axis=0), 0)  # b > a: a walk of >= 1 step always moves
    here = walk[position - 1] if position > 0 else np.zeros_like(a)
    unit = (here - a) / (b - a).astype(float)
    return centers - half_width + 2.0 * half_width * unit


@register("alo")
class ALO(Optimizer):
    """Mirjalili's ant lion optimizer.

    Parameters
    ----------
    pop_size : int
        Number of ants (and of antlions).
    walk_steps : int
        Steps of each random walk.
    """

    def __init__(self, pop_size: int = 50, walk_steps: int = 32):
        if pop_size < 2:
            raise InputError("alo: pop_size must be >= 2")
        if walk_steps < 1:
            raise InputError("alo: walk_steps must be >= 1")
        self.pop_size = int(pop_size)
        self.walk_steps = int(walk_steps)

    def _search(self, problem, rng):
        N = self.pop_size
        A = initial_population(problem, N, rng)
        FA = yield A
        A, FA = best_of(N, (A, FA))
        p = (N - np.arange(N)).astype(float)
        p /= p.sum()
        while True:
            prog = self.progress()
            half = problem.width / (2.0 * shrink_ratio(prog))
            pos = max(1, int(np.ceil(prog * self.walk_steps)))
            chosen = A[rng.choice(N, size=N, p=p)]
            RA = normalized_walks(chosen, half, self.walk_steps, pos, rng)
            RE = normalized_walks(np.broadcast_to(A[0], (N, problem.n_var)), half, self.walk_steps, pos, rng)
            ants = np.clip((RA + RE) / 2.0, problem.lb, problem.ub)
            F = yield ants
            A, FA = best_of(N, (A, FA), (ants, F))
            self._end_iteration(FA)
