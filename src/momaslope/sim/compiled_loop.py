"""The sampled closed loop compiled with Numba, for every controller whose law compiles (ANFC, PID, sliding
mode, computed torque with a square J_c).

The same loop as :func:`momaslope.sim.simulator.simulate` in ``sampled`` mode — a zero-order-hold controller
at period T_c, ``substeps`` RK4 steps of the plant per period, disturbances held over each RK4 step at their
midpoint value — built from the same kernels as the Python path: the plant of :mod:`momaslope.model.compiled`,
the reference segments of :func:`~momaslope.sim.reference.evaluate_segments`, the disturbances of
:func:`~momaslope.sim.disturbances.disturbance_at`, and the controller's law
(:meth:`~momaslope.control.TaskSpaceController.compiled_law`) through the one law kernel
:func:`~momaslope.control.law.control_step`. A controller takes part by returning a
:class:`~momaslope.control.law.CompiledLaw`; nothing here knows which controller it runs.

It records, at the log times, only the plant state, the reference, τ, the disturbances, ∫γ and the
compensation; the Python controller (``signals_at``) and :func:`~momaslope.sim.simulator.record_sample`
rebuild every other signal from those, so both paths write the same columns. Tests hold it to the Python path.
"""

from __future__ import annotations

import math
import time as _time
from typing import NamedTuple

import numpy as np
from .._jit import allocating, kernel
from ..control.base import ControlOutput
from ..control.law import (COMPENSATION_MODEL, NFS_ADAPT, NFS_EVALUATE, NFS_HOLD_WITHOUT_CHI, control_step,
                           make_law_workspace, model_compensation)
from ..errors import SimulationDiverged
from ..model.compiled import (C_TRACK, C_WHEEL_RADIUS, METHOD_RK4, METHOD_SEMI_IMPLICIT_EULER, CompiledModel,
                              kinematics_at, plant_step, pose_and_jacobian)
from ..model.constraints import zeta_dot_into
from ..reference import Reference
from .disturbances import Disturbances, disturbance_at
from .reference import SampledReference, evaluate_segments
from .simulator import (IntegrationMethod, Result, RunStatus, SampleLog, SimulationMode, SimulationSettings,
                        check_sample, column_names, interruption, record_sample)

__all__ = ["supports", "unsupported_reason", "choose_engine", "simulate_compiled", "law_period"]

# How the compiled loop ended (second value returned by :func:`_loop`).
STOP_COMPLETED = 0               # every step ran
STOP_NONFINITE_TAU = 1           # the law gave a non-finite torque (or a non-finite NFS input)
STOP_AT_LOG_SAMPLE = 2           # a logged sample failed the checks; Python re-checks it for the cause
STOP_BETWEEN_LOG_SAMPLES = 3     # the quick per-step check (error, finite state) failed between log samples

# Plant integrators (``LoopPlan.method``), see :class:`~momaslope.sim.simulator.IntegrationMethod`.
_METHOD_CODES = {IntegrationMethod.RK4: METHOD_RK4, IntegrationMethod.SEMI_IMPLICIT_EULER: METHOD_SEMI_IMPLICIT_EULER}

# Entries of the ``limits`` array.
LIMIT_POSITION_M, LIMIT_ORIENTATION_RAD, LIMIT_CONDITION = 0, 1, 2


class LoopPlan(NamedTuple):
    """Step counts of a compiled run: control steps, period (s), plant steps per period, log every k-th step,
    the NFS update every k-th step, the controller's calls before this run (multirate phase), the
    integrator (``METHOD_*``)."""

    steps: int
    period: float
    substeps: int
    log_every: int
    update_every: int
    first_call: int
    method: int


#: Control steps per call of the compiled loop: between calls Python reports progress and can be interrupted.
CHUNK_STEPS = 20_000


class DisturbanceArrays(NamedTuple):
    """:meth:`~momaslope.sim.disturbances.Disturbances.compiled_arrays` as a named tuple."""

    noise: np.ndarray
    noise_step: float
    force: np.ndarray
    force_window: np.ndarray


def unsupported_reason(controller, reference, disturbances: Disturbances, settings: SimulationSettings) -> str | None:
    """Why the compiled loop cannot run this combination (then the Python loop is used), or None if it can:
    it needs sampled mode, a controller whose law compiles and a
    :class:`~momaslope.sim.reference.SampledReference`."""
    if settings.mode != SimulationMode.SAMPLED:
        return f"integration.mode = \"{settings.mode}\" (the compiled loop is sampled only)"
    compiled_law = getattr(controller, "compiled_law", None)
    if compiled_law is None or compiled_law() is None:
        return getattr(controller, "python_only_reason", None) or \
            f"the {getattr(controller, 'name', type(controller).__name__)} controller has no compiled law"
    if not isinstance(reference, SampledReference):
        return "the reference is not sampled (integration.reference_step_s = 0)"
    return None


def choose_engine(engine: str, controller, reference, disturbances: Disturbances,
                  settings: SimulationSettings) -> tuple[bool, str | None]:
    """(use the compiled law?, why not — for ``Result.metadata["engine_reason"]``) for ``integration.engine``
    = ``engine`` ("auto", "compiled", "python").

    Raises
    ------
    ScenarioError
        If ``engine`` is "compiled" and :func:`unsupported_reason` gives a reason.
    """
    from ..errors import ScenarioError
    reason = unsupported_reason(controller, reference, disturbances, settings)
    if engine == "compiled" and reason is not None:
        raise ScenarioError(f"field 'integration.engine' = \"compiled\" cannot run this scenario: {reason}; "
                            f"use \"auto\" or \"python\"")
    if engine != "python":
        return reason is None, reason
    chosen = 'integration.engine = "python"'
    return False, chosen if reason is None else f"{chosen}; {reason}"


def supports(controller, reference, disturbances: Disturbances, settings: SimulationSettings) -> bool:
    """Whether the compiled loop can run this combination (see :func:`unsupported_reason`)."""
    return unsupported_reason(controller, reference, disturbances, settings) is None


@kernel
def _runaway(error, limits):
    norm = math.sqrt(error[0] ** 2 + error[1] ** 2 + error[2] ** 2)
    if not norm <= limits[LIMIT_POSITION_M]:
        return True
    worst = max(abs(error[3]), abs(error[4]), abs(error[5]))
    return not worst <= limits[LIMIT_ORIENTATION_RAD]


@kernel
def _finite(values):
    for i in range(values.shape[0]):
        if not np.isfinite(values[i]):
            return False
    return True


@kernel
def _put(row, position, values, count):
    for i in range(count):
        row[position + i] = values[i]
    return position + count


@allocating
def _condition_number(jacobian):
    """cond(J) (2-norm), for the log-time check (LAPACK needs scratch: :func:`~momaslope._jit.allocating`)."""
    return np.linalg.cond(jacobian)


@allocating
def _loop(params, work, state, plan, begin, end, logged, segments, segment_step, disturbances, law, law_work,
          measures_force, model_params, model_work, integral, g, held, g_step, limits, log_state, log_values):
    """Run control steps ``begin`` ≤ k < ``end`` (k = plan.steps is the final sample), continuing a run whose
    first ``logged`` log rows are written; log rows hold [t, state | τ, τ_dist, F, x_d, ẋ_d, ẍ_d, ∫γ (before),
    c, 1/Σφ² of the last NFS evaluation, |Δĝ| of the last NFS update (``g_step``, carried between calls)].
    ``model_params``, ``model_work``: the controller model of a ``COMPENSATION_MODEL`` law (computed torque;
    otherwise unused). Returns (rows logged, ``STOP_*`` code, step of the stop or ``end``).

    Allocates the per-step scratch once per call (of up to :data:`CHUNK_STEPS` steps) and runs the steps in
    :func:`_steps`, a :func:`~momaslope._jit.kernel` like everything it calls per step."""
    n_q = law_work.tau.shape[0]
    m = integral.shape[0]
    scratch = (np.zeros(6), np.zeros(6), np.zeros(6), np.zeros((6, n_q)), np.zeros(n_q + 3), np.zeros(n_q),
               np.zeros(n_q), np.zeros((3, 6)), np.zeros(m), np.zeros(m))
    return _steps(params, work, state, plan, begin, end, logged, segments, segment_step, disturbances, law,
                  law_work, measures_force, model_params, model_work, integral, g, held, g_step, limits, log_state,
                  log_values, scratch)


@kernel
def _steps(params, work, state, plan, begin, end, logged, segments, segment_step, disturbances, law, law_work,
           measures_force, model_params, model_work, integral, g, held, g_step, limits, log_state, log_values,
           scratch):
    """The steps of :func:`_loop`, with its arguments and ``scratch`` = (x, measured F_ext, F_ext now, J, ζ̇,
    τ_dist, τ + τ_dist, reference (3, 6), ∫γ before the step, ĝ before the update)."""
    n_q = law_work.tau.shape[0]
    n_zeta = n_q + 3
    m = integral.shape[0]
    dt = plan.period / plan.substeps
    wheel_radius, track = params.constants[C_WHEEL_RADIUS], params.constants[C_TRACK]
    pose, measured, force_now, jacobian, zeta_dot, tau_dist, tau_total, reference, integral_before, g_before = \
        scratch
    tau = law_work.tau
    error = law_work.errors[0]
    zeta, qdot = state[:n_zeta], state[n_zeta:]  # views: the state is advanced in place
    noise, noise_step = disturbances.noise, disturbances.noise_step
    force, window = disturbances.force, disturbances.force_window
    for k in range(begin, end):
        t = k * plan.period
        final = k == plan.steps
        disturbance_at(t, noise, noise_step, force, window, tau_dist, measured)
        _put(integral_before, 0, integral, m)
        if final:
            nfs_mode = NFS_EVALUATE
            _put(held, 0, g, m)  # the ĝ held for the next control period; the final sample evaluates afresh
        elif (plan.first_call + k) % plan.update_every == 0:
            nfs_mode = NFS_ADAPT
        else:
            nfs_mode = NFS_HOLD_WITHOUT_CHI  # χ is rebuilt in Python for the logged samples
        if nfs_mode == NFS_ADAPT:
            _put(g_before, 0, g, m)  # ĝ before the update, for |Δĝ|
        evaluate_segments(segments, segment_step, t, reference)
        kinematics_at(params, work, zeta, pose, jacobian)  # also the placements of the first plant stage
        zeta_dot_into(zeta, qdot, wheel_radius, track, zeta_dot)
        if law.compensation == COMPENSATION_MODEL and not model_compensation(
                model_params, model_work, law, law_work, zeta, qdot, pose, jacobian, reference, g):
            return logged, STOP_NONFINITE_TAU, k
        ok = control_step(law, law_work, zeta, zeta_dot, qdot, pose, jacobian, reference, measured, measures_force,
                          integral, g, nfs_mode, plan.period * plan.update_every, 0.0 if final else plan.period)
        if not ok or not _finite(tau):
            return logged, STOP_NONFINITE_TAU, k
        if nfs_mode == NFS_ADAPT and plan.first_call + k > 0:
            for i in range(m):
                g_step[i] = abs(g[i] - g_before[i])
        if final or k % plan.log_every == 0:
            disturbance_at(t if final else t + 0.5 * dt, noise, noise_step, force, window, tau_dist, force_now)
            row = log_values[logged]
            log_state[logged, 0] = t
            _put(log_state[logged], 1, state, state.shape[0])
            position = _put(row, 0, tau, n_q)
            position = _put(row, position, tau_dist, n_q)
            position = _put(row, position, force_now, 6)
            for i in range(3):
                position = _put(row, position, reference[i], 6)
            position = _put(row, position, integral_before, m)
            position = _put(row, position, g, m)
            for i in range(m):  # 1/Σφ² (0 without an NFS: its φ is a dummy)
                total = 0.0
                if i < law.nfs_phi.shape[0]:
                    for j in range(law.nfs_phi.shape[1]):
                        total += law.nfs_phi[i, j] ** 2
                row[position + i] = 1.0 / total if total > 0.0 else 0.0
            position = _put(row, position + m, g_step, m)
            logged += 1
            # the log-time checks are repeated in Python on the recorded row (including cond(J))
            bad = not _finite(state)
            singular = _condition_number(jacobian) >= limits[LIMIT_CONDITION] if not bad else False
            if bad or singular or _runaway(error, limits):
                return logged, STOP_AT_LOG_SAMPLE, k
            if final:
                break
        elif _runaway(error, limits) or not _finite(state):
            return logged, STOP_BETWEEN_LOG_SAMPLES, k
        for j in range(plan.substeps):
            t_step = t + j * dt
            disturbance_at(t_step + 0.5 * dt, noise, noise_step, force, window, tau_dist, force_now)
            for i in range(n_q):
                tau_total[i] = tau[i] + tau_dist[i]
            plant_step(params, work, state, tau_total, force_now, dt, plan.method, j == 0, state)
    return logged, STOP_COMPLETED, end


@kernel
def law_period(params, work, law, law_work, model_params, model_work, segments, segment_step, t, zeta, qdot,
               measured_force, use_force, integral, g, nfs_mode, nfs_dt, integral_dt, pose, jacobian, zeta_dot,
               reference):
    """One control period of a compiled law at a (ζ, q̇) measured on another plant (the MuJoCo loop of
    :mod:`momaslope.sim.mujoco_plant`): the reference at ``t``, x and J (eqs. 1, 2, 5), ζ̇ = S̄q̇, computed
    torque's g if the law needs it, then :func:`~momaslope.control.law.control_step` (τ in ``law_work.tau``).
    The same calls as one step of :func:`_loop`, in one dispatch from Python. Returns False on a non-finite
    NFS input or a singular J_c."""
    evaluate_segments(segments, segment_step, t, reference)
    pose_and_jacobian(params, work, zeta, pose, jacobian)
    zeta_dot_into(zeta, qdot, params.constants[C_WHEEL_RADIUS], params.constants[C_TRACK], zeta_dot)
    if law.compensation == COMPENSATION_MODEL and not model_compensation(
            model_params, model_work, law, law_work, zeta, qdot, pose, jacobian, reference, g):
        return False
    return control_step(law, law_work, zeta, zeta_dot, qdot, pose, jacobian, reference, measured_force, use_force,
                        integral, g, nfs_mode, nfs_dt, integral_dt)


def simulate_compiled(plant, controller, reference: SampledReference, disturbances: Disturbances,
                      settings: SimulationSettings, *, zeta0, qdot0, controller_measures_force: bool = False,
                      progress=None) -> Result:
    """:func:`~momaslope.sim.simulator.simulate` (sampled mode) through the compiled loop; same Result.

    The Numba compile (or cache load) is done by a warm-up call on copies of the state before the timed run
    and reported as ``Result.compile_time_s``; ``wall_time_s`` is the simulation alone.
    """
    compiled = CompiledModel.from_model(plant)
    params, work = compiled.params, compiled.workspace()
    n_zeta, n_q = plant.n_zeta, plant.n_q
    period = settings.control_period_s
    steps = int(round(settings.duration_s / period))
    log_every = max(1, int(round(settings.log_period_s / period)))
    n_log = steps // log_every + 2
    law = controller.compiled_law()
    m = law.gains.rows.size
    integral, first_call, held = controller.compiled_state()
    update_every = int(getattr(controller, "update_every", 1))
    g_step = np.zeros(m)
    g = held.copy()  # with an NFS, overwritten by the first update unless the multirate phase holds it
    law_work = make_law_workspace(n_q, m, law.nfs_centers.shape[2], with_parts=False)
    plan = LoopPlan(steps, period, settings.substeps, log_every, update_every, first_call,
                    _METHOD_CODES[IntegrationMethod(settings.method)])
    disturbance = DisturbanceArrays(*disturbances.compiled_arrays())
    limits = np.array([settings.max_position_error_m, math.radians(settings.max_orientation_error_deg),
                       settings.max_jacobian_condition])
    log_state = np.zeros((n_log, 1 + n_zeta + n_q))
    log_values = np.zeros((n_log, 2 * n_q + 6 + 18 + 4 * m))
    state = np.concatenate([np.asarray(zeta0, dtype=float), np.asarray(qdot0, dtype=float)])
    measures_force = bool(controller_measures_force)
    controller_model = getattr(controller, "compensation_model", lambda: None)()
    model = compiled if controller_model is None else controller_model
    arguments = (reference.coefficients, reference.step_s, disturbance, law, law_work, measures_force,
                 model.params, model.workspace())

    start = _time.perf_counter()  # warm-up: one final-sample evaluation on copies (compiles or loads the cache)
    _loop(params, compiled.workspace(), state.copy(), plan._replace(steps=0), 0, 1, 0, *arguments, integral.copy(),
          g.copy(), held.copy(), g_step.copy(), limits, np.zeros((2, log_state.shape[1])), np.zeros((2, log_values.shape[1])))
    compile_time = _time.perf_counter() - start

    start = _time.perf_counter()
    logged, code, stop_step = 0, STOP_COMPLETED, 0
    interrupted = None
    try:  # a signal is handled when a chunk returns to Python: the rows logged by then are kept
        for begin in range(0, steps + 1, CHUNK_STEPS):  # steps + 1: the final sample is step `steps`
            end = min(begin + CHUNK_STEPS, steps + 1)
            stop_step = begin
            logged, code, stop_step = _loop(params, work, state, plan, begin, end, logged, *arguments, integral, g,
                                            held, g_step, limits, log_state, log_values)
            if code != STOP_COMPLETED:
                break
            if progress is not None and end <= steps:
                progress(end * period)
    except KeyboardInterrupt as exc:
        if logged == 0:
            raise  # nothing logged yet: nothing to keep
        interrupted = exc
    wall = _time.perf_counter() - start
    done = stop_step if (code or interrupted is not None) else steps
    controller.resume_sampled(integral=integral, calls=first_call + done,
                              held_g_hat=held if code == STOP_COMPLETED and interrupted is None else g.copy())
    log = SampleLog()
    names = column_names(plant.n_joints)
    failure = None
    uses_compensation = getattr(controller, "compensation_name", None) is not None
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
        compensation = values[offset + 18 + m:offset + 18 + 2 * m].copy()
        measured = disturbances.force(t) if controller_measures_force else None
        output = controller.signals_at(plant_state[:n_zeta], plant_state[n_zeta:], ref, integral=integral_before,
                                       compensation=compensation if uses_compensation else None, f_ext=measured)
        output.signals["tau"] = tau.copy()  # the torque the loop applied
        if "g_hat_step" in output.signals:  # NFS smoothness signals as the loop saw them
            output.signals["nfs_effective_rules"] = values[offset + 18 + 2 * m:offset + 18 + 3 * m].copy()
            output.signals["g_hat_step"] = values[offset + 18 + 3 * m:offset + 18 + 4 * m].copy()
        output = ControlOutput(tau=tau.copy(), state_rate=output.state_rate, signals=output.signals)
        last_error, condition = record_sample(log, plant, names, t, plant_state, ref, output, tau_dist, force_now)
        if code == STOP_AT_LOG_SAMPLE and index == logged - 1:
            try:
                check_sample(settings, t, plant_state, last_error, condition)
            except SimulationDiverged as exc:
                failure = exc
    if interrupted is not None:
        failure = interruption(interrupted, float(log_state[logged - 1, 0]) if logged else 0.0)
    elif code == STOP_NONFINITE_TAU:
        failure = SimulationDiverged(stop_step * period, "non-finite torque from the controller")
    elif code == STOP_BETWEEN_LOG_SAMPLES:
        failure = _quick_failure(plant, settings, stop_step * period, state, reference)
    elif code == STOP_AT_LOG_SAMPLE and failure is None:
        failure = SimulationDiverged(stop_step * period, "numerical failure")
    if progress is not None:
        progress(settings.duration_s if failure is None else failure.time_s)
    simulated = settings.duration_s if failure is None else failure.time_s
    status = RunStatus.COMPLETED if failure is None else \
        RunStatus.INTERRUPTED if interrupted is not None else RunStatus.DIVERGED
    return Result(columns=log.columns(), status=status,
                  failure=failure, wall_time_s=wall, simulated_s=simulated, settings=settings,
                  metadata={"engine": "compiled"}, compile_time_s=compile_time)


def _quick_failure(plant, settings, t, state, reference) -> SimulationDiverged:
    from ..control.error_system import pose_error
    error = pose_error(plant.pose(state[:plant.n_zeta]), reference(t).pose) if np.all(np.isfinite(state)) \
        else np.full(6, np.nan)
    try:
        check_sample(settings, t, state, error, None)
    except SimulationDiverged as exc:
        return exc
    return SimulationDiverged(t, "numerical failure")
