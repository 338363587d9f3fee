"""Routes: the MTSP over a leg-cost matrix, tangents at the targets, one curve per vehicle.

* :func:`solve_routes` runs the tour solver (:func:`planner.tours.solve`, discrete IBSO) on the
  cost matrix in centimetres (the solver works on integer weights); node 0 is the depot.
* :func:`target_tangents` picks, for each target of a route, the unit tangent the vehicle passes
  it along: the bisector of the arrival direction of the leg before and the departure direction
  of the leg after (the free legs' end tangents).  When the two nearly reverse (a dead end: the
  route comes back the way it came, e.g. a single-target route), the bisector is undefined and
  the tangent is horizontal and perpendicular to the arrival: the vehicle passes the target
  sideways and loops back instead of stopping to turn.
* :func:`join_legs` concatenates the legs of a route into one clamped cubic B-spline: the
  control polygons in a row (each shared end point once), the knot vectors of the legs mapped
  onto consecutive pieces of [0, 1] with the junction knots of multiplicity 3.  A cubic
  B-spline with a knot of multiplicity 3 passes through that control point and splits into the
  two clamped pieces on either side, so the joined curve is exactly the legs one after the
  other, certified where every leg is; with pinned tangents it is tangent-continuous (G1) at the
  targets.  The result is an ordinary :class:`planner.paths.plan.BSplinePlan`, so the simulator
  and the exporters take it unchanged.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from planner.paths.plan import BSplinePlan

__all__ = ["solve_routes", "route_edges", "target_tangents", "join_legs", "COST_SCALE"]

#: metres -> integer tour weights (centimetres)
COST_SCALE = 100.0


def solve_routes(
    C: np.ndarray, vehicles: int, objective: str, seed: int, evals: int | None = None
) -> list[list[int]]:
    """Routes (lists of nodes 1..K, depot 0 excluded) minimising ``objective`` over ``C``.

    Parameters
    ----------
    C : ndarray, shape (K + 1, K + 1)
        Symmetric leg costs (m), node 0 the depot.
    """
    from planner.tours import Instance, solve

    W = np.rint(np.asarray(C, float) * COST_SCALE).astype(np.int64)
    W = np.maximum(W, W.T)
    K = len(W) - 1
    if K == 1:
        return [[1]]
    if vehicles >= K:  # one target each: the only feasible split
        return [[k] for k in range(1, K + 1)]
    inst = Instance.from_matrix(W, name="mission")
    budget = evals if evals is not None else max(500, 60 * K)
    res = solve(inst, "ibso", salesmen=vehicles, objective=objective, rng=int(seed), evals=budget)
    return [list(r) for r in res.routes]


def route_edges(routes) -> list[tuple[int, int]]:
    """Undirected edges ``(i, j)``, ``i < j``, of every route closed at the depot 0."""
    out = []
    for r in routes:
        nodes = [0] + list(r) + [0]
        out += [(min(a, b), max(a, b)) for a, b in zip(nodes[:-1], nodes[1:])]
    return out


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / max(float(np.linalg.norm(v)), 1e-12)


def end_tangents(plan) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangents of a leg (a BSplinePlan) at its start and at its goal."""
    P = plan.control_points
    return _unit(P[1] - P[0]), _unit(P[-1] - P[-2])


def target_tangents(nodes: list[int], leg) -> dict[int, np.ndarray]:
    """Pass-through tangent at each interior node of ``nodes`` (depot first and last).

    ``leg(a, b)`` returns the free leg plan from node ``a`` to node ``b``.
    """
    out = {}
    for k in range(1, len(nodes) - 1):
        _, t_in = end_tangents(leg(nodes[k - 1], nodes[k]))
        t_out, _ = end_tangents(leg(nodes[k], nodes[k + 1]))
        s = t_in + t_out
        if np.linalg.norm(s) > 0.2:
            out[nodes[k]] = _unit(s)
        else:  # a reversal: pass sideways, horizontal and perpendicular to the arrival
            side = np.cross(t_in, [0.0, 0.0, 1.0])
            out[nodes[k]] = _unit(side if np.linalg.norm(side) > 1e-6 else [1.0, 0.0, 0.0])
    return out


def join_legs(legs: list, world) -> BSplinePlan:
    """One :class:`BSplinePlan` for the legs flown one after another (see the module text);
    ``world`` is the mission world (its start and goal the depot)."""
    from planner.paths.plan import BSplinePlan

    n = len(legs)
    deg = int(legs[0].degree)
    ctrl, knots = [], []
    for i, leg in enumerate(legs):
        t = (leg.knots - leg.knots[0]) / (leg.knots[-1] - leg.knots[0])
        mapped = (i + t) / n
        ctrl.append(leg.control_points if i == 0 else leg.control_points[1:])  # shared ends once
        knots.append(mapped[:-1] if i == 0 else mapped[deg + 1 : -1])  # junctions keep 3 copies
    knots.append([1.0])
    bounds = [leg.clearance_lower_bound_m for leg in legs]
    return BSplinePlan(
        world=world,
        control_points=np.concatenate(ctrl),
        knots=np.concatenate(knots),
        degree=deg,
        length_m=float(sum(leg.length_m for leg in legs)),
        min_clearance_m=float(min(leg.min_clearance_m for leg in legs)),
        clearance_lower_bound_m=(None if None in bounds else float(min(bounds))),
        feasible=bool(all(leg.feasible for leg in legs)),
        optimizer="mission",
        info={"safe_distance_m": float(world.safe_distance_m), "n_legs": n},
    )
