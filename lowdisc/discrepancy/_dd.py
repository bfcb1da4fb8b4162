"""Double-double arithmetic: a value is an unevaluated sum ``hi + lo`` of two doubles.

The L2 discrepancies are small differences of large sums (at n = 2**20 in two
dimensions the pair sum is about 1e11 while n**2 D**2 is about 10), so the kernels carry
roughly 106 bits where the cancellation happens. The building blocks are the error-free
transformations of Knuth (TwoSum), Dekker (Fast2Sum) and the fused multiply-add
(TwoProd) [1]_; sums of same-signed terms use the cheap "sloppy" double-double add,
whose relative error is a few units of 2**-106 when no cancellation occurs.

References
----------
.. [1] J.-M. Muller et al., *Handbook of Floating-Point Arithmetic*, 2nd ed.,
   Birkhäuser 2018, ch. 4 and 14. Y. Hida, X. S. Li, D. H. Bailey, "Algorithms for
   quad-double precision floating point arithmetic", ARITH-15 (2001).
"""

from __future__ import annotations

from fractions import Fraction

from numba import types
from numba.extending import intrinsic

from .._jit import jit


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` with one rounding (LLVM's ``llvm.fma.f64``; exact in software
    where the CPU lacks the instruction)."""
    if not all(isinstance(t, types.Float) for t in (a, b, c)):
        return None
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        vals = [context.cast(builder, v, t, types.float64)
                for v, t in zip(args, signature.args, strict=True)]
        return builder.fma(*vals)

    return sig, codegen


@jit(inline="always")
def two_sum(a, b):
    """``(s, e)`` with ``s = fl(a + b)`` and ``s + e == a + b`` exactly."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@jit(inline="always")
def fast_two_sum(a, b):
    """``two_sum`` for ``|a| >= |b|`` (or ``a == 0``)."""
    s = a + b
    return s, b - (s - a)


@jit(inline="always")
def two_prod(a, b):
    """``(p, e)`` with ``p = fl(a * b)`` and ``p + e == a * b`` exactly."""
    p = a * b
    return p, fma(a, b, -p)


@jit(inline="always")
def dd_add(ah, al, bh, bl):
    """Accurate double-double sum (safe under cancellation)."""
    s, e = two_sum(ah, bh)
    t, f = two_sum(al, bl)
    e += t
    s, e = fast_two_sum(s, e)
    e += f
    return fast_two_sum(s, e)


@jit(inline="always")
def dd_add_same_sign(ah, al, bh, bl):
    """Double-double sum for operands of one sign (no cancellation to guard against)."""
    s, e = two_sum(ah, bh)
    e += al + bl
    return fast_two_sum(s, e)


@jit(inline="always")
def dd_add_d(ah, al, b):
    """Double-double plus a double."""
    s, e = two_sum(ah, b)
    e += al
    return fast_two_sum(s, e)


@jit(inline="always")
def dd_mul(ah, al, bh, bl):
    """Double-double product."""
    p, e = two_prod(ah, bh)
    e += ah * bl + al * bh
    return fast_two_sum(p, e)


@jit(inline="always")
def dd_mul_d(ah, al, b):
    """Double-double times a double."""
    p, e = two_prod(ah, b)
    e += al * b
    return fast_two_sum(p, e)


@jit(inline="always")
def dd_less(ah, al, bh, bl):
    """``a < b`` for normalised double-doubles."""
    return ah < bh or (ah == bh and al < bl)


def dd_sum(row_hi, row_lo) -> tuple[float, float]:
    """The double-double sum, in index order, of ``row_hi[i] + row_lo[i]`` (Python
    floats: the few partial sums of a kernel need no compiled loop)."""
    h = 0.0
    l = 0.0
    for a, b in zip(row_hi.tolist(), row_lo.tolist(), strict=True):
        s = h + a  # TwoSum(h, a)
        bb = s - h
        l += ((h - (s - bb)) + (a - bb)) + b
        h = s + l  # Fast2Sum(s, l)
        l = l - (h - s)
    return h, l


def to_fraction(hi: float, lo: float) -> Fraction:
    """The exact rational value of ``hi + lo``."""
    return Fraction(hi) + Fraction(lo)


def from_fraction(q: Fraction) -> tuple[float, float]:
    """The double-double nearest to ``q`` (``hi`` correctly rounded, ``lo`` the rest)."""
    hi = float(q)
    return hi, float(q - Fraction(hi))
