"""Nonholonomic constraints (eqs. 3–5) with the erratum: A·S = 0, rolling without slip."""

import numpy as np

from momaslope.model import constraints

from ..helpers import random_configuration


def test_corrected_constraint_matrix_annihilates_null_space(model, rng):
    for _ in range(20):
        zeta = random_configuration(rng, model)
        a_matrix, s_bar = model.constraint_matrix(zeta), model.null_space(zeta)
        np.testing.assert_allclose(a_matrix @ s_bar[:5, :2], 0.0, atol=1e-15)
        # C = [A 0]ᵀ and S̄ᵀC = 0: the projection that removes λ from eq. (7).
        np.testing.assert_allclose(s_bar.T @ model.constraint_force_matrix(zeta), 0.0, atol=1e-15)


def test_printed_equation_4_is_wrong():
    """The paper's first row [c, s, +d/2, −r, 0] does not annihilate S: the erratum is real."""
    phi, radius, track = 0.3, 0.0975, 0.33
    printed = constraints.constraint_matrix(phi, wheel_radius=radius, track=track).copy()
    printed[0, 2] = +track / 2
    s_matrix = constraints.platform_null_space(phi, wheel_radius=radius, track=track)
    assert np.abs(printed @ s_matrix).max() > 1e-3


def test_wheel_kinematics_by_hand():
    """Equal wheel rates drive straight along the heading; opposite rates spin in place about O_m."""
    radius, track, phi = 0.1, 0.4, 0.7
    s_matrix = constraints.platform_null_space(phi, wheel_radius=radius, track=track)
    np.testing.assert_allclose(s_matrix @ [2.0, 2.0], [0.2 * np.cos(phi), 0.2 * np.sin(phi), 0, 2, 2])
    np.testing.assert_allclose(s_matrix @ [-1.0, 1.0], [0, 0, 2 * radius / track, -1, 1])


def test_null_space_dot_matches_finite_difference(model, rng):
    zeta, qdot, h = random_configuration(rng, model), rng.normal(size=model.n_q), 1e-6
    zeta_dot = model.zeta_dot(zeta, qdot)
    fd = (model.null_space(zeta + h * zeta_dot) - model.null_space(zeta - h * zeta_dot)) / (2 * h)
    np.testing.assert_allclose(model.null_space_dot(zeta, qdot), fd, atol=1e-9)
