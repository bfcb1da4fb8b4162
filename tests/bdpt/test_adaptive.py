"""Adaptive rendering by RQMC error (bdpt.adaptive): stopping, coverage, bias, input."""

from __future__ import annotations

import numpy as np
import pytest
from bdpt_testing import strategy_scene

import bdpt
from bdpt.adaptive import BLACK_LEVEL, LUMINANCE, look_levels, look_schedule
from bdpt.cli import main
from bdpt.scenes.furnace import expected_radiance

FURNACE = dict(sampler="rqmc-padded", m=4, max_spp=256, width=16, height=16)


def _luminance(img):
    return img @ LUMINANCE


@pytest.fixture(scope="module")
def furnace():
    # the furnace's every pixel has the known value L_e sum rho^k (light tracing on, so
    # splats reach stopped pixels too); 256 pixels at 5 % and 95 %
    return bdpt.render("furnace", target_error=0.05, seed=1, **FURNACE)


def test_looks_come_after_every_round_and_spend_the_rate_late():
    assert look_schedule(4, 8) == (4, 5, 6, 7, 8)
    assert look_schedule(2, 2) == (2,)
    levels = look_levels(look_schedule(4, 32), 0.05)
    # the rates sum to alpha (the union bound over the looks), each in proportion to the
    # square of its replications
    assert levels.sum() == pytest.approx(0.05)
    assert levels[-1] / levels[0] == pytest.approx((32 / 4) ** 2)
    assert np.all(np.diff(levels) > 0)


def test_pixels_stop_at_the_target_or_the_budget(furnace):
    r = furnace
    counts, err = r.sample_count, r.relative_error
    stopped = err <= 0.05
    looks = np.array(r.adaptive["looks"]) * 4
    # a pixel stops at a planned look, within the target; the others take the budget
    assert set(np.unique(counts[stopped])) <= set(looks.tolist())
    assert np.all(counts[~stopped] == 256)
    assert 0.5 < stopped.mean() < 1.0  # the target is reachable, not trivial, here
    assert r.adaptive["samples"] == counts.sum() < 256 * 256
    assert r.adaptive["converged"] == pytest.approx(stopped.mean())
    assert r.spp_done == counts.max() and r.spp == 256


def test_intervals_cover_the_known_value(furnace):
    # Each pixel's interval, Y +- err * max(|Y|, floor), holds the exact luminance with
    # probability >= 95 % (the looks' error rates sum to 5 %; the union bound makes it
    # conservative). Over 256 pixels a share of 95 % has a binomial standard deviation
    # of 1.4 %: at least 95 % - 3 sd = 90.9 % must cover.
    r = furnace
    y = _luminance(r.image)
    truth = float(expected_radiance() @ LUMINANCE)
    floor = BLACK_LEVEL * y.mean()
    half = r.relative_error * np.maximum(np.abs(y), floor)
    assert np.mean(np.abs(y - truth) <= half) >= 0.909


def test_the_image_is_unbiased(furnace):
    # The mean over 256 pixels, per channel, within 5 of its standard errors (from the
    # per-pixel replications) of the exact value: a bias from stopping on the same data
    # would have to exceed the noise to fail (5 sd: pixels share light subpaths through
    # their splats, which the per-pixel errors do not see, so not 4)
    r = furnace
    se = np.sqrt(np.sum(r.stderr**2, axis=(0, 1))) / r.image[..., 0].size
    z = (r.image.mean(axis=(0, 1)) - expected_radiance()) / se
    assert np.all(np.abs(z) < 5), z


def test_bright_and_dim_regions_against_a_long_uniform_render():
    # A lamp seen directly (bright, nearly noiseless) above a dim floor: the adaptive
    # image agrees with a uniform render of 16x the samples in its mean (z-test), the
    # lamp's pixels stop at the first look while the floor's take more, and the reported
    # intervals cover the long render's values as often as promised (the long render's
    # own noise counted in: its se is a quarter of the adaptive one's at most)
    scene = strategy_scene(12, 12)
    a = bdpt.render(scene, sampler="owen", m=8, max_spp=512, target_error=0.1, seed=3)
    u = bdpt.render(scene, sampler="owen", m=8, spp=4096, seed=4)
    z = (a.image.mean(axis=(0, 1)) - u.image.mean(axis=(0, 1))) / np.sqrt(
        (np.sum(a.stderr**2, axis=(0, 1)) + np.sum(u.stderr**2, axis=(0, 1))) / 144**2)
    assert np.all(np.abs(z) < 5), z
    y, yu = _luminance(a.image), _luminance(u.image)
    counts = a.sample_count
    lamp, lit = yu > 0.5, (yu > 0.02) & (yu < 0.2)  # 8 lamp pixels, ~50 of floor and ball
    assert lamp.sum() >= 6 and lit.sum() >= 30
    assert counts[lamp].mean() < 0.5 * counts[lit].mean()
    floor = BLACK_LEVEL * y.mean()
    half = a.relative_error * np.maximum(np.abs(y), floor)
    se_u = _luminance(u.stderr**2) ** 0.5
    assert np.mean(np.abs(y - yu) <= half + 2 * se_u) >= 0.9


def test_same_seed_same_image_and_counts_on_one_and_two_threads():
    runs = [bdpt.render("furnace", target_error=0.1, seed=7, threads=t, batch_size=b,
                        **{**FURNACE, "width": 8, "height": 6})
            for t, b in ((1, None), (2, None), (2, 33))]
    for r in runs[1:]:
        np.testing.assert_array_equal(r.image, runs[0].image)
        np.testing.assert_array_equal(r.sample_count, runs[0].sample_count)
        np.testing.assert_array_equal(r.relative_error, runs[0].relative_error)
    other = bdpt.render("furnace", target_error=0.1, seed=8,
                        **{**FURNACE, "width": 8, "height": 6})
    assert not np.array_equal(other.image, runs[0].image)


def test_a_time_limit_keeps_the_rounds_done():
    # a limit already passed: the first round is finished (an image), then the render
    # stops, every pixel with one replication and no error estimate
    r = bdpt.render("furnace", target_error=0.05, time_limit=1e-9, **FURNACE)
    assert r.time_limit_reached and r.adaptive["rounds"] == 1
    assert np.all(r.sample_count == 4) and r.stderr is None


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    (dict(target_error=0.0), ValueError, "target_error must lie strictly between 0 and 1"),
    (dict(target_error=1.0), ValueError, "target_error must lie strictly between 0 and 1"),
    (dict(target_error=float("nan")), ValueError, "strictly between 0 and 1"),
    (dict(target_error="5%"), TypeError, "target_error must be a number"),
    (dict(target_error=True), TypeError, "target_error must be a number"),
    (dict(target_error=0.05, confidence=1.5), ValueError, "confidence must lie strictly"),
    (dict(target_error=0.05, min_spp=128, max_spp=64), ValueError,
     r"max_spp \(64\) is below min_spp \(128\)"),
    (dict(target_error=0.05, min_spp=4), ValueError, "at least two replications"),
    (dict(target_error=0.05, min_spp=10), ValueError, "multiple of the sampler's"),
    (dict(target_error=0.05, spp=64, max_spp=128), ValueError, "max_spp"),
    (dict(max_spp=64), ValueError, "pass target_error too"),
    (dict(stopping="half-buffer"), ValueError, "pass target_error too"),
])
def test_bad_adaptive_arguments_are_refused(kwargs, error, match):
    # a uniform render (no target_error) given an adaptive render's arguments, or an
    # adaptive one given bad ones
    base = FURNACE if "target_error" in kwargs else {
        k: v for k, v in FURNACE.items() if k != "max_spp"}
    args = {**base, **kwargs}
    with pytest.raises(error, match=match):
        bdpt.render("furnace", **args)


def test_a_sampler_without_replications_names_those_with():
    with pytest.raises(ValueError, match=r"sampler 'owen' has 1\. Samplers with "
                                         r"replications: mc, .*rqmc-padded"):
        bdpt.render("furnace", sampler="owen", target_error=0.05, width=4, height=4)


def test_the_command_line(tmp_path, capsys):
    out, counts = tmp_path / "a.exr", tmp_path / "n.npy"
    code = main(["render", "furnace", "--sampler", "rqmc-padded", "-P", "m=4",
                 "--target-error", "0.1", "--max-spp", "64", "--width", "6", "--height",
                 "4", "--out", str(out), "--samples", str(counts), "-q"])
    assert code == 0
    n = np.load(counts)
    assert n.shape == (4, 6) and n.min() >= 16 and n.max() <= 64
    import OpenEXR

    with OpenEXR.File(str(out)) as f:
        ch = f.channels()
        assert {"RGB", "stderr", "samples", "error"} <= set(ch)
        np.testing.assert_array_equal(np.asarray(ch["samples"].pixels), n)
    capsys.readouterr()
    assert main(["render", "furnace", "--target-error", "2", "--out", str(out)]) == 2
    assert "--target-error must be a number strictly between 0 and 1; got '2'" in \
        capsys.readouterr().err
    assert main(["render", "furnace", "--max-spp", "8", "--out", str(out)]) == 2
    assert "--max-spp set an adaptive render" in capsys.readouterr().err


def test_the_half_buffer_heuristic_stops_on_its_threshold():
    # Blender Cycles' rule: no interval, a threshold on the half-buffer difference; a
    # larger threshold stops more pixels sooner
    runs = [bdpt.render("furnace", target_error=t, stopping="half-buffer", seed=2,
                        **{**FURNACE, "width": 8, "height": 8}) for t in (0.003, 0.03)]
    assert runs[0].adaptive["stopping"] == "half-buffer"
    assert runs[0].adaptive["samples"] > runs[1].adaptive["samples"]
    for r, t in zip(runs, (0.003, 0.03), strict=True):
        stopped = r.sample_count < 256
        assert np.all(r.relative_error[stopped] < t)
    with pytest.raises(ValueError, match="stopping must be one of 'interval', 'half-buffer'"):
        bdpt.render("furnace", target_error=0.1, stopping="cycles", **FURNACE)
