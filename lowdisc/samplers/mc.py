"""``mc``: counter-based pseudo-random samples (the Monte Carlo baseline).

Coordinate ``dim`` of sample ``index`` of pixel ``pixel`` is the top 53 bits of
``hash(hash(key, pixel, index), dim)`` — every sample is an independent uniform draw, so
each sample is its own replication (``replications == spp``).
"""

from __future__ import annotations

from .._hash import hash2, hash3, to_unit
from .._jit import jit
from .._threads import run_chunks
from ._base import Sampler, chunk_rows

__all__ = ["MonteCarloSampler"]


@jit
def _mc_rows(lo, hi, key, pixel, index, out):
    d = out.shape[1]
    for r in range(lo, hi):
        h = hash3(key, pixel[r], index[r])
        for j in range(d):
            out[r, j] = to_unit(hash2(h, j))


class MonteCarloSampler(Sampler):
    """Independent uniform samples: the original bidirectional path tracer's sampling.

    Parameters
    ----------
    spp : int
        Samples per pixel.
    seed : None, int, SeedSequence or Generator
        Keys the hash.

    Examples
    --------
    >>> import numpy as np
    >>> from lowdisc import samplers
    >>> s = samplers.get("mc", spp=4, seed=1)
    >>> s.replications, s.replication_of(np.arange(4)).tolist()
    (4, [0, 1, 2, 3])
    >>> x = s.samples(np.zeros(4, np.int64), np.arange(4), 3)
    >>> x.shape, bool(np.all((0 <= x) & (x < 1)))
    ((4, 3), True)
    """

    name = "mc"
    max_dims = 2**31 - 1

    def __init__(self, *, spp: int, seed=None) -> None:
        super().__init__(spp=spp, seed=seed, m=1)

    def _fill(self, pixel, index, out):
        run_chunks(_mc_rows, out.shape[0], chunk_rows(out.shape[1]), self.key, pixel, index, out)
