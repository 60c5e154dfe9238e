"""Integrator kernels of the compiled plant: one RK4 or semi-implicit Euler step of eqs. (5), (7) with τ
and F_ext held (see the package docstring of :mod:`momaslope.model.compiled`)."""

from __future__ import annotations

from ..._jit import kernel
from .dynamics import state_forward_dynamics
from .layout import *  # noqa: F401,F403  (the column constants the kernels index with)

__all__ = ["semi_implicit_euler_step", "rk4_step", "plant_step", "METHOD_RK4", "METHOD_SEMI_IMPLICIT_EULER"]


# ---------------------------------------------------------------------------------------------- kernels
@kernel
def semi_implicit_euler_step(params, work, state, tau, f_ext, dt, out, placed=False):
    """One semi-implicit (symplectic) Euler step of ``dt`` (s), τ and F_ext held; ``out`` may be ``state``:

        q̇ₖ₊₁ = q̇ₖ + dt·q̈(ζₖ, q̇ₖ, τ),   ζₖ₊₁ = ζₖ + dt·S̄(ζₖ)·q̇ₖ₊₁      (eqs. 5, 7)

    one forward dynamics per step (RK4: four); first order, but it keeps the energy of an undamped
    mechanical system bounded instead of drifting."""
    joints, system, stages = work.joints, work.system, work.stages
    nz = joints.shape[0]
    n = state.shape[0]
    rate = stages[0]
    state_forward_dynamics(params.joint_index, params.joint_data, params.constants, joints, system, state, tau,
                           f_ext, rate, nz, placed)
    # S(ξₖ) is in system[S_NULL:] from the forward dynamics at ζₖ; q̇ₖ₊₁ first, then ζ with it
    for i in range(nz, n):
        out[i] = state[i] + dt * rate[i]
    q0, q1 = out[nz], out[nz + 1]
    for k in range(5):
        out[k] = state[k] + dt * (system[S_NULL + 2 * k] * q0 + system[S_NULL + 2 * k + 1] * q1)
    for i in range(5, nz):
        out[i] = state[i] + dt * out[nz + i - 3]


@kernel
def rk4_step(params, work, state, tau, f_ext, dt, out, placed=False):
    """One classical RK4 step of ``dt`` (s) of the plant with τ and F_ext held; ``out`` may be ``state``.
    ``placed``: see :func:`plant_step` (it applies to the first stage, at ``state``)."""
    joint_index, joint_data, constants = params.joint_index, params.joint_data, params.constants
    joints, system, stages = work.joints, work.system, work.stages
    nz = joints.shape[0]
    n = state.shape[0]
    y = stages[4]
    for stage in range(4):
        if stage == 0:
            for i in range(n):
                y[i] = state[i]
        else:
            h = dt if stage == 3 else 0.5 * dt
            for i in range(n):
                y[i] = state[i] + h * stages[stage - 1, i]
        state_forward_dynamics(joint_index, joint_data, constants, joints, system, y, tau, f_ext, stages[stage],
                               nz, placed and stage == 0)
        for i in range(nz):
            stages[stage, i] = joints[i, W_ZETA_DOT]
    sixth = dt / 6.0
    for i in range(n):
        out[i] = state[i] + sixth * (stages[0, i] + 2.0 * stages[1, i] + 2.0 * stages[2, i] + stages[3, i])


#: Plant integrators of :func:`plant_step` (see :class:`momaslope.sim.result.IntegrationMethod`).
METHOD_RK4, METHOD_SEMI_IMPLICIT_EULER = 0, 1


@kernel
def plant_step(params, work, state, tau, f_ext, dt, method, placed, out):
    """One plant step of ``dt`` (s) with ``method`` (``METHOD_RK4`` or ``METHOD_SEMI_IMPLICIT_EULER``).

    ``placed`` says that ``work`` already holds the kinematics at ``state``'s ζ, computed by
    :func:`~.kinematics.kinematics_at` since the last call that changed it: a compiled loop that has just computed
    the controller's pose and Jacobian there saves the placements of the first forward dynamics (the
    result is bit for bit the same)."""
    if method == METHOD_SEMI_IMPLICIT_EULER:
        semi_implicit_euler_step(params, work, state, tau, f_ext, dt, out, placed)
    else:
        rk4_step(params, work, state, tau, f_ext, dt, out, placed)
