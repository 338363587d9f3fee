"""The paper's TSP baselines: a discrete swap-sequence PSO and a MAX-MIN ant system.

* PSO: K.-P. Wang, L. Huang, C.-G. Zhou, W. Pang, "Particle swarm optimization for traveling
  salesman problem", ICMLC 2003.  A velocity is a list of swaps; ``x - y`` is the swap sequence
  that turns ``y`` into ``x``; ``v <- w.v (+) a (pbest - x) (+) b (gbest - x)`` keeps each swap of
  the inertia with probability ``w`` and of the two attractions with random probabilities
  ``a, b ~ U(0, c1), U(0, c2)`` (capped at 1), truncated to ``v_max`` swaps; ``x <- x + v``.
* ACO: T. Stuetzle, H. Hoos, "MAX-MIN ant system", Future Gener. Comput. Syst. 16 (2000).
  Random-proportional construction ``p ~ tau^alpha eta^beta`` (``eta = 1/d``), evaporation
  ``rho``, deposit ``1/L`` by the iteration-best ant (every ``gb_every``-th iteration the best so
  far), trail limits ``tau_max = 1/(rho L_best)``, ``tau_min`` from ``p_best``; all ants build
  their tours together, one vectorized step per city.

Both are plain (no local search), as the paper's comparison uses them.  They search permutations
of the transformed graph (:func:`planner.tours.mtsp.transform`) with the vectorized objective
:func:`planner.tours.mtsp.giant_costs`, so the same code serves TSP and MTSP.  Registered as
``pso`` and ``aco`` in :mod:`planner.tours.registry`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from planner.tours.base import TourSolver
from planner.tours.mtsp import giant_costs, giant_to_routes, transform
from planner.tours.registry import register
from planner.tours.validate import tour_lengths

__all__ = ["SwapPSO", "MaxMinACO", "swap_sequence", "apply_swaps"]


def swap_sequence(a: np.ndarray, b: np.ndarray) -> list[tuple[int, int]]:
    """The swaps (position pairs) that turn permutation ``a`` into ``b``, applied in order."""
    cur = list(a)  # ``a`` with the swaps so far applied
    pos = {v: k for k, v in enumerate(cur)}
    out = []
    for k, v in enumerate(b):
        if cur[k] != v:
            j = pos[v]
            out.append((k, j))
            pos[cur[k]], pos[v] = j, k
            cur[k], cur[j] = cur[j], cur[k]
    return out


def apply_swaps(x: np.ndarray, swaps) -> None:
    """Apply position swaps to ``x`` in place."""
    for i, j in swaps:
        x[i], x[j] = x[j], x[i]


def _cost_and_graph(problem) -> tuple[Callable[[np.ndarray], np.ndarray], np.ndarray]:
    """The vectorized objective of transformed-graph tours, and that graph."""
    D, n, m = problem.D, problem.n, problem.salesmen
    if m == 1:
        return (lambda P: tour_lengths(D, P)), D
    return (
        (lambda P: giant_costs(D, P, n, m, problem.objective, problem.depot)),
        transform(D, m, problem.depot),
    )


def _mean(F: np.ndarray) -> float:
    fin = np.isfinite(F)
    return float(np.mean(F[fin])) if fin.any() else np.inf


@register("pso")
class SwapPSO(TourSolver):
    """Swap-sequence PSO over permutations (Wang et al. 2003)."""

    def __init__(
        self, pop_size: int = 50, w: float = 0.5, c1: float = 1.0, c2: float = 1.0, v_max: int | None = None
    ):
        self.pop_size, self.w, self.c1, self.c2, self.v_max = int(pop_size), w, c1, c2, v_max

    def _search(self, problem, rng):
        cost, T = _cost_and_graph(problem)
        N, pop_size, w = len(T), self.pop_size, self.w
        v_max = self.v_max or max(2, N // 2)
        X = np.stack([rng.permutation(N) for _ in range(pop_size)])
        F = self.evaluate_population(cost, X)
        Pb, PF = X.copy(), F.copy()
        V: list[list] = [[] for _ in range(pop_size)]
        self.end_iteration(_mean(F))
        while not self.done:
            g = int(np.argmin(PF))
            for i in range(pop_size):
                a, b = min(1.0, self.c1 * rng.random()), min(1.0, self.c2 * rng.random())
                keep = [s for s in V[i] if rng.random() < w]
                to_p = [s for s in swap_sequence(X[i], Pb[i]) if rng.random() < a]
                x = X[i].copy()
                apply_swaps(x, to_p)
                to_g = [s for s in swap_sequence(x, Pb[g]) if rng.random() < b]
                V[i] = (keep + to_p + to_g)[:v_max]
                apply_swaps(X[i], V[i])
            F = self.evaluate_population(cost, X)
            better = F < PF
            Pb[better], PF[better] = X[better], F[better]
            self.end_iteration(_mean(F))
        return giant_to_routes(self.best, problem.n, problem.depot)


@register("aco")
class MaxMinACO(TourSolver):
    """MAX-MIN ant system (Stuetzle & Hoos 2000) on the transformed graph, heuristic ``1/d``."""

    def __init__(
        self,
        n_ants: int | None = None,
        alpha: float = 1.0,
        beta: float = 3.0,
        rho: float = 0.02,
        p_best: float = 0.05,
        gb_every: int = 5,
    ):
        self.n_ants, self.alpha, self.beta, self.rho = n_ants, alpha, beta, rho
        self.p_best, self.gb_every = p_best, int(gb_every)

    def _search(self, problem, rng):
        cost, D = _cost_and_graph(problem)
        alpha, rho, p_best, gb_every = self.alpha, self.rho, self.p_best, self.gb_every
        N = len(D)
        n_ants = self.n_ants or min(N, 50)
        Df = D.astype(float)
        eta = 1.0 / np.where(Df > 0, Df, np.inf)
        np.fill_diagonal(eta, 0.0)
        heur = eta**self.beta
        tau = np.ones((N, N))
        rows = np.arange(n_ants)
        best_tour, best_cost = None, np.inf
        it = 0
        while not self.done:
            T = np.empty((n_ants, N), dtype=np.intp)
            cur = rng.integers(N, size=n_ants)
            T[:, 0] = cur
            free = np.ones((n_ants, N), dtype=bool)
            free[rows, cur] = False
            weight = tau**alpha * heur
            for k in range(1, N):
                W = weight[cur] * free
                cum = np.cumsum(W, axis=1)
                total = cum[:, -1]
                r = rng.random(n_ants) * total
                nxt = np.minimum((cum <= r[:, None]).sum(axis=1), N - 1)
                dead = (total <= 0) | ~free[rows, nxt]
                if dead.any():  # numerical corner: take the first free city
                    nxt[dead] = np.argmax(free[dead], axis=1)
                T[:, k] = nxt
                free[rows, nxt] = False
                cur = nxt
            F = self.evaluate_population(cost, T)
            i = int(np.argmin(F))
            if F[i] < best_cost:
                best_tour, best_cost = T[i].copy(), F[i]
            dep_tour, dep_cost = (best_tour, best_cost) if it % gb_every == gb_every - 1 else (T[i], F[i])
            tau_max = 1.0 / (rho * best_cost)
            pdec = p_best ** (1.0 / N)
            tau_min = tau_max * (1 - pdec) / ((N / 2 - 1) * pdec)
            if it == 0:
                tau[:] = tau_max
            tau *= 1 - rho
            if np.isfinite(dep_cost):
                a, b = dep_tour, np.roll(dep_tour, -1)
                tau[a, b] += 1.0 / dep_cost
                tau[b, a] += 1.0 / dep_cost
            np.clip(tau, tau_min, tau_max, out=tau)
            it += 1
            self.end_iteration(_mean(F))
        return giant_to_routes(self.best, problem.n, problem.depot)
