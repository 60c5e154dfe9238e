"""New robot descriptions from old ones: a payload rigidly attached to the end-effector."""

from __future__ import annotations

import dataclasses

import numpy as np

from .description import RigidBody, RobotDescription

__all__ = ["combine_bodies", "with_payload"]


def combine_bodies(first: RigidBody, second: RigidBody) -> RigidBody:
    """One rigid body equivalent to two rigidly joined ones given in the same frame (parallel-axis theorem).

    m = m₁ + m₂, c = (m₁c₁ + m₂c₂)/m, I = Σ I_k + m_k(|d_k|²·1 − d_k d_kᵀ) with d_k = c_k − c.
    """
    mass = first.mass + second.mass
    com = (first.mass * np.asarray(first.com) + second.mass * np.asarray(second.com)) / mass
    inertia = np.zeros((3, 3))
    for body in (first, second):
        offset = np.asarray(body.com, dtype=float) - com
        inertia += np.asarray(body.inertia, dtype=float) + body.mass * (offset @ offset * np.eye(3)
                                                                        - np.outer(offset, offset))
    return RigidBody(mass=mass, com=com, inertia=inertia)


def with_payload(robot: RobotDescription, mass_kg: float, com_m=(0.0, 0.0, 0.0)) -> RobotDescription:
    """``robot`` carrying a point mass of ``mass_kg`` at ``com_m`` (m) in the end-effector frame (DH frame n).

    The payload is merged into the last link's body; the kinematics are unchanged.
    """
    if not mass_kg > 0:
        raise ValueError(f"payload mass must be > 0 kg, got {mass_kg!r}")
    last = robot.arm.links[-1]
    payload = RigidBody(mass=float(mass_kg), com=np.asarray(com_m, dtype=float), inertia=np.zeros((3, 3)))
    links = robot.arm.links[:-1] + (dataclasses.replace(last, body=combine_bodies(last.body, payload)),)
    return dataclasses.replace(robot, name=f"{robot.name} + {mass_kg:g} kg payload",
                               arm=dataclasses.replace(robot.arm, links=links))
