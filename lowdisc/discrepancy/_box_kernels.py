"""Kernels of the extreme (all boxes) and torus (boxes on the torus) discrepancies, d = 2.

A box is an x-strip times a y-interval. The optimal open box (volume exceeds count)
has its edges on point coordinates or on the cube's faces, the optimal closed box
(count exceeds volume) on point coordinates; on the torus there are no faces and
intervals may wrap around.

The x-strips are the runs of consecutive points in x order: a run ``i..j`` is the
point set of the open strip between its neighbours ``x_(i-1)`` and ``x_(j+1)`` (or the
faces) and of the closed strip ``[x_(i), x_(j)]``; on the torus the runs are circular.
For each start ``i`` (the starts spread over threads by
:func:`lowdisc._threads.run_chunks`) the run grows one point at a time, its y values kept
sorted by insertion, and for each run the best y-interval is a maximum-subarray scan
(Kadane) over the sorted y values: with :math:`\\varphi_k = w y_k - k/n`,

- open y-intervals between neighbours (or faces) ``s < t``:
  :math:`w (y_t - y_s) - (t - s - 1)/n = \\varphi_t - \\varphi_s + 1/n`;
- closed y-intervals ``[y_s, y_t]``:
  :math:`(t - s + 1)/n - w (y_t - y_s) = \\varphi_s - \\varphi_t + 1/n`;
- on the torus a wrapping y-interval is the complement of a normal one of the other
  kind within the strip: open wrap = ``w - m/n + (closed best)``, closed wrap =
  ``m/n - w + (open best between points, or 0)``.

Ties in either coordinate are harmless: a run that counts a tied point the true box
excludes (or the reverse) only lowers its value, and the true count is met at the end
of the tie. A strip whose width (open boxes) and share of points (closed boxes) cannot
beat the best value so far is skipped (open boxes: the width; closed boxes: the
share of points). Cost: O(n**3) time (about n**3/6 scan steps
for ``extreme`` and n**3/2 for ``torus``), O(n) memory per thread.

References
----------
.. [1] D. P. Dobkin, D. Gunopulos, W. Maass, "Computing the maximum bichromatic
   discrepancy, with applications to computer graphics and machine learning",
   J. Comput. System Sci. 52 (1996), 453-470.
.. [2] H. Niederreiter, *Random Number Generation and Quasi-Monte Carlo Methods*, SIAM
   1992, ch. 2 and 5 (extreme discrepancy; the torus and lattice rules).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from .._threads import run_chunks, thread_count


@jit(inline="always")
def _insert(ys, m, y):
    # Insert y into the sorted ys[:m].
    k = m
    while k > 0 and ys[k - 1] > y:
        ys[k] = ys[k - 1]
        k -= 1
    ys[k] = y


@jit(inline="always")
def _scan(ys, m, w_open, w_closed, n_norm):
    # One pass over the sorted ys[:m] of a run, for its open strip (width w_open) and
    # its closed strip (width w_closed): returns
    #   open_best    best open y-interval, faces 0 and 1 allowed (open strip),
    #   closed_open  best closed y-interval (open strip, for the torus' wrap),
    #   closed_best  best closed y-interval (closed strip),
    #   inner_best   best open y-interval between two points (closed strip, torus),
    # each -inf where no such interval exists. Unused results compile away.
    inv = 1.0 / n_norm
    run_min_o = 0.0  # min phi over the face y = 0 and the points before t
    run_max_o = -np.inf
    run_max_c = -np.inf
    run_min_c = np.inf
    open_best = -np.inf
    closed_open = -np.inf
    closed_best = -np.inf
    inner_best = -np.inf
    for t in range(m):
        c = (t + 1) * inv
        phi_o = w_open * ys[t] - c
        phi_c = w_closed * ys[t] - c
        open_best = max(open_best, phi_o - run_min_o)
        run_min_o = min(run_min_o, phi_o)
        run_max_o = max(run_max_o, phi_o)
        closed_open = max(closed_open, run_max_o - phi_o)
        inner_best = max(inner_best, phi_c - run_min_c)
        run_min_c = min(run_min_c, phi_c)
        run_max_c = max(run_max_c, phi_c)
        closed_best = max(closed_best, run_max_c - phi_c)
    open_best = max(open_best, (w_open - (m + 1) * inv) - run_min_o)  # up to the face y = 1
    return open_best + inv, closed_open + inv, closed_best + inv, inner_best + inv


def _max_gap(xs, circular):
    n = xs.shape[0]
    best = (xs[0] + 1.0 - xs[n - 1]) if circular else max(xs[0], 1.0 - xs[n - 1])
    if n > 1:
        best = max(best, float(np.max(xs[1:] - xs[:-1])))
    return best


@jit(python=False)
def _extreme_from(xs, ys, i, best):
    # The best box whose x-run starts at point i (in x order).
    n = xs.shape[0]
    run = np.empty(n)
    left = xs[i - 1] if i > 0 else 0.0
    for j in range(i, n):
        m = j - i + 1
        _insert(run, m - 1, ys[j])
        w_open = (xs[j + 1] if j + 1 < n else 1.0) - left
        w_closed = xs[j] - xs[i]
        if w_open > best or m / n > best:
            p, _, q, _ = _scan(run, m, w_open, w_closed, n)
            best = max(best, p, q)
    return best


@jit(python=False)
def _torus_from(xs, ys, i, best):
    # The best torus box whose circular x-run starts at point i.
    n = xs.shape[0]
    run = np.empty(n)
    # Unrolled circle: position k sits at xs[k mod n] + floor(k / n).
    left = xs[i - 1] if i > 0 else xs[n - 1] - 1.0
    for step in range(n):
        m = step + 1
        j = i + step
        xj = xs[j] if j < n else xs[j - n] + 1.0
        _insert(run, m - 1, ys[j if j < n else j - n])
        k = j + 1
        right = xs[k] if k < n else xs[k - n] + 1.0
        w_open = min(1.0, right - left)
        w_closed = xj - xs[i]
        if w_open > best or m / n > best:
            p, qo, q, inner = _scan(run, m, w_open, w_closed, n)
            best = max(best, p, w_open - m / n + qo, q, m / n - w_closed + max(0.0, inner))
    return best


def _start(xs, circular):
    # A point alone in a vanishing closed box gives 1/n; an empty strip its width. (The
    # star discrepancy, also a lower bound, pruned no more: 0-7 % either way at n = 300
    # to 2,000, and its kernel would be compiled for nothing on a first call.)
    return max(1.0 / xs.shape[0], _max_gap(xs, circular))


@jit
def extreme_starts(lo, hi, xs, ys, start):
    """The best box over the x-runs starting at points lo..hi-1 (at least ``start``);
    each run is pruned by the best box of the runs before it."""
    best = start
    for i in range(lo, hi):
        best = _extreme_from(xs, ys, i, best)
    return best


@jit
def torus_starts(lo, hi, xs, ys, start):
    """The best torus box over the circular x-runs starting at points lo..hi-1."""
    best = start
    for i in range(lo, hi):
        best = _torus_from(xs, ys, i, best)
    return best


# From this many points the O(n**3) scans outweigh waking the other threads.
PARALLEL_POINTS = 200


def _over_starts(kernel, xs, ys, start, chunk):
    # A maximum is exact in any order, so on one thread one chunk saves the calls.
    n = xs.shape[0]
    threads = 1 if n < PARALLEL_POINTS else thread_count()
    return max(run_chunks(kernel, n, chunk if threads > 1 else n, xs, ys, float(start),
                          threads=threads))


def extreme2d(xs, ys):
    """Extreme discrepancy of points sorted by x (``xs`` ascending, ``ys`` alike)."""
    # The run from point i costs ~(n - i)**2: hand the starts out a few at a time.
    return _over_starts(extreme_starts, xs, ys, _start(xs, False), 4)


def torus2d(xs, ys):
    """Torus discrepancy of points sorted by x (``xs`` ascending, ``ys`` alike)."""
    # Every circular run costs about the same: a few starts per chunk.
    return _over_starts(torus_starts, xs, ys, _start(xs, True), 8)
