"""Kernels for rank-1 lattices and the component-by-component search.

Serial ``nogil`` kernels over a range ``[lo, hi)`` of rows (or candidates), threaded by
:func:`lowdisc._threads.run_chunks`; one kernel per mode (narrow and wide lattices).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from ._ratio import int_ratio
from ._threads import run_chunks

_CHUNK_VALUES = 1 << 16
# Below this many columns a row is too short for the row loop to vectorise, so columns
# are filled two at a time, down runs of _RUN rows.
_NARROW = 8
_RUN = 512


def rank1_chunk(d: int) -> int:
    """Rows per chunk of run_chunks for a d-column lattice: about 64k values, a whole
    number of narrow runs (a function of d only, never of the thread count)."""
    return max(_RUN, (_CHUNK_VALUES // max(d, 1)) // _RUN * _RUN)


@jit
def rank1_rows_wide(lo, hi, n, z, out):
    """out[i, j] = {i z_j / n} for rows ``lo <= i < hi`` (``n <= 2**31``, ``0 <= z_j < n``),
    row by row: for ``d >= 8`` columns a row is long enough for the loop to vectorise.

    Numerators advance by integer addition (``k + z_j``, less ``n`` past ``n``); each
    quotient is the correctly rounded ``k / n`` (:func:`lowdisc._ratio.int_ratio`).
    """
    d = out.shape[1]
    n_f = float(n)
    inv_n = 1.0 / n_f
    x = np.empty(d, np.int64)
    for j in range(d):
        x[j] = (lo * z[j]) % n  # lo < 2**31 and z[j] < 2**31: no overflow
    for i in range(lo, hi):
        for j in range(d):
            out[i, j] = int_ratio(x[j], n_f, inv_n)
            y = x[j] + z[j]
            x[j] = y - n if y >= n else y


@jit
def rank1_rows_narrow(lo, hi, n, z, out):
    """As :func:`rank1_rows_wide`, for fewer than eight columns: down runs of ``_RUN``
    rows whose numerators are a start plus a step table, two columns per pass (so the
    stores of a pass fill whole 16-byte pairs when d = 2). One function, not a kernel
    and a helper: each jitted function is a compile of its own."""
    d = out.shape[1]
    n_f = float(n)
    inv_n = 1.0 / n_f
    # step[j, l] = l z_j mod n, so a run's numerators are (start + step) mod n.
    step = np.empty((d, _RUN + 1), np.int64)
    x = np.empty(d, np.int64)
    for j in range(d):
        v = 0
        for l in range(_RUN + 1):
            step[j, l] = v
            v += z[j]
            if v >= n:
                v -= n
        x[j] = (lo * z[j]) % n  # lo < 2**31 and z[j] < 2**31: no overflow
    for t0 in range(lo, hi, _RUN):
        m = hi - t0 if hi - t0 < _RUN else _RUN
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


def rank1_rows(lo: int, hi: int, n: int, z: np.ndarray, out: np.ndarray) -> None:
    """Rows ``lo:hi`` of the lattice ``(n, z)`` by the kernel for its width."""
    (rank1_rows_narrow if out.shape[1] < _NARROW else rank1_rows_wide)(lo, hi, n, z, out)


@jit(inline="always")
def _omega(k, n):
    """2 pi^2 B_2(k / n), the kernel of the P_2 criterion (B_2(x) = x^2 - x + 1/6)."""
    x = k / n
    return 2.0 * np.pi**2 * (x * x - x + 1.0 / 6.0)


@jit
def cbc_errors_chunk(lo, hi, n, prod, gamma, candidates, out):
    """out[c] = sum_i prod[i] (1 + gamma omega(i z mod n)) for candidates ``lo <= c < hi``
    (O(n) each)."""
    for c in range(lo, hi):
        z = candidates[c]
        s = 0.0
        k = 0
        for i in range(n):
            s += prod[i] * (1.0 + gamma * _omega(k, n))
            k += z
            if k >= n:
                k -= n
        out[c] = s


def cbc_errors_naive(n: int, prod: np.ndarray, gamma: float, candidates: np.ndarray):
    """sum_i prod[i] (1 + gamma omega(i z mod n)) for every candidate z, threaded."""
    out = np.empty(candidates.size)
    # about 2**18 terms a chunk: a function of n only
    run_chunks(cbc_errors_chunk, candidates.size, max(1, (1 << 18) // n), n, prod,
               float(gamma), candidates, out)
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
