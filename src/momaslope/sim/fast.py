"""The sampled closed loop compiled with Numba, for the ANFC, the task-space PID and the sliding mode.

The same loop as :func:`momaslope.sim.simulator.simulate` in ``sampled`` mode — a zero-order-hold controller
at period T_c, ``substeps`` RK4 steps of the plant per period, disturbances held over each RK4 step at their
midpoint value — with the plant from :mod:`momaslope.model.compiled`, the reference from the quintic
segments of :class:`~momaslope.sim.trajectory.SampledReference`, and the ANFC's fused adaptation step
(eq. 19) from :mod:`momaslope.control._nfs_kernels`. It records, at the log times, only the plant state, the
reference, τ, the disturbances, ∫γ and ĝ; the Python controller and :func:`record_sample` then rebuild every
other signal from those, so both paths write the same columns. Tests hold it to the Python path.
"""

from __future__ import annotations

import math
import time as _time

import numpy as np
from numba import njit

from ..control._nfs_kernels import nfs_adapt, nfs_value
from ..control.anfc import ANFC
from ..control.base import ControlOutput, Reference
from ..control.baselines import SlidingMode, TaskSpacePID
from ..errors import SimulationDiverged
from ..model.compiled import C_TRACK, C_WHEEL_RADIUS, CompiledModel, pose_and_jacobian, rk4_step
from .disturbances import BandLimitedWhiteNoise, Disturbances
from .simulator import Result, SimulationSettings, _Log, check_sample, column_names, record_sample
from .trajectory import SampledReference

__all__ = ["supports", "simulate_compiled"]

# χ block codes (ANFC inputs)
_BLOCKS = {"zeta": 0, "zeta_dot": 1, "qdot": 2, "x": 3, "x_dot": 4, "x_d": 5, "x_d_dot": 6, "x_d_ddot": 7,
           "x_gamma_dot": 8, "x_gamma_ddot": 9}
# failure codes
_OK, _NONFINITE_TAU, _FAILED_LOGGED, _FAILED_QUICK = 0, 1, 2, 3


def supports(controller, reference, disturbances: Disturbances, settings: SimulationSettings) -> bool:
    """Whether the compiled loop can run this combination (else the Python loop is used)."""
    return (settings.mode == "sampled" and type(controller) in (ANFC, TaskSpacePID, SlidingMode)
            and isinstance(getattr(reference, "__self__", None), SampledReference)
            and (disturbances.torque_noise is None or isinstance(disturbances.torque_noise, BandLimitedWhiteNoise)))


@njit(cache=True)
def _reference(coefficients, step, t, pose, velocity, acceleration):
    n_segments = coefficients.shape[0]
    index = int(t / step)
    if index < 0:
        index = 0
    if index > n_segments - 1:
        index = n_segments - 1
    s = t / step - index
    for i in range(6):
        c0, c1, c2 = coefficients[index, 0, i], coefficients[index, 1, i], coefficients[index, 2, i]
        c3, c4, c5 = coefficients[index, 3, i], coefficients[index, 4, i], coefficients[index, 5, i]
        pose[i] = c0 + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
        velocity[i] = (c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5)))) / step
        acceleration[i] = (2 * c2 + s * (6 * c3 + s * (12 * c4 + s * 20 * c5))) / (step * step)
    for i in range(3, 6):
        pose[i] = np.pi - np.mod(np.pi - pose[i], 2.0 * np.pi)


@njit(cache=True)
def _wrap(angle):
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


@njit(cache=True)
def _disturbance(t, noise, noise_step, force, force_window, tau_out, force_out):
    if noise.shape[0] > 0:
        index = int(math.floor(t / noise_step + 1e-9))
        if index > noise.shape[0] - 1:
            index = noise.shape[0] - 1
        for i in range(tau_out.shape[0]):
            tau_out[i] = noise[index, i]
    else:
        tau_out[:] = 0.0
    on = force_window[0] <= t and t < force_window[1]
    for i in range(6):
        force_out[i] = force[i] if on else 0.0


@njit(cache=True)
def _control(params, work, state, t, period, coefficients, ref_step, gains, rows, flags, blocks,
             nfs_scalars, centers, widths, inv_widths, weights, phi, g, integral, measured_force_value,
             pose, jacobian, x_dot, ref, errors, chi, tau, nfs_mode, nfs_dt, step_integral):
    """One evaluation of eq. (17) (ANFC, or PID when flags[1] == 0).

    nfs_mode: 0 hold ĝ, 1 evaluate and adapt (Euler step of nfs_dt), 2 evaluate only; step_integral: advance
    ∫γ by one control period."""
    n_q = jacobian.shape[1]
    n_zeta = n_q + 3
    m = rows.shape[0]
    zeta = state[:n_zeta]
    qdot = state[n_zeta:]
    _reference(coefficients, ref_step, t, ref[0], ref[1], ref[2])
    pose_and_jacobian(params, work, zeta, pose, jacobian)
    for i in range(6):
        acc = 0.0
        for j in range(n_q):
            acc += jacobian[i, j] * qdot[j]
        x_dot[i] = acc
    for i in range(6):
        errors[0, i] = pose[i] - ref[0, i]
        errors[1, i] = x_dot[i] - ref[1, i]
    for i in range(3, 6):
        errors[0, i] = _wrap(errors[0, i])
    kp, ki, lam, keps, layer = gains[0], gains[1], gains[2], gains[3], gains[4]
    gamma = errors[2]
    for r in range(m):
        row = rows[r]
        gamma[r] = errors[1, row] + lam[r] * errors[0, row]
    use_nfs = flags[1] == 1
    if use_nfs and nfs_mode != 0:
        position = 0
        for b in range(blocks.shape[0]):
            code = blocks[b]
            if code == 0:
                for i in range(n_zeta):
                    chi[position] = zeta[i]
                    position += 1
            elif code == 1:
                # ζ̇ = S̄ q̇: platform rows from the wheels, then the joints
                wheel_radius, track = params.constants[C_WHEEL_RADIUS], params.constants[C_TRACK]
                half = wheel_radius / 2.0
                c, s = math.cos(zeta[2]), math.sin(zeta[2])
                chi[position] = half * c * qdot[0] + half * c * qdot[1]
                chi[position + 1] = half * s * qdot[0] + half * s * qdot[1]
                chi[position + 2] = -wheel_radius / track * qdot[0] + wheel_radius / track * qdot[1]
                chi[position + 3] = qdot[0]
                chi[position + 4] = qdot[1]
                for i in range(n_q - 2):
                    chi[position + 5 + i] = qdot[2 + i]
                position += n_zeta
            elif code == 2:
                for i in range(n_q):
                    chi[position] = qdot[i]
                    position += 1
            else:
                for r in range(m):
                    row = rows[r]
                    if code == 3:
                        value = pose[row]
                    elif code == 4:
                        value = x_dot[row]
                    elif code == 5:
                        value = ref[0, row]
                    elif code == 6:
                        value = ref[1, row]
                    elif code == 7:
                        value = ref[2, row]
                    elif code == 8:
                        value = ref[1, row] - lam[r] * errors[0, row]
                    else:
                        value = ref[2, row] - lam[r] * errors[1, row]
                    chi[position] = value
                    position += 1
        if nfs_mode == 1:
            nfs_adapt(chi, gamma[:m], nfs_dt, nfs_scalars[0], nfs_scalars[1], nfs_scalars[2], nfs_scalars[3],
                      centers, widths, inv_widths, weights, phi, g)
        else:
            nfs_value(chi, centers, inv_widths, weights, phi, g)
    # inner = c + (−K_ε sgn γ − K_P γ − K_I ∫γ), with ∫γ before the step
    inner = errors[3]
    for r in range(m):
        value = gamma[r]
        if layer[r] > 0.0:
            sign = min(max(value / layer[r], -1.0), 1.0)
        else:
            sign = np.sign(value)
        term = -(keps[r] * sign) - kp[r] * value - ki[r] * integral[r]
        inner[r] = g[r] + term if use_nfs else term
    for j in range(n_q):
        acc = 0.0
        for r in range(m):
            acc += jacobian[rows[r], j] * inner[r]
        tau[j] = acc
    if flags[0] == 1:
        for j in range(n_q):
            acc = 0.0
            for i in range(6):
                acc += jacobian[i, j] * measured_force_value[i]
            tau[j] = tau[j] - acc
    if step_integral:
        for r in range(m):
            integral[r] += period * gamma[r]


@njit(cache=True)
def _loop(params, work, state, steps, period, substeps, log_every, coefficients, ref_step, noise, noise_step,
          force, force_window, gains, rows, flags, blocks, nfs_scalars, centers, widths, inv_widths, weights,
          phi, g, integral, limits, log_state, log_values, scratch6, jacobian, chi, update_every, first_call,
          held):
    """Run the loop; log rows hold [t, state | τ, τ_dist, F, x_d, ẋ_d, ẍ_d, ∫γ (before), ĝ]. Returns
    (rows logged, failure code, failure step)."""
    n_q = jacobian.shape[1]
    m = rows.shape[0]
    dt = period / substeps
    pose, x_dot, measured = scratch6[0], scratch6[1], scratch6[2]
    tau_dist, force_now = np.zeros(n_q), np.zeros(6)
    ref = np.zeros((3, 6))
    errors = np.zeros((4, 6))
    tau = np.zeros(n_q)
    tau_total = np.zeros(n_q)
    integral_before = np.zeros(m)
    logged = 0
    for k in range(steps + 1):
        t = k * period
        final = k == steps
        if flags[0] == 1:
            _disturbance(t, noise, noise_step, force, force_window, tau_dist, measured)
        for r in range(m):
            integral_before[r] = integral[r]
        if final:
            nfs_mode = 2
            held[:] = g  # the ĝ held for the next control period; the final sample evaluates afresh
        elif (first_call + k) % update_every == 0:
            nfs_mode = 1
        else:
            nfs_mode = 0
        _control(params, work, state, t, period, coefficients, ref_step, gains, rows, flags, blocks, nfs_scalars,
                 centers, widths, inv_widths, weights, phi, g, integral, measured, pose, jacobian, x_dot, ref,
                 errors, chi, tau, nfs_mode, period * update_every, not final)
        finite = True
        for j in range(n_q):
            if not np.isfinite(tau[j]):
                finite = False
        if not finite:
            return logged, 1, k
        if final or k % log_every == 0:
            _disturbance(t if final else t + 0.5 * dt, noise, noise_step, force, force_window, tau_dist, force_now)
            row = log_values[logged]
            log_state[logged, 0] = t
            log_state[logged, 1:] = state
            position = _put(row, 0, tau, n_q)
            position = _put(row, position, tau_dist, n_q)
            position = _put(row, position, force_now, 6)
            for i in range(3):
                for j in range(6):
                    row[position] = ref[i, j]
                    position += 1
            position = _put(row, position, integral_before, m)
            position = _put(row, position, g, m)
            logged += 1
            # the log-time checks are repeated in Python on the recorded row (including cond(J))
            bad = False
            for i in range(state.shape[0]):
                if not np.isfinite(state[i]):
                    bad = True
            singular = np.linalg.cond(jacobian) >= limits[2] if not bad else False
            if bad or singular or _runaway(errors[0], limits):
                return logged, 2, k
            if final:
                break
        elif _runaway(errors[0], limits):
            return logged, 3, k
        else:
            bad = False
            for i in range(state.shape[0]):
                if not np.isfinite(state[i]):
                    bad = True
            if bad:
                return logged, 3, k
        for j in range(substeps):
            t_step = t + j * dt
            _disturbance(t_step + 0.5 * dt, noise, noise_step, force, force_window, tau_dist, force_now)
            for i in range(n_q):
                tau_total[i] = tau[i] + tau_dist[i]
            rk4_step(params, work, state, tau_total, force_now, dt, state)
    return logged, 0, steps


@njit(cache=True)
def _put(row, position, values, count):
    for i in range(count):
        row[position + i] = values[i]
    return position + count


@njit(cache=True)
def _runaway(error, limits):
    norm = math.sqrt(error[0] ** 2 + error[1] ** 2 + error[2] ** 2)
    if not norm <= limits[0]:
        return True
    worst = max(abs(error[3]), abs(error[4]), abs(error[5]))
    return not worst <= limits[1]


def simulate_compiled(plant, controller, reference, disturbances: Disturbances, settings: SimulationSettings, *,
                      zeta0, qdot0, controller_measures_force: bool = False, progress=None) -> Result:
    """:func:`~momaslope.sim.simulator.simulate` (sampled mode) through the compiled loop; same Result."""
    sampled: SampledReference = reference.__self__
    compiled = CompiledModel.from_model(plant)
    params, work = compiled.params, compiled.workspace()
    n_zeta, n_q = plant.n_zeta, plant.n_q
    period = settings.control_period_s
    steps = int(round(settings.duration_s / period))
    log_every = max(1, int(round(settings.log_period_s / period)))
    n_log = steps // log_every + 2
    rows = np.ascontiguousarray(controller.task_indices, dtype=np.int64)
    m = rows.size
    is_anfc = isinstance(controller, ANFC)
    is_sliding = isinstance(controller, SlidingMode)
    gains = np.zeros((5, m))
    gains[0], gains[2], gains[4] = controller.k_p, controller.lam, controller.boundary_layer
    if is_sliding:  # τ = Jᵀ{−K_s sat(γ/Φ) − K_P γ}: the PID law with K_ε = K_s, K_I = 0 and no ∫γ state
        gains[3] = controller.k_s
    else:
        gains[1], gains[3] = controller.k_i, controller.k_eps
    flags = np.array([1 if (controller.measured_force and controller_measures_force) else 0,
                      1 if is_anfc else 0], dtype=np.int64)
    if is_anfc:
        blocks = np.array([_BLOCKS[name] for name in controller.inputs], dtype=np.int64)
        centers, widths, inv_widths, weights, phi, g = controller.nfs.kernel_arrays()
        nfs_scalars = np.array([controller.gamma_w, controller.gamma_center, controller.gamma_sigma,
                                controller.nfs.sigma_floor])
        chi = np.zeros(centers.shape[2])
        update_every = controller.update_every
        first_call, held = controller.sampling_state
        if first_call % update_every != 0:
            g[:] = held
    else:
        update_every, first_call = 1, 0
        blocks = np.zeros(0, dtype=np.int64)
        centers = widths = inv_widths = np.zeros((1, 1, 1))
        weights = phi = np.zeros((1, 1))
        g = np.zeros(m)
        nfs_scalars = np.zeros(4)
        chi = np.zeros(1)
    integral = np.zeros(m) if is_sliding else np.array(controller.get_state()[:m], dtype=float)
    noise_source = disturbances.torque_noise
    noise = np.zeros((0, n_q)) if noise_source is None else np.ascontiguousarray(noise_source.samples)
    noise_step = 1.0 if noise_source is None else noise_source.sample_time_s
    step_force = disturbances.external_force
    force = np.zeros(6) if step_force is None else np.asarray(step_force.force, dtype=float)
    force_window = np.array([np.inf, np.inf]) if step_force is None else np.array(
        [step_force.t_on_s, np.inf if step_force.t_off_s is None else step_force.t_off_s])
    limits = np.array([settings.max_position_error_m, math.radians(settings.max_orientation_error_deg),
                       settings.max_jacobian_condition])
    log_state = np.zeros((n_log, 1 + n_zeta + n_q))
    log_values = np.zeros((n_log, 2 * n_q + 6 + 18 + 2 * m))
    state = np.concatenate([np.asarray(zeta0, dtype=float), np.asarray(qdot0, dtype=float)])
    held = np.zeros(g.shape[0])
    start = _time.perf_counter()
    logged, code, fail_step = _loop(
        params, work, state, steps, period, settings.substeps, log_every, sampled.coefficients, sampled.step_s,
        noise, noise_step, force, force_window, gains, rows, flags, blocks, nfs_scalars, centers, widths,
        inv_widths, weights, phi, g, integral, limits, log_state, log_values, np.zeros((3, 6)),
        np.zeros((6, n_q)), chi, update_every, first_call, held)
    # write ∫γ back into the controller (the NFS arrays were updated in place)
    if is_anfc:
        controller.resume_sampled(integral=integral, calls=first_call + (fail_step if code else steps),
                                  held_g_hat=held if code == _OK else g.copy())
    elif not is_sliding:
        controller.set_state(integral)
    log = _Log()
    names = column_names(plant.n_joints)
    failure = None
    last_error = None
    for index in range(logged):
        t = float(log_state[index, 0])
        plant_state = log_state[index, 1:].copy()
        values = log_values[index]
        tau = values[:n_q]
        tau_dist = values[n_q:2 * n_q]
        force_now = values[2 * n_q:2 * n_q + 6]
        offset = 2 * n_q + 6
        ref = Reference(pose=values[offset:offset + 6].copy(), velocity=values[offset + 6:offset + 12].copy(),
                        acceleration=values[offset + 12:offset + 18].copy())
        integral_before = values[offset + 18:offset + 18 + m].copy()
        g_hat = values[offset + 18 + m:offset + 18 + 2 * m].copy()
        measured = disturbances.force(t) if controller_measures_force else None
        output = controller.signals_at(plant_state[:n_zeta], plant_state[n_zeta:], ref, integral=integral_before,
                                       compensation=g_hat if is_anfc else None, f_ext=measured)
        output.signals["tau"] = tau.copy()  # the torque the loop applied
        output = ControlOutput(tau=tau.copy(), state_rate=output.state_rate, signals=output.signals)
        last_error, condition = record_sample(log, plant, names, t, plant_state, ref, output, tau_dist, force_now)
        if code == _FAILED_LOGGED and index == logged - 1:
            try:
                check_sample(settings, t, plant_state, last_error, condition)
            except SimulationDiverged as exc:
                failure = exc
    if code == _NONFINITE_TAU:
        failure = SimulationDiverged(fail_step * period, "non-finite torque from the controller")
    elif code == _FAILED_QUICK:
        failure = _quick_failure(plant, settings, fail_step * period, state, sampled)
    elif code == _FAILED_LOGGED and failure is None:
        failure = SimulationDiverged(fail_step * period, "numerical failure")
    wall = _time.perf_counter() - start
    columns = log.columns()
    if progress is not None:
        progress(settings.duration_s if failure is None else failure.time_s)
    simulated = settings.duration_s if failure is None else failure.time_s
    return Result(columns=columns, status="completed" if failure is None else "diverged", failure=failure,
                  wall_time_s=wall, simulated_s=simulated, settings=settings, metadata={"engine": "compiled"})


def _quick_failure(plant, settings, t, state, sampled) -> SimulationDiverged:
    from ..model.kinematics import wrap_angle
    error = plant.pose(state[:plant.n_zeta]) - sampled.reference(t).pose if np.all(np.isfinite(state)) \
        else np.full(6, np.nan)
    error[3:] = wrap_angle(error[3:])
    try:
        check_sample(settings, t, state, error, None)
    except SimulationDiverged as exc:
        return exc
    return SimulationDiverged(t, "numerical failure")
