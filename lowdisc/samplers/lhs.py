"""``lhs``: a Latin hypercube over each pixel's samples.

The ``m`` samples of replication ``k`` of a pixel (``m = spp`` by default) are a Latin
hypercube: in dimension ``dim`` sample ``j`` falls in stratum ``pi(j)`` of ``m`` equal
strata, ``pi`` a keyed permutation of ``hash(pixel, k, dim)`` (Kensler's, evaluated at a
single point with no memory), jittered uniformly inside it. This is the paper's Latin
hypercube variant of the Monte Carlo path tracer (Section 6.1).
"""

from __future__ import annotations

import numpy as np

from .._hash import hash2, hash3, permute, to_unit
from .._jit import jit
from .._threads import run_chunks
from ._base import Sampler, chunk_rows

__all__ = ["LatinHypercubeSampler"]

_ONE_MINUS_EPS = 1.0 - 2.0**-53
_JITTER = np.uint64(0x5851F42D4C957F2D)  # separates the jitter's hash from the strata's


@jit
def _lhs_rows(lo, hi, key, m, pixel, index, out):
    d = out.shape[1]
    for r in range(lo, hi):
        rep = index[r] // m
        j = index[r] - rep * m
        row_key = hash3(key, pixel[r], rep)
        for dim in range(d):
            pk = hash2(row_key, dim)
            stratum = permute(j, m, pk)
            jitter = to_unit(hash2(pk ^ _JITTER, j))
            v = (stratum + jitter) / m
            out[r, dim] = _ONE_MINUS_EPS if _ONE_MINUS_EPS < v else v  # min, no overload


class LatinHypercubeSampler(Sampler):
    """Latin hypercube samples per pixel (and per replication).

    Parameters
    ----------
    spp : int
        Samples per pixel.
    seed : None, int, SeedSequence or Generator
        Keys the permutations and the jitter.
    m : int, optional
        Samples per Latin hypercube (default ``spp``); ``spp // m`` independent
        hypercubes form the replications.

    Notes
    -----
    Every sample is uniform on the unit cube, so the estimator is unbiased; each 1-D
    projection of a replication is stratified into ``m`` intervals, which removes the
    additive part of the integrand's variance [1]_.

    References
    ----------
    .. [1] M. Stein, "Large sample properties of simulations using Latin hypercube
       sampling", Technometrics 29 (1987), 143-151.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import samplers
    >>> s = samplers.get("lhs", spp=8, seed=0)
    >>> x = s.samples(np.zeros(8, np.int64), np.arange(8), 2)
    >>> np.sort((x * 8).astype(int), axis=0).T.tolist()  # one sample per stratum
    [[0, 1, 2, 3, 4, 5, 6, 7], [0, 1, 2, 3, 4, 5, 6, 7]]
    """

    name = "lhs"
    max_dims = 2**31 - 1

    def __init__(self, *, spp: int, seed=None, m: int | None = None) -> None:
        super().__init__(spp=spp, seed=seed, m=m)

    def _fill(self, pixel, index, out):
        run_chunks(_lhs_rows, out.shape[0], chunk_rows(out.shape[1]), self.key, self.m,
                   pixel, index, out)
