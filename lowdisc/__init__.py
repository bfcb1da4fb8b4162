"""lowdisc: quasi-Monte Carlo point sets, randomizations, error estimates and discrepancy.

Points are float64 arrays of shape ``(n, d)`` in [0, 1); replications lead, ``(r, n, d)``.
Randomness is given as ``seed`` (None, int, SeedSequence or Generator) and every random
number is a hash of the seed and indices, so results do not depend on batch size, call
order or thread count.

Every public name loads its module on first use (SPEC 1 lazy loading), so ``import
lowdisc`` costs what NumPy's import costs, and a program pays for Numba and SciPy only
when it calls what needs them.
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING

__version__ = "0.1.0"

#: Where each public name lives (submodules of lowdisc).
_HOME = {
    "MAX_DIMENSION": "primes", "primes": "primes",
    "faure_permutation": "radical_inverse", "radical_inverse": "radical_inverse",
    "SCRAMBLES": "halton", "halton": "halton", "hammersley": "halton",
    "Halton": "halton_engine",
    "sobol": "sobol", "Sobol": "sobol_engine",
    "fibonacci_lattice": "lattices", "good_lattice_vector": "lattices",
    "korobov_vector": "lattices", "lattice_criterion": "lattices", "rank1_lattice": "lattices",
    "latin_hypercube": "monte_carlo", "random_points": "monte_carlo",
    "cranley_patterson": "randomize", "digital_shift": "randomize",
    "latin_supercube": "randomize", "latin_supercube_replications": "randomize",
    "padded_replications": "randomize", "random_digital_shifts": "randomize",
    "random_shifts": "randomize",
    "owen_scramble": "owen",
    "rqmc_estimate": "rqmc",
    "integrate": "integrate",
    "t_value": "nets",
}
#: Subpackages and modules reached as attributes (``lowdisc.discrepancy.star``).
_SUBMODULES = ("discrepancy", "samplers", "files", "testing")

__all__ = [
    "MAX_DIMENSION",
    "SCRAMBLES",
    "Halton",
    "Sobol",
    "faure_permutation",
    "fibonacci_lattice",
    "good_lattice_vector",
    "halton",
    "hammersley",
    "korobov_vector",
    "lattice_criterion",
    "latin_hypercube",
    "primes",
    "radical_inverse",
    "random_points",
    "rank1_lattice",
    "sobol",
    "samplers",
    "cranley_patterson",
    "random_shifts",
    "padded_replications",
    "latin_supercube",
    "latin_supercube_replications",
    "digital_shift",
    "random_digital_shifts",
    "owen_scramble",
    "rqmc_estimate",
    "integrate",
    "discrepancy",
    "t_value",
]


def __getattr__(name: str):
    if name in _SUBMODULES:
        return importlib.import_module(f"{__name__}.{name}")
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value  # found directly from now on
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBMODULES})


class _Package(types.ModuleType):
    """lowdisc's module type. Importing a submodule binds it to its package under its own
    name, and five public functions share their module's name (``lowdisc.halton`` is the
    function, ``lowdisc/halton.py`` its module): the function keeps the name."""

    def __setattr__(self, name, value):
        if not (name in _HOME and isinstance(value, types.ModuleType)):
            super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Package

if TYPE_CHECKING:  # what static tools (type checkers, the API docs) see
    from . import discrepancy, samplers
    from .halton import SCRAMBLES, halton, hammersley
    from .halton_engine import Halton
    from .integrate import integrate
    from .lattices import (
        fibonacci_lattice,
        good_lattice_vector,
        korobov_vector,
        lattice_criterion,
        rank1_lattice,
    )
    from .monte_carlo import latin_hypercube, random_points
    from .nets import t_value
    from .owen import owen_scramble
    from .primes import MAX_DIMENSION, primes
    from .radical_inverse import faure_permutation, radical_inverse
    from .randomize import (
        cranley_patterson,
        digital_shift,
        latin_supercube,
        latin_supercube_replications,
        padded_replications,
        random_digital_shifts,
        random_shifts,
    )
    from .rqmc import rqmc_estimate
    from .sobol import sobol
    from .sobol_engine import Sobol
