"""Every lowdisc sampler drives the renderer to the same image as Monte Carlo.

The furnace's exact pixel values are known (L_e Σ_{k<kmax} ρ^k), so each sampler's
render is checked against them per pixel. A sampler with replications has its own
standard error; a deterministic one (r = 1) is held to Monte Carlo's standard error at the
same sample count, an upper bound on the error of any sampler at least as good as random
sampling, and its error must shrink as samples are added.

``lss`` is checked without light tracing, the setting the paper uses it in (its office
scene): its 2-D groups permute one fixed Hammersley set per pixel, so every pixel's light
subpaths start from the same spp light points, and the splats of all pixels pile onto
the same few image positions (the aliasing of eye connection techniques the paper warns
of, Sec. 3.1); with t = 1 its error is several times Monte Carlo's at these counts.
"""

from __future__ import annotations

import numpy as np
import pytest
from bdpt_testing import assert_agree, sidak_threshold

import bdpt
import lowdisc
from bdpt.scenes.furnace import expected_radiance

KMAX = 3
SPP = 256


def _params(name):
    """m = 16 samples per replication where the sampler has replications."""
    return {"m": 16} if "m" in lowdisc.samplers.parameters(name) else {}


@pytest.fixture(scope="module")
def mc():
    return bdpt.render("furnace", spp=SPP, width=8, height=8, kmax=KMAX, seed=1)


@pytest.fixture(scope="module")
def mc_no_lt():
    return bdpt.render("furnace", spp=SPP, width=8, height=8, kmax=KMAX, seed=1,
                       light_tracing=False)


@pytest.mark.parametrize("name", [n for n in lowdisc.samplers.NAMES if n != "mc"])
def test_sampler_converges_to_the_closed_form_like_mc(name, mc, mc_no_lt):
    exact = np.broadcast_to(expected_radiance(KMAX), mc.image.shape)
    params = _params(name)
    lt = name != "lss"
    r = bdpt.render("furnace", sampler=name, spp=SPP, width=8, height=8, kmax=KMAX, seed=2,
                    light_tracing=lt, **params)
    assert r.invalid == 0
    se = r.stderr if r.stderr is not None else (mc if lt else mc_no_lt).stderr
    assert_agree(r.image, se, exact, 0.0, what=f"{name} vs the closed form")
    # more samples, smaller error (RMSE over the image, at 1/16 of the samples)
    small = bdpt.render("furnace", sampler=name, spp=SPP // 16, width=8, height=8, kmax=KMAX,
                        seed=2, light_tracing=lt, **params)
    err = np.sqrt(np.mean((r.image - exact) ** 2))
    err_small = np.sqrt(np.mean((small.image - exact) ** 2))
    assert err < err_small, (name, err, err_small)


def test_mc_itself_matches_the_closed_form(mc):
    exact = np.broadcast_to(expected_radiance(KMAX), mc.image.shape)
    assert_agree(mc.image, mc.stderr, exact, 0.0, what="mc vs the closed form")
    assert sidak_threshold(mc.image.size) > 4
