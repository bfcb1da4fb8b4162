"""The one jit decorator every bdpt kernel is compiled with.

The same options as lowdisc's (bdpt may not import lowdisc's private modules): kernels
are cached on disk, use NumPy's error model (no Python exceptions from inside loops:
inputs are validated before a kernel is called) and release the GIL, so the renderer
runs one kernel on two halves of a batch from two Python threads.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["bind", "jit"]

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
