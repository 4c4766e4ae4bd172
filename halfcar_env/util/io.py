"""Atomic file output and CSV writing shared by the NSGA-II study and the leaderboard.

Every result file the project writes goes through :func:`atomic_write`: the content
is written to a temporary file *in the same directory*, flushed and fsync'ed, then
moved over the target with :func:`os.replace`. ``os.replace`` is atomic on POSIX and
Windows when source and target are on the same file system, so a reader (or a run
resumed after ``kill -9``) sees either the complete old file or the complete new
one, never a truncated mix. If anything fails, the temporary file is removed and the
target is left untouched.

CSV files use :func:`format_value` for every cell: floats are written with
``repr`` (the shortest text that round-trips to the same double), so the same
numbers always give byte-identical files on every platform.
"""

from __future__ import annotations

import contextlib
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np

__all__ = [
    "OutputDirectoryError",
    "atomic_write",
    "fsync_directory",
    "remove_leftovers",
    "write_file_set",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_output_dir",
    "check_output_path",
    "csv_text",
    "format_value",
    "read_csv",
    "write_csv",
]

PathLike = str | os.PathLike[str]


class OutputDirectoryError(OSError):
    """An output directory cannot be created or written to (the message says why)."""


@contextlib.contextmanager
def atomic_write(path: PathLike, mode: str = "w", *, fsync: bool = True) -> Iterator[IO[Any]]:
    """Context manager yielding a file object whose content replaces ``path`` on success.

    ``mode`` is ``"w"`` (text, UTF-8, ``\\n`` line endings) or ``"wb"``. The file is
    created with mode 0644 (``mkstemp`` would give 0600; result files are not secret).
    On an exception inside the block the temporary file is deleted, the target is
    not touched and the exception propagates.
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        if mode == "w":
            f: IO[Any] = os.fdopen(fd, "w", encoding="utf-8", newline="\n")
        else:
            f = os.fdopen(fd, "wb")
        with f:
            yield f
            f.flush()
            if fsync:
                # fsync before rename: after a power cut the new name never points
                # at an empty inode (SIGKILL alone would not need it).
                os.fsync(f.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    if fsync:
        fsync_directory(target.parent)  # the rename itself survives a power cut


def fsync_directory(path: PathLike) -> None:
    """fsync a directory, so the names created or replaced in it are durable (POSIX)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. Windows, where directories cannot be opened
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on directories
        pass
    finally:
        os.close(fd)


#: Prefix of the staging directory :func:`write_file_set` writes a new set into.
STAGING_PREFIX = ".staging-"
#: What :func:`remove_leftovers` deletes: temporaries of writers that were killed.
LEFTOVER_PATTERNS = (".*.tmp", f"{STAGING_PREFIX}*", ".write-probe.*")


def write_file_set(directory: PathLike, files: dict[str, bytes], *, remove: Iterable[str] = ()) -> None:
    """Replace a set of files in ``directory`` so that a failure leaves the old set complete.

    Every file is first written (and fsync'ed) into a staging directory beside the
    targets; only when all of them are written are they moved into place, one
    ``os.replace`` each (a rename needs no space, so a full disk fails during staging
    and leaves the old set untouched). ``remove`` names old files that are not part of
    the new set and are deleted after the switch.
    """
    target = Path(directory)
    stage = Path(tempfile.mkdtemp(dir=target, prefix=STAGING_PREFIX))
    try:
        for name, data in files.items():
            with open(stage / name, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(stage / name, 0o644)
        for name in files:
            os.replace(stage / name, target / name)
        for name in remove:
            if name not in files:
                with contextlib.suppress(FileNotFoundError):
                    (target / name).unlink()
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    fsync_directory(target)


def remove_leftovers(directory: PathLike) -> list[str]:
    """Delete the temporaries a killed writer left in ``directory``; returns their names.

    Call it only while holding the directory's :class:`OutputLock` (no live writer).
    """
    removed = []
    for pattern in LEFTOVER_PATTERNS:
        for p in Path(directory).glob(pattern):
            removed.append(p.name)
            if p.is_dir():
                shutil.rmtree(p, ignore_errors=True)
            else:
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
    return sorted(removed)


def atomic_write_bytes(path: PathLike, data: bytes, *, fsync: bool = True) -> None:
    """Replace ``path`` by ``data`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path, "wb", fsync=fsync) as f:
        f.write(data)


def atomic_write_text(path: PathLike, text: str, *, fsync: bool = True) -> None:
    """Replace ``path`` by the UTF-8 ``text`` atomically (see :func:`atomic_write`)."""
    with atomic_write(path, "w", fsync=fsync) as f:
        f.write(text)


def format_value(value: Any) -> str:
    """One CSV cell: floats by ``repr`` (shortest round-trip), ints and strings as text.

    NumPy scalars are converted first, so ``np.float64(0.1)`` and ``0.1`` give the same
    cell. Non-finite floats become ``nan``, ``inf``, ``-inf``; None becomes an empty
    cell. Strings containing a comma, quote or newline are quoted (RFC 4180).
    """
    if value is None:
        return ""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        return repr(value)  # 'inf' / '-inf' for infinities
    if isinstance(value, int):
        return str(value)
    text = str(value)
    if any(c in text for c in ',"\n\r'):
        text = '"' + text.replace('"', '""') + '"'
    return text


def csv_text(header: Sequence[str], rows: Iterable[Sequence[Any]], *, where: str = "csv") -> str:
    """CSV text: one header row, then ``rows``, ``\\n`` line endings, cells by :func:`format_value`.

    Every row must have ``len(header)`` cells (ValueError naming ``where`` otherwise).
    """
    width = len(header)
    lines = [",".join(format_value(h) for h in header)]
    for i, row in enumerate(rows):
        cells = list(row)
        if len(cells) != width:
            raise ValueError(f"{where}: row {i} has {len(cells)} cells, the header has {width}")
        lines.append(",".join(format_value(c) for c in cells))
    return "\n".join(lines) + "\n"


def write_csv(
    path: PathLike,
    header: Sequence[str],
    rows: Iterable[Sequence[Any]],
    *,
    fsync: bool = True,
) -> None:
    """Write :func:`csv_text` to ``path`` atomically (the target is untouched on a bad row)."""
    atomic_write_text(path, csv_text(header, rows, where=str(path)), fsync=fsync)


def read_csv(path: PathLike) -> tuple[list[str], np.ndarray]:
    """Read a numeric CSV written by :func:`write_csv`: (header, float array (n, m)).

    A convenience for tests and reports; every data cell must parse as a float.
    """
    text = Path(path).read_text(encoding="utf-8").splitlines()
    if not text:
        raise ValueError(f"{path} is empty")
    header = text[0].split(",")
    data = [[float(c) for c in line.split(",")] for line in text[1:] if line.strip()]
    arr = np.array(data, dtype=np.float64).reshape(len(data), len(header))
    return header, arr


def check_output_path(path: PathLike) -> Path:
    """Validate an output directory *without creating anything*.

    It must be a non-empty path; if it exists it must be a writable directory,
    otherwise its nearest existing parent must be. Raises
    :class:`OutputDirectoryError` with a plain message.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputDirectoryError("the output directory must be a non-empty path (got '')")
    p = Path(text)
    if p.exists():
        if not p.is_dir():
            raise OutputDirectoryError(f"output path {str(p)!r} exists and is not a directory")
        if not os.access(p, os.W_OK | os.X_OK):
            raise OutputDirectoryError(f"output directory {str(p)!r} is not writable")
        return p
    parent = p.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputDirectoryError(f"cannot create output directory {str(p)!r}: {str(parent)!r} is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputDirectoryError(f"cannot create output directory {str(p)!r}: {str(parent)!r} is not writable")
    return p


def check_output_dir(path: PathLike, *, create: bool = True) -> Path:
    """Make sure ``path`` is (or can become) a writable directory and return it.

    Raises :class:`OutputDirectoryError` with a plain message if ``path`` exists and
    is not a directory, cannot be created, or does not accept new files. The check
    creates and deletes one hidden probe file; nothing else in the directory is
    touched.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputDirectoryError(f"output path {str(p)!r} exists and is not a directory")
    if not p.exists():
        if not create:
            raise OutputDirectoryError(f"output directory {str(p)!r} does not exist")
        try:
            p.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise OutputDirectoryError(
                f"cannot create output directory {str(p)!r}: {exc.strerror or exc}"
            ) from None
    try:
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-probe.", suffix=".tmp")
    except OSError as exc:
        raise OutputDirectoryError(
            f"output directory {str(p)!r} is not writable: {exc.strerror or exc}"
        ) from None
    os.close(fd)
    os.unlink(probe)
    return p
