"""An exclusive lock on an output directory for the whole of a run.

Two runs writing into one directory would leave a mix of both runs' files.
:class:`OutputLock` takes an exclusive ``fcntl.flock`` on ``DIR/.lock`` (non-blocking):
a second run fails at once with a message naming the holder (pid, host, command,
start time). The operating system drops the lock when the holder exits, SIGKILL
included, so a killed run never leaves a stale lock behind (the file stays, empty of
meaning, and is reused). POSIX only; elsewhere the lock is a no-op.
"""

from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path
from types import TracebackType
from typing import IO, Any

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = ["LOCK_NAME", "OutputLock", "OutputLockedError"]

LOCK_NAME = ".lock"


class OutputLockedError(OSError):
    """Another run holds the output directory (the message names it)."""


class OutputLock:
    """``with OutputLock(out):`` -- hold ``out/.lock`` exclusively (``out`` must exist)."""

    def __init__(self, directory: str | os.PathLike[str], what: str = "run") -> None:
        self.path = Path(directory) / LOCK_NAME
        self.what = what
        self._file: IO[str] | None = None

    def __enter__(self) -> OutputLock:
        f = open(self.path, "a+", encoding="utf-8")
        if fcntl is not None:
            try:
                fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.seek(0)
                what, holder = _describe(f.read())
                f.close()
                raise OutputLockedError(
                    f"{str(self.path.parent)!r} is in use by another {what or self.what} ({holder}); "
                    f"wait for it to finish or choose another output directory"
                ) from None
        f.seek(0)
        f.truncate()
        f.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "command": " ".join(sys.argv),
                            "started": time.strftime("%Y-%m-%d %H:%M:%S"), "what": self.what}) + "\n")  # fmt: skip
        f.flush()
        self._file = f
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:  # fmt: skip
        if self._file is not None:
            if fcntl is not None:
                fcntl.flock(self._file.fileno(), fcntl.LOCK_UN)
            self._file.close()
            self._file = None


def _describe(text: str) -> tuple[str | None, str]:
    """(what the holder is, e.g. "leaderboard", or None if unknown; who it is)."""
    try:
        info: dict[str, Any] = json.loads(text)
        what = info.get("what")
        return (what if isinstance(what, str) else None,
                f"pid {info['pid']} on {info['host']}, started {info['started']}: {info['command']}")  # fmt: skip
    except (ValueError, KeyError, TypeError, AttributeError):  # AttributeError: valid JSON, not a dict
        return None, "a process that is starting up"
