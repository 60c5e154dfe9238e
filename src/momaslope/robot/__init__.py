"""Robot descriptions (platform + DH or URDF arm), TOML loading with validation, builtin robots."""

from .description import Arm, DHLink, Platform, RigidBody, RobotDescription, Wheels
from .loader import builtin_robots, load_robot, robot_from_dict
from .transform import combine_bodies, scaled_robot, with_payload
from .urdf import ChainJoint, UrdfArm, UrdfMesh, UrdfMeshWarning

__all__ = ["Arm", "DHLink", "Platform", "RigidBody", "RobotDescription", "Wheels", "ChainJoint", "UrdfArm",
           "UrdfMesh", "UrdfMeshWarning", "builtin_robots", "combine_bodies", "load_robot", "robot_from_dict",
           "scaled_robot", "with_payload"]
