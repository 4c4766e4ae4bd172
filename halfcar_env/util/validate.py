"""The one set of input validators of the package (core, env, study and leaderboard CLIs).

Every check raises ``ValueError`` with a message that names the input, the valid
range or choices, and the value received, e.g. ``speed must be a finite number in
(0, 100] m/s, got 1e-310``. Numbers are real ints or floats (NumPy scalars
included); ``bool``, complex numbers and strings are not numbers here, so
``speed=True`` or ``speed="20"`` is rejected rather than read as 1 or 20.

:class:`Range` names a plausible physical range once; the modules that own a
quantity define its range (e.g. ``simulate.SPEED_RANGE``) and every entry point
checks against that object.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MAX_SEED",
    "Range",
    "as_finite_array",
    "choice",
    "flag",
    "integer",
    "is_real",
    "positive",
    "real",
    "seed",
    "shown",
]

#: Largest seed accepted (NumPy's SeedSequence takes any int >= 0; 2**63 - 1 keeps
#: seeds representable as int64 in arrays and files).
MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class Range:
    """A closed or half-open interval of plausible values, with its unit."""

    low: float | None = None
    high: float | None = None
    unit: str = ""
    low_inclusive: bool = False
    high_inclusive: bool = True

    def contains(self, v: float) -> bool:
        if self.low is not None and (v < self.low or (v == self.low and not self.low_inclusive)):
            return False
        return not (self.high is not None and (v > self.high or (v == self.high and not self.high_inclusive)))

    def describe(self) -> str:
        """``in (0, 100] m/s``, ``> 0 N``, ``>= 0`` ..."""
        unit = f" {self.unit}" if self.unit else ""
        if self.low is not None and self.high is not None:
            lo = "[" if self.low_inclusive else "("
            hi = "]" if self.high_inclusive else ")"
            return f"in {lo}{self.low:g}, {self.high:g}{hi}{unit}"
        if self.low is not None:
            return f"{'>=' if self.low_inclusive else '>'} {self.low:g}{unit}"
        if self.high is not None:
            return f"{'<=' if self.high_inclusive else '<'} {self.high:g}{unit}"
        return f"finite{unit}"


def shown(value: Any, limit: int = 200) -> str:
    """``repr(value)`` for an error message: one line, at most ``limit`` characters.

    ``repr`` refuses ints of more than 4300 digits (a ValueError about int-to-str
    conversion, which would hide the real message): those are shown by their size.
    """
    try:
        text = repr(value)
    except ValueError:  # an int over 4300 digits, or a container holding one
        if isinstance(value, int):
            return f"{'a negative' if value < 0 else 'an'} int of {value.bit_length()} bits"
        return f"a {type(value).__name__} holding an int too long to print"
    text = text.replace("\n", " ")
    return text if len(text) <= limit else text[: limit - 3] + "..."


def is_real(value: Any) -> bool:
    """An int or float (NumPy scalars too), not a bool, complex or string."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def real(name: str, value: Any, rng: Range | None = None) -> float:
    """``value`` as a finite float inside ``rng``; ValueError otherwise."""
    rng = rng or Range()
    unit = f" [{rng.unit}]" if rng.unit else ""
    if rng.low == 0.0 and not rng.low_inclusive and rng.high is None:
        what = f"a positive finite number{unit}"
    elif rng.low is None and rng.high is None:
        what = f"a finite number{unit}"
    else:
        what = f"a finite number {rng.describe()}"
    if not is_real(value):
        raise ValueError(f"{name} must be {what}, got {shown(value)}")
    try:
        v = float(value)
    except OverflowError:  # an int beyond float64, e.g. 10**400
        v = math.inf
    if not math.isfinite(v) or not rng.contains(v):
        raise ValueError(f"{name} must be {what}, got {shown(value)}")
    return v


def positive(name: str, value: Any, unit: str = "", *, allow_zero: bool = False, high: float | None = None) -> float:
    """A finite number > 0 (or >= 0), optionally <= ``high``."""
    return real(name, value, Range(0.0, high, unit, low_inclusive=allow_zero))


def integer(name: str, value: Any, *, low: int | None = None, high: int | None = None) -> int:
    """An int (not a bool) in [low, high]."""
    bounds = " and ".join(p for p in (f">= {low}" if low is not None else "",
                                       f"<= {high}" if high is not None else "") if p)  # fmt: skip
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if ok and ((low is not None and value < low) or (high is not None and value > high)):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be an int{' ' + bounds if bounds else ''}, got {shown(value)}")
    return int(value)


def choice(name: str, value: Any, options: Collection[Any]) -> Any:
    """``value`` if it is one of ``options``."""
    try:
        ok = value in options
    except TypeError:  # unhashable
        ok = False
    if not ok:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}; got {shown(value)}")
    return value


def flag(name: str, value: Any) -> bool:
    """True or False (NumPy bools included), nothing else."""
    if not isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{name} must be True or False, got {shown(value)}")
    return bool(value)


def seed(name: str, value: Any, *, optional: bool = True) -> int | None:
    """None (if ``optional``) or an int seed in [0, 2**63 - 1]."""
    if value is None and optional:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or not 0 <= value <= MAX_SEED:
        prefix = "None or " if optional else ""
        raise ValueError(f"{name} must be {prefix}an int in [0, 2**63 - 1], got {shown(value)}")
    return int(value)


def as_finite_array(name: str, x: ArrayLike, min_ndim: int = 0) -> NDArray[np.float64]:
    """A float64 array with no NaN or inf and at least ``min_ndim`` dimensions.

    Complex input is rejected (its imaginary part would be silently dropped).
    """
    if np.iscomplexobj(x):
        raise ValueError(f"{name} must be real numbers, got complex values")
    try:
        arr = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name} must be numeric array-like: {exc}") from None
    if arr.ndim < min_ndim:
        raise ValueError(f"{name} must have at least {min_ndim} dimension(s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return arr


def sequence_of_reals(name: str, value: Any, rng: Range | None = None) -> tuple[float, ...]:
    """A non-empty flat sequence of numbers, each in ``rng``."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)) or len(value) == 0:
        raise ValueError(f"{name} must be a non-empty sequence of numbers, got {shown(value)}")
    return tuple(real(f"{name}[{i}]", v, rng) for i, v in enumerate(value))
