"""Unanchored box discrepancies in two dimensions: extreme (all boxes) and torus."""

from __future__ import annotations

import numpy as np

from . import _box_kernels as K
from ._common import as_sample, finish

__all__ = ["extreme", "torus", "MAX_EXTREME_POINTS", "MAX_TORUS_POINTS"]

#: The largest point set :func:`extreme` accepts (O(n**3): tens of seconds here).
MAX_EXTREME_POINTS = 4096
#: The largest point set :func:`torus` accepts (O(n**3), three times the work of
#: :func:`extreme`).
MAX_TORUS_POINTS = 2048


def _prepare(x, what: str, limit: int, other_d: str, more_n: str):
    """The points as a batch, refused with a hint that applies: ``other_d`` names what
    works in any dimension, ``more_n`` what works for more points in two."""
    sample, batched = as_sample(x)
    n, d = sample.shape[1:]
    if d != 2:
        raise ValueError(f"{what} is implemented for d = 2 exactly; got d = {d}. {other_d}")
    if n > limit:
        raise ValueError(
            f"{what} is exact and O(n**3); it accepts at most {limit} points, got n = {n}. "
            f"{more_n}"
        )
    return sample, batched


def _sorted(x: np.ndarray):
    order = np.argsort(x[:, 0], kind="mergesort")
    return np.ascontiguousarray(x[order, 0]), np.ascontiguousarray(x[order, 1])


def extreme(x):
    r"""The extreme discrepancy: the supremum over all axis-parallel boxes, d = 2.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, 2)`` in the closed unit square, or ``(r, n, 2)``;
        ``n <= MAX_EXTREME_POINTS``.

    Returns
    -------
    float or numpy.ndarray
        :math:`D_n`; an array of shape ``(r,)`` for ``(r, n, 2)`` input.

    Notes
    -----
    .. math:: D_n = \sup_{0 \le a < b \le 1}
              \left| \lambda([a, b)) - \frac{\#\{i : x_i \in [a, b)\}}{n} \right|

    [1]_, computed exactly: every run of consecutive points in x order is the point
    set of one open and one closed x-strip, and the best y-interval of each is a
    maximum-subarray scan over the run's sorted y values; O(n**3) time, O(n) memory per
    thread, in parallel over the runs' first points. It satisfies
    :math:`D^*_n \le D_n \le 4 D^*_n` (in two dimensions) and :math:`D_n \ge 1/n`.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM 1992, Definition 2.1.

    Examples
    --------
    >>> from lowdisc.discrepancy import extreme
    >>> extreme([[0.5, 0.5]])  # a box shrinking onto the point
    1.0
    >>> extreme([[0.25, 0.25], [0.25, 0.75], [0.75, 0.25], [0.75, 0.75]])  # 1 - 1/4
    0.75
    """
    sample, batched = _prepare(
        x, "extreme", MAX_EXTREME_POINTS,
        "In other dimensions, star(x) (exact within a time budget) and star_lower_bound(x) "
        "(any d) are lower bounds to it.",
        "star(x) is exact in O(n**1.5) and bounds it: star(x) <= extreme(x) <= 4 star(x).")
    values = []
    for p in sample:
        xs, ys = _sorted(p)
        values.append(float(K.extreme2d(xs, ys)))
    return finish(values, batched)


def torus(x):
    r"""The torus discrepancy: the supremum over boxes on the torus, d = 2.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, 2)`` in the closed unit square, or ``(r, n, 2)``;
        ``n <= MAX_TORUS_POINTS``.

    Returns
    -------
    float or numpy.ndarray
        The torus discrepancy; an array of shape ``(r,)`` for ``(r, n, 2)`` input.

    Notes
    -----
    The supremum of the local discrepancy over products of intervals on the circle
    :math:`\mathbb{R}/\mathbb{Z}`, each either :math:`[a, b)` or the wrapping
    :math:`[a, 1) \cup [0, b)` [1]_. It depends on the points only modulo 1 and is
    invariant under every Cranley-Patterson rotation :math:`x \mapsto (x + u) \bmod 1`,
    the shift-invariant notion behind preferring lattices for randomly shifted rules
    (Kollig and Keller 2002). Computed exactly like :func:`extreme`, over circular runs
    of points and circular y-intervals (a wrapping interval is the complement of a
    normal one): O(n**3) time, about three times :func:`extreme`. It is at least
    :func:`extreme`.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM 1992, ch. 5.
    .. [2] T. Kollig, A. Keller, "Efficient bidirectional path tracing by randomized
       quasi-Monte Carlo integration", in *Monte Carlo and Quasi-Monte Carlo Methods
       2000*, Springer 2002, 290-305.

    Examples
    --------
    >>> import lowdisc
    >>> from lowdisc.discrepancy import extreme, torus
    >>> x = lowdisc.hammersley(16)
    >>> y = lowdisc.cranley_patterson(x, [0.25, 0.5])
    >>> torus(x), torus(y)
    (0.21484375, 0.21484375)
    >>> extreme(x), extreme(y)
    (0.21484375, 0.1796875)
    """
    sample, batched = _prepare(
        x, "torus", MAX_TORUS_POINTS,
        "wraparound_l2(x) is its shift-invariant L2 counterpart in any dimension, "
        "in O(n**2 d).",
        "wraparound_l2(x) is its shift-invariant L2 counterpart in O(n**2 d); "
        f"extreme(x) <= torus(x) is a lower bound for up to {MAX_EXTREME_POINTS} points.")
    values = []
    for p in sample:
        xs, ys = _sorted(p)
        values.append(float(K.torus2d(xs, ys)))
    return finish(values, batched)
