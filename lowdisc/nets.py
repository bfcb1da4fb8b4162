"""(t, m, s)-nets: elementary intervals and the quality parameter t.

An elementary interval in base b is a box
:math:`\\prod_j [a_j b^{-d_j}, (a_j + 1) b^{-d_j})` with integers
:math:`0 \\le a_j < b^{d_j}`; its volume is :math:`b^{-(d_1 + \\cdots + d_s)}`. A set of
:math:`b^m` points is a (t, m, s)-net in base b when every elementary interval of volume
:math:`b^{t-m}` holds exactly :math:`b^t` points [1]_. A (t, m, s)-net is a
(t + 1, m, s)-net, so every point set of :math:`b^m` points has a smallest such t, at
most m: :func:`t_value`.

Coordinates are assigned to cells at the finest resolution :math:`b^m` once. For a base
that is a power of two this is exact; for other bases a coordinate within a few
rounding errors below a grid line (:math:`64 (m + 1) b^m 2^{-53}` cells) counts as on
it, so computed values such as :math:`k / 3^m` land in their intended cells.

References
----------
.. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*, SIAM
   1992, Definition 4.1.
"""

from __future__ import annotations

import numpy as np

from ._jit import jit
from ._validate import as_int, as_points

__all__ = ["t_value", "is_net", "elementary_interval_counts"]

#: The largest b**m the net functions handle (their count table has b**(m - t) cells).
MAX_NET_POINTS = 2**32


def _cells(x: np.ndarray, base: int, m: int) -> np.ndarray:
    """floor(x * base**m) per coordinate as int64, snapped onto grid lines (see module)."""
    scale = float(base**m)
    u = x * scale
    if base & (base - 1):  # not a power of two: allow for rounding in k / b**m
        u = u + 64.0 * (m + 1) * scale * 2.0**-53
    return np.minimum(np.floor(u).astype(np.int64), base**m - 1)


def _is_net(cells, powers, m, t, counts) -> bool:
    """Whether the cells hold a (t, m, s)-net (``counts`` is scratch of ``b**(m-t)``)."""
    shape = np.zeros(cells.shape[1], np.int64)
    return bool(_is_net_kernel(cells, powers, m, t, counts, shape))


@jit
def _is_net_kernel(cells, powers, m, t, counts, shape):
    # Every composition (d_1, ..., d_s) of m - t, visited in lexicographic order; a cell
    # holding more than b**t points refutes the net (the counts sum to b**m, so no cell
    # above b**t means every cell at b**t).
    n, s = cells.shape
    q = m - t
    want = powers[t]
    shape[0] = q  # shape comes in zeroed from Python: the kernel allocates nothing
    while True:
        counts[:powers[q]] = 0
        for i in range(n):
            idx = 0
            for j in range(s):
                idx = idx * powers[shape[j]] + cells[i, j] // powers[m - shape[j]]
            counts[idx] += 1
            if counts[idx] > want:
                return False
        # Next composition: take one from the last nonzero part before the end and
        # move it, with the end part, one place right.
        last = -1
        for j in range(s - 1):
            if shape[j] > 0:
                last = j
        if last < 0:
            return True
        shape[last] -= 1
        tail = shape[s - 1]
        shape[s - 1] = 0
        shape[last + 1] = 1 + tail


def _prepare(points, base, m, name="points"):
    # base**m <= 2**32 bounds m by 32 and base by 2**32: check both before forming the
    # power, which for huge arguments would be an enormous integer.
    base = as_int(base, "base", minimum=2)
    m = as_int(m, "m", minimum=0)
    if m > 32 or base > MAX_NET_POINTS or base**m > MAX_NET_POINTS:
        raise ValueError(f"base**m must be at most 2**32; got {base}**{m}")
    x = as_points(points, name, closed=False)
    n = x.shape[0]
    if n != base**m:
        raise ValueError(
            f"a (t, m, s)-net in base {base} has base**m = {base}**{m} = {base**m} points; "
            f"{name} holds {n}"
        )
    powers = np.array([base**k for k in range(m + 1)], dtype=np.int64)
    return _cells(x, base, m), powers, m


def is_net(points, base: int, m: int, t: int) -> bool:
    """Whether ``points`` form a (t, m, s)-net in base ``base``.

    Parameters
    ----------
    points : array_like
        ``(n, s)`` points in [0, 1), ``n = base**m``.
    base, m, t : int
        ``base >= 2``, ``m >= 0``, ``0 <= t <= m``.

    Returns
    -------
    bool

    Notes
    -----
    Visits the :math:`\\binom{m - t + s - 1}{s - 1}` shapes of elementary intervals of
    volume :math:`b^{t-m}`, each in O(n s) time, and stops at the first over-full one.

    Examples
    --------
    >>> import lowdisc
    >>> from lowdisc.nets import is_net
    >>> is_net(lowdisc.hammersley(16), 2, 4, 0)
    True
    """
    cells, powers, m = _prepare(points, base, m)
    t = as_int(t, "t", minimum=0, maximum=m)
    counts = np.empty(powers[m - t], np.int64)
    return _is_net(cells, powers, m, t, counts)


def t_value(points, base: int, m: int) -> int:
    """The smallest t for which ``points`` form a (t, m, s)-net in base ``base``.

    Parameters
    ----------
    points : array_like
        ``(n, s)`` points in [0, 1) with ``n = base**m``.
    base : int
        The base b, ``>= 2``.
    m : int
        ``n = base**m``.

    Returns
    -------
    int
        t in ``0..m`` (every set of b**m points is an (m, m, s)-net).

    Raises
    ------
    ValueError
        When ``n != base**m``, a coordinate is outside [0, 1), or ``base**m > 2**32``.

    Notes
    -----
    Tries t = 0, 1, ... and counts the points of every elementary interval of volume
    :math:`b^{t-m}` (see :func:`is_net`); a (t, m, s)-net is also a (t + 1, m, s)-net,
    so the first t that passes is the answer [1]_.

    References
    ----------
    .. [1] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*,
       SIAM 1992, ch. 4.

    Examples
    --------
    >>> import lowdisc
    >>> lowdisc.t_value(lowdisc.hammersley(64), 2, 6)
    0
    >>> import numpy as np
    >>> g = (np.stack(np.meshgrid(np.arange(4), np.arange(4)), -1).reshape(-1, 2) + 0.5) / 4
    >>> lowdisc.t_value(g, 2, 4)  # the 4 x 4 grid: only intervals 1/4 wide or wider
    2
    """
    cells, powers, m = _prepare(points, base, m)
    counts = np.empty(powers[m], np.int64)
    for t in range(m + 1):
        if _is_net(cells, powers, m, t, counts):
            return t
    raise AssertionError("unreachable: every point set is an (m, m, s)-net")


def elementary_interval_counts(points, base: int, digits) -> np.ndarray:
    """The number of points in every elementary interval of one shape.

    Parameters
    ----------
    points : array_like
        ``(n, s)`` points in [0, 1).
    base : int
        The base b, ``>= 2``.
    digits : sequence of int
        ``(d_1, ..., d_s)``, ``d_j >= 0``: coordinate j is cut into :math:`b^{d_j}`
        intervals.

    Returns
    -------
    numpy.ndarray
        int64 counts of shape ``(b**d_1, ..., b**d_s)``; entry ``(a_1, ..., a_s)`` counts
        the points of :math:`\\prod_j [a_j b^{-d_j}, (a_j + 1) b^{-d_j})`.

    Examples
    --------
    >>> import lowdisc
    >>> from lowdisc.nets import elementary_interval_counts
    >>> elementary_interval_counts(lowdisc.hammersley(8), 2, (1, 2))
    array([[1, 1, 1, 1],
           [1, 1, 1, 1]])
    """
    base = as_int(base, "base", minimum=2)
    x = as_points(points, "points", closed=False)
    s = x.shape[1]
    digits = [as_int(d, "digits[j]", minimum=0) for d in np.atleast_1d(digits).tolist()]
    if len(digits) != s:
        raise ValueError(f"digits must have one entry per coordinate ({s}); got {len(digits)}")
    m = max(digits)
    if base ** sum(digits) > MAX_NET_POINTS:
        raise ValueError(f"base**sum(digits) must be at most 2**32; got {base}**{sum(digits)}")
    cells = _cells(x, base, m)
    index = np.zeros(x.shape[0], np.int64)
    for j, d in enumerate(digits):
        index = index * base**d + cells[:, j] // base ** (m - d)
    counts = np.bincount(index, minlength=base ** sum(digits))
    return counts.reshape([base**d for d in digits])
