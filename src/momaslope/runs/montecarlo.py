"""Monte Carlo batches: the same scenario over many seeds, per controller and per combination of varied values,
aggregated per group.

Each run is a task of :func:`~momaslope.runs.batch.run_batch`; a group is one controller × one combination
of the varied values, its runs are the seeds. The statistics of a group are over its *completed* runs
(a diverged or failed run counts in ``failed`` only).
"""

from __future__ import annotations

import csv
import itertools
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..sim.scenario import Scenario, as_scenario
from .batch import RunTask, run_batch
from .folders import write_metrics
from .sweep import SWEEP_PNG, sweep_row, variation_list

__all__ = ["montecarlo", "numeric_metric_names", "aggregate", "MonteCarlo", "STATISTICS", "MONTECARLO_CSV",
           "MONTECARLO_JSON", "MONTECARLO_PNG", "RUNS_CSV"]

MONTECARLO_CSV, MONTECARLO_JSON, MONTECARLO_PNG, RUNS_CSV = "montecarlo.csv", "montecarlo.json", "montecarlo.png", "runs.csv"
#: Suffixes of the aggregate columns, in order (``q05`` etc. are the 5 %, 50 %, 95 % quantiles).
STATISTICS = ("mean", "std", "min", "max", "q05", "q50", "q95")
#: Numeric metrics that label a run rather than measure it (not aggregated).
_LABELS = ("seed", "slope_deg", "failure_time_s")


def numeric_metric_names(rows: list[dict]) -> list[str]:
    """Names of the scalar numeric metrics (numbers, not booleans) in ``rows``' metrics, in first-seen order,
    without the labels (``seed``, ``slope_deg``, ``failure_time_s``)."""
    names = []
    for row in rows:
        for key, value in (row.get("metrics") or {}).items():
            if key not in names and key not in _LABELS and isinstance(value, (int, float)) \
                    and not isinstance(value, bool):
                names.append(key)
    return names


def _statistics(values: list[float]) -> dict:
    data = np.asarray([value for value in values if value is not None and math.isfinite(value)], dtype=float)
    if data.size == 0:
        return dict.fromkeys(STATISTICS)
    q05, q50, q95 = np.quantile(data, [0.05, 0.5, 0.95])
    return {"mean": float(data.mean()), "std": float(data.std(ddof=1)) if data.size > 1 else None,
            "min": float(data.min()), "max": float(data.max()), "q05": float(q05), "q50": float(q50),
            "q95": float(q95)}


def aggregate(rows: list[dict], group_keys: list[str], metrics: list[str]) -> list[dict]:
    """One row per group (the distinct values of ``group_keys`` among ``rows``, in first-seen order): the group
    values, ``runs`` (rows in the group), ``failed`` (rows whose status is not ``completed``) and, over the
    completed rows, ``<metric>_<statistic>`` for each of ``metrics`` and :data:`STATISTICS` (``std`` is the
    sample standard deviation, ddof = 1, empty for one run; quantiles interpolate linearly, numpy's default).

    Each row is a dict with the group keys, ``status`` and ``metrics`` (the run's metrics dictionary or None).
    """
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row[key] for key in group_keys), []).append(row)
    table = []
    for values, members in groups.items():
        completed = [row for row in members if row["status"] == "completed"]
        entry = {**dict(zip(group_keys, values)), "runs": len(members), "failed": len(members) - len(completed)}
        for name in metrics:
            stats = _statistics([row["metrics"].get(name) for row in completed])
            entry.update({f"{name}_{statistic}": stats[statistic] for statistic in STATISTICS})
        table.append(entry)
    return table


@dataclass
class MonteCarlo:
    """The per-run rows (as in ``runs.csv``), the per-group table (``montecarlo.csv``) and the files written."""

    runs: list[dict]
    groups: list[dict]
    group_keys: list[str]
    metrics: list[str]
    files: list[Path]


def _folder_part(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._+-]+", "_", text).strip("_") or "_"


def _write_csv(path: Path, rows: list[dict], fieldnames: list[str]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fieldnames, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def montecarlo(scenario: Scenario | str | Path, seeds, out_dir: str | Path, *,
               controllers: Sequence[str] | None = None, variations=(), client=None, resume: bool = False,
               on_run=None, figures: bool = True) -> MonteCarlo:
    """Run ``scenario`` for every controller × combination of ``variations`` × seed, aggregated per group.

    Parameters
    ----------
    scenario
        A :class:`~momaslope.sim.scenario.Scenario`, or a builtin name or TOML path.
    seeds
        The seeds of every group (integers, no repeats).
    out_dir
        Runs go to ``out_dir/<controller>/[<key>-<value>_...]/seed-<seed>/``; ``runs.csv``, ``montecarlo.csv``,
        ``montecarlo.json`` and, with ``figures``, ``montecarlo.png`` (and ``sweep.png`` with variations) next
        to them.
    controllers
        Controller names (``None``: the scenario's own).
    variations
        {dotted key: [values]} (or [(key, values)]), a Cartesian product, as for :func:`~momaslope.runs.sweep.sweep`;
        every run is validated before anything runs.
    client, resume
        As for :func:`~momaslope.runs.batch.run_batch`.
    on_run
        ``on_run(row)`` as each run finishes (the row of ``runs.csv``).
    """
    scenario = as_scenario(scenario)
    variations = variation_list(variations)
    out_dir = Path(out_dir)
    keys = [key for key, _ in variations]
    combinations = list(itertools.product(*[values for _, values in variations]))
    plan = []
    for controller in (controllers or [None]):
        for combination in combinations:
            for seed in seeds:
                changes = {**dict(zip(keys, combination)), "seed": seed}
                if controller is not None:
                    changes["controller.name"] = controller
                run = scenario.with_(changes)
                name = run.controller.name
                part = "_".join(_folder_part(f"{key}-{value}") for key, value in zip(keys, combination))
                folder = out_dir / _folder_part(name) / part / f"seed-{seed}" if part else \
                    out_dir / _folder_part(name) / f"seed-{seed}"
                plan.append(({"controller": name, **dict(zip(keys, combination)), "seed": seed},
                             RunTask(run, folder)))

    def row_of(outcome):
        labels = plan[outcome.index][0]
        row = sweep_row(outcome, labels)
        row["metrics"] = outcome.metrics
        row.update({name: value for name, value in (outcome.metrics or {}).items()
                    if name not in row and isinstance(value, (int, float)) and not isinstance(value, bool)})
        return row

    outcomes = run_batch([task for _, task in plan], client=client, resume=resume,
                         on_result=None if on_run is None else lambda outcome: on_run(row_of(outcome)))
    rows = [row_of(outcome) for outcome in outcomes]
    group_keys = ["controller", *keys]
    metrics = numeric_metric_names(rows)
    groups = aggregate(rows, group_keys, metrics)
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [out_dir / RUNS_CSV, out_dir / MONTECARLO_CSV, out_dir / MONTECARLO_JSON]
    _write_csv(files[0], rows, ["run", *group_keys, "seed", "status", "failure_time_s", "failure_cause", *metrics,
                                "folder"])
    _write_csv(files[1], groups, [*group_keys, "runs", "failed",
                                  *[f"{name}_{statistic}" for name in metrics for statistic in STATISTICS]])
    write_metrics(files[2], {"group_keys": group_keys, "seeds": list(seeds), "metrics": metrics,
                             "statistics": list(STATISTICS), "groups": groups})
    if figures:
        from ..analysis.batch_plots import plot_boxes, plot_sweep
        files.append(plot_boxes(out_dir / MONTECARLO_PNG, rows, group_keys,
                                title=f"{scenario.name}: {len(seeds)} seeds per box"))
        if keys:
            files.append(plot_sweep(out_dir / SWEEP_PNG, rows, keys[0], line_keys=["controller", *keys[1:]]))
    return MonteCarlo(runs=[{key: value for key, value in row.items() if key != "metrics"} for row in rows],
                      groups=groups, group_keys=group_keys, metrics=metrics, files=files)
