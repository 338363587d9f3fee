"""Route-set local search for the MTSP with moves evaluated in constant time.

A solution is ``m`` routes (0-based cities, depot excluded).  For every route the search keeps
prefix path lengths from the depot, and for every city its route and index, so that one
inter-route move - *exchange segment* ``A = R[i1:i2]`` of route ``R`` with ``B = S[j1:j2]`` of
route ``S``, either reversed - is priced in O(1) whatever the routes' lengths (:meth:`RouteSearch.exchange_lengths`).
That single move covers the classical ones, which are generated around a city ``u`` and one of its
nearest neighbours ``v`` in another route so that ``u`` and ``v`` end adjacent:

* relocate (``|A| = 1``, ``|B| = 0``) and Or-opt segment relocation (``|A|`` = 2..3, either
  orientation, before or after ``v``);
* swap (``|A| = |B| = 1``);
* cross-exchange (E. Taillard et al. 1997: ``|A|, |B|`` = 1..3, ``B`` either orientation);
* 2-opt* (J.-Y. Potvin, J.-M. Rousseau 1995: exchange of route tails or heads, both
  orientations).

Objectives: **min-max** - moves between the longest route ``R`` and the routes holding the
neighbours of its cities, accepted when both changed routes end shorter than ``R`` was (so the
sorted vector of route lengths falls lexicographically; the best move around each ``u``); the
longest route is scanned circularly until a whole turn finds nothing.  **Min-sum** - moves between
any two routes, accepted when they shorten the total, driven by a queue of dirty cities
(don't-look bits).  Only changed routes are re-optimized inside (2-opt + Or-opt of
:class:`~planner.tours.local_search.LocalSearch` on the route's cycle, started from the cities
whose edges changed, with neighbour lists filtered to the route).
"""

from __future__ import annotations

from collections import deque
from itertools import accumulate
from typing import Any

import numpy as np

from planner.tours import route_kernels
from planner.tours.local_search import LocalSearch, neighbour_lists

__all__ = ["RouteSearch", "warm_up"]


class _InRoute(dict):
    """city -> its neighbour list filtered to one route (computed on first use)."""

    def __init__(self, full, owner, R, depot, k, depot_list):
        super().__init__()
        self.full, self.owner, self.R, self.depot, self.k = full, owner, R, depot, k
        self[depot] = depot_list[:k]

    def __missing__(self, c):
        own, R, dep = self.owner, self.R, self.depot
        v = [x for x in self.full[c] if x == dep or own[x] == R][: self.k]
        self[c] = v
        return v


class RouteSearch:
    """Min-max or min-sum local search on MTSP route sets.

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
    depot : int
    objective : {"minmax", "minsum"}
    k : int
        Nearest neighbours ``v`` of each city tried for inter-route moves.
    max_segment : int
        Longest segment of relocations and cross-exchanges.
    k_2opt, k_or : int
        Neighbour-list lengths of the intra-route 2-opt and Or-opt.
    balance : bool
        Min-max: after lowering the longest route, shorten the total below it (phase 2).
    fast : bool
        Price the moves (:meth:`scan`) and re-optimize the changed routes with the compiled
        kernels of :mod:`~planner.tours.route_kernels` and :mod:`~planner.tours.kernels` (needs
        numba); the same moves as the Python path, so the same results.
    """

    def __init__(
        self,
        D: np.ndarray,
        depot: int = 0,
        objective: str = "minmax",
        k: int = 8,
        max_segment: int = 3,
        k_2opt: int = 8,
        k_or: int = 6,
        balance: bool = True,
        fast: bool = False,
    ):
        if objective not in ("minmax", "minsum"):
            raise ValueError(f"objective must be minmax or minsum, got {objective!r}")
        self.Dnp = np.asarray(D)
        self.D = self.Dnp.astype(np.int64).tolist()
        self.n = len(self.D)
        self.depot, self.objective, self.balance = depot, objective, balance
        self.max_segment = max(1, int(max_segment))
        self.neigh = [[c for c in row if c != depot] for row in neighbour_lists(self.Dnp, k + 1).tolist()]
        self.neigh = [row[:k] for row in self.neigh]
        self.rneigh: list[list[int]] = [[] for _ in range(self.n)]  # c: cities with c in their list
        for c, row in enumerate(self.neigh):
            for x in row:
                self.rneigh[x].append(c)
        self.k_2opt, self.k_or = k_2opt, k_or
        self.long = neighbour_lists(self.Dnp, 2 * max(k_2opt, k_or)).tolist()
        self.ls = LocalSearch(self.Dnp, k_2opt=k_2opt, k_or=k_or)
        self._ls_segment = self.ls.max_segment
        self.n_moves = 0  # accepted inter-route moves (all calls), for profiling
        self._pos = [0] * self.n  # scratch positions for the intra-route search
        self._K = 4 * (int(self.Dnp.max()) + 1) * (self.n + 1)  # > any sum of two routes
        # the compiled min-max keys are max(route) * K + ... in int64; beyond that, the Python ints
        self.fast = bool(fast) and self._K * self._K < 2**62
        self.owner: Any = []  # per city: its route (-1: depot); a list, or an int64 array when fast
        self.idx: Any = []
        self.RT = np.zeros((0, 0), np.int64)
        self._last_touched: list = []
        if self.fast:
            self._setup_fast(k)

    def _setup_fast(self, k: int) -> None:
        n = self.n
        self.D64 = np.ascontiguousarray(self.Dnp, dtype=np.int64)
        self.NB = np.zeros((n, max(1, k)), np.int64)
        self.nbc = np.zeros(n, np.int64)
        for c, row in enumerate(self.neigh):
            self.NB[c, : len(row)] = row
            self.nbc[c] = len(row)
        self.LONG = np.ascontiguousarray(np.asarray(self.long, dtype=np.int64).reshape(n, -1))
        self.N2 = np.zeros((n, self.k_2opt), np.int64)
        self.NO = np.zeros((n, self.k_or), np.int64)
        self.POS = np.zeros(n, np.int64)
        self._queue = np.zeros(8 * n + 64, np.int64)
        self._inq = np.zeros(n, np.uint8)
        self._buf = np.zeros(n, np.int64)
        self._X0, self._J0, self._j0 = np.zeros((0, 2)), np.zeros((0, 3), np.int64), np.zeros(2, np.int64)
        self._best = np.zeros(9, np.int64)
        self._no_dirty = np.zeros(0, np.int64)

    # ------------------------------------------------------------------ state
    def _start(self, routes) -> None:
        self.routes = [list(r) for r in routes]
        if self.fast:
            m, n = len(self.routes), self.n
            if self.RT.shape[0] != m:
                self.RT = np.zeros((m, n), np.int64)
                self.PREF = np.zeros((m, n + 1), np.int64)
                self.cnt = np.zeros(m, np.int64)
                self.LENS = np.zeros(m, np.int64)
                self.owner = np.full(n, -1, np.int64)
                self.idx = np.zeros(n, np.int64)
            self.owner.fill(-1)
            self.lens = [0] * m
            for R in range(m):
                self._refresh(R)
            return
        self.owner = [-1] * self.n
        self.idx = [0] * self.n
        self.pref: list[list[int]] = [[] for _ in self.routes]
        self.lens = [0] * len(self.routes)
        for R in range(len(self.routes)):
            self._refresh(R)

    def _refresh(self, R: int) -> None:
        """Recompute route ``R``'s owner/index entries, prefix lengths and length."""
        r, D, dep = self.routes[R], self.D, self.depot
        if self.fast:
            self.RT[R, : len(r)] = r
            self.cnt[R] = len(r)
            route_kernels.refresh(
                self.RT, self.cnt, self.PREF, self.LENS, self.owner, self.idx, self.D64, R, dep
            )
            self.lens[R] = int(self.LENS[R])
            return
        own, idx = self.owner, self.idx
        for q, c in enumerate(r):
            own[c], idx[c] = R, q
        if not r:
            self.pref[R], self.lens[R] = [0], 0
            return
        steps = [D[dep][r[0]]]
        steps += [D[a][b] for a, b in zip(r, r[1:])]
        self.pref[R] = P = [0, *accumulate(steps)]  # P[q + 1]: depot -> r[q]
        self.lens[R] = P[-1] + D[r[-1]][dep]

    def _prefix(self, R) -> list[int]:
        """Route ``R``'s prefix lengths (``P[q + 1]``: depot -> ``r[q]``), from the arrays when fast."""
        if self.fast:
            return self.PREF[R, : int(self.cnt[R]) + 1].tolist()
        return self.pref[R]

    def exchange_lengths(self, R, i1, i2, S, j1, j2, revA=False, revB=False) -> tuple[int, int]:
        """New lengths of ``R`` and ``S`` if ``R[i1:i2]`` and ``S[j1:j2]`` trade places, O(1).

        ``A = R[i1:i2]`` goes into ``S`` at ``j1`` (reversed if ``revA``), ``B = S[j1:j2]`` into
        ``R`` at ``i1`` (reversed if ``revB``); either segment may be empty.
        """
        D, dep = self.D, self.depot
        r, s = self.routes[R], self.routes[S]
        PR, PS = self._prefix(R), self._prefix(S)
        left = r[i1 - 1] if i1 else dep
        right = r[i2] if i2 < len(r) else dep
        sl = s[j1 - 1] if j1 else dep
        sr = s[j2] if j2 < len(s) else dep
        newR, newS = self.lens[R], self.lens[S]
        if i2 > i1:
            a0, a1 = r[i1], r[i2 - 1]
            inA = PR[i2] - PR[i1 + 1]
            newR -= D[left][a0] + inA + D[a1][right]
            if revA:
                a0, a1 = a1, a0
            newS += D[sl][a0] + inA + D[a1][sr]
        else:
            newR -= D[left][right]
            newS += D[sl][sr]
        if j2 > j1:
            b0, b1 = s[j1], s[j2 - 1]
            inB = PS[j2] - PS[j1 + 1]
            newS -= D[sl][b0] + inB + D[b1][sr]
            if revB:
                b0, b1 = b1, b0
            newR += D[left][b0] + inB + D[b1][right]
        else:
            newS -= D[sl][sr]
            newR += D[left][right]
        return newR, newS

    def scan(
        self,
        u: int,
        prune: float,
        record: list | None = None,
        bound=None,
        minmax: bool | None = None,
        cap: float = float("inf"),
    ):
        """The best exchange that puts city ``u`` next to a neighbour ``v`` in another route.

        Every move is priced in O(1) from the prefix lengths.  The key is ``max(newR, newS)``
        (then the total) for min-max, the new total for min-sum; moves whose new length of ``u``'s
        route is ``>= prune`` are skipped (min-max: they cannot lower the longest route).

        Returns
        -------
        (key, move) or None
            The best improving move (key below ``bound``, default :meth:`threshold` of ``u``'s
            route), ``move = (S, i1, i2, j1, j2, revA, revB)`` for :meth:`apply`.  With
            ``record`` every priced move is appended as ``(move, newR, newS)`` (for tests).
        """
        if minmax is None:
            minmax = self.objective == "minmax"
        R = self.owner[u]
        bk = self.threshold(R, minmax) if bound is None else bound  # keys must beat this
        if self.fast and record is None:
            return self._scan_fast(u, prune, bk, minmax, cap)
        at = self._around(u)
        best = None
        owner = self.owner
        for v in self.neigh[u]:
            S = owner[v]
            if S == R or S < 0:
                continue
            at_v = self._around_v(v, S)
            moves: list = []
            self._relocations(at, at_v, prune, moves)
            self._cross_exchanges(at, at_v, prune, moves)
            self._swap_and_2opt_star(u, v, at, at_v, prune, moves)
            bk, best = self._pick(moves, S, self.lens[S], bk, best, prune, minmax, cap, record)
        return None if best is None else (bk, best)

    def _scan_fast(self, u, prune, bk, minmax, cap):
        big = route_kernels.BIG
        best = self._best
        route_kernels.scan(
            u, big if prune == float("inf") else int(prune), int(bk), bool(minmax),
            big if cap == float("inf") else int(cap), self.RT, self.cnt, self.PREF, self.LENS, self.owner,
            self.idx, self.D64, self.NB, self.nbc, self.max_segment, self._K, self.depot, best,
        )  # fmt: skip
        if not best[8]:
            return None
        b = best.tolist()
        return b[0], (b[1], b[2], b[3], b[4], b[5], bool(b[6]), bool(b[7]))

    def _around(self, u: int) -> tuple:
        """What the moves at ``u`` need of its route: (i, r, PR, LR, p, nx, head_u, tail_nx,
        segments with ``u`` at one end, cross-exchange pieces after ``u``)."""
        D, dep, L = self.D, self.depot, self.max_segment
        R, i = self.owner[u], self.idx[u]
        r, PR, LR = self.routes[R], self._prefix(R), self.lens[R]
        nr = len(r)
        p = r[i - 1] if i else dep
        nx = r[i + 1] if i + 1 < nr else dep
        head_u = PR[i + 1]  # depot -> u along R
        tail_nx = LR - head_u - D[u][nx]  # nx -> depot along R (0 when nx is the depot)
        # segments with u at one end, taken out of R: (i1, i2, far end, inner length, new R)
        segs = []
        for ln in range(1, min(L, nr - 1) + 1) if nr > 1 else ():
            for a, far_idx in ((i, i + ln - 1), (i - ln + 1, i - ln + 1)) if ln > 1 else ((i, i),):
                b = a + ln
                if a < 0 or b > nr:
                    continue
                left = r[a - 1] if a else dep
                right = r[b] if b < nr else dep
                inA = PR[b] - PR[a + 1]
                cut = LR - D[left][r[a]] - inA - D[r[b - 1]][right] + D[left][right]
                segs.append((a, b, r[far_idx], inA, cut, far_idx == a))
        # cross-exchange: A = r[i+1 : i+1+l1] leaves R, a segment of S comes in after u
        cross = []
        for b in range(i + 2, min(i + 1 + L, nr) + 1):
            right = r[b] if b < nr else dep
            a0, a1 = r[i + 1], r[b - 1]
            inA = PR[b] - PR[i + 2]
            cross.append((b, a0, a1, inA, right, LR - D[u][a0] - inA - D[a1][right]))
        return i, r, PR, LR, p, nx, head_u, tail_nx, segs, cross

    def _around_v(self, v: int, S: int) -> tuple:
        """(j, s, PS, LS, sp, sn, head_v, tail_sn) of ``v`` in route ``S``."""
        dep = self.depot
        s, PS, LS = self.routes[S], self._prefix(S), self.lens[S]
        ns, j = len(s), self.idx[v]
        sp = s[j - 1] if j else dep
        sn = s[j + 1] if j + 1 < ns else dep
        head_v = PS[j + 1]
        return j, s, PS, LS, sp, sn, head_v, LS - head_v - self.D[v][sn]

    def _relocations(self, at, at_v, prune, moves) -> None:
        """A segment with ``u`` at one end moved next to ``v`` (after, then before it)."""
        D = self.D
        segs = at[8]
        j, s, _, LS, sp, sn, _, _ = at_v
        v = s[j]
        Dv = D[v]
        u = at[1][at[0]]
        duv = Dv[u]
        for a, b, far, inA, nR, far_is_first in segs:
            if nR >= prune:
                continue
            Df = D[far]
            moves.append((nR, LS - Dv[sn] + duv + inA + Df[sn], a, b, j + 1, j + 1, far_is_first, False))
            moves.append((nR, LS - D[sp][v] + Df[sp] + inA + duv, a, b, j, j, not far_is_first, False))

    def _cross_exchanges(self, at, at_v, prune, moves) -> None:
        """``A`` after ``u`` traded for a segment ``B`` of ``S`` starting at ``v`` (either way)."""
        D, dep, L = self.D, self.depot, self.max_segment
        i, cross = at[0], at[9]
        j, s, PS, LS, sp, sn, head_v, _ = at_v
        ns, v = len(s), s[j]
        duv = D[at[1][i]][v]
        for b, a0, a1, inA, right, base in cross:
            Da0, Da1 = D[a0], D[a1]
            for l2 in range(1, L + 1):
                if j + l2 <= ns:  # B = s[j : j+l2], v first after u
                    e = s[j + l2 - 1]
                    inB = PS[j + l2] - head_v
                    nR = base + duv + inB + D[e][right]
                    if nR < prune:
                        after = s[j + l2] if j + l2 < ns else dep
                        f, g = Da0[sp] + Da1[after], Da1[sp] + Da0[after]
                        nS = LS - D[sp][v] - inB - D[e][after] + inA + (g if g < f else f)
                        moves.append((nR, nS, i + 1, b, j, j + l2, g < f, False))
                if l2 > 1 and j - l2 + 1 >= 0:  # B = s[j-l2+1 : j+1] reversed, v first
                    e = s[j - l2 + 1]
                    inB = head_v - PS[j - l2 + 2]
                    nR = base + duv + inB + D[e][right]
                    if nR < prune:
                        before = s[j - l2] if j - l2 >= 0 else dep
                        f, g = Da0[before] + Da1[sn], Da1[before] + Da0[sn]
                        nS = LS - D[before][e] - inB - D[v][sn] + inA + (g if g < f else f)
                        moves.append((nR, nS, i + 1, b, j - l2 + 1, j + 1, g < f, True))

    def _swap_and_2opt_star(self, u, v, at, at_v, prune, moves) -> None:
        """Swap ``u`` and ``v``; 2-opt*: tails (u then v..), heads (..v then u), both ways."""
        D = self.D
        Du, Dv = D[u], D[v]
        i, r, PR, LR, p, nx, head_u, tail_nx = at[:8]
        j, s, PS, LS, sp, sn, head_v, tail_sn = at_v
        nr, ns, duv = len(r), len(s), Du[v]
        nR = LR - Du[p] - Du[nx] + Dv[p] + Dv[nx]
        if nR < prune:
            moves.append((nR, LS - Dv[sp] - Dv[sn] + Du[sp] + Du[sn], i, i + 1, j, j + 1, False, False))
        if j or i + 1 < nr:
            moves.append(
                (head_u + duv + LS - head_v, PS[j] + D[sp][nx] + tail_nx, i + 1, nr, j, ns, False, False)
            )
        if i + 1 < nr or j + 1 < ns:
            moves.append(
                (head_u + duv + head_v, tail_nx + D[nx][sn] + tail_sn, i + 1, nr, 0, j + 1, True, True)
            )
        if i or j + 1 < ns:
            moves.append(
                (head_v + duv + LR - head_u, PR[i] + D[p][sn] + tail_sn, 0, i, 0, j + 1, False, False)
            )
        if i or j:
            moves.append((LS - head_v + duv + LR - head_u, PS[j] + D[sp][p] + PR[i], 0, i, j, ns, True, True))

    def _pick(self, moves, S, LS, bk, best, prune, minmax, cap, rec):
        """Keep the move of lowest key below ``bk`` (the first on ties); record all if asked."""
        K = self._K
        for nR, nS, i1, i2, j1, j2, ra, rb in moves:
            if nR >= prune and rec is None:
                continue
            if minmax:
                key = (nR if nR > nS else nS) * K + nR + nS - LS
            else:
                key = nR + nS - LS if nS < cap else bk
            if rec is not None:
                rec.append(((S, i1, i2, j1, j2, ra, rb), nR, nS))
            if key < bk and nR < prune:
                bk, best = key, (S, i1, i2, j1, j2, ra, rb)
        return bk, best

    def threshold(self, R: int, minmax: bool | None = None) -> int:
        """Moves from route ``R`` with a key below this improve the objective."""
        if minmax is None:
            minmax = self.objective == "minmax"
        return self.lens[R] * self._K if minmax else self.lens[R]

    def apply(self, R, i1, i2, S, j1, j2, revA=False, revB=False) -> tuple[list, list]:
        """Carry out an exchange; returns the cities (per route) whose edges changed."""
        r, s = self.routes[R], self.routes[S]
        A, B = r[i1:i2], s[j1:j2]
        dirty_r = (
            [c for c in (r[i1 - 1] if i1 else None, r[i2] if i2 < len(r) else None) if c is not None]
            + B[:1]
            + B[-1:]
        )
        dirty_s = (
            [c for c in (s[j1 - 1] if j1 else None, s[j2] if j2 < len(s) else None) if c is not None]
            + A[:1]
            + A[-1:]
        )
        self.routes[R] = r[:i1] + (B[::-1] if revB else B) + r[i2:]
        self.routes[S] = s[:j1] + (A[::-1] if revA else A) + s[j2:]
        self._refresh(R)
        self._refresh(S)
        self.n_moves += 1
        return dirty_r + [self.depot], dirty_s + [self.depot]

    # ------------------------------------------------------------------ intra-route
    def reoptimize(self, R: int, dirty=None) -> None:
        """2-opt + Or-opt inside route ``R`` (from ``dirty`` cities, default all), in place."""
        r, dep = self.routes[R], self.depot
        k = len(r)
        if k <= 3:
            if k == 3:
                D = self.D
                best = min(
                    (r, [r[1], r[0], r[2]], [r[0], r[2], r[1]]),
                    key=lambda x: D[dep][x[0]] + D[x[0]][x[1]] + D[x[1]][x[2]] + D[x[2]][dep],
                )
                if best is not r:
                    self.routes[R] = list(best)
                    self._refresh(R)
            return
        if self.fast:
            self._reoptimize_fast(R, dirty)
            return
        cyc = [dep] + r
        pos = self._pos
        for q, c in enumerate(cyc):
            pos[c] = q
        Dd = self.D[dep]
        dep_list = sorted(r, key=Dd.__getitem__)[: max(self.k_2opt, self.k_or)]
        ls = self.ls
        ls.neigh2 = _InRoute(self.long, self.owner, R, dep, self.k_2opt, dep_list)
        ls.neigh_or = _InRoute(self.long, self.owner, R, dep, self.k_or, dep_list)
        ls.max_segment = max(0, min(self._ls_segment, len(cyc) - 4))
        gain = ls.improve(
            cyc, pos, None if dirty is None else [c for c in dirty if c == dep or self.owner[c] == R]
        )
        if gain:
            z = pos[dep]
            self.routes[R] = cyc[z + 1 :] + cyc[:z]
            self._refresh(R)

    def _reoptimize_fast(self, R: int, dirty) -> None:
        """:meth:`reoptimize` in one compiled call (:func:`route_kernels.reoptimize`, same moves)."""
        k = len(self.routes[R])
        if len(self._queue) < (0 if dirty is None else len(dirty)) + self.n + 1:
            self._queue = np.zeros((0 if dirty is None else len(dirty)) + self.n + 64, np.int64)
        ws = (self.POS, self._queue, self._inq, self._buf, self._X0, self._J0, self._j0)
        gain = route_kernels.reoptimize(
            R, self.RT, self.cnt, self.PREF, self.LENS, self.owner, self.idx, self.D64, self.LONG, self.k_2opt,
            self.k_or, self._ls_segment, self.N2, self.NO, self._no_dirty if dirty is None else
            np.asarray(dirty, np.int64), dirty is None, self.depot, ws,
        )  # fmt: skip
        if gain:
            self.routes[R] = self.RT[R, :k].tolist()
            self.lens[R] = int(self.LENS[R])

    def kick_route(
        self, routes, R: int, rng: np.random.Generator, n_kicks: int, max_len: int
    ) -> tuple[list, list]:
        """``n_kicks`` local double bridges (segment swaps) inside route ``R``.

        Returns the new routes and the cities whose edges changed (for :meth:`improve`).
        """
        routes = [list(r) for r in routes]
        r, dep = routes[R], self.depot
        if len(r) < 6:
            return routes, []
        cyc = [dep] + r
        pos = self._pos
        for q, c in enumerate(cyc):
            pos[c] = q
        dirty: list = []
        for _ in range(n_kicks):
            touched, _ = self.ls.segment_swap(cyc, pos, rng, max_len)
            dirty.extend(touched)
        z = pos[dep]
        routes[R] = cyc[z + 1 :] + cyc[:z]
        return routes, dirty

    # ------------------------------------------------------------------ drivers
    def improve(self, routes, changed=None, dirty=None) -> tuple[list, list]:
        """Local search to a local optimum.

        Parameters
        ----------
        routes : list of list of int
        changed : iterable of int, optional
            Routes to re-optimize inside first (default all).
        dirty : iterable of int, optional
            The cities whose edges changed (default: every city of the changed routes).

        Returns
        -------
        routes, lens : list of list of int, list of int
            New lists (the input is not modified).
        """
        self._start(routes)
        dirty = None if dirty is None else list(dirty)
        for R in range(len(self.routes)) if changed is None else sorted(set(changed)):
            self.reoptimize(R, dirty)
        if self.objective == "minmax":
            self._minmax(dirty if changed is not None else None)
        else:
            self._minsum(dirty if changed is not None else None)
        return self.routes, list(self.lens)

    def _apply_and_reoptimize(self, R, mv) -> list:
        S = mv[0]
        dr, ds = self.apply(R, mv[1], mv[2], S, mv[3], mv[4], mv[5], mv[6])
        self.reoptimize(R, dr)
        self.reoptimize(S, ds)
        return dr + ds

    def _minmax(self, dirty=None) -> None:
        """Lower the longest route; then, below it, shorten the total; repeat while that helps.

        The second phase takes moves between any two routes that shorten their sum and keep both
        below the longest route (so ``(longest, total)`` falls lexicographically), starting from
        the cities whose edges changed: slack in the other routes for the next balancing moves.
        """
        touched = list(range(self.n)) if dirty is None else list(dirty)
        # c -> the longest route when c had no move (don't-look bit)
        self._quiet = np.full(self.n, -1, np.int64) if self.fast else [-1] * self.n
        while True:
            touched += self._lower_longest()
            if not self.balance or not self._minsum(touched, cap=max(self.lens)):
                return
            touched = self._last_touched
            self._wake(touched)

    def _wake(self, cities) -> None:
        """Clear the don't-look bits of ``cities`` and of the cities that list them."""
        quiet, rn = self._quiet, self.rneigh
        for c in cities:
            quiet[c] = -1
            for x in rn[c]:
                quiet[x] = -1

    def _lower_longest(self) -> list:
        if self.fast:
            return self._lower_longest_fast()
        lens, touched, quiet_bits = self.lens, [], self._quiet
        R = max(range(len(lens)), key=lens.__getitem__)
        q, quiet = 0, 0
        while quiet < len(self.routes[R]):
            r = self.routes[R]
            u = r[q % len(r)]
            if quiet_bits[u] == R:
                q += 1
                quiet += 1
                continue
            found = self.scan(u, lens[R])
            if found is None:
                quiet_bits[u] = R
                q += 1
                quiet += 1
                continue
            changed = self._apply_and_reoptimize(R, found[1])
            self._wake(changed)
            touched += changed
            newR = max(range(len(lens)), key=lens.__getitem__)
            if newR != R:
                R, q = newR, 0
            quiet = 0
        return touched

    def _lower_longest_fast(self) -> list:
        """:meth:`_lower_longest` with the scan of the longest route in a compiled loop."""
        lens, touched, best = self.lens, [], self._best
        R = max(range(len(lens)), key=lens.__getitem__)
        st = np.zeros(2, np.int64)  # scan index, quiet cities in a row
        args = (self.RT, self.cnt, self.PREF, self.LENS, self.owner, self.idx, self.D64, self.NB, self.nbc,
                self.max_segment, self._K, self.depot, best)  # fmt: skip
        while route_kernels.next_longest_move(R, st, self._quiet, *args):
            b = best.tolist()
            changed = self._apply_and_reoptimize(R, (b[1], b[2], b[3], b[4], b[5], bool(b[6]), bool(b[7])))
            self._wake(changed)
            touched += changed
            newR = max(range(len(lens)), key=lens.__getitem__)
            if newR != R:
                R, st[0] = newR, 0
            st[1] = 0
        return touched

    def _minsum_fast(self, dirty, cap: float) -> int:
        """:meth:`_minsum` with the queue popped and scanned in a compiled loop."""
        n, dep = self.n, self.depot
        Q, qs, inq = np.zeros(n + 1, np.int64), np.zeros(3, np.int64), np.zeros(n, np.uint8)
        first = [c for r in self.routes for c in r] if dirty is None else list(dict.fromkeys(dirty))
        own = self.owner
        route_kernels.push(
            Q, qs, inq, np.asarray([c for c in first if c != dep and own[c] >= 0], np.int64), dep
        )
        big = route_kernels.BIG
        capi = big if cap == float("inf") else int(cap)
        best = self._best
        args = (self.RT, self.cnt, self.PREF, self.LENS, self.owner, self.idx, self.D64, self.NB, self.nbc,
                self.max_segment, self._K, dep, best)  # fmt: skip
        moves, touched = 0, []
        while True:
            u = route_kernels.next_minsum_move(Q, qs, inq, capi, *args)
            if u < 0:
                break
            moves += 1
            b = best.tolist()
            changed = self._apply_and_reoptimize(
                int(own[u]), (b[1], b[2], b[3], b[4], b[5], bool(b[6]), bool(b[7]))
            )
            touched += changed
            route_kernels.push(Q, qs, inq, np.asarray(changed + [u], np.int64), dep)
        self._last_touched = touched
        return moves

    def _minsum(self, dirty, cap: float = float("inf")) -> int:
        """Shorten the total by moves that keep both routes below ``cap``; returns the move count.

        Driven by a queue of cities (don't-look bits), started from ``dirty`` (None: all).
        """
        if self.fast:
            return self._minsum_fast(dirty, cap)
        queue = (
            deque(c for r in self.routes for c in r)
            if dirty is None
            else deque(c for c in dict.fromkeys(dirty) if c != self.depot and self.owner[c] >= 0)
        )
        inq = bytearray(self.n)
        for c in queue:
            inq[c] = 1
        inf = float("inf")
        moves, touched = 0, []
        while queue:
            u = queue.popleft()
            inq[u] = 0
            if cap < inf and self.lens[self.owner[u]] >= cap:
                continue  # a longest route: the min-max phase's business
            found = self.scan(u, cap, minmax=False, cap=cap)
            if found is None:
                continue
            moves += 1
            changed = self._apply_and_reoptimize(self.owner[u], found[1])
            touched += changed
            for c in changed + [u]:
                if c != self.depot and not inq[c]:
                    inq[c] = 1
                    queue.append(c)
        self._last_touched = touched
        return moves


def warm_up() -> float:
    """Compile (or load from numba's disk cache) the route kernels on a small instance; seconds."""
    import time

    t0 = time.perf_counter()
    xy = np.random.default_rng(0).uniform(0, 100, (14, 2))
    D = np.rint(np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))).astype(np.int64)
    for objective in ("minmax", "minsum"):
        RouteSearch(D, 0, objective, fast=True).improve(
            [list(range(1, 6)), list(range(6, 10)), [10, 11, 12, 13]]
        )
    return time.perf_counter() - t0
