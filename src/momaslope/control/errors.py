"""The task-space error system of eq. (11) of Liu & Li, shared by the ANFC and the baselines.

Pure functions on arrays. Pose vectors are x = [p_x, p_y, p_z, φ, θ, ψ] (m, rad) in frame B; the Euler-angle
components (rows 3..5) of a pose difference are wrapped to (−π, π] so that e is the shortest angular error.
Λ is diagonal and given by its diagonal (a scalar or one entry per row); products with Λ are elementwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.kinematics import wrap_angle

__all__ = ["EULER_ROWS", "TaskErrors", "pose_error", "sliding_variable", "reference_velocity",
           "reference_acceleration", "error_system"]

#: Rows of x that hold Z-Y-Z Euler angles (φ, θ, ψ), whose differences are wrapped.
EULER_ROWS = (3, 4, 5)


def pose_error(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """e = x − x_d (6,) of eq. (11), with the Euler-angle components wrapped to (−π, π].

    Parameters
    ----------
    x, x_d : (6,) actual and desired pose [p_x, p_y, p_z, φ, θ, ψ] (m, rad).

    Returns
    -------
    e : (6,) pose error (m, rad).
    """
    error = np.asarray(x, dtype=float) - np.asarray(x_d, dtype=float)
    error[3:6] = wrap_angle(error[3:6])
    return error


def sliding_variable(e: np.ndarray, e_dot: np.ndarray, lam) -> np.ndarray:
    """γ = ė + Λe of eq. (11): the tracking error measure (m/s, rad/s).

    Parameters
    ----------
    e, e_dot : (m,) task error and its rate; lam : diagonal of Λ, scalar or (m,) (1/s).
    """
    return np.asarray(e_dot, dtype=float) + lam * np.asarray(e, dtype=float)


def reference_velocity(x_d_dot: np.ndarray, e: np.ndarray, lam) -> np.ndarray:
    """ẋ_γ = ẋ_d − Λe of eq. (11) (m/s, rad/s), so that γ = ẋ − ẋ_γ."""
    return np.asarray(x_d_dot, dtype=float) - lam * np.asarray(e, dtype=float)


def reference_acceleration(x_d_ddot: np.ndarray, e_dot: np.ndarray, lam) -> np.ndarray:
    """ẍ_γ = ẍ_d − Λė, the derivative of ẋ_γ in eq. (11)–(12) (m/s², rad/s²), so that γ̇ = ẍ − ẍ_γ."""
    return np.asarray(x_d_ddot, dtype=float) - lam * np.asarray(e_dot, dtype=float)


@dataclass(frozen=True, eq=False)
class TaskErrors:
    """The error system (11) at one instant.

    Attributes
    ----------
    e, e_dot : (6,) full pose error x − x_d (Euler rows wrapped) and its rate ẋ − ẋ_d.
    gamma : (m,) γ = ė + Λe on the controlled rows.
    x_gamma_dot, x_gamma_ddot : (m,) ẋ_γ = ẋ_d − Λe and ẍ_γ = ẍ_d − Λė on the controlled rows.
    """

    e: np.ndarray
    e_dot: np.ndarray
    gamma: np.ndarray
    x_gamma_dot: np.ndarray
    x_gamma_ddot: np.ndarray


def error_system(x: np.ndarray, x_dot: np.ndarray, x_d: np.ndarray, x_d_dot: np.ndarray,
                 x_d_ddot: np.ndarray, lam, rows=slice(None)) -> TaskErrors:
    """Eq. (11) of Liu & Li: e, ė on all six rows, and γ, ẋ_γ, ẍ_γ on the controlled ``rows``.

    Parameters
    ----------
    x, x_dot : (6,) measured pose and pose rate (from forward and differential kinematics, Remark 2).
    x_d, x_d_dot, x_d_ddot : (6,) desired pose, velocity and acceleration.
    lam : diagonal of Λ for the controlled rows, scalar or (m,) (1/s).
    rows : index array (m,) or slice of the controlled task coordinates (default: all six).
    """
    e = pose_error(x, x_d)
    e_dot = np.asarray(x_dot, dtype=float) - np.asarray(x_d_dot, dtype=float)
    e_rows, e_dot_rows = e[rows], e_dot[rows]
    return TaskErrors(e=e, e_dot=e_dot,
                      gamma=sliding_variable(e_rows, e_dot_rows, lam),
                      x_gamma_dot=reference_velocity(np.asarray(x_d_dot, dtype=float)[rows], e_rows, lam),
                      x_gamma_ddot=reference_acceleration(np.asarray(x_d_ddot, dtype=float)[rows],
                                                          e_dot_rows, lam))
