"""The star discrepancy of the prefixes of a sequence, for convergence plots."""

from __future__ import annotations

import numbers

import numpy as np

from .._threads import run_chunks
from . import _star_kernels as K
from ._common import as_sample
from ._star_cost import star_seconds
from ._star_exact import Budget, check_budget, exact_star, fmt_seconds, local_discrepancy
from .star import STAR_BUDGET

__all__ = ["star_prefixes"]

# Prefixes per chunk of the one- and two-dimensional kernels: each chunk's first prefix
# is made from scratch, the others from the one before.
_CHUNK = 256


def _as_lengths(lengths, n: int) -> np.ndarray:
    if lengths is None:
        return np.arange(1, n + 1, dtype=np.int64)
    if isinstance(lengths, (str, bytes)) or np.ndim(lengths) > 1:
        raise TypeError(f"lengths must be a sequence of integers; got {lengths!r}")
    arr = np.atleast_1d(np.asarray(lengths, dtype=object))
    if arr.size == 0:
        raise ValueError("lengths must hold at least one prefix length; got none")
    for v in arr:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Integral):
            raise TypeError(f"lengths must be integers; got {v!r} of type {type(v).__name__}")
        if not 1 <= int(v) <= n:
            raise ValueError(f"lengths must be between 1 and n = {n}; got {int(v)}")
    return arr.astype(np.int64)


def _estimate(lengths: np.ndarray, d: int) -> float:
    # The higher dimensions run one exact computation per prefix; in one and two the
    # chunks share their sorting, and the sweep's floor cuts most of its work.
    if d <= 2:
        m = lengths.astype(float)
        return float(np.sum(m * (np.log2(m + 1) if d == 1 else np.sqrt(m)))) * 2e-8
    return sum(star_seconds(int(m), d) for m in lengths)


def _prefixes_low(x: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    n, d = x.shape
    out = np.empty(len(lengths))
    if d == 1:
        run_chunks(K.star1d_prefixes, len(lengths), _CHUNK, np.ascontiguousarray(x[:, 0]),
                   lengths, out)
        return out
    ox = np.argsort(x[:, 0], kind="stable")
    pos = np.empty(n, np.int64)
    pos[ox] = np.arange(n)
    oyx = np.lexsort((pos, x[:, 1]))
    run_chunks(K.star2d_prefixes, len(lengths), _CHUNK, x, lengths, ox, oyx, out)
    return out


def _prefixes_branch(x: np.ndarray, lengths: np.ndarray, deadline) -> np.ndarray | None:
    # Each prefix exact, searching above the better of two lower bounds the prefix before
    # gives: its boxes' values for this prefix (real boxes of it), and
    # D*(m') >= (m D*(m) - (m' - m)) / m'.
    out = np.empty(len(lengths))
    hints = []
    prev = None
    for q, m in enumerate(lengths):
        p = x[:m]
        hint = None
        for corner, closed in hints:
            v = local_discrepancy(p, corner, closed)
            if hint is None or v > hint[0]:
                hint = (v, corner, closed)
        floor = 0.0
        if prev is not None:
            floor = max(0.0, (prev[1] * prev[0] - (m - prev[1])) / m - 1e-12)
        found = exact_star(p, deadline=deadline, floor=floor, hint=hint)
        if found is None:
            return None
        out[q] = found[0]
        prev = (found[0], m)
        hints = [(found[1], found[2])]
    return out


def star_prefixes(x, lengths=None, *, budget=STAR_BUDGET):
    r"""The exact star discrepancy of prefixes of a sequence, in one call.

    Parameters
    ----------
    x : array_like
        Points of shape ``(n, d)`` in the closed unit cube, in sequence order, or
        ``(r, n, d)`` for ``r`` sequences.
    lengths : sequence of int, optional
        The prefix lengths, each in ``1..n`` (any order, repeats allowed); by default
        every length ``1, 2, ..., n``.
    budget : float
        As in :func:`star`: the largest estimated time, in seconds, to accept.

    Returns
    -------
    numpy.ndarray
        ``star(x[:m])`` for each ``m`` of ``lengths``, shape ``(len(lengths),)``, or
        ``(r, len(lengths))`` for ``(r, n, d)`` input.

    Raises
    ------
    ValueError
        As :func:`star`, when the estimated time exceeds ``budget``; for lengths out of
        range.

    Notes
    -----
    Every value equals :func:`star` of the prefix, bit for bit; what is shared is the
    work:

    - d = 1: prefixes in chunks of consecutive lengths; a chunk sorts its first prefix
      and inserts the points of each next one, then scans the closed form: O(m) per
      prefix instead of O(m log m), and no per-call overhead;
    - d = 2: each prefix's sorted arrays are filtered from those of the whole set in
      O(n) rather than sorted, and the sweep searches only above the lower bound the
      prefix before gives, :math:`D^*_{m'} \ge (m D^*_m - (m' - m))/m'` (each new point
      changes a count by at most one), so that it skips most of its blocks;
    - d >= 3: each prefix by :func:`star`'s branch and bound, searching only above the
      larger of that bound and the local discrepancy, in the new prefix, of the box that
      realized the one before (usually close to the new maximum), which cuts its work.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc.discrepancy import star, star_prefixes
    >>> x = np.array([[0.5], [0.25], [0.75], [0.125]])
    >>> star_prefixes(x)
    array([0.5 , 0.5 , 0.25, 0.25])
    >>> bool(star_prefixes(x, [3])[0] == star(x[:3]))
    True
    """
    sample, batched = as_sample(x)
    budget = check_budget(budget)
    r, n, d = sample.shape
    lengths = _as_lengths(lengths, n)
    order = np.argsort(lengths, kind="stable")
    ascending = lengths[order]
    estimate = r * _estimate(ascending, d)
    work = Budget(estimate, budget, (
        f"star_prefixes of {len(lengths)} prefixes of up to n = {int(ascending[-1])} "
        f"points in d = {d} dimensions is estimated to take {fmt_seconds(estimate)}, "
        f"over its budget of {budget:g} s: ask for fewer lengths, use "
        f"star_bounds(x[:m]) for bounds, or pass a larger budget= (in seconds)"))
    results = np.empty((r, len(lengths)))
    for s, p in enumerate(sample):
        vals = _prefixes_low(p, ascending) if d <= 2 else _prefixes_branch(p, ascending,
                                                                            work.deadline)
        if vals is None:
            raise work.exceeded("star_prefixes", "; pass a larger budget= or fewer lengths")
        results[s, order] = vals
    return results if batched else results[0]
