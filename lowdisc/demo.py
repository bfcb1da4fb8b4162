"""A first look at every construction: 2-D projections and a small report.

Run as ``python -m lowdisc.demo --out results``; writes ``results/lowdisc/report.md`` and
``results/lowdisc/projections.png``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lowdisc  # noqa: E402
from lowdisc.files import atomic_path, write_text  # noqa: E402

N_POINTS = 233  # F_13, so the Fibonacci lattice has the same size as the others


def constructions(n: int = N_POINTS):
    """(title, points, (i, j)) for each panel: the pair of dimensions shown."""
    hal = lowdisc.halton(n, 32)
    hal_f = lowdisc.halton(n, 32, scramble="faure")
    return [
        ("Halton, dims 1-2", hal, (0, 1)),
        ("Halton, dims 31-32 (bases 127, 131)", hal, (30, 31)),
        ("Faure-scrambled Halton, dims 31-32", hal_f, (30, 31)),
        ("Hammersley", lowdisc.hammersley(n, 2), (0, 1)),
        ("Hammersley, random digit scramble", lowdisc.hammersley(n, 2, scramble="random", seed=1),
         (0, 1)),
        ("Fibonacci lattice (233 points)", lowdisc.fibonacci_lattice(13), (0, 1)),
        ("Rank-1 lattice by CBC, dims 3-4",
         lowdisc.rank1_lattice(n, lowdisc.good_lattice_vector(n, 4)), (2, 3)),
        ("Latin hypercube", lowdisc.latin_hypercube(n, 2, seed=1), (0, 1)),
        ("Random", lowdisc.random_points(n, 2, seed=1), (0, 1)),
    ]


def plot_projections(path: Path) -> None:
    panels = constructions()
    fig, axes = plt.subplots(3, 3, figsize=(10, 10.6))
    for ax, (title, x, (i, j)) in zip(axes.flat, panels, strict=True):
        ax.scatter(x[:, i], x[:, j], s=4, color="k")
        ax.set(xlim=(0, 1), ylim=(0, 1), aspect="equal", xticks=[], yticks=[])
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"{N_POINTS} points of each construction")
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)


def discrepancy_rows() -> list[list[str]]:
    """Each 2-D panel's star, L2-star, wrap-around L2 and torus discrepancy."""
    rows = []
    for title, x, (i, j) in constructions():
        p = np.ascontiguousarray(x[:, [i, j]])
        rows.append([title] + [f"{f(p):.5f}" for f in (
            lowdisc.discrepancy.star, lowdisc.discrepancy.l2_star,
            lowdisc.discrepancy.wraparound_l2, lowdisc.discrepancy.torus)])
    return rows


def timing_rows() -> list[tuple[str, float]]:
    n, d = 2**16, 32
    z = lowdisc.korobov_vector(n, d, 2 * (n // 5) + 1)
    out = np.empty((n, d))
    calls = {
        "halton": lambda: lowdisc.halton(n, d, out=out),
        "halton (faure)": lambda: lowdisc.halton(n, d, scramble="faure", out=out),
        "halton (random)": lambda: lowdisc.halton(n, d, scramble="random", seed=1, out=out),
        "hammersley (faure)": lambda: lowdisc.hammersley(n, d, scramble="faure", out=out),
        "rank-1 lattice": lambda: lowdisc.rank1_lattice(n, z, out=out),
    }
    rows = []
    for name, fn in calls.items():
        fn()
        t0 = time.perf_counter()
        for _ in range(3):
            fn()
        rows.append((name, (time.perf_counter() - t0) / 3 / (n * d) * 1e9))
    return rows


def write_report(out: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    plot_projections(out / "projections.png")
    lines = [
        "# lowdisc: the constructions at a glance",
        "",
        "![2-D projections](projections.png)",
        "",
        "High dimensions of the plain Halton sequence are strongly correlated (the panel",
        "with bases 127 and 131 shows points on a few lines); Faure's permutations break",
        "the correlation, as Kollig and Keller use them.",
        "",
        f"## Discrepancy of the panels above ({N_POINTS} points, the dimensions shown)",
        "",
        "The torus discrepancy (boxes that wrap around) is what a Cranley-Patterson",
        "rotation leaves unchanged; lattices are best at it, which is why the paper",
        "rotates them.",
        "",
        "| construction | star | L2-star | wrap-around L2 | torus |",
        "|---|---|---|---|---|",
        *("| " + " | ".join(r) + " |" for r in discrepancy_rows()),
        "",
        "## Generation speed (n = 2^16, d = 32, this machine)",
        "",
        "| construction | ns per coordinate |",
        "|---|---|",
    ]
    lines += [f"| {name} | {ns:.2f} |" for name, ns in timing_rows()]
    report = out / "report.md"
    write_text(report, "\n".join(lines) + "\n")
    return report


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="Write the lowdisc constructions report.")
    ap.add_argument("--out", type=Path, default=Path("results"), help="output directory")
    args = ap.parse_args(argv)
    report = write_report(args.out / "lowdisc")
    print(f"lowdisc report: {report}")


if __name__ == "__main__":
    main()
