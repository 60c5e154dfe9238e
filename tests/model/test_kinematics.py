"""Kinematics: Pinocchio's frame placement against the paper's own DH formulation (eq. 1), J and J̇ (eq. 5)
against central finite differences, Euler angles (eq. 2) against a rotation rebuilt from them."""

import numpy as np
import pytest

from momaslope import ModelError, SlopeModel
from momaslope.model.kinematics import (euler_zyz, euler_zyz_rate_matrix, forward_kinematics,
                                        pose_from_transform, rot_y, rot_z, wrap_angle, wrap_angles)

from ..helpers import random_configuration


def test_pinocchio_pose_matches_numpy_dh_chain(model, rng):
    for _ in range(20):
        zeta = random_configuration(rng, model)
        reference = forward_kinematics(model.robot, zeta, model.slope)
        np.testing.assert_allclose(model.end_effector_transform(zeta), reference, atol=1e-12)
        np.testing.assert_allclose(model.pose(zeta), pose_from_transform(reference), atol=1e-12)


def test_pose_matches_numpy_dh_for_other_arm_sizes(model_any_arm, rng):
    model = model_any_arm
    for _ in range(5):
        zeta = random_configuration(rng, model)
        np.testing.assert_allclose(model.end_effector_transform(zeta),
                                   forward_kinematics(model.robot, zeta, model.slope), atol=1e-12)


def test_home_pose_by_hand(robot):
    """Flat ground, DH chain of DESIGN.md by hand: frame 0 at (l_G, 0, r_f + h_m); d1 = 0.2 up; z1 = −Y;
    a2 = 0.35 and a3 = 0.05 along the upper arm; z3 = (sin(q2+q3), 0, −cos(q2+q3)); d4 = 0.3 along z3."""
    model = SlopeModel(robot, 0.0)
    shoulder = np.array([0.10, 0.0, 0.0975 + 0.1365 + 0.20])
    for q2, q3 in [(0.0, 0.0), (0.0, np.pi / 2), (0.4, 0.9)]:
        zeta = np.zeros(model.n_zeta)
        zeta[6:8] = q2, q3
        elbow = shoulder + 0.35 * np.array([np.cos(q2), 0, np.sin(q2)])
        wrist = elbow + 0.05 * np.array([np.cos(q2 + q3), 0, np.sin(q2 + q3)])
        axis = np.array([np.sin(q2 + q3), 0.0, -np.cos(q2 + q3)])
        transform = model.end_effector_transform(zeta)
        np.testing.assert_allclose(transform[:3, 3], wrist + 0.30 * axis, atol=1e-12)
        np.testing.assert_allclose(transform[:3, 2], axis, atol=1e-12)
    # Forearm horizontal, pointing along +X_B: φ = 0, θ = π/2 (eq. 2).
    zeta = np.zeros(model.n_zeta)
    zeta[7] = np.pi / 2
    np.testing.assert_allclose(model.pose(zeta)[3:5], [0.0, np.pi / 2], atol=1e-12)


def test_slope_tilts_uphill(robot):
    """On a slope θs the point (1, 0, 0)_S is at height sin θs in B (eq. 1: ᴮR_S = Ry(−θs))."""
    model = SlopeModel(robot, 30.0)
    np.testing.assert_allclose(model.rotation_base_slope @ [1.0, 0.0, 0.0], [np.cos(np.pi / 6), 0, 0.5],
                               atol=1e-15)


def test_euler_zyz_round_trip(rng):
    for _ in range(50):
        phi, theta, psi = rng.uniform(-3, 3), rng.uniform(0.05, 3.09), rng.uniform(-3, 3)
        rotation = rot_z(phi) @ rot_y(theta) @ rot_z(psi)
        np.testing.assert_allclose(euler_zyz(rotation), [phi, theta, psi], atol=1e-10)


def test_euler_rate_matrix_maps_rates_to_angular_velocity(rng):
    """ω× = Ṙ Rᵀ for R = Rz(φ)Ry(θ)Rz(ψ): compare E·(rates) with a finite difference of R."""
    euler, rates, h = rng.uniform(0.3, 1.2, 3), rng.normal(size=3), 1e-6

    def rotation(angles):
        return rot_z(angles[0]) @ rot_y(angles[1]) @ rot_z(angles[2])

    rotation_dot = (rotation(euler + h * rates) - rotation(euler - h * rates)) / (2 * h)
    omega_hat = rotation_dot @ rotation(euler).T
    omega = np.array([omega_hat[2, 1], omega_hat[0, 2], omega_hat[1, 0]])
    np.testing.assert_allclose(euler_zyz_rate_matrix(euler) @ rates, omega, atol=1e-8)


def test_jacobian_matches_finite_differences(model, rng):
    h = 1e-6
    for _ in range(10):
        zeta = random_configuration(rng, model)
        s_bar = model.null_space(zeta)
        jac = model.jacobian(zeta)
        jac_fd = np.column_stack([
            np.r_[(model.pose(zeta + h * s_bar[:, i])[:3] - model.pose(zeta - h * s_bar[:, i])[:3]),
                  wrap_angles(model.pose(zeta + h * s_bar[:, i])[3:] - model.pose(zeta - h * s_bar[:, i])[3:])]
            / (2 * h) for i in range(model.n_q)])
        np.testing.assert_allclose(jac, jac_fd, atol=1e-7 * max(1.0, np.abs(jac).max()))


def test_jacobian_dot_matches_finite_differences(model_any_arm, rng):
    model, h = model_any_arm, 1e-6
    for _ in range(5):
        zeta = random_configuration(rng, model)
        qdot = rng.normal(size=model.n_q)
        zeta_dot = model.zeta_dot(zeta, qdot)
        jac_dot_fd = (model.jacobian(zeta + h * zeta_dot) - model.jacobian(zeta - h * zeta_dot)) / (2 * h)
        np.testing.assert_allclose(model.jacobian_dot(zeta, qdot), jac_dot_fd,
                                   atol=1e-6 * max(1.0, np.abs(jac_dot_fd).max()))


@pytest.mark.parametrize("bad", [-1.0, 60.0, 75.0, float("nan"), float("inf"), "steep"])
def test_slope_out_of_range_is_rejected(robot, bad):
    with pytest.raises(ModelError, match=r"slope_deg must be"):
        SlopeModel(robot, bad)


def test_dimensions(model_any_arm):
    n = model_any_arm.n_joints
    assert (model_any_arm.n_zeta, model_any_arm.n_q) == (n + 5, n + 2)
    zeta = np.zeros(n + 5)
    zeta[5:] = 0.4
    assert model_any_arm.jacobian(zeta).shape == (6, n + 2)
    assert model_any_arm.null_space(zeta).shape == (n + 5, n + 2)


def test_the_compiled_wrap_equals_its_numpy_twin_bit_for_bit(rng):
    """The scalar kernel (compiled code, scalar Python callers) and the NumPy twin (arrays) wrap identically,
    including multiples of π, huge and tiny angles and the ends of (−π, π]."""
    values = np.concatenate([rng.uniform(-50, 50, 2000), rng.normal(0, 1e6, 200), np.arange(-12, 13) * np.pi,
                             [0.0, -0.0, 1e-300, -1e-300, np.pi, -np.pi, np.nextafter(np.pi, 4), 1e17]])
    compiled = np.array([wrap_angle(float(value)) for value in values])
    np.testing.assert_array_equal(compiled, wrap_angles(values))
    assert np.all((compiled > -np.pi - 1e-12) & (compiled <= np.pi + 1e-12))
    assert wrap_angle(-np.pi) == np.pi  # the interval is (−π, π]


def test_the_compiled_sample_index_equals_its_numpy_twin():
    from momaslope.sim.disturbances import sample_index, sample_indices
    times = np.concatenate([np.linspace(0, 3, 3001), np.arange(300) * 0.01, np.arange(300) * 0.01 - 1e-12])
    np.testing.assert_array_equal([sample_index(float(t), 0.01) for t in times], sample_indices(times, 0.01))
