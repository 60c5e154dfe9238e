"""MuJoCo as a second plant: MJCF from a robot description and the model check (the closed loop on MuJoCo
is the loop of every plant, :mod:`momaslope.sim.plants`)."""

from .check import dynamics_differences, model_check_model, mujoco_dynamics
from .mjcf import robot_mjcf

__all__ = ["robot_mjcf", "model_check_model", "mujoco_dynamics", "dynamics_differences"]
