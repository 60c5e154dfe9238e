"""Nonholonomic constraints of the platform, eqs. (3)–(5) of Liu & Li.

Erratum: eq. (4) as printed gives A·S ≠ 0. The first (left-wheel) row of A is
``[c_m, s_m, -d_m/2, -r_f, 0]``: the left wheel, at +d_m/2 on Y_m, rolls at v − ω·d_m/2.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import kernel

__all__ = ["constraint_matrix", "platform_null_space", "platform_null_space_entries", "platform_null_space_into",
           "zeta_dot_into", "null_space", "null_space_dot"]


def constraint_matrix(phi_m: float, *, wheel_radius: float, track: float) -> np.ndarray:
    """A(ξ) (3×5) of eq. (4), corrected: A(ξ)·ξ̇ = 0 for ξ = [x_m, y_m, φ_m, φ_L, φ_R].

    Rows: rolling of the left wheel, rolling of the right wheel, no side slip.
    """
    c, s = np.cos(phi_m), np.sin(phi_m)
    half = track / 2.0
    return np.array([[c, s, -half, -wheel_radius, 0.0],
                     [c, s, half, 0.0, -wheel_radius],
                     [s, -c, 0.0, 0.0, 0.0]])


@kernel
def platform_null_space_entries(phi_m, wheel_radius, track):
    """S(ξ) of eq. (4) as a row-major tuple of its 10 entries: ξ̇ = S(ξ)·[φ̇_L, φ̇_R]. The one definition of
    S, used by :func:`platform_null_space`, the compiled plant and the compiled loop."""
    c, s = math.cos(phi_m), math.sin(phi_m)
    half_r = 0.5 * wheel_radius
    turn = wheel_radius / track
    return (half_r * c, half_r * c, half_r * s, half_r * s, -wheel_radius / track, turn, 1.0, 0.0, 0.0, 1.0)


@kernel
def platform_null_space_into(phi_m, wheel_radius, track, out):
    """S(ξ) of eq. (4), row-major into ``out`` (10,)."""
    entries = platform_null_space_entries(phi_m, wheel_radius, track)
    for k in range(10):
        out[k] = entries[k]


def platform_null_space(phi_m: float, *, wheel_radius: float, track: float) -> np.ndarray:
    """S(ξ) (5×2) of eq. (4): ξ̇ = S(ξ)·[φ̇_L, φ̇_R]."""
    out = np.empty(10)
    platform_null_space_into(float(phi_m), float(wheel_radius), float(track), out)
    return out.reshape(5, 2)


@kernel
def zeta_dot_into(zeta, qdot, wheel_radius, track, out):
    """ζ̇ = S̄(ζ)·q̇ of eq. (5) into ``out`` (n+5,): the platform rows from the wheel rates, then the joints."""
    entries = platform_null_space_entries(zeta[2], wheel_radius, track)
    for k in range(5):
        out[k] = entries[2 * k] * qdot[0] + entries[2 * k + 1] * qdot[1]
    for i in range(2, qdot.shape[0]):
        out[3 + i] = qdot[i]


def null_space(phi_m: float, n_joints: int, *, wheel_radius: float, track: float) -> np.ndarray:
    """S̄ ((n+5)×(n+2)) of eq. (5): ζ̇ = S̄·q̇, S̄ = blockdiag(S(ξ), I_n)."""
    s_bar = np.zeros((n_joints + 5, n_joints + 2))
    s_bar[:5, :2] = platform_null_space(phi_m, wheel_radius=wheel_radius, track=track)
    s_bar[5:, 2:] = np.eye(n_joints)
    return s_bar


def null_space_dot(phi_m: float, phi_m_rate: float, n_joints: int, *, wheel_radius: float) -> np.ndarray:
    """dS̄/dt ((n+5)×(n+2)): only the first two rows of S depend on φ_m."""
    c, s = np.cos(phi_m), np.sin(phi_m)
    half_r = wheel_radius / 2.0 * phi_m_rate
    s_bar_dot = np.zeros((n_joints + 5, n_joints + 2))
    s_bar_dot[0, :2] = -half_r * s
    s_bar_dot[1, :2] = half_r * c
    return s_bar_dot
