"""The controller protocol: what every loop calls (:class:`~momaslope.control.protocol.Controller`), and what the
compiled loops call as well (:class:`~momaslope.control.protocol.CompiledController`). A controller of your own follows :class:`Controller`; nothing else is probed.

A controller is a small explicit object with an internal state vector (∫γ, adaptive parameters, ...). It is
evaluated *without* side effects by :meth:`Controller.evaluate`, which returns the torque, the time derivative
of its state and its named signals; the loop then either advances the state by one explicit Euler step per
control period (sampled, zero-order hold: :meth:`Controller.compute`) or integrates the state together with the
plant (continuous mode, as a Simulink model would).

Bring your own::

    class Hold:                                   # holds the gravity torque of the start pose, say
        name = "hold"
        def __init__(self, tau): self.tau = tau
        def reset(self): pass
        def get_state(self): return np.zeros(0)
        def set_state(self, state): pass
        def evaluate(self, t, zeta, qdot, reference, f_ext=None):
            return ControlOutput(tau=self.tau, state_rate=np.zeros(0), signals={})
        def compute(self, t, zeta, qdot, reference, dt, f_ext=None):
            return self.evaluate(t, zeta, qdot, reference, f_ext)

    momaslope.run_scenario(scenario, controller=Hold(tau0))

It runs on the Python loop of either plant; the compiled loops need a :class:`CompiledController` (the law as
arrays for the one law kernel :func:`~momaslope.control.law.control_step`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from ..reference import Reference

__all__ = ["ControlOutput", "Controller", "CompiledController", "CompiledSignals", "advance"]


@dataclass(frozen=True, eq=False)
class ControlOutput:
    """What a controller computes at one instant.

    Attributes
    ----------
    tau : (n+2,) actuator torques τ = [τ_L, τ_R, τ_1..τ_n] (N·m).
    state_rate : d/dt of the controller's flat state vector (same shape as ``get_state()``).
    signals : named internal signals (1-D arrays or floats) for logging, e.g. ``"gamma"``, ``"g_hat"``; each
        becomes the log columns ``ctrl_<key>`` (one number) or ``ctrl_<key>_<i>``. Return the same keys at
        every call.
    """

    tau: np.ndarray
    state_rate: np.ndarray
    signals: dict = field(default_factory=dict)


@runtime_checkable
class Controller(Protocol):
    """What every loop calls: the protocol every controller (ANFC, the baselines, your own) follows."""

    #: A short name for messages and metadata.
    name: str

    def reset(self) -> None:
        """Return to the initial state (integral zeroed, adaptive parameters re-initialised)."""

    def get_state(self) -> np.ndarray:
        """The flat internal state vector (a copy)."""

    def set_state(self, state: np.ndarray) -> None:
        """Overwrite the internal state from a flat vector."""

    def evaluate(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference,
                 f_ext: np.ndarray | None = None) -> ControlOutput:
        """Torque, state derivative and signals at time ``t`` (s) from the measured ζ (n+5,), q̇ (n+2,); no side
        effects. ``f_ext`` is the measured external force, passed only if ``controller.measured_force`` is set."""

    def compute(self, t: float, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, dt: float,
                f_ext: np.ndarray | None = None) -> ControlOutput:
        """Sampled use: :meth:`evaluate`, then advance the state by one explicit Euler step of ``dt`` s."""


class CompiledSignals(NamedTuple):
    """Which of a compiled controller's signals the compiled loops record at the log times (signal keys, None
    for none): the torque applied, ∫γ before the step, the compensation c of eq. (17), and the NFS's
    smoothness signals (1/Σφ² of the last evaluation, ``|Δĝ|`` of the last update). The rest of its signals are
    rebuilt from these by :meth:`CompiledController.signals_at`."""

    torque: str
    integral: str | None = None
    compensation: str | None = None
    effective_rules: str | None = None
    update_step: str | None = None


@runtime_checkable
class CompiledController(Controller, Protocol):
    """A controller whose law can run inside the compiled loops (:mod:`momaslope.sim.compiled_loop`, and on
    MuJoCo :mod:`momaslope.sim.mujoco_loop`): its law as plain arrays for
    :func:`~momaslope.control.law.control_step`, and the state the loops carry in its place.

    :meth:`compiled_law` may return None (then the controller runs on the Python loop only, and
    :attr:`python_only_reason` says why, for ``Result.metadata["engine_reason"]``).
    """

    #: Control periods between updates of an adaptive part (the ANFC's NFS); 1 for the others.
    update_every: int
    #: Why :meth:`compiled_law` is None (None when it is not).
    python_only_reason: str | None

    def compiled_law(self):
        """The law as a :class:`~momaslope.control.law.CompiledLaw` (its adaptive arrays are updated in place by
        the loop), or None."""

    def compiled_state(self) -> tuple[np.ndarray, int, np.ndarray]:
        """(∫γ (m,), calls of ``compute`` so far, held compensation (m,)): copies for a compiled loop to start from."""

    def compiled_signals(self) -> CompiledSignals:
        """The signals a compiled loop records (:class:`~momaslope.control.protocol.CompiledSignals`)."""

    def signal_sources(self) -> tuple[tuple[str, int], ...]:
        """Every logged signal, in order, and where it comes from (``SOURCE_*`` of :mod:`momaslope.control.law`):
        the compiled loop rebuilds the log's signal columns from this list."""

    def compensation_model(self):
        """The controller model of a ``COMPENSATION_MODEL`` law (computed torque), a
        :class:`~momaslope.model.compiled.flatten.CompiledModel`, or None."""

    def signals_at(self, zeta: np.ndarray, qdot: np.ndarray, reference: Reference, *, integral=None,
                   compensation=None, f_ext: np.ndarray | None = None) -> ControlOutput:
        """The output at (ζ, q̇) with ∫γ and c given explicitly instead of taken from the state (to rebuild the
        logged signals of a compiled run)."""

    def resume_sampled(self, *, integral: np.ndarray, calls: int, held_g_hat: np.ndarray) -> None:
        """Take over the state a compiled loop reached (∫γ, the call count, the held ĝ)."""


def advance(controller: Controller, output: ControlOutput, dt: float) -> None:
    """Explicit Euler step of a controller's state: s ← s + dt·ṡ (shared by all controllers' ``compute``)."""
    if output.state_rate.size:
        controller.set_state(controller.get_state() + dt * output.state_rate)
