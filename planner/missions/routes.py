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
  targets.  The result is an ordinary ``path3d`` plan dict, so the simulator and the exporters
  take it unchanged.
"""
from __future__ import annotations

import numpy as np

__all__ = ["solve_routes", "route_edges", "target_tangents", "join_legs", "COST_SCALE"]

#: metres -> integer tour weights (centimetres)
COST_SCALE = 100.0


def solve_routes(C: np.ndarray, vehicles: int, objective: str, seed: int,
                 evals: int | None = None) -> list[list[int]]:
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


def end_tangents(plan: dict) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangents of a leg at its start and at its goal."""
    P = np.asarray(plan["control_points"], float)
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


def join_legs(legs: list[dict], world_dict: dict) -> dict:
    """One ``path3d`` plan dict for the legs flown one after another (see the module text)."""
    n = len(legs)
    ctrl, knots = [], []
    for i, leg in enumerate(legs):
        P = np.asarray(leg["control_points"], float)
        t = np.asarray(leg["knots"], float)
        t = (t - t[0]) / (t[-1] - t[0])
        mapped = (i + t) / n
        deg = int(leg["degree"])
        if i == 0:
            ctrl.append(P)
            knots.append(mapped[:-1])            # the last knot comes with the next leg
        else:
            ctrl.append(P[1:])
            knots.append(mapped[deg + 1:-1])     # drop the clamped start (shared end point)
        if i == n - 1:
            knots.append(mapped[-1:])
    ctrl = np.concatenate(ctrl)
    knots = np.concatenate(knots)  # junctions i/n: 3 copies (the previous leg's clamped end)
    return {"kind": "path3d", "world": world_dict, "degree": int(legs[0]["degree"]),
            "knots": knots.tolist(), "control_points": ctrl.tolist(),
            "length_m": float(sum(l["length_m"] for l in legs)),
            "min_clearance_m": float(min(l["min_clearance_m"] for l in legs)),
            "clearance_lower_bound_m": float(min(l["clearance_lower_bound_m"] for l in legs)),
            "safe_distance_m": float(world_dict["safe_distance_m"]),
            "feasible": bool(all(l["feasible"] for l in legs)), "optimizer": "mission",
            "seed": None, "n_legs": n}

