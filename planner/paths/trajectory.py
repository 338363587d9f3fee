"""Time-parameterisation of planned curves: arc length, speed limits, a trapezoidal profile.

Reference: Bobrow, J. E., Dubowsky, S. & Gibson, J. S. (1985). Time-optimal control of robotic
manipulators along specified paths. Int. J. Robotics Research 4(3), 3-17 (the forward/backward
pass over a velocity limit curve that this module applies to a point moving along a curve).

A path is a curve ``r(s)`` parameterised by arc length ``s`` in ``[0, L]`` that can report, for an
array of ``s``, its positions, unit tangents ``r'(s)`` and curvature vectors ``r''(s)``;
:class:`SplinePath` is a 3D plan's B-spline ``C(u) = BSpline(knots, control_points, degree)``
re-parameterised by arc length through a dense table ``s(u)`` (trapezoidal rule on ``|C'(u)|``,
inverted by linear interpolation).  (:class:`sim.trajectory.RoundedPolyline` is the 2D one.)

:class:`Trajectory` gives the speed ``v(s)``: at most ``speed_mps``, at most
``sqrt(lateral_accel_mps2 / kappa(s))`` (curvature limit), tangential acceleration at most
``accel_mps2``, starting and ending at rest.  ``v^2`` is piecewise linear in ``s`` on a grid (the
trapezoidal profile, computed by a forward and a backward pass), so inside each grid cell the
tangential acceleration is constant and ``s(t)`` is an exact quadratic.  Position, velocity
``v T`` and acceleration ``a_t T + v^2 r''(s)`` follow at any time ``t``.

It lives in the planner because a timed trajectory is a plan (missions deconflict vehicles in
time with it); :mod:`sim.trajectory` re-exports it and the simulator flies it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from kernel.files import InputError

__all__ = ["SplinePath", "Trajectory", "TrajectorySample"]


@dataclass(frozen=True)
class TrajectorySample:
    """Reference states at times ``t`` (shape ``(N,)``): ``position``, ``velocity`` and
    ``acceleration`` of shape ``(N, D)``, ``s`` (arc length, ``(N,)``) and ``speed`` (``(N,)``)."""

    t: np.ndarray
    s: np.ndarray
    speed: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


class _Pieces:
    """A B-spline split at its interior knots of multiplicity >= degree (where it is only
    continuous, e.g. mission routes joined from legs): one scipy ``BSpline`` per piece, so the
    derivatives exist on each piece (scipy refuses them across such knots)."""

    def __init__(self, pieces, breaks):
        self.pieces, self.breaks = pieces, np.asarray(breaks, float)

    def __call__(self, u):
        u = np.asarray(u, dtype=float)
        k = np.clip(np.searchsorted(self.breaks, u, side="right") - 1, 0, len(self.pieces) - 1)
        out = np.empty(u.shape + (self.pieces[0].c.shape[1],))
        for i, piece in enumerate(self.pieces):
            sel = k == i
            if sel.any():
                out[sel] = piece(u[sel])
        return out

    def derivative(self, nu: int = 1) -> _Pieces:
        return _Pieces([p.derivative(nu) for p in self.pieces], self.breaks)


def _spline(knots: np.ndarray, ctrl: np.ndarray, degree: int):
    """``BSpline(knots, ctrl, degree)``, or :class:`_Pieces` when interior knots repeat
    ``degree`` times or more."""
    inner = knots[degree + 1 : -degree - 1]
    values, counts = np.unique(inner, return_counts=True)
    cuts = values[counts >= degree]
    if cuts.size == 0:
        return BSpline(knots, ctrl, degree, extrapolate=False)
    if np.any(counts > degree):
        raise ValueError(
            "plan: interior knots may repeat at most degree times (the curve would be discontinuous)"
        )
    pieces, breaks, c0, start = [], [float(knots[degree])], 0, 0
    pre: list[float] = []
    for u in [*cuts, None]:
        if u is None:
            t = np.concatenate([pre, knots[start:]])
        else:
            idx = np.flatnonzero(knots == u)
            t = np.concatenate([pre, knots[start : idx[-1] + 1], [u]])
        n = len(t) - degree - 1
        pieces.append(BSpline(t, ctrl[c0 : c0 + n], degree, extrapolate=False))
        if u is not None:  # the next piece starts at the shared control point
            breaks.append(float(u))
            c0, start, pre = c0 + n - 1, int(idx[0]), [u]
    return _Pieces(pieces, breaks)


class SplinePath:
    """A B-spline curve re-parameterised by arc length.

    Parameters
    ----------
    knots : array_like, shape (n + degree + 1,)
    control_points : array_like, shape (n, D)
    degree : int
    resolution_m : float
        Target spacing of the arc-length table (at least 2,000 and at most 400,000 samples).
    """

    def __init__(self, knots, control_points, degree: int = 3, resolution_m: float = 0.05):
        knots = np.asarray(knots, dtype=float)
        ctrl = np.asarray(control_points, dtype=float)
        if ctrl.ndim != 2 or ctrl.shape[0] < degree + 1:
            raise InputError(f"plan: control_points must have shape (n >= {degree + 1}, D), got {ctrl.shape}")
        if knots.shape != (ctrl.shape[0] + degree + 1,):
            raise InputError(
                f"plan: knots must have {ctrl.shape[0] + degree + 1} entries for "
                f"{ctrl.shape[0]} control points of degree {degree}, got {knots.size}"
            )
        if not (np.all(np.isfinite(knots)) and np.all(np.isfinite(ctrl))):
            raise InputError("plan: knots and control_points must be finite")
        if np.any(np.diff(knots) < 0):
            raise InputError("plan: knots must be non-decreasing")
        self.dim = ctrl.shape[1]
        self._u0, self._u1 = float(knots[degree]), float(knots[-degree - 1])
        self._c = _spline(knots, ctrl, degree)
        self._d1 = self._c.derivative(1)
        self._d2 = self._c.derivative(2) if degree >= 2 else None
        # arc-length table: coarse estimate of the length, then the dense table
        u = np.linspace(self._u0, self._u1, 2001)
        rough = float(np.sum(np.linalg.norm(np.diff(self._eval(self._c, u), axis=0), axis=1)))
        n = int(np.clip(rough / resolution_m, 2000, 400_000)) + 1
        u = np.linspace(self._u0, self._u1, n)
        speed = np.linalg.norm(self._eval(self._d1, u), axis=1)
        s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(u))])
        keep = np.concatenate([[True], np.diff(s) > 0])  # drop stationary samples (inversion)
        self._u_tab, self._s_tab = u[keep], s[keep]
        self.length_m = float(s[-1])
        if self.length_m <= 0:
            raise InputError("plan: the path has zero length")

    def _eval(self, spline, u):
        out = spline(np.clip(u, self._u0, self._u1))
        return np.nan_to_num(out)

    def u_of_s(self, s) -> np.ndarray:
        """Spline parameter at arc length ``s`` (shape ``(N,)``)."""
        return np.interp(s, self._s_tab, self._u_tab)

    def evaluate(self, s):
        """Position, unit tangent and curvature vector at arc lengths ``s``.

        Parameters
        ----------
        s : array_like, shape (N,)

        Returns
        -------
        position, tangent, curvature : ndarray, shape (N, D)
        """
        u = self.u_of_s(np.asarray(s, dtype=float))
        d1 = self._eval(self._d1, u)
        d2 = self._eval(self._d2, u) if self._d2 is not None else np.zeros_like(d1)
        norm = np.maximum(np.linalg.norm(d1, axis=1, keepdims=True), 1e-12)
        tangent = d1 / norm
        normal_part = d2 - np.sum(d2 * tangent, axis=1, keepdims=True) * tangent
        return self._eval(self._c, u), tangent, normal_part / norm**2


class Trajectory:
    """A path flown with a trapezoidal speed profile along the arc length.

    Parameters
    ----------
    path : SplinePath or RoundedPolyline
    speed_mps : float
        Cruise speed limit.
    accel_mps2 : float
        Tangential acceleration limit (also braking).
    lateral_accel_mps2 : float or None
        Curvature limit ``v^2 kappa <= lateral_accel_mps2``; None switches it off.
    ds_m : float
        Grid spacing of the speed profile (refined so element breakpoints are grid nodes).
    """

    def __init__(
        self,
        path,
        speed_mps: float = 10.0,
        accel_mps2: float = 3.0,
        lateral_accel_mps2: float | None = 4.0,
        ds_m: float = 0.25,
    ):
        for name, value in (("speed_mps", speed_mps), ("accel_mps2", accel_mps2)):
            if not (np.isfinite(value) and value > 0):
                raise InputError(f"{name} must be a positive number, got {value}")
        if lateral_accel_mps2 is not None and not lateral_accel_mps2 > 0:
            raise InputError(f"lateral_accel_mps2 must be positive, got {lateral_accel_mps2}")
        self.path = path
        self.speed_mps, self.accel_mps2 = float(speed_mps), float(accel_mps2)
        self.lateral_accel_mps2 = lateral_accel_mps2
        length = path.length_m
        n = max(int(np.ceil(length / ds_m)), 2)
        grid = np.linspace(0.0, length, n + 1)
        if hasattr(path, "breakpoints"):
            grid = np.unique(np.concatenate([grid, path.breakpoints]))
            grid = grid[np.concatenate([[True], np.diff(grid) > 1e-9])]
            grid[-1] = length
        self.s_grid = grid
        mids = 0.5 * (grid[1:] + grid[:-1])
        _, _, curv = path.evaluate(mids)
        kappa = np.linalg.norm(curv, axis=1)
        cell_lim = np.full(len(mids), self.speed_mps)
        if lateral_accel_mps2 is not None:
            with np.errstate(divide="ignore"):
                cell_lim = np.minimum(cell_lim, np.sqrt(lateral_accel_mps2 / kappa))
        node_lim = np.minimum(np.r_[cell_lim[0], cell_lim], np.r_[cell_lim, cell_lim[-1]])
        node_lim[0] = node_lim[-1] = 0.0
        for s_stop in getattr(path, "stops", ()):  # a sharp corner: come to rest there
            node_lim[np.argmin(np.abs(grid - s_stop))] = 0.0
        v2 = self._profile(node_lim**2, np.diff(grid), self.accel_mps2)
        v = np.sqrt(v2)
        self.v_grid = v
        ds = np.diff(grid)
        self._acc = (v2[1:] - v2[:-1]) / (2 * ds)
        dt = 2 * ds / np.maximum(v[1:] + v[:-1], 1e-12)
        self.t_grid = np.concatenate([[0.0], np.cumsum(dt)])
        self.duration_s = float(self.t_grid[-1])
        self.length_m = float(length)

    @staticmethod
    def _profile(lim2: np.ndarray, ds: np.ndarray, accel: float) -> np.ndarray:
        """Forward/backward pass: the largest ``v^2 <= lim2`` with ``|d(v^2)/ds| <= 2 accel``."""
        v2 = lim2.copy()
        step = 2.0 * accel * ds
        for i in range(len(ds)):  # accelerate
            v2[i + 1] = min(v2[i + 1], v2[i] + step[i])
        for i in range(len(ds) - 1, -1, -1):  # brake
            v2[i] = min(v2[i], v2[i + 1] + step[i])
        return v2

    def sample(self, t) -> TrajectorySample:
        """Reference position, velocity and acceleration at times ``t`` (clamped to
        ``[0, duration_s]``: before the start and after the end the reference is at rest)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tc = np.clip(t, 0.0, self.duration_s)
        k = np.clip(np.searchsorted(self.t_grid, tc, side="right") - 1, 0, len(self._acc) - 1)
        tau = tc - self.t_grid[k]
        a = self._acc[k]
        v = np.maximum(self.v_grid[k] + a * tau, 0.0)
        s = np.minimum(self.s_grid[k] + self.v_grid[k] * tau + 0.5 * a * tau**2, self.s_grid[k + 1])
        a = np.where((t < 0) | (t > self.duration_s), 0.0, a)
        pos, tangent, curv = self.path.evaluate(s)
        vel = v[:, None] * tangent
        acc = a[:, None] * tangent + (v**2)[:, None] * curv
        return TrajectorySample(t=t, s=s, speed=v, position=pos, velocity=vel, acceleration=acc)
