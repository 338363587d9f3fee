"""Discrete improved beetle swarm optimization (IBSO) for the TSP and the MTSP.

Reference: Lyu, Mo, Yue, Hong, "An improved beetle swarm optimization algorithm for path
planning", J. Intelligent & Fuzzy Systems (DOI 10.3233/JIFS-224163), and its parent BAS (X. Jiang,
S. Li, "BAS: beetle antennae search algorithm for optimization problems", 2017).  The paper's
continuous mechanisms are carried into permutation space as the project's spec (section 3,
[decide]) says:

* **swarm**: ``pop_size`` beetles, each a locally optimal tour; a beetle that fails to improve for
  ``limit`` iterations is re-seeded from the global best with a large kick (scout), or, with
  probability ``scout_fresh`` (min-max route sets: 0.3), from a new initial solution;
* **antennae**: each iteration a beetle smells two candidate moves (left and right antenna): two
  independently kicked and locally re-optimized copies of itself, and takes the better one;
* **step** (decaying): the move size is the longest segment a kick may displace, decaying
  geometrically from ``step0`` to ``step_min`` over the budget;
* **Levy flight**: the number of kicks per antenna is ``1 + floor(levy_scale |L(beta)|)`` (Mantegna
  Levy steps of index ``beta``), capped at ``max_kicks`` - mostly one double bridge, now and then many;
* **nonlinear sinusoidal disturbance**: a candidate that is worse by at most
  ``accept0 |N(0,1)| sin(pi/2 (1 - t/T))^omega`` (relative) is still accepted, a threshold that is
  large early and vanishes at the end;
* **bee colony**: ``onlookers`` employed-bee searches per iteration around beetles chosen by rank
  (good tours more often); the neighbour is Karaboga's ``x + phi (x - x_k)`` in permutation form:
  one edge of another beetle ``k`` is copied into the tour by a 2-opt move (the inver-over operator
  of Tao & Michalewicz 1998), then local search; kept only if better (greedy).

Every candidate is brought to a 2-opt + Or-opt local optimum (:mod:`.local_search`), which makes
the swarm an iterated-local-search swarm.  The knobs carry the continuous IBSO's names
(:mod:`planner.optimizers.ibso`) where they mean the same thing: ``pop_size``, ``step0``,
``step_min``, ``beta``, ``omega``, ``limit`` (scout), and the switches ``levy``,
``disturbance``, ``bee_search``, ``scout``; ``onlookers`` counts employed-bee searches per
iteration (the continuous ``onlooker`` is a whole phase of ``N``), ``accept0``, ``levy_scale``,
``max_kicks`` and ``scout_kicks`` have no continuous counterpart.  The search runs over a *space* (:class:`TourSpace` for
TSP and min-sum MTSP on the transformed graph, :class:`MinMaxSpace` for min-max MTSP route sets).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kernel.files import InputError
from planner.optimizers.levy import levy
from planner.tours import kernels
from planner.tours.base import TourSolver
from planner.tours.kernels import FastLocalSearch
from planner.tours.local_search import LocalSearch, nearest_neighbour_tour
from planner.tours.mtsp import MinMaxSearch, giant_to_routes, split_minmax, transform
from planner.tours.registry import register
from planner.tours.routes import RouteSearch

__all__ = ["TourIBSO", "TourSpace", "MinMaxSpace", "IBSO_DEFAULTS", "make_space"]

#: the discrete IBSO's defaults; ``step0``/``step_min`` None: 50/8 segment cities for tours (at
#: most n/4), 8/2 re-inserted cities for min-max route sets
IBSO_DEFAULTS = dict(
    pop_size=2,
    onlookers=1,
    step0=None,
    step_min=None,
    beta=1.5,
    levy_scale=0.5,
    max_kicks=8,
    accept0=0.0,
    omega=2.0,
    limit=60,
    scout_kicks=6,
    scout_fresh=None,
    walk=None,
    levy=True,
    disturbance=True,
    bee_search=True,
    scout=True,
)
#: options of the local search / the spaces
SPACE_DEFAULTS = dict(
    k_2opt=None,
    k_or=6,
    max_segment=3,
    p_ruin=1.0,
    p_route=0.2,
    p_longest=1.0,
    routes=False,
    balance=True,
    accel="auto",
    kick=None,
    slack=0.0,
    or3=None,
    lk=None,
)
#: the defaults of the options left None above: (single-vehicle TSP, MTSP); the TSP's were chosen
#: on generated instances of 1,000-2,500 cities (``bench_tours_scale.py --parts c``), the MTSP's
#: are the values its tables were measured with
TSP_VS_MTSP = dict(k_2opt=(12, 8), kick=("bridge", "swap"), or3=(True, False), lk=(6, 0))
TOUR_STEP = (50, 8)
MINMAX_STEP = (8, 2)
#: ``scout_fresh`` None: the chance that a stalled beetle restarts from a new initial solution
#: instead of the kicked best - 0.3 on min-max route sets (issue 16, third pass), 0 on tours
MINMAX_SCOUT_FRESH = 0.3


class TourSpace:
    """Tours as (t, pos, length) with 2-opt + Or-opt local search over the matrix ``D``.

    ``accel``: ``"auto"`` (the compiled :class:`~planner.tours.kernels.FastLocalSearch` when
    numba is installed, else the Python :class:`~planner.tours.local_search.LocalSearch`),
    ``"numba"`` or ``"python"``.  Both make the same moves and give the same tours."""

    def __init__(
        self,
        D: np.ndarray,
        accel: str = "auto",
        coords=None,
        kick: str = "swap",
        slack: float = 0.0,
        **ls_options,
    ):
        if kick not in ("swap", "bridge", "near"):
            raise InputError(f"kick must be swap, bridge or near, got {kick!r}")
        self.kick, self.slack = kick, float(slack)
        self.fast = _use_numba(accel)
        self.ls: Any = (
            FastLocalSearch(D, coords=coords, **ls_options) if self.fast else LocalSearch(D, **ls_options)
        )
        self.Dnp = np.asarray(D)
        self.n = len(D)

    def key(self, s):
        return s[2]

    def value(self, s):
        return s[2]

    def initial(self, rng: np.random.Generator, index: int):
        t0 = nearest_neighbour_tour(self.Dnp, int(rng.integers(self.n)))
        t = t0.astype(np.int64) if self.fast else t0.tolist()
        pos = self.ls.make_pos(t)
        self.ls.improve(t, pos)
        return (t, pos, self.ls.length(t))

    def _copy(self, s):
        return (s[0].copy(), s[1].copy()) if self.fast else (list(s[0]), list(s[1]))

    def neighbour(self, s, rng, n_kicks: int, step: float):
        t, pos = self._copy(s)
        if self.fast:
            return (t, pos, s[2] + self.ls.kick_improve(t, pos, rng, n_kicks, max(1, int(step))))
        dirty, delta = self.ls.kick(t, pos, rng, n_kicks, max(1, int(step)))
        return (t, pos, s[2] + delta - self.ls.improve(t, pos, dirty))

    def bee(self, s, partner, rng):
        t, pos = self._copy(s)
        n = self.n
        c = int(rng.integers(n))
        pt, pp = partner[0], partner[1]
        d = int(pt[(pp[c] + (1 if rng.random() < 0.5 else -1)) % n])
        c2 = int(t[(pos[c] + 1) % n])
        if d == c2 or d == t[pos[c] - 1]:
            if self.fast:
                return (t, pos, s[2] + self.ls.kick_improve(t, pos, rng, 1, n // 4 or 1))
            dirty, delta = self.ls.kick(t, pos, rng, 1, n // 4 or 1)
        else:  # 2-opt move that makes (c, d) a tour edge
            d2 = int(t[(pos[d] + 1) % n])
            D = self.ls.D
            delta = int(D[c][d] + D[c2][d2] - D[c][c2] - D[d][d2])
            if self.fast:
                self.ls.reverse(t, pos, int(pos[c2]), int(pos[d]))
            else:
                self.ls._reverse(t, pos, pos[c2], pos[d])
            dirty = [c, c2, d, d2]
        return (t, pos, s[2] + delta - self.ls.improve(t, pos, dirty))

    def draw_kicks(self, rng, counts, step: float) -> np.ndarray:
        """Rows ``(i, l1, l2, l3)`` for ``sum(counts)`` kicks: segment swaps (``l3 = 0``), or with
        ``kick = "bridge"`` double bridges, segments uniform in ``1 .. step``; with ``kick =
        "near"`` double bridges cut after four cities near in space (row ``(c1, h1, h2, -1 - h3)``,
        hops uniform over the 2-opt neighbour lists; the step is not used)."""
        n, k = self.n, int(np.sum(counts))
        if self.kick == "near":
            K = len(self.ls.neigh2[0])
            kicks = rng.integers(0, K, size=(k, 4))
            kicks[:, 0] = rng.integers(n, size=k)
            kicks[:, 3] = -1 - kicks[:, 3]
            return kicks.astype(np.int64)
        parts = 3 if self.kick == "bridge" else 2
        cap = max(1, min(max(1, int(step)), (n - 2) // parts))
        lens = rng.integers(1, cap + 1, size=(k, parts))
        kicks = np.zeros((k, 4), np.int64)
        kicks[:, 0] = rng.integers(n, size=k)
        kicks[:, 1 : 1 + parts] = lens
        return kicks

    def walk(self, s, rng, counts, scale, step: float, max_evals: int, gbest: float):
        """``len(scale)`` iterations of one beetle ``s``, at most ``max_evals`` candidates.

        Each iteration makes two antennae (copies of the beetle kicked ``counts[2r]`` resp.
        ``counts[2r + 1]`` times and re-optimized), takes the better (the first on ties) and keeps
        it if it is shorter, no longer than ``scale[r]`` times the beetle, or within the slack
        (``slack`` times the beetle's mean edge) of the best length seen (``gbest``, then the
        candidates).  Returns the beetle, the candidates' lengths in order, the last iteration
        that shortened it (-1: none) and the shortest candidate ``(t, pos, length)`` if one is
        below ``gbest`` (else None)."""
        kicks = self.draw_kicks(rng, counts, step)
        slack = self.slack * s[2] / self.n
        if self.fast:
            counts = np.asarray(counts, np.int64)
            return self.ls.walk(s, counts, kicks, np.asarray(scale, float), slack, max_evals, gbest)
        return self._walk_python(s, counts, kicks.tolist(), scale, slack, max_evals, gbest)

    def _kicked(self, t, pos, L, kicks):
        """A kicked and re-optimized copy of ``(t, pos)`` (the Python path); its length."""
        ct, cp, dirty, delta = list(t), list(pos), [], 0
        for i, l1, l2, l3 in kicks:
            if l3 < 0:
                touched, d = self.ls.near_bridge_at(ct, cp, i, l1, l2, -1 - l3)
            elif l3:
                touched, d = self.ls.double_bridge_at(ct, cp, i, l1, l2, l3)
            else:
                touched, d = self.ls.segment_swap_at(ct, cp, i, l1, l2)
            dirty.extend(touched)
            delta += d
        return ct, cp, L + delta - self.ls.improve(ct, cp, dirty)

    def _walk_python(self, s, counts, kicks, scale, slack, max_evals, gbest):
        t, pos, L = s
        vals: list = []
        last, found, k0 = -1, None, 0
        for r in range(len(scale)):
            cands = []
            for a in range(2):
                if len(vals) >= max_evals:
                    break
                k1 = k0 + int(counts[2 * r + a])
                ct, cp, v = self._kicked(t, pos, L, kicks[k0:k1])
                k0 = k1
                vals.append(v)
                if v < gbest:
                    gbest, found = v, (list(ct), list(cp), v)
                cands.append((v, ct, cp))
            if not cands:
                break
            v, ct, cp = cands[1] if len(cands) == 2 and cands[1][0] < cands[0][0] else cands[0]
            if v < L or v <= L * scale[r] or v <= gbest + slack:
                if v < L:
                    last = r
                t, pos, L = ct, cp, v
        return (t, pos, L), vals, last, found

    def mean(self, sols) -> float:
        return float(np.mean([s[2] for s in sols]))


def _use_numba(accel: str) -> bool:
    if accel not in ("auto", "numba", "python"):
        raise InputError(f"accel must be auto, numba or python, got {accel!r}")
    if accel == "numba" and not kernels.available():
        raise InputError("accel='numba' needs numba (pip install 'ibso-planner[fast]')")
    return accel == "numba" or (accel == "auto" and kernels.available())


class MinMaxSpace:
    """Min-max MTSP route sets as (routes, lens, (longest, total)).

    An antenna's move is, with probability ``p_route``, ``n_kicks`` local double bridges inside
    the longest route (segments up to ``step`` cities; only the longest route counts, and a route
    that is merely 2-opt/Or-opt optimal is a few per cent too long); otherwise ruin and recreate
    (Schrimpf et al. 2000) with probability ``p_ruin``: ``1 + step * n_kicks`` neighbouring cities
    are taken out and re-inserted greedily, so the step counts cities here; else ``n_kicks + 1``
    random relocations.  Then the min-max local search of :class:`~planner.tours.routes.RouteSearch`
    (moves priced in O(1), changed routes re-optimized from their changed edges).
    """

    def __init__(
        self,
        D: np.ndarray,
        m: int,
        depot: int = 0,
        p_ruin: float = 1.0,
        p_route: float = 0.2,
        p_longest: float = 1.0,
        objective: str = "minmax",
        balance: bool = True,
        accel: str = "auto",
        **ls_options,
    ):
        fast = _use_numba(accel)  # the route-set search's compiled moves (same results)
        ls_options.pop("kick", None)
        ls_options.pop("slack", None)
        ls_options.pop("or3", None)
        ls_options.pop("lk", None)
        self.p_ruin, self.p_route, self.p_longest = p_ruin, p_route, p_longest
        self.minsum = objective == "minsum"
        self.Dnp = np.asarray(D)
        self.m, self.depot = m, depot
        self.tsp = LocalSearch(D, **ls_options)
        self.mm = MinMaxSearch(D, depot, np.asarray(self.tsp.neigh2))
        self.rs = RouteSearch(D, depot, objective, balance=balance, fast=fast)

    @staticmethod
    def key(s):
        return s[2]

    @staticmethod
    def value(s):
        return s[2][0]

    def _finish(self, routes, changed=None, dirty=None):
        routes, lens = self.rs.improve(routes, changed, dirty)
        key = (sum(lens), max(lens)) if self.minsum else (max(lens), sum(lens))
        return (routes, lens, key)

    def initial(self, rng, index: int):
        n = len(self.Dnp)
        if self.minsum:  # a locally optimal tour of the transformed graph, cut at the depots
            T = transform(self.Dnp, self.m, self.depot)
            ls = LocalSearch(T)
            t = nearest_neighbour_tour(T, int(rng.integers(len(T)))).tolist()
            ls.improve(t, ls.make_pos(t))
            return self._finish(giant_to_routes(t, n, self.depot))
        t = nearest_neighbour_tour(self.Dnp, int(rng.integers(n))).tolist()
        pos = self.tsp.make_pos(t)
        self.tsp.improve(t, pos)
        k = pos[self.depot]
        order = t[k + 1 :] + t[:k]
        if rng.random() < 0.5:
            order.reverse()
        return self._finish(split_minmax(self.Dnp, order, self.m, self.depot))

    def neighbour(self, s, rng, n_kicks: int, step: float):
        changed: set = set()
        if rng.random() < self.p_route:
            R = (
                int(np.argmax(s[1]))
                if rng.random() < self.p_longest and not self.minsum
                else int(rng.integers(len(s[1])))
            )
            routes, dirty = self.rs.kick_route(s[0], R, rng, n_kicks, max(2, int(step)))
            return self._finish(routes, {R}, dirty)
        if rng.random() < self.p_ruin:
            routes = self.mm.ruin_recreate(s[0], rng, 1 + int(step) * n_kicks, changed, minsum=self.minsum)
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


def make_space(problem, **space_options):
    """The search space of a :class:`~planner.tours.problem.TourProblem`."""
    opts = {**SPACE_DEFAULTS, **space_options}
    for k, (tsp, mtsp) in TSP_VS_MTSP.items():
        if opts[k] is None:
            opts[k] = tsp if problem.salesmen == 1 else mtsp
    on_routes = opts.pop("routes")
    if problem.objective == "minmax" or (on_routes and problem.salesmen > 1):
        return MinMaxSpace(problem.D, problem.salesmen, problem.depot, objective=problem.objective, **opts)
    opts.pop("p_ruin")
    opts.pop("p_route")
    opts.pop("p_longest")
    opts.pop("balance")
    if problem.salesmen > 1:
        return TourSpace(transform(problem.D, problem.salesmen, problem.depot), **opts)
    return TourSpace(problem.D, coords=problem.euc2d_coords, **opts)


@register("ibso")
class TourIBSO(TourSolver):
    """The discrete IBSO (see the module docstring for every knob)."""

    def __init__(self, **hyper):
        unknown = set(hyper) - set(IBSO_DEFAULTS) - set(SPACE_DEFAULTS)
        if unknown:
            raise InputError(
                f"unknown IBSO option(s): {', '.join(sorted(unknown))}; known: "
                f"{', '.join(list(IBSO_DEFAULTS) + list(SPACE_DEFAULTS))}"
            )
        p = {**IBSO_DEFAULTS, **SPACE_DEFAULTS, **hyper}
        if int(p["pop_size"]) < 1:
            raise InputError(f"IBSO pop_size must be >= 1, got {p['pop_size']}")
        self.pop_size, self.onlookers = int(p["pop_size"]), int(p["onlookers"])
        self.step0, self.step_min = p["step0"], p["step_min"]
        self.beta, self.levy_scale, self.max_kicks = float(p["beta"]), p["levy_scale"], p["max_kicks"]
        self.accept0, self.omega = float(p["accept0"]), float(p["omega"])
        self.limit, self.scout_kicks = int(p["limit"]), int(p["scout_kicks"])
        self.scout_fresh = p["scout_fresh"]
        if self.scout_fresh is not None and not 0.0 <= float(self.scout_fresh) <= 1.0:
            raise InputError(f"IBSO scout_fresh must be in [0, 1], got {self.scout_fresh!r}")
        self.walk = None if p["walk"] is None else max(1, int(p["walk"]))
        self.levy, self.disturbance = bool(p["levy"]), bool(p["disturbance"])
        self.bee_search, self.scout = bool(p["bee_search"]), bool(p["scout"])
        self.space_options = {k: p[k] for k in SPACE_DEFAULTS}

    def _search(self, problem, rng):
        space = make_space(problem, **self.space_options)
        on_routes = isinstance(space, MinMaxSpace)
        if on_routes:
            step0 = MINMAX_STEP[0] if self.step0 is None else self.step0
            step_min = MINMAX_STEP[1] if self.step_min is None else self.step_min
        else:
            step0 = min(TOUR_STEP[0] if self.step0 is None else self.step0, max(2, space.n // 4))
            step_min = TOUR_STEP[1] if self.step_min is None else self.step_min
        fresh = self.scout_fresh
        self._fresh = float((MINMAX_SCOUT_FRESH if on_routes else 0.0) if fresh is None else fresh)
        best = self._swarm(space, rng, float(step0), max(1.0, min(float(step_min), step0)))
        if on_routes:
            return best[0]
        return giant_to_routes(best[0], problem.n, problem.depot)

    def _eval(self, space, s):
        self.evaluated(space.key(s), space.value(s), lambda: s)
        return s

    def _swarm(self, space, rng, step0: float, step_min: float):
        beetles: list = []
        stall: list[int] = []
        for i in range(int(self.pop_size)):
            if self.done and beetles:
                break
            beetles.append(self._eval(space, space.initial(rng, i)))
            stall.append(0)
        self.end_iteration(space.mean(beetles))
        while not self.done:
            prog = self.progress()
            step = step0 * (step_min / step0) ** prog
            amp = (
                self.accept0 * math.sin(0.5 * math.pi * (1.0 - prog)) ** self.omega
                if self.disturbance and self.accept0 > 0
                else 0.0
            )
            for i in range(len(beetles)):
                if self.done:
                    break
                if isinstance(space, TourSpace):
                    self._walk(space, rng, beetles, stall, i, step, amp)
                elif not self._antennae(space, rng, beetles, stall, i, step, amp):
                    break  # the run stopped (time) between the two checks
            if self.bee_search and len(beetles) > 1:
                self._bees(space, rng, beetles, stall)
            if self.scout:
                self._scouts(space, rng, beetles, stall, step0)
            self.end_iteration(space.mean(beetles))
        return self.best

    def _antennae(self, space, rng, beetles, stall, i, step, amp) -> bool:
        """Beetle ``i`` smells two kicked candidates and moves to the better if not worse; False
        if the run stopped before any candidate."""
        kicks = self._kick_counts(rng, 2)
        cands = []
        for antenna in range(2):
            if self.done:
                break
            cands.append(self._eval(space, space.neighbour(beetles[i], rng, int(kicks[antenna]), step)))
        if not cands:
            return False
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
        return True

    def _scouts(self, space, rng, beetles, stall, step0) -> None:
        """A beetle stalled for more than ``limit`` iterations restarts from the best, kicked."""
        for i in range(len(beetles)):
            if stall[i] > self.limit and not self.done:
                if self._fresh and rng.random() < self._fresh:  # a new start, elsewhere
                    beetles[i] = self._eval(space, space.initial(rng, i))
                else:
                    beetles[i] = self._eval(space, space.neighbour(self.best, rng, self.scout_kicks, step0))
                stall[i] = 0

    def _kick_counts(self, rng, size: int) -> np.ndarray:
        if not self.levy:
            return np.ones(size, int)
        steps = np.floor(self.levy_scale * np.abs(levy(rng, size, self.beta)))
        return 1 + np.minimum(self.max_kicks - 1, steps).astype(int)

    def _walk(self, space, rng, beetles, stall, i, step, amp):
        """``walk`` antenna iterations of beetle ``i`` in one call (compiled when numba is there)."""
        w = self.walk if self.walk is not None else max(1, min(32, space.n // 64))
        counts = self._kick_counts(rng, 2 * w)
        scale = 1.0 + amp * np.abs(rng.standard_normal(w)) if amp else np.ones(w)
        left = self.remaining()
        cap = 2 * w if left is None else min(2 * w, left)
        s, vals, last, found = space.walk(beetles[i], rng, counts, scale, step, cap, self.best_f)
        for v in vals:
            self.evaluated(v, v, lambda: found)
        done_iters = (len(vals) + 1) // 2
        beetles[i] = s
        stall[i] = done_iters - 1 - last if last >= 0 else stall[i] + done_iters

    def _bees(self, space, rng, beetles, stall):
        """Onlooker employed-bee searches around beetles picked by rank; greedy."""
        order = sorted(range(len(beetles)), key=lambda j: space.key(beetles[j]))
        weights = np.empty(len(beetles))
        weights[order] = np.arange(len(beetles), 0, -1, dtype=float)
        weights /= weights.sum()
        for _ in range(int(self.onlookers)):
            if self.done:
                break
            i = int(rng.choice(len(beetles), p=weights))
            k = int(rng.integers(len(beetles) - 1))
            k += k >= i
            c = self._eval(space, space.bee(beetles[i], beetles[k], rng))
            if space.key(c) < space.key(beetles[i]):
                beetles[i], stall[i] = c, 0
