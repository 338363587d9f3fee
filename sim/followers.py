"""Vehicles that fly (or drive) a reference trajectory in a :class:`sim.scene.Simulation`.

References: Lee, T., Leok, M. & McClamroch, N. H. (2010). Geometric tracking control of a
quadrotor UAV on SE(3). IEEE Conference on Decision and Control, 5420-5425 (the quadrotor's
controller); Mellinger, D. & Kumar, V. (2011). Minimum snap trajectory generation and control for
quadrotors. ICRA (the rotor model: thrust along the body z axis, reaction torque proportional to
thrust).

Every follower shares one interface (:class:`Follower`): ``spawn(sim, position)`` creates its
body, ``state()`` reads a :class:`State`, ``apply_control(state, ref_pos, ref_vel, ref_acc)``
applies the forces for the next physics step.  PyBullet's default linear and angular damping is
switched off: the only resistance is what each model states.

* :class:`PointMass` - a sphere of radius ``r`` (the vehicle's safety radius), gravity
  compensated, PD + feed-forward force control: ``F = m (a_ref + kp e + kd de) + m g z``, with
  the commanded acceleration clipped to ``max_accel_mps2``.
* :class:`Quadrotor` - a rigid body (mass, inertia, X-configuration arms) loaded from a URDF the
  project generates; four rotor thrusts in ``[0, max_rotor_thrust_n]`` along the body z axis at the
  rotor positions (``applyExternalForce``, ``LINK_FRAME``), a yaw reaction torque ``km * f_i`` per
  rotor (``applyExternalTorque``, ``LINK_FRAME``) and an aerodynamic drag
  ``-c1 v - c2 |v| v`` that the controller does not know.  The controller is Lee's geometric
  tracking controller on SE(3) with feed-forward acceleration and an integral term on the position
  error (it absorbs the unknown drag), the desired thrust tilted at most ``max_tilt_deg``.
* :class:`GroundRobot` - a point mass held in the horizontal plane at ``z = r + gap`` by a stiff
  PD on its height (gravity compensated); it tracks the planar part of its reference.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import numpy as np

from kernel.files import InputError
from sim._pybullet import pb

__all__ = ["State", "Follower", "PointMass", "Quadrotor", "GroundRobot", "FOLLOWERS", "make_follower"]


class State(NamedTuple):
    """A vehicle's state: ``position`` (x, y, z), ``velocity`` (3 floats, world frame),
    ``attitude`` quaternion as PyBullet's (x, y, z, w), ``angular_velocity`` (3 floats, world
    frame) and the time ``t`` (s).  Tuples of floats, as PyBullet returns them (a named tuple is
    cheap to build 240 times per simulated second; ``numpy.asarray`` turns a field into an array)."""

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    attitude: tuple[float, float, float, float]
    angular_velocity: tuple[float, float, float]
    t: float


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (x, y, z, w) (body to world)."""
    return np.array(_quat_rows(*(float(c) for c in q)))


def _quat_rows(x: float, y: float, z: float, w: float) -> list[list[float]]:
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


class Follower(ABC):
    """A vehicle in a simulation.  Subclasses set ``name`` and implement ``_create`` and
    ``apply_control``."""

    name = "follower"

    def __init__(self, radius_m: float):
        if not radius_m > 0:
            raise InputError(f"{self.name}: radius_m must be positive, got {radius_m}")
        self.radius_m = float(radius_m)
        self.sim: Any = None  # the Simulation, set by spawn()
        self.body: int | None = None
        self._t = 0.0

    def spawn(self, sim, position) -> int:
        """Create the body at rest at ``position`` (3,) in ``sim``; returns its body id."""
        self.sim = sim
        self._t = 0.0
        self.body = self._create(sim, np.asarray(position, dtype=float))
        pb.changeDynamics(self.body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=sim.cid)
        self.reset_controller()
        return self.body

    @abstractmethod
    def _create(self, sim, position: np.ndarray) -> int: ...

    def reset_controller(self) -> None:  # noqa: B027 (a hook: followers without memory keep it)
        """Forget controller memory (integrators)."""

    def state(self) -> State:
        cid = self.sim.cid
        pos, orn = pb.getBasePositionAndOrientation(self.body, physicsClientId=cid)
        vel, ang = pb.getBaseVelocity(self.body, physicsClientId=cid)
        return State(pos, vel, orn, ang, self._t)

    def advance(self) -> None:
        """Step the simulation once and the follower's clock by ``dt``."""
        self.sim.step()
        self._t += self.sim.dt_s

    @abstractmethod
    def apply_control(self, state: State, ref_pos, ref_vel, ref_acc) -> None:
        """Apply this step's forces to track ``ref_pos``, ``ref_vel``, ``ref_acc`` (each (3,))."""


def _sphere_body(sim, radius_m: float, mass_kg: float, position, rgba) -> int:
    cid = sim.cid
    col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius_m, physicsClientId=cid)
    vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=radius_m, rgbaColor=rgba, physicsClientId=cid)
    return pb.createMultiBody(
        baseMass=mass_kg,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=vis,
        basePosition=list(position),
        physicsClientId=cid,
    )


class PointMass(Follower):
    """A sphere body with PD + feed-forward force control.

    Parameters
    ----------
    radius_m : float
        Sphere radius = the vehicle's safety radius.
    mass_kg : float
    kp, kd : float
        Gains per unit mass (1/s^2, 1/s); the defaults give a critically damped loop at 15 rad/s.
    max_accel_mps2 : float
        Bound on the commanded acceleration (before gravity compensation).
    """

    name = "pointmass"

    def __init__(
        self,
        radius_m: float = 0.5,
        mass_kg: float = 1.0,
        kp: float = 225.0,
        kd: float = 30.0,
        max_accel_mps2: float = 30.0,
    ):
        super().__init__(radius_m)
        self.mass_kg, self.kp, self.kd = float(mass_kg), float(kp), float(kd)
        self.max_accel_mps2 = float(max_accel_mps2)

    def _create(self, sim, position):
        return _sphere_body(sim, self.radius_m, self.mass_kg, position, [0.9, 0.2, 0.1, 1])

    def _command(self, state: State, ref_pos, ref_vel, ref_acc) -> list[float]:
        """Commanded acceleration (3 floats), clipped to ``max_accel_mps2`` (scalar arithmetic:
        faster than numpy on 3-vectors)."""
        kp, kd = self.kp, self.kd
        acc = [
            float(a) + kp * (float(r) - p) + kd * (float(w) - v)
            for a, r, p, w, v in zip(ref_acc, ref_pos, state.position, ref_vel, state.velocity)
        ]
        norm = math.sqrt(acc[0] ** 2 + acc[1] ** 2 + acc[2] ** 2)
        if norm > self.max_accel_mps2:
            acc = [a * self.max_accel_mps2 / norm for a in acc]
        return acc

    def apply_control(self, state, ref_pos, ref_vel, ref_acc) -> None:
        acc = self._command(state, ref_pos, ref_vel, ref_acc)
        acc[2] += self.sim.gravity_mps2
        pb.applyExternalForce(
            self.body,
            -1,
            [self.mass_kg * a for a in acc],
            state.position,
            pb.WORLD_FRAME,
            physicsClientId=self.sim.cid,
        )


class GroundRobot(PointMass):
    """A point mass held in the plane ``z = radius + gap_m`` (its spawn height).

    The planar part of the reference is tracked as by :class:`PointMass`; the height by a stiff
    PD (``kp_z``, ``kd_z``), so the robot never touches the ground plane.
    """

    name = "ground"

    def __init__(
        self,
        radius_m: float = 0.25,
        mass_kg: float = 10.0,
        kp: float = 225.0,
        kd: float = 30.0,
        max_accel_mps2: float = 30.0,
        gap_m: float = 0.01,
        kp_z: float = 2500.0,
        kd_z: float = 100.0,
    ):
        super().__init__(radius_m, mass_kg, kp, kd, max_accel_mps2)
        self.gap_m, self.kp_z, self.kd_z = float(gap_m), float(kp_z), float(kd_z)

    @property
    def height_m(self) -> float:
        """The plane the robot's centre moves in."""
        return self.radius_m + self.gap_m

    def _create(self, sim, position):
        position = np.array([position[0], position[1], self.height_m])
        return _sphere_body(sim, self.radius_m, self.mass_kg, position, [0.1, 0.5, 0.9, 1])

    def apply_control(self, state, ref_pos, ref_vel, ref_acc) -> None:
        acc = self._command(state, ref_pos, ref_vel, ref_acc)
        acc[2] = (
            self.kp_z * (self.height_m - state.position[2])
            - self.kd_z * state.velocity[2]
            + self.sim.gravity_mps2
        )
        pb.applyExternalForce(
            self.body,
            -1,
            [self.mass_kg * a for a in acc],
            state.position,
            pb.WORLD_FRAME,
            physicsClientId=self.sim.cid,
        )
        # keep it from rolling: a ground robot has no business spinning
        pb.resetBaseVelocity(self.body, angularVelocity=[0, 0, 0], physicsClientId=self.sim.cid)


_URDF = """<?xml version="1.0"?>
<robot name="ibso_quadrotor">
  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0.7853981634"/>
      <geometry><box size="{span} 0.03 0.02"/></geometry>
    </visual>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 -0.7853981634"/>
      <geometry><box size="{span} 0.03 0.02"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{radius}"/></geometry>
    </collision>
  </link>
</robot>
"""


def _cross(a, b) -> tuple[float, float, float]:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _fit(base, delta, fmax: float) -> float:
    """Largest ``lam`` in [0, 1] with ``0 <= base_i + lam delta_i <= fmax`` for every rotor."""
    lam = 1.0
    for b, d in zip(base, delta):
        if d > 1e-12:
            lam = min(lam, max(fmax - b, 0.0) / d)
        elif d < -1e-12:
            lam = min(lam, max(b, 0.0) / -d)
    return lam


class Quadrotor(Follower):
    """A quadrotor rigid body with four thrust-limited rotors and a geometric controller.

    Parameters
    ----------
    radius_m : float
        Safety radius (the collision sphere of the URDF).
    mass_kg : float
    inertia_kgm2 : tuple of 3 floats
        Principal moments (ixx, iyy, izz).
    arm_m : float
        Distance from the centre to each rotor (X configuration).
    max_rotor_thrust_n : float
        Per-rotor thrust limit (the default gives a thrust-to-weight ratio of 3).
    yaw_moment_m : float
        Reaction torque per newton of thrust (``km``).
    drag_linear, drag_quadratic : float
        The true drag ``-c1 v - c2 |v| v`` (N s/m, N s^2/m^2); unknown to the controller.
    kx, kv, ki : float
        Position, velocity and integral gains per unit mass.
    kr, kw : float
        Attitude and angular-rate gains per unit inertia (1/s^2, 1/s).
    max_tilt_deg : float
        Largest tilt of the commanded thrust.
    """

    name = "quadrotor"

    def __init__(
        self,
        radius_m: float = 0.5,
        mass_kg: float = 1.0,
        inertia_kgm2=(0.0082, 0.0082, 0.0149),
        arm_m: float = 0.2,
        max_rotor_thrust_n: float = 7.36,
        yaw_moment_m: float = 0.016,
        drag_linear: float = 0.05,
        drag_quadratic: float = 0.015,
        kx: float = 25.0,
        kv: float = 9.0,
        ki: float = 6.0,
        kr: float = 625.0,
        kw: float = 45.0,
        max_tilt_deg: float = 50.0,
        max_integral_m_s: float = 2.0,
    ):
        super().__init__(radius_m)
        self.mass_kg = float(mass_kg)
        self.J = np.asarray(inertia_kgm2, dtype=float)
        self._J = tuple(float(j) for j in self.J)
        self.arm_m = float(arm_m)
        self.max_rotor_thrust_n = float(max_rotor_thrust_n)
        self.yaw_moment_m = float(yaw_moment_m)
        self.drag_linear, self.drag_quadratic = float(drag_linear), float(drag_quadratic)
        self.kx, self.kv, self.ki, self.kr, self.kw = map(float, (kx, kv, ki, kr, kw))
        self.max_tilt = np.radians(max_tilt_deg)
        self.max_integral = float(max_integral_m_s)
        a = self.arm_m / np.sqrt(2.0)
        self.rotor_xy = np.array([[a, a], [-a, a], [-a, -a], [a, -a]])
        self.spin = np.array([1.0, -1.0, 1.0, -1.0])
        self._rotor_xy, self._spin = self.rotor_xy.tolist(), self.spin.tolist()
        alloc = np.vstack(
            [np.ones(4), self.rotor_xy[:, 1], -self.rotor_xy[:, 0], self.spin * self.yaw_moment_m]
        )
        self._alloc_inv = np.linalg.inv(alloc)
        self._alloc_cols = self._alloc_inv.T.tolist()
        self.last_thrusts = [0.0] * 4

    def urdf(self) -> str:
        """The URDF text of this vehicle."""
        return _URDF.format(
            mass=self.mass_kg,
            ixx=self.J[0],
            iyy=self.J[1],
            izz=self.J[2],
            span=2 * self.arm_m,
            radius=self.radius_m,
        )

    def _create(self, sim, position):
        path = sim.tmp_dir / f"quadrotor_{id(self)}.urdf"
        path.write_text(self.urdf(), encoding="utf-8")
        return pb.loadURDF(
            str(path),
            basePosition=list(position),
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=sim.cid,
        )

    def reset_controller(self) -> None:
        self._integral = (0.0, 0.0, 0.0)
        self.last_thrusts = [0.0] * 4

    def control(self, state: State, ref_pos, ref_vel, ref_acc, dt_s: float) -> list[float]:
        """Rotor thrusts (4 floats) from Lee's controller (no side effects but the integrator).

        Written with scalar arithmetic: on 3-vectors it is several times faster than numpy, and
        the controller runs 240 times per simulated second.
        """
        g = self.sim.gravity_mps2 if self.sim is not None else 9.81
        R = _quat_rows(*state.attitude)
        px, py, pz = state.position
        vx, vy, vz = state.velocity
        rx, ry, rz = (float(c) for c in ref_pos)
        wx, wy, wz = (float(c) for c in ref_vel)
        ax, ay, az = (float(c) for c in ref_acc)
        ex, ey, ez = px - rx, py - ry, pz - rz
        lim = self.max_integral
        ix, iy, iz = (min(max(c + e * dt_s, -lim), lim) for c, e in zip(self._integral, (ex, ey, ez)))
        self._integral = (ix, iy, iz)
        kx, kv, ki = self.kx, self.kv, self.ki
        cx = -kx * ex - kv * (vx - wx) - ki * ix + ax
        cy = -kx * ey - kv * (vy - wy) - ki * iy + ay
        cz = max(-kx * ez - kv * (vz - wz) - ki * iz + az + g, 0.2 * g)
        horiz = math.hypot(cx, cy)
        hmax = cz * math.tan(self.max_tilt)
        if horiz > hmax:  # tilt limit on the commanded thrust direction
            cx, cy = cx * hmax / horiz, cy * hmax / horiz
        m = self.mass_kg
        fx, fy, fz = m * cx, m * cy, m * cz
        fn = math.sqrt(fx * fx + fy * fy + fz * fz)
        b3 = (fx / fn, fy / fn, fz / fn)
        # desired heading: yaw held at zero, b2 = b3 x e1 normalised, b1 = b2 x b3
        b2 = (0.0, b3[2], -b3[1])
        n2 = math.hypot(b2[1], b2[2])
        b2 = (0.0, b2[1] / n2, b2[2] / n2)
        b1 = _cross(b2, b3)
        Rd = (b1, b2, b3)  # columns of the desired attitude
        Rc = [tuple(R[i][j] for i in range(3)) for j in range(3)]  # columns of R
        thrust = fx * Rc[2][0] + fy * Rc[2][1] + fz * Rc[2][2]
        # e_R = 0.5 vee(Rd^T R - R^T Rd); (Rd^T R)_ij = Rd_i . R_j
        a = [[_dot(Rd[i], Rc[j]) for j in range(3)] for i in range(3)]
        eR = (0.5 * (a[2][1] - a[1][2]), 0.5 * (a[0][2] - a[2][0]), 0.5 * (a[1][0] - a[0][1]))
        wxw, wyw, wzw = state.angular_velocity
        om = (
            Rc[0][0] * wxw + Rc[0][1] * wyw + Rc[0][2] * wzw,
            Rc[1][0] * wxw + Rc[1][1] * wyw + Rc[1][2] * wzw,
            Rc[2][0] * wxw + Rc[2][1] * wyw + Rc[2][2] * wzw,
        )  # body rates R^T w
        J = self._J
        Jom = (J[0] * om[0], J[1] * om[1], J[2] * om[2])
        gyro = _cross(om, Jom)
        moment = [J[i] * (-self.kr * eR[i] - self.kw * om[i]) + gyro[i] for i in range(3)]
        return self.mix(thrust, moment)

    def mix(self, thrust: float, moment) -> list[float]:
        """Rotor thrusts for a collective thrust and body moments, within ``[0, max]``.

        Saturation priority: the collective thrust first (clipped to ``[0, 4 max]``), then roll
        and pitch (scaled down together until every rotor fits), yaw last (scaled into what is
        left).  Plain per-rotor clipping would trade attitude authority for yaw and upset the
        thrust; on a sharp manoeuvre that loses the vehicle.
        """
        fmax = self.max_rotor_thrust_n
        thrust = min(max(thrust, 0.0), 4.0 * fmax)
        c0, c1, c2, c3 = self._alloc_cols
        base = [thrust * c for c in c0]
        rp = [moment[0] * a + moment[1] * b for a, b in zip(c1, c2)]
        lam = _fit(base, rp, fmax)
        f = [b + lam * g for b, g in zip(base, rp)]
        yaw = [moment[2] * c for c in c3]
        mu = _fit(f, yaw, fmax)
        return [min(max(fi + mu * g, 0.0), fmax) for fi, g in zip(f, yaw)]

    def apply_control(self, state, ref_pos, ref_vel, ref_acc) -> None:
        cid = self.sim.cid
        f = self.control(state, ref_pos, ref_vel, ref_acc, self.sim.dt_s)
        self.last_thrusts = f
        for (x, y), fi in zip(self._rotor_xy, f):
            pb.applyExternalForce(
                self.body, -1, [0.0, 0.0, fi], [x, y, 0.0], pb.LINK_FRAME, physicsClientId=cid
            )
        yaw = sum(si * fi for si, fi in zip(self._spin, f)) * self.yaw_moment_m
        pb.applyExternalTorque(self.body, -1, [0.0, 0.0, yaw], pb.LINK_FRAME, physicsClientId=cid)
        v = state.velocity
        c = -(self.drag_linear + self.drag_quadratic * math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2))
        pb.applyExternalForce(
            self.body, -1, [c * vi for vi in v], state.position, pb.WORLD_FRAME, physicsClientId=cid
        )


FOLLOWERS = {"pointmass": PointMass, "quadrotor": Quadrotor, "ground": GroundRobot}


def make_follower(name: str, radius_m: float | None = None, **params) -> Follower:
    """A follower by name (``pointmass``, ``quadrotor``, ``ground``)."""
    try:
        cls = FOLLOWERS[name]
    except KeyError:
        raise InputError(f"follower: unknown follower {name!r}; choose from {', '.join(FOLLOWERS)}") from None
    if radius_m is not None:
        params["radius_m"] = radius_m
    return cls(**params)
