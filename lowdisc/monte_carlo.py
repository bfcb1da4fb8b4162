"""The Monte Carlo baselines: independent uniform points and Latin hypercubes."""

from __future__ import annotations

import numpy as np

from ._hash import hash3, hash4, to_unit
from ._jit import jit
from ._seed import as_key
from ._threads import run_chunks
from ._validate import as_int, check_output_size

__all__ = ["random_points", "latin_hypercube"]

_ONE_MINUS_EPS = 1.0 - 2.0**-53
_MAX_D = 2**31  # coordinates are hashed with 32-bit-safe int64 indices


# Rows per chunk of run_chunks: enough work per call (~64k coordinates) that the
# dispatch of a chunk is negligible, few enough that two threads share small sets.
_CHUNK_VALUES = 1 << 16


def chunk_rows(d: int) -> int:
    """Rows per chunk for rows of ``d`` values (depends on ``d`` only, never on threads)."""
    return max(1, _CHUNK_VALUES // max(d, 1))


@jit
def uniform_rows(lo, hi, key, start, out):
    """``out[i, j] = u(key, start + i, j)`` for rows ``lo <= i < hi``: the counter-based
    uniform numbers of :func:`random_points` (and of ``integrate``'s ``"mc"``)."""
    d = out.shape[1]
    for i in range(lo, hi):
        for j in range(d):
            out[i, j] = to_unit(hash3(key, start + i, j))


@jit
def _lhs_rows(lo, hi, key, ranks, out):
    n, d = out.shape
    for i in range(lo, hi):
        for j in range(d):
            v = (ranks[i, j] + to_unit(hash4(key, 1, i, j))) / n
            out[i, j] = _ONE_MINUS_EPS if _ONE_MINUS_EPS < v else v  # min, no overload


@jit
def _rank_keys(lo, hi, key, keys):
    """``keys[j, i] = hash(key, 0, j, i)`` for columns ``lo <= j < hi``."""
    n = keys.shape[1]
    for j in range(lo, hi):
        for i in range(n):
            keys[j, i] = hash4(key, 0, j, i)


def fill_uniform(key, start: int, out: np.ndarray) -> np.ndarray:
    """Fill ``out`` (C-contiguous float64, ``(n, d)``) with :func:`uniform_rows`."""
    n, d = out.shape
    run_chunks(uniform_rows, n, chunk_rows(d), np.uint64(key), np.int64(start), out)
    return out


def random_points(n: int, d: int, *, seed=None) -> np.ndarray:
    """``n`` independent uniform points in ``[0, 1)^d`` (counter-based).

    Parameters
    ----------
    n, d : int
        Number of points (``n >= 0``) and dimension (``d >= 1``).
    seed : None, int, SeedSequence or Generator
        Point i, coordinate j is a hash of the seed's key, i and j, so the first rows
        of a larger request are the same numbers.

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` float64, each value a multiple of :math:`2^{-53}` in [0, 1).

    Examples
    --------
    >>> from lowdisc import random_points
    >>> x = random_points(1000, 3, seed=1)
    >>> x.shape, bool((x >= 0).all() and (x < 1).all())
    ((1000, 3), True)
    >>> bool((random_points(10, 3, seed=1) == x[:10]).all())
    True
    """
    n = as_int(n, "n", minimum=0)
    d = as_int(d, "d", minimum=1, maximum=_MAX_D)
    key = as_key(seed)
    check_output_size(n, d, what="point set")
    return fill_uniform(key, 0, np.empty((n, d)))


def latin_hypercube(n: int, d: int, *, seed=None) -> np.ndarray:
    """A Latin hypercube sample: one point in each of the ``n`` slices of every axis.

    Parameters
    ----------
    n, d : int
        Number of points (``n >= 0``) and dimension (``d >= 1``).
    seed : None, int, SeedSequence or Generator
        Keys the permutations and the jitter.

    Returns
    -------
    numpy.ndarray
        ``(n, d)`` points :math:`x_{ij} = (\\pi_j(i) + u_{ij}) / n` with independent
        uniform permutations :math:`\\pi_j` and uniform jitter :math:`u_{ij}` [1]_.

    References
    ----------
    .. [1] M. D. McKay, R. J. Beckman and W. J. Conover, "A comparison of three methods
       for selecting values of input variables in the analysis of output from a computer
       code", Technometrics 21 (1979), 239-245.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import latin_hypercube
    >>> x = latin_hypercube(8, 2, seed=3)
    >>> np.sort(np.floor(x * 8), axis=0)[:, 0]
    array([0., 1., 2., 3., 4., 5., 6., 7.])
    """
    n = as_int(n, "n", minimum=0)
    d = as_int(d, "d", minimum=1, maximum=_MAX_D)
    key = as_key(seed)
    if n == 0:
        return np.empty((0, d))
    check_output_size(n, d, 3, what="Latin hypercube (with its sort keys)")
    # Sorting n independent hashes gives a uniformly random permutation per column.
    keys = np.empty((d, n), np.uint64)
    run_chunks(_rank_keys, d, max(1, _CHUNK_VALUES // n), key, keys)
    order = np.argsort(keys, axis=1, kind="stable")
    ranks = np.empty((n, d), np.int64)
    ranks[order.T, np.arange(d)] = np.arange(n)[:, None]
    out = np.empty((n, d))
    run_chunks(_lhs_rows, n, chunk_rows(d), key, ranks, out)
    return out
