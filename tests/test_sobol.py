"""Sobol' points and the Sobol engine: scipy as the oracle, net properties of every
randomization, random access by index, seeds, and the engine as a drop-in for
``scipy.stats.qmc.Sobol``."""

from __future__ import annotations

import subprocess
import sys
import warnings
from itertools import pairwise

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats
from scipy.stats import qmc

import lowdisc
from lowdisc import Sobol, owen_scramble, sobol, t_value
from lowdisc.sobol import MAX_DIMENSION, direction_numbers

SCRAMBLES = (None, "shift", "lms", "owen")
RANDOMIZED = ("shift", "lms", "owen")


def _gray(m: int) -> np.ndarray:
    """scipy's row r is point r ^ (r >> 1) of the natural order."""
    r = np.arange(2**m)
    return r ^ (r >> 1)


def _words(x: np.ndarray) -> np.ndarray:
    """The 53-digit integers of points in [0, 1) (exact: every value is k / 2**53)."""
    return (x * 2.0**53).astype(np.uint64)


def _as_set(x: np.ndarray) -> np.ndarray:
    return x[np.lexsort(x.T[::-1])]


# --- the plain sequence against scipy ------------------------------------------------------


@pytest.mark.parametrize("d, m", [(1, 12), (2, 14), (10, 10), (300, 8), (1111, 5)])
def test_unscrambled_equals_scipy_point_for_point_in_gray_code_order(d, m):
    # bits=32: scipy's values are then exact (32 digits), as ours are below index 2**32
    ref = qmc.Sobol(d, scramble=False, bits=32).random_base2(m)
    x = sobol(2**m, d)
    np.testing.assert_array_equal(x[_gray(m)], ref)
    np.testing.assert_array_equal(_as_set(x), _as_set(ref))


def test_all_21201_dimensions_equal_scipy_as_a_set():
    ref = qmc.Sobol(MAX_DIMENSION, scramble=False, bits=32).random_base2(4)
    x = sobol(16, MAX_DIMENSION)
    np.testing.assert_array_equal(_as_set(x), _as_set(ref))
    np.testing.assert_array_equal(x[_gray(4)], ref)


def _bratley_fox(poly: int, m_init: list[int], bits: int = 64) -> list[int]:
    """Direction numbers of one dimension in plain Python integers, straight from the
    recurrence m_k = 2 a_1 m_{k-1} ^ 4 a_2 m_{k-2} ^ ... ^ 2^s m_{k-s} ^ m_{k-s}, as words
    with binary digit 1/2 in bit ``bits - 1``."""
    s = poly.bit_length() - 1
    m = list(m_init[:s])
    for k in range(s, bits):
        val = m[k - s] ^ (m[k - s] << s)
        for q in range(1, s):
            if (poly >> (s - q)) & 1:
                val ^= m[k - q] << q
        m.append(val)
    return [mk << (bits - 1 - k) for k, mk in enumerate(m)]


def test_direction_numbers_follow_the_recurrence_in_all_64_digits():
    # The points above use direction numbers 0..13 only; all 64, whose digits past 32
    # only indices past 2**32 reach, are checked against an independent plain-Python
    # recurrence on Joe and Kuo's table for a spread of dimensions (all 21201 in pure
    # Python would take minutes), and against scipy's own 64-bit initialisation for
    # every dimension where this scipy has it (a private function).
    from lowdisc.sobol import _joe_kuo

    v, _ = direction_numbers(MAX_DIMENSION)
    poly, vinit = _joe_kuo()
    assert [int(x) for x in v[:, 0]] == [1 << (63 - k) for k in range(64)]  # van der Corput
    for j in [*range(1, 60), *range(60, MAX_DIMENSION, 997), MAX_DIMENSION - 1]:
        want = _bratley_fox(int(poly[j]), [int(x) for x in vinit[j]])
        assert [int(x) for x in v[:, j]] == want, j
    import scipy.stats._sobol as scipy_sobol

    if hasattr(scipy_sobol, "_initialize_v"):
        ref = np.zeros((MAX_DIMENSION, 64), np.uint64)
        scipy_sobol._initialize_v(ref, dim=MAX_DIMENSION, bits=64)
        np.testing.assert_array_equal(v, ref.T)


def test_first_points_and_the_last_index():
    np.testing.assert_array_equal(sobol(4, 2), [[0, 0], [0.5, 0.5], [0.25, 0.75],
                                                [0.75, 0.25]])
    last = sobol(1, 8, start=2**64 - 1)
    assert last.shape == (1, 8) and np.all((last >= 0) & (last < 1))


@given(st.integers(0, 2**64 - 2**20), st.integers(1, 300), st.integers(1, 12))
@settings(max_examples=40, deadline=None)
def test_points_are_linear_in_the_index_bits(i, n, d):
    # x(i) is the XOR of the direction numbers of i's bits: x(a | b) = x(a) ^ x(b) for
    # a and b with no bit in common. This checks every direction number up to 2**63 and
    # the tables the kernels build, at any start.
    high = (i >> 20) << 20
    low = np.arange(n, dtype=np.uint64) + np.uint64(i & (2**20 - 1))
    low %= np.uint64(2**20)
    x = np.vstack([sobol(1, d, start=high + int(t)) for t in low])
    expect = _words(sobol(1, d, start=high))[0] ^ np.vstack(
        [_words(sobol(1, d, start=int(t)))[0] for t in low])
    np.testing.assert_array_equal(_words(x), expect)


# --- random access, chunks and threads ----------------------------------------------------


@pytest.mark.parametrize("scramble", SCRAMBLES)
@given(a=st.integers(0, 5000), n=st.integers(0, 3000), d=st.integers(1, 40))
@settings(max_examples=20, deadline=None)
def test_start_offsets_equal_slices(scramble, a, n, d):
    full = sobol(a + n, d, scramble=scramble, seed=3)
    np.testing.assert_array_equal(sobol(n, d, start=a, scramble=scramble, seed=3), full[a:])


@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_far_starts_equal_slices(scramble):
    a = 2**63 + 2**40 - 1000  # blocks and chunks that do not line up with the call
    full = sobol(5000, 3, start=a, scramble=scramble, seed=4)
    for b in (1, 999, 1000, 1001, 4096):
        np.testing.assert_array_equal(
            sobol(5000 - b, 3, start=a + b, scramble=scramble, seed=4), full[b:])


@pytest.mark.parametrize("scramble", SCRAMBLES)
@pytest.mark.parametrize("d", [2, 700])
def test_same_bits_for_any_thread_count_and_any_pieces(scramble, d):
    # 2**18 coordinates per chunk: these runs are several chunks long, each chunk some
    # table blocks, and the pieces below start in the middle of both.
    n = 400_000 if d == 2 else 1600
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = sobol(n, d, scramble=scramble, seed=11)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
        two = sobol(n, d, scramble=scramble, seed=11)
    finally:
        numba.set_num_threads(old)
    np.testing.assert_array_equal(one, two)
    cuts = [0, 1, 517, n // 3, n // 3 + 1, n - 7, n]
    pieces = [sobol(b - a, d, start=a, scramble=scramble, seed=11)
              for a, b in pairwise(cuts)]
    np.testing.assert_array_equal(np.vstack(pieces), one)


@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_out_is_filled_and_returned(scramble):
    out = np.full((100, 5), -1.0)
    assert sobol(100, 5, scramble=scramble, seed=2, out=out) is out
    np.testing.assert_array_equal(out, sobol(100, 5, scramble=scramble, seed=2))
    assert sobol(0, 5, scramble=scramble, seed=2).shape == (0, 5)


@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_values_are_float64_in_the_half_open_cube(scramble):
    x = sobol(4096, 64, scramble=scramble, seed=8)
    assert x.dtype == np.float64
    assert x.min() >= 0.0 and x.max() < 1.0


# --- nets and their t-values ---------------------------------------------------------------


@pytest.mark.parametrize("scramble", SCRAMBLES)
@pytest.mark.parametrize("m", [1, 5, 10, 14])
def test_first_two_dimensions_are_a_0_m_2_net(scramble, m):
    for seed in (1, 2):
        assert t_value(sobol(2**m, 2, scramble=scramble, seed=seed), 2, m) == 0
        # and so is every aligned block further on
        block = sobol(2**m, 2, start=5 * 2**m, scramble=scramble, seed=seed)
        assert t_value(block, 2, m) == 0


@pytest.mark.parametrize("scramble", ["shift", "lms"])
def test_shift_and_lms_keep_the_t_value_of_2d_projections(scramble):
    m = 9
    plain = sobol(2**m, 40)
    pairs = [(0, 1), (1, 2), (2, 5), (3, 7), (10, 20), (11, 39), (25, 31)]
    expected = [t_value(plain[:, list(p)], 2, m) for p in pairs]
    assert max(expected) > 0  # some pairs are not (0, m, 2)-nets: the check has teeth
    for seed in (1, 2, 3):
        x = sobol(2**m, 40, scramble=scramble, seed=seed)
        assert [t_value(x[:, list(p)], 2, m) for p in pairs] == expected


@pytest.mark.parametrize("seed", [0, 5, 2**40])
def test_owen_equals_owen_scramble_of_the_plain_points(seed):
    plain = sobol(3000, 9, start=12345)
    np.testing.assert_array_equal(sobol(3000, 9, start=12345, scramble="owen", seed=seed),
                                  owen_scramble(plain, seed=seed))


def test_owen_scrambled_points_are_uniform():
    # One fixed point set, 2000 independent scramblings (seeds 0..1999): each coordinate of
    # a given point is then an independent draw of its scrambled value, which nested
    # uniform scrambling makes U[0, 1). Kolmogorov-Smirnov over 8 (point, dimension)
    # pairs; the p-values of a correct scramble are uniform, and with fixed seeds the test
    # is one deterministic draw: a Bonferroni level of 1e-3 / 8 would fail a correct
    # implementation for about 1 seed choice in 1000, and a bias in the leading digits
    # (a scramble that missed digit 1 or 2 would put every value of point 0 in one half
    # or quarter) gives p far below it.
    reps = np.stack([sobol(8, 4, scramble="owen", seed=s) for s in range(2000)])
    for point, dim in [(0, 0), (0, 3), (1, 1), (2, 2), (3, 0), (5, 1), (6, 3), (7, 2)]:
        p = stats.kstest(reps[:, point, dim], "uniform").pvalue
        assert p > 1e-3 / 8, (point, dim, p)
    # the points stay a net in every replication: exactly one per half in dimension 0
    assert np.all((reps[:, :2, 0] < 0.5).sum(axis=1) == 1)


@pytest.mark.parametrize("scramble", RANDOMIZED)
def test_seeds_are_independent_randomizations(scramble):
    # 1000 consecutive seeds: a point's value under seed s tells nothing of its value
    # under seed s + 1, nor one dimension's of another's (each dimension has its own
    # matrix, shift or permutations). For independent uniforms the sample correlation of
    # 1000 pairs is about N(0, 1/1000); 5 / sqrt(1000) = 0.16 is 5 sigma.
    r = 1000
    reps = np.stack([sobol(4, 3, scramble=scramble, seed=s) for s in range(r)])
    limit = 5 / np.sqrt(r)
    for point in range(4):
        for dim in range(3):
            x = reps[:, point, dim]
            assert abs(np.corrcoef(x[:-1], x[1:])[0, 1]) < limit, (point, dim)
        assert abs(np.corrcoef(reps[:, point, 0], reps[:, point, 1])[0, 1]) < limit
        assert abs(np.corrcoef(reps[:, point, 1], reps[:, point, 2])[0, 1]) < limit
    a, b = sobol(256, 6, scramble=scramble, seed=1), sobol(256, 6, scramble=scramble, seed=2)
    assert all(not np.array_equal(a[:, j], b[:, j]) for j in range(6))


@pytest.mark.parametrize("scramble", RANDOMIZED)
def test_seeds_of_every_kind_reproduce_and_none_is_fresh(scramble):
    for make in (lambda: 9, lambda: np.random.SeedSequence(9), lambda: np.random.default_rng(9)):
        np.testing.assert_array_equal(sobol(64, 3, scramble=scramble, seed=make()),
                                      sobol(64, 3, scramble=scramble, seed=make()))
    assert not np.array_equal(sobol(64, 3, scramble=scramble), sobol(64, 3, scramble=scramble))


def test_replications_estimate_a_known_integral():
    # prod_j 2 x_j over 8 dimensions has integral 1; 8 LMS-scrambled replications of 1024
    # points. Fixed seeds make this one deterministic draw; the 99 % interval covers 1,
    # and the standard error is far below Monte Carlo's sqrt(((4/3)**8 - 1) / 8192) = 0.033
    # (and not zero: the replications are randomized).
    values = np.array([np.prod(2 * sobol(1024, 8, scramble="lms", seed=s), axis=1)
                       for s in range(8)])
    est = lowdisc.rqmc_estimate(values)
    lo, hi = est.ci(0.99)
    assert lo <= 1.0 <= hi
    assert 0 < est.stderr < 0.01


def test_plain_points_ignore_a_valid_seed():
    np.testing.assert_array_equal(sobol(50, 3, seed=4), sobol(50, 3))


# --- bad input -----------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, exc, words", [
    (dict(n=4, d=0), ValueError, "d must be at least 1"),
    (dict(n=4, d=21202), ValueError, "d must be at most 21201"),
    (dict(n=4, d=2.0), TypeError, "d must be an integer"),
    (dict(n=-1, d=2), ValueError, "n must be at least 0"),
    (dict(n=4.0, d=2), TypeError, "n must be an integer"),
    (dict(n=4, d=2, start=-1), ValueError, "start must be at least 0"),
    (dict(n=2, d=2, start=2**64 - 1), ValueError, "start \\+ n must be at most 2\\*\\*64"),
    (dict(n=4, d=2, scramble="sobol"), ValueError,
     "'sobol' is not a valid scramble. It must be one of \\{None, 'shift', 'lms', 'owen'\\}"),
    (dict(n=4, d=2, scramble=True), TypeError, "scramble must be one of"),
    (dict(n=4, d=2, scramble=["lms"]), TypeError, "scramble must be one of"),
    (dict(n=4, d=2, scramble="lms", seed=-1), ValueError, "seed must be a non-negative"),
    (dict(n=4, d=2, scramble="owen", seed=1.5), TypeError, "seed must be None"),
    (dict(n=4, d=2, seed="x"), TypeError, "seed must be None"),
    (dict(n=4, d=2, out=np.empty((4, 3))), ValueError, "out must be a float64 array of shape"),
    (dict(n=4, d=2, out=np.empty((4, 2), np.float32)), ValueError, "out must be a float64"),
    (dict(n=4, d=2, out=np.empty((2, 4)).T), ValueError, "out must be C-contiguous"),
    (dict(n=4, d=2, out=[[0.0] * 2] * 4), TypeError, "out must be a numpy.ndarray"),
])
def test_bad_input_names_the_argument(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        sobol(**kwargs)


# --- the engine ----------------------------------------------------------------------------


@given(a=st.integers(0, 3000), b=st.integers(0, 3000))
@settings(max_examples=25, deadline=None)
def test_engine_points_are_slices_of_the_prefix(a, b):
    a, b = min(a, b), max(a, b)
    for scramble in SCRAMBLES:
        eng = Sobol(5, scramble=scramble, seed=7)
        np.testing.assert_array_equal(eng.points(a, b), eng.points(0, b)[a:])


@pytest.mark.parametrize("true, false", [(True, False), (np.bool_(True), np.bool_(False))])
def test_scipy_spellings(true, false):
    # scramble=True is scipy's LMS + digital shift; False the plain sequence
    eng = Sobol(4, scramble=true, seed=5)
    assert eng.scramble == "lms" and Sobol(4).scramble == "lms"
    np.testing.assert_array_equal(eng.random_base2(6), sobol(64, 4, scramble="lms", seed=5))
    plain = Sobol(4, scramble=false)
    assert plain.scramble is None
    np.testing.assert_array_equal(plain.random_base2(6), sobol(64, 4))
    # the same set of points as scipy's unscrambled engine
    ref = qmc.Sobol(4, scramble=False, bits=32).random_base2(6)
    np.testing.assert_array_equal(_as_set(Sobol(4, scramble=False).reset().random(64)),
                                  _as_set(ref))


@pytest.mark.parametrize("scramble", SCRAMBLES)
def test_lowdisc_names_keep_working(scramble):
    eng = Sobol(3, scramble=scramble, seed=9)
    assert eng.scramble == scramble
    np.testing.assert_array_equal(eng.points(10, 40),
                                  sobol(30, 3, start=10, scramble=scramble, seed=9))


@pytest.mark.parametrize(
    "make",
    [lambda: {"rng": 11}, lambda: {"rng": np.random.default_rng(11)},
     lambda: {"seed": np.random.RandomState(11)}, lambda: {"seed": np.random.SeedSequence(11)}],
    ids=["rng-int", "rng-Generator", "seed-RandomState", "seed-SeedSequence"])
def test_rng_and_seed_of_every_kind_are_reproducible(make):
    x = Sobol(4, **make()).random(32)
    np.testing.assert_array_equal(x, Sobol(4, **make()).random(32))
    assert not np.array_equal(x, Sobol(4, seed=12).random(32))


def test_unseeded_engines_and_one_generator_give_independent_engines():
    assert not np.array_equal(Sobol(2).random(16), Sobol(2).random(16))
    rng = np.random.default_rng(3)
    assert not np.array_equal(Sobol(2, rng=rng).random(16), Sobol(2, rng=rng).random(16))


def test_repr_rebuilds_the_engine():
    assert repr(Sobol(2, seed=1234)) == "Sobol(d=2, scramble='lms', seed=1234)"
    assert repr(Sobol(5, scramble=False)) == "Sobol(d=5, scramble=None)"
    assert repr(Sobol(3, scramble="owen", bits=30, rng=4)) == \
        "Sobol(d=3, scramble='owen', bits=30, seed=4)"
    namespace = {"Sobol": Sobol, "SeedSequence": np.random.SeedSequence}
    for kwargs in ({"seed": None}, {"seed": np.random.default_rng(1)},
                   {"rng": np.random.RandomState(2)}, {"seed": np.random.SeedSequence(5)},
                   {"scramble": "shift", "bits": 20, "seed": 3}, {"scramble": False}):
        eng = Sobol(3, **kwargs)
        again = eval(repr(eng), namespace)
        np.testing.assert_array_equal(again.random(16), eng.random(16))


def test_random_continues_reset_restarts_and_fast_forward_skips():
    eng = Sobol(3, seed=2)
    first = eng.random(8)
    second = eng.random(8)
    np.testing.assert_array_equal(np.vstack([first, second]), eng.points(0, 16))
    np.testing.assert_array_equal(eng.reset().random(8), first)
    np.testing.assert_array_equal(eng.reset().fast_forward(8).random(8), second)
    assert eng.num_generated == 16


def test_random_base2_keeps_the_total_a_power_of_2():
    eng = Sobol(2, seed=3)
    np.testing.assert_array_equal(eng.random_base2(3), eng.points(0, 8))
    np.testing.assert_array_equal(eng.random_base2(3), eng.points(8, 16))
    with pytest.raises(ValueError, match="16 points were generated before, and 2\\*\\*3"):
        eng.random_base2(3)
    with pytest.raises(ValueError, match="m must be at least 0"):
        eng.random_base2(-1)


def test_a_first_draw_of_other_than_a_power_of_2_warns_as_scipy():
    with pytest.warns(UserWarning, match="balance properties of Sobol' points require n to "
                                         "be a power of 2") as caught:
        Sobol(2, seed=1).random(3)
    assert caught[0].filename == __file__  # the warning points at the caller
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        eng = Sobol(2, seed=1)
        eng.random(4)
        eng.random(3)  # continuing: scipy does not warn either
        Sobol(2, seed=1).random(0)


def test_bits_limit_the_points_and_their_digits():
    eng = Sobol(3, scramble=False, bits=10)
    assert eng.bits == 10 and eng.maxn == 1024 and Sobol(3).bits == 64
    ref = qmc.Sobol(3, scramble=False, bits=10).random_base2(10)
    np.testing.assert_array_equal(_as_set(eng.random_base2(10)), _as_set(ref))
    with pytest.raises(ValueError, match="at most 2\\*\\*10 = 1024 distinct points"):
        eng.random(1)
    with pytest.raises(ValueError, match="n_max must be at most 1024"):
        eng.points(0, 1025)
    for scramble in RANDOMIZED:
        x = Sobol(3, scramble=scramble, bits=10, seed=4).random_base2(10)
        np.testing.assert_array_equal(x * 1024, np.floor(x * 1024))  # 10 digits
        assert t_value(x[:, :2], 2, 10) == 0
        # the first 10 digits of the full-precision points
        full = sobol(1024, 3, scramble=scramble, seed=4)
        np.testing.assert_array_equal(x, np.floor(full * 1024) / 1024)


@pytest.mark.parametrize("kwargs, exc, words", [
    (dict(d=0), ValueError, "d must be at least 1"),
    (dict(d=21202), ValueError, "d must be at most 21201"),
    (dict(d=2, scramble="random"), ValueError, "'random' is not a valid scramble"),
    (dict(d=2, scramble=1), TypeError, "scramble must be one of \\{True, False, None"),
    (dict(d=2, bits=0), ValueError, "bits must be at least 1"),
    (dict(d=2, bits=65), ValueError, "bits must be at most 64"),
    (dict(d=2, rng=1.5), TypeError, "rng must be"),
    (dict(d=2, seed=-3), ValueError, "seed must be a non-negative"),
    (dict(d=2, rng=1, seed=1), TypeError, "rng= or as seed=, not both"),
])
def test_engine_bad_input_names_the_argument(kwargs, exc, words):
    with pytest.raises(exc, match=words):
        Sobol(**kwargs)


def test_engine_bad_ranges():
    eng = Sobol(2, seed=1)
    with pytest.raises(ValueError, match="n_max must be at least 5"):
        eng.points(5, 4)
    with pytest.raises(ValueError, match="n must be at least 0"):
        eng.fast_forward(-1)
    with pytest.raises(TypeError, match="n must be an integer"):
        eng.random(2.0)


def test_scipys_qmc_quad_takes_the_engine():
    # qmc_quad rebuilds further replications from the engine; prod_j 2 x_j has integral 1
    from scipy.integrate import qmc_quad

    def f(x):
        return np.prod(2 * x, axis=0)

    res = qmc_quad(f, [0] * 4, [1] * 4, n_points=1024, qrng=Sobol(4, seed=3))
    again = qmc_quad(f, [0] * 4, [1] * 4, n_points=1024, qrng=Sobol(4, seed=3))
    assert res.integral == again.integral  # the replications follow from the seed
    # 8 scrambled replications of 1024 points: the error is some 1e-3 (scrambled nets
    # converge faster than Monte Carlo, whose standard error here would be 0.012); 0.01
    # leaves room for any seed
    assert abs(res.integral - 1) < 0.01 and 0 < res.standard_error < 0.01


def test_sobol_function_does_not_import_scipy_stats():
    code = ("import sys, lowdisc\nlowdisc.sobol(8, 2, scramble='lms', seed=1)\n"
            "print('scipy.stats' in sys.modules)\nlowdisc.Sobol\n"
            "print('scipy.stats' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.split() == ["False", "True"]


def test_engine_is_found_in_lowdisc_sobol_and_is_a_qmc_engine():
    from lowdisc.sobol import Sobol as moved

    assert moved is Sobol is lowdisc.Sobol
    assert Sobol.__module__ == "lowdisc.sobol_engine"
    assert isinstance(Sobol(2), qmc.QMCEngine) and Sobol.MAXDIM == MAX_DIMENSION
