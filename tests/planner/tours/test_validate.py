"""Tour and MTSP route-set validation: every rule, LKH-3 tours, and a brute-force length property."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner.tours.tsplib import Instance, read_tsp, write_tour
from planner.tours.validate import (
    known_value,
    read_solution,
    route_lengths,
    tour_lengths,
    validate_routes,
    validate_tour,
)


@pytest.fixture(scope="module")
def inst():
    rng = np.random.default_rng(0)
    return Instance.from_coords(rng.uniform(0, 100, (10, 2)), name="rand10")


def test_a_valid_tour_and_its_length(inst):
    v = validate_tour(inst, list(range(1, 11)))
    t = np.arange(10)
    assert v.valid and v.errors == []
    assert v.length == v.longest == int(inst.weights[t, np.roll(t, 1)].sum())


def test_duplicates_missing_and_out_of_range_are_all_listed(inst):
    v = validate_tour(inst, [1, 2, 3, 3, 4, 5, 6, 7, 8, 12])
    assert not v.valid
    text = " | ".join(v.errors)
    assert "outside 1..10: 12" in text
    assert "3 (2x)" in text
    assert re.search(r"never visited: 9, 10", text)
    assert v.length is None  # no length with an out-of-range id


def test_route_count_empty_routes_depot_inside_and_sizes(inst):
    routes = [[1, 2, 3, 1], [4, 5, 1, 6], [], [7, 8, 9, 10]]
    v = validate_routes(inst, routes, salesmen=3, depot=1, min_size=2, max_size=3)
    text = " | ".join(v.errors)
    assert not v.valid
    assert "4 routes, expected 3" in text
    assert "route 3 is empty" in text
    assert "route 2 visits the depot 1 inside the route" in text
    assert "route 4 has 4 cities, more than --max-size 3" in text
    ok = validate_routes(inst, [[2, 3], [4, 5, 6], [7, 8, 9, 10]], salesmen=3, depot=1)
    assert ok.valid and ok.length == sum(ok.route_lengths) and ok.longest == max(ok.route_lengths)
    small = validate_routes(inst, [[2], [3, 4, 5, 6, 7, 8, 9, 10]], salesmen=2, min_size=2)
    assert any("fewer than --min-size 2" in e for e in small.errors)


def test_depot_is_the_route_end_and_tsp_tours_may_start_anywhere(inst):
    a = validate_routes(inst, [[1, 2, 3, 4, 5, 1], [1, 6, 7, 8, 9, 10, 1]], salesmen=2)
    b = validate_routes(inst, [[2, 3, 4, 5], [6, 7, 8, 9, 10]], salesmen=2)
    assert a.valid and b.valid and a.length == b.length
    rotated = validate_tour(inst, [4, 5, 6, 7, 8, 9, 10, 1, 2, 3])
    assert rotated.valid and rotated.length == validate_tour(inst, list(range(1, 11))).length


def test_known_values_and_gap():
    assert known_value("dantzig42") == 699
    assert known_value("eil51", 5, "minsum") == 468 and known_value("eil51", 5, "minmax") == 118
    assert known_value("nowhere") is None


def test_gap_against_a_given_optimum(inst):
    v = validate_tour(inst, list(range(1, 11)), optimum=100.0)
    assert v.gap_percent == pytest.approx(100.0 * (v.length - 100.0) / 100.0)


def test_lkh3_mtsp_tours_reproduce_their_file_values(shared_dir):
    folder = shared_dir / "mtsp" / "lkh3_tours"
    checked = 0
    for objective, sub in (("minsum", "MINSUM"), ("minmax", "MINMAX")):
        for f in sorted((folder / sub).glob("*.tour")):
            name, m, value = f.name.split(".")[:3]
            tsp = shared_dir / "tsplib" / f"{name}.tsp"
            if not tsp.exists():
                continue
            inst = read_tsp(tsp)
            routes = read_solution(f, inst)  # m inferred from DIMENSION = n + m - 1
            v = validate_routes(inst, routes, salesmen=int(m), objective=objective)
            assert v.valid, (f.name, v.errors)
            if objective == "minsum":
                assert v.length == int(value.split("_")[-1]), f.name
            else:
                mm, ms = value.split("_")
                assert (v.longest, v.length) == (int(mm), int(ms)), f.name
            checked += 1
    assert checked >= 100


def test_json_form_and_tsplib_form_agree(inst, tmp_path):
    routes = [[1, 2, 3, 4], [1, 5, 6], [1, 7, 8, 9, 10]]
    j = tmp_path / "r.json"
    j.write_text(json.dumps({"routes": routes}))
    seq = [1, 2, 3, 4, 11, 5, 6, 12, 7, 8, 9, 10]  # LKH-3 form: 11, 12 copy the depot
    t = write_tour(tmp_path / "r.tour", [np.array(seq)], "r")
    a = validate_routes(inst, read_solution(j, inst), salesmen=3)
    b = validate_routes(inst, read_solution(t, inst, salesmen=3), salesmen=3)
    assert a.valid and b.valid and a.routes == b.routes and a.length == b.length


def test_bad_json_is_an_input_error(inst, tmp_path):
    from kernel.files import InputError
    p = tmp_path / "x.json"
    p.write_text('{"routes": [[1, "a"]]}')
    with pytest.raises(InputError, match="non-integer id"):
        read_solution(p, inst)
    p.write_text('{"route": 3}')
    with pytest.raises(InputError, match="'routes'"):
        read_solution(p, inst)


@given(st.integers(4, 30), st.integers(0, 2**31 - 1), st.sampled_from(["EUC_2D", "ATT", "CEIL_2D"]))
def test_random_permutation_is_valid_and_length_is_the_brute_force_sum(n, seed, ewt):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0, 1000, (n, 2))
    inst = Instance.from_coords(xy, ewt)
    perm = rng.permutation(n) + 1
    v = validate_tour(inst, perm.tolist())
    assert v.valid
    total = 0
    for k in range(n):  # brute force, scalar TSPLIB formulas
        (x1, y1), (x2, y2) = xy[perm[k] - 1], xy[perm[(k + 1) % n] - 1]
        dx, dy = x1 - x2, y1 - y2
        if ewt == "EUC_2D":
            total += int((dx * dx + dy * dy) ** 0.5 + 0.5)
        elif ewt == "CEIL_2D":
            total += int(np.ceil((dx * dx + dy * dy) ** 0.5))
        else:
            r = ((dx * dx + dy * dy) / 10.0) ** 0.5
            t = int(r + 0.5)
            total += t + 1 if t < r else t
    assert v.length == total
    assert tour_lengths(inst.weights, (perm - 1)[None, :])[0] == total
    assert route_lengths(inst.weights, [perm[1:] - 1], perm[0] - 1)[0] == total
