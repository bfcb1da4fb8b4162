"""The one jit decorator every lowdisc kernel is compiled with, and how kernels are written.

Kernels are cached on disk (a cold cache costs a compile once per machine), use
NumPy's error model (no Python exceptions from inside loops: inputs are validated
before a kernel is called) and release the GIL so callers can thread them.

Start-up is part of a kernel's cost: a new user's first call compiles it, and what
LLVM is handed, not Numba's fixed cost, decides how long that takes
(``benchmarks/startup.py`` measures every public entry point). The rules:

1. **No** ``parallel=True``. A kernel is serial and fills the rows ``lo:hi`` it is
   given; :func:`lowdisc._threads.run_chunks` threads it. Parfor lowering outlines
   every ``prange`` body into a gufunc compiled beside the kernel, and a warm load of
   a parallel kernel still starts a threading layer.
2. **No** ``inline="always"`` beyond a few lines (a hash step, a clamp). Numba inlines
   such a body into every call site before typing, so a large one is typed, lowered and
   optimised once per site; an ordinary call is compiled once and LLVM still inlines it
   where that pays.
3. **One kernel per mode.** A kernel holding every mode behind a runtime switch compiles
   them all on a call that needs one; dispatch in Python and compile only what is asked
   for.
4. **One signature.** Each distinct tuple of argument types compiles the kernel again:
   the Python side hands kernels C-contiguous arrays of fixed dtypes and int64 / uint64
   scalars, never a mix of Python ints and NumPy scalars for one argument.
"""

from __future__ import annotations

import numba

__all__ = ["jit"]

_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)


def jit(func=None, *, parallel: bool = False, inline: str = "never"):
    """Compile ``func`` with the project's fixed options.

    Usable bare (``@jit``) or with arguments (``@jit(parallel=True)``).
    """

    def wrap(f):
        return numba.njit(parallel=parallel, inline=inline, **_OPTIONS)(f)

    return wrap if func is None else wrap(func)
