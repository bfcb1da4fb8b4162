"""Kernels for digit-permuted radical inverses, one point at a time or row by row.

The radical inverse of ``i = sum_k a_k b^k`` is ``phi_b(i) = sum_k sigma_k(a_k) b^(-k-1)``.
We split ``i = q b^K + r`` with ``b^K <= 2**53`` the largest such power, so that

    phi_b(i) = (N + phi'(q)) / b^K,   N = sum_{k<K} sigma_k(a_k) b^(K-1-k),

where ``N`` is an exact integer (exactly representable in float64) and ``phi'(q)`` the
radical inverse of the high digits (positions K, K+1, ...). Only the final sum and the
multiplication by ``1 / b^K`` round, so the result is within about one ulp of the exact
value for every ``i < 2**63``.

A digit permutation that moves 0 turns the infinite run of leading zero digits into a
non-zero tail ``sum sigma_k(0) b^(-k-1)``; it is summed until it falls below float64
resolution, and every output is clamped to ``1 - 2**-53`` so that no value rounds to 1.

Row-by-row generation folds the lowest ``L`` digits into one block table
``NL[x] = sum_{k<L} sigma_k(x_k) b^(K-1-k)`` of ``B = b^L`` entries (``B`` up to 8192,
or ``b`` for large bases), so that ``N = NL[i mod B] + NH`` where the high part ``NH``
and the tail change only once every ``B`` indices. :func:`block_tables` builds, per
dimension, NL and the high parts and tails of every block the rows touch (one after
another by a carry, as a counter counts); :func:`table_rows` then costs one table load,
two adds and one multiply per coordinate, and holds no digit permutation at all: one
compiled kernel serves plain, Faure-scrambled and randomly scrambled sets. Dimensions
whose tables would exceed the memory budget (thousands of large bases) update digit 0
directly instead (:func:`direct_rows`).

Output is produced in tiles of 64 to 512 rows: each dimension's column of the tile is a run of
its table (a vectorised loop), and the tile is then written out row by row, so that both
the table reads and the output writes are sequential.

Digit permutations are an argument ``digits`` whose type selects the permutation
(:mod:`lowdisc._radical_digits`): a table per dimension (Faure's, a user's or the identity,
or Faure's recursion for bases whose tables would be too large to keep), or a keyed
pseudo-random permutation per digit position (Kensler's hash, no memory). Every kernel
that takes it is compiled once per permutation it is called with, and holds that one's
code alone.

Kernels are serial and fill ``[lo, hi)`` (rows, points, or the columns of
:func:`block_tables`); :func:`lowdisc._threads.run_chunks` threads them. Every value
depends on its index alone, so chunking changes no bit.

Start-up cost (numbers: CPU seconds of a cold compile on the shared 2-core machine,
``halton(1024, 8, scramble="faure")``). The former single ``parallel=True`` rows kernel
with every permutation mode and large inlined helpers cost about 28 s (rows kernel 18-24
s, block tables 9-12 s, ``_carry`` twice for two signatures). Serial kernels with
ordinary calls bring it to about 3-4 s, nearly all of it the volume of code typed,
lowered and optimised (a helper compiled on its own adds only some 0.05 s of fixed
cost, and inlining the single-site helpers changed nothing measurable). Keeping the
permutation out of :func:`table_rows` did not shrink a single first call, but a
process that asks for a second scrambling compiles only :func:`block_tables` and its
helpers again (faure then random: about 7.3 s against 8.7 s). Hence: helpers of a few
lines are inlined, the rest are called; :func:`direct_rows` is a kernel of its own,
compiled only when some column has no block table; and every call passes int64
variables, never a literal, so that each helper keeps one signature.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from ._radical_digits import moves_zero, permute_digit, position_key, sigma
from ._ratio import int_ratio

ONE_MINUS_EPS = 1.0 - 2.0**-53
_MAX_DIGITS = 64
CHUNK = 2048  # rows per call of the row kernels, at least
# A tile is computed column by column (contiguous table runs), then written row by row
# (contiguous output rows). It has up to _GROUP columns and 64..512 rows, about 32k
# entries; its rows are padded to an odd number of cache lines so that reading down a
# column spreads over every L1 set.
_TILE_ENTRIES = 32768
_TILE_PAD = 8
_GROUP = 256


def digit_split(base: int) -> tuple[int, float]:
    """``K`` (the largest with ``base**K <= 2**53``) and the correctly rounded ``base**-K``."""
    k, p = 0, 1
    while p * base <= 2**53:
        p *= base
        k += 1
    return k, 1.0 / p


@jit(python=False)
def tail(q, b, K, digits, j, scratch):
    """phi'(q): radical inverse of the digits at positions K, K+1, ... (float64)."""
    # Collect permuted digits of q, then keep going with zero digits while a moved zero
    # still contributes above float64 resolution (b**-m >= 2**-60).
    tdig = scratch[64:128]
    m = 0
    while q > 0 and m < 64:
        a = q % b
        q //= b
        tdig[m] = sigma(digits, j, b, a, K + m, scratch)
        m += 1
    if moves_zero(digits, j):
        w = float(b) ** -m
        while w > 2.0**-60 and m < 64:
            tdig[m] = sigma(digits, j, b, np.int64(0), K + m, scratch)
            w /= b
            m += 1
    t = 0.0
    for mm in range(m - 1, -1, -1):
        t = (t + tdig[mm]) / b
    return t


@jit(python=False)
def _init_state(i, b, K, digits, j, dig, pd, scratch):
    """Digits of the low part of ``i`` into ``dig``/``pd``; returns (N, q)."""
    bk = 1
    for _ in range(K):
        bk *= b
    q = i // bk
    r = i - q * bk
    n_int = 0
    for k in range(K):
        a = r % b
        r //= b
        s = sigma(digits, j, b, a, k, scratch)
        dig[k] = a
        pd[k] = s
        n_int = n_int * b + s
    return n_int, q


@jit
def radical_inverse_points(lo, hi, idx, b, K, inv_bk, digits, out):
    """``out[p] = phi_b(idx[p])`` for ``lo <= p < hi`` (column 0 of ``digits``)."""
    scratch = np.empty(128, np.int64)
    dig = np.empty(_MAX_DIGITS, np.int64)
    pd = np.empty(_MAX_DIGITS, np.int64)
    j = np.int64(0)
    for p in range(lo, hi):
        n_int, q = _init_state(idx[p], b, K, digits, j, dig, pd, scratch)
        t = tail(q, b, K, digits, j, scratch)
        out[p] = min((n_int + t) * inv_bk, ONE_MINUS_EPS)


@jit(inline="always")
def _digit_row(digits, j, b, k, w, row, o, scratch):
    """``row[o + a] = sigma_k(a) * w`` for every digit ``a`` (the position's key is
    derived once for the whole row)."""
    pk = position_key(digits, j, k)
    for a in range(b):
        row[o + a] = permute_digit(digits, j, b, a, pk, scratch) * w


@jit
def block_tables(lo, hi, bases, ks, ls, toffs, digits, nl, first, hoffs, nh, th):
    """The block tables of columns ``lo <= j < hi`` (those with ``ls[j] > 0``): the low
    digits' table NL at ``nl[toffs[j]:]``, and the high parts of the blocks the rows
    need, ``nh`` (NH, an integer below 2**53, exact in float64) and ``th`` (the tail) at
    ``hoffs[j]:hoffs[j + 1]``, for the blocks ``first[j], first[j] + 1, ...``.

    NL is built as a Kronecker sum, digit by digit from the highest block digit down, so
    each table costs O(B) additions and O(L b) permutation evaluations. The high parts
    follow one another by a carry into digit L, as a counter does: O(1) permutations per
    block on average.
    """
    buf = np.empty(2 * _MAX_DIGITS + 128, np.int64)
    dig, pd, scratch = buf[:_MAX_DIGITS], buf[_MAX_DIGITS:2 * _MAX_DIGITS], buf[2 * _MAX_DIGITS:]
    for j in range(lo, hi):
        L = ls[j]
        if L == 0:
            continue
        b = bases[j]
        K = ks[j]
        o = toffs[j]
        w = np.int64(1)  # not the literal 1: _digit_row keeps one signature
        for _ in range(K - L):
            w *= b
        w_high = w // b  # the weight of digit L, the lowest one of NH
        # Position L-1 first: its weight is b^(K-L).
        _digit_row(digits, j, b, L - 1, w, nl, o, scratch)
        length = b
        row = np.empty(b)
        for k in range(L - 2, -1, -1):
            w *= b
            _digit_row(digits, j, b, k, w, row, np.int64(0), scratch)
            # new[a + b x'] = P_k[a] + old[x'], filled from the top so old stays intact.
            for x in range(length - 1, -1, -1):
                base_val = nl[o + x]
                for a in range(b - 1, -1, -1):
                    nl[o + a + b * x] = base_val + row[a]
            length *= b
        # The first block's first index has zero low digits: N = NL[0] + NH.
        n_int, q = _init_state(first[j] * length, b, K, digits, j, dig, pd, scratch)
        n_high = n_int - np.int64(nl[o])
        tl = tail(q, b, K, digits, j, scratch)
        for c in range(hoffs[j], hoffs[j + 1]):
            nh[c] = n_high
            th[c] = tl
            dn, wrapped = _carry(L, w_high, b, K, digits, j, dig, pd, scratch)
            n_high += dn
            if wrapped:
                q += 1
                tl = tail(q, b, K, digits, j, scratch)


@jit
def table_rows(r0, r1, start, nb, sizes, inv_bk, toffs, nl, first, hoffs, nh, th, out,
               col0, hammersley_n):
    """Fill ``out[r, col0 + j]`` with the radical inverse of index ``start + r`` in
    column j's base for the rows ``r0 <= r < r1`` and the columns ``j < nb``, from the
    tables of :func:`block_tables` (``sizes[j]`` entries in NL): NL of the low digits,
    plus the block's high part NH, plus its tail.

    The permutation is all in the tables, so one compiled kernel serves every one. NL + NH
    is exact (integers below 2**53), so adding the tail afterwards rounds as the direct
    path does: values do not depend on how many digits a table holds. When
    ``hammersley_n > 0``, column ``col0 - 1`` is set to ``(start + r) / hammersley_n``
    (``start + n <= hammersley_n < 2**51``).
    """
    hn_f = float(hammersley_n)
    inv_hn = 1.0 / hn_f if hammersley_n > 0 else 0.0
    rows_t = _tile_rows(nb)
    # With a Hammersley column it is the tile's first row (in the first group).
    hm = 1 if hammersley_n > 0 else 0
    tile = np.empty((min(nb, _GROUP) + hm, rows_t + _TILE_PAD))
    for t0 in range(r0, r1, rows_t):
        m = min(rows_t, r1 - t0)
        i0 = start + t0
        for j0 in range(0, nb, _GROUP):
            g = min(_GROUP, nb - j0)
            h0 = hm if j0 == 0 else 0
            if h0:
                for k in range(np.uint64(m)):
                    tile[0, k] = int_ratio(np.uint64(i0) + k, hn_f, inv_hn)
            for jj in range(g):
                j = j0 + jj
                size = sizes[j]
                q = i0 // size
                p = i0 - q * size
                c = hoffs[j] + q - first[j]
                k = 0
                while k < m:
                    # up to the end of the block, a run of the table plus a constant
                    seg = min(m - k, size - p)
                    _table_run(tile, jj + h0, k, nl, toffs[j] + p, seg, nh[c], th[c],
                               inv_bk[j])
                    k += seg
                    p = 0
                    c += 1
            _put_rows(tile, g + h0, m, out, t0, col0 + j0 - h0)


@jit
def direct_rows(r0, r1, start, nb, bases, ks, inv_bk, digits, out, col0):
    """Fill ``out[r, col0 + j]`` with phi_{bases[j]} of index ``start + r`` for the rows
    ``r0 <= r < r1`` and the columns ``j >= nb``, which have no block table: digit 0 is
    updated in place, row by row."""
    d = bases.size
    scratch = np.empty(128, np.int64)
    dig = np.empty((d, _MAX_DIGITS), np.int64)
    pd = np.empty((d, _MAX_DIGITS), np.int64)
    num = np.empty(d, np.int64)
    qs = np.empty(d, np.int64)
    tails = np.empty(d)
    w0 = np.empty(d, np.int64)
    d0 = np.empty(d, np.int64)
    p0 = np.empty(d, np.int64)
    key0 = np.empty(d, np.uint64)
    for j in range(nb, d):
        b = bases[j]
        num[j], qs[j] = _init_state(start + r0, b, ks[j], digits, j, dig[j], pd[j], scratch)
        tails[j] = tail(qs[j], b, ks[j], digits, j, scratch)
        w = 1
        for _ in range(ks[j] - 1):
            w *= b
        w0[j] = w
        d0[j] = dig[j, 0]
        p0[j] = pd[j, 0]
        key0[j] = position_key(digits, j, np.int64(0))
    for r in range(r0, r1):
        for j in range(nb, d):
            out[r, col0 + j] = min((num[j] + tails[j]) * inv_bk[j], ONE_MINUS_EPS)
            b = bases[j]
            x = d0[j] + 1
            if x < b:
                # The common case: only the lowest digit changes.
                s = permute_digit(digits, j, b, x, key0[j], scratch)
                num[j] += (s - p0[j]) * w0[j]
                p0[j] = s
                d0[j] = x
            else:
                dig[j, 0] = d0[j]
                pd[j, 0] = p0[j]
                _wrap_digit0(j, b, ks[j], digits, dig, pd, num, qs, tails, w0, scratch)
                d0[j] = dig[j, 0]
                p0[j] = pd[j, 0]


@jit(inline="always")
def _table_run(tile, row, k, nl, t, seg, h, tl, iv):
    """``tile[row, k + i]`` for ``i < seg``: the radical inverses whose low digits are the
    table entries ``nl[t + i]``, high part ``h`` and tail ``tl`` (``iv`` = b^-K).

    A loop that vectorises: its indices are unsigned, so that Numba emits no
    negative-index wraparound, which would turn the contiguous loads into gathers.
    """
    ur, uk, ut = np.uint64(row), np.uint64(k), np.uint64(t)
    for i in range(np.uint64(seg)):
        tile[ur, uk + i] = min(((nl[ut + i] + h) + tl) * iv, ONE_MINUS_EPS)


@jit(inline="always")
def _tile_rows(nb):
    """Rows per tile for ``nb`` columns: a power of two from 64 to 512 (long runs per
    column for few columns; a tile that stays in L2 for many)."""
    t = 512
    while t > 64 and t * nb > _TILE_ENTRIES:
        t //= 2
    return t


@jit(python=False)
def _put_rows(tile, g, m, out, t0, c0):
    """``out[t0 + k, c0 + j] = tile[j, k]`` for ``j < g``, ``k < m``, one output row at a
    time (sequential writes; unsigned indices, so no wraparound checks)."""
    uc = np.uint64(c0)
    ug = np.uint64(g)
    um = np.uint64(m)
    k = np.uint64(0)
    if g < 8:
        # Short rows: four at a time, so the loop overhead is paid once per four rows.
        while k + np.uint64(4) <= um:
            r = np.uint64(t0) + k
            for j in range(ug):
                out[r, uc + j] = tile[j, k]
                out[r + np.uint64(1), uc + j] = tile[j, k + np.uint64(1)]
                out[r + np.uint64(2), uc + j] = tile[j, k + np.uint64(2)]
                out[r + np.uint64(3), uc + j] = tile[j, k + np.uint64(3)]
            k += np.uint64(4)
    for kk in range(k, um):
        r = np.uint64(t0) + kk
        for j in range(ug):
            out[r, uc + j] = tile[j, kk]


@jit(python=False)
def _wrap_digit0(j, b, K, digits, dig, pd, num, qs, tails, w0, scratch):
    """:func:`direct_rows`' carry out of digit 0 of column ``j``: a call of its own, so
    that its row loop stays as lean as the common case."""
    dn, wrapped = _carry(np.int64(0), w0[j], b, K, digits, j, dig[j], pd[j], scratch)
    num[j] += dn
    if wrapped:
        qs[j] += 1
        tails[j] = tail(qs[j], b, K, digits, j, scratch)


@jit(python=False)
def _carry(k, w, b, K, digits, j, dig, pd, scratch):
    """Add one at digit position ``k < K`` of an index's low part, all digits below it
    having just wrapped to zero (``w = b^(K-1-k)``, the position's weight in N): update
    the digits ``dig`` and their permuted values ``pd``, and return the change of N and
    whether the low part wrapped around (the high part q then grows by one)."""
    dn = np.int64(0)
    while k < K:
        a = dig[k] + 1
        if a < b:
            s = sigma(digits, j, b, a, k, scratch)
            dn += (s - pd[k]) * w
            dig[k] = a
            pd[k] = s
            return dn, False
        s = sigma(digits, j, b, np.int64(0), k, scratch)
        dn += (s - pd[k]) * w
        dig[k] = 0
        pd[k] = s
        w //= b
        k += 1
    return dn, True
