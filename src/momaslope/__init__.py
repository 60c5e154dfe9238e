"""momaslope: dynamics and adaptive neural-fuzzy control of nonholonomic mobile manipulators on a slope.

Implements Liu & Li, *Dynamic Modeling and Adaptive Neural-Fuzzy Control for Nonholonomic Mobile
Manipulators Moving on a Slope*; equation numbers in docstrings are the paper's.
"""

from .control import ANFC, ComputedTorque, NeuralFuzzySystem, SlidingMode, TaskSpacePID
from .errors import ModelError, RobotFileError, ScenarioError, SimulationDiverged
from .model import SlopeModel
from .robot import RobotDescription, builtin_robots, load_robot
from .sim import builtin_scenarios, load_scenario, run_scenario

__all__ = ["SlopeModel", "load_robot", "builtin_robots", "RobotDescription", "ANFC", "NeuralFuzzySystem",
           "TaskSpacePID", "ComputedTorque", "SlidingMode", "load_scenario", "builtin_scenarios", "run_scenario",
           "ModelError", "RobotFileError", "ScenarioError", "SimulationDiverged"]
__version__ = "0.1.0"
