"""Particle swarm optimization with a linearly decreasing inertia weight.

References: Kennedy, J. and Eberhart, R. (1995). Particle swarm optimization.
Proc. IEEE ICNN, 1942-1948.  Shi, Y. and Eberhart, R. (1998). A modified particle
swarm optimizer. Proc. IEEE CEC, 69-73 (the inertia weight).

Update rule (global best topology), per particle ``i`` and iteration ``t``::

    v_i <- w_t v_i + c1 r1 (p_i - x_i) + c2 r2 (g - x_i),   r1, r2 ~ U(0, 1)^D
    v_i <- clip(v_i, -v_max, v_max),   v_max = vmax_ratio * (ub - lb)
    x_i <- x_i + v_i, projected onto the box; velocity components that hit a
           bound are set to zero (absorbing walls)

with ``w_t`` decreasing linearly from ``w_start = 0.9`` to ``w_end = 0.4`` over
the budget progress, and ``c1 = c2 = 2`` as in the IBSO paper.  One evaluation
per particle per iteration.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register

__all__ = ["PSO", "pso_velocity"]


def pso_velocity(V, X, P, g, w: float, c1: float, c2: float, v_max, rng: np.random.Generator):
    """The clamped PSO velocity update.

    Parameters
    ----------
    V, X, P : ndarray, shape (n, dim)
        Velocities, positions and personal bests.
    g : ndarray, shape (dim,)
        Global best.
    w, c1, c2 : float
        Inertia weight and acceleration coefficients.
    v_max : ndarray, shape (dim,)
        Velocity clamp.

    Returns
    -------
    ndarray, shape (n, dim)
    """
    r1 = rng.random(X.shape)
    r2 = rng.random(X.shape)
    V = w * V + c1 * r1 * (P - X) + c2 * r2 * (g - X)
    return np.clip(V, -v_max, v_max)


@register("pso")
class PSO(Optimizer):
    """Global-best PSO with inertia weight (Shi & Eberhart 1998).

    Parameters
    ----------
    pop_size : int
        Number of particles.
    w_start, w_end : float
        Inertia weight at the start and the end of the budget.
    c1, c2 : float
        Cognitive and social coefficients.
    vmax_ratio : float
        Velocity clamp as a fraction of the box width.
    """

    def __init__(
        self,
        pop_size: int = 50,
        w_start: float = 0.9,
        w_end: float = 0.4,
        c1: float = 2.0,
        c2: float = 2.0,
        vmax_ratio: float = 0.2,
    ):
        if pop_size < 1:
            raise InputError("pso: pop_size must be >= 1")
        if vmax_ratio <= 0:
            raise InputError("pso: vmax_ratio must be positive")
        self.pop_size = int(pop_size)
        self.w_start, self.w_end = float(w_start), float(w_end)
        self.c1, self.c2 = float(c1), float(c2)
        self.vmax_ratio = float(vmax_ratio)

    def _search(self, problem, rng):
        v_max = self.vmax_ratio * problem.width
        X = initial_population(problem, self.pop_size, rng)
        V = rng.uniform(-1.0, 1.0, X.shape) * v_max
        F = yield X
        P, FP = X.copy(), F.copy()
        while True:
            g = P[np.argmin(FP)]
            w = self.w_start + (self.w_end - self.w_start) * self.progress()
            V = pso_velocity(V, X, P, g, w, self.c1, self.c2, v_max, rng)
            X = X + V
            hit = (X < problem.lb) | (X > problem.ub)
            X = np.clip(X, problem.lb, problem.ub)
            V[hit] = 0.0
            F = yield X
            better = F < FP
            P[better], FP[better] = X[better], F[better]
            self._end_iteration(F)
