"""2-opt and Or-opt local search with neighbour lists and don't-look bits; double-bridge kicks.

References: G. A. Croes (1958) for 2-opt; I. Or (1976) for moving segments of 1-3 cities; J. L.
Bentley, "Fast algorithms for geometric traveling salesman problems", ORSA J. Comput. 4 (1992)
for neighbour lists and don't-look bits; O. Martin, S. Otto, E. Felten (1991) for the double-bridge
kick of iterated local search.

The tour is an array (Python lists ``t`` of cities and ``pos`` of positions, kept in step).  A
queue of "dirty" cities replaces don't-look bits: a city is looked at again only when one of its
tour edges changed.  For a city ``a`` the search tries, first improvement:

* 2-opt: a new edge ``(a, c)`` for ``c`` among the ``k_2opt`` nearest neighbours of ``a`` with
  ``d(a, c) < d(a, succ a)`` (resp. ``pred a``), the neighbour-list gain criterion;
* Or-opt: the segments of 1..``max_segment`` cities that start or end at ``a``, removed and
  re-inserted (either orientation) next to one of the ``k_or`` nearest neighbours of an end.

A 2-opt move reverses the shorter side of the tour; an Or-opt move rewrites the shorter of the two
stretches the segment can travel.  The inner loops are scalar Python over an integer
list-of-lists matrix (numpy scalar indexing is slower there); the search is per tour, so swarms
call it once per candidate tour, and their populations are measured with vectorized
:func:`planner.tours.validate.tour_lengths`.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["LocalSearch", "neighbour_lists", "nearest_neighbour_tour"]


def neighbour_lists(D: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` nearest other cities of each city, nearest first (ties by index).

    Parameters
    ----------
    D : ndarray, shape (n, n)
    k : int

    Returns
    -------
    ndarray of int, shape (n, min(k, n - 1))
    """
    n = len(D)
    k = min(k, n - 1)
    # unique keys (distance, then index) so a partial selection gives exactly the first k of a
    # stable sort, in O(n^2) instead of O(n^2 log n)
    W = D.astype(float) * n + np.arange(n)[None, :]
    np.fill_diagonal(W, np.inf)
    if k < n - 1:
        part = np.argpartition(W, k, axis=1)[:, :k]
    else:
        part = np.broadcast_to(np.arange(n), (n, n)).copy()
    order = np.argsort(np.take_along_axis(W, part, axis=1), axis=1)
    return np.take_along_axis(part, order, axis=1)[:, :k]


def nearest_neighbour_tour(D: np.ndarray, start: int) -> np.ndarray:
    """Greedy nearest-neighbour tour from ``start`` (each step vectorized over the cities).

    Returns
    -------
    ndarray of int, shape (n,)
    """
    n = len(D)
    W = D.astype(float)
    visited = np.zeros(n, dtype=bool)
    tour = np.empty(n, dtype=np.intp)
    cur = start
    for k in range(n):
        tour[k] = cur
        visited[cur] = True
        if k + 1 < n:
            row = np.where(visited, np.inf, W[cur])
            cur = int(np.argmin(row))
    return tour


class LocalSearch:
    """2-opt + Or-opt local search over one distance matrix.

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
        Symmetric integer distances.
    k_2opt, k_or : int
        Neighbour-list lengths for 2-opt and for Or-opt insertions.
    max_segment : int
        Longest segment Or-opt moves (3 = the classical Or-opt).
    or3 : bool
        Also the sequential 3-opt move of :meth:`_or3` (over the 2-opt neighbour lists) when 2-opt
        and Or-opt find nothing at a city.
    lk : int
        Then Lin-Kernighan chains of up to ``lk`` 2-opt steps (:meth:`_lk`; 0: none).
    """

    def __init__(
        self,
        D: np.ndarray,
        k_2opt: int = 8,
        k_or: int = 6,
        max_segment: int = 3,
        or3: bool = False,
        lk: int = 0,
    ):
        self.or3 = bool(or3)
        self.lk = max(0, int(lk))
        self.n = n = len(D)
        self.D = np.asarray(D).astype(np.int64).tolist()
        k = max(k_2opt, k_or)
        nb = neighbour_lists(np.asarray(D), k)
        self.neigh2 = nb[:, :k_2opt].tolist()
        self.neigh_or = nb[:, :k_or].tolist()
        self.max_segment = max(0, min(max_segment, n - 4))

    # ------------------------------------------------------------------ primitives
    def _reverse(self, t, pos, i, j):
        """Reverse the cyclic stretch of positions ``i .. j`` (the shorter side of the tour)."""
        n = len(t)
        length = (j - i) % n + 1
        if 2 * length > n:
            i, j, length = (j + 1) % n, (i - 1) % n, n - length
        if length > 8 and i <= j:  # no wrap: reverse by slicing (C speed), then positions
            t[i : j + 1] = t[j : i - 1 if i else None : -1]
            for k in range(i, j + 1):
                pos[t[k]] = k
            return
        for _ in range(length // 2):
            ci, cj = t[i], t[j]
            t[i] = cj
            pos[cj] = i
            t[j] = ci
            pos[ci] = j
            i += 1
            if i == n:
                i = 0
            j -= 1
            if j < 0:
                j = n - 1

    def _move_segment(self, t, pos, i, length, x, reverse):
        """Move the segment at positions ``i .. i+length-1`` between ``x`` and ``succ x``."""
        n = len(t)
        seg = [t[(i + q) % n] for q in range(length)]
        if reverse:
            seg.reverse()
        start = (i + length) % n
        k = (pos[x] - start) % n  # index of x in the rest of the tour
        if k + 1 <= n - length - k - 1:
            vals = [t[(start + q) % n] for q in range(k + 1)] + seg
            base = i
        else:
            vals = seg + [t[(start + q) % n] for q in range(k + 1, n - length)]
            base = (start + k + 1) % n
        for q, v in enumerate(vals):
            p = base + q
            if p >= n:
                p -= n
            t[p] = v
            pos[v] = p

    # ------------------------------------------------------------------ moves at one city
    def _two_opt(self, t, pos, a):
        D, n = self.D, len(t)
        Da = D[a]
        ia = pos[a]
        for step in (1, -1):  # b = succ a (then d = succ c), or b = pred a (d = pred c)
            b = t[(ia + step) % n]
            dab = Da[b]
            for c in self.neigh2[a]:
                g1 = dab - Da[c]
                if g1 <= 0:
                    break
                ic = pos[c]
                d = t[(ic + step) % n]
                if c == b or d == a:
                    continue
                gain = g1 + D[c][d] - D[b][d]
                if gain > 0:  # new edges (a, c), (b, d)
                    if step == 1:
                        self._reverse(t, pos, pos[b], ic)
                    else:
                        self._reverse(t, pos, ia, pos[d])
                    return gain, (a, b, c, d)
        return 0, ()

    def _or_opt(self, t, pos, a):
        D, n, NO = self.D, len(t), self.neigh_or
        ia = pos[a]
        for length in range(1, self.max_segment + 1):
            for first in (ia,) if length == 1 else (ia, (ia - length + 1) % n):
                s1 = t[first]
                last = (first + length - 1) % n
                s2 = t[last]
                p = t[first - 1]
                nx = t[last + 1 if last + 1 < n else 0]
                g0 = D[p][s1] + D[s2][nx] - D[p][nx]
                if g0 <= 0:
                    continue
                # insert next to a near neighbour c of one end u; w is the other end
                for u, w, rev in ((s1, s2, False), (s2, s1, True)):
                    Du, Dw = D[u], D[w]
                    for c in NO[u]:
                        dcs = Du[c]
                        if dcs >= g0:
                            break
                        ic = pos[c]
                        if (ic - first) % n < length:
                            continue
                        y = t[ic + 1 if ic + 1 < n else 0]  # between c and succ c: (c,u), (w,y)
                        if (pos[y] - first) % n >= length:
                            gain = g0 + D[c][y] - dcs - Dw[y]
                            if gain > 0:
                                self._move_segment(t, pos, first, length, c, rev)
                                return gain, (p, nx, s1, s2, c, y)
                        x = t[ic - 1]  # between pred c and c: (x,w), (u,c)
                        if (pos[x] - first) % n >= length:
                            gain = g0 + D[x][c] - dcs - Dw[x]
                            if gain > 0:
                                self._move_segment(t, pos, first, length, x, not rev)
                                return gain, (p, nx, s1, s2, c, x)
        return 0, ()

    def _rev_path(self, t, pos, a, b, x):
        """Reverse the tour path from ``a`` to ``b``; ``x`` is the neighbour of ``a`` outside it."""
        ia = pos[a]
        if t[ia - 1] == x:
            self._reverse(t, pos, ia, pos[b])
        else:
            self._reverse(t, pos, pos[b], ia)

    def _swap_blocks(self, t, pos, i, l1, l2):
        """``A B -> B A`` for the adjacent blocks of ``l1`` and ``l2`` cities from position ``i``."""
        n = len(t)
        if l1 <= l2:
            self._move_segment(t, pos, i, l1, t[(i + l1 + l2 - 1) % n], False)
        else:
            self._move_segment(t, pos, (i + l1) % n, l2, t[i - 1], False)

    def _or3(self, t, pos, t1):
        """The first improving sequential 3-opt move from ``t1``: a depth-3 Lin-Kernighan step.

        For ``t2`` either tour neighbour of ``t1`` (``dr`` the direction from ``t1`` to ``t2``;
        ``r(x)`` the index of ``x`` along it, ``t2`` at 0 and ``t1`` at n - 1): remove
        ``(t1, t2)``, add ``(t2, t3)`` for a near neighbour ``t3`` of ``t2`` (gain criterion
        ``g1 = d12 - d23 > 0``), remove ``(t3, t4)``, add ``(t4, t5)`` for a near neighbour ``t5``
        of ``t4`` (``g2 = g1 + d34 - d45 > 0``), remove ``(t5, t6)`` and close with ``(t6, t1)``:

        * ``t4`` before ``t3``: the 2-opt move ``t2 .. t4`` reversed, then a second 2-opt from
          ``t4`` (``t6`` before ``t5`` in the new tour): the two 3-opt cases with one reversal;
        * ``t4`` after ``t3``: ``t2 .. t3`` would close a cycle, so ``t5`` is on it and ``t6`` next
          to ``t5`` there: after ``t5``, the two blocks ``t2 .. t5`` and ``t6 .. t3`` exchange places
          as they are (the Or-opt move for segments of any length, "or-3opt"); before ``t5``, both
          blocks are reversed in place.

        Both directions and all those cases are the sequential 3-opt neighbourhood on neighbour
        lists; a move costs its reversals / the shorter blocks, O(segment)."""
        D, n, N = self.D, len(t), self.neigh2
        for dr in (1, -1):
            i2 = (pos[t1] + dr) % n
            t2 = t[i2]
            d12 = D[t1][t2]
            for t3 in N[t2]:
                g1 = d12 - D[t2][t3]
                if g1 <= 0:
                    break
                r3 = ((pos[t3] - i2) * dr) % n
                if r3 < 2 or r3 == n - 1:
                    continue
                for choice in (0, 1):
                    r4 = r3 - 1 if choice == 0 else r3 + 1
                    if r4 == n - 1:
                        continue
                    t4 = t[(i2 + dr * r4) % n]
                    g1b = g1 + D[t3][t4]
                    D4 = D[t4]
                    for t5 in N[t4]:
                        g2 = g1b - D4[t5]
                        if g2 <= 0:
                            break
                        r5 = ((pos[t5] - i2) * dr) % n
                        if choice == 0:
                            nr5 = r4 - r5 if r5 <= r4 else r5
                            if nr5 < 2 or nr5 == n - 1:
                                continue
                            m = nr5 - 1
                            t6 = t[(i2 + dr * (r4 - m if m <= r4 else m)) % n]
                            gain = g2 + D[t5][t6] - D[t6][t1]
                            if gain > 0:
                                self._rev_path(t, pos, t2, t4, t1)
                                self._rev_path(t, pos, t4, t6, t1)
                                return gain, (t1, t2, t3, t4, t5, t6)
                            continue
                        if r5 >= r3:
                            continue
                        t6 = t[(i2 + dr * (r5 + 1)) % n]
                        gain = g2 + D[t5][t6] - D[t6][t1]
                        if gain > 0:
                            if dr == 1:
                                self._swap_blocks(t, pos, i2, r5 + 1, r3 - r5)
                            else:
                                self._swap_blocks(t, pos, pos[t3], r3 - r5, r5 + 1)
                            return gain, (t1, t2, t3, t4, t5, t6)
                        if r5 > 0:
                            t6 = t[(i2 + dr * (r5 - 1)) % n]
                            gain = g2 + D[t5][t6] - D[t6][t1]
                            if gain > 0:
                                self._rev_path(t, pos, t2, t6, t1)
                                self._rev_path(t, pos, t5, t3, t2)
                                return gain, (t1, t2, t3, t4, t5, t6)
        return 0, ()

    def _lk(self, t, pos, t1):
        """A Lin-Kernighan chain of up to ``lk`` 2-opt steps from ``t1``, made if it gains.

        For ``t2`` either neighbour of ``t1``: remove ``(t1, t2)``; at each step the open end
        ``last`` (``t2`` first) takes the near neighbour ``c`` (gain criterion ``g - d(last, c) >
        0``, ``c`` not next to ``last``) that maximizes ``g - d(last, c) + d(c, d)``, where ``d`` is
        the neighbour of ``c`` towards ``last``; the step removes ``(c, d)``, adds ``(last, c)``,
        and ``d`` is the new open end (closing edge ``(d, t1)``).  Breadth 1 (the breadth of the
        first two levels is :meth:`_or3`'s).  Each step reverses a prefix of the order relative to
        ``t1``, so the search keeps only the prefix lengths ``fl`` and maps indices through them;
        the tour is touched only to make the best improving level's steps."""
        D, n, N, depth = self.D, len(t), self.neigh2, self.lk
        for dr in (1, -1):
            i2 = (pos[t1] + dr) % n
            last = t[i2]
            g = D[t1][last]
            best, best_k, fl, chain = 0, 0, [], []
            while len(fl) < depth:
                bc = bd = bm = bval = None
                Dl = D[last]
                for c in N[last]:
                    g1 = g - Dl[c]
                    if g1 <= 0:
                        break
                    r = ((pos[c] - i2) * dr) % n
                    for m in fl:
                        if r <= m:
                            r = m - r
                    if r < 2 or r == n - 1:
                        continue
                    q1 = r - 1
                    for m in reversed(fl):
                        if q1 <= m:
                            q1 = m - q1
                    dc = t[(i2 + dr * q1) % n]
                    val = g1 + D[c][dc]
                    if bc is None or val > bval:
                        bc, bd, bm, bval = c, dc, r - 1, val
                if bc is None:
                    break
                fl.append(bm)
                chain.append((last, bc, bd))
                g = bval
                close = g - D[bd][t1]
                if close > best:
                    best, best_k = close, len(fl)
                last = bd
            if best > 0:
                touched = [t1]
                for a, c, d in chain[:best_k]:
                    self._rev_path(t, pos, a, d, t1)
                    touched += [a, c, d]
                return best, tuple(touched)
        return 0, ()

    # ------------------------------------------------------------------ drivers
    def improve(self, t: list, pos: list, dirty=None, use_or_opt: bool = True) -> int:
        """Run 2-opt (+ Or-opt) to a local optimum, in place.

        Parameters
        ----------
        t, pos : list of int, length n
            The tour and the position of each city (``t[pos[c]] == c``); both are updated.
        dirty : iterable of int, optional
            Cities to look at first (default all); others are looked at only once one of their
            edges changes.
        use_or_opt : bool

        Returns
        -------
        int
            The total gain (old length - new length), >= 0.
        """
        if len(t) < 5:
            return 0
        if dirty is None:  # a sub-cycle (one MTSP route) starts from its own cities
            dirty = range(self.n) if len(t) == self.n else list(t)
        queue = deque(dirty)
        inq = bytearray(self.n)
        for c in queue:
            inq[c] = 1
        total = 0
        two_opt, or_opt = self._two_opt, self._or_opt
        while queue:
            a = queue.popleft()
            inq[a] = 0
            gain, touched = two_opt(t, pos, a)
            if not gain and use_or_opt and self.max_segment:
                gain, touched = or_opt(t, pos, a)
            if not gain and self.or3:
                gain, touched = self._or3(t, pos, a)
            if not gain and self.lk:
                gain, touched = self._lk(t, pos, a)
            if gain:
                total += gain
                for c in touched:
                    if not inq[c]:
                        inq[c] = 1
                        queue.append(c)
        return total

    def segment_swap(self, t: list, pos: list, rng: np.random.Generator, max_len: int) -> tuple:
        """One double-bridge kick, local form: swap two adjacent segments ``A B C D -> A C B D``.

        Segment lengths are uniform in ``1 .. max_len`` (capped so both fit); returns the six
        cities whose edges changed and the change of the tour length.
        """
        n = len(t)
        cap = max(1, min(max_len, (n - 2) // 2))
        l1, l2 = (int(v) for v in rng.integers(1, cap + 1, size=2))
        return self.segment_swap_at(t, pos, int(rng.integers(n)), l1, l2)

    def segment_swap_at(self, t: list, pos: list, i: int, l1: int, l2: int) -> tuple:
        """The segment swap of :meth:`segment_swap` after position ``i``, lengths ``l1``, ``l2``."""
        n = len(t)
        first = (i + 1) % n
        x = t[(first + l1 + l2 - 1) % n]  # last city of C
        a, b1, b2, c1, d = (
            t[i],
            t[first],
            t[(first + l1 - 1) % n],
            t[(first + l1) % n],
            t[(first + l1 + l2) % n],
        )
        D = self.D
        delta = D[a][c1] + D[x][b1] + D[b2][d] - D[a][b1] - D[b2][c1] - D[x][d]
        self._move_segment(t, pos, first, l1, x, False)
        return (a, b1, b2, c1, x, d), delta

    def double_bridge_at(self, t: list, pos: list, i: int, l1: int, l2: int, l3: int) -> tuple:
        """The double bridge ``A X Y Z B -> A Z Y X B`` of three segments (lengths ``l1, l2,
        l3``) after position ``i``; the eight cities whose edges changed and the length change."""
        n = len(t)
        f = (i + 1) % n
        idx = [(f + q) % n for q in range(l1 + l2 + l3)]
        xs, ys, zs = (
            [t[p] for p in idx[:l1]],
            [t[p] for p in idx[l1 : l1 + l2]],
            [t[p] for p in idx[l1 + l2 :]],
        )
        a, b = t[i], t[(f + l1 + l2 + l3) % n]
        D = self.D
        delta = D[a][zs[0]] + D[zs[-1]][ys[0]] + D[ys[-1]][xs[0]] + D[xs[-1]][b]
        delta -= D[a][xs[0]] + D[xs[-1]][ys[0]] + D[ys[-1]][zs[0]] + D[zs[-1]][b]
        for p, v in zip(idx, zs + ys + xs):
            t[p] = v
            pos[v] = p
        return (a, xs[0], xs[-1], ys[0], ys[-1], zs[0], zs[-1], b), delta

    def near_bridge_at(self, t: list, pos: list, c1: int, h1: int, h2: int, h3: int) -> tuple:
        """The double bridge cut after ``c1`` and three cities reached from it by hops ``h1, h2,
        h3`` on the 2-opt neighbour lists (as :func:`planner.tours.kernels.near_bridge`); the
        eight cities whose edges changed and the length change."""
        n, N = len(t), self.neigh2
        c2 = N[c1][h1]
        c3 = N[c2][h2]
        c4 = N[c3][h3]
        p = sorted((pos[c1], pos[c2], pos[c3], pos[c4]))
        if p[0] == p[1] or p[1] == p[2] or p[2] == p[3]:
            cap = max(1, (n - 2) // 3)
            return self.double_bridge_at(t, pos, pos[c1], 1 + h1 % cap, 1 + h2 % cap, 1 + h3 % cap)
        lens = [p[1] - p[0], p[2] - p[1], p[3] - p[2], n - p[3] + p[0]]
        o = lens.index(max(lens))  # the longest segment stays, the three after it are reordered
        return self.double_bridge_at(
            t, pos, p[(o + 1) % 4], lens[(o + 1) % 4], lens[(o + 2) % 4], lens[(o + 3) % 4]
        )

    def kick(
        self, t: list, pos: list, rng: np.random.Generator, n_kicks: int, max_len: int
    ) -> tuple[list, float]:
        """``n_kicks`` segment swaps; returns the cities to re-examine and the length change."""
        dirty, total = [], 0
        for _ in range(n_kicks):
            touched, delta = self.segment_swap(t, pos, rng, max_len)
            dirty.extend(touched)
            total += delta
        return dirty, total

    def make_pos(self, t) -> list:
        pos = [0] * self.n
        for k, c in enumerate(t):
            pos[c] = k
        return pos

    def length(self, t) -> int:
        D = self.D
        return sum(D[t[k - 1]][t[k]] for k in range(self.n))
