"""Time-varying driving speed: a piecewise linear v(t) and its exact distance x(t).

A :class:`SpeedProfile` is given by knots (t_i [s], v_i [m/s]); v(t) is v_0 before
t_0, linear between knots and v_last after the last knot.  The front wheel is at
x(t) = integral_0^t v dt', which is piecewise quadratic, so both x(t) and its
inverse t(x) are exact closed forms (no numerical quadrature).  The rear wheel
follows at the wheelbase in *distance*, x_r(t) = x(t) - (a + b): its delay behind
the front wheel is (a + b) / v, eq. (20), only while the speed is constant.

A profile whose knots all have the same speed is a constant speed: its distance
is v t and its sample count the constant-speed rule, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import DT_RANGE, SPEED_RANGE
from ..util.validate import Range, as_finite_array, real, sequence_of_reals, shown

__all__ = ["MAX_SAMPLES", "SpeedLike", "SpeedProfile", "as_speed", "top_speed"]

# Guard against a typo in dt/speed allocating gigabytes.
MAX_SAMPLES = 20_000_000
#: Plausible knot times: far beyond the longest run (MAX_SAMPLES * max dt = 2e6 s),
#: and small enough that v t stays finite.
TIME_RANGE = Range(0.0, 1e9, "s", low_inclusive=True)

#: What the sampling and simulation entry points accept as a speed.
SpeedLike: TypeAlias = "float | SpeedProfile | Sequence[Sequence[float]] | NDArray[np.floating[Any]]"


@dataclass(frozen=True)
class SpeedProfile:
    """Piecewise linear speed v(t) through knots (times[i] [s], speeds[i] [m/s]).

    ``times`` increase strictly from t_0 >= 0; every speed lies in
    ``params.SPEED_RANGE``.  One knot is a constant speed.  Frozen and hashable, so
    it can key the road-sample cache.
    """

    times: tuple[float, ...]  # knot times t_i [s]
    speeds: tuple[float, ...]  # knot speeds v_i [m/s]

    def __post_init__(self) -> None:
        times = sequence_of_reals("speed_profile times", self.times, TIME_RANGE)
        speeds = sequence_of_reals("speed_profile speeds", self.speeds, SPEED_RANGE)
        if len(times) != len(speeds):
            raise ValueError(f"speed_profile needs one speed per time, got {len(times)} times and {len(speeds)} speeds")
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                raise ValueError(
                    f"speed_profile times must be strictly increasing: times[{i}] = {times[i]!r} s "
                    f"<= times[{i - 1}] = {times[i - 1]!r} s"
                )
        object.__setattr__(self, "times", times)  # plain float tuples: hashable, comparable
        object.__setattr__(self, "speeds", speeds)

    @classmethod
    def of(cls, value: Any) -> SpeedProfile:
        """A SpeedProfile, or one from a sequence of (t [s], v [m/s]) pairs (e.g. an (n, 2) array)."""
        if isinstance(value, SpeedProfile):
            return value
        what = "speed_profile must be a SpeedProfile or a non-empty sequence of (t [s], v [m/s]) pairs"
        if not _is_sequence(value) or len(value) == 0:
            raise ValueError(f"{what}, got {shown(value)}")
        for i, pair in enumerate(value):
            if not _is_sequence(pair) or len(pair) != 2:
                raise ValueError(f"{what}; element {i} is not a (t, v) pair: {shown(pair)}")
        # the values themselves (finite, in range, increasing times) are checked by __post_init__
        return cls(tuple(p[0] for p in value), tuple(p[1] for p in value))

    # ------------------------------------------------------------ properties

    @property
    def top_speed(self) -> float:
        """Highest speed of the profile [m/s] (v(t) is linear between knots: a knot's)."""
        return max(self.speeds)

    @property
    def constant_speed(self) -> float | None:
        """The speed [m/s] if v(t) is constant (all knots equal), else None."""
        v0 = self.speeds[0]
        return v0 if all(v == v0 for v in self.speeds) else None

    @cached_property
    def _table(self) -> tuple[NDArray[np.float64], ...]:
        """Per knot: time t_i [s], speed v_i [m/s], distance x_i [m], acceleration a_i [m/s^2].

        a_i is the slope of v on [t_i, t_i+1]; the last knot (v held) has a = 0.
        """
        t = np.array(self.times)
        v = np.array(self.speeds)
        a = np.zeros_like(v)
        a[:-1] = np.diff(v) / np.diff(t)
        x = np.empty_like(v)
        x[0] = v[0] * t[0]  # v_0 held on [0, t_0]
        x[1:] = x[0] + np.cumsum(0.5 * (v[:-1] + v[1:]) * np.diff(t))  # trapezoids are exact here
        for arr in (t, v, x, a):
            arr.flags.writeable = False
        return t, v, x, a

    # ------------------------------------------------------------ evaluation

    def speed(self, t: ArrayLike) -> NDArray[np.float64]:
        """v(t) [m/s] at times t [s] >= 0, same shape as t."""
        ta = _non_negative("t", t, "s")
        return np.asarray(np.interp(ta, self.times, self.speeds), dtype=np.float64).reshape(ta.shape)

    def distance(self, t: ArrayLike) -> NDArray[np.float64]:
        """x(t) = integral_0^t v dt' [m] at times t [s] >= 0 (exact: piecewise quadratic)."""
        ta = _non_negative("t", t, "s")
        c = self.constant_speed
        if c is not None:
            return c * ta  # x = v t, exactly as the constant-speed sampling computes it
        tk, vk, xk, ak = self._table
        j = np.clip(np.searchsorted(tk, ta, side="right") - 1, 0, tk.size - 1)
        s = ta - tk[j]
        x = xk[j] + s * (vk[j] + 0.5 * ak[j] * s)
        return np.asarray(np.where(ta < tk[0], vk[0] * ta, x), dtype=np.float64)  # v_0 held before t_0

    def time_at(self, x: ArrayLike) -> NDArray[np.float64]:
        """t(x) [s], the inverse of :meth:`distance`, at distances x [m] >= 0 (exact).

        Per segment x = x_i + v_i s + a_i s^2 / 2 is solved as
        s = 2 dx / (v_i + sqrt(v_i^2 + 2 a_i dx)): no cancellation as a_i -> 0.
        """
        xa = _non_negative("x", x, "m")
        c = self.constant_speed
        if c is not None:
            return xa / c
        tk, vk, xk, ak = self._table
        j = np.clip(np.searchsorted(xk, xa, side="right") - 1, 0, xk.size - 1)
        dx = xa - xk[j]
        root = np.sqrt(np.maximum(vk[j] ** 2 + 2.0 * ak[j] * dx, 0.0))  # = v(t(x)); clamp rounding
        t = tk[j] + 2.0 * dx / (vk[j] + root)
        return np.asarray(np.where(xa < xk[0], xa / vk[0], t), dtype=np.float64)  # v_0 held before t_0

    def n_samples(self, length: float, dt: float) -> int:
        """floor(T / dt + 1e-9) + 1 samples k dt, T = time_at(length): until the front wheel reaches length.

        Raises ValueError above MAX_SAMPLES (20 million), as ``Road.n_samples`` does.
        """
        dist = real("length", length, Range(0.0, None, "m", low_inclusive=True))
        step = real("dt", dt, DT_RANGE)
        c = self.constant_speed
        duration = dist / c if c is not None else float(self.time_at(dist))
        steps = duration / step + 1e-9  # the constant-speed rule of Road.n_samples
        if not steps < MAX_SAMPLES:  # floor(steps) + 1 > MAX_SAMPLES
            need = math.floor(steps) + 1 if math.isfinite(steps) else steps
            raise ValueError(
                f"sampling {dist:g} m along a speed profile (top speed {self.top_speed:g} m/s) with dt "
                f"{step:g} s needs {need} steps, more than the limit {MAX_SAMPLES}; increase dt or speed"
            )
        return math.floor(steps) + 1


# ------------------------------------------------------------------ helpers


def as_speed(value: Any) -> float | SpeedProfile:
    """A number as a float in SPEED_RANGE (unchanged from a constant speed), else a SpeedProfile."""
    if isinstance(value, SpeedProfile) or _is_sequence(value):
        return SpeedProfile.of(value)
    return real("speed", value, SPEED_RANGE)  # a number, or today's error message for a non-number


def top_speed(speed: float | SpeedProfile) -> float:
    """The highest speed [m/s] of a constant speed or a profile (what the time-step check needs)."""
    return speed.top_speed if isinstance(speed, SpeedProfile) else float(speed)


def _is_sequence(value: Any) -> bool:
    """A list, tuple or array of at least one dimension (not a string, not a 0-d array)."""
    if isinstance(value, np.ndarray):
        return value.ndim > 0
    return isinstance(value, Sequence) and not isinstance(value, (str, bytes))


def _non_negative(name: str, value: ArrayLike, unit: str) -> NDArray[np.float64]:
    arr = as_finite_array(name, value)
    if (arr < 0.0).any():
        raise ValueError(f"{name} must be >= 0 {unit}, got a minimum of {arr.min()!r}")
    return arr
