"""The replication estimator: values, intervals, errors, and its statistics."""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from scipy import stats

from lowdisc import (
    Halton,
    fibonacci_lattice,
    halton,
    hammersley,
    latin_supercube_replications,
    owen_scramble,
    padded_replications,
    random_digital_shifts,
    random_shifts,
    rqmc_estimate,
)


# Identical rows are valid input here; their warning is tested on its own below.
@pytest.mark.filterwarnings("ignore:all .* replications are identical:RuntimeWarning")
@given(v=hnp.arrays(np.float64, st.tuples(st.integers(2, 12), st.integers(1, 9)),
                    elements=st.floats(-1e6, 1e6)))
def test_estimate_matches_the_formula(v):
    est = rqmc_estimate(v)
    r, m = v.shape
    mu = v.mean(axis=1)
    assert est.mean == pytest.approx(mu.mean(), rel=1e-12, abs=1e-6)
    assert est.variance == pytest.approx(((mu - mu.mean()) ** 2).sum() / (r * (r - 1)),
                                         rel=1e-9, abs=1e-6)
    assert est.stderr == pytest.approx(np.sqrt(est.variance))
    assert (est.replications, est.points, est.n) == (r, m, r * m)
    lo, hi = est.ci(0.9)
    want = stats.t.interval(0.9, r - 1, loc=est.mean, scale=est.stderr) if est.stderr > 0 \
        else (est.mean, est.mean)
    assert (lo, hi) == pytest.approx(want, rel=1e-9, abs=1e-9)


def test_exact_values_and_several_integrands():
    est = rqmc_estimate([[1.0, 3.0], [2.0, 4.0], [3.0, 5.0]])
    assert (est.mean, est.variance) == (3.0, 1 / 3)
    v = np.arange(24.0).reshape(3, 4, 2)
    many = rqmc_estimate(v)
    assert many.mean.shape == (2,) and many.stderr.shape == (2,)
    for k in range(2):
        one = rqmc_estimate(v[:, :, k])
        assert many.mean[k] == one.mean and many.variance[k] == pytest.approx(one.variance)
    lo, hi = many.ci(0.99)
    assert lo.shape == (2,) and np.all(lo < many.mean) and np.all(many.mean < hi)


@pytest.mark.parametrize(
    ("values", "err", "match"),
    [
        (np.ones((1, 8)), ValueError, "at least 2 independent replications; got r = 1"),
        (np.ones(8), ValueError, r"shape \(r, m\)"),
        (np.ones((3, 0)), ValueError, "at least one point"),
        ([[1.0, np.nan], [1.0, 2.0]], ValueError, "NaN or infinite.*replication 0, point 1"),
        ([[1.0, np.inf], [1.0, 2.0]], ValueError, "finite"),
        ([["a", "b"], ["c", "d"]], TypeError, "real numbers"),
        (None, TypeError, "array of numbers"),
    ],
)
def test_bad_values(values, err, match):
    with pytest.raises(err, match=match):
        rqmc_estimate(values)


def test_identical_replications_warn():
    # The mistake this catches: one unscrambled engine per "replication" (or the same seed
    # for each) gives r copies of one point set, and a variance of exactly zero.
    reps = [Halton(4, scramble=False).random(64) for _ in range(8)]
    values = np.array([np.prod(2 * x, axis=1) for x in reps])
    with pytest.warns(RuntimeWarning, match="all 8 replications are identical, so the error "
                                            "estimate is zero and meaningless") as record:
        est = rqmc_estimate(values)
    assert est.variance == 0.0
    assert record[0].filename == __file__  # points at the caller's line
    with pytest.warns(RuntimeWarning, match="identical"):
        rqmc_estimate(np.tile(np.arange(6.0).reshape(1, 3, 2), (3, 1, 1)))


def test_distinct_or_constant_replications_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rqmc_estimate([[1.0, 3.0], [1.0, 3.5]])
        rqmc_estimate([[1.0, 3.0], [3.0, 1.0]])  # same values, in another order
        # A constant integrand is integrated exactly: zero error is the truth.
        assert rqmc_estimate(np.full((4, 8), 2.5)).variance == 0.0


def test_the_estimate_needs_scipy_stats_only_for_its_interval():
    code = ("import sys, lowdisc\nest = lowdisc.rqmc_estimate([[1.0, 2.0], [2.0, 4.0]])\n"
            "print('scipy.stats' in sys.modules)\nest.ci()\nprint('scipy.stats' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    assert done.stdout.split() == ["False", "True"]


def test_bad_level():
    est = rqmc_estimate(np.arange(6.0).reshape(3, 2))
    for level in (0.0, 1.0, 1.5):
        with pytest.raises(ValueError, match="level"):
            est.ci(level)


# --- statistics of each randomization ------------------------------------------------------

def _f(x):
    # A smooth product with integral exactly 1.
    return np.prod(1.0 + 0.8 * (x - 0.5) + 0.5 * ((x - 0.5) ** 2 - 1 / 12), axis=1)


FIB, HAM, HAL = fibonacci_lattice(10), hammersley(32), halton(32, 3)  # 55, 32, 32 points


def _replications(kind, seed, r=8):
    if kind == "cranley-patterson":
        return random_shifts(FIB, r, seed=seed)
    if kind == "padded":
        return padded_replications(HAM, 4, seed=seed, r=r)
    if kind == "latin-supercube":
        return latin_supercube_replications([HAM] * 2, r, seed=seed)
    if kind == "digital-shift":
        return random_digital_shifts(HAM, r, seed=seed)
    if kind == "owen":
        # Every dimension is scrambled independently: r copies side by side are r
        # independent scrambles of the 3-D Halton points.
        x = owen_scramble(np.tile(HAL, r), seed=seed, base=[2, 3, 5] * r)
        return x.reshape(HAL.shape[0], r, 3).transpose(1, 0, 2)
    raise AssertionError(kind)


KINDS = ["cranley-patterson", "padded", "latin-supercube", "digital-shift", "owen"]


@pytest.mark.parametrize("kind", KINDS)
def test_unbiased_variance_estimate_and_coverage(kind):
    # 400 seeded runs of 8 replications each.
    # - Unbiased: the mean of the 400 estimates is within 4 standard errors of 1.
    # - Variance estimate: the mean of the 400 sigma^2 estimates is unbiased for the
    #   variance of one estimate, which the 400 estimates measure directly; the ratio of
    #   the two is within [0.7, 1.43] (the empirical variance alone has a relative sd of
    #   ~7 % at n = 400, the averaged estimate less; 0.7 is over 4 sd away).
    # - Coverage of the 95 % Student-t interval: binomial(400, 0.95) has mean 380 and sd
    #   4.4; the t interval from 8 nearly normal replication means keeps its level, so
    #   the count must lie in 380 +- 4.5 sd = [360, 400].
    runs = 400
    est, var, cover = np.empty(runs), np.empty(runs), 0
    for s in range(runs):
        x = _replications(kind, s)
        e = rqmc_estimate(_f(x.reshape(-1, x.shape[-1])).reshape(x.shape[:2]))
        est[s], var[s] = e.mean, e.variance
        lo, hi = e.ci(0.95)
        cover += lo <= 1.0 <= hi
    se = est.std(ddof=1) / np.sqrt(runs)
    assert abs(est.mean() - 1.0) < 4 * se
    assert 0.7 < var.mean() / est.var(ddof=1) < 1.43
    assert 360 <= cover <= 400


@pytest.mark.slow
@pytest.mark.parametrize("kind", KINDS)
def test_coverage_of_2000_runs_is_between_93_and_97_percent(kind):
    # The target: 2,000 seeded runs, the 95 % interval covers the true value in
    # 93-97 % of them (binomial sd at 95 % is 0.49 %, so the band is about 4 sd wide
    # on either side).
    hits = 0
    for s in range(2000):
        x = _replications(kind, 10_000 + s)
        lo, hi = rqmc_estimate(_f(x.reshape(-1, x.shape[-1])).reshape(x.shape[:2])).ci(0.95)
        hits += lo <= 1.0 <= hi
    assert 0.93 <= hits / 2000 <= 0.97
