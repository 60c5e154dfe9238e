"""The MuJoCo model of a robot on a slope as a plant: set ζ, read ζ and q̇, step with τ, read the contacts.

Every call into the MuJoCo library for a run is here (and, for compiled code, in :mod:`.capi` and
:mod:`.kernels`): the ``"contact"`` MJCF of :mod:`.mjcf` (a free platform on the plane z_S = 0, rolling by
friction), the settling of the contacts before a run, the measurement the controller reads (Remark 2 of Liu &
Li: ζ and q̇), F_ext through ``xfrc_applied``, and the contact readings (slip velocities at the contact points,
normal and friction forces, lift-off, tilt). The loops that drive it are those of every plant
(:mod:`momaslope.sim.plants`) and the compiled MuJoCo loop (:mod:`momaslope.sim.mujoco_loop`).

One step is ``mj_step1`` (kinematics, contacts and constraint rows at the state now), the inputs (τ into
``ctrl``, F_ext into ``xfrc_applied`` from those fresh kinematics), then ``mj_step2`` (forces, noslip, the Euler
integration): the same as ``mj_step`` with the inputs set before it, and the split MuJoCo provides for inputs
that depend on the state. The contact readings of a log sample are taken after :meth:`MujocoRobot.forward` at
that sample, under the inputs of the period it starts, so that the state, the inputs and the contact forces are
of one instant (as the model's contact forces at that sample are); ``mj_forward`` changes no state (the
trajectory is the same with or without it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._extras import require
from ..model.kinematics import rot_y
from .kernels import (MujocoArrays, MujocoIndex, external_wrench_into, measure_into, wheel_contact_points_into,
                      wheel_slip_into)
from .mjcf import (CASTER_GEOM, CONTACT_TIME_CONSTANT_S, END_EFFECTOR_SITE, PLATFORM_BODY, WHEEL_BODIES, WHEEL_GEOMS,
                   joint_names, link_body, robot_mjcf)

__all__ = ["MujocoRobot", "ContactState", "contact_violation", "CONTACTS", "SLIDING_FRACTION", "SETTLE_S"]

CONTACTS = ("L", "R", "C")  # left wheel, right wheel, caster (DESIGN.md order)
#: A wheel counts as sliding when its friction force reaches this fraction of μ·N (the cone's boundary).
SLIDING_FRACTION = 0.999
#: Simulated time (s) the contacts settle to their static penetration before a run (see MujocoRobot.settle).
SETTLE_S = 0.05


@dataclass(frozen=True)
class ContactState:
    """Contact readings at one instant: per wheel [L, R] the slip velocity (m/s) of the material point at its
    contact along and across the heading; per contact [L, R, C] the normal force and the friction force's
    magnitude (N); per wheel the friction force along and across the heading (N, the slope's force on the
    wheel, as the model's tangential forces); O_m's height offset (m), the tilt (rad)."""

    slip_longitudinal: np.ndarray
    slip_lateral: np.ndarray
    normal: np.ndarray
    friction: np.ndarray
    friction_longitudinal: np.ndarray
    friction_lateral: np.ndarray
    liftoff: float
    tilt: float


class MujocoRobot:
    """The compiled MuJoCo model of a robot on a slope, with its data: set ζ, read ζ and q̇, step with τ.

    Parameters
    ----------
    robot : the robot description; slope_deg : θs (deg); friction : μ of the wheels (> 0);
    timestep : MuJoCo's step (s); contact_time_constant_s : the contacts' solref time constant (s).
    """

    def __init__(self, robot, slope_deg: float, *, friction: float, timestep: float,
                 contact_time_constant_s: float = CONTACT_TIME_CONSTANT_S):
        require("mujoco", "the MuJoCo plant (integration.plant = \"mujoco\")")
        import mujoco
        self._mj = mujoco
        self.robot = robot
        self.friction = float(friction)
        self.model = mujoco.MjModel.from_xml_string(robot_mjcf(
            robot, slope_deg, variant="contact", friction=friction, timestep=timestep,
            contact_time_constant_s=contact_time_constant_s))
        self.data = mujoco.MjData(self.model)
        model, data = self.model, self.data
        names = joint_names(robot.n_joints)
        self._qpos = np.array([model.jnt_qposadr[model.joint(name).id] for name in names], dtype=np.int64)
        self._qvel = np.array([model.jnt_dofadr[model.joint(name).id] for name in names], dtype=np.int64)
        self._actuators = np.array([model.actuator(name).id for name in names], dtype=np.int64)
        self._platform = model.body(PLATFORM_BODY).id
        self._wheels = [model.body(name).id for name in WHEEL_BODIES]
        self._geoms = [model.geom(name).id for name in WHEEL_GEOMS] + [model.geom(CASTER_GEOM).id]
        self._end_body = model.body(link_body(robot.n_joints)).id
        self._site = model.site(END_EFFECTOR_SITE).id
        self._free_qpos = int(model.jnt_qposadr[model.joint("platform_free").id])
        self.rotation_base_slope = rot_y(-math.radians(float(slope_deg)))  # ᴮR_S of eq. (1)
        self._yaw = np.zeros(1)  # the unwrapped heading (rad), carried between measurements
        wheels = np.array(self._wheels, dtype=np.int64)
        self.index = MujocoIndex(
            free_qpos=self._free_qpos, qpos=self._qpos, qvel=self._qvel, actuators=self._actuators,
            platform=int(self._platform), end_body=int(self._end_body), site=int(self._site),
            wheel_geoms=np.array(self._geoms[:2], dtype=np.int64), wheel_bodies=wheels,
            wheel_roots=np.ascontiguousarray(model.body_rootid[wheels], dtype=np.int64),
            radius=float(robot.platform.wheel_radius),
            rotation_slope_base=np.ascontiguousarray(self.rotation_base_slope.T))
        #: Views onto this robot's mjData for the kernels of :mod:`.kernels` (valid while ``data`` lives).
        self.arrays = MujocoArrays(data.qpos, data.qvel, data.ctrl, data.xfrc_applied, data.xmat, data.cvel,
                                   data.subtree_com, data.geom_xpos, data.site_xpos, data.site_xmat, data.xipos)
        self._points = np.zeros((2, 3))
        self._slip = np.zeros((2, 2))
        self._force = np.zeros(6)
        self._zeta, self._qdot = np.zeros(robot.n_joints + 5), np.zeros(robot.n_joints + 2)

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
        self._yaw[0] = float(zeta[2])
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
        """(ζ, q̇) as the controller measures them: O_m's x, y and heading from the free joint (the heading
        unwrapped continuously), the wheel and joint angles and rates (:func:`.kernels.measure_into`)."""
        measure_into(self.arrays, self.index, self._yaw, self._zeta, self._qdot)
        return self._zeta.copy(), self._qdot.copy()

    def apply_external_force(self, f_ext: np.ndarray) -> None:
        """Set ``xfrc_applied`` of the last link to F_ext (6,) at the end-effector origin: a force along B's
        axes (N), then generalised forces conjugate to the Euler angles (as in SlopeModel), moved to the
        body's COM where MuJoCo applies it (:func:`.kernels.external_wrench_into`; needs fresh kinematics)."""
        external_wrench_into(self.arrays, self.index, np.ascontiguousarray(f_ext, dtype=float))

    def step(self, tau: np.ndarray, f_ext: np.ndarray) -> None:
        """One MuJoCo step with motor torques τ (N·m) and F_ext (6,) at the end-effector (module docstring)."""
        mujoco, model, data = self._mj, self.model, self.data
        mujoco.mj_step1(model, data)
        data.ctrl[self._actuators] = tau
        self.apply_external_force(f_ext)
        mujoco.mj_step2(model, data)

    def forward(self, tau: np.ndarray, f_ext: np.ndarray) -> None:
        """Every derived quantity (kinematics, contacts, contact forces) at the state now under the inputs τ and
        F_ext, without stepping: the kinematics, then the wrench from them, then ``mj_forward``."""
        mujoco, model, data = self._mj, self.model, self.data
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        data.ctrl[self._actuators] = tau
        self.apply_external_force(f_ext)
        mujoco.mj_forward(model, data)

    def end_effector_position(self) -> np.ndarray:
        """The end-effector origin (DH frame n) as MuJoCo places it, in frame B (m)."""
        return self.rotation_base_slope @ self.data.site_xpos[self._site]

    def contact_points(self) -> np.ndarray:
        """(2, 3) each wheel's point of contact in S (m): ``data.contact.pos`` of its contact with the plane, its
        lowest point if it has none (after :meth:`forward`)."""
        data, points = self.data, self._points
        wheel_contacts = {}
        for i in range(data.ncon):
            for wheel, geom in enumerate(self._geoms[:2]):
                if geom in (data.contact.geom1[i], data.contact.geom2[i]):
                    wheel_contacts[wheel] = i
        for wheel, body in enumerate(self._wheels):
            if wheel in wheel_contacts:
                points[wheel] = data.contact.pos[wheel_contacts[wheel]]
            else:
                points[wheel] = data.geom_xpos[self._geoms[wheel]]
                points[wheel, 2] -= self.robot.platform.wheel_radius
        return points.copy()

    def slip_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Velocity (m/s) of each wheel's material point at its contact (:meth:`contact_points`) along the
        platform's heading and across it, in the slope plane: zero when the wheel rolls without slipping,
        the sliding velocity when it slides (after :meth:`forward`)."""
        points = self.contact_points()
        wheel_slip_into(self.arrays, self.index, points, self._slip[0], self._slip[1])
        return self._slip[0].copy(), self._slip[1].copy()

    def wheel_slip_speeds(self) -> np.ndarray:
        """‖slip velocity‖ (m/s) of the two wheels' material points at their contacts, as the last step left the
        derived quantities (of the state it started from: one state throughout; contact points of MuJoCo's
        sphere–plane rule, :func:`.kernels.wheel_contact_points_into`)."""
        wheel_contact_points_into(self.arrays, self.index, self._points)
        wheel_slip_into(self.arrays, self.index, self._points, self._slip[0], self._slip[1])
        return np.hypot(self._slip[0], self._slip[1])

    def contact_state(self) -> ContactState:
        """Slip velocities, contact forces, lift-off and tilt now (after :meth:`forward`)."""
        mujoco, model, data = self._mj, self.model, self.data
        longitudinal, lateral = self.slip_velocities()
        normal, friction = np.zeros(3), np.zeros(3)
        tangential = np.zeros((2, 3))  # per wheel, in S
        for i in range(data.ncon):
            geoms = (data.contact.geom1[i], data.contact.geom2[i])
            for slot, geom in enumerate(self._geoms):
                if geom in geoms:
                    mujoco.mj_contactForce(model, data, i, self._force)  # in the contact frame: normal, t1, t2
                    frame = data.contact.frame[i].reshape(3, 3)  # rows: the normal and the two tangents, in S
                    # the force on the robot: MuJoCo's contact force acts on geom2 from geom1 along the normal
                    sign = 1.0 if data.contact.geom2[i] == geom else -1.0
                    normal[slot] += self._force[0]
                    friction[slot] += math.hypot(self._force[1], self._force[2])
                    if slot < 2:
                        tangential[slot] += sign * (self._force[1] * frame[1] + self._force[2] * frame[2])
        rotation = data.xmat[self._platform].reshape(3, 3)
        heading = np.array([rotation[0, 0], rotation[1, 0], 0.0])
        heading /= max(np.linalg.norm(heading), 1e-12)
        across = np.array([-heading[1], heading[0], 0.0])
        liftoff = float(data.xpos[self._platform][2] - self.robot.platform.wheel_radius)
        tilt = float(math.acos(max(-1.0, min(1.0, rotation[2, 2]))))
        return ContactState(longitudinal, lateral, normal, friction, tangential @ heading, tangential @ across,
                            liftoff, tilt)

    def compiled(self):
        """(:class:`~.kernels.MujocoArrays`, :class:`~.kernels.MujocoIndex`, the unwrapped-heading state (1,)) for
        compiled code that measures and steps this robot (:mod:`momaslope.sim.mujoco_loop`)."""
        return self.arrays, self.index, self._yaw


def contact_violation(normal, friction_force, friction: float) -> str:
    """What is wrong with the contacts ('' if nothing): a contact lost (a normal force [L, R, C] ≤ 0, N), or a
    wheel sliding (its friction force at :data:`SLIDING_FRACTION` of μ·N)."""
    lost = [name for name, force in zip(("left wheel", "right wheel", "caster"), normal) if force <= 0.0]
    if lost:
        return "contact lost: " + ", ".join(lost)
    sliding = [name for name, load, tangential in zip(("left wheel", "right wheel"), normal, friction_force)
               if tangential >= SLIDING_FRACTION * friction * load]
    return "sliding: " + ", ".join(sliding) if sliding else ""
