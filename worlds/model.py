"""World models: plain, frozen data.

* :class:`World3D` - a box with Gaussian-peak terrain and threat zones (vertical
  cylinders with a z range, or spheres), a start, a goal and a safe distance.
* :class:`World2D` - a rectangle with circular obstacles, a start, a goal and a
  safe distance.

Terrain (spec section 5): peak ``i`` is
``Z_i(x, y) = h_i exp(-k1 ((x - x_i)/sx_i)^2 - k2 ((y - y_i)/sy_i)^2)`` and the
terrain height is ``max_i Z_i`` (``combine="max"``, the default) or
``sum_i Z_i`` (``combine="sum"``).  The ground plane is ``z = 0`` below every
peak.  Geometry lives in :mod:`worlds.geometry`, files in :mod:`worlds.io`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = ["Peak", "Cylinder", "Sphere", "Threat", "World3D", "Circle", "World2D"]


@dataclass(frozen=True)
class Peak:
    """A Gaussian peak: centre (x, y), height h, attenuations sx, sy (m)."""

    x: float
    y: float
    h: float
    sx: float
    sy: float


@dataclass(frozen=True)
class Cylinder:
    """A vertical cylinder threat: axis at (x, y), radius r, from z_min to z_max."""

    x: float
    y: float
    r: float
    z_min: float
    z_max: float
    type: Literal["cylinder"] = field(default="cylinder", init=False)


@dataclass(frozen=True)
class Sphere:
    """A spherical threat: centre (x, y, z), radius r."""

    x: float
    y: float
    z: float
    r: float
    type: Literal["sphere"] = field(default="sphere", init=False)


Threat = Cylinder | Sphere


@dataclass(frozen=True)
class World3D:
    """A 3D UAV world.

    Attributes
    ----------
    name : str
    bounds_min, bounds_max : tuple of 3 floats
        The flyable box (m).
    peaks : tuple of Peak
    threats : tuple of Cylinder | Sphere
    start, goal : tuple of 3 floats
    safe_distance_m : float
        Required clearance d_s from terrain and threats.
    k1, k2 : float
        Peak shape factors.
    combine : "max" or "sum"
    generator : dict
        ``{"seed": int | None, "params": {...}}`` of the generator that made it.
    """

    name: str
    bounds_min: tuple[float, float, float]
    bounds_max: tuple[float, float, float]
    peaks: tuple[Peak, ...]
    threats: tuple[Threat, ...]
    start: tuple[float, float, float]
    goal: tuple[float, float, float]
    safe_distance_m: float = 10.0
    k1: float = 1.0
    k2: float = 1.0
    combine: Literal["max", "sum"] = "max"
    generator: dict[str, Any] = field(
        default_factory=lambda: {"seed": None, "params": {}}, compare=False, hash=False
    )

    kind = "peaks3d"
    dim = 3


@dataclass(frozen=True)
class Circle:
    """A circular 2D obstacle."""

    x: float
    y: float
    r: float


@dataclass(frozen=True)
class World2D:
    """A 2D ground-robot world: rectangle, circular obstacles, start, goal, d_s."""

    name: str
    bounds_min: tuple[float, float]
    bounds_max: tuple[float, float]
    obstacles: tuple[Circle, ...]
    start: tuple[float, float]
    goal: tuple[float, float]
    safe_distance_m: float = 0.0
    generator: dict[str, Any] = field(
        default_factory=lambda: {"seed": None, "params": {}}, compare=False, hash=False
    )

    kind = "circles2d"
    dim = 2
