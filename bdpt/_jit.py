"""The one jit decorator every bdpt kernel is compiled with.

The same options as lowdisc's (bdpt may not import lowdisc's private modules): kernels
are cached on disk, use NumPy's error model (no Python exceptions from inside loops:
inputs are validated before a kernel is called) and release the GIL, so the renderer
runs one kernel on two halves of a batch from two Python threads.

Numba checks a cached kernel against its own source file only, while a kernel's compiled
code holds every kernel it calls, from other modules too: the renderer's one-call chunk
(:func:`bdpt.wavefront.trace_chunk`) holds nearly all of them. So a bdpt kernel's cache
is also stamped with a digest of all of bdpt's modules (:class:`_PackageStampLocator`),
and an edit to any of them compiles the kernels again rather than running stale code.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

import numba
import numpy as np
from numba.core.caching import CacheImpl

__all__ = ["bind", "jit"]

_PACKAGE = Path(__file__).resolve().parent


@functools.cache
def _package_digest(stamps) -> str:
    """SHA-256 of the package's modules (``stamps``: their paths, mtimes and sizes, so
    that an edit while the process runs is hashed anew)."""
    h = hashlib.sha256()
    for path, _, _ in stamps:
        h.update(Path(path).name.encode())
        h.update(Path(path).read_bytes())
    return h.hexdigest()


def package_stamp() -> str:
    """The digest of bdpt's own modules (the top-level ones, where every kernel is)."""
    stats = ((str(f), f.stat()) for f in sorted(_PACKAGE.glob("*.py")))
    return _package_digest(tuple((f, st.st_mtime_ns, st.st_size) for f, st in stats))


class _PackageStampLocator:
    """The cache locator Numba would pick for a bdpt kernel, with :func:`package_stamp`
    added to the source file's own stamp (any other function: none, left to Numba)."""

    def __init__(self, inner):
        self._inner = inner

    @classmethod
    def from_function(cls, py_func, py_file):
        if Path(py_file).resolve().parent != _PACKAGE:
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

_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)

#: (kernel, type key of its arguments) -> the compiled function :func:`bind` gave
_BOUND: dict = {}


def jit(func=None, *, parallel: bool = False, inline: str = "never"):
    """Compile ``func`` with the project's fixed options.

    Usable bare (``@jit``) or with arguments (``@jit(inline="always")``).
    """

    def wrap(f):
        return numba.njit(parallel=parallel, inline=inline, **_OPTIONS)(f)

    return wrap if func is None else wrap(func)


def type_key(value):
    """A hashable key of what Numba's type of ``value`` depends on, or None for a value it
    does not cover: equal keys mean equal Numba types.

    An array's type is its dtype, dimensions, layout (C, F or any), whether it is
    read-only and whether it is aligned (``numba.typeof``); a tuple's is its class and
    its items' types; a Python int's is int64 when its magnitude has fewer than 64 bits
    (Numba types a larger one otherwise, or not at all). Computing it takes microseconds
    where ``typeof`` takes hundreds for a namedtuple of arrays.
    """
    if isinstance(value, np.ndarray):
        flags = value.flags
        layout = "C" if flags.c_contiguous else "F" if flags.f_contiguous else "A"
        return type(value), value.dtype, value.ndim, layout, flags.writeable, flags.aligned
    if isinstance(value, tuple):
        items = tuple(type_key(v) for v in value)
        return None if None in items else (type(value), items)
    kind = type(value)
    if kind is bool or kind is float:
        return kind
    if kind is int:
        return kind if value.bit_length() < 64 else None
    if isinstance(value, np.number | np.bool_):
        return np.generic, value.dtype
    return None


def bind(kernel, *args):
    """The compiled function ``kernel`` runs for arguments of the types of ``args``
    (compiled, or loaded from the cache, if it is not yet).

    A call through the dispatcher types every argument anew, and a namedtuple of arrays
    is typed element by element in Python: about 10 µs for a call of
    :func:`bdpt.subpaths.step`, with the GIL held. The renderer calls each kernel with
    arguments of the same types thousands of times a render, so it binds each kernel
    once; the function returned must be called with arguments of exactly those types
    (it does not check them). Bindings are kept, by :func:`type_key`, so that each
    render does not type its arguments again (half a millisecond a kernel).
    """
    key = type_key(args)
    entry = None if key is None else _BOUND.get((kernel, key))
    if entry is None:
        entry = kernel.compile(tuple(kernel.typeof_pyval(a) for a in args))
        if key is not None:
            _BOUND[kernel, key] = entry
    return entry
