"""``qmc`` and ``rqmc-cp``: samplers built on Faure-scrambled radical inverses.

``qmc`` (the paper's deterministic quasi-Monte Carlo, Section 3)
    Sample ``j`` of pixel ``p`` is point ``p * spp + j`` of the Faure-scrambled Halton
    sequence: each pixel gets its own consecutive subsequence, so different pixels use
    different light subpaths (no aliasing) and any point is computed alone.
``rqmc-cp`` (Section 4.1)
    Sample ``j`` is point ``j mod m`` of the m-point Faure-scrambled Hammersley set in
    all dimensions, Cranley–Patterson shifted by a uniform vector keyed by
    ``(pixel, j div m)``: ``spp / m`` independent replications per pixel.

Values equal ``lowdisc.halton(..., scramble="faure")`` and ``lowdisc.hammersley(...,
scramble="faure")`` (before the shift) bit for bit for indices below ``b^K`` (at least
8.6e10 in every base; within an ulp beyond): the radical inverse is the same exact
integer sum of permuted digits times ``b^-K``, computed one point at a time.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .._hash import hash2, hash3, to_unit
from .._jit import jit
from .._radical_digits import faure_at
from .._threads import run_chunks
from ..halton import _plan
from ..owen import reverse64, word_to_unit
from ..primes import MAX_DIMENSION
from ._base import Sampler

__all__ = ["HaltonSampler", "ShiftedHammersleySampler"]

_ONE_MINUS_EPS = 1.0 - 2.0**-53
_ROWS = 4096  # samples per kernel call (each costs some 15 us from Python)


@lru_cache(maxsize=8)
def _tables(d: int):
    """Faure-scrambling plan of the first d bases plus b^-1 and b^e tables."""
    bases, ks, inv, digits = _plan(d, "faure")
    pows = np.ones((d, 64), np.int64)
    for j, b in enumerate(bases.tolist()):
        for e in range(1, int(ks[j]) + 1):
            pows[j, e] = pows[j, e - 1] * b
    inv_b = 1.0 / bases
    for a in (pows, inv_b):
        a.setflags(write=False)
    return bases, ks, inv, inv_b, digits.table, digits.offs, pows


@jit(python=False)
def _faure_column(idx, j, bases, ks, inv_bk, inv_b, table, offs, pows, scratch, out, r0, col):
    """``out[r0 + p, col] = phi_b(idx[p])``, Faure-permuted in dimension j: (N + tail) *
    b^-K as in :mod:`lowdisc._radical`.

    ``table`` and ``offs`` are the plan's :class:`FaureDigits` (``offs[j] < 0``: by the
    recursion). One call fills a column of a chunk: called per coordinate, or inlined
    into the row loop, the function's array arguments cost reference-count updates on
    every coordinate, which made ``qmc`` two to three times slower.
    """
    b = bases[j]
    if b == 2:
        # sigma_2 is the identity: the radical inverse is the bit reversal of i's low 53
        # bits, exactly what the digit sum gives (the higher bits are below 2**-53).
        for p in range(idx.size):
            out[r0 + p, col] = word_to_unit(reverse64(idx[p]))
        return
    K = ks[j]
    off = offs[j]
    bk = pows[j, K]
    rb = inv_b[j]
    ibk = inv_bk[j]
    for p in range(idx.size):
        i = idx[p]
        q = i // bk
        low = i - q * bk
        # Horner over the digits of the low part, least significant first: the first
        # digit of i is the most significant of the radical inverse. low < 2**53, so the
        # quotient by b is the float product rounded down, off by at most one.
        num = 0
        nd = 0
        while low > 0:
            t = np.int64(low * rb)
            a = low - t * b
            if a < 0:
                t -= 1
                a += b
            elif a >= b:
                t += 1
                a -= b
            low = t
            # A table look-up, or for bases whose tables are not kept (_plan's budget)
            # the recursion.
            num = num * b + (table[off + a] if off >= 0 else faure_at(b, a, scratch))
            nd += 1
        if q == 0:
            out[r0 + p, col] = min(np.float64(num * pows[j, K - nd]) * ibk, _ONE_MINUS_EPS)
            continue
        # Index beyond b^K: the zero digits up to position K (Faure's permutations fix
        # 0), then the high part's tail, summed as lowdisc._radical.tail sums it (written
        # out here: that kernel's general form would cost its compile for a rare case).
        for _ in range(nd, K):
            num = num * b
        m = 0
        while q > 0:
            a = q % b
            q //= b
            scratch[64 + m] = table[off + a] if off >= 0 else faure_at(b, a, scratch)
            m += 1
        tl = 0.0
        for mm in range(m - 1, -1, -1):
            tl = (tl + scratch[64 + mm]) / b
        out[r0 + p, col] = min((num + tl) * ibk, _ONE_MINUS_EPS)


@jit
def _halton_rows(lo, hi, spp, pixel, index, bases, ks, inv_bk, inv_b, table, offs, pows, out):
    """qmc, rows ``lo:hi``: Halton point ``pixel * spp + index``."""
    scratch = np.empty(128, np.int64)
    idx = np.empty(hi - lo, np.int64)
    for r in range(lo, hi):
        idx[r - lo] = pixel[r] * spp + index[r]
    for dim in range(out.shape[1]):
        _faure_column(idx, dim, bases, ks, inv_bk, inv_b, table, offs, pows, scratch, out, lo,
                      dim)


@jit
def _shifted_hammersley_rows(lo, hi, key, m, pixel, index, bases, ks, inv_bk, inv_b, table,
                             offs, pows, out):
    """rqmc-cp, rows ``lo:hi``: Hammersley point ``index mod m`` shifted by
    ``hash(key, pixel, index div m, dim)``."""
    d = out.shape[1]
    scratch = np.empty(128, np.int64)
    idx = np.empty(hi - lo, np.int64)
    for r in range(lo, hi):
        idx[r - lo] = index[r] % m
    for dim in range(1, d):
        _faure_column(idx, dim - 1, bases, ks, inv_bk, inv_b, table, offs, pows, scratch, out,
                      lo, dim)
    for r in range(lo, hi):
        rep = index[r] // m
        i = index[r] - rep * m
        row_key = hash3(key, pixel[r], rep)
        h = np.float64(i) / m
        v = h + to_unit(hash2(row_key, 0))
        out[r, 0] = v - 1.0 if v >= 1.0 else v
        for dim in range(1, d):
            v = out[r, dim] + to_unit(hash2(row_key, dim))
            out[r, dim] = min(v - 1.0 if v >= 1.0 else v, _ONE_MINUS_EPS)


class _RadicalSampler(Sampler):
    _shifted = 0
    _d_plan = 1

    def _fill(self, pixel, index, out):
        d = out.shape[1]
        if not self._shifted and pixel.max() > (2**63 - 1 - self.spp) // self.spp:
            raise ValueError(
                f"pixel * spp must stay below 2**63 (the Halton index); got pixel up to "
                f"{pixel.max()} with spp={self.spp}"
            )
        # One plan per power-of-two dimension count, so successive requests reuse it.
        need = max(1, d - self._shifted)
        while self._d_plan < need:
            self._d_plan *= 2
        self._d_plan = min(self._d_plan, MAX_DIMENSION)
        tables = (*_tables(self._d_plan), out)
        if self._shifted:
            run_chunks(_shifted_hammersley_rows, out.shape[0], _ROWS, self.key, self.m, pixel,
                       index, *tables)
        else:
            run_chunks(_halton_rows, out.shape[0], _ROWS, self.spp, pixel, index, *tables)


class HaltonSampler(_RadicalSampler):
    """``qmc``: consecutive subsequences of the Faure-scrambled Halton sequence.

    Parameters
    ----------
    spp : int
        Samples per pixel; pixel ``p`` uses points ``p * spp .. p * spp + spp - 1``.
    seed : None, int, SeedSequence or Generator
        Accepted for a uniform interface; the sequence is deterministic.

    Notes
    -----
    Deterministic: ``replications == 1`` and no error estimate. Faure's permutations
    [1]_ break the correlation of the plain Halton sequence's high-dimensional
    projections, which matters for path tracing's 30-100 dimensions.

    References
    ----------
    .. [1] H. Faure, "Good permutations for extreme discrepancy", J. Number Theory 42
       (1992), 47-56.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import halton, samplers
    >>> s = samplers.get("qmc", spp=4)
    >>> x = s.samples(np.full(4, 3), np.arange(4), 5)
    >>> bool((x == halton(4, 5, start=12, scramble="faure")).all())
    True
    """

    name = "qmc"

    def __init__(self, *, spp: int, seed=None) -> None:
        super().__init__(spp=spp, seed=seed)


class ShiftedHammersleySampler(_RadicalSampler):
    """``rqmc-cp``: Cranley–Patterson rotations of a Faure-scrambled Hammersley set.

    Parameters
    ----------
    spp : int
        Samples per pixel.
    seed : None, int, SeedSequence or Generator
        Keys the shifts.
    m : int, optional
        Points of the Hammersley set (default ``spp``); it must divide ``spp``, and
        ``spp // m`` shifted replications form a pixel's samples.

    Notes
    -----
    Point ``i`` of the set is :math:`(i/m, \\phi_2(i), \\phi_3(i), \\ldots)` with Faure's
    digit permutations; replication k of pixel p adds the uniform shift
    :math:`\\xi_{p,k}` modulo 1 (Kollig and Keller 2002, Section 4.1), so every sample is
    uniform and the replications are independent.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import samplers
    >>> s = samplers.get("rqmc-cp", spp=16, m=4, seed=0)
    >>> s.replications, s.replication_of(np.arange(16)).tolist()[:6]
    (4, [0, 0, 0, 0, 1, 1])
    """

    name = "rqmc-cp"
    _shifted = 1
    max_dims = _RadicalSampler.max_dims + 1

    def __init__(self, *, spp: int, seed=None, m: int | None = None) -> None:
        super().__init__(spp=spp, seed=seed, m=m)
