"""The Halton sequence as a ``scipy.stats.qmc.QMCEngine``.

Kept apart from :mod:`lowdisc.halton` so that :func:`lowdisc.halton` and
:func:`lowdisc.hammersley` do not import ``scipy.stats`` (about half a second): only
building or importing the engine does.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import qmc

from ._validate import as_int, check_output_size
from .halton import _MAX_INDEX, _check_common, _rows

__all__ = ["Halton"]


class Halton(qmc.QMCEngine):
    """The Halton sequence as a random-access engine (a ``scipy.stats.qmc.QMCEngine``).

    Parameters
    ----------
    d : int
        Dimension, ``1 <= d <= MAX_DIMENSION``.
    scramble : {None, "faure", "random", "owen"}
        Digit scrambling (see :func:`halton`). A random scrambling is drawn once, when
        the engine is made, and kept by ``reset``.
    seed : None, int, SeedSequence or Generator
        Keys ``scramble="random"`` and ``"owen"``.

    Notes
    -----
    ``points(n_min, n_max)`` returns the points with indices ``n_min..n_max-1`` directly;
    ``random(n)`` continues from where the previous call stopped, as in scipy, and
    ``fast_forward(n)`` skips without generating.

    Examples
    --------
    >>> from lowdisc import Halton
    >>> eng = Halton(2)
    >>> eng.points(1, 3)
    array([[0.5       , 0.33333333],
           [0.25      , 0.66666667]])
    >>> eng.random(2)
    array([[0.        , 0.        ],
           [0.5       , 0.33333333]])
    """

    def __init__(self, d: int, *, scramble: str | None = None, seed=None) -> None:
        _, d, _, scramble, key = _check_common(0, d, scramble, seed)
        super().__init__(d=d)
        self.scramble = scramble
        self._key = key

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
