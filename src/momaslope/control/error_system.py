"""The task-space error system of eq. (11) of Liu & Li for Python callers (the kernels are in :mod:`.law`).

Pose vectors are x = [p_x, p_y, p_z, φ, θ, ψ] (m, rad) in frame B; the Euler-angle components (rows 3..5) of
a pose difference are wrapped to (−π, π] so that e is the shortest angular error. Λ is diagonal and given by
its diagonal (a scalar or one entry per controlled row).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .law import ERRORS_E, ERRORS_E_DOT, TASK_GAMMA, TASK_X_GAMMA_DDOT, TASK_X_GAMMA_DOT, pose_error_into
from .law import error_system as _error_system_kernel

__all__ = ["EULER_ROWS", "TaskErrors", "pose_error", "error_system", "stack_reference"]

#: Rows of x that hold Z-Y-Z Euler angles (φ, θ, ψ), whose differences are wrapped.
EULER_ROWS = (3, 4, 5)


def _vector6(value) -> np.ndarray:
    return np.ascontiguousarray(value, dtype=float).reshape(6)


def pose_error(x: np.ndarray, x_d: np.ndarray) -> np.ndarray:
    """e = x − x_d (6,) of eq. (11), with the Euler-angle components wrapped to (−π, π].

    Parameters
    ----------
    x, x_d : (6,) actual and desired pose [p_x, p_y, p_z, φ, θ, ψ] (m, rad).

    Returns
    -------
    e : (6,) pose error (m, rad).
    """
    out = np.empty(6)
    pose_error_into(_vector6(x), _vector6(x_d), out)
    return out


def stack_reference(reference) -> np.ndarray:
    """x_d, ẋ_d, ẍ_d of a :class:`~momaslope.reference.Reference` as the (3, 6) array the kernels take."""
    return np.ascontiguousarray(np.stack([reference.pose, reference.velocity, reference.acceleration]),
                                dtype=float)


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

    @classmethod
    def from_arrays(cls, errors: np.ndarray, task: np.ndarray) -> "TaskErrors":
        """From the ``errors`` (2, 6) and ``task`` (3, m) arrays of :func:`momaslope.control.law.error_system`."""
        return cls(e=errors[ERRORS_E], e_dot=errors[ERRORS_E_DOT], gamma=task[TASK_GAMMA],
                   x_gamma_dot=task[TASK_X_GAMMA_DOT], x_gamma_ddot=task[TASK_X_GAMMA_DDOT])


def error_system(x: np.ndarray, x_dot: np.ndarray, x_d: np.ndarray, x_d_dot: np.ndarray,
                 x_d_ddot: np.ndarray, lam, rows=None) -> TaskErrors:
    """Eq. (11) of Liu & Li: e, ė on all six rows, and γ, ẋ_γ, ẍ_γ on the controlled ``rows``.

    Parameters
    ----------
    x, x_dot : (6,) measured pose and pose rate (from forward and differential kinematics, Remark 2).
    x_d, x_d_dot, x_d_ddot : (6,) desired pose, velocity and acceleration.
    lam : diagonal of Λ for the controlled rows, scalar or (m,) (1/s).
    rows : (m,) indices of the controlled task coordinates (default: all six).
    """
    rows = np.arange(6) if rows is None else np.ascontiguousarray(rows, dtype=np.int64)
    lam = np.ascontiguousarray(np.broadcast_to(np.asarray(lam, dtype=float), rows.shape))
    reference = np.ascontiguousarray(np.stack([_vector6(x_d), _vector6(x_d_dot), _vector6(x_d_ddot)]))
    errors, task = np.empty((2, 6)), np.empty((3, rows.size))
    _error_system_kernel(_vector6(x), _vector6(x_dot), reference, lam, rows.astype(np.int64), errors, task)
    return TaskErrors.from_arrays(errors, task)
