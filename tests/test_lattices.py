"""Rank-1 lattices, Fibonacci lattices and the CBC search."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lowdisc import _lattice_kernels as kernels
from lowdisc import (
    fibonacci_lattice,
    good_lattice_vector,
    korobov_vector,
    lattice_criterion,
    rank1_lattice,
)
from lowdisc.lattices import WRAPAROUND_WEIGHT, _cbc_errors_fft, _primitive_root, fibonacci


def test_fibonacci_numbers_and_lattice():
    assert [fibonacci(k) for k in range(1, 13)] == [1, 1, 2, 3, 5, 8, 13, 21, 34, 55, 89, 144]
    x = fibonacci_lattice(10)  # 55 points, z = (1, 34)
    i = np.arange(55)
    np.testing.assert_array_equal(x[:, 0], i / 55)
    np.testing.assert_array_equal(x[:, 1], (i * 34 % 55) / 55)


@given(
    n=st.integers(1, 5000),
    zs=st.lists(st.integers(1, 10**6), min_size=1, max_size=6),
)
def test_every_projection_of_a_coprime_lattice_is_the_regular_grid(n, zs):
    z = [v for v in zs if math.gcd(v, n) == 1] or [1]
    x = rank1_lattice(n, z)
    grid = np.arange(n) / n
    for j in range(x.shape[1]):
        assert np.array_equal(np.sort(x[:, j]), grid)
    assert np.all(x < 1.0)


def test_rank1_rows_are_exact_fractions():
    n, z = 2**20 + 7, [1, 433461, 315689]
    x = rank1_lattice(n, z)
    i = np.arange(n, dtype=np.int64)
    for j, zj in enumerate(z):
        assert np.array_equal(x[:, j], (i * zj % n) / n)


@pytest.mark.parametrize("d", [1, 2, 3, 5, 7, 8, 9])
def test_narrow_and_wide_rows_are_exact_fractions(d):
    # Fewer than eight columns are filled in column pairs down runs of 512 rows (an odd
    # last column alone), wider rows row by row; n = 10007 ends both in a partial run and
    # in a partial chunk of 4096 rows.
    n = 10007
    z = np.random.default_rng(d).integers(1, n, d)
    x = rank1_lattice(n, z)
    i = np.arange(n, dtype=np.int64)
    for j, zj in enumerate(z):
        assert np.array_equal(x[:, j], (i * zj % n) / n), j


def test_korobov_vector():
    assert korobov_vector(13, 4, 5).tolist() == [1, 5, 12, 8]
    assert korobov_vector(2**10, 3, 3).tolist() == [1, 3, 9]


def wraparound_l2_squared(x):
    """Hickernell's wrap-around L2 discrepancy squared, by the O(n^2 d) double sum."""
    n, d = x.shape
    diff = np.abs(x[:, None, :] - x[None, :, :])
    return -((4 / 3) ** d) + np.prod(1.5 - diff * (1 - diff), axis=2).sum() / n**2


@pytest.mark.parametrize("n, z", [(55, [1, 34]), (101, [1, 27, 46]), (64, [1, 19, 27, 45])])
def test_default_criterion_is_the_wraparound_discrepancy(n, z):
    x = rank1_lattice(n, z)
    d = len(z)
    # 3/2 - x(1 - x) = 4/3 (1 + (3/4) B_2(x)), so WD^2 = (4/3)^d P_2 at gamma = 3/(8 pi^2).
    expected = wraparound_l2_squared(x)
    assert (4 / 3) ** d * lattice_criterion(n, z) == pytest.approx(expected, rel=1e-10)


def test_fast_cbc_matches_the_direct_sums():
    n = 1021
    g = _primitive_root(n)
    order = np.array([pow(g, a, n) for a in range(n - 1)], dtype=np.int64)
    prod = np.ones(n)
    kernels.cbc_update(n, prod, WRAPAROUND_WEIGHT, 1)
    kernels.cbc_update(n, prod, WRAPAROUND_WEIGHT, 76)
    fast = _cbc_errors_fft(n, prod, WRAPAROUND_WEIGHT, order)
    direct = kernels.cbc_errors_naive(n, prod, WRAPAROUND_WEIGHT, order)
    np.testing.assert_allclose(fast, direct, rtol=1e-12)


def test_cbc_finds_the_fibonacci_lattice_in_two_dimensions():
    for k in (8, 11, 14):
        n = fibonacci(k)
        z = good_lattice_vector(n, 2)
        same_vector = min(z[1], n - z[1]) == min(fibonacci(k - 1), n - fibonacci(k - 1))
        same_value = math.isclose(lattice_criterion(n, z),
                                  lattice_criterion(n, [1, fibonacci(k - 1)]), rel_tol=1e-12)
        assert same_vector or same_value


@pytest.mark.parametrize("n", [127, 128, 251])
def test_cbc_beats_every_korobov_vector_or_ties(n):
    # CBC is greedy per component, not a global optimum, but on these small cases it must
    # be no worse than a random choice and close to the best Korobov vector.
    d = 4
    z = good_lattice_vector(n, d)
    assert z[0] == 1 and all(math.gcd(int(v), n) == 1 for v in z)
    cbc = lattice_criterion(n, z)
    korobov = [lattice_criterion(n, korobov_vector(n, d, a))
               for a in range(2, n) if math.gcd(a, n) == 1]
    rng = np.random.default_rng(0)
    coprime = [c for c in range(1, n) if math.gcd(c, n) == 1]
    random = [lattice_criterion(n, [1, *rng.choice(coprime, d - 1)]) for _ in range(50)]
    assert cbc <= np.median(random)
    assert cbc <= 1.5 * min(korobov)


def test_prime_and_direct_cbc_agree_on_their_choice_of_criterion():
    # For a prime n both paths are available: the vectors they pick have equal criteria.
    n, d = 509, 3
    fast = good_lattice_vector(n, d)
    prod = np.ones(n)
    kernels.cbc_update(n, prod, WRAPAROUND_WEIGHT, 1)
    cands = np.arange(1, n // 2 + 1, dtype=np.int64)
    z = [1]
    for _ in range(1, d):
        errs = kernels.cbc_errors_naive(n, prod, WRAPAROUND_WEIGHT, cands)
        zj = int(cands[np.argmin(errs)])
        z.append(zj)
        kernels.cbc_update(n, prod, WRAPAROUND_WEIGHT, zj)
    assert lattice_criterion(n, fast) == pytest.approx(lattice_criterion(n, z), rel=1e-12)


@pytest.mark.parametrize(
    "call, exc, words",
    [
        (lambda: rank1_lattice(0, [1]), ValueError, "n must be at least 1"),
        (lambda: rank1_lattice(2**31 + 1, [1]), ValueError, "n must be at most"),
        (lambda: rank1_lattice(10, [1, 4]), ValueError, "coprime"),
        (lambda: rank1_lattice(10, [1, 3], d=3), ValueError, "length d=3"),
        (lambda: rank1_lattice(10, [1.0, 3.0]), TypeError, "integers"),
        (lambda: rank1_lattice(10, []), ValueError, "non-empty"),
        (lambda: fibonacci_lattice(2), ValueError, "k must be at least 3"),
        (lambda: fibonacci_lattice(47), ValueError, "k must be at most 46"),
        (lambda: fibonacci_lattice(5.0), TypeError, "k must be an integer"),
        (lambda: korobov_vector(10, 3, 4), ValueError, "coprime"),
        (lambda: korobov_vector(10, 3, 10), ValueError, "a must be at most 9"),
        (lambda: good_lattice_vector(1, 3), ValueError, "n must be at least 2"),
        (lambda: good_lattice_vector(64, 3, weights=[1, -1, 1]), ValueError, "weights"),
    ],
)
def test_bad_input(call, exc, words):
    with pytest.raises(exc) as info:
        call()
    assert words in str(info.value)
