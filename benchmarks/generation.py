"""Point generation speed: lowdisc against scipy.stats.qmc and QMCPy, side by side.

Prints ns per coordinate for every generator at each size and worker count, and the
ratios the targets are stated in: scipy's scrambled Halton over ours (higher is better
for us) and ours over the floor, numpy filling a preallocated array of the same size.

Run: ``python benchmarks/generation.py`` (``--quick`` for smaller sizes).
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, str(__import__("pathlib").Path(__file__).resolve().parent))
from _common import best_time, numba_threads, write_table  # noqa: E402

import lowdisc  # noqa: E402

SIZES = [(2**20, 2), (2**16, 32), (2**14, 256)]
QUICK_SIZES = [(2**16, 2), (2**12, 32), (2**10, 256)]


def generators(n: int, d: int, workers: int):
    """name -> (callable, honours_workers) for one size; each returns an (n, d) array."""
    # n = 2**m: any odd Korobov multiplier gives a vector coprime to n.
    zvec = lowdisc.korobov_vector(n, d, 2 * (n // 5) + 1)
    # Ours fill a preallocated array (out=), the same one the floor fills: how a large
    # array's pages are backed (huge pages or not) moves these timings by up to 2x, so
    # both sides must write the same memory. "fresh" rows allocate a new array per call,
    # paying the page faults that numpy's and scipy's calls pay too.
    out = np.empty((n, d))
    buf = out
    rng = np.random.default_rng(1)
    m = int(np.log2(n))
    gens = {
        "lowdisc halton": (lambda: lowdisc.halton(n, d, out=out), True),
        "lowdisc halton faure": (lambda: lowdisc.halton(n, d, scramble="faure", out=out), True),
        "lowdisc halton faure (fresh)": (lambda: lowdisc.halton(n, d, scramble="faure"), True),
        "lowdisc halton random": (
            lambda: lowdisc.halton(n, d, scramble="random", seed=1, out=out), True),
        "lowdisc hammersley faure": (
            lambda: lowdisc.hammersley(n, d, scramble="faure", out=out), True),
        "lowdisc rank1 lattice": (lambda: lowdisc.rank1_lattice(n, zvec, out=out), True),
        "scipy Halton(scramble=False)": (lambda: _scipy_halton(False, n, d, workers), True),
        "scipy Halton(scramble=True)": (lambda: _scipy_halton(True, n, d, workers), True),
        "scipy Sobol(scramble=True)": (lambda: qmc.Sobol(d, rng=1).random_base2(m), False),
        "qmcpy Halton": (lambda: _qmcpy("Halton", n, d), False),
        "qmcpy Lattice": (lambda: _qmcpy("Lattice", n, d), False),
        "numpy fill (floor)": (lambda: buf.fill(0.5), False),
        # Not a target: what drawing pseudo-random points into the same array costs.
        "numpy Generator.random (out=)": (lambda: rng.random(out=buf), False),
        "numpy full (fresh floor)": (lambda: np.full((n, d), 0.5), False),
    }
    return gens


def _qmcpy(kind: str, n: int, d: int):
    import qmcpy

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gen = getattr(qmcpy, kind)(d, seed=7)
        return gen.gen_samples(n)


def _scipy_halton(scramble: bool, n: int, d: int, workers: int):
    return qmc.Halton(d, scramble=scramble, rng=1).random(n, workers=workers)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    args = ap.parse_args(argv)
    sizes = QUICK_SIZES if args.quick else SIZES
    rows, summary = [], []
    for n, d in sizes:
        times = {}
        for workers in (1, 2):
            with numba_threads(workers):
                for name, (fn, threaded) in generators(n, d, workers).items():
                    if not threaded and workers == 2:
                        continue
                    reps = 3 if "scipy Halton" in name or "qmcpy" in name else 7
                    t = best_time(fn, repeats=reps)
                    times[name, workers] = t
                    rows.append([f"2^{int(np.log2(n))}", str(d), str(workers), name,
                                 f"{t / (n * d) * 1e9:.2f}"])
        floor = times["numpy fill (floor)", 1]
        fresh_floor = times["numpy full (fresh floor)", 1]
        for workers in (1, 2):
            scipy_t = times["scipy Halton(scramble=True)", workers]
            for ours in ("lowdisc halton faure", "lowdisc halton faure (fresh)",
                         "lowdisc hammersley faure", "lowdisc halton random",
                         "lowdisc halton", "lowdisc rank1 lattice"):
                t = times[ours, workers]
                f = fresh_floor if "fresh" in ours else floor
                summary.append([f"2^{int(np.log2(n))}", str(d), str(workers), ours,
                                f"{scipy_t / t:.1f}x", f"{t / f:.2f}x"])
    write_table("generation", "Point generation: ns per coordinate",
                ["n", "d", "workers", "generator", "ns/coord"], rows, quick=args.quick)
    write_table("generation_ratios", "Point generation: ratios",
                ["n", "d", "workers", "ours", "scipy scrambled Halton / ours",
                 "ours / floor (1 thread)"], summary,
                notes="Targets: Faure-scrambled Halton and Hammersley >= 12x scipy's "
                      "Halton(scramble=True) at equal workers and <= 2x the fill floor; "
                      "rank-1 lattice <= 3x the floor. Rows marked (fresh) allocate their "
                      "output and are compared with np.full (allocate + fill); the others "
                      "fill a preallocated array (out=) and are compared with ndarray.fill.",
                quick=args.quick)


if __name__ == "__main__":
    main()
