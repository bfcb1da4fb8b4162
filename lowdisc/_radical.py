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

Digit permutation modes (per dimension): 0 none, 1 a table (Faure's or a user's),
2 a keyed pseudo-random permutation per digit position (Kensler's hash, no memory),
3 Faure's permutation evaluated by its recursion (for bases whose tables would be too
large to keep).
"""

from __future__ import annotations

import numpy as np
from numba import prange

from ._hash import hash3, permute
from ._jit import jit
from ._ratio import int_ratio

ONE_MINUS_EPS = 1.0 - 2.0**-53
MODE_NONE, MODE_TABLE, MODE_HASHED, MODE_FAURE = 0, 1, 2, 3
_MAX_DIGITS = 64
_CHUNK = 2048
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


@jit(inline="always")
def _faure_at(b, x, scratch):
    """Faure's permutation of {0..b-1} at ``x``, by unwinding its recursive definition."""
    depth = 0
    y = -1
    while b > 1:
        if b % 2 == 0:
            h = b // 2
            bit = 1 if x >= h else 0
            x -= bit * h
            scratch[depth] = 2 * bit
            b = h
        else:
            c = (b - 1) // 2
            if x == c:
                y = c
                break
            if x > c:
                x -= 1
            scratch[depth] = 2 * c + 1
            b -= 1
        depth += 1
    if y < 0:
        y = 0
    for s in range(depth - 1, -1, -1):
        r = scratch[s]
        if r % 2 == 0:
            y = 2 * y + r // 2
        else:
            c = r // 2
            if y >= c:
                y += 1
    return y


@jit(inline="always")
def _sigma(mode, b, digit, k, dim, key, table, off, scratch):
    """The permuted digit at position ``k`` of dimension ``dim``."""
    if mode == 0:
        return digit
    if mode == 1:
        return table[off + digit]
    if mode == 2:
        return permute(digit, b, hash3(key, dim, k))
    return _faure_at(b, digit, scratch)


@jit(inline="always")
def _moves_zero(mode, table, off):
    if mode == 1:
        return table[off] != 0
    return mode == 2


@jit
def _tail(q, b, K, mode, dim, key, table, off, scratch):
    """phi'(q): radical inverse of the digits at positions K, K+1, ... (float64)."""
    # Collect permuted digits of q, then keep going with zero digits while a moved zero
    # still contributes above float64 resolution (b**-m >= 2**-60).
    digits = scratch[64:128]
    m = 0
    while q > 0 and m < 64:
        a = q % b
        q //= b
        digits[m] = _sigma(mode, b, a, K + m, dim, key, table, off, scratch)
        m += 1
    if _moves_zero(mode, table, off):
        w = float(b) ** -m
        while w > 2.0**-60 and m < 64:
            digits[m] = _sigma(mode, b, 0, K + m, dim, key, table, off, scratch)
            w /= b
            m += 1
    t = 0.0
    for mm in range(m - 1, -1, -1):
        t = (t + digits[mm]) / b
    return t


@jit
def _init_state(i, b, K, mode, dim, key, table, off, dig, pd, scratch):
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
        s = _sigma(mode, b, a, k, dim, key, table, off, scratch)
        dig[k] = a
        pd[k] = s
        n_int = n_int * b + s
    return n_int, q


@jit(parallel=True)
def radical_inverse_points(idx, b, K, inv_bk, mode, table, key):
    """phi_b at every index of the int64 array ``idx`` (dimension 0, offset 0)."""
    out = np.empty(idx.size)
    for c in prange((idx.size + _CHUNK - 1) // _CHUNK):
        scratch = np.empty(128, np.int64)
        dig = np.empty(_MAX_DIGITS, np.int64)
        pd = np.empty(_MAX_DIGITS, np.int64)
        for p in range(c * _CHUNK, min(idx.size, (c + 1) * _CHUNK)):
            n_int, q = _init_state(idx[p], b, K, mode, 0, key, table, 0, dig, pd, scratch)
            t = _tail(q, b, K, mode, 0, key, table, 0, scratch)
            out[p] = min((n_int + t) * inv_bk, ONE_MINUS_EPS)
    return out


@jit(inline="always")
def _digit_row(mode, b, k, dim, key, table, off, scratch, w, row):
    """``row[a] = sigma_k(a) * w`` for every digit ``a`` (a hashed permutation's key is
    derived once for the whole row)."""
    if mode == MODE_HASHED:
        hk = hash3(key, dim, k)
        for a in range(b):
            row[a] = permute(a, b, hk) * w
    else:
        for a in range(b):
            row[a] = _sigma(mode, b, a, k, dim, key, table, off, scratch) * w


@jit(parallel=True)
def block_tables(dims, bases, ks, ls, toffs, modes, offs, table, key, size):
    """The block tables NL of every dimension with ``ls[j] > 0``, concatenated.

    Built as a Kronecker sum, digit by digit from the highest block digit down, so each
    table costs O(B) additions and O(L b) permutation evaluations.
    """
    nl = np.empty(size)  # integers below 2**53, exact in float64
    for j in prange(dims.size):
        L = ls[j]
        if L == 0:
            continue
        b = bases[j]
        K = ks[j]
        scratch = np.empty(128, np.int64)
        o = toffs[j]
        w = 1
        for _ in range(K - L):
            w *= b
        # Position L-1 first: its weight is b^(K-L).
        _digit_row(modes[j], b, L - 1, dims[j], key, table, offs[j], scratch, w, nl[o:o + b])
        length = b
        row = np.empty(b)
        for k in range(L - 2, -1, -1):
            w *= b
            _digit_row(modes[j], b, k, dims[j], key, table, offs[j], scratch, w, row)
            # new[a + b x'] = P_k[a] + old[x'], filled from the top so old stays intact.
            for x in range(length - 1, -1, -1):
                base_val = nl[o + x]
                for a in range(b - 1, -1, -1):
                    nl[o + a + b * x] = base_val + row[a]
            length *= b
    return nl


@jit(parallel=True)
def radical_inverse_rows(start, n, dims, bases, ks, inv_bk, modes, offs, table, key,
                         ls, toffs, nl, out, col0, hammersley_n):
    """Fill ``out[r, col0 + j]`` with phi_{bases[j]} of index ``start + r``.

    ``dims[j]`` is the sequence dimension of column j (it keys hashed permutations, so a
    column's values do not depend on which other columns are asked for). ``ls[j]`` is
    the number of digits folded into the block table at ``nl[toffs[j]:]`` (0: none).
    When ``hammersley_n > 0``, column 0 is set to ``(start + r) / hammersley_n``
    (``start + n <= hammersley_n < 2**51``).
    """
    d = dims.size
    hn_f = float(hammersley_n)
    inv_hn = 1.0 / hn_f if hammersley_n > 0 else 0.0
    # Rows per chunk: enough that the per-chunk digit set-up (O(d K) divisions) is
    # negligible, few enough that both threads get work.
    rows = max(_CHUNK, 65536 // d)
    for c in prange((n + rows - 1) // rows):
        r0 = c * rows
        r1 = min(n, r0 + rows)
        scratch = np.empty(128, np.int64)
        dig = np.empty((d, _MAX_DIGITS), np.int64)
        pd = np.empty((d, _MAX_DIGITS), np.int64)
        num = np.empty(d, np.int64)
        qs = np.empty(d, np.int64)
        tails = np.empty(d)
        w0 = np.empty(d, np.int64)
        d0 = np.empty(d, np.int64)
        p0 = np.empty(d, np.int64)
        blk = np.empty(d, np.int64)
        pos = np.empty(d, np.int64)
        key0 = np.empty(d, np.uint64)
        for j in range(d):
            b = bases[j]
            num[j], qs[j] = _init_state(start + r0, b, ks[j], modes[j], dims[j], key, table,
                                        offs[j], dig[j], pd[j], scratch)
            tails[j] = _tail(qs[j], b, ks[j], modes[j], dims[j], key, table, offs[j], scratch)
            w = 1
            for _ in range(ks[j] - 1 - ls[j]):
                w *= b
            w0[j] = w  # weight of the lowest digit not in the block table
            bb = 1
            for _ in range(ls[j]):
                bb *= b
            blk[j] = bb
            p = 0
            for k in range(ls[j] - 1, -1, -1):
                p = p * b + dig[j, k]
            pos[j] = p
            if ls[j] > 0:
                num[j] -= np.int64(nl[toffs[j] + p])  # keep only the high part NH
            d0[j] = dig[j, 0]
            p0[j] = pd[j, 0]
            key0[j] = hash3(key, dims[j], 0)
        # Hot-loop state of the block dimensions (a prefix of the columns): the index
        # of the current table entry and the high part NH (exact in float64). The sum
        # NL + NH is exact, so adding the tail afterwards rounds exactly as the direct
        # path does: values do not depend on how many digits a table holds.
        nb = 0
        while nb < d and ls[nb] > 0:
            nb += 1
        cur = np.empty(nb, np.int64)
        end = np.empty(nb, np.int64)
        hi = np.empty(nb)
        for j in range(nb):
            cur[j] = toffs[j] + pos[j]
            end[j] = toffs[j] + blk[j]
            hi[j] = num[j]
        rows_t = _tile_rows(nb)
        # With a Hammersley column it is the tile's first row (in the first group).
        hm = 1 if hammersley_n > 0 and nb > 0 else 0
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
                            _carry(j, ls[j], bases[j], ks[j], modes[j], dims[j], key, table,
                                   offs[j], dig, pd, num, qs, tails, w0, scratch)
                            hi[j] = num[j]
                    cur[j] = t
                _put_rows(tile, g + h0, m, out, t0, col0 + j0 - h0)
            if hammersley_n > 0 and hm == 0:
                for k in range(m):
                    out[t0 + k, 0] = int_ratio(start + t0 + k, hn_f, inv_hn)
            if nb == d:
                continue
            for k in range(m):
                r = t0 + k
                _fallback_row(out, r, col0, nb, d, bases, ks, inv_bk, modes, offs, table, dims,
                              key, key0, dig, pd, num, qs, tails, w0, d0, p0, scratch)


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


@jit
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


@jit(inline="always")
def _fallback_row(out, r, col0, nb, d, bases, ks, inv_bk, modes, offs, table, dims, key, key0,
                  dig, pd, num, qs, tails, w0, d0, p0, scratch):
    """Row r of the dimensions without block tables, digit 0 updated in place."""
    for j in range(nb, d):
        out[r, col0 + j] = min((num[j] + tails[j]) * inv_bk[j], ONE_MINUS_EPS)
        b = bases[j]
        mode = modes[j]
        x = d0[j] + 1
        if x < b:
            # The common case: only the lowest digit changes.
            if mode == 0:
                s = x
            elif mode == 1:
                s = table[offs[j] + x]
            elif mode == 2:
                s = permute(x, b, key0[j])
            else:
                s = _faure_at(b, x, scratch)
            num[j] += (s - p0[j]) * w0[j]
            p0[j] = s
            d0[j] = x
        else:
            dig[j, 0] = d0[j]
            pd[j, 0] = p0[j]
            _carry(j, 0, b, ks[j], mode, dims[j], key, table, offs[j], dig, pd, num,
                   qs, tails, w0, scratch)
            d0[j] = dig[j, 0]
            p0[j] = pd[j, 0]


@jit
def _carry(j, k, b, K, mode, dim, key, table, off, dig, pd, num, qs, tails, w0, scratch):
    """Add one at digit position ``k`` (all lower digits have just wrapped to zero)."""
    w = w0[j]
    while k < K:
        a = dig[j, k] + 1
        if a < b:
            s = _sigma(mode, b, a, k, dim, key, table, off, scratch)
            num[j] += (s - pd[j, k]) * w
            dig[j, k] = a
            pd[j, k] = s
            return
        s = _sigma(mode, b, 0, k, dim, key, table, off, scratch)
        num[j] += (s - pd[j, k]) * w
        dig[j, k] = 0
        pd[j, k] = s
        w //= b
        k += 1
    # The low part wrapped around: the high part q grows by one.
    qs[j] += 1
    tails[j] = _tail(qs[j], b, K, mode, dim, key, table, off, scratch)
