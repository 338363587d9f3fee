"""Followers in PyBullet: the point mass, the quadrotor, the ground robot (headless, DIRECT)."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sim.followers import GroundRobot, PointMass, Quadrotor, make_follower, quat_to_matrix
from sim.scene import Simulation
from sim.trajectory import RoundedPolyline, SplinePath, Trajectory


def fly(vehicle, traj, extra_s=0.5, dim=3):
    with Simulation() as sim:
        n = int((traj.duration_s + extra_s) / sim.dt_s) + 1
        ref = traj.sample(np.arange(n) * sim.dt_s)
        pos, vel, acc = ref.position, ref.velocity, ref.acceleration
        if dim == 2:
            z = np.full((n, 1), vehicle.height_m)
            pos, vel, acc = (np.hstack([a, b]) for a, b in
                             ((pos, z), (vel, 0 * z), (acc, 0 * z)))
        vehicle.spawn(sim, pos[0])
        out = np.empty((n, 3))
        states = []
        for k in range(n):
            st = vehicle.state()
            out[k] = st.position
            states.append(st)
            vehicle.apply_control(st, pos[k], vel[k], acc[k])
            vehicle.advance()
        return out, pos, states


def test_point_mass_tracks_a_straight_segment_tightly():
    traj = Trajectory(RoundedPolyline([[0, 0, 20], [120, 40, 30]]), 10.0, 3.0)
    out, ref, _ = fly(PointMass(), traj)
    err = np.linalg.norm(out - ref, axis=1)
    assert err.max() < 5e-3  # 5 mm on a 126 m segment at up to 10 m/s
    np.testing.assert_allclose(out[-1], [120, 40, 30], atol=2e-3)


def test_point_mass_without_feed_forward_gravity_would_fall():
    # the controller, not the absence of gravity, keeps it up: gravity is on in the simulation
    with Simulation() as sim:
        pm = PointMass()
        body = pm.spawn(sim, [0, 0, 10])
        for _ in range(240):
            pm.advance()
        z = pb.getBasePositionAndOrientation(body, physicsClientId=sim.cid)[0][2]
    assert z == pytest.approx(10 - 0.5 * 9.81, abs=0.05)


def test_quadrotor_hovers():
    with Simulation() as sim:
        quad = Quadrotor()
        quad.spawn(sim, [5, 5, 30])
        target, zero = np.array([5, 5, 30.0]), np.zeros(3)
        for _ in range(3 * 240):
            st = quad.state()
            quad.apply_control(st, target, zero, zero)
            quad.advance()
        st = quad.state()
        mass = pb.getDynamicsInfo(quad.body, -1, physicsClientId=sim.cid)[0]
    assert mass == pytest.approx(quad.mass_kg)
    assert np.linalg.norm(st.position - target) < 1e-2
    tilt = np.degrees(np.arccos(np.clip(quat_to_matrix(st.attitude)[2, 2], -1, 1)))
    assert tilt < 0.5
    assert sum(quad.last_thrusts) == pytest.approx(quad.mass_kg * 9.81, rel=1e-2)


def test_quadrotor_follows_a_spline_at_10_mps():
    ctrl = np.array([[0, 0, 40], [60, 40, 55], [130, -20, 70], [200, 30, 50.0]])
    knots = np.concatenate([np.zeros(3), np.linspace(0, 1, 2), np.ones(3)])
    traj = Trajectory(SplinePath(knots, ctrl), 10.0, 3.0, 4.0)
    out, ref, states = fly(Quadrotor(), traj, extra_s=1.0)
    err = np.linalg.norm(out - ref, axis=1)
    assert np.sqrt(np.mean(err**2)) <= 0.15  # the target at 10 m/s
    assert err.max() < 0.5
    speed = max(np.linalg.norm(s.velocity) for s in states)
    assert speed == pytest.approx(10.0, rel=0.05)
    np.testing.assert_allclose(out[-1], ctrl[-1], atol=0.1)


def test_quadrotor_thrusts_saturate_at_their_limit():
    quad = Quadrotor(max_rotor_thrust_n=2.0)  # cannot lift itself: 4 x 2 N < 9.81 N
    with Simulation() as sim:
        quad.spawn(sim, [0, 0, 50])
        for _ in range(120):
            st = quad.state()
            quad.apply_control(st, [0, 0, 50], np.zeros(3), np.zeros(3))
            quad.advance()
        assert max(quad.last_thrusts) <= 2.0
        assert quad.state().velocity[2] < -0.5  # it sinks


def test_ground_robot_stays_in_its_plane():
    traj = Trajectory(RoundedPolyline([[0, 0], [30, 0], [30, 30], [60, 40]], 0.2), 5.0, 2.0)
    robot = GroundRobot()
    out, ref, _ = fly(robot, traj, dim=2)
    assert np.abs(out[:, 2] - robot.height_m).max() < 1e-3
    assert np.linalg.norm(out - ref, axis=1).max() < 0.05


def test_make_follower_names():
    assert isinstance(make_follower("quadrotor", 0.3), Quadrotor)
    assert make_follower("pointmass", 0.7).radius_m == 0.7
    with pytest.raises(ValueError, match="unknown follower"):
        make_follower("blimp")
    with pytest.raises(ValueError, match="radius"):
        PointMass(radius_m=0)


@given(st.floats(0.0, 40.0), st.floats(-3, 3), st.floats(-3, 3), st.floats(-0.5, 0.5))
def test_mixer_keeps_thrust_then_roll_pitch_direction(thrust, mx, my, mz):
    quad = Quadrotor()
    f = np.array(quad.mix(thrust, (mx, my, mz)))
    fmax = quad.max_rotor_thrust_n
    assert np.all(f >= 0) and np.all(f <= fmax + 1e-12)
    alloc = np.linalg.inv(quad._alloc_inv)
    T, Mx, My, Mz = alloc @ f
    assert T == pytest.approx(min(thrust, 4 * fmax), abs=1e-9)
    # roll/pitch moment delivered along the demanded direction, never more than demanded
    got, want = np.array([Mx, My]), np.array([mx, my])
    if np.linalg.norm(want) > 1e-9:
        assert np.linalg.norm(got) <= np.linalg.norm(want) + 1e-9
        assert abs(got[0] * want[1] - got[1] * want[0]) <= 1e-9 * (1 + np.linalg.norm(want) ** 2)
        assert got @ want >= -1e-12
    # yaw only from what is left, with the demanded sign
    assert Mz * mz >= -1e-12 and abs(Mz) <= abs(mz) + 1e-12
