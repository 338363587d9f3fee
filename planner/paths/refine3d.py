"""Stages after the global search: coarse-to-fine control points and a constrained local polish.

References: Nocedal, J. & Wright, S. J. (2006). Numerical Optimization, 2nd ed., Springer
(L-BFGS, section 7.2; the augmented Lagrangian for inequalities, section 17.4); de Boor, C. (1978). A Practical Guide to
Splines (B-spline refinement: a spline space with more uniform knots nearly contains the
coarser curve, and a least-squares fit on dense samples finds it).

Polish (:func:`polish`)
    A local problem on the interior control points ``P`` of one clamped uniform cubic B-spline:
    minimise the length of the curve sampled at spacing ``<= spacing_m`` subject to
    ``d(C(u_j)) >= d_s + margin_m`` at every sample ``u_j``.  The length gradient is
    ``B^T (t_{j-1} - t_j)`` (unit chord directions ``t``); the constraint gradient is
    ``B_j n_j`` with ``n_j = (p_j - foot_j) / |p_j - foot_j|`` the clearance gradient given by the
    nearest obstacle point (the foot point of :func:`worlds.geometry.clearance_details`).  An
    augmented Lagrangian (a few rounds, each an L-BFGS minimisation) solves it from the current
    polygon; samples farther than ``d_s + margin + 2 spacing + 1 m`` from every obstacle are not
    re-evaluated while the Lipschitz bound keeps them there.  The margin covers the dip of the curve between samples
    (``ell^2 / (8 R)``, 0.1 m at 4 m spacing and R = 20 m); the certification afterwards decides.

Refine (:func:`refit`)
    The curve with ``n`` interior control points is fitted by least squares with ``n' > n``
    (warm start of the next polish level); the fit moves the curve by a few centimetres at most
    and the polish that follows restores the constraint.

Stages (:func:`run_stages`)
    Every stage starts from the previous stage's curve and is kept when it is no longer and its
    own sampled check passed; then the kept curves are certified by the exact rule
    (:func:`planner.paths.path3d.certify`) from the last to the first, and the last one proven
    feasible is the result (stages after it are reported as rejected), so a stage can only
    improve a feasible plan, and the exact rule runs about once per plan.  Each stage's CPU and wall
    time, length and verdict go into the plan (``stages``).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from planner.paths.bspline import ClampedBSpline

__all__ = [
    "polish",
    "refit",
    "check_stages",
    "StageReport",
    "run_stages",
    "STAGES",
    "DEFAULT_STAGES",
    "DEFAULT_LEVELS",
]

log = logging.getLogger(__name__)

DEGREE = 3
#: stages that :func:`run_stages` knows (in the order they run)
STAGES = ("seeds", "polish", "multistart", "refine")
#: stages run by default: ``polish`` is off (on the 40-world set, once ``multistart`` and
#: ``refine`` run, adding it changed no length measurably, paired by seed: worse on 4 worlds,
#: better on 3, for 0.07 s more CPU median; ``results/path3d/set``, docs/path3d.md)
DEFAULT_STAGES = ("seeds", "multistart", "refine")
#: how many distinct corridors ``multistart`` polishes (the search's best included)
N_CORRIDORS = 3
#: a multi-start screening stops after its first round when its curve is longer than the best
#: screened so far by this fraction (it would only lengthen in the second)
SCREEN_GIVE_UP = 0.05
#: interior control points of the coarse-to-fine levels after the global search
DEFAULT_LEVELS = (6, 12)


@dataclass
class StageReport:
    """What one stage did (JSON-able through :meth:`to_dict`)."""

    name: str
    accepted: bool
    length_m: float
    n_ctrl: int
    wall_time_s: float
    cpu_time_s: float
    detail: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "accepted": bool(self.accepted),
            "length_m": float(self.length_m),
            "n_ctrl": int(self.n_ctrl),
            "wall_time_s": float(self.wall_time_s),
            "cpu_time_s": float(self.cpu_time_s),
            **self.detail,
        }


def _samples(spline: ClampedBSpline, ctrl: np.ndarray, spacing_m: float) -> np.ndarray:
    """Parameters at about ``spacing_m`` along the curve: each knot span gets as many equal
    parameter steps as its length (dense polyline) needs."""
    n = spline.n_spans
    fine = np.linspace(0.0, 1.0, 16 * n + 1)
    pts = spline.evaluate(ctrl, fine)
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1).reshape(n, 16).sum(axis=1)
    per = np.maximum(2, np.ceil(seg / spacing_m).astype(int))
    edges = np.linspace(0.0, 1.0, n + 1)
    u = [np.linspace(edges[i], edges[i + 1], per[i] + 1)[:-1] for i in range(n)]
    return np.concatenate(u + [np.ones(1)])


def _clearance_and_normal(world, pts: np.ndarray, cap: float):
    """Clearance ``(m,)`` (exact below ``cap``) and its gradient ``(m, 3)`` (zero where only a
    bound above ``cap`` is known; straight up inside the terrain)."""
    from worlds.geometry import clearance_details

    c = clearance_details(world, pts, max_distance=cap)
    d = c.distance
    v = pts - c.nearest_point
    norm = np.linalg.norm(v, axis=1)
    ok = np.isfinite(norm) & (norm > 1e-12)
    n = np.zeros_like(pts)
    n[ok] = v[ok] / norm[ok, None]
    inside = (d < 0) & (c.nearest < 0)
    n[inside & ~ok] = (0.0, 0.0, 1.0)
    n[ok & (d < 0)] *= -1.0  # inside: away from the surface point
    n[d >= cap] = 0.0
    return d, n


def polish(
    world,
    ctrl,
    spacing_m: float = 4.0,
    margin_m: float = 0.2,
    max_iter: int = 200,
    max_outer: int = 8,
    mu0: float = 20.0,
    tol_m: float = 0.02,
    ftol: float = 1e-9,
    field=None,
    give_up_m: float | None = None,
) -> tuple[np.ndarray, dict]:
    """Shorten a control polygon under sampled clearance constraints (module text).

    Parameters
    ----------
    world : World3D
    ctrl : array_like, shape (n + 2, 3)
        Start and goal included (kept fixed).
    spacing_m : float
        Sample spacing along the curve (from the median span speed bound).
    margin_m : float
        Clearance required at the samples beyond ``d_s``.
    max_iter : int
        L-BFGS-B iterations per augmented-Lagrangian round.
    max_outer, mu0 : int, float
        Rounds and the first penalty weight (x4 per round).
    tol_m : float
        Stop when no sample is more than this below ``d_s + margin_m``.
    give_up_m : float or None
        Stop after a round whose curve is longer than this (a multi-start screening that
        cannot win; the result then keeps its violation).
    field : object or None
        A fast clearance with ``clearance_and_gradient(points)`` and
        ``optimistic_bound_at(d, nodes)`` (e.g. ``worlds.field.ClearanceField``); the target
        is then raised by the field's optimistic interpolation error at the target, so that the
        exact clearance meets ``d_s + margin_m`` where the field meets its target and its
        nodes are exact (the exact certification of every kept curve covers the rare node that
        is not).  ``None``: exact clearance.

    Returns
    -------
    ctrl : ndarray, shape (n + 2, 3)
    info : dict
        ``n_iter``, ``n_outer``, ``n_clearance`` (points evaluated), ``max_violation_m``,
        ``n_samples``.
    """
    ctrl = np.asarray(ctrl, float)
    k = ctrl.shape[0]
    spline = ClampedBSpline(k, DEGREE)
    u = _samples(spline, ctrl, spacing_m)
    lo = np.tile(np.asarray(world.bounds_min, float), k - 2)
    hi = np.tile(np.asarray(world.bounds_max, float), k - 2)
    need = float(world.safe_distance_m) + float(margin_m)
    if field is not None:
        # the interpolation's bound, not the node tolerance: node errors are rare (about 2 in
        # 10^4 band nodes) and every kept curve is certified by the exact rule (and repaired
        # with it), whereas the worst-case node tolerance would push every polished path 0.35 m
        # further out and some polishes (a start close to its d_s) off their feasible region
        need += float(field.optimistic_bound_at(need, nodes=False))
    prob = _PolishProblem(world, ctrl, spline.design(u), need + 2.0 * spacing_m + 1.0, field)
    # augmented Lagrangian (Powell-Hestenes-Rockafellar) for g_j = need - d_j <= 0, each
    # subproblem by a small projected L-BFGS in numpy (scipy's SLSQP and L-BFGS-B were measured
    # at 15-20 ms per iteration on this 2-core machine under load: multithreaded OpenBLAS calls
    # on 36-vectors; 0.1-0.2 ms with OPENBLAS_NUM_THREADS=1)
    x = ctrl[1:-1].ravel().copy()
    m = u.size
    lam = np.zeros(m)
    mu = float(mu0)
    n_iter, n_outer = 0, 0

    def phi(x):
        L, gL = prob.length(x)
        d, n = prob.clear(x)
        a = np.maximum(0.0, lam + mu * (need - d))
        val = L + float((a * a - lam * lam).sum()) / (2.0 * mu)
        # d(need - d)/dP = -n_j B_j
        grad = gL - (prob.Bi.T @ (a[:, None] * n)).ravel()
        return val, grad

    for n_outer in range(1, int(max_outer) + 1):  # noqa: B007 (its last value is reported)
        x, nit = _lbfgs(phi, x, lo, hi, int(max_iter), float(ftol))
        n_iter += nit
        d, _ = prob.clear(x)
        viol = float(np.maximum(0.0, need - d).max())
        lam = np.maximum(0.0, lam + mu * (need - d))
        if viol < tol_m:
            break
        if give_up_m is not None and prob.length(x)[0] > give_up_m:
            break  # a screening that cannot win: the rounds after it only lengthen the curve
        mu *= 4.0
    out = ctrl.copy()
    out[1:-1] = x.reshape(-1, 3)
    return out, {
        "n_iter": n_iter,
        "n_outer": n_outer,
        "n_clearance": prob.n_points,
        "max_violation_m": viol,
        "n_samples": int(m),
    }


class _PolishProblem:
    """The samples of one polish: curve points, their clearance and gradient (cached for the
    last ``x``; lazy with the exact clearance), and the sampled length with its gradient.

    ``x`` is the flattened interior control points; ``B`` the design matrix of the samples."""

    def __init__(self, world, ctrl: np.ndarray, B: np.ndarray, cap: float, field=None):
        self.world, self.cap, self.field = world, float(cap), field
        self.Bi = B[:, 1:-1]
        self.fixed = np.outer(B[:, 0], ctrl[0]) + np.outer(B[:, -1], ctrl[-1])
        self.n_points = 0
        self._x: np.ndarray | None = None
        self._d: np.ndarray | None = None
        self._n: np.ndarray | None = None
        self._known_p: np.ndarray | None = None  # where each sample was last evaluated (exact)
        self._known_d: np.ndarray | None = None

    def points(self, x: np.ndarray) -> np.ndarray:
        return self.fixed + self.Bi @ x.reshape(-1, 3)

    def clear(self, x: np.ndarray):
        """Clearance ``(m,)`` and its gradient ``(m, 3)`` at the samples of ``x``."""
        if self._x is None or not np.array_equal(self._x, x):
            p = self.points(x)
            if self.field is not None:
                d, n = self.field.clearance_and_gradient(p)
                self.n_points += p.shape[0]
                self._d, self._n = np.asarray(d, float), np.asarray(n, float)
            else:
                self._d, self._n = self._exact(p)
            self._x = x.copy()
        return self._d, self._n

    def _exact(self, p: np.ndarray):
        # lazy: clearance is 1-Lipschitz, so a sample that was >= cap + its move away from
        # every obstacle keeps the lower bound d_old - move >= cap (zero gradient), unevaluated
        if self._known_p is None or self._known_d is None:
            todo = np.ones(p.shape[0], bool)
            d, n = np.empty(p.shape[0]), np.zeros_like(p)
        else:
            d = self._known_d - np.linalg.norm(p - self._known_p, axis=1)
            n = np.zeros_like(p)
            todo = d < self.cap
        if todo.any():
            d[todo], n[todo] = _clearance_and_normal(self.world, p[todo], self.cap)
            self.n_points += int(todo.sum())
        # the reference points move only where evaluated (bounds stay valid from there)
        if self._known_p is None or self._known_d is None:
            self._known_p, self._known_d = p.copy(), d.copy()
        else:
            self._known_p[todo], self._known_d[todo] = p[todo], d[todo]
        return d, n

    def length(self, x: np.ndarray):
        """Length of the sampled polyline and its gradient in ``x``."""
        seg = np.diff(self.points(x), axis=0)
        ell = np.linalg.norm(seg, axis=1)
        t = seg / np.maximum(ell, 1e-12)[:, None]
        g = np.zeros((seg.shape[0] + 1, 3))
        g[:-1] -= t
        g[1:] += t
        return float(ell.sum()), (self.Bi.T @ g).ravel()


def _lbfgs(fg, x, lo, hi, max_iter: int, ftol: float, memory: int = 8):
    """Minimise ``fg(x) -> (f, grad)`` in the box ``[lo, hi]``: L-BFGS directions (two-loop
    recursion), projected onto the box, Armijo backtracking; stops when a step gains less
    than ``ftol * max(|f|, 1)``.  Returns ``(x, iterations)``."""
    x = np.clip(np.asarray(x, float), lo, hi)
    f, g = fg(x)
    S: list[np.ndarray] = []
    Y: list[np.ndarray] = []
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 (its last value is returned)
        q = g.copy()
        alpha = []
        for s_, y_ in zip(reversed(S), reversed(Y)):
            a = (s_ @ q) / (y_ @ s_)
            alpha.append(a)
            q -= a * y_
        if S:
            q *= (S[-1] @ Y[-1]) / (Y[-1] @ Y[-1])
        for (s_, y_), a in zip(zip(S, Y), reversed(alpha)):
            q += (a - (y_ @ q) / (y_ @ s_)) * s_
        d = -q
        if d @ g >= 0:  # not a descent direction: restart
            S, Y, d = [], [], -g
        step, accepted = 1.0, False
        for _ in range(30):
            xn = np.clip(x + step * d, lo, hi)
            fn, gn = fg(xn)
            if fn <= f + 1e-4 * (g @ (xn - x)):
                accepted = True
                break
            step *= 0.5
        if not accepted:
            break
        s_, y_ = xn - x, gn - g
        if s_ @ y_ > 1e-12:
            S.append(s_)
            Y.append(y_)
            if len(S) > memory:
                S.pop(0)
                Y.pop(0)
        gain = f - fn
        x, f, g = xn, fn, gn
        if gain < ftol * max(abs(f), 1.0):
            break
    return x, it


def refit(ctrl, n_interior: int, n_samples: int = 400) -> np.ndarray:
    """The uniform clamped cubic B-spline with ``n_interior`` interior control points closest
    (least squares on ``n_samples`` parameters) to the curve of ``ctrl``; ends kept exactly."""
    ctrl = np.asarray(ctrl, float)
    old = ClampedBSpline(ctrl.shape[0], DEGREE)
    new = ClampedBSpline(int(n_interior) + 2, DEGREE)
    u = np.linspace(0.0, 1.0, int(n_samples))
    target = old.design(u) @ ctrl
    Bn = new.design(u)
    rhs = target - np.outer(Bn[:, 0], ctrl[0]) - np.outer(Bn[:, -1], ctrl[-1])
    inner, *_ = np.linalg.lstsq(Bn[:, 1:-1], rhs, rcond=None)
    return np.vstack([ctrl[:1], inner, ctrl[-1:]])


def _arc_length(ctrl: np.ndarray) -> float:
    return float(ClampedBSpline(ctrl.shape[0], DEGREE).arc_length(ctrl, 16))


#: a stage whose own sampled check left more than this below its target is not kept
SAMPLED_TOL_M = 0.05


def _try(world, name, start_ctrl, make, reports, certify):
    """Run one stage ``make(start_ctrl) -> (ctrl, detail)``.  Kept when it is no longer and
    its own sampled check passed (``detail["max_violation_m"] <= SAMPLED_TOL_M``; without that
    figure, ``certify(world, ctrl)`` decides at once).  Kept curves are certified by
    :func:`_certified_chain` at the end."""
    t0, c0 = time.perf_counter(), time.process_time()
    ctrl, detail = make(start_ctrl)
    L_new, L_old = _arc_length(ctrl), _arc_length(start_ctrl)
    viol = detail.get("max_violation_m")
    if viol is None:
        sampled_ok = bool(certify(world, ctrl).feasible)
        detail = {**detail, "certified": sampled_ok}
    else:
        sampled_ok = viol <= SAMPLED_TOL_M
    ok = bool(sampled_ok and L_new <= L_old + 1e-9)
    detail = {**detail, "length_before_m": L_old, "length_after_m": L_new}
    reports.append(
        StageReport(
            name,
            ok,
            L_new if ok else L_old,
            ctrl.shape[0] - 2 if ok else start_ctrl.shape[0] - 2,
            time.perf_counter() - t0,
            time.process_time() - c0,
            detail,
        )
    )
    return ctrl if ok else start_ctrl


def _certified_chain(world, chain: list, reports: list, certify):
    """The last curve of ``chain`` (``(ctrl, report or None)``, in stage order) that the exact
    certification proves feasible; every stage reported after it is marked rejected (its
    curve is not in the plan).  Returns ``(ctrl, certificate)`` (the first curve and its
    certificate when none is feasible)."""
    cert, chosen = None, 0
    for k in range(len(chain) - 1, -1, -1):
        ctrl, rep = chain[k]
        t0, c0 = time.perf_counter(), time.process_time()
        cert = certify(world, ctrl)
        if rep is not None:
            rep.detail["certified"] = bool(cert.feasible)
            rep.wall_time_s += time.perf_counter() - t0
            rep.cpu_time_s += time.process_time() - c0
        if cert.feasible:
            chosen = k
            break
    else:
        chosen = 0
        cert = cert if len(chain) == 1 else certify(world, chain[0][0])
    ctrl, rep = chain[chosen]
    start = 0 if rep is None else reports.index(rep) + 1
    final = _arc_length(ctrl)
    for r in reports[start:]:
        r.accepted = False
        r.length_m = final
        r.n_ctrl = ctrl.shape[0] - 2
    return ctrl, cert


def check_stages(stages) -> tuple:
    """``stages`` as a tuple; :class:`~kernel.files.InputError` naming an unknown stage."""
    from kernel.files import InputError

    if isinstance(stages, str):
        stages = tuple(x for x in stages.split(",") if x)
    stages = tuple(stages)
    unknown = sorted(set(stages) - set(STAGES))
    if unknown:
        raise InputError(f"path3d: unknown stage(s) {', '.join(unknown)}; known: {', '.join(STAGES)}")
    return stages


def run_stages(
    world,
    ctrl,
    certify,
    stages=DEFAULT_STAGES,
    candidates=(),
    levels=DEFAULT_LEVELS,
    spacing_m: float = 4.0,
    margin_m: float = 0.2,
    field=None,
) -> tuple[np.ndarray, list, Any]:
    """Run the named stages after the global search (see the module text).

    Parameters
    ----------
    world : World3D
    ctrl : array_like, shape (n + 2, 3)
        The global search's best control polygon (start and goal included).
    certify : callable
        ``certify(world, ctrl) -> Certificate`` (the exact rule,
        :func:`planner.paths.path3d.certify`; passed in so that this module does not import the
        one that runs it).
    stages : iterable of str
        Subset of :data:`STAGES` (``seeds`` acts before the search and is ignored here):
        ``polish`` (at the search's own control points), ``multistart`` (the search's best
        and every polygon of ``candidates``, other corridors, refitted to ``levels[0]`` control
        points and screened by a coarse polish; the shortest is polished fully) and
        ``refine`` (for each ``n'`` in ``levels`` above the current count: refit, polish).
    candidates : sequence of arrays (n + 2, 3)
        Other corridors' best polygons (for ``multistart``).
    levels : tuple of int
    spacing_m, margin_m, field
        Of :func:`polish` (every verdict is the exact certification either way).

    Returns
    -------
    ctrl : ndarray
        The final control polygon (the input when every stage was rejected).
    reports : list of StageReport
    certificate : Certificate
        Exact certificate of ``ctrl`` (kept stages are certified last to first: the last one
        proven feasible is the result, later ones are marked rejected).
    """
    stages = check_stages(stages)
    ctrl = np.asarray(ctrl, float)
    reports: list[StageReport] = []
    chain = [(ctrl, None)]
    opts = {"spacing_m": spacing_m, "margin_m": margin_m, "field": field}

    def kept(new):
        if new is not chain[-1][0]:
            chain.append((new, reports[-1]))
        return new

    if "polish" in stages:
        ctrl = kept(_try(world, "polish", ctrl, lambda c: polish(world, c, **opts), reports, certify))
    if "multistart" in stages and len(candidates):
        level = max(levels[0] if levels else ctrl.shape[0] - 2, ctrl.shape[0] - 2)

        def do_multi(c):
            return _multistart(world, [c] + [np.asarray(q, float) for q in candidates], level, opts)

        ctrl = kept(_try(world, "multistart", ctrl, do_multi, reports, certify))
    if "refine" in stages:
        for n in levels:
            if n <= ctrl.shape[0] - 2:
                continue

            def do_level(c, n=n):
                out, info = polish(world, refit(c, n), **opts)
                return out, {**info, "level": n}

            ctrl = kept(_try(world, f"refine-{n}", ctrl, do_level, reports, certify))
    ctrl, cert = _certified_chain(world, chain, reports, certify)
    if not cert.feasible and stages:
        ctrl, cert = _repair(world, chain[-1][0], ctrl, cert, reports, certify, spacing_m, margin_m)
    return ctrl, reports, cert


def _multistart(world, starts: list, level: int, opts: dict):
    """Screen every start with a quick, coarse polish at ``level`` interior control points;
    finish the shortest with a full one (certified by the caller, :func:`_try`)."""
    spacing_m, margin_m = opts["spacing_m"], opts["margin_m"]
    lens: list[float] = []
    quick: list[np.ndarray] = []
    for q in starts:
        q = refit(q, level) if q.shape[0] - 2 != level else q
        best = min(lens, default=np.inf)
        out, info = polish(
            world,
            q,
            spacing_m=2 * spacing_m,
            margin_m=2 * margin_m,
            max_iter=60,
            max_outer=2,
            field=opts["field"],
            give_up_m=(1.0 + SCREEN_GIVE_UP) * best if np.isfinite(best) else None,
        )
        quick.append(out)
        lens.append(_arc_length(out) if info["max_violation_m"] < 0.1 else np.inf)
    k = int(np.argmin(lens))
    out, info = polish(world, quick[k], **opts)
    return out, {
        **info,
        "level": level,
        "n_starts": len(starts),
        "chosen": k,
        "screen_lengths_m": [round(v, 2) if np.isfinite(v) else None for v in lens],
    }


def _repair(world, last, ctrl, cert, reports: list, certify, spacing_m: float, margin_m: float):
    """Nothing was certified (the search's curve and every kept stage rely on sampled checks,
    with the field: its error): polish the last kept curve ``last`` with the exact clearance and
    a wider margin; kept (as ``(ctrl, cert)``) only when certified."""
    t0, c0 = time.perf_counter(), time.process_time()
    fixed, info = polish(world, last, spacing_m=spacing_m / 2, margin_m=2.5 * margin_m)
    fcert = certify(world, fixed)
    reports.append(
        StageReport(
            "repair",
            bool(fcert.feasible),
            _arc_length(fixed if fcert.feasible else ctrl),
            fixed.shape[0] - 2,
            time.perf_counter() - t0,
            time.process_time() - c0,
            {**info, "certified": bool(fcert.feasible)},
        )
    )
    return (fixed, fcert) if fcert.feasible else (ctrl, cert)
