"""Van der Corput radical inverses and Faure's digit permutations."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from . import _radical
from ._radical_digits import TableDigits
from ._threads import run_chunks
from ._validate import as_int, check_output_size

__all__ = ["faure_permutation", "radical_inverse"]

_MAX_BASE = 2**31 - 1
_POINTS = 8192  # points per kernel call (each costs some 10 us from Python)


@lru_cache(maxsize=4096)
def _faure_cached(b: int) -> np.ndarray:
    # The chain of bases the recursion visits, from b down to 2.
    chain = [b]
    while chain[-1] > 2:
        c = chain[-1]
        chain.append(c // 2 if c % 2 == 0 else c - 1)
    sigma = np.array([0, 1], dtype=np.int64) if b >= 2 else np.zeros(1, np.int64)
    for c in reversed(chain[:-1]):
        if c % 2 == 0:
            sigma = np.concatenate([2 * sigma, 2 * sigma + 1])
        else:
            m = (c - 1) // 2
            sigma = sigma + (sigma >= m)
            sigma = np.concatenate([sigma[:m], [m], sigma[m:]])
    sigma.setflags(write=False)
    return sigma


def faure_permutation(b: int) -> np.ndarray:
    """Faure's permutation :math:`\\sigma_b` of ``{0, ..., b-1}``.

    Parameters
    ----------
    b : int
        The base, ``b >= 2``.

    Returns
    -------
    numpy.ndarray
        int64 array: ``sigma[a]`` replaces digit ``a``.

    Notes
    -----
    Defined recursively [1]_: :math:`\\sigma_2 = (0, 1)`; for even ``b``,
    :math:`\\sigma_b = (2\\sigma_{b/2}, 2\\sigma_{b/2} + 1)`; for odd ``b = 2c + 1``, take
    :math:`\\sigma_{b-1}`, add 1 to every entry :math:`\\ge c` and insert ``c`` in the
    middle. Every :math:`\\sigma_b` fixes 0, so permuted radical inverses of finite
    indices stay finite sums. Building it costs O(b).

    References
    ----------
    .. [1] H. Faure, "Good permutations for extreme discrepancy", J. Number Theory 42
       (1992), 47-56.

    Examples
    --------
    >>> from lowdisc import faure_permutation
    >>> faure_permutation(5)
    array([0, 3, 2, 1, 4])
    >>> faure_permutation(7)
    array([0, 2, 5, 3, 1, 4, 6])
    """
    b = as_int(b, "b", minimum=2, maximum=_MAX_BASE)
    # The recursion holds about three arrays of b entries at its last step.
    check_output_size(b, 3, what="Faure permutation (with its workspace)",
                      hint="use a smaller base")
    return _faure_cached(b).copy()


def _as_indices(i, name: str = "i") -> np.ndarray:
    arr = np.asarray(i)
    if arr.dtype == object or arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"{name} must be an array of integers; got dtype {arr.dtype}")
    if arr.size and (arr.min() < 0):
        raise ValueError(f"{name} must be non-negative; its minimum is {arr.min()}")
    if arr.dtype == np.uint64 and arr.size and arr.max() >= 2**63:
        raise ValueError(f"{name} must be below 2**63; its maximum is {arr.max()}")
    return np.asarray(arr, dtype=np.int64, order="C")


def _as_permutation(perm, b: int, name: str = "perm") -> np.ndarray:
    arr = np.asarray(perm)
    if arr.dtype == np.bool_ or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"{name} must be an array of integers; got dtype {arr.dtype}")
    if arr.shape != (b,):
        raise ValueError(f"{name} must have shape ({b},) for base {b}; got shape {arr.shape}")
    if not np.array_equal(np.sort(arr), np.arange(b)):
        raise ValueError(f"{name} must be a permutation of 0..{b - 1}; got {arr.tolist()[:16]}")
    return np.ascontiguousarray(arr, dtype=np.int64)


def radical_inverse(i, base: int = 2, perm=None) -> np.ndarray:
    """The van der Corput radical inverse of integers ``i`` in ``base``.

    Parameters
    ----------
    i : int or array_like of int
        Indices, ``0 <= i < 2**63``.
    base : int
        The base, ``base >= 2``.
    perm : array_like of int, optional
        A permutation of ``{0, ..., base-1}`` applied to every digit (e.g.
        :func:`faure_permutation`). When it moves 0, the infinite run of leading zero
        digits contributes too (summed to float64 resolution).

    Returns
    -------
    numpy.ndarray
        float64 values in [0, 1), of the shape of ``i``.

    Notes
    -----
    For :math:`i = \\sum_k a_k b^k`,
    :math:`\\phi_b(i) = \\sum_k \\sigma(a_k)\\, b^{-k-1}`. The low digits are summed as an
    exact integer and the result rounded once or twice, so the value is within about
    one ulp of the exact one for every index below :math:`2^{63}`.

    Examples
    --------
    >>> from lowdisc import radical_inverse
    >>> radical_inverse([0, 1, 2, 3, 4, 5], base=2)
    array([0.   , 0.5  , 0.25 , 0.75 , 0.125, 0.625])
    >>> radical_inverse(7, base=3)  # 7 = 21 in base 3, so 1/3 + 2/9
    array(0.55555556)
    """
    base = as_int(base, "base", minimum=2, maximum=_MAX_BASE)
    idx = _as_indices(i)
    if perm is None:
        digits = None
    else:
        digits = TableDigits(_as_permutation(perm, base).copy(), np.zeros(1, np.int64))
        # One signature: every caller hands the kernels read-only tables.
        for a in digits:
            a.setflags(write=False)
    k, inv_bk = _radical.digit_split(base)
    flat = idx.ravel()
    if not flat.flags.writeable:
        flat = flat.copy()  # one signature: the kernel takes writable index arrays
    out = np.empty(flat.size)
    run_chunks(_radical.radical_inverse_points, flat.size, _POINTS, flat, base, k, inv_bk, digits,
               out)
    return out.reshape(idx.shape)
