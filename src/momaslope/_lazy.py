"""Lazy package namespaces: a package's public names imported from their modules on first use (PEP 562).

``import momaslope`` (or ``momaslope.sim``) then loads neither Pinocchio, Numba nor MuJoCo; the command line
starts in the time of its own imports. Every package ``__init__`` declares ``{name: module}`` once and gets
its ``__getattr__`` and ``__dir__`` here.
"""

from __future__ import annotations

import importlib

__all__ = ["lazy_exports"]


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
