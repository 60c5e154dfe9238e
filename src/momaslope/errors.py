"""Exceptions of momaslope, built on the built-ins so callers can catch either."""

__all__ = ["RobotFileError", "ModelError", "ScenarioError", "SimulationDiverged"]


class RobotFileError(ValueError):
    """A robot description file is missing, malformed, or physically invalid."""


class ModelError(ValueError):
    """A model was asked for something outside its domain (slope range, non-square Jacobian, ...)."""


class ScenarioError(ValueError):
    """A scenario file or override is malformed or out of range."""


class SimulationDiverged(RuntimeError):
    """A run stopped on a numerical failure; carries the time and the cause."""

    def __init__(self, time_s: float, cause: str):
        super().__init__(f"simulation stopped at t = {time_s:.6g} s: {cause}")
        self.time_s = time_s
        self.cause = cause
