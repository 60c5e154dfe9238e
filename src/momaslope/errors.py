"""Exceptions of momaslope, built on the built-ins so callers can catch either."""

__all__ = ["RobotFileError", "ModelError", "ScenarioError", "RetimeError", "InfeasibleMotion", "SimulationDiverged",
           "SimulationInterrupted", "RunInterrupted"]


class RobotFileError(ValueError):
    """A robot description file is missing, malformed, or physically invalid."""


class ModelError(ValueError):
    """A model was asked for something outside its domain (slope range, non-square Jacobian, ...)."""


class ScenarioError(ValueError):
    """A scenario file or override is malformed or out of range."""


class RetimeError(ValueError):
    """An option of a retiming is out of its range (the message names it and what is allowed)."""


class InfeasibleMotion(RuntimeError):
    """No timing of a motion keeps it within the limits: carries the binding limit and where on the path.

    ``constraint`` names the limit (e.g. ``"friction (left wheel)"``), ``s_start``/``s_end`` the stretch of path
    time (s of the motion as written) where it cannot be met.
    """

    def __init__(self, message: str, *, constraint: str, s_start: float, s_end: float):
        super().__init__(message)
        self.constraint = constraint
        self.s_start = s_start
        self.s_end = s_end


class SimulationDiverged(RuntimeError):
    """A run stopped on a numerical failure; carries the time and the cause."""

    def __init__(self, time_s: float, cause: str):
        super().__init__(f"simulation stopped at t = {time_s:.6g} s: {cause}")
        self.time_s = time_s
        self.cause = cause


class SimulationInterrupted(SimulationDiverged):
    """A run stopped by a signal (SIGINT, SIGTERM), not by a numerical failure; ``Result.status`` is
    ``interrupted``. A subclass so that code reading ``Result.failure.time_s``/``.cause`` needs no change."""

    def __init__(self, time_s: float, signum: int):
        self.signum = int(signum)
        self.signal_name = signal_name(self.signum)
        super().__init__(time_s, f"interrupted by {self.signal_name}")


def signal_name(signum: int) -> str:
    """``"SIGINT"`` for 2, ``"SIGTERM"`` for 15, else the number."""
    import signal
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


class RunInterrupted(KeyboardInterrupt):
    """Raised by the command line's signal handlers (SIGINT, SIGTERM): a KeyboardInterrupt carrying the
    signal number, which the loops turn into an ``interrupted`` Result."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = int(signum)
