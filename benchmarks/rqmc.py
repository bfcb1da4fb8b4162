"""RQMC quality and sampler speed: convergence rates, interval coverage, throughput.

Four tables, each also written to ``benchmarks/results/``:

1. ``rqmc_rates`` — RMSE against n for MC, LHS, QMC (Faure-scrambled Halton, one
   deterministic set, so its "RMSE" is its absolute error), RQMC-CP (Cranley–Patterson
   shifted Faure-scrambled Hammersley), padded replications (2-D Hammersley), LSS
   (Latin supercube of 2-D Hammersley blocks, permuted once, then shifted) and Owen
   (Owen-scrambled Hammersley), on integrands with known values: a smooth product, four
   Genz families and a discontinuous one; with the least-squares convergence exponent of
   each method (RMSE ~ n^-rate over n = 2^6 .. 2^max). The target: Owen near 1.5 on the
   smooth 2-D integrand, CP near 1, MC 0.5.
2. ``rqmc_coverage`` — how often the 95 % Student-t interval of ``rqmc_estimate`` (r = 8
   replications) covers the true value over 2,000 seeded runs per randomization (target
   93-97 %); also scipy's scrambled Sobol' (its ``rng`` per replication) for reference.
3. ``rqmc_integrate`` — ``lowdisc.integrate`` against QMCPy's ``CubQMCRepStudentT`` (the
   same replication Student-t stopping rule) on the smooth product in 4-D: evaluations
   used, error and time.
4. ``rqmc_samplers`` — ns per coordinate of every ``lowdisc.samplers`` family on a
   renderer-sized request (all samples of a block of pixels, 32 dimensions), on one
   thread and on all threads, against scipy's scrambled Sobol' and Halton generating the
   same number of coordinates (ratio > 1: ours is faster). Target: >= 20 million
   coordinates per second per core (<= 50 ns per coordinate on one thread).

Run: ``python benchmarks/rqmc.py`` (``--quick`` for a smaller, faster run).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings

import numba
import numpy as np
from scipy import special
from scipy.stats import qmc

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _common import best_time, numba_threads, write_table  # noqa: E402

import lowdisc  # noqa: E402
from lowdisc import samplers  # noqa: E402

# --- integrands with known integrals ------------------------------------------------------


def _params(d):
    a = np.linspace(4.0, 6.0, d) / math.sqrt(d)  # Genz "difficulty" spread over dims
    u = np.linspace(0.3, 0.7, d)
    return a, u


def make_integrands(d):
    """name -> (f, exact integral) on [0, 1]^d."""
    a, u = _params(d)

    def smooth(x):
        return np.prod(np.exp(x) / (math.e - 1.0), axis=1)

    def oscillatory(x):
        return np.cos(2 * np.pi * u[0] + x @ a)

    osc_exact = float(np.real(np.exp(2j * np.pi * u[0]) * np.prod((np.exp(1j * a) - 1) / (1j * a))))

    def product_peak(x):
        return np.prod(1.0 / (a**-2.0 + (x - u) ** 2), axis=1)

    peak_exact = float(np.prod(a * (np.arctan(a * (1 - u)) + np.arctan(a * u))))

    def gaussian(x):
        return np.exp(-(((x - u) * a) ** 2).sum(axis=1))

    gauss_exact = float(np.prod(np.sqrt(np.pi) / (2 * a) * (special.erf(a * (1 - u))
                                                           + special.erf(a * u))))

    def continuous(x):
        return np.exp(-(np.abs(x - u) * a).sum(axis=1))

    cont_exact = float(np.prod((2 - np.exp(-a * u) - np.exp(-a * (1 - u))) / a))

    k = min(2, d)

    def discontinuous(x):
        inside = np.all(x[:, :k] <= u[:k], axis=1)
        return np.where(inside, np.exp(x @ a), 0.0)

    disc_exact = float(np.prod((np.exp(a[:k] * u[:k]) - 1) / a[:k])
                       * np.prod((np.exp(a[k:]) - 1) / a[k:]))
    return {
        "smooth product": (smooth, 1.0),
        "Genz oscillatory": (oscillatory, osc_exact),
        "Genz product peak": (product_peak, peak_exact),
        "Genz Gaussian": (gaussian, gauss_exact),
        "Genz continuous": (continuous, cont_exact),
        "Genz discontinuous": (discontinuous, disc_exact),
    }


# --- randomized point sets: (R, n, d) replications ------------------------------------------


def point_sets(d):
    """name -> callable(n, R, seed) giving R independent n-point sets (R, n, d)."""
    groups = (d + 1) // 2

    def mc(n, R, seed):
        return lowdisc.random_points(R * n, d, seed=seed).reshape(R, n, d)

    def lhs(n, R, seed):
        return np.stack([lowdisc.latin_hypercube(n, d, seed=seed * 7919 + k) for k in range(R)])

    def qmc_(n, R, seed):
        return lowdisc.halton(n, d, scramble="faure")[None]

    def cp(n, R, seed):
        return lowdisc.random_shifts(lowdisc.hammersley(n, d, scramble="faure"), R, seed=seed)

    def padded(n, R, seed):
        return lowdisc.padded_replications(lowdisc.hammersley(n, 2), d, seed=seed, r=R)

    def lss(n, R, seed):
        x = lowdisc.latin_supercube_replications([lowdisc.hammersley(n, 2)] * groups, R,
                                                 seed=seed)
        return x[:, :, :d]

    def owen(n, R, seed):
        # Independent dimensions: R copies side by side are R independent scrambles.
        h = lowdisc.hammersley(n, d)
        bases = np.concatenate([[2], lowdisc.primes(d - 1)]) if d > 1 else np.array([2])
        x = lowdisc.owen_scramble(np.tile(h, R), seed=seed, base=np.tile(bases, R))
        return x.reshape(n, R, d).transpose(1, 0, 2)

    return {"MC": mc, "LHS": lhs, "QMC": qmc_, "RQMC-CP": cp, "padded": padded,
            "LSS-CP": lss, "Owen": owen}


def rmse_table(d, exps, R, seed=1):
    ns = [2**k for k in exps]
    sets = point_sets(d)
    integrands = make_integrands(d)
    rows = []
    fit_from = 6
    for fname, (f, exact) in integrands.items():
        for mname, gen in sets.items():
            errs = []
            for n in ns:
                x = gen(n, R, seed + n)
                est = f(x.reshape(-1, d)).reshape(x.shape[0], n).mean(axis=1)
                errs.append(math.sqrt(np.mean((est - exact) ** 2)))
            errs = np.array(errs)
            sel = np.array(exps) >= fit_from
            good = errs[sel] > 0
            slope = -np.polyfit(np.log(np.array(ns)[sel][good]), np.log(errs[sel][good]), 1)[0]
            rows.append([fname, mname, f"{slope:.2f}"] + [f"{e:.2e}" for e in errs])
    header = ["integrand", "method", "rate"] + [f"n=2^{k}" for k in exps]
    return rows, header


# --- coverage -----------------------------------------------------------------------------


def coverage_table(runs, d=2, m=64, r=8):
    f, exact = make_integrands(d)["smooth product"]
    sets = point_sets(d)
    rows = []
    names = ["MC", "LHS", "RQMC-CP", "padded", "LSS-CP", "Owen"]
    for name in names:
        hits, half = 0, []
        for s in range(runs):
            x = sets[name](m, r, 100_000 + s)
            est = lowdisc.rqmc_estimate(f(x.reshape(-1, d)).reshape(r, m))
            lo, hi = est.ci(0.95)
            hits += lo <= exact <= hi
            half.append((hi - lo) / 2)
        rows.append(_coverage_row(name, hits, runs, np.mean(half)))
    hits, half = 0, []
    for s in range(runs):
        vals = np.stack([f(qmc.Sobol(d, rng=np.random.default_rng([s, k])).random(m))
                         for k in range(r)])
        est = lowdisc.rqmc_estimate(vals)
        lo, hi = est.ci(0.95)
        hits += lo <= exact <= hi
        half.append((hi - lo) / 2)
    rows.append(_coverage_row("scipy Sobol (scrambled)", hits, runs, np.mean(half)))
    return rows


def _coverage_row(name, hits, runs, half):
    p = hits / runs
    ok = "yes" if 0.93 <= p <= 0.97 else "NO"
    return [name, f"{hits}/{runs}", f"{100 * p:.1f} %", ok, f"{half:.2e}"]


# --- sampler throughput ---------------------------------------------------------------------


def best_cpu_time(fn, repeats=3):
    """Best process CPU time of ``fn()`` (all threads summed) after a warm-up call: the
    cost per core, unaffected by other processes competing for the cores."""
    fn()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def sampler_table(pixels, spp, dims, threads):
    pixel = np.repeat(np.arange(pixels, dtype=np.int64), spp)
    index = np.tile(np.arange(spp, dtype=np.int64), pixels)
    n = pixel.size
    coords = n * dims
    out_rows = []
    wall, cpu = {}, {}
    for name in samplers.NAMES:
        # a square image holding the pixels (used only by samplers that need one)
        side = int(np.ceil(np.sqrt(pixels)))
        s = samplers.get(name, spp=spp, seed=0, image=(side, side))
        for t in threads:
            with numba_threads(t):
                wall[(name, t)] = best_time(lambda s=s: s.samples(pixel, index, dims),
                                            repeats=3)
        with numba_threads(1):
            cpu[name] = best_cpu_time(lambda s=s: s.samples(pixel, index, dims))
    m = int(math.log2(n))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sobol = best_cpu_time(lambda: qmc.Sobol(dims, rng=1).random_base2(m))
        halton = best_cpu_time(lambda: qmc.Halton(dims, rng=1).random(n))
    for name in samplers.NAMES:
        ns_cpu = cpu[name] / coords * 1e9
        row = [name, f"{ns_cpu:.2f}", f"{1e3 / ns_cpu:.0f}"]
        row += [f"{wall[(name, t)] / coords * 1e9:.2f}" for t in threads]
        row += [f"{sobol / cpu[name]:.2f}", f"{halton / cpu[name]:.1f}",
                "yes" if 1e3 / ns_cpu >= 20 else "NO"]
        out_rows.append(row)
    header = ["sampler", "CPU ns/coord", "Mcoord/s per core"]
    header += [f"wall ns/coord ({t} thr)" for t in threads]
    header += ["scipy Sobol / ours", "scipy Halton / ours", ">= 20 M/s/core"]
    ref = (f"CPU time on one thread (best of 3, after a warm-up call): scipy "
           f"Sobol(scramble=True).random_base2 {sobol / coords * 1e9:.2f} ns/coord, scipy "
           f"Halton(scramble=True).random {halton / coords * 1e9:.2f} ns/coord for the same "
           f"{n} x {dims} coordinates (ratios > 1: ours is faster). scipy's generators are "
           f"sequential; ours are random access per (pixel, index, dim). Wall times depend "
           f"on what else the machine runs.")
    return out_rows, header, ref


# --- adaptive integration against QMCPy ------------------------------------------------------


def integrate_table(rtol, d=4, r=16):
    import qmcpy

    f, exact = make_integrands(d)["smooth product"]
    rows = []

    def ours(method):
        return lambda: lowdisc.integrate(f, d, method=method, rtol=rtol, r=r, seed=7,
                                         max_evals=2**26)

    def theirs(kind):
        def run():
            dist = getattr(qmcpy, kind)(d, replications=r, seed=7)
            # QMCPy passes (replications, n, d) arrays.
            integ = qmcpy.CustomFun(qmcpy.Uniform(dist),
                                    g=lambda x: f(x.reshape(-1, d)).reshape(x.shape[:-1]))
            crit = qmcpy.CubQMCRepStudentT(integ, abs_tol=0.0, rel_tol=rtol, alpha=0.05)
            return crit.integrate()
        return run

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for label, fn, unpack in [
            ("lowdisc integrate owen (Halton)", ours("owen"), lambda res: (res.mean, res.n_evals)),
            ("lowdisc integrate cranley-patterson", ours("cranley-patterson"),
             lambda res: (res.mean, res.n_evals)),
            ("QMCPy CubQMCRepStudentT Halton", theirs("Halton"),
             lambda res: (res[0], res[1].n_total)),
            ("QMCPy CubQMCRepStudentT DigitalNetB2", theirs("DigitalNetB2"),
             lambda res: (res[0], res[1].n_total)),
            ("QMCPy CubQMCRepStudentT Lattice", theirs("Lattice"),
             lambda res: (res[0], res[1].n_total)),
        ]:
            mean, n = unpack(fn())
            with numba_threads(1):
                seconds = best_cpu_time(fn)
            rows.append([label, f"{n}", f"{abs(mean - exact):.1e}", f"{seconds * 1e3:.0f}"])
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller, faster run")
    parser.add_argument("--only", choices=["rates", "coverage", "integrate", "samplers"],
                        action="append", help="run only these tables (repeatable)")
    args = parser.parse_args(argv)
    quick = args.quick
    only = set(args.only or ["rates", "coverage", "integrate", "samplers"])

    exps = list(range(4, 13 if quick else 15))
    R = 50 if quick else 200
    notes = (f"RMSE over {R} independent randomizations per n (QMC: the one deterministic "
             f"set's absolute error); rate = -slope of log RMSE against log n for "
             f"n >= 2^6. Genz parameters a_j = linspace(4, 6, d) / sqrt(d), "
             f"u_j = linspace(0.3, 0.7, d). In d = 2 padding the 2-D Hammersley basis is "
             f"the Cranley-Patterson rotation of the same set (Faure's permutation in base "
             f"2 is the identity), so those rows coincide. In d = 8 padding repeats one "
             f"pattern in every pair of dimensions: still unbiased, but the error stops "
             f"falling with n (the correlation of the paper's Section 5.2), which LSS-CP's "
             f"permutations remove.")
    for d in (2, 8) if "rates" in only else ():
        rows, header = rmse_table(d, exps, R)
        write_table(f"rqmc_rates_d{d}", f"RMSE against n, d = {d}", header, rows, notes,
                    quick=quick)

    runs = 500 if quick else 2000
    if "coverage" in only:
        rows = coverage_table(runs)
        write_table("rqmc_coverage", "Coverage of the 95 % Student-t interval (smooth product, "
                "d = 2, r = 8 replications of m = 64 points)",
                    ["randomization", "covered", "coverage", "in 93-97 %", "mean half-width"],
                    rows, f"{runs} seeded runs each; binomial sd at 95 % is "
                    f"{100 * math.sqrt(0.95 * 0.05 / runs):.2f} %.", quick=quick)

    if "integrate" in only:
        rtol = 1e-3 if quick else 1e-4
        rows = integrate_table(rtol)
        write_table("rqmc_integrate", f"Adaptive RQMC to rtol = {rtol:g} (95 % interval; "
                    f"smooth product, d = 4, 16 replications)",
                    ["method", "evaluations", "|error|", "CPU ms (best of 3)"], rows,
                    "Each stops when the Student-t half-width is at most rtol * |estimate|, "
                    "doubling the points per replication.", quick=quick)

    if "samplers" in only:
        pixels, spp, dims = (4096, 16, 32) if quick else (16384, 64, 32)
        threads = sorted({1, numba.config.NUMBA_NUM_THREADS})
        rows, header, ref = sampler_table(pixels, spp, dims, threads)
        write_table("rqmc_samplers", f"Sampler throughput ({pixels} pixels x {spp} spp x "
                    f"{dims} dims)", header, rows, ref, quick=quick)


if __name__ == "__main__":
    main()
