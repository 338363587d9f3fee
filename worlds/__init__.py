"""worlds: plain world data, files, analytic geometry and meshes.

Imports numpy/scipy/trimesh only; never planner, sim, pybullet or matplotlib at
module level.
"""

from worlds.io import from_dict, load, save, to_dict
from worlds.model import Circle, Cylinder, Peak, Sphere, Threat, World2D, World3D

__all__ = [
    "Circle",
    "Cylinder",
    "Peak",
    "Sphere",
    "Threat",
    "World2D",
    "World3D",
    "load",
    "save",
    "to_dict",
    "from_dict",
    "case",
    "CASE_NAMES",
]

CASE_NAMES = ("case1", "case2", "2d-a", "2d-b")


def case(name: str):
    """A built-in world by name (see :mod:`worlds.cases`)."""
    from worlds.cases import case as _case

    return _case(name)
