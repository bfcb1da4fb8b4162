"""Regenerate the gallery: every picture on the Gallery page, and the page itself.

Run from the repository root::

    python docs/gallery.py                    # writes docs/gallery/*.png and docs/gallery.md
    python docs/gallery.py --results results  # also copies the experiment report's figures

The pictures are 2-D projections of every construction before and after each
randomization, the renderer-facing samplers, the correlation that padding introduces and
Latin supercube sampling removes, and discrepancy against the number of points. Every
random choice is seeded, so a rerun draws the same pictures. The test scenes' images
(``docs/images/``, written by the renderer) are listed on the page when the site is built
(``docs/hooks.py``), so they need no rerun of this script.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lowdisc  # noqa: E402
from lowdisc import discrepancy, samplers  # noqa: E402
from lowdisc.files import atomic_path, write_text  # noqa: E402

DOCS = Path(__file__).resolve().parent
SEED = 2002  # the paper's year; any fixed seed makes the pictures reproducible
_METADATA = {"Software": None}  # no library versions in the files: reruns diff cleanly


def _save(fig, path: Path) -> str:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=80, bbox_inches="tight", metadata=_METADATA)
    plt.close(fig)
    return path.name


def _scatter(ax, x, title, dims=(0, 1), size=4.0):
    ax.scatter(x[:, dims[0]], x[:, dims[1]], s=size, c="k", linewidths=0)
    ax.set(xlim=(0, 1), ylim=(0, 1), xticks=[], yticks=[], aspect="equal")
    ax.set_title(title, fontsize=8)


def constructions(n: int):
    """(name, title, points, dims) of every construction at about n points."""
    fib_k = max(k for k in range(3, 30) if lowdisc.lattices.fibonacci(k) <= n)
    prime = int(max(p for p in lowdisc.primes(2000) if p <= n))
    a = _best_korobov(prime)
    return [
        ("halton", "Halton, dims 1-2", lowdisc.halton(n, 2), (0, 1)),
        ("halton-high", "Halton, dims 29-30 (bases 109, 113)", lowdisc.halton(n, 30),
         (28, 29)),
        ("hammersley", "Hammersley", lowdisc.hammersley(n, 2), (0, 1)),
        ("fibonacci", f"Fibonacci lattice, {lowdisc.lattices.fibonacci(fib_k)} points",
         lowdisc.fibonacci_lattice(fib_k), (0, 1)),
        ("lattice", f"Rank-1 lattice by CBC, n = {prime}, dims 3-4",
         lowdisc.rank1_lattice(prime, lowdisc.good_lattice_vector(prime, 4)), (2, 3)),
        ("korobov", f"Korobov lattice, n = {prime}, a = {a}",
         lowdisc.rank1_lattice(prime, lowdisc.korobov_vector(prime, 2, a)), (0, 1)),
        ("random", "Random (Monte Carlo)", lowdisc.random_points(n, 2, seed=SEED), (0, 1)),
        ("lhs", "Latin hypercube", lowdisc.latin_hypercube(n, 2, seed=SEED), (0, 1)),
    ]


def _best_korobov(n: int) -> int:
    """The Korobov multiplier with the smallest 2-D lattice criterion (a small search)."""
    cands = range(2, n // 2 + 1)
    return min(cands, key=lambda a: lowdisc.lattice_criterion(n, [1, a]))


RANDOMIZATIONS = [
    ("none", lambda x, s: x),
    ("Cranley-Patterson", lambda x, s: lowdisc.random_shifts(x, 1, seed=s)[0]),
    ("digital shift", lambda x, s: lowdisc.random_digital_shifts(x, 1, seed=s)[0]),
    ("Owen scrambling (base 2)", lambda x, s: lowdisc.owen_scramble(x, seed=s)),
]


def figure_constructions(out: Path, n: int) -> list[tuple[str, str]]:
    """One row per construction: the set, then each randomization of it."""
    made = []
    for name, title, x, dims in constructions(n):
        pts = x[:, list(dims)]
        fig, axes = plt.subplots(1, len(RANDOMIZATIONS), figsize=(2.2 * len(RANDOMIZATIONS),
                                                                   2.4))
        for ax, (label, f) in zip(axes, RANDOMIZATIONS, strict=True):
            _scatter(ax, f(pts, SEED), label)
        fig.suptitle(title, fontsize=10)
        made.append((_save(fig, out / f"construction-{name}.png"), title))
    return made


def figure_scrambles(out: Path, n: int) -> str:
    """Halton's high dimensions under each digit scrambling."""
    fig, axes = plt.subplots(1, len(lowdisc.SCRAMBLES), figsize=(2.2 * len(lowdisc.SCRAMBLES),
                                                                 2.4))
    for ax, scramble in zip(axes, lowdisc.SCRAMBLES, strict=True):
        x = lowdisc.halton(n, 30, scramble=scramble, seed=SEED)
        _scatter(ax, x, f"scramble={scramble!r}", dims=(28, 29))
    fig.suptitle(f"Halton, {n} points, dims 29-30 (bases 109 and 113)", fontsize=10)
    return _save(fig, out / "halton-scrambles.png")


def figure_padding(out: Path, m: int) -> str:
    """Padding one basis correlates the groups; a Latin supercube decorrelates them."""
    basis = lowdisc.hammersley(m, 2)
    padded = lowdisc.padded_replications(basis, 4, seed=SEED)
    lss = lowdisc.latin_supercube([basis, basis], seed=SEED)
    lss_cp = lowdisc.latin_supercube_replications([basis, basis], 1, seed=SEED)[0]
    panels = [
        (padded, (0, 1), "padded, dims 1-2"),
        (padded, (0, 2), "padded, dims 1-3"),
        (lss, (0, 2), "Latin supercube, dims 1-3"),
        (lss_cp, (0, 2), "supercube + shifts, dims 1-3"),
    ]
    fig, axes = plt.subplots(1, len(panels), figsize=(2.5 * len(panels), 2.6))
    for ax, (x, dims, title) in zip(axes, panels, strict=True):
        _scatter(ax, x, title, dims=dims, size=8.0)
    fig.suptitle(f"A {m}-point Hammersley basis padded into 4 dimensions", fontsize=10)
    return _save(fig, out / "padding.png")


def figure_samplers(out: Path, spp: int) -> str:
    """The samples of one pixel for each renderer-facing sampler, dims 1-2 and 1-3."""
    names = samplers.NAMES
    fig, axes = plt.subplots(2, len(names), figsize=(1.9 * len(names), 4.2))
    index = np.arange(spp)
    pixel = np.full(spp, 7)
    for col, name in enumerate(names):
        # pixel 7 of a 4 x 4 image (the image only reaches samplers that need one)
        x = samplers.get(name, spp=spp, seed=SEED, image=(4, 4)).samples(pixel, index, 4)
        _scatter(axes[0, col], x, f"{name}\ndims 1-2", size=8.0)
        _scatter(axes[1, col], x, "dims 1-3", dims=(0, 2), size=8.0)
    fig.suptitle(f"{spp} samples of one pixel from each sampler", fontsize=10)
    return _save(fig, out / "samplers.png")


def _discrepancy_curves(metric, d: int, ns: list[int]):
    """(label, n values, discrepancies) per construction for ``metric`` in d dimensions."""
    f = getattr(discrepancy, metric)
    curves = []
    fibs = [lowdisc.lattices.fibonacci(k) for k in range(3, 30)]
    pr = lowdisc.primes(2000)
    series = {
        "Halton": lambda n: lowdisc.halton(n, d),
        "Halton, Owen-scrambled": lambda n: lowdisc.halton(n, d, scramble="owen", seed=SEED),
        "Hammersley": lambda n: lowdisc.hammersley(n, d),
        "rank-1 lattice (CBC, prime n)": None,
        "Latin hypercube": lambda n: lowdisc.latin_hypercube(n, d, seed=SEED),
        "random": lambda n: lowdisc.random_points(n, d, seed=SEED),
    }
    for label, make in series.items():
        if make is None:
            sizes = [int(pr[pr <= n].max()) for n in ns]
            vals = [f(lowdisc.rank1_lattice(p, lowdisc.good_lattice_vector(p, d)))
                    for p in sizes]
        else:
            sizes, vals = ns, [f(make(n)) for n in ns]
        curves.append((label, sizes, vals))
    if d == 2:
        sizes = [f for f in fibs if ns[0] <= f <= ns[-1]]
        curves.append(("Fibonacci lattice", sizes, [f(lowdisc.rank1_lattice(
            n, [1, fibs[fibs.index(n) - 1]])) for n in sizes]))
    return curves


def figure_discrepancy(out: Path, ns: list[int]) -> str:
    metrics = [m for m in ("l2_star", "wraparound_l2", "star") if hasattr(discrepancy, m)]
    panels = [(m, 2) for m in metrics] + [("l2_star", 8)]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.8))
    for ax, (metric, d) in zip(axes, panels, strict=True):
        for label, sizes, vals in _discrepancy_curves(metric, d, ns):
            ax.loglog(sizes, vals, marker="o", ms=3, lw=1, label=label)
        n = np.array([ns[0], ns[-1]], float)
        ref = ax.get_lines()[0].get_ydata()[0]
        ax.loglog(n, ref * (n / n[0]) ** -1.0, "k:", lw=1, label="slope -1")
        ax.loglog(n, ref * (n / n[0]) ** -0.5, "k--", lw=1, label="slope -1/2")
        ax.set(xlabel="n", title=f"{metric}, d = {d}")
    axes[0].legend(fontsize=7)
    return _save(fig, out / "discrepancy.png")


def copy_report_figures(results: Path, out: Path) -> list[str]:
    """The experiment report's figures (``fig-*.png`` under ``results``), copied."""
    paper = out / "paper"
    if paper.exists():
        shutil.rmtree(paper)
    found = sorted(results.rglob("fig-*.png"))
    if not found:
        return []
    paper.mkdir(parents=True)
    names = []
    for f in found:
        name = f.name if f.parent == results else f"{f.parent.name}-{f.name}"
        shutil.copyfile(f, paper / name)
        names.append(name)
    return names


def write_page(page: Path, made: dict, paper: list[str]) -> None:
    rel = "gallery"
    md = [
        "# Gallery",
        "",
        "Every picture on this page is drawn by `docs/gallery.py` (run `python "
        "docs/gallery.py` from the repository root to redraw them) from lowdisc's public "
        "functions with fixed seeds. The test scenes' images are the renderer's own "
        "output, listed when the site is built.",
        "",
        "## Constructions and randomizations",
        "",
        "Each row shows a 2-D projection of a construction, then the same points after a "
        "[Cranley–Patterson rotation](theory/randomization.md#cranleypatterson-rotations), "
        "a [digital shift](theory/randomization.md#digital-shifts) and "
        "[Owen scrambling](theory/randomization.md#owen-scrambling). A rotation keeps a "
        "lattice a (shifted) lattice but breaks the elementary intervals of a net; a "
        "digital shift and Owen scrambling keep every base-2 net a net.",
        "",
    ]
    for name, title in made["constructions"]:
        md += [f"![{title}]({rel}/{name})", ""]
    md += [
        "## Digit scramblings of the Halton sequence",
        "",
        "In high dimensions the plain Halton sequence's coordinates in two large bases "
        "march together for many points (the diagonal stripes). Faure's permutations "
        "(the paper's *scrambled Halton*), random digit permutations and Owen scrambling "
        "break the pattern; see [radical inverses](theory/constructions.md"
        "#radical-inverses-and-faures-permutations).",
        "",
        f"![Halton scrambles]({rel}/{made['scrambles']})",
        "",
        "## Padding and Latin supercube sampling",
        "",
        "[Padded replications](theory/randomization.md#padded-replications) give every "
        "pair of dimensions a shifted copy of the same basis, so dims 1 and 3 — the first "
        "coordinates of two groups — lie on a few lines. A "
        "[Latin supercube](theory/randomization.md#latin-supercube-sampling) permutes the "
        "rows of each group independently and the projection looks random again, while "
        "each group keeps its own pattern.",
        "",
        f"![padding]({rel}/{made['padding']})",
        "",
        "## The renderer-facing samplers",
        "",
        "The samples one pixel gets from each sampler of [lowdisc.samplers]"
        "(api/samplers.md): the first row is the first pair of dimensions (the film point "
        "in the renderer's [layout](theory/rendering.md#the-dimension-layout)), the second "
        "the first coordinates of two different pairs.",
        "",
        f"![samplers]({rel}/{made['samplers']})",
        "",
        "## Discrepancy against the number of points",
        "",
        "[Discrepancy](theory/discrepancy.md) of each construction as n grows (log-log): "
        "the L2-star, wrap-around and exact star discrepancies in two dimensions and the "
        "L2-star discrepancy in eight. Random points and Latin hypercubes fall as "
        "$n^{-1/2}$; the low-discrepancy constructions close to $n^{-1}$ in two "
        "dimensions, more slowly in eight.",
        "",
        f"![discrepancy]({rel}/{made['discrepancy']})",
        "",
        "## The test scenes",
        "",
        "<!-- gallery:images -->",
        "",
    ]
    if paper:
        md += ["## The paper's figures, reproduced", "",
               "Copied from the experiment report (`bdpt reproduce`, see "
               "[light transport](theory/rendering.md)).", ""]
        md += [f"![{name}]({rel}/paper/{name})" for name in paper] + [""]
    write_text(page, "\n".join(md))


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=DOCS / "gallery",
                   help="directory for the pictures (default: docs/gallery)")
    p.add_argument("--page", type=Path, default=DOCS / "gallery.md",
                   help="the Markdown page to write (default: docs/gallery.md)")
    p.add_argument("--results", type=Path, default=None,
                   help="an experiment results directory whose fig-*.png to include")
    p.add_argument("--quick", action="store_true",
                   help="fewer and smaller point sets (a check that the script runs)")
    args = p.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    n = 128 if args.quick else 256
    ns = [16, 64, 256] if args.quick else [2**k for k in range(4, 13)]
    made = {
        "constructions": figure_constructions(args.out, n),
        "scrambles": figure_scrambles(args.out, n),
        "padding": figure_padding(args.out, 32 if args.quick else 64),
        "samplers": figure_samplers(args.out, 32 if args.quick else 64),
        "discrepancy": figure_discrepancy(args.out, ns),
    }
    if args.results:
        paper = copy_report_figures(args.results, args.out)
    else:  # keep the figures an earlier run copied
        paper = sorted(f.name for f in (args.out / "paper").glob("*.png"))
    write_page(args.page, made, paper)
    print(f"wrote {args.page} and its pictures in {args.out}")


if __name__ == "__main__":
    main()
