"""A memory budget every large allocation is checked against *before* it is made.

A typo such as ``segment_length=1e9``, ``num_envs=10**9`` or ``--pop-size 1000000000``
must not allocate gigabytes (or trip the OOM killer) before failing. Callers estimate
what a request needs and call :func:`check_memory`, which raises a ``ValueError``
naming the request, the estimate and the budget.

The budget is half of the machine's physical memory by default (Linux/macOS:
``os.sysconf``; 8 GiB where that is unavailable). Set ``HALFCAR_MEMORY_BUDGET`` (bytes,
or with a suffix ``K``, ``M``, ``G``, ``T``, powers of 1024, e.g. ``16G``) to override it,
or call :func:`set_memory_budget` in code.
"""

from __future__ import annotations

import os
import re
from typing import Final

__all__ = ["ENV_VAR", "check_memory", "format_bytes", "memory_budget", "set_memory_budget"]

ENV_VAR: Final[str] = "HALFCAR_MEMORY_BUDGET"
DEFAULT_FRACTION: Final[float] = 0.5
_FALLBACK: Final[int] = 8 * 1024**3
_UNITS = {"": 1, "K": 1024, "M": 1024**2, "G": 1024**3, "T": 1024**4}
_override: int | None = None


def _physical_memory() -> int:
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):  # pragma: no cover - non-POSIX
        return _FALLBACK


def _parse(text: str) -> int:
    m = re.fullmatch(r"\s*(\d+(?:\.\d+)?)\s*([KMGT]?)i?B?\s*", text.upper())
    if not m:
        raise ValueError(f"{ENV_VAR} must be a size such as 4000000000, 512M or 16G, got {text!r}")
    return int(float(m.group(1)) * _UNITS[m.group(2)])


def memory_budget() -> int:
    """The budget [bytes]: :func:`set_memory_budget`, else ``$HALFCAR_MEMORY_BUDGET``, else half of RAM."""
    if _override is not None:
        return _override
    text = os.environ.get(ENV_VAR)
    if text:
        return _parse(text)
    return int(DEFAULT_FRACTION * _physical_memory())


def set_memory_budget(nbytes: int | None) -> None:
    """Override the budget for this process (None: back to the environment / default)."""
    global _override
    if nbytes is not None and (isinstance(nbytes, bool) or not isinstance(nbytes, int) or nbytes <= 0):
        raise ValueError(f"the memory budget must be a positive int of bytes or None, got {nbytes!r}")
    _override = nbytes


def format_bytes(n: float) -> str:
    """1.5 GB, 320 MB, 12 kB (powers of 1000)."""
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{int(n)} B"


def check_memory(nbytes: float, what: str, hint: str = "") -> None:
    """ValueError if ``what`` would need more than the budget (``nbytes`` estimated)."""
    budget = memory_budget()
    if nbytes > budget:
        tail = f"; {hint}" if hint else ""
        raise ValueError(
            f"{what} needs about {format_bytes(nbytes)}, more than the memory budget of "
            f"{format_bytes(budget)} (set {ENV_VAR}, e.g. 16G, to change it){tail}"
        )
