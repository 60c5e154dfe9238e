"""Writing a run's files: ``timeseries.csv``, ``metrics.json``, ``scenario.toml`` and the figures.

Files are written into a staging folder inside the output folder and moved into place at the end, so a
run that fails before it starts leaves the folder as it was, and nothing else in it is touched.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..sim.simulator import Result

__all__ = ["OutputFolder", "write_timeseries", "write_metrics", "TIMESERIES", "METRICS", "SCENARIO"]

TIMESERIES, METRICS, SCENARIO = "timeseries.csv", "metrics.json", "scenario.toml"


class OutputFolder:
    """A run's output folder with a private staging area; :meth:`commit` moves staged files into place."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self.staging = Path(tempfile.mkdtemp(prefix=".momaslope-partial-", dir=self.path))
        except OSError as exc:
            raise OSError(f"output folder {self.path}: cannot be written ({exc.strerror or exc})") from None

    def file(self, name: str) -> Path:
        return self.staging / name

    def commit(self) -> list[Path]:
        """Move every staged file into the folder (replacing files of the same name only); return them."""
        moved = []
        for item in sorted(self.staging.iterdir()):
            target = self.path / item.name
            os.replace(item, target)
            moved.append(target)
        self.discard()
        return moved

    def discard(self) -> None:
        shutil.rmtree(self.staging, ignore_errors=True)


def write_timeseries(path: Path, result: Result) -> None:
    """Every logged signal, one named column each, time in column ``t``; 17 significant digits."""
    names = list(result.columns)
    names.remove("t")
    names.insert(0, "t")
    data = np.column_stack([result.columns[name] for name in names]) if result.time.size else \
        np.zeros((0, len(names)))
    np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.17g")


def _jsonable(value):
    if isinstance(value, dict):
        return {key: _jsonable(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(item) for item in value]
    if isinstance(value, (np.floating, float)):
        return None if not math.isfinite(float(value)) else float(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def write_metrics(path: Path, metrics: dict) -> None:
    path.write_text(json.dumps(_jsonable(metrics), indent=2, allow_nan=False) + "\n")
