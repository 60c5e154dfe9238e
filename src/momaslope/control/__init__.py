"""Controllers: the task-space law written once (eqs. 11, 17), the neural-fuzzy system (eqs. 10, 14, 16, 19),
the ANFC and its baselines, and the design of the NFS's initial parameters."""

from ..reference import Reference
from .anfc import ANFC, DEFAULT_INPUTS, INPUT_BLOCKS
from .protocol import ControlOutput, Controller
from .baselines import ComputedTorque, SlidingMode, TaskSpacePID
from .nfs import NeuralFuzzySystem
from .null_space import NullSpaceController
from .task_space import TaskSpaceController

__all__ = ["ANFC", "ComputedTorque", "ControlOutput", "Controller", "DEFAULT_INPUTS", "INPUT_BLOCKS",
           "NeuralFuzzySystem", "NullSpaceController", "Reference", "SlidingMode", "TaskSpaceController", "TaskSpacePID"]
