"""The sequential 3-opt move (``or3``) and the double bridge near in space (``kick="near"``).

With complete neighbour lists a tour that 2-opt + Or-opt + or3 leave alone has no improving 3-opt
move of any of the seven reconnection types (brute force); without or3 some remain, so the check
can fail.  The list search and the array kernels make the same moves (run with and without numba).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.tours.ibso_tsp import TourSpace
from planner.tours.kernels import FastLocalSearch
from planner.tours.local_search import LocalSearch
from planner.tours.tsplib import distance_matrix


def _instance(n, seed):
    rng = np.random.default_rng(seed)
    return distance_matrix(rng.uniform(0, 1000, (n, 2)).round(), "EUC_2D"), rng


def _length(D, t):
    t = np.asarray(t)
    return int(D[t, np.roll(t, -1)].sum())


def _improving_3opt_left(D, t) -> bool:
    """Is any tour of the seven 3-opt reconnections of ``t`` (cuts after i < j < k) shorter?"""
    t, n = np.asarray(t), len(t)
    base = _length(D, t)
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                A, B, C, R = t[: i + 1], t[i + 1 : j + 1], t[j + 1 : k + 1], t[k + 1 :]
                for b in (B, B[::-1]):
                    for c in (C, C[::-1]):
                        if _length(D, np.r_[A, c, b, R]) < base:
                            return True
                        if (b is not B or c is not C) and _length(D, np.r_[A, b, c, R]) < base:
                            return True
    return False


def _local_optima(n, seed, or3, lk=0):
    D, rng = _instance(n, seed)
    start = rng.permutation(n)
    lists = LocalSearch(D, k_2opt=n - 1, k_or=n - 1, or3=or3, lk=lk)
    t = start.tolist()
    pos = lists.make_pos(t)
    gain = lists.improve(t, pos)
    assert _length(D, start) - gain == _length(D, t) and sorted(t) == list(range(n))
    arrays = FastLocalSearch(D, k_2opt=n - 1, k_or=n - 1, or3=or3, lk=lk)
    ta = start.astype(np.int64)
    assert arrays.improve(ta, arrays.make_pos(ta)) == gain and ta.tolist() == t
    return D, t


@settings(max_examples=15, deadline=None)
@given(st.integers(8, 12), st.integers(0, 2**31 - 1))
def test_or3_leaves_no_improving_3opt_move(n, seed):
    D, t = _local_optima(n, seed, or3=True)
    assert not _improving_3opt_left(D, t)


@settings(max_examples=15, deadline=None)
@given(st.integers(8, 60), st.integers(0, 2**31 - 1), st.integers(1, 8))
def test_lk_chains_report_their_gain_and_lists_equal_arrays(n, seed, lk):
    D, t = _local_optima(n, seed, or3=False, lk=lk)  # asserts gain == length change, lists == arrays
    ls = LocalSearch(D, or3=False, lk=lk)
    assert ls.improve(t, ls.make_pos(t)) == 0  # a local optimum of its own moves


def test_without_or3_improving_3opt_moves_remain():
    assert any(_improving_3opt_left(*_local_optima(10, seed, or3=False)) for seed in range(40))


@pytest.mark.parametrize("kick", ["near", "bridge"])
def test_kicked_walks_report_their_tour_lengths(kick):
    D, rng = _instance(60, 4)
    space = TourSpace(D, accel="python", kick=kick, or3=True)
    space.ls, space.fast = FastLocalSearch(D, or3=True), True
    s = space.initial(rng, 0)
    for _ in range(5):
        s, vals, _, found = space.walk(s, rng, np.full(8, 2), np.ones(4), 6.0, 8, s[2])
        assert s[2] == _length(D, s[0]) and sorted(s[0].tolist()) == list(range(60))
        if found is not None:
            assert found[2] == min(vals) == _length(D, found[0])


def test_a_near_bridge_cuts_four_tour_edges_after_cities_near_its_city():
    D, rng = _instance(200, 8)
    ls = LocalSearch(D, or3=True)
    t = rng.permutation(200).tolist()
    pos = ls.make_pos(t)
    N = ls.neigh2
    c1 = next(c for c in range(200) if len({c, N[c][1], N[N[c][1]][3], N[N[N[c][1]][3]][5]}) == 4)
    near = {c1, N[c1][1], N[N[c1][1]][3], N[N[N[c1][1]][3]][5]}
    edges = {frozenset((t[k - 1], t[k])) for k in range(200)}
    touched, delta = ls.near_bridge_at(t, pos, c1, 1, 3, 5)
    new = {frozenset((t[k - 1], t[k])) for k in range(200)}
    assert sorted(t) == list(range(200)) and all(t[pos[c]] == c for c in range(200))
    assert len(edges - new) == 4 and delta == _length(D, t) - sum(D[a, b] for a, b in map(tuple, edges))
    assert near <= set(touched)  # each cut is after one of the four cities
