"""The desired task-space motion at one instant: the data type the trajectories produce and the controllers read.

It sits at the top of the package, below nothing, so that ``control`` (which reads it) and ``sim`` (whose
trajectories produce it) both import it without one importing the other.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Reference", "TASK_COORDINATES"]

#: The six task coordinates x = [p_x, p_y, p_z, φ, θ, ψ] of eq. (2), as messages name them (rows 0..5).
TASK_COORDINATES = ("p_x", "p_y", "p_z", "phi", "theta", "psi")


@dataclass(frozen=True, eq=False)
class Reference:
    """Desired task-space motion at one instant: x_d, ẋ_d, ẍ_d (6,) each, in frame B (m, rad; per s, s²)."""

    pose: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
