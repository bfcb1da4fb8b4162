"""Extreme and torus discrepancies: brute force, bounds, shift invariance, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import lowdisc
from lowdisc.discrepancy import (
    MAX_EXTREME_POINTS,
    MAX_TORUS_POINTS,
    extreme,
    l2_star,
    star,
    torus,
    wraparound_l2,
)


def _intervals(v, circular):
    """Every candidate interval of one axis: (open?, membership mask, length)."""
    faces = np.unique(np.concatenate([v, [0.0, 1.0]]))
    coords = np.unique(v)
    out = []
    for a in faces:
        for b in faces:
            if a < b:
                out.append((True, (v > a) & (v < b), b - a))
            elif circular:  # the open arc from a through 0 to b
                out.append((True, (v > a) | (v < b), 1 - a + b))
    for a in coords:
        for b in coords:
            if a <= b:
                out.append((False, (v >= a) & (v <= b), b - a))
            elif circular:
                out.append((False, (v >= a) | (v <= b), 1 - a + b))
    return out


def brute(x, circular):
    """Local discrepancy of every box with edges on coordinates (or faces), open boxes
    for volume above count and closed ones for count above volume."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    best = 0.0
    ys = _intervals(x[:, 1], circular)
    for ox, mx, lx in _intervals(x[:, 0], circular):
        for oy, my, ly in ys:
            if ox != oy:
                continue
            c = np.count_nonzero(mx & my)
            best = max(best, lx * ly - c / n if ox else c / n - lx * ly)
    return best


def _draw(rnd, n, dyadic):
    if dyadic:
        return np.array([[rnd.randint(0, 8) / 8 for _ in range(2)] for _ in range(n)])
    return np.array([[rnd.random() for _ in range(2)] for _ in range(n)])


@given(st.integers(1, 8), st.booleans(), st.randoms(use_true_random=False))
def test_match_brute_force(n, dyadic, rnd):
    # The scan evaluates phi_t - phi_s + 1/n, the enumeration w * len - c / n: one value
    # rounded two ways (1e-15 absolute covers it; dyadic points with n a power of two
    # are exact both ways).
    x = _draw(rnd, n, dyadic)
    tol = 0.0 if dyadic and n & (n - 1) == 0 else 1e-15
    assert extreme(x) == pytest.approx(brute(x, False), abs=tol)
    assert torus(x) == pytest.approx(brute(x, True), abs=tol)


@pytest.mark.parametrize("seed", range(4))
def test_match_brute_force_larger(seed):
    rng = np.random.default_rng(seed)
    x = rng.random((14, 2)) if seed % 2 else rng.integers(0, 6, (16, 2)) / 6
    assert extreme(x) == pytest.approx(brute(x, False), abs=1e-15)
    assert torus(x) == pytest.approx(brute(x, True), abs=1e-15)


def test_closed_forms():
    # One point: a closed box shrinking onto it holds all the mass in no volume.
    assert extreme([[0.3, 0.6]]) == 1.0
    assert torus([[0.3, 0.6]]) == 1.0
    # The centered m x m grid: the closed box through the outer points holds all of
    # them in (1 - 1/m)**2, and the torus sees the same grid.
    for m in (2, 4, 8):
        g = (np.arange(m) + 0.5) / m
        x = np.stack(np.meshgrid(g, g), -1).reshape(-1, 2)
        assert extreme(x) == pytest.approx(1 - (1 - 1 / m) ** 2, abs=1e-15)
        assert torus(x) == pytest.approx(extreme(x), abs=1e-15)


@pytest.mark.parametrize("make", [
    lambda: lowdisc.hammersley(128),
    lambda: lowdisc.fibonacci_lattice(11),
    lambda: lowdisc.random_points(100, 2, seed=4),
    lambda: lowdisc.halton(150, 2, scramble="faure"),
])
def test_bounds(make):
    x = make()
    s, e, t = star(x), extreme(x), torus(x)
    n = len(x)
    assert s <= e <= 4 * s  # anchored boxes are boxes; a box is a signed sum of 4
    assert e <= t  # boxes are torus boxes
    assert e >= 1 / n


@given(st.integers(0, 63), st.integers(0, 63))
def test_torus_invariant_under_cranley_patterson(a, b):
    # Dyadic points shifted by a dyadic vector: exact arithmetic, so exactly equal.
    x = lowdisc.hammersley(64)
    y = lowdisc.cranley_patterson(x, [a / 64, b / 64])
    assert torus(y) == torus(x)


def test_torus_invariant_under_any_shift():
    # A general shift rounds every coordinate once: equal to rounding.
    x = lowdisc.fibonacci_lattice(12)
    u = lowdisc.random_points(3, 2, seed=8)
    for shift in u:
        assert torus(lowdisc.cranley_patterson(x, shift)) == pytest.approx(torus(x), abs=1e-14)


def test_extreme_is_not_shift_invariant():
    # The property above is the torus's, not every discrepancy's.
    x = lowdisc.hammersley(16)
    assert extreme(lowdisc.cranley_patterson(x, [0.25, 0.5])) != extreme(x)


def test_invariant_under_permutations():
    rng = np.random.default_rng(2)
    x = lowdisc.halton(120, 2, start=3)
    for f in (extreme, torus):
        ref = f(x)
        assert f(x[rng.permutation(120)]) == ref
        assert f(x[:, ::-1]) == pytest.approx(ref, abs=1e-15)


def test_fibonacci_beats_random_on_the_torus():
    # The paper's point: a lattice is good on the torus; random points are not.
    assert torus(lowdisc.fibonacci_lattice(13)) < 0.5 * torus(lowdisc.random_points(233, 2, seed=0))


def test_batches():
    r = lowdisc.random_shifts(lowdisc.hammersley(32), 3, seed=5)
    assert list(extreme(r)) == [extreme(p) for p in r]
    assert list(torus(r)) == [torus(p) for p in r]


@pytest.mark.parametrize("f,limit,alternative", [
    (extreme, MAX_EXTREME_POINTS, "star"),
    (torus, MAX_TORUS_POINTS, "wraparound_l2"),
])
def test_too_many_points_names_the_alternative(f, limit, alternative):
    with pytest.raises(ValueError, match=f"at most {limit} points, got n = {limit + 1}.*"
                                         f"{alternative}"):
        f(np.full((limit + 1, 2), 0.5))


@pytest.mark.parametrize("f", [extreme, torus])
def test_other_dimension_hint_names_what_works_there(f):
    # The hint for d != 2 must not send the user to another 2-D-only metric; every
    # function it names must accept the same points.
    import re
    x = lowdisc.halton(16, 3)
    with pytest.raises(ValueError) as info:
        f(x)
    named = set(re.findall(r"([a-z_0-9]+)\(x\)", str(info.value)))
    assert named and not named & {"extreme", "torus"}
    for name in named:
        assert 0 < float(getattr(lowdisc.discrepancy, name)(x)) < 1


@pytest.mark.parametrize("f", [extreme, torus])
@pytest.mark.parametrize("bad,err,match", [
    (np.full((4, 3), 0.5), ValueError, "d = 2 exactly; got d = 3"),
    (np.full((4, 1), 0.5), ValueError, "d = 2 exactly; got d = 1"),
    (np.empty((0, 2)), ValueError, "at least 1 point"),
    (np.array([[0.1, np.inf]]), ValueError, "NaN or infinity"),
    (np.array([[0.1, -0.5]]), ValueError, r"\[0, 1\]"),
    (np.array([[0.1, 0.2]], dtype=object), TypeError, "real numbers"),
])
def test_bad_input(f, bad, err, match):
    with pytest.raises(err, match=match):
        f(bad)


@given(st.integers(1, 40), st.integers(0, 2**32 - 1))
def test_l2_norms_below_sup_norms(n, seed):
    # The wrap-around L2 discrepancy is the L2 norm of the local discrepancy over all
    # boxes on the torus (uniform corners), L2-star over anchored boxes; an L2 norm on
    # a probability space is at most the supremum.
    x = lowdisc.random_points(n, 2, seed=seed)
    assert wraparound_l2(x) <= torus(x) * (1 + 1e-12)
    assert l2_star(x) <= star(x) * (1 + 1e-12)
