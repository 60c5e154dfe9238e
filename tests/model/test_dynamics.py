"""Dynamics (eqs. 6–9): M SPD, Ṁ − 2V skew, Remark 1, energy conservation, static gravity against hand
derivations, λ consistent with eq. (7), forward dynamics against an independent KKT solve."""

import numpy as np
import pytest

from momaslope import ModelError, SlopeModel
from momaslope.model.kinematics import dh_transform
from momaslope.model.pinocchio_model import GRAVITY

from ..helpers import random_configuration, robot_with_arm


def test_mass_matrix_symmetric_positive_definite(model_any_arm, rng):
    for _ in range(10):
        mass = model_any_arm.mass_matrix(random_configuration(rng, model_any_arm))
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0


def test_mass_matrix_dot_minus_two_coriolis_is_skew(model, rng):
    h = 1e-6
    for _ in range(5):
        zeta, zeta_dot = random_configuration(rng, model), rng.normal(size=model.n_zeta)
        mass_dot = (model.mass_matrix(zeta + h * zeta_dot) - model.mass_matrix(zeta - h * zeta_dot)) / (2 * h)
        skew = mass_dot - 2 * model.coriolis_matrix(zeta, zeta_dot)
        np.testing.assert_allclose(skew + skew.T, 0.0, atol=1e-7 * np.abs(mass_dot).max())


def test_coriolis_matrix_reproduces_rnea_velocity_terms(model, rng):
    """V ζ̇ + G equals the bias of the dynamics from a second route (RNEA of Pinocchio at zero acceleration)."""
    import pinocchio as pin
    zeta, zeta_dot = random_configuration(rng, model), rng.normal(size=model.n_zeta)
    bias = pin.rnea(model.pin_model, model.pin_model.createData(), zeta, zeta_dot, np.zeros(model.n_zeta))
    np.testing.assert_allclose(model.coriolis_matrix(zeta, zeta_dot) @ zeta_dot + model.gravity(zeta), bias,
                               atol=1e-10)


def test_remark_1_task_space_properties(model, rng):
    h = 1e-6
    for _ in range(5):
        zeta, qdot = random_configuration(rng, model), rng.normal(size=model.n_q)
        task_mass, task_coriolis, _ = model.task_space(zeta, qdot)
        assert np.linalg.eigvalsh(task_mass).min() > 0
        np.testing.assert_allclose(task_mass, task_mass.T, atol=1e-9 * np.abs(task_mass).max())
        zeta_dot = model.zeta_dot(zeta, qdot)
        mass_dot = (model.task_space(zeta + h * zeta_dot, qdot)[0]
                    - model.task_space(zeta - h * zeta_dot, qdot)[0]) / (2 * h)
        for _ in range(5):
            gamma = rng.normal(size=6)
            value = gamma @ (mass_dot - 2 * task_coriolis) @ gamma
            scale = abs(gamma @ mass_dot @ gamma) + abs(gamma @ task_coriolis @ gamma) + 1e-12
            assert abs(value) < 1e-6 * scale


def test_task_space_reproduces_reduced_dynamics(model, rng):
    """Eq. (9): M̄ẍ + V̄ẋ + Ḡ = J⁻ᵀτ for the ẍ that forward dynamics produces."""
    zeta, qdot, tau = random_configuration(rng, model), rng.normal(size=model.n_q), rng.normal(size=6) * 5
    qddot = model.forward_dynamics(zeta, qdot, tau)
    jac = model.jacobian(zeta)
    xdot, xddot = jac @ qdot, jac @ qddot + model.jacobian_dot(zeta, qdot) @ qdot
    task_mass, task_coriolis, task_gravity = model.task_space(zeta, qdot)
    np.testing.assert_allclose(task_mass @ xddot + task_coriolis @ xdot + task_gravity,
                               np.linalg.solve(jac.T, tau), rtol=1e-8, atol=1e-8)


def test_task_space_needs_square_jacobian():
    model = SlopeModel(robot_with_arm(2), 10.0)
    with pytest.raises(ModelError, match="square Jacobian"):
        model.task_space(np.full(7, 0.3), np.zeros(4))
    task_mass, _, _ = model.task_space(np.full(7, 0.3), np.zeros(4), task_indices=[0, 1, 2, 3])
    assert task_mass.shape == (4, 4)


def _kkt_accelerations(model, zeta, zeta_dot, tau, f_ext):
    """Independent route: solve M ζ̈ − Cλ = Q − Vζ̇ − G together with d/dt(A ξ̇) = 0."""
    n = model.n_zeta
    mass = model.mass_matrix(zeta)
    c_matrix = model.constraint_force_matrix(zeta)
    a_matrix = c_matrix.T
    h = 1e-7  # Ȧ by a central difference along ζ̇ (A depends on φ_m only)
    a_dot = (model.constraint_force_matrix(zeta + h * zeta_dot).T
             - model.constraint_force_matrix(zeta - h * zeta_dot).T) / (2 * h)
    force = model.input_matrix @ tau + model.pose_gradient(zeta).T @ f_ext
    rhs = np.r_[force - model.coriolis_matrix(zeta, zeta_dot) @ zeta_dot - model.gravity(zeta), -a_dot @ zeta_dot]
    kkt = np.block([[mass, -c_matrix], [a_matrix, np.zeros((3, 3))]])
    solution = np.linalg.solve(kkt, rhs)
    return solution[:n], solution[n:]


def test_forward_dynamics_and_constraint_forces_match_kkt_solution(model, rng):
    for _ in range(5):
        zeta, qdot = random_configuration(rng, model), rng.normal(size=model.n_q)
        tau, f_ext = rng.normal(size=model.n_q) * 5, np.r_[rng.normal(size=3) * 20, 0, 0, 0]
        zeta_ddot, multipliers = _kkt_accelerations(model, zeta, model.zeta_dot(zeta, qdot), tau, f_ext)
        qddot = model.forward_dynamics(zeta, qdot, tau, f_ext)
        np.testing.assert_allclose(qddot, zeta_ddot[3:], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(model.constraint_forces(zeta, qdot, tau, f_ext), multipliers,
                                   rtol=1e-6, atol=1e-6)


def test_constraint_forces_satisfy_equation_7(model_any_arm, rng):
    model = model_any_arm
    zeta, qdot = random_configuration(rng, model), rng.normal(size=model.n_q)
    tau, f_ext = rng.normal(size=model.n_q), np.r_[20.0, -5.0, 3.0, 0.0, 0.0, 0.0]
    qddot = model.forward_dynamics(zeta, qdot, tau, f_ext)
    s_bar = model.null_space(zeta)
    zeta_dot = s_bar @ qdot
    zeta_ddot = s_bar @ qddot + model.null_space_dot(zeta, qdot) @ qdot
    lhs = model.mass_matrix(zeta) @ zeta_ddot + model.coriolis_matrix(zeta, zeta_dot) @ zeta_dot \
        + model.gravity(zeta)
    rhs = model.input_matrix @ tau + model.pose_gradient(zeta).T @ f_ext \
        + model.constraint_force_matrix(zeta) @ model.constraint_forces(zeta, qdot, tau, f_ext)
    np.testing.assert_allclose(lhs, rhs, atol=1e-9 * max(1.0, np.abs(lhs).max()))


def test_external_force_enters_reduced_dynamics_as_jacobian_transpose(model, rng):
    """The paper's B·(τ + JᵀF) and the virtual-work entry give the same q̈ (eq. 7 after projection)."""
    zeta, qdot = random_configuration(rng, model), rng.normal(size=model.n_q)
    f_ext = np.array([20.0, 0, 0, 0, 0, 0])
    with_force = model.forward_dynamics(zeta, qdot, np.zeros(model.n_q), f_ext)
    as_torque = model.forward_dynamics(zeta, qdot, model.jacobian(zeta).T @ f_ext)
    np.testing.assert_allclose(with_force, as_torque, rtol=1e-10, atol=1e-10)


def _link_coms_by_dh(robot, zeta, slope):
    """COM of every body in B from the NumPy DH chain, for an independent potential energy."""
    from momaslope.model.kinematics import base_to_mount, rot_y, rot_z
    platform = robot.platform
    rotation_bs = rot_y(-slope)
    origin = rotation_bs @ np.array([zeta[0], zeta[1], platform.wheel_radius])
    rotation_platform = rotation_bs @ rot_z(zeta[2])
    masses = [platform.body.mass, platform.wheels.mass, platform.wheels.mass]
    coms = [origin + rotation_platform @ platform.body.com,
            origin + rotation_platform @ [0, platform.track / 2, 0],
            origin + rotation_platform @ [0, -platform.track / 2, 0]]
    transform = base_to_mount(zeta[0], zeta[1], zeta[2], slope=slope, wheel_radius=platform.wheel_radius,
                              mount_forward=platform.mount_forward, mount_height=platform.mount_height)
    for link, angle in zip(robot.arm.links, zeta[5:]):
        transform = transform @ dh_transform(angle + link.theta_offset, link.d, link.a, link.alpha)
        masses.append(link.body.mass)
        coms.append(transform[:3, :3] @ link.body.com + transform[:3, 3])
    return np.array(masses), np.array(coms)


def test_potential_energy_matches_numpy_dh(model, rng):
    for _ in range(5):
        zeta = random_configuration(rng, model)
        masses, coms = _link_coms_by_dh(model.robot, zeta, model.slope)
        _, potential = model.energy(zeta, np.zeros(model.n_zeta))
        assert potential == pytest.approx(GRAVITY * masses @ coms[:, 2], rel=1e-12, abs=1e-12)


def test_gravity_is_gradient_of_potential(model, rng):
    zeta, h = random_configuration(rng, model), 1e-6
    gradient = [(model.energy(zeta + h * e, 0 * e)[1] - model.energy(zeta - h * e, 0 * e)[1]) / (2 * h)
                for e in np.eye(model.n_zeta)]
    np.testing.assert_allclose(model.gravity(zeta), gradient, atol=1e-6)


@pytest.mark.parametrize("slope_deg", [0.0, 20.0, 30.0, 50.0])
def test_static_gravity_closed_forms(robot, slope_deg, rng):
    """Hand derivation, heading uphill (φ_m = 0) with q1 = 0 so the arm moves in the X_S–Z_S plane.

    Platform: G_x = m_total·g·sin θs (the whole robot's weight along the slope), G_y = 0, wheels 0.
    Arm: the slope only rotates the arm's plane, so with β = q2 + θs the elevation of the upper arm in B,
    G_2 = g[m2 a2/2 cβ + m3(a2 cβ + a3/2 c_{β3}) + m4(a2 cβ + a3 c_{β3} + d4/2 s_{β3})],
    G_3 = g[m3 a3/2 c_{β3} + m4(a3 c_{β3} + d4/2 s_{β3})], G_1 = 0 and G_4 = 0 (link 4's COM on its axis),
    where c_{β3} = cos(β + q3).
    """
    model = SlopeModel(robot, slope_deg)
    slope = np.radians(slope_deg)
    masses = [link.body.mass for link in robot.arm.links]
    a2, a3, d4 = robot.arm.links[1].a, robot.arm.links[2].a, robot.arm.links[3].d
    for _ in range(5):
        zeta = np.zeros(model.n_zeta)
        zeta[:2] = rng.normal(size=2)
        zeta[3:5] = rng.normal(size=2)
        q2, q3, q4 = rng.uniform(-1.5, 1.5, 3)
        zeta[6:9] = q2, q3, q4
        beta, beta3 = q2 + slope, q2 + slope + q3
        g2 = GRAVITY * (masses[1] * a2 / 2 * np.cos(beta)
                        + masses[2] * (a2 * np.cos(beta) + a3 / 2 * np.cos(beta3))
                        + masses[3] * (a2 * np.cos(beta) + a3 * np.cos(beta3) + d4 / 2 * np.sin(beta3)))
        g3 = GRAVITY * (masses[2] * a3 / 2 * np.cos(beta3)
                        + masses[3] * (a3 * np.cos(beta3) + d4 / 2 * np.sin(beta3)))
        expected = [robot.total_mass * GRAVITY * np.sin(slope), 0, None, 0, 0, 0, g2, g3, 0]
        gravity = model.gravity(zeta)
        for index, value in enumerate(expected):
            if value is not None:
                assert gravity[index] == pytest.approx(value, abs=1e-10), index


def test_yaw_gravity_torque_closed_form(robot, rng):
    """G_φ = −g sin θs Σ m_i (c_iy − y_m): gravity's uphill component acting on lateral COM offsets."""
    model = SlopeModel(robot, 35.0)
    zeta = random_configuration(rng, model)
    masses, coms_b = _link_coms_by_dh(robot, zeta, model.slope)
    coms_s = coms_b @ model.rotation_base_slope  # rows: ᴮR_Sᵀ c
    expected = -GRAVITY * np.sin(model.slope) * masses @ (coms_s[:, 1] - zeta[1])
    assert model.gravity(zeta)[2] == pytest.approx(expected, abs=1e-10)


def _rk4_free_motion(model, zeta, qdot, dt, steps):
    tau = np.zeros(model.n_q)

    def derivative(state):
        z, qd = state[:model.n_zeta], state[model.n_zeta:]
        return np.r_[model.zeta_dot(z, qd), model.forward_dynamics(z, qd, tau)]

    state = np.r_[zeta, qdot]
    energies, residuals = [], []
    for _ in range(steps):
        k1 = derivative(state)
        k2 = derivative(state + dt / 2 * k1)
        k3 = derivative(state + dt / 2 * k2)
        k4 = derivative(state + dt * k3)
        state = state + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        z, qd = state[:model.n_zeta], state[model.n_zeta:]
        zeta_dot = model.zeta_dot(z, qd)
        energies.append(sum(model.energy(z, zeta_dot)))
        residuals.append(np.abs(model.constraint_matrix(z) @ zeta_dot[:5]).max())
    return np.array(energies), np.array(residuals)


@pytest.mark.slow
@pytest.mark.parametrize("slope_deg", [0.0, 30.0])
def test_energy_conserved_under_zero_torque(robot, slope_deg):
    """5 s of free motion (fixed-step RK4, 0.5 ms): total energy drift ≤ 1e-6 relative, A·ζ̇ at round-off."""
    model = SlopeModel(robot, slope_deg)
    zeta = np.array([0.0, 0.0, 0.3, 0.0, 0.0, 0.2, 0.5, 0.9, 0.1])
    qdot = np.array([1.0, -0.5, 0.4, -0.3, 0.2, 0.5])
    initial = sum(model.energy(zeta, model.zeta_dot(zeta, qdot)))
    energies, residuals = _rk4_free_motion(model, zeta, qdot, 5e-4, 10_000)
    kinetic0 = model.energy(zeta, model.zeta_dot(zeta, qdot))[0]
    scale = max(abs(initial), kinetic0)
    assert np.abs(energies - initial).max() / scale <= 1e-6
    assert residuals.max() < 1e-13
