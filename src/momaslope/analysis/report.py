"""A run written to a folder: the resolved scenario, the time series, the metrics and the figures.

This is what ``momaslope run`` does, as a function: ``run_to_folder(scenario, "runs/x")``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..sim.run import build_run, run_scenario
from ..sim.scenario import Scenario, scenario_to_toml
from ..sim.simulator import Result
from .metrics import compute_metrics
from .outputs import METRICS, SCENARIO, TIMESERIES, OutputFolder, write_metrics, write_timeseries

__all__ = ["RunReport", "run_to_folder", "scenario_metrics"]


@dataclass
class RunReport:
    """The Result of a run, its metrics, and the files written."""

    result: Result
    metrics: dict
    files: list[Path]
    folder: Path


def scenario_metrics(scenario: Scenario, result: Result, *, torque_limits, n_joints: int) -> dict:
    """:func:`compute_metrics` with the scenario's force step and tolerances, labelled with its names."""
    force = scenario.disturbances.force
    metrics = compute_metrics(result, torque_limits=torque_limits, n_joints=n_joints,
                              force_start_s=force.start_s if force.enabled else None,
                              recovery_tolerance_mm=scenario.metrics.recovery_tolerance_mm)
    metrics.update(scenario=scenario.name, controller=scenario.controller.name, seed=scenario.seed,
                   robot=scenario.robot, slope_deg=scenario.slope_deg, engine=result.metadata.get("engine"))
    return metrics


def run_to_folder(scenario: Scenario, out_dir: str | Path, *, figures: bool = True, progress=None) -> RunReport:
    """Build and run ``scenario``, then write ``scenario.toml`` (before the run), ``timeseries.csv``,
    ``metrics.json`` and, with ``figures``, the PNGs into ``out_dir``.

    Files are staged and moved into the folder at the end; nothing else in it is touched, and a failure
    before the run (bad scenario, unwritable folder) leaves it as it was.

    Raises
    ------
    ScenarioError
        If the scenario's pieces do not fit together (raised before anything is written).
    OSError
        If the folder cannot be created or written.
    """
    setup = build_run(scenario)
    folder = OutputFolder(out_dir)
    try:
        folder.file(SCENARIO).write_text(scenario_to_toml(scenario))
        result = run_scenario(scenario, progress=progress, setup=setup)
        metrics = scenario_metrics(scenario, result, torque_limits=setup.robot.torque_limits,
                                   n_joints=setup.plant.n_joints)
        write_timeseries(folder.file(TIMESERIES), result)
        write_metrics(folder.file(METRICS), metrics)
        if figures and result.time.size > 1:
            from .plots import plot_all
            force = scenario.disturbances.force
            events = [(force.start_s, f"F_ext {force.force_n[0]:g} N")] if force.enabled else []
            plot_all(result, folder.staging, n_joints=setup.plant.n_joints, torque_limits=setup.robot.torque_limits,
                     title=f"{scenario.name} / {scenario.controller.name}", events=events)
        files = folder.commit()
    except BaseException:
        folder.discard()
        raise
    return RunReport(result=result, metrics=metrics, files=files, folder=folder.path)
