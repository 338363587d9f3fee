"""Single-depot MTSP: m salesmen leave and return to one depot, each visits at least one city.

Two objectives: *min-sum* (total length) and *min-max* (the longest route).

* Min-sum is solved exactly as a TSP on the classical transformed graph (M. Bellmore, S. Hong,
  "Transformation of multisalesman problem to the standard traveling salesman problem", J. ACM 21
  (1974)): ``m - 1`` copies of the depot are added; a copy is as far from a city as the depot,
  and depot-to-depot edges cost ``BIG`` so that no salesman stays home.  Node ids ``n .. n+m-2``
  are the copies - the same convention as LKH-3's MTSP tours (1-based ``n+1 .. n+m-1``).
* Min-max works on route sets: an optimal split of a TSP tour into ``m`` consecutive routes
  (dynamic programming, as in C. Prins' route-first cluster-second), then the route-set local
  search of :mod:`planner.tours.routes` (moves priced in O(1)); kicks are ruin and recreate (G. Schrimpf, J. Schneider, H. Stamm-Wilbrandt, G. Dueck, "Record
  breaking optimization results using the ruin and recreate principle", J. Comput. Phys. 159
  (2000)) of a city and its nearest neighbours, or random relocations.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.tours.validate import route_lengths, split_at_depots

__all__ = [
    "transform",
    "big_value",
    "giant_to_routes",
    "routes_to_giant",
    "split_minmax",
    "MinMaxSearch",
    "giant_costs",
]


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


def giant_costs(D: np.ndarray, P: np.ndarray, n: int, m: int, objective: str, depot: int = 0) -> np.ndarray:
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
    routes, end = [], k - 1
    for s in range(m - 1, 0, -1):
        i0 = int(choice[s, end])
        routes.append(order[i0 : end + 1].tolist())
        end = i0 - 1
    routes.append(order[: end + 1].tolist())
    return routes[::-1]


class MinMaxSearch:
    """Kicks for MTSP route sets (0-based, depot excluded): random relocations, ruin and recreate.

    The local search itself is :class:`planner.tours.routes.RouteSearch`.

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
    depot : int
    neighbours : ndarray of int, shape (n, k)
        Candidate cities for relocations and exchanges.
    """

    def __init__(self, D: np.ndarray, depot: int, neighbours: np.ndarray):
        self.Dnp = np.asarray(D).astype(np.int64, copy=False)  # integer lengths, as self.D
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

    # ----------------------------------------------------------------- inter-route moves
    def perturb(
        self, routes: list, rng: np.random.Generator, n_moves: int, changed: set | None = None
    ) -> list:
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

    def ruin_recreate(
        self, routes: list, rng: np.random.Generator, k: int, changed: set | None = None, minsum: bool = False
    ) -> list:
        """Remove a random city and its ``k - 1`` nearest neighbours, re-insert them greedily.

        Cities go back farthest from the depot first, each at its cheapest position in the route
        where it keeps the longest route lowest (the cheapest among those that stay under the
        current longest route, else the one that ends shortest); with ``minsum`` simply at the
        cheapest position.
        """
        D, dep = self.D, self.depot
        routes = [list(r) for r in routes]
        changed = set() if changed is None else changed
        owner = {c: q for q, r in enumerate(routes) for c in r}
        u = list(owner)[int(rng.integers(len(owner)))]
        removed = []
        for c in [u] + [c for c in self.neigh[u] if c in owner][: max(0, k - 1)]:
            R = owner[c]
            if len(routes[R]) > 1:
                routes[R].remove(c)
                changed.add(R)
                removed.append(c)
        lens = [self.route_len(r) for r in routes]
        removed.sort(key=lambda c: -D[dep][c])
        Dnp = self.Dnp
        for c in removed:
            top = float("inf") if minsum else max(lens)
            best = None
            for S, r in enumerate(routes):
                # cheapest insertion of c into r (the first of equal ones), vectorized
                prev = np.array([dep, *r], dtype=np.intp)
                nxt = np.array([*r, dep], dtype=np.intp)
                deltas = Dnp[prev, c] + Dnp[c, nxt] - Dnp[prev, nxt]
                where = int(np.argmin(deltas))
                delta = int(deltas[where])
                new = lens[S] + delta
                key = (0, delta) if new <= top else (1, new)
                if best is None or key < best[0]:
                    best = (key, S, where, new)
            if best is None:
                raise InputError("ruin_recreate: no route to re-insert a city into")
            _, S, where, new = best
            routes[S].insert(where, c)
            lens[S] = new
            changed.add(S)
        return routes

    def lengths(self, routes) -> np.ndarray:
        return route_lengths(self.Dnp, routes, self.depot)
