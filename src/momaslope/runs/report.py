"""Runs written to folders: one run (the resolved scenario, the time series, the metrics, the figures), a
comparison of controllers, a sweep of scenario values.

These are what ``momaslope run``, ``compare`` and ``sweep`` do, as functions; the CLI only parses and prints.
"""

from __future__ import annotations

import csv
import io
import itertools
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sim.build import build_run
from ..sim.run import run_scenario
from ..sim.scenario import Scenario, scenario_to_toml
from ..sim.simulator import Result, RunStatus
from ..analysis.contact import contact_metrics
from ..analysis.metrics import compute_metrics
from .folders import (METRICS, SCENARIO, TIMESERIES, FolderBusy, OutputFolder, write_metrics, write_text_atomic,
                      write_timeseries)

__all__ = ["RunReport", "run_to_folder", "scenario_metrics", "run_comparison", "run_sweep", "sweep_row",
           "split_values", "SWEEP_METRICS", "COMPARISON", "COMPARISON_PNG", "SWEEP_CSV", "SWEEP_JSON",
           "SWEEP_PNG"]

#: Files written next to the run folders of a comparison and of a sweep.
COMPARISON, COMPARISON_PNG = "comparison.json", "comparison.png"
SWEEP_CSV, SWEEP_JSON, SWEEP_PNG = "sweep.csv", "sweep.json", "sweep.png"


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
                   robot=scenario.robot, slope_deg=scenario.slope_deg, engine=result.metadata.get("engine"),
                   engine_reason=result.metadata.get("engine_reason"))
    metrics.update(contact_metrics(result, scenario.ground.friction))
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
        metrics["max_controlled_jacobian_condition"] = controlled_condition(setup, result)
        write_timeseries(folder.file(TIMESERIES), result)
        write_metrics(folder.file(METRICS), metrics)
        interrupted = result.status == RunStatus.INTERRUPTED  # keep the log; skip the slow figures
        if figures and result.time.size > 1 and not interrupted:
            from ..analysis.plots import plot_all
            force = scenario.disturbances.force
            events = [(force.start_s, f"F_ext {force.force_n[0]:g} N")] if force.enabled else []
            plot_all(result, folder.staging, n_joints=setup.plant.n_joints, torque_limits=setup.robot.torque_limits,
                     title=f"{scenario.name} / {scenario.controller.name}", events=events,
                     friction=scenario.ground.friction)
        files = folder.commit()
    except OSError as exc:  # e.g. the disk filled while writing: nothing of this run is left in the folder
        folder.discard()
        if isinstance(exc, FolderBusy):
            raise
        raise OSError(f"output folder {folder.path}: cannot be written ({exc.strerror or exc}); "
                      f"nothing was changed in it") from None
    except BaseException:
        folder.discard()
        raise
    return RunReport(result=result, metrics=metrics, files=files, folder=folder.path)


def controlled_condition(setup, result: Result) -> float | None:
    """max cond(J_c) over the logged samples: the rows of J the controller drives (``setup.task_indices``),
    the matrix its law inverts (for n = 4 the whole square J)."""
    from ..sim.simulator import column_names
    from ..sim.task_rows import controlled_conditions
    if result.time.size == 0:
        return None
    names = column_names(setup.plant.n_joints)["zeta"]
    zetas = np.column_stack([result.columns[name] for name in names])
    values = controlled_conditions(setup.plant, zetas, setup.task_indices)
    return float(values.max())


#: Metrics reported per run of a sweep (columns of sweep.csv).
SWEEP_METRICS = ("rms_position_error_mm", "max_position_error_mm", "rms_orientation_error_deg",
                 "position_error_at_end_mm", "peak_position_error_after_force_mm", "recovery_time_s",
                 "rms_torque_nm", "peak_torque_nm", "worst_normal_force_n", "worst_friction_demand",
                 "min_zmp_margin_m", "slip_time_fraction", "wall_time_s")


def split_values(text: str) -> list[str]:
    """Split ``"0,15,[1,2],x"`` at the commas outside brackets and quotes."""
    parts, depth, quote, current = [], 0, "", ""
    for character in text:
        if quote:
            quote = "" if character == quote else quote
        elif character in "\"'":
            quote = character
        elif character in "[{":
            depth += 1
        elif character in "]}":
            depth -= 1
        elif character == "," and depth == 0:
            parts.append(current.strip())
            current = ""
            continue
        current += character
    parts.append(current.strip())
    return [part for part in parts if part]


def run_comparison(scenarios: dict, out_dir: str | Path, *, figures: bool = False, progress_for=None,
                   client=None, on_run=None, summary_figure: bool = True) -> dict:
    """Run each of ``scenarios`` ({controller name: resolved scenario}, the same scenario with different
    controllers) into ``out_dir/<name>/`` and write ``out_dir/comparison.json`` ({name: metrics}).

    The runs go through :func:`~momaslope.runs.batch.run_batch`: on ``client`` (a ``distributed.Client``)
    in parallel, else one after the other here, where ``progress_for(name)`` may return a progress callback
    for that run. Returns {name: :class:`RunReport`}; a run that raised has ``result = None`` and metrics
    ``{"status": "error", "failure_cause": ...}``. ``on_run(row)`` is called as each run finishes, with
    ``row = {"controller": name, "status": ..., "failure_time_s": ..., "failure_cause": ..., "metrics": ...}``;
    with ``summary_figure``, ``out_dir/comparison.png``: a box plot per controller of the RMS and max position
    error and the RMS torque.
    """
    from .batch import RunTask, run_batch
    base = Path(out_dir)
    names = list(scenarios)

    def row(outcome):
        return {"controller": names[outcome.index], "status": outcome.status, "metrics": outcome.metrics,
                "failure_time_s": outcome.failure_time_s, "failure_cause": outcome.failure_cause}

    outcomes = run_batch([RunTask(scenarios[name], base / name, figures=figures) for name in names], client=client,
                         keep_results=True, on_result=None if on_run is None else lambda outcome: on_run(row(outcome)),
                         progress_for=None if progress_for is None else lambda index: progress_for(names[index]))
    # (an interrupted batch returns only the runs that ran)
    reports = {names[outcome.index]: RunReport(result=outcome.result, files=outcome.files, folder=outcome.folder,
                                               metrics=outcome.metrics if outcome.metrics is not None else
                                               {"status": outcome.status, "failure_time_s": None,
                                                "failure_cause": outcome.failure_cause})
               for outcome in outcomes}
    write_metrics(base / COMPARISON, {name: report.metrics for name, report in reports.items()})
    if summary_figure and not any(outcome.status == RunStatus.INTERRUPTED for outcome in outcomes):
        from ..analysis.batch_plots import plot_boxes
        plot_boxes(base / COMPARISON_PNG, [row(outcome) for outcome in outcomes], ["controller"],
                   title=next(iter(scenarios.values())).name if scenarios else "")
    return reports


def sweep_row(outcome, values: dict) -> dict:
    """The row of a sweep for one run's :class:`~momaslope.runs.batch.RunOutcome` and its varied values."""
    metrics = outcome.metrics or {}
    row = {"run": outcome.index, **values, "folder": str(outcome.folder), "status": outcome.status,
           "failure_time_s": outcome.failure_time_s, "failure_cause": outcome.failure_cause}
    row.update({name: metrics.get(name) for name in SWEEP_METRICS})
    return row


def run_sweep(load, variations: list[tuple[str, list[str]]], out_dir: str | Path, *, on_run=None, client=None,
              resume: bool = False, figures: bool = True) -> list[dict]:
    """Run every combination of ``variations`` ([(key, [value texts])], a Cartesian product).

    ``load(overrides)`` returns the validated scenario for a list of ``key=value`` overrides (so every
    combination is validated before anything runs). Each run goes to ``out_dir/<k>/`` without figures;
    returns one row per run, in the order of the combinations: the values, the folder, the status (with
    ``failure_time_s`` and ``failure_cause``) and :data:`SWEEP_METRICS`, also written to ``out_dir/sweep.csv``
    and ``out_dir/sweep.json``; ``on_run(row)`` is called as each run finishes.

    The runs go through :func:`~momaslope.runs.batch.run_batch`: on ``client`` (a ``distributed.Client``)
    in parallel, else here one after the other; ``resume`` skips the runs already complete in their folder.
    With ``figures``, ``out_dir/sweep.png``: the metrics against the first varied key other than ``seed``,
    one line per combination of the other keys, the mean and ± one standard deviation over the seeds.
    """
    from .batch import RunTask, run_batch
    keys = [key for key, _ in variations]
    combinations = list(itertools.product(*[values for _, values in variations]))
    scenarios = [load([f"{key}={value}" for key, value in zip(keys, combination)]) for combination in combinations]
    values = [dict(zip(keys, combination)) for combination in combinations]
    tasks = [RunTask(scenario, Path(out_dir) / f"{index:03d}") for index, scenario in enumerate(scenarios)]
    outcomes = run_batch(tasks, client=client, resume=resume,
                         on_result=None if on_run is None else
                         lambda outcome: on_run(sweep_row(outcome, values[outcome.index])))
    rows = [sweep_row(outcome, values[outcome.index]) for outcome in outcomes]
    table = io.StringIO()
    writer = csv.DictWriter(table, fieldnames=["run", *keys, "status", "failure_time_s", "failure_cause",
                                               *SWEEP_METRICS, "folder"])
    writer.writeheader()
    writer.writerows(rows)
    write_text_atomic(Path(out_dir) / SWEEP_CSV, table.getvalue())
    write_metrics(Path(out_dir) / SWEEP_JSON, {"rows": rows})
    if figures:
        from ..analysis.batch_plots import plot_sweep
        axes = [key for key in keys if key != "seed"] or keys
        plot_sweep(Path(out_dir) / SWEEP_PNG, rows, axes[0], line_keys=axes[1:])
    return rows
