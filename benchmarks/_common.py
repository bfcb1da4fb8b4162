"""Shared helpers for the benchmark scripts: timing, thread control and table output."""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import numba

from lowdisc.files import write_text

RESULTS = Path(__file__).resolve().parent / "results"


def best_time(fn: Callable[[], object], *, repeats: int = 5, min_total: float = 0.2) -> float:
    """Best wall time of ``fn()`` over at least ``repeats`` calls (after one warm-up call)."""
    fn()
    best = float("inf")
    total, count = 0.0, 0
    while count < repeats or total < min_total:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best = min(best, dt)
        total += dt
        count += 1
        if count >= 50:
            break
    return best


@contextmanager
def numba_threads(k: int):
    """Run the block with ``k`` Numba threads."""
    old = numba.get_num_threads()
    numba.set_num_threads(k)
    try:
        yield
    finally:
        numba.set_num_threads(old)


def machine() -> str:
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}, numba {numba.__version__}")


def result_path(name: str, ext: str = "md", *, quick: bool = False) -> Path:
    """``benchmarks/results/name.ext``, or ``name-quick.ext`` for a smoke run (``--quick``),
    so that a quick run never overwrites the committed full results."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    return RESULTS / f"{name}{'-quick' if quick else ''}.{ext}"


def write_table(name: str, title: str, header: list[str], rows: list[list[str]],
                notes: str = "", *, quick: bool = False) -> str:
    """Format a Markdown table, print it and save it to :func:`result_path` ``(name)``."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    fmt = "| " + " | ".join(f"{{:{w}}}" for w in widths) + " |"
    lines = [f"# {title}", "", f"Machine: {machine()}", "",
             fmt.format(*header), "|" + "|".join("-" * (w + 2) for w in widths) + "|"]
    lines += [fmt.format(*r) for r in rows]
    if notes:
        lines += ["", notes]
    text = "\n".join(lines) + "\n"
    print(text)
    write_text(result_path(name, quick=quick), text)
    return text
