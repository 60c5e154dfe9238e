"""Featherstone kernels of the constrained plant (RNEA, CRBA, eq. 7 reduced, RK4, pose and Jacobian) on the
flat arrays of :mod:`.layout` (see the package docstring of :mod:`momaslope.model.compiled`)."""

from __future__ import annotations

import math

import numpy as np
from ..._jit import allocating, kernel

from ..constraints import platform_null_space_into
from .layout import *  # noqa: F401,F403  (the column constants the kernels index with)

__all__ = ["mass_matrix", "bias", "forward_dynamics", "plant_rate", "rk4_step", "semi_implicit_euler_step",
           "plant_step", "METHOD_RK4", "METHOD_SEMI_IMPLICIT_EULER", "pose_and_jacobian", "kinematics_at",
           "jacobian_dot_times_qdot", "task_space_force"]


# ---------------------------------------------------------------------------------------------- helpers
@kernel
def _null_space(constants, system, phi_m):
    """S(ξ) (5×2) of eq. (4), row-major into system[S_NULL:]."""
    platform_null_space_into(phi_m, constants[C_WHEEL_RADIUS], constants[C_TRACK], system[S_NULL:S_NULL + 10])


@kernel
def _zeta_rates(constants, joints, system, state, nz):
    """S(ξ), ζ̇ = S̄q̇ and dS̄/dt·q̇ (eq. 5) for state = [ζ, q̇]; ζ̇ into W_ZETA_DOT, dS̄/dt·q̇ into W_ZETA_ACC."""
    phi_m = state[2]
    _null_space(constants, system, phi_m)
    q0, q1 = state[nz], state[nz + 1]
    for k in range(5):
        joints[k, W_ZETA_DOT] = system[S_NULL + 2 * k] * q0 + system[S_NULL + 2 * k + 1] * q1
        joints[k, W_ZETA_ACC] = 0.0
    for i in range(5, nz):
        joints[i, W_ZETA_DOT] = state[nz + i - 3]
        joints[i, W_ZETA_ACC] = 0.0
    # only the first two rows of S depend on φ_m
    r, d = constants[C_WHEEL_RADIUS], constants[C_TRACK]
    wheel = 0.5 * r * (r / d * (q1 - q0)) * (q0 + q1)
    joints[0, W_ZETA_ACC] = -math.sin(phi_m) * wheel
    joints[1, W_ZETA_ACC] = math.cos(phi_m) * wheel


@kernel
def _placements(joint_index, joint_data, joints, zeta, with_inertia):
    """ᴼMᵢ = ᴼM_λ·placementᵢ·jointᵢ(ζᵢ), ᴼSᵢ and (``with_inertia``) the body inertias in S, for every joint.

    ᴼSᵢ = (ᴼRᵢeₖ, 0) for a prismatic joint along eₖ, (ᴼpᵢ × ᴼRᵢeₖ, ᴼRᵢeₖ) for a revolute one. Inertia in S
    about O_S from (m, h, I) in joint frame i with R = ᴼRᵢ, p = ᴼpᵢ, h̃ = Rh:
    h' = h̃ + m p, I' = R I Rᵀ − p h̃ᵀ − h̃ pᵀ + (2 h̃·p + m p·p)𝟙 − m p pᵀ.
    """
    for i in range(joint_index.shape[0]):
        lam = joint_index[i, PARENT]
        if lam < 0:
            for a in range(3):
                for b in range(3):
                    joints[i, W_ROTATION + 3 * a + b] = joint_data[i, JD_ROTATION + 3 * a + b]
                joints[i, W_TRANSLATION + a] = joint_data[i, JD_TRANSLATION + a]
        else:
            for a in range(3):
                r0 = joints[lam, W_ROTATION + 3 * a]
                r1 = joints[lam, W_ROTATION + 3 * a + 1]
                r2 = joints[lam, W_ROTATION + 3 * a + 2]
                for b in range(3):
                    joints[i, W_ROTATION + 3 * a + b] = (r0 * joint_data[i, JD_ROTATION + b]
                                                         + r1 * joint_data[i, JD_ROTATION + 3 + b]
                                                         + r2 * joint_data[i, JD_ROTATION + 6 + b])
                joints[i, W_TRANSLATION + a] = (r0 * joint_data[i, JD_TRANSLATION]
                                                + r1 * joint_data[i, JD_TRANSLATION + 1]
                                                + r2 * joint_data[i, JD_TRANSLATION + 2]
                                                + joints[lam, W_TRANSLATION + a])
        q = zeta[i]
        code = joint_index[i, JOINT_TYPE]
        if code < 3:
            for a in range(3):
                axis = joints[i, W_ROTATION + 3 * a + code]
                joints[i, W_TRANSLATION + a] += q * axis
                joints[i, W_SUBSPACE + a] = axis
                joints[i, W_SUBSPACE + 3 + a] = 0.0
        else:
            k = code - 3
            k1 = (k + 1) % 3
            k2 = (k + 2) % 3
            c, s = math.cos(q), math.sin(q)
            for a in range(3):  # columns of ᴼR·Rot_k(q)
                c1 = joints[i, W_ROTATION + 3 * a + k1]
                c2 = joints[i, W_ROTATION + 3 * a + k2]
                joints[i, W_ROTATION + 3 * a + k1] = c * c1 + s * c2
                joints[i, W_ROTATION + 3 * a + k2] = -s * c1 + c * c2
            ax = joints[i, W_ROTATION + k]
            ay = joints[i, W_ROTATION + 3 + k]
            az = joints[i, W_ROTATION + 6 + k]
            px, py, pz = joints[i, W_TRANSLATION], joints[i, W_TRANSLATION + 1], joints[i, W_TRANSLATION + 2]
            joints[i, W_SUBSPACE] = py * az - pz * ay
            joints[i, W_SUBSPACE + 1] = pz * ax - px * az
            joints[i, W_SUBSPACE + 2] = px * ay - py * ax
            joints[i, W_SUBSPACE + 3] = ax
            joints[i, W_SUBSPACE + 4] = ay
            joints[i, W_SUBSPACE + 5] = az
        if not with_inertia:
            continue
        m = joint_data[i, JD_MASS]
        for a in range(3):  # h̃ = R h into W_FIRST_MOMENT; I Rᵀ into the composite-inertia slot (scratch)
            total = 0.0
            for b in range(3):
                total += joints[i, W_ROTATION + 3 * a + b] * joint_data[i, JD_FIRST_MOMENT + b]
                joints[i, W_COMPOSITE_INERTIA + 3 * a + b] = (
                    joint_data[i, JD_INERTIA + 3 * a] * joints[i, W_ROTATION + 3 * b]
                    + joint_data[i, JD_INERTIA + 3 * a + 1] * joints[i, W_ROTATION + 3 * b + 1]
                    + joint_data[i, JD_INERTIA + 3 * a + 2] * joints[i, W_ROTATION + 3 * b + 2])
            joints[i, W_FIRST_MOMENT + a] = total
        diag = 0.0
        for a in range(3):
            p_a = joints[i, W_TRANSLATION + a]
            diag += 2.0 * joints[i, W_FIRST_MOMENT + a] * p_a + m * p_a * p_a
        for a in range(3):
            p_a = joints[i, W_TRANSLATION + a]
            h_a = joints[i, W_FIRST_MOMENT + a]
            for b in range(3):
                p_b = joints[i, W_TRANSLATION + b]
                value = (joints[i, W_ROTATION + 3 * a] * joints[i, W_COMPOSITE_INERTIA + b]
                         + joints[i, W_ROTATION + 3 * a + 1] * joints[i, W_COMPOSITE_INERTIA + 3 + b]
                         + joints[i, W_ROTATION + 3 * a + 2] * joints[i, W_COMPOSITE_INERTIA + 6 + b])
                value -= p_a * joints[i, W_FIRST_MOMENT + b] + h_a * p_b + m * p_a * p_b
                if a == b:
                    value += diag
                joints[i, W_INERTIA + 3 * a + b] = value
        for a in range(3):
            joints[i, W_FIRST_MOMENT + a] += m * joints[i, W_TRANSLATION + a]


@kernel
def _motion(joint_index, constants, joints, gravity_sign):
    """vᵢ = v_λ + Sᵢζ̇ᵢ, aᵢ = a_λ + Sᵢζ̈ᵢ + vᵢ×(Sᵢζ̇ᵢ), with a_root = (−gravity_sign·g, 0)."""
    for i in range(joint_index.shape[0]):
        lam = joint_index[i, PARENT]
        qd = joints[i, W_ZETA_DOT]
        qdd = joints[i, W_ZETA_ACC]
        if lam < 0:
            for a in range(3):
                joints[i, W_VELOCITY + a] = joints[i, W_SUBSPACE + a] * qd
                joints[i, W_VELOCITY + 3 + a] = joints[i, W_SUBSPACE + 3 + a] * qd
                joints[i, W_ACCELERATION + a] = (-gravity_sign * constants[C_GRAVITY + a]
                                                 + joints[i, W_SUBSPACE + a] * qdd)
                joints[i, W_ACCELERATION + 3 + a] = joints[i, W_SUBSPACE + 3 + a] * qdd
        else:
            for a in range(6):
                joints[i, W_VELOCITY + a] = joints[lam, W_VELOCITY + a] + joints[i, W_SUBSPACE + a] * qd
                joints[i, W_ACCELERATION + a] = (joints[lam, W_ACCELERATION + a]
                                                 + joints[i, W_SUBSPACE + a] * qdd)
        # v × (S q̇) = (ω × u + v × μ, ω × μ) for v = (v, ω), S q̇ = (u, μ)
        vx, vy, vz = joints[i, W_VELOCITY], joints[i, W_VELOCITY + 1], joints[i, W_VELOCITY + 2]
        wx, wy, wz = joints[i, W_VELOCITY + 3], joints[i, W_VELOCITY + 4], joints[i, W_VELOCITY + 5]
        ux, uy, uz = joints[i, W_SUBSPACE] * qd, joints[i, W_SUBSPACE + 1] * qd, joints[i, W_SUBSPACE + 2] * qd
        mx = joints[i, W_SUBSPACE + 3] * qd
        my = joints[i, W_SUBSPACE + 4] * qd
        mz = joints[i, W_SUBSPACE + 5] * qd
        joints[i, W_ACCELERATION] += wy * uz - wz * uy + vy * mz - vz * my
        joints[i, W_ACCELERATION + 1] += wz * ux - wx * uz + vz * mx - vx * mz
        joints[i, W_ACCELERATION + 2] += wx * uy - wy * ux + vx * my - vy * mx
        joints[i, W_ACCELERATION + 3] += wy * mz - wz * my
        joints[i, W_ACCELERATION + 4] += wz * mx - wx * mz
        joints[i, W_ACCELERATION + 5] += wx * my - wy * mx


@kernel
def _forces(joint_index, joint_data, joints):
    """fᵢ = Iᵢaᵢ + vᵢ ×* (Iᵢvᵢ), then backwards f_λ += fᵢ and τᵢ = Sᵢᵀfᵢ into W_BIAS.

    I·(v, ω) = (m v + ω × h, I ω + h × v);  (v, ω) ×* (l, n) = (ω × l, ω × n + v × l).
    """
    nj = joint_index.shape[0]
    for i in range(nj):
        m = joint_data[i, JD_MASS]
        hx, hy, hz = joints[i, W_FIRST_MOMENT], joints[i, W_FIRST_MOMENT + 1], joints[i, W_FIRST_MOMENT + 2]
        i00, i01, i02 = joints[i, W_INERTIA], joints[i, W_INERTIA + 1], joints[i, W_INERTIA + 2]
        i10, i11, i12 = joints[i, W_INERTIA + 3], joints[i, W_INERTIA + 4], joints[i, W_INERTIA + 5]
        i20, i21, i22 = joints[i, W_INERTIA + 6], joints[i, W_INERTIA + 7], joints[i, W_INERTIA + 8]
        vx, vy, vz = joints[i, W_VELOCITY], joints[i, W_VELOCITY + 1], joints[i, W_VELOCITY + 2]
        wx, wy, wz = joints[i, W_VELOCITY + 3], joints[i, W_VELOCITY + 4], joints[i, W_VELOCITY + 5]
        ax, ay, az = joints[i, W_ACCELERATION], joints[i, W_ACCELERATION + 1], joints[i, W_ACCELERATION + 2]
        bx, by, bz = joints[i, W_ACCELERATION + 3], joints[i, W_ACCELERATION + 4], joints[i, W_ACCELERATION + 5]
        lx = m * vx + wy * hz - wz * hy
        ly = m * vy + wz * hx - wx * hz
        lz = m * vz + wx * hy - wy * hx
        nx = i00 * wx + i01 * wy + i02 * wz + hy * vz - hz * vy
        ny = i10 * wx + i11 * wy + i12 * wz + hz * vx - hx * vz
        nz = i20 * wx + i21 * wy + i22 * wz + hx * vy - hy * vx
        joints[i, W_FORCE] = m * ax + by * hz - bz * hy + wy * lz - wz * ly
        joints[i, W_FORCE + 1] = m * ay + bz * hx - bx * hz + wz * lx - wx * lz
        joints[i, W_FORCE + 2] = m * az + bx * hy - by * hx + wx * ly - wy * lx
        joints[i, W_FORCE + 3] = (i00 * bx + i01 * by + i02 * bz + hy * az - hz * ay
                                  + wy * nz - wz * ny + vy * lz - vz * ly)
        joints[i, W_FORCE + 4] = (i10 * bx + i11 * by + i12 * bz + hz * ax - hx * az
                                  + wz * nx - wx * nz + vz * lx - vx * lz)
        joints[i, W_FORCE + 5] = (i20 * bx + i21 * by + i22 * bz + hx * ay - hy * ax
                                  + wx * ny - wy * nx + vx * ly - vy * lx)
    for i in range(nj - 1, -1, -1):
        total = 0.0
        for a in range(6):
            total += joints[i, W_SUBSPACE + a] * joints[i, W_FORCE + a]
        joints[i, W_BIAS] = total
        lam = joint_index[i, PARENT]
        if lam >= 0:
            for a in range(6):
                joints[lam, W_FORCE + a] += joints[i, W_FORCE + a]


@kernel
def _crba(joint_index, joint_data, joints):
    """M(ζ) rows into W_MASS: Iᶜᵢ = Iᵢ + Σ Iᶜ_children, M_ji = M_ij = Sⱼᵀ Iᶜᵢ Sᵢ for j ⪯ i, else 0."""
    nj = joint_index.shape[0]
    for i in range(nj):
        joints[i, W_COMPOSITE_MASS] = joint_data[i, JD_MASS]
        for a in range(3):
            joints[i, W_COMPOSITE_FIRST_MOMENT + a] = joints[i, W_FIRST_MOMENT + a]
        for a in range(9):
            joints[i, W_COMPOSITE_INERTIA + a] = joints[i, W_INERTIA + a]
        for j in range(nj):
            joints[i, W_MASS + j] = 0.0
    for i in range(nj - 1, -1, -1):
        m = joints[i, W_COMPOSITE_MASS]
        hx = joints[i, W_COMPOSITE_FIRST_MOMENT]
        hy = joints[i, W_COMPOSITE_FIRST_MOMENT + 1]
        hz = joints[i, W_COMPOSITE_FIRST_MOMENT + 2]
        vx, vy, vz = joints[i, W_SUBSPACE], joints[i, W_SUBSPACE + 1], joints[i, W_SUBSPACE + 2]
        wx, wy, wz = joints[i, W_SUBSPACE + 3], joints[i, W_SUBSPACE + 4], joints[i, W_SUBSPACE + 5]
        f0 = m * vx + wy * hz - wz * hy
        f1 = m * vy + wz * hx - wx * hz
        f2 = m * vz + wx * hy - wy * hx
        f3 = (joints[i, W_COMPOSITE_INERTIA] * wx + joints[i, W_COMPOSITE_INERTIA + 1] * wy
              + joints[i, W_COMPOSITE_INERTIA + 2] * wz + hy * vz - hz * vy)
        f4 = (joints[i, W_COMPOSITE_INERTIA + 3] * wx + joints[i, W_COMPOSITE_INERTIA + 4] * wy
              + joints[i, W_COMPOSITE_INERTIA + 5] * wz + hz * vx - hx * vz)
        f5 = (joints[i, W_COMPOSITE_INERTIA + 6] * wx + joints[i, W_COMPOSITE_INERTIA + 7] * wy
              + joints[i, W_COMPOSITE_INERTIA + 8] * wz + hx * vy - hy * vx)
        j = i
        while j >= 0:
            value = (joints[j, W_SUBSPACE] * f0 + joints[j, W_SUBSPACE + 1] * f1 + joints[j, W_SUBSPACE + 2] * f2
                     + joints[j, W_SUBSPACE + 3] * f3 + joints[j, W_SUBSPACE + 4] * f4
                     + joints[j, W_SUBSPACE + 5] * f5)
            joints[j, W_MASS + i] = value
            joints[i, W_MASS + j] = value
            j = joint_index[j, PARENT]
        lam = joint_index[i, PARENT]
        if lam >= 0:
            joints[lam, W_COMPOSITE_MASS] += m
            for a in range(3):
                joints[lam, W_COMPOSITE_FIRST_MOMENT + a] += joints[i, W_COMPOSITE_FIRST_MOMENT + a]
            for a in range(9):
                joints[lam, W_COMPOSITE_INERTIA + a] += joints[i, W_COMPOSITE_INERTIA + a]


@kernel
def _end_effector(joint_index, constants, joints, system):
    """Pose x (eqs. 1, 2) into system[S_POSE:], ∂x/∂ζ into W_GRADIENT and J = ∂x/∂ζ·S̄ into W_JACOBIAN.

    Needs _placements and S(ξ) in system. Column i of ∂x/∂ζ for a joint that moves the end-effector:
    position rows ᴮR_S·(ᴼSᵢ,lin + ᴼSᵢ,ang × ᴼp_ee), Euler rows E(φ, θ)⁻¹·ᴮR_S·ᴼSᵢ,ang, with
    E = [[0, −sφ, cφ sθ], [0, cφ, sφ sθ], [1, 0, cθ]] (kinematics.euler_zyz_rate_matrix).
    """
    nj = joint_index.shape[0]
    last = nj - 1
    c = constants
    for a in range(3):  # ᴼR_ee = ᴼR_last·R_ee, ᴼp_ee = ᴼR_last·p_ee + ᴼp_last
        r0 = joints[last, W_ROTATION + 3 * a]
        r1 = joints[last, W_ROTATION + 3 * a + 1]
        r2 = joints[last, W_ROTATION + 3 * a + 2]
        for b in range(3):
            system[S_EE_ROTATION + 3 * a + b] = (r0 * c[C_EE_ROTATION + b] + r1 * c[C_EE_ROTATION + 3 + b]
                                                 + r2 * c[C_EE_ROTATION + 6 + b])
        system[S_EE_TRANSLATION + a] = (r0 * c[C_EE_TRANSLATION] + r1 * c[C_EE_TRANSLATION + 1]
                                        + r2 * c[C_EE_TRANSLATION + 2] + joints[last, W_TRANSLATION + a])
    b00, b01, b02 = c[C_ROTATION_BASE_SLOPE], c[C_ROTATION_BASE_SLOPE + 1], c[C_ROTATION_BASE_SLOPE + 2]
    b10, b11, b12 = c[C_ROTATION_BASE_SLOPE + 3], c[C_ROTATION_BASE_SLOPE + 4], c[C_ROTATION_BASE_SLOPE + 5]
    b20, b21, b22 = c[C_ROTATION_BASE_SLOPE + 6], c[C_ROTATION_BASE_SLOPE + 7], c[C_ROTATION_BASE_SLOPE + 8]
    px, py, pz = system[S_EE_TRANSLATION], system[S_EE_TRANSLATION + 1], system[S_EE_TRANSLATION + 2]
    system[S_POSE] = b00 * px + b01 * py + b02 * pz
    system[S_POSE + 1] = b10 * px + b11 * py + b12 * pz
    system[S_POSE + 2] = b20 * px + b21 * py + b22 * pz
    # eq. (2) on ᴮR_ee = ᴮR_S·ᴼR_ee, columns n, o, a: only a, n_z and o_z are needed
    e = S_EE_ROTATION
    a_x = b00 * system[e + 2] + b01 * system[e + 5] + b02 * system[e + 8]
    a_y = b10 * system[e + 2] + b11 * system[e + 5] + b12 * system[e + 8]
    a_z = b20 * system[e + 2] + b21 * system[e + 5] + b22 * system[e + 8]
    n_z = b20 * system[e] + b21 * system[e + 3] + b22 * system[e + 6]
    o_z = b20 * system[e + 1] + b21 * system[e + 4] + b22 * system[e + 7]
    phi = math.atan2(a_y, a_x)
    cp, sp = math.cos(phi), math.sin(phi)
    theta = math.atan2(a_x * cp + a_y * sp, a_z)
    system[S_POSE + 3] = phi
    system[S_POSE + 4] = theta
    system[S_POSE + 5] = math.atan2(o_z, -n_z)
    ct, inv_st = math.cos(theta), 1.0 / math.sin(theta)
    system[S_INV_SIN_THETA] = inv_st
    for i in range(nj):
        if joint_index[i, EE_SUPPORT] == 0:
            for a in range(6):
                joints[i, W_GRADIENT + a] = 0.0
            continue
        wx, wy, wz = joints[i, W_SUBSPACE + 3], joints[i, W_SUBSPACE + 4], joints[i, W_SUBSPACE + 5]
        vx = joints[i, W_SUBSPACE] + wy * pz - wz * py
        vy = joints[i, W_SUBSPACE + 1] + wz * px - wx * pz
        vz = joints[i, W_SUBSPACE + 2] + wx * py - wy * px
        joints[i, W_GRADIENT] = b00 * vx + b01 * vy + b02 * vz
        joints[i, W_GRADIENT + 1] = b10 * vx + b11 * vy + b12 * vz
        joints[i, W_GRADIENT + 2] = b20 * vx + b21 * vy + b22 * vz
        ox = b00 * wx + b01 * wy + b02 * wz
        oy = b10 * wx + b11 * wy + b12 * wz
        oz = b20 * wx + b21 * wy + b22 * wz
        psi_rate = (cp * ox + sp * oy) * inv_st
        joints[i, W_GRADIENT + 3] = oz - ct * psi_rate
        joints[i, W_GRADIENT + 4] = -sp * ox + cp * oy
        joints[i, W_GRADIENT + 5] = psi_rate
    for a in range(6):  # J = ∂x/∂ζ·S̄ (eq. 5)
        g0, g1, g2 = joints[0, W_GRADIENT + a], joints[1, W_GRADIENT + a], joints[2, W_GRADIENT + a]
        g3, g4 = joints[3, W_GRADIENT + a], joints[4, W_GRADIENT + a]
        joints[0, W_JACOBIAN + a] = (g0 * system[S_NULL] + g1 * system[S_NULL + 2] + g2 * system[S_NULL + 4]
                                     + g3 * system[S_NULL + 6] + g4 * system[S_NULL + 8])
        joints[1, W_JACOBIAN + a] = (g0 * system[S_NULL + 1] + g1 * system[S_NULL + 3]
                                     + g2 * system[S_NULL + 5] + g3 * system[S_NULL + 7]
                                     + g4 * system[S_NULL + 9])
        for col in range(2, nj - 3):
            joints[col, W_JACOBIAN + a] = joints[col + 3, W_GRADIENT + a]


@kernel
def _has_force(f_ext):
    for a in range(6):
        if f_ext[a] != 0.0:
            return True
    return False


@kernel
def _forward_dynamics(joint_index, joint_data, constants, joints, system, state, tau, f_ext, out, offset,
                      placed=False):
    """Eq. (7) for state = [ζ, q̇]: q̈ into out[offset:offset + nq]; ζ̇ = S̄q̇ left in W_ZETA_DOT. ``placed``:
    the workspace already holds the placements, inertias and end-effector Jacobian at this ζ (from
    :func:`kinematics_at`), which are then not recomputed."""
    nz = joint_index.shape[0]
    nq = nz - 3
    _zeta_rates(constants, joints, system, state, nz)
    if not placed:
        _placements(joint_index, joint_data, joints, state, True)
    _motion(joint_index, constants, joints, 1.0)
    _forces(joint_index, joint_data, joints)   # W_BIAS = M·dS̄/dt·q̇ + Vζ̇ + G
    _crba(joint_index, joint_data, joints)
    red = W_MASS + nz
    for i in range(nz):  # M[:, :5]·S(ξ)
        for col in range(2):
            total = 0.0
            for k in range(5):
                total += joints[i, W_MASS + k] * system[S_NULL + 2 * k + col]
            joints[i, W_MASS_NULL + col] = total
    for a in range(2):  # S̄ᵀMS̄ and τ − S̄ᵀ·bias
        for b in range(2):
            total = 0.0
            for k in range(5):
                total += system[S_NULL + 2 * k + a] * joints[k, W_MASS_NULL + b]
            joints[a, red + b] = total
        for b in range(2, nq):
            value = joints[b + 3, W_MASS_NULL + a]
            joints[a, red + b] = value
            joints[b, red + a] = value
        total = tau[a]
        for k in range(5):
            total -= system[S_NULL + 2 * k + a] * joints[k, W_BIAS]
        out[offset + a] = total
    for a in range(2, nq):
        for b in range(2, nq):
            joints[a, red + b] = joints[a + 3, W_MASS + b + 3]
        out[offset + a] = tau[a] - joints[a + 3, W_BIAS]
    if _has_force(f_ext):  # + Jᵀ F_ext
        if not placed:
            _end_effector(joint_index, constants, joints, system)
        for b in range(nq):
            total = 0.0
            for a in range(6):
                total += joints[b, W_JACOBIAN + a] * f_ext[a]
            out[offset + b] += total
    # Cholesky S̄ᵀMS̄ = L Lᵀ in place (lower triangle), then L Lᵀ q̈ = rhs
    for j in range(nq):
        total = joints[j, red + j]
        for k in range(j):
            total -= joints[j, red + k] * joints[j, red + k]
        diag = math.sqrt(total)
        joints[j, red + j] = diag
        inv = 1.0 / diag
        for i in range(j + 1, nq):
            total = joints[i, red + j]
            for k in range(j):
                total -= joints[i, red + k] * joints[j, red + k]
            joints[i, red + j] = total * inv
    for i in range(nq):
        total = out[offset + i]
        for k in range(i):
            total -= joints[i, red + k] * out[offset + k]
        out[offset + i] = total / joints[i, red + i]
    for i in range(nq - 1, -1, -1):
        total = out[offset + i]
        for k in range(i + 1, nq):
            total -= joints[k, red + i] * out[offset + k]
        out[offset + i] = total / joints[i, red + i]


@kernel
def _load_state(buffer, zeta, qdot):
    nz = zeta.shape[0]
    for i in range(nz):
        buffer[i] = zeta[i]
    for i in range(qdot.shape[0]):
        buffer[nz + i] = qdot[i]


# ---------------------------------------------------------------------------------------------- kernels
@kernel
def mass_matrix(params, work, zeta, out):
    """M(ζ) ((n+5)×(n+5)) of eq. (6) by CRBA into ``out``; symmetric positive definite (kg, kg·m, kg·m²)."""
    joint_index, joint_data, joints = params.joint_index, params.joint_data, work.joints
    _placements(joint_index, joint_data, joints, zeta, True)
    _crba(joint_index, joint_data, joints)
    nz = zeta.shape[0]
    for i in range(nz):
        for j in range(nz):
            out[i, j] = joints[i, W_MASS + j]


@kernel
def bias(params, work, zeta, zeta_dot, acceleration, out):
    """M(ζ)·a + V(ζ, ζ̇)ζ̇ + G(ζ) (n+5,) of eq. (6) by RNEA into ``out`` (N, N·m), as ``pin.rnea``."""
    joint_index, joint_data, joints = params.joint_index, params.joint_data, work.joints
    _placements(joint_index, joint_data, joints, zeta, True)
    for i in range(zeta.shape[0]):
        joints[i, W_ZETA_DOT] = zeta_dot[i]
        joints[i, W_ZETA_ACC] = acceleration[i]
    _motion(joint_index, params.constants, joints, 1.0)
    _forces(joint_index, joint_data, joints)
    for i in range(zeta.shape[0]):
        out[i] = joints[i, W_BIAS]


@kernel
def forward_dynamics(params, work, zeta, qdot, tau, f_ext, out):
    """q̈ (n+2,) of eq. (7) into ``out`` (rad/s²), as :meth:`SlopeModel.forward_dynamics`.

    S̄ᵀMS̄ q̈ = τ + JᵀF_ext − S̄ᵀ·RNEA(ζ, S̄q̇, dS̄/dt·q̇), solved by Cholesky. ``tau`` (n+2,) = [τ_L, τ_R,
    τ_1..τ_n] (N·m); ``f_ext`` (6,) conjugate to x (all zeros: no external force, J is not computed).
    """
    buffer = work.stages[5]
    _load_state(buffer, zeta, qdot)
    _forward_dynamics(params.joint_index, params.joint_data, params.constants, work.joints, work.system, buffer,
                      tau, f_ext, out, 0)


@kernel
def plant_rate(params, work, state, tau, f_ext, out):
    """d/dt [ζ, q̇] = [S̄q̇, q̈] (2n+7,) into ``out`` (not aliasing ``state``) for state = [ζ, q̇]: the RK4
    right-hand side."""
    joints = work.joints
    nz = joints.shape[0]
    _forward_dynamics(params.joint_index, params.joint_data, params.constants, joints, work.system, state, tau,
                      f_ext, out, nz)
    for i in range(nz):
        out[i] = joints[i, W_ZETA_DOT]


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
    _forward_dynamics(params.joint_index, params.joint_data, params.constants, joints, system, state, tau, f_ext,
                      rate, nz, placed)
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
        _forward_dynamics(joint_index, joint_data, constants, joints, system, y, tau, f_ext, stages[stage], nz,
                          placed and stage == 0)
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
    :func:`kinematics_at` since the last call that changed it: a compiled loop that has just computed
    the controller's pose and Jacobian there saves the placements of the first forward dynamics (the
    result is bit for bit the same)."""
    if method == METHOD_SEMI_IMPLICIT_EULER:
        semi_implicit_euler_step(params, work, state, tau, f_ext, dt, out, placed)
    else:
        rk4_step(params, work, state, tau, f_ext, dt, out, placed)


@kernel
def _kinematics(params, work, zeta, pose_out, jacobian_out, with_inertia):
    joint_index, constants, joints, system = params.joint_index, params.constants, work.joints, work.system
    _null_space(constants, system, zeta[2])
    _placements(joint_index, params.joint_data, joints, zeta, with_inertia)
    _end_effector(joint_index, constants, joints, system)
    for a in range(6):
        pose_out[a] = system[S_POSE + a]
        for b in range(jacobian_out.shape[1]):
            jacobian_out[a, b] = joints[b, W_JACOBIAN + a]


@kernel
def pose_and_jacobian(params, work, zeta, pose_out, jacobian_out):
    """x (6,) in B (m, rad; eqs. 1, 2) and J = ∂x/∂ζ·S̄ (6×(n+2), eq. 5) into the two outputs.

    The Euler rows of J are E(φ, θ)⁻¹·ᴮω-rows, singular at sin θ = 0.
    """
    _kinematics(params, work, zeta, pose_out, jacobian_out, False)


@kernel
def kinematics_at(params, work, zeta, pose_out, jacobian_out):
    """:func:`pose_and_jacobian`, leaving in ``work`` everything a following forward dynamics at the same ζ
    needs from the kinematics (placements with the body inertias, the end-effector Jacobian), for
    :func:`plant_step` with ``placed=True``."""
    _kinematics(params, work, zeta, pose_out, jacobian_out, True)


@kernel
def _end_effector_acceleration(joint_index, constants, joints, system, out):
    """ẍ (6,) of the end-effector for the joint rates in W_ZETA_DOT (ζ̇) and W_ZETA_ACC (ζ̈), without gravity:
    ẍ = (∂x/∂ζ)ζ̈ + (∂²x/∂ζ²)(ζ̇, ζ̇). Needs :func:`_placements` and :func:`_end_effector` at ζ.

    From the spatial velocity (v, ω) and acceleration (a, α) of the last body at O_S: position rows
    ᴮR_S(a + α × p + ω × (v + ω × p)), Euler rows E⁻¹(ᴮα − Ė·E⁻¹ᴮω) with Ė of
    kinematics.euler_zyz_rate_matrix_dot."""
    _motion(joint_index, constants, joints, 0.0)
    last = joints.shape[0] - 1
    c = constants
    b00, b01, b02 = c[C_ROTATION_BASE_SLOPE], c[C_ROTATION_BASE_SLOPE + 1], c[C_ROTATION_BASE_SLOPE + 2]
    b10, b11, b12 = c[C_ROTATION_BASE_SLOPE + 3], c[C_ROTATION_BASE_SLOPE + 4], c[C_ROTATION_BASE_SLOPE + 5]
    b20, b21, b22 = c[C_ROTATION_BASE_SLOPE + 6], c[C_ROTATION_BASE_SLOPE + 7], c[C_ROTATION_BASE_SLOPE + 8]
    px, py, pz = system[S_EE_TRANSLATION], system[S_EE_TRANSLATION + 1], system[S_EE_TRANSLATION + 2]
    vx, vy, vz = joints[last, W_VELOCITY], joints[last, W_VELOCITY + 1], joints[last, W_VELOCITY + 2]
    wx, wy, wz = joints[last, W_VELOCITY + 3], joints[last, W_VELOCITY + 4], joints[last, W_VELOCITY + 5]
    ax, ay, az = joints[last, W_ACCELERATION], joints[last, W_ACCELERATION + 1], joints[last, W_ACCELERATION + 2]
    bx, by, bz = (joints[last, W_ACCELERATION + 3], joints[last, W_ACCELERATION + 4],
                  joints[last, W_ACCELERATION + 5])
    ux = vx + wy * pz - wz * py  # velocity of the end-effector point
    uy = vy + wz * px - wx * pz
    uz = vz + wx * py - wy * px
    cx = ax + by * pz - bz * py + wy * uz - wz * uy
    cy = ay + bz * px - bx * pz + wz * ux - wx * uz
    cz = az + bx * py - by * px + wx * uy - wy * ux
    out[0] = b00 * cx + b01 * cy + b02 * cz
    out[1] = b10 * cx + b11 * cy + b12 * cz
    out[2] = b20 * cx + b21 * cy + b22 * cz
    ox, oy, oz = b00 * wx + b01 * wy + b02 * wz, b10 * wx + b11 * wy + b12 * wz, b20 * wx + b21 * wy + b22 * wz
    ex, ey, ez = b00 * bx + b01 * by + b02 * bz, b10 * bx + b11 * by + b12 * bz, b20 * bx + b21 * by + b22 * bz
    phi, theta = system[S_POSE + 3], system[S_POSE + 4]
    cp, sp, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    inv_st = system[S_INV_SIN_THETA]
    dpsi = (cp * ox + sp * oy) * inv_st
    dphi = oz - ct * dpsi
    dtheta = -sp * ox + cp * oy
    ex -= -cp * dphi * dtheta + (-sp * st * dphi + cp * ct * dtheta) * dpsi
    ey -= -sp * dphi * dtheta + (cp * st * dphi + sp * ct * dtheta) * dpsi
    ez -= -st * dtheta * dpsi
    psi_acc = (cp * ex + sp * ey) * inv_st
    out[3] = ez - ct * psi_acc
    out[4] = -sp * ex + cp * ey
    out[5] = psi_acc


@kernel
def jacobian_dot_times_qdot(params, work, zeta, qdot, out):
    """J̇q̇ (6,) into ``out``, so that ẍ = Jq̈ + J̇q̇ (m/s², rad/s²): the end-effector's acceleration at q̈ = 0
    (ζ̇ = S̄q̇, ζ̈ = dS̄/dt·q̇, no gravity)."""
    joint_index, constants, joints, system = params.joint_index, params.constants, work.joints, work.system
    buffer = work.stages[5]
    _load_state(buffer, zeta, qdot)
    nz = zeta.shape[0]
    _zeta_rates(constants, joints, system, buffer, nz)
    _placements(joint_index, params.joint_data, joints, zeta, False)
    _end_effector(joint_index, constants, joints, system)
    _end_effector_acceleration(joint_index, constants, joints, system, out)


@kernel
def _lu_factor(a, pivots):
    """In-place LU factorisation with partial pivoting, P·A = L·U (L unit lower, both stored in ``a``).
    Returns False if a pivot is exactly zero."""
    n = a.shape[0]
    for k in range(n):
        best, row = abs(a[k, k]), k
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best, row = abs(a[i, k]), i
        pivots[k] = row
        if best == 0.0:
            return False
        if row != k:
            for j in range(n):
                a[k, j], a[row, j] = a[row, j], a[k, j]
        inverse = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inverse
            factor = a[i, k]
            if factor != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= factor * a[k, j]
    return True


@kernel
def _lu_solve(a, pivots, b):
    """b ← A⁻¹b in place, with ``a``, ``pivots`` from :func:`_lu_factor`."""
    n = a.shape[0]
    for k in range(n):
        p = pivots[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        for j in range(i):
            b[i] -= a[i, j] * b[j]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= a[i, j] * b[j]
        b[i] /= a[i, i]


@kernel
def _lu_solve_transposed(a, pivots, b):
    """b ← A⁻ᵀb in place (Aᵀ = UᵀLᵀP), with ``a``, ``pivots`` from :func:`_lu_factor`."""
    n = a.shape[0]
    for i in range(n):
        for j in range(i):
            b[i] -= a[j, i] * b[j]
        b[i] /= a[i, i]
    for i in range(n - 1, -1, -1):
        for j in range(i + 1, n):
            b[i] -= a[j, i] * b[j]
    for k in range(n - 1, -1, -1):
        p = pivots[k]
        if p != k:
            b[k], b[p] = b[p], b[k]


@allocating
def task_space_force(params, work, zeta, qdot, jacobian, rows, x_dot_star, x_ddot_star, out):
    """τ̄ = M̄ẍ* + V̄ẋ* + Ḡ (m,) of eq. (9) into ``out``: the task force of a square J_c = J[rows] (m = n+2)
    at (ζ, q̇) for a task velocity ẋ* and acceleration ẍ* (computed torque's g of eq. 12 with ẋ_γ, ẍ_γ).

    Without forming M̄, V̄, Ḡ: with u = J_c⁻¹ẋ* and a = J_c⁻¹(ẍ* − J̇_c(q̇)u), eq. (9) is
    τ̄ = J_c⁻ᵀS̄ᵀ[M(S̄a + dS̄/dt·u) + V(ζ, ζ̇)S̄u + G]. The two products bilinear in (q̇, u) come from
    quadratic forms by polarisation, B(p, w) = ¼[B(p + w) − B(p − w)] for a symmetric bilinear B:

    * J̇_c(q̇)u = (∂²x/∂ζ²)(ζ̇, S̄u) + (∂x/∂ζ)(dS̄/dt·u) = ¼[ẍ(ζ̇ + S̄u, 2ζ̈ᵤ) − ẍ(ζ̇ − S̄u, −2ζ̈ᵤ)] with
      ζ̈ᵤ = dS̄/dt·u and ẍ(ζ̇, ζ̈) the end-effector acceleration (the Hessian of x is symmetric);
    * M ζ̈ + V(ζ, ζ̇)w + G = ¼[RNEA₂(ζ̇ + w, 2ζ̈) − RNEA₋₂(ζ̇ − w, −2ζ̈)] with w = S̄u, ζ̈ = S̄a + dS̄/dt·u
      and RNEA_s(v, a) = Ma + V(ζ, v)v + s·G: V is the Christoffel form (Ṁ − 2V skew-symmetric), the one
      ``pin.computeCoriolisMatrix`` returns and :meth:`SlopeModel.task_space` uses.

    Two end-effector accelerations, two RNEA passes and an m × m LU (with a few small scratch arrays).
    Returns False (``out`` untouched) if J_c is exactly singular.
    """
    joint_index, joint_data, constants = params.joint_index, params.joint_data, params.constants
    joints, system = work.joints, work.system
    nz = zeta.shape[0]
    nq = qdot.shape[0]
    m = rows.shape[0]
    lu = np.empty((m, m))
    pivots = np.empty(m, dtype=np.int64)
    for r in range(m):
        for j in range(nq):
            lu[r, j] = jacobian[rows[r], j]
    if not _lu_factor(lu, pivots):
        return False
    u = np.empty(m)
    for r in range(m):
        u[r] = x_dot_star[r]
    _lu_solve(lu, pivots, u)
    phi = zeta[2]
    _null_space(constants, system, phi)
    _placements(joint_index, joint_data, joints, zeta, True)
    _end_effector(joint_index, constants, joints, system)
    zeta_dot, w, zeta_acc = np.empty(nz), np.empty(nz), np.empty(nz)
    for k in range(5):
        zeta_dot[k] = system[S_NULL + 2 * k] * qdot[0] + system[S_NULL + 2 * k + 1] * qdot[1]
        w[k] = system[S_NULL + 2 * k] * u[0] + system[S_NULL + 2 * k + 1] * u[1]
    for i in range(5, nz):
        zeta_dot[i] = qdot[i - 3]
        w[i] = u[i - 3]
    radius, track = constants[C_WHEEL_RADIUS], constants[C_TRACK]
    heading_rate = radius / track * (qdot[1] - qdot[0])  # dS̄/dt·u: only the x_m, y_m rows depend on φ_m
    forward_u = 0.5 * radius * (u[0] + u[1])
    sdot_x, sdot_y = -math.sin(phi) * heading_rate * forward_u, math.cos(phi) * heading_rate * forward_u
    plus, minus = np.empty(6), np.empty(6)
    for sign in range(2):
        s = 1.0 if sign == 0 else -1.0
        for i in range(nz):
            joints[i, W_ZETA_DOT] = zeta_dot[i] + s * w[i]
            joints[i, W_ZETA_ACC] = 0.0
        joints[0, W_ZETA_ACC] = 2.0 * s * sdot_x
        joints[1, W_ZETA_ACC] = 2.0 * s * sdot_y
        _end_effector_acceleration(joint_index, constants, joints, system, plus if sign == 0 else minus)
    a = np.empty(m)
    for r in range(m):
        a[r] = x_ddot_star[r] - 0.25 * (plus[rows[r]] - minus[rows[r]])
    _lu_solve(lu, pivots, a)
    for k in range(5):
        zeta_acc[k] = system[S_NULL + 2 * k] * a[0] + system[S_NULL + 2 * k + 1] * a[1]
    zeta_acc[0] += sdot_x
    zeta_acc[1] += sdot_y
    for i in range(5, nz):
        zeta_acc[i] = a[i - 3]
    force = np.empty(nz)
    for sign in range(2):
        s = 1.0 if sign == 0 else -1.0
        for i in range(nz):
            joints[i, W_ZETA_DOT] = zeta_dot[i] + s * w[i]
            joints[i, W_ZETA_ACC] = 2.0 * s * zeta_acc[i]
        _motion(joint_index, constants, joints, 2.0 * s)
        _forces(joint_index, joint_data, joints)
        for i in range(nz):
            if sign == 0:
                force[i] = joints[i, W_BIAS]
            else:
                force[i] = 0.25 * (force[i] - joints[i, W_BIAS])
    reduced = np.empty(m)  # S̄ᵀ·force, then J_c⁻ᵀ of it
    reduced[0] = 0.0
    reduced[1] = 0.0
    for k in range(5):
        reduced[0] += system[S_NULL + 2 * k] * force[k]
        reduced[1] += system[S_NULL + 2 * k + 1] * force[k]
    for i in range(5, nz):
        reduced[i - 3] = force[i]
    _lu_solve_transposed(lu, pivots, reduced)
    for r in range(m):
        out[r] = reduced[r]
    return True
