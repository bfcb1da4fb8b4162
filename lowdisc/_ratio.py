"""Correctly rounded ``k / n`` for integers, without a division instruction.

Lattice points ``(i z mod n) / n`` and the Hammersley coordinate ``i / n`` are quotients
of integers, and they are tested bit for bit against the division ``k / n``. A float
division runs at one every four cycles or so and, in loops the compiler does not
vectorise, bounds the kernel. This module computes the same correctly rounded quotient
with one multiplication and two fused multiply-adds (Markstein's correction step [1]_),
which vectorise.

Why it is exact, for integers ``0 <= k < n < 2**51``. Let ``u`` be the spacing of the
doubles in the binade of ``k/n`` (``u <= 2**-53`` since ``k/n < 1``), ``y = RN(1/n)``
(relative error at most ``2**-53``) and ``q = RN(k y)``, so ``|q - k/n| <= 1.5 u``.

* The remainder ``r = k - q n`` is a multiple of ``u/2`` (``q`` is, and ``u/2`` divides
  the integer ``k``) of magnitude at most ``1.5 n u < 2**53 (u/2)``: it is a double, and
  the fused ``fma(-q, n, k)`` returns it exactly.
* ``q + r y = k/n + r (y - 1/n)`` is within ``1.5 u 2**-53`` of ``k/n``.
* Rounding to nearest can tell the two apart only if a midpoint between adjacent
  doubles lies that close to ``k/n``. The midpoints there are ``m = M 2**(e-53)``
  (``u = 2**(e-52)``, M odd), and ``k/n - m = (k 2**(53-e) - M n) / (n 2**(53-e))`` has
  a non-zero integer numerator (``k/n`` is never a midpoint: it is representable or has
  an infinite binary expansion), so ``|k/n - m| >= u / (2n)``, more than ``1.5 u 2**-53``
  whenever ``n < 2**53 / 3``.

Hence ``fma(r, y, q)`` is ``k / n`` bit for bit (and ``k = 0`` gives +0.0). The tests
check it exhaustively for small ``n``, at random, and at the edges (``k = n - 1``,
``n = 2**j - 1``, ``2**j + 1``) up to ``2**51``.

References
----------
.. [1] P. Markstein, "Computation of elementary functions on the IBM RISC System/6000
   processor", *IBM Journal of Research and Development* 34(1), 1990, pp. 111-119;
   J.-M. Muller et al., *Handbook of Floating-Point Arithmetic*, 2nd ed., Birkhäuser,
   2018 (division with a fused multiply-add).
"""

from __future__ import annotations

from numba.core import types
from numba.extending import intrinsic

from ._jit import jit

__all__ = ["MAX_DENOMINATOR", "fma", "int_ratio"]

MAX_DENOMINATOR = 2**51  # the exactness argument above needs n < 2**51


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` with a single rounding (LLVM's ``llvm.fma``: the FMA instruction
    where the CPU has one, a correctly rounded library call where it does not)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        return builder.fma(*args)

    return sig, codegen


@jit(inline="always")
def int_ratio(k, n_f, inv_n):
    """``k / n`` correctly rounded, for integers ``0 <= k < n < 2**51``.

    ``n_f`` is ``float(n)`` and ``inv_n`` is ``1.0 / n_f`` (both hoisted by the caller).
    """
    k_f = float(k)
    q = k_f * inv_n
    r = fma(-q, n_f, k_f)
    return fma(r, inv_n, q)
