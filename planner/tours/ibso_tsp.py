"""Discrete improved beetle swarm optimization (IBSO) for the TSP and the MTSP.

Reference: Lyu, Mo, Yue, Hong, "An improved beetle swarm optimization algorithm for path
planning", J. Intelligent & Fuzzy Systems (DOI 10.3233/JIFS-224163), and its parent BAS (X. Jiang,
S. Li, "BAS: beetle antennae search algorithm for optimization problems", 2017).  The paper's
continuous mechanisms are carried into permutation space as the project's spec (section 3,
[decide]) says:

* **swarm**: ``pop_size`` beetles, each a locally optimal tour; a beetle that fails to improve for
  ``scout_limit`` iterations is re-seeded from the global best with a large kick (scout);
* **antennae**: each iteration a beetle smells two candidate moves (left and right antenna): two
  independently kicked and locally re-optimized copies of itself, and takes the better one;
* **step** (decaying): the move size is the longest segment a kick may displace, decaying
  geometrically from ``step0`` to ``step_min`` over the budget;
* **Levy flight**: the number of kicks per antenna is ``1 + floor(levy_scale |L(beta)|)`` (Mantegna
  Levy steps), capped at ``max_kicks`` - mostly one double bridge, now and then many;
* **nonlinear sinusoidal disturbance**: a candidate that is worse by at most
  ``accept0 |N(0,1)| sin(pi/2 (1 - t/T))^omega`` (relative) is still accepted, a threshold that is
  large early and vanishes at the end;
* **bee colony**: ``onlookers`` employed-bee searches per iteration around beetles chosen by rank
  (good tours more often); the neighbour is Karaboga's ``x + phi (x - x_k)`` in permutation form:
  one edge of another beetle ``k`` is copied into the tour by a 2-opt move (the inver-over operator
  of Tao & Michalewicz 1998), then local search; kept only if better (greedy).

Every candidate is brought to a 2-opt + Or-opt local optimum (:mod:`.local_search`), which makes
the swarm an iterated-local-search swarm.  The search runs over a *space* (:class:`TourSpace` for
TSP and min-sum MTSP on the transformed graph, :class:`MinMaxSpace` for min-max MTSP route sets).
"""
from __future__ import annotations

import math

import numpy as np

from planner.tours.budget import Budget, Tracker
from planner.tours.local_search import LocalSearch, nearest_neighbour_tour
from planner.tours.mtsp import MinMaxSearch, split_minmax

__all__ = ["ibso_search", "TourSpace", "MinMaxSpace", "levy_steps", "IBSO_DEFAULTS"]

IBSO_DEFAULTS = dict(pop_size=2, onlookers=1, step0=50, step_min=8, levy_beta=1.5,
                     levy_scale=0.5, max_kicks=8, accept0=0.0, omega=2.0, scout_limit=60,
                     scout_kicks=6, use_levy=True, use_disturbance=True, use_bee=True,
                     use_swarm=True)


def levy_steps(rng: np.random.Generator, size: int, beta: float) -> np.ndarray:
    """Levy-stable steps (Mantegna); uses :func:`planner.optimizers.levy.levy` when present."""
    try:
        from planner.optimizers.levy import levy
    except ImportError:  # pragma: no cover - the core module is optional here
        levy = None
    if levy is not None:
        return np.asarray(levy(rng, size, beta), dtype=float)
    num = math.gamma(1 + beta) * math.sin(math.pi * beta / 2)  # pragma: no cover
    den = math.gamma((1 + beta) / 2) * beta * 2 ** ((beta - 1) / 2)  # pragma: no cover
    sigma = (num / den) ** (1 / beta)  # pragma: no cover
    return rng.normal(0, sigma, size) / np.abs(rng.normal(0, 1, size)) ** (1 / beta)  # pragma: no cover


class TourSpace:
    """Tours as (t, pos, length) with 2-opt + Or-opt local search over the matrix ``D``."""

    def __init__(self, D: np.ndarray, **ls_options):
        self.ls = LocalSearch(D, **ls_options)
        self.Dnp = np.asarray(D)
        self.n = len(D)

    def key(self, s):
        return s[2]

    def value(self, s):
        return s[2]

    def initial(self, rng: np.random.Generator, index: int):
        t = nearest_neighbour_tour(self.Dnp, int(rng.integers(self.n))).tolist()
        pos = self.ls.make_pos(t)
        self.ls.improve(t, pos)
        return (t, pos, self.ls.length(t))

    def neighbour(self, s, rng, n_kicks: int, step: float):
        t, pos = list(s[0]), list(s[1])
        dirty, delta = self.ls.kick(t, pos, rng, n_kicks, max(1, int(step)))
        return (t, pos, s[2] + delta - self.ls.improve(t, pos, dirty))

    def bee(self, s, partner, rng):
        t, pos = list(s[0]), list(s[1])
        n = self.n
        c = int(rng.integers(n))
        pt, pp = partner[0], partner[1]
        d = pt[(pp[c] + (1 if rng.random() < 0.5 else -1)) % n]
        c2 = t[(pos[c] + 1) % n]
        if d == c2 or d == t[pos[c] - 1]:
            dirty, delta = self.ls.kick(t, pos, rng, 1, n // 4 or 1)
        else:  # 2-opt move that makes (c, d) a tour edge
            d2 = t[(pos[d] + 1) % n]
            D = self.ls.D
            delta = D[c][d] + D[c2][d2] - D[c][c2] - D[d][d2]
            self.ls._reverse(t, pos, pos[c2], pos[d])
            dirty = [c, c2, d, d2]
        return (t, pos, s[2] + delta - self.ls.improve(t, pos, dirty))

    def mean(self, sols) -> float:
        return float(np.mean([s[2] for s in sols]))


class MinMaxSpace:
    """Min-max MTSP route sets as (routes, lens, (longest, total)).

    An antenna's move is ruin and recreate (Schrimpf et al. 2000) with probability ``p_ruin``:
    ``1 + step * n_kicks`` neighbouring cities are taken out and re-inserted greedily, so the
    step counts cities here; otherwise ``n_kicks + 1`` random relocations.  Then the min-max local
    search of :class:`~planner.tours.mtsp.MinMaxSearch`.
    """

    def __init__(self, D: np.ndarray, m: int, depot: int = 0, p_ruin: float = 1.0,
                 **ls_options):
        self.p_ruin = p_ruin
        self.Dnp = np.asarray(D)
        self.m, self.depot = m, depot
        self.tsp = LocalSearch(D, **ls_options)
        self.mm = MinMaxSearch(D, depot, np.asarray(self.tsp.neigh2))

    @staticmethod
    def key(s):
        return s[2]

    @staticmethod
    def value(s):
        return s[2][0]

    def _finish(self, routes, changed=None):
        routes, lens = self.mm.improve(routes, changed)
        return (routes, lens, (max(lens), sum(lens)))

    def initial(self, rng, index: int):
        n = len(self.Dnp)
        t = nearest_neighbour_tour(self.Dnp, int(rng.integers(n))).tolist()
        pos = self.tsp.make_pos(t)
        self.tsp.improve(t, pos)
        k = pos[self.depot]
        order = t[k + 1:] + t[:k]
        if rng.random() < 0.5:
            order.reverse()
        return self._finish(split_minmax(self.Dnp, order, self.m, self.depot))

    def neighbour(self, s, rng, n_kicks: int, step: float):
        changed: set = set()
        if rng.random() < self.p_ruin:
            routes = self.mm.ruin_recreate(s[0], rng, 1 + int(step) * n_kicks, changed)
        else:
            routes = self.mm.perturb(s[0], rng, n_kicks + 1, changed)
        return self._finish(routes, changed)

    def bee(self, s, partner, rng):
        routes = [list(r) for r in s[0]]
        pr = partner[0][int(rng.integers(len(partner[0])))]
        owner = {c: k for k, r in enumerate(routes) for c in r}
        changed: set = set()
        if len(pr) >= 2:  # pull the partner's route mates of one city into its route here
            u = pr[int(rng.integers(len(pr)))]
            R = owner[u]
            for v in pr:
                if owner[v] != R and len(routes[owner[v]]) > 1 and rng.random() < 0.5:
                    routes[owner[v]].remove(v)
                    changed.update((owner[v], R))
                    routes[R].append(v)
                    owner[v] = R
        else:
            routes = self.mm.perturb(routes, rng, 2, changed)
        return self._finish(routes, changed)

    def mean(self, sols) -> float:
        return float(np.mean([s[2][0] for s in sols]))


def ibso_search(space, rng: np.random.Generator, budget: Budget, tracker: Tracker,
                pop_size: int = 2, onlookers: int = 1, step0: float = 50, step_min: float = 8,
                levy_beta: float = 1.5, levy_scale: float = 0.5, max_kicks: int = 8,
                accept0: float = 0.0, omega: float = 2.0, scout_limit: int = 60,
                scout_kicks: int = 6, use_levy: bool = True, use_disturbance: bool = True,
                use_bee: bool = True, use_swarm: bool = True):
    """Run the discrete IBSO in ``space`` until ``budget`` is exhausted.

    Parameters
    ----------
    space : TourSpace or MinMaxSpace
    rng : numpy.random.Generator
    budget : Budget
    tracker : Tracker
        Receives every evaluated solution (``offer``) and one history row per iteration.
    pop_size, onlookers, step0, step_min, levy_beta, levy_scale, max_kicks, accept0, omega,
    scout_limit, scout_kicks
        See the module docstring; ``use_*`` switch the four mechanisms off for ablations.

    Returns
    -------
    object
        The best solution (also ``tracker.best``).
    """
    if pop_size < 1:
        raise ValueError(f"pop_size must be >= 1, got {pop_size}")
    step_min = max(1.0, min(step_min, step0))
    beetles, stall = [], []
    for i in range(pop_size):
        if budget.exhausted() and beetles:
            break
        s = space.initial(rng, i)
        budget.spend()
        tracker.offer(space.key(s), lambda s=s: s)
        beetles.append(s)
        stall.append(0)
    tracker.end_iteration(space.mean(beetles))
    while not budget.exhausted():
        prog = budget.progress()
        step = step0 * (step_min / step0) ** prog
        amp = (accept0 * math.sin(0.5 * math.pi * (1.0 - prog)) ** omega
               if use_disturbance and accept0 > 0 else 0.0)
        for i in range(len(beetles)):
            cands = []
            kicks = (1 + np.minimum(max_kicks - 1, np.floor(levy_scale * np.abs(
                levy_steps(rng, 2, levy_beta)))).astype(int) if use_levy else np.ones(2, int))
            for antenna in range(2):
                if budget.exhausted():
                    break
                c = space.neighbour(beetles[i], rng, int(kicks[antenna]), step)
                budget.spend()
                tracker.offer(space.key(c), lambda c=c: c)
                cands.append(c)
            if not cands:
                break
            c = min(cands, key=space.key)
            cur = beetles[i]
            threshold = space.value(cur) * (1.0 + amp * abs(rng.standard_normal())) if amp else None
            if space.key(c) < space.key(cur):
                beetles[i], stall[i] = c, 0
            elif space.value(c) <= (space.value(cur) if threshold is None else threshold):
                beetles[i] = c
                stall[i] += 1
            else:
                stall[i] += 1
        if use_bee and len(beetles) > 1:
            order = sorted(range(len(beetles)), key=lambda j: space.key(beetles[j]))
            weights = np.empty(len(beetles))
            weights[order] = np.arange(len(beetles), 0, -1, dtype=float)
            weights /= weights.sum()
            for _ in range(onlookers):
                if budget.exhausted():
                    break
                i = int(rng.choice(len(beetles), p=weights))
                k = int(rng.integers(len(beetles) - 1))
                k += k >= i
                c = space.bee(beetles[i], beetles[k], rng)
                budget.spend()
                tracker.offer(space.key(c), lambda c=c: c)
                if space.key(c) < space.key(beetles[i]):
                    beetles[i], stall[i] = c, 0
        if use_swarm:
            for i in range(len(beetles)):
                if stall[i] > scout_limit and not budget.exhausted():
                    beetles[i] = space.neighbour(tracker.best, rng, scout_kicks, step0)
                    budget.spend()
                    tracker.offer(space.key(beetles[i]), lambda b=beetles[i]: b)
                    stall[i] = 0
        tracker.end_iteration(space.mean(beetles))
    return tracker.best
