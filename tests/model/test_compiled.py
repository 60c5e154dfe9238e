"""Compiled kernels (momaslope.model.compiled) against the Pinocchio path of SlopeModel: M and the RNEA bias
(eq. 6), forward dynamics (eq. 7) with and without F_ext, the plant rate and RK4 (a 0.2 s trajectory against a
Python RK4 over SlopeModel.forward_dynamics), pose and J (eqs. 1, 2, 5), J̇q̇; a compiled caller; input checks.

"Agrees to 1e-10 relative" means |actual − expected| ≤ 1e-10·max|expected| element-wise.
"""

from __future__ import annotations

import types

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
from numba import njit

from momaslope import ModelError, SlopeModel, load_robot
from momaslope.model import compiled
from momaslope.model.compiled import CompiledModel
from momaslope.model.kinematics import forward_kinematics, pose_from_transform, rot_y
from momaslope.model.pinocchio_model import slope_gravity

from ..helpers import random_configuration, robot_with_arm

SLOPES = [0.0, 30.0, 45.0]
ARMS = [1, 2, 4, 6]          # 4 = the builtin robot itself
RTOL = 1e-10


def _robot(n_joints: int):
    return load_robot("pioneer3dx-powercube4") if n_joints == 4 else robot_with_arm(n_joints)


@pytest.fixture(scope="module", params=[(n, s) for n in ARMS for s in SLOPES],
                ids=lambda p: f"n{p[0]}-slope{p[1]:g}")
def models(request):
    n_joints, slope = request.param
    slope_model = SlopeModel(_robot(n_joints), slope)
    return slope_model, CompiledModel.from_model(slope_model)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def assert_close(actual, expected, rtol=RTOL, scale=None):
    """|actual − expected| ≤ rtol·scale, scale = max|expected| unless given (for arrays that may be all 0)."""
    expected = np.asarray(expected)
    scale = np.abs(expected).max() if scale is None else scale
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


def random_state(rng, slope_model):
    """(ζ, q̇, τ, F_ext) with F_ext a force (N) and Euler-conjugate moments (N·m)."""
    zeta = random_configuration(rng, slope_model)
    qdot = rng.normal(scale=1.0, size=slope_model.n_q)
    tau = rng.normal(scale=5.0, size=slope_model.n_q)
    f_ext = np.concatenate([rng.normal(scale=20.0, size=3), rng.normal(scale=2.0, size=3)])
    return zeta, qdot, tau, f_ext


# ------------------------------------------------------------------------------------------- layout
def test_from_model_flattens_the_chain(models):
    slope_model, model = models
    n = slope_model.n_joints
    assert (model.n_joints, model.n_zeta, model.n_q, model.n_state) == (n, n + 5, n + 2, 2 * n + 7)
    np.testing.assert_array_equal(model.parent, [-1, 0, 1, 2, 2, 2] + list(range(5, n + 4)))
    np.testing.assert_array_equal(model.joint_type, [0, 1, 5, 4, 4] + [5] * n)
    np.testing.assert_array_equal(model.params.joint_index[:, compiled.EE_SUPPORT], [1, 1, 1, 0, 0] + [1] * n)
    assert model.mass.sum() == pytest.approx(slope_model.robot.total_mass, rel=1e-14)
    np.testing.assert_allclose(model.gravity, slope_gravity(slope_model.slope), rtol=1e-15)
    np.testing.assert_allclose(model.rotation_base_slope, rot_y(-slope_model.slope), rtol=1e-15)
    np.testing.assert_allclose(model.placement_translation[0], [0.0, 0.0, slope_model.robot.platform.wheel_radius])
    for array in model.params:
        assert not array.flags.writeable
        assert array.flags.c_contiguous


def test_from_model_rejects_a_chain_of_the_wrong_size(models):
    slope_model, _ = models
    impostor = types.SimpleNamespace(pin_model=slope_model.pin_model, n_zeta=slope_model.n_zeta + 1)
    with pytest.raises(ModelError, match=rf"has {slope_model.n_zeta} joints, expected n \+ 5 = "
                                         rf"{slope_model.n_zeta + 1}"):
        CompiledModel.from_model(impostor)


# ---------------------------------------------------------------------------------------- dynamics
def test_mass_matrix_matches_pinocchio(models, rng):
    slope_model, model = models
    for _ in range(5):
        zeta = random_configuration(rng, slope_model)
        mass = model.mass_matrix(zeta)
        assert_close(mass, slope_model.mass_matrix(zeta))
        np.testing.assert_array_equal(mass, mass.T)


def test_bias_is_mass_times_acceleration_plus_coriolis_plus_gravity(models, rng):
    slope_model, model = models
    for _ in range(5):
        zeta = random_configuration(rng, slope_model)
        zeta_dot, acceleration = rng.normal(size=slope_model.n_zeta), rng.normal(size=slope_model.n_zeta)
        expected = (slope_model.mass_matrix(zeta) @ acceleration
                    + slope_model.coriolis_matrix(zeta, zeta_dot) @ zeta_dot + slope_model.gravity(zeta))
        assert_close(model.bias(zeta, zeta_dot, acceleration), expected)
    zero = np.zeros(slope_model.n_zeta)
    weight = slope_model.robot.total_mass * 9.81  # G vanishes on the flat for n = 1: compare on m·g·(1 m)
    assert_close(model.bias(zeta, zero, zero), slope_model.gravity(zeta), scale=weight)


@pytest.mark.parametrize("load", ["none", "zero", "force", "wrench"])
def test_forward_dynamics_matches_slope_model(models, rng, load):
    slope_model, model = models
    for _ in range(5):
        zeta, qdot, tau, f_ext = random_state(rng, slope_model)
        f_ext = {"none": None, "zero": np.zeros(6), "force": np.r_[f_ext[:3], 0.0, 0.0, 0.0],
                 "wrench": f_ext}[load]
        assert_close(model.forward_dynamics(zeta, qdot, tau, f_ext),
                     slope_model.forward_dynamics(zeta, qdot, tau, f_ext))


def test_external_force_enters_the_compiled_dynamics(models, rng):
    """Guards the f_ext ≠ 0 branch: its effect is Jᵀ F_ext solved through S̄ᵀMS̄, not zero."""
    slope_model, model = models
    zeta, qdot, tau, f_ext = random_state(rng, slope_model)
    change = model.forward_dynamics(zeta, qdot, tau, f_ext) - model.forward_dynamics(zeta, qdot, tau)
    s_bar = slope_model.null_space(zeta)
    reduced_mass = s_bar.T @ slope_model.mass_matrix(zeta) @ s_bar
    assert_close(change, np.linalg.solve(reduced_mass, slope_model.jacobian(zeta).T @ f_ext), rtol=1e-9)
    assert np.abs(change).max() > 1e-3


def test_plant_rate_is_zeta_dot_and_qddot(models, rng):
    slope_model, model = models
    for _ in range(3):
        zeta, qdot, tau, f_ext = random_state(rng, slope_model)
        rate = model.plant_rate(np.r_[zeta, qdot], tau, f_ext)
        assert_close(rate[:slope_model.n_zeta], slope_model.zeta_dot(zeta, qdot))
        assert_close(rate[slope_model.n_zeta:], slope_model.forward_dynamics(zeta, qdot, tau, f_ext))


def python_rk4_step(slope_model, state, tau, f_ext, dt):
    """The NumPy twin of compiled.rk4_step over SlopeModel (classical RK4, τ and F_ext held)."""
    nz = slope_model.n_zeta

    def rate(y):
        zeta, qdot = y[:nz], y[nz:]
        return np.concatenate([slope_model.zeta_dot(zeta, qdot),
                               slope_model.forward_dynamics(zeta, qdot, tau, f_ext)])

    k1 = rate(state)
    k2 = rate(state + 0.5 * dt * k1)
    k3 = rate(state + 0.5 * dt * k2)
    k4 = rate(state + dt * k3)
    return state + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def test_rk4_trajectory_matches_python_rk4(models, rng):
    """0.2 s at dt = 1 ms from rest-ish, torques held, F_ext = 20 N along X_B from t = 0.1 s."""
    slope_model, model = models
    zeta, qdot, tau, _ = random_state(rng, slope_model)
    state = np.r_[zeta, 0.2 * qdot]
    reference = state.copy()
    dt = 1e-3
    for step in range(200):
        f_ext = np.r_[20.0, 0.0, 0.0, 0.0, 0.0, 0.0] if step >= 100 else None
        state = model.rk4_step(state, tau, f_ext, dt)
        reference = python_rk4_step(slope_model, reference, tau, f_ext, dt)
        if step % 50 == 49:
            assert_close(state, reference)
    assert np.abs(state - np.r_[zeta, 0.2 * qdot]).max() > 1e-2  # it moved


def test_rk4_step_in_place(models, rng):
    slope_model, model = models
    zeta, qdot, tau, f_ext = random_state(rng, slope_model)
    state = np.r_[zeta, qdot]
    expected = model.rk4_step(state, tau, f_ext, 1e-3)
    compiled.rk4_step(model.params, model.workspace(), state, tau, f_ext, 1e-3, state)
    np.testing.assert_array_equal(state, expected)


# -------------------------------------------------------------------------------------- kinematics
def test_pose_and_jacobian_match_slope_model(models, rng):
    slope_model, model = models
    for _ in range(5):
        zeta = random_configuration(rng, slope_model)
        pose, jacobian = model.pose_and_jacobian(zeta)
        assert_close(pose, slope_model.pose(zeta))
        assert_close(jacobian, slope_model.jacobian(zeta))
        # and the paper's own chain (eq. 1 + DH), independent of Pinocchio
        transform = forward_kinematics(slope_model.robot, zeta, slope_model.slope)
        assert_close(pose, pose_from_transform(transform))


def test_jacobian_dot_times_qdot_matches_slope_model(models, rng):
    slope_model, model = models
    for _ in range(5):
        zeta, qdot, _, _ = random_state(rng, slope_model)
        assert_close(model.jacobian_dot_times_qdot(zeta, qdot), slope_model.jacobian_dot(zeta, qdot) @ qdot)


def test_task_motion_over_many_states_is_the_pinocchio_path_at_each(models, rng):
    """x, ẋ = Jq̇, ẍ = Jq̈ + J̇q̇ and J of the one-pass kernel against SlopeModel (Pinocchio) state by state; a
    batch of one gives the same numbers to the bit as the same state inside a batch."""
    slope_model, model = models
    states = [random_state(rng, slope_model) for _ in range(6)]
    zeta, qdot = np.array([s[0] for s in states]), np.array([s[1] for s in states])
    qddot = rng.normal(size=qdot.shape)
    pose, velocity, acceleration, jacobian = model.task_motion(zeta, qdot, qddot)
    assert pose.shape == velocity.shape == acceleration.shape == (6, 6) and jacobian.shape == (6, 6, model.n_q)
    for k in range(6):
        expected_jacobian = slope_model.jacobian(zeta[k])
        assert_close(pose[k], slope_model.pose(zeta[k]))
        assert_close(jacobian[k], expected_jacobian)
        assert_close(velocity[k], expected_jacobian @ qdot[k])
        assert_close(acceleration[k], expected_jacobian @ qddot[k] + slope_model.jacobian_dot(zeta[k], qdot[k]) @ qdot[k])
    one = model.task_motion(zeta[3:4], qdot[3:4], qddot[3:4])
    for whole, single in zip((pose, velocity, acceleration, jacobian), one):
        np.testing.assert_array_equal(single[0], whole[3])
    with pytest.raises(ModelError, match="qddot must have shape"):
        model.task_motion(zeta, qdot, qddot[:, :-1])


@pytest.mark.parametrize("n_joints, slope", [(n, s) for n in ARMS if n <= 4 for s in SLOPES])
def test_task_space_force_is_eq_9_of_the_pinocchio_path(n_joints, slope, rng):
    """M̄ẍ* + V̄ẋ* + Ḡ by the kernel (polarised RNEA and end-effector accelerations, no matrices) against
    SlopeModel.task_space (Pinocchio's M, Coriolis matrix, J̇ and explicit inverses), ẋ* ≠ ẋ; square J_c
    (the kernel's domain: a redundant arm's computed torque stays on the Pinocchio path)."""
    slope_model = SlopeModel(_robot(n_joints), slope)
    model = CompiledModel.from_model(slope_model)
    work = model.workspace()
    for _ in range(5):
        zeta, qdot, _, _ = random_state(rng, slope_model)
        # the n + 2 most independent rows of J (all six for n = 4), by QR with column pivoting of Jᵀ
        rows = np.sort(scipy.linalg.qr(slope_model.jacobian(zeta).T, pivoting=True)[2][:slope_model.n_q])
        x_dot_star, x_ddot_star = rng.normal(size=rows.size), rng.normal(scale=3.0, size=rows.size)
        jacobian = np.ascontiguousarray(slope_model.jacobian(zeta))
        out = np.zeros(rows.size)
        assert compiled.task_space_force(model.params, work, zeta, qdot, jacobian, rows, x_dot_star, x_ddot_star, out)
        task_mass, task_coriolis, task_gravity = slope_model.task_space(zeta, qdot, task_indices=rows)
        assert_close(out, task_mass @ x_ddot_star + task_coriolis @ x_dot_star + task_gravity, rtol=1e-9)


def test_task_space_force_reports_a_singular_jacobian(models):
    slope_model, model = models
    rows = np.arange(min(slope_model.n_q, 6))
    out = np.full(rows.size, 7.0)
    ok = compiled.task_space_force(model.params, model.workspace(), np.zeros(slope_model.n_zeta),
                                   np.zeros(slope_model.n_q), np.zeros((6, slope_model.n_q)), rows,
                                   np.zeros(rows.size), np.zeros(rows.size), out)
    assert not ok and np.all(out == 7.0)


# --------------------------------------------------------------------------------- compiled caller
@njit(cache=True)
def _compiled_rollout(params, work, state, tau, f_ext, dt, n_steps, poses):
    pose = np.empty(6)
    jacobian = np.empty((6, tau.shape[0]))
    for k in range(n_steps):
        compiled.rk4_step(params, work, state, tau, f_ext, dt, state)
        compiled.pose_and_jacobian(params, work, state[:params.joint_index.shape[0]], pose, jacobian)
        poses[k] = pose
    return state


def test_a_compiled_caller_gets_the_wrapper_results(rng):
    slope_model = SlopeModel(_robot(4), 30.0)
    model = CompiledModel.from_model(slope_model)
    zeta, qdot, tau, f_ext = random_state(rng, slope_model)
    state = np.r_[zeta, qdot]
    poses = np.empty((20, 6))
    final = _compiled_rollout(model.params, model.workspace(), state.copy(), tau, f_ext, 1e-4, 20, poses)
    expected = state
    for k in range(20):
        expected = model.rk4_step(expected, tau, f_ext, 1e-4)
        np.testing.assert_array_equal(poses[k], model.pose_and_jacobian(expected[:model.n_zeta])[0])
    np.testing.assert_array_equal(final, expected)


# -------------------------------------------------------------------------------------------- checks
def test_wrapper_checks_shapes():
    model = CompiledModel.from_model(SlopeModel(_robot(4), 30.0))
    with pytest.raises(ModelError, match=r"zeta must have shape \(9,\), got \(8,\)"):
        model.mass_matrix(np.zeros(8))
    with pytest.raises(ModelError, match=r"f_ext must have shape \(6,\), got \(3,\)"):
        model.forward_dynamics(np.zeros(9), np.zeros(6), np.zeros(6), np.zeros(3))
    with pytest.raises(ModelError, match=r"state must have shape \(15,\), got \(9,\)"):
        model.rk4_step(np.zeros(9), np.zeros(6), None, 1e-3)


def python_semi_implicit_euler_step(slope_model, state, tau, f_ext, dt):
    """The NumPy twin of compiled.semi_implicit_euler_step: q̇ first, then ζ with the new q̇ and S̄(ζₖ)."""
    nz = slope_model.n_zeta
    zeta, qdot = state[:nz], state[nz:]
    qdot_next = qdot + dt * slope_model.forward_dynamics(zeta, qdot, tau, f_ext)
    return np.concatenate([zeta + dt * slope_model.null_space(zeta) @ qdot_next, qdot_next])


def test_semi_implicit_euler_matches_its_twin_and_converges_to_rk4_at_first_order(models, rng):
    slope_model, model = models
    zeta, qdot, tau, _ = random_state(rng, slope_model)
    start = np.r_[zeta, 0.2 * qdot]
    f_ext = np.r_[20.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    state = start.copy()
    twin = start.copy()
    for _ in range(20):
        state = model.semi_implicit_euler_step(state, tau, f_ext, 1e-3)
        twin = python_semi_implicit_euler_step(slope_model, twin, tau, f_ext, 1e-3)
    assert_close(state, twin)
    in_place = start.copy()
    compiled.semi_implicit_euler_step(model.params, model.workspace(), in_place, tau, f_ext, 1e-3, in_place)
    np.testing.assert_array_equal(in_place, model.semi_implicit_euler_step(start, tau, f_ext, 1e-3))

    def end_state(step_function, dt, horizon=0.04):
        y = start.copy()
        for _ in range(round(horizon / dt)):
            y = step_function(y, tau, f_ext, dt)
        return y

    exact = end_state(model.rk4_step, 1e-4)
    errors = [np.abs(end_state(model.semi_implicit_euler_step, dt) - exact).max() for dt in (4e-3, 2e-3, 1e-3)]
    assert errors[2] < errors[1] < errors[0]
    for coarse, fine in zip(errors, errors[1:]):
        assert 1.6 < coarse / fine < 2.5  # first order: halving h halves the error


@pytest.mark.parametrize("method", [compiled.METHOD_RK4, compiled.METHOD_SEMI_IMPLICIT_EULER])
def test_plant_step_reusing_the_controllers_kinematics_is_bit_identical(models, rng, method):
    """kinematics_at leaves the placements a first forward dynamics at the same ζ needs: reusing them
    (placed=True) changes nothing, with and without F_ext; kinematics_at gives pose_and_jacobian's x and J."""
    slope_model, model = models
    zeta, qdot, tau, f_ext = random_state(rng, slope_model)
    state = np.r_[zeta, qdot]
    for force in (np.zeros(6), f_ext):
        fresh, reused = np.empty_like(state), np.empty_like(state)
        compiled.plant_step(model.params, model.workspace(), state, tau, force, 1e-3, method, False, fresh)
        work = model.workspace()
        pose, jacobian = np.empty(6), np.empty((6, slope_model.n_q))
        compiled.kinematics_at(model.params, work, zeta, pose, jacobian)
        compiled.plant_step(model.params, work, state, tau, force, 1e-3, method, True, reused)
        np.testing.assert_array_equal(reused, fresh)
        expected_pose, expected_jacobian = model.pose_and_jacobian(zeta)
        np.testing.assert_array_equal(pose, expected_pose)
        np.testing.assert_array_equal(jacobian, expected_jacobian)


# ------------------------------------------------------------------------------------------ contact
def _pinocchio_contact_row(slope_model, zeta, qdot, tau, f_ext):
    qddot = slope_model.forward_dynamics(zeta, qdot, tau, f_ext)
    state = slope_model.contact_forces(zeta, qdot, qddot, f_ext)
    return np.array([*state.normal, *state.friction_demand, *state.zmp, state.zmp_margin, state.force_angle,
                     *state.tangential[:, 0], *state.tangential[:, 1], state.friction_needed])


@pytest.mark.parametrize("with_force", [False, True], ids=["no-f_ext", "f_ext"])
def test_contact_rows_equal_the_pinocchio_contact_forces(models, rng, with_force):
    """Every column of the kernel twin against model.contact.contact_forces (Pinocchio's RNEA, NumPy's lstsq)
    at random states; the ZMP margin's and force-angle's branches both occur (inside and outside)."""
    slope_model, model = models
    states = [random_state(rng, slope_model) for _ in range(12)]
    zeta, qdot, tau, f_ext = (np.array(values) for values in zip(*states))
    if not with_force:
        f_ext[:] = 0.0
    f_ext[::3, 3:] = 0.0   # forces without a moment too
    rows = model.contact_rows(zeta, qdot, tau, f_ext)
    for index in range(len(states)):
        expected = _pinocchio_contact_row(slope_model, zeta[index], qdot[index], tau[index], f_ext[index])
        finite = np.isfinite(expected)
        np.testing.assert_array_equal(np.isfinite(rows[index]), finite)
        np.testing.assert_array_equal(rows[index][~finite], expected[~finite])
        scale = np.abs(expected[:3]).max()  # forces and demands relative to the largest normal force
        assert_close(rows[index][:3], expected[:3], rtol=1e-9)
        assert_close(rows[index][3:5][finite[3:5]], expected[3:5][finite[3:5]], rtol=1e-9,
                     scale=max(1.0, np.abs(expected[3:5][finite[3:5]]).max(initial=0.0)))
        assert_close(rows[index][5:8][finite[5:8]], expected[5:8][finite[5:8]], rtol=1e-9, scale=1.0)
        assert_close(rows[index][8], expected[8], rtol=1e-9, scale=max(1.0, scale))
        assert_close(rows[index][9:13], expected[9:13], rtol=1e-9, scale=max(1.0, scale))
        if finite[13]:
            assert_close(rows[index][13], expected[13], rtol=1e-9, scale=max(1.0, abs(expected[13])))


def test_friction_needed_kernel_equals_its_numpy_twin_and_a_grid_search(rng):
    """The compiled μ_min against model.contact.friction_needed and a brute-force minimum over 20,001 splits:
    both ends of the split interval and the interior meeting point occur."""
    from momaslope.model.compiled.contact import friction_needed as compiled_needed
    from momaslope.model.contact import friction_needed
    fractions = np.linspace(0.0, 1.0, 20001)
    ends = set()
    for _ in range(60):
        longitudinal, lateral, normal = rng.normal(0.0, 20.0, 2), rng.normal(0.0, 30.0), rng.uniform(1.0, 80.0, 2)
        compiled = compiled_needed(longitudinal[0], longitudinal[1], lateral, normal[0], normal[1])
        assert compiled == pytest.approx(friction_needed(longitudinal, lateral, normal), rel=1e-12)
        ratios = np.maximum(np.hypot(longitudinal[0], fractions * lateral) / normal[0],
                            np.hypot(longitudinal[1], (1.0 - fractions) * lateral) / normal[1])
        assert compiled <= ratios.min() + 1e-12 and compiled >= ratios.min() - 1e-3 * ratios.min()
        ends.add(int(np.argmin(ratios)) in (0, fractions.size - 1))
    assert ends == {True, False}
    assert compiled_needed(1.0, 1.0, 1.0, 0.0, 5.0) == np.inf


def test_contact_rows_at_rest_on_the_slope_carry_the_weight(models):
    """Standing still with the gravity torques held: the normal forces sum to m·g·cos(slope) and the ZMP is the
    COM projected along the slope's normal (an independent closed form)."""
    slope_model, model = models
    zeta = np.zeros(slope_model.n_zeta)
    zeta[5:] = 0.3
    qdot = np.zeros(slope_model.n_q)
    zeta[:3] = [0.4, -0.2, 0.7]
    tau = slope_model.null_space(zeta).T @ slope_model.gravity(zeta)
    row = model.contact_rows(zeta[None], qdot[None], tau[None])[0]
    mass = model.mass.sum()
    gravity = np.linalg.norm(model.gravity)
    assert row[:3].sum() == pytest.approx(mass * gravity * np.cos(np.radians(slope_model.slope_deg)), rel=1e-9)
    com = pin.centerOfMass(slope_model.pin_model, slope_model.pin_data, zeta)
    along = com[:2] - com[2] * model.gravity[:2] / model.gravity[2]
    np.testing.assert_allclose(row[5:7], along, rtol=0, atol=1e-9)


def test_contact_rows_check_their_shapes(models):
    slope_model, model = models
    n = 2
    with pytest.raises(ModelError, match="qdot must have shape"):
        model.contact_rows(np.zeros((n, slope_model.n_zeta)), np.zeros((n + 1, slope_model.n_q)),
                           np.zeros((n, slope_model.n_q)))
