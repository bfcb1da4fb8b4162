"""The adaptive study: rendering each pixel until its RQMC error is known to be small.

For each scene and seed, against the grid's master image, with the paper's padded
replications (``rqmc-padded``, m = 16):

- *interval*: :func:`bdpt.render` with ``target_error`` (:mod:`bdpt.adaptive`): samples
  spent, the per-pixel relative error to the master (median and 95th percentile), and the
  *coverage*, the share of pixels whose master value lies inside the 95 % interval the
  render reported for them (the master's own noise counts against it, so the share is, if
  anything, low);
- *uniform*: the same sampler at every power-of-two spp up to the budget, whose 95th
  percentile error, interpolated in log-log, says what spp a uniform render needs to
  match the adaptive one's;
- *half-buffer*: the heuristic of Blender Cycles (``stopping="half-buffer"``) at a few
  thresholds, interpolated to the adaptive render's spend: the error it reaches there,
  with no coverage claimed;
- *the bound*: what an allocation holding every pixel to one relative error within the
  same ``min_spp`` and budget (what a stopping rule aims at, here by an oracle that knew
  every pixel's variance) could save at best (:func:`allocation_bound`), from the
  per-pixel variances of the uniform render at the budget. It tells how much of a
  target for the savings the scene allows a stopping rule at all.

The relative error of a pixel is ``|Y - Y_master| / max(Y_master, floor)`` in luminance,
with the renderer's floor (:data:`bdpt.adaptive.BLACK_LEVEL` times the master's mean).
"""

from __future__ import annotations

import math

import numpy as np

from .grid import SamplerVariant, Task

__all__ = ["SAMPLER", "adaptive_tasks", "adaptive_task", "allocation_bound",
           "allocation_saving", "analyse_adaptive"]

#: The sampler of the study: the paper's padded replications of 16 points.
SAMPLER = SamplerVariant.of("rqmc-padded", m=16)


def adaptive_params(scene, mode, target, n, seed, size, code, master, min_spp,
                    budget) -> dict:
    """The params of one task of the study (``mode``: interval, half-buffer, uniform;
    ``n``: the budget, or a uniform render's spp)."""
    from .grid import SCENE_SETTINGS

    s = SCENE_SETTINGS[scene]
    return {"scene": scene, "sampler": SAMPLER.name, "sampler_params": SAMPLER.kwargs,
            "mode": mode, "target": None if target is None else float(target),
            "n": int(n), "min_spp": int(min_spp), "budget": int(budget), "seed": int(seed),
            "width": int(size[0]), "height": int(size[1]), "kmax": s["kmax"],
            "light_tracing": s["light_tracing"], "code": code, "master": master}


def adaptive_tasks(setting, scenes, code, grid_master) -> list[Task]:
    """Every task of the study for ``setting`` (none when it has no adaptive seeds)."""
    from .grid import resolution

    out = []
    m = SAMPLER.m
    for scene in scenes:
        size = resolution(scene, setting)
        budget = setting.adaptive_max_spp
        for seed in range(setting.adaptive_seeds):
            runs = [("interval", setting.adaptive_target, budget)]
            runs += [("half-buffer", t, budget) for t in setting.adaptive_thresholds]
            n = 2 * m
            while n <= budget:
                runs.append(("uniform", None, n))
                n *= 2
            for mode, target, n in runs:
                p = adaptive_params(scene, mode, target, n, seed, size, code,
                                    grid_master[scene], min(4 * m, budget), budget)
                label = f"{scene}-{mode}-{'' if target is None else f't{target:g}-'}n{n}-s{seed}"
                out.append(Task("adaptive", p, label=label,
                                cost=n * size[0] * size[1] * p["kmax"]))
    return out


def adaptive_task(params: dict, master: dict) -> dict:
    """Run one render of the study and measure it against ``master`` (see the module
    docstring)."""
    import time

    from bdpt.adaptive import BLACK_LEVEL, LUMINANCE

    from .tasks import _check_code, _render

    _check_code(params)
    c0 = time.process_time()
    p = dict(params)
    if p["mode"] == "uniform":
        res = _render(p)
        samples = res.spp_done * p["width"] * p["height"]
        rel_err = None
    else:  # n is the budget
        res = _render(p, target_error=p["target"], max_spp=p["n"], min_spp=p["min_spp"],
                      stopping=p["mode"])
        samples = int(res.sample_count.sum())
        rel_err = res.relative_error
    y = np.asarray(res.image, np.float64) @ LUMINANCE
    ym = np.asarray(master["mean"], np.float64) @ LUMINANCE
    floor = BLACK_LEVEL * abs(float(ym.mean()))
    rel = np.abs(y - ym) / np.maximum(np.abs(ym), floor)
    out = {"samples": samples, "mean_spp": samples / (p["width"] * p["height"]),
           "rel_median": float(np.median(rel)), "rel_p95": float(np.quantile(rel, 0.95))}
    if p["mode"] == "uniform" and p["n"] == p["budget"] and res.stderr is not None:
        # per-sample relative variance of each pixel's luminance; sum_k w_k se_k bounds
        # the luminance's standard error from above (the channels' covariance is not kept)
        se = np.nan_to_num(np.asarray(res.stderr, np.float64)) @ LUMINANCE
        relvar = p["n"] * (se / np.maximum(np.abs(ym), floor)) ** 2
        out["bound"] = allocation_bound(relvar.ravel(), p["min_spp"], p["budget"])
    if rel_err is not None and p["mode"] == "interval":
        half = rel_err * np.maximum(np.abs(y), BLACK_LEVEL * abs(float(y.mean())))
        out["coverage"] = float(np.mean(np.abs(y - ym) <= half))
        out["converged"] = float(res.adaptive["converged"])
    # the image mean against the master's: the difference and its standard error (the
    # render's from its replications, plus the master's)
    img = np.asarray(res.image, np.float64)
    diff = img.mean(axis=(0, 1)) - np.asarray(master["mean"]).mean(axis=(0, 1))
    n_px = img.shape[0] * img.shape[1]
    var = np.asarray(master["var"]).sum(axis=(0, 1)) / n_px**2
    if res.stderr is not None:
        var = var + np.nansum(np.asarray(res.stderr) ** 2, axis=(0, 1)) / n_px**2
    out["bias_z"] = [float(d / math.sqrt(v)) if v > 0 else 0.0 for d, v in zip(diff, var,
                                                                                 strict=True)]
    return {"result": out, "timing": {"seconds": float(res.seconds),
                                      "cpu": time.process_time() - c0}}



def _p95(relvar, n) -> float:
    """The 95th percentile over pixels of relative errors ``sqrt(relvar / n) |Z|`` with
    Z standard normal, one per pixel: the q at which the pixels' mean probability of an
    error below q, ``mean(erf(q sqrt(n / relvar / 2)))``, is 0.95 (by bisection)."""
    from scipy.special import erf

    scale = np.sqrt(relvar / n)
    lo, hi = 0.0, 4.0 * float(scale.max())
    for _ in range(50):  # to 2**-50 of the bracket: far below any difference reported
        q = 0.5 * (lo + hi)
        with np.errstate(divide="ignore"):
            share = np.mean(np.where(scale > 0, erf(q / (scale * math.sqrt(2.0))), 1.0))
        lo, hi = (q, hi) if share < 0.95 else (lo, q)
    return hi


def allocation_bound(relvar, min_spp: int, max_spp: int) -> dict:
    """The largest share of samples an allocation of ``min_spp`` to ``max_spp`` samples
    that holds every pixel to one relative error saves against a uniform render at equal
    95th-percentile error, for pixels of per-sample relative variances ``relvar`` known
    exactly.

    The allocations hold every pixel to one relative standard error ε
    (``n_i = relvar_i / ε²``, clipped to the bounds: what a stopping rule that knew the
    variances would do), over ε on a fine geometric grid; each pixel's error is normal.
    (An allocation that gave up on the noisiest pixels could do better on the 95th
    percentile, but no renderer should.)
    A uniform render of n samples has the 95th percentile :func:`_p95` ``(relvar, n)``,
    which falls as n^-1/2, so the n it needs for the allocation's error is closed-form.

    Returns ``{"saved", "spp", "p95"}`` at the best ε: the share saved, the allocation's
    mean spp and its 95th-percentile error.

    Examples
    --------
    Pixels that are all alike leave nothing to save:

    >>> b = allocation_bound(np.full(100, 0.5), 32, 512)
    >>> abs(b["saved"]) < 1e-6
    True
    """
    relvar = np.asarray(relvar, np.float64)
    relvar = relvar[np.isfinite(relvar)]
    if relvar.size == 0 or not relvar.max() > 0:
        return {"saved": 0.0, "spp": float(min_spp), "p95": 0.0}
    q1 = _p95(relvar, 1.0)
    pos = relvar[relvar > 0]
    # from every pixel at max_spp to every pixel at min_spp
    eps = np.geomspace(math.sqrt(pos.min() / max_spp), math.sqrt(pos.max() / min_spp), 120)
    return max((allocation_saving(relvar, e, min_spp, max_spp, q1) for e in eps),
               key=lambda b: b["saved"])


def allocation_saving(relvar, eps: float, min_spp, max_spp, q1=None) -> dict:
    """The samples saved (``{"saved", "spp", "p95"}``) by the allocation that holds every
    pixel to the relative standard error ``eps`` within ``min_spp`` to ``max_spp``, against
    a uniform render at equal 95th-percentile error (see :func:`allocation_bound`; ``q1``:
    the uniform render's p95 at one sample, ``_p95(relvar, 1)``, if known)."""
    relvar = np.asarray(relvar, np.float64)
    q1 = _p95(relvar, 1.0) if q1 is None else q1  # a uniform render's p95 at n: q1/sqrt(n)
    n = np.clip(relvar / eps**2, min_spp, max_spp)
    q = _p95(relvar, n)
    return {"saved": 1.0 - float(n.mean()) / (q1 / q) ** 2, "spp": float(n.mean()), "p95": q}


def collect_adaptive(store, tasks) -> list[dict]:
    """Flat records (scene, mode, target, n, seed, samples, errors, ...) of the stored
    tasks of the study."""
    out = []
    for t in tasks:
        rec = store.load(t)
        p = rec["params"]
        out.append({"scene": p["scene"], "mode": p["mode"], "target": p["target"],
                     "n": p["n"], "seed": p["seed"], "min_spp": p["min_spp"],
                     **rec["result"]})
    return out


def _extrapolated(x, xs, ys) -> tuple[float, bool]:
    """y at x on the piecewise-linear curve (xs ascending, ys), extended past its ends
    along its end segments; and whether x lies outside [xs[0], xs[-1]]."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    if xs.size == 1:
        return float(ys[0]), x != xs[0]
    if x < xs[0]:
        i = 0
    elif x > xs[-1]:
        i = xs.size - 2
    else:
        return float(np.interp(x, xs, ys)), False
    slope = (ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i])
    return float(ys[i] + slope * (x - xs[i])), True


def _mean(rs, field):
    vals = [r[field] for r in rs if r.get(field) is not None]
    return float(np.mean(vals)) if vals else float("nan")


def analyse_adaptive(records) -> dict:
    """Per scene, over the seeds: the interval rule's spend, errors and coverage; the
    uniform spp reaching its 95th-percentile error (log-log interpolation over the
    uniform renders) and the share of samples saved; the half-buffer heuristic's
    95th-percentile error at the same spend; the mean image's bias (z over the seeds)."""
    out = {}
    for scene in dict.fromkeys(r["scene"] for r in records):
        rs = [r for r in records if r["scene"] == scene]
        iv = [r for r in rs if r["mode"] == "interval"]
        if not iv:
            continue
        a = {"seeds": len(iv), "spp": _mean(iv, "mean_spp"), "p95": _mean(iv, "rel_p95"),
             "median": _mean(iv, "rel_median"), "coverage": _mean(iv, "coverage"),
             "converged": _mean(iv, "converged"), "target": iv[0]["target"],
             "budget": iv[0]["n"], "min_spp": iv[0].get("min_spp")}
        z = np.array([r["bias_z"] for r in iv])  # (seeds, 3)
        a["bias_z"] = (z.mean(axis=0) * math.sqrt(len(iv))).tolist()
        ns = sorted({r["n"] for r in rs if r["mode"] == "uniform"})
        if ns:
            p95 = [_mean([r for r in rs if r["mode"] == "uniform" and r["n"] == n],
                         "rel_p95") for n in ns]
            a["uniform"] = list(zip(ns, p95, strict=True))
            # the error falls with n: interpolate log n at log error (ascending errors)
            order = np.argsort(p95)
            logn, extra = _extrapolated(math.log(a["p95"]), np.log(np.array(p95)[order]),
                                        np.log(np.array(ns, float)[order]))
            a["uniform_spp"], a["uniform_extrapolated"] = math.exp(logn), extra
            a["saved"] = 1.0 - a["spp"] / a["uniform_spp"]
        bounds = [r["bound"] for r in rs if r["mode"] == "uniform" and r.get("bound")]
        if bounds:
            a["bound_saved"] = float(np.mean([b["saved"] for b in bounds]))
            a["bound_p95"] = float(np.mean([b["p95"] for b in bounds]))
        hb = sorted({r["target"] for r in rs if r["mode"] == "half-buffer"})
        if hb:
            pts = sorted((_mean([r for r in rs if r["mode"] == "half-buffer"
                                 and r["target"] == t], "mean_spp"),
                          _mean([r for r in rs if r["mode"] == "half-buffer"
                                 and r["target"] == t], "rel_p95"), t) for t in hb)
            a["half_buffer"] = pts
            logp, extra = _extrapolated(math.log(a["spp"]), np.log([p[0] for p in pts]),
                                        np.log([p[1] for p in pts]))
            a["half_buffer_p95"], a["half_buffer_extrapolated"] = math.exp(logp), extra
        out[scene] = a
    return out


def report_lines(analysis: dict) -> list[str]:
    """The report's section on the study (empty without results)."""
    if not analysis:
        return []
    a0 = next(iter(analysis.values()))
    lines = [
        "## Adaptive rendering (beyond the paper)", "",
        f"The paper's padded replications (`{SAMPLER.label}`) rendered adaptively "
        f"(`bdpt.render(target_error={a0['target']:g})`, 95 % intervals valid over the "
        f"looks, budget {a0['budget']} spp): each pixel takes replications until its "
        "interval is within the target. Errors are per-pixel relative errors of luminance "
        "to the master, the uniform spp for equal error is interpolated (log–log) between "
        "uniform renders of the same sampler, and the half-buffer heuristic of Blender "
        "Cycles is read at the adaptive render's spend. Means over the seeds; coverage is "
        "the share of pixels whose master value lies inside their reported interval.", "",
        "| scene | seeds | adaptive spp (mean) | error p95 | error median | uniform spp "
        "for equal p95 | samples saved | best possible | coverage | converged | half-buffer "
        "p95 at equal spend | bias of the mean (z, RGB) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for scene, a in analysis.items():
        uni = (f"{a['uniform_spp']:.0f}" + (" (extrap.)" if a["uniform_extrapolated"] else "")
               if "uniform_spp" in a else "—")
        saved = f"{100 * a['saved']:.0f} %" if "saved" in a else "—"
        bound = f"{100 * a['bound_saved']:.0f} %" if "bound_saved" in a else "—"
        hb = (f"{100 * a['half_buffer_p95']:.1f} %"
              + (" (extrap.)" if a["half_buffer_extrapolated"] else "")
              if "half_buffer_p95" in a else "—")
        z = ", ".join(f"{v:+.1f}" for v in a["bias_z"])
        lines.append(f"| {scene} | {a['seeds']} | {a['spp']:.1f} | {100 * a['p95']:.1f} % | "
                     f"{100 * a['median']:.1f} % | {uni} | {saved} | {bound} | "
                     f"{100 * a['coverage']:.1f} % | {100 * a['converged']:.0f} % | {hb} | "
                     f"{z} |")
    lines.append("")
    for scene, a in analysis.items():
        txt = (f"**{scene}.** The 95 % intervals held the master's value in "
               f"{100 * a['coverage']:.1f} % of the pixels over {a['seeds']} seeds")
        txt += (" (at least the 93 % asked for)." if a["coverage"] >= 0.93 else
                ", below the 93 % asked for.")
        if "saved" in a:
            txt += (f" For the same 95th-percentile error a uniform render needs "
                    f"{a['uniform_spp']:.0f} spp against the adaptive mean of {a['spp']:.1f}: "
                    + (f"{100 * a['saved']:.0f} % of the samples saved."
                       if a["saved"] >= 0 else
                       f"the adaptive render spends {100 * -a['saved']:.0f} % more (its "
                       "worst pixels, which set the 95th percentile, take the budget either "
                       "way)."))
        if "bound_saved" in a:
            txt += (f" Holding every pixel to one relative error with {a['min_spp']}–"
                    f"{a['budget']} spp could save at most about "
                    f"{100 * a['bound_saved']:.0f} % here (at a 95th-percentile error of "
                    f"{100 * a['bound_p95']:.1f} %), even knowing every pixel's variance "
                    "(from the uniform render at the budget): the spread of the pixels' "
                    "relative variances, not the stopping rule, sets that.")
        if "half_buffer_p95" in a:
            # a tenth apart or more counts as a difference: the p95 of 8 seeds moves by a
            # few per cent from seed to seed
            ratio = a["half_buffer_p95"] / a["p95"]
            verdict = ("the interval rule spends its samples better" if ratio > 1.1 else
                       "the heuristic spends them better" if ratio < 1 / 1.1 else
                       "the two spend them about equally well")
            txt += (f" At the same spend the half-buffer heuristic reaches a 95th-percentile "
                    f"error of {100 * a['half_buffer_p95']:.1f} % against "
                    f"{100 * a['p95']:.1f} %: {verdict}, and only the interval rule says "
                    "how far each pixel can be off.")
        zmax = max(abs(v) for v in a["bias_z"])
        txt += (f" The mean image is within {zmax:.1f} standard errors of the master's "
                + ("(no bias beyond the noise)." if zmax < 3 else "— a bias beyond the noise."))
        lines += [txt, ""]
    return lines
