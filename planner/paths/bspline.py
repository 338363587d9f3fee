"""Clamped uniform B-splines evaluated for a whole population of control polygons at once.

Reference: de Boor, C. (1972). On calculating with B-splines. J. Approximation Theory 6, 50-62
(the Cox-de Boor recursion); Piegl, L. & Tiller, W. (1997). The NURBS Book, ch. 2-3 (clamped
knot vectors, derivatives of the basis).

A degree-``k`` clamped uniform spline over ``n`` control points ``P_0 .. P_{n-1}`` has the knot
vector ``t = (0, ..., 0, 1/m, 2/m, ..., (m-1)/m, 1, ..., 1)`` with the end knots repeated
``k + 1`` times and ``m = n - k`` equal spans; the curve is ``C(u) = sum_i N_{i,k}(u) P_i`` for
``u`` in [0, 1].  It starts at ``P_0`` and ends at ``P_{n-1}`` (the path's start and goal) and lies
in the convex hull of its control points.  The basis follows the Cox-de Boor recursion with the
convention 0/0 := 0 (repeated knots), and the last span is closed at ``u = 1``.

Because the basis depends only on the parameters ``u`` (not on the control points), a
:class:`ClampedBSpline` precomputes the design matrix ``B`` of shape ``(m_samples, n)`` once; a
population of control polygons ``P`` of shape ``(S, n, d)`` is then evaluated with one matmul
``B @ P -> (S, m_samples, d)``.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError

__all__ = ["clamped_uniform_knots", "basis_matrix", "ClampedBSpline", "polyline_length"]


def clamped_uniform_knots(n_ctrl: int, degree: int = 3) -> np.ndarray:
    """Knot vector of a clamped uniform B-spline on [0, 1].

    Parameters
    ----------
    n_ctrl : int
        Number of control points, ``>= degree + 1``.
    degree : int

    Returns
    -------
    knots : ndarray, shape (n_ctrl + degree + 1,)
    """
    if degree < 1:
        raise InputError(f"bspline: degree must be >= 1, got {degree}")
    if n_ctrl < degree + 1:
        raise InputError(
            f"bspline: a degree-{degree} spline needs at least {degree + 1} control points, got {n_ctrl}"
        )
    inner = np.linspace(0.0, 1.0, n_ctrl - degree + 1)
    return np.concatenate([np.zeros(degree), inner, np.ones(degree)])


def _ratio(num: np.ndarray, den: float) -> np.ndarray:
    """``num / den`` with 0/0 := 0 (and x/0 := 0: a zero-length knot span has no support)."""
    return num / den if den > 0 else np.zeros_like(num)


def basis_matrix(u, knots: np.ndarray, degree: int, deriv: int = 0) -> np.ndarray:
    """Values (or derivatives) of all basis functions at the parameters ``u``.

    Parameters
    ----------
    u : array_like, shape (m,)
        Parameters in ``[knots[0], knots[-1]]``.
    knots : ndarray, shape (n + degree + 1,)
    degree : int
    deriv : int
        Order of the derivative (0 = values).

    Returns
    -------
    B : ndarray, shape (m, n)
        ``B[j, i] = d^deriv N_{i,degree}(u_j) / du^deriv``.
    """
    u = np.atleast_1d(np.asarray(u, dtype=float))
    t = np.asarray(knots, dtype=float)
    n = t.size - degree - 1
    if np.any(u < t[0]) or np.any(u > t[-1]):
        raise ValueError("bspline: parameters must lie inside the knot range")
    if deriv > degree:
        return np.zeros((u.size, n))
    return _basis(u, t, degree, deriv)[:, :n]


def _basis(u: np.ndarray, t: np.ndarray, p: int, r: int) -> np.ndarray:
    """``d^r N_{i,p}(u)`` for every ``i`` with support in ``t`` (shape (m, len(t) - p - 1))."""
    n_fun = t.size - p - 1
    if r == 0 and p == 0:
        B = ((t[:-1] <= u[:, None]) & (u[:, None] < t[1:])).astype(float)
        # close the last non-empty span at the right end of the range
        last = np.flatnonzero(t[:-1] < t[1:])[-1]
        B[u == t[-1], last] = 1.0
        return B
    lower = _basis(u, t, p - 1, r - 1 if r > 0 else 0)  # (m, n_fun + 1)
    out = np.zeros((u.size, n_fun))
    for i in range(n_fun):
        if r == 0:
            a = _ratio(u - t[i], t[i + p] - t[i])
            b = _ratio(t[i + p + 1] - u, t[i + p + 1] - t[i + 1])
        else:  # d/du N_{i,p} = p/(t_{i+p}-t_i) N_{i,p-1} - p/(t_{i+p+1}-t_{i+1}) N_{i+1,p-1}
            a = _ratio(np.full(u.size, float(p)), t[i + p] - t[i])
            b = -_ratio(np.full(u.size, float(p)), t[i + p + 1] - t[i + 1])
        out[:, i] = a * lower[:, i] + b * lower[:, i + 1]
    return out


def polyline_length(points: np.ndarray) -> np.ndarray:
    """Length of sampled curves.

    Parameters
    ----------
    points : ndarray, shape (..., m, d)

    Returns
    -------
    length : ndarray, shape (...)
    """
    return np.linalg.norm(np.diff(points, axis=-2), axis=-1).sum(axis=-1)


class ClampedBSpline:
    """A clamped uniform B-spline of fixed degree and number of control points.

    Parameters
    ----------
    n_ctrl : int
        Number of control points (start and goal included), ``>= degree + 1``.
    degree : int
        Spline degree (3 = cubic).

    Attributes
    ----------
    knots : ndarray, shape (n_ctrl + degree + 1,)
    n_spans : int
        Number of non-empty knot spans, ``n_ctrl - degree``.
    """

    def __init__(self, n_ctrl: int, degree: int = 3):
        self.n_ctrl = int(n_ctrl)
        self.degree = int(degree)
        self.knots = clamped_uniform_knots(self.n_ctrl, self.degree)
        self.knots.setflags(write=False)
        self.n_spans = self.n_ctrl - self.degree
        self._cache: dict[tuple, np.ndarray] = {}

    def params(self, per_span: int) -> np.ndarray:
        """Uniform parameters with ``per_span`` intervals in every knot span (knots included).

        Returns
        -------
        u : ndarray, shape (n_spans * per_span + 1,)
        """
        if per_span < 1:
            raise ValueError("bspline: per_span must be >= 1")
        return np.linspace(0.0, 1.0, self.n_spans * int(per_span) + 1)

    def design(self, u, deriv: int = 0) -> np.ndarray:
        """Design matrix ``B (m, n_ctrl)`` at ``u (m,)`` (cached for repeated parameter sets)."""
        u = np.atleast_1d(np.asarray(u, dtype=float))
        key = (u.size, float(u[0]), float(u[-1]), hash(u.tobytes()), deriv)
        B = self._cache.get(key)
        if B is None:
            B = basis_matrix(u, self.knots, self.degree, deriv)
            B.setflags(write=False)
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = B
        return B

    def evaluate(self, ctrl, u, deriv: int = 0) -> np.ndarray:
        """Points (or derivatives) of one or many curves.

        Parameters
        ----------
        ctrl : array_like, shape (n_ctrl, d) or (S, n_ctrl, d)
        u : array_like, shape (m,)
        deriv : int

        Returns
        -------
        C : ndarray, shape (m, d) or (S, m, d)
        """
        ctrl = np.asarray(ctrl, dtype=float)
        if ctrl.shape[-2] != self.n_ctrl:
            raise InputError(f"bspline: expected {self.n_ctrl} control points, got {ctrl.shape[-2]}")
        return self.design(u, deriv) @ ctrl

    def derivative_ctrl(self, ctrl) -> np.ndarray:
        """Control points of the derivative curve (a degree ``k-1`` B-spline on ``knots[1:-1]``).

        ``Q_i = k (P_{i+1} - P_i) / (t_{i+k+1} - t_{i+1})``; by the convex-hull property
        ``|C'(u)| <= max |Q_i|`` over the ``k`` derivative control points active on ``u``'s span.

        Parameters
        ----------
        ctrl : array_like, shape (..., n_ctrl, d)

        Returns
        -------
        Q : ndarray, shape (..., n_ctrl - 1, d)
        """
        ctrl = np.asarray(ctrl, dtype=float)
        k, t = self.degree, self.knots
        den = t[k + 1 : k + self.n_ctrl] - t[1 : self.n_ctrl]
        return k * np.diff(ctrl, axis=-2) / den[:, None]

    def speed_bound_per_span(self, ctrl) -> np.ndarray:
        """Upper bound of ``|C'(u)|`` on each knot span.

        Parameters
        ----------
        ctrl : array_like, shape (..., n_ctrl, d)

        Returns
        -------
        bound : ndarray, shape (..., n_spans)
        """
        q = np.linalg.norm(self.derivative_ctrl(ctrl), axis=-1)  # (..., n_ctrl - 1)
        k = self.degree
        # span j (0-based, u in [j/m, (j+1)/m]) uses derivative control points j .. j + k - 1
        win = np.stack([q[..., j : j + self.n_spans] for j in range(k)], axis=-1)
        return win.max(axis=-1)

    def arc_length(self, ctrl, n_gauss: int = 8) -> np.ndarray:
        """Arc length by Gauss-Legendre quadrature on every knot span.

        Parameters
        ----------
        ctrl : array_like, shape (..., n_ctrl, d)
        n_gauss : int
            Quadrature nodes per span (the speed is smooth on a span).

        Returns
        -------
        length : ndarray, shape (...)
        """
        x, w = np.polynomial.legendre.leggauss(int(n_gauss))
        h = 1.0 / self.n_spans
        starts = np.arange(self.n_spans) * h
        u = (starts[:, None] + (x[None, :] + 1.0) * h / 2).reshape(-1)
        speed = np.linalg.norm(self.evaluate(ctrl, u, deriv=1), axis=-1)
        return (speed * np.tile(w, self.n_spans) * h / 2).sum(axis=-1)

    def __repr__(self) -> str:
        return f"ClampedBSpline(n_ctrl={self.n_ctrl}, degree={self.degree})"
