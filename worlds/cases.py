"""Built-in worlds: ``case1``, ``case2`` (3D, the paper's start/goal points and counts) and
``2d-a``, ``2d-b`` (2D circle maps in the paper's style).

The paper's peak and threat tables are lost, so these worlds are the project's
own design (documented in the README (section "Worlds")): in each, the straight
line from start to goal is blocked, the shortest feasible path weaves between
peaks and threats, and at least one peak and one threat actively constrain it
(checked in ``tests/worlds/test_cases.py`` with :mod:`worlds.search`: removing
that obstacle shortens the reference shortest path).
"""

from __future__ import annotations

from collections.abc import Callable

from kernel.files import InputError
from worlds.model import Circle, Cylinder, Peak, Sphere, World2D, World3D

__all__ = ["case", "CASE_NAMES", "ACTIVE"]

CASE_NAMES = ("case1", "case2", "2d-a", "2d-b")

_BOX_MIN, _BOX_MAX = (0.0, 0.0, 0.0), (500.0, 500.0, 500.0)
_GEN = {"seed": None, "params": {"builtin": True}}


def _paper3d(name, peaks, threats, start, goal) -> World3D:
    """The paper's setting: 500 m box, d_s = 10 m, k1 = k2 = 1, combine = max."""
    return World3D(
        name=name,
        peaks=peaks,
        threats=threats,
        start=start,
        goal=goal,
        safe_distance_m=10.0,
        generator=dict(_GEN),
        bounds_min=_BOX_MIN,
        bounds_max=_BOX_MAX,
    )


def _case1() -> World3D:
    peaks = (
        Peak(120, 130, 330, 70, 60),
        Peak(230, 100, 360, 80, 70),
        Peak(90, 280, 300, 60, 70),
        Peak(260, 300, 380, 90, 80),
        Peak(380, 250, 340, 80, 90),
        Peak(300, 440, 320, 60, 50),
    )
    threats = (
        Cylinder(190, 230, 30, 0, 500),
        Cylinder(370, 390, 25, 0, 500),
        Cylinder(60, 190, 25, 0, 450),
        Sphere(180, 380, 260, 40),
    )
    return _paper3d("case1", peaks, threats, (10.0, 30.0, 190.0), (420.0, 460.0, 320.0))


def _case2() -> World3D:
    peaks = (
        Peak(100, 120, 320, 60, 55),
        Peak(200, 60, 300, 70, 60),
        Peak(60, 260, 280, 55, 65),
        Peak(205, 225, 370, 80, 75),
        Peak(265, 190, 360, 60, 55),
        Peak(150, 400, 300, 60, 60),
        Peak(300, 330, 380, 65, 75),
        Peak(430, 300, 330, 60, 70),
        Peak(250, 470, 310, 60, 50),
        Peak(400, 440, 300, 55, 55),
        Peak(470, 150, 280, 50, 60),
        Peak(40, 430, 260, 50, 50),
    )
    threats = (
        Cylinder(110, 215, 25, 0, 500),
        Cylinder(265, 300, 22, 0, 500),
        Cylinder(370, 380, 25, 0, 500),
        Sphere(330, 240, 260, 40),
    )
    return _paper3d("case2", peaks, threats, (15.0, 30.0, 210.0), (450.0, 490.0, 330.0))


def _case2d_a() -> World2D:
    """Paper-style unit map (0..10), 7 circles, d_s = 0 (the paper counts intersections only)."""
    circles = (
        Circle(2.5, 2.8, 1.0),
        Circle(5.0, 5.0, 1.2),
        Circle(7.5, 7.0, 1.0),
        Circle(3.0, 6.5, 1.0),
        Circle(6.5, 2.8, 1.1),
        Circle(8.0, 4.5, 0.8),
        Circle(4.8, 8.2, 0.9),
    )
    return World2D(
        name="2d-a",
        bounds_min=(0.0, 0.0),
        bounds_max=(10.0, 10.0),
        obstacles=circles,
        start=(0.5, 0.5),
        goal=(9.5, 9.5),
        safe_distance_m=0.0,
        generator=dict(_GEN),
    )


def _case2d_b() -> World2D:
    """A 0..100 m map, 10 circles, d_s = 1 m (a robot's radius plus margin)."""
    circles = (
        Circle(20, 22, 8),
        Circle(35, 30, 10),
        Circle(50, 50, 12),
        Circle(30, 60, 9),
        Circle(65, 35, 9),
        Circle(70, 70, 11),
        Circle(85, 55, 7),
        Circle(55, 82, 8),
        Circle(15, 45, 7),
        Circle(80, 85, 5),
    )
    return World2D(
        name="2d-b",
        bounds_min=(0.0, 0.0),
        bounds_max=(100.0, 100.0),
        obstacles=circles,
        start=(5.0, 10.0),
        goal=(95.0, 90.0),
        safe_distance_m=1.0,
        generator=dict(_GEN),
    )


_BUILDERS: dict[str, Callable[[], World3D | World2D]] = {
    "case1": _case1,
    "case2": _case2,
    "2d-a": _case2d_a,
    "2d-b": _case2d_b,
}

# obstacles that actively constrain the reference shortest path (index into peaks / threats)
ACTIVE: dict[str, dict[str, int]] = {"case1": {"peak": 0, "threat": 1}, "case2": {"peak": 4, "threat": 0}}


def case(name: str) -> World3D | World2D:
    """The built-in world ``name`` (one of :data:`CASE_NAMES`)."""
    try:
        return _BUILDERS[name]()
    except KeyError:
        raise InputError(f"unknown case {name!r}; choose from {', '.join(CASE_NAMES)}") from None
