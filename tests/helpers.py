"""Helpers shared by the tests: arms of other sizes, random configurations."""

from __future__ import annotations

import dataclasses

import numpy as np

from momaslope import SlopeModel, load_robot
from momaslope.robot import Arm

SLOPES_DEG = [0.0, 15.0, 30.0, 45.0]


def robot_with_arm(n_joints: int):
    """The builtin platform with an n-joint arm made by cycling the builtin's four DH rows."""
    robot = load_robot("pioneer3dx-powercube4")
    links = tuple(robot.arm.links[i % 4] for i in range(n_joints))
    return dataclasses.replace(robot, name=f"test-{n_joints}dof", arm=Arm(links=links))


def random_configuration(rng: np.random.Generator, model: SlopeModel) -> np.ndarray:
    """A random ζ with the arm away from its folded singularities."""
    zeta = rng.uniform(-1.0, 1.0, model.n_zeta)
    zeta[:2] *= 2.0
    zeta[5:] = rng.uniform(-1.2, 1.2, model.n_joints)
    return zeta


#: Overrides that shrink the paper scenario to a run of a few seconds of wall time for tests.
REDUCED = ["duration_s=0.02", "controller.anfc.n_rules=20", "integration.log_period_s=0.001",
           "disturbances.force.start_s=0.01"]
