"""The integrated model: kinematics (eqs. 1, 2, DH), constraints (eqs. 3-5), dynamics (eqs. 6-9)."""

from .slope_model import MAX_SLOPE_DEG, SlopeModel

__all__ = ["SlopeModel", "MAX_SLOPE_DEG"]
