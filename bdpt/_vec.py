"""Three-vectors as tuples of floats for the kernels (no allocation inside loops)."""

from __future__ import annotations

import math

from ._jit import jit

__all__ = ["add", "cross", "dot", "length", "load", "madd", "mul", "normalize", "scale",
           "sub", "frame", "to_world"]


@jit(inline="always")
def load(a, i):
    """Row ``i`` of an ``(n, 3)`` array as a tuple."""
    return (a[i, 0], a[i, 1], a[i, 2])


@jit(inline="always")
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jit(inline="always")
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jit(inline="always")
def mul(a, b):
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


@jit(inline="always")
def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@jit(inline="always")
def madd(a, b, s):
    """``a + s b``."""
    return (a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2])


@jit(inline="always")
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit(inline="always")
def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit(inline="always")
def length(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@jit(inline="always")
def normalize(a):
    inv = 1.0 / math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    return (a[0] * inv, a[1] * inv, a[2] * inv)


@jit(inline="always")
def frame(n):
    """Two unit tangents completing unit ``n`` to an orthonormal basis.

    Duff et al., "Building an orthonormal basis, revisited", JCGT 6(1), 2017: branch-free
    apart from the sign, and continuous away from n_z = -1.
    """
    sign = 1.0 if n[2] >= 0.0 else -1.0
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    t = (1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0])
    u = (b, sign + n[1] * n[1] * a, -n[1])
    return t, u


@jit(inline="always")
def to_world(local, n):
    """``local`` given in the frame (t, u, n) of :func:`frame`, in world coordinates."""
    t, u = frame(n)
    return (local[0] * t[0] + local[1] * u[0] + local[2] * n[0],
            local[0] * t[1] + local[1] * u[1] + local[2] * n[1],
            local[0] * t[2] + local[1] * u[2] + local[2] * n[2])
