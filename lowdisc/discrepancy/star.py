"""The star discrepancy: exact in any dimension where the work fits a budget, and a lower
bound by threshold accepting."""

from __future__ import annotations

from itertools import combinations

import numpy as np

from .._seed import as_key
from .._validate import as_int
from . import _star_kernels as K
from ._common import as_sample, finish
from ._star_cost import max_points, star_seconds
from ._star_exact import Budget, check_budget, exact_star, fmt_seconds, projection_floor
from ._star_search import coordinate_grids, threshold_accepting

__all__ = ["star", "star_lower_bound", "MAX_STAR3_POINTS", "STAR_BUDGET"]

#: The default ``budget`` of :func:`star`, in seconds: the largest estimated time it
#: accepts (see :func:`star`'s Notes for the estimate).
STAR_BUDGET = 600.0

#: The most points :func:`star` computes in three dimensions within its default budget
#: (:data:`STAR_BUDGET`), by its estimate of the time; above, it refuses unless given a
#: larger ``budget``.
MAX_STAR3_POINTS = max_points(3, STAR_BUDGET)

# 2-D projections enter star_lower_bound while d(d - 1)/2 stays this small.
_MAX_PROJECTION_PAIRS = 120


def star(x, *, budget=STAR_BUDGET):
    r"""The exact star discrepancy (anchored boxes), in any dimension.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.
    budget : float
        The largest estimated time, in seconds, to accept (``math.inf``: no limit); the
        default is :data:`STAR_BUDGET` (10 minutes). A computation that runs past twice
        its budget (or the budget plus 10 s) is stopped.

    Returns
    -------
    float or numpy.ndarray
        :math:`D^*_n`; an array of shape ``(r,)`` for ``(r, n, d)`` input.

    Raises
    ------
    ValueError
        When the estimated time exceeds ``budget``, or the computation was stopped: the
        message gives the estimate and points to :func:`star_bounds`, which brackets the
        value between guaranteed lower and upper bounds in any dimension.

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
    - d >= 3: a branch and bound over brackets of box corners, in the manner of
      Thiémard's bracketing covers [2]_, whose bound for a bracket is separable in the
      coordinates where Dobkin, Eppstein and Mitchell's decomposition [3]_ makes the
      count so: exact at every bracket of one corner, and off by the square of a
      bracket's width where a plain bracketing bound is off by the width itself. Its
      worst case is exponential in d, but on Halton, Sobol' and random points it runs in
      about n**1.6 to n**2 for d = 3 and n**(d/2) or less up to d = 10 (on 2 cores,
      20,000 Halton points in d = 3 take about 1 s, 4,000 in d = 4 0.5 s, 2,400 in
      d = 6 5 s, 1,000 in d = 8 7 s: ``benchmarks/results/discrepancy_star.md``).

    Computing it is NP-hard in the dimension [4]_. Before starting, ``star`` estimates
    its time from ``n`` and ``d`` by a table measured on Owen-scrambled Sobol' points,
    the hardest sets tried (Halton and random points take 2 to 10 times less), and
    refuses when the estimate exceeds ``budget``: the time depends on the points, and
    the estimate is typically from above. In three dimensions the default budget
    admits :data:`MAX_STAR3_POINTS` points.

    The values are computed as ``a1 * a2 * ... - c / n`` (and ``c / n - ...``), the
    products in coordinate order, to the rounding of that expression: bit for bit what
    an enumeration of every box computes.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM 1992, ch. 2.
    .. [2] E. Thiémard, "An algorithm to compute bounds for the star discrepancy",
       J. Complexity 17 (2001), 850-880.
    .. [3] D. P. Dobkin, D. Eppstein, D. P. Mitchell, "Computing the discrepancy with
       applications to supersampling patterns", ACM Trans. Graph. 15 (1996), 354-376.
    .. [4] M. Giannopoulos, C. Knauer, M. Wahlström, D. Werner, "Hardness of discrepancy
       computation and epsilon-net verification in high dimension", J. Complexity 28
       (2012), 162-176.

    Examples
    --------
    >>> from lowdisc.discrepancy import star
    >>> star([[0.25], [0.75]])  # the centered grid: 1/(2n)
    0.25
    >>> star([[0.25, 0.25], [0.25, 0.75], [0.75, 0.25], [0.75, 0.75]])  # 1 - (3/4)**2
    0.4375
    >>> star([[0.5, 0.5, 0.5, 0.5]])  # one point: 1 - 0.5**4, the box just below it
    0.9375
    """
    sample, batched = as_sample(x)
    budget = check_budget(budget)
    r, n, d = sample.shape
    estimate = r * star_seconds(n, d)
    work = Budget(estimate, budget, (
        f"star of {r if batched else 'a'} set{'s' if batched else ''} of n = {n} points "
        f"in d = {d} dimensions is estimated to take {fmt_seconds(estimate)}, over "
        f"its budget of {budget:g} s: use star_bounds(x) for guaranteed "
        f"lower and upper bounds, or pass a larger budget= (in seconds)"))
    values = []
    for p in sample:
        found = exact_star(p, deadline=work.deadline)
        if found is None:
            raise work.exceeded("star", (
                ": these points are harder than the estimate assumes. Use star_bounds(x) "
                "for guaranteed lower and upper bounds, or pass a larger budget="))
        values.append(found[0])
    return finish(values, batched)


def _bound_one(x: np.ndarray, iterations: int, restarts: int, key) -> float:
    n, d = x.shape
    # Exact discrepancies of projections are discrepancies of boxes of x.
    best = projection_floor(x)[0]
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
    :func:`star` and brute force). :func:`star_bounds` adds to it an upper bound, and
    the box that realizes the lower one.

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
