"""One scenario on both plants — the integrated model (no slip by construction) and MuJoCo (real contact).

``crosscheck(scenario, "runs/x")`` writes ``x/model/`` and ``x/mujoco/`` (ordinary run folders),
``x/crosscheck.json`` (the summary below, plus each run's metrics under ``"model"`` and ``"mujoco"``),
``x/crosscheck.csv`` (the table) and ``x/crosscheck.png`` (the figure).

Summary quantities:

* ``rms_path_difference_mm`` / ``max_path_difference_mm`` — ‖p_model(t) − p_MuJoCo(t)‖ over the common log
  times, with p the end-effector position of the measured ζ on each plant (what the controller tracks);
  ``rms_path_difference_true_mm`` uses the position MuJoCo itself computes (which includes penetration
  and tilt, that ζ does not see);
* ``max_slip_speed_mm_s`` — the largest slip speed ‖slip velocity‖ of either wheel's contact point on MuJoCo;
  ``slip_distance_mm`` — per wheel ("L", "R"), the path length the contact point slid;
* ``normal_force_n`` — per contact [L, R, C], the mean and minimum of MuJoCo's normal force, against the
  model's normal forces (:func:`momaslope.model.contact.contact_forces`, the run's contact columns) along the
  model run; ``model_friction_demand_max`` — per wheel, the largest μ_req along the model run (the friction
  the no-slip model needs); ``model_caster_normal_negative_fraction``
  — the fraction of the model run in which its caster would have to pull on the slope (in reality: lift);
* tracking errors of both runs, the contact violations, lift-off and tilt on MuJoCo, both wall times.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..model import SlopeModel
from ..sim.scenario import Scenario
from ..sim.result import Result
from ..sim.contact_log import contact_columns
from ..sim.log_layout import (CONTACT_DEMAND, CONTACT_NORMAL, MUJOCO_CONTACTS, MUJOCO_END_EFFECTOR, MUJOCO_LIFTOFF,
                              MUJOCO_NORMAL, MUJOCO_SLIP_DISTANCE, MUJOCO_SLIP_LAT, MUJOCO_SLIP_LONG, MUJOCO_TILT,
                              MUJOCO_VIOLATION, MUJOCO_WHEELS)
from .folders import write_metrics
from .report import RunReport, run_to_folder

__all__ = ["CrosscheckReport", "crosscheck", "crosscheck_summary", "table_rows",
           "CROSSCHECK_FILES"]

CROSSCHECK_JSON, CROSSCHECK_CSV, CROSSCHECK_PNG = "crosscheck.json", "crosscheck.csv", "crosscheck.png"
CROSSCHECK_FILES = (CROSSCHECK_JSON, CROSSCHECK_CSV, CROSSCHECK_PNG)
_CONTACTS = MUJOCO_CONTACTS


@dataclass
class CrosscheckReport:
    """Both runs and the summary written to ``crosscheck.json``."""

    model: RunReport
    mujoco: RunReport
    summary: dict
    folder: Path


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else math.nan


def crosscheck_summary(plant: SlopeModel, model_result: Result, mujoco_result: Result, *,
                       normal_stride: int = 1) -> dict:
    """The comparison of a model run and a MuJoCo run of the same scenario (see the module docstring).

    ``normal_stride``: evaluate the model's normal forces at every ``normal_stride``-th log sample.
    """
    n = min(model_result.time.size, mujoco_result.time.size)
    model_path = model_result.get("pose")[:n, :3]
    mujoco_path = mujoco_result.get("pose")[:n, :3]
    true_path = np.column_stack([mujoco_result.columns[name] for name in MUJOCO_END_EFFECTOR])[:n]
    difference = np.linalg.norm(model_path - mujoco_path, axis=1) * 1e3
    true_difference = np.linalg.norm(model_path - true_path, axis=1) * 1e3
    columns = mujoco_result.columns
    slip = np.hypot(np.column_stack([columns[name] for name in MUJOCO_SLIP_LONG]),
                    np.column_stack([columns[name] for name in MUJOCO_SLIP_LAT]))
    samples = range(0, model_result.time.size, max(1, normal_stride))
    model_columns = model_result.columns if model_result.layout.has("contact") else \
        contact_columns(model_result, plant)  # the model's contact forces (momaslope.model.contact)
    model_normal = np.column_stack([model_columns[name] for name in CONTACT_NORMAL])[list(samples)].reshape(-1, 3)
    demand = np.column_stack([model_columns[name] for name in CONTACT_DEMAND])[list(samples)].reshape(-1, 2)
    mujoco_normal = np.column_stack([columns[name] for name in MUJOCO_NORMAL])

    def per_contact(values, function):
        return {name: float(function(values[:, i])) if values.size else math.nan for i, name in enumerate(_CONTACTS)}

    time = mujoco_result.time
    violations = columns[MUJOCO_VIOLATION]
    return {
        "compared_s": float(mujoco_result.time[n - 1]) if n else 0.0,
        "status": {"model": model_result.status, "mujoco": mujoco_result.status},
        "failure": {"model": None if model_result.failure is None else str(model_result.failure),
                    "mujoco": None if mujoco_result.failure is None else str(mujoco_result.failure)},
        "friction": mujoco_result.metadata.get("friction"),
        "rms_path_difference_mm": _rms(difference),
        "max_path_difference_mm": float(difference.max()) if n else math.nan,
        "rms_path_difference_true_mm": _rms(true_difference),
        "max_slip_speed_mm_s": float(slip.max()) if slip.size else math.nan,
        "max_slip_speed_per_wheel_mm_s": {"L": float(slip[:, 0].max()), "R": float(slip[:, 1].max())}
        if slip.size else {"L": math.nan, "R": math.nan},
        "slip_distance_mm": {wheel: float(columns[name][-1]) for wheel, name in zip(MUJOCO_WHEELS, MUJOCO_SLIP_DISTANCE)}
        if time.size else {"L": math.nan, "R": math.nan},
        "normal_force_n": {"mujoco_mean": per_contact(mujoco_normal, np.mean),
                           "mujoco_min": per_contact(mujoco_normal, np.min),
                           "model_mean": per_contact(model_normal, np.mean),
                           "model_min": per_contact(model_normal, np.min)},
        "model_friction_demand_max": {"L": float(demand[:, 0].max()), "R": float(demand[:, 1].max())}
        if demand.size else {"L": math.nan, "R": math.nan},
        "model_caster_normal_negative_fraction": float((model_normal[:, 2] < 0).mean()) if demand.size else math.nan,
        "contact_violation_fraction": float(violations.mean()) if time.size else math.nan,
        "first_contact_violation_s": mujoco_result.metadata.get("first_contact_violation_s"),
        "first_contact_violation": mujoco_result.metadata.get("first_contact_violation"),
        "max_abs_liftoff_mm": float(np.abs(columns[MUJOCO_LIFTOFF]).max()) if time.size else math.nan,
        "max_tilt_deg": float(columns[MUJOCO_TILT].max()) if time.size else math.nan,
        "_series": {"time": time[:n], "difference_mm": difference, "slip_mm_s": slip,
                    "mujoco_normal": mujoco_normal,
                    "model_normal_time": model_result.time[list(samples)], "model_normal": model_normal},
    }


def _table_rows(summary: dict) -> list[tuple[str, str, str]]:
    model, mujoco = summary["model"], summary["mujoco"]

    def number(value, digits=3):
        return "—" if value is None or (isinstance(value, float) and not math.isfinite(value)) else f"{value:.{digits}f}"

    rows = [("status", model["status"], mujoco["status"]),
            ("RMS position error (mm)", number(model["rms_position_error_mm"]), number(mujoco["rms_position_error_mm"])),
            ("max position error (mm)", number(model["max_position_error_mm"]), number(mujoco["max_position_error_mm"])),
            ("RMS orientation error (deg)", number(model["rms_orientation_error_deg"], 4),
             number(mujoco["rms_orientation_error_deg"], 4)),
            ("wall time (s)", number(model["wall_time_s"], 1), number(mujoco["wall_time_s"], 1))]
    normal = summary["normal_force_n"]
    for name in _CONTACTS:
        rows.append((f"mean normal force {name} (N)", number(normal["model_mean"][name], 2),
                     number(normal["mujoco_mean"][name], 2)))
    demand = summary["model_friction_demand_max"]
    rows += [("max friction demand μ_req (model), L / R", f"{number(demand['L'], 2)} / {number(demand['R'], 2)}", ""),
             ("time with a negative caster normal force (fraction)",
              number(summary["model_caster_normal_negative_fraction"], 3), ""),
             ("RMS path difference (mm)", "", number(summary["rms_path_difference_mm"], 4)),
             ("max path difference (mm)", "", number(summary["max_path_difference_mm"], 4)),
             ("RMS path difference, MuJoCo's own EE (mm)", "", number(summary["rms_path_difference_true_mm"], 4)),
             ("max slip speed (mm/s)", "0", number(summary["max_slip_speed_mm_s"], 4)),
             ("slip distance L / R (mm)", "0", f"{number(summary['slip_distance_mm']['L'], 4)} / "
                                               f"{number(summary['slip_distance_mm']['R'], 4)}"),
             ("time with a contact violation (fraction)", "", number(summary["contact_violation_fraction"], 4)),
             ("max |lift-off| (mm) / max tilt (deg)", "0 / 0", f"{number(summary['max_abs_liftoff_mm'], 4)} / "
                                                             f"{number(summary['max_tilt_deg'], 4)}")]
    return rows


def _figure(path: Path, model_result: Result, mujoco_result: Result, series: dict, title: str) -> None:
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 7), layout="constrained")
    axes = figure.subplots(2, 2)
    for result, label, style in ((model_result, "model", "-"), (mujoco_result, "MuJoCo", "--")):
        axes[0, 0].plot(*result.get("pose")[:, :2].T, style, label=label)
    axes[0, 0].plot(*model_result.get("pose_d")[:, :2].T, ":", color="0.5", label="desired")
    axes[0, 0].set(xlabel="$p_x$ (m)", ylabel="$p_y$ (m)", title="end-effector path in B (top view)")
    axes[0, 0].legend(fontsize=8)
    for result, label in ((model_result, "model"), (mujoco_result, "MuJoCo")):
        error = np.linalg.norm(result.get("error")[:, :3], axis=1) * 1e3
        axes[0, 1].plot(result.time, error, label=label)
    axes[0, 1].plot(series["time"], series["difference_mm"], label="|path difference|")
    axes[0, 1].set(xlabel="time (s)", ylabel="mm", title="position error on each plant")
    axes[0, 1].legend(fontsize=8)
    axes[1, 0].plot(mujoco_result.time, series["slip_mm_s"][:, 0], label="left wheel")
    axes[1, 0].plot(mujoco_result.time, series["slip_mm_s"][:, 1], label="right wheel")
    axes[1, 0].set(xlabel="time (s)", ylabel="mm/s", title="slip speed of the wheel contact points (MuJoCo)")
    axes[1, 0].legend(fontsize=8)
    for i, name in enumerate(_CONTACTS):
        line, = axes[1, 1].plot(mujoco_result.time, series["mujoco_normal"][:, i], label=f"{name} MuJoCo")
        axes[1, 1].plot(series["model_normal_time"], series["model_normal"][:, i], ":", color=line.get_color(),
                        label=f"{name} model")
    axes[1, 1].set(xlabel="time (s)", ylabel="N", title="normal forces")
    axes[1, 1].legend(fontsize=8, ncol=2)
    for axis in axes.flat:
        axis.grid(True, alpha=0.3)
    figure.suptitle(title, fontsize=11)
    figure.savefig(path, dpi=110)


def crosscheck(scenario: Scenario, out_dir: str | Path, *, figures: bool = True, progress=None,
               normal_stride: int = 1) -> CrosscheckReport:
    """Run ``scenario`` on the model and on MuJoCo; write both run folders and the comparison files.

    Raises
    ------
    ScenarioError
        If the scenario does not fit a plant (raised before anything runs).
    OSError
        If ``out_dir`` cannot be written.
    """
    folder = Path(out_dir)
    scenarios = {plant: scenario.with_({"integration.plant": plant}) for plant in ("model", "mujoco")}
    reports = {name: run_to_folder(item, folder / name, figures=figures, progress=progress)
               for name, item in scenarios.items()}
    plant = SlopeModel(_robot_of(scenario), scenario.slope_deg)
    summary = crosscheck_summary(plant, reports["model"].result, reports["mujoco"].result,
                                 normal_stride=normal_stride)
    series = summary.pop("_series")
    summary["scenario"] = scenario.name
    summary["controller"] = scenario.controller.name
    summary["model"] = reports["model"].metrics
    summary["mujoco"] = reports["mujoco"].metrics
    write_metrics(folder / CROSSCHECK_JSON, summary)
    rows = _table_rows(summary)
    with open(folder / CROSSCHECK_CSV, "w") as handle:
        handle.write("quantity,model,mujoco\n")
        for row in rows:
            handle.write(",".join(f'"{cell}"' for cell in row) + "\n")
    if figures and reports["model"].result.time.size > 1 and reports["mujoco"].result.time.size > 1:
        _figure(folder / CROSSCHECK_PNG, reports["model"].result, reports["mujoco"].result, series,
                f"{scenario.name} / {scenario.controller.name}: model vs MuJoCo (μ = {scenario.ground.friction:g})")
    return CrosscheckReport(model=reports["model"], mujoco=reports["mujoco"], summary=summary, folder=folder)


def _robot_of(scenario: Scenario):
    from ..robot import load_robot, with_payload
    robot = load_robot(scenario.robot)
    if scenario.payload.mass_kg > 0:
        robot = with_payload(robot, scenario.payload.mass_kg, scenario.payload.com_m)
    return robot


def table_rows(summary: dict) -> list[tuple[str, str, str]]:
    """(quantity, model, MuJoCo) rows of the comparison table (as in ``crosscheck.csv``)."""
    return _table_rows(summary)
