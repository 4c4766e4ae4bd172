"""Fresh roads before they are needed: the next episode's roads, synthesised in the background.

With a new road per sub-env and episode, a vector env spends most of a whole episode
in road synthesis (kernels/roads.py: about 0.2-0.35 ms a road on one thread, against
about 0.15-0.3 us per env-step), unless the synthesis overlaps the stepping. :class:`RoadPrefetch` runs
:func:`~halfcar_env.kernels.roads.sample_iso_roads` on one background thread, into a
second lane table, while the lanes drive their current roads: the FFTs and the
compiled sampling release the GIL, and so does the control kernel, so on two cores
the synthesis runs beside the stepping. At the next reset, the lanes whose new road
was prefetched take their tables from it: the two tables swap when every lane resets
together (the common case: equal episode lengths), or a block is copied.

Exactness does not depend on the guess. A lane takes a prefetched table only if the
seed it actually drew, and the road's classes, lengths, speed, dt and wheelbase, are
those the table was made for. The road of a seed is a pure function of those, so a
hit gives the same bits as synthesising at the reset. A miss (a reset with a new
seed or with options) synthesises at the reset, as without prefetching. Only whole
lane blocks are prefetched (the 16 lanes of a block, or every lane of the last one):
one lane's column of the interleaved table costs about as much to copy as to
synthesise.

The second table doubles the road-table memory; when the memory budget
(util/memory.py) does not allow it, nothing is prefetched.

It is opt-in (the vector env's ``road_prefetch=True``): the background thread takes the
second core from the parallel control kernel and competes for the GIL with the
stepping thread's Python, so the steps between resets slow down; since the synthesis
costs half what it did (road/eq3.py), whole episodes on two cores are faster without it
(the resets synthesise on both cores; README, benchmarks/bench_env.py). A single env is not
prefetched: its step is mostly Python, and a background thread that needs the GIL
now and then would wait for Python's 5 ms switch interval each time. No gymnasium
import.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..util.memory import check_memory
from .layout import LANES
from .roads import sample_iso_roads

__all__ = ["RoadKey", "RoadPrefetch", "whole_blocks"]

_executor: tuple[int, ThreadPoolExecutor] | None = None


def _pool() -> ThreadPoolExecutor:
    """The one background thread of this process (every env's prefetches queue on it).

    Made again after a fork: a child inherits the executor but not its thread.
    """
    global _executor
    if _executor is None or _executor[0] != os.getpid():
        _executor = (os.getpid(), ThreadPoolExecutor(1, thread_name_prefix="halfcar-road-prefetch"))
    return _executor[1]


#: What a lane table depends on besides the seed: (classes, repr(segment lengths),
#: speed [m/s], dt [s], wheelbase [m]).
RoadKey = tuple[Any, ...]


def whole_blocks(ids: NDArray[np.int64], n_lanes: int) -> NDArray[np.int64]:
    """The lane blocks all of whose lanes (< n_lanes) are in ``ids``."""
    blocks, counts = np.unique(ids // LANES, return_counts=True)
    size = np.minimum(LANES, n_lanes - blocks * LANES)
    return blocks[counts == size]


class _Job:
    """The background synthesis of one block: the road key, each lane's seed, the call.

    Invariant: every job not yet finished is the job of its block in ``RoadPrefetch._jobs``
    (a job taken out of it is finished or cancelled at once), so no forgotten job can
    write into a table after the tables swap or a block gets a new job.
    """

    __slots__ = ("done", "future", "key", "run", "seeds")

    def __init__(self, key: RoadKey, seeds: dict[int, int], run: Callable[[], int], future: Future[int]) -> None:
        self.key, self.seeds, self.run, self.future = key, seeds, run, future
        self.done = False

    def finish(self) -> bool:
        """Wait for the job, or run it here if the background has not started it; False if
        it failed or was dropped (its lanes then synthesise at the reset)."""
        if self.done:
            return True
        try:
            if self.future.cancel():
                self.run()
            else:
                self.future.result()
        except Exception:  # noqa: BLE001 - a failed prefetch is a miss, never an error
            return False
        self.done = True
        return True


class RoadPrefetch:
    """A second lane table filled in the background with the roads lanes will draw next.

    ``start`` asks for the roads of some lanes' next episodes (whole blocks only);
    ``take`` at those lanes' next reset hands over the tables whose seeds match.
    Counters ``hits`` and ``misses`` count lanes. Not pickled: a copy starts empty.
    """

    def __init__(self, n_lanes: int) -> None:
        self.n_lanes = int(n_lanes)
        self.table: NDArray[np.floating[Any]] | None = None
        self._jobs: dict[int, _Job] = {}  # block -> the job that fills it
        self._pid = os.getpid()
        self.hits = 0
        self.misses = 0

    def _forked(self) -> bool:
        """After a fork, this process's jobs never run: forget them (every take misses)."""
        if self._pid == os.getpid():
            return False
        self.__init__(self.n_lanes)  # type: ignore[misc]
        return True

    # -- requests -------------------------------------------------------------------------
    def start(self, ids: NDArray[np.int64], seeds: Sequence[int], key: RoadKey, classes: str,
              segment_length: Any, own: NDArray[np.floating[Any]]) -> None:  # fmt: skip
        """Synthesise, in the background, the road ``seeds[m]`` for lane ``ids[m]`` (whole blocks)."""
        ids = np.asarray(ids, dtype=np.int64)
        self._forked()
        blocks = whole_blocks(ids, self.n_lanes)
        if not blocks.size or not self._table_like(own):
            return
        for b in blocks:  # a block being refilled: its previous job must not write after this one
            self._drop(int(b))
        table = self.table
        assert table is not None  # _table_like made it
        seed_of = dict(zip(ids.tolist(), (int(s) for s in seeds)))
        for b in blocks.tolist():
            lanes = np.arange(b * LANES, min((b + 1) * LANES, self.n_lanes))
            lane_seeds = [seed_of[i] for i in lanes.tolist()]
            run = partial(sample_iso_roads, lane_seeds, classes, segment_length, key[2], key[3], key[4],
                          table, lanes)  # fmt: skip
            self._jobs[b] = _Job(key, dict(zip(lanes.tolist(), lane_seeds)), run, _pool().submit(run))

    def _table_like(self, own: NDArray[np.floating[Any]]) -> bool:
        """A second table shaped as ``own`` (False: the memory budget does not allow it)."""
        if self.table is not None and self.table.shape == own.shape and self.table.dtype == own.dtype:
            return True
        self.wait()  # no job may still write into the old table
        self._jobs.clear()
        self.table = None
        try:
            check_memory(float(own.nbytes), f"a prefetch table for {self.n_lanes} lanes' roads")
        except ValueError:
            return False
        self.table = np.zeros_like(own)
        return True

    # -- hand-over ------------------------------------------------------------------------
    def take(self, ids: NDArray[np.int64], seeds: Sequence[int], key: RoadKey, n: int,
             own: NDArray[np.floating[Any]]) -> tuple[NDArray[np.bool_], NDArray[np.floating[Any]]]:  # fmt: skip
        """Lanes ``ids`` reset onto roads ``seeds``: (which of them got their first ``n``
        samples from a prefetched table, the lane table to use from now on)."""
        ids = np.asarray(ids, dtype=np.int64)
        got = np.zeros(ids.size, dtype=bool)
        if self._forked() or not self._jobs:
            self.misses += ids.size
            return got, own
        want = dict(zip(ids.tolist(), (int(s) for s in seeds)))
        whole = set(whole_blocks(ids, self.n_lanes).tolist())
        matched: list[tuple[int, _Job]] = []
        for b in np.unique(ids // LANES).tolist():
            job = self._jobs.pop(b, None)
            if job is None:
                continue
            lanes = range(b * LANES, min((b + 1) * LANES, self.n_lanes))
            if job.key == key and b in whole and all(want.get(i) == job.seeds.get(i) for i in lanes):
                matched.append((b, job))
            elif not job.future.cancel():  # a wrong guess: forgotten, so it must not write later
                job.finish()
        # the last blocks first: those the background thread has not reached are run here
        hit = sorted(b for b, job in reversed(matched) if job.finish())
        if hit:
            got = np.isin(ids // LANES, hit)
            assert self.table is not None
            if len(hit) * LANES >= self.n_lanes and not self._jobs:  # every lane: swap the tables
                own, self.table = self.table, own
            else:
                for b in hit:
                    own[b, :n] = self.table[b, :n]
        self.hits += int(got.sum())
        self.misses += int(ids.size - got.sum())
        return got, own

    # -- housekeeping ---------------------------------------------------------------------
    def _drop(self, block: int) -> None:
        """Forget the job of ``block``: cancelled, or waited for if it is running (it must
        not write after the job that replaces it)."""
        job = self._jobs.pop(block, None)
        if job is not None and not job.future.cancel():
            job.finish()

    def wait(self) -> None:
        """Wait for every background job."""
        for job in list(self._jobs.values()):
            job.finish()

    def close(self) -> None:
        """Cancel this prefetcher's jobs (a running one is waited for)."""
        for block in list(self._jobs):
            self._drop(block)

    def __getstate__(self) -> dict[str, Any]:
        return {"n_lanes": self.n_lanes, "hits": self.hits, "misses": self.misses}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["n_lanes"])  # type: ignore[misc]
        self.hits, self.misses = state["hits"], state["misses"]
