"""Measured road profiles as CSV: ``distance [m],height [m]`` rows, read and written.

Reading validates every line and names the file and the line of the first problem
(:func:`read_profile`); writing is atomic (:func:`write_profile`), so a reader never
sees a half-written road, even if the writer dies mid-write.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Callable, Iterable

from ..util.io import atomic_write_text
from ..util.validate import Range

__all__ = ["HEADER", "HEIGHT_RANGE", "LENGTH_RANGE", "MIN_SPACING", "profile_text", "read_profile", "write_profile"]

HEADER = "distance [m],height [m]"
#: Plausible road heights [m] (relative or absolute elevations alike).
HEIGHT_RANGE = Range(-1e4, 1e4, "m", low_inclusive=True)
#: Smallest spacing of measured points [m]: closer points make the spline's slopes overflow.
MIN_SPACING = 1e-9
#: Plausible length of a measured road [m] (its last distance minus its first): far longer
#: spans overflow the spline (NaN slopes from ~1e155 m) and the sample count.
LENGTH_RANGE = Range(0.0, 1e7, "m")


def read_profile(path: str | os.PathLike[str]) -> tuple[list[float], list[float]]:
    """Distances and heights of a road CSV; ValueError names the file and the offending line.

    One header row is allowed (detected as a non-numeric first row); blank lines
    are skipped. Heights must lie in :data:`HEIGHT_RANGE`, distances increase by at
    least :data:`MIN_SPACING`; the file must be UTF-8 text.
    """
    xs: list[float] = []
    ys: list[float] = []
    state = {"line": 0, "seen_row": False}  # a header is allowed only as the first non-blank row

    def fail(problem: str) -> ValueError:
        return ValueError(f"{path} line {max(state['line'], 1)}: {problem}")

    try:
        with open(path, newline="", encoding="utf-8-sig") as f:
            reader = csv.reader(f)
            while True:
                try:
                    row = next(reader)
                except StopIteration:
                    break
                except UnicodeDecodeError:  # decoded a chunk ahead of the rows: find the line in the bytes
                    state["line"] = _first_non_utf8_line(path)
                    raise fail("not UTF-8 text (a road CSV holds 'distance [m],height [m]' rows)") from None
                except csv.Error as exc:
                    state["line"] = reader.line_num
                    raise fail(f"malformed CSV: {exc}") from None
                state["line"] = reader.line_num
                _add_row(row, xs, ys, state, fail)
    except IsADirectoryError:
        raise ValueError(f"{path} is a directory, not a road CSV file") from None
    if len(xs) < 2:
        raise fail(f"file ends after {len(xs)} data row(s); at least 2 are needed")
    return xs, ys


def _add_row(row: list[str], xs: list[float], ys: list[float], state: dict, fail: Callable[[str], ValueError]) -> None:
    """Validate one row and append it (a first non-numeric row is the header)."""
    if not any(c.strip() for c in row):
        return  # blank line
    if len(row) != 2:
        raise fail(f"expected 2 columns (distance, height), got {len(row)}")
    values = [_to_float(c) for c in row]
    if values == [None, None] and not state["seen_row"]:
        state["seen_row"] = True  # header row
        return
    state["seen_row"] = True
    for col, cell, v in zip(("distance", "height"), row, values):
        if v is None:
            raise fail(f"{col} {cell.strip()[:40]!r} is not a number")
        if not math.isfinite(v):
            raise fail(f"{col} {cell.strip()[:40]!r} is not finite")
    xd, yd = values
    assert xd is not None and yd is not None
    if not HEIGHT_RANGE.contains(yd):
        raise fail(f"height {yd!r} is outside the plausible range {HEIGHT_RANGE.describe()}")
    if xs and not xd - xs[-1] >= MIN_SPACING:  # not xd >= xs[-1] + MIN_SPACING: that sum rounds at 1e10 m
        raise fail(f"distance {xd!r} is not greater than the previous {xs[-1]!r} by at least {MIN_SPACING:g} m")
    xs.append(xd)
    ys.append(yd)


def profile_text(x: Iterable[float], y: Iterable[float]) -> str:
    """``distance [m],height [m]`` rows (17 significant digits: reading back gives the same doubles)."""
    return HEADER + "\n" + "".join(f"{xi:.17g},{yi:.17g}\n" for xi, yi in zip(x, y))


def write_profile(path: str | os.PathLike[str], x: Iterable[float], y: Iterable[float]) -> None:
    """Write :func:`profile_text` to ``path`` atomically."""
    atomic_write_text(path, profile_text(x, y))


def _first_non_utf8_line(path: str | os.PathLike[str]) -> int:
    """Number of the first line of ``path`` that is not UTF-8 (1 if none is found)."""
    with open(path, "rb") as f:
        for number, raw in enumerate(f, 1):
            try:
                raw.decode("utf-8-sig" if number == 1 else "utf-8")
            except UnicodeDecodeError:
                return number
    return 1


def _to_float(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None
