"""Owen's nested uniform scrambling, counter-based, in base 2 and in any base b.

A nested scramble replaces digit k of a coordinate, :math:`x = \\sum_k a_k b^{-k}`, by
:math:`\\pi_{k, a_1 \\ldots a_{k-1}}(a_k)`: a random permutation of the digits chosen
independently for every prefix of earlier digits [1]_. Every scrambled point is uniform on
[0, 1) and a (t, m, s)-net in base b stays a (t, m, s)-net, because the points of an
elementary interval (a common digit prefix) are moved together.

No permutation is ever stored: the permutation for a prefix is a hash of the seed, the
dimension, the digit position and the prefix, so any point is scrambled alone.

Base 2 (the hash-based scrambling of Laine and Karras [2]_, Burley [3]_, with Vegdahl's
constants [4]_)
    With the bits of the first 32 binary digits reversed, a product with an even constant,
    an addition and a product with an odd constant each change bit k only as a function of
    the bits below it — that is, of the earlier digits — so a handful of integer operations
    make a nested scramble of 32 digits at once. The digits below 2^-32 are flipped by a
    hash of the first 32 (still nested, and they matter only for more than 2^32 points).
Base b > 2 (Halton's odd bases)
    One permutation per digit for the first K digits, :math:`b^K \\ge 2^{32}` the smallest
    such power; a permutation of ``b <= 64`` digits is the ranking of b hashed keys (an
    exactly uniform permutation), a larger one Kensler's hashed permutation. The digits
    after the K-th are a uniform random number keyed by the whole input, as nested uniform
    scrambling makes them for any point set whose points have distinct K-digit prefixes
    (every Halton set of up to :math:`b^K \\ge 2^{32}` points).

References
----------
.. [1] A. B. Owen, "Randomly permuted (t, m, s)-nets and (t, s)-sequences", in *Monte Carlo
   and Quasi-Monte Carlo Methods in Scientific Computing*, Springer, 1995, 299-317.
.. [2] S. Laine and T. Karras, "Stratified sampling for stochastic transparency", Computer
   Graphics Forum 30(4), 2011.
.. [3] B. Burley, "Practical hash-based Owen scrambling", Journal of Computer Graphics
   Techniques 9(4), 2020.
.. [4] N. Vegdahl, "Building a better LK hash", 2021 (psychopath.io).
"""

from __future__ import annotations

import numbers

import numpy as np

from ._hash import hash2, hash2_array, hash4, mix64, permute, to_unit
from ._jit import jit
from ._seed import as_key
from ._threads import run_chunks
from ._validate import as_int, as_points, check_output_size
from .primes import primes

__all__ = ["owen_scramble"]

ONE_MINUS_EPS = 1.0 - 2.0**-53
_TWO_M53 = 2.0**-53
_M32 = np.uint64(0xFFFFFFFF)
_K1, _K2 = np.uint64(0x55555555), np.uint64(0x33333333)
_K4, _K8 = np.uint64(0x0F0F0F0F), np.uint64(0x00FF00FF)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_EXACT_MAX_BASE = 64  # bases up to this get exactly uniform digit permutations
_MAX_BASE = 2**31 - 1


# --- base 2 -------------------------------------------------------------------------------


@jit(inline="always")
def reverse32(x):
    """The 32 low bits of ``x`` in reverse order (uint64 in, uint64 < 2**32 out)."""
    # swap neighbouring bits, pairs, nibbles, bytes, then the two halves
    x = np.uint64(x) & _M32
    x = ((x >> np.uint64(1)) & _K1) | ((x & _K1) << np.uint64(1))
    x = ((x >> np.uint64(2)) & _K2) | ((x & _K2) << np.uint64(2))
    x = ((x >> np.uint64(4)) & _K4) | ((x & _K4) << np.uint64(4))
    x = ((x >> np.uint64(8)) & _K8) | ((x & _K8) << np.uint64(8))
    return ((x >> np.uint64(16)) | (x << np.uint64(16))) & _M32


@jit(inline="always")
def lk_scramble(x, seed):
    """Nested scramble of a bit-reversed 32-bit word (Vegdahl's Laine–Karras variant).

    Each step changes bit k as a function of bits 0..k-1 only (products with even
    constants, an addition, a product with an odd constant), so on the reversed word it
    is a nested permutation of the digits.
    """
    x = np.uint64(x)
    s = np.uint64(seed) & _M32
    x ^= (x * np.uint64(0x3D20ADEA)) & _M32
    x = (x + s) & _M32
    x = (x * ((s >> np.uint64(16)) | np.uint64(1))) & _M32
    x ^= (x * np.uint64(0x05526C56)) & _M32
    x ^= (x * np.uint64(0x53A22864)) & _M32
    return x


@jit(inline="always")
def owen2_word(w, seed):
    """Nested scramble of the 64-digit binary fraction ``w`` (bit 63 is the digit 1/2)."""
    top = np.uint64(w) >> np.uint64(32)
    t = reverse32(lk_scramble(reverse32(top), seed))
    low = (np.uint64(w) & _M32) ^ (hash2(seed, top) >> np.uint64(32))
    return (t << np.uint64(32)) | low


@jit(inline="always")
def word_to_unit(w):
    """The top 53 bits of a binary-fraction word as a float in [0, 1)."""
    return np.float64(np.uint64(w) >> np.uint64(11)) * _TWO_M53


@jit(inline="always")
def unit_to_word(x):
    """The binary-fraction word of ``x`` in [0, 1): its first 53 digits, exactly."""
    return np.uint64(x * 9007199254740992.0) << np.uint64(11)


@jit(inline="always")
def reverse64(i):
    """The binary digits of ``i`` reversed: the word of the van der Corput point."""
    i = np.uint64(i)
    return (reverse32(i) << np.uint64(32)) | reverse32(i >> np.uint64(32))


# --- base b -------------------------------------------------------------------------------


def digit_count(base: int) -> tuple[int, float]:
    """``K``, the smallest with ``base**K >= 2**32``, and ``base**-K``."""
    k, p = 0, 1
    while p < 2**32:
        p *= base
        k += 1
    return k, 1.0 / p


# The digit loop comes twice, once per permutation (an exactly uniform ranking for
# b <= 64, Kensler's hashed permutation above), so that a call compiles only the one its
# bases need. The permutation of digit k is keyed by hash(seed, b^k + prefix): marker +
# prefix is a distinct code for every (k, prefix). Small steps are written out in the
# kernels rather than called: every jitted function is a compile of its own, and
# ``min`` an overload compiled apart (``c if c < v else v`` is ``min(v, c)`` exactly).


@jit(python=False)
def owen_digits_exact(digits, b, K, inv_bk, seed, extra):
    """Scrambled value of the fraction with digits ``digits[0..K-1]`` (most significant
    first), in a base ``b <= 64``; ``extra`` (uint64: one signature for indices and
    points) keys the uniform tail below ``b**-K`` and tells apart inputs that share the
    K digits."""
    prefix = np.uint64(0)
    marker = np.uint64(1)
    n_int = 0
    ub = np.uint64(b)
    for k in range(K):
        a = digits[k]
        key = mix64(seed ^ mix64(marker + prefix))
        # a's image is the rank of its hash among the b hashes: a uniform permutation.
        # mix64 is a bijection and key + c * golden differ for c < b: no ties.
        ha = mix64(key + np.uint64(a) * _GOLDEN)
        rank = 0
        for c in range(b):
            if mix64(key + np.uint64(c) * _GOLDEN) < ha:
                rank += 1
        n_int = n_int * b + rank
        prefix = prefix * ub + np.uint64(a)
        marker *= ub
    v = (n_int + to_unit(hash4(seed, K, prefix, extra))) * inv_bk
    return ONE_MINUS_EPS if ONE_MINUS_EPS < v else v


@jit(python=False)
def owen_digits_hashed(digits, b, K, inv_bk, seed, extra):
    """As :func:`owen_digits_exact`, for a base ``b > 64``."""
    prefix = np.uint64(0)
    marker = np.uint64(1)
    n_int = 0
    ub = np.uint64(b)
    for k in range(K):
        a = digits[k]
        n_int = n_int * b + permute(a, b, mix64(seed ^ mix64(marker + prefix)))
        prefix = prefix * ub + np.uint64(a)
        marker *= ub
    v = (n_int + to_unit(hash4(seed, K, prefix, extra))) * inv_bk
    return ONE_MINUS_EPS if ONE_MINUS_EPS < v else v


@jit(python=False)
def _point_digits(v, b, K, digits):
    """The first K base-b digits of ``v`` in [0, 1), most significant first; returns the
    key of its tail (a hash of v's 53 binary digits)."""
    bk = 1
    for _ in range(K):
        bk *= b
    # A coordinate within a few ulps below a b-adic grid point is that grid point:
    # b-adic fractions like 1/3 are not floats, and their rounded values must keep
    # their digits.
    t = v * bk
    n_int = np.int64(np.floor(t + t * 2.0**-50))
    n_int = bk - 1 if bk - 1 < n_int else n_int
    for k in range(K - 1, -1, -1):
        q = n_int // b
        digits[k] = n_int - q * b
        n_int = q
    return mix64(np.uint64(np.int64(v * 9007199254740992.0)))


# --- row kernels: one per mode (base 2, base b <= 64, base b > 64; indices, points) -------
# Each fills rows lo:hi of the output columns ``cols`` (a column's parameters at the same
# position of bases, ks, inv_bk, keys); lowdisc._threads.run_chunks threads them. The
# base-b kernels take their digit scratch (64 int64) from the caller, one per call, so
# that they compile no allocation.


@jit
def index_rows_base2(lo, hi, idx, cols, keys, out):
    """``out[r, cols[c]]`` = scrambled van der Corput point of ``idx[r]``."""
    for r in range(lo, hi):
        w = reverse64(idx[r])
        for c in range(cols.size):
            out[r, cols[c]] = word_to_unit(owen2_word(w, keys[c]))


@jit
def index_rows_exact(lo, hi, idx, cols, bases, ks, inv_bk, keys, out, digits):
    """``out[r, cols[c]]`` = scrambled radical inverse of ``idx[r]`` in ``bases[c] <= 64``."""
    for r in range(lo, hi):
        for c in range(cols.size):
            b = bases[c]
            i = idx[r]
            for k in range(ks[c]):  # the radical inverse's digits: i's, lowest first
                q = i // b
                digits[k] = i - q * b
                i = q
            out[r, cols[c]] = owen_digits_exact(digits, bases[c], ks[c], inv_bk[c], keys[c],
                                                np.uint64(idx[r]))


@jit
def index_rows_hashed(lo, hi, idx, cols, bases, ks, inv_bk, keys, out, digits):
    """As :func:`index_rows_exact`, for bases above 64."""
    for r in range(lo, hi):
        for c in range(cols.size):
            b = bases[c]
            i = idx[r]
            for k in range(ks[c]):  # the radical inverse's digits: i's, lowest first
                q = i // b
                digits[k] = i - q * b
                i = q
            out[r, cols[c]] = owen_digits_hashed(digits, bases[c], ks[c], inv_bk[c], keys[c],
                                                 np.uint64(idx[r]))


@jit
def point_rows_base2(lo, hi, x, cols, keys, out):
    """``out[r, j]`` = scrambled ``x[r, j]`` in base 2, for the columns ``j`` in ``cols``."""
    for r in range(lo, hi):
        for c in range(cols.size):
            j = cols[c]
            out[r, j] = word_to_unit(owen2_word(unit_to_word(x[r, j]), keys[c]))


@jit
def point_rows_exact(lo, hi, x, cols, bases, ks, inv_bk, keys, out, digits):
    """``out[r, j]`` = scrambled ``x[r, j]`` in base ``bases[c] <= 64``, ``j = cols[c]``."""
    for r in range(lo, hi):
        for c in range(cols.size):
            j = cols[c]
            extra = _point_digits(x[r, j], bases[c], ks[c], digits)
            out[r, j] = owen_digits_exact(digits, bases[c], ks[c], inv_bk[c], keys[c], extra)


@jit
def point_rows_hashed(lo, hi, x, cols, bases, ks, inv_bk, keys, out, digits):
    """As :func:`point_rows_exact`, for bases above 64."""
    for r in range(lo, hi):
        for c in range(cols.size):
            j = cols[c]
            extra = _point_digits(x[r, j], bases[c], ks[c], digits)
            out[r, j] = owen_digits_hashed(digits, bases[c], ks[c], inv_bk[c], keys[c], extra)


# Coordinates per chunk of run_chunks: a base-3 coordinate costs some 130 hashes, so a
# chunk is milliseconds of work, and a call's dispatch is negligible beside it.
_CHUNK_VALUES = 1 << 14


_INDEX_KERNELS = (index_rows_base2, index_rows_exact, index_rows_hashed)
_POINT_KERNELS = (point_rows_base2, point_rows_exact, point_rows_hashed)


def _run_modes(n: int, d: int, bases, ks, inv, keys, cols, kernels, data, out):
    """Fill ``out`` for rows 0..n-1: the base-2 columns by ``kernels[0]``, bases up to 64
    by ``kernels[1]``, larger ones by ``kernels[2]``, chunk by chunk (the modes of a chunk
    together, while its rows are in cache); only the kernels of the modes present are
    called, and so compiled."""
    two = bases == 2
    base2 = (data, cols[two], keys[two], out) if two.any() else None
    calls = []
    for kernel, sel in ((kernels[1], ~two & (bases <= _EXACT_MAX_BASE)),
                        (kernels[2], bases > _EXACT_MAX_BASE)):
        if sel.any():
            calls.append((kernel, (data, cols[sel], bases[sel], ks[sel], inv[sel],
                                   keys[sel], out)))

    def chunk(lo, hi):
        if base2 is not None:
            kernels[0](lo, hi, *base2)
        if calls:
            digits = np.empty(64, np.int64)
            for kernel, args in calls:
                kernel(lo, hi, *args, digits)

    run_chunks(chunk, n, max(1, _CHUNK_VALUES // max(d, 1)))


def scramble_index_rows(idx, bases, ks, inv, keys, out, col0: int = 0) -> None:
    """``out[r, col0 + j]`` = Owen-scrambled radical inverse of ``idx[r]`` in
    ``bases[j]`` (``plan`` gives ks, inv and keys; ``out`` C-contiguous float64)."""
    cols = np.arange(col0, col0 + bases.size, dtype=np.int64)
    _run_modes(idx.size, bases.size, bases, ks, inv, keys, cols, _INDEX_KERNELS,
               np.ascontiguousarray(idx, dtype=np.int64), out)


def scramble_point_rows(x, bases, ks, inv, keys, out) -> None:
    """``out[r, j]`` = Owen-scrambled ``x[r, j]`` in base ``bases[j]``."""
    cols = np.arange(bases.size, dtype=np.int64)
    _run_modes(x.shape[0], bases.size, bases, ks, inv, keys, cols, _POINT_KERNELS, x, out)


def plan(bases: np.ndarray, key: np.uint64, dims: np.ndarray):
    """Per-column kernel parameters: digit counts, ``b**-K`` and per-dimension seeds."""
    ks = np.empty(bases.size, np.int64)
    inv = np.empty(bases.size)
    for j, b in enumerate(bases):
        ks[j], inv[j] = digit_count(int(b))
    keys = dimension_keys(key, dims)
    return ks, inv, keys


def dimension_keys(key, dims) -> np.ndarray:
    """The scrambling seed of each dimension: ``hash(key, dim)`` (in NumPy: no kernel)."""
    return hash2_array(np.uint64(key), np.asarray(dims, dtype=np.int64))


def halton_rows(start: int, n: int, d_ri: int, key, out: np.ndarray, col0: int,
                hammersley_n: int) -> None:
    """``scramble="owen"`` for :mod:`lowdisc.halton`: rows ``start..start+n-1``.

    Column ``col0 + j`` is the Owen-scrambled radical inverse of the index in the j-th
    prime base, keyed by its column; for Hammersley sets (``hammersley_n > 0``) column 0,
    ``i / n``, is scrambled in base 2 too, so every coordinate of every point is uniform.
    """
    key = np.uint64(key)
    # the kernels take C-contiguous arrays only (one signature): a view is filled by copy
    direct = out.flags.c_contiguous and out.flags.writeable
    target = out if direct else np.array(out, order="C")
    if hammersley_n:
        first = (np.arange(start, start + n) / hammersley_n)[:, None]
        scrambled = np.empty_like(first)
        two = np.array([2], np.int64)
        ks, inv, keys = plan(two, key, np.array([0]))
        scramble_point_rows(first, two, ks, inv, keys, scrambled)
        target[:, 0] = scrambled[:, 0]
    if d_ri:
        bases = primes(d_ri)
        ks, inv, keys = plan(bases, key, np.arange(col0, col0 + d_ri))
        scramble_index_rows(np.arange(start, start + n, dtype=np.int64), bases, ks, inv,
                            keys, target, col0)
    if not direct:
        out[...] = target


def _as_bases(base, d: int) -> np.ndarray:
    if isinstance(base, numbers.Integral) and not isinstance(base, (bool, np.bool_)):
        return np.full(d, as_int(base, "base", minimum=2, maximum=_MAX_BASE), np.int64)
    arr = np.asarray(base)
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer) or arr.ndim != 1:
        raise TypeError(f"base must be an integer or a 1-D sequence of integers; got {base!r}")
    if arr.size != d:
        raise ValueError(f"base must give one base per dimension ({d}); got {arr.size}")
    if arr.size and (arr.min() < 2 or arr.max() > _MAX_BASE):
        raise ValueError(f"every base must be in [2, {_MAX_BASE}]; got {arr.tolist()}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def owen_scramble(points_or_indices, *, seed=None, base=2) -> np.ndarray:
    """Owen's nested uniform scrambling of points, or of radical inverses of indices.

    Parameters
    ----------
    points_or_indices : array_like
        Either float points of shape ``(n, d)`` in [0, 1) — every coordinate is scrambled
        in its base — or a 1-D integer array of indices ``i`` (``0 <= i < 2**63``), for
        which the scrambled radical inverses :math:`\\phi_b(i)` are computed digit by digit
        from ``i`` (exact, no float round trip).
    seed : None, int, SeedSequence or Generator
        Keys the scrambling; coordinate j uses the permutations of dimension j.
    base : int or sequence of int
        The base of every coordinate, or one per coordinate (e.g. ``lowdisc.primes(d)``
        for Halton points). For indices, a scalar base gives shape ``(n,)`` and a
        sequence of d bases gives ``(n, d)``.

    Returns
    -------
    numpy.ndarray
        float64 scrambled values in [0, 1), of shape ``(n, d)`` (or ``(n,)``).

    Notes
    -----
    Digit k of coordinate :math:`x = \\sum_k a_k b^{-k}` becomes
    :math:`\\pi_{j, k, a_1 \\ldots a_{k-1}}(a_k)`, independent uniform permutations [1]_. See
    the module docstring for the base 2 (Laine–Karras hash) and base b kernels. Each
    scrambled point is uniform on :math:`[0, 1)^d`; a (t, m, s)-net in base b stays one.
    The same seed scrambles the same dimension the same way, so
    ``owen_scramble(radical_inverse(i, 2)[:, None], seed=s)`` equals
    ``owen_scramble(i, seed=s)[:, None]``.

    References
    ----------
    .. [1] A. B. Owen, "Randomly permuted (t, m, s)-nets and (t, s)-sequences", 1995.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import hammersley, owen_scramble
    >>> x = owen_scramble(hammersley(8), seed=1)
    >>> # Still a (0, 3, 2)-net: every 1/8-wide column and every 1/8-high row holds one point
    >>> np.sort((x * 8).astype(int), axis=0).T
    array([[0, 1, 2, 3, 4, 5, 6, 7],
           [0, 1, 2, 3, 4, 5, 6, 7]])
    >>> v = owen_scramble(np.arange(3**2), seed=2, base=3)  # scrambled van der Corput
    >>> np.sort((v * 9).astype(int)).tolist()
    [0, 1, 2, 3, 4, 5, 6, 7, 8]
    """
    key = as_key(seed)
    arr = np.asarray(points_or_indices)
    if arr.dtype != np.bool_ and np.issubdtype(arr.dtype, np.integer):
        if arr.ndim != 1:
            raise ValueError(f"indices must be a 1-D integer array; got shape {arr.shape}")
        if arr.size and arr.min() < 0:
            raise ValueError(f"indices must be non-negative; their minimum is {arr.min()}")
        if arr.dtype == np.uint64 and arr.size and arr.max() >= 2**63:
            raise ValueError(f"indices must be below 2**63; their maximum is {arr.max()}")
        scalar = np.ndim(base) == 0
        bases = _as_bases(base, 1) if scalar else _as_bases(base, np.size(base))
        idx = np.ascontiguousarray(arr, dtype=np.int64)
        check_output_size(idx.size, bases.size, what="scrambled point set")
        out = np.empty((idx.size, bases.size))
        ks, inv, keys = plan(bases, key, np.arange(bases.size))
        if idx.size:
            scramble_index_rows(idx, bases, ks, inv, keys, out)
        return out[:, 0] if scalar else out
    if arr.ndim != 2:
        raise ValueError(
            f"points_or_indices must be points of shape (n, d) or a 1-D integer array of "
            f"indices; got shape {arr.shape} of dtype {arr.dtype}"
        )
    if arr.shape[0] == 0 and arr.shape[1] > 0:
        arr = np.zeros((1, arr.shape[1]))[:0]  # no points: nothing to check or scramble
    x = as_points(arr, "points", closed=False, min_rows=0) if arr.size else arr
    bases = _as_bases(base, x.shape[1])
    ks, inv, keys = plan(bases, key, np.arange(bases.size))
    out = np.empty_like(x)
    if x.size:
        x = np.ascontiguousarray(x)
        # a read-only input would compile the kernels for a second argument type
        scramble_point_rows(x if x.flags.writeable else x.copy(), bases, ks, inv, keys, out)
    return out
