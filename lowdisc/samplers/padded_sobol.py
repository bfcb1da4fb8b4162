"""``sobol-padded``: pbrt-v4's padded Sobol' sampler.

Each pair of dimensions ``(2g, 2g + 1)`` of replication ``k`` (of ``m`` samples, default
``spp``) of a pixel holds the first ``m`` points of the (0, 2)-sequence in base 2 — the
van der Corput sequence and the second Sobol' dimension [2]_ — at an index permuted by a
keyed permutation of ``(pixel, k, g)`` (which decorrelates the pairs, as Latin supercube
padding does), then randomized digit by digit, keyed by ``(pixel, k, g)`` too. This is
the ``PaddedSobolSampler`` of pbrt-v4 [1]_ (there the pixel's samples are one replication)
and, for ``randomize="owen"``, exactly the ``owen`` sampler: the same kernel, the same
values for the same seed.

Randomizations (``randomize=``), each a permutation of the binary digits that maps every
elementary interval onto another one, so that for ``m = 2^k`` every pair of every
replication stays a (0, k, 2)-net:

``"none"``
    The digits as they are: every pixel's pairs are the same net, in another order.
``"permute-digits"``
    A random digital shift (each coordinate XORed with a random word of 53 digits;
    pbrt-v4's ``BinaryPermuteScrambler``). Every sample is uniform.
``"fast-owen"``
    The hash-based nested scramble of Laine and Karras [3]_ with Vegdahl's constants on
    the first 32 digits (pbrt-v4's ``FastOwenScrambler``); the digits past the 32nd are
    zero, as pbrt's 32-bit values.
``"owen"`` (default)
    The same scramble of the first 32 digits, the digits below filled by a hash of the
    permuted index (a function of the whole digit prefix, so still a nested scramble), as
    :mod:`lowdisc.owen` and Burley's padded Owen-scrambled Sobol' [4]_. A sample's first
    32 digits are those of ``"fast-owen"``.

References
----------
.. [1] M. Pharr, W. Jakob and G. Humphreys, *Physically Based Rendering: From Theory to
   Implementation*, 4th ed., MIT Press, 2023, Section 8.7 (Sobol' samplers);
   https://pbr-book.org/4ed/Sampling_and_Reconstruction/Sobol_Samplers.
.. [2] I. M. Sobol', "On the distribution of points in a cube and the approximate
   evaluation of integrals", USSR Comput. Math. Math. Phys. 7(4) (1967), 86-112.
.. [3] S. Laine and T. Karras, "Stratified sampling for stochastic transparency",
   Computer Graphics Forum 30(4) (2011), 1197-1204.
.. [4] B. Burley, "Practical hash-based Owen scrambling", Journal of Computer Graphics
   Techniques 9(4), 2020.
"""

from __future__ import annotations

import numpy as np

from .._hash import hash2, hash3, mix64, permute
from .._jit import jit
from .._threads import run_chunks
from .._validate import as_choice
from ..owen import lk_scramble, reverse32
from ._base import Sampler, chunk_rows
from .owen import _SEEDS, _SOBOL2_REVERSED, _owen_rows, sobol2_word

__all__ = ["PaddedSobolSampler", "RANDOMIZATIONS"]

#: The valid values of ``randomize`` (pbrt-v4's, spelt as its scene files do with hyphens).
RANDOMIZATIONS = ("none", "permute-digits", "fast-owen", "owen")
_TWO_M32 = 2.0**-32
_TWO_M53 = 2.0**-53
_ALL = np.uint64(0xFFFFFFFFFFFFFFFF)
# The second coordinate's shift: another stream of the pair key than the first's.
_SHIFT_Y = np.uint64(0x8BB84B93962EACC9)


def _sobol2_directions() -> np.ndarray:
    # The second Sobol' dimension's 32-bit direction numbers, v_0 = 1/2 and
    # v_k = v_{k-1} xor v_{k-1} / 2 (the Pascal matrix mod 2), in digit order: the
    # unreversed counterpart of the owen sampler's table, for the modes that shift digits.
    v = [1 << 31]
    for _ in range(1, 32):
        v.append(v[-1] ^ (v[-1] >> 1))
    return np.array(v, np.uint64)


_SOBOL2 = _sobol2_directions()
_SOBOL2.setflags(write=False)


@jit
def _linear_rows(lo, hi, key, m, mask, directions, pixel, index, out):
    """``none`` (``mask`` 0) and ``permute-digits`` (``mask`` all ones): the pair's point
    at the permuted index, its 53-digit word XORed with ``shift & mask``."""
    d = out.shape[1]
    for r in range(lo, hi):
        rep = index[r] // m
        j = index[r] - rep * m
        row_key = hash3(key, pixel[r], rep)
        for g in range((d + 1) // 2):
            gk = hash2(row_key, g)
            i = permute(j, m, gk)
            shift = mix64(gk ^ _SEEDS) & mask
            # van der Corput: the digits of phi_2(i) are the bits of i reversed
            x = reverse32(np.uint64(i)) << np.uint64(21)
            out[r, 2 * g] = np.float64(x ^ (shift >> np.uint64(11))) * _TWO_M53
            if 2 * g + 1 < d:
                y = sobol2_word(i, directions)
                shift = mix64(gk ^ _SHIFT_Y) & mask
                out[r, 2 * g + 1] = (np.float64((y << np.uint64(21)) ^ (shift >> np.uint64(11)))
                                     * _TWO_M53)


@jit
def _fast_owen_rows(lo, hi, key, m, directions, pixel, index, out):
    """``fast-owen``: as the owen sampler's kernel (the same keys, so the same first 32
    digits) without the hash of the digits below."""
    d = out.shape[1]
    for r in range(lo, hi):
        rep = index[r] // m
        j = index[r] - rep * m
        row_key = hash3(key, pixel[r], rep)
        for g in range((d + 1) // 2):
            gk = hash2(row_key, g)
            i = permute(j, m, gk)
            seeds = mix64(gk ^ _SEEDS)
            # the reversed word of phi_2(i) is i itself; directions are stored reversed
            out[r, 2 * g] = np.float64(reverse32(lk_scramble(np.uint64(i), seeds))) * _TWO_M32
            if 2 * g + 1 < d:
                y = sobol2_word(i, directions)
                out[r, 2 * g + 1] = (np.float64(reverse32(lk_scramble(y, seeds >> np.uint64(32))))
                                     * _TWO_M32)


class PaddedSobolSampler(Sampler):
    """``sobol-padded``: pbrt-v4's padded Sobol' sampler, the (0, 2)-sequence per pair.

    Parameters
    ----------
    spp : int
        Samples per pixel.
    seed : None, int, SeedSequence or Generator
        Keys the index permutations and the randomization.
    m : int, optional
        Points per replication (default ``spp``); it must divide ``spp``. A power of two
        makes every pair of every replication a (0, log2 m, 2)-net.
    randomize : {"owen", "fast-owen", "permute-digits", "none"}
        The digit randomization (see the module docstring); ``"owen"`` is the ``owen``
        sampler.

    Notes
    -----
    Sample ``j`` of replication ``k`` of pixel ``p``, pair ``g``, is point
    :math:`\\pi_{p,k,g}(j)` of the (0, 2)-sequence, randomized: the permutation
    :math:`\\pi` (Kensler's keyed permutation of :math:`\\{0, \\ldots, m - 1\\}`) changes
    which sample gets which point and so decorrelates the pairs, while each pair's point
    set is the randomized net itself. With any randomization but ``"none"`` every sample
    is uniform and the replications are independent.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import samplers, t_value
    >>> s = samplers.get("sobol-padded", spp=16, seed=0, randomize="permute-digits")
    >>> x = s.samples(np.zeros(16, np.int64), np.arange(16), 4)
    >>> t_value(x[:, :2], 2, 4), t_value(x[:, 2:], 2, 4)
    (0, 0)
    """

    name = "sobol-padded"
    max_dims = 2**31 - 1

    def __init__(self, *, spp: int, seed=None, m: int | None = None,
                 randomize: str = "owen") -> None:
        super().__init__(spp=spp, seed=seed, m=m)
        self.randomize = as_choice(randomize, "randomize", RANDOMIZATIONS)

    def __repr__(self) -> str:
        return super().__repr__()[:-1] + f", randomize={self.randomize!r})"

    def _fill(self, pixel, index, out):
        rows = chunk_rows(out.shape[1])
        if self.randomize == "owen":  # the owen sampler's kernel: the same values
            run_chunks(_owen_rows, out.shape[0], rows, self.key, self.m, _SOBOL2_REVERSED,
                       pixel, index, out)
        elif self.randomize == "fast-owen":
            run_chunks(_fast_owen_rows, out.shape[0], rows, self.key, self.m,
                       _SOBOL2_REVERSED, pixel, index, out)
        else:
            mask = _ALL if self.randomize == "permute-digits" else np.uint64(0)
            run_chunks(_linear_rows, out.shape[0], rows, self.key, self.m, mask, _SOBOL2,
                       pixel, index, out)
