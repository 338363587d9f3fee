"""3D UAV paths as cubic B-splines over peak/threat worlds: encoding, cost, certification, plans.

Reference: Lyu, Mo, Yue, Hong, "An improved beetle swarm optimization algorithm for path
planning", J. Intelligent & Fuzzy Systems (DOI 10.3233/JIFS-224163), section on 3D path planning
(Eq. 16-18, 32-34): the path is a cubic clamped uniform B-spline, ``f_v`` the length of the sampled
curve, ``d_min`` the minimum distance to terrain and threats, the cost infinite when
``d_min < d_s``.

Encoding
    The decision vector holds ``n`` interior control points ``(x_1, y_1, z_1, ..., x_n, y_n, z_n)``
    inside the world box; start and goal are pinned as the first and last control points.  By the
    convex-hull property the whole curve stays in the box.  :meth:`Path3DProblem.encode` is the
    inverse map (control polygon -> decision vector) used for seeding and round trips.

Cost (what optimizers see)
    ``F = L + w_area * A / d_s + w_max * V_max (+ w_alt * altitude + w_smooth * smoothness)``
    where ``L`` is the length of the sampled curve, and with ``c_j`` a per-interval clearance
    estimate on the optimizer's sampling (``c_j = min(d_j, d_{j+1}) - ell_j^2 / (8 R)``, a
    second-order allowance for the dip between two samples ``ell_j`` apart with curvature radius
    ``R``), the violation ``v_j = max(0, d_s + margin - c_j)``, ``A = sum_j v_j ell_j`` and
    ``V_max = max_j v_j``.  The max term is an exact penalty: with ``w_max`` above the Lagrange
    multiplier of the clearance constraint the penalised optimum is feasible.

Feasibility (what may be reported as feasible: the paper's "infinite when d_min < d_s")
    :func:`certify` proves ``clearance >= d_s`` for *every* point of the curve.  Clearance is
    1-Lipschitz in space, so a point at arc distance ``a`` from sample ``j`` and ``ell - a`` from
    sample ``j + 1`` has clearance ``>= max(d_j - a, d_{j+1} - (ell - a)) >= (d_j + d_{j+1} - ell)
    / 2``.  The arc length ``ell`` of the piece between parameters ``u_j`` and ``u_{j+1}`` is
    bounded by ``(u_{j+1} - u_j) max |Q_i|`` over the derivative control points ``Q_i`` active on
    that knot span (convex hull of the derivative curve), and by the length of the piece's
    Bezier control polygon ``C(u_j), C(u_j) + du C'(u_j) / 3, C(u_{j+1}) - du C'(u_{j+1}) / 3,
    C(u_{j+1})`` (a cubic piece is never longer than its control polygon); the smaller bound is
    used, and samples are placed per knot span by its own speed bound.  Intervals whose bound is below ``d_s``
    are bisected until proven, or until a sample below ``d_s`` disproves feasibility (or a depth
    limit is hit: then the path is *not* reported feasible).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import numpy as np

from kernel.files import InputError
from planner.core.problem import Problem
from planner.core.result import History
from planner.paths.bspline import ClampedBSpline, basis_matrix, polyline_length
from planner.paths.plan import BSplinePlan
from planner.paths.seeds3d import CorridorMixin
from worlds.model import World3D

__all__ = [
    "Path3DProblem",
    "Certificate",
    "certify",
    "PathPlan",
    "plan_path",
    "write_plan",
    "DEFAULT_N_CTRL",
    "DEFAULT_EVALS",
    "plan_curve",
]

log = logging.getLogger(__name__)

#: interior control points (chosen by measurement, see scripts/bench_path3d.py, README section)
DEFAULT_N_CTRL = 3
#: default evaluation budget of :func:`plan_path`
DEFAULT_EVALS = 3000
DEGREE = 3
CLEARANCE_TOL_M = 1e-3  # accuracy of worlds.geometry.clearance for terrain


def _clearance(world, points: np.ndarray, max_distance: float | None = None) -> np.ndarray:
    """Signed clearance ``(N,)`` of ``points (N, 3)``; values ``>= max_distance`` may be lower
    bounds of the true clearance (never above it), values below it are exact."""
    from worlds import geometry

    return geometry.clearance(world, points, max_distance=max_distance)


def _check_world(world) -> World3D:
    if not isinstance(world, World3D):
        raise InputError(f"path3d: world must be a World3D, got {type(world).__name__}")
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    for name in ("start", "goal"):
        p = np.asarray(getattr(world, name), float)
        if np.any(p < lo) or np.any(p > hi):
            raise InputError(f"world {world.name!r}: field {name} {tuple(p)} lies outside the box")
    return world


class Path3DProblem(Problem):
    """The 3D B-spline path problem over one world.

    Parameters
    ----------
    world : World3D
    n_ctrl : int or None
        Interior control points ``n`` (``n_var = 3 n``); default :data:`DEFAULT_N_CTRL`.
    spacing_m : float or None
        Target sample spacing along the curve during optimization (default ``d_s``, between 2
        and 10 m); the number of samples is fixed per problem from
        ``1.3 |goal - start| / spacing``.
    margin_m : float
        Extra clearance the optimizer aims for beyond ``d_s``.
    curvature_radius_m : float
        ``R`` of the second-order dip allowance between samples.
    w_area, w_max : float
        Penalty weights of the violation terms.
    w_altitude, w_smooth : float
        Weights of the optional terms (off by default): mean altitude above the box floor (m)
        and the integral of squared curvature ``int |C''|^2 du / L^3`` scaled to metres.
    seeding : {"lifted", "uniform"}
        Initial populations: ``lifted`` puts half of them on the start-goal line bent sideways
        and lifted above the terrain at random (the optimizer still does the work), the other
        half uniform in the box; ``uniform`` samples the box only.
    clearance : {"field", "exact"}
        What the cost uses: ``field`` (default) is :class:`worlds.field.ClearanceField`, a
        terrain distance field with threats in closed form (millions of points/s, error bound
        in its docstring), built once per world; ``exact`` is :func:`worlds.geometry.clearance`.
        Either way only :func:`certify` (exact) decides feasibility.
    field_options : dict or None
        Keyword arguments of :func:`worlds.field.field_for` (``spacing_m``, ``cap_m``).
    """

    def __init__(
        self,
        world: World3D,
        n_ctrl: int | None = None,
        spacing_m: float | None = None,
        margin_m: float = 0.1,
        curvature_radius_m: float = 20.0,
        w_area: float = 10.0,
        w_max: float = 100.0,
        w_altitude: float = 0.0,
        w_smooth: float = 0.0,
        seeding: str = "lifted",
        clearance: str = "field",
        field_options: dict | None = None,
    ):
        self.world = _check_world(world)
        n = DEFAULT_N_CTRL if n_ctrl is None else int(n_ctrl)
        if n < 2:
            raise InputError(f"path3d: n_ctrl must be >= 2 interior control points, got {n}")
        if seeding not in ("lifted", "uniform"):
            raise InputError(f"path3d: seeding must be 'lifted' or 'uniform', got {seeding!r}")
        if clearance not in ("field", "exact"):
            raise InputError(f"path3d: clearance must be 'field' or 'exact', got {clearance!r}")
        self.clearance = clearance
        self.field = None
        if clearance == "field":
            from worlds.field import field_for

            self.field = field_for(world, **(field_options or {}))
        self.n_ctrl = n
        self.lo = np.asarray(world.bounds_min, float)
        self.hi = np.asarray(world.bounds_max, float)
        super().__init__(np.tile(self.lo, n), np.tile(self.hi, n), name=f"path3d-{world.name}")
        self.start = np.asarray(world.start, float)
        self.goal = np.asarray(world.goal, float)
        self.d_s = float(world.safe_distance_m)
        self.spline = ClampedBSpline(n + 2, DEGREE)
        d_line = float(np.linalg.norm(self.goal - self.start))
        self.spacing_m = float(spacing_m) if spacing_m else min(10.0, max(self.d_s, 2.0))
        per_span = max(2, int(np.ceil(1.3 * d_line / self.spacing_m / self.spline.n_spans)))
        self.u = self.spline.params(per_span)
        self.B = self.spline.design(self.u)
        self.B2 = self.spline.design(self.u, deriv=2)
        self.margin_m = float(margin_m)
        self.curvature_radius_m = float(curvature_radius_m)
        self.w_area, self.w_max = float(w_area), float(w_max)
        self.w_altitude, self.w_smooth = float(w_altitude), float(w_smooth)
        self.seeding = seeding
        #: evaluations counted by this problem, and the count at the first candidate with no
        #: sampled violation (a diagnostic for benchmarks; certification decides feasibility)
        self.n_evaluated = 0
        self.evals_to_feasible: int | None = None

    # ------------------------------------------------------------------ encoding
    def decode(self, X) -> np.ndarray:
        """Control polygons, start and goal included.

        Parameters
        ----------
        X : array_like, shape (S, 3 n) or (3 n,)

        Returns
        -------
        ctrl : ndarray, shape (S, n + 2, 3) or (n + 2, 3)
        """
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X = np.atleast_2d(X)
        inner = X.reshape(X.shape[0], self.n_ctrl, 3)
        S = X.shape[0]
        ctrl = np.concatenate(
            [np.broadcast_to(self.start, (S, 1, 3)), inner, np.broadcast_to(self.goal, (S, 1, 3))], axis=1
        )
        return ctrl[0] if single else ctrl

    def encode(self, ctrl) -> np.ndarray:
        """Inverse of :meth:`decode`: interior control points, clipped into the box.

        Parameters
        ----------
        ctrl : array_like, shape (S, n + 2, 3) or (n + 2, 3)

        Returns
        -------
        X : ndarray, shape (S, 3 n) or (3 n,)
        """
        ctrl = np.asarray(ctrl, dtype=float)
        if ctrl.shape[-2:] != (self.n_ctrl + 2, 3):
            raise ValueError(
                f"{self.name}: expected control polygons of shape "
                f"(..., {self.n_ctrl + 2}, 3), got {ctrl.shape}"
            )
        inner = np.clip(ctrl[..., 1:-1, :], self.lo, self.hi)
        return inner.reshape(ctrl.shape[:-2] + (3 * self.n_ctrl,))

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """An initial population, shape ``(n, n_var)`` (see ``seeding``)."""
        U = self.lb + rng.random((n, self.n_var)) * self.width
        if self.seeding == "uniform" or n < 2:
            return U
        k = n // 2
        s = np.linspace(0.0, 1.0, self.n_ctrl + 2)[1:-1]
        line = self.start + s[:, None] * (self.goal - self.start)  # (n, 3)
        d = self.goal - self.start
        side = np.array([-d[1], d[0], 0.0])
        side /= max(np.linalg.norm(side), 1e-12)
        span = float(np.linalg.norm(d))
        bend = rng.normal(0.0, 0.25 * span, (k, 1)) * np.sin(np.pi * s)[None, :]
        wiggle = rng.normal(0.0, 0.05 * span, (k, self.n_ctrl, 3))
        P = line[None] + bend[..., None] * side + wiggle
        from worlds import geometry

        ground = geometry.terrain_height(
            self.world, np.clip(P[..., :2].reshape(-1, 2), self.lo[:2], self.hi[:2])
        )
        lift = rng.uniform(0.0, 1.0, (k, 1)) * (self.hi[2] - ground.reshape(k, self.n_ctrl))
        P[..., 2] = (
            np.maximum(P[..., 2], ground.reshape(k, self.n_ctrl) + self.d_s)
            + rng.uniform(0.0, 0.3, (k, 1)) * lift
        )
        U[:k] = np.clip(P, self.lo, self.hi).reshape(k, -1)
        return U

    # ---------------------------------------------------------------------- cost
    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        return self._terms(X)["cost"]

    def _evaluate_terms(self, X: np.ndarray) -> dict[str, np.ndarray]:
        return self._terms(X)

    def _terms(self, X: np.ndarray) -> dict[str, np.ndarray]:
        ctrl = self.decode(X)  # (S, n + 2, 3)
        pts = self.B @ ctrl  # (S, m, 3)
        S, m, _ = pts.shape
        seg = np.linalg.norm(np.diff(pts, axis=1), axis=2)  # (S, m - 1)
        length = seg.sum(axis=1)
        dip = seg**2 / (8.0 * self.curvature_radius_m)
        # clearance matters only below the violation threshold plus the largest dip allowance
        if self.field is not None:
            d = self.field.clearance(pts.reshape(-1, 3)).reshape(S, m)
        else:
            cap = self.d_s + self.margin_m + float(dip.max(initial=0.0)) + 1.0
            d = _clearance(self.world, pts.reshape(-1, 3), max_distance=cap).reshape(S, m)
        c = np.minimum(d[:, 1:], d[:, :-1]) - dip
        v = np.maximum(0.0, self.d_s + self.margin_m - c)
        area = (v * seg).sum(axis=1)
        vmax = v.max(axis=1)
        cost = length + self.w_area * area / max(self.d_s, 1.0) + self.w_max * vmax
        terms = {
            "length": length,
            "violation": np.maximum(0.0, self.d_s - d.min(axis=1)),
            "violation_area": area,
            "min_clearance": d.min(axis=1),
        }
        if self.w_altitude or self.w_smooth:
            altitude = (pts[..., 2] - self.lo[2]).mean(axis=1)
            acc = self.B2 @ ctrl
            smooth = np.einsum("smk,smk->sm", acc, acc).mean(axis=1) / np.maximum(length, 1e-9) ** 3
            cost = cost + self.w_altitude * altitude + self.w_smooth * smooth
            terms["altitude"], terms["smoothness"] = altitude, smooth
        terms["cost"] = cost
        if self.evals_to_feasible is None:
            ok = np.flatnonzero(terms["violation"] == 0)
            if ok.size:
                self.evals_to_feasible = self.n_evaluated + int(ok[0]) + 1
        self.n_evaluated += S
        return terms


class CorridorProblem(CorridorMixin, Path3DProblem):
    """:class:`Path3DProblem` with corridor seeds and an archive of what was evaluated (the
    ``seeds`` and ``multistart`` stages, :mod:`planner.paths.seeds3d`)."""


# --------------------------------------------------------------------------- certification
def _piece_arc_bound(u: np.ndarray, pts: np.ndarray, dp: np.ndarray, speed: np.ndarray, m: int) -> np.ndarray:
    """Upper bound of the arc length between consecutive samples (each pair within one knot
    span): the smaller of the span's speed bound times ``du`` and the length of the piece's
    Bezier control polygon (from the end points and end derivatives)."""
    du = np.diff(u)
    span = np.minimum(((u[:-1] + u[1:]) * (m / 2.0)).astype(int), m - 1)  # midpoints: inside
    third = (du / 3.0)[:, None]
    b1 = pts[:-1] + third * dp[:-1]
    b2 = pts[1:] - third * dp[1:]
    poly = (
        np.linalg.norm(b1 - pts[:-1], axis=1)
        + np.linalg.norm(b2 - b1, axis=1)
        + np.linalg.norm(pts[1:] - b2, axis=1)
    )
    return np.minimum(du * speed[span], poly * (1.0 + 1e-9))


@dataclass(frozen=True)
class Certificate:
    """Dense clearance check of one curve.

    Attributes
    ----------
    feasible : bool
        ``True`` only when every point of the curve is proven to have clearance ``>= d_s``.
    min_clearance_m : float
        Smallest clearance at the final samples (an upper bound of the true minimum).
    lower_bound_m : float
        Proven lower bound of the clearance along the whole curve.
    u : ndarray, shape (m,)
        Final parameters (sorted).
    points : ndarray, shape (m, 3)
    clearance : ndarray, shape (m,)
        Exact where below ``d_s + 2 spacing_m + 1 m``; above it a lower bound (at least that
        value), unless every sample is that far (then all exact).
    length_m : float
        Length of the final sampled curve.
    n_refine : int
        Bisection levels used.
    """

    feasible: bool
    min_clearance_m: float
    lower_bound_m: float
    u: np.ndarray
    points: np.ndarray
    clearance: np.ndarray
    length_m: float
    n_refine: int


def certify(
    world: World3D, ctrl, spacing_m: float = 2.0, max_levels: int = 40, tol_m: float = CLEARANCE_TOL_M
) -> Certificate:
    """Prove (or disprove) ``clearance >= d_s`` along the whole B-spline (see the module text).

    Parameters
    ----------
    world : World3D
    ctrl : array_like, shape (n_ctrl, 3)
        Control polygon, start and goal included.
    spacing_m : float
        Initial sample spacing bound along the curve.
    max_levels : int
        Bisection depth limit.
    tol_m : float
        Accuracy of the clearance function (subtracted from every bound).

    Returns
    -------
    Certificate
    """
    ctrl = np.asarray(ctrl, dtype=float)
    spline = ClampedBSpline(ctrl.shape[0], DEGREE)
    d_s = float(world.safe_distance_m)
    speed = spline.speed_bound_per_span(ctrl)  # (n_spans,)
    m = spline.n_spans
    # each knot span gets as many equal steps as its own speed bound needs (knots included)
    per = np.maximum(1, np.ceil(speed / m / spacing_m)).astype(int)
    u = np.concatenate([np.linspace(j / m, (j + 1) / m, per[j] + 1)[:-1] for j in range(m)] + [np.ones(1)])
    # exact below ``cap``, a lower bound >= cap above: an interval with one end >= cap and the
    # other >= d_s keeps (cap + d_s - arc) / 2 >= d_s, so far samples need no exact value
    cap = d_s + 2.0 * spacing_m + 1.0 + tol_m
    pts, dp = spline.evaluate(ctrl, u), spline.evaluate(ctrl, u, deriv=1)
    d = _clearance(world, pts, max_distance=cap)
    level = 0
    while True:
        lb = (d[:-1] + d[1:] - _piece_arc_bound(u, pts, dp, speed, m)) / 2 - tol_m
        bad = lb < d_s
        if not bad.any() or d.min() < d_s or level >= max_levels:
            break
        mid = (u[:-1][bad] + u[1:][bad]) / 2
        p_mid = spline.evaluate(ctrl, mid)
        d_mid = _clearance(world, p_mid, max_distance=cap)
        u = np.concatenate([u, mid])
        order = np.argsort(u, kind="stable")
        u = u[order]
        d = np.concatenate([d, d_mid])[order]
        pts = np.concatenate([pts, p_mid])[order]
        dp = np.concatenate([dp, spline.evaluate(ctrl, mid, deriv=1)])[order]
        level += 1
    if d.min() >= cap:  # every sample far from everything: the smallest value exactly
        d = _clearance(world, pts)
    feasible = bool(d.min() >= d_s and not bad.any())
    return Certificate(
        feasible=feasible,
        min_clearance_m=float(d.min()),
        lower_bound_m=float(min(lb.min(), d.min())),
        u=u,
        points=pts,
        clearance=d,
        length_m=float(polyline_length(pts)),
        n_refine=level,
    )


# ---------------------------------------------------------------------------------- plans
@dataclass(frozen=True)
class PathPlan:
    """A planned 3D path and how it was obtained.

    Attributes
    ----------
    world : World3D
    control_points : ndarray, shape (n_ctrl + 2, 3)
        Start and goal included.
    knots : ndarray, shape (n_ctrl + 6,)
    degree : int
    length_m : float
        Arc length (Gauss-Legendre on every span).
    min_clearance_m, clearance_lower_bound_m : float
        From :func:`certify`.
    feasible : bool
        Proven clearance ``>= d_s`` along the whole curve.
    optimizer : str
    seed : int or None
    n_evals : int
    wall_time_s : float
    history : History
    terms : dict
        Named cost terms of the best decision vector (optimizer's sampling).
    extra : dict
        Hyper-parameters, evaluations to best, stop reason, sampling.
    """

    world: World3D
    control_points: np.ndarray
    knots: np.ndarray
    degree: int
    length_m: float
    min_clearance_m: float
    clearance_lower_bound_m: float
    feasible: bool
    optimizer: str
    seed: int | None
    n_evals: int
    wall_time_s: float
    history: History
    terms: dict[str, float] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def to_plan(self) -> BSplinePlan:
        """The plan artifact (what ``plan.json`` holds and verification flies)."""
        return BSplinePlan(
            world=self.world,
            control_points=self.control_points,
            knots=self.knots,
            degree=int(self.degree),
            length_m=self.length_m,
            min_clearance_m=self.min_clearance_m,
            clearance_lower_bound_m=self.clearance_lower_bound_m,
            feasible=bool(self.feasible),
            optimizer=self.optimizer,
            seed=self.seed,
            n_evals=int(self.n_evals),
            wall_time_s=float(self.wall_time_s),
            history=self.history,
            info={
                "safe_distance_m": float(self.world.safe_distance_m),
                "terms": {k: float(v) for k, v in self.terms.items()},
                **self.extra,
            },
        )

    def curve(self, u) -> np.ndarray:
        """Points of the path at parameters ``u (m,)`` -> ``(m, 3)``."""
        return self.to_plan().curve(u)

    def to_dict(self) -> dict[str, Any]:
        return self.to_plan().to_dict()


def plan_curve(plan, u) -> np.ndarray:
    """Points of a plan's curve at ``u (m,)`` in [0, 1] -> ``(m, 3)`` (a :class:`BSplinePlan`,
    a :class:`PathPlan` or a ``plan.json`` dict)."""
    if isinstance(plan, (BSplinePlan, PathPlan)):
        return plan.curve(u)
    ctrl = np.asarray(plan["control_points"], float)
    return basis_matrix(u, np.asarray(plan["knots"], float), int(plan["degree"])) @ ctrl


def plan_path(
    world: World3D,
    optimizer="ibso",
    evals: int | None = None,
    rng=None,
    n_ctrl: int | None = None,
    problem_options: dict | None = None,
    problem: Path3DProblem | None = None,
    stages=None,
    **hyper,
) -> PathPlan:
    """Plan a 3D path over ``world`` with a registry optimizer.

    Parameters
    ----------
    world : World3D
    optimizer : str
        Registry name (``ibso``, ``pso``, ``aco-r``, ...).
    evals : int, Termination or None
        Exact evaluation budget (default :data:`DEFAULT_EVALS`), or any termination
        (e.g. ``Termination(max_iter=50)`` for the paper's protocol).
    rng : int, numpy.random.Generator or None
        Same seed, same plan.
    n_ctrl : int or None
        Interior control points.
    problem_options : dict or None
        Keyword arguments of :class:`Path3DProblem` (spacing, margin, weights, seeding).
    problem : Path3DProblem or None
        A ready problem over ``world`` (e.g. a subclass with more pinned control points, as
        mission legs use); ``n_ctrl`` and ``problem_options`` are then ignored, and so are the
        stages (they would not keep the problem's own pins).
    stages : iterable of str or None
        Named stages around the global search (:mod:`planner.paths.refine3d`, default
        :data:`~planner.paths.refine3d.DEFAULT_STAGES` without ``problem``, none with one;
        ``()`` is the search alone).  Each is certified and reported in ``extra["stages"]``.
    **hyper
        Optimizer hyper-parameters (``pop_size``, ``preset``, ...).

    Returns
    -------
    PathPlan
    """
    from planner import minimize
    from planner.optimizers.base import normalize_rng
    from planner.optimizers.ibso import swarm_only
    from planner.paths import refine3d

    budget = _budget(evals)
    t0 = time.perf_counter()
    problem, stages = _search_problem(world, n_ctrl, problem_options, problem, stages)
    gen, seed = normalize_rng(rng)
    hyper = swarm_only(optimizer, hyper)  # recorded in the plan as it ran
    c0 = time.process_time()
    res = minimize(problem, optimizer, budget, rng=gen, **hyper)
    search = {
        "name": "search",
        "wall_time_s": time.perf_counter() - t0,
        "cpu_time_s": time.process_time() - c0,
        "n_ctrl": problem.n_ctrl,
        "length_m": float(problem.spline.arc_length(problem.decode(res.x), 16)),
        "seed_evals": getattr(problem, "n_seed_evals", 0),
        "seeds": getattr(problem, "seed_labels", []),
    }
    others = (
        cast(CorridorProblem, problem).corridor_starts(refine3d.N_CORRIDORS, refine3d.DEFAULT_LEVELS[0])
        if "multistart" in stages
        else ()
    )
    ctrl, reports, cert = refine3d.run_stages(
        world, problem.decode(res.x), certify, stages, others, field=getattr(problem, "field", None)
    )
    if not cert.feasible:
        log.info(
            "path3d: the best path is NOT feasible: clearance %.3f m < d_s = %.3f m (or not provable)",
            cert.min_clearance_m,
            problem.d_s,
        )
    stage_dicts = [search] + [r.to_dict() for r in reports]
    extra = {"hyper": dict(hyper), "problem_options": dict(problem_options or {})}
    return _path_plan(
        world, problem, res, ctrl, cert, optimizer, seed, time.perf_counter() - t0, stage_dicts, extra
    )


def _budget(evals):
    """The search's termination: :data:`DEFAULT_EVALS`, a positive evaluation count or any
    :class:`~planner.core.termination.Termination`."""
    from planner.core.termination import Termination

    evals = DEFAULT_EVALS if evals is None else evals
    if isinstance(evals, Termination):
        return evals
    if isinstance(evals, bool) or not isinstance(evals, (int, np.integer)) or evals < 1:
        raise InputError(f"path3d: evals must be a positive integer, got {evals!r}")
    return int(evals)


def _search_problem(world, n_ctrl, problem_options, problem, stages) -> tuple[Path3DProblem, tuple]:
    """The problem the search runs on and the stages around it (see :func:`plan_path`)."""
    from planner.paths import refine3d

    if problem is None:
        stages = refine3d.check_stages(refine3d.DEFAULT_STAGES if stages is None else stages)
        problem = CorridorProblem(world, n_ctrl=n_ctrl, seeds="seeds" in stages, **(problem_options or {}))
        return problem, stages
    if stages:
        raise InputError(
            "path3d: stages cannot be combined with a given problem (they would "
            "not keep its own pinned control points)"
        )
    return problem, ()


def _path_plan(world, problem, res, ctrl, cert, optimizer, seed, wall, stages, extra) -> PathPlan:
    """The :class:`PathPlan` of the final control polygon ``ctrl`` and its certificate."""
    spline = (
        problem.spline if ctrl.shape[0] == problem.n_ctrl + 2 else type(problem.spline)(ctrl.shape[0], DEGREE)
    )
    return PathPlan(
        world=world,
        control_points=ctrl,
        knots=spline.knots.copy(),
        degree=DEGREE,
        length_m=float(spline.arc_length(ctrl, 16)),
        min_clearance_m=cert.min_clearance_m,
        clearance_lower_bound_m=cert.lower_bound_m,
        feasible=cert.feasible,
        optimizer=res.optimizer or str(optimizer),
        seed=seed,
        n_evals=res.n_evals,
        wall_time_s=wall,
        history=res.history,
        terms=dict(res.terms),
        extra={
            "n_ctrl": ctrl.shape[0] - 2,
            "search_n_ctrl": problem.n_ctrl,
            "stages": stages,
            **extra,
            "evals_to_best": int(res.evals_to_best),
            "evals_to_feasible": problem.evals_to_feasible,
            "iter_to_best": int(res.iter_to_best),
            "n_iter": int(res.n_iter),
            "stop_reason": res.stop_reason,
            "best_cost": float(res.f),
            "optimizer_samples": int(problem.u.size),
            "certificate_samples": int(cert.u.size),
            "sampled_length_m": cert.length_m,
        },
    )


def write_plan(plan: PathPlan, out_dir) -> Path:
    """Write ``out_dir/plan.json``; returns its path (the commands draw the figures:
    :func:`planner.plotting.path3d.save_plan_figures`)."""
    return plan.to_plan().save(Path(out_dir) / "plan.json")
