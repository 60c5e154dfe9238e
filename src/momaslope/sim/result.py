"""What a run is told (:class:`~momaslope.sim.result.SimulationSettings`) and what it produced (:class:`Result`, :class:`RunStatus`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..errors import SimulationDiverged
from .log_layout import LogLayout

__all__ = ["SimulationSettings", "SimulationMode", "IntegrationMethod", "RunStatus", "Result"]


class SimulationMode(StrEnum):
    """How the controller runs: ``sampled`` (digital, zero-order hold) or ``continuous`` (inside the ODE)."""

    SAMPLED = "sampled"
    CONTINUOUS = "continuous"


class IntegrationMethod(StrEnum):
    """How the plant is integrated over a step h: classical ``rk4`` (four forward dynamics per step, error
    O(h⁴)) or ``semi-implicit-euler`` (one: q̇ₖ₊₁ = q̇ₖ + h·q̈(ζₖ, q̇ₖ), ζₖ₊₁ = ζₖ + h·S̄(ζₖ)·q̇ₖ₊₁; error O(h),
    energy bounded rather than drifting)."""

    RK4 = "rk4"
    SEMI_IMPLICIT_EULER = "semi-implicit-euler"


class RunStatus(StrEnum):
    """How a run ended: ``completed``; ``diverged`` (a numerical failure stopped it); ``stopped`` (a contact
    violation with ``[ground] on_violation = "stop"``); ``interrupted`` (SIGINT/SIGTERM stopped it; the log
    up to there is kept)."""

    COMPLETED = "completed"
    DIVERGED = "diverged"
    STOPPED = "stopped"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True)
class SimulationSettings:
    """How to integrate: duration (s), control period T_c (s), RK4 steps per period, mode, logging, limits."""

    duration_s: float
    control_period_s: float
    substeps: int = 1
    mode: SimulationMode = SimulationMode.SAMPLED
    log_period_s: float = 0.005
    max_position_error_m: float = 1.0
    max_orientation_error_deg: float = 120.0
    max_jacobian_condition: float = 1e6
    method: IntegrationMethod = IntegrationMethod.RK4


@dataclass
class Result:
    """What a run produced: logged columns (time in ``"t"``, named by :class:`~momaslope.sim.log_layout.LogLayout`),
    status, failure, timing. The simulator neither prints nor plots; the CLI writes and plots a Result."""

    columns: dict[str, np.ndarray]
    status: RunStatus
    failure: SimulationDiverged | None
    wall_time_s: float
    simulated_s: float
    settings: SimulationSettings
    metadata: dict = field(default_factory=dict)
    #: Seconds spent compiling (or loading from the cache) the Numba kernels before the timed simulation.
    compile_time_s: float = 0.0
    #: The layout of ``columns`` (inferred from their names when not given).
    layout: LogLayout | None = None

    def __post_init__(self):
        if self.layout is None:
            self.layout = LogLayout.from_columns(list(self.columns), strict=False)

    @property
    def time(self) -> np.ndarray:
        return self.columns["t"]

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.simulated_s / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def get(self, block: str) -> np.ndarray:
        """Block ``block`` of the log (a name of :data:`~momaslope.sim.log_layout.BLOCKS`) as an (N, k) array."""
        return self.layout.take(self.columns, block)

    def signal(self, key: str) -> np.ndarray:
        """The controller signal ``key`` (e.g. ``"g_hat"``) as an (N, size) array."""
        return self.layout.take_signal(self.columns, key)
