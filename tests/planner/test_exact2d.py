"""The exact 2D optimum: closed forms, and a sandwich between two independent polygon answers."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

from kernel.files import InputError
from planner.paths.exact2d import shortest_path, shortest_path_world
from worlds.model import Circle, World2D


def _one_circle_closed_form(S, E, c, r):
    """Tangent + arc + tangent around one circle blocking the straight line."""
    a, b = S - c, E - c
    dS, dE = np.hypot(*a), np.hypot(*b)
    theta = np.arccos(np.clip(a @ b / (dS * dE), -1, 1))
    return (np.sqrt(dS**2 - r**2) + np.sqrt(dE**2 - r**2)
            + r * (theta - np.arccos(r / dS) - np.arccos(r / dE)))


@given(st.floats(-0.8, 0.8), st.floats(-0.8, 0.8), st.floats(1.5, 40.0), st.floats(1.5, 40.0),
       st.floats(0.5, 20.0))
def test_one_circle_matches_the_closed_form(fy0, fy1, ds, de, r):
    c = np.array([3.0, -2.0])
    S = c + np.array([-ds * r, fy0 * r])
    E = c + np.array([de * r, fy1 * r])
    assume(np.hypot(*(S - c)) > 1.01 * r and np.hypot(*(E - c)) > 1.01 * r)
    # the segment SE must cross the disk for the detour to be needed
    d = E - S
    t = np.clip((c - S) @ d / (d @ d), 0, 1)
    assume(np.hypot(*(S + t * d - c)) < 0.99 * r)
    p = shortest_path(S, E, [c], [r])
    assert p.length_m == pytest.approx(_one_circle_closed_form(S, E, c, r), rel=1e-9)
    assert [q.kind for q in p.pieces] == ["segment", "arc", "segment"]


def test_unblocked_line_is_straight_and_empty_world_too():
    p = shortest_path([0, 0], [10, 0], [[5, 3]], [2.0])
    assert p.length_m == pytest.approx(10.0)
    assert shortest_path([0, 0], [3, 4], np.empty((0, 2)), []).length_m == pytest.approx(5.0)


def test_polyline_is_clear_and_as_long_as_the_pieces():
    rng = np.random.default_rng(5)
    C = rng.uniform(10, 90, (15, 2))
    R = rng.uniform(2, 9, 15)
    S, E = np.array([0.0, 0.0]), np.array([100.0, 100.0])
    p = shortest_path(S, E, C, R, spacing_m=0.05)
    poly = p.polyline
    assert np.allclose(poly[0], S) and np.allclose(poly[-1], E)
    dist = np.hypot(*(poly[:, None, :] - C[None]).transpose(2, 0, 1)) - R
    assert dist.min() >= -1e-7
    chord = np.hypot(*np.diff(poly, axis=0).T).sum()
    assert chord <= p.length_m + 1e-9
    assert chord == pytest.approx(p.length_m, rel=1e-5)   # chords of 0.05 m on radii >= 2 m
    assert p.length_m >= np.hypot(*(E - S))


def test_start_inside_a_grown_obstacle_is_an_input_error():
    w = World2D("bad", (0, 0), (10, 10), (Circle(1, 1, 1.0),), (1.5, 1.0), (9, 9), 1.0)
    with pytest.raises(InputError, match="start"):
        shortest_path_world(w)


# ------------------------------------------------------------------ polygon oracle
def _polygon_shortest(S, E, C, R, n_sides, circumscribed):
    """Visibility-graph shortest path among regular n-gons (independent of the tangent code).

    Inscribed polygons lie inside the disks (a lower bound for the exact length); circumscribed
    ones contain them (an upper bound).
    """
    rho = R / np.cos(np.pi / n_sides) if circumscribed else R
    apothem = rho * np.cos(np.pi / n_sides)
    k = np.arange(n_sides)
    vang = 2 * np.pi * k / n_sides
    V = (C[:, None, :] + rho[:, None, None]
         * np.stack([np.cos(vang), np.sin(vang)], -1)[None]).reshape(-1, 2)
    nrm_ang = vang + np.pi / n_sides
    N = np.stack([np.cos(nrm_ang), np.sin(nrm_ang)], -1)            # (n, 2) outward normals
    nodes = np.vstack([S, E, V])
    I, J = np.triu_indices(len(nodes), k=1)
    A, B = nodes[I], nodes[J]
    eps = 1e-9 * (1 + np.abs(nodes).max())
    # Cyrus-Beck: the part of each segment strictly inside each polygon
    num = (apothem[None, :, None] - eps
           - np.einsum("kj,nmj->nmk", N, A[:, None, :] - C[None]))   # (S, M, n)
    den = np.einsum("kj,nj->nk", N, B - A)[:, None, :]               # (S, 1, n)
    with np.errstate(divide="ignore", invalid="ignore"):
        tt = num / den
    t_in = np.where(den < 0, tt, -np.inf).max(axis=2)
    t_out = np.where(den > 0, tt, np.inf).min(axis=2)
    parallel_out = ((den == 0) & (num < 0)).any(axis=2)
    lo, hi = np.maximum(t_in, 0.0), np.minimum(t_out, 1.0)
    blocked = ((hi - lo > 1e-12) & ~parallel_out).any(axis=1)
    I, J, A, B = I[~blocked], J[~blocked], A[~blocked], B[~blocked]
    from scipy.sparse import csr_matrix
    w = np.maximum(np.hypot(*(B - A).T), 1e-300)
    G = csr_matrix((w, (I, J)), shape=(len(nodes), len(nodes)))
    return float(dijkstra(G, directed=False, indices=0)[1])


@settings(max_examples=30)
@given(st.lists(st.tuples(st.floats(20, 80), st.floats(10, 90), st.floats(3, 15)),
                min_size=1, max_size=5),
       st.floats(10, 90), st.floats(10, 90))
def test_exact_length_is_sandwiched_by_inscribed_and_circumscribed_polygons(circles, y0, y1):
    C = np.array([c[:2] for c in circles])
    R = np.array([c[2] for c in circles])
    S, E = np.array([0.0, y0]), np.array([100.0, y1])
    n = 32
    big = R / np.cos(np.pi / n)
    for P in (S, E):
        assume(np.all(np.hypot(*(P - C).T) > big * 1.001))
    exact = shortest_path(S, E, C, R).length_m
    lower = _polygon_shortest(S, E, C, R, n, circumscribed=False)
    upper = _polygon_shortest(S, E, C, R, n, circumscribed=True)
    assert lower <= exact * (1 + 1e-9) + 1e-9
    assert exact <= upper * (1 + 1e-9) + 1e-9
