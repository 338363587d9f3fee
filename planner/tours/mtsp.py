"""Single-depot MTSP: m salesmen leave and return to one depot, each visits at least one city.

Two objectives: *min-sum* (total length) and *min-max* (the longest route).

* Min-sum is solved exactly as a TSP on the classical transformed graph (M. Bellmore, S. Hong,
  "Transformation of multisalesman problem to the standard traveling salesman problem", J. ACM 21
  (1974)): ``m - 1`` copies of the depot are added; a copy is as far from a city as the depot,
  and depot-to-depot edges cost ``BIG`` so that no salesman stays home.  Node ids ``n .. n+m-2``
  are the copies - the same convention as LKH-3's MTSP tours (1-based ``n+1 .. n+m-1``).
* Min-max works on route sets: an optimal split of a TSP tour into ``m`` consecutive routes
  (dynamic programming, as in C. Prins' route-first cluster-second), then a local search on the
  longest route: relocate a city, exchange two cities, exchange route tails (2-opt*), each
  accepted only when both changed routes end shorter than the longest one was (so the sorted
  vector of route lengths decreases lexicographically), and 2-opt/Or-opt inside changed routes;
  kicks are ruin and recreate (G. Schrimpf, J. Schneider, H. Stamm-Wilbrandt, G. Dueck, "Record
  breaking optimization results using the ruin and recreate principle", J. Comput. Phys. 159
  (2000)) of a city and its nearest neighbours, or random relocations.
"""
from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.tours.local_search import LocalSearch
from planner.tours.validate import route_lengths, split_at_depots

__all__ = ["transform", "big_value", "giant_to_routes", "routes_to_giant", "split_minmax",
           "MinMaxSearch", "giant_costs"]


def big_value(D: np.ndarray) -> int:
    """A penalty larger than any tour of ``D``."""
    return int(D.max()) * (len(D) + 1) + 1


def transform(D: np.ndarray, m: int, depot: int = 0) -> np.ndarray:
    """The ``(n + m - 1)``-node TSP matrix whose tours are MTSP solutions (min-sum).

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
    m : int
        Salesmen, ``1 <= m <= n - 1``.
    depot : int
        0-based depot.

    Returns
    -------
    ndarray of int64, shape (n + m - 1, n + m - 1)
    """
    n = len(D)
    if not 1 <= m <= n - 1:
        raise InputError(f"salesmen must be in 1..{n - 1} for {n} cities, got {m}")
    N = n + m - 1
    T = np.empty((N, N), dtype=np.int64)
    idx = np.r_[np.arange(n), np.full(m - 1, depot)]
    T[:] = D[np.ix_(idx, idx)]
    depots = np.r_[depot, np.arange(n, N)]
    T[np.ix_(depots, depots)] = big_value(D)
    np.fill_diagonal(T, 0)
    return T


def giant_to_routes(tour, n: int, depot: int = 0) -> list[list[int]]:
    """Cut a transformed-graph tour at the depot and its copies (ids >= n): 0-based routes."""
    return split_at_depots([int(v) for v in tour], lambda v: v == depot or v >= n)


def routes_to_giant(routes, n: int, depot: int = 0) -> list[int]:
    """The transformed-graph tour of a route set (copies ``n, n+1, ...`` open routes 2..m)."""
    out: list[int] = []
    for k, r in enumerate(routes):
        out.append(depot if k == 0 else n + k - 1)
        out.extend(int(v) for v in r)
    return out


def giant_costs(D: np.ndarray, P: np.ndarray, n: int, m: int, objective: str,
                depot: int = 0) -> np.ndarray:
    """Objective of a population of transformed-graph tours, vectorized.

    Parameters
    ----------
    D : ndarray, shape (n, n)
        The original distances.
    P : ndarray of int, shape (S, n + m - 1)
    objective : {"minsum", "minmax"}

    Returns
    -------
    ndarray, shape (S,)
        Min-sum or longest route; an empty route (two depots adjacent) adds ``big_value(D)``.
    """
    P = np.asarray(P, dtype=np.intp)
    S, N = P.shape
    start = np.argmax((P == depot) | (P >= n), axis=1)
    P = np.take_along_axis(P, (start[:, None] + np.arange(N)) % N, axis=1)
    is_dep = (P == depot) | (P >= n)
    city = np.where(is_dep, depot, P)
    nxt = np.roll(city, -1, axis=1)
    E = D[city, nxt]
    empty = is_dep & np.roll(is_dep, -1, axis=1)
    penalty = empty.sum(axis=1) * big_value(D)
    if objective == "minsum":
        return E.sum(axis=1) + penalty
    rid = np.cumsum(is_dep, axis=1) - 1  # route of each edge's tail
    R = np.zeros((S, m), dtype=np.int64)
    np.add.at(R, (np.repeat(np.arange(S), N), rid.ravel()), E.ravel())
    return R.max(axis=1) + penalty


def split_minmax(D: np.ndarray, order, m: int, depot: int = 0) -> list[list[int]]:
    """Cut a sequence of cities into ``m`` consecutive non-empty routes minimizing the longest.

    Parameters
    ----------
    D : ndarray, shape (n, n)
    order : sequence of int, length k >= m
        The cities (no depot) in visiting order.
    m : int

    Returns
    -------
    list of list of int
        ``m`` routes (dynamic programming, ``O(m k^2)`` vectorized per salesman).
    """
    order = np.asarray(order, dtype=np.intp)
    k = len(order)
    path = np.r_[0, np.cumsum(D[order[:-1], order[1:]])]  # path length from order[0]
    i = np.arange(k)[:, None]
    j = np.arange(k)[None, :]
    cost = D[depot, order][:, None] + (path[None, :] - path[:, None]) + D[order, depot][None, :]
    cost = np.where(j >= i, cost, np.inf).astype(float)  # route order[i..j]
    best = cost[0].copy()  # best[j]: one route covering 0..j
    choice = np.zeros((m, k), dtype=np.intp)
    for s in range(1, m):
        # best_new[j] = min_{i <= j} max(best[i-1], cost[i, j])
        prev = np.r_[np.inf, best[:-1]]  # prev[i] = best[i-1]
        M = np.maximum(prev[:, None], cost)
        choice[s] = np.argmin(M, axis=0)
        best = M[choice[s], np.arange(k)]
    routes, j = [], k - 1
    for s in range(m - 1, 0, -1):
        i0 = int(choice[s, j])
        routes.append(order[i0:j + 1].tolist())
        j = i0 - 1
    routes.append(order[:j + 1].tolist())
    return routes[::-1]


class MinMaxSearch:
    """Local search for the min-max MTSP on route sets (0-based, depot excluded).

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
    depot : int
    neighbours : ndarray of int, shape (n, k)
        Candidate cities for relocations and exchanges.
    """

    def __init__(self, D: np.ndarray, depot: int, neighbours: np.ndarray):
        self.Dnp = np.asarray(D)
        self.D = self.Dnp.astype(np.int64).tolist()
        self.depot = depot
        self.neigh = np.asarray(neighbours).tolist()

    # ----------------------------------------------------------------- single routes
    def route_len(self, r) -> int:
        D, dep = self.D, self.depot
        if not r:
            return 0
        s = D[dep][r[0]] + D[r[-1]][dep]
        for a, b in zip(r, r[1:]):
            s += D[a][b]
        return s

    def optimize_route(self, r: list) -> list:
        """2-opt + Or-opt inside one closed route (depot + ``r``); tiny routes by enumeration."""
        k = len(r)
        if k <= 3:
            if k <= 2:
                return list(r)
            return min((list(r), [r[1], r[0], r[2]], [r[0], r[2], r[1]]), key=self.route_len)
        nodes = [self.depot] + list(r)
        ls = LocalSearch(self.Dnp[np.ix_(nodes, nodes)])
        t = list(range(k + 1))
        ls.improve(t, ls.make_pos(t))
        z = t.index(0)
        return [nodes[i] for i in t[z + 1:] + t[:z]]

    # ----------------------------------------------------------------- inter-route moves
    @staticmethod
    def _best_insertion(D, dep, r, u):
        """Cheapest insertion of ``u`` into route ``r``: (delta, index)."""
        best, where = None, 0
        prev = dep
        for q in range(len(r) + 1):
            nxt = r[q] if q < len(r) else dep
            delta = D[prev][u] + D[u][nxt] - D[prev][nxt]
            if best is None or delta < best:
                best, where = delta, q
            prev = nxt
        return best, where

    def _try_relocate(self, routes, lens, R, owner):
        D, dep = self.D, self.depot
        r = routes[R]
        if len(r) <= 1:
            return False
        LR = lens[R]
        best = None
        for q, u in enumerate(r):
            p = r[q - 1] if q else dep
            nx = r[q + 1] if q + 1 < len(r) else dep
            newR = LR - (D[p][u] + D[u][nx] - D[p][nx])
            seen = set()
            for c in self.neigh[u]:
                S = owner[c]
                if S == R or S in seen or S < 0:
                    continue
                seen.add(S)
                delta, where = self._best_insertion(D, dep, routes[S], u)
                newS = lens[S] + delta
                worst = max(newR, newS)
                if worst < LR and (best is None or (worst, newR + newS - LR - lens[S]) < best[0]):
                    best = ((worst, newR + newS - LR - lens[S]), q, S, where, newR, newS)
        if best is None:
            return False
        _, q, S, where, newR, newS = best
        u = r.pop(q)
        routes[S].insert(where, u)
        owner[u] = S
        return (R, S)

    def _try_exchange(self, routes, lens, R, owner):
        D, dep = self.D, self.depot
        r = routes[R]
        LR = lens[R]
        for q, u in enumerate(r):
            p = r[q - 1] if q else dep
            nx = r[q + 1] if q + 1 < len(r) else dep
            for v in self.neigh[u]:
                S = owner[v]
                if S == R or S < 0:
                    continue
                s = routes[S]
                w = s.index(v)
                sp = s[w - 1] if w else dep
                sn = s[w + 1] if w + 1 < len(s) else dep
                newR = LR - D[p][u] - D[u][nx] + D[p][v] + D[v][nx]
                newS = lens[S] - D[sp][v] - D[v][sn] + D[sp][u] + D[u][sn]
                if max(newR, newS) < LR:
                    r[q], s[w] = v, u
                    owner[u], owner[v] = S, R
                    return (R, S)
        return False

    def _try_tails(self, routes, lens, R):
        """2-opt*: exchange the tails of route ``R`` and another route."""
        D, dep = self.D, self.depot
        r = routes[R]
        LR = lens[R]
        pr = [0]
        seqr = [dep] + r + [dep]
        for a, b in zip(seqr, seqr[1:]):
            pr.append(pr[-1] + D[a][b])
        for S, s in enumerate(routes):
            if S == R or not s:
                continue
            seqs = [dep] + s + [dep]
            ps = [0]
            for a, b in zip(seqs, seqs[1:]):
                ps.append(ps[-1] + D[a][b])
            # cut r after position i (edge seqr[i]-seqr[i+1]) and s after position j
            for i in range(len(seqr) - 1):
                headR, a, b = pr[i], seqr[i], seqr[i + 1]
                tailR = pr[-1] - pr[i + 1]
                for j in range(len(seqs) - 1):
                    c, d = seqs[j], seqs[j + 1]
                    newR = headR + D[a][d] + (ps[-1] - ps[j + 1])
                    if newR >= LR:
                        continue
                    if ps[j] + D[c][b] + tailR < LR:
                        nr = seqr[1:i + 1] + seqs[j + 1:-1]
                        ns = seqs[1:j + 1] + seqr[i + 1:-1]
                        if nr and ns:
                            routes[R], routes[S] = nr, ns
                            return (R, S)
        return False

    def improve(self, routes: list, changed=None) -> tuple[list, list]:
        """Min-max local search to a local optimum, in place.

        Parameters
        ----------
        routes : list of list of int
        changed : iterable of int, optional
            Routes to re-optimize internally first (default all).

        Returns
        -------
        routes, lens : list of list of int, list of int
        """
        for k in (range(len(routes)) if changed is None else set(changed)):
            routes[k] = self.optimize_route(routes[k])
        lens = [self.route_len(r) for r in routes]
        owner = [-1] * len(self.D)
        for k, r in enumerate(routes):
            for c in r:
                owner[c] = k
        while True:
            R = max(range(len(routes)), key=lambda k: lens[k])
            changed = (self._try_relocate(routes, lens, R, owner)
                       or self._try_exchange(routes, lens, R, owner)
                       or self._try_tails(routes, lens, R))
            if not changed:
                return routes, lens
            for k in changed:
                routes[k] = self.optimize_route(routes[k])
                lens[k] = self.route_len(routes[k])
                for c in routes[k]:
                    owner[c] = k

    def perturb(self, routes: list, rng: np.random.Generator, n_moves: int,
                changed: set | None = None) -> list:
        """``n_moves`` random relocations of a city next to one of its neighbours' routes.

        The indices of the routes that changed are added to ``changed`` when given.
        """
        routes = [list(r) for r in routes]
        changed = set() if changed is None else changed
        owner = {c: k for k, r in enumerate(routes) for c in r}
        for _ in range(n_moves):
            if rng.random() < 0.5:  # half of the moves take a city off the longest route
                R = max(range(len(routes)), key=lambda k: self.route_len(routes[k]))
            else:
                R = int(rng.integers(len(routes)))
            if len(routes[R]) <= 1:
                continue
            u = routes[R][int(rng.integers(len(routes[R])))]
            cands = [c for c in self.neigh[u] if c in owner and owner[c] != R]
            if not cands:
                continue
            v = cands[int(rng.integers(len(cands)))]
            S = owner[v]
            routes[R].remove(u)
            w = routes[S].index(v)
            routes[S].insert(w + int(rng.integers(2)), u)
            owner[u] = S
            changed.update((R, S))
        return routes

    def ruin_recreate(self, routes: list, rng: np.random.Generator, k: int,
                      changed: set | None = None) -> list:
        """Remove a random city and its ``k - 1`` nearest neighbours, re-insert them greedily.

        Cities go back farthest from the depot first, each at its cheapest position in the route
        where it keeps the longest route lowest (the cheapest among those that stay under the
        current longest route, else the one that ends shortest).
        """
        D, dep = self.D, self.depot
        routes = [list(r) for r in routes]
        changed = set() if changed is None else changed
        owner = {c: q for q, r in enumerate(routes) for c in r}
        u = list(owner)[int(rng.integers(len(owner)))]
        removed = []
        for c in [u] + [c for c in self.neigh[u] if c in owner][:max(0, k - 1)]:
            R = owner[c]
            if len(routes[R]) > 1:
                routes[R].remove(c)
                changed.add(R)
                removed.append(c)
        lens = [self.route_len(r) for r in routes]
        removed.sort(key=lambda c: -D[dep][c])
        for c in removed:
            top = max(lens)
            best = None
            for S, r in enumerate(routes):
                delta, where = self._best_insertion(D, dep, r, c)
                new = lens[S] + delta
                key = (0, delta) if new <= top else (1, new)
                if best is None or key < best[0]:
                    best = (key, S, where, new)
            _, S, where, new = best
            routes[S].insert(where, c)
            lens[S] = new
            changed.add(S)
        return routes

    def lengths(self, routes) -> np.ndarray:
        return route_lengths(self.Dnp, routes, self.depot)

