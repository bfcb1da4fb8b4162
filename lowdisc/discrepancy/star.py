"""The star discrepancy: exact for d <= 3, a lower bound by threshold accepting beyond."""

from __future__ import annotations

from itertools import combinations

import numpy as np

from .._seed import as_key
from .._validate import as_int
from . import _star_kernels as K
from ._common import as_sample, finish
from ._star_search import coordinate_grids, threshold_accepting

__all__ = ["star", "star_lower_bound", "MAX_STAR3_POINTS"]

#: The largest point set :func:`star` handles in three dimensions (O(n**2.5): about
#: 20 seconds on one core at this size).
MAX_STAR3_POINTS = 8192
# 2-D projections enter star_lower_bound while d(d - 1)/2 stays this small.
_MAX_PROJECTION_PAIRS = 120


def _star_one(x: np.ndarray) -> float:
    n, d = x.shape
    if d == 1:
        return float(K.star1d(np.sort(x[:, 0])))
    if d == 2:
        return float(K.star2d(x))
    # Boxes with a_k = 1 in one coordinate are the projections' boxes: a lower bound
    # that lets the three-dimensional sweep skip most blocks.
    floor = max(K.star2d(np.ascontiguousarray(x[:, list(p)])) for p in combinations(range(3), 2))
    return float(K.star3d(x, floor))


def star(x):
    r"""The exact star discrepancy (anchored boxes), for d <= 3.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, ``d <= 3``, or ``(r, n, d)``
        for ``r`` point sets.

    Returns
    -------
    float or numpy.ndarray
        :math:`D^*_n`; an array of shape ``(r,)`` for ``(r, n, d)`` input.

    Raises
    ------
    ValueError
        For ``d > 3`` (use :func:`star_lower_bound`), or ``d = 3`` with more than
        :data:`MAX_STAR3_POINTS` points.

    Notes
    -----
    .. math:: D^*_n = \sup_{a \in [0, 1]^d}
              \left| \lambda([0, a)) - \frac{\#\{i : x_i \in [0, a)\}}{n} \right|,

    the supremum over boxes anchored at the origin; it is attained, as a limit of open
    or closed boxes, on the grid of point coordinates (and 1) [1]_. Methods:

    - d = 1: the closed form :math:`\max_i \max(i/n - x_{(i)}, x_{(i)} - (i-1)/n)`,
      O(n log n);
    - d = 2: a sweep over the first coordinate with sqrt-decomposed convex hulls over
      the second, O(n**1.5) time, O(n) memory (2**16 points take about half a
      second);
    - d = 3: the two-dimensional sweep for every prefix in the first coordinate,
      O(n**2.5), the prefixes spread over threads.

    Computing it is NP-hard in the dimension [2]_: for d > 3 use
    :func:`star_lower_bound`. The values are computed as ``a1 * a2 - c / n``, to the
    rounding of that expression.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM 1992, ch. 2.
    .. [2] M. Giannopoulos, C. Knauer, M. Wahlström, D. Werner, "Hardness of discrepancy
       computation and epsilon-net verification in high dimension", J. Complexity 28
       (2012), 162-176.

    Examples
    --------
    >>> from lowdisc.discrepancy import star
    >>> star([[0.25], [0.75]])  # the centered grid: 1/(2n)
    0.25
    >>> star([[0.25, 0.25], [0.25, 0.75], [0.75, 0.25], [0.75, 0.75]])  # 1 - (3/4)**2
    0.4375
    """
    sample, batched = as_sample(x)
    n, d = sample.shape[1:]
    if d > 3:
        raise ValueError(
            f"star computes the exact star discrepancy for d <= 3; got d = {d}. It is "
            f"NP-hard in the dimension: use star_lower_bound(x) for a lower bound found "
            f"by threshold accepting, or l2_star(x) for the L2 analogue"
        )
    if d == 3 and n > MAX_STAR3_POINTS:
        raise ValueError(
            f"star in three dimensions is O(n**2.5) and handles at most "
            f"{MAX_STAR3_POINTS} points; got n = {n}. Use star_lower_bound(x) for a lower "
            f"bound, or star on a two-dimensional projection (its boxes are boxes of x)"
        )
    return finish([_star_one(p) for p in sample], batched)


def _bound_one(x: np.ndarray, iterations: int, restarts: int, key) -> float:
    n, d = x.shape
    # Exact discrepancies of projections are discrepancies of boxes of x.
    best = max(float(K.star1d(np.sort(x[:, k]))) for k in range(d))
    if d >= 2 and d * (d - 1) // 2 <= _MAX_PROJECTION_PAIRS:
        best = max(best, max(float(K.star2d(np.ascontiguousarray(x[:, list(p)])))
                             for p in combinations(range(d), 2)))
    if d >= 3 and iterations > 0:
        grid, sizes = coordinate_grids(x)
        best = max(best, float(threshold_accepting(x, grid, sizes, iterations, restarts, key)))
    return best


def star_lower_bound(x, *, iterations: int = 1000, restarts: int = 8, seed=None):
    r"""A lower bound of the star discrepancy in any dimension (threshold accepting).

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)``.
    iterations : int
        Steps of each search (``>= 0``); the cost is
        O(restarts * iterations * n * d).
    restarts : int
        Independent searches of each half, :math:`\delta^+` and :math:`\delta^-`
        (``>= 1``).
    seed : None, int, SeedSequence or Generator
        Randomness of the search; the bound is a function of ``(x, iterations,
        restarts, seed)`` only, whatever the thread count.

    Returns
    -------
    float or numpy.ndarray
        The largest local discrepancy found: :math:`\le D^*_n` (up to the rounding
        of the volume), never an estimate from above.

    Notes
    -----
    The bound is the largest of: the exact star discrepancies of the one-dimensional
    projections, of the two-dimensional projections (while there are at most 120 of
    them), and the best box found by threshold accepting [1]_ with the snapping and
    separate searches of :math:`\delta^+` and :math:`\delta^-` of Gnewuch, Wahlström
    and Winzen [2]_. For d <= 2 it is exact. On small sets in three and four dimensions
    the default search finds the exact value in most cases (tested against
    :func:`star` and brute force).

    References
    ----------
    .. [1] P. Winker, K.-T. Fang, "Application of threshold-accepting to the evaluation
       of the discrepancy of a set of points", SIAM J. Numer. Anal. 34 (1997),
       2028-2042.
    .. [2] M. Gnewuch, M. Wahlström, C. Winzen, "A new randomized algorithm to
       approximate the star discrepancy based on threshold accepting", SIAM J. Numer.
       Anal. 50 (2012), 781-807.

    Examples
    --------
    >>> import lowdisc
    >>> from lowdisc.discrepancy import star, star_lower_bound
    >>> x = lowdisc.halton(64, 3)
    >>> star_lower_bound(x, seed=1) <= star(x)
    True
    """
    iterations = as_int(iterations, "iterations", minimum=0)
    restarts = as_int(restarts, "restarts", minimum=1)
    key = as_key(seed)
    sample, batched = as_sample(x)
    return finish([_bound_one(p, iterations, restarts, key) for p in sample], batched)
