"""worlds: plain world data, files, analytic geometry and meshes.

Imports numpy/scipy/trimesh only; never planner, sim, pybullet or matplotlib at
module level.
"""
from .model import Circle, Cylinder, Peak, Sphere, Threat, World2D, World3D

__all__ = ["Circle", "Cylinder", "Peak", "Sphere", "Threat", "World2D", "World3D"]
