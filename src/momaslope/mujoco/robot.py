"""The MuJoCo model of a robot on a slope as a plant: set ζ, read ζ and q̇, step with τ, read the contacts.

Every call into the MuJoCo library for a run is here: the ``"contact"`` MJCF of :mod:`.mjcf` (a free platform on
the plane z_S = 0, rolling by friction), the settling of the contacts before a run, the measurement the
controller reads (Remark 2 of Liu & Li: ζ and q̇), F_ext through ``xfrc_applied``, and the contact readings
(slip velocities, normal and friction forces, lift-off, tilt). The loop that drives it is the one of every
plant (:mod:`momaslope.sim.plants`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._extras import require
from ..model.kinematics import euler_zyz, euler_zyz_rate_matrix, rot_y, wrap_angle
from .mjcf import CASTER_GEOM, END_EFFECTOR_SITE, PLATFORM_BODY, WHEEL_BODIES, WHEEL_GEOMS, joint_names, link_body, \
    robot_mjcf

__all__ = ["MujocoRobot", "ContactState", "contact_violation", "CONTACTS", "SLIDING_FRACTION", "SETTLE_S"]

CONTACTS = ("L", "R", "C")  # left wheel, right wheel, caster (DESIGN.md order)
#: A wheel counts as sliding when its friction force reaches this fraction of μ·N (the cone's boundary).
SLIDING_FRACTION = 0.999
#: Simulated time (s) the contacts settle to their static penetration before a run (see MujocoRobot.settle).
SETTLE_S = 0.05


@dataclass(frozen=True)
class ContactState:
    """Contact readings at one instant: per wheel slip velocity (m/s) along and across the heading, the
    normal and friction force per contact [L, R, C] (N), O_m's height offset (m), the tilt (rad)."""

    slip_longitudinal: np.ndarray
    slip_lateral: np.ndarray
    normal: np.ndarray
    friction: np.ndarray
    liftoff: float
    tilt: float


class MujocoRobot:
    """The compiled MuJoCo model of a robot on a slope, with its data: set ζ, read ζ and q̇, step with τ.

    Parameters
    ----------
    robot : the robot description; slope_deg : θs (deg); friction : μ of the wheels (> 0);
    timestep : MuJoCo's step (s).
    """

    def __init__(self, robot, slope_deg: float, *, friction: float, timestep: float):
        require("mujoco", "the MuJoCo plant (integration.plant = \"mujoco\")")
        import mujoco
        self._mj = mujoco
        self.robot = robot
        self.friction = float(friction)
        self.model = mujoco.MjModel.from_xml_string(robot_mjcf(robot, slope_deg, variant="contact",
                                                               friction=friction, timestep=timestep))
        self.data = mujoco.MjData(self.model)
        model = self.model
        names = joint_names(robot.n_joints)
        self._qpos = np.array([model.jnt_qposadr[model.joint(name).id] for name in names])
        self._qvel = np.array([model.jnt_dofadr[model.joint(name).id] for name in names])
        self._actuators = np.array([model.actuator(name).id for name in names])
        self._platform = model.body(PLATFORM_BODY).id
        self._wheels = [model.body(name).id for name in WHEEL_BODIES]
        self._geoms = [model.geom(name).id for name in WHEEL_GEOMS] + [model.geom(CASTER_GEOM).id]
        self._end_body = model.body(link_body(robot.n_joints)).id
        self._site = model.site(END_EFFECTOR_SITE).id
        self._free_qpos = model.jnt_qposadr[model.joint("platform_free").id]
        self.rotation_base_slope = rot_y(-math.radians(float(slope_deg)))  # ᴮR_S of eq. (1)
        self._yaw = 0.0
        self._jacp = np.zeros((3, model.nv))
        self._point = np.zeros(3)
        self._force = np.zeros(6)

    def set_state(self, zeta: np.ndarray, qdot: np.ndarray) -> None:
        """Place the robot at ζ, the wheels touching the plane, with wheel and joint rates q̇ and the
        platform at rest (a run starts from rest, where this is the no-slip state)."""
        mujoco, data = self._mj, self.data
        mujoco.mj_resetData(self.model, data)
        a = self._free_qpos
        half = 0.5 * float(zeta[2])
        data.qpos[a:a + 3] = [zeta[0], zeta[1], self.robot.platform.wheel_radius]
        data.qpos[a + 3:a + 7] = [math.cos(half), 0.0, 0.0, math.sin(half)]
        data.qpos[self._qpos] = zeta[3:]
        data.qvel[self._qvel] = qdot
        self._yaw = float(zeta[2])
        mujoco.mj_forward(self.model, data)

    def settle(self, duration_s: float, holding_torque: np.ndarray) -> None:
        """Let the contacts reach their static state before a run, then put the robot back at its ζ, at rest.

        MuJoCo's contacts are soft: started at zero penetration, the wheels would slide while the normal
        forces build up. For ``duration_s`` the motors apply ``holding_torque`` (the model's static torque
        S̄ᵀG at the start) plus a stiff joint PD (natural frequency 100 rad/s on each joint's own inertia) that
        holds every joint; afterwards x, y, heading and joints are reset, penetration and tilt kept.
        """
        mujoco, model, data = self._mj, self.model, self.data
        a = self._free_qpos
        planar = data.qpos[[a, a + 1]].copy()
        target = 2.0 * math.atan2(data.qpos[a + 6], data.qpos[a + 3])
        joints = data.qpos[self._qpos].copy()
        full = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, full)
        inertia = np.diag(full)[self._qvel]
        omega = 100.0
        stiffness, damping = omega ** 2 * inertia, 2.0 * omega * inertia
        data.xfrc_applied[:] = 0.0
        for _ in range(int(round(duration_s / model.opt.timestep))):
            data.ctrl[self._actuators] = holding_torque - stiffness * (data.qpos[self._qpos] - joints) \
                - damping * data.qvel[self._qvel]
            mujoco.mj_step(model, data)
        tilt = data.qpos[a + 3:a + 7].copy()  # keep roll and pitch, restore the heading about z_S
        yaw = math.atan2(2 * (tilt[0] * tilt[3] + tilt[1] * tilt[2]), 1 - 2 * (tilt[2] ** 2 + tilt[3] ** 2))
        correction = np.array([math.cos(0.5 * (target - yaw)), 0.0, 0.0, math.sin(0.5 * (target - yaw))])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, correction, tilt)
        data.qpos[a + 3:a + 7] = quat / np.linalg.norm(quat)
        data.qpos[[a, a + 1]] = planar
        data.qpos[self._qpos] = joints
        data.qvel[:] = 0.0
        data.time = 0.0
        mujoco.mj_forward(model, data)

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(ζ, q̇) as the controller measures them: O_m's x, y and heading from the free body (the heading
        unwrapped continuously), the wheel and joint angles and rates."""
        data = self.data
        rotation = data.xmat[self._platform].reshape(3, 3)
        heading = math.atan2(rotation[1, 0], rotation[0, 0])
        self._yaw += float(wrap_angle(heading - self._yaw))
        position = data.xpos[self._platform]
        zeta = np.concatenate([[position[0], position[1], self._yaw], data.qpos[self._qpos]])
        return zeta, data.qvel[self._qvel].copy()

    def apply_external_force(self, f_ext: np.ndarray) -> None:
        """Set ``xfrc_applied`` of the last link to F_ext (6,) at the end-effector origin: a force along B's
        axes (N), then generalised forces conjugate to the Euler angles (as in SlopeModel), moved to the
        body's COM where MuJoCo applies it."""
        data = self.data
        wrench = data.xfrc_applied[self._end_body]
        if not np.any(f_ext):
            wrench[:] = 0.0
            return
        f_ext = np.asarray(f_ext, dtype=float)
        rotation_sb = self.rotation_base_slope.T
        force = rotation_sb @ f_ext[:3]
        moment = np.zeros(3)
        if np.any(f_ext[3:]):  # a physical moment m in B has E(φ, θ)ᵀm = the Euler components
            euler = euler_zyz(self.rotation_base_slope @ data.site_xmat[self._site].reshape(3, 3))
            moment = rotation_sb @ np.linalg.solve(euler_zyz_rate_matrix(euler).T, f_ext[3:])
        lever = data.site_xpos[self._site] - data.xipos[self._end_body]
        wrench[:3] = force
        wrench[3:] = moment + np.cross(lever, force)

    def step(self, tau: np.ndarray, f_ext: np.ndarray) -> None:
        """One MuJoCo step with motor torques τ (N·m) and F_ext (6,) at the end-effector."""
        self.data.ctrl[self._actuators] = tau
        self.apply_external_force(f_ext)
        self._mj.mj_step(self.model, self.data)

    def end_effector_position(self) -> np.ndarray:
        """The end-effector origin (DH frame n) as MuJoCo places it, in frame B (m)."""
        return self.rotation_base_slope @ self.data.site_xpos[self._site]

    def slip_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Velocity (m/s) of each wheel's lowest material point along the platform's heading and across it,
        both in the slope plane: zero when the wheel rolls without slipping."""
        mujoco, model, data = self._mj, self.model, self.data
        rotation = data.xmat[self._platform]  # row-major 3×3: the heading is its first column in the plane
        hx, hy = float(rotation[0]), float(rotation[3])
        norm = max(math.hypot(hx, hy), 1e-12)
        hx, hy = hx / norm, hy / norm
        radius = self.robot.platform.wheel_radius
        longitudinal, lateral = np.zeros(2), np.zeros(2)
        point, jacp, qvel = self._point, self._jacp, data.qvel
        for index, body in enumerate(self._wheels):
            point[:] = data.xpos[body]
            point[2] -= radius  # the wheel's lowest point
            mujoco.mj_jac(model, data, jacp, None, point, body)
            vx, vy = float(jacp[0] @ qvel), float(jacp[1] @ qvel)
            longitudinal[index], lateral[index] = vx * hx + vy * hy, -vx * hy + vy * hx
        return longitudinal, lateral

    def contact_state(self) -> ContactState:
        """Slip velocities, contact forces, lift-off and tilt now (after the last step)."""
        mujoco, model, data = self._mj, self.model, self.data
        longitudinal, lateral = self.slip_velocities()
        normal, friction = np.zeros(3), np.zeros(3)
        for i in range(data.ncon):
            geoms = (data.contact.geom1[i], data.contact.geom2[i])
            for slot, geom in enumerate(self._geoms):
                if geom in geoms:
                    mujoco.mj_contactForce(model, data, i, self._force)
                    normal[slot] += self._force[0]
                    friction[slot] += math.hypot(self._force[1], self._force[2])
        rotation = data.xmat[self._platform].reshape(3, 3)
        liftoff = float(data.xpos[self._platform][2] - self.robot.platform.wheel_radius)
        tilt = float(math.acos(max(-1.0, min(1.0, rotation[2, 2]))))
        return ContactState(longitudinal, lateral, normal, friction, liftoff, tilt)

    def wheel_slip_speeds(self) -> np.ndarray:
        """The slip speed ‖slip velocity‖ (m/s) of the two wheels' contact points."""
        return np.hypot(*self.slip_velocities())


def contact_violation(normal, friction_force, friction: float) -> str:
    """What is wrong with the contacts ('' if nothing): a contact lost (a normal force [L, R, C] ≤ 0, N), or a
    wheel sliding (its friction force at :data:`SLIDING_FRACTION` of μ·N)."""
    lost = [name for name, force in zip(("left wheel", "right wheel", "caster"), normal) if force <= 0.0]
    if lost:
        return "contact lost: " + ", ".join(lost)
    sliding = [name for name, load, tangential in zip(("left wheel", "right wheel"), normal, friction_force)
               if tangential >= SLIDING_FRACTION * friction * load]
    return "sliding: " + ", ".join(sliding) if sliding else ""
