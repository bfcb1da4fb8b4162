"""L2 discrepancies: exact arithmetic, scipy, closed forms, invariances, bad input."""

from __future__ import annotations

import math
from fractions import Fraction

import numba
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.stats import qmc

import lowdisc
from lowdisc import discrepancy as disc
from lowdisc.discrepancy import _exact, _kernels, _sweep
from lowdisc.discrepancy._exact import METRICS
from lowdisc.discrepancy._exact import squared as exact_squared
from lowdisc.discrepancy._exact import squared_dyadic as exact_squared_dyadic

SCIPY = {"l2_star": "L2-star", "centered_l2": "CD", "wraparound_l2": "WD", "mixture_l2": "MD"}

# The target is 1e-10; the kernels carry ~106 bits where the sums cancel, so
# the observed error is the final rounding of D (~1e-16). 1e-12 keeps a margin for the
# square root and conversions while failing on any loss in the compensated sums (a
# plain double sum is off by 1e-4 at n = 2**14).
EXACT_RTOL = 1e-12


# --- exact references (lowdisc.discrepancy._exact) ----------------------------------------

def assert_exact(value: float, d2: Fraction, rtol=EXACT_RTOL):
    assert abs(Fraction(value) ** 2 - d2) <= rtol * d2, (value, float(d2))


def _sets():
    rng = np.random.default_rng(20260213)
    grid = (np.arange(6)[:, None] + np.zeros((1, 2))) / 8  # ties and repeated values
    return {
        "random": rng.random((23, 3)),
        "halton": lowdisc.halton(31, 5, start=1),
        "hammersley": lowdisc.hammersley(16, 2),
        "ties": np.vstack([grid, grid[:2]]),
        "faces": np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5], [0.0, 0.0], [1.0, 1.0]]),
        "one_point": np.array([[0.3, 0.7, 0.1]]),
        "one_dim": rng.random((17, 1)),
        "tiny": rng.random((12, 2)) ** 12,  # coordinates far below 1/2: inexact 1 - x
    }


SETS = _sets()


@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("name", sorted(SETS))
def test_against_fractions(metric, name):
    x = SETS[name]
    assert_exact(getattr(disc, metric)(x), exact_squared(x, metric))


@given(st.integers(1, 9), st.integers(1, 3), st.randoms(use_true_random=False),
       st.sampled_from(METRICS))
def test_against_fractions_hypothesis(n, d, rnd, metric):
    # Coordinates of every binary size, 0 and 1 included, with repeats.
    pool = [0.0, 1.0, 0.5, 0.25, 1e-300, 1 - 2**-53, 1 / 3, 0.1]
    x = np.array([[rnd.choice(pool) if rnd.random() < 0.3 else rnd.random() ** rnd.randint(1, 9)
                   for _ in range(d)] for _ in range(n)])
    assert_exact(getattr(disc, metric)(x), exact_squared(x, metric))


@pytest.mark.parametrize("metric", METRICS)
def test_hammersley_4096_exact(metric):
    # Dyadic points make plain double sums fail coherently; this is the setting
    # at n = 2**12 (2**14 is in the slow test below).
    x = lowdisc.hammersley(2**12, 2)
    assert_exact(getattr(disc, metric)(x), exact_squared_dyadic(x, 12, metric))


@pytest.mark.slow
@pytest.mark.parametrize("metric", METRICS)
def test_hammersley_16384_exact(metric):
    x = lowdisc.hammersley(2**14, 2)
    assert_exact(getattr(disc, metric)(x), exact_squared_dyadic(x, 14, metric))


def test_plain_double_sum_would_fail():
    # The test above can fail: a plain double evaluation (running sum) of the
    # wrap-around formula at n = 2**11 is off by far more than EXACT_RTOL.
    x = lowdisc.hammersley(2**11, 2)
    t = np.abs(x[:, None, :] - x[None, :, :])
    plain = -16 / 9 + np.cumsum(np.prod(1.5 - t + t * t, axis=2))[-1] / len(x) ** 2
    exact = exact_squared_dyadic(x, 11, "wraparound_l2")
    assert abs(Fraction(plain) - exact) > 1e4 * EXACT_RTOL * exact


@pytest.mark.parametrize("metric", METRICS)
def test_halton_against_fractions_moderate_n(metric):
    # Non-dyadic points with full mantissas: the factors' own rounding would add up
    # coherently (~1e-11 at n = 2000 without the low parts); n = 160 keeps the
    # rational reference fast.
    x = lowdisc.halton(160, 2, start=1)
    assert_exact(getattr(disc, metric)(x), exact_squared(x, metric))


# --- scipy --------------------------------------------------------------------------------

@pytest.mark.parametrize("metric", sorted(SCIPY))
@pytest.mark.parametrize("d", [2, 3, 8])
def test_matches_scipy(metric, d):
    # The mapping: scipy returns the square for CD, WD and MD and the root for
    # L2-star; ours is always the root. scipy's plain sums are good to about 1e-12
    # here, so 1e-10 is the meaningful bound (in one dimension, where the sums cancel
    # most, scipy's CD is off by ~3e-10 at n = 300, so d = 1 is checked against
    # exact arithmetic only).
    x = np.random.default_rng(d).random((300, d))
    ours = getattr(disc, metric)(x)
    theirs = qmc.discrepancy(x, method=SCIPY[metric])
    if metric == "l2_star":
        assert ours == pytest.approx(theirs, rel=1e-10)
    else:
        assert ours**2 == pytest.approx(theirs, rel=1e-10)
        assert ours == pytest.approx(math.sqrt(theirs), rel=1e-10)


# --- closed forms -------------------------------------------------------------------------

# The pair factors c f(x, y) of the closed forms, written out independently of the integer
# forms in lowdisc.discrepancy._exact.
_H = Fraction(1, 2)
_PAIR = {
    "l2_star": lambda x, y: 1 - max(x, y),
    "centered_l2": lambda x, y: 1 + abs(x - _H) / 2 + abs(y - _H) / 2 - abs(x - y) / 2,
    "wraparound_l2": lambda x, y: Fraction(3, 2) - abs(x - y) + abs(x - y) ** 2,
    "mixture_l2": lambda x, y: (Fraction(15, 8) - abs(x - _H) / 4 - abs(y - _H) / 4
                                - 3 * abs(x - y) / 4 + abs(x - y) ** 2 / 2),
    "symmetric_l2": lambda x, y: 2 * (1 - abs(x - y)),
}


@pytest.mark.parametrize("metric", METRICS)
def test_one_point_closed_form(metric):
    x = np.array([[0.375, 0.75]])
    f = _PAIR[metric]
    p = [Fraction(3, 8), Fraction(3, 4)]
    d2 = (_exact._constant(metric, 2) - 2 * _exact.single_sum(x, metric)
          + f(p[0], p[0]) * f(p[1], p[1]))
    assert_exact(getattr(disc, metric)(x), d2, rtol=1e-15)


def test_l2_star_one_dimension_closed_form():
    # D**2 = 1/(12 n**2) + (1/n) sum_i (x_(i) - (2i - 1)/(2n))**2 for sorted x.
    x = np.sort(np.random.default_rng(3).random(50))
    n = len(x)
    d2 = Fraction(1, 12 * n * n) + sum(
        (Fraction(float(v)) - Fraction(2 * i + 1, 2 * n)) ** 2 for i, v in enumerate(x)) / n
    assert_exact(disc.l2_star(x[:, None]), d2, rtol=1e-15)


@pytest.mark.parametrize("m,d", [(1, 1), (4, 1), (3, 2), (8, 2), (3, 3)])
def test_l2_star_centered_grid_closed_form(m, d):
    # The centered m**d grid: each coordinate contributes 1/3 + 1/(24 m**2) to the
    # single sum and 1/3 + 1/(6 m**2) to the pair sum (they factor over coordinates).
    g1 = (np.arange(m) + 0.5) / m
    x = np.stack(np.meshgrid(*[g1] * d, indexing="ij"), -1).reshape(-1, d)
    s = Fraction(1, 3) + Fraction(1, 24 * m * m)
    p = Fraction(1, 3) + Fraction(1, 6 * m * m)
    d2 = Fraction(1, 3) ** d - 2 * s**d + p**d
    assert_exact(disc.l2_star(x), d2, rtol=1e-14)


# --- properties ---------------------------------------------------------------------------

@pytest.mark.parametrize("metric", METRICS)
def test_invariant_under_permutations(metric):
    x = lowdisc.halton(200, 3, scramble="faure")
    rng = np.random.default_rng(7)
    ref = getattr(disc, metric)(x)
    # Reordering changes the order of the sums, so agreement is to rounding only.
    assert getattr(disc, metric)(x[rng.permutation(200)]) == pytest.approx(ref, rel=1e-14)
    assert getattr(disc, metric)(x[:, [2, 0, 1]]) == pytest.approx(ref, rel=1e-14)


@given(st.lists(st.integers(0, 2**10 - 1), min_size=2, max_size=2))
def test_wraparound_invariant_under_cranley_patterson(shift):
    # Dyadic points and a dyadic shift: the shifted points are exact, so the values
    # agree to the last bits (both exact to ~1e-16).
    x = lowdisc.hammersley(64, 2)
    u = np.array(shift) / 2**10
    assert disc.wraparound_l2(lowdisc.cranley_patterson(x, u)) == pytest.approx(
        disc.wraparound_l2(x), rel=1e-14)


def test_symmetric_invariant_under_reflection():
    x = lowdisc.hammersley(128, 3)
    y = x.copy()
    y[:, 1] = 1 - y[:, 1]
    assert disc.symmetric_l2(y) == pytest.approx(disc.symmetric_l2(x), rel=1e-14)
    # and the others are not: L2-star changes under the same reflection
    assert disc.l2_star(y) != pytest.approx(disc.l2_star(x), rel=1e-3)


def test_sweep_agrees_with_quadratic_kernel():
    # The O(n log n) merge sort and the O(n**2) kernel compute one pair sum two ways.
    for d in (1, 2):
        x = np.random.default_rng(d).random((777, d))
        a = _sweep.l2_star_pair_sum(x)
        b = _kernels.pair_sum(x, _kernels.L2_STAR)
        diff = (Fraction(a[0]) + Fraction(a[1])) - (Fraction(b[0]) + Fraction(b[1]))
        assert abs(diff) <= 1e-25 * a[0]


def test_batches_and_thread_counts():
    r = lowdisc.random_shifts(lowdisc.hammersley(100, 3), 4, seed=1)
    for metric in METRICS:
        f = getattr(disc, metric)
        batch = f(r)
        assert batch.shape == (4,)
        assert list(batch) == [f(p) for p in r]
    before = numba.get_num_threads()
    try:
        values = []
        for threads in sorted({1, before}):
            numba.set_num_threads(threads)
            values.append([getattr(disc, m)(r[0]) for m in METRICS] + [disc.l2_star(r[0][:, :2])])
        assert values[0] == values[-1]  # partial sums are combined in a fixed order
    finally:
        numba.set_num_threads(before)


# --- bad input ----------------------------------------------------------------------------

@pytest.mark.parametrize("metric", METRICS)
@pytest.mark.parametrize("bad,err,match", [
    (np.empty((0, 2)), ValueError, "at least 1 point"),
    (np.empty((3, 0)), ValueError, "at least one coordinate"),
    (np.array([0.1, 0.2]), ValueError, r"shape \(n, d\)"),
    (np.zeros((2, 2, 2, 2)), ValueError, r"shape \(n, d\)"),
    (np.zeros((0, 3, 2)), ValueError, "at least one point set"),
    (np.array([[0.1, np.nan]]), ValueError, "NaN"),
    (np.array([[0.1, 1.5]]), ValueError, r"\[0, 1\]"),
    (np.array([[-0.1, 0.5]]), ValueError, r"\[0, 1\]"),
    (np.array([["a", "b"]]), TypeError, "real numbers"),
    (None, TypeError, "array"),
])
def test_bad_input(metric, bad, err, match):
    with pytest.raises(err, match=match):
        getattr(disc, metric)(bad)


@pytest.mark.parametrize("metric,d_max", [("l2_star", 600), ("centered_l2", 1000),
                                          ("symmetric_l2", 1000)])
def test_dimension_too_large(metric, d_max):
    with pytest.raises(ValueError, match=f"d <= {d_max}; got d = {d_max + 1}"):
        getattr(disc, metric)(np.full((2, d_max + 1), 0.5))
    assert np.isfinite(getattr(disc, metric)(np.full((2, d_max), 0.5)))
