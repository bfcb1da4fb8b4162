"""Threshold accepting: a lower bound of the star discrepancy in any dimension.

Computing the star discrepancy is NP-hard in the dimension, so beyond d = 3 the best
one can offer cheaply is the largest local discrepancy found by a search: a lower
bound, never an estimate from above. The search follows Winker and Fang [1]_ with the
refinements of Gnewuch, Wahlström and Winzen [2]_:

- it walks on the grid of point coordinates (plus 1), where the maxima lie;
- the two halves are searched separately: delta_plus over open boxes [0, a),
  delta_minus over closed boxes [0, a];
- every visited box is first "snapped" to a critical box that is at least as good:
  a closed box shrinks to the bounding box of the points it holds (same count,
  smaller volume); an open box grows coordinate by coordinate until the next point
  would enter (same count, larger volume);
- a move changes a few random coordinates by a random number of grid steps, with the
  step range and the acceptance threshold shrinking linearly to zero (the threshold
  starts at the median change of random moves from random grid points).

Each (restart, half) is one task with its randomness hashed from the seed's key and
the task and iteration numbers, so the bound does not depend on the thread count; the
tasks are spread over threads (the kernel releases the GIL). An evaluation costs O(n d).

References
----------
.. [1] P. Winker, K.-T. Fang, "Application of threshold-accepting to the evaluation of
   the discrepancy of a set of points", SIAM J. Numer. Anal. 34 (1997), 2028-2042.
.. [2] M. Gnewuch, M. Wahlström, C. Winzen, "A new randomized algorithm to approximate
   the star discrepancy based on threshold accepting", SIAM J. Numer. Anal. 50 (2012),
   781-807.
"""

from __future__ import annotations

import numpy as np

from .._hash import bounded, hash4, to_unit
from .._jit import jit
from .._threads import run_chunks


def coordinate_grids(x):
    """Per coordinate, the sorted distinct values below 1, then 1:
    ``(grid (d, n + 1), sizes)`` (the rest of each row is 1)."""
    n, d = x.shape
    grid = np.ones((d, n + 1))
    sizes = np.empty(d, np.int64)
    for k in range(d):
        v = np.unique(x[:, k])
        v = v[v < 1.0]
        grid[k, :v.size] = v
        sizes[k] = v.size + 1
    return grid, sizes


@jit(inline="always")
def _volume(a):
    v = 1.0
    for k in range(a.shape[0]):
        v *= a[k]
    return v


@jit(python=False)
def _delta_minus(x, a):
    # Closed box [0, a] snapped to the bounding box of its points, a updated in place.
    n, d = x.shape
    top = np.empty(d)
    for k in range(d):
        top[k] = 0.0
    count = 0
    for i in range(n):
        inside = True
        for k in range(d):
            if x[i, k] > a[k]:
                inside = False
                break
        if inside:
            count += 1
            for k in range(d):
                top[k] = x[i, k] if x[i, k] > top[k] else top[k]  # max(top[k], x[i, k])
    if count == 0:
        return -1.0
    for k in range(d):
        a[k] = top[k]
    return count / n - _volume(a)


@jit(python=False)
def _delta_plus(x, a, order, outside):
    # Open box [0, a) grown, coordinate by coordinate in ``order``, until the next point
    # would enter; a updated in place. outside[i] counts the coordinates that keep
    # point i out of the box.
    n, d = x.shape
    count = 0
    for i in range(n):
        c = 0
        for k in range(d):
            if x[i, k] >= a[k]:
                c += 1
        outside[i] = c
        if c == 0:
            count += 1
    for t in range(d):
        k = order[t]
        # Points kept out by coordinate k alone enter first as a[k] grows.
        new = 1.0
        for i in range(n):
            if outside[i] == 1 and x[i, k] >= a[k] and x[i, k] < new:
                new = x[i, k]
        for i in range(n):
            if a[k] <= x[i, k] < new:
                outside[i] -= 1
        a[k] = new
    return _volume(a) - count / n


@jit(inline="always")
def _set_box(grid, idx, a):
    for k in range(idx.shape[0]):
        a[k] = grid[k, idx[k]]


@jit(python=False)
def _evaluate(x, grid, idx, a, plus, order, outside):
    _set_box(grid, idx, a)
    if plus:
        return _delta_plus(x, a, order, outside)
    return _delta_minus(x, a)


# Purposes of the hashed random numbers (the second index of every hash).
_MOVE, _ORDER, _PROBE, _PROBE_MOVE, _START = 0, 1, 2, 3, 4


@jit(python=False)
def _rand(key, task, purpose, counter, k):
    return hash4(key, 8 * task + purpose, counter, k)


@jit(python=False)
def _move(idx, new, sizes, radius, key, task, purpose, counter):
    # Change up to three random coordinates by 1..radius grid steps either way.
    d = idx.shape[0]
    for k in range(d):
        new[k] = idx[k]
    for c in range(min(d, 3)):
        k = bounded(_rand(key, task, purpose, counter, 3 * c), d)
        step = 1 + bounded(_rand(key, task, purpose, counter, 3 * c + 1), radius)
        if to_unit(_rand(key, task, purpose, counter, 3 * c + 2)) < 0.5:
            step = -step
        new[k] = min(max(new[k] + step, 0), sizes[k] - 1)


@jit(python=False)
def _median(v):
    # np.median of an even count, (a + b) / 2 of the middle two, by insertion sort.
    m = v.shape[0]
    for i in range(1, m):
        t = v[i]
        j = i
        while j > 0 and v[j - 1] > t:
            v[j] = v[j - 1]
            j -= 1
        v[j] = t
    return (v[m // 2 - 1] + v[m // 2]) / 2


# Inlined into its one caller, searches: compiled apart, it was optimised on its own and
# again inside searches (a cold star_lower_bound, d = 8: a median 5.5 s of CPU, 5.0 s).
@jit(inline="always")
def search(x, grid, sizes, iterations, key, task, box):
    """One search (task even: delta_plus, odd: delta_minus): the best value found, its
    (snapped) box's corner written to ``box``."""
    n, d = x.shape
    plus = task % 2 == 0
    idx = np.empty(d, np.int64)
    new = np.empty(d, np.int64)
    a = np.empty(d)
    outside = np.empty(n, np.int64)
    order = np.empty(d, np.int64)
    for k in range(d):
        order[k] = k
    # Constants are passed as int64, not literals: one compile of _rand and _move.
    zero = np.int64(0)
    # A random order of coordinates for growing open boxes (fixed per task).
    for k in range(d - 1, 0, -1):
        j = bounded(_rand(key, task, np.int64(_ORDER), zero, k), k + 1)
        order[k], order[j] = order[j], order[k]
    start_radius = max(1, n // 8)
    # The threshold starts at the median change of random moves.
    diffs = np.empty(32)
    for s in range(32):
        for k in range(d):
            idx[k] = bounded(_rand(key, task, np.int64(_PROBE), s, k), sizes[k])
        f0 = _evaluate(x, grid, idx, a, plus, order, outside)
        _move(idx, new, sizes, start_radius, key, task, np.int64(_PROBE_MOVE), s)
        diffs[s] = abs(_evaluate(x, grid, new, a, plus, order, outside) - f0)
    threshold0 = _median(diffs)
    for k in range(d):
        idx[k] = bounded(_rand(key, task, np.int64(_START), zero, k), sizes[k])
    cur = _evaluate(x, grid, idx, a, plus, order, outside)
    best = cur
    for k in range(d):
        box[k] = a[k]
    for it in range(iterations):
        left = 1.0 - it / iterations
        radius = max(1, int(start_radius * left))
        _move(idx, new, sizes, radius, key, task, np.int64(_MOVE), it)
        f = _evaluate(x, grid, new, a, plus, order, outside)
        if f > best:
            best = f
            for k in range(d):
                box[k] = a[k]
        if f >= cur - threshold0 * left:
            cur = f
            for k in range(d):
                idx[k] = new[k]
    return best


@jit
def searches(lo, hi, x, grid, sizes, iterations, key, values, boxes):
    """The searches (tasks) lo..hi-1: each one's best value and box in ``values[task]``,
    ``boxes[task]``."""
    for task in range(lo, hi):
        values[task] = search(x, grid, sizes, iterations, key, task, boxes[task])


def threshold_accepting_boxes(x, grid, sizes, iterations, restarts, key):
    """``restarts`` searches of each half, spread over threads
    (:func:`lowdisc._threads.run_chunks`; the kernel releases the GIL): each search's
    best value and the corner of its box, ``(values (2 restarts,), boxes (2 restarts,
    d))``; searches ``2 k`` are of delta+ (open boxes), ``2 k + 1`` of delta- (closed)."""
    tasks = 2 * restarts
    values = np.empty(tasks)
    boxes = np.empty((tasks, x.shape[1]))
    run_chunks(searches, tasks, 1, x, grid, sizes, np.int64(iterations), key, values, boxes)
    return values, boxes


def threshold_accepting(x, grid, sizes, iterations, restarts, key):
    """The largest local discrepancy found by :func:`threshold_accepting_boxes`."""
    return float(threshold_accepting_boxes(x, grid, sizes, iterations, restarts, key)[0].max())
