"""Run a scenario: build its objects (:mod:`.build`), pick the loop, simulate; warm the Numba cache."""

from __future__ import annotations

from .build import RunSetup, build_run
from .compiled_loop import choose_engine, simulate_compiled
from .contact_log import with_contact
from .scenario import Scenario
from .simulator import Result, RunStatus, simulate

__all__ = ["run_scenario", "build_run", "RunSetup", "warm_up"]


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
