"""Exact rational values of the squared L2 discrepancies: the reference the kernels are
tested and benchmarked against.

Every metric here has the form

.. math:: D^2 = \\pm a^d - \\frac{2}{n} \\sum_i \\prod_k g(x_{ik})
          + \\frac{c^d}{n^2} \\sum_{i,j} \\prod_k f(x_{ik}, x_{jk}),

and float64 coordinates are exact binary fractions, so D**2 is computed without rounding:
the single sum in :class:`fractions.Fraction`, the O(n**2) pair sum in integers (Python
big integers in general; uint64 halves for points on a dyadic grid, which is fast enough
for n = 2**14).
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

__all__ = ["METRICS", "single_sum", "squared", "squared_dyadic"]

METRICS = ("l2_star", "centered_l2", "wraparound_l2", "mixture_l2", "symmetric_l2")


def _factors(metric: str):
    """(a, g, sign of a**d): the constant's base, the single-sum factor g(x) (None when
    the metric has no single sum) and the sign of the constant term."""
    h = Fraction(1, 2)
    if metric == "l2_star":
        return Fraction(1, 3), lambda x: (1 - x * x) / 2, 1
    if metric == "centered_l2":
        return Fraction(13, 12), lambda x: 1 + abs(x - h) / 2 - abs(x - h) ** 2 / 2, 1
    if metric == "wraparound_l2":
        return Fraction(4, 3), None, -1
    if metric == "mixture_l2":
        return Fraction(19, 12), lambda x: Fraction(5, 3) - abs(x - h) / 4 - abs(x - h) ** 2 / 4, 1
    if metric == "symmetric_l2":
        return Fraction(4, 3), lambda x: 1 + 2 * x - 2 * x * x, 1
    raise ValueError(f"metric must be one of {METRICS}; got {metric!r}")


def _pair_factor(metric: str, xi, xj, one: int, bits: int):
    """``(F, e)`` with ``F / 2**e = c f(xi / one, xj / one)`` elementwise, for integer
    coordinates ``xi, xj`` on the grid ``1 / one = 2**-bits`` (any integer arrays)."""
    half = one // 2
    t = abs(xi - xj)
    if metric == "l2_star":
        return one - np.maximum(xi, xj), bits
    if metric == "centered_l2":
        return 2 * one + abs(xi - half) + abs(xj - half) - t, bits + 1
    if metric == "wraparound_l2":
        return 3 * (1 << (2 * bits - 1)) - t * one + t * t, 2 * bits
    if metric == "mixture_l2":
        return (15 * (1 << (2 * bits)) - (1 << (bits + 1)) * (abs(xi - half) + abs(xj - half)
                + 3 * t) + 4 * t * t), 2 * bits + 3
    return 2 * (one - t), bits  # symmetric_l2: c = 2, f = 1 - |x - y|


def single_sum(x, metric: str) -> Fraction:
    """:math:`\\sum_i \\prod_k g(x_{ik})`, exactly (0 for the wrap-around discrepancy)."""
    _, g, _ = _factors(metric)
    if g is None:
        return Fraction(0)
    return sum((math.prod(g(Fraction(float(v))) for v in row) for row in np.asarray(x)),
               Fraction(0))


def _constant(metric: str, d: int) -> Fraction:
    a, _, sign = _factors(metric)
    return sign * a**d


def squared(x, metric: str) -> Fraction:
    """D**2 of points ``x`` (n, d) exactly: big-integer pair sums, fine for n up to a few
    thousand."""
    x = np.asarray(x, dtype=np.float64)
    n, d = x.shape
    # x = X / 2**e exactly, with X Python integers (object array)
    e = 1
    for v in np.unique(x):
        if v:
            e = max(e, 53 - math.frexp(float(v))[1])
    big = np.array([[int(Fraction(float(v)) * 2**e) for v in row] for row in x], dtype=object)
    fac, den = _pair_factor(metric, big[:, None, :], big[None, :, :], 1 << e, e)
    prod = fac[..., 0]
    for k in range(1, d):
        prod = prod * fac[..., k]
    pairs = Fraction(int(prod.sum()), 2 ** (den * d))
    return _constant(metric, d) - Fraction(2, n) * single_sum(x, metric) + pairs / n**2


def squared_dyadic(x, bits: int, metric: str) -> Fraction:
    """D**2 exactly for two-dimensional points on the grid ``2**-bits`` (``bits <= 15``).

    Every pair factor times a power of two is an integer below 2**32, so a pair product
    fits in uint64; products are split into 32-bit halves before summing, which keeps
    every partial sum exact.
    """
    k = np.rint(np.asarray(x) * 2**bits).astype(np.int64)
    assert np.array_equal(k / 2**bits, x) and k.shape[1] == 2
    n = k.shape[0]
    one = 1 << bits
    total, den = 0, 0
    for s in range(0, n, 256):
        f0, den = _pair_factor(metric, k[s:s + 256, None, 0], k[None, :, 0], one, bits)
        f1, _ = _pair_factor(metric, k[s:s + 256, None, 1], k[None, :, 1], one, bits)
        p = f0.astype(np.uint64) * f1.astype(np.uint64)
        total += (int((p >> np.uint64(32)).sum(dtype=np.uint64)) << 32) + int(
            (p & np.uint64(0xFFFFFFFF)).sum(dtype=np.uint64))
    pairs = Fraction(total, 2 ** (2 * den))
    return _constant(metric, 2) - Fraction(2, n) * single_sum(x, metric) + pairs / n**2
