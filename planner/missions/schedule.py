"""Deconfliction by take-off delays: no two airborne vehicles closer than the separation.

Every vehicle flies its route curve with the trapezoidal speed profile of
:class:`planner.paths.trajectory.Trajectory` (the one the simulator flies), starting at rest at
the depot at its take-off time and ending at rest there.  A vehicle is *airborne* from its
take-off until ``hold_s`` after its arrival; before and after, it is on the pad and not in the
airspace (every vehicle takes off from and lands on the one depot, so vehicles on the pad cannot
be kept apart).  Separation is the distance between the vehicles' centres.

The routes are not changed: only take-off times are chosen.  Vehicles are scheduled in order of
decreasing flight time (the longest flight leaves first, which keeps the mission's end early);
each takes the earliest delay on a ``step_s`` grid at which its distance to every vehicle
already scheduled, sampled every ``dt_s`` while both are airborne, is at least
``separation_m + buffer_m``.  ``buffer_m`` defaults to ``2 v dt_s`` (what two vehicles at speed
``v`` can close between two samples) plus ``tracking_m`` for the followers' tracking error.  A
delay after every earlier vehicle has landed always works, so the search ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.paths.trajectory import SplinePath, Trajectory

__all__ = [
    "Schedule",
    "timed_route",
    "deconflict",
    "min_separation",
    "DEFAULT_ACCEL_MPS2",
    "DEFAULT_LATERAL_ACCEL_MPS2",
    "HOLD_S",
]

DEFAULT_ACCEL_MPS2 = 3.0
DEFAULT_LATERAL_ACCEL_MPS2 = 4.0
HOLD_S = 1.0
TRACKING_M = 0.5


def timed_route(
    route_plan,
    speed_mps: float,
    accel_mps2: float = DEFAULT_ACCEL_MPS2,
    lateral_accel_mps2: float = DEFAULT_LATERAL_ACCEL_MPS2,
) -> Trajectory:
    """The trajectory a vehicle flies along a route (a BSplinePlan)."""
    path = SplinePath(route_plan.knots, route_plan.control_points, int(route_plan.degree))
    return Trajectory(path, speed_mps, accel_mps2, lateral_accel_mps2)


@dataclass(frozen=True)
class Schedule:
    """Take-off times and what they achieve.

    Attributes
    ----------
    takeoff_s : list of float
        Per vehicle, in the order of the routes.
    duration_s : list of float
        Flight time of each route (take-off to arrival).
    min_separation_m : float
        Smallest sampled centre distance between two airborne vehicles (inf for one vehicle).
    required_m : float
        ``separation_m + buffer_m``, what the search demanded.
    makespan_s : float
        Last arrival.
    """

    takeoff_s: list
    duration_s: list
    min_separation_m: float
    required_m: float
    makespan_s: float

    def to_dict(self) -> dict:
        return {
            "method": "take-off delays",
            "takeoff_s": [float(v) for v in self.takeoff_s],
            "duration_s": [float(v) for v in self.duration_s],
            "min_separation_planned_m": float(self.min_separation_m),
            "required_m": float(self.required_m),
            "makespan_s": float(self.makespan_s),
            "hold_s": HOLD_S,
        }


def _positions(traj: Trajectory, dt_s: float) -> np.ndarray:
    n = int(np.ceil((traj.duration_s + HOLD_S) / dt_s)) + 1
    return traj.sample(np.arange(n) * dt_s).position


def _pair_min(p: np.ndarray, k0: int, q: np.ndarray, j0: int) -> float:
    """Smallest distance between tracks ``p`` (starting at grid step ``k0``) and ``q`` (``j0``)
    over the steps where both exist."""
    lo, hi = max(k0, j0), min(k0 + len(p), j0 + len(q))
    if hi <= lo:
        return float("inf")
    d = p[lo - k0 : hi - k0] - q[lo - j0 : hi - j0]
    return float(np.sqrt(np.min(np.einsum("ij,ij->i", d, d))))


def min_separation(tracks: list[np.ndarray], starts: list[int]) -> float:
    """Smallest pairwise distance of sampled tracks with the given start steps."""
    best = float("inf")
    for a in range(len(tracks)):
        for b in range(a + 1, len(tracks)):
            best = min(best, _pair_min(tracks[a], starts[a], tracks[b], starts[b]))
    return best


def deconflict(
    trajectories: list[Trajectory],
    separation_m: float,
    speed_mps: float,
    dt_s: float = 0.05,
    step_s: float = 0.5,
    tracking_m: float = TRACKING_M,
    buffer_m: float | None = None,
) -> Schedule:
    """Take-off delays such that airborne vehicles keep ``separation_m`` (see the module text)."""
    buffer = 2 * speed_mps * dt_s + tracking_m if buffer_m is None else float(buffer_m)
    need = float(separation_m) + buffer
    tracks = [_positions(t, dt_s) for t in trajectories]
    order = sorted(range(len(tracks)), key=lambda i: -len(tracks[i]))
    step = max(1, int(round(step_s / dt_s)))
    starts = [0] * len(tracks)
    placed: list[int] = []
    for i in order:
        k = 0
        while placed:
            if all(_pair_min(tracks[i], k, tracks[j], starts[j]) >= need for j in placed):
                break
            k += step
        starts[i] = k
        placed.append(i)
    sep = min_separation(tracks, starts)
    durations = [t.duration_s for t in trajectories]
    takeoff = [s * dt_s for s in starts]
    return Schedule(takeoff, durations, sep, need, max(t + d for t, d in zip(takeoff, durations)))
