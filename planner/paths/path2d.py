"""The paper's SE-line model of 2D obstacle avoidance (spec section 4, paper Eq. 10-15).

Reference: Lyu, Mo, Yue & Hong, "An improved beetle swarm optimization algorithm for path
planning", J. Intelligent & Fuzzy Systems (DOI 10.3233/JIFS-224163), section "2D obstacle
avoidance path planning".

Model.  Rotate and translate the plane so that the start S is the origin and the goal E lies on
the positive x axis (Eq. 10): ``p' = R(-theta) (p - S)``, ``theta = atan2(E - S)``, with the
inverse ``p = S + R(theta) p'``.  SE is split into ``D + 1`` equal parts (``D = n_lines``, 30 by
default); the perpendicular line ``l_i`` stands at ``x'_i = i |SE| / (D + 1)``, ``i = 1..D``, and
the decision variable ``y'_i`` is the offset of the waypoint ``E_i`` along it.  The bounds of
``y'_i`` are the part of ``l_i`` inside the world rectangle (the rectangle projected onto the
line; it always contains 0 because S, E and the rectangle are convex).  The path is the polyline
S, E_1 .. E_D, E.

Cost, for a population ``X (P, D)`` at once (no loop over individuals):

* ``L`` = total polyline length;
* ``alpha_i`` = number of intersection points of segment ``i`` with the boundaries of the circles
  grown by the safe distance ``d_s`` (radius ``r + d_s``);
* the paper's fitness ``L (1 + mu sum_i alpha_i)``; ``mu`` = :data:`MU_DEFAULT` (measured in
  ``scripts/bench_path2d.py``, see the README section);
* ``violation`` = ``sum_i sum_j max(0, r_j + d_s - dist(c_j, segment_i))`` (m), a continuous
  measure of how deep the segments cut into the grown circles;
* the optimizer's cost: ``penalty="depth"`` (the default) adds ``depth_weight * violation`` to
  the paper's fitness, a slope inside the obstacles where the intersection count is flat;
  ``penalty="paper"`` uses the paper's fitness alone.  Measured (``scripts/bench_path2d.py``):
  without the depth term PSO, ABC and gABC often end in collision, while the tuned IBSO finds
  slightly shorter paths with the paper's fitness alone.  Both terms are always reported.

A path is feasible when no segment comes closer than ``d_s`` to any circle (exact point-segment
distance); :func:`check_path` re-checks plans independently with :mod:`worlds.geometry`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kernel.files import InputError
from planner.core.problem import Problem
from planner.core.result import Result
from planner.optimizers.base import normalize_rng
from planner.paths.exact2d import ExactPath2D, grown_circles, shortest_path_world
from planner.paths.plan import WaypointPlan

__all__ = [
    "SEFrame",
    "SELineProblem",
    "Path2DPlan",
    "MU_DEFAULT",
    "PENALTY_DEFAULT",
    "DEPTH_WEIGHT_DEFAULT",
    "DEFAULT_EVALS",
    "plan_path2d",
    "write_plan2d",
    "check_path",
    "encoding_optimum",
    "EncodingOptimum",
    "segment_terms",
    "polish",
]

log = logging.getLogger(__name__)

#: intersection-penalty factor of the paper's fitness ``L (1 + mu sum alpha)``
MU_DEFAULT = 1.0
#: the optimizer's cost: "depth" (L (1 + mu sum alpha) + the penetration depth) or "paper";
#: measured in scripts/bench_path2d.py: without the depth term PSO, ABC and gABC often end in
#: collision; tuned IBSO alone finds ~1 % shorter paths with "paper"
PENALTY_DEFAULT = "depth"
#: metres of cost per metre of penetration into a grown circle (``penalty="depth"``)
DEPTH_WEIGHT_DEFAULT = 10.0
#: default evaluation budget of :func:`plan_path2d`: chosen with the corridor stages on the tune
#: split of the map set (results/path2d/mapset: 5,000, 10,000 and 20,000 gave the same gaps)
DEFAULT_EVALS = 5_000
#: where optimizers start: "smooth" random paths (see SELineProblem.initial_population)
INIT_DEFAULT = "smooth"
#: harmonics of the smooth initial paths
SMOOTH_HARMONICS = 4
#: feasibility tolerance on the clearance (m)
FEAS_TOL_M = 1e-9


# ------------------------------------------------------------------------ the frame
@dataclass(frozen=True)
class SEFrame:
    """The rotated frame of Eq. 10: S at the origin, E on the positive x axis.

    Attributes
    ----------
    start, goal : ndarray, shape (2,)
    theta_rad : float
        Angle of SE in the world frame.
    length_m : float
        |SE|.
    """

    start: np.ndarray
    goal: np.ndarray
    theta_rad: float
    length_m: float

    @classmethod
    def from_points(cls, start, goal) -> SEFrame:
        S = np.asarray(start, dtype=float).reshape(2)
        E = np.asarray(goal, dtype=float).reshape(2)
        v = E - S
        length = float(np.hypot(*v))
        if not length > 0:
            raise InputError("path2d: start and goal coincide")
        return cls(S, E, float(np.arctan2(v[1], v[0])), length)

    @property
    def u(self) -> np.ndarray:
        """Unit vector along SE (the local x axis), shape (2,)."""
        return np.array([np.cos(self.theta_rad), np.sin(self.theta_rad)])

    @property
    def n(self) -> np.ndarray:
        """Unit normal of SE (the local y axis), shape (2,)."""
        return np.array([-np.sin(self.theta_rad), np.cos(self.theta_rad)])

    def to_local(self, P) -> np.ndarray:
        """World points ``(..., 2)`` -> local ``(..., 2)``: ``R(-theta) (p - S)``."""
        Q = np.asarray(P, dtype=float) - self.start
        return np.stack([Q @ self.u, Q @ self.n], axis=-1)

    def to_world(self, Q) -> np.ndarray:
        """Local points ``(..., 2)`` -> world ``(..., 2)``: ``S + R(theta) p'``."""
        Q = np.asarray(Q, dtype=float)
        return self.start + Q[..., :1] * self.u + Q[..., 1:2] * self.n


def line_bounds(frame: SEFrame, x_local: np.ndarray, bounds_min, bounds_max):
    """Offsets ``[lo, hi]`` of each perpendicular line inside the rectangle, each (D,)."""
    lo_box = np.asarray(bounds_min, dtype=float)
    hi_box = np.asarray(bounds_max, dtype=float)
    foot = frame.start + x_local[:, None] * frame.u  # (D, 2) points on SE
    n = frame.n
    lo = np.full(x_local.shape, -np.inf)
    hi = np.full(x_local.shape, np.inf)
    for k in range(2):
        if abs(n[k]) < 1e-15:
            continue
        a = (lo_box[k] - foot[:, k]) / n[k]
        b = (hi_box[k] - foot[:, k]) / n[k]
        lo = np.maximum(lo, np.minimum(a, b))
        hi = np.minimum(hi, np.maximum(a, b))
    return lo, hi


# --------------------------------------------------------------------- the kernel
def segment_terms(P0: np.ndarray, P1: np.ndarray, centers: np.ndarray, radii: np.ndarray):
    """Distances and intersection counts of segments against circles, vectorized.

    Parameters
    ----------
    P0, P1 : ndarray, shape (..., 2)
        Segment ends.
    centers : ndarray, shape (M, 2)
    radii : ndarray, shape (M,)

    Returns
    -------
    dist : ndarray, shape (..., M)
        Exact distance of each circle centre to each segment.
    n_hits : ndarray of int, shape (..., M)
        Intersection points of each segment with each circle boundary (0, 1 or 2; a tangency
        counts 0).
    """
    d = P1 - P0  # (..., 2)
    w = P0[..., None, :] - centers  # (..., M, 2)
    a = np.einsum("...k,...k->...", d, d)[..., None]  # (..., 1)
    b = np.einsum("...mk,...k->...m", w, d)  # (..., M)
    ww = np.einsum("...mk,...mk->...m", w, w)
    a_safe = np.where(a > 0, a, 1.0)
    t = np.clip(-b / a_safe, 0.0, 1.0)
    dist = np.sqrt(np.maximum(ww + t * (2.0 * b + t * a), 0.0))
    disc = b * b - a * (ww - radii * radii)
    sq = np.sqrt(np.maximum(disc, 0.0))
    t1 = (-b - sq) / a_safe
    t2 = (-b + sq) / a_safe
    real = (disc > 0) & (a > 0)
    n_hits = (real & (t1 >= 0) & (t1 <= 1)).astype(np.int64) + (real & (t2 >= 0) & (t2 <= 1))
    return dist, n_hits


class SELineProblem(Problem):
    """The SE-line encoding of a World2D as a box-bounded problem.

    Parameters
    ----------
    world : World2D
    n_lines : int
        D, the number of perpendicular lines (decision variables).
    mu : float
        Intersection-penalty factor of ``L (1 + mu sum alpha)``.
    penalty : "depth" or "paper"
        The optimizer's cost: the paper's fitness plus ``depth_weight * violation`` (default),
        or the paper's fitness alone.
    depth_weight : float
        Cost per metre of penetration (``penalty="depth"``).
    init : "smooth" or "uniform"
        Where every optimizer starts (:meth:`initial_population`): smooth random paths, or
        offsets uniform in the box (white-noise zigzags, the plain reading of the paper).
    """

    def __init__(
        self,
        world,
        n_lines: int = 30,
        mu: float = MU_DEFAULT,
        penalty: str = PENALTY_DEFAULT,
        depth_weight: float = DEPTH_WEIGHT_DEFAULT,
        init: str = INIT_DEFAULT,
    ):
        if int(n_lines) != n_lines or n_lines < 1:
            raise InputError(f"path2d: n_lines must be a positive integer, got {n_lines!r}")
        if not (np.isfinite(mu) and mu >= 0):
            raise InputError(f"path2d: mu must be finite and >= 0, got {mu!r}")
        if penalty not in ("depth", "paper"):
            raise InputError(f"path2d: penalty must be 'depth' or 'paper', got {penalty!r}")
        if not (np.isfinite(depth_weight) and depth_weight >= 0):
            raise InputError(f"path2d: depth_weight must be finite and >= 0, got {depth_weight!r}")
        if init not in ("smooth", "uniform"):
            raise InputError(f"path2d: init must be 'smooth' or 'uniform', got {init!r}")
        self.world = world
        self.init = init
        self.n_lines = int(n_lines)
        self.mu = float(mu)
        self.penalty = penalty
        self.depth_weight = float(depth_weight)
        self.frame = SEFrame.from_points(world.start, world.goal)
        self.x_local = np.arange(1, self.n_lines + 1) * self.frame.length_m / (self.n_lines + 1)
        self.centers, self.radii = grown_circles(world)
        lo, hi = line_bounds(self.frame, self.x_local, world.bounds_min, world.bounds_max)
        # constants of the local-frame kernel (segment k runs from x'_k to x'_k + h)
        self._h = self.frame.length_m / (self.n_lines + 1)
        c_local = self.frame.to_local(self.centers).reshape(-1, 2)
        wx = np.concatenate([[0.0], self.x_local])[:, None] - c_local[:, 0]  # (K, M)
        self._bx = wx * self._h
        self._wx2 = wx * wx
        self._cy = c_local[:, 1]
        self._r2 = self.radii**2
        x0 = np.concatenate([[0.0], self.x_local])  # segment starts (K,)
        near = (x0[:, None] - self.radii <= c_local[:, 0]) & (
            c_local[:, 0] <= x0[:, None] + self._h + self.radii
        )
        self._k_near, self._j_near = np.nonzero(near)
        self._k_all, self._j_all = np.nonzero(np.ones_like(near))
        super().__init__(lo, hi, name=f"path2d:{world.name}")

    # ------------------------------------------------------------------ encoding
    def waypoints(self, X) -> np.ndarray:
        """Decision vectors ``(P, D)`` (or ``(D,)``) -> world waypoints ``(P, D + 2, 2)``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        P = X.shape[0]
        local = np.empty((P, self.n_lines + 2, 2))
        local[:, 0] = 0.0
        local[:, -1] = (self.frame.length_m, 0.0)
        local[:, 1:-1, 0] = self.x_local
        local[:, 1:-1, 1] = X
        W = self.frame.to_world(local)
        W[:, 0], W[:, -1] = self.frame.start, self.frame.goal  # pinned exactly
        return W

    def decode(self, x) -> np.ndarray:
        """One decision vector ``(D,)`` -> its waypoints ``(D + 2, 2)``."""
        return self.waypoints(x)[0]

    def encode(self, polyline) -> np.ndarray:
        """The offsets where a polyline from S to E first crosses each line, shape (D,).

        The inverse of :meth:`decode` on its own paths; used to seed the encoding optimum from
        the exact path.  The offsets are clipped to the bounds.
        """
        Q = self.frame.to_local(np.asarray(polyline, dtype=float).reshape(-1, 2))
        x, y = Q[:, 0], Q[:, 1]
        out = np.empty(self.n_lines)
        for i, xi in enumerate(self.x_local):
            s = np.nonzero((x[:-1] - xi) * (x[1:] - xi) <= 0)[0]
            if s.size == 0:
                raise ValueError(f"path2d: the polyline never reaches line {i + 1}")
            k = s[0]
            dx = x[k + 1] - x[k]
            f = 0.0 if dx == 0 else (xi - x[k]) / dx
            out[i] = y[k] + f * (y[k + 1] - y[k])
        return np.clip(out, self.lb, self.ub)

    # ---------------------------------------------------------------- seeding
    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Starting points of every optimizer, shape ``(n, D)``, inside the bounds.

        ``init="smooth"``: ``y'(s) = sum_{m=1..M} a_m sin(m pi s)`` at ``s = x' / |SE|`` with
        ``M = SMOOTH_HARMONICS`` and ``a_m ~ u U(-1, 1) A / m``, ``A`` = half the mean width of
        the lines' bounds and one scale ``u ~ U(0, 1)`` per path (so the population spans
        near-straight paths to wide detours), then clipped: short, smooth paths on both sides
        of every obstacle instead of zigzags whose length is many times |SE|.
        ``init="uniform"``: the box.
        """
        if self.init == "uniform":
            return self.lb + rng.random((n, self.n_var)) * self.width
        m = np.arange(1, SMOOTH_HARMONICS + 1)
        s = self.x_local / self.frame.length_m
        amp = 0.5 * float(np.mean(self.width)) / m
        A = rng.uniform(-1.0, 1.0, (n, m.size)) * amp * rng.random((n, 1))
        return np.clip(A @ np.sin(np.pi * m[:, None] * s[None, :]), self.lb, self.ub)

    # ---------------------------------------------------------------------- cost
    def _terms(self, X: np.ndarray, full: bool = True) -> dict[str, np.ndarray]:
        # Work in the SE frame: every segment advances by the same h along x', so the x' parts of
        # the segment-circle geometry are constants of the problem, computed once.  The cost only
        # needs the (segment, circle) pairs whose x' ranges overlap (any other pair is farther
        # apart than the radius); ``full`` evaluates every pair, for the exact minimum clearance.
        X = np.atleast_2d(X)
        P = X.shape[0]
        Y = np.zeros((P, self.n_lines + 2))
        Y[:, 1:-1] = X
        dy = np.diff(Y, axis=1)  # (P, K)
        h = self._h
        a = h * h + dy * dy  # (P, K), > 0
        length = np.sqrt(a).sum(axis=1)
        kk, jj = (self._k_all, self._j_all) if full else (self._k_near, self._j_near)
        if kk.size:
            dyk = dy[:, kk]
            wy = Y[:, kk] - self._cy[jj]  # (P, Q)
            b = self._bx[kk, jj] + wy * dyk  # w . d
            ww = self._wx2[kk, jj] + wy * wy  # |w|^2
            a2 = a[:, kk]
            t = np.clip(-b / a2, 0.0, 1.0)
            dist = np.sqrt(np.maximum(ww + t * (2.0 * b + t * a2), 0.0))
            disc = b * b - a2 * (ww - self._r2[jj])
            sq = np.sqrt(np.maximum(disc, 0.0))
            real = disc > 0
            t1 = (-b - sq) / a2
            t2 = (-b + sq) / a2
            n_int = (
                (real & (t1 >= 0) & (t1 <= 1)).sum(axis=1) + (real & (t2 >= 0) & (t2 <= 1)).sum(axis=1)
            ).astype(float)
            gap = dist - self.radii[jj]  # (P, Q), < 0 inside
            violation = np.maximum(-gap, 0.0).sum(axis=1)
            clearance = gap.min(axis=1) + self.world.safe_distance_m
        else:
            n_int = np.zeros(P)
            violation = np.zeros(P)
            clearance = np.full(P, np.inf)
        fitness = length * (1.0 + self.mu * n_int)
        cost = fitness + (self.depth_weight * violation if self.penalty == "depth" else 0.0)
        return {
            "cost": cost,
            "length_m": length,
            "n_intersections": n_int,
            "fitness_paper": fitness,
            "violation_m": violation,
            "min_clearance_m": clearance,
        }

    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        return self._terms(X, full=False)["cost"]

    def _evaluate_terms(self, X: np.ndarray) -> dict[str, np.ndarray]:
        return self._terms(X)

    # ------------------------------------------------------ smooth model (local search)
    def smooth_model(self, margin_m: float = 0.0):
        """Length and clearance constraints of one decision vector, with analytic gradients.

        Returns ``(length(x), grad(x), cons(x), cons_jac(x))`` where ``cons(x) (Q,) =
        dist(c_j, segment_k) - (r_j + d_s + margin_m)`` over the nearby (segment, circle)
        pairs (feasible when all are >= 0), for gradient-based local optimizers.
        """
        kk, jj = self._k_near, self._j_near
        h, D = self._h, self.n_lines

        def full(x):
            Y = np.zeros(D + 2)
            Y[1:-1] = x
            return Y

        def length(x):
            return float(np.sqrt(h * h + np.diff(full(x)) ** 2).sum())

        def grad(x):
            dy = np.diff(full(x))
            g = dy / np.sqrt(h * h + dy * dy)  # dL/d(dy_k)
            return g[:-1] - g[1:]

        def geometry(x):
            Y = full(x)
            dy = np.diff(Y)[kk]
            wy = Y[kk] - self._cy[jj]
            wx = self._bx[kk, jj] / h
            a = h * h + dy * dy
            t = np.clip(-(wx * h + wy * dy) / a, 0.0, 1.0)
            qx, qy = wx + t * h, wy + t * dy  # closest point - centre
            return t, qy, np.maximum(np.hypot(qx, qy), 1e-300)

        def cons(x):
            _, _, dist = geometry(x)
            return dist - (self.radii[jj] + margin_m)

        def cons_jac(x):
            t, qy, dist = geometry(x)
            J = np.zeros((kk.size, D + 2))
            rows = np.arange(kk.size)
            J[rows, kk] = (1.0 - t) * qy / dist
            J[rows, kk + 1] += t * qy / dist
            return J[:, 1:-1]

        return length, grad, cons, cons_jac


# --------------------------------------------------------------- independent check
def check_path(world, waypoints) -> dict[str, Any]:
    """Re-check a polyline with :mod:`worlds.geometry` (code independent of the cost kernel).

    Parameters
    ----------
    world : World2D
    waypoints : array_like, shape (n, 2)

    Returns
    -------
    dict
        ``length_m``, ``min_clearance_m`` (to the obstacles themselves), ``n_intersections``
        (with the circles grown by d_s) and ``feasible`` (``min_clearance_m >= d_s``).
    """
    from worlds import geometry

    W = np.asarray(waypoints, dtype=float).reshape(-1, 2)
    P0, P1 = W[:-1], W[1:]
    length = float(np.hypot(*(P1 - P0).T).sum())
    if not world.obstacles:
        return {"length_m": length, "min_clearance_m": float("inf"), "n_intersections": 0, "feasible": True}
    clear = np.asarray(geometry.segment_clearance_2d(world, P0, P1), dtype=float)
    C, R = grown_circles(world)
    n_int = int(np.asarray(geometry.segment_circle_intersections(P0, P1, C, R)).sum())
    min_clear = float(clear.min())
    return {
        "length_m": length,
        "min_clearance_m": min_clear,
        "n_intersections": n_int,
        "feasible": bool(min_clear >= world.safe_distance_m - FEAS_TOL_M),
    }


# ----------------------------------------------------------------- encoding optimum
@dataclass(frozen=True)
class EncodingOptimum:
    """The best path the D-line encoding reaches (local optimum seeded by the exact path).

    Attributes
    ----------
    length_m : float
        Length of the best feasible encoded path (``inf`` if none was found).
    x : ndarray, shape (D,)
    waypoints : ndarray, shape (D + 2, 2)
    feasible : bool
    """

    length_m: float
    x: np.ndarray
    waypoints: np.ndarray
    feasible: bool


def encoding_optimum(
    problem: SELineProblem, exact: ExactPath2D | None = None, maxiter: int = 300
) -> EncodingOptimum:
    """Optimise the encoding directly from the exact path's crossings with the lines.

    The waypoints start where the exact path crosses each perpendicular line; the chords of the
    exact path's arcs cut slightly into the circles, so SLSQP (scipy) then minimises the length
    subject to ``dist(c_j, segment_i) >= r_j + d_s`` for every segment and nearby circle (plus
    a margin of 1e-7 of |SE|), with analytic gradients, from that start.  The answer is a local
    optimum of the encoding in the exact path's homotopy class: an estimate (in practice tight)
    of the best the D-line encoding can reach.
    """
    from scipy.optimize import minimize as sp_minimize

    if exact is None:
        exact = shortest_path_world(problem.world)
    x0 = problem.encode(exact.polyline)
    margin = 1e-7 * problem.frame.length_m
    fun, jac, cons, cons_jac = problem.smooth_model(margin)
    constraints = [{"type": "ineq", "fun": cons, "jac": cons_jac}] if problem._k_near.size else []
    best = None
    x = x0
    for _ in range(3):
        res = sp_minimize(
            fun,
            x,
            jac=jac,
            method="SLSQP",
            bounds=list(zip(problem.lb, problem.ub)),
            constraints=constraints,
            options={"maxiter": maxiter, "ftol": 1e-12},
        )
        x = np.clip(res.x, problem.lb, problem.ub)
        terms = problem.evaluate_terms(x[None])
        feasible = bool(terms["min_clearance_m"][0] >= problem.world.safe_distance_m - FEAS_TOL_M)
        if feasible and (best is None or terms["length_m"][0] < best[0]):
            best = (float(terms["length_m"][0]), x.copy())
        if feasible and res.success:
            break
    if best is None:
        return EncodingOptimum(float("inf"), x, problem.decode(x), False)
    return EncodingOptimum(best[0], best[1], problem.decode(best[1]), True)


def polish(problem: SELineProblem, x, maxiter: int = 200) -> tuple[np.ndarray, int]:
    """Local refinement of an optimizer's answer: SLSQP on the length under the clearance
    constraints (analytic gradients, :meth:`SELineProblem.smooth_model`), from ``x``.

    The result is kept only if it is feasible and shorter (a feasible ``x`` never gets worse).
    Each function, gradient, constraint or Jacobian call of SLSQP costs about one path
    evaluation; the returned count is ``nfev + njev`` (calls of the length and its gradient;
    the constraint calls happen at the same points).

    Returns
    -------
    x : ndarray, shape (D,)
    n_evals : int
    """
    from scipy.optimize import minimize as sp_minimize

    x = np.asarray(x, dtype=float)
    fun, jac, cons, cons_jac = problem.smooth_model(1e-7 * problem.frame.length_m)
    constraints = [{"type": "ineq", "fun": cons, "jac": cons_jac}] if problem._k_near.size else []
    res = sp_minimize(
        fun,
        x,
        jac=jac,
        method="SLSQP",
        bounds=list(zip(problem.lb, problem.ub)),
        constraints=constraints,
        options={"maxiter": maxiter, "ftol": 1e-10},
    )
    n_evals = int(res.nfev + res.njev)
    new = np.clip(res.x, problem.lb, problem.ub)
    t = problem.evaluate_terms(np.vstack([x, new]))
    ok = t["min_clearance_m"] >= problem.world.safe_distance_m - FEAS_TOL_M
    if ok[1] and (not ok[0] or t["length_m"][1] < t["length_m"][0]):
        return new, n_evals
    return x, n_evals


# --------------------------------------------------------------------------- plans
@dataclass(frozen=True)
class Path2DPlan:
    """A planned 2D path with its references.

    Attributes
    ----------
    world : World2D
    waypoints : ndarray, shape (D + 2, 2)
        S .. E.
    length_m, min_clearance_m : float
    feasible : bool
        No segment closer than d_s to any obstacle (the independent check).
    fitness_paper : float
        ``L (1 + mu sum alpha)`` of the plan.
    n_intersections : int
    result : Result
        The optimizer run (history, evaluations, time, seed).
    n_lines, mu, penalty, depth_weight, init : the model's settings
    optimum : ExactPath2D or None
        The exact shortest path among the grown circles.
    encoding : EncodingOptimum or None
        The best the encoding reaches.
    hyper : dict
        Optimizer hyper-parameters.
    polish_evals : int or None
        Evaluations of the SLSQP polish (None: not polished).
    """

    world: Any
    waypoints: np.ndarray
    length_m: float
    min_clearance_m: float
    feasible: bool
    fitness_paper: float
    n_intersections: int
    result: Result
    n_lines: int
    mu: float
    penalty: str
    depth_weight: float
    init: str
    optimum: ExactPath2D | None = None
    encoding: EncodingOptimum | None = None
    hyper: dict = field(default_factory=dict)
    polish_evals: int | None = None
    polish_time_s: float = 0.0

    @property
    def wall_time_s(self) -> float:
        """The whole planning time: the optimizer and, when polished, the polish."""
        return float(self.result.wall_time_s + self.polish_time_s)

    @property
    def optimum_length_m(self) -> float | None:
        return None if self.optimum is None else self.optimum.length_m

    @property
    def gap_percent(self) -> float | None:
        if self.optimum is None or not np.isfinite(self.optimum.length_m):
            return None
        return 100.0 * (self.length_m - self.optimum.length_m) / self.optimum.length_m

    def to_plan(self) -> WaypointPlan:
        """The plan artifact (what ``plan.json`` holds, ``kind = "path2d"``)."""
        r = self.result
        enc = self.encoding
        opt = self.optimum
        info = {
            "n_iter": r.n_iter,
            "optimizer_evals": r.n_evals,
            "polish_evals": self.polish_evals,
            "stop_reason": r.stop_reason,
            "optimizer_wall_time_s": r.wall_time_s,
            "polish_wall_time_s": self.polish_time_s,
            "optimum_length_m": self.optimum_length_m,
            "gap_percent": self.gap_percent,
            "encoding_optimum_m": None if enc is None else enc.length_m,
            "encoding_gap_percent": (
                None
                if enc is None or opt is None or not np.isfinite(enc.length_m)
                else 100.0 * (enc.length_m - opt.length_m) / opt.length_m
            ),
            "encoding_optimum_waypoints": None if enc is None else enc.waypoints.tolist(),
            "optimum_path": None if opt is None else opt.to_dict(),
            "fitness_paper": self.fitness_paper,
            "n_intersections": self.n_intersections,
            "model": {
                "n_lines": self.n_lines,
                "mu": self.mu,
                "penalty": self.penalty,
                "depth_weight": self.depth_weight,
                "init": self.init,
                "safe_distance_m": self.world.safe_distance_m,
            },
            "hyper": self.hyper,
        }
        return WaypointPlan(
            world=self.world,
            waypoints=self.waypoints,
            length_m=self.length_m,
            min_clearance_m=self.min_clearance_m,
            feasible=bool(self.feasible),
            optimizer=r.optimizer,
            seed=r.seed,
            n_evals=r.n_evals + (self.polish_evals or 0),
            wall_time_s=self.wall_time_s,
            history=r.history,
            info=info,
        )

    def to_dict(self) -> dict[str, Any]:
        """The agreed ``plan.json`` content (``kind = "path2d"``)."""
        return self.to_plan().to_dict()


def plan_path2d(
    world,
    optimizer="ibso",
    evals: int | None = None,
    rng=None,
    n_lines: int = 30,
    *,
    mu: float = MU_DEFAULT,
    penalty: str = PENALTY_DEFAULT,
    depth_weight: float = DEPTH_WEIGHT_DEFAULT,
    init: str = INIT_DEFAULT,
    reference: bool = True,
    polish_result: bool = False,
    corridors=True,
    **hyper,
) -> Path2DPlan:
    """Plan a 2D path with the SE-line model.

    Parameters
    ----------
    world : World2D
    optimizer : str
        A registry name (``ibso``, ``pso``, ``abc``, ``gabc``, ``random``, ...).
    evals : int, optional
        Exact evaluation budget; :data:`DEFAULT_EVALS` when None.
    rng : int, numpy.random.Generator or None
        Same seed, same plan.
    n_lines : int
        D, the number of perpendicular lines.
    mu, penalty, depth_weight, init
        See :class:`SELineProblem`.
    reference : bool
        Also compute the exact optimum and the encoding optimum (not counted in the run's time).
    polish_result : bool
        Refine the optimizer's best path with :func:`polish` (SLSQP); its evaluations are
        reported in ``polish_evals`` and added to ``n_evals`` of the plan file.
    corridors : bool or CorridorSettings
        The corridor stages around the optimizer (:mod:`planner.paths.corridors2d`: graph
        seeds, Lamarckian shortening, niching, polish), on by default; ``False`` runs the plain
        optimizer (the paper's protocol).  The stages and their evaluations are recorded in
        ``hyper["corridors"]``.
    **hyper
        Optimizer hyper-parameters (``pop_size``, ``step0``, ``d0``, ``preset``, ...).
    """
    from planner import minimize
    from planner.optimizers.ibso import swarm_only

    if evals is None:
        evals = DEFAULT_EVALS
    if int(evals) != evals or evals < 1:
        raise InputError(f"path2d: evals must be a positive integer, got {evals!r}")
    gen, seed = normalize_rng(rng)
    hyper = swarm_only(optimizer, hyper)  # recorded in the plan as it ran
    problem = SELineProblem(world, n_lines, mu=mu, penalty=penalty, depth_weight=depth_weight, init=init)
    t0 = time.perf_counter()
    settings = _corridor_settings(corridors, polish_result)
    if settings is not None:
        from planner.paths.corridors2d import corridor_search

        cs = corridor_search(problem, optimizer, int(evals), rng=gen, settings=settings, **hyper)
        res, x, polish_evals = cs.result, cs.x, cs.polish_evals
        polish_result = settings.polish
        hyper = {**hyper, "corridors": {**settings.to_dict(), "stages": cs.stages}}
    else:
        res = minimize(problem, optimizer, int(evals), rng=gen, **hyper)
    if seed is not None:  # minimize saw a Generator; record the integer seed the user gave
        res = _with_seed(res, seed)
    log.info(
        "path2d: %s on %s, %d evaluations in %.2f s",
        res.optimizer,
        world.name,
        res.n_evals,
        time.perf_counter() - t0,
    )
    polish_s = 0.0
    if settings is None:
        x = res.x
        polish_evals = 0
        if polish_result:
            t1 = time.perf_counter()
            x, polish_evals = polish(problem, x)
            polish_s = time.perf_counter() - t1
    W = problem.decode(x)
    terms = problem.evaluate_terms(x[None])
    check = check_path(world, W)
    optimum = enc = None
    if reference:
        optimum = shortest_path_world(world)
        enc = encoding_optimum(problem, optimum)
    return Path2DPlan(
        world=world,
        waypoints=W,
        length_m=check["length_m"],
        min_clearance_m=check["min_clearance_m"],
        feasible=check["feasible"],
        fitness_paper=float(terms["fitness_paper"][0]),
        n_intersections=int(check["n_intersections"]),
        result=res,
        n_lines=problem.n_lines,
        mu=problem.mu,
        penalty=penalty,
        depth_weight=problem.depth_weight,
        init=init,
        optimum=optimum,
        encoding=enc,
        hyper=dict(hyper),
        polish_evals=polish_evals if polish_result else None,
        polish_time_s=polish_s,
    )


def _corridor_settings(corridors, polish_result: bool):
    """``True`` / ``False`` / settings -> CorridorSettings or None (the plain optimizer)."""
    if corridors is False or corridors is None:
        return None
    from dataclasses import replace

    from planner.paths.corridors2d import CorridorSettings

    s = CorridorSettings() if corridors is True else corridors
    if not isinstance(s, CorridorSettings):
        raise InputError(
            f"path2d: corridors must be True, False or CorridorSettings, got {type(corridors).__name__}"
        )
    return replace(s, polish=True) if polish_result else s


def _with_seed(res: Result, seed: int) -> Result:
    from dataclasses import replace

    return replace(res, seed=seed)


def write_plan2d(
    plan: Path2DPlan, out_dir, command_args: dict | None = None, files: tuple[str, ...] | list[str] = ()
) -> Path:
    """Write ``out_dir/plan.json`` and ``manifest.json`` (listing ``plan.json`` and ``files``,
    e.g. the figures the command drew with :func:`planner.plotting.path2d.save_plan_figures`).

    Returns
    -------
    Path
        The plan file.
    """
    from kernel.cli import write_manifest

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError(f"path2d: output {out} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    path = plan.to_plan().save(out / "plan.json")
    write_manifest(
        out,
        "ibso plan path2d",
        command_args or {},
        seed=plan.result.seed,
        extra={"files": ["plan.json", *files]},
    )
    return path
