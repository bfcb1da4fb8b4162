"""lowdisc.testing: the assertion helpers catch what they should, the strategies draw valid
objects, and importing lowdisc does not pull in hypothesis."""

from __future__ import annotations

import itertools
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import qmc

import lowdisc
from lowdisc import samplers as registry
from lowdisc.testing import (
    POINT_SET_METHODS,
    RANDOMIZATIONS,
    Randomization,
    assert_in_unit_cube,
    assert_net,
    assert_stratified,
    assert_unbiased,
    point_sets,
    randomizations,
    samplers,
    seeds,
)

# --- assert_in_unit_cube ----------------------------------------------------------------


@pytest.mark.parametrize("x", [np.zeros((0, 3)), np.zeros((4, 2)), [[0.5, 1.0 - 2.0**-53]],
                               np.full((2, 3, 4), 0.25), np.array([0.0, 0.5])])
def test_in_unit_cube_accepts_valid_points(x):
    assert_in_unit_cube(x)


@pytest.mark.parametrize("value, kind", [(1.0, "equal to 1"), (np.nan, "NaN"),
                                         (np.inf, "infinite"), (-1e-300, "negative"),
                                         (1.5, "above 1")])
def test_in_unit_cube_names_the_offending_value(value, kind):
    x = np.full((5, 3), 0.5)
    x[3, 2] = value
    with pytest.raises(AssertionError, match=kind) as err:
        assert_in_unit_cube(x)
    assert f"points[3, 2] = {float(value)!r}" in str(err.value)
    assert "1 of 15 values" in str(err.value)


def test_in_unit_cube_closed_accepts_one_but_not_more():
    assert_in_unit_cube([[1.0, 0.0]], closed=True)
    with pytest.raises(AssertionError, match=r"not in \[0, 1\] \(1 above 1\)"):
        assert_in_unit_cube([[1.0 + 2.0**-52, 0.0]], closed=True)


def test_in_unit_cube_lists_a_few_then_counts_the_rest():
    with pytest.raises(AssertionError, match="and 92 more") as err:
        assert_in_unit_cube(np.ones((10, 10)))
    assert "points[0, 7] = 1.0" in str(err.value)


def test_in_unit_cube_checks_shape_dtype_and_type():
    with pytest.raises(AssertionError, match=r"shape \(2, 3\); expected \(3, 2\)"):
        assert_in_unit_cube(np.zeros((2, 3)), shape=(3, 2))
    with pytest.raises(AssertionError, match="dtype float32; expected float64"):
        assert_in_unit_cube(np.zeros((2, 3), np.float32), dtype=np.float64)
    for bad in ("0.5", None, [["a", "b"]], np.array([0.5j]), [[0.1], [0.2, 0.3]]):
        with pytest.raises(AssertionError):
            assert_in_unit_cube(bad)
    with pytest.raises(AssertionError, match="the generator's fault"):
        assert_in_unit_cube([2.0], err_msg="the generator's fault")


# --- assert_net ----------------------------------------------------------------------------


def _net_by_brute_force(x, t, m, base):
    """Every elementary interval counted by comparing with its exact rational bounds."""
    n, s = x.shape
    q = m - t
    for shape in itertools.product(range(q + 1), repeat=s):
        if sum(shape) != q:
            continue
        for cell in itertools.product(*[range(base**d) for d in shape]):
            inside = np.ones(n, bool)
            for j, (a, d) in enumerate(zip(cell, shape, strict=True)):
                inside &= (x[:, j] * base**d >= a) & (x[:, j] * base**d < a + 1)
            if inside.sum() != base**t:
                return False
    return True


@pytest.mark.parametrize("m", range(0, 9))
def test_net_accepts_hammersley_and_owen_scrambled_hammersley(m):
    assert_net(lowdisc.hammersley(2**m), t=0, m=m)
    assert_net(lowdisc.owen_scramble(lowdisc.hammersley(2**m), seed=m), t=0, m=m)
    # A (t, m, s)-net is a (t + 1, m, s)-net too.
    if m:
        assert_net(lowdisc.hammersley(2**m), t=1, m=m)


def test_net_in_base_3_despite_rounding():
    # i / 27 and radical inverses in base 3 are not exact doubles: some land an ulp below
    # their grid line, which the check must still count as on it.
    i = np.arange(27)
    x = np.column_stack([i / 27, lowdisc.radical_inverse(i, 3)])
    assert _net_by_brute_force(x, 0, 3, 3)
    assert_net(x, t=0, m=3, base=3)
    assert_net(lowdisc.halton(3**5, 2)[:, [1]], t=0, m=5, base=3)


def test_net_t_value_of_sobol_in_three_dimensions():
    # The first three Sobol' coordinates form a (1, m, 3)-net for every m, and not a
    # (0, m, 3)-net for m >= 2.
    x = qmc.Sobol(3, scramble=False).random_base2(6)
    assert_net(x, t=1, m=6)
    assert _net_by_brute_force(x, 1, 6, 2) and not _net_by_brute_force(x, 0, 6, 2)
    with pytest.raises(AssertionError, match=r"not a \(0, 6, 3\)-net in base 2"):
        assert_net(x, t=0, m=6)


@given(st.integers(0, 4), st.integers(1, 3), st.integers(0, 2**32))
@settings(max_examples=30)
def test_net_agrees_with_brute_force_on_perturbed_nets(m, s, seed):
    rng = np.random.default_rng(seed)
    x = lowdisc.owen_scramble(qmc.Sobol(s, scramble=False).random_base2(m), seed=seed)
    if rng.random() < 0.7:  # move one coordinate of one point
        x[rng.integers(x.shape[0]), rng.integers(s)] = rng.random()
    for t in range(m + 1):
        expected = _net_by_brute_force(x, t, m, 2)
        if expected:
            assert_net(x, t=t, m=m)
        else:
            with pytest.raises(AssertionError, match="elementary intervals"):
                assert_net(x, t=t, m=m)


def test_net_failure_names_the_interval_and_its_points():
    x = lowdisc.hammersley(16).copy()
    x[3, 1] = 0.9  # now two points share [14/16, 15/16) in the second coordinate
    with pytest.raises(AssertionError) as err:
        assert_net(x, t=0, m=4)
    msg = str(err.value)
    assert "[14/16, 15/16) in coordinate 1 holds 2" in msg
    assert "points[3] = [0.1875, 0.9]" in msg and "points[7] = [0.4375, 0.875]" in msg


def test_net_rejects_random_points_wrong_sizes_and_bad_values():
    with pytest.raises(AssertionError, match="not a"):
        assert_net(lowdisc.random_points(64, 2, seed=1), t=0, m=6)
    with pytest.raises(AssertionError, match="has base\\*\\*m = 16 points; got 15"):
        assert_net(lowdisc.hammersley(15), t=0, m=4)
    with pytest.raises(AssertionError, match="shape"):
        assert_net(np.zeros(16), t=0, m=4)
    x = lowdisc.hammersley(16)
    x[0, 0] = 1.0
    with pytest.raises(AssertionError, match="equal to 1"):
        assert_net(x, t=0, m=4)


@pytest.mark.parametrize("kwargs, error", [
    (dict(t=5, m=4), ValueError), (dict(t=-1, m=4), ValueError),
    (dict(t=0, m=4, base=1), ValueError), (dict(t=0.0, m=4), TypeError),
    (dict(t=0, m=60), ValueError), (dict(t=0, m=2**31), ValueError),
])
def test_net_rejects_wrong_parameters(kwargs, error):
    with pytest.raises(error):
        assert_net(lowdisc.hammersley(16), **kwargs)


# --- assert_stratified -------------------------------------------------------------------


def test_stratified_accepts_latin_hypercubes_halton_prefixes_and_nets():
    x = lowdisc.latin_hypercube(50, 4, seed=3)
    for j in range(4):
        assert_stratified(x, 50, axes=[j])
    for a, b in [(1, 1), (3, 2), (2, 3)]:
        assert_stratified(lowdisc.halton(2**a * 3**b * 2, 2), (2**a, 3**b))
    for k in range(7):
        assert_stratified(lowdisc.hammersley(64), (2**k, 2 ** (6 - k)))


def test_stratified_failure_names_cells_and_points():
    x = lowdisc.latin_hypercube(8, 2, seed=0).copy()
    x[5, 1] = x[2, 1]
    with pytest.raises(AssertionError) as err:
        assert_stratified(x, 8, axes=[1])
    msg = str(err.value)
    assert msg.startswith("2 of 8 strata do not hold exactly 1 point(s)")
    cell = int(x[2, 1] * 8)
    assert f"[{cell}/8, {cell + 1}/8) in coordinate 1 holds 2 (points 2, 5)" in msg
    assert "holds 0" in msg


def test_stratified_rejects_random_points():
    with pytest.raises(AssertionError, match="strata do not hold"):
        assert_stratified(lowdisc.random_points(100, 2, seed=2), (10, 10))


@given(st.integers(1, 40), st.integers(1, 3), st.integers(1, 4), st.integers(0, 2**32))
@settings(max_examples=40)
def test_stratified_agrees_with_counting(reps, d, k, seed):
    strata = [k] * d
    n = reps * k**d
    x = np.random.default_rng(seed).random((n, d))
    cells = [np.floor(x[:, j] * k) for j in range(d)]
    counts = {}
    for key in zip(*cells, strict=True):
        counts[key] = counts.get(key, 0) + 1
    full = len(counts) == k**d and all(c == reps for c in counts.values())
    if full:
        assert_stratified(x, strata)
    else:
        with pytest.raises(AssertionError):
            assert_stratified(x, strata)


def test_stratified_rejects_wrong_parameters():
    x = lowdisc.halton(12, 3)
    with pytest.raises(ValueError, match="cannot fill"):
        assert_stratified(x, 5, axes=[0])
    with pytest.raises(ValueError, match="one count per axis"):
        assert_stratified(x, (2, 2), axes=[0])
    with pytest.raises(ValueError, match="distinct coordinates"):
        assert_stratified(x, 2, axes=[3])
    with pytest.raises(ValueError, match="at least 1"):
        assert_stratified(x, 0)


# --- assert_unbiased ---------------------------------------------------------------------


def _mc_mean(seed, n=64, bias=0.0):
    return np.mean(np.random.default_rng(seed).random(n)) + bias


def test_unbiased_accepts_unbiased_estimators():
    assert_unbiased(_mc_mean, 0.5)
    assert_unbiased(lambda s: np.mean(lowdisc.random_shifts(lowdisc.hammersley(32), 1,
                                                            seed=s)[0], axis=0), [0.5, 0.5])


def test_unbiased_rejects_a_bias_of_ten_standard_errors():
    # Standard error of the mean of 64 replications of a 64-point mean: 1/sqrt(12*64*64).
    se = 1.0 / np.sqrt(12 * 64 * 64)
    with pytest.raises(AssertionError, match="looks biased") as err:
        assert_unbiased(lambda s: _mc_mean(s, bias=10 * se), 0.5)
    assert "64 replications" in str(err.value) and "spawn_key=" in str(err.value)


def test_unbiased_names_the_failing_component():
    with pytest.raises(AssertionError, match=r"in component \(1, 0\)"):
        assert_unbiased(lambda s: np.full((2, 2), _mc_mean(s)) + [[0, 0], [0.1, 0]],
                        np.full((2, 2), 0.5))


def test_unbiased_deterministic_estimators_need_atol():
    assert_unbiased(lambda s: 0.25, 0.25)
    with pytest.raises(AssertionError, match="looks biased"):
        assert_unbiased(lambda s: 0.25 + 1e-12, 0.25)
    assert_unbiased(lambda s: 0.25 + 1e-12, 0.25, atol=1e-10)


def test_unbiased_rejects_bad_estimates_and_parameters():
    with pytest.raises(AssertionError, match="shape"):
        assert_unbiased(lambda s: [0.5, 0.5], 0.5)
    with pytest.raises(AssertionError, match="NaN"):
        assert_unbiased(lambda s: np.nan, 0.5)
    with pytest.raises(TypeError, match="callable"):
        assert_unbiased(0.5, 0.5)
    for kwargs in (dict(alpha=0.0), dict(alpha=1.5), dict(replications=1), dict(atol=-1.0)):
        with pytest.raises(ValueError):
            assert_unbiased(_mc_mean, 0.5, **kwargs)


def test_unbiased_false_alarm_rate_is_alpha():
    # For normal estimates the t-test is exact: over 400 independent calls at alpha = 0.05
    # the number of false alarms is Binomial(400, 0.05), mean 20 and sd 4.4; [6, 38] is
    # beyond 3 sd on either side (a wrongly computed level, e.g. 0.01 or 0.1, falls out).
    alarms = 0
    for seed in range(400):
        try:
            assert_unbiased(lambda s: np.random.default_rng(s).normal(1.0, 2.0), 1.0,
                            replications=16, alpha=0.05, seed=seed)
        except AssertionError:
            alarms += 1
    assert 6 <= alarms <= 38, alarms


# --- strategies ----------------------------------------------------------------------------


@pytest.mark.parametrize("method", POINT_SET_METHODS)
def test_point_sets_of_every_method(method):
    @given(point_sets([method], min_points=2, max_points=40, max_dim=5))
    @settings(max_examples=15)
    def check(x):
        assert x.ndim == 2 and 2 <= x.shape[0] <= 40 and 1 <= x.shape[1] <= 5
        assert_in_unit_cube(x, dtype=np.float64)

    check()


@given(point_sets(min_points=0, max_points=8, min_dim=3, max_dim=3))
@settings(max_examples=30)
def test_point_sets_respect_bounds_and_skip_methods_that_cannot_fit(x):
    # d = 3 rules out the Fibonacci lattice.
    assert x.shape[1] == 3 and 0 <= x.shape[0] <= 8
    assert_in_unit_cube(x)


def test_point_sets_reject_impossible_requests():
    with pytest.raises(ValueError, match="not a valid method"):
        point_sets(["sobol"])
    with pytest.raises(ValueError, match="none of the methods"):
        point_sets(["fibonacci"], min_dim=3, max_dim=4)
    with pytest.raises(ValueError, match="empty bounds"):
        point_sets(min_points=5, max_points=4)


@given(seeds())
@settings(max_examples=40)
def test_seeds_are_accepted_everywhere(seed):
    assert lowdisc.halton(4, 3, scramble="owen", seed=seed).shape == (4, 3)
    if not isinstance(seed, np.random.Generator):  # a Generator advances; others repeat
        assert np.array_equal(lowdisc.random_points(3, 2, seed=seed),
                              lowdisc.random_points(3, 2, seed=seed))


@given(randomizations(), point_sets(["hammersley", "lattice", "halton"], min_points=2,
                                    max_points=32))
@settings(max_examples=40)
def test_randomizations_keep_shape_and_cube(rand, x):
    y = rand(x)
    assert_in_unit_cube(y, shape=x.shape, dtype=np.float64)
    assert np.array_equal(rand(x), y)  # the same seed, the same map
    if rand.keeps_projections:
        for j in range(0, x.shape[1], 2):
            blk = slice(j, j + 2)
            assert np.array_equal(np.unique(x[:, blk], axis=0), np.unique(y[:, blk], axis=0))


@pytest.mark.parametrize("name", [n for n in RANDOMIZATIONS if n != "latin-supercube"])
def test_randomized_points_are_uniform(name):
    # Uniform points make the equal-weight rule unbiased for any integrand, here
    # prod_j 3 x_j^2 (integral 1) on a 3-D Halton set that is far from it.
    base = lowdisc.halton(16, 3)

    def estimate(seed):
        y = Randomization(name, int(seed.generate_state(1)[0]))(base)
        return np.mean(np.prod(3 * y**2, axis=1))

    assert_unbiased(estimate, 1.0, replications=200)


@given(randomizations(["owen", "digital-shift"]), st.integers(0, 7))
@settings(max_examples=20)
def test_net_keeping_randomizations_keep_nets(rand, m):
    assert rand.keeps_nets
    assert_net(rand(lowdisc.hammersley(2**m)), t=0, m=m)


def test_randomizations_reject_unknown_names():
    with pytest.raises(ValueError, match="not a valid randomization"):
        randomizations(["rotate"])


@given(samplers(max_spp=40))
@settings(max_examples=40)
def test_samplers_are_valid(sampler):
    assert sampler.name in registry.NAMES
    assert 1 <= sampler.spp <= 40 and sampler.spp % sampler.replications == 0
    index = np.arange(sampler.spp)
    x = sampler.samples(np.full(sampler.spp, 3), index, 6)
    assert_in_unit_cube(x, shape=(sampler.spp, 6), dtype=np.float64)


def test_samplers_reach_the_fibonacci_basis():
    seen = set()

    @given(samplers(["rqmc-padded"], min_spp=26, max_spp=26))
    @settings(max_examples=30)
    def check(sampler):
        seen.add((sampler.basis, sampler.m))

    check()
    assert ("fibonacci", 13) in seen
    assert any(basis == "hammersley" for basis, _ in seen)


def test_samplers_reject_unknown_names():
    with pytest.raises(ValueError, match="not a valid sampler name"):
        samplers(["sobol2"])


# --- imports -------------------------------------------------------------------------------


def test_import_lowdisc_does_not_import_hypothesis():
    out = subprocess.run(
        [sys.executable, "-c", "import sys, lowdisc; "
         "print('hypothesis' in sys.modules, 'lowdisc.testing' in sys.modules)"],
        capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]


def test_assertions_work_without_hypothesis_and_strategies_say_what_is_missing():
    code = (
        "import sys; sys.modules['hypothesis'] = None\n"
        "import lowdisc, lowdisc.testing as t\n"
        "t.assert_net(lowdisc.hammersley(8), 0, 3)\n"
        "try:\n    t.point_sets()\nexcept ImportError as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert "need hypothesis: pip install hypothesis" in out.stdout
