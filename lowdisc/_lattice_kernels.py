"""Kernels for rank-1 lattices and the component-by-component search."""

from __future__ import annotations

import numpy as np
from numba import prange

from ._jit import jit
from ._ratio import int_ratio

_CHUNK = 4096
# Below this many columns a row is too short for the row loop to vectorise, so columns
# are filled two at a time, down runs of _RUN rows.
_NARROW = 8
_RUN = 512


@jit(parallel=True)
def rank1_rows(n, z, out):
    """out[i, j] = {i z_j / n} for i < out.shape[0] (``n <= 2**31``, ``0 <= z_j < n``).

    Numerators advance by integer addition (``k + z_j``, less ``n`` past ``n``); each
    quotient is the correctly rounded ``k / n`` (:func:`lowdisc._ratio.int_ratio`).
    """
    rows, d = out.shape
    n_f = float(n)
    inv_n = 1.0 / n_f
    narrow = d < _NARROW
    # step[j, l] = l z_j mod n, so a run's numerators are (start + step) mod n.
    step = np.empty((d if narrow else 0, _RUN + 1), np.int64)
    for j in range(step.shape[0]):
        v = 0
        for l in range(_RUN + 1):
            step[j, l] = v
            v += z[j]
            if v >= n:
                v -= n
    for c in prange((rows + _CHUNK - 1) // _CHUNK):
        r0 = c * _CHUNK
        r1 = min(rows, r0 + _CHUNK)
        x = np.empty(d, np.int64)
        for j in range(d):
            x[j] = (r0 * z[j]) % n  # r0 < 2**31 and z[j] < 2**31: no overflow
        if narrow:
            for t0 in range(r0, r1, _RUN):
                _narrow_run(n, n_f, inv_n, step, x, out, t0, min(_RUN, r1 - t0))
        else:
            for i in range(r0, r1):
                for j in range(d):
                    out[i, j] = int_ratio(x[j], n_f, inv_n)
                    y = x[j] + z[j]
                    x[j] = y - n if y >= n else y


@jit(inline="always")
def _narrow_run(n, n_f, inv_n, step, x, out, t0, m):
    """Rows ``t0 .. t0 + m - 1`` of a lattice with few columns, two columns per pass (so
    the stores of a pass fill whole 16-byte pairs when d = 2), then advance ``x``."""
    d = x.size
    ut = np.uint64(t0)
    for j in range(0, d - 1, 2):
        a = x[j]
        b = x[j + 1]
        uj = np.uint64(j)
        uj1 = uj + np.uint64(1)
        for l in range(np.uint64(m)):
            u = a + step[uj, l]
            v = b + step[uj1, l]
            u = u - n if u >= n else u
            v = v - n if v >= n else v
            out[ut + l, uj] = int_ratio(u, n_f, inv_n)
            out[ut + l, uj1] = int_ratio(v, n_f, inv_n)
    if d % 2:
        a = x[d - 1]
        uj = np.uint64(d - 1)
        for l in range(np.uint64(m)):
            u = a + step[uj, l]
            u = u - n if u >= n else u
            out[ut + l, uj] = int_ratio(u, n_f, inv_n)
    for j in range(d):
        y = x[j] + step[j, m]
        x[j] = y - n if y >= n else y


@jit(inline="always")
def _omega(k, n):
    """2 pi^2 B_2(k / n), the kernel of the P_2 criterion (B_2(x) = x^2 - x + 1/6)."""
    x = k / n
    return 2.0 * np.pi**2 * (x * x - x + 1.0 / 6.0)


@jit(parallel=True)
def cbc_errors_naive(n, prod, gamma, candidates):
    """sum_i prod[i] (1 + gamma omega(i z mod n)) for every candidate z (O(n) each)."""
    out = np.empty(candidates.size)
    for c in prange(candidates.size):
        z = candidates[c]
        s = 0.0
        k = 0
        for i in range(n):
            s += prod[i] * (1.0 + gamma * _omega(k, n))
            k += z
            if k >= n:
                k -= n
        out[c] = s
    return out


@jit
def cbc_update(n, prod, gamma, z):
    """prod[i] *= 1 + gamma omega(i z mod n)."""
    k = 0
    for i in range(n):
        prod[i] *= 1.0 + gamma * _omega(k, n)
        k += z
        if k >= n:
            k -= n
