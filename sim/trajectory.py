"""Paths to fly: 2D polylines with rounded corners here; the B-spline path and its timing
(:class:`SplinePath`, :class:`Trajectory`) live in :mod:`planner.paths.trajectory` and are
re-exported, so ``sim.trajectory`` keeps its names.

:class:`RoundedPolyline` is a 2D plan's polyline with every corner replaced by the circular arc
tangent to both segments whose midpoint lies ``corner_deviation_m`` inside the corner (less when
the segments are short: each arc uses at most half of each adjacent segment); a reversal (or
every corner when ``corner_deviation_m = 0``) stays sharp and the trajectory stops there.  Every
point of the smoothed path is within ``corner_deviation_m`` of the polyline, so its clearance is
at least the polyline's minus that deviation; the curvature is bounded, so a follower can track
it at speed.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.paths.trajectory import SplinePath, Trajectory, TrajectorySample

__all__ = ["SplinePath", "RoundedPolyline", "Trajectory", "TrajectorySample", "path_from_plan"]


class RoundedPolyline:
    """A polyline whose corners are replaced by tangent circular arcs (any dimension >= 2).

    Parameters
    ----------
    waypoints : array_like, shape (n >= 2, D)
    corner_deviation_m : float
        Distance from each corner vertex to the midpoint of its arc (upper bound on the distance
        of the smoothed path from the polyline).
    """

    def __init__(self, waypoints, corner_deviation_m: float = 0.05):
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[0] < 2 or not np.all(np.isfinite(pts)):
            raise InputError(f"plan: waypoints must be a finite array of shape (n >= 2, D), got {pts.shape}")
        if corner_deviation_m < 0:
            raise InputError("corner_deviation_m must be >= 0")
        seg = np.diff(pts, axis=0)
        seg_len = np.linalg.norm(seg, axis=1)
        pts, seg, seg_len = pts[np.r_[True, seg_len > 1e-9]], seg[seg_len > 1e-9], seg_len[seg_len > 1e-9]
        if len(seg) == 0:
            raise InputError("plan: the path has zero length")
        self.dim = pts.shape[1]
        self.corner_deviation_m = float(corner_deviation_m)
        direc = seg / seg_len[:, None]
        n_seg = len(seg)
        # per interior vertex: tangent length T, radius R (0 means a sharp/collinear corner)
        cut = np.zeros(n_seg + 1)
        radius = np.zeros(n_seg + 1)
        stop = np.zeros(n_seg + 1, dtype=bool)  # sharp corners: the trajectory halts there
        for i in range(1, n_seg):
            cos_phi = float(np.clip(direc[i - 1] @ direc[i], -1.0, 1.0))
            phi = np.arccos(cos_phi)  # turning angle
            if phi < 1e-6:
                continue
            if corner_deviation_m == 0 or phi > np.pi - 1e-3:  # not rounded (or a reversal)
                stop[i] = True
                continue
            half = 0.5 * phi
            r = corner_deviation_m / (1.0 / np.cos(half) - 1.0)
            t_len = r * np.tan(half)
            t_max = 0.5 * min(seg_len[i - 1], seg_len[i])
            if t_len > t_max:
                t_len, r = t_max, t_max / np.tan(half)
            cut[i], radius[i] = t_len, r
        # elements: lines and arcs, in order
        kinds, starts, lengths, params, stops = [], [], [], [], []
        s = 0.0
        for i in range(n_seg):
            a = pts[i] + direc[i] * cut[i]
            b = pts[i + 1] - direc[i] * cut[i + 1]
            line_len = float(np.linalg.norm(b - a))
            if line_len > 0:
                kinds.append(0)
                starts.append(s)
                lengths.append(line_len)
                params.append((a, direc[i], np.zeros(self.dim), 0.0))
                s += line_len
            if stop[i + 1] and i + 1 < n_seg:
                stops.append(s)
            if i + 1 < n_seg and radius[i + 1] > 0:
                d0, d1 = direc[i], direc[i + 1]
                phi = np.arccos(np.clip(d0 @ d1, -1.0, 1.0))
                # unit normal towards the centre, in the plane of the corner
                n0 = d1 - (d1 @ d0) * d0
                n0 /= np.linalg.norm(n0)
                r = radius[i + 1]
                arc_len = float(r * phi)
                kinds.append(1)
                starts.append(s)
                lengths.append(arc_len)
                params.append((b, d0, n0, r))
                s += arc_len
        self._kind = np.array(kinds)
        self._start = np.array(starts)
        self._len = np.array(lengths)
        self._p0 = np.array([p[0] for p in params])
        self._d0 = np.array([p[1] for p in params])
        self._n0 = np.array([p[2] for p in params])
        self._r = np.array([p[3] for p in params])
        self.length_m = float(s)
        self.waypoints = pts
        self.stops = np.array(stops)

    @property
    def breakpoints(self) -> np.ndarray:
        """Arc lengths where elements (lines, arcs) begin, plus the total length.  Sharp
        corners (``stops``: not rounded, or reversals) are among them."""
        return np.concatenate([self._start, [self.length_m]])

    def evaluate(self, s):
        """Position, unit tangent and curvature vector at arc lengths ``s`` (see SplinePath)."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length_m)
        k = np.clip(np.searchsorted(self._start, s, side="right") - 1, 0, len(self._start) - 1)
        ds = np.minimum(s - self._start[k], self._len[k])[:, None]
        p0, d0, n0, r = self._p0[k], self._d0[k], self._n0[k], self._r[k][:, None]
        arc = (self._kind[k] == 1)[:, None]
        safe_r = np.where(arc, r, 1.0)
        theta = ds / safe_r
        pos_arc = p0 + safe_r * (np.sin(theta) * d0 + (1 - np.cos(theta)) * n0)
        tan_arc = np.cos(theta) * d0 + np.sin(theta) * n0
        curv_arc = (-np.sin(theta) * d0 + np.cos(theta) * n0) / safe_r
        pos = np.where(arc, pos_arc, p0 + ds * d0)
        tangent = np.where(arc, tan_arc, d0)
        curvature = np.where(arc, curv_arc, 0.0)
        return pos, tangent, curvature


def path_from_plan(plan, corner_deviation_m: float = 0.05):
    """The path of a plan object: a :class:`SplinePath` of a
    :class:`planner.paths.plan.BSplinePlan`, a :class:`RoundedPolyline` of the waypoints of a
    :class:`planner.paths.plan.WaypointPlan`."""
    from planner.paths.plan import BSplinePlan, WaypointPlan

    if isinstance(plan, BSplinePlan):
        return SplinePath(plan.knots, plan.control_points, int(plan.degree))
    if isinstance(plan, WaypointPlan):
        return RoundedPolyline(plan.waypoints, corner_deviation_m)
    raise TypeError(f"path_from_plan: expected a BSplinePlan or a WaypointPlan, got {type(plan).__name__}")
