"""Dask helpers shared by the NSGA-II study and the leaderboard.

Two patterns cover every scale-out need of the project:

* :func:`chunked_map` applies a vectorised function to the rows of an array in a
  *few* chunks (one per worker thread by default) and concatenates the results in
  order. A population of designs is sent this way, never one task per individual:
  Dask's per-task overhead is about a millisecond, a whole population takes ~6 ms.
* :func:`map_tasks` runs independent tasks (NSGA-II seeds, leaderboard entries) and
  returns their results in input order, reporting each as it completes.

Both run in-process when ``client`` is None, and then Dask is never imported: the
default path of every tool needs no Dask. :func:`dask_client` gives a client for a
new ``LocalCluster`` (``workers=N``) or an existing scheduler (``scheduler=ADDRESS``,
e.g. started with ``dask scheduler`` and ``dask worker ADDRESS`` on other machines).

Functions sent to workers must be importable there (module-level functions of an
installed package); arguments must pickle.
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover - typing only; Dask stays optional at run time
    from distributed import Client

__all__ = [
    "DistributedError",
    "chunk_bounds",
    "chunked_map",
    "dask_client",
    "map_tasks",
    "total_threads",
]

T = TypeVar("T")
R = TypeVar("R")

#: How long to wait for an existing scheduler to report at least one worker [s].
WORKER_WAIT_SECONDS = 60.0


class DistributedError(RuntimeError):
    """Dask is missing, a scheduler cannot be reached, or a cluster has no workers."""


def _import_distributed() -> Any:
    try:
        import distributed
    except ImportError:  # pragma: no cover - depends on the installation
        raise DistributedError(
            "Dask is not installed; install the 'dist' extra (pip install 'halfcar-env[dist]') "
            "or run without --workers/--scheduler"
        ) from None
    return distributed


@contextlib.contextmanager
def dask_client(
    workers: int | None = None,
    scheduler: str | None = None,
    *,
    processes: bool = True,
    threads_per_worker: int = 1,
    silence_logs: int = logging.ERROR,
    timeout: float = WORKER_WAIT_SECONDS,
) -> Iterator[Client | None]:
    """A Dask client for the duration of a ``with`` block, or None for in-process.

    ``workers=N`` starts a ``LocalCluster`` of N workers (separate processes by
    default, ``threads_per_worker`` threads each, no dashboard) and shuts it down on
    exit. ``scheduler=ADDRESS`` connects to a running scheduler and waits up to
    ``timeout`` seconds (default :data:`WORKER_WAIT_SECONDS`) for a worker; that
    cluster is left running on exit. Passing neither yields None (and imports
    nothing). Passing both is an error.

    With process workers the numba kernels of each worker are limited to
    ``cpu_count // N`` threads, so N workers on one machine do not oversubscribe it.
    """
    if workers is not None and scheduler is not None:
        raise ValueError("pass either workers (a new LocalCluster) or scheduler (an existing one), not both")
    if workers is None and scheduler is None:
        yield None
        return
    distributed = _import_distributed()
    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an int >= 1, got {workers!r}")
        if threads_per_worker < 1:
            raise ValueError(f"threads_per_worker must be >= 1, got {threads_per_worker!r}")
        kwargs: dict[str, Any] = {}
        if processes:
            per_worker = max(1, (os.cpu_count() or 1) // workers)
            # Nanny passes env to the worker process before numba is imported there.
            kwargs["env"] = {"NUMBA_NUM_THREADS": str(per_worker)}
        cluster = distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=threads_per_worker,
            processes=processes,
            dashboard_address=None,
            silence_logs=silence_logs,
            **kwargs,
        )
        try:
            client = distributed.Client(cluster)
            try:
                client.wait_for_workers(workers, timeout=timeout)
                yield client
            finally:
                client.close()
        finally:
            cluster.close()
        return
    assert scheduler is not None
    try:
        client = distributed.Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise DistributedError(f"cannot connect to the Dask scheduler at {scheduler!r}: {exc}") from None
    try:
        try:
            client.wait_for_workers(1, timeout=timeout)
        except TimeoutError:
            raise DistributedError(
                f"the Dask scheduler at {scheduler!r} has no workers after {timeout:g} s; "
                f"start some with `dask worker {scheduler}`"
            ) from None
        yield client
    finally:
        client.close()


def total_threads(client: Client | None) -> int:
    """Worker threads in the cluster (1 for in-process)."""
    if client is None:
        return 1
    info = client.scheduler_info()
    workers = info.get("workers", {})
    return max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))


def chunk_bounds(n: int, n_chunks: int) -> list[tuple[int, int]]:
    """Split range(n) into at most ``n_chunks`` contiguous (start, stop) pieces.

    Sizes differ by at most one, larger pieces first (like ``np.array_split``); no
    piece is empty.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    if n_chunks < 1:
        raise ValueError(f"n_chunks must be >= 1, got {n_chunks}")
    k = min(n_chunks, n) or 1
    base, extra = divmod(n, k)
    bounds, start = [], 0
    for i in range(k):
        stop = start + base + (1 if i < extra else 0)
        if stop > start:
            bounds.append((start, stop))
        start = stop
    return bounds


def chunked_map(
    func: Callable[..., NDArray[Any]],
    rows: NDArray[Any],
    *args: Any,
    client: Client | None = None,
    n_chunks: int | None = None,
) -> NDArray[Any]:
    """``func(rows, *args)`` computed in row chunks, results concatenated in order.

    ``func`` must map an array of k rows to an array with k rows (its first axis),
    independently per row, so that the chunked result equals one call on all rows.
    In-process (``client`` None) it is a single direct call. With a client, the rows
    are cut into ``n_chunks`` pieces (default: one per worker thread) sent as
    separate tasks; ``args`` travel with every task, so keep them small (settings,
    not data).
    """
    rows = np.asarray(rows)
    if client is None or rows.shape[0] == 0:
        return func(rows, *args)
    k = n_chunks if n_chunks is not None else total_threads(client)
    bounds = chunk_bounds(rows.shape[0], k)
    # pure=False: no hashing of the chunk for a cache key (results are never reused).
    futures = [client.submit(func, rows[a:b], *args, pure=False) for a, b in bounds]
    parts = client.gather(futures)
    return np.concatenate(parts, axis=0)


def map_tasks(
    func: Callable[[T], R],
    items: Sequence[T],
    *,
    client: Client | None = None,
    on_result: Callable[[int, R], None] | None = None,
) -> list[R]:
    """``[func(item) for item in items]``, as independent tasks when ``client`` is given.

    ``on_result(index, result)`` is called as each task finishes (in completion
    order on a cluster, in input order in-process), e.g. to advance a progress bar.
    The returned list is always in input order. The first task to fail raises its
    exception here; the other tasks are cancelled.
    """
    items = list(items)
    if client is None:
        out: list[R] = []
        for i, item in enumerate(items):
            result = func(item)
            if on_result is not None:
                on_result(i, result)
            out.append(result)
        return out
    distributed = _import_distributed()
    futures = [client.submit(func, item, pure=False) for item in items]
    index = {f.key: i for i, f in enumerate(futures)}
    results: list[Any] = [None] * len(items)
    try:
        for future in distributed.as_completed(futures):
            i = index[future.key]
            results[i] = future.result()  # re-raises a task's exception
            if on_result is not None:
                on_result(i, results[i])
    except BaseException:
        client.cancel(futures)
        raise
    return results
