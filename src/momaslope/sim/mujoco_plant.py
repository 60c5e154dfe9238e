"""MuJoCo as the plant of a run: the same controller, measurements, disturbances and log as the model loop.

The robot is the ``"contact"`` MJCF of :mod:`momaslope.mujoco.mjcf`: a free platform on the plane z_S = 0,
rolling by friction. Every control period T_c the controller reads what Remark 2 of Liu & Li says it
measures — ζ (x_m, y_m from the free body's origin O_m, φ_m its heading, the wheel and arm joint angles)
and q̇ (the wheel and arm joint velocities); x = FK(ζ) and ẋ = J·q̇ are the model's, as in the model loop.
τ is held over the period (zero-order hold) while MuJoCo takes ``substeps`` steps of T_c/substeps; the
disturbance torques are added to the motors and F_ext acts at the end-effector through ``xfrc_applied``,
both at their value at each step's midpoint, as in :func:`momaslope.sim.simulator.simulate`.

Logged besides the model loop's columns: each wheel's contact-point slip velocity along the platform's
heading and across it (mm/s) and its accumulated slip distance (mm), MuJoCo's normal and friction force at
each contact [left, right, caster] (N), O_m's height above its no-penetration value (``liftoff_mm``), the
platform's tilt from the slope normal (deg), the end-effector position MuJoCo computes (``mj_p_*``, m, in B)
and a ``contact_violation`` flag (a contact lost, or a wheel's friction force at the cone μ·N: sliding).
"""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..control.base import ControlOutput, Controller
from ..reference import Reference
from ..errors import SimulationDiverged
from ..model import SlopeModel
from ..model.kinematics import euler_zyz, euler_zyz_rate_matrix, rot_y, wrap_angle
from ..control.law import NFS_ADAPT, NFS_EVALUATE, NFS_HOLD, make_law_workspace
from ..model.compiled import CompiledModel
from .compiled_loop import choose_engine, law_period
from .disturbances import Disturbances, disturbance_at
from .simulator import Result, SampleLog, SimulationSettings, check_sample, column_names, record_sample
from ..mujoco.mjcf import CASTER_GEOM, END_EFFECTOR_SITE, PLATFORM_BODY, WHEEL_BODIES, WHEEL_GEOMS, joint_names, \
    link_body, robot_mjcf

__all__ = ["MujocoRobot", "ContactState", "simulate_mujoco", "CONTACTS", "SLIDING_FRACTION"]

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
        """|slip velocity| (m/s) of the two wheels' contact points."""
        return np.hypot(*self.slip_velocities())


def _violation(state: ContactState, friction: float) -> str:
    """What is wrong with the contacts ('' if nothing): a contact lost, or a wheel sliding."""
    lost = [name for name, force in zip(("left wheel", "right wheel", "caster"), state.normal) if force <= 0.0]
    if lost:
        return "contact lost: " + ", ".join(lost)
    sliding = [name for name, normal, tangential in zip(("left wheel", "right wheel"), state.normal, state.friction)
               if tangential >= SLIDING_FRACTION * friction * normal]
    return "sliding: " + ", ".join(sliding) if sliding else ""


def _log_contacts(log: SampleLog, robot: MujocoRobot, state: ContactState, slip_distance: np.ndarray,
                  violation: str) -> None:
    for index, wheel in enumerate(("L", "R")):
        log.add(f"slip_long_{wheel}", 1e3 * float(state.slip_longitudinal[index]))
        log.add(f"slip_lat_{wheel}", 1e3 * float(state.slip_lateral[index]))
        log.add(f"slip_distance_{wheel}", 1e3 * float(slip_distance[index]))
    for index, contact in enumerate(CONTACTS):
        log.add(f"normal_{contact}", float(state.normal[index]))
        log.add(f"friction_{contact}", float(state.friction[index]))
    log.add("liftoff_mm", 1e3 * state.liftoff)
    log.add("tilt_deg", math.degrees(state.tilt))
    log.add_block("mj_", ["p_x", "p_y", "p_z"], robot.end_effector_position())
    log.add("contact_violation", 1.0 if violation else 0.0)


class _CompiledLawStepper:
    """The controller's compiled law called once per period on MuJoCo's measurements (what
    :func:`~momaslope.sim.compiled_loop.simulate_compiled` does on the model plant): the reference segments,
    the compiled kinematics and the law kernel in one dispatch instead of the Python controller's
    ``compute``. At the logged samples the Python controller rebuilds the signals from the recorded ∫γ and
    compensation (``signals_at``); at the end it takes over the loop's state (``resume_sampled``)."""

    def __init__(self, plant, controller, reference, disturbances, period: float, measures_force: bool):
        self._disturbance_arrays = disturbances.compiled_arrays()
        self._tau_dist, self._force_dist = np.zeros(plant.n_q), np.zeros(6)
        self._no_force = np.zeros(6)
        compiled = CompiledModel.from_model(plant)
        self.params, self.work = compiled.params, compiled.workspace()
        controller_model = getattr(controller, "compensation_model", lambda: None)()
        model = compiled if controller_model is None else controller_model
        self.model_params, self.model_work = model.params, model.workspace()
        self.controller, self.period, self.measures_force = controller, period, bool(measures_force)
        self.law = controller.compiled_law()
        m = self.law.gains.rows.size
        self.law_work = make_law_workspace(plant.n_q, m, self.law.nfs_centers.shape[2], with_parts=False)
        self.integral, self.first_call, self.held = controller.compiled_state()
        self.g = self.held.copy()
        self.g_step = np.zeros(m)
        self.update_every = int(getattr(controller, "update_every", 1))
        self.segments, self.segment_step = reference.coefficients, reference.step_s
        self.pose, self.jacobian = np.zeros(6), np.zeros((6, plant.n_q))
        self.zeta_dot, self.reference = np.zeros(plant.n_zeta), np.zeros((3, 6))
        self.uses_compensation = getattr(controller, "compensation_name", None) is not None
        self.calls = 0

    def step(self, k: int, t: float, zeta, qdot, f_measured, *, final: bool, want_output: bool):
        """τ for period ``k`` at time ``t`` (s) (and, if ``want_output``, the ControlOutput for the log)."""
        integral_before = self.integral.copy()
        if final:
            mode = NFS_EVALUATE
            self.held[:] = self.g
        elif (self.first_call + k) % self.update_every == 0:
            mode = NFS_ADAPT
        else:
            mode = NFS_HOLD
        adapt = mode == NFS_ADAPT and self.first_call + k > 0
        g_before = self.g.copy() if adapt else None
        force = self._no_force if f_measured is None else np.ascontiguousarray(f_measured, dtype=float)
        ok = law_period(self.params, self.work, self.law, self.law_work, self.model_params, self.model_work,
                              self.segments, self.segment_step, t, zeta, qdot, force,
                              self.measures_force and f_measured is not None, self.integral, self.g, mode,
                              self.period * self.update_every, 0.0 if final else self.period, self.pose,
                              self.jacobian, self.zeta_dot, self.reference)
        tau = self.law_work.tau.copy()
        if not ok or not math.isfinite(float(tau.sum())):
            raise SimulationDiverged(t, "non-finite torque from the controller")
        if adapt:
            self.g_step[:] = np.abs(self.g - g_before)
        if not final:
            self.calls = k + 1
        if not want_output:
            return tau, None
        ref = self.reference_now()
        output = self.controller.signals_at(zeta, qdot, ref, integral=integral_before,
                                            compensation=self.g.copy() if self.uses_compensation else None,
                                            f_ext=f_measured)
        output.signals["tau"] = tau.copy()
        if "g_hat_step" in output.signals:
            phi = self.law.nfs_phi
            output.signals["nfs_effective_rules"] = 1.0 / np.sum(phi ** 2, axis=1)
            output.signals["g_hat_step"] = self.g_step.copy()
        return tau, ControlOutput(tau=tau, state_rate=output.state_rate, signals=output.signals)

    def disturbances_at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(τ_dist, F_ext) at ``t`` (s) by the compiled loop's kernel (buffers, overwritten by the next call)."""
        disturbance_at(t, *self._disturbance_arrays, self._tau_dist, self._force_dist)
        return self._tau_dist, self._force_dist

    def reference_now(self) -> Reference:
        """x_d, ẋ_d, ẍ_d of the last :meth:`step` (copies)."""
        return Reference(pose=self.reference[0].copy(), velocity=self.reference[1].copy(),
                         acceleration=self.reference[2].copy())

    def finish(self, completed: bool) -> None:
        """Hand the loop's ∫γ, call count and held ĝ back to the controller."""
        self.controller.resume_sampled(integral=self.integral, calls=self.first_call + self.calls,
                                       held_g_hat=self.held if completed else self.g.copy())


def simulate_mujoco(plant: SlopeModel, controller: Controller, reference: Callable[[float], Reference],
                    disturbances: Disturbances, settings: SimulationSettings, *, zeta0: np.ndarray,
                    qdot0: np.ndarray, friction: float, on_violation: str = "report",
                    controller_measures_force: bool = False,
                    progress: Callable[[float], None] | None = None, compiled_law: bool = False) -> Result:
    """Run the closed loop on MuJoCo from (ζ0, q̇0) and return the same :class:`Result` as ``simulate``.

    Parameters
    ----------
    plant : the model of the same robot and slope: its kinematics turn the measured ζ, q̇ into x and
        ẋ = J·q̇ for the log (as the controller does); its dynamics are not used.
    controller, reference, disturbances, settings : as for :func:`momaslope.sim.simulator.simulate`
        (``settings.mode`` must be ``"sampled"``).
    friction : μ of the wheels; on_violation : ``"report"`` (log it) or ``"stop"`` (end the run there).
    compiled_law : call the controller's compiled law each period (the controller must have one and the
        reference must be a :class:`~momaslope.sim.reference.SampledReference`) instead of its Python
        ``compute``: the same law kernel and kinematics as the compiled loop, several times faster.

    Raises
    ------
    ValueError
        If ``settings.mode`` is not ``"sampled"`` or ``on_violation`` is unknown.
    """
    if settings.mode != "sampled":
        raise ValueError("the MuJoCo plant runs a sampled controller only (integration.mode = \"sampled\")")
    if on_violation not in ("report", "stop"):
        raise ValueError(f"on_violation must be 'report' or 'stop', got {on_violation!r}")
    names = column_names(plant.n_joints)
    period = settings.control_period_s
    steps = int(round(settings.duration_s / period))
    substeps = settings.substeps
    dt = period / substeps
    log_every = max(1, int(round(settings.log_period_s / period)))
    robot = MujocoRobot(plant.robot, plant.slope_deg, friction=friction, timestep=dt)
    robot.set_state(np.asarray(zeta0, dtype=float), np.asarray(qdot0, dtype=float))
    zeta0 = np.asarray(zeta0, dtype=float)
    robot.settle(SETTLE_S, plant.null_space(zeta0).T @ plant.gravity(zeta0))
    slip_distance = np.zeros(2)
    log = SampleLog()
    failure = None
    first_violation = None
    start = _time.perf_counter()

    def measured_force(t):
        return disturbances.force(t) if controller_measures_force else None

    def record(t, zeta, qdot, ref, output, tau_disturbance, force):
        nonlocal first_violation
        state = np.concatenate([zeta, qdot])
        error, condition = record_sample(log, plant, names, t, state, ref, output, tau_disturbance, force)
        contacts = robot.contact_state()
        violation = _violation(contacts, friction) if t > 0 else ""
        _log_contacts(log, robot, contacts, slip_distance, violation)
        check_sample(settings, t, state, error, condition)
        if violation and first_violation is None:
            first_violation = (t, violation)
        if violation and on_violation == "stop":
            raise SimulationDiverged(t, f"contact violation ({violation})")

    stepper = _CompiledLawStepper(plant, controller, reference, disturbances, period, controller_measures_force) \
        if compiled_law else None
    try:
        for k in range(steps):
            t = k * period
            zeta, qdot = robot.measure()
            logged = k % log_every == 0
            if stepper is not None:
                tau, output = stepper.step(k, t, zeta, qdot, measured_force(t), final=False, want_output=logged)
                ref = stepper.reference_now() if logged else None
            else:
                ref = reference(t)
                output = controller.compute(t, zeta, qdot, ref, period, measured_force(t))
                tau = np.asarray(output.tau, dtype=float)
                if not np.all(np.isfinite(tau)):
                    raise SimulationDiverged(t, "non-finite torque from the controller")
            if logged:
                record(t, zeta, qdot, ref, output, disturbances.torque(t + 0.5 * dt), disturbances.force(t + 0.5 * dt))
            for j in range(substeps):
                t_mid = t + j * dt + 0.5 * dt
                if stepper is not None:
                    torque, force = stepper.disturbances_at(t_mid)
                    robot.step(tau + torque, force)
                else:
                    robot.step(tau + disturbances.torque(t_mid), disturbances.force(t_mid))
            slip_distance += period * robot.wheel_slip_speeds()
            if progress is not None:
                progress((k + 1) * period)
        t = steps * period
        zeta, qdot = robot.measure()
        if stepper is not None:
            _, output = stepper.step(steps, t, zeta, qdot, measured_force(t), final=True, want_output=True)
            ref = stepper.reference_now()
        else:
            ref = reference(t)
            output = controller.evaluate(t, zeta, qdot, ref, measured_force(t))
        record(t, zeta, qdot, ref, output, disturbances.torque(t), disturbances.force(t))
        status = "completed"
    except SimulationDiverged as exc:
        failure, status = exc, "diverged"
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        t_fail = log.rows["t"][-1] if log.rows.get("t") else 0.0
        failure, status = SimulationDiverged(t_fail, f"{type(exc).__name__}: {exc}"), "diverged"
    wall = _time.perf_counter() - start
    if stepper is not None:
        stepper.finish(status == "completed")
    columns = log.columns()
    simulated = float(columns["t"][-1]) if columns.get("t") is not None and len(columns["t"]) else 0.0
    if failure is not None:
        simulated = failure.time_s
    metadata = {"plant": "mujoco", "friction": float(friction), "on_violation": on_violation,
                "first_contact_violation_s": None if first_violation is None else first_violation[0],
                "first_contact_violation": None if first_violation is None else first_violation[1]}
    return Result(columns=columns, status=status, failure=failure, wall_time_s=wall, simulated_s=simulated,
                  settings=settings, metadata=metadata)


def run_setup_on_mujoco(scenario, setup, *, progress=None) -> Result:
    """:func:`simulate_mujoco` on a built run (``momaslope.sim.run.RunSetup``) of ``scenario``, with the
    scenario's ``[ground]``; the Result's metadata as :func:`momaslope.sim.run.run_scenario` writes it.

    Raises
    ------
    ScenarioError
        If ``integration.mode`` is not ``"sampled"``.
    """
    from ..errors import ScenarioError
    if setup.settings.mode != "sampled":
        raise ScenarioError("field 'integration.mode' must be \"sampled\" with integration.plant = \"mujoco\"")
    compiled, reason = choose_engine(scenario.integration.engine, setup.controller, setup.reference,
                                     setup.disturbances, setup.settings)
    result = simulate_mujoco(setup.plant, setup.controller, setup.reference, setup.disturbances, setup.settings,
                             zeta0=setup.zeta0, qdot0=setup.qdot0, friction=scenario.ground.friction,
                             on_violation=scenario.ground.on_violation,
                             controller_measures_force=scenario.controller.measured_force, progress=progress,
                             compiled_law=compiled)
    # "compiled" here: the controller's compiled law each period; the plant is MuJoCo either way
    result.metadata["engine"] = "compiled" if compiled else "python"
    result.metadata["engine_reason"] = reason
    result.metadata.update(scenario=scenario.name, robot=setup.robot.name, controller=scenario.controller.name,
                           seed=scenario.seed, slope_deg=scenario.slope_deg)
    return result
