"""Simulation: reference trajectories, disturbances, scenario files, the build step, the closed-loop simulators."""

from .build import RunSetup, build_run
from .disturbances import BandLimitedWhiteNoise, Disturbances, StepForce
from .reference import SampledReference
from .run import run_scenario
from .scenario import Scenario, builtin_scenarios, load_scenario, scenario_to_toml
from .python_loop import simulate
from .result import Result, RunStatus, SimulationMode, SimulationSettings
from .trajectory import TaskTrajectory, TrajectoryParameters, paper_trajectory_parameters

__all__ = ["BandLimitedWhiteNoise", "Disturbances", "Result", "RunSetup", "RunStatus", "SampledReference",
           "Scenario", "SimulationMode", "SimulationSettings", "StepForce", "TaskTrajectory",
           "TrajectoryParameters", "build_run", "builtin_scenarios", "load_scenario", "paper_trajectory_parameters",
           "run_scenario", "scenario_to_toml", "simulate"]
