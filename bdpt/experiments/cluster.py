"""A Dask client: a LocalCluster on loopback by default, or an existing scheduler.

Workers are processes with one thread each and the numerical libraries pinned to one
thread, so n workers use n cores without oversubscription (the renderer's kernels are
single-threaded per task; parallelism comes from running tasks side by side).
"""

from __future__ import annotations

import contextlib
import logging
import re

__all__ = ["SchedulerUnreachableError", "open_client", "LOCAL_HOST"]

#: LocalCluster listens here only: nothing on this machine is exposed to the network.
LOCAL_HOST = "127.0.0.1"

# One thread per worker process for every threaded runtime a task may touch.
_WORKER_ENV = {
    "NUMBA_NUM_THREADS": "1",
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}

_ADDRESS = re.compile(r"^(?:(tcp|tls|inproc|ucx|ws|wss)://)?[\w.\-\[\]:]+:\d+$")


class SchedulerUnreachableError(ConnectionError):
    """The Dask scheduler given by address could not be reached in time."""


def _check_address(address) -> str:
    if not isinstance(address, str) or not _ADDRESS.match(address):
        raise ValueError(
            f"scheduler address must look like 'tcp://HOST:PORT' (or 'HOST:PORT'); "
            f"got {address!r}"
        )
    return address if "://" in address else f"tcp://{address}"


@contextlib.contextmanager
def open_client(scheduler: str | None = None, *, workers: int = 2, timeout: float = 5.0):
    """Yield a :class:`distributed.Client`, closing whatever was started on exit.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``). Without it a LocalCluster
        of ``workers`` single-threaded worker processes is started on 127.0.0.1, with no
        dashboard.
    workers : int
        Number of local worker processes (ignored with ``scheduler``).
    timeout : float
        Seconds to wait for the scheduler before raising.

    Raises
    ------
    SchedulerUnreachableError
        If ``scheduler`` does not answer within ``timeout`` seconds.
    ValueError
        If ``scheduler`` is not an address or ``workers`` < 1.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        address = _check_address(scheduler)
        try:
            client = Client(address, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as exc:
            raise SchedulerUnreachableError(
                f"could not reach the Dask scheduler at {address} within {timeout:g} s "
                f"({exc}). Check the address and that `dask scheduler` is running there, "
                f"or omit --scheduler to run on a local cluster."
            ) from None
        with client:
            yield client
        return
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer; got {workers!r}")
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      host=LOCAL_HOST, dashboard_address=None, env=dict(_WORKER_ENV),
                      # The runner reports failed tasks itself; no worker log spam.
                      silence_logs=logging.CRITICAL) as cluster, Client(cluster) as client:
        try:
            yield client
        except BaseException:
            # An interrupted run closes the cluster with work in flight, and distributed
            # logs every connection it then finds closed with a traceback that tells the
            # user nothing: the run's own message is the report.
            for name in ("distributed", "tornado", "asyncio"):
                logging.getLogger(name).setLevel(logging.CRITICAL + 1)
            raise
