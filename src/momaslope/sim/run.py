"""Run a scenario: build its objects (:mod:`.build`), pick the loop, simulate; and the step-halving check."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .build import RunSetup, build_run
from .compiled_loop import choose_engine, simulate_compiled
from .contact_log import with_contact
from .scenario import Scenario, scenario_from_dict
from .simulator import Result, RunStatus, simulate

__all__ = ["run_scenario", "StepCheck", "step_halving_check", "method_check", "build_run", "RunSetup", "warm_up"]


def run_scenario(scenario: Scenario, *, progress=None, setup: RunSetup | None = None) -> Result:
    """Build and simulate ``scenario``; the Result's metadata names the robot, controller, seed and engine,
    and its columns include the contact forces and margins at every logged sample
    (:mod:`~momaslope.sim.contact_log`; on the MuJoCo plant, MuJoCo's own).

    ``integration.engine`` picks the loop: ``auto`` the compiled one where it can run the scenario
    (:func:`~momaslope.sim.compiled_loop.supports`), ``python`` the reference loop, ``compiled`` the compiled
    one or a :class:`~momaslope.errors.ScenarioError`.
    """
    setup = setup or build_run(scenario)
    if scenario.integration.plant == "mujoco":  # MuJoCo with real contact (momaslope.sim.mujoco_plant)
        from .mujoco_plant import run_setup_on_mujoco
        return run_setup_on_mujoco(scenario, setup, progress=progress)
    compiled, reason = choose_engine(scenario.integration.engine, setup.controller, setup.reference,
                                     setup.disturbances, setup.settings)
    runner = simulate_compiled if compiled else simulate
    result = runner(setup.plant, setup.controller, setup.reference, setup.disturbances,
                    setup.settings, zeta0=setup.zeta0, qdot0=setup.qdot0,
                    controller_measures_force=scenario.controller.measured_force, progress=progress)
    result.metadata["engine"] = "compiled" if compiled else "python"
    result.metadata["engine_reason"] = reason
    result.metadata.update(scenario=scenario.name, robot=setup.robot.name, controller=scenario.controller.name,
                           seed=scenario.seed, slope_deg=scenario.slope_deg)
    # the contact forces and margins at every logged sample; [ground] on_violation = "stop" cuts the result
    return with_contact(result, setup.plant, scenario.ground)


@dataclass(frozen=True)
class StepCheck:
    """The verdict of :func:`step_halving_check` or :func:`method_check`: a reference run and a candidate run
    of the same scenario, the largest changes of the tracking errors between them over the log times, and
    whether they are within the tolerances (``passed`` also requires both runs to complete).

    ``rms_position_mm`` and ``max_position_mm`` are (reference, candidate) pairs of the runs' own RMS and max
    ‖e_p‖ (mm), so the cost of the candidate shows in the headline metrics too.
    """

    status: RunStatus
    step_s: float
    position_change_mm: float
    orientation_change_deg: float
    tolerance_mm: float
    tolerance_deg: float
    reference: str = "rk4"
    candidate: str = "rk4, half step"
    rms_position_mm: tuple[float, float] = (math.nan, math.nan)
    max_position_mm: tuple[float, float] = (math.nan, math.nan)
    wall_time_s: tuple[float, float] = (math.nan, math.nan)

    @property
    def position_passed(self) -> bool:
        return self.position_change_mm <= self.tolerance_mm

    @property
    def orientation_passed(self) -> bool:
        return self.orientation_change_deg <= self.tolerance_deg

    @property
    def passed(self) -> bool:
        return self.status == RunStatus.COMPLETED and self.position_passed and self.orientation_passed


_POSITION = ["p_x", "p_y", "p_z"]
_EULER = ["euler_phi", "euler_theta", "euler_psi"]


def _compare_runs(reference: Scenario, candidate: Scenario, *, tolerance_mm: float, tolerance_deg: float,
                  names: tuple[str, str]) -> StepCheck:
    step = reference.integration.control_period_s / reference.integration.substeps
    results = [run_scenario(item) for item in (reference, candidate)]
    if any(result.status != RunStatus.COMPLETED for result in results):
        return StepCheck(RunStatus.DIVERGED, step, math.inf, math.inf, tolerance_mm, tolerance_deg, *names)
    a, b = results
    position = 1e3 * np.abs(a.block("e_", _POSITION) - b.block("e_", _POSITION)).max()
    orientation = np.degrees(np.abs(a.block("e_", _EULER) - b.block("e_", _EULER)).max())
    norms = [1e3 * np.linalg.norm(result.block("e_", _POSITION), axis=1) for result in results]
    return StepCheck(RunStatus.COMPLETED, step, float(position), float(orientation), tolerance_mm, tolerance_deg,
                     *names, rms_position_mm=tuple(float(np.sqrt(np.mean(n ** 2))) for n in norms),
                     max_position_mm=tuple(float(n.max()) for n in norms),
                     wall_time_s=tuple(result.wall_time_s for result in results))


def step_halving_check(scenario: Scenario, *, tolerance_mm: float = 0.01, tolerance_deg: float = 0.001) -> StepCheck:
    """Run ``scenario`` with its plant step and with half of it (twice the substeps, same control period);
    the largest change of the position and orientation errors (mm, deg) over the log times measures the
    integration error, and passes if within ``tolerance_mm`` and ``tolerance_deg``."""
    data = scenario.to_dict()
    coarse = scenario_from_dict(data)
    data["integration"]["substeps"] = 2 * coarse.integration.substeps
    method = coarse.integration.method
    return _compare_runs(coarse, scenario_from_dict(data), tolerance_mm=tolerance_mm, tolerance_deg=tolerance_deg,
                         names=(method, f"{method}, half step"))


def method_check(scenario: Scenario, method: str, *, tolerance_mm: float = 0.01,
                 tolerance_deg: float = 0.001) -> StepCheck:
    """Run ``scenario`` with RK4 and with ``method`` (``integration.method``) at the same step: what the cheaper
    integrator costs in accuracy (changes of the errors, and both runs' RMS and max position error)."""
    data = scenario.to_dict()
    data["integration"]["method"] = "rk4"
    reference = scenario_from_dict(data)
    data["integration"]["method"] = method
    return _compare_runs(reference, scenario_from_dict(data), tolerance_mm=tolerance_mm,
                         tolerance_deg=tolerance_deg, names=("rk4", method))


def warm_up() -> float:
    """Compile every Numba kernel a run uses into Numba's on-disk cache (or load it); returns the seconds taken.

    A fresh install compiles on its first run (tens of seconds); afterwards every process loads the cache in
    a fraction of a second. This runs the builtin paper scenario for two control periods on both loops,
    with the ANFC (experience initialisation) and the PID, which reaches every kernel of the model, the law,
    the NFS, the reference and the disturbances. ``make`` calls it after the install (``momaslope warm-up``).
    """
    import time

    from .scenario import load_scenario
    start = time.perf_counter()
    for controller in ("anfc", "pid"):
        for engine in ("compiled", "python"):
            scenario = load_scenario("paper", overrides=[f'controller.name="{controller}"', "duration_s=2e-5",
                                                         f'integration.engine="{engine}"', "controller.anfc.n_rules=8"])
            run_scenario(scenario)
    return time.perf_counter() - start
