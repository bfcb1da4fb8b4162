"""The L2-star pair sum for d <= 2 in O(n log n), by merge sort.

For u = 1 - x and v = 1 - y (one point per row), Warnock's pair sum is

.. math:: S = \\sum_{i<j} \\min(u_i, u_j) \\min(v_i, v_j).

With the points in increasing order of u, the pair (i, j), i before j, contributes
u_i min(v_i, v_j). A bottom-up merge sort by v visits every such pair exactly once, as
a left element i meeting the right half R of some merge: when i is output, the k
elements of R already output are those with v_j < v_i, so i contributes
u_i (P_k + v_i (|R| - k)), where P_k is their sum of v. This is the divide-and-conquer
form of Heinrich's algorithm [1]_ for two dimensions; d = 1 is the case v = 1.

Everything is carried in double-double (u and v exactly, as 1 - x is inexact for
x < 1/2): at n = 2**20 the pair sum is about 1e11 while n**2 D**2 is about 10, so ten
digits of the discrepancy need some twenty-one of the sum. Runs of 4096 points are
sorted one per thread, and the merges of each level above them are spread over threads
(serial kernels driven by :func:`lowdisc._threads.run_chunks`); each writes its own
partial sum, and partial sums are added in a fixed order, so the result is the same for
any thread count.

References
----------
.. [1] S. Heinrich, "Efficient algorithms for computing the L2-discrepancy",
   Math. Comp. 65 (1996), 1621-1633.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from .._threads import run_chunks
from ._dd import dd_add_same_sign, dd_less, dd_mul, dd_mul_d, dd_sum, two_sum


@jit
def one_minus(x):
    """``1 - x`` elementwise as exact double-doubles ``(hi, lo)``."""
    hi = np.empty_like(x)
    lo = np.empty_like(x)
    for i in range(x.shape[0]):
        hi[i], lo[i] = two_sum(1.0, -x[i])
    return hi, lo


@jit(python=False)
def _merge(src, dst, lo, mid, hi):
    # Merge src[lo:mid] and src[mid:hi] (columns v_hi, v_lo, u_hi, u_lo; each half
    # sorted by v) into dst, returning the half's contribution sum_i u_i S_i.
    n_right = hi - mid
    p = lo
    q = mid
    o = lo
    sum_h = 0.0  # P_k: sum of v over the right elements already output
    sum_l = 0.0
    k = 0
    gh = 0.0
    gl = 0.0
    while p < mid and q < hi:
        if dd_less(src[q, 0], src[q, 1], src[p, 0], src[p, 1]):
            sum_h, sum_l = dd_add_same_sign(sum_h, sum_l, src[q, 0], src[q, 1])
            k += 1
            for r in range(4):
                dst[o, r] = src[q, r]
            q += 1
        else:
            th, tl = dd_mul_d(src[p, 0], src[p, 1], np.float64(n_right - k))
            th, tl = dd_add_same_sign(th, tl, sum_h, sum_l)
            th, tl = dd_mul(th, tl, src[p, 2], src[p, 3])
            gh, gl = dd_add_same_sign(gh, gl, th, tl)
            for r in range(4):
                dst[o, r] = src[p, r]
            p += 1
        o += 1
    # Left elements after every right one: each meets all of R with v_j <= v_i.
    rest_h = 0.0
    rest_l = 0.0
    while p < mid:
        rest_h, rest_l = dd_add_same_sign(rest_h, rest_l, src[p, 2], src[p, 3])
        for r in range(4):
            dst[o, r] = src[p, r]
        p += 1
        o += 1
    th, tl = dd_mul(rest_h, rest_l, sum_h, sum_l)
    gh, gl = dd_add_same_sign(gh, gl, th, tl)
    while q < hi:
        for r in range(4):
            dst[o, r] = src[q, r]
        q += 1
        o += 1
    return gh, gl


@jit(python=False)
def _sort_run(a, b, lo, hi, levels):
    # ``levels`` bottom-up merge levels of a[lo:hi] (ping-pong with b; after an odd
    # number of levels the result is in b), returning the summed contributions.
    gh = 0.0
    gl = 0.0
    src = a
    dst = b
    width = 1
    for _ in range(levels):
        for start in range(lo, hi, 2 * width):
            th, tl = _merge(src, dst, start, min(start + width, hi), min(start + 2 * width, hi))
            gh, gl = dd_add_same_sign(gh, gl, th, tl)
        src, dst = dst, src
        width *= 2
    return gh, gl


# Runs of this many points are sorted by one thread each (they fit in L2); the levels
# above merge in parallel over blocks.
_RUN_LEVELS = 12


@jit
def sort_runs(lo, hi, a, b, part_h, part_l):
    """Sort the runs lo <= c < hi of 2**_RUN_LEVELS points of a (result in a, as the
    level count is even), one partial sum per run."""
    n = a.shape[0]
    size = 1 << _RUN_LEVELS
    for c in range(lo, hi):
        start = c * size
        part_h[c], part_l[c] = _sort_run(a, b, start, min(start + size, n), _RUN_LEVELS)


@jit
def merge_level(lo, hi, src, dst, width, part_h, part_l):
    """Blocks lo <= c < hi of one merge level of blocks of 2 * width, one partial sum per
    block."""
    n = src.shape[0]
    for c in range(lo, hi):
        start = c * 2 * width
        part_h[c], part_l[c] = _merge(src, dst, start, min(start + width, n),
                                      min(start + 2 * width, n))


def l2_star_pair_sum(x):
    """``sum_{i<j} prod_k (1 - max(x_ik, x_jk))`` for ``d <= 2`` as ``(hi, lo)``."""
    n = x.shape[0]
    uh, ul = one_minus(np.ascontiguousarray(x[:, 0]))
    if x.shape[1] == 2:
        vh, vl = one_minus(np.ascontiguousarray(x[:, 1]))
    else:
        vh, vl = np.ones(n), np.zeros(n)
    order = np.lexsort((ul, uh))
    a = np.ascontiguousarray(np.stack([vh, vl, uh, ul], axis=1)[order])
    b = np.empty_like(a)
    parts_h = []
    parts_l = []
    size = 1 << _RUN_LEVELS
    runs = (n + size - 1) // size
    ph, pl = np.empty(runs), np.empty(runs)
    run_chunks(sort_runs, runs, 1, a, b, ph, pl)
    parts_h.append(ph)
    parts_l.append(pl)
    width = size
    while width < n:
        blocks = (n + 2 * width - 1) // (2 * width)
        ph, pl = np.empty(blocks), np.empty(blocks)
        run_chunks(merge_level, blocks, 1, a, b, np.int64(width), ph, pl)
        parts_h.append(ph)
        parts_l.append(pl)
        a, b = b, a
        width *= 2
    return dd_sum(np.concatenate(parts_h), np.concatenate(parts_l))
