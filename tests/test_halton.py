"""Halton and Hammersley points: references, net and stratification properties, contract."""

import numba
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import qmc

from lowdisc import (
    MAX_DIMENSION,
    SCRAMBLES,
    Halton,
    faure_permutation,
    halton,
    hammersley,
    primes,
    radical_inverse,
)
from lowdisc.testing import assert_in_unit_cube, assert_net, assert_stratified

SCRAMBLE_SEEDS = [(None, None), ("faure", None), ("random", 7)]


def test_first_halton_points():
    x = halton(9, 2)
    np.testing.assert_array_equal(
        x[:, 0], [0, 1 / 2, 1 / 4, 3 / 4, 1 / 8, 5 / 8, 3 / 8, 7 / 8, 1 / 16]
    )
    np.testing.assert_allclose(
        x[:, 1], [0, 1 / 3, 2 / 3, 1 / 9, 4 / 9, 7 / 9, 2 / 9, 5 / 9, 8 / 9], rtol=0, atol=1e-16
    )


def test_matches_scipy_unscrambled():
    # scipy's unscrambled Halton is the plain radical inverse (its own rounding differs
    # from ours by at most an ulp or two).
    ref = qmc.Halton(12, scramble=False).random(4096)
    np.testing.assert_allclose(halton(4096, 12), ref, rtol=0, atol=4e-16)


def test_columns_are_radical_inverses_in_prime_bases():
    idx = np.arange(1000, 1300)
    x = halton(300, 30, start=1000)
    for j, b in enumerate(primes(30)):
        np.testing.assert_array_equal(x[:, j], radical_inverse(idx, int(b)))


@pytest.mark.parametrize("scramble", [None, "faure"])
def test_long_runs_equal_pointwise_radical_inverses(scramble):
    # 20,000 rows from an odd start cross the block tables (8192 entries in base 2, b**2
    # for bases 47..89, b beyond) and the 64-row tiles at every offset; each column must
    # equal the point-by-point radical inverse bit for bit. A second, shorter run in 300
    # dimensions is generated in two groups of tile columns.
    for n, d, start in ((20000, 40, 12345), (700, 300, 98765)):
        x = halton(n, d, start=start, scramble=scramble)
        idx = np.arange(start, start + n)
        for j, b in enumerate(primes(d).tolist()):
            perm = faure_permutation(b) if scramble else None
            np.testing.assert_array_equal(x[:, j], radical_inverse(idx, b, perm),
                                          err_msg=f"{b=}")


@pytest.mark.parametrize("scramble, seed", SCRAMBLE_SEEDS)
@pytest.mark.parametrize("m", [1, 4, 9, 12])
def test_hammersley_base2_is_a_0_m_2_net(scramble, seed, m):
    assert_net(hammersley(2**m, 2, scramble=scramble, seed=seed), t=0, m=m, base=2)


@pytest.mark.parametrize("scramble, seed", SCRAMBLE_SEEDS)
@pytest.mark.parametrize("a, b", [(1, 1), (3, 2), (5, 3), (2, 5)])
def test_halton_prefix_is_stratified_in_bases_2_and_3(scramble, seed, a, b):
    # One point in each (1/2^a) x (1/3^b) box: the prefix is stratified on that grid.
    assert_stratified(halton(2**a * 3**b, 2, scramble=scramble, seed=seed), [2**a, 3**b])


@pytest.mark.parametrize("scramble, seed", SCRAMBLE_SEEDS)
def test_start_offsets_equal_slices(scramble, seed):
    full = halton(5000, 7, scramble=scramble, seed=seed)
    for a in (0, 1, 2047, 2048, 2049, 4999):
        part = halton(5000 - a, 7, start=a, scramble=scramble, seed=seed)
        assert np.array_equal(part, full[a:])


@pytest.mark.parametrize("scramble, seed", SCRAMBLE_SEEDS)
def test_column_prefixes_equal_full_columns(scramble, seed):
    full = halton(3000, 50, scramble=scramble, seed=seed)
    for d in (1, 2, 13, 49):
        assert np.array_equal(halton(3000, d, scramble=scramble, seed=seed), full[:, :d])
    ham = hammersley(1024, 20, scramble=scramble, seed=seed)
    assert np.array_equal(hammersley(1024, 3, scramble=scramble, seed=seed), ham[:, :3])


@pytest.mark.parametrize("scramble, seed", SCRAMBLE_SEEDS)
def test_thread_count_does_not_change_values(scramble, seed):
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = halton(20000, 9, scramble=scramble, seed=seed)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = halton(20000, 9, scramble=scramble, seed=seed)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(one, two)


def test_random_scramble_depends_on_seed_only():
    a = halton(100, 5, scramble="random", seed=1)
    assert np.array_equal(a, halton(100, 5, scramble="random", seed=np.random.SeedSequence(1)))
    assert not np.array_equal(a, halton(100, 5, scramble="random", seed=2))
    # A random scramble is still a digit permutation: every 1-D projection of 3^4 points
    # in base 3 is a stratified sample.
    assert_stratified(halton(81, 2, scramble="random", seed=3), 81, axes=[1])


@given(
    start=st.integers(0, 2**63 - 64),
    d=st.integers(1, 40),
    scramble=st.sampled_from(SCRAMBLES),
)
def test_values_stay_in_unit_interval_even_at_huge_indices(start, d, scramble):
    assert_in_unit_cube(halton(64, d, start=start, scramble=scramble, seed=5), shape=(64, d))


def test_last_representable_indices():
    x = halton(4, 3, start=2**63 - 4)
    assert np.all(x < 1.0)
    idx = np.array([2**63 - 4 + k for k in range(4)], dtype=np.int64)
    np.testing.assert_array_equal(x[:, 0], radical_inverse(idx, 2))


def test_high_dimensions_use_every_base():
    d = MAX_DIMENSION
    x = halton(3, d, scramble="faure")
    # Point 1 has the single digit 1: Faure's sigma_b(1) / b in every base.

    expected = [faure_permutation(int(b))[1] / b for b in primes(d)[[0, 1, 999, 4999, d - 1]]]
    np.testing.assert_allclose(x[1, [0, 1, 999, 4999, d - 1]], expected, rtol=1e-15)


def test_hammersley_first_coordinate_and_rest():
    x = hammersley(10, 4)
    np.testing.assert_array_equal(x[:, 0], np.arange(10) / 10)
    np.testing.assert_array_equal(x[:, 1:], halton(10, 3))
    assert hammersley(7, 1).tolist() == [[i / 7] for i in range(7)]
    # Longer sets cross tiles (and, for d = 300, two groups of tile columns); the
    # shortest have no block table at all (every base above n) or only some.
    for n, d in ((3001, 2), (3001, 9), (701, 300), (1, 3), (2, 5)):
        x = hammersley(n, d, scramble="faure")
        np.testing.assert_array_equal(x[:, 0], np.arange(n) / n)
        np.testing.assert_array_equal(x[:, 1:], halton(n, d - 1, scramble="faure"))


def test_out_argument_is_filled_and_checked():
    out = np.empty((100, 3))
    assert halton(100, 3, out=out) is out
    assert np.array_equal(out, halton(100, 3))
    with pytest.raises(ValueError, match="shape"):
        halton(100, 3, out=np.empty((100, 4)))
    with pytest.raises(ValueError, match="float64"):
        hammersley(100, 3, out=np.empty((100, 3), np.float32))
    with pytest.raises(TypeError, match="out"):
        halton(10, 3, out=[[0.0] * 3] * 10)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda: halton(-1, 2), ValueError, "n must be at least 0"),
        (lambda: halton(2.5, 2), TypeError, "n must be an integer"),
        (lambda: halton(10, 0), ValueError, "d must be at least 1"),
        (lambda: halton(10, 2.0), TypeError, "d must be an integer"),
        (lambda: halton(10, MAX_DIMENSION + 1), ValueError, f"at most {MAX_DIMENSION}"),
        (lambda: halton(10, 2, start=2**63 - 5), ValueError, "start + n"),
        (lambda: halton(10, 2, start=-1), ValueError, "start"),
        (lambda: halton(10, 2, scramble="sobol"), ValueError, "'sobol' is not a valid scramble"),
        (lambda: halton(10, 2, scramble="random", seed=-3), ValueError, "seed"),
        (lambda: halton(10, 2, scramble="random", seed=1.5), TypeError, "seed"),
        (lambda: halton(10, 2, scramble="random", seed=True), TypeError, "seed"),
        (lambda: halton(10, 2, seed="x"), TypeError, "seed"),
        (lambda: hammersley(10, 0), ValueError, "d"),
        (lambda: halton(10**12, 1000), MemoryError, "GiB"),
    ],
)
def test_bad_input(call, exc, words):
    with pytest.raises(exc) as info:
        call()
    assert words in str(info.value)


class TestHaltonEngine:
    """The scipy engine contract, in the spirit of scipy's own QMCEngine tests."""

    @pytest.fixture(params=SCRAMBLE_SEEDS, ids=["plain", "faure", "random"])
    def engine(self, request):
        scramble, seed = request.param
        return Halton(5, scramble=scramble, seed=seed)

    def test_is_a_scipy_engine(self, engine):
        assert isinstance(engine, qmc.QMCEngine)
        x = qmc.scale(engine.random(8), [0] * 5, [2] * 5)
        assert x.shape == (8, 5) and np.all((0 <= x) & (x < 2))

    def test_zero_points(self, engine):
        assert engine.random(0).shape == (0, 5)
        assert engine.points(3, 3).shape == (0, 5)

    def test_continuing_equals_slicing(self, engine):
        full = engine.points(0, 100)
        parts = np.vstack([engine.random(k) for k in (1, 30, 0, 69)])
        assert np.array_equal(parts, full)
        assert np.array_equal(engine.points(40, 100), full[40:])

    def test_reset_and_fast_forward(self, engine):
        first = engine.random(10)
        engine.reset()
        assert np.array_equal(engine.random(10), first)
        engine.reset().fast_forward(4)
        assert np.array_equal(engine.random(6), first[4:])

    def test_bad_ranges(self, engine):
        with pytest.raises(ValueError, match="n_max"):
            engine.points(5, 3)
        with pytest.raises(ValueError, match="n_min"):
            engine.points(-1, 3)

    @pytest.mark.parametrize(
        "seed", [0, 12, np.int64(5), np.random.SeedSequence(3), np.random.default_rng(4)]
    )
    def test_accepts_every_seed_type(self, seed):
        x = Halton(3, scramble="random", seed=seed).random(16)
        assert x.shape == (16, 3)

    def test_bad_dimension(self):
        with pytest.raises(ValueError, match="d must be at least 1"):
            Halton(0)
