"""Simulation: reference trajectories, disturbances, scenario files, the closed-loop simulator."""

from .disturbances import BandLimitedWhiteNoise, Disturbances, StepForce
from .run import RunSetup, build_run, run_scenario, step_halving_check
from .scenario import Scenario, builtin_scenarios, load_scenario, scenario_to_toml
from .simulator import Result, SimulationSettings, simulate
from .trajectory import SampledReference, TaskTrajectory, TrajectoryParameters, paper_trajectory_parameters

__all__ = ["BandLimitedWhiteNoise", "Disturbances", "Result", "RunSetup", "SampledReference", "Scenario",
           "SimulationSettings", "StepForce", "TaskTrajectory", "TrajectoryParameters", "build_run",
           "builtin_scenarios", "load_scenario", "paper_trajectory_parameters", "run_scenario", "scenario_to_toml",
           "simulate", "step_halving_check"]
