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

Row-by-row generation keeps, for every dimension, the digits of the current index and
the integer ``N``, and updates them incrementally — no division by a variable base in
the inner loop. The lowest ``L`` digits are folded into one block table
``NL[x] = sum_{k<L} sigma_k(x_k) b^(K-1-k)`` of ``B = b^L`` entries (``B`` up to 8192,
or ``b`` for large bases), so that ``N = NL[i mod B] + NH`` where the high part ``NH``
changes only once every ``B`` indices: the amortised cost per coordinate is one table
load, one integer add and one float multiply-add. Dimensions whose tables would exceed
the memory budget (thousands of large bases) update digit 0 directly instead.

Output is produced in tiles of 64 to 512 rows: each dimension's column of the tile is a run of
its table (a vectorised loop), and the tile is then written out row by row, so that both
the table reads and the output writes are sequential.

Digit permutations are an argument ``digits`` whose type selects the permutation
(:mod:`lowdisc._radical_digits`): a table per dimension (Faure's, a user's or the identity,
or Faure's recursion for bases whose tables would be too large to keep), or a keyed
pseudo-random permutation per digit position (Kensler's hash, no memory). Every kernel
is compiled once per permutation it is called with, and holds that one's code alone.

Kernels are serial and fill ``[lo, hi)`` (rows, points, or the columns of
:func:`block_tables`); :func:`lowdisc._threads.run_chunks` threads them. Every value
depends on its index alone, so chunking changes no bit.

Start-up cost (numbers: CPU seconds of a cold compile on the shared 2-core machine,
``halton(1024, 8, scramble="faure")``). The former single ``parallel=True`` rows kernel
with every permutation mode and large inlined helpers cost about 28 s (rows kernel 18-24
s, block tables 9-12 s, ``_carry`` twice for two signatures). Serial kernels with
ordinary calls bring it to about 4-5 s; what is left is mostly LLVM time of
:func:`table_rows` (about 1.5 s, with its callees linked in and optimised again) and
about 0.2-0.7 s for each separately compiled helper (``tail``, ``_carry``,
``_init_state``, ``_put_rows``, :func:`block_tables`). Hence: helpers of a few lines are
inlined, the rest are called; :func:`direct_rows` is a kernel of its own, compiled only
when some column has no block table; and every call passes int64 variables, never a
literal, so that each helper keeps one signature.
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
def block_tables(lo, hi, bases, ks, ls, toffs, digits, nl):
    """The block tables NL of columns ``lo <= j < hi`` (those with ``ls[j] > 0``), each
    written to ``nl[toffs[j]:]`` (integers below 2**53, exact in float64).

    Built as a Kronecker sum, digit by digit from the highest block digit down, so each
    table costs O(B) additions and O(L b) permutation evaluations.
    """
    scratch = np.empty(128, np.int64)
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


@jit
def table_rows(r0, r1, start, nb, bases, ks, inv_bk, digits, ls, toffs, nl, out, col0,
               hammersley_n):
    """Fill ``out[r, col0 + j]`` with phi_{bases[j]} of index ``start + r`` for the rows
    ``r0 <= r < r1`` and the columns ``j < nb``, which have block tables.

    Column j's digits are permuted by ``digits`` (see :mod:`lowdisc._radical_digits`).
    ``ls[j] > 0`` is the number of digits folded into the block table at ``nl[toffs[j]:]``.
    When ``hammersley_n > 0``, column ``col0 - 1`` is set to ``(start + r) / hammersley_n``
    (``start + n <= hammersley_n < 2**51``).
    """
    hn_f = float(hammersley_n)
    inv_hn = 1.0 / hn_f if hammersley_n > 0 else 0.0
    scratch = np.empty(128, np.int64)
    dig = np.empty((nb, _MAX_DIGITS), np.int64)
    pd = np.empty((nb, _MAX_DIGITS), np.int64)
    num = np.empty(nb, np.int64)
    qs = np.empty(nb, np.int64)
    tails = np.empty(nb)
    w0 = np.empty(nb, np.int64)
    # Hot-loop state: the index of the current table entry and the high part NH (exact
    # in float64). The sum NL + NH is exact, so adding the tail afterwards rounds exactly
    # as the direct path does: values do not depend on how many digits a table holds.
    cur = np.empty(nb, np.int64)
    end = np.empty(nb, np.int64)
    hi = np.empty(nb)
    for j in range(nb):
        b = bases[j]
        num[j], qs[j] = _init_state(start + r0, b, ks[j], digits, j, dig[j], pd[j], scratch)
        tails[j] = tail(qs[j], b, ks[j], digits, j, scratch)
        w = 1
        for _ in range(ks[j] - 1 - ls[j]):
            w *= b
        w0[j] = w  # weight of the lowest digit not in the block table
        bb = 1
        p = 0
        for k in range(ls[j] - 1, -1, -1):
            p = p * b + dig[j, k]
            bb *= b
        cur[j] = toffs[j] + p
        end[j] = toffs[j] + bb
        num[j] -= np.int64(nl[toffs[j] + p])  # keep only the high part NH
        hi[j] = num[j]
    rows_t = _tile_rows(nb)
    # With a Hammersley column it is the tile's first row (in the first group).
    hm = 1 if hammersley_n > 0 else 0
    tile = np.empty((min(nb, _GROUP) + hm, rows_t + _TILE_PAD))
    for t0 in range(r0, r1, rows_t):
        m = min(rows_t, r1 - t0)
        for j0 in range(0, nb, _GROUP):
            g = min(_GROUP, nb - j0)
            h0 = hm if j0 == 0 else 0
            if h0:
                for k in range(np.uint64(m)):
                    tile[0, k] = int_ratio(np.uint64(start + t0) + k, hn_f, inv_hn)
            for jj in range(g):
                j = j0 + jj
                t = cur[j]
                k = 0
                while k < m:
                    # up to the end of the block, a run of the table plus a constant
                    seg = min(m - k, end[j] - t)
                    _table_run(tile, jj + h0, k, nl, t, seg, hi[j], tails[j], inv_bk[j])
                    k += seg
                    t += seg
                    if t == end[j]:
                        # Advancing past the chunk's last row is harmless: the state
                        # is dropped with the chunk.
                        t = toffs[j]
                        _carry(j, ls[j], bases[j], ks[j], digits, dig, pd, num, qs, tails,
                               w0, scratch)
                        hi[j] = num[j]
                cur[j] = t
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
                _carry(j, np.int64(0), b, ks[j], digits, dig, pd, num, qs, tails, w0, scratch)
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
def _carry(j, k, b, K, digits, dig, pd, num, qs, tails, w0, scratch):
    """Add one at digit position ``k`` (all lower digits have just wrapped to zero)."""
    w = w0[j]
    while k < K:
        a = dig[j, k] + 1
        if a < b:
            s = sigma(digits, j, b, a, k, scratch)
            num[j] += (s - pd[j, k]) * w
            dig[j, k] = a
            pd[j, k] = s
            return
        s = sigma(digits, j, b, np.int64(0), k, scratch)
        num[j] += (s - pd[j, k]) * w
        dig[j, k] = 0
        pd[j, k] = s
        w //= b
        k += 1
    # The low part wrapped around: the high part q grows by one.
    qs[j] += 1
    tails[j] = tail(qs[j], b, K, digits, j, scratch)
