"""Writing a run's files: ``timeseries.csv``, ``metrics.json``, ``scenario.toml`` and the figures.

Files are written into a staging folder inside the output folder and moved into place at the end, so a
run that fails before it starts (or a disk that fills while writing) leaves the folder as it was, and nothing
else in it is touched. A lock file (``.momaslope.lock``, held with ``flock`` while the folder is open) makes a
second run into the same folder at the same time fail at once with one line instead of interleaving.
"""

from __future__ import annotations

import errno
import fcntl
import json
import math
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from ..sim.result import Result

__all__ = ["OutputFolder", "FolderLock", "FolderBusy", "write_timeseries", "write_metrics", "write_text_atomic",
           "TIMESERIES", "METRICS", "SCENARIO", "LOCK", "ANIMATION"]

TIMESERIES, METRICS, SCENARIO, LOCK = "timeseries.csv", "metrics.json", "scenario.toml", ".momaslope.lock"
#: The 3-D animation a run folder may hold (``momaslope animate``, :mod:`momaslope.viz`).
ANIMATION = "animation.html"


class FolderBusy(OSError):
    """Another momaslope process is writing into the folder (it holds the lock)."""


class FolderLock:
    """An exclusive, non-blocking ``flock`` on ``<folder>/.momaslope.lock``; released (and the file removed) by
    :meth:`release`, or by the kernel if the process dies.

    Raises
    ------
    FolderBusy
        If another process holds the lock on that folder.
    """

    def __init__(self, folder: str | Path):
        self.path = Path(folder) / LOCK
        self._fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            os.close(self._fd)
            self._fd = None
            if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise FolderBusy(f"output folder {folder}: another momaslope run is writing into it "
                                 f"(lock {self.path}); wait for it or choose another --out") from None
            raise
        os.ftruncate(self._fd, 0)
        os.write(self._fd, f"{os.getpid()}\n".encode())

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)
        finally:
            os.close(self._fd)  # closing releases the flock
            self._fd = None


class OutputFolder:
    """A run's output folder with a private staging area; :meth:`commit` moves staged files into place."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self.lock = FolderLock(self.path)
        except FolderBusy:
            raise
        except OSError as exc:
            raise OSError(f"output folder {self.path}: cannot be written ({exc.strerror or exc})") from None
        try:
            self.staging = Path(tempfile.mkdtemp(prefix=".momaslope-partial-", dir=self.path))
        except OSError as exc:
            self.lock.release()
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
        """Remove the staging folder and release the lock (the folder's other files are untouched)."""
        shutil.rmtree(self.staging, ignore_errors=True)
        self.lock.release()

    @contextmanager
    def staged(self):
        """Write into the staging area within the block (which ends with :meth:`commit`); on any error the
        staging is discarded, so nothing the folder held is changed, and an OSError becomes one that names the
        folder (:class:`FolderBusy` passes as it is)."""
        try:
            yield self
        except OSError as exc:  # e.g. the disk filled while writing
            self.discard()
            if isinstance(exc, FolderBusy):
                raise
            raise OSError(f"output folder {self.path}: cannot be written ({exc.strerror or exc}); "
                          f"nothing was changed in it") from None
        except BaseException:
            self.discard()
            raise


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


def write_text_atomic(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file next to ``path`` and rename it over ``path``: a reader (or a full
    disk, or a signal) never sees a half-written file."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(handle, "w") as stream:
            stream.write(text)
        os.replace(temporary, path)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise


def write_metrics(path: Path, metrics: dict) -> None:
    """``metrics`` as JSON (non-finite numbers as null), written atomically."""
    write_text_atomic(path, json.dumps(_jsonable(metrics), indent=2, allow_nan=False) + "\n")
