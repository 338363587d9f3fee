"""Exports of a 3D plan parse back in each format and describe the same route."""
from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from kernel.files import InputError
from planner.paths.bspline import ClampedBSpline
from planner.paths.exports import (
    enu_to_wgs84,
    export_plan,
    parse_origin,
    sample_waypoints,
    to_csv,
    to_geojson,
    to_qgc_plan,
    to_qgc_wpl,
    wgs84_to_enu,
)
from planner.paths.plan import BSplinePlan
from worlds.model import World3D

ORIGIN = (47.0, 8.0, 400.0)


@pytest.fixture
def plan():
    ctrl = np.array([[10, 30, 190], [100, 80, 220], [250, 200, 260], [350, 380, 300],
                     [420, 460, 320]], float)
    spline = ClampedBSpline(len(ctrl))
    world = World3D(name="t", bounds_min=(0, 0, 0), bounds_max=(500, 500, 500), peaks=(),
                    threats=(), start=tuple(ctrl[0]), goal=tuple(ctrl[-1]), safe_distance_m=10)
    return BSplinePlan(world=world, degree=3, knots=spline.knots, control_points=ctrl,
                       length_m=float(spline.arc_length(ctrl, 16)), min_clearance_m=12.0,
                       feasible=True, optimizer="pso", seed=1)


def test_waypoints_are_evenly_spaced_and_keep_the_ends(plan):
    s, pts = sample_waypoints(plan, 30.0)
    np.testing.assert_allclose(pts[0], plan.control_points[0])
    np.testing.assert_allclose(pts[-1], plan.control_points[-1])
    gaps = np.diff(s)
    assert np.allclose(gaps, gaps[0]) and gaps[0] <= 30.0
    assert s[-1] == pytest.approx(plan.length_m, rel=1e-6)
    chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert np.all(chords <= gaps + 1e-9)


def test_flat_earth_map_round_trips_and_has_the_right_scale():
    p = np.array([[0, 0, 0], [500, 0, 0], [0, 500, 50], [-300, 250, 10]], float)
    geo = enu_to_wgs84(p, ORIGIN)
    np.testing.assert_allclose(wgs84_to_enu(geo, ORIGIN), p, atol=1e-6)
    # one degree of latitude near 47 N is about 111.2 km; a degree of longitude ~75.9 km
    assert 500 / (geo[2, 0] - ORIGIN[0]) == pytest.approx(111_180, rel=2e-3)
    assert 500 / (geo[1, 1] - ORIGIN[1]) == pytest.approx(75_960, rel=3e-3)
    assert geo[2, 2] == 450.0


def test_csv_parses_with_consistent_columns(plan):
    rows = list(csv.DictReader(io.StringIO(to_csv(plan, 25.0, ORIGIN))))
    xyz = np.array([[float(r["x_m"]), float(r["y_m"]), float(r["z_m"])] for r in rows])
    geo = np.array([[float(r["lat_deg"]), float(r["lon_deg"]), float(r["alt_amsl_m"])] for r in rows])
    np.testing.assert_allclose(wgs84_to_enu(geo, ORIGIN), xyz, atol=0.01)
    assert [int(r["index"]) for r in rows] == list(range(len(rows)))


def test_geojson_is_a_linestring_of_lon_lat_alt(plan):
    g = json.loads(json.dumps(to_geojson(plan, 25.0, ORIGIN)))
    assert g["type"] == "Feature" and g["geometry"]["type"] == "LineString"
    coords = np.array(g["geometry"]["coordinates"])
    assert coords.shape[1] == 3
    back = wgs84_to_enu(coords[:, [1, 0, 2]], ORIGIN)
    np.testing.assert_allclose(back[0], plan.control_points[0], atol=1e-3)
    np.testing.assert_allclose(back[-1], plan.control_points[-1], atol=1e-3)


@pytest.mark.parametrize("frame", [3, 0])
def test_qgc_plan_items_are_nav_waypoints(plan, frame):
    q = json.loads(json.dumps(to_qgc_plan(plan, 25.0, ORIGIN, frame=frame)))
    assert q["fileType"] == "Plan"
    items = q["mission"]["items"]
    _, pts = sample_waypoints(plan, 25.0)
    assert len(items) == len(pts)
    assert all(it["type"] == "SimpleItem" and it["command"] == 16 and it["frame"] == frame
               for it in items)
    alt = np.array([it["params"][6] for it in items])
    expect = pts[:, 2] + (ORIGIN[2] if frame == 0 else 0.0)
    np.testing.assert_allclose(alt, expect, atol=1e-3)
    assert q["mission"]["plannedHomePosition"] == list(ORIGIN)
    assert [it["doJumpId"] for it in items] == list(range(1, len(items) + 1))


def test_qgc_wpl_110_lines(plan):
    lines = to_qgc_wpl(plan, 25.0, ORIGIN).splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = [ln.split("\t") for ln in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert rows[0][1] == "1" and rows[0][2] == "0"            # home, current, AMSL
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    assert all(r[3] == "16" and r[2] == "3" for r in rows[1:])
    _, pts = sample_waypoints(plan, 25.0)
    assert len(rows) == len(pts) + 1
    np.testing.assert_allclose([float(r[10]) for r in rows[1:]], pts[:, 2], atol=1e-3)


def test_bad_arguments(plan, tmp_path):
    with pytest.raises(InputError, match="origin"):
        parse_origin("47,8")
    with pytest.raises(InputError, match="latitude"):
        parse_origin("95,8,0")
    with pytest.raises(InputError, match="spacing"):
        sample_waypoints(plan, 0.0)
    with pytest.raises(InputError, match="format"):
        export_plan(plan, "kml", tmp_path / "x.kml")
    out = export_plan(plan, "qgc-wpl", tmp_path / "m.waypoints", origin=ORIGIN)
    assert out.read_text().startswith("QGC WPL 110")
