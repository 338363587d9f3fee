"""sim: PyBullet scenes built from worlds, followers (point mass, quadrotor, ground robot), flight
verification.  The only layer that imports pybullet (always in DIRECT mode).

    from planner.paths.plan import load_plan
    from sim import verify
    report = verify(world, load_plan("plan.json"), follower="quadrotor", speed_mps=10)

``verify`` is :func:`sim.fly.fly` (PyBullet -> :class:`sim.flightlog.FlightLog`) followed by
:func:`sim.judge.judge` (numpy only -> :class:`sim.judge.FlightReport`); a saved log
(``report.log.save("flight.npz")``) is judged again with ``judge(world, plan,
load_flight_log("flight.npz"))``.
"""

from sim.followers import Follower, GroundRobot, PointMass, Quadrotor, State
from sim.scene import SceneInfo, Simulation
from sim.trajectory import RoundedPolyline, SplinePath, Trajectory
from sim.verify import FlightReport, verify

__all__ = [
    "Simulation",
    "SceneInfo",
    "State",
    "Follower",
    "PointMass",
    "Quadrotor",
    "GroundRobot",
    "SplinePath",
    "RoundedPolyline",
    "Trajectory",
    "verify",
    "FlightReport",
]
