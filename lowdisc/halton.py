"""Halton sequences and Hammersley point sets, optionally digit-scrambled.

Scrambling options (``scramble=``):

``None``
    Plain radical inverses in the prime bases 2, 3, 5, ...
``"faure"``
    Faure's deterministic permutation :math:`\\sigma_b` applied to every digit: the
    paper's "scrambled Halton" (Kollig and Keller 2002, Section 6), which removes the
    correlation of high-dimensional projections.
``"random"``
    An independent pseudo-random permutation for every (dimension, digit position),
    keyed by the seed (random digit scrambling); zero digits are permuted too.
``"owen"``
    Owen's nested uniform scrambling, hash-based (see :mod:`lowdisc.owen`): the
    permutation of each digit depends on the digits before it, so every point is uniform
    and nets stay nets. For Hammersley sets the first coordinate is scrambled too.

The scipy engine over these points, :class:`lowdisc.Halton`, is in
:mod:`lowdisc.halton_engine`, so that these functions do not import ``scipy.stats``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from . import _radical
from . import owen as _owen
from ._radical_digits import FaureDigits, HashedDigits, TableDigits, identity_digits
from ._seed import as_key
from ._threads import run_chunks
from ._validate import as_choice, as_int, as_out, check_output_size
from .primes import MAX_DIMENSION, primes
from .radical_inverse import _faure_cached

if TYPE_CHECKING:  # static tools see it here (docs link lowdisc.halton.Halton); see __getattr__
    from .halton_engine import Halton  # noqa: F401

__all__ = ["halton", "hammersley", "SCRAMBLES"]

#: The valid values of ``scramble``.
SCRAMBLES = (None, "faure", "random", "owen")
_MAX_INDEX = 2**63
# Faure tables are kept for the leading bases up to this many entries in all (about
# the first 2,000 dimensions); later bases evaluate the recursion per digit instead.
_FAURE_TABLE_BUDGET = 1 << 24
# Block tables of the lowest digits (see lowdisc._radical): entries per table, and in all.
_BLOCK_TARGET = 8192
_BLOCK_BUDGET = 1 << 23
# Dimensions per chunk of the block-table build (a table is up to 8192 additions): enough
# that a kernel call's fixed cost (some 10-30 us from Python) stays below a few percent.
_TABLE_DIMS = 64
# Coordinates per chunk of the row kernels (at least _radical.CHUNK rows): each call from
# Python costs some 30 us (dispatch and the chunk's digit set-up, O(d K) divisions).
_CHUNK_COORDS = 1 << 18


@lru_cache(maxsize=16)
def _plan(d: int, scramble: str | None):
    """Per-column kernel parameters for radical-inverse dimensions 0..d-1: the bases,
    digit counts K, ``b**-K`` and the digit permutation (see
    :mod:`lowdisc._radical_digits`; for ``"random"`` the sequence dimensions, which the
    caller keys with its seed)."""
    bases = primes(d)
    ks = np.empty(d, np.int64)
    inv = np.empty(d)
    for j, b in enumerate(bases):
        ks[j], inv[j] = _radical.digit_split(int(b))
    if scramble is None:
        digits = identity_digits(d, int(bases.max()))  # None in direct_rows: see _rows
    elif scramble == "random":
        digits = np.arange(d, dtype=np.int64)
    else:
        sizes = np.cumsum(bases)
        n_tab = int(np.searchsorted(sizes, _FAURE_TABLE_BUDGET, side="right"))
        offs = np.full(d, -1, np.int64)  # -1: Faure's recursion, per digit
        offs[:n_tab] = sizes[:n_tab] - bases[:n_tab]
        table = (np.concatenate([_faure_cached(int(b)) for b in bases[:n_tab]]) if n_tab
                 else np.zeros(1, np.int64))
        digits = (TableDigits if n_tab == d else FaureDigits)(table, offs)
    for a in (bases, ks, inv, *(digits if isinstance(digits, tuple) else ())):
        if isinstance(a, np.ndarray):
            a.setflags(write=False)
    return bases, ks, inv, digits


def _digits(plan_digits, key):
    """The kernels' permutation argument of a plan, keyed by ``key`` where random."""
    if isinstance(plan_digits, np.ndarray):
        return HashedDigits(np.uint64(key), plan_digits)
    return plan_digits


def _check_common(n, d, scramble, seed, *, start=0, d_name="d", check_size=True):
    n = as_int(n, "n", minimum=0)
    d = as_int(d, d_name, minimum=1, maximum=MAX_DIMENSION)
    start = as_int(start, "start", minimum=0)
    if start + n > _MAX_INDEX:
        raise ValueError(
            f"start + n must be at most 2**63 (indices are 63-bit); got start={start}, n={n}"
        )
    if scramble is not None and not isinstance(scramble, str):
        shown = ", ".join(repr(c) for c in SCRAMBLES)
        raise TypeError(f"scramble must be one of {{{shown}}}; got {scramble!r} of type "
                        f"{type(scramble).__name__}")
    scramble = as_choice(scramble, "scramble", SCRAMBLES)
    # A seed given with a deterministic scramble is still validated (a malformed one is
    # almost surely a bug) and its key ignored by the kernels; None draws no entropy
    # unless a random scramble needs it.
    randomized = scramble in ("random", "owen")
    key = as_key(seed) if randomized or seed is not None else np.uint64(0)
    if check_size:
        check_output_size(n, d, what="point set")
    return n, d, start, scramble, key


def _block_digits(bases: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """How many low digits each dimension folds into its block table, the tables' sizes
    (``bases ** ls``; 0 without a table), their offsets and their total size.

    Blocks of up to 8192 entries (never more than ``n``, so short runs build small
    tables) or of ``b`` entries for larger bases; dimensions past the table budget
    get none.
    """
    limit = min(n, _BLOCK_TARGET)
    ls = np.zeros(bases.size, np.int64)
    sizes = np.zeros(bases.size, np.int64)
    total = 0
    for j, b in enumerate(bases.tolist()):
        if b <= limit:
            L, B = 0, 1
            while B * b <= limit:
                B *= b
                L += 1
        elif b <= n:
            L, B = 1, b
        else:
            continue
        if total + B > _BLOCK_BUDGET:
            break
        ls[j], sizes[j] = L, B
        total += B
    toffs = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
    return ls, sizes, toffs, total


def _rows(start, n, d_ri, scramble, key, out, col0, hammersley_n):
    if scramble == "owen":
        _owen.halton_rows(start, n, d_ri, key, out, col0, hammersley_n)
        return
    if d_ri == 0:
        if hammersley_n:
            out[:, 0] = np.arange(start, start + n) / hammersley_n
        return
    bases, ks, inv, digits = _plan(d_ri, scramble)
    digits = _digits(digits, key)
    ls, sizes, toffs, size = _block_digits(bases, n)
    nl = np.empty(max(size, 1))
    nb = int(np.argmin(ls)) if ls[-1] == 0 else d_ri  # the columns with tables, a prefix
    sizes = sizes[:nb]
    # The blocks the rows start + [0, n) touch, per column with a table.
    first = np.zeros(d_ri, np.int64)
    first[:nb] = start // sizes
    hoffs = np.zeros(d_ri + 1, np.int64)
    hoffs[1:nb + 1] = np.cumsum((start + n - 1) // sizes - first[:nb] + 1)
    hoffs[nb + 1:] = hoffs[nb]
    blocks = max(int(hoffs[-1]), 1)
    nh, th = np.empty(blocks), np.empty(blocks)
    run_chunks(_radical.block_tables, d_ri, _TABLE_DIMS, bases, ks, ls, toffs, digits, nl,
               first, hoffs, nh, th)
    rows = max(_radical.CHUNK, _CHUNK_COORDS // d_ri)
    if nb:
        run_chunks(_radical.table_rows, n, rows, start, nb, sizes, inv, toffs, nl, first,
                   hoffs, nh, th, out, col0, hammersley_n)
    elif hammersley_n:
        out[:, 0] = np.arange(start, start + n) / hammersley_n  # correctly rounded, as above
    if nb < d_ri:
        # plain: no permutation at all where every coordinate is permuted (_radical_digits)
        direct = None if scramble is None else digits
        run_chunks(_radical.direct_rows, n, rows, start, nb, bases, ks, inv, direct, out, col0)


def halton(n: int, d: int, *, start: int = 0, scramble: str | None = None, seed=None,
           out: np.ndarray | None = None) -> np.ndarray:
    """Points ``start, ..., start + n - 1`` of the ``d``-dimensional Halton sequence.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 0``.
    d : int
        Dimension, ``1 <= d <= MAX_DIMENSION``; coordinate j uses the j-th prime base.
    start : int
        Index of the first point; ``start + n <= 2**63``.
    scramble : {None, "faure", "random", "owen"}
        Digit scrambling, see the module docstring.
    seed : None, int, SeedSequence or Generator
        Keys the random permutations of ``scramble="random"`` and ``"owen"``; validated
        and otherwise unused.
    out : numpy.ndarray, optional
        A preallocated C-contiguous float64 ``(n, d)`` array to fill and return.

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` float64 points in [0, 1).

    Notes
    -----
    Coordinate j of point i is :math:`\\phi_{p_j}(i)` with digits permuted as chosen
    [1]_. Every point is computable alone, so ``halton(n, d, start=a)`` equals rows
    ``a:a+n`` of ``halton(a + n, d)`` bit for bit, for any thread count.

    References
    ----------
    .. [1] J. H. Halton, "On the efficiency of certain quasi-random sequences of points
       in evaluating multi-dimensional integrals", Numer. Math. 2 (1960), 84-90.

    Examples
    --------
    >>> from lowdisc import halton
    >>> halton(4, 2)
    array([[0.        , 0.        ],
           [0.5       , 0.33333333],
           [0.25      , 0.66666667],
           [0.75      , 0.11111111]])
    >>> halton(2, 3, start=1, scramble="faure")
    array([[0.5       , 0.33333333, 0.6       ],
           [0.25      , 0.66666667, 0.4       ]])
    """
    n, d, start, scramble, key = _check_common(n, d, scramble, seed, start=start,
                                               check_size=out is None)
    out = as_out(out, (n, d))
    if n:
        _rows(start, n, d, scramble, key, out, 0, 0)
    return out


def hammersley(n: int, d: int = 2, *, scramble: str | None = None, seed=None,
               out: np.ndarray | None = None) -> np.ndarray:
    """The ``n``-point Hammersley set in ``d`` dimensions.

    Parameters
    ----------
    n : int
        Number of points, ``n >= 0``.
    d : int
        Dimension, ``1 <= d <= MAX_DIMENSION``.
    scramble : {None, "faure", "random", "owen"}
        Digit scrambling of the radical-inverse coordinates (the first, ``i / n``, is
        left as it is, except by ``"owen"``, which scrambles it in base 2).
    seed : None, int, SeedSequence or Generator
        Keys ``scramble="random"`` and ``"owen"``.
    out : numpy.ndarray, optional
        A preallocated C-contiguous float64 ``(n, d)`` array to fill and return.

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` float64 points in [0, 1): point i is
        :math:`(i/n, \\phi_2(i), \\phi_3(i), \\ldots)`.

    Notes
    -----
    For ``n = 2**m`` the 2-D set (scrambled or not) is a (0, m, 2)-net in base 2: every
    elementary interval of volume :math:`2^{-m}` holds exactly one point [1]_.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM, 1992, Chapter 4.

    Examples
    --------
    >>> from lowdisc import hammersley
    >>> hammersley(4)
    array([[0.  , 0.  ],
           [0.25, 0.5 ],
           [0.5 , 0.25],
           [0.75, 0.75]])
    """
    n, d, _, scramble, key = _check_common(n, d, scramble, seed, check_size=out is None)
    out = as_out(out, (n, d))
    if n:
        _rows(0, n, d - 1, scramble, key, out, 1, n)
    return out


def __getattr__(name: str):
    # The engine moved to lowdisc.halton_engine (it imports scipy.stats, which the
    # functions here do not need); code that imported it from here still finds it.
    if name == "Halton":
        from .halton_engine import Halton
        return Halton
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
