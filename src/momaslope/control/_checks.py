"""Argument checks shared by the controllers and the neural-fuzzy system (validation at the boundary)."""

from __future__ import annotations

import math
from numbers import Real

import numpy as np

__all__ = ["real_number"]


def real_number(value, name: str) -> float:
    """``value`` as a finite float, or ValueError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value
