"""Mission legs: 3D paths between two mission points, and the leg-cost matrix.

A leg from ``a`` to ``b`` is a :class:`planner.paths.plan.BSplinePlan` of :mod:`planner.paths.path3d` (a clamped cubic B-spline,
certified ``clearance >= d_s`` along the whole curve) over the mission's world with start ``a`` and
goal ``b``.  Costs are lengths in metres.

* **Straight legs.**  When the straight segment ``a -> b`` is itself certified clear (a B-spline
  with collinear control points *is* that segment), the leg is the segment and its length
  ``|b - a|`` is optimal: no optimizer runs.
* **Planned legs.**  Otherwise the 3D planner (IBSO by default) plans it at ``evals``
  evaluations.
* **Pinned tangents.**  Inside a route a vehicle passes a target without stopping: the legs
  before and after a target leave and arrive along one unit tangent.  :class:`LegProblem` pins
  the second (and/or penultimate) control point at ``a + lead t_a`` (``b - lead t_b``), so the
  curve's tangent there is ``t_a`` (``t_b``), and the optimizer moves the remaining interior
  points.  Reversing a leg reverses its control polygon (uniform clamped knots are symmetric).

The straight-line distance bounds every leg from below, so :func:`lazy_cost_matrix` starts from
it and plans only the legs that a tour over the current (optimistic) costs uses, until the tour
uses planned legs only (see :mod:`planner.missions.plan`).
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from kernel.files import InputError
from planner.missions.mission import xyz
from planner.paths.bspline import ClampedBSpline
from planner.paths.path3d import DEGREE, Path3DProblem, certify, plan_path
from planner.paths.plan import BSplinePlan
from worlds.field import field_for
from worlds.model import World3D

__all__ = [
    "LegProblem",
    "leg_world",
    "straight_leg",
    "plan_leg",
    "reverse_leg",
    "run_tasks",
    "DEFAULT_LEG_EVALS",
]

log = logging.getLogger(__name__)

#: evaluation budget of one planned leg.  The tune part of scripts/bench_missions.py (24
#: generated missions) found 3000 0.4 % shorter (median), but at 3000 the quadrotor failed to
#: track 3 of the 5 target missions (steep dives after slow turns) and passed all three at
#: 1500 (docs/missions.md), so the default stays 1500
DEFAULT_LEG_EVALS = 1500
#: a pinned control point sits min(LEAD_CHORD * chord, LEAD_DS * d_s) from its end
LEAD_CHORD, LEAD_DS = 0.15, 1.0


def leg_world(world: World3D, a, b) -> World3D:
    """The mission world with start ``a`` and goal ``b``."""
    return dataclasses.replace(world, start=xyz(a), goal=xyz(b))


class LegProblem(Path3DProblem):
    """:class:`Path3DProblem` with optionally pinned end tangents and a warm start.

    Parameters
    ----------
    world : World3D
        Start and goal are the leg's ends.
    tangent_start, tangent_goal : array_like (3,) or None
        Unit tangents to leave the start / reach the goal along (None: free).
    lead_m : float or None
        Distance of a pinned control point from its end (default
        ``min(LEAD_CHORD chord, LEAD_DS d_s)``).
    warm : array_like (n_ctrl, 3) or None
        Free interior control points to put first in the initial population.
    **kw
        :class:`Path3DProblem` options (``n_ctrl``, ...).
    """

    def __init__(
        self,
        world: World3D,
        tangent_start=None,
        tangent_goal=None,
        lead_m: float | None = None,
        warm=None,
        **kw,
    ):
        super().__init__(world, **kw)  # the field is the world's one (field_for ignores start/goal)
        chord = float(np.linalg.norm(self.goal - self.start))
        lead = min(LEAD_CHORD * chord, LEAD_DS * self.d_s) if lead_m is None else float(lead_m)
        self.head = (
            np.empty((0, 3)) if tangent_start is None else (self.start + lead * _unit(tangent_start))[None]
        )
        self.tail = (
            np.empty((0, 3)) if tangent_goal is None else (self.goal - lead * _unit(tangent_goal))[None]
        )
        self.warm = None if warm is None else np.asarray(warm, float).reshape(self.n_ctrl, 3)
        n_total = self.n_ctrl + 2 + len(self.head) + len(self.tail)
        if n_total != self.spline.n_ctrl:  # more pinned points: a longer polygon, new samples
            self.spline = ClampedBSpline(n_total, DEGREE)
            per_span = max(2, int(np.ceil(1.3 * chord / self.spacing_m / self.spline.n_spans)))
            self.u = self.spline.params(per_span)
            self.B = self.spline.design(self.u)
            self.B2 = self.spline.design(self.u, deriv=2)

    def decode(self, X) -> np.ndarray:
        """Control polygons ``(S, n_total, 3)`` (or ``(n_total, 3)``): start, pinned head,
        the free interior points, pinned tail, goal."""
        X = np.asarray(X, dtype=float)
        single = X.ndim == 1
        X = np.atleast_2d(X)
        S = X.shape[0]
        inner = X.reshape(S, self.n_ctrl, 3)
        parts = [
            np.broadcast_to(self.start, (S, 1, 3)),
            np.broadcast_to(self.head, (S,) + self.head.shape),
            inner,
            np.broadcast_to(self.tail, (S,) + self.tail.shape),
            np.broadcast_to(self.goal, (S, 1, 3)),
        ]
        ctrl = np.concatenate(parts, axis=1)
        return ctrl[0] if single else ctrl

    def encode(self, ctrl) -> np.ndarray:
        ctrl = np.asarray(ctrl, dtype=float)
        h, t = len(self.head), len(self.tail)
        inner = np.clip(ctrl[..., 1 + h : ctrl.shape[-2] - 1 - t, :], self.lo, self.hi)
        return inner.reshape(ctrl.shape[:-2] + (3 * self.n_ctrl,))

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        X = super().initial_population(n, rng)
        if self.warm is not None and n:
            X[0] = np.clip(self.warm, self.lo, self.hi).reshape(-1)
        return X


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def straight_leg(world: World3D, a, b, n_ctrl: int = 3) -> BSplinePlan | None:
    """The straight segment ``a -> b`` as a certified plan, or None when it is not clear."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    ctrl = a + np.linspace(0.0, 1.0, n_ctrl + 2)[:, None] * (b - a)
    w = leg_world(world, a, b)
    cert = certify(w, ctrl)
    if not cert.feasible:
        return None
    return BSplinePlan(
        world=w,
        control_points=ctrl,
        knots=ClampedBSpline(n_ctrl + 2, DEGREE).knots,
        degree=DEGREE,
        length_m=float(np.linalg.norm(b - a)),
        min_clearance_m=cert.min_clearance_m,
        clearance_lower_bound_m=cert.lower_bound_m,
        feasible=True,
        optimizer="straight",
        seed=None,
        n_evals=0,
        wall_time_s=0.0,
    )


def plan_leg(
    world: World3D,
    a,
    b,
    evals: int = DEFAULT_LEG_EVALS,
    seed: int = 0,
    optimizer: str = "ibso",
    tangent_start=None,
    tangent_goal=None,
    warm=None,
    lead_m: float | None = None,
    try_straight: bool = True,
    polish: bool = False,
) -> BSplinePlan:
    """One leg ``a -> b`` as a plan, straight when that is clear.

    With pinned tangents the straight segment is used only when both tangents point along it.
    ``polish`` runs the ``polish`` stage of :mod:`planner.paths.refine3d` after the search on a
    leg with free ends (it would move pinned control points): the local optimum around the
    search's curve, kept when it is certified and no longer.  A leg the planner could not
    certify is returned with ``feasible: false``.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = _unit(b - a)
    aligned = all(t is None or float(_unit(t) @ d) > 1 - 1e-9 for t in (tangent_start, tangent_goal))
    if try_straight and aligned:
        plan = straight_leg(world, a, b)
        if plan is not None:
            return plan
    w = leg_world(world, a, b)
    problem = LegProblem(w, tangent_start=tangent_start, tangent_goal=tangent_goal, warm=warm, lead_m=lead_m)
    plan = plan_path(w, optimizer, evals=int(evals), rng=int(seed), problem=problem).to_plan()
    if polish and tangent_start is None and tangent_goal is None:
        plan = _polished(plan)
    return plan


def _polished(plan: BSplinePlan) -> BSplinePlan:
    """``plan`` after the ``polish`` stage (the same control point count; a curve nothing
    certified may come back repaired), or ``plan`` unchanged."""
    from planner.paths import refine3d

    w = plan.world
    ctrl, reports, cert = refine3d.run_stages(
        w, plan.control_points, certify, ("polish",), field=field_for(w)
    )
    if not cert.feasible or np.array_equal(ctrl, plan.control_points):
        return plan  # nothing certified, or the search's own curve
    spline = ClampedBSpline(ctrl.shape[0], DEGREE)
    info = dict(plan.info, stages=list(plan.info.get("stages", [])) + [r.to_dict() for r in reports])
    return dataclasses.replace(
        plan,
        control_points=ctrl,
        knots=spline.knots,
        length_m=float(spline.arc_length(ctrl, 16)),
        min_clearance_m=cert.min_clearance_m,
        clearance_lower_bound_m=cert.lower_bound_m,
        feasible=True,
        info=info,
    )


def reverse_leg(plan: BSplinePlan) -> BSplinePlan:
    """The same curve flown the other way (control polygon reversed, start and goal swapped)."""
    w = plan.world
    return dataclasses.replace(
        plan,
        control_points=plan.control_points[::-1].copy(),
        world=dataclasses.replace(w, start=w.goal, goal=w.start),
    )


def _task(kw: dict) -> BSplinePlan:
    return plan_leg(**kw)


def run_tasks(tasks: list[dict], jobs: int = 1, scheduler: str | None = None) -> list[BSplinePlan]:
    """:func:`plan_leg` on every keyword set, in order; ``jobs > 1`` uses worker processes,
    ``scheduler`` (``tcp://host:8786``) a Dask cluster, as ``scripts/batchrun.py`` does (the
    ``dask`` extra).  Results do not depend on either: every task carries its own seed."""
    if scheduler:
        return _run_dask(tasks, scheduler)
    if jobs <= 1 or len(tasks) <= 1:
        return [_task(t) for t in tasks]
    # fork where the platform has it: the workers inherit the parent's clearance field
    ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
    with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=ctx) as pool:
        return list(pool.map(_task, tasks, chunksize=1))


def _run_dask(tasks: list[dict], scheduler: str) -> list[BSplinePlan]:
    try:
        from distributed import Client
    except ImportError as exc:
        raise InputError("--scheduler needs the dask extra (pip install 'ibso-planner[dask]')") from exc
    with Client(scheduler) as client:
        futures = [client.submit(_task, t, pure=False) for t in tasks]
        return client.gather(futures)
