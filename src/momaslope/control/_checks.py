"""Argument checks shared by the controllers and the neural-fuzzy system (validation at the boundary).

Each returns the validated value or raises ValueError naming the argument and what is allowed.
"""

from __future__ import annotations

import math
from numbers import Integral, Real

import numpy as np

from ..reference import TASK_COORDINATES

__all__ = ["real_number", "nonnegative", "diagonal_gain", "control_period", "task_rows", "require_kinematics",
           "TASK_COORDINATES"]



def real_number(value, name: str) -> float:
    """``value`` as a finite float, or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def nonnegative(value, name: str) -> float:
    """``value`` as a finite float ≥ 0."""
    value = real_number(value, name)
    if value < 0.0:
        raise ValueError(f"{name} must be >= 0, got {value!r}")
    return value


def diagonal_gain(value, name: str, size: int, *, positive: bool) -> np.ndarray:
    """A diagonal gain given as a scalar or one entry per controlled row → (size,) float array."""
    bound = "> 0" if positive else ">= 0"
    if np.ndim(value) == 0:
        values = np.full(size, real_number(value, name))
    else:
        try:
            values = np.array(value, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be a scalar or a sequence of {size} real numbers, "
                             f"got {value!r}") from None
        if values.shape != (size,):
            raise ValueError(f"{name} must be a scalar or have shape ({size},) (one entry per controlled "
                             f"task coordinate), got shape {values.shape}")
        if not np.all(np.isfinite(values)):
            raise ValueError(f"{name} must be finite, got {value!r}")
    bad = values <= 0.0 if positive else values < 0.0
    if np.any(bad):
        raise ValueError(f"{name} must be {bound} (diagonal entries), got {values.tolist()}")
    return values


def control_period(dt) -> float:
    """A control period ``dt`` > 0 (s)."""
    dt = real_number(dt, "dt")
    if dt <= 0.0:
        raise ValueError(f"dt must be > 0, got {dt!r}")
    return dt


def task_rows(task_indices, n_q: int) -> np.ndarray:
    """Validate ``task_indices``: the controlled rows of x → int64 (m,).

    An arm with n + 2 ≤ 6 inputs controls n + 2 distinct rows of x in 0..5 (J square); a redundant one
    (n + 2 > 6) controls all six (J is 6 × (n+2); the remaining n − 4 freedoms are the self-motion,
    :mod:`~momaslope.control.null_space`). ``None`` means all six rows (n + 2 ≥ 6).
    """
    n_joints = n_q - 2
    size = min(n_q, 6)
    if task_indices is None:
        if n_q < 6:
            raise ValueError(
                f"task_indices is required for an arm with n = {n_joints} joints: the controlled task "
                f"coordinates must number n + 2 = {n_q} so that J is square; choose {n_q} of the rows "
                f"0..5 = {', '.join(TASK_COORDINATES)}")
        return np.arange(6, dtype=np.int64)
    if isinstance(task_indices, (str, bytes)) or np.ndim(task_indices) != 1:
        raise ValueError(f"task_indices must be a sequence of {size} integers in 0..5, got {task_indices!r}")
    items = list(task_indices)
    if not all(isinstance(i, (Integral, np.integer)) and not isinstance(i, bool) for i in items):
        raise ValueError(f"task_indices must be integers in 0..5, got {task_indices!r}")
    rows = np.array(items, dtype=np.int64)
    if rows.size != size:
        if n_q <= 6:
            raise ValueError(f"task_indices must have n + 2 = {n_q} entries for an arm with n = {n_joints} "
                             f"joints (so that J is square), got {rows.size}")
        raise ValueError(f"task_indices must have 6 entries for an arm with n = {n_joints} joints (all six "
                         f"task coordinates: the arm is redundant, n + 2 > 6), got {rows.size}")
    if np.any((rows < 0) | (rows > 5)):
        raise ValueError(f"task_indices must lie in 0..5 ({', '.join(TASK_COORDINATES)}), got {items}")
    if np.unique(rows).size != rows.size:
        raise ValueError(f"task_indices must be distinct, got {items}")
    return rows


def require_kinematics(model, extra=()) -> None:
    """TypeError unless ``model`` provides the kinematics a task-space controller reads (Remark 2)."""
    missing = [name for name in ("pose", "jacobian", "n_q", "n_zeta", *extra) if not hasattr(model, name)]
    if missing:
        raise TypeError(f"model must provide the kinematics {', '.join(missing)} "
                        f"(e.g. a momaslope.SlopeModel), got {type(model).__name__}")
