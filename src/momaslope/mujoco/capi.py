"""MuJoCo's C functions for compiled code: ``mj_step1`` and ``mj_step2`` of the ``libmujoco`` the ``mujoco``
wheel ships, as ctypes function pointers that a Numba kernel calls in nopython mode.

The Python bindings' ``MjModel`` and ``MjData`` wrap C structs whose addresses they give as ``_address``; their
arrays (``data.qpos``, ``data.ctrl``, ``data.xfrc_applied``, ...) are NumPy views onto that struct's memory,
allocated once when the ``MjData`` is made. A kernel that receives the views and the two addresses can read the
state, write the inputs and step MuJoCo without returning to Python (:mod:`momaslope.sim.mujoco_loop`).

ABI: the functions are declared with ``size_t`` arguments (an ``mjModel*`` and an ``mjData*`` are pointer-sized
integers in every calling convention MuJoCo supports), so Numba passes the addresses as plain integers. The
library is the file next to the bindings' own extension modules: the dynamic loader returns the same, already
loaded image, so the kernel's calls share MuJoCo's global state (its callbacks, its error handler) with the
bindings. A MuJoCo *error* (not a warning) inside a kernel's call cannot be turned into a Python exception;
the contact model's three contacts stay far from MuJoCo's buffer limits, where such errors come from.
"""

from __future__ import annotations

import ctypes
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

from .._extras import require

__all__ = ["MujocoFunctions", "LIBRARY_PATTERNS", "library_path", "functions", "addresses"]

#: The library's file name patterns, per platform (Linux, macOS, Windows).
#: The file names of MuJoCo's shared library in the ``mujoco`` package, by platform.
LIBRARY_PATTERNS = ("libmujoco.so*", "libmujoco*.dylib", "mujoco.dll")


class MujocoFunctions(NamedTuple):
    """``mj_step1(m, d)`` (positions and velocities: kinematics, contacts, the constraint rows) and
    ``mj_step2(m, d)`` (actuation, acceleration, constraint forces, noslip, integration): together one
    ``mj_step`` with the Euler integrator, with the inputs set in between from state-fresh kinematics."""

    step1: object
    step2: object


def library_path() -> Path:
    """The ``libmujoco`` file of the installed ``mujoco`` package.

    Raises
    ------
    FileNotFoundError
        If the package holds no file matching :data:`LIBRARY_PATTERNS`.
    """
    require("mujoco", "the compiled MuJoCo loop")
    import mujoco
    folder = Path(mujoco.__file__).resolve().parent
    for pattern in LIBRARY_PATTERNS:
        found = sorted(folder.glob(pattern))
        if found:
            return found[-1]
    raise FileNotFoundError(f"no MuJoCo library ({', '.join(LIBRARY_PATTERNS)}) in {folder}")


@lru_cache(maxsize=1)
def functions() -> MujocoFunctions:
    """The ctypes function pointers of :class:`MujocoFunctions` (loaded once per process)."""
    library = ctypes.CDLL(str(library_path()))
    found = []
    for name in MujocoFunctions._fields:
        function = getattr(library, f"mj_{name}")
        function.argtypes = [ctypes.c_size_t, ctypes.c_size_t]  # const mjModel*, mjData*
        function.restype = None
        found.append(function)
    return MujocoFunctions(*found)


def addresses(model, data) -> tuple[int, int]:
    """The C addresses of an ``mujoco.MjModel`` and its ``mujoco.MjData`` (the bindings' ``_address``)."""
    return int(model._address), int(data._address)
