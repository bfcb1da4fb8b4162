"""The division-free correctly rounded quotient ``k / n`` (lowdisc._ratio)."""

import numba
import numpy as np
import pytest

from lowdisc._ratio import MAX_DENOMINATOR, fma, int_ratio


@numba.njit
def _ratios(k, n):
    out = np.empty(k.size)
    for i in range(k.size):
        n_f = float(n[i])
        out[i] = int_ratio(k[i], n_f, 1.0 / n_f)
    return out


@numba.njit
def _fmas(a, b, c):
    out = np.empty(a.size)
    for i in range(a.size):
        out[i] = fma(a[i], b[i], c[i])
    return out


def _assert_exact(k, n):
    k = np.asarray(k, np.int64)
    n = np.asarray(n, np.int64)
    got = _ratios(k, n)
    want = k / n  # numpy's division is correctly rounded
    bad = np.flatnonzero(got.view(np.int64) != want.view(np.int64))
    assert bad.size == 0, [(int(k[i]), int(n[i])) for i in bad[:5]]


def test_fma_rounds_once():
    # (1 + 2**-30)**2 = 1 + 2**-29 + 2**-60: the 2**-60 term survives a fused
    # multiply-add with c = -(1 + 2**-29) and is lost by a separate product.
    a = np.array([1.0 + 2.0**-30])
    c = np.array([-(1.0 + 2.0**-29)])
    assert _fmas(a, a, c)[0] == 2.0**-60
    assert (a * a + c)[0] == 0.0


def test_every_quotient_with_a_small_denominator():
    n = np.repeat(np.arange(1, 1501), np.arange(1, 1501))
    k = np.arange(n.size) - np.repeat(np.cumsum(np.arange(1, 1501)) - np.arange(1, 1501),
                                       np.arange(1, 1501))
    assert np.all((0 <= k) & (k < n))
    _assert_exact(k, n)  # all 1,125,750 pairs k < n <= 1500


def test_random_quotients_up_to_the_largest_denominator():
    rng = np.random.default_rng(20021)
    # Denominators log-uniform over [2, 2**51): every binade of n gets its share.
    n = np.exp2(rng.uniform(1, 51, 1_000_000)).astype(np.int64).clip(2, MAX_DENOMINATOR - 1)
    k = (rng.random(n.size) * n).astype(np.int64).clip(0, n - 1)
    _assert_exact(k, n)


@pytest.mark.parametrize("j", range(1, 52))
def test_edge_quotients(j):
    # Denominators next to powers of two (all-ones significands and their neighbours)
    # and numerators at both ends and next to simple fractions of n.
    ns = [v for v in (2**j - 1, 2**j, 2**j + 1, 3 * 2 ** (j - 1) + 1) if 1 <= v < MAX_DENOMINATOR]
    for n in ns:
        k = np.unique(np.clip([0, 1, 2, n // 3, n // 3 + 1, n // 2, n // 2 + 1,
                               2 * n // 3, n - 2, n - 1], 0, n - 1))
        _assert_exact(k, np.full(k.size, n))


def test_the_uncorrected_product_is_not_enough():
    # The reason for the correction step: RN(k * RN(1/n)) differs from k / n.
    k = np.arange(1, 1000, dtype=np.int64)
    n = np.full(k.size, 1001, np.int64)
    assert np.any(k * (1.0 / n) != k / n)
    _assert_exact(k, n)
