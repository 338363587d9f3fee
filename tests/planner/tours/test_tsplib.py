"""TSPLIB reading and writing: shared instances and optima, hand-checked distances, malformed files."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from planner.tours.tsplib import Instance, TsplibError, parse_tsp, read_tour, read_tsp, write_tour, write_tsp


def _optima_table(shared_dir):
    rows = {}
    for line in (shared_dir / "tsplib" / "OPTIMA.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 5 and cells[1].isdigit():
            rows[cells[0]] = (int(cells[1]), cells[2], int(cells[4]))
    return rows


def test_every_shared_instance_parses_and_opt_tour_gives_the_optimum(shared_dir):
    table = _optima_table(shared_dir)
    files = sorted((shared_dir / "tsplib").glob("*.tsp"))
    assert len(files) == len(table) >= 16
    n_tours = 0
    for f in files:
        inst = read_tsp(f)
        n, ewt, optimum = table[inst.name]
        assert (inst.dimension, inst.edge_weight_type) == (n, ewt)
        W = inst.weights
        assert W.shape == (n, n) and np.array_equal(W, W.T) and not W.diagonal().any()
        tour_file = f.with_suffix(".opt.tour")
        if tour_file.exists():
            (tour,) = read_tour(tour_file)
            assert sorted(tour.tolist()) == list(range(1, n + 1))
            t = tour - 1
            assert int(W[t, np.roll(t, -1)].sum()) == optimum, inst.name
            n_tours += 1
    assert n_tours >= 12


def test_euc_2d_rounds_with_nint(data_dir):
    W = read_tsp(data_dir / "tsplib" / "euc5.tsp").weights
    assert W[0, 1] == 5 and W[0, 2] == 1 and W[0, 3] == 2 and W[0, 4] == 3  # 1.5, 2.5 round up


def test_ceil_2d_rounds_up(data_dir):
    W = read_tsp(data_dir / "tsplib" / "ceil3.tsp").weights
    assert (W[0, 1], W[0, 2], W[1, 2]) == (2, 3, 3)


def test_att_is_pseudo_euclidean(data_dir):
    W = read_tsp(data_dir / "tsplib" / "att3.tsp").weights
    assert (W[0, 1], W[0, 2], W[1, 2]) == (4, 16, 15)


def _geo_scalar(a, b):
    """TSPLIB's GEO written out in scalar C style, independently of the vectorized code."""
    def rad(x):
        deg = int(x)
        return 3.141592 * (deg + 5.0 * (x - deg) / 3.0) / 180.0
    lat1, lon1, lat2, lon2 = rad(a[0]), rad(a[1]), rad(b[0]), rad(b[1])
    q1, q2, q3 = math.cos(lon1 - lon2), math.cos(lat1 - lat2), math.cos(lat1 + lat2)
    return int(6378.388 * math.acos(0.5 * ((1.0 + q1) * q2 - (1.0 - q1) * q3)) + 1.0)


def test_geo_truncates_degrees_and_matches_published_burma14_pairs(data_dir):
    inst = read_tsp(data_dir / "tsplib" / "geo3.tsp")
    assert (inst.weights[0, 1], inst.weights[0, 2], inst.weights[1, 2]) == (153, 510, 422)
    for i in range(3):
        for j in range(3):
            if i != j:
                assert inst.weights[i, j] == _geo_scalar(inst.coords[i], inst.coords[j])


def test_geo_nint_degrees_would_be_wrong():
    # 20.59 degrees: truncation keeps 20 deg 59 min; nint would read 21 deg -59 min
    inst = Instance.from_coords([[20.59, 10.0], [20.0, 10.0]], "GEO")
    assert inst.weights[0, 1] == _geo_scalar((20.59, 10.0), (20.0, 10.0))
    assert inst.weights[0, 1] > 100  # 59 minutes of latitude ~ 109 km


@pytest.mark.parametrize("layout", ["full_matrix", "upper_row", "lower_row", "upper_diag_row",
                                    "lower_diag_row"])
def test_explicit_layouts_give_the_same_matrix(data_dir, layout, tmp_path):
    inst = read_tsp(data_dir / "tsplib" / f"m4_{layout}.tsp")
    expected = [[0, 1, 2, 3], [1, 0, 4, 5], [2, 4, 0, 6], [3, 5, 6, 0]]
    assert inst.weights.tolist() == expected
    assert inst.edge_weight_format == layout.upper()
    out = write_tsp(inst, tmp_path / "x.tsp")
    again = read_tsp(out)
    assert again.weights.tolist() == expected and again.edge_weight_format == layout.upper()
    (tour,) = read_tour(data_dir / "tsplib" / "m4.tour")
    t = tour - 1
    assert inst.weights[t, np.roll(t, -1)].sum() == 14


@pytest.mark.parametrize("ewt", ["EUC_2D", "CEIL_2D", "GEO", "ATT"])
def test_coordinate_instances_round_trip(ewt, tmp_path):
    rng = np.random.default_rng(5)
    xy = rng.uniform(0, 80, (12, 2)).round(2)
    inst = Instance.from_coords(xy, ewt, name="rt")
    again = read_tsp(write_tsp(inst, tmp_path / "rt.tsp"))
    assert again.edge_weight_type == ewt and np.array_equal(again.weights, inst.weights)
    np.testing.assert_array_equal(again.coords, inst.coords)


def test_tour_round_trip(tmp_path):
    tours = [np.array([3, 1, 2, 5, 4]), np.array([1, 2, 3, 4, 5])]
    back = read_tour(write_tour(tmp_path / "t.tour", tours, "t", "two tours"))
    assert [b.tolist() for b in back] == [t.tolist() for t in tours]


def test_one_line_tour_and_missing_eof_after_terminator():
    text = "NAME : x\nTYPE : TOUR\nDIMENSION : 4\nTOUR_SECTION\n1 3 2 4\n-1\n"
    from planner.tours.tsplib import parse_tour
    assert parse_tour(text)[0].tolist() == [1, 3, 2, 4]


MALFORMED = [
    ("wrong_dimension.tsp", 8, "has 3 nodes but DIMENSION is 4"),
    ("more_nodes.tsp", 8, "more values than expected"),
    ("dimension_not_int.tsp", 3, "DIMENSION 'four' is not an integer"),
    ("missing_dimension.tsp", 4, "missing DIMENSION"),
    ("missing_coords.tsp", 5, "missing NODE_COORD_SECTION"),
    ("missing_weights.tsp", 6, "missing EDGE_WEIGHT_SECTION"),
    ("bad_number.tsp", 7, "'1.2.3' is not a number"),
    ("bad_weight.tsp", 8, "'x' is not a number"),
    ("too_many_weights.tsp", 7, "more values than expected"),
    ("unknown_weight_type.tsp", 4, "unknown EDGE_WEIGHT_TYPE 'MAN_3D'"),
    ("unknown_format.tsp", 5, "unknown EDGE_WEIGHT_FORMAT 'UPPER_COL'"),
    ("unknown_type.tsp", 2, "unsupported TYPE 'CVRP'"),
    ("tour_unterminated.tour", 8, "not terminated by -1"),
    ("tour_out_of_range.tour", 8, "node 9 outside 1..4"),
    ("tour_no_section.tour", 4, "missing TOUR_SECTION"),
]


def test_missing_eof_line_is_accepted(data_dir):
    # TSPLIB makes the EOF line optional (pr1002.tsp ends without one).
    inst = read_tsp(data_dir / "tsplib" / "no_eof.tsp")
    assert inst.n == 3 and inst.weights[0, 1] == 1 and inst.weights[0, 2] == 1


@pytest.mark.parametrize("name,line,what", MALFORMED)
def test_malformed_files_give_one_line_error_with_line_number(data_dir, name, line, what):
    path = data_dir / "tsplib" / "bad" / name
    reader = read_tour if name.endswith(".tour") else read_tsp
    with pytest.raises(TsplibError) as info:
        reader(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}:{line}: "), msg
    assert what in msg
    assert info.value.line == line


def test_unknown_keyword_and_asymmetric_full_matrix():
    with pytest.raises(TsplibError, match=r":3: unknown keyword 'FOO'"):
        parse_tsp("NAME : a\nTYPE : TSP\nFOO : 1\nEOF\n")
    text = ("NAME : a\nTYPE : TSP\nDIMENSION : 2\nEDGE_WEIGHT_TYPE : EXPLICIT\n"
            "EDGE_WEIGHT_FORMAT : FULL_MATRIX\nEDGE_WEIGHT_SECTION\n0 1\n2 0\nEOF\n")
    with pytest.raises(TsplibError, match="not symmetric"):
        parse_tsp(text)


def test_duplicate_node_id_is_reported_at_its_line():
    text = ("NAME : a\nTYPE : TSP\nDIMENSION : 3\nEDGE_WEIGHT_TYPE : EUC_2D\nNODE_COORD_SECTION\n"
            "1 0 0\n2 1 1\n2 3 3\nEOF\n")
    with pytest.raises(TsplibError, match=re.escape("<text>:8: NODE_COORD_SECTION: node 2 given twice")):
        parse_tsp(text)
