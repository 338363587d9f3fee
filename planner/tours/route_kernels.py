"""The route-set moves of :mod:`.routes` on numpy arrays, compiled by numba.

:class:`~planner.tours.routes.RouteSearch` prices its inter-route moves in O(1) from prefix path
lengths, but in Python each priced move costs a few hundred nanoseconds of interpreter work, and
on pcb442 (m = 3, min-max) about 70 % of the run went into :meth:`RouteSearch.scan` and 20 % into
the intra-route 2-opt/Or-opt of the changed routes.  This module holds the same two pieces as
compiled kernels:

* :func:`scan` - the best exchange putting a city ``u`` next to one of its neighbours ``v`` in
  another route: the same moves (relocate, Or-opt segment relocation, swap, cross-exchange,
  2-opt*), generated and picked in the same order, with the same keys and the same tie rule, so
  it returns exactly what the Python scan returns (tested);
* :func:`route_lists` - the neighbour lists of one route's cycle (the route's cities and the
  depot), the nearest of each city's long list that are in the route, for the compiled 2-opt +
  Or-opt of :func:`planner.tours.kernels.improve` on that cycle.  Lists shorter than ``k`` are
  padded with their last entry (a repeated candidate is tried again with the same result, so it
  moves nothing), an empty 2-opt list with the city of the cycle farthest away (whose gain test
  stops the scan at once), an empty Or-opt list with the city itself (inside its own segment,
  skipped): the padded lists make the moves of the unpadded ones.

State arrays (int64): ``RT (m, n)`` the routes (row ``R``'s first ``cnt[R]`` entries),
``PREF (m, n + 1)`` prefix path lengths from the depot (``PREF[R, q + 1]``: depot -> ``RT[R, q]``),
``lens (m,)``, ``owner``/``idx (n,)`` each city's route and index (-1 for the depot).
"""

from __future__ import annotations

import numpy as np

from planner.tours.kernels import HAVE_NUMBA, _jit, improve

__all__ = [
    "scan",
    "refresh",
    "route_lists",
    "next_longest_move",
    "next_minsum_move",
    "push",
    "reoptimize",
    "BIG",
    "HAVE_NUMBA",
]

#: stands for "no bound" (Python's ``float("inf")``) in the int64 kernels
BIG = np.int64(2**62)


@_jit
def refresh(RT, cnt, PREF, lens, owner, idx, D, R, dep):
    """Owner/index entries, prefix lengths and length of route ``R`` from ``RT[R, :cnt[R]]``."""
    k = cnt[R]
    if k == 0:
        PREF[R, 0] = 0
        lens[R] = 0
        return
    prev = dep
    acc = 0
    PREF[R, 0] = 0
    for q in range(k):
        c = RT[R, q]
        owner[c] = R
        idx[c] = q
        acc += D[prev, c]
        PREF[R, q + 1] = acc
        prev = c
    lens[R] = acc + D[prev, dep]


@_jit
def _take(best, nR, nS, LS, S, i1, i2, j1, j2, ra, rb, prune, minmax, cap, K):
    """``RouteSearch._pick`` for one move: keep it if its key is below ``best[0]``."""
    if nR >= prune:
        return
    if minmax:
        key = (nR if nR > nS else nS) * K + nR + nS - LS
    else:
        if nS >= cap:
            return
        key = nR + nS - LS
    if key < best[0]:
        best[0] = key
        best[1] = S
        best[2] = i1
        best[3] = i2
        best[4] = j1
        best[5] = j2
        best[6] = ra
        best[7] = rb
        best[8] = 1


@_jit
def scan(u, prune, bound, minmax, cap, RT, cnt, PREF, lens, owner, idx, D, NB, nbc, L, K, dep, best):
    """:meth:`RouteSearch.scan` without ``record``: the best move is left in ``best``
    (``key, S, i1, i2, j1, j2, revA, revB, found``); ``bound`` is the key to beat."""
    best[0] = bound
    best[8] = 0
    R = owner[u]
    i = idx[u]
    nr = cnt[R]
    LR = lens[R]
    p = RT[R, i - 1] if i else dep
    nx = RT[R, i + 1] if i + 1 < nr else dep
    head_u = PREF[R, i + 1]
    tail_nx = LR - head_u - D[u, nx]
    # segments with u at one end: (a, b, far, inA, cut, far_is_first)
    segs = np.empty((2 * L, 6), np.int64)
    ns_ = 0
    if nr > 1:
        for ln in range(1, min(L, nr - 1) + 1):
            for side in range(2 if ln > 1 else 1):
                if side == 0:
                    a = i
                    far_idx = i + ln - 1
                else:
                    a = i - ln + 1
                    far_idx = a
                b = a + ln
                if a < 0 or b > nr:
                    continue
                left = RT[R, a - 1] if a else dep
                right = RT[R, b] if b < nr else dep
                inA = PREF[R, b] - PREF[R, a + 1]
                cut = LR - D[left, RT[R, a]] - inA - D[RT[R, b - 1], right] + D[left, right]
                segs[ns_, 0] = a
                segs[ns_, 1] = b
                segs[ns_, 2] = RT[R, far_idx]
                segs[ns_, 3] = inA
                segs[ns_, 4] = cut
                segs[ns_, 5] = 1 if far_idx == a else 0
                ns_ += 1
    # cross-exchange pieces A = r[i+1 : b]: (b, a0, a1, inA, right, base)
    cross = np.empty((L, 6), np.int64)
    nc = 0
    for b in range(i + 2, min(i + 1 + L, nr) + 1):
        right = RT[R, b] if b < nr else dep
        a0 = RT[R, i + 1]
        a1 = RT[R, b - 1]
        inA = PREF[R, b] - PREF[R, i + 2]
        cross[nc, 0] = b
        cross[nc, 1] = a0
        cross[nc, 2] = a1
        cross[nc, 3] = inA
        cross[nc, 4] = right
        cross[nc, 5] = LR - D[u, a0] - inA - D[a1, right]
        nc += 1
    for q in range(nbc[u]):
        v = NB[u, q]
        S = owner[v]
        if S == R or S < 0:
            continue
        ns = cnt[S]
        LS = lens[S]
        j = idx[v]
        sp = RT[S, j - 1] if j else dep
        sn = RT[S, j + 1] if j + 1 < ns else dep
        head_v = PREF[S, j + 1]
        tail_sn = LS - head_v - D[v, sn]
        # relocations: a segment with u at one end next to v (after, then before it)
        dvu = D[v, u]
        for z in range(ns_):
            nR = segs[z, 4]
            if nR >= prune:
                continue
            a, b, far, inA, ffirst = segs[z, 0], segs[z, 1], segs[z, 2], segs[z, 3], segs[z, 5]
            _take(best, nR, LS - D[v, sn] + dvu + inA + D[far, sn], LS, S, a, b, j + 1, j + 1, ffirst, 0,
                  prune, minmax, cap, K)  # fmt: skip
            _take(best, nR, LS - D[sp, v] + D[far, sp] + inA + dvu, LS, S, a, b, j, j, 1 - ffirst, 0,
                  prune, minmax, cap, K)  # fmt: skip
        # cross-exchanges
        duv = D[u, v]
        for z in range(nc):
            b, a0, a1, inA = cross[z, 0], cross[z, 1], cross[z, 2], cross[z, 3]
            right, base = cross[z, 4], cross[z, 5]
            for l2 in range(1, L + 1):
                if j + l2 <= ns:
                    e = RT[S, j + l2 - 1]
                    inB = PREF[S, j + l2] - head_v
                    nR = base + duv + inB + D[e, right]
                    if nR < prune:
                        after = RT[S, j + l2] if j + l2 < ns else dep
                        f = D[a0, sp] + D[a1, after]
                        g = D[a1, sp] + D[a0, after]
                        nS = LS - D[sp, v] - inB - D[e, after] + inA + (g if g < f else f)
                        rev = 1 if g < f else 0
                        _take(best, nR, nS, LS, S, i + 1, b, j, j + l2, rev, 0, prune, minmax, cap, K)
                if l2 > 1 and j - l2 + 1 >= 0:
                    e = RT[S, j - l2 + 1]
                    inB = head_v - PREF[S, j - l2 + 2]
                    nR = base + duv + inB + D[e, right]
                    if nR < prune:
                        before = RT[S, j - l2] if j - l2 >= 0 else dep
                        f = D[a0, before] + D[a1, sn]
                        g = D[a1, before] + D[a0, sn]
                        nS = LS - D[before, e] - inB - D[v, sn] + inA + (g if g < f else f)
                        _take(best, nR, nS, LS, S, i + 1, b, j - l2 + 1, j + 1, 1 if g < f else 0, 1,
                              prune, minmax, cap, K)  # fmt: skip
        # swap, then 2-opt* (tails, heads, both orientations)
        nR = LR - D[u, p] - D[u, nx] + D[v, p] + D[v, nx]
        if nR < prune:
            _take(best, nR, LS - D[v, sp] - D[v, sn] + D[u, sp] + D[u, sn], LS, S, i, i + 1, j, j + 1, 0, 0,
                  prune, minmax, cap, K)  # fmt: skip
        if j or i + 1 < nr:
            _take(best, head_u + duv + LS - head_v, PREF[S, j] + D[sp, nx] + tail_nx, LS, S, i + 1, nr, j, ns,
                  0, 0, prune, minmax, cap, K)  # fmt: skip
        if i + 1 < nr or j + 1 < ns:
            _take(best, head_u + duv + head_v, tail_nx + D[nx, sn] + tail_sn, LS, S, i + 1, nr, 0, j + 1, 1, 1,
                  prune, minmax, cap, K)  # fmt: skip
        if i or j + 1 < ns:
            _take(best, head_v + duv + LR - head_u, PREF[R, i] + D[p, sn] + tail_sn, LS, S, 0, i, 0, j + 1, 0, 0,
                  prune, minmax, cap, K)  # fmt: skip
        if i or j:
            _take(best, LS - head_v + duv + LR - head_u, PREF[S, j] + D[sp, p] + PREF[R, i], LS, S, 0, i, j, ns,
                  1, 1, prune, minmax, cap, K)  # fmt: skip


@_jit
def route_lists(cyc, owner, R, dep, LONG, D, dep_list, k2, ko, N2, NO):
    """Rows of ``N2``/``NO`` for the cities of the cycle ``cyc`` (depot first): see the module
    docstring for the padding."""
    n_c = cyc.shape[0]
    for z in range(n_c):
        c = cyc[z]
        for which in range(2):
            k = k2 if which == 0 else ko
            out = N2 if which == 0 else NO
            got = 0
            if c == dep:
                for q in range(min(k, dep_list.shape[0])):
                    out[c, got] = dep_list[q]
                    got += 1
            else:
                for q in range(LONG.shape[1]):
                    if got == k:
                        break
                    x = LONG[c, q]
                    if x == dep or owner[x] == R:
                        out[c, got] = x
                        got += 1
            if got == 0:
                if which == 1:
                    pad = c
                else:
                    pad = c
                    far = -1
                    for y in range(n_c):
                        d = D[c, cyc[y]]
                        if d > far:
                            far = d
                            pad = cyc[y]
                for q in range(k):
                    out[c, q] = pad
            else:
                for q in range(got, k):
                    out[c, q] = out[c, got - 1]


@_jit
def next_longest_move(R, st, QB, RT, cnt, PREF, lens, owner, idx, D, NB, nbc, L, K, dep, best):
    """The min-max phase's scan of the longest route ``R`` (``RouteSearch._lower_longest``):
    from index ``st[0]`` circularly, ``st[1]`` quiet cities so far, skipping cities whose
    don't-look bit ``QB`` holds ``R``; stops at the first city with an improving move (left in
    ``best``, True) or after a whole quiet turn (False)."""
    while st[1] < cnt[R]:
        u = RT[R, st[0] % cnt[R]]
        if QB[u] == R:
            st[0] += 1
            st[1] += 1
            continue
        scan(u, lens[R], lens[R] * K, True, BIG, RT, cnt, PREF, lens, owner, idx, D, NB, nbc, L, K, dep, best)
        if best[8] == 0:
            QB[u] = R
            st[0] += 1
            st[1] += 1
            continue
        return True
    return False


@_jit
def next_minsum_move(Q, qs, inq, cap, RT, cnt, PREF, lens, owner, idx, D, NB, nbc, L, K, dep, best):
    """``RouteSearch._minsum``'s queue (a ring ``Q`` with ``qs = [head, tail, size]``, flags
    ``inq``) popped until a city with a move keeping both routes below ``cap``: its city, or -1
    when the queue ran dry."""
    n_q = Q.shape[0]
    while qs[2]:
        u = Q[qs[0]]
        qs[0] = qs[0] + 1 if qs[0] + 1 < n_q else 0
        qs[2] -= 1
        inq[u] = 0
        R = owner[u]
        if cap < BIG and lens[R] >= cap:
            continue
        scan(u, cap, lens[R], False, cap, RT, cnt, PREF, lens, owner, idx, D, NB, nbc, L, K, dep, best)
        if best[8]:
            return u
    return -1


@_jit
def push(Q, qs, inq, cities, dep):
    """Append the ``cities`` not in the ring (nor the depot) to it, in order."""
    n_q = Q.shape[0]
    for c in cities:
        if c != dep and not inq[c]:
            inq[c] = 1
            Q[qs[1]] = c
            qs[1] = qs[1] + 1 if qs[1] + 1 < n_q else 0
            qs[2] += 1


@_jit
def reoptimize(
    R, RT, cnt, PREF, lens, owner, idx, D, LONG, k2, ko, max_seg, N2, NO, dirty, all_dirty, dep, ws
):
    """``RouteSearch.reoptimize`` of a route of more than 3 cities in one call: the cycle (depot
    first), its neighbour lists (:func:`route_lists`), the 2-opt + Or-opt of
    :func:`planner.tours.kernels.improve` from the ``dirty`` cities of this route (all of them
    when ``all_dirty``), the route written back from the depot on and refreshed; the gain.
    ``ws = (POS, queue, inq, buf, X0, J0, j0)`` is work space."""
    POS, queue, inq, buf, X0, J0, j0 = ws
    k = cnt[R]
    cyc = np.empty(k + 1, np.int64)
    cyc[0] = dep
    for q in range(k):
        cyc[q + 1] = RT[R, q]
    for q in range(k + 1):
        POS[cyc[q]] = q
    dd = np.empty(k, np.int64)
    for q in range(k):
        dd[q] = D[dep, cyc[q + 1]]
    order = np.argsort(dd, kind="mergesort")
    kd = min(k, max(k2, ko))
    dep_list = np.empty(kd, np.int64)
    for q in range(kd):
        dep_list[q] = cyc[order[q] + 1]
    route_lists(cyc, owner, R, dep, LONG, D, dep_list, k2, ko, N2, NO)
    if all_dirty:
        d = cyc
    else:
        d = np.empty(dirty.shape[0], np.int64)
        nd = 0
        for c in dirty:
            if c == dep or owner[c] == R:
                d[nd] = c
                nd += 1
        d = d[:nd]
    ms = max(0, min(max_seg, k + 1 - 4))
    gain = improve(cyc, POS, D, X0, N2, NO, ms, True, d, queue, inq, buf, J0, j0)
    if gain:
        z = POS[dep]
        for q in range(k):
            RT[R, q] = cyc[(z + 1 + q) % (k + 1)]
        refresh(RT, cnt, PREF, lens, owner, idx, D, R, dep)
    return gain
