"""Lazy package namespaces: a package's public names imported from their modules on first use (PEP 562).

``import momaslope`` (or ``momaslope.sim``) then loads neither Pinocchio, Numba nor MuJoCo; the command line
starts in the time of its own imports. Every package ``__init__`` declares ``{name: module}`` once and gets
its ``__getattr__`` and ``__dir__`` here.
"""

from __future__ import annotations

import contextlib
import importlib
import threading

__all__ = ["lazy_exports", "in_background"]


def in_background(function, *, name: str) -> threading.Thread:
    """Call ``function()`` in a daemon thread (started, and returned for ``join``): work this process needs
    later (imports, fonts) done while its main thread waits in code that releases the GIL (the compiled
    loops' kernels) or on other processes (a cluster's workers). An exception is dropped: the main thread's
    own later call (the real import) raises it where the user sees it."""

    def call():
        with contextlib.suppress(Exception):
            function()
    thread = threading.Thread(target=call, name=name, daemon=True)
    thread.start()
    return thread


def lazy_exports(package: str, exports: dict[str, str]):
    """(``__getattr__``, ``__dir__``) for ``package`` whose names ``exports`` maps to their modules (absolute, or
    relative to ``package`` when they start with a dot)."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str):
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *exports})

    return __getattr__, __dir__
