"""The array local search of planner.tours.kernels makes the moves of the list one, bit for bit.

These tests run with and without numba: without it the kernels are plain Python on arrays (slow,
so the instances are small), and the space is given a FastLocalSearch by hand; with it the same
code is compiled.  The fallback path (``accel="python"``) is run explicitly.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from kernel.files import InputError
from planner.tours import kernels
from planner.tours.ibso_tsp import TourIBSO, TourSpace, make_space
from planner.tours.kernels import FastLocalSearch
from planner.tours.problem import TourProblem
from planner.tours.tsplib import Instance, distance_matrix


def _xy(n, seed):
    return np.random.default_rng(seed).uniform(0, 1000, (n, 2)).round(1)


def _compiled_space(D, coords=None, **opts):
    """A TourSpace on the array kernels, whether or not numba is installed."""
    space = TourSpace(D, accel="python", **opts)
    ls_opts = {k: opts[k] for k in ("or3", "lk", "k_2opt") if k in opts}
    space.ls, space.fast = FastLocalSearch(D, coords=coords, **ls_opts), True
    return space


def _walks(space, seed, rounds=6, step=6.0):
    """A few beetle walks from one local optimum; every output, as plain lists."""
    rng = np.random.default_rng(seed)
    s = space.initial(rng, 0)
    out = [list(map(int, s[0])), int(s[2])]
    for r in range(rounds):
        counts = 1 + rng.integers(0, 3, size=8)
        scale = 1.0 + 0.01 * rng.random(4) * (r % 2)
        s, vals, last, found = space.walk(s, rng, counts, scale, step, 7 if r == 2 else 8, out[1] + 5)
        out += [list(map(int, s[0])), int(s[2]), [int(v) for v in vals], last]
        out.append(None if found is None else (list(map(int, found[0])), int(found[2])))
        assert sorted(out[-5]) == list(range(len(s[0])))
        assert all(int(s[0][s[1][c]]) == c for c in range(len(s[0])))
    return out


@settings(max_examples=16, deadline=None)
@given(
    st.integers(8, 40),
    st.integers(0, 2**31 - 1),
    st.sampled_from(["swap", "bridge", "near"]),
    st.booleans(),
    st.booleans(),
)
def test_array_walk_equals_the_list_walk(n, seed, kick, slack, or3):
    xy = _xy(n, seed)
    D = distance_matrix(xy, "EUC_2D")
    opts = dict(kick=kick, slack=0.5 if slack else 0.0, or3=or3, lk=3 if or3 else 0)
    lists = _walks(TourSpace(D, accel="python", **opts), seed)
    arrays = _walks(_compiled_space(D, **opts), seed)
    from_coords = _walks(_compiled_space(D, coords=xy, **opts), seed)
    assert lists == arrays == from_coords


def test_walk_lengths_are_the_tour_lengths():
    xy = _xy(30, 3)
    D = distance_matrix(xy, "EUC_2D")
    space = _compiled_space(D)
    rng = np.random.default_rng(1)
    s = space.initial(rng, 0)
    for _ in range(5):
        s, vals, _, found = space.walk(s, rng, np.full(8, 2), np.ones(4), 5.0, 8, s[2])
        assert s[2] == space.ls.length(s[0]) == int(D[s[0], np.roll(s[0], -1)].sum())
        if found is not None:
            assert found[2] == min(vals) == int(D[found[0], np.roll(found[0], -1)].sum())


def test_an_overflowing_journal_falls_back_to_copies_with_the_same_result():
    xy = _xy(36, 5)
    D = distance_matrix(xy, "EUC_2D")
    small = _compiled_space(D)
    small.ls._JA, small.ls._JB = np.zeros((3, 3), np.int64), np.zeros((5, 3), np.int64)
    assert _walks(small, 9, step=12.0) == _walks(_compiled_space(D), 9, step=12.0)


def test_kernel_distances_from_coordinates_equal_the_tsplib_matrix():
    xy = np.random.default_rng(2).uniform(0, 10**4, (60, 2)).round(2)
    D = distance_matrix(xy, "EUC_2D")
    X = np.ascontiguousarray(xy, dtype=float)
    got = [[kernels._d(D, X, a, b) for b in range(60)] for a in range(60)]
    assert np.array_equal(np.array(got), D)


def test_the_python_fallback_solves_alone_and_numba_gives_the_same_run():
    inst = Instance.from_coords(_xy(40, 11), name="u40")
    problem = TourProblem.from_instance(inst)
    ref = TourIBSO(accel="python").run(problem, 400, rng=4)
    assert sorted(c for r in ref.routes for c in r) == list(range(1, 40)) and ref.n_evals == 400
    if kernels.available():
        fast = TourIBSO(accel="numba").run(problem, 400, rng=4)
        assert fast.routes == ref.routes and fast.history.best.tolist() == ref.history.best.tolist()
        mtsp = TourProblem(inst.weights, 3, "minsum")  # transformed graph: the matrix path
        a, b = (TourIBSO(accel=x).run(mtsp, 300, rng=2) for x in ("python", "numba"))
        assert a.routes == b.routes


def test_accel_is_checked(monkeypatch):
    D = distance_matrix(_xy(10, 1), "EUC_2D")
    with pytest.raises(InputError, match="accel"):
        TourSpace(D, accel="gpu")
    with pytest.raises(InputError, match="kick"):
        TourSpace(D, kick="random")
    monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
    with pytest.raises(InputError, match="numba"):
        TourSpace(D, accel="numba")
    assert not make_space(TourProblem(D)).fast  # auto falls back


@pytest.mark.parametrize("bad", [-0.1, 1.5])
def test_scout_fresh_is_a_probability(bad):
    with pytest.raises(InputError, match="scout_fresh"):
        TourIBSO(scout_fresh=bad)
    assert TourIBSO(scout_fresh=1.0).scout_fresh == 1.0
