"""The Halton engine as a drop-in for ``scipy.stats.qmc.Halton``: scrambled by default,
seeded by ``rng=`` or ``seed=``, independent replications from different seeds, and a
``lowdisc.halton`` call that never imports scipy.stats. (The QMCEngine contract itself is
tested in test_halton.py.)"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest

import lowdisc
from lowdisc import Halton, halton, rqmc_estimate


def test_default_is_scrambled_and_seeds_differ():
    a, b = Halton(3, seed=1).random(64), Halton(3, seed=2).random(64)
    assert Halton(3).scramble == "random"
    assert not np.array_equal(a, halton(64, 3))
    assert not np.array_equal(a, b)
    # The default is lowdisc's "random" scramble, keyed by the seed alone.
    np.testing.assert_array_equal(a, halton(64, 3, scramble="random", seed=1))
    np.testing.assert_array_equal(a, Halton(3, seed=1).random(64))


def test_unseeded_engines_are_independent():
    assert not np.array_equal(Halton(2).random(16), Halton(2).random(16))


@pytest.mark.parametrize("true, false", [(True, False), (np.bool_(True), np.bool_(False))])
def test_scramble_true_is_random_and_false_is_plain(true, false):
    np.testing.assert_array_equal(Halton(4, scramble=true, seed=5).points(0, 50),
                                  halton(50, 4, scramble="random", seed=5))
    plain = Halton(4, scramble=false)
    assert plain.scramble is None
    np.testing.assert_array_equal(plain.points(0, 50), halton(50, 4))


@pytest.mark.parametrize("scramble", lowdisc.SCRAMBLES)
def test_lowdisc_scramble_names_keep_working(scramble):
    eng = Halton(3, scramble=scramble, seed=9)
    assert eng.scramble == scramble
    np.testing.assert_array_equal(eng.points(10, 40),
                                  halton(30, 3, start=10, scramble=scramble, seed=9))


@pytest.mark.parametrize(
    "make",
    [lambda: {"rng": 11}, lambda: {"rng": np.random.default_rng(11)},
     lambda: {"seed": np.random.RandomState(11)}, lambda: {"rng": np.random.RandomState(11)},
     lambda: {"seed": np.random.default_rng(11)}, lambda: {"seed": np.random.SeedSequence(11)}],
    ids=["rng-int", "rng-Generator", "seed-RandomState", "rng-RandomState", "seed-Generator",
         "seed-SeedSequence"])
def test_rng_and_seed_of_every_kind_are_reproducible(make):
    # Fresh but equal seeds give equal points: the key comes from the seed, not from
    # global state or the time.
    x = Halton(4, **make()).random(32)
    np.testing.assert_array_equal(x, Halton(4, **make()).random(32))
    assert not np.array_equal(x, Halton(4, seed=12).random(32))


def test_a_generator_is_drawn_from_once_per_engine():
    # As in scipy: engines made from one generator are different randomizations.
    rng = np.random.default_rng(3)
    assert not np.array_equal(Halton(2, rng=rng).random(8), Halton(2, rng=rng).random(8))


def test_rng_and_seed_are_the_same_key():
    np.testing.assert_array_equal(Halton(3, rng=7).random(20), Halton(3, seed=7).random(20))


def test_rng_and_seed_together_is_a_type_error():
    with pytest.raises(TypeError, match="rng= or as seed=, not both"):
        Halton(2, rng=1, seed=1)


@pytest.mark.parametrize("bad, exc", [(1.5, TypeError), ("x", TypeError), (-1, ValueError)])
def test_bad_rng_names_the_argument(bad, exc):
    with pytest.raises(exc, match="rng"):
        Halton(2, rng=bad)


def test_repr():
    assert repr(Halton(2, seed=1234)) == "Halton(d=2, scramble='random', seed=1234)"
    assert repr(Halton(5, scramble=False)) == "Halton(d=5, scramble=None)"
    assert repr(Halton(3, scramble="faure", seed=4)) == "Halton(d=3, scramble='faure')"
    assert repr(Halton(3, scramble="owen", rng=4)) == "Halton(d=3, scramble='owen', seed=4)"
    # Seeds that are not ints show the int they were drawn down to, which rebuilds the
    # same engine.
    for seed in (None, np.random.default_rng(1), np.random.RandomState(2)):
        eng = Halton(3, seed=seed)
        again = eval(repr(eng), {"Halton": Halton})
        np.testing.assert_array_equal(again.random(16), eng.random(16))


_SCRAMBLE_NAMES = "None, 'faure', 'random', 'owen'"


@pytest.mark.parametrize("bad", [np.array(["faure"]), np.array(["faure", "owen"]), ["faure"],
                                 1, 0.0, b"faure"])
def test_a_scramble_that_is_not_a_name_is_a_clear_type_error(bad):
    for call in (lambda: Halton(2, scramble=bad), lambda: halton(4, 2, scramble=bad)):
        with pytest.raises(TypeError) as info:
            call()
        message = str(info.value)
        assert message.startswith("scramble must be one of {")
        assert _SCRAMBLE_NAMES in message and repr(bad) in message


def test_an_unknown_scramble_name_lists_the_valid_ones():
    with pytest.raises(ValueError, match="'sobol' is not a valid scramble. It must be one of "
                                         r"\{True, False, None, 'faure', 'random', 'owen'\}"):
        Halton(2, scramble="sobol")


def test_eight_seeded_replications_estimate_a_known_integral():
    # Code moved over from scipy: one engine per seed. prod_j 2 x_j over 8 dimensions has
    # integral exactly 1.
    reps = [lowdisc.Halton(8, seed=s).random(1024) for s in range(8)]
    assert all(not np.array_equal(reps[i], reps[j]) for i in range(8) for j in range(i))
    values = np.array([np.prod(2 * x, axis=1) for x in reps])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # in particular, no warning of identical replications
        est = rqmc_estimate(values)
    # The seeds are fixed, so this is one deterministic draw: the 99 % Student-t interval
    # from 8 replication means covers 1 (here it does at 95 % too; 99 % leaves room for a
    # change of hash to move it). The estimate's standard error is some 0.008, well below
    # plain Monte Carlo's sqrt(((4/3)**8 - 1) / 8192) = 0.033 with as many points, and
    # not zero (zero would mean the replications were not randomized).
    lo, hi = est.ci(0.99)
    assert lo <= 1.0 <= hi
    assert 0 < est.stderr < 0.02


def test_halton_function_does_not_import_scipy_stats():
    # scipy.stats costs about half a second to import; only the engine needs it.
    code = ("import sys, lowdisc\nlowdisc.halton(8, 2)\nlowdisc.hammersley(8, 2)\n"
            "print('scipy.stats' in sys.modules)\nlowdisc.Halton\n"
            "print('scipy.stats' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.split() == ["False", "True"]


def test_engine_is_still_found_in_lowdisc_halton():
    from lowdisc.halton import Halton as moved

    assert moved is Halton
    assert Halton.__module__ == "lowdisc.halton_engine"


def test_as_the_engine_of_scipys_multivariate_normal():
    """Unscrambled, the first point is the origin, which the inverse normal maps to about
    -6.47 (scipy clips it); scrambled by default, each seed is a replication of its own."""
    from scipy.stats import qmc

    draws = [qmc.MultivariateNormalQMC(np.zeros(2), engine=lowdisc.Halton(2, seed=s))
             .random(512) for s in range(4)]
    plain = qmc.MultivariateNormalQMC(np.zeros(2), engine=lowdisc.Halton(2, scramble=False))
    assert np.all(plain.random(1) < -6)
    # |z| > 5 has probability 6e-7 per coordinate: with fixed seeds, never here
    assert all(np.all(np.abs(x[0]) < 5) for x in draws)
    assert all(not np.array_equal(draws[0], x) for x in draws[1:])
    # a scrambled Halton set's mean error is far below a random one's (1/sqrt(512) = 0.044)
    assert np.all(np.abs(np.mean([x.mean(axis=0) for x in draws], axis=0)) < 0.044)
