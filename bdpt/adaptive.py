"""Adaptive rendering: sample each pixel until its RQMC error is known to be small.

The paper's replications give every pixel an honest error estimate (Kollig and Keller
2002, eq. (9)); :func:`bdpt.render` with ``target_error`` spends samples by it. The render
goes in *rounds*: round k traces replication k of the sampler (its ``m`` samples) for the
pixels still *active*. After each round from the ``min_spp``-th sample on (a *look*), a
pixel whose confidence interval is narrow enough stops:

.. math:: t_{R-1,\\,1-\\alpha_j/2}\\;\\frac{s_Y}{\\sqrt{R}}
          \\;\\le\\; \\varepsilon \\max(|\\bar Y|,\\; b\\,\\bar Y_{\\text{image}}),

with R the pixel's replications so far, :math:`\\bar Y` and :math:`s_Y` the mean and
standard deviation of their luminance estimates, :math:`\\varepsilon` = ``target_error``
and the floor :math:`b\\,\\bar Y_{\\text{image}}` (:data:`BLACK_LEVEL` times the mean
luminance of the image so far) keeping near-black pixels from asking for an unbounded
number of samples: their error is measured against that floor instead.

**Repeated looks.** Stopping a pixel at the first narrow interval of many would make a
95 % interval cover less than 95 % of the time. So the looks are planned before the render
(:func:`look_schedule`): after every round from ``min_spp`` to ``max_spp``, so that a pixel
stops within one replication of the samples it needs, and the error rate
:math:`\\alpha = 1 -` ``confidence`` is *spent* over these K looks
(:func:`look_levels`): look j, at :math:`R_j` replications, gets
:math:`\\alpha_j = \\alpha R_j^2 / \\sum_i R_i^2`. By the union bound the probability that
any of a pixel's intervals misses its value — the one at the look where it stops
included — is at most α, however the looks decide (Bonferroni over planned looks; any
split that sums to α would do). The split saves the error rate for the late looks, as
O'Brien and Fleming's boundaries do in group sequential trials: an early look has few
replications, so a pixel that stops there has likely drawn a low variance estimate and
ends less accurate than it claims; with the rate spent evenly (α / K) the renders reached
the same 95th-percentile error with more samples (office, 40 x 30 pixels, budget 512
spp, 8 seeds: 21-22 % of a uniform render's samples saved, against 29-30 % now; even
spending on a √2-spaced grid of looks was the rule before). The first looks need
quantiles far out (a look at 4 of 32 replications has :math:`\\alpha_j \\approx 7
\\cdot 10^{-5}`), so pixels rarely stop there unless their variance is tiny.

**Bias.** The stopping decision and the estimate use the same replications, so the mean
of a pixel that stopped is not exactly unbiased; the tests and the experiments measure
this bias against the noise (it is of the order of the variance of the estimate over
its mean, far below the error reached).

**A heuristic baseline.** ``stopping="half-buffer"`` stops a pixel instead when the
difference between the mean of all its replications and the mean of its even-numbered
ones, :math:`\\sum_c |\\bar I_c - \\bar A_c| / \\sqrt{\\sum_c \\bar I_c}`, falls below
``target_error`` — the rule of Dammertz et al. (2010) that Blender Cycles uses, at the
same looks. It states no confidence; the experiments tune its threshold to the spend of
the interval rule and compare the errors reached.

**Light tracing.** A light-traced (t = 1) contribution lands in any pixel, stopped or
not. The image is split into the pixel's own contributions (its eye samples with every
strategy that keeps them in the pixel) and the splats. The own part of a pixel is the
mean over its own replications. Each round's splats are an unbiased estimate of every
pixel's light-traced part once scaled by the share of light subpaths the round traced
(``P / |active|`` for P pixels): the splat part of a pixel is the total of all rounds'
splats scaled by ``P`` over all light subpaths traced, so a pixel that stopped keeps
receiving, and gaining from, the light subpaths of the pixels still active. The MIS
weights stay those of equal sample counts, which keeps the sum unbiased (they sum to one
per path whatever the counts). The stopping rule sees the round's own part plus its
scaled splats, an estimate of the whole pixel; its variance overstates that of the
final, pooled splat part, so the intervals err on the wide side.

References
----------
.. [1] T. Kollig and A. Keller, "Efficient bidirectional path tracing by randomized
   quasi-Monte Carlo integration", in *Monte Carlo and Quasi-Monte Carlo Methods 2000*,
   Springer 2002, 290-305 (eq. (9), and adaptive sampling as future work).
.. [2] C. Jennison and B. W. Turnbull, *Group Sequential Methods with Applications to
   Clinical Trials*, Chapman & Hall/CRC 2000 (repeated looks at accumulating data; the
   Bonferroni bound over planned looks).
.. [3] P. C. O'Brien and T. R. Fleming, "A multiple testing procedure for clinical
   trials", Biometrics 35 (1979), 549-556 (boundaries that keep the error rate for the
   late looks).
.. [4] H. Dammertz, J. Hanika, A. Keller and H. Lensch, "A hierarchical automatic
   stopping condition for Monte Carlo global illumination", WSCG 2010.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AdaptiveFilm", "BLACK_LEVEL", "LUMINANCE", "STOPPING_RULES", "check_adaptive",
           "look_levels", "look_schedule"]

#: The floor of the relative error's denominator, as a share of the image's mean
#: luminance: a pixel darker than this is held to an absolute error of target_error
#: times BLACK_LEVEL times the image mean.
BLACK_LEVEL = 0.1
#: The stopping rules of an adaptive render: the confidence interval, and the half-buffer
#: heuristic (a baseline).
STOPPING_RULES = ("interval", "half-buffer")
#: Rec. 709 luminance weights of linear RGB, for the stopping rule.
LUMINANCE = np.array([0.2126, 0.7152, 0.0722])


def look_schedule(min_reps: int, max_reps: int) -> tuple[int, ...]:
    """The replication counts at which pixels are looked at: every one from ``min_reps``
    to ``max_reps``.

    >>> look_schedule(4, 8)
    (4, 5, 6, 7, 8)
    """
    return tuple(range(min_reps, max_reps + 1))


def look_levels(looks, alpha: float) -> np.ndarray:
    """The error rate of each look: ``alpha`` spent in proportion to the square of the
    replications at the look (see the module docstring); the rates sum to ``alpha``.

    >>> tuple(round(float(a), 4) for a in look_levels((1, 2, 3), 0.14))
    (0.01, 0.04, 0.09)
    """
    r = np.asarray(looks, np.float64)
    w = r * r
    return alpha * w / w.sum()


def check_adaptive(target_error, confidence, min_spp, max_spp, m: int):
    """Validate the adaptive arguments; return ``(target_error, confidence, min_reps,
    max_reps)`` with the sample counts in whole replications of ``m`` samples."""
    for value, name in ((target_error, "target_error"), (confidence, "confidence")):
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float,
                                                                         np.number)):
            raise TypeError(f"{name} must be a number in (0, 1); got {value!r}")
        if not 0.0 < float(value) < 1.0:
            raise ValueError(f"{name} must lie strictly between 0 and 1; got {value!r}"
                             + (" (a relative error: 0.05 for 5 %)" if name ==
                                "target_error" else ""))
    for value, name in ((min_spp, "min_spp"), (max_spp, "max_spp")):
        if value % m:
            raise ValueError(f"{name} must be a multiple of the sampler's replication size "
                             f"m={m} (the render adds whole replications); got {value}")
    if min_spp < 2 * m:
        raise ValueError(f"min_spp must be at least two replications (2 m = {2 * m}) for a "
                         f"first error estimate; got {min_spp}")
    if max_spp < min_spp:
        raise ValueError(f"max_spp ({max_spp}) is below min_spp ({min_spp}); the render "
                         f"needs min_spp <= max_spp")
    return float(target_error), float(confidence), min_spp // m, max_spp // m


class AdaptiveFilm:
    """Per-pixel replications of an adaptive render (see the module docstring).

    Parameters
    ----------
    width, height : int
    m : int
        Samples per replication (per round).
    """

    def __init__(self, width: int, height: int, m: int) -> None:
        self.width, self.height, self.m = int(width), int(height), int(m)
        P = self.pixels = self.width * self.height
        self.active = np.ones(P, bool)
        self.reps = np.zeros(P, np.int64)
        self.own = np.zeros((P, 3))          # sum of the own contributions
        self.splat = np.zeros((P, 3))        # sum of every round's splats
        self.light_paths = 0                 # light subpaths traced, over all rounds
        self.mean = np.zeros((P, 3))         # Welford over a pixel's replication estimates
        self.m2 = np.zeros((P, 3))
        self.y_mean = np.zeros(P)            # ... of their luminance
        self.y_m2 = np.zeros(P)
        self.error = np.full(P, np.inf)      # relative half-width at the pixel's last look
        self.even = np.zeros((P, 3))         # sum of the even-numbered replications' estimates
        self.rounds = 0

    def commit(self, pixels: np.ndarray, own: np.ndarray, splat: np.ndarray) -> None:
        """Fold a finished round in: ``pixels`` were active, ``own`` and ``splat`` are the
        round's (P, 3) sums of own contributions and of splats."""
        n = pixels.size
        self.splat += splat
        self.light_paths += n * self.m
        # the round's estimate of each active pixel: its own part plus the round's splats,
        # scaled to a full pass's light subpaths
        est = (own[pixels] + splat[pixels] * (self.pixels / n)) / self.m
        self.own[pixels] += own[pixels]
        even = pixels[self.reps[pixels] % 2 == 0]  # replications 0, 2, 4, ... of a pixel
        self.even[even] += est[self.reps[pixels] % 2 == 0]
        r = self.reps[pixels] + 1
        self.reps[pixels] = r
        delta = est - self.mean[pixels]
        self.mean[pixels] += delta / r[:, None]
        self.m2[pixels] += delta * (est - self.mean[pixels])
        y = est @ LUMINANCE
        dy = y - self.y_mean[pixels]
        self.y_mean[pixels] += dy / r
        self.y_m2[pixels] += dy * (y - self.y_mean[pixels])
        self.rounds += 1

    def look(self, level: float, target: float) -> int:
        """Stop the active pixels whose two-sided interval at error rate ``level`` is
        within ``target`` (relative); return how many stopped."""
        idx = np.flatnonzero(self.active & (self.reps >= 2))
        if idx.size == 0:
            return 0
        from scipy import stats  # only here: importing bdpt does not pay for scipy.stats

        r = self.reps[idx]
        se = np.sqrt(self.y_m2[idx] / (r * (r - 1)))
        half = stats.t.isf(level / 2.0, r - 1) * se
        denom = np.maximum(np.abs(self.y_mean[idx]), self._floor())
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = np.where(denom > 0, half / denom, np.where(half > 0, np.inf, 0.0))
        self.error[idx] = rel
        done = rel <= target
        self.active[idx[done]] = False
        return int(done.sum())

    def look_half_buffer(self, threshold: float) -> int:
        """Stop the active pixels whose half-buffer difference (Dammertz et al. 2010, as
        Blender Cycles computes it) is below ``threshold``; return how many stopped."""
        idx = np.flatnonzero(self.active & (self.reps >= 2))
        if idx.size == 0:
            return 0
        mean = self.mean[idx]
        half = self.even[idx] / ((self.reps[idx] + 1) // 2)[:, None]
        diff = np.abs(mean - half).sum(axis=1)
        # Cycles' small constant keeps black pixels from dividing by zero
        err = diff / (1e-4 + np.sqrt(np.maximum(mean.sum(axis=1), 0.0)))
        self.error[idx] = err
        done = err < threshold
        self.active[idx[done]] = False
        return int(done.sum())

    def _floor(self) -> float:
        # BLACK_LEVEL times the mean luminance of the image so far
        return BLACK_LEVEL * abs(float((self.image().reshape(-1, 3) @ LUMINANCE).mean()))

    def image(self) -> np.ndarray:
        """(H, W, 3): each pixel's own mean plus its pooled splats."""
        reps = np.maximum(self.reps, 1)[:, None]
        img = self.own / (reps * self.m)
        if self.light_paths:
            img = img + self.splat * (self.pixels / self.light_paths)
        return img.reshape(self.height, self.width, 3)

    def stderr(self) -> np.ndarray:
        """(H, W, 3) standard error of each pixel's replication mean (NaN below two)."""
        r = self.reps.astype(float)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            se = np.sqrt(self.m2 / (r * (r - 1)))
        se[self.reps < 2] = np.nan
        return se.reshape(self.height, self.width, 3)

    def sample_count(self) -> np.ndarray:
        """(H, W) samples each pixel took."""
        return (self.reps * self.m).reshape(self.height, self.width)

    def relative_standard_error(self) -> np.ndarray:
        """(P,) standard error of the luminance over max(|mean|, floor): what a uniform
        render must reach (it scales as replications**-1/2)."""
        r = np.maximum(self.reps, 2).astype(float)
        se = np.sqrt(self.y_m2 / (r * (r - 1)))
        denom = np.maximum(np.abs(self.y_mean), self._floor())
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(denom > 0, se / denom, 0.0)

    def uniform_samples(self) -> int:
        """Samples a uniform render (every pixel the same replications) needs for every
        pixel to reach the worst pixel's relative standard error here: the errors of
        independent replications scale as R**-1/2, so pixel q needs R_q (e_q / e_worst)²."""
        e = self.relative_standard_error()
        worst = float(e.max())
        if not worst > 0:
            return int(self.reps.min()) * self.m * self.pixels
        need = np.ceil(self.reps * (e / worst) ** 2 - 1e-9).max()
        return int(max(need, 1)) * self.m * self.pixels
