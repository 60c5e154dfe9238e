"""MuJoCo as a second plant: MJCF from a robot description and the model check (the closed loop on MuJoCo
is the loop of every plant, :mod:`momaslope.sim.plants`)."""

from momaslope._lazy import lazy_exports

#: Every public name and the module that defines it (imported on first use).
_EXPORTS = {
    "robot_mjcf": ".mjcf",
    "model_check_model": ".check",
    "mujoco_dynamics": ".check",
    "dynamics_differences": ".check",
}
__all__ = list(_EXPORTS)
__getattr__, __dir__ = lazy_exports(__name__, _EXPORTS)
