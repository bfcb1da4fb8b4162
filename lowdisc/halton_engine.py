"""The Halton sequence as a ``scipy.stats.qmc.QMCEngine``.

Kept apart from :mod:`lowdisc.halton` so that :func:`lowdisc.halton` and
:func:`lowdisc.hammersley` do not import ``scipy.stats`` (about half a second): only
building or importing the engine does.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import qmc

from ._seed import as_key
from ._validate import as_choice, as_int, check_output_size
from .halton import _MAX_INDEX, SCRAMBLES, _rows
from .primes import MAX_DIMENSION

__all__ = ["Halton"]

#: What ``scramble=`` of the engine accepts: scipy's booleans, then lowdisc's names.
_ENGINE_SCRAMBLES = (True, False, *SCRAMBLES)
_SEED_TYPES = ("None, a non-negative int, a numpy.random.SeedSequence, a "
               "numpy.random.Generator or a numpy.random.RandomState")


def _engine_scramble(scramble, choices=_ENGINE_SCRAMBLES, true: str = "random") -> str | None:
    """lowdisc's name for an engine's ``scramble`` (one of ``choices``, scipy's spellings
    first): ``True`` is ``true`` (here ``"random"``), ``False`` is ``None``."""
    if isinstance(scramble, (bool, np.bool_)):
        return true if scramble else None
    if scramble is not None and not isinstance(scramble, str):
        shown = ", ".join(repr(c) for c in choices)
        raise TypeError(
            f"scramble must be one of {{{shown}}}; got {scramble!r} of type "
            f"{type(scramble).__name__}"
        )
    scramble = as_choice(scramble, "scramble", choices)
    return None if scramble is None else str(scramble)


def _engine_seed(rng, seed, randomized: bool):
    """``(key, shown)``: the kernel key and the seed ``repr`` shows (an int that rebuilds
    the same engine, where there is one)."""
    if rng is not None and seed is not None:
        raise TypeError("give the seed as rng= or as seed=, not both; got "
                        f"rng={rng!r} and seed={seed!r}")
    name, value = ("rng", rng) if rng is not None else ("seed", seed)
    if value is None and not randomized:
        return np.uint64(0), None  # nothing random: draw no entropy
    # One draw from a generator, as scipy does; the same draw as lowdisc.halton(seed=gen),
    # so an engine and the function given equal generators agree.
    if isinstance(value, np.random.Generator):
        value = int(value.integers(0, 2**63, dtype=np.int64))
    elif isinstance(value, np.random.RandomState):
        value = int(value.randint(0, 2**63, dtype=np.int64))
    elif value is None:
        value = int(np.random.SeedSequence().entropy)  # fresh, and shown so it can be reused
    try:
        key = as_key(value, name)
    except TypeError:
        raise TypeError(f"{name} must be {_SEED_TYPES}; got {value!r} of type "
                        f"{type(value).__name__}") from None
    return key, (value if randomized else None)


def _seed_repr(seed) -> str:
    if isinstance(seed, np.random.SeedSequence):
        spawn = f", spawn_key={seed.spawn_key}" if seed.spawn_key else ""
        return f"SeedSequence(entropy={seed.entropy}{spawn})"
    return repr(seed)


class Halton(qmc.QMCEngine):
    """The Halton sequence as a random-access engine (a ``scipy.stats.qmc.QMCEngine``).

    A drop-in for ``scipy.stats.qmc.Halton``: scrambled by default, seeded by ``rng=``
    (or ``seed=``), so engines built with different seeds are independent
    randomizations, as replications for :func:`lowdisc.rqmc_estimate` must be.

    Parameters
    ----------
    d : int
        Dimension, ``1 <= d <= MAX_DIMENSION``.
    scramble : bool or {None, "faure", "random", "owen"}
        Digit scrambling, drawn once when the engine is made and kept by ``reset``.
        ``True`` (the default, as in scipy) is ``"random"``: an independent random
        permutation of the digits for every dimension and digit position, zero digits
        included, which is the randomization scipy's scrambled Halton uses [1]_ (the
        values differ from scipy's: the permutations are hashed from the seed, not drawn
        from its generator). ``False`` is ``None``, the plain sequence. The names are
        those of :func:`lowdisc.halton`: ``"faure"`` is deterministic, ``"owen"`` nested
        uniform scrambling.
    rng, seed : None, int, SeedSequence, Generator or RandomState
        Keys ``scramble="random"`` and ``"owen"`` (give at most one of the two: ``rng``
        is scipy's current name, ``seed`` lowdisc's). The same int (or SeedSequence)
        gives the same points; a Generator or RandomState is drawn from once, as scipy
        does, and ``None`` takes fresh entropy. ``repr`` shows an int seed that rebuilds
        the engine.

    Notes
    -----
    ``points(n_min, n_max)`` returns the points with indices ``n_min..n_max-1`` directly;
    ``random(n)`` continues from where the previous call stopped, as in scipy, and
    ``fast_forward(n)`` skips without generating.

    References
    ----------
    .. [1] A. B. Owen, "A randomized Halton algorithm in R", arXiv:1706.02808 (2017).

    Examples
    --------
    >>> from lowdisc import Halton
    >>> eng = Halton(2, scramble=False)
    >>> eng.points(1, 3)
    array([[0.5       , 0.33333333],
           [0.25      , 0.66666667]])
    >>> eng.random(2)
    array([[0.        , 0.        ],
           [0.5       , 0.33333333]])
    >>> Halton(2, seed=1234)
    Halton(d=2, scramble='random', seed=1234)
    """

    def __init__(self, d: int, *, scramble: bool | str | None = True, rng=None,
                 seed=None) -> None:
        d = as_int(d, "d", minimum=1, maximum=MAX_DIMENSION)
        scramble = _engine_scramble(scramble)
        key, shown = _engine_seed(rng, seed, scramble in ("random", "owen"))
        super().__init__(d=d)
        self.scramble = scramble
        self._key = key
        self._seed = shown

    def __repr__(self) -> str:
        seed = "" if self._seed is None else f", seed={_seed_repr(self._seed)}"
        return f"{type(self).__name__}(d={self.d}, scramble={self.scramble!r}{seed})"

    def points(self, n_min: int, n_max: int) -> np.ndarray:
        """Points with indices ``n_min <= i < n_max``, shape ``(n_max - n_min, d)``."""
        n_min = as_int(n_min, "n_min", minimum=0)
        n_max = as_int(n_max, "n_max", minimum=n_min, maximum=_MAX_INDEX)
        n = n_max - n_min
        check_output_size(n, self.d, what="point set")
        out = np.empty((n, self.d))
        if n:
            _rows(n_min, n, self.d, self.scramble, self._key, out, 0, 0)
        return out

    def _random(self, n: int = 1, *, workers: int = 1) -> np.ndarray:
        n = as_int(n, "n", minimum=0)
        return self.points(self.num_generated, self.num_generated + n)

    def fast_forward(self, n: int) -> Halton:
        """Skip ``n`` points without generating them."""
        self.num_generated += as_int(n, "n", minimum=0)
        return self
