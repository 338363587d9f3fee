"""Small hand-made worlds and plans for the simulation tests (fast: 200 m boxes, coarse meshes)."""
from __future__ import annotations

import numpy as np
import pytest

from worlds.model import Circle, Cylinder, Peak, Sphere, World2D, World3D


def clamped_knots(n: int, k: int = 3) -> np.ndarray:
    return np.concatenate([np.zeros(k), np.linspace(0, 1, n - k + 1), np.ones(k)])


def spline_plan(world, ctrl):
    from planner.paths.plan import BSplinePlan

    ctrl = np.asarray(ctrl, dtype=float)
    return BSplinePlan(world=world, control_points=ctrl, knots=clamped_knots(len(ctrl)),
                       degree=3, feasible=True)


def polyline_plan(world, waypoints):
    from planner.paths.plan import WaypointPlan

    return WaypointPlan(world=world, waypoints=np.asarray(waypoints, float), feasible=True)


@pytest.fixture(scope="session")
def hills() -> World3D:
    """Two peaks, a cylinder and a sphere in a 200 m box; d_s = 5 m."""
    return World3D(name="hills", bounds_min=(0, 0, 0), bounds_max=(200, 200, 150),
                   peaks=(Peak(70, 80, 60, 25, 30), Peak(140, 130, 45, 30, 20)),
                   threats=(Cylinder(150, 50, 12, 0, 90), Sphere(60, 160, 50, 15)),
                   start=(10, 10, 20), goal=(190, 190, 30), safe_distance_m=5.0)


@pytest.fixture(scope="session")
def arena() -> World2D:
    return World2D(name="arena", bounds_min=(0, 0), bounds_max=(60, 40),
                   obstacles=(Circle(20, 20, 6), Circle(40, 14, 5)), start=(2, 20), goal=(58, 20),
                   safe_distance_m=1.0)
