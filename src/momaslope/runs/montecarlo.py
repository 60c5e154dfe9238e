"""Monte Carlo batches: the same scenario over many seeds, per controller and per combination of varied values,
aggregated per group; and the ranges (``1..100``, ``0..40:5``) the command line accepts.

Each run is a task of :func:`~momaslope.runs.batch.run_batch`; a group is one controller × one combination
of the varied values, its runs are the seeds. The statistics of a group are over its *completed* runs
(a diverged or failed run counts in ``failed`` only).
"""

from __future__ import annotations

import csv
import itertools
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .folders import write_metrics
from .report import split_values, sweep_row

__all__ = ["parse_range", "parse_seeds", "expand_values", "numeric_metric_names", "aggregate", "run_montecarlo",
           "MonteCarlo", "STATISTICS", "MONTECARLO_CSV", "MONTECARLO_JSON", "RUNS_CSV", "MAX_RANGE"]

MONTECARLO_CSV, MONTECARLO_JSON, RUNS_CSV = "montecarlo.csv", "montecarlo.json", "runs.csv"
#: Suffixes of the aggregate columns, in order (``q05`` etc. are the 5 %, 50 %, 95 % quantiles).
STATISTICS = ("mean", "std", "min", "max", "q05", "q50", "q95")
#: Most values one range may expand to.
MAX_RANGE = 100_000
#: Numeric metrics that label a run rather than measure it (not aggregated).
_LABELS = ("seed", "slope_deg", "failure_time_s")
_RANGE = re.compile(r"^\s*(?P<start>[^.:\s][^:]*?)\s*\.\.\s*(?P<stop>[^:]+?)\s*(?::\s*(?P<step>.+?))?\s*$")


def _number(text: str):
    try:
        return int(text)
    except ValueError:
        return float(text)


def parse_range(text: str) -> list:
    """The values of ``START..STOP`` or ``START..STOP:STEP`` (both ends included, step 1 by default).

    Integers give integers (``1..5`` → 1, 2, 3, 4, 5); a float anywhere gives floats, each rounded to 12
    significant digits so that ``0..1:0.1`` ends at 1.0 exactly. Text that is not a range gives ``[text]``.

    Raises
    ------
    ValueError
        For a range whose ends or step are not numbers, a step ≤ 0, an end below the start, or more than
        :data:`MAX_RANGE` values.
    """
    match = _RANGE.match(text)
    if match is None:
        return [text]
    try:
        start, stop = _number(match["start"]), _number(match["stop"])
        step = _number(match["step"]) if match["step"] is not None else 1
    except ValueError:
        raise ValueError(f"'{text}' is not a range START..STOP or START..STOP:STEP of numbers") from None
    if not all(math.isfinite(value) for value in (start, stop, step)):
        raise ValueError(f"'{text}': the ends and the step must be finite")
    if step <= 0:
        raise ValueError(f"'{text}': the step must be > 0")
    if stop < start:
        raise ValueError(f"'{text}': the end {stop} is below the start {start}")
    count = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
    if count > MAX_RANGE:
        raise ValueError(f"'{text}': {count} values; at most {MAX_RANGE}")
    if all(isinstance(value, int) for value in (start, stop, step)):
        return list(range(start, stop + 1, step))
    return [float(f"{start + k * step:.12g}") for k in range(count)]


def expand_values(text: str) -> list[str]:
    """``--vary`` values: comma-separated items (:func:`~momaslope.runs.report.split_values`), each a
    value or a range (:func:`parse_range`), as the texts of ``key=value`` overrides."""
    values = []
    for item in split_values(text):
        values.extend(item if isinstance(value, str) else repr(value) for value in parse_range(item))
    return values


def parse_seeds(text: str) -> list[int]:
    """Seeds as ``1..100``, ``1,5,9``, ``1..10:3`` or a mix; each an integer in [0, 2**63 − 1], no repeats.

    Raises
    ------
    ValueError
        For anything else.
    """
    seeds = []
    for item in split_values(text):
        for value in parse_range(item):
            if isinstance(value, str):
                try:
                    value = int(value)
                except ValueError:
                    raise ValueError(f"'{item}' is not a seed (an integer) or a range of seeds such as 1..100") \
                        from None
            if not isinstance(value, int) or not 0 <= value <= 2**63 - 1:
                raise ValueError(f"'{item}': seeds are integers from 0 to 2**63 - 1")
            seeds.append(value)
    if not seeds:
        raise ValueError("no seeds given; e.g. 1..100")
    repeated = sorted({seed for seed in seeds if seeds.count(seed) > 1})
    if repeated:
        raise ValueError(f"seed(s) {', '.join(map(str, repeated[:5]))} given twice")
    return seeds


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


def run_montecarlo(load, seeds: list[int], out_dir: str | Path, *, controllers: list[str] | None = None,
                   variations: list[tuple[str, list[str]]] = (), client=None, resume: bool = False,
                   on_run=None, figures: bool = True) -> MonteCarlo:
    """Run the scenario for every controller × combination of ``variations`` × seed, aggregate per group.

    Parameters
    ----------
    load
        ``load(overrides)`` returns the validated scenario for a list of ``key=value`` overrides; every run
        is validated before anything runs.
    seeds
        The seeds of every group.
    out_dir
        Runs go to ``out_dir/<controller>/[<key>-<value>_...]/seed-<seed>/``; ``runs.csv``, ``montecarlo.csv``,
        ``montecarlo.json`` and, with ``figures``, ``montecarlo.png`` (and ``sweep.png`` with variations) next
        to them.
    controllers
        Controller names (``None``: the scenario's own).
    variations
        [(key, [value texts])], a Cartesian product, as for :func:`~momaslope.runs.report.run_sweep`.
    client, resume
        As for :func:`~momaslope.runs.batch.run_batch`.
    on_run
        ``on_run(row)`` as each run finishes (the row of ``runs.csv``).
    """
    from .batch import RunTask, run_batch
    out_dir = Path(out_dir)
    keys = [key for key, _ in variations]
    combinations = list(itertools.product(*[values for _, values in variations]))
    plan = []
    for controller in (controllers or [None]):
        for combination in combinations:
            for seed in seeds:
                extra = [f"{key}={value}" for key, value in zip(keys, combination)] + [f"seed={seed}"]
                if controller is not None:
                    extra.append(f'controller.name="{controller}"')
                scenario = load(extra)
                name = scenario.controller.name
                part = "_".join(_folder_part(f"{key}-{value}") for key, value in zip(keys, combination))
                folder = out_dir / _folder_part(name) / part / f"seed-{seed}" if part else \
                    out_dir / _folder_part(name) / f"seed-{seed}"
                plan.append(({"controller": name, **dict(zip(keys, combination)), "seed": seed},
                             RunTask(scenario, folder)))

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
        name = plan[0][1].scenario.name if plan else ""
        files.append(plot_boxes(out_dir / "montecarlo.png", rows, group_keys,
                                title=f"{name}: {len(seeds)} seeds per box"))
        if keys:
            files.append(plot_sweep(out_dir / "sweep.png", rows, keys[0], line_keys=["controller", *keys[1:]]))
    return MonteCarlo(runs=[{key: value for key, value in row.items() if key != "metrics"} for row in rows],
                      groups=groups, group_keys=group_keys, metrics=metrics, files=files)
