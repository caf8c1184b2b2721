"""The one place that sets Numba compilation flags for every kernel in ste-bench.

Why these flags (measured on the 2-core target machine; the numbers are in docs/performance.md,
and the lessons behind them in docs/design.md, section 8):

* ``error_model="numpy"``: Numba's default Python error model inserts a zero-division check on every
  ``/``, which blocks SIMD vectorisation of the particle loops.
* ``fastmath=True``: lets LLVM reassociate the reductions and fuse multiply-adds. Kernels that must be
  exactly reproducible across runs still are: fastmath changes results only between *builds*, never
  between two calls of the same compiled kernel on the same machine.
* ``cache=True``: compiled kernels are written next to the sources, so a worker process or a second
  CLI call does not pay the compile time again.  Caveat (measured): Numba checks only the *caller's*
  source file when it reuses a cached kernel, not the kernels it calls from other modules.  After
  editing a shared kernel (e.g. ``sim/_fastmath.py``) run ``make clean-cache``, or dependants keep the
  stale inlined copy and give different bits from a fresh build.
* ``nogil=True``: harmless for single-threaded use and lets a threaded caller overlap kernels.
"""

from __future__ import annotations

import numba

JIT_OPTIONS: dict = {"cache": True, "nogil": True, "fastmath": True, "error_model": "numpy"}


def njit(*args, **kwargs):
    """``numba.njit`` with the project's flags; ``kwargs`` override them for one kernel."""
    options = {**JIT_OPTIONS, **kwargs}
    if args and callable(args[0]):
        return numba.njit(**options)(args[0])
    return numba.njit(*args, **options)


def elementwise(scalar_fn, name: str):
    """An njit kernel ``name(x, out)``: ``out[i] = scalar_fn(x[i])`` for (N,) float64 arrays.

    The array form of a scalar inline kernel, for tests and benchmarks that compare it with a NumPy
    reference.  Not cached: the kernel closes over ``scalar_fn``, and Numba reuses a cached closure
    only while the captured function is unchanged, which it cannot check (see ``cache=True`` above).
    """

    def kernel(x, out):
        for i in range(x.shape[0]):
            out[i] = scalar_fn(x[i])

    kernel.__name__ = kernel.__qualname__ = name
    kernel.__doc__ = f"``out[i] = {scalar_fn.__name__}(x[i])`` for (N,) float64 arrays (tests and benchmarks)."
    return njit(kernel, cache=False)
