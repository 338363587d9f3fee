"""Route-set local search: O(1) move prices equal recomputation; local optima; brute force."""
from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.tours.routes import RouteSearch
from planner.tours.solve import solve
from planner.tours.tsplib import Instance, distance_matrix
from planner.tours.validate import route_lengths, validate_routes


def _instance(n, m, seed):
    rng = np.random.default_rng(seed)
    D = distance_matrix(rng.uniform(0, 1000, (n, 2)), "EUC_2D")
    cities = rng.permutation(np.arange(1, n)).tolist()
    cuts = sorted(rng.choice(np.arange(1, n - 1), m - 1, replace=False).tolist())
    return D, [cities[a:b] for a, b in zip([0] + cuts, cuts + [n - 1])]


def _exchanged(routes, R, mv):
    S, i1, i2, j1, j2, revA, revB = mv
    r, s = routes[R], routes[S]
    A, B = r[i1:i2], s[j1:j2]
    return r[:i1] + (B[::-1] if revB else B) + r[i2:], s[:j1] + (A[::-1] if revA else A) + s[j2:]


@settings(max_examples=40, deadline=None)
@given(st.integers(5, 40), st.integers(2, 6), st.integers(0, 2**31 - 1),
       st.sampled_from(["minmax", "minsum"]))
def test_incremental_move_lengths_equal_full_recomputation(n, m, seed, objective):
    m = min(m, n - 2)
    D, routes = _instance(n, m, seed)
    rs = RouteSearch(D, 0, objective, max_segment=3)
    rs._start(routes)
    priced = 0
    for u in range(1, n):
        record: list = []
        rs.scan(u, float("inf"), record)
        R = rs.owner[u]
        for mv, nR, nS in record:
            new_r, new_s = _exchanged(rs.routes, R, mv)
            assert new_r and new_s  # no move empties a route
            full = route_lengths(D, [new_r, new_s]).tolist()
            assert [nR, nS] == full
            assert list(rs.exchange_lengths(R, *mv[1:3], mv[0], *mv[3:])) == full
            priced += 1
    assert priced > 0
    fast = RouteSearch(D, 0, objective, max_segment=3, fast=True)  # its prefixes live in arrays
    fast._start(routes)
    for u in range(1, n):
        record = []
        fast.scan(u, float("inf"), record)
        for mv, nR, nS in record:
            assert list(fast.exchange_lengths(fast.owner[u], *mv[1:3], mv[0], *mv[3:])) == [nR, nS]


@settings(max_examples=30, deadline=None)
@given(st.integers(5, 40), st.integers(2, 6), st.integers(0, 2**31 - 1))
def test_compiled_scan_picks_the_python_scans_move(n, m, seed):
    # route_kernels.scan (numba, or plain Python without it) against RouteSearch's Python scan:
    # the same best move and key for every city, both objectives, with and without bounds
    m = min(m, n - 2)
    D, routes = _instance(n, m, seed)
    py, nb = RouteSearch(D, 0, "minmax"), RouteSearch(D, 0, "minmax", fast=True)
    py._start(routes)
    nb._start(routes)
    found = 0
    for u in range(1, n):
        R = py.owner[u]
        for minmax, prune, cap in ((True, py.lens[R], float("inf")), (False, float("inf"), float("inf")),
                                   (False, max(py.lens), max(py.lens)), (True, py.lens[R] - 1, float("inf"))):
            a = py.scan(u, prune, minmax=minmax, cap=cap)
            assert nb.scan(u, prune, minmax=minmax, cap=cap) == a
            found += a is not None
    assert found > 0


@settings(max_examples=15, deadline=None)
@given(st.integers(6, 40), st.integers(2, 5), st.integers(0, 2**31 - 1),
       st.sampled_from(["minmax", "minsum"]))
def test_compiled_improve_ends_in_the_same_routes(n, m, seed, objective):
    m = min(m, n - 2)
    D, routes = _instance(n, m, seed)
    out_py = RouteSearch(D, 0, objective).improve(routes)
    assert RouteSearch(D, 0, objective, fast=True).improve(routes) == out_py
    # from a kicked route, re-optimizing only it (the antenna's path)
    rs = RouteSearch(D, 0, objective)
    kicked, dirty = rs.kick_route(out_py[0], 0, np.random.default_rng(seed), 2, 3)
    assert RouteSearch(D, 0, objective, fast=True).improve(kicked, {0}, dirty) == rs.improve(kicked, {0}, dirty)


@settings(max_examples=25, deadline=None)
@given(st.integers(6, 40), st.integers(2, 5), st.integers(0, 2**31 - 1),
       st.sampled_from(["minmax", "minsum"]))
def test_improve_keeps_a_partition_and_never_worsens(n, m, seed, objective):
    m = min(m, n - 2)
    D, routes = _instance(n, m, seed)
    before = route_lengths(D, routes)
    out, lens = RouteSearch(D, 0, objective).improve(routes)
    assert len(out) == m and all(out)
    assert sorted(c for r in out for c in r) == list(range(1, n))
    assert lens == route_lengths(D, out).tolist()
    if objective == "minmax":
        assert max(lens) <= before.max()
    else:
        assert sum(lens) <= before.sum()


def test_minmax_local_optimum_has_no_improving_priced_move():
    D, routes = _instance(40, 4, 3)
    rs = RouteSearch(D, 0, "minmax")
    out, lens = rs.improve(routes)
    rs._start(out)
    R = int(np.argmax(lens))
    for u in out[R]:
        found = rs.scan(u, lens[R])
        assert found is None or found[0] >= rs.threshold(R)


def _brute_minmax(D, m):
    """The optimal longest route over every order of the cities and every cut into m routes."""
    n = len(D)
    P = np.array(list(itertools.permutations(range(1, n))))  # (k!, k)
    k = n - 1
    path = np.concatenate([np.zeros((len(P), 1), int),
                           np.cumsum(D[P[:, :-1], P[:, 1:]], axis=1)], axis=1)
    best = np.inf
    for cuts in itertools.combinations(range(1, k), m - 1):
        longest = np.zeros(len(P), int)
        for a, b in zip((0,) + cuts, cuts + (k,)):
            route = D[0, P[:, a]] + path[:, b - 1] - path[:, a] + D[P[:, b - 1], 0]
            longest = np.maximum(longest, route)
        best = min(best, int(longest.min()))
    return best


@pytest.mark.parametrize("m", [2, 3])
def test_minmax_solution_is_optimal_against_brute_force(m):
    rng = np.random.default_rng(40 + m)
    inst = Instance.from_coords(rng.uniform(0, 100, (8, 2)), name="rand8")
    best = _brute_minmax(inst.weights, m)
    for seed in range(3):
        res = solve(inst, "ibso", m, "minmax", rng=seed, evals=60)
        v = validate_routes(inst, [[c + 1 for c in r] for r in res.routes], salesmen=m,
                            objective="minmax")
        assert v.valid, v.errors  # every route leaves and returns to the depot; a partition
        assert res.longest == best
