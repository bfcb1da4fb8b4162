"""``owen``: padded Owen-scrambled (0, 2)-sequence points (beyond the paper).

Each pair of dimensions ``(2g, 2g + 1)`` of replication ``k`` (of ``m`` samples, default
``spp``) of a pixel holds the first ``m`` points of the (0, 2)-sequence in base 2 — the
van der Corput sequence and the second Sobol' dimension, whose every aligned block of
``2^k`` points is a (0, k, 2)-net — with rows permuted by a keyed permutation of
``(pixel, k, g)`` (Latin supercube padding, which decorrelates the groups) and both
coordinates Owen-scrambled with the hash-based nested scrambling of
:mod:`lowdisc.owen`, keyed by ``(pixel, k, g, coordinate)``. The same construction as
Burley's padded Owen-scrambled Sobol' sampler [1]_.

For ``m = 2^k`` each group is a scrambled (0, k, 2)-net: every sample is uniform, and for
smooth 2-D integrands the variance falls like ``m^-3`` (RMSE ``m^-1.5``).

References
----------
.. [1] B. Burley, "Practical hash-based Owen scrambling", Journal of Computer Graphics
   Techniques 9(4), 2020.
"""

from __future__ import annotations

import numpy as np

from .._hash import hash2, hash3, mix64, permute
from .._jit import jit
from .._threads import run_chunks
from ..owen import lk_scramble, reverse32
from ._base import Sampler, chunk_rows

__all__ = ["OwenSampler", "sobol2_word"]

_TWO_M53 = 2.0**-53
_LOW21 = np.uint64((1 << 21) - 1)
_SEEDS = np.uint64(0xA0761D6478BD642F)


def _sobol2_directions() -> np.ndarray:
    # The second Sobol' dimension: direction numbers v_0 = 1/2, v_k = v_{k-1} xor
    # v_{k-1} / 2 (the Pascal matrix mod 2), as 32-bit binary fractions, stored bit-
    # reversed so the nested scramble (which works on reversed words) needs no reversal.
    v = [1 << 31]
    for _ in range(1, 32):
        v.append(v[-1] ^ (v[-1] >> 1))
    return np.array([int(f"{x:032b}"[::-1], 2) for x in v], np.uint64)


_SOBOL2_REVERSED = _sobol2_directions()


@jit(inline="always")
def _scrambled_unit(reversed_word, seed, low):
    """The Owen-scrambled point whose first 32 binary digits, reversed, are
    ``reversed_word``, with ``low`` (21 bits keyed by the input) as digits 33-53."""
    top = reverse32(lk_scramble(reversed_word, seed))
    return np.float64((top << np.uint64(21)) | low) * _TWO_M53


@jit(inline="always")
def sobol2_word(i, directions):
    """The XOR of ``directions[b]`` over the set bits b of ``i``: the second Sobol'
    dimension's word of index ``i`` in the order ``directions`` are stored in."""
    y = np.uint64(0)
    bit = 0
    while i > 0:
        if i & 1:
            y ^= directions[bit]
        i >>= 1
        bit += 1
    return y


@jit
def _owen_rows(lo, hi, key, m, directions, pixel, index, out):
    d = out.shape[1]
    for r in range(lo, hi):
        rep = index[r] // m
        j = index[r] - rep * m
        row_key = hash3(key, pixel[r], rep)
        for g in range((d + 1) // 2):
            gk = hash2(row_key, g)
            i = permute(j, m, gk)
            # The two coordinates' scrambles are keyed by the two halves of another
            # hash of the group key; a third hash of (group, input) fills the digits
            # below 2^-32 (a function of the input prefix, so still a nested scramble).
            seeds = mix64(gk ^ _SEEDS)
            low = mix64(gk ^ np.uint64(i))
            # van der Corput: the reversed word of phi_2(i) is i itself.
            out[r, 2 * g] = _scrambled_unit(np.uint64(i), seeds, low >> np.uint64(43))
            if 2 * g + 1 < d:
                y = sobol2_word(i, directions)
                out[r, 2 * g + 1] = _scrambled_unit(y, seeds >> np.uint64(32),
                                                    low & _LOW21)


class OwenSampler(Sampler):
    """``owen``: padded, Owen-scrambled (0, 2)-sequence points.

    Parameters
    ----------
    spp : int
        Samples per pixel.
    seed : None, int, SeedSequence or Generator
        Keys the permutations and the scrambling.
    m : int, optional
        Points per replication (default ``spp``); it must divide ``spp``. A power of two
        makes every group a scrambled (0, log2 m, 2)-net.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import samplers
    >>> s = samplers.get("owen", spp=16, seed=0)
    >>> x = s.samples(np.zeros(16, np.int64), np.arange(16), 2)
    >>> # a (0, 4, 2)-net: one point in each of the 4 x 4 squares
    >>> np.bincount((4 * (x[:, 0] * 4).astype(int) + (x[:, 1] * 4).astype(int))).tolist()
    [1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
    """

    name = "owen"
    max_dims = 2**31 - 1

    def __init__(self, *, spp: int, seed=None, m: int | None = None) -> None:
        super().__init__(spp=spp, seed=seed, m=m)

    def _fill(self, pixel, index, out):
        run_chunks(_owen_rows, out.shape[0], chunk_rows(out.shape[1]), self.key,
                   self.m, _SOBOL2_REVERSED, pixel, index, out)
