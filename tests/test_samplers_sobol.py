"""``sobol-padded``: pbrt-v4's padded Sobol' renderer sampler."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

import lowdisc
from lowdisc import samplers
from lowdisc.samplers.padded_sobol import RANDOMIZATIONS

RANDOMIZED = [r for r in RANDOMIZATIONS if r != "none"]


def _padded(spp=16, seed=0, **kw):
    return samplers.get("sobol-padded", spp=spp, seed=seed, **kw)


def _grid(pixels, spp):
    return np.repeat(np.arange(pixels), spp), np.tile(np.arange(spp), pixels)


# --- the contract -------------------------------------------------------------------------------

@pytest.mark.parametrize("randomize", RANDOMIZATIONS)
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_value_is_a_function_of_seed_pixel_index_and_dim(randomize, data):
    # any subset of the requests, in any order, with repeats, in chunks of any size, on
    # one or two threads, gives the values of the full grid, and fewer dims a prefix
    s = _padded(seed=5, randomize=randomize)
    pixel, index = _grid(15, 16)
    full = s.samples(pixel, index, 9)
    rows = np.array(data.draw(st.lists(st.integers(0, pixel.size - 1), min_size=1,
                                       max_size=60)))
    dims = data.draw(st.integers(0, 9))
    threads = data.draw(st.sampled_from([1, min(2, numba.config.NUMBA_NUM_THREADS)]))
    before = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        got = s.samples(pixel[rows], index[rows], dims)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(got, full[rows, :dims])
    assert np.array_equal(_padded(seed=5, randomize=randomize).samples(pixel, index, 9), full)
    if randomize != "none":
        assert not np.array_equal(_padded(seed=6, randomize=randomize).samples(pixel, index, 9),
                                  full)


@pytest.mark.parametrize("randomize", RANDOMIZATIONS)
def test_large_requests_are_chunked_without_changing_values(randomize):
    # 1536 * 64 rows span several kernel chunks (and threads); each row alone agrees
    s = _padded(spp=64, randomize=randomize)
    pixel, index = _grid(1536, 64)
    x = s.samples(pixel, index, 4)
    pick = np.array([0, 1, 32767, 32768, 65535, 65536, 98303])
    assert np.array_equal(np.concatenate([s.samples(pixel[[r]], index[[r]], 4) for r in pick]),
                          x[pick])
    assert np.all((x >= 0) & (x < 1))


def _uniform(x, what):
    # a chi-square test on 32 bins per column at the 1e-4 level: with a fixed seed it
    # always passes or always fails; a value stuck in one bin or half of the range would
    # give p-values far below 1e-10 with this many samples
    for j in range(x.shape[1]):
        counts = np.bincount((x[:, j] * 32).astype(int), minlength=32)
        assert stats.chisquare(counts).pvalue > 1e-4, (what, j)


@pytest.mark.parametrize("randomize", RANDOMIZED)
def test_one_sample_over_seeds_is_uniform(randomize):
    # the same (pixel, index) under 4,096 seeds: its randomized coordinates must be
    # uniform (a randomization that left some digits fixed fails: for "none" every seed
    # gives the same value)
    x = np.array([_padded(seed=s, randomize=randomize).samples([7], [5], 6)[0]
                  for s in range(4096)])
    _uniform(x, randomize)


# --- sobol-padded -------------------------------------------------------------------------

@pytest.mark.parametrize("randomize", RANDOMIZATIONS)
@pytest.mark.parametrize("k", [0, 1, 3, 5, 7])
def test_padded_pairs_of_each_replication_are_0_k_2_nets(randomize, k):
    m = 2**k
    s = _padded(spp=4 * m, m=m, seed=k, randomize=randomize)
    assert s.replications == 4
    for p in (0, 9):
        for rep in range(4):
            x = s.samples(np.full(m, p), rep * m + np.arange(m), 7)
            for g in range(3):
                assert lowdisc.t_value(x[:, 2 * g:2 * g + 2], 2, k) == 0, (p, rep, g)


def test_padded_owen_is_the_owen_sampler():
    pixel, index = _grid(9, 32)
    for m in (32, 8):
        a = _padded(spp=32, m=m, seed=4).samples(pixel, index, 11)
        b = samplers.get("owen", spp=32, m=m, seed=4).samples(pixel, index, 11)
        assert np.array_equal(a, b)


def test_padded_fast_owen_is_owen_to_32_digits():
    pixel, index = _grid(9, 32)
    fast = _padded(spp=32, seed=4, randomize="fast-owen").samples(pixel, index, 7)
    owen = _padded(spp=32, seed=4, randomize="owen").samples(pixel, index, 7)
    assert np.array_equal(fast, np.floor(owen * 2**32) / 2**32)
    assert not np.array_equal(fast, owen)


def test_padded_none_is_the_0_2_sequence_reordered():
    # without randomization every pair of every pixel is exactly the first m points of
    # (van der Corput, Sobol' dimension 2), i.e. lowdisc.sobol's first two dimensions
    m = 64
    s = _padded(spp=m, seed=2, randomize="none")
    ref = np.sort(lowdisc.sobol(m, 2).view("f8,f8"), axis=0)
    orders = set()
    for p in range(4):
        x = s.samples(np.full(m, p), np.arange(m), 6)
        for g in range(3):
            pair = np.ascontiguousarray(x[:, 2 * g:2 * g + 2])
            assert np.array_equal(np.sort(pair.view("f8,f8"), axis=0), ref)
            orders.add(tuple(pair[:, 0]))
    assert len(orders) == 12  # a different permutation for each (pixel, pair)


@pytest.mark.parametrize("randomize", RANDOMIZATIONS)
def test_padded_pairs_and_pixels_are_decorrelated(randomize):
    # 256 pixels x 16 samples: correlations between pairs' coordinates, and between the
    # same coordinate of neighbouring pixels, within 5 / sqrt(n) (about 5 standard
    # deviations of a correlation of n independent uniforms; the permutations are what
    # makes them independent: without them pair 0 and pair 1 would be equal, r = 1)
    s = _padded(spp=16, seed=8, randomize=randomize)
    pixel, index = _grid(256, 16)
    x = s.samples(pixel, index, 6)
    c = np.corrcoef(x.T) - np.eye(6)
    assert np.abs(c).max() < 5 / np.sqrt(x.shape[0])
    a, b = x[pixel % 2 == 0], x[pixel % 2 == 1]
    for j in range(6):
        assert abs(np.corrcoef(a[:, j], b[:, j])[0, 1]) < 5 / np.sqrt(a.shape[0])


# --- contract and bad input ----------------------------------------------------------------

def test_registry_and_parameters():
    assert samplers.NAMES[-1] == "sobol-padded"
    assert samplers.parameters("sobol-padded") == {"m": None, "randomize": "owen"}
    assert samplers.get("sobol-padded", spp=16, m=4).replications == 4
    assert "randomize='fast-owen'" in repr(_padded(randomize="fast-owen"))


def test_bad_construction():
    with pytest.raises(ValueError, match="'fastowen' is not a valid randomize"):
        _padded(randomize="fastowen")
    with pytest.raises(ValueError, match="m must divide spp"):
        _padded(spp=16, m=6)
    with pytest.raises(ValueError, match="m must be at most 16"):
        _padded(spp=16, m=32)
