"""Counter-based randomness: every random number is a hash of a key and indices.

A value therefore depends only on ``(key, indices)``, never on batch size, call order
or thread count. The mixer is the 64-bit finaliser of Stafford's "Mix13" (the one
SplitMix64 uses); chaining it over the indices gives a hash whose outputs pass the
usual avalanche tests [1]_.

Kernels here are building blocks for other kernels; they take and return ``uint64``.
Numba promotes ``uint64 op int64`` to float64, so every integer is cast explicitly.

References
----------
.. [1] D. Stafford, "Better bit mixing — improving on MurmurHash3's 64-bit finalizer",
   2011. G. Steele, D. Lea, C. Flood, "Fast splittable pseudorandom number
   generators", OOPSLA 2014.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


@jit(inline="always")
def mix64(x):
    """Stafford's Mix13 finaliser: a bijection of uint64 with full avalanche."""
    z = np.uint64(x)
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@jit(inline="always")
def hash2(key, a):
    """Hash of a key and one index."""
    return mix64(np.uint64(key) ^ mix64(np.uint64(a) * _GOLDEN + _GOLDEN))


def hash2_array(key, a) -> np.ndarray:
    """:func:`hash2` of ``key`` and each of the integers ``a``, in NumPy (the same bits,
    for the few keys Python code derives: no kernel is compiled for them)."""
    a = np.asarray(a).astype(np.uint64).reshape(-1)  # two's complement, as the kernels cast
    return _mix64_array(np.uint64(key) ^ _mix64_array(a * _GOLDEN + _GOLDEN))


def _mix64_array(z: np.ndarray) -> np.ndarray:
    # uint64 array arithmetic wraps modulo 2**64, as the kernels' does
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@jit(inline="always")
def hash3(key, a, b):
    """Hash of a key and two indices."""
    return mix64(hash2(key, a) ^ mix64(np.uint64(b) + _GOLDEN))


@jit(inline="always")
def hash4(key, a, b, c):
    """Hash of a key and three indices."""
    return mix64(hash3(key, a, b) ^ mix64(np.uint64(c) * _M2 + _GOLDEN))


@jit(inline="always")
def to_unit(h):
    """The top 53 bits of ``h`` as a float in [0, 1) (exactly representable)."""
    return np.float64(np.uint64(h) >> _S11) * _TWO_M53


@jit(inline="always")
def bounded(h, n):
    """A value in [0, n) from hash ``h`` (Lemire's multiply-shift, bias < n / 2**53)."""
    return np.int64(to_unit(h) * n)


@jit(inline="always")
def permute(i, n, key):
    """Position of ``i`` under a keyed pseudo-random permutation of {0, ..., n-1}.

    Kensler's hashed permutation (Pixar TM 13-01, 2013), as in Mitsuba's
    ``permute_kensler``: an invertible hash on the next power of two, cycle-walking
    until the image falls below ``n``. Costs O(1) expected time and no memory, so a
    permutation of any size can be evaluated at a single point.
    """
    n = np.uint32(n)
    if n <= np.uint32(1):
        return np.int64(0)
    i = np.uint32(i)
    w = np.uint32(n - np.uint32(1))
    w |= w >> np.uint32(1)
    w |= w >> np.uint32(2)
    w |= w >> np.uint32(4)
    w |= w >> np.uint32(8)
    w |= w >> np.uint32(16)
    s = np.uint32(np.uint64(key) & np.uint64(0xFFFFFFFF))
    s2 = np.uint32(np.uint64(key) >> np.uint64(32))
    while True:
        i ^= s
        i *= np.uint32(0xE170893D)
        i ^= s2
        i ^= (i & w) >> np.uint32(4)
        i ^= s >> np.uint32(8)
        i *= np.uint32(0x0929EB3F)
        i ^= s >> np.uint32(23)
        i ^= (i & w) >> np.uint32(1)
        i *= np.uint32(1) | (s >> np.uint32(27))
        i *= np.uint32(0x6935FA69)
        i ^= (i & w) >> np.uint32(11)
        i *= np.uint32(0x74DCB303)
        i ^= (i & w) >> np.uint32(2)
        i *= np.uint32(0x9E501CC3)
        i ^= (i & w) >> np.uint32(2)
        i *= np.uint32(0xC860A3DF)
        i &= w
        i ^= i >> np.uint32(5)
        if i < n:
            break
    return np.int64((i + s) % n)
