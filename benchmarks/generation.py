"""Point generation speed: lowdisc against scipy.stats.qmc and QMCPy, side by side.

Prints ns per coordinate for every generator at each size and worker count, and the
ratios the targets are stated in: scipy's scrambled Halton over ours (higher is better
for us) and ours over the floor, numpy filling a preallocated array of the same size;
for Sobol' points, scipy's Sobol' and QMCPy's DigitalNetB2 over ours.

Run: ``python benchmarks/generation.py`` (``--quick`` for smaller sizes, ``--only sobol``
for the generators whose name holds a word; a partial run is saved as a quick one is,
beside the full results, never over them).
"""

from __future__ import annotations

import argparse
import itertools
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
    # a new seed per call: LMS builds its matrices for every seed, as scipy's engine does
    seeds = itertools.count(1)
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
        "lowdisc sobol": (lambda: lowdisc.sobol(n, d, out=out), True),
        "lowdisc sobol lms": (
            lambda: lowdisc.sobol(n, d, scramble="lms", seed=next(seeds), out=out), True),
        "lowdisc sobol owen": (
            lambda: lowdisc.sobol(n, d, scramble="owen", seed=next(seeds), out=out), True),
        "scipy Sobol(scramble=False)": (
            lambda: qmc.Sobol(d, scramble=False).random_base2(m), False),
        "scipy Sobol(scramble=True)": (lambda: qmc.Sobol(d, rng=1).random_base2(m), False),
        "qmcpy DigitalNetB2(randomize=False)": (
            lambda: _qmcpy("DigitalNetB2", n, d, randomize=False), False),
        "qmcpy DigitalNetB2": (lambda: _qmcpy("DigitalNetB2", n, d), False),
        "qmcpy Halton": (lambda: _qmcpy("Halton", n, d), False),
        "qmcpy Lattice": (lambda: _qmcpy("Lattice", n, d), False),
        "numpy fill (floor)": (lambda: buf.fill(0.5), False),
        # Not a target: what drawing pseudo-random points into the same array costs.
        "numpy Generator.random (out=)": (lambda: rng.random(out=buf), False),
        "numpy full (fresh floor)": (lambda: np.full((n, d), 0.5), False),
    }
    return gens


def _qmcpy(kind: str, n: int, d: int, **options):
    import qmcpy

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        gen = getattr(qmcpy, kind)(d, seed=7, **options)
        return gen.gen_samples(n)


def _scipy_halton(scramble: bool, n: int, d: int, workers: int):
    return qmc.Halton(d, scramble=scramble, rng=1).random(n, workers=workers)


# Sobol' rows: ours, and the scipy and QMCPy generators of the same randomization (owen has
# no peer there; it is set against their scrambled engines, LMS + digital shift).
_SOBOL_PEERS = {
    "lowdisc sobol": ("scipy Sobol(scramble=False)", "qmcpy DigitalNetB2(randomize=False)"),
    "lowdisc sobol lms": ("scipy Sobol(scramble=True)", "qmcpy DigitalNetB2"),
    "lowdisc sobol owen": ("scipy Sobol(scramble=True)", "qmcpy DigitalNetB2"),
}
_HALTON_ROWS = ("lowdisc halton faure", "lowdisc halton faure (fresh)",
                "lowdisc hammersley faure", "lowdisc halton random", "lowdisc halton",
                "lowdisc rank1 lattice")
_FLOORS = ("numpy fill (floor)", "numpy full (fresh floor)")


def _selected(name: str, word: str) -> bool:
    """Whether ``--only word`` runs ``name``: it holds the word, or is a floor or the peer
    of a generator that does."""
    def holds(x):
        return word.lower() in x.lower()
    peers = {p for ours, ps in _SOBOL_PEERS.items() if holds(ours) for p in ps}
    return holds(name) or name in _FLOORS or name in peers


def _ratio(times: dict, num: tuple, den: tuple) -> str:
    return f"{times[num] / times[den]:.1f}x" if num in times and den in times else "-"


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--only", metavar="WORD",
                    help="only the generators whose name holds WORD (and their peers and "
                         "the floors)")
    args = ap.parse_args(argv)
    sizes = QUICK_SIZES if args.quick else SIZES
    partial = args.quick or args.only is not None
    rows, summary, sobol_summary = [], [], []
    for n, d in sizes:
        times = {}
        size = f"2^{int(np.log2(n))}"
        for workers in (1, 2):
            with numba_threads(workers):
                for name, (fn, threaded) in generators(n, d, workers).items():
                    if not threaded and workers == 2:
                        continue
                    if args.only and not _selected(name, args.only):
                        continue
                    slow = "scipy" in name or "qmcpy" in name
                    t = best_time(fn, repeats=3 if slow else 7)
                    times[name, workers] = t
                    rows.append([size, str(d), str(workers), name,
                                 f"{t / (n * d) * 1e9:.2f}"])
        for workers in (1, 2):
            for ours in _HALTON_ROWS:
                if (ours, workers) not in times:
                    continue
                floor = _FLOORS[1] if "fresh" in ours else _FLOORS[0]
                summary.append([size, str(d), str(workers), ours,
                                _ratio(times, ("scipy Halton(scramble=True)", workers),
                                       (ours, workers)),
                                _ratio(times, (ours, workers), (floor, 1))])
            for ours, (scipy_peer, qmcpy_peer) in _SOBOL_PEERS.items():
                if (ours, workers) not in times:
                    continue
                t = times[ours, workers]
                sobol_summary.append([size, str(d), str(workers), ours,
                                      f"{t / (n * d) * 1e9:.2f}",
                                      _ratio(times, (scipy_peer, 1), (ours, workers)),
                                      _ratio(times, (qmcpy_peer, 1), (ours, workers)),
                                      _ratio(times, (ours, workers), (_FLOORS[0], 1))])
    write_table("generation", "Point generation: ns per coordinate",
                ["n", "d", "workers", "generator", "ns/coord"], rows, quick=partial)
    if summary:
        write_table("generation_ratios", "Point generation: ratios",
                    ["n", "d", "workers", "ours", "scipy scrambled Halton / ours",
                     "ours / floor (1 thread)"], summary,
                    notes="Targets: Faure-scrambled Halton and Hammersley >= 12x scipy's "
                          "Halton(scramble=True) at equal workers and <= 2x the fill floor; "
                          "rank-1 lattice <= 3x the floor. Rows marked (fresh) allocate their "
                          "output and are compared with np.full (allocate + fill); the others "
                          "fill a preallocated array (out=) and are compared with "
                          "ndarray.fill.",
                    quick=partial)
    if sobol_summary:
        write_table("generation_sobol", "Sobol' point generation: ratios",
                    ["n", "d", "workers", "ours", "ns/coord", "scipy Sobol / ours",
                     "qmcpy DigitalNetB2 / ours", "ours / floor (1 thread)"], sobol_summary,
                    notes="Peers: plain sobol against scipy's Sobol(scramble=False) and "
                          "QMCPy's DigitalNetB2(randomize=False); lms and owen against their "
                          "scrambled defaults (LMS + digital shift: neither has a fast nested "
                          "uniform scramble). scipy's and QMCPy's Sobol' run on one thread "
                          "(they take no workers): the workers=1 rows are the equal-workers "
                          "comparison. Every call builds its engine (scipy, QMCPy) or its "
                          "randomization for a new seed (ours). Targets: plain and LMS >= 3x "
                          "scipy's Sobol' at equal workers; owen <= 5 ns per coordinate on "
                          "one thread.",
                    quick=partial)


if __name__ == "__main__":
    main()
