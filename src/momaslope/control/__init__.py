"""Controllers: the neural-fuzzy system (eqs. 10, 14, 16), the ANFC (eqs. 11, 17, 19) and its baselines."""

from .anfc import ANFC, DEFAULT_INPUTS, INPUT_BLOCKS
from .base import ControlOutput, Controller, Reference
from .baselines import ComputedTorque, SlidingMode, TaskSpacePID, scaled_robot
from .nfs import NeuralFuzzySystem

__all__ = ["ANFC", "ComputedTorque", "ControlOutput", "Controller", "DEFAULT_INPUTS", "INPUT_BLOCKS",
           "NeuralFuzzySystem", "Reference", "SlidingMode", "TaskSpacePID", "scaled_robot"]
