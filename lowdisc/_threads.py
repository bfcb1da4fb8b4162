"""The one threaded driver of lowdisc's kernels: a serial kernel called on chunks of a range.

lowdisc's kernels are serial, compiled ``nogil`` (:mod:`lowdisc._jit`), and take the range
of rows they fill, ``kernel(lo, hi, *args)``; :func:`run_chunks` calls one on consecutive
chunks of ``range(n)`` from a few Python threads, which run at once because the kernel
releases the GIL. This takes the place of Numba's ``parallel=True``, whose parfor passes
and outlined gufuncs multiply what is handed to LLVM (a cold compile of seconds to tens of
seconds a kernel) and whose threading layers cannot be entered from two threads at once.

Chunk bounds depend on ``n`` and ``chunk`` only, never on the thread count, and results
come back in chunk order: a reduction summed over them gives the same bits on any number
of threads. The thread count is Numba's (``numba.set_num_threads`` sets it, per thread).
"""

from __future__ import annotations

import itertools
import threading
from concurrent.futures import ThreadPoolExecutor

import numba

__all__ = ["chunk_bounds", "run_chunks", "thread_count"]

_POOLS: dict[int, ThreadPoolExecutor] = {}
_POOL_LOCK = threading.Lock()


def thread_count() -> int:
    """Threads a kernel may run on: ``numba.get_num_threads()`` of the calling thread."""
    return numba.get_num_threads()


def _pool(workers: int) -> ThreadPoolExecutor:
    with _POOL_LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            pool = _POOLS[workers] = ThreadPoolExecutor(workers, thread_name_prefix="lowdisc")
        return pool


def chunk_bounds(n: int, chunk: int) -> list[int]:
    """``[0, chunk, 2 chunk, ..., n]``: where :func:`run_chunks` cuts ``range(n)``."""
    return [*range(0, n, chunk), n] if n > 0 else [0]


def run_chunks(kernel, n: int, chunk: int, *args, threads: int | None = None) -> list:
    """``[kernel(lo, hi, *args) for each chunk]`` of ``range(n)``, on up to ``threads``
    threads (default :func:`thread_count`) that each take the next chunk when done.

    Parameters
    ----------
    kernel : callable
        A ``nogil`` kernel (or any callable) filling rows ``lo:hi``; chunks must not
        write to the same memory.
    n, chunk : int
        The range and the chunk length (``chunk >= 1``).
    *args
        Passed to every call, after ``lo`` and ``hi``.
    threads : int, optional
        At most this many threads; the calling thread is one of them.

    Returns
    -------
    list
        The calls' results, in chunk order (independent of the thread count).

    Notes
    -----
    One chunk, or one thread, runs on the calling thread with no pool. Should the calling
    thread be interrupted (Ctrl-C), no further chunk starts, and the chunks other threads
    are in finish before the exception goes on, so no kernel is left writing into an
    array its caller has dropped.
    """
    bounds = chunk_bounds(n, chunk)
    k = len(bounds) - 1
    workers = min(thread_count() if threads is None else threads, k)
    if workers <= 1:
        return [kernel(bounds[c], bounds[c + 1], *args) for c in range(k)]
    out = [None] * k
    ticket = itertools.count()  # next() on a count is atomic under the GIL
    stop = []

    def work():
        while not stop and (c := next(ticket)) < k:
            out[c] = kernel(bounds[c], bounds[c + 1], *args)

    futures = [_pool(workers - 1).submit(work) for _ in range(workers - 1)]
    try:
        work()
    except BaseException:
        stop.append(True)
        raise
    finally:
        for f in futures:
            f.exception()  # wait; an error of the calling thread's own goes first
    for f in futures:
        f.result()
    return out
