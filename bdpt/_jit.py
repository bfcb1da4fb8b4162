"""The one jit decorator every bdpt kernel is compiled with.

The same options as lowdisc's (bdpt may not import lowdisc's private modules): kernels
are cached on disk, use NumPy's error model (no Python exceptions from inside loops:
inputs are validated before a kernel is called) and release the GIL, so the renderer
runs one kernel on two halves of a batch from two Python threads.
"""

from __future__ import annotations

import numba

__all__ = ["bind", "jit"]

_OPTIONS = dict(cache=True, error_model="numpy", nogil=True)


def jit(func=None, *, parallel: bool = False, inline: str = "never"):
    """Compile ``func`` with the project's fixed options.

    Usable bare (``@jit``) or with arguments (``@jit(inline="always")``).
    """

    def wrap(f):
        return numba.njit(parallel=parallel, inline=inline, **_OPTIONS)(f)

    return wrap if func is None else wrap(func)


def bind(kernel, *args):
    """The compiled function ``kernel`` runs for arguments of the types of ``args``
    (compiled, or loaded from the cache, if it is not yet).

    A call through the dispatcher types every argument anew, and a namedtuple of arrays
    is typed element by element in Python: about 10 µs for a call of
    :func:`bdpt.subpaths.step`, with the GIL held. The renderer calls each kernel with
    arguments of the same types thousands of times a render, so it binds each kernel
    once; the function returned must be called with arguments of exactly those types
    (it does not check them).
    """
    return kernel.compile(tuple(kernel.typeof_pyval(a) for a in args))
