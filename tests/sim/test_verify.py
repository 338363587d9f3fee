"""Flight verification: passing and failing plans in 3D and 2D, the violation's location."""
from __future__ import annotations

import json

import numpy as np
import pytest

from sim.verify import FlightReport, verify
from worlds import geometry
from worlds.model import Sphere, World3D

from .conftest import polyline_plan, spline_plan

FAST = {"speed_mps": 15.0, "accel_mps2": 4.0, "spacing_m": 4.0}


def _safe_ctrl(world):
    """A hand-made path over the hills: climbs above both peaks with wide margins."""
    return [world.start, (40, 20, 60), (100, 100, 95), (170, 150, 80), (185, 180, 45), world.goal]


def test_a_safe_plan_passes_and_agrees_with_analytic(hills):
    plan = spline_plan(hills, _safe_ctrl(hills))
    rep = verify(None, plan, "pointmass", **FAST)
    assert isinstance(rep, FlightReport)
    assert rep.passed, rep.reason
    assert rep.contacts == 0 and rep.first_violation is None
    assert rep.min_clearance_sim_m >= rep.required_clearance_m
    assert 5.0 - 0.5 - rep.mesh_error_bound_m <= rep.required_clearance_m <= 5.0 - 0.5
    assert rep.mesh_error_bound_m <= rep.mesh_error_bound_global_m
    assert rep.discrepancy_within_bound and rep.max_discrepancy_m <= rep.discrepancy_bound_m
    # the flown path's analytic clearance is the planned one up to tracking
    assert abs(rep.min_clearance_analytic_m - rep.planned_min_clearance_m) < 0.05
    assert rep.tracking_rms_m < 0.01
    d = json.loads(json.dumps(rep.to_dict(), allow_nan=True))
    for key in ("passed", "reason", "min_clearance_sim_m", "min_clearance_analytic_m",
                "planned_min_clearance_m", "max_discrepancy_m", "mesh_error_bound_m", "contacts",
                "first_violation", "tracking_rms_m", "tracking_max_m", "duration_s",
                "real_time_factor"):
        assert key in d
    assert "log" not in d


def _entry_point(world, threshold, n=20_001):
    """The first point of the straight start -> goal line whose analytic clearance drops below
    ``threshold`` (dense sampling + bisection)."""
    a, b = np.array(world.start, float), np.array(world.goal, float)
    u = np.linspace(0, 1, n)
    c = geometry.clearance(world, a + u[:, None] * (b - a))
    i = int(np.argmax(c < threshold))
    assert c[i] < threshold and i > 0
    lo, hi = u[i - 1], u[i]
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if geometry.clearance(world, (a + mid * (b - a))[None])[0] < threshold:
            hi = mid
        else:
            lo = mid
    return a + hi * (b - a)


@pytest.mark.parametrize("name", ["hills", "case1"])
def test_straight_line_through_terrain_fails_where_it_enters(hills, name):
    if name == "case1":
        from worlds import case

        hills = case("case1")
    line = np.linspace(hills.start, hills.goal, 4)
    rep = verify(hills, spline_plan(hills, line), "pointmass", **{**FAST, "spacing_m": 5.0})
    assert not rep.passed
    assert rep.contacts > 0
    assert rep.min_clearance_sim_m < rep.required_clearance_m
    fv = rep.first_violation
    # the flown positions leave d_s - r of the analytic terrain, and with the tight mesh bound
    # (<= 0.1 m) the measured clearance drops below its threshold at the same place: the
    # first violation is that entry, whichever check sees it first
    assert fv is not None and fv["cause"] in ("analytic clearance", "clearance")
    entry = _entry_point(hills, rep.safe_distance_m - rep.vehicle_radius_m)
    # the sample spacing at 15 m/s and 60 Hz is 0.25 m; tracking error is millimetres
    assert np.linalg.norm(np.array(fv["position"]) - entry) < 0.5, (fv, entry)


def test_grazing_a_threat_closer_than_d_s_fails_without_contact():
    ball = Sphere(100, 100, 60, 10)
    world = World3D(name="ball", bounds_min=(0, 0, 0), bounds_max=(200, 200, 150), peaks=(),
                    threats=(ball,), start=(10, 100, 60 + 10 + 2.5), goal=(190, 100, 72.5),
                    safe_distance_m=5.0)
    line = np.linspace(world.start, world.goal, 4)  # passes 2.5 m over the sphere's top
    rep = verify(world, spline_plan(world, line), "quadrotor", speed_mps=15, accel_mps2=4)
    assert rep.planned_min_clearance_m == pytest.approx(2.5, abs=1e-3)
    assert not rep.passed and rep.contacts == 0
    assert rep.min_clearance_sim_m == pytest.approx(2.5, abs=0.2)
    # the analytic check of every step sees it no later than the 60 Hz measurements
    assert rep.first_violation["cause"] in ("clearance", "analytic clearance")
    assert abs(rep.first_violation["position"][0] - 100) < 10  # where the sphere is
    assert rep.plan_passed is False and "clearance 2.500 m < d_s" in rep.reason
    assert rep.mesh_error_bound_m <= 1e-6  # flat ground: the mesh is exact (bar rounding)


def test_a_lax_local_mesh_bound_cannot_pass_an_analytically_unsafe_flight(monkeypatch):
    # near a crease the local mesh bound is metres, so d_s - r - e_local is near zero; the flown
    # positions must still keep d_s - r from the analytic obstacles
    from sim.scene import SceneInfo

    monkeypatch.setattr(SceneInfo, "error_bound_near",
                        lambda self, points, radius_m: np.full(len(points), 8.0))
    ball = Sphere(100, 100, 60, 10)
    world = World3D(name="ball", bounds_min=(0, 0, 0), bounds_max=(200, 200, 150), peaks=(),
                    threats=(ball,), start=(10, 100, 60 + 10 + 2.5), goal=(190, 100, 72.5),
                    safe_distance_m=5.0)
    line = np.linspace(world.start, world.goal, 4)  # 2.5 m over the sphere: d_s - r = 4.5 m
    rep = verify(world, spline_plan(world, line), "pointmass", speed_mps=15, accel_mps2=4)
    assert rep.contacts == 0 and rep.min_clearance_sim_m > 5.0 - rep.vehicle_radius_m - 8.0
    assert not rep.passed
    assert rep.first_violation["cause"] == "analytic clearance"
    assert abs(rep.first_violation["position"][0] - 100) < 15
    assert "analytic clearance" in rep.reason


def test_quadrotor_verifies_the_safe_plan(hills):
    rep = verify(hills, spline_plan(hills, _safe_ctrl(hills)), "quadrotor", speed_mps=10,
                 spacing_m=4.0)
    assert rep.passed, rep.reason
    assert rep.tracking_rms_m <= 0.15
    assert rep.max_discrepancy_m <= rep.discrepancy_bound_m


def test_2d_plan_verifies_with_the_ground_robot_and_a_colliding_one_fails(arena):
    around = [arena.start, (12, 30), (30, 30), (40, 24), (50, 22), arena.goal]
    ok = verify(None, polyline_plan(arena, around), "ground", speed_mps=5)
    assert ok.follower == "ground" and ok.plan_kind == "path2d"
    assert ok.passed, ok.reason
    assert ok.planned_min_clearance_m == pytest.approx(
        geometry.segment_clearance_2d(arena, np.array(around[:-1]), np.array(around[1:])).min())
    assert ok.max_discrepancy_m <= ok.discrepancy_bound_m
    bad = verify(None, polyline_plan(arena, [arena.start, arena.goal]), "pointmass", speed_mps=5)
    assert bad.follower == "ground"
    assert not bad.passed and bad.contacts > 0
    # first violation on the way into the first circle (x = 20 - 6 - required clearance)
    assert bad.first_violation["position"][0] == pytest.approx(20 - 6 - bad.required_clearance_m,
                                                               abs=0.15)


def test_bad_requests_are_rejected(hills, arena):
    plan = spline_plan(hills, _safe_ctrl(hills))
    with pytest.raises(ValueError, match="ground robot"):
        verify(hills, plan, "ground")
    with pytest.raises(ValueError, match="World3D"):
        verify(arena, plan)
    with pytest.raises(TypeError, match="plan object"):
        verify(hills, {"kind": "path3d"})
    with pytest.raises(ValueError, match="speed_mps"):
        verify(hills, plan, speed_mps=-1)


def test_a_robot_pushed_along_an_obstacle_counts_as_contact():
    # d_s = 0: the plan may graze a circle, a 0.25 m robot cannot; the solver keeps the sliding
    # body micrometres off the cylinder, which must still count as touching
    from worlds.model import Circle, World2D

    world = World2D(name="graze", bounds_min=(0, 0), bounds_max=(60, 40),
                    obstacles=(Circle(30, 20, 6),), start=(2, 26.05), goal=(58, 26.05),
                    safe_distance_m=0.0)
    rep = verify(world, polyline_plan(world, [world.start, world.goal]), "ground", speed_mps=5)
    assert rep.planned_min_clearance_m == pytest.approx(0.05)
    assert rep.vehicle_radius_m == 0.25
    assert rep.contacts > 0 and not rep.passed
    assert rep.first_violation["cause"] == "contact"
    assert rep.min_clearance_sim_m >= rep.vehicle_radius_m - 0.01  # it slid, it did not sink in
