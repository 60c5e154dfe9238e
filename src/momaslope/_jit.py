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
"""

from __future__ import annotations

from numba import njit

__all__ = ["kernel", "allocating", "KERNELS"]

#: Every dispatcher made by :func:`kernel`, in definition order (for the return-type test).
KERNELS: list = []


def kernel(function=None, **options):
    """``njit(cache=True, _nrt=False, **options)``: a hot-path kernel that allocates nothing and returns no
    array (module docstring). Use as ``@kernel`` or ``@kernel(error_model="numpy", ...)``."""
    def decorate(python_function):
        dispatcher = njit(cache=True, _nrt=False, **options)(python_function)
        KERNELS.append(dispatcher)
        return dispatcher
    return decorate if function is None else decorate(function)


def allocating(function=None, **options):
    """``njit(cache=True, _nrt=True, **options)``: a compiled function that allocates (and may return arrays),
    with reference counting on even when a :func:`kernel` calls it."""
    def decorate(python_function):
        return njit(cache=True, _nrt=True, **options)(python_function)
    return decorate if function is None else decorate(function)
