"""The one decorator of the hot-path Numba kernels: ``numba.njit(cache=True, _nrt=False)``.

Why: Numba's runtime (NRT) reference-counts the arrays a compiled function receives — an atomic increment
at its entry and a decrement at its exit for every array argument, including each array inside a
namedtuple argument. The kernels of one control step take many arrays (the law alone ~30, counting the
:class:`~momaslope.control.law.CompiledLaw` and its workspace), so these atomic operations, not the
arithmetic, were most of their cost: the law step took 0.88 µs, of which 0.48 µs were its own entry and
exit counts (benchmarks/results/loop_parts*.txt). A kernel compiled without NRT borrows its arrays from the
caller, which owns them for the duration of the call, and counts nothing; its arithmetic is unchanged, so
its results are bit-identical.

A function decorated with :func:`kernel` must

* allocate nothing (``np.empty`` & co., ``.copy()``, array expressions): without NRT these do not compile,
  so a violation fails at the first call;
* return no array, nor a tuple holding one: an NRT caller would release a reference the kernel never took
  (tested for every kernel in ``tests/test_jit.py``, which reads the compiled return types). Outputs are
  written into caller-owned arrays; Python wrappers return those.

Kernels may call functions that allocate (scratch arrays, LAPACK) if those are decorated with
:func:`allocating`: a compiled function whose ``_nrt`` is not set inherits its caller's, so an ordinary
``njit`` function called from a kernel would be compiled without NRT and fail to allocate.

Both decorators also guard Numba's on-disk cache against stale code. Numba invalidates a cached function
when its own source file changes, not when a function it calls, defined in another file, does (a cached
caller keeps the old callee compiled into it: numba PRs #8396, #9563). After a ``git pull`` that changes
only ``model/compiled/kinematics.py`` an editable install would run the compiled loop with the old plant. So
each cache folder holds a stamp of the whole package's sources (path, size and modification time of every
``.py`` file); when the stamp differs, that folder's cache files are deleted before anything loads them,
and the next run recompiles (tens of seconds, as after an install).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from numba import njit

__all__ = ["kernel", "allocating", "KERNELS", "sources_fingerprint", "clear_stale_cache"]

PACKAGE = Path(__file__).resolve().parent
STAMP_NAME = "momaslope-sources.stamp"
_fingerprint: str | None = None
_checked_folders: set[str] = set()


def sources_fingerprint(package: Path = PACKAGE) -> str:
    """SHA-1 of the relative path, size and modification time (ns) of every ``.py`` file under ``package``."""
    digest = hashlib.sha1()
    for path in sorted(package.rglob("*.py")):
        status = path.stat()
        digest.update(f"{path.relative_to(package)}:{status.st_size}:{status.st_mtime_ns}\n".encode())
    return digest.hexdigest()


def clear_stale_cache(folder: Path, fingerprint: str) -> int:
    """Delete Numba's cache files (``*.nbi``, ``*.nbc``) in ``folder`` unless its stamp file holds
    ``fingerprint``, then write the stamp; returns how many files were deleted. A folder that cannot be
    written is left alone (Numba does not cache there either)."""
    folder = Path(folder)
    stamp = folder / STAMP_NAME
    try:
        if stamp.is_file() and stamp.read_text() == fingerprint:
            return 0
        removed = 0
        if folder.is_dir():
            for path in [*folder.glob("*.nbi"), *folder.glob("*.nbc")]:
                path.unlink(missing_ok=True)
                removed += 1
        folder.mkdir(parents=True, exist_ok=True)
        stamp.write_text(fingerprint)
        return removed
    except OSError:
        return 0


def _guard_cache(dispatcher) -> None:
    """Clear the dispatcher's cache folder once per process if the package's sources changed since it was
    written (module docstring)."""
    global _fingerprint
    folder = getattr(getattr(dispatcher, "_cache", None), "_cache_path", None)
    if folder is None or folder in _checked_folders:
        return
    if _fingerprint is None:
        _fingerprint = sources_fingerprint()
    clear_stale_cache(Path(folder), _fingerprint)
    _checked_folders.add(folder)

#: Every dispatcher made by :func:`kernel`, in definition order (for the return-type test).
KERNELS: list = []


def kernel(function=None, **options):
    """``njit(cache=True, _nrt=False, **options)``: a hot-path kernel that allocates nothing and returns no
    array (module docstring). Use as ``@kernel`` or ``@kernel(error_model="numpy", ...)``."""
    def decorate(python_function):
        dispatcher = njit(cache=True, _nrt=False, **options)(python_function)
        _guard_cache(dispatcher)
        KERNELS.append(dispatcher)
        return dispatcher
    return decorate if function is None else decorate(function)


def allocating(function=None, **options):
    """``njit(cache=True, _nrt=True, **options)``: a compiled function that allocates (and may return arrays),
    with reference counting on even when a :func:`kernel` calls it."""
    def decorate(python_function):
        dispatcher = njit(cache=True, _nrt=True, **options)(python_function)
        _guard_cache(dispatcher)
        return dispatcher
    return decorate if function is None else decorate(function)
