"""Brute-force reference for the terrain distance (slow; for tests and benchmarks only).

The terrain surface is sampled on a dense grid (``grid_m``); for each point the
``k`` nearest surface samples seed a Nelder-Mead minimisation of the squared
distance to the true surface ``(x, y, Z(x, y))``.  It shares nothing with the
fast method of :mod:`worlds.geometry` except :func:`terrain_height`.
"""

from __future__ import annotations

import numpy as np

from worlds.geometry import terrain_height
from worlds.model import World3D

__all__ = ["brute_terrain_distance"]


def brute_terrain_distance(
    world: World3D, points, grid_m: float = 1.0, k: int = 6, margin_m: float = 60.0
) -> np.ndarray:
    """Reference distance (N,) from points (N, 3) above the terrain to the terrain surface."""
    from scipy.optimize import minimize
    from scipy.spatial import cKDTree

    lo = np.asarray(world.bounds_min[:2], float) - margin_m
    hi = np.asarray(world.bounds_max[:2], float) + margin_m
    X, Y = np.meshgrid(np.arange(lo[0], hi[0] + 1e-9, grid_m), np.arange(lo[1], hi[1] + 1e-9, grid_m))
    XY = np.column_stack([X.ravel(), Y.ravel()])
    S = np.column_stack([XY, terrain_height(world, XY)])
    tree = cKDTree(S)
    out = []
    for p in np.asarray(points, float).reshape(-1, 3):
        dd, ii = tree.query(p, k=k)
        best = dd[0] ** 2

        def f(q, p=p):
            return np.sum((np.r_[q, terrain_height(world, q[None])[0]] - p) ** 2)

        for i in np.atleast_1d(ii):
            res = minimize(
                f, S[i, :2], method="Nelder-Mead", options=dict(xatol=1e-6, fatol=1e-9, maxiter=1000)
            )
            best = min(best, res.fun)
        out.append(np.sqrt(best))
    return np.array(out)
