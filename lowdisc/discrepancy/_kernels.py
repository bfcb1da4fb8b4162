"""Kernels of the O(n**2 d) L2 discrepancies (Warnock-type closed forms).

Every L2 discrepancy here has the form

.. math:: D^2 = A_d - \\frac{2}{n} \\sum_i \\prod_k g(x_{ik})
          + \\frac{1}{n^2} \\sum_{i,j} \\prod_k f(x_{ik}, x_{jk})

with a symmetric pair factor ``f``. The pair sum is evaluated over ``j > i`` only and
doubled (half of scipy's work); the diagonal and the single sum are O(n d).

Accuracy. The sums cancel: at n = 2**14, d = 2 the pair sum is ~1e8 times n**2 D**2,
so ten digits of D**2 need ~18 digits of the sum. Rounding each term to double is not
enough: for dyadic point sets (Hammersley, Sobol') the rounding errors of the products
are biased and add up coherently (a relative error of ~1e-9 in D**2 was measured at
n = 2**14), and for Halton points the factors' own rounding does the same (~1e-11 at
n = 2000). So each term is an (almost) exact double-double: every factor is formed
from the exact difference |x_i - x_j| by error-free transformations (see
``_l2_star_factors`` and its siblings), the product of the d factors keeps its
rounding error through fused multiply-adds, and the terms are accumulated by Knuth's
TwoSum. Measured against exact rational arithmetic the result is then right to the
final rounding of D.

Layout. The pair sum runs over blocks of 256 columns j; within a block, row by row,
the d factors are multiplied into a buffer by one vectorised loop per coordinate and
the buffer is added into per-column accumulators (TwoSum on whole vectors rather than
on one running sum, whose every addition would wait for the previous one). Block
results are combined in double-double in index order, so the result does not depend
on the thread count.

Column block b holds about b + 1/2 units of work; blocks b and nb - 1 - b form one
unit of the serial kernel, so that every unit does the same work, and
:func:`lowdisc._threads.run_chunks` hands the units out to threads.

One kernel per metric. The metric is a compile-time constant: each entry
(``pairs_centered``, ``point_sums_centered``, ...) passes its code to the shared
bodies, which Numba then compiles for that code as a literal, and the overloads of
``_pair_factors`` and ``_point_factors`` hand over that metric's factors alone. A
first call compiles the metric it asks for and nothing else. The shared bodies
(``_block_pairs``, ``_point_sums``) are inlined into their one-line entries: compiled
apart, each would be optimised and compiled once on its own and once more inside the
entry it is linked into (a cold ``centered_l2`` took a median 3.3 s of CPU that way and
2.6 s inlined, at the same speed after). The factors' overloads stay calls: inlined as
well, the same first call took 3.9 s.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from numba import types
from numba.extending import overload

from .._jit import jit
from .._threads import run_chunks
from ._dd import (
    dd_add_d,
    dd_add_same_sign,
    dd_mul,
    dd_sum,
    fast_two_sum,
    fma,
    from_fraction,
    two_prod,
    two_sum,
)

# Metric codes shared with the Python wrappers.
L2_STAR = 0
CENTERED = 1
WRAPAROUND = 2
MIXTURE = 3
SYMMETRIC = 4

# 5/3 as a double-double (the kernels' other constants are exact in binary).
_FIVE_THIRDS_HI, _FIVE_THIRDS_LO = from_fraction(Fraction(5, 3))

# Options of the per-metric bodies the overloads below compile (lowdisc._jit's, less the
# cache: they are compiled into their callers, which are cached).
_OVERLOAD_JIT = dict(error_model="numpy", nogil=True)


def _chosen(kind, table):
    """The body ``table[kind]`` for a literal metric code ``kind`` (None otherwise, so
    that Numba asks again with the literal)."""
    if isinstance(kind, types.IntegerLiteral):
        return table[kind.literal_value]
    return None


def prepare(x, kind):
    """``(xt, ah, al, side)``, all ``(d, n)`` so the inner loops run over contiguous
    memory: the points, |x - 1/2| as a double-double and the side of 1/2 each coordinate
    lies on (-1, 0, 1). The last three serve the centered and mixture kernels (the
    others get ``xt`` in their place and never read it)."""
    xt = np.ascontiguousarray(x.T)
    if kind != CENTERED and kind != MIXTURE:
        return xt, xt, xt, xt
    ah, al = abs_minus_half(xt)
    return xt, ah, al, np.sign(xt - 0.5)


def abs_minus_half(x):
    """|x - 1/2| as double-doubles ``(hi, lo)`` elementwise (NumPy; the same operations
    as the kernels' ``_abs_minus_half``, so the same bits)."""
    h = x - 0.5  # TwoSum(x, -1/2): x - 1/2 is inexact for x < 1/4
    bb = h - x
    lo = (x - (h - bb)) + (-0.5 - bb)
    neg = (h < 0.0) | ((h == 0.0) & (lo < 0.0))
    return np.where(neg, -h, h), np.where(neg, -lo, lo)


@jit(inline="always")
def _abs_difference(xi, xj):
    # |xi - xj| as an exact double-double: Fast2Sum of max - min (max >= min >= 0).
    a = xj if xj > xi else xi  # max(xi, xj) and min(xi, xj) as the builtins select
    b = xj if xj < xi else xi
    th = a - b
    return th, (-b) - (th - a)


@jit(inline="always")
def _min_same_side(hi, li, si, hj, lj, sj):
    # min(|a_i|, |a_j|) as a double-double when a_i, a_j lie on one side of 1/2, else 0.
    take_i = hi < hj or (hi == hj and li < lj)
    same = si * sj > 0.0
    mh = (hi if take_i else hj) if same else 0.0
    ml = (li if take_i else lj) if same else 0.0
    return mh, ml


@jit(inline="always")
def _times(bh, bl, j, fh, fl):
    # (bh[j], bl[j]) *= fh + fl.
    p = bh[j] * fh
    bl[j] = fma(bh[j], fl, fma(bl[j], fh, fma(bh[j], fh, -p)))
    bh[j] = p


# The pair factors: (bh[q], bl[q]) = prod_k f(x_ik, x_jk) for j = j0 + q < j0 + m, as a
# double-double. One loop over j per coordinate, so the compiler vectorises it (the
# first coordinate's loop stores, the others multiply: a branch on the coordinate
# inside the loop kept the mixture kernel from vectorising). Each factor is formed as
# an (almost) exact double-double F + f from the exact difference
# t = |x_i - x_j| = th + tl: error-free transformations for the part in th, the
# first-order term f'(th) tl for the rest (the neglected tl**2 is below 2**-106). With
# a = x - 1/2, the centered and mixture kernels use the identity
# |a_i| + |a_j| - |a_i - a_j| = 2 min(|a_i|, |a_j|) on one side of 1/2, else 0, which
# makes their factors exact too. A product step multiplies (h, l) by F + f:
# h' = fl(h F), l' = l F + h f + (h F - h'), the last term exact by FMA.

@jit(inline="always")
def _l2_star_factor(xi, xj):
    # 1 - max(xi, xj); Fast2Sum as 1 >= max
    xm = xj if xj > xi else xi  # max(xi, xj) as the builtin selects
    fh = 1.0 - xm
    return fh, (-xm) - (fh - 1.0)


@jit(inline="always")
def _centered_factor(hi, li, si, hj, lj, sj):
    # 1 + min(|a_i|, |a_j|) on one side, else 1
    mh, ml = _min_same_side(hi, li, si, hj, lj, sj)
    fh = 1.0 + mh
    return fh, (mh - (fh - 1.0)) + ml


@jit(inline="always")
def _wraparound_factor(xi, xj):
    # 3/2 - t (1 - t)
    th, tl = _abs_difference(xi, xj)
    wh = 1.0 - th
    wl = (-th) - (wh - 1.0)
    ph = th * wh
    pe = fma(th, wl, fma(th, wh, -ph))
    fh = 1.5 - ph
    return fh, fma(2.0 * th - 1.0, tl, ((-ph) - (fh - 1.5)) - pe)


@jit(inline="always")
def _mixture_factor(xi, hi, li, si, xj, hj, lj, sj):
    # 15/8 - t (1 - t/2) - min(|a_i|, |a_j|)/2 on one side
    th, tl = _abs_difference(xi, xj)
    mh, ml = _min_same_side(hi, li, si, hj, lj, sj)
    wh = 1.0 - 0.5 * th
    wl = (-0.5 * th) - (wh - 1.0)
    ph = th * wh
    pe = fma(th, wl, fma(th, wh, -ph))
    gh, ge = two_sum(ph, 0.5 * mh)
    fh = 1.875 - gh
    return fh, fma(th - 1.0, tl, ((-gh) - (fh - 1.875)) - ge - pe - 0.5 * ml)


@jit(inline="always")
def _symmetric_factor(xi, xj):
    # scaled by 1/2 per coordinate: 1 - t
    th, tl = _abs_difference(xi, xj)
    fh = 1.0 - th
    return fh, ((-th) - (fh - 1.0)) - tl


def _l2_star_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    for k in range(xt.shape[0]):
        xi = xt[k, i]
        xk = xt[k, j0:j0 + m]
        if k == 0:
            for j in range(m):
                bh[j], bl[j] = _l2_star_factor(xi, xk[j])
        else:
            for j in range(m):
                fh, fl = _l2_star_factor(xi, xk[j])
                _times(bh, bl, j, fh, fl)


def _centered_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    for k in range(xt.shape[0]):
        hi = ah[k, i]
        li = al[k, i]
        si = side[k, i]
        hk = ah[k, j0:j0 + m]
        lk = al[k, j0:j0 + m]
        sk = side[k, j0:j0 + m]
        if k == 0:
            for j in range(m):
                bh[j], bl[j] = _centered_factor(hi, li, si, hk[j], lk[j], sk[j])
        else:
            for j in range(m):
                fh, fl = _centered_factor(hi, li, si, hk[j], lk[j], sk[j])
                _times(bh, bl, j, fh, fl)


def _wraparound_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    for k in range(xt.shape[0]):
        xi = xt[k, i]
        xk = xt[k, j0:j0 + m]
        if k == 0:
            for j in range(m):
                bh[j], bl[j] = _wraparound_factor(xi, xk[j])
        else:
            for j in range(m):
                fh, fl = _wraparound_factor(xi, xk[j])
                _times(bh, bl, j, fh, fl)


def _mixture_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    for k in range(xt.shape[0]):
        xi = xt[k, i]
        hi = ah[k, i]
        li = al[k, i]
        si = side[k, i]
        xk = xt[k, j0:j0 + m]
        hk = ah[k, j0:j0 + m]
        lk = al[k, j0:j0 + m]
        sk = side[k, j0:j0 + m]
        if k == 0:
            for j in range(m):
                bh[j], bl[j] = _mixture_factor(xi, hi, li, si, xk[j], hk[j], lk[j], sk[j])
        else:
            for j in range(m):
                fh, fl = _mixture_factor(xi, hi, li, si, xk[j], hk[j], lk[j], sk[j])
                _times(bh, bl, j, fh, fl)


def _symmetric_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    for k in range(xt.shape[0]):
        xi = xt[k, i]
        xk = xt[k, j0:j0 + m]
        if k == 0:
            for j in range(m):
                bh[j], bl[j] = _symmetric_factor(xi, xk[j])
        else:
            for j in range(m):
                fh, fl = _symmetric_factor(xi, xk[j])
                _times(bh, bl, j, fh, fl)


def _pair_factors(kind, xt, ah, al, side, i, j0, m, bh, bl):
    """The pair factors of metric ``kind`` (a literal) for row i, columns j0..j0+m-1."""
    raise NotImplementedError("typed by its overload, called from kernels only")


_PAIR_FACTORS = {L2_STAR: _l2_star_factors, CENTERED: _centered_factors,
                 WRAPAROUND: _wraparound_factors, MIXTURE: _mixture_factors,
                 SYMMETRIC: _symmetric_factors}


@overload(_pair_factors, prefer_literal=True, jit_options=_OVERLOAD_JIT)
def _pair_factors_of(kind, xt, ah, al, side, i, j0, m, bh, bl):
    return _chosen(kind, _PAIR_FACTORS)


# Columns per block: the block's coordinates and accumulators (a few KiB) stay in L1.
_BLOCK = 256


@jit(inline="always")
def _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, kind):
    # Units lo <= u < hi: column blocks u and nb - 1 - u. The terms (i, j), i < j, of a
    # block's columns c0 <= j < c1 are summed per column over the rows i: TwoSum on
    # whole vectors, so the compensated accumulation vectorises instead of waiting on
    # one running sum; the block's columns stay in cache.
    n = xt.shape[1]
    nb = part_h.shape[0]
    bh = scratch[0]
    bl = scratch[1]
    acc_h = scratch[2]
    acc_l = scratch[3]
    for u in range(lo, hi):
        r = nb - 1 - u
        for b in range(u, r + 1, r - u if r > u else 1):  # u, then r if it is another
            c0 = b * _BLOCK
            c1 = c0 + _BLOCK if c0 + _BLOCK < n else n
            w = c1 - c0
            for q in range(w):
                acc_h[q] = 0.0
                acc_l[q] = 0.0
            for i in range(c1 - 1):
                j0 = i + 1 if i + 1 > c0 else c0
                m = c1 - j0
                _pair_factors(kind, xt, ah, al, side, i, j0, m, bh, bl)
                off = j0 - c0
                for q in range(m):
                    s = acc_h[off + q]
                    a = bh[q]
                    t = s + a
                    z = t - s
                    acc_l[off + q] += ((s - (t - z)) + (a - z)) + bl[q]
                    acc_h[off + q] = t
            h = 0.0
            l = 0.0
            for q in range(w):
                h, e = two_sum(h, acc_h[q])
                l += e + acc_l[q]
                h, l = fast_two_sum(h, l)
            part_h[b] = h
            part_l[b] = l


# The per-metric entries of the pair sum, (lo, hi, xt, ah, al, side, part_h, part_l,
# scratch), scratch a (4, _BLOCK) array of the calling thread's own.
@jit
def pairs_l2_star(lo, hi, xt, ah, al, side, part_h, part_l, scratch):
    _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, L2_STAR)


@jit
def pairs_centered(lo, hi, xt, ah, al, side, part_h, part_l, scratch):
    _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, CENTERED)


@jit
def pairs_wraparound(lo, hi, xt, ah, al, side, part_h, part_l, scratch):
    _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, WRAPAROUND)


@jit
def pairs_mixture(lo, hi, xt, ah, al, side, part_h, part_l, scratch):
    _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, MIXTURE)


@jit
def pairs_symmetric(lo, hi, xt, ah, al, side, part_h, part_l, scratch):
    _block_pairs(lo, hi, xt, ah, al, side, part_h, part_l, scratch, SYMMETRIC)


_PAIRS = {L2_STAR: pairs_l2_star, CENTERED: pairs_centered, WRAPAROUND: pairs_wraparound,
          MIXTURE: pairs_mixture, SYMMETRIC: pairs_symmetric}

# Below this many pair-coordinate evaluations (~0.3 milliseconds) one thread is quicker
# than waking the others (which, on a busy machine, can take longer than the work).
PARALLEL_WORK = 1 << 19


def pair_sum(x, kind):
    """``sum_{i<j} prod_k f(x_ik, x_jk)`` as a double-double ``(hi, lo)``."""
    n, d = x.shape
    xt, ah, al, side = prepare(x, kind)
    nb = (n + _BLOCK - 1) // _BLOCK
    part_h = np.empty(nb)
    part_l = np.empty(nb)
    kernel = _PAIRS[kind]

    def unit(lo, hi):
        kernel(lo, hi, xt, ah, al, side, part_h, part_l, np.empty((4, _BLOCK)))

    run_chunks(unit, (nb + 1) // 2, 1, threads=1 if n * n * d < PARALLEL_WORK else None)
    return dd_sum(part_h, part_l)


# --- the O(n d) sums ---------------------------------------------------------------------

@jit(inline="always")
def _abs_minus_half(x):
    # |x - 1/2| as a double-double (x - 1/2 is inexact for x < 1/4).
    h, l = two_sum(x, -0.5)
    if h < 0.0 or (h == 0.0 and l < 0.0):
        return -h, -l
    return h, l


# The point factors (g(x), f(x, x)) of each metric, the factor of its single sum and
# of the diagonal of its pair sum, as double-doubles (gh, gl, fh, fl).

def _l2_star_point(kind, x):
    p, e = two_prod(x, x)  # g = (1 - x**2) / 2
    h, l = two_sum(1.0, -p)
    h, l = fast_two_sum(h, l - e)
    fh, fl = two_sum(1.0, -x)
    return 0.5 * h, 0.5 * l, fh, fl


def _centered_point(kind, x):
    ah, al = _abs_minus_half(x)  # g = 1 + a/2 - a**2/2 = 1 + (a - a**2)/2, a = |x - 1/2|
    sh, sl = dd_mul(ah, al, ah, al)
    h, l = two_sum(ah, -sh)
    l += al - sl
    h, l = fast_two_sum(h, l)
    gh, gl = dd_add_d(0.5 * h, 0.5 * l, 1.0)
    fh, fl = dd_add_d(ah, al, 1.0)  # f = 1 + a
    return gh, gl, fh, fl


def _wraparound_point(kind, x):
    return 0.0, 0.0, 1.5, 0.0  # no single sum


def _mixture_point(kind, x):
    ah, al = _abs_minus_half(x)  # g = 5/3 - (a + a**2)/4
    sh, sl = dd_mul(ah, al, ah, al)
    ph, pl = dd_add_same_sign(ah, al, sh, sl)
    h, l = two_sum(_FIVE_THIRDS_HI, -0.25 * ph)
    l += _FIVE_THIRDS_LO - 0.25 * pl
    gh, gl = fast_two_sum(h, l)
    fh, fl = dd_add_d(-0.5 * ah, -0.5 * al, 1.875)  # f = 15/8 - a/2
    return gh, gl, fh, fl


def _symmetric_point(kind, x):
    uh, ul = two_sum(1.0, -x)  # g = (1 + 2x(1 - x)) / 2 = 1/2 + x(1 - x)
    h, l = dd_mul(uh, ul, x, 0.0)
    gh, gl = dd_add_d(h, l, 0.5)
    return gh, gl, 1.0, 0.0


def _point_factors(kind, x):
    """``(gh, gl, fh, fl)`` of metric ``kind`` (a literal) at the coordinate ``x``."""
    raise NotImplementedError("typed by its overload, called from kernels only")


_POINT_FACTORS = {L2_STAR: _l2_star_point, CENTERED: _centered_point,
                  WRAPAROUND: _wraparound_point, MIXTURE: _mixture_point,
                  SYMMETRIC: _symmetric_point}


@overload(_point_factors, prefer_literal=True, jit_options=_OVERLOAD_JIT)
def _point_factors_of(kind, x):
    return _chosen(kind, _POINT_FACTORS)


@jit(inline="always")
def _point_sums(x, kind):
    n, d = x.shape
    sh = 0.0
    sl = 0.0
    dh = 0.0
    dl = 0.0
    for i in range(n):
        ph, pl = 1.0, 0.0
        qh, ql = 1.0, 0.0
        for k in range(d):
            gh, gl, fh, fl = _point_factors(kind, x[i, k])
            ph, pl = dd_mul(ph, pl, gh, gl)
            qh, ql = dd_mul(qh, ql, fh, fl)
        sh, sl = dd_add_same_sign(sh, sl, ph, pl)
        dh, dl = dd_add_same_sign(dh, dl, qh, ql)
    return sh, sl, dh, dl


@jit
def point_sums_l2_star(x):
    return _point_sums(x, L2_STAR)


@jit
def point_sums_centered(x):
    return _point_sums(x, CENTERED)


@jit
def point_sums_wraparound(x):
    return _point_sums(x, WRAPAROUND)


@jit
def point_sums_mixture(x):
    return _point_sums(x, MIXTURE)


@jit
def point_sums_symmetric(x):
    return _point_sums(x, SYMMETRIC)


_POINT_SUMS = {L2_STAR: point_sums_l2_star, CENTERED: point_sums_centered,
               WRAPAROUND: point_sums_wraparound, MIXTURE: point_sums_mixture,
               SYMMETRIC: point_sums_symmetric}


def point_sums(x, kind):
    """``(single_hi, single_lo, diag_hi, diag_lo)``: the O(n d) sums in double-double
    (the single sum is 0 for the wrap-around discrepancy, which has none)."""
    return _POINT_SUMS[kind](x)
