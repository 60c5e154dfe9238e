"""Compiled reads and writes of the contact model's MuJoCo state: what the controller measures, F_ext into
``xfrc_applied``, and the velocity of the wheels' material points at their contacts.

The kernels take NumPy views onto MuJoCo's ``mjData`` (:class:`MujocoArrays`, made once by
:meth:`momaslope.mujoco.robot.MujocoRobot.compiled`) and the robot's fixed indices (:class:`MujocoIndex`), so
the same code serves :class:`~momaslope.mujoco.robot.MujocoRobot`'s Python methods and the compiled MuJoCo loop
(:mod:`momaslope.sim.mujoco_loop`): both steppers measure, push and read MuJoCo alike. They are
``momaslope._jit.kernel`` functions (no allocation, no array returned), importable without MuJoCo.

State-fresh and stale quantities: after ``mj_step`` MuJoCo's ``qpos``/``qvel`` are the new state while the
derived arrays (``xpos``, ``xmat``, ``cvel``, the contacts) still describe the state the step started from.
:func:`measure_into` therefore reads ``qpos``/``qvel`` only; :func:`external_wrench_into` runs between
``mj_step1`` and ``mj_step2``, where the kinematics are fresh; :func:`wheel_slip_into` combines derived
arrays only (all of one state).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from .._jit import kernel
from ..model.kinematics import wrap_angle

__all__ = ["MujocoArrays", "MujocoIndex", "measure_into", "external_wrench_into", "wheel_contact_points_into",
           "wheel_slip_into"]


class MujocoArrays(NamedTuple):
    """Views onto ``mjData`` (shapes as MuJoCo's: nq, nv, nu, (nbody, 6), (nbody, 9), ...)."""

    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    xfrc_applied: np.ndarray
    xmat: np.ndarray
    cvel: np.ndarray
    subtree_com: np.ndarray
    geom_xpos: np.ndarray
    site_xpos: np.ndarray
    site_xmat: np.ndarray
    xipos: np.ndarray


class MujocoIndex(NamedTuple):
    """The robot's fixed places in MuJoCo's arrays and two constants.

    free_qpos : where the free joint's (x, y, z, quaternion) start in qpos. qpos, qvel, actuators : (n+2,) int64
    addresses of the wheel and arm joints in τ order. platform, end_body, site : body and site ids (O_m's body,
    the last link, the end-effector site). wheel_geoms, wheel_bodies, wheel_roots : (2,) int64 [left, right]:
    the contact spheres, their bodies, those bodies' roots (cvel's reference point is the root's subtree COM).
    radius : r_f (m). rotation_slope_base : ˢR_B (3, 3), the transpose of eq. (1)'s ᴮR_S.
    """

    free_qpos: int
    qpos: np.ndarray
    qvel: np.ndarray
    actuators: np.ndarray
    platform: int
    end_body: int
    site: int
    wheel_geoms: np.ndarray
    wheel_bodies: np.ndarray
    wheel_roots: np.ndarray
    radius: float
    rotation_slope_base: np.ndarray


@kernel
def measure_into(arrays, index, yaw, zeta, qdot):
    """(ζ, q̇) as the controller measures them (Remark 2 of Liu & Li), from ``qpos``/``qvel`` (the state now):
    O_m's x, y from the free joint, the heading of its quaternion unwrapped continuously from ``yaw[0]`` (updated),
    the wheel and joint angles and rates."""
    qpos, a = arrays.qpos, index.free_qpos
    w, x, y, z = qpos[a + 3], qpos[a + 4], qpos[a + 5], qpos[a + 6]
    heading = math.atan2(2.0 * (w * z + x * y), w * w + x * x - y * y - z * z)  # the body x-axis about z_S
    yaw[0] += wrap_angle(heading - yaw[0])
    zeta[0], zeta[1], zeta[2] = qpos[a], qpos[a + 1], yaw[0]
    for i in range(index.qpos.shape[0]):
        zeta[3 + i] = qpos[index.qpos[i]]
        qdot[i] = arrays.qvel[index.qvel[i]]


@kernel
def external_wrench_into(arrays, index, f_ext):
    """``xfrc_applied`` of the last link for F_ext (6,) at the end-effector origin (with fresh kinematics).

    The first three components are a force along B's axes (N); the last three are the generalised forces
    conjugate to the Z-Y-Z Euler angles of the end-effector (as in SlopeModel), a physical moment m_B with
    E(φ, θ)ᵀm_B = F_ext[3:] (E of eq. 5's Euler-rate map, singular at sin θ = 0). MuJoCo applies the wrench at
    the body's COM, so the moment gains lever × force."""
    wrench = arrays.xfrc_applied[index.end_body]
    if f_ext[0] == 0.0 and f_ext[1] == 0.0 and f_ext[2] == 0.0 and f_ext[3] == 0.0 and f_ext[4] == 0.0 \
            and f_ext[5] == 0.0:
        for i in range(6):
            wrench[i] = 0.0
        return
    r_sb = index.rotation_slope_base
    m0 = m1 = m2 = 0.0
    if f_ext[3] != 0.0 or f_ext[4] != 0.0 or f_ext[5] != 0.0:
        site = arrays.site_xmat[index.site]  # ˢR_site, row-major
        # ᴮR_site = ᴮR_S·ˢR_site, with ᴮR_S = (ˢR_B)ᵀ; only its third column and third row are needed (eq. 2)
        a0 = r_sb[0, 0] * site[2] + r_sb[1, 0] * site[5] + r_sb[2, 0] * site[8]
        a1 = r_sb[0, 1] * site[2] + r_sb[1, 1] * site[5] + r_sb[2, 1] * site[8]
        a2 = r_sb[0, 2] * site[2] + r_sb[1, 2] * site[5] + r_sb[2, 2] * site[8]
        phi = math.atan2(a1, a0)
        cp, sp = math.cos(phi), math.sin(phi)
        theta = math.atan2(a0 * cp + a1 * sp, a2)
        ct, st = math.cos(theta), math.sin(theta)
        # Eᵀm = f: m_z = f_φ; −sφ m_x + cφ m_y = f_θ; sθ(cφ m_x + sφ m_y) + cθ m_z = f_ψ
        along = (f_ext[5] - ct * f_ext[3]) / st
        b0, b1, b2 = cp * along - sp * f_ext[4], sp * along + cp * f_ext[4], f_ext[3]
        m0 = r_sb[0, 0] * b0 + r_sb[0, 1] * b1 + r_sb[0, 2] * b2
        m1 = r_sb[1, 0] * b0 + r_sb[1, 1] * b1 + r_sb[1, 2] * b2
        m2 = r_sb[2, 0] * b0 + r_sb[2, 1] * b1 + r_sb[2, 2] * b2
    f0 = r_sb[0, 0] * f_ext[0] + r_sb[0, 1] * f_ext[1] + r_sb[0, 2] * f_ext[2]
    f1 = r_sb[1, 0] * f_ext[0] + r_sb[1, 1] * f_ext[1] + r_sb[1, 2] * f_ext[2]
    f2 = r_sb[2, 0] * f_ext[0] + r_sb[2, 1] * f_ext[1] + r_sb[2, 2] * f_ext[2]
    point, com = arrays.site_xpos[index.site], arrays.xipos[index.end_body]
    l0, l1, l2 = point[0] - com[0], point[1] - com[1], point[2] - com[2]
    wrench[0], wrench[1], wrench[2] = f0, f1, f2
    wrench[3] = m0 + (l1 * f2 - l2 * f1)
    wrench[4] = m1 + (l2 * f0 - l0 * f2)
    wrench[5] = m2 + (l0 * f1 - l1 * f0)


@kernel
def wheel_contact_points_into(arrays, index, points):
    """(2, 3) where MuJoCo puts each wheel's contact with the plane z_S = 0: a sphere of radius r at centre c
    penetrating by δ = r − c_z touches at c − (r − δ/2)·z (halfway into the penetration, as MuJoCo's
    sphere–plane collision places ``contact.pos``); a wheel off the plane at its lowest point c − r·z."""
    for wheel in range(2):
        centre = arrays.geom_xpos[index.wheel_geoms[wheel]]
        gap = centre[2] - index.radius  # MuJoCo's contact.dist (negative: penetration)
        points[wheel, 0], points[wheel, 1] = centre[0], centre[1]
        points[wheel, 2] = centre[2] - index.radius - (0.5 * gap if gap < 0.0 else 0.0)


@kernel
def wheel_slip_into(arrays, index, points, longitudinal, lateral):
    """The velocity (m/s) of each wheel's material point at ``points`` (2, 3), along the platform's heading and
    across it in the slope plane: v = v_c + ω × (p − c) from the wheel body's ``cvel`` ([ω, v] at its root's
    subtree COM c). Zero at the contact point of a wheel that rolls without slipping."""
    rotation = arrays.xmat[index.platform]  # row-major: the heading is its first column, in the plane
    hx, hy = rotation[0], rotation[3]
    norm = max(math.hypot(hx, hy), 1e-12)
    hx, hy = hx / norm, hy / norm
    for wheel in range(2):
        velocity = arrays.cvel[index.wheel_bodies[wheel]]
        origin = arrays.subtree_com[index.wheel_roots[wheel]]
        d0, d1, d2 = points[wheel, 0] - origin[0], points[wheel, 1] - origin[1], points[wheel, 2] - origin[2]
        vx = velocity[3] + velocity[1] * d2 - velocity[2] * d1
        vy = velocity[4] + velocity[2] * d0 - velocity[0] * d2
        longitudinal[wheel] = vx * hx + vy * hy
        lateral[wheel] = -vx * hy + vy * hx
