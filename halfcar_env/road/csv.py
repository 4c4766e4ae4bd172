"""Measured road profiles as CSV: ``distance [m],height [m]`` rows, read and written.

Reading validates every line and names the file and the line of the first problem
(:func:`read_profile`); writing is atomic (:func:`write_profile`), so a reader never
sees a half-written road, even if the writer dies mid-write.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Iterable

from ..util.io import atomic_write_text

__all__ = ["HEADER", "read_profile", "write_profile"]

HEADER = "distance [m],height [m]"


def read_profile(path: str | os.PathLike[str]) -> tuple[list[float], list[float]]:
    """Distances and heights of a road CSV; ValueError names the offending line.

    One header row is allowed (detected as a non-numeric first row); blank lines
    are skipped.
    """
    xs: list[float] = []
    ys: list[float] = []
    line = 0
    seen_row = False  # a header is allowed only as the first non-blank row

    def fail(problem: str) -> ValueError:
        return ValueError(f"{path} line {max(line, 1)}: {problem}")

    with open(path, newline="", encoding="utf-8-sig") as f:
        reader = csv.reader(f)
        for row in reader:
            line = reader.line_num
            if not any(c.strip() for c in row):
                continue  # blank line
            if len(row) != 2:
                raise fail(f"expected 2 columns (distance, height), got {len(row)}")
            values = [_to_float(c) for c in row]
            if values == [None, None] and not seen_row:
                seen_row = True  # header row
                continue
            seen_row = True
            for col, cell, v in zip(("distance", "height"), row, values):
                if v is None:
                    raise fail(f"{col} {cell.strip()!r} is not a number")
                if not math.isfinite(v):
                    raise fail(f"{col} {cell.strip()!r} is not finite")
            xd, yd = values
            assert xd is not None and yd is not None
            if xs and xd <= xs[-1]:
                raise fail(f"distance {xd!r} is not greater than the previous {xs[-1]!r}")
            xs.append(xd)
            ys.append(yd)
    if len(xs) < 2:
        raise fail(f"file ends after {len(xs)} data row(s); at least 2 are needed")
    return xs, ys


def write_profile(path: str | os.PathLike[str], x: Iterable[float], y: Iterable[float]) -> None:
    """Write ``distance [m],height [m]`` rows (shortest round-trip floats), atomically."""
    body = "".join(f"{xi:.17g},{yi:.17g}\n" for xi, yi in zip(x, y))
    atomic_write_text(path, HEADER + "\n" + body)


def _to_float(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None
