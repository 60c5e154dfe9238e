"""Which loop runs a scenario, and why not the compiled one: the one engine decision.

``run``, ``validate``, the resource estimate and the long-run warning all ask :func:`choose_engine`. The
compiled engine is the compiled loop on the model plant (:mod:`.compiled_loop`) and the compiled MuJoCo loop on
the MuJoCo plant (:mod:`.mujoco_loop`; :data:`momaslope.sim.run.COMPILED_STEPPERS`); the Python engine is the
Python loop (:mod:`.python_loop`) on either.
The compiled engine needs a sampled controller, a controller with a compiled law
(:class:`~momaslope.control.protocol.CompiledController` whose ``compiled_law()`` is not None) and a sampled
reference (``integration.reference_step_s`` > 0). What a control step costs on each engine is read from the
recorded benchmark (:data:`STEP_COSTS_FILE`, written by ``benchmarks/bench_step_costs.py``), not typed here.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

from ..control.protocol import CompiledController
from ..errors import ScenarioError

__all__ = ["EngineChoice", "choose_engine", "unsupported_reason", "step_costs", "STEP_COSTS_FILE", "ENGINES"]

#: The engines a scenario may ask for (``integration.engine``).
ENGINES = ("auto", "compiled", "python")
#: The recorded per-step costs (package data of ``momaslope.sim.data``).
STEP_COSTS_FILE = "step_costs.json"


@dataclass(frozen=True)
class EngineChoice:
    """The loop a run takes: ``compiled`` or not, and ``reason`` — why not the compiled one (None if it runs)."""

    compiled: bool
    reason: str | None

    @property
    def name(self) -> str:
        """``"compiled"`` or ``"python"`` (``Result.metadata["engine"]``)."""
        return "compiled" if self.compiled else "python"


def unsupported_reason(integration, controller) -> str | None:
    """Why the compiled engine cannot run ``controller`` with the ``[integration]`` table ``integration``, or
    None if it can."""
    if integration.mode != "sampled":
        return f"integration.mode = \"{integration.mode}\" (the compiled loop is sampled only)"
    if not isinstance(controller, CompiledController):
        return f"the {controller.name} controller has no compiled law (it follows the Controller protocol only)"
    if controller.compiled_law() is None:
        return controller.python_only_reason or f"the {controller.name} controller has no compiled law"
    if integration.reference_step_s == 0:
        return "the reference is not sampled (integration.reference_step_s = 0)"
    return None


def choose_engine(integration, controller) -> EngineChoice:
    """The engine for ``integration.engine`` (``"auto"``: compiled where it can; ``"compiled"``: compiled or a
    ScenarioError; ``"python"``: the Python loop) and the controller that will run.

    Raises
    ------
    ScenarioError
        If ``integration.engine`` is "compiled" and :func:`unsupported_reason` gives a reason.
    """
    reason = unsupported_reason(integration, controller)
    if integration.engine == "compiled" and reason is not None:
        raise ScenarioError(f"field 'integration.engine' = \"compiled\" cannot run this scenario: {reason}; "
                            f"use \"auto\" or \"python\"")
    if integration.engine != "python":
        return EngineChoice(reason is None, reason)
    chosen = 'integration.engine = "python"'
    return EngineChoice(False, chosen if reason is None else f"{chosen}; {reason}")


@lru_cache(maxsize=1)
def step_costs() -> dict:
    """The recorded costs: ``{plant: {engine: {"step_s", "substep_s"}}, "reference_sample_s", "machine", ...}``
    (seconds of wall time on the machine named there)."""
    text = resources.files("momaslope.sim.data").joinpath(STEP_COSTS_FILE).read_text()
    return json.loads(text)
