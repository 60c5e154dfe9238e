"""Numba kernels of the constrained plant, eqs. (1), (2), (5)–(7) of Liu & Li, for compiled simulation loops.

Why: the paper scenario needs a control period of ~1e-5 s (1.2 million RK4 steps for 12 s); the Pinocchio path
of :class:`~momaslope.model.SlopeModel` is dominated by Python overhead around small calls (:ref:`explain-performance`). The
kernels here compute the same quantities from plain float64/int64 arrays and can be called from other
``@njit`` code without touching Python.

Method (Featherstone, *Rigid Body Dynamics Algorithms*, chs. 5–6, in "ground coordinates" as Pinocchio's own
CRBA does): every spatial quantity is expressed in the slope frame S at its origin O_S, as a 6-vector
``[linear, angular]`` (Pinocchio's order). One pass computes each joint's placement ᴼMᵢ, its motion subspace
ᴼSᵢ and its body's spatial inertia Iᵢ in S; then

* RNEA: vᵢ = v_λ + Sᵢζ̇ᵢ, aᵢ = a_λ + Sᵢζ̈ᵢ + vᵢ×Sᵢζ̇ᵢ with a_root = −g, fᵢ = Iᵢaᵢ + vᵢ×*Iᵢvᵢ, f_λ += fᵢ,
  τᵢ = Sᵢᵀfᵢ: the rigid-body side M(ζ)ζ̈ + V(ζ, ζ̇)ζ̇ + G(ζ) of eq. (6);
* CRBA: composite inertias Iᶜᵢ = Iᵢ + Σ_children Iᶜ, M_ji = M_ij = Sⱼᵀ Iᶜᵢ Sᵢ for j an ancestor of i (or i);
* eq. (7): S̄ᵀMS̄ q̈ = τ − τ_f(q̇) + JᵀF_ext − S̄ᵀ(M·dS̄/dt·q̇ + Vζ̇ + G), using S̄ᵀB = I and S̄ᵀ(∂x/∂ζ)ᵀ = Jᵀ (F_ext as
  in :mod:`~momaslope.model.slope_model`), solved by Cholesky.

The chain is a tree (the wheels and the arm branch off the platform joint). Joints are numbered in ζ order,
parents before children, one coordinate per joint (ζᵢ belongs to joint i). Joint type codes: 0, 1, 2 =
prismatic along x, y, z of the joint frame; 3, 4, 5 = revolute about x, y, z.

Data layout. The kernels take few, flat arrays. They are compiled without Numba's reference counting
(``momaslope._jit.kernel``), which would otherwise cost an atomic operation per array argument at every
call.
``nj`` = n + 5 joints; rotations are stored row-major (9 values).

* :class:`~momaslope.model.compiled.layout.ModelParams` (read-only):

  - ``joint_index`` (nj, 3) int64 — columns ``PARENT`` (−1 for the root), ``JOINT_TYPE``, ``EE_SUPPORT``
    (1 if the joint moves the end-effector, i.e. is the last joint or one of its ancestors);
  - ``joint_data`` (nj, 29) float64 — ``JD_ROTATION`` (9) and ``JD_TRANSLATION`` (3, m): the joint's
    placement in its parent's frame (Pinocchio ``jointPlacements``); ``JD_MASS`` m (kg), ``JD_FIRST_MOMENT``
    h = m·c (3, kg·m; c the COM in the joint frame) and ``JD_INERTIA`` (9, kg·m²) the rotational inertia
    about the joint-frame origin, I_c − m[c]×²: the ten parameters of the body's spatial inertia; the
    joint's geared actuator (zero on the platform's x, y, yaw): ``JD_ARMATURE`` N²·J_rotor (kg·m², added to
    M's diagonal by the CRBA and to the RNEA as armature·ζ̈ᵢ, as Pinocchio's ``model.armature``),
    ``JD_VISCOUS`` b (N·m·s/rad), ``JD_COULOMB`` τ_c (N·m) and ``JD_SMOOTHING`` ω_s (rad/s) of the joint
    friction τ_f = b·q̇ + τ_c·tanh(q̇/ω_s) (:mod:`momaslope.model.friction`), which eq. (7) subtracts from τ;
  - ``constants`` (27,) float64 — ``C_GRAVITY`` g in S (3, m/s²), ``C_ROTATION_BASE_SLOPE`` ᴮR_S = Ry(−θs)
    (9), ``C_EE_ROTATION`` (9) and ``C_EE_TRANSLATION`` (3, m): the end-effector frame (DH frame n) in the
    last joint's frame; ``C_WHEEL_RADIUS`` r_f, ``C_TRACK`` d_m and ``C_CASTER_OFFSET`` c (m).

* :class:`~momaslope.model.compiled.layout.Workspace` (scratch; one per thread): ``joints``
  (nj, 78 + nj + nq) per-joint rows (columns ``W_*``: placement in S, ᴼSᵢ, inertia in S, composite inertia,
  v, a, f, ζ̇ᵢ, (dS̄/dt·q̇)ᵢ, RNEA τᵢ, column i of ∂x/∂ζ, column i of J (i < nq), row i of M, row i of S̄ᵀMS̄
  (i < nq)); ``system`` (38,) (pose, end-effector placement, S(ξ), 3×3 scratch); ``stages`` (6, 2n+7) (RK4
  k1..k4, stage state, argument buffer).

Package layout: :mod:`.layout` (the columns of the arrays below); the Featherstone kernels by idea in
:mod:`.kinematics` (S(ξ), placements, spatial velocities and accelerations, pose, J, J̇q̇), :mod:`.dynamics`
(RNEA, CRBA, eq. 7), :mod:`.integration` (RK4 and semi-implicit Euler steps) and :mod:`.task_force`
(computed torque's eq. 9), :mod:`.contact` (the slope's contact forces and margins); :mod:`.flatten` (:class:`~momaslope.model.compiled.flatten.CompiledModel`:
Pinocchio's chain flattened into those arrays).

Every public kernel takes ``(params, work, ...inputs, out...)``, writes its outputs, returns nothing (a kernel
without reference counting must not return an array: ``momaslope._jit``), and allocates nothing — except
:func:`~momaslope.model.compiled.task_force.task_space_force`, an ordinary ``njit`` function with a few small
scratch arrays. Kernels assume valid, C-contiguous float64 inputs of the right sizes (checked by the
:class:`~momaslope.model.compiled.flatten.CompiledModel` methods, not inside the kernels). A compiled caller
passes the two namedtuples as ordinary arguments::

    compiled = CompiledModel.from_model(slope_model)
    params, work = compiled.params, compiled.workspace()

    @njit
    def run(params, work, state, tau, f_ext, dt, n_steps):
        for _ in range(n_steps):
            rk4_step(params, work, state, tau, f_ext, dt, state)   # in place
        return state

State of the plant: ``state = [ζ (n+5), q̇ (n+2)]`` (2n + 7,). Units SI, angles in rad.
"""

from .contact import CONTACT_ROW_SIZE, contact_row, contact_rows
from .dynamics import bias, forward_dynamics, mass_matrix, plant_rate
from .flatten import CompiledModel
from .integration import METHOD_RK4, METHOD_SEMI_IMPLICIT_EULER, plant_step, rk4_step, semi_implicit_euler_step
from .kinematics import jacobian_dot_times_qdot, kinematics_at, pose_and_jacobian, task_motion
from .layout import *  # noqa: F401,F403  (the layout constants, for compiled callers)
from .layout import JOINT_TYPE_CODES, ModelParams, Workspace, make_workspace
from .task_force import task_space_force

__all__ = ["ModelParams", "Workspace", "CompiledModel", "make_workspace", "JOINT_TYPE_CODES",
           "mass_matrix", "bias", "forward_dynamics", "plant_rate", "rk4_step", "semi_implicit_euler_step",
           "plant_step", "METHOD_RK4", "METHOD_SEMI_IMPLICIT_EULER", "pose_and_jacobian", "kinematics_at",
           "jacobian_dot_times_qdot", "task_motion", "task_space_force", "contact_row", "contact_rows", "CONTACT_ROW_SIZE"]
