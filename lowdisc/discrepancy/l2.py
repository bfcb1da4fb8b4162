"""L2 discrepancies: Warnock's L2-star and Hickernell's centered, wrap-around, mixture
and symmetric discrepancies.

Each function returns the discrepancy itself, the square root of the closed form.
``scipy.stats.qmc.discrepancy`` returns the square for ``"CD"``, ``"WD"`` and ``"MD"``
but the root for ``"L2-star"``; each docstring states its mapping.

Accuracy: the closed forms are small differences of large sums (at n = 2**14 the pair
sum is ~1e8 times n**2 D**2), so every term is carried as an exact or nearly exact
double-double, the sums in double-double, and the three parts are combined exactly (in
rational arithmetic) before the square root. Against exact rational arithmetic the
result is right to its final rounding (tested with :mod:`fractions` and exact integer
sums); a plain double sum loses four or more digits at n = 2**11.

Cost: O(n**2 d) time and O(n d) memory, the blocks of the pair sum spread over threads
(``numba.set_num_threads`` sets the thread count; small inputs run on one thread),
except :func:`l2_star` for d <= 2, which is O(n log n). The value does not depend on
the thread count. A first call compiles the kernels of the one metric it computes.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from . import _kernels as K
from ._common import as_sample, check_dimension, finish
from ._dd import to_fraction
from ._sweep import l2_star_pair_sum

__all__ = ["l2_star", "centered_l2", "wraparound_l2", "mixture_l2", "symmetric_l2"]

# Per metric: kernel code, the constant A_d as a function of d, the power of two each
# kernel factor is scaled by, and the largest d for which no sum over- or underflows.
_METRICS = {
    "l2_star": (K.L2_STAR, lambda d: Fraction(1, 3) ** d, 1, 600),
    "centered_l2": (K.CENTERED, lambda d: Fraction(13, 12) ** d, 1, 1000),
    "wraparound_l2": (K.WRAPAROUND, lambda d: -Fraction(4, 3) ** d, 1, 1000),
    "mixture_l2": (K.MIXTURE, lambda d: Fraction(19, 12) ** d, 1, 1000),
    # Factors halved so the pair terms stay below 1: D**2 = 2**d * (scaled form).
    "symmetric_l2": (K.SYMMETRIC, lambda d: Fraction(2, 3) ** d, 2, 1000),
}


def _squared(x: np.ndarray, name: str) -> Fraction:
    """D**2 of one point set (n, d), exactly combined from the kernel sums."""
    kind, constant, unscale, _ = _METRICS[name]
    n, d = x.shape
    single_h, single_l, diag_h, diag_l = K.point_sums(x, kind)
    if kind == K.L2_STAR and d <= 2:
        pair_h, pair_l = l2_star_pair_sum(x)
    else:
        pair_h, pair_l = K.pair_sum(x, kind)
    single = to_fraction(single_h, single_l) if kind != K.WRAPAROUND else Fraction(0)
    pairs = to_fraction(diag_h, diag_l) + 2 * to_fraction(pair_h, pair_l)
    d2 = constant(d) - Fraction(2, n) * single + pairs / (n * n)
    return d2 * Fraction(unscale) ** d


def _evaluate(x, name: str, label: str):
    sample, batched = as_sample(x)
    check_dimension(sample.shape[2], _METRICS[name][3], label,
                    "Beyond it the kernel products leave the range of double precision.")
    values = []
    for pts in sample:
        d2 = _squared(pts, name)
        # D**2 >= 0 exactly; a negative value could only be rounding of an exact zero.
        values.append(float(np.sqrt(max(float(d2), 0.0))))
    return finish(values, batched)


def l2_star(x):
    r"""The L2-star discrepancy (Warnock's formula).

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.

    Returns
    -------
    float or numpy.ndarray
        The discrepancy (not squared); an array of shape ``(r,)`` for ``(r, n, d)``
        input.

    Notes
    -----
    The L2 norm of the local discrepancy of anchored boxes :math:`[0, a)` [1]_:

    .. math:: D_2^{*2} = 3^{-d} - \frac{2^{1-d}}{n} \sum_i \prod_k (1 - x_{ik}^2)
              + \frac{1}{n^2} \sum_{i,j} \prod_k (1 - \max(x_{ik}, x_{jk})).

    For d <= 2 the pair sum is computed in O(n log n) by a merge sort (Heinrich's
    algorithm [2]_ in its divide-and-conquer form, carried in double-double); for larger
    d in O(n**2 d). Supports d <= 600 (beyond it 3**-d underflows).

    ``l2_star(x) == scipy.stats.qmc.discrepancy(x, method="L2-star")`` (scipy returns
    the root for this method), to scipy's accuracy.

    References
    ----------
    .. [1] T. T. Warnock, "Computational investigations of low-discrepancy point sets",
       in *Applications of Number Theory to Numerical Analysis*, Academic Press 1972.
    .. [2] S. Heinrich, "Efficient algorithms for computing the L2-discrepancy",
       Math. Comp. 65 (1996), 1621-1633.

    Examples
    --------
    >>> from lowdisc.discrepancy import l2_star
    >>> l2_star([[0.5]])  # sqrt(1/12)
    0.28867513459481287
    >>> l2_star([[0.25], [0.75]])  # the centered grid: 1 / sqrt(12 n**2)
    0.14433756729740643
    """
    return _evaluate(x, "l2_star", "l2_star")


def centered_l2(x):
    r"""The centered L2 discrepancy (Hickernell).

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.

    Returns
    -------
    float or numpy.ndarray
        The discrepancy (not squared); an array of shape ``(r,)`` for ``(r, n, d)``
        input.

    Notes
    -----
    Boxes with a corner at the vertex of the cube nearest each point [1]_:

    .. math:: CD^2 = \left(\tfrac{13}{12}\right)^d
              - \frac{2}{n} \sum_i \prod_k \left(1 + \tfrac12 |x_{ik} - \tfrac12|
              - \tfrac12 |x_{ik} - \tfrac12|^2\right)
              + \frac{1}{n^2} \sum_{i,j} \prod_k \left(1
              + \tfrac12 |x_{ik} - \tfrac12| + \tfrac12 |x_{jk} - \tfrac12|
              - \tfrac12 |x_{ik} - x_{jk}|\right).

    ``centered_l2(x) ** 2 == scipy.stats.qmc.discrepancy(x, method="CD")`` (scipy
    returns the square), to scipy's accuracy. Supports d <= 1000.

    References
    ----------
    .. [1] F. J. Hickernell, "A generalized discrepancy and quadrature error bound",
       Math. Comp. 67 (1998), 299-322.

    Examples
    --------
    >>> from lowdisc.discrepancy import centered_l2
    >>> centered_l2([[0.5]])  # sqrt(13/12 - 2 + 1)
    0.28867513459481287
    """
    return _evaluate(x, "centered_l2", "centered_l2")


def wraparound_l2(x):
    r"""The wrap-around L2 discrepancy (Hickernell): the L2 discrepancy of boxes on the
    torus, invariant under Cranley-Patterson shifts.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.

    Returns
    -------
    float or numpy.ndarray
        The discrepancy (not squared); an array of shape ``(r,)`` for ``(r, n, d)``
        input.

    Notes
    -----
    .. math:: WD^2 = -\left(\tfrac43\right)^d + \frac{1}{n^2} \sum_{i,j} \prod_k
              \left(\tfrac32 - |x_{ik} - x_{jk}| (1 - |x_{ik} - x_{jk}|)\right)

    depends on the points only through their differences modulo 1 [1]_, hence the
    shift invariance: it is the L2 counterpart of :func:`torus`.

    ``wraparound_l2(x) ** 2 == scipy.stats.qmc.discrepancy(x, method="WD")`` (scipy
    returns the square), to scipy's accuracy. Supports d <= 1000.

    References
    ----------
    .. [1] F. J. Hickernell, "Lattice rules: how well do they measure up?", in *Random
       and Quasi-Random Point Sets*, Springer 1998, 109-166.

    Examples
    --------
    >>> from lowdisc.discrepancy import wraparound_l2
    >>> wraparound_l2([[0.3]])  # sqrt(3/2 - 4/3) for any single point
    0.408248290463863
    """
    return _evaluate(x, "wraparound_l2", "wraparound_l2")


def mixture_l2(x):
    r"""The mixture L2 discrepancy (Zhou, Fang and Ning).

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.

    Returns
    -------
    float or numpy.ndarray
        The discrepancy (not squared); an array of shape ``(r,)`` for ``(r, n, d)``
        input.

    Notes
    -----
    .. math:: MD^2 = \left(\tfrac{19}{12}\right)^d
              - \frac{2}{n} \sum_i \prod_k \left(\tfrac53
              - \tfrac14 |x_{ik} - \tfrac12| - \tfrac14 |x_{ik} - \tfrac12|^2\right)
              + \frac{1}{n^2} \sum_{i,j} \prod_k \left(\tfrac{15}{8}
              - \tfrac14 |x_{ik} - \tfrac12| - \tfrac14 |x_{jk} - \tfrac12|
              - \tfrac34 |x_{ik} - x_{jk}| + \tfrac12 |x_{ik} - x_{jk}|^2\right)

    [1]_. ``mixture_l2(x) ** 2 == scipy.stats.qmc.discrepancy(x, method="MD")`` (scipy
    returns the square), to scipy's accuracy. Supports d <= 1000.

    References
    ----------
    .. [1] Y.-D. Zhou, K.-T. Fang, J.-H. Ning, "Mixture discrepancy for quasi-random
       point sets", J. Complexity 29 (2013), 283-301.

    Examples
    --------
    >>> from lowdisc.discrepancy import mixture_l2
    >>> mixture_l2([[0.5]])  # sqrt(19/12 - 10/3 + 15/8)
    0.3535533905932738
    """
    return _evaluate(x, "mixture_l2", "mixture_l2")


def symmetric_l2(x):
    r"""The symmetric L2 discrepancy (Hickernell), invariant under reflecting any
    coordinate, x -> 1 - x.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, or ``(r, n, d)`` for ``r``
        point sets.

    Returns
    -------
    float or numpy.ndarray
        The discrepancy (not squared); an array of shape ``(r,)`` for ``(r, n, d)``
        input.

    Notes
    -----
    .. math:: SD^2 = \left(\tfrac43\right)^d
              - \frac{2}{n} \sum_i \prod_k (1 + 2 x_{ik} - 2 x_{ik}^2)
              + \frac{2^d}{n^2} \sum_{i,j} \prod_k (1 - |x_{ik} - x_{jk}|)

    [1]_. scipy has no counterpart. The kernels are evaluated halved per coordinate
    (so no term exceeds 1) and the result rescaled by the exact power of two.
    Supports d <= 1000.

    References
    ----------
    .. [1] F. J. Hickernell, "A generalized discrepancy and quadrature error bound",
       Math. Comp. 67 (1998), 299-322.

    Examples
    --------
    >>> from lowdisc.discrepancy import symmetric_l2
    >>> symmetric_l2([[0.5]])  # sqrt(4/3 - 3 + 2)
    0.5773502691896257
    """
    return _evaluate(x, "symmetric_l2", "symmetric_l2")
