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
5. **Helpers have no Python entry point.** Every function Python may call gets a CPython
   wrapper (and a cfunc wrapper) that unboxes its arguments, compiled and optimised with
   it; a helper only kernels call is ``@jit(python=False)``. A 10-argument helper of a
   few lines cost 0.31 s of CPU to compile with them and 0.23 s without.

The on-disk cache is checked against the whole package, not one file. Numba keys a
cached kernel on its own source file's modification time and size, while its compiled
code holds every kernel and overload it calls, from other modules too (the radical
inverses' digit permutations live in :mod:`lowdisc._radical_digits`, their kernels in
:mod:`lowdisc._radical`): an edit to a callee's module alone would leave the caller's
stale code in use. So every lowdisc kernel's cache stamp also holds a digest of all of
lowdisc's modules (:class:`_PackageStampLocator`); an installed release never changes,
so only an edit or an upgrade compiles again. (bdpt's kernels have the same locator and
helper dispatcher in :mod:`bdpt._jit`, kept apart because bdpt uses only lowdisc's public
names.)
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numba
from numba.core.caching import CacheImpl
from numba.core.registry import CPUDispatcher

__all__ = ["jit", "package_stamp"]

_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)
_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def _digest(stamps: tuple) -> str:
    """SHA-256 of the files of ``stamps`` (path, mtime, size: a file edited while the
    process runs is read anew), named by their paths inside the package."""
    h = hashlib.sha256()
    for path, _, _ in stamps:
        h.update(str(Path(path).relative_to(_PACKAGE)).encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def package_stamp() -> str:
    """The digest of every module of lowdisc, subpackages included."""
    files = sorted(_PACKAGE.rglob("*.py"))
    return _digest(tuple((str(f), st.st_mtime_ns, st.st_size)
                         for f, st in ((f, f.stat()) for f in files)))


class _PackageStampLocator:
    """The cache locator Numba would choose for a lowdisc kernel, with
    :func:`package_stamp` added to its source file's own stamp; for any function outside
    lowdisc, none (Numba's own are used)."""

    def __init__(self, inner) -> None:
        self._inner = inner

    @classmethod
    def from_function(cls, py_func, py_file):
        if _PACKAGE not in Path(py_file).resolve().parents:
            return None
        for other in CacheImpl._locator_classes:
            if other is not cls:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
        return None

    def ensure_cache_path(self):
        return self._inner.ensure_cache_path()

    def get_cache_path(self):
        return self._inner.get_cache_path()

    def get_source_stamp(self):
        return self._inner.get_source_stamp(), package_stamp()

    def get_disambiguator(self):
        return self._inner.get_disambiguator()


if _PackageStampLocator not in CacheImpl._locator_classes:
    CacheImpl._locator_classes.insert(0, _PackageStampLocator)


class _HelperDispatcher(CPUDispatcher):
    """A kernel compiled without its CPython and cfunc wrappers (rule 5): kernels call it,
    Python may not."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__qualname__} is a helper of lowdisc's kernels, "
                        "compiled without a Python entry point: call it from a kernel")


def jit(func=None, *, parallel: bool = False, inline: str = "never", python: bool = True):
    """Compile ``func`` with the project's fixed options.

    Usable bare (``@jit``) or with arguments (``@jit(parallel=True)``). ``python=False``
    is for a helper only other kernels call (rule 5): no wrappers are built, and a call
    from Python raises TypeError.
    """

    def wrap(f):
        if python or numba.config.DISABLE_JIT:
            return numba.njit(parallel=parallel, inline=inline, **_OPTIONS)(f)
        options = dict(_OPTIONS)
        cache = options.pop("cache")
        disp = _HelperDispatcher(py_func=f, locals={}, targetoptions=dict(
            options, nopython=True, boundscheck=None, parallel=parallel, inline=inline,
            no_cpython_wrapper=True, no_cfunc_wrapper=True))
        if cache:
            disp.enable_caching()
        return disp

    return wrap if func is None else wrap(func)
