"""Sobol' sequences with Joe and Kuo's direction numbers, optionally randomized.

Point i is the digital sequence :math:`x_i = \\bigoplus_k i_k v_k` in every dimension: the
XOR of the direction numbers :math:`v_k` for the set bits :math:`i_k` of i [1]_. The
direction numbers are Joe and Kuo's ``new-joe-kuo-6.21201`` set [2]_ (search criterion 6,
good two-dimensional projections), read from the copy scipy ships
(``scipy/stats/_sobol_direction_numbers.npz``: the initial numbers :math:`m_k` and the
primitive polynomials) and extended by the Bratley–Fox recurrence. Dimension 0 is the van
der Corput sequence in base 2, as in scipy.

Precision: direction numbers are 64-bit words (binary digit 1/2 in bit 63), so indices go
up to :math:`2^{64} - 1`, and every value is the word's top 53 digits, truncated (never
rounded up to 1). Below index :math:`2^{32}` the unscrambled words have 32 significant
digits and equal scipy's (``bits=32``; ``bits=30``, its default, below :math:`2^{30}`).

Order: the natural order of the index, so ``sobol(n, d, start=a)`` is rows ``a:a+n`` of
``sobol(a + n, d)``. scipy's engine draws the same points in Gray-code order: its row r is
point ``r ^ (r >> 1)`` here, and every block of :math:`2^m` points aligned on a multiple of
:math:`2^m` is the same set in both. No Gray-code state is carried: a kernel starts a
run of rows anywhere from the XOR over the first index's bits, takes the low bits of each
index from a small table (the XOR of :math:`v_k` for every pattern of the lowest L bits)
and the high ones from a word that changes once per :math:`2^L` rows, so every point is
the same bits however the rows are split between calls or threads.

Randomizations (``scramble=``), every one keyed by hashes of the seed and the dimension:

``None``
    The plain sequence.
``"shift"``
    A random digital shift: every coordinate's 64-bit word XORed with a random word of its
    dimension. Each point is uniform; a net stays a net.
``"lms"``
    Matoušek's random linear matrix scramble [3]_ followed by the digital shift above, as
    scipy's ``scramble=True``: dimension j's direction numbers are multiplied (over GF(2))
    by a random lower-triangular 64 x 64 binary matrix with unit diagonal, which keeps the
    t-value of every projection.
``"owen"``
    Owen's nested uniform scrambling [4]_, hash-based: the base-2 scramble of
    :mod:`lowdisc.owen` applied to each 64-bit word, so ``sobol(n, d, scramble="owen",
    seed=s)`` equals ``owen_scramble(sobol(n, d), seed=s)`` bit for bit.

The scipy engine over these points, :class:`lowdisc.Sobol`, is in
:mod:`lowdisc.sobol_engine`, so that :func:`sobol` does not import ``scipy.stats``.

References
----------
.. [1] I. M. Sobol', "On the distribution of points in a cube and the approximate
   evaluation of integrals", USSR Comput. Math. Math. Phys. 7(4) (1967), 86-112.
.. [2] S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
   projections", SIAM J. Sci. Comput. 30(5) (2008), 2635-2654;
   https://web.maths.unsw.edu.au/~fkuo/sobol/.
.. [3] J. Matoušek, "On the L2-discrepancy for anchored boxes", J. Complexity 14 (1998),
   527-556.
.. [4] A. B. Owen, "Scrambling Sobol' and Niederreiter-Xing points", J. Complexity 14
   (1998), 466-489.
"""

from __future__ import annotations

import importlib.util
import os
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from numba.cpython.unsafe.numbers import trailing_zeros

from ._hash import hash2_array
from ._jit import jit
from ._seed import as_key
from ._threads import run_chunks
from ._validate import as_choice, as_int, as_out, check_output_size
from .owen import dimension_keys, owen2_word, word_to_unit

if TYPE_CHECKING:  # static tools see it here; see __getattr__
    from .sobol_engine import Sobol  # noqa: F401

__all__ = ["sobol", "SCRAMBLES", "MAX_DIMENSION"]

#: The valid values of ``scramble``.
SCRAMBLES = (None, "shift", "lms", "owen")
#: The most dimensions Joe and Kuo's table gives.
MAX_DIMENSION = 21201
#: Indices are 64-bit: ``start + n`` is at most this.
MAX_INDEX = 2**64
_BITS = 64
_RANDOMIZED = ("shift", "lms", "owen")
# Streams of the seed's key: the shift's words, the matrices' columns (owen uses the key
# itself, dimension by dimension, as lowdisc.owen_scramble does).
_SHIFT_STREAM, _MATRIX_STREAM = 1, 2
# Coordinates per chunk of run_chunks, and at least this many rows: a chunk's first row
# costs up to 64 d XORs, a block's first row d or 2 d more.
_CHUNK_COORDS = 1 << 18
_MIN_ROWS = 512
# Words in the table of the low index bits (and in a block of the owen kernel's words and
# its keys): 16 KB each, in the L1 cache with the rows being written.
_TABLE_WORDS = 2048


# --- direction numbers ------------------------------------------------------------------


def _joe_kuo_file() -> str:
    # located without importing scipy (importing scipy.stats costs about half a second)
    spec = importlib.util.find_spec("scipy")
    if spec is None or not spec.submodule_search_locations:
        raise ImportError("lowdisc.sobol needs scipy's direction numbers; install scipy")
    return os.path.join(spec.submodule_search_locations[0], "stats",
                        "_sobol_direction_numbers.npz")


@lru_cache(maxsize=1)
def _joe_kuo() -> tuple[np.ndarray, np.ndarray]:
    """Joe and Kuo's primitive polynomials (with both end terms) and initial numbers."""
    with np.load(_joe_kuo_file()) as table:
        return table["poly"].astype(np.uint64), table["vinit"].astype(np.uint64)


def _frozen(*arrays):
    for a in arrays:
        a.setflags(write=False)
    return arrays


@lru_cache(maxsize=4)
def direction_numbers(d: int) -> tuple[np.ndarray, np.ndarray]:
    """``(v, w)`` of dimensions 0..d-1, read-only ``(64, d)`` uint64: ``v[k, j]`` is
    :math:`v_k` of dimension j as a binary fraction word, ``w[k] = v[0] ^ ... ^ v[k]``.

    :math:`m_k` (odd, below :math:`2^{k+1}`) is Joe and Kuo's for k below the polynomial's
    degree s, then :math:`m_k = 2 a_1 m_{k-1} \\oplus 4 a_2 m_{k-2} \\oplus \\cdots \\oplus
    2^s m_{k-s} \\oplus m_{k-s}` (Bratley and Fox [1]_); :math:`v_k = m_k 2^{63-k}`.

    References
    ----------
    .. [1] P. Bratley and B. L. Fox, "Algorithm 659: Implementing Sobol's quasirandom
       sequence generator", ACM Trans. Math. Softw. 14(1) (1988), 88-100.
    """
    poly, vinit = _joe_kuo()
    poly, vinit = poly[:d], vinit[:d]
    s = np.array([int(p).bit_length() - 1 for p in poly.tolist()], np.int64)  # degrees
    m = np.zeros((_BITS, d), np.uint64)  # m[k, j]: rows of all dimensions, contiguous
    m[:vinit.shape[1]] = vinit.T
    m[:, 0] = 1  # dimension 0 (degree 0): every m_k = 1, the van der Corput sequence
    top = int(s.max())
    # a[q][j]: coefficient a_q of dimension j's polynomial x^s + a_1 x^(s-1) + ... + 1
    # (a_s = 1), zero for q past its degree
    a = [np.where(q <= s, (poly >> np.maximum(s - q, 0).astype(np.uint64)) & np.uint64(1),
                  np.uint64(0)).astype(np.uint64) for q in range(top + 1)]
    cols = np.arange(d)
    for k in range(1, _BITS):
        new = (k >= s) & (s > 0)  # the recurrence takes over from the initial numbers
        if not new.any():
            continue
        val = m[np.maximum(k - s, 0), cols]
        for q in range(1, min(k, top) + 1):
            val ^= (a[q] * m[k - q]) << np.uint64(q)
        m[k] = np.where(new, val, m[k])
    v = m << np.arange(_BITS - 1, -1, -1, dtype=np.uint64)[:, None]
    w = np.bitwise_xor.accumulate(v, axis=0)
    return _frozen(v, w)


def _matrix_columns(key, d: int, k: int) -> np.ndarray:
    """Columns 0..k-1 of dimension j's random lower-triangular matrix as words, ``(k, d)``:
    column c holds digit c (bit 63 - c) and random digits below it, hashed from
    ``(j, c)`` (not from d or k: a dimension's matrix is the same in any call)."""
    matrix_key = hash2_array(key, [_MATRIX_STREAM])[0]
    c = np.arange(k, dtype=np.uint64)[:, None]
    h = hash2_array(matrix_key, np.arange(d, dtype=np.uint64) * np.uint64(_BITS) + c)
    diag = np.uint64(1) << (np.uint64(_BITS - 1) - c)
    return (h.reshape(k, d) & (diag - np.uint64(1))) | diag


@lru_cache(maxsize=4)
def _lms_numbers(key, d: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """``(v, w)`` as :func:`direction_numbers`, rows 0..k-1, each dimension's direction
    numbers multiplied by its matrix: L v is the XOR of L's columns c for the digits c set
    in v, and :math:`v_r` has digits 0..r only (so column c meets rows c.. only)."""
    v = direction_numbers(d)[0][:k]
    cols = _matrix_columns(key, d, k)
    out = np.zeros((k, d), np.uint64)
    for c in range(k):
        out[c:] ^= ((v[c:] >> np.uint64(_BITS - 1 - c)) & np.uint64(1)) * cols[c]
    return _frozen(out, np.bitwise_xor.accumulate(out, axis=0))


# --- kernels: one for the linear modes (None, shift, lms: they differ only in their
# tables and shift), one for owen; each fills rows lo:hi (see _rows for the tables). ------


@jit(inline="always")
def _first_h(i, low, v, hrep, d):
    """``hrep[:d] ^=`` the :math:`v_k` of the bits k >= ``low`` of index ``i``."""
    b = i >> np.uint64(low)
    k = low
    while b != np.uint64(0):
        if b & np.uint64(1):
            for j in range(d):
                hrep[j] ^= v[k, j]
        b >>= np.uint64(1)
        k += 1


@jit(inline="always")
def _repeat_h(hrep, d, size):
    """``hrep[:d]`` copied over ``hrep[:size]``, doubling the part filled."""
    filled = d
    while filled < size:
        more = filled if filled < size - filled else size - filled
        copy, done = hrep[filled:filled + more], hrep[:more]  # views: vectorized
        for q in range(more):
            copy[q] = done[q]
        filled += more


@jit(inline="always")
def _next_h(i, low, w, hrep, d):
    """``hrep[:d]``: h of the aligned block that starts at index ``i``, from the one
    before's."""
    c = trailing_zeros(i)  # >= low: the block is aligned
    for j in range(d):
        hrep[j] ^= w[c, j]
    if low > 0:  # w[c] ^ w[low - 1] = v_low ^ ... ^ v_c
        for j in range(d):
            hrep[j] ^= w[low - 1, j]


@jit
def _linear_rows(lo, hi, start, v, w, table, shift, hrep, flat):
    """``flat[r d + j]`` = the word of point ``i = start + r`` in dimension j, XOR
    ``shift[j]``, as a float (``flat`` is the ``(n, d)`` output raveled).

    ``table`` is ``(span, d)`` raveled, ``span = 2**L``: row t is the XOR of :math:`v_k`
    over the bits k < L of t. Point i is ``table[i % span] ^ h``, where ``h`` (the shift
    and the :math:`v_k` of i's bits k >= L) changes once per aligned block of ``span``
    rows, by :math:`v_L \\oplus \\cdots \\oplus v_c` with ``c = ctz(i)`` (LLVM's cttz, one
    instruction). ``hrep`` (``span * d`` words of scratch) holds h once per row of a block,
    so that a block is one flat loop that LLVM vectorizes whatever d is, and no row
    depends on the one before.
    """
    d = shift.size
    span = table.size // d
    low = np.int64(trailing_zeros(np.uint64(span)))
    i = start + np.uint64(lo)
    for j in range(d):
        hrep[j] = shift[j]
    _first_h(i, low, v, hrep, d)
    t = np.int64(i & np.uint64(span - 1))
    r = lo
    while True:
        stop = r + span - t
        stop = hi if hi < stop else stop
        size = (stop - r) * d
        _repeat_h(hrep, d, size)  # h on every row of the block: the loop below is flat
        dst = flat[r * d:stop * d]  # views: indices from 0, which LLVM sees are in range
        src = table[t * d:t * d + size]
        for q in range(size):
            dst[q] = word_to_unit(src[q] ^ hrep[q])
        r = stop
        if r >= hi:
            break
        _next_h(start + np.uint64(r), low, w, hrep, d)
        t = 0


@jit
def _owen_rows(lo, hi, start, v, w, table, shift, hrep, flat, keys):
    """As :func:`_linear_rows` (``shift`` is zero here), each word Owen-scrambled with
    ``keys[q]`` (the d dimension keys repeated once per row of a block) before it is
    converted."""
    d = shift.size
    span = table.size // d
    low = np.int64(trailing_zeros(np.uint64(span)))
    i = start + np.uint64(lo)
    for j in range(d):
        hrep[j] = shift[j]
    _first_h(i, low, v, hrep, d)
    t = np.int64(i & np.uint64(span - 1))
    r = lo
    while True:
        stop = r + span - t
        stop = hi if hi < stop else stop
        size = (stop - r) * d
        _repeat_h(hrep, d, size)  # h on every row of the block: the loop below is flat
        dst = flat[r * d:stop * d]  # views: indices from 0, which LLVM sees are in range
        src = table[t * d:t * d + size]
        for q in range(size):
            dst[q] = word_to_unit(owen2_word(src[q] ^ hrep[q], keys[q]))
        r = stop
        if r >= hi:
            break
        _next_h(start + np.uint64(r), low, w, hrep, d)
        t = 0


# --- Python side ------------------------------------------------------------------------


def _check(n, d, scramble, seed, start, check_size=True):
    n = as_int(n, "n", minimum=0)
    d = as_int(d, "d", minimum=1, maximum=MAX_DIMENSION)
    start = as_int(start, "start", minimum=0)
    if start + n > MAX_INDEX:
        raise ValueError(f"start + n must be at most 2**64 (indices are 64-bit); got "
                         f"start={start}, n={n}")
    if scramble is not None and not isinstance(scramble, str):
        shown = ", ".join(repr(c) for c in SCRAMBLES)
        raise TypeError(f"scramble must be one of {{{shown}}}; got {scramble!r} of type "
                        f"{type(scramble).__name__}")
    scramble = as_choice(scramble, "scramble", SCRAMBLES)
    # a seed given to the plain sequence is still validated (a malformed one is almost
    # surely a bug); None draws no entropy unless a randomization needs it
    key = as_key(seed) if scramble in _RANDOMIZED or seed is not None else np.uint64(0)
    if check_size:
        check_output_size(n, d, what="point set", hint="ask for fewer points or generate "
                          "them in chunks (e.g. sobol(..., start=) or Sobol.points)")
    return n, d, start, scramble, key


def _low_table(v: np.ndarray, low: int) -> np.ndarray:
    """``(2**low, d)`` raveled: row t is the XOR of ``v[k]`` over the set bits k of t."""
    table = np.zeros((1 << low, v.shape[1]), np.uint64)
    for k in range(low):
        table[1 << k:2 << k] = table[:1 << k] ^ v[k]
    table = table.reshape(-1)
    table.setflags(write=False)
    return table


def _rows(start: int, n: int, d: int, scramble, key, out: np.ndarray) -> None:
    """Fill ``out`` (C-contiguous float64 ``(n, d)``, ``n >= 1``) with points
    ``start..start+n-1`` randomized by ``scramble`` keyed by ``key``."""
    # the low index bits come from a table of at most _TABLE_WORDS words (none for
    # d > _TABLE_WORDS / 2), and never more rows than the call has points
    low = min(max(0, (_TABLE_WORDS // d).bit_length() - 1), max(0, (n - 1).bit_length()))
    k = max(1, low, (start + n - 1).bit_length())  # the direction numbers these use
    dims = np.arange(d, dtype=np.int64)
    if scramble == "lms":
        v, w = _lms_numbers(np.uint64(key), d, k)
    else:
        v, w = (a[:k] for a in direction_numbers(d))
    table = _low_table(v, low)
    span = table.shape[0]
    begin = np.uint64(start)
    rows = max(_MIN_ROWS, _CHUNK_COORDS // d)
    flat = out.reshape(-1)
    if scramble in ("shift", "lms"):
        shift = hash2_array(hash2_array(np.uint64(key), [_SHIFT_STREAM])[0], dims)
    else:
        shift = np.zeros(d, np.uint64)
    shift.setflags(write=False)  # every table read-only: one signature per kernel
    if scramble == "owen":
        keys = np.tile(dimension_keys(key, dims), span)
        keys.setflags(write=False)

        def chunk(lo, hi):
            _owen_rows(lo, hi, begin, v, w, table, shift, np.empty(span * d, np.uint64),
                       flat, keys)
    else:
        def chunk(lo, hi):
            _linear_rows(lo, hi, begin, v, w, table, shift, np.empty(span * d, np.uint64),
                         flat)

    run_chunks(chunk, n, rows)


def sobol(n: int, d: int, *, scramble: str | None = None, seed=None, start: int = 0,
          out: np.ndarray | None = None) -> np.ndarray:
    """Points ``start, ..., start + n - 1`` of the ``d``-dimensional Sobol' sequence.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 0``.
    d : int
        Dimension, ``1 <= d <= 21201`` (Joe and Kuo's table).
    scramble : {None, "shift", "lms", "owen"}
        Randomization, see the module docstring.
    seed : None, int, SeedSequence or Generator
        Keys the randomization; validated and otherwise unused for ``scramble=None``.
    start : int
        Index of the first point; ``start + n <= 2**64``.
    out : numpy.ndarray, optional
        A preallocated C-contiguous float64 ``(n, d)`` array to fill and return.

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` float64 points in [0, 1), the top 53 binary digits of 64-bit words.

    Notes
    -----
    Coordinate j of point i is :math:`\\bigoplus_k i_k v_{j,k}` over the binary digits
    :math:`i_k` of i, with Joe and Kuo's direction numbers [1]_, in the natural order of i
    (scipy draws the same points in Gray-code order; see the module docstring). For every
    m and k the points :math:`k 2^m, \\ldots, (k + 1) 2^m - 1` form a (t, m, d)-net in base
    2, and each randomization keeps that. Every point is computable alone, so the result
    does not depend on ``start``'s chunking or the thread count.

    References
    ----------
    .. [1] S. Joe and F. Y. Kuo, "Constructing Sobol sequences with better two-dimensional
       projections", SIAM J. Sci. Comput. 30(5) (2008), 2635-2654.

    Examples
    --------
    >>> from lowdisc import sobol
    >>> sobol(4, 3)
    array([[0.  , 0.  , 0.  ],
           [0.5 , 0.5 , 0.5 ],
           [0.25, 0.75, 0.75],
           [0.75, 0.25, 0.25]])
    >>> sobol(2, 2, start=5)
    array([[0.625, 0.125],
           [0.375, 0.375]])
    >>> x = sobol(256, 2, scramble="owen", seed=1)  # still a (0, 8, 2)-net
    >>> import lowdisc
    >>> lowdisc.t_value(x, 2, 8)
    0
    """
    n, d, start, scramble, key = _check(n, d, scramble, seed, start, check_size=out is None)
    out = as_out(out, (n, d))
    if n:
        _rows(start, n, d, scramble, key, out)
    return out


def __getattr__(name: str):
    # the engine lives in lowdisc.sobol_engine (it imports scipy.stats); found here too
    if name == "Sobol":
        from .sobol_engine import Sobol
        return Sobol
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
