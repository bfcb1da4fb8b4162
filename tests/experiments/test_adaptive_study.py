"""The adaptive study of the experiments: its tasks, its analysis and its report section."""

import math

import numpy as np
import pytest

from bdpt.experiments.adaptive import (
    SAMPLER,
    _extrapolated,
    _p95,
    adaptive_tasks,
    allocation_bound,
    allocation_saving,
    analyse_adaptive,
    report_lines,
)
from bdpt.experiments.grid import SamplerVariant, Setting
from bdpt.experiments.pipeline import reproduce


def _setting(**kw):
    return Setting("tiny", width=6, height=4, n_max=4, seeds=1, master_spp=64,
                   master_replications=4, scenes=("office",),
                   variants=(SamplerVariant.of("mc"), SAMPLER), figure_spp=16,
                   adaptive_seeds=2, adaptive_target=0.2, adaptive_max_spp=64,
                   adaptive_thresholds=(0.05,), **kw)


def test_tasks_cover_every_mode_seed_and_uniform_spp():
    tasks = adaptive_tasks(_setting(), ("office",), "code", {"office": "master-key"})
    modes = [(t.params["mode"], t.params["n"], t.params["seed"]) for t in tasks]
    # per seed: the interval rule and one threshold at the budget, uniform at 32 and 64
    assert sorted(modes) == sorted(
        (m, n, s) for s in (0, 1)
        for m, n in (("interval", 64), ("half-buffer", 64), ("uniform", 32), ("uniform", 64)))
    assert len({t.key for t in tasks}) == len(tasks)
    assert all(t.params["master"] == "master-key" and t.params["min_spp"] == 64
               for t in tasks)


def test_extrapolated_follows_the_end_segments():
    assert _extrapolated(1.5, [1, 2, 4], [10, 20, 30]) == (15.0, False)
    assert _extrapolated(6, [1, 2, 4], [10, 20, 30]) == (40.0, True)
    assert _extrapolated(0, [1, 2, 4], [10, 20, 30]) == (0.0, True)


def _records(spp_adaptive, p95_adaptive):
    # uniform renders whose 95th-percentile error falls exactly as n^-1/2 from 0.2 at
    # n = 32, and a half-buffer run at two thresholds
    out = []
    for seed in range(4):
        out.append(dict(scene="office", mode="interval", target=0.05, n=1024, seed=seed,
                        min_spp=64,
                        mean_spp=spp_adaptive, rel_p95=p95_adaptive, rel_median=0.01,
                        coverage=0.96, converged=0.9, bias_z=[0.5, -0.5, 0.0]))
        for n in (32, 128, 512):
            out.append(dict(scene="office", mode="uniform", target=None, n=n, seed=seed,
                            mean_spp=n, rel_p95=0.2 * math.sqrt(32 / n), rel_median=0.01,
                            bias_z=[0, 0, 0]))
        # the bound, as the uniform render at the budget records it (seeds 0.3 and 0.4)
        out[-1]["bound"] = {"saved": 0.3 + 0.1 * (seed % 2), "spp": 300.0, "p95": 0.04}
        for t, spp, p95 in ((0.01, 100, 0.1), (0.003, 400, 0.05)):
            out.append(dict(scene="office", mode="half-buffer", target=t, n=1024, seed=seed,
                            mean_spp=spp, rel_p95=p95, rel_median=0.01, converged=0.5,
                            bias_z=[0, 0, 0]))
    return out


def test_analysis_reads_the_uniform_spp_for_equal_error():
    # the adaptive render reaches p95 = 0.05 with 200 spp; the uniform curve reaches it
    # at n = 32 (0.2 / 0.05)^2 = 512: 1 - 200 / 512 of the samples saved
    a = analyse_adaptive(_records(200.0, 0.05))["office"]
    assert a["uniform_spp"] == pytest.approx(512, rel=1e-9)
    assert not a["uniform_extrapolated"]
    assert a["saved"] == pytest.approx(1 - 200 / 512)
    # half-buffer at 200 spp: between (100, 0.1) and (400, 0.05) in log-log
    assert a["half_buffer_p95"] == pytest.approx(0.1 * (200 / 100) ** (math.log(0.5) /
                                                                       math.log(4)))
    assert a["coverage"] == pytest.approx(0.96) and a["seeds"] == 4
    # four seeds of z = +0.5: the mean's z is 0.5 * sqrt(4)
    assert a["bias_z"] == pytest.approx([1.0, -1.0, 0.0])
    text = "\n".join(report_lines({"office": a}))
    assert "| office | 4 | 200.0 | 5.0 % |" in text and "61 %" in text
    assert "at least the 93 % asked for" in text
    assert "61 % of the samples saved" in text
    # the bound: the mean over the seeds, in the table and in words
    assert a["bound_saved"] == pytest.approx(0.35) and a["bound_p95"] == pytest.approx(0.04)
    assert "| 61 % | 35 % |" in text and "could save at most about 35 %" in text
    assert "the interval rule spends its samples better" in text  # 7.1 % against 5.0 %
    # more samples than uniform for the same error is said so, not as a negative saving
    worse = analyse_adaptive(_records(1000.0, 0.05))
    assert "the adaptive render spends 95 % more" in "\n".join(report_lines(worse))


def test_the_study_runs_in_the_pipeline(tmp_path, client):
    setting = _setting()
    run = reproduce(setting, tmp_path / "out", client=client, progress=False, log=None)
    assert len(run.plan.adaptive) == 8
    text = run.report.read_text()
    assert "## Adaptive rendering (beyond the paper)" in text
    row = next(line for line in text.splitlines() if line.startswith("| office | 2 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert 16 <= float(cells[2]) <= 64  # adaptive spp between min_spp and the budget
    best = float(cells[7].rstrip(" %"))  # the bound, from the uniform render at 64 spp
    assert 0 <= best < 100  # at worst every pixel at the budget: uniform, nothing saved
    cov = float(cells[8].rstrip(" %"))
    assert 0 <= cov <= 100 and np.isfinite(cov)



def test_p95_is_the_pooled_quantile_of_the_pixels_errors():
    # independent reference: the 95th percentile of many simulated errors, pooled
    rng = np.random.default_rng(5)
    relvar = rng.gamma(0.5, 2.0, size=50)
    n = rng.integers(16, 512, size=50).astype(float)
    errors = np.sqrt(relvar / n) * np.abs(rng.standard_normal((40_000, 50)))
    # 2 million draws: the empirical quantile is within about 0.3 % of the true one
    assert _p95(relvar, n) == pytest.approx(np.quantile(errors, 0.95), rel=0.01)


def test_an_allocation_without_clipping_saves_the_closed_form():
    from scipy.optimize import brentq
    from scipy.special import erf

    # 90 pixels of relative variance 1 and 10 of 25, bounds too wide to clip: every
    # allocation of one relative error eps has p95 = 1.96 eps and mean spp 3.4 / eps^2,
    # and a uniform render's p95 at n is q1 / sqrt(n), so the saving is the same for
    # every eps: 1 - 3.4 z^2 / q1^2
    relvar = np.r_[np.ones(90), np.full(10, 25.0)]
    z = brentq(lambda q: erf(q / math.sqrt(2)) - 0.95, 1, 3)
    q1 = brentq(lambda q: 0.9 * erf(q / math.sqrt(2)) + 0.1 * erf(q / 5 / math.sqrt(2))
                - 0.95, 1, 20)
    for eps in (0.01, 0.1):
        b = allocation_saving(relvar, eps, 1e-6, 1e9)
        assert b["saved"] == pytest.approx(1 - 3.4 * z**2 / q1**2, rel=1e-6)
        assert b["spp"] == pytest.approx(3.4 / eps**2) and b["p95"] == pytest.approx(z * eps)
    # equal errors everywhere cost more than uniform here (the 10 noisy pixels take
    # 25 times the samples, and the 95th percentile barely looks at them); capping them
    # is what saves, and the bound, the best allocation over eps, finds it
    assert 1 - 3.4 * z**2 / q1**2 < 0
    best = allocation_bound(relvar, 16, 256)
    capped = allocation_saving(relvar, 0.1, 16, 256)  # the noisy pixels at the cap
    assert best["saved"] >= capped["saved"] > 0
    # alike pixels leave nothing to save, whatever the bounds
    assert abs(allocation_bound(np.full(30, 2.0), 16, 256)["saved"]) < 1e-6
