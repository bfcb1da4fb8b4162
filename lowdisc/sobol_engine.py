"""The Sobol' sequence as a ``scipy.stats.qmc.QMCEngine``.

Kept apart from :mod:`lowdisc.sobol` so that :func:`lowdisc.sobol` does not import
``scipy.stats`` (about half a second): only building or importing the engine does.
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.stats import qmc

from ._validate import as_int, check_output_size
from .halton_engine import _engine_scramble, _engine_seed, _seed_repr
from .sobol import MAX_DIMENSION, SCRAMBLES, _rows

__all__ = ["Sobol"]

#: What ``scramble=`` of the engine accepts: scipy's booleans, then lowdisc's names.
_ENGINE_SCRAMBLES = (True, False, *SCRAMBLES)
_RANDOMIZED = ("shift", "lms", "owen")
# A float64 holds 53 binary digits: coarser precisions are cut down after generation.
_FLOAT_DIGITS = 53
# scipy's words, so that filters written for scipy's warning catch this one too.
_NOT_POWER_OF_2 = "The balance properties of Sobol' points require n to be a power of 2."


def _sobol_scramble(scramble) -> str | None:
    """lowdisc's name for ``scramble``: ``True`` is ``"lms"`` (scipy's LMS + digital
    shift), ``False`` is ``None``."""
    return _engine_scramble(scramble, _ENGINE_SCRAMBLES, "lms")


class Sobol(qmc.QMCEngine):
    """The Sobol' sequence as a random-access engine (a ``scipy.stats.qmc.QMCEngine``).

    A drop-in for ``scipy.stats.qmc.Sobol``: scrambled by default (LMS and a digital
    shift), seeded by ``rng=`` (or ``seed=``), with ``random_base2``, ``bits``,
    ``reset`` and ``fast_forward`` as in scipy, and ``points(n_min, n_max)`` for any range
    of indices without generating what comes before.

    Parameters
    ----------
    d : int
        Dimension, ``1 <= d <= 21201`` (``Sobol.MAXDIM``).
    scramble : bool or {None, "shift", "lms", "owen"}
        Randomization, drawn once when the engine is made and kept by ``reset``.
        ``True`` (the default, as in scipy) is ``"lms"``: Matoušek's random linear matrix
        scramble followed by a random digital shift, the randomization scipy's
        ``scramble=True`` uses [1]_ (the values differ from scipy's: the matrices and the
        shift are hashed from the seed, not drawn from its generator). ``False`` is
        ``None``, the plain sequence. The names are those of :func:`lowdisc.sobol`:
        ``"shift"`` a digital shift alone, ``"owen"`` nested uniform scrambling.
    bits : int, optional
        Binary digits of every coordinate, ``1 <= bits <= 64``, and so at most
        ``2**bits`` points (``maxn``). ``None`` is 64: the whole sequence, every value
        with the 53 digits a float64 holds (scipy's default is 30). With fewer than 53
        digits the values are the points' first ``bits`` digits, as scipy's are.
    rng, seed : None, int, SeedSequence, Generator or RandomState
        Keys the randomization (give at most one of the two: ``rng`` is scipy's current
        name, ``seed`` lowdisc's). The same int (or SeedSequence) gives the same points; a
        Generator or RandomState is drawn from once, as scipy does, and ``None`` takes
        fresh entropy. ``repr`` shows an int seed that rebuilds the engine.

    Notes
    -----
    Point i here is point i of :func:`lowdisc.sobol` (the natural order of the index);
    scipy draws the same points in Gray-code order, so that ``random_base2(m)`` gives the
    same set of :math:`2^m` points as scipy's, in another order. ``random(n)`` continues
    from where the previous call stopped, as in scipy, and warns (``UserWarning``) when
    its first draw is not a power of 2 points, which loses the balance of the net [2]_;
    ``random_base2(m)`` raises instead when the points drawn in all would not be a power
    of 2. ``fast_forward(n)`` skips without generating.

    References
    ----------
    .. [1] J. Matoušek, "On the L2-discrepancy for anchored boxes", J. Complexity 14
       (1998), 527-556.
    .. [2] A. B. Owen, "On dropping the first Sobol' point", in *Monte Carlo and
       Quasi-Monte Carlo Methods*, Springer, 2022; arXiv:2008.08051.

    Examples
    --------
    >>> from lowdisc import Sobol
    >>> eng = Sobol(2, scramble=False)
    >>> eng.random_base2(2)
    array([[0.  , 0.  ],
           [0.5 , 0.5 ],
           [0.25, 0.75],
           [0.75, 0.25]])
    >>> eng.points(5, 7)
    array([[0.625, 0.125],
           [0.375, 0.375]])
    >>> Sobol(3, seed=1234)
    Sobol(d=3, scramble='lms', seed=1234)
    """

    #: The most dimensions Joe and Kuo's direction numbers give (scipy's name).
    MAXDIM = MAX_DIMENSION

    def __init__(self, d: int, *, scramble: bool | str | None = True, bits: int | None = None,
                 rng=None, seed=None) -> None:
        d = as_int(d, "d", minimum=1, maximum=MAX_DIMENSION)
        scramble = _sobol_scramble(scramble)
        bits_given = bits
        bits = 64 if bits is None else as_int(bits, "bits", minimum=1, maximum=64)
        key, shown = _engine_seed(rng, seed, scramble in _RANDOMIZED)
        # The base class's generator is seeded from the key too: scipy.integrate.qmc_quad
        # spawns its replications' seeds from it, so they follow from the engine's seed.
        super().__init__(d=d, rng=int(key))
        self.scramble = scramble
        self.bits = bits
        self.maxn = 2**bits
        self._key = key
        self._seed = shown
        # what scipy.integrate.qmc_quad builds its further, independently scrambled
        # replications from (with seed=); it scrambles them, as for scipy's engine
        self._init_quad = {"d": d, "scramble": scramble if scramble in _RANDOMIZED else True,
                           "bits": bits_given}

    def __repr__(self) -> str:
        bits = "" if self.bits == 64 else f", bits={self.bits}"
        seed = "" if self._seed is None else f", seed={_seed_repr(self._seed)}"
        return f"{type(self).__name__}(d={self.d}, scramble={self.scramble!r}{bits}{seed})"

    def points(self, n_min: int, n_max: int) -> np.ndarray:
        """Points with indices ``n_min <= i < n_max``, shape ``(n_max - n_min, d)``."""
        n_min = as_int(n_min, "n_min", minimum=0)
        n_max = as_int(n_max, "n_max", minimum=n_min, maximum=self.maxn)
        n = n_max - n_min
        check_output_size(n, self.d, what="point set", hint="ask for fewer points or "
                          "generate them in chunks (Sobol.points over index ranges)")
        out = np.empty((n, self.d))
        if n:
            _rows(n_min, n, self.d, self.scramble, self._key, out)
            if self.bits < _FLOAT_DIGITS:
                # keep the first `bits` digits: scaling by a power of 2 and flooring are
                # exact on these dyadic values
                scale = float(2**self.bits)
                out *= scale
                np.floor(out, out=out)
                out /= scale
        return out

    def _random(self, n: int = 1, *, workers: int = 1) -> np.ndarray:
        n = as_int(n, "n", minimum=0)
        total = self.num_generated + n
        if total > self.maxn:
            more = "" if self.bits == 64 else "; give a larger bits"
            raise ValueError(
                f"at most 2**{self.bits} = {self.maxn} distinct points can be generated; "
                f"{self.num_generated} were generated before, and n={n} would make "
                f"{total}{more}")
        if self.num_generated == 0 and n & (n - 1):
            # stacklevel 3: the caller of random(), which called this
            warnings.warn(_NOT_POWER_OF_2, UserWarning, stacklevel=3)
        return self.points(self.num_generated, total)

    def random_base2(self, m: int) -> np.ndarray:
        """The next :math:`2^m` points, keeping the balance properties of the sequence.

        Parameters
        ----------
        m : int
            ``n = 2**m`` points, ``m >= 0``.

        Returns
        -------
        numpy.ndarray
            ``(2**m, d)`` points.

        Raises
        ------
        ValueError
            When the points drawn so far and these would not be a power of 2 in all
            (``random`` draws them anyway, with a warning on a first draw).
        """
        m = as_int(m, "m", minimum=0, maximum=self.bits)
        n = 2**m
        total = self.num_generated + n
        if total & (total - 1):
            raise ValueError(
                f"the balance properties of Sobol' points require n to be a power of 2: "
                f"{self.num_generated} points were generated before, and 2**{m} more make "
                f"{total}; Sobol.random(n) draws them anyway")
        return self.random(n)

    def fast_forward(self, n: int) -> Sobol:
        """Skip ``n`` points without generating them."""
        self.num_generated += as_int(n, "n", minimum=0)
        return self
