"""The 2-opt + Or-opt local search of :mod:`.local_search` on numpy arrays, compiled by numba.

The same moves, in the same order, with the same first-improvement rule and the same queue of
dirty cities as :class:`~planner.tours.local_search.LocalSearch` (which works on Python lists):
given the same tour and the same kicks, both end in the same tour, bit for bit (tested).  numba is
an optional accelerator (the ``fast`` extra): without it these functions are plain Python on
arrays (correct, used by the tests, far too slow for work) and :func:`available` is False, so
:class:`FastLocalSearch` is not chosen by default.  The compiled code is cached on disk
(``cache=True``); :func:`warm_up` compiles or loads it and reports how long that took, so that
benchmarks can keep compile time out of their solve time.

Arrays: ``t`` (int64, the tour), ``pos`` (int64, the position of each city), ``D`` (int64
distances; unused when coordinates ``X`` are given), ``N2``/``NO`` (int64 neighbour lists for 2-opt / Or-opt), ``buf`` (int64
work space of length >= n), ``queue`` (int64, length >= 2 n + 8).
"""

from __future__ import annotations

import math
import time

import numpy as np

from planner.tours.local_search import neighbour_lists

try:  # optional accelerator: the ``fast`` extra
    from numba import njit as _njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - depends on the environment
    HAVE_NUMBA = False

__all__ = ["FastLocalSearch", "available", "warm_up", "HAVE_NUMBA"]


def _jit(fn):
    return _njit(cache=True, nogil=True)(fn) if HAVE_NUMBA else fn


def available() -> bool:
    """True when numba is importable (the compiled path can be used)."""
    return HAVE_NUMBA


@_jit
def _d(D, X, a, b):
    """The distance of ``a`` and ``b``: TSPLIB EUC_2D from the coordinates ``X`` when it has rows
    (``nint(sqrt(dx^2 + dy^2))`` as :func:`planner.tours.tsplib.distance_matrix` computes it; no
    cache miss on a large matrix), else ``D[a, b]``."""
    if X.shape[0]:
        dx = X[a, 0] - X[b, 0]
        dy = X[a, 1] - X[b, 1]
        return np.int64(math.floor(math.sqrt(dx * dx + dy * dy) + 0.5))
    return np.int64(D[a, b])


@_jit
def _put(t, pos, p, v, J, jn):
    """``t[p] = v`` (and ``pos[v] = p``), journaled in ``J`` (position, old, new) while it has room;
    ``jn = [entries, overflowed]``."""
    k = jn[0]
    if k < J.shape[0]:
        J[k, 0] = p
        J[k, 1] = t[p]
        J[k, 2] = v
        jn[0] = k + 1
    else:
        jn[1] = 1
    t[p] = v
    pos[v] = p


@_jit
def undo(t, pos, J, k):
    """Take back the first ``k`` journaled writes (last first)."""
    for r in range(k - 1, -1, -1):
        p = J[r, 0]
        v = J[r, 1]
        t[p] = v
        pos[v] = p


@_jit
def redo(t, pos, J, k):
    """Make the first ``k`` journaled writes again (first first)."""
    for r in range(k):
        p = J[r, 0]
        v = J[r, 2]
        t[p] = v
        pos[v] = p


@_jit
def reverse(t, pos, i, j, J, jn):
    """Reverse the cyclic stretch of positions ``i .. j`` (the shorter side of the tour)."""
    n = t.shape[0]
    length = (j - i) % n + 1
    if 2 * length > n:
        i, j, length = (j + 1) % n, (i - 1 + n) % n, n - length
    for _ in range(length // 2):
        ci = t[i]
        cj = t[j]
        _put(t, pos, i, cj, J, jn)
        _put(t, pos, j, ci, J, jn)
        i += 1
        if i == n:
            i = 0
        j -= 1
        if j < 0:
            j = n - 1


@_jit
def move_segment(t, pos, buf, i, length, x, rev, J, jn):
    """Move the segment at positions ``i .. i+length-1`` between ``x`` and ``succ x``."""
    n = t.shape[0]
    start = (i + length) % n
    k = (pos[x] - start) % n  # index of x in the rest of the tour
    q = 0
    if k + 1 <= n - length - k - 1:  # rewrite [rest up to x] + seg from i
        for r in range(k + 1):
            buf[q] = t[(start + r) % n]
            q += 1
        for r in range(length):
            buf[q] = t[(i + (length - 1 - r if rev else r)) % n]
            q += 1
        base = i
    else:  # rewrite seg + [rest after x] from succ x
        for r in range(length):
            buf[q] = t[(i + (length - 1 - r if rev else r)) % n]
            q += 1
        for r in range(k + 1, n - length):
            buf[q] = t[(start + r) % n]
            q += 1
        base = (start + k + 1) % n
    for r in range(q):
        p = base + r
        if p >= n:
            p -= n
        _put(t, pos, p, buf[r], J, jn)


@_jit
def two_opt(t, pos, D, X, N2, a, touched, J, jn):
    """The first improving 2-opt move at ``a`` (made); its gain, 0 if none."""
    n = t.shape[0]
    ia = pos[a]
    for step in (1, -1):
        b = t[(ia + step + n) % n]
        dab = _d(D, X, a, b)
        for q in range(N2.shape[1]):
            c = N2[a, q]
            g1 = dab - _d(D, X, a, c)
            if g1 <= 0:
                break
            ic = pos[c]
            d = t[(ic + step + n) % n]
            if c == b or d == a:
                continue
            gain = g1 + _d(D, X, c, d) - _d(D, X, b, d)
            if gain > 0:
                if step == 1:
                    reverse(t, pos, pos[b], ic, J, jn)
                else:
                    reverse(t, pos, ia, pos[d], J, jn)
                touched[0], touched[1], touched[2], touched[3] = a, b, c, d
                return gain
    return 0


@_jit
def _or_insert(t, pos, D, X, NO, buf, first, length, g0, u, w, rev, touched, J, jn):
    """Or-opt: insert the segment next to a near neighbour ``c`` of its end ``u``."""
    n = t.shape[0]
    for q in range(NO.shape[1]):
        c = NO[u, q]
        dcs = _d(D, X, u, c)
        if dcs >= g0:
            break
        ic = pos[c]
        if (ic - first) % n < length:
            continue
        y = t[ic + 1 if ic + 1 < n else 0]  # between c and succ c: (c, u), (w, y)
        if (pos[y] - first) % n >= length:
            gain = g0 + _d(D, X, c, y) - dcs - _d(D, X, w, y)
            if gain > 0:
                move_segment(t, pos, buf, first, length, c, rev, J, jn)
                touched[4], touched[5] = c, y
                return gain
        x = t[ic - 1 if ic > 0 else n - 1]  # between pred c and c: (x, w), (u, c)
        if (pos[x] - first) % n >= length:
            gain = g0 + _d(D, X, x, c) - dcs - _d(D, X, w, x)
            if gain > 0:
                move_segment(t, pos, buf, first, length, x, not rev, J, jn)
                touched[4], touched[5] = c, x
                return gain
    return 0


@_jit
def or_opt(t, pos, D, X, NO, max_segment, buf, a, touched, J, jn):
    """The first improving Or-opt move of a segment starting or ending at ``a`` (made)."""
    n = t.shape[0]
    ia = pos[a]
    for length in range(1, max_segment + 1):
        for side in range(1 if length == 1 else 2):
            first = ia if side == 0 else (ia - length + 1 + n) % n
            s1 = t[first]
            last = (first + length - 1) % n
            s2 = t[last]
            p = t[first - 1 if first > 0 else n - 1]
            nx = t[last + 1 if last + 1 < n else 0]
            g0 = _d(D, X, p, s1) + _d(D, X, s2, nx) - _d(D, X, p, nx)
            if g0 <= 0:
                continue
            touched[0], touched[1], touched[2], touched[3] = p, nx, s1, s2
            gain = _or_insert(t, pos, D, X, NO, buf, first, length, g0, s1, s2, False, touched, J, jn)
            if gain:
                return gain
            gain = _or_insert(t, pos, D, X, NO, buf, first, length, g0, s2, s1, True, touched, J, jn)
            if gain:
                return gain
    return 0


@_jit
def rev_path(t, pos, a, b, x, J, jn):
    """Reverse the tour path from ``a`` to ``b``, ``x`` being the tour neighbour of ``a`` outside it
    (so the direction of the path is known whichever way the array runs)."""
    n = t.shape[0]
    ia = pos[a]
    if t[ia - 1 if ia > 0 else n - 1] == x:
        reverse(t, pos, ia, pos[b], J, jn)
    else:
        reverse(t, pos, pos[b], ia, J, jn)


@_jit
def swap_blocks(t, pos, buf, i, l1, l2, J, jn):
    """``A B -> B A`` for the adjacent blocks at positions ``i .. i+l1-1`` and ``i+l1 .. i+l1+l2-1``,
    moving the shorter block (``move_segment`` then rewrites the cheaper side: O(n - longest))."""
    n = t.shape[0]
    if l1 <= l2:
        move_segment(t, pos, buf, i, l1, t[(i + l1 + l2 - 1) % n], False, J, jn)
    else:
        move_segment(t, pos, buf, (i + l1) % n, l2, t[(i - 1 + n) % n], False, J, jn)


@_jit
def _six(out, a, b, c, d, e, f):
    out[0], out[1], out[2], out[3], out[4], out[5] = a, b, c, d, e, f


@_jit
def or3(t, pos, D, X, N, buf, t1, touched, J, jn):
    """The first improving sequential 3-opt move from ``t1`` (a depth-3 Lin-Kernighan step; made);
    its gain, 0 if none.  See :meth:`planner.tours.local_search.LocalSearch._or3` (the same
    search on lists) for the cases."""
    n = t.shape[0]
    K = N.shape[1]
    for dr in (1, -1):
        i2 = (pos[t1] + dr + n) % n
        t2 = t[i2]
        d12 = _d(D, X, t1, t2)
        for q in range(K):
            t3 = N[t2, q]
            g1 = d12 - _d(D, X, t2, t3)
            if g1 <= 0:
                break
            r3 = ((pos[t3] - i2) * dr) % n
            if r3 < 2 or r3 == n - 1:
                continue
            for choice in range(2):
                r4 = r3 - 1 if choice == 0 else r3 + 1
                if r4 == n - 1:
                    continue
                t4 = t[(i2 + dr * r4) % n]
                g1b = g1 + _d(D, X, t3, t4)
                for q2 in range(K):
                    t5 = N[t4, q2]
                    g2 = g1b - _d(D, X, t4, t5)
                    if g2 <= 0:
                        break
                    r5 = ((pos[t5] - i2) * dr) % n
                    if choice == 0:  # 2-opt (t2 .. t4 reversed), then a second 2-opt from t4
                        nr5 = r4 - r5 if r5 <= r4 else r5
                        if nr5 < 2 or nr5 == n - 1:
                            continue
                        m = nr5 - 1
                        t6 = t[(i2 + dr * (r4 - m if m <= r4 else m)) % n]
                        gain = g2 + _d(D, X, t5, t6) - _d(D, X, t6, t1)
                        if gain > 0:
                            rev_path(t, pos, t2, t4, t1, J, jn)
                            rev_path(t, pos, t4, t6, t1, J, jn)
                            _six(touched, t1, t2, t3, t4, t5, t6)
                            return gain
                        continue
                    if r5 >= r3:  # t5 must lie on the cycle t2 .. t3 (and not be t3)
                        continue
                    t6 = t[(i2 + dr * (r5 + 1)) % n]  # t6 = next t5: the blocks exchanged as they are
                    gain = g2 + _d(D, X, t5, t6) - _d(D, X, t6, t1)
                    if gain > 0:
                        if dr == 1:
                            swap_blocks(t, pos, buf, i2, r5 + 1, r3 - r5, J, jn)
                        else:
                            swap_blocks(t, pos, buf, pos[t3], r3 - r5, r5 + 1, J, jn)
                        _six(touched, t1, t2, t3, t4, t5, t6)
                        return gain
                    if r5 > 0:  # t6 = prev t5: both blocks reversed in place
                        t6 = t[(i2 + dr * (r5 - 1)) % n]
                        gain = g2 + _d(D, X, t5, t6) - _d(D, X, t6, t1)
                        if gain > 0:
                            rev_path(t, pos, t2, t6, t1, J, jn)
                            rev_path(t, pos, t5, t3, t2, J, jn)
                            _six(touched, t1, t2, t3, t4, t5, t6)
                            return gain
    return 0


@_jit
def lk(t, pos, D, X, N, t1, depth, fl, chain, touched, J, jn):
    """A Lin-Kernighan chain of up to ``depth`` 2-opt steps from ``t1`` (breadth 1: each step takes
    the neighbour with the largest partial gain), searched without touching the tour and made only
    if closing it at some level gains; (gain, number of cities written to ``touched``).

    Relative to ``t1`` (``t2`` at 0, ``t1`` at n - 1) every step reverses a prefix ``0 .. m`` of the
    current order, so a city's current index is its index with the steps' flips applied (O(depth));
    ``fl`` and ``chain`` (int64, >= depth and >= 3 depth) are work space.  See
    :meth:`planner.tours.local_search.LocalSearch._lk`."""
    n = t.shape[0]
    K = N.shape[1]
    for dr in (1, -1):
        i2 = (pos[t1] + dr + n) % n
        last = t[i2]
        g = _d(D, X, t1, last)
        best = 0
        best_k = 0
        k = 0
        while k < depth:
            bc = -1
            bd = -1
            bm = 0
            bval = 0
            for q in range(K):
                c = N[last, q]
                g1 = g - _d(D, X, last, c)
                if g1 <= 0:
                    break
                r = ((pos[c] - i2) * dr) % n
                for j in range(k):
                    if r <= fl[j]:
                        r = fl[j] - r
                if r < 2 or r == n - 1:
                    continue
                q1 = r - 1
                for j in range(k - 1, -1, -1):
                    if q1 <= fl[j]:
                        q1 = fl[j] - q1
                dc = t[(i2 + dr * q1) % n]
                val = g1 + _d(D, X, c, dc)
                if bc < 0 or val > bval:
                    bc, bd, bm, bval = c, dc, r - 1, val
            if bc < 0:
                break
            fl[k] = bm
            chain[3 * k], chain[3 * k + 1], chain[3 * k + 2] = last, bc, bd
            g = bval
            k += 1
            close = g - _d(D, X, bd, t1)
            if close > best:
                best, best_k = close, k
            last = bd
        if best > 0:
            touched[0] = t1
            for j in range(best_k):
                rev_path(t, pos, chain[3 * j], chain[3 * j + 2], t1, J, jn)
                touched[1 + 3 * j], touched[2 + 3 * j], touched[3 + 3 * j] = (
                    chain[3 * j],
                    chain[3 * j + 1],
                    chain[3 * j + 2],
                )
            return best, 1 + 3 * best_k
    return 0, 0


@_jit
def improve(t, pos, D, X, N2, NO, max_segment, use_or, dirty, queue, inq, buf, J, jn):
    """2-opt (+ Or-opt) to a local optimum from the queue ``dirty``: :func:`improve_lk` without the
    3-opt move and the LK chains (the signature the route kernels call)."""
    return improve_lk(t, pos, D, X, N2, NO, max_segment, use_or, False, 0, dirty, queue, inq, buf, J, jn)


@_jit
def improve_lk(t, pos, D, X, N2, NO, max_segment, use_or, use_or3, lk_depth, dirty, queue, inq, buf, J, jn):
    """2-opt (+ Or-opt, + the 3-opt move :func:`or3` when ``use_or3``) to a local optimum from the
    queue ``dirty``, in place; the total gain.

    ``queue`` is a ring buffer (capacity >= len(dirty) + n + 1), ``inq`` a zeroed flag per city
    (left zeroed on return)."""
    n = t.shape[0]
    if n < 5:
        return 0
    cap = queue.shape[0]
    head = 0
    tail = 0
    for c in dirty:
        queue[tail] = c
        tail += 1
        inq[c] = 1
    size = tail
    touched = np.empty(8 + 3 * lk_depth, np.int64)
    fl = np.empty(lk_depth + 1, np.int64)
    chain = np.empty(3 * lk_depth + 3, np.int64)
    total = 0
    while size:
        a = queue[head]
        head += 1
        if head == cap:
            head = 0
        size -= 1
        inq[a] = 0
        gain = two_opt(t, pos, D, X, N2, a, touched, J, jn)
        k = 4
        if gain == 0 and use_or and max_segment:
            gain = or_opt(t, pos, D, X, NO, max_segment, buf, a, touched, J, jn)
            k = 6
        if gain == 0 and use_or3:
            gain = or3(t, pos, D, X, N2, buf, a, touched, J, jn)
            k = 6
        if gain == 0 and lk_depth:
            gain, k = lk(t, pos, D, X, N2, a, lk_depth, fl, chain, touched, J, jn)
        if gain:
            total += gain
            for r in range(k):
                c = touched[r]
                if not inq[c]:
                    inq[c] = 1
                    queue[tail] = c
                    tail += 1
                    if tail == cap:
                        tail = 0
                    size += 1
    return total


@_jit
def segment_swap(t, pos, D, X, buf, i, l1, l2, out, J, jn):
    """The local double bridge ``A B C D -> A C B D`` after position ``i``; the length change.

    ``out[:6]`` receives the six cities whose edges changed."""
    n = t.shape[0]
    first = (i + 1) % n
    x = t[(first + l1 + l2 - 1) % n]
    a = t[i]
    b1 = t[first]
    b2 = t[(first + l1 - 1) % n]
    c1 = t[(first + l1) % n]
    d = t[(first + l1 + l2) % n]
    delta = (
        _d(D, X, a, c1)
        + _d(D, X, x, b1)
        + _d(D, X, b2, d)
        - _d(D, X, a, b1)
        - _d(D, X, b2, c1)
        - _d(D, X, x, d)
    )
    move_segment(t, pos, buf, first, l1, x, False, J, jn)
    out[0], out[1], out[2], out[3], out[4], out[5] = a, b1, b2, c1, x, d
    return delta


@_jit
def double_bridge(t, pos, D, X, buf, i, l1, l2, l3, out, J, jn):
    """The double bridge ``A X Y Z B -> A Z Y X B`` of three segments after position ``i`` (lengths
    ``l1, l2, l3``); the length change.  ``out[:8]`` receives the cities whose edges changed."""
    n = t.shape[0]
    f = (i + 1) % n
    a = t[i]
    x1 = t[f]
    x2 = t[(f + l1 - 1) % n]
    y1 = t[(f + l1) % n]
    y2 = t[(f + l1 + l2 - 1) % n]
    z1 = t[(f + l1 + l2) % n]
    z2 = t[(f + l1 + l2 + l3 - 1) % n]
    b = t[(f + l1 + l2 + l3) % n]
    delta = _d(D, X, a, z1) + _d(D, X, z2, y1) + _d(D, X, y2, x1) + _d(D, X, x2, b)
    delta -= _d(D, X, a, x1) + _d(D, X, x2, y1) + _d(D, X, y2, z1) + _d(D, X, z2, b)
    q = 0
    for r in range(l3):
        buf[q] = t[(f + l1 + l2 + r) % n]
        q += 1
    for r in range(l2):
        buf[q] = t[(f + l1 + r) % n]
        q += 1
    for r in range(l1):
        buf[q] = t[(f + r) % n]
        q += 1
    for r in range(q):
        _put(t, pos, (f + r) % n, buf[r], J, jn)
    out[0], out[1], out[2], out[3], out[4], out[5], out[6], out[7] = a, x1, x2, y1, y2, z1, z2, b
    return delta


@_jit
def near_bridge(t, pos, D, X, N, buf, c1, h1, h2, h3, out, J, jn):
    """The double bridge cut after four cities near in space, wherever they are in the tour: ``c1``,
    ``c2 = N[c1, h1]``, ``c3 = N[c2, h2]``, ``c4 = N[c3, h3]`` (a random walk on the neighbour
    lists; Applegate, Cook, Rohe 2003).  The four cuts make segments ``W X Y Z`` (cyclic), which
    become ``W Z Y X``; the longest is left in place, so the cost is n minus its length.  If two of
    the cities coincide, the local double bridge after ``c1`` with segments ``1 + h % cap``
    (``cap = (n - 2) // 3``) instead.  The length change; ``out[:8]`` receives the cities whose edges changed."""
    n = t.shape[0]
    c2 = N[c1, h1]
    c3 = N[c2, h2]
    c4 = N[c3, h3]
    p = np.empty(4, np.int64)
    p[0], p[1], p[2], p[3] = pos[c1], pos[c2], pos[c3], pos[c4]
    p.sort()
    if p[0] == p[1] or p[1] == p[2] or p[2] == p[3]:
        cap = max(1, (n - 2) // 3)
        i, l1, l2, l3 = pos[c1], 1 + h1 % cap, 1 + h2 % cap, 1 + h3 % cap
    else:  # segment k = positions (p[k], p[k+1]], the last one wrapping round; the longest stays
        lens = np.empty(4, np.int64)
        lens[0], lens[1], lens[2], lens[3] = p[1] - p[0], p[2] - p[1], p[3] - p[2], n - p[3] + p[0]
        o = 0
        for k in range(1, 4):
            if lens[k] > lens[o]:
                o = k
        i, l1, l2, l3 = p[(o + 1) % 4], lens[(o + 1) % 4], lens[(o + 2) % 4], lens[(o + 3) % 4]
    return double_bridge(t, pos, D, X, buf, i, l1, l2, l3, out, J, jn)


@_jit
def kick_improve(t, pos, D, X, N2, NO, max_segment, use_or3, lk_depth, kicks, queue, inq, buf, J, jn):
    """Apply the kicks (rows ``i, l1, l2, l3``: a segment swap if ``l3 = 0``, a double bridge if
    ``l3 > 0``, else :func:`near_bridge` from city ``i`` with hops ``l1, l2, -1 - l3``), then
    improve from their cities.  Returns (length change of the kicks, gain)."""
    nk = kicks.shape[0]
    dirty = np.empty(8 * nk, np.int64)
    delta = 0
    nd = 0
    for r in range(nk):
        if kicks[r, 3] == 0:
            delta += segment_swap(t, pos, D, X, buf, kicks[r, 0], kicks[r, 1], kicks[r, 2], dirty[nd:], J, jn)
            nd += 6
        elif kicks[r, 3] > 0:
            delta += double_bridge(
                t, pos, D, X, buf, kicks[r, 0], kicks[r, 1], kicks[r, 2], kicks[r, 3], dirty[nd:], J, jn
            )
            nd += 8
        else:  # l3 = -1 - h3: the double bridge near in space
            delta += near_bridge(
                t,
                pos,
                D,
                X,
                N2,
                buf,
                kicks[r, 0],
                kicks[r, 1],
                kicks[r, 2],
                -1 - kicks[r, 3],
                dirty[nd:],
                J,
                jn,
            )
            nd += 8
    gain = improve_lk(
        t, pos, D, X, N2, NO, max_segment, True, use_or3, lk_depth, dirty[:nd], queue, inq, buf, J, jn
    )
    return delta, gain


@_jit
def _restore(t, pos, J, jn, bk_t, bk_p):
    """Back to the beetle ``bk`` after a candidate: undo its journal, or copy if it overflowed."""
    if jn[1]:
        t[:] = bk_t
        pos[:] = bk_p
    else:
        undo(t, pos, J, jn[0])


@_jit
def _apply(t, pos, J, jn, saved_t, saved_p):
    """Make a taken-back candidate again: redo its journal, or copy its saved arrays."""
    if jn[1]:
        t[:] = saved_t
        pos[:] = saved_p
    else:
        redo(t, pos, J, jn[0])


@_jit
def _candidate(t, pos, L, ctx, kicks, J, jn, gbest, out):
    """One antenna made in place (journaled in ``J``); its length and the best length seen (the
    candidate copied to ``out`` if it is a new best).  ``ctx`` = (D, X, N2, NO, max_segment,
    use_or3, lk_depth, queue, inq, buf)."""
    D, X, N2, NO, max_segment, use_or3, lk_depth, queue, inq, buf = ctx
    jn[0] = 0
    jn[1] = 0
    delta, gain = kick_improve(
        t, pos, D, X, N2, NO, max_segment, use_or3, lk_depth, kicks, queue, inq, buf, J, jn
    )
    v = L + delta - gain
    if v < gbest:
        gbest = v
        out[0, :] = t
        out[1, :] = pos
    return v, gbest


@_jit
def walk(t, pos, L, ctx, counts, kicks, scale, slack, max_evals, gbest, out, vals, JA, JB, work):
    """``len(scale)`` beetle iterations of :meth:`FastLocalSearch.walk` (see there), in place.

    The candidates are made in ``t`` itself and taken back through their journals (``JA``,
    ``JB``; a candidate whose journal overflows is taken back by a copy of the beetle), so that
    one candidate costs what its moves touch, not O(n).  ``ctx`` as for :func:`_candidate`;
    ``work``: int64, shape (5, n) (the beetle, candidate a if its journal overflowed, a
    buffer); ``out``: (2, n), the best candidate if below ``gbest``.  Returns (evaluations
    made, final length, last iteration that strictly improved or -1, best candidate length)."""
    bk_t, bk_p, sa_t, sa_p = work[0], work[1], work[2], work[3]
    bk_t[:] = t
    bk_p[:] = pos
    jA = np.zeros(2, np.int64)
    jB = np.zeros(2, np.int64)
    ne = k0 = 0
    last = -1
    for r in range(scale.shape[0]):
        if ne >= max_evals:
            break
        k1 = k0 + counts[2 * r]
        v, gbest = _candidate(t, pos, L, ctx, kicks[k0:k1], JA, jA, gbest, out)
        k0 = k1
        vals[ne] = v
        ne += 1
        if jA[1]:
            sa_t[:] = t
            sa_p[:] = pos
        _restore(t, pos, JA, jA, bk_t, bk_p)
        take_b = False
        if ne < max_evals:
            k1 = k0 + counts[2 * r + 1]
            vb, gbest = _candidate(t, pos, L, ctx, kicks[k0:k1], JB, jB, gbest, out)
            k0 = k1
            vals[ne] = vb
            ne += 1
            take_b = vb < v  # the better antenna, the first on ties
            if take_b:
                v = vb
            else:
                _restore(t, pos, JB, jB, bk_t, bk_p)
        accept = v < L or v <= L * scale[r] or v <= gbest + slack
        if take_b and accept:
            _apply(bk_t, bk_p, JB, jB, t, pos)
        elif take_b:
            _restore(t, pos, JB, jB, bk_t, bk_p)
        elif accept:
            _apply(t, pos, JA, jA, sa_t, sa_p)
            _apply(bk_t, bk_p, JA, jA, sa_t, sa_p)
        if accept:
            if v < L:
                last = r
            L = v
    return ne, L, last, gbest


@_jit
def tour_length(t, D, X):
    n = t.shape[0]
    s = 0
    for k in range(n):
        s += _d(D, X, t[k - 1 if k else n - 1], t[k])
    return s


class FastLocalSearch:
    """:class:`~planner.tours.local_search.LocalSearch` on arrays through the kernels above.

    Tours are int64 arrays ``t`` with their position arrays ``pos``; the method names and
    meanings are those of ``LocalSearch`` (``kick`` draws its random numbers exactly as
    ``LocalSearch.kick`` does, so both consume a Generator identically)."""

    def __init__(
        self,
        D: np.ndarray,
        k_2opt: int = 8,
        k_or: int = 6,
        max_segment: int = 3,
        coords: np.ndarray | None = None,
        or3: bool = False,
        lk: int = 0,
    ):
        D = np.asarray(D)
        #: also the sequential 3-opt move (:func:`or3`, over the 2-opt neighbour lists)
        self.or3 = bool(or3)
        #: and Lin-Kernighan chains of up to ``lk`` steps (:func:`lk`; 0: none)
        self.lk = max(0, int(lk))
        #: EUC_2D coordinates: distances computed in the kernels instead of read from ``D``
        self.X = np.zeros((0, 2)) if coords is None else np.ascontiguousarray(coords, dtype=float)
        self.n = n = len(D)
        self.D = np.ascontiguousarray(D, dtype=np.int64)  # one dtype: one compilation
        k = max(k_2opt, k_or)
        nb = neighbour_lists(D, k).astype(np.int64)
        self.neigh2 = np.ascontiguousarray(nb[:, :k_2opt])
        self.neigh_or = np.ascontiguousarray(nb[:, :k_or])
        self.max_segment = max(0, min(max_segment, n - 4))
        self._queue = np.zeros(8 * n + 64, np.int64)
        self._inq = np.zeros(n, np.uint8)
        self._buf = np.zeros(n, np.int64)
        self._J0, self._j0 = np.zeros((0, 3), np.int64), np.zeros(2, np.int64)  # no journal
        self._JA, self._JB = np.zeros((16 * n + 256, 3), np.int64), np.zeros((16 * n + 256, 3), np.int64)
        self._work = np.zeros((5, n), np.int64)

    def make_pos(self, t) -> np.ndarray:
        pos = np.zeros(self.n, np.int64)
        pos[np.asarray(t)] = np.arange(len(t))
        return pos

    def as_tour(self, t) -> np.ndarray:
        return np.array(t, dtype=np.int64)

    def improve(self, t, pos, dirty=None, use_or_opt: bool = True) -> int:
        dirty = np.arange(self.n, dtype=np.int64) if dirty is None else np.asarray(dirty, np.int64)
        if len(self._queue) < len(dirty) + self.n + 1:
            self._queue = np.zeros(len(dirty) + self.n + 64, np.int64)
        args = (self.D, self.X, self.neigh2, self.neigh_or, self.max_segment, use_or_opt, self.or3, self.lk)
        return int(improve_lk(t, pos, *args, dirty, self._queue, self._inq, self._buf, self._J0, self._j0))

    def draw_kicks(self, rng: np.random.Generator, n_kicks: int, max_len: int) -> np.ndarray:
        """Rows ``(i, l1, l2)``, drawn in ``LocalSearch.segment_swap``'s order."""
        n = self.n
        cap = max(1, min(max_len, (n - 2) // 2))
        kicks = np.zeros((n_kicks, 4), np.int64)
        for r in range(n_kicks):
            l1, l2 = (int(v) for v in rng.integers(1, cap + 1, size=2))
            kicks[r, :3] = (int(rng.integers(n)), l1, l2)
        return kicks

    def kick_improve(self, t, pos, rng: np.random.Generator, n_kicks: int, max_len: int) -> int:
        """Kicks then local search in one compiled call; the length change."""
        kicks = self.draw_kicks(rng, n_kicks, max_len)
        need = 8 * n_kicks + self.n + 1
        if len(self._queue) < need:
            self._queue = np.zeros(need + 64, np.int64)
        delta, gain = kick_improve(
            t, pos, self.D, self.X, self.neigh2, self.neigh_or, self.max_segment, self.or3, self.lk, kicks, self._queue, self._inq,
            self._buf, self._J0, self._j0,
        )  # fmt: skip
        return int(delta - gain)

    def reverse(self, t, pos, i: int, j: int) -> None:
        reverse(t, pos, i, j, self._J0, self._j0)

    def walk(self, s, counts, kicks, scale, slack: float, max_evals: int, gbest: float):
        """Beetle iterations from ``s = (t, pos, length)``: see :meth:`TourSpace.walk`."""
        t, pos = s[0].copy(), s[1].copy()
        need = 8 * int(counts.max(initial=1)) + self.n + 1
        if len(self._queue) < need:
            self._queue = np.zeros(need + 64, np.int64)
        out = np.empty((2, self.n), np.int64)
        vals = np.empty(2 * len(scale), np.int64)
        ctx = (
            self.D,
            self.X,
            self.neigh2,
            self.neigh_or,
            self.max_segment,
            self.or3,
            self.lk,
            self._queue,
            self._inq,
            self._work[4],
        )
        ne, L, last, best = walk(
            t, pos, int(s[2]), ctx, counts, kicks, scale, float(slack), max_evals, float(gbest), out, vals,
            self._JA, self._JB, self._work,
        )  # fmt: skip
        found = (out[0], out[1], int(best)) if best < gbest else None
        return (t, pos, int(L)), vals[:ne].tolist(), int(last), found

    def length(self, t) -> int:
        return int(tour_length(t, self.D, self.X))


def warm_up() -> float:
    """Compile (or load from the disk cache) every kernel on a small instance; seconds taken."""
    t0 = time.perf_counter()
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 100, (12, 2))
    D = np.rint(np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1))).astype(np.int64)
    for coords, or3 in ((None, False), (xy, True)):
        ls = FastLocalSearch(D, coords=coords, or3=or3, lk=6 * or3)
        t = np.arange(12, dtype=np.int64)
        pos = ls.make_pos(t)
        ls.improve(t, pos)
        ls.kick_improve(t, pos, rng, 2, 3)
        ls.reverse(t, pos, 1, 4)
        kicks = np.array([[0, 1, 2, 0], [0, 1, 2, 3]] * 2)
        ls.walk((t, pos, ls.length(t)), np.ones(4, np.int64), kicks, np.ones(2), 0.0, 4, 1e18)
    return time.perf_counter() - t0
