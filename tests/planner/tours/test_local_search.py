"""2-opt / Or-opt never lengthen a tour and reach true local optima; MTSP building blocks."""
from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from planner.tours.local_search import LocalSearch, nearest_neighbour_tour
from planner.tours.mtsp import (
    MinMaxSearch,
    big_value,
    giant_costs,
    giant_to_routes,
    routes_to_giant,
    split_minmax,
    transform,
)
from planner.tours.tsplib import distance_matrix
from planner.tours.validate import route_lengths, tour_lengths


def _matrix(n, seed):
    rng = np.random.default_rng(seed)
    return distance_matrix(rng.uniform(0, 1000, (n, 2)), "EUC_2D"), rng


def _check_tour(ls, t, pos, n):
    assert sorted(t) == list(range(n))
    assert all(t[pos[c]] == c for c in range(n))


@given(st.integers(5, 40), st.integers(0, 2**31 - 1), st.booleans())
def test_local_search_never_lengthens_and_reports_its_gain(n, seed, or_opt):
    D, rng = _matrix(n, seed)
    ls = LocalSearch(D)
    t = rng.permutation(n).tolist()
    pos = ls.make_pos(t)
    before = ls.length(t)
    gain = ls.improve(t, pos, use_or_opt=or_opt)
    _check_tour(ls, t, pos, n)
    assert gain >= 0 and ls.length(t) == before - gain
    after_ls = ls.length(t)
    dirty, delta = ls.kick(t, pos, rng, 2, 5)  # kicks keep a permutation and report their delta
    _check_tour(ls, t, pos, n)
    mid = ls.length(t)
    assert mid == after_ls + delta
    ls.improve(t, pos, dirty)
    assert ls.length(t) <= mid


@given(st.integers(6, 25), st.integers(0, 2**31 - 1))
def test_full_neighbour_lists_give_a_true_two_opt_optimum(n, seed):
    D, rng = _matrix(n, seed)
    ls = LocalSearch(D, k_2opt=n - 1, max_segment=0)
    t = rng.permutation(n).tolist()
    pos = ls.make_pos(t)
    while ls.improve(t, pos):  # don't-look bits are a heuristic: sweep until a sweep finds nothing
        pass
    for i in range(n):  # then no improving 2-opt move is left anywhere
        for j in range(i + 2, n):
            a, b, c, d = t[i], t[i + 1], t[j], t[(j + 1) % n]
            if d != a:
                assert D[a, b] + D[c, d] <= D[a, c] + D[b, d]


def test_or_opt_alone_puts_misplaced_segments_back():
    n = 24
    ang = 2 * np.pi * np.arange(n) / n
    D = distance_matrix(1000 * np.c_[np.cos(ang), np.sin(ang)], "EUC_2D")
    ls = LocalSearch(D, k_2opt=0, k_or=6)  # no 2-opt at all
    circle = ls.length(list(range(n)))
    for seg in ([5], [5, 6], [5, 6, 7]):
        for rev in (False, True):
            rest = [c for c in range(n) if c not in seg]
            k = rest.index(15)
            t = rest[:k + 1] + (seg[::-1] if rev else seg) + rest[k + 1:]
            pos = ls.make_pos(t)
            assert ls.length(t) > circle
            ls.improve(t, pos)
            assert ls.length(t) == circle


def test_nearest_neighbour_tour_is_a_permutation():
    D, _ = _matrix(30, 3)
    t = nearest_neighbour_tour(D, 7)
    assert t[0] == 7 and sorted(t.tolist()) == list(range(30))


def test_transform_and_giant_costs_match_route_lengths():
    D, rng = _matrix(12, 4)
    m = 3
    T = transform(D, m)
    routes = [[1, 2, 3], [4, 5, 6, 7], [8, 9, 10, 11]]
    g = routes_to_giant(routes, 12)
    assert giant_to_routes(g, 12) == routes
    lens = route_lengths(D, routes)
    assert tour_lengths(T, np.array([g]))[0] == lens.sum()
    P = np.stack([np.roll(g, k) for k in range(len(g))])
    np.testing.assert_array_equal(giant_costs(D, P, 12, m, "minsum"), lens.sum())
    np.testing.assert_array_equal(giant_costs(D, P, 12, m, "minmax"), lens.max())
    empty = np.array([[0, 12, 13, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11]])  # two empty routes
    one = route_lengths(D, [list(range(1, 12))])[0]
    for objective in ("minsum", "minmax"):
        assert giant_costs(D, empty, 12, m, objective)[0] == one + 2 * big_value(D)


def test_split_minmax_is_optimal_against_brute_force():
    D, rng = _matrix(11, 5)
    order = rng.permutation(np.arange(1, 11)).tolist()
    for m in (2, 3, 4):
        routes = split_minmax(D, order, m)
        assert [c for r in routes for c in r] == order and all(routes)
        best = min(max(route_lengths(D, [order[a:b] for a, b in zip((0,) + cuts, cuts + (10,))]))
                   for cuts in itertools.combinations(range(1, 10), m - 1))
        assert route_lengths(D, routes).max() == best


def test_minmax_search_keeps_a_partition_and_never_raises_the_longest_route():
    from planner.tours.routes import RouteSearch
    D, rng = _matrix(25, 6)
    ls = LocalSearch(D)
    mm = MinMaxSearch(D, 0, np.asarray(ls.neigh2))
    rs = RouteSearch(D, 0, "minmax")
    for seed in range(4):
        r = np.random.default_rng(seed)
        cities = r.permutation(np.arange(1, 25)).tolist()
        routes = [cities[:12], cities[12:18], cities[18:]]
        before = route_lengths(D, routes).max()
        routes, lens = rs.improve([list(x) for x in routes])
        assert sorted(c for x in routes for c in x) == list(range(1, 25)) and all(routes)
        assert lens == route_lengths(D, routes).tolist()
        assert max(lens) <= before
        kicked = mm.perturb(routes, r, 5)
        assert sorted(c for x in kicked for c in x) == list(range(1, 25))


@given(st.integers(6, 40), st.integers(0, 2**31 - 1))
def test_ibso_moves_track_the_tour_length_incrementally(n, seed):
    from planner.tours.ibso_tsp import TourSpace
    D, rng = _matrix(n, seed)
    space = TourSpace(D)
    a, b = space.initial(rng, 0), space.initial(rng, 1)
    for s in (space.neighbour(a, rng, 3, 5), space.bee(a, b, rng)):
        assert s[2] == space.ls.length(s[0]) and sorted(s[0]) == list(range(n))


def test_ruin_and_recreate_keeps_every_route_non_empty():
    D, rng = _matrix(30, 8)
    ls = LocalSearch(D)
    mm = MinMaxSearch(D, 0, np.asarray(ls.neigh2))
    cities = list(range(1, 30))
    routes = [cities[:3], cities[3:4], cities[4:]]
    for k in (1, 5, 29):
        changed = set()
        out = mm.ruin_recreate(routes, rng, k, changed)
        assert sorted(c for r in out for c in r) == cities and all(out)
        assert changed <= {0, 1, 2} and (changed or k == 1)
