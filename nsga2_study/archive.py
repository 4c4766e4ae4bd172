"""The best-so-far archive of a study and its hypervolume, optionally in a helper process.

The archive is the non-dominated set of every design that has ever been on the
population's first front (in normalised objectives). Points only leave it when a
new point dominates them, so its hypervolume can only grow: it is the ``hv``
column of ``hypervolume.csv``. moocore (pymoo's own hypervolume backend) does both
the dominance filter and the hypervolume; nothing of either is re-implemented.

At the paper's scale the archive grows to ~2 x 10^4 points and updating it costs
~5-10 ms per generation, about as much as evaluating the population. That work is
independent of the optimisation, so for long runs it runs in a helper process
(``--hv-helper``, automatic from 500 generations) on the core that NSGA-II's
single-threaded Python leaves idle between evaluations; results are identical to
the inline computation (same operations, same order). The helper is a ``spawn`` process
importing only NumPy and moocore. It exits when the main process does, even after
SIGKILL, because its command pipe then reaches end-of-file.
"""

from __future__ import annotations

import multiprocessing as mp
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["HypervolumeArchive"]


def _update(archive: NDArray[np.float64], new: NDArray[np.float64], ref: NDArray[np.float64]) -> tuple[NDArray[np.float64], float]:
    import moocore

    if len(new):
        merged = np.vstack([archive, new])
        # keep_weakly=False keeps the first of duplicated points: an archived point is
        # never dropped for an equal newcomer, so the hypervolume cannot decrease.
        archive = merged[moocore.is_nondominated(merged)]
    hv = float(moocore.hypervolume(archive, ref=ref)) if len(archive) else 0.0
    return archive, hv


def _serve(commands: Any, results: Any, archive: NDArray[np.float64], ref: NDArray[np.float64]) -> None:  # pragma: no cover - runs in the helper
    """Helper loop: ("add", gen, points) -> ("hv", gen, hv, size); ("sync",) -> ("state", archive)."""
    try:
        while True:
            msg = commands.recv()
            if msg[0] == "add":
                archive, hv = _update(archive, msg[2], ref)
                results.send(("hv", msg[1], hv, len(archive)))
            elif msg[0] == "sync":
                results.send(("state", archive))
            else:
                break
    except (EOFError, OSError, KeyboardInterrupt):  # the main process is gone
        pass


def _peak_rss_mb(pid: int) -> float | None:
    """Peak resident memory of a process [MB] from /proc (None where unavailable)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return None


class HypervolumeArchive:
    """Archive + hypervolume per generation; ``background`` moves the work to a helper.

    Call :meth:`add` once per generation with that generation's new first-front
    points (already normalised); :meth:`sync` returns ``[(hv, archive size), ...]``
    for every generation added so far (it waits for the helper). Pickling syncs
    first and stores only the archive and the results, so a checkpoint restores it
    exactly; the helper is started again on the next :meth:`add`.
    """

    def __init__(self, ref: NDArray[np.float64], background: bool = False) -> None:
        self.ref = np.asarray(ref, dtype=np.float64).copy()
        self.background = background
        self.archive = np.empty((0, self.ref.size))
        self.results: list[tuple[float, int]] = []
        self._pending = 0
        self.helper_peak_mb: float | None = None  # the helper's peak RSS (Linux), for benchmarks
        self._proc: Any = None
        self._commands: Any = None
        self._replies: Any = None

    # ------------------------------------------------------------- helper process

    def _start(self) -> bool:
        if self._proc is not None:
            return True
        try:
            ctx = mp.get_context("spawn")
            cmd_recv, cmd_send = ctx.Pipe(duplex=False)
            res_recv, res_send = ctx.Pipe(duplex=False)
            proc = ctx.Process(target=_serve, args=(cmd_recv, res_send, self.archive, self.ref),
                               daemon=True, name="nsga2-hv-archive")  # fmt: skip
            proc.start()
        except (AssertionError, OSError, RuntimeError):
            # e.g. inside a daemonic Dask worker, which may not have children
            self.background = False
            return False
        cmd_recv.close()  # only the helper reads commands: EOF there when we die
        res_send.close()
        self._proc, self._commands, self._replies = proc, cmd_send, res_recv
        return True

    def _receive(self, block: bool) -> Any:
        while block or self._replies.poll():
            if self._replies.poll(1.0):
                msg = self._replies.recv()
                if msg[0] == "hv":
                    self.results.append((msg[2], msg[3]))
                    self._pending -= 1
                    continue
                return msg
            if not self._proc.is_alive():
                raise RuntimeError(f"the hypervolume helper process died (exit code {self._proc.exitcode})")
        return None

    def close(self) -> None:
        """Stop the helper (after :meth:`sync`, nothing is lost)."""
        if self._proc is not None:
            self.helper_peak_mb = _peak_rss_mb(self._proc.pid)
            try:
                self._commands.send(("stop",))
            except OSError:
                pass
            self._proc.join(timeout=5)
            if self._proc.is_alive():
                self._proc.terminate()
            self._commands.close()
            self._replies.close()
            self._proc = self._commands = self._replies = None

    # ------------------------------------------------------------------ interface

    def add(self, generation: int, points: NDArray[np.float64]) -> None:
        """Queue (background) or apply (inline) one generation's new first-front points."""
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, self.ref.size)
        if self.background and self._start():
            self._receive(block=False)  # drain replies so the helper never blocks
            self._commands.send(("add", int(generation), points))
            self._pending += 1
            return
        self.archive, hv = _update(self.archive, points, self.ref)
        self.results.append((hv, int(len(self.archive))))

    def latest(self) -> float:
        """The most recent hypervolume known without waiting (NaN before the first)."""
        if self._proc is not None:
            self._receive(block=False)
        return self.results[-1][0] if self.results else float("nan")

    def sync(self) -> list[tuple[float, int]]:
        """Wait for every queued generation; return all (hv, size) results."""
        if self._proc is not None:
            self._commands.send(("sync",))
            msg = self._receive(block=True)
            assert msg is not None and msg[0] == "state" and self._pending == 0
            self.archive = msg[1]
        return self.results

    def __getstate__(self) -> dict[str, Any]:
        self.sync()
        return {"ref": self.ref, "background": self.background, "archive": self.archive,
                "results": list(self.results)}  # fmt: skip

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["ref"], state["background"])  # type: ignore[misc]
        self.archive = state["archive"]
        self.results = list(state["results"])

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass
