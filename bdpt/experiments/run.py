"""Run tasks on Dask, storing each result the moment it finishes.

The runner knows nothing about rendering: it takes :class:`~bdpt.experiments.grid.Task`
objects and a task function ``fn(params, *args) -> dict`` returning ``{"result": {...},
"timing": {...}, "arrays": {...}}`` (timing and arrays optional). Only tasks not already
in the :class:`~bdpt.experiments.store.ResultStore` are submitted, and each is stored as
it completes (``distributed.as_completed``), so an interrupted run loses at most the
tasks that were in flight.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

from ..progress import Progress
from .grid import Task
from .store import ResultStore

__all__ = ["RunSummary", "TaskFailedError", "run_tasks"]


class TaskFailedError(RuntimeError):
    """One or more tasks raised; the others were stored."""


@dataclass
class RunSummary:
    """What a run did: keys already stored, computed now, found corrupt, or failed."""

    skipped: list = field(default_factory=list)
    computed: list = field(default_factory=list)
    corrupt: list = field(default_factory=list)
    failed: dict = field(default_factory=dict)  # key -> error text

    def __str__(self):
        s = (f"{len(self.computed)} computed, {len(self.skipped)} already stored, "
             f"{len(self.corrupt)} corrupt (recomputed)")
        return s + (f", {len(self.failed)} failed" if self.failed else "")


def run_tasks(tasks: Iterable[Task], fn: Callable, store: ResultStore, client, *,
              args_of: Callable[[Task], tuple] | None = None, progress: bool = True,
              desc: str = "tasks", raise_on_failure: bool = True) -> RunSummary:
    """Compute every task whose result is not yet stored, storing each as it finishes.

    Parameters
    ----------
    tasks : iterable of Task
        Duplicate keys are run once.
    fn : callable
        The task function, importable by the workers (a module-level function).
    store : ResultStore
    client : distributed.Client
    args_of : callable, optional
        Extra positional arguments for a task (e.g. a scattered master image future).
    progress : bool
        Report progress on stderr (:class:`bdpt.progress.Progress`: a bar on a terminal,
        a plain line every 10 s otherwise).
    raise_on_failure : bool
        Raise :class:`TaskFailedError` at the end if any task raised (after storing all
        the others); otherwise report the failures in the summary only.

    Returns
    -------
    RunSummary
    """
    from distributed import as_completed

    unique = list({t.key: t for t in tasks}.values())
    done, todo, corrupt = store.partition(unique)
    summary = RunSummary(skipped=[t.key for t in done], corrupt=corrupt)
    # Expensive tasks first: the scheduler runs earlier submissions first, so the long
    # tail at the end of a run is made of cheap tasks.
    todo.sort(key=lambda t: -t.cost)
    by_key = {t.key: t for t in todo}
    futures = []
    try:
        for t in todo:
            extra = args_of(t) if args_of else ()
            futures.append(client.submit(fn, dict(t.params), *extra, key=t.key, pure=False))
        with Progress(len(futures), desc, "task", enabled=progress) as bar:
            for fut in as_completed(futures):
                task = by_key[fut.key]
                if fut.status == "error":
                    exc = fut.exception()
                    summary.failed[task.key] = f"{type(exc).__name__}: {exc}"
                    bar.write(f"task {task.key} failed: {summary.failed[task.key]}")
                else:
                    out = fut.result()
                    store.save(task, out["result"], timing=out.get("timing"),
                               arrays=out.get("arrays"))
                    summary.computed.append(task.key)
                fut.release()
                bar.update()
    finally:
        # On an interrupt, stop the work in flight; what is stored stays stored.
        pending = [f for f in futures if not f.done()]
        if pending:
            client.cancel(pending)
    if summary.failed and raise_on_failure:
        lines = "\n".join(f"  {k}: {v}" for k, v in summary.failed.items())
        raise TaskFailedError(f"{len(summary.failed)} task(s) failed ({summary}):\n{lines}")
    return summary
