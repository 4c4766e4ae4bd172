"""Road profiles: synthetic ISO 8608 roads (see iso8608.py), composite and measured roads.

A :class:`Road` is a height profile y(x) over distance x [m], stored as a piecewise
cubic Hermite curve (node distances, heights and slopes).  Synthetic roads are
generated in the *spatial* domain from the ISO 8608 displacement PSD, eq. (1), so a
single road serves every speed; :meth:`Road.sample` turns it into the time-domain
wheel inputs of the half-car model for one speed, including the rear-wheel lag of
eq. (20) and the road vertical velocity needed by the tire damping of eq. (13)
(NOTES item 3).  The speed is a constant or a time-varying :class:`SpeedProfile`
(speed.py); the rear wheel always follows the front at the wheelbase in distance.

Paper: Fossati & Miguel, section 2; interpretations in NOTES.md items 4, 5, 8.
"""

from __future__ import annotations

import math
import os
import threading
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from ..params import DT_RANGE
from ..util.validate import positive, real
from .csv import HEIGHT_RANGE, LENGTH_RANGE, MIN_SPACING, read_profile, write_profile
from .eq3 import segment_nodes, synthesise_segment
from .hermite import hermite_kernel
from .iso8608 import (
    DEFAULT_BAND,
    ISO8608_LIMITS,
    WAVINESS,
    check_band,
    check_classes,
    check_min_length,
    check_segment_lengths,
)
from .speed import MAX_SAMPLES, SpeedLike, SpeedProfile, as_speed

__all__ = ["Road", "RoadInputs"]

LEVELS = {"lower": 0, "mean": 1, "upper": 2}
_CACHE_SIZE = 8
# MAX_SAMPLES (speed.py) guards against a typo in dt/speed allocating gigabytes.


# ---------------------------------------------------------------------- data types


def _readonly(a: ArrayLike) -> NDArray[np.float64]:
    arr = np.array(a, dtype=np.float64)  # private copy: never freeze a caller's array
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, eq=False)
class RoadInputs:
    """Time-domain road inputs under both wheels for one (speed, dt, wheelbase).

    ``z_*`` are road heights [m] and ``zd_*`` road vertical velocities [m/s] under
    the front and rear wheel at times ``t`` [s].  All arrays are read-only.
    ``speed`` is a constant [m/s] or a :class:`SpeedProfile`.
    """

    t: NDArray[np.float64]
    z_front: NDArray[np.float64]
    zd_front: NDArray[np.float64]
    z_rear: NDArray[np.float64]
    zd_rear: NDArray[np.float64]
    speed: float | SpeedProfile
    dt: float
    wheelbase: float

    def __post_init__(self) -> None:
        n = np.shape(self.t)
        for name in ("t", "z_front", "zd_front", "z_rear", "zd_rear"):
            arr = _readonly(getattr(self, name))
            if arr.ndim != 1 or arr.shape != n:
                raise ValueError(f"RoadInputs.{name} must be 1-D with shape {n}, got {arr.shape}")
            object.__setattr__(self, name, arr)

    @property
    def n_steps(self) -> int:
        """Number of time samples."""
        return int(self.t.size)

    @property
    def tau(self) -> float:
        """Rear-wheel lag [s], eq. (20): tau = (a + b) / v (constant speeds only)."""
        v = self.speed.constant_speed if isinstance(self.speed, SpeedProfile) else self.speed
        if v is None:
            raise ValueError(
                "RoadInputs.tau is undefined for a time-varying speed profile: the rear wheel follows at "
                "the wheelbase in distance, so its delay varies with speed; use x_front and wheel_speed"
            )
        return self.wheelbase / v

    @property
    def x_front(self) -> NDArray[np.float64]:
        """Front-wheel position [m] per sample (the rear wheel is at x_front - wheelbase)."""
        x = self.speed.distance(self.t) if isinstance(self.speed, SpeedProfile) else self.speed * self.t
        return _readonly(x)

    @property
    def wheel_speed(self) -> NDArray[np.float64]:
        """Driving speed [m/s] per sample (both wheels move at it)."""
        v = self.speed.speed(self.t) if isinstance(self.speed, SpeedProfile) else np.full(self.t.shape, self.speed)
        return _readonly(v)


_META = ("road_class", "segments", "band", "seed", "level", "waviness")


class Road:
    """Immutable road height profile y(x) as a piecewise cubic Hermite curve.

    ``x_nodes`` start at 0 and increase strictly; ``y_nodes`` are heights [m] and
    ``dydx_nodes`` slopes [-] (all read-only).  Between nodes the height is the cubic
    Hermite interpolant and the slope its exact derivative, so the curve is C1.
    Outside [0, length] the road holds its end height with zero slope: a flat lead-in
    and run-out, needed because the rear wheel starts a wheelbase *behind* x = 0.

    Build one with :meth:`iso8608` (synthetic), :meth:`from_samples` or
    :meth:`from_csv` (measured), or directly from node arrays.  Metadata:
    ``road_class`` (single-class synthetic roads), ``segments`` ((class, start [m],
    end [m]) per synthetic segment, empty for measured roads), and for synthetic
    roads ``band``, ``seed`` (the int seed, None for a Generator), ``level``,
    ``waviness``.
    """

    __slots__ = ("x_nodes", "y_nodes", "dydx_nodes", *_META, "_cache", "_lock")

    x_nodes: NDArray[np.float64]
    y_nodes: NDArray[np.float64]
    dydx_nodes: NDArray[np.float64]
    road_class: str | None
    segments: tuple[tuple[str, float, float], ...]
    band: tuple[float, float] | None
    seed: int | None
    level: str | None
    waviness: float | None
    _cache: OrderedDict[tuple[float | SpeedProfile, float, float], RoadInputs]
    _lock: threading.Lock

    def __init__(
        self,
        x_nodes: ArrayLike,
        y_nodes: ArrayLike,
        dydx_nodes: ArrayLike,
        *,
        road_class: str | None = None,
        segments: Sequence[tuple[str, float, float]] = (),
        band: tuple[float, float] | None = None,
        seed: int | None = None,
        level: str | None = None,
        waviness: float | None = None,
    ) -> None:
        x, y, s = _check_profile(x_nodes=x_nodes, y_nodes=y_nodes, dydx_nodes=dydx_nodes)
        if x[0] != 0.0:
            raise ValueError(f"x_nodes must start at 0, got {x[0]}")
        if road_class is not None and road_class not in ISO8608_LIMITS:
            raise ValueError(f"road_class must be None or one of {', '.join(ISO8608_LIMITS)}")
        setter = object.__setattr__  # bypass the immutability guard, here only
        for name, value in (("x_nodes", x), ("y_nodes", y), ("dydx_nodes", s)):
            setter(self, name, _readonly(value))
        meta = (road_class, tuple(segments), band, seed, level, waviness)
        for name, item in zip(_META, meta):
            setter(self, name, item)
        setter(self, "_cache", OrderedDict())
        setter(self, "_lock", threading.Lock())

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"Road is immutable; cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"Road is immutable; cannot delete {name!r}")

    # The sample cache and its lock are per-process scratch: not pickled.
    def __getstate__(self) -> dict[str, Any]:
        return {k: getattr(self, k) for k in ("x_nodes", "y_nodes", "dydx_nodes", *_META)}

    def __setstate__(self, state: dict[str, Any]) -> None:
        Road.__init__(self, **state)

    def __repr__(self) -> str:
        classes = "".join(c for c, _, _ in self.segments)
        kind = f"classes={classes!r}" if classes else "measured"
        return f"Road({kind}, length={self.length:g} m, nodes={self.x_nodes.size})"

    @property
    def length(self) -> float:
        """Road length [m] (distance of the last node)."""
        return float(self.x_nodes[-1])

    def evaluate(self, x: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Height [m] and slope dy/dx [-] at distances x [m] (one node search for both)."""
        xa = np.asarray(x, dtype=np.float64)
        if not np.isfinite(xa).all():
            raise ValueError("road distance x must be finite (got NaN or inf)")
        xf = np.ascontiguousarray(xa.ravel())
        y = np.empty_like(xf)
        s = np.empty_like(xf)
        hermite_kernel(self.x_nodes, self.y_nodes, self.dydx_nodes, xf, 1.0, y, s)
        return y.reshape(xa.shape), s.reshape(xa.shape)

    def height(self, x: ArrayLike) -> NDArray[np.float64]:
        """Road height [m] at distances x [m] (scalar in gives a 0-d array)."""
        return self.evaluate(x)[0]

    def slope(self, x: ArrayLike) -> NDArray[np.float64]:
        """Road slope dy/dx [-] at distances x [m] (0 outside [0, length])."""
        return self.evaluate(x)[1]

    def vertical_velocity(self, x: ArrayLike, speed: float) -> NDArray[np.float64]:
        """Road vertical velocity [m/s] seen by a wheel at x moving at speed [m/s].

        dz_R/dt = v dy/dx, the input of the tire damping term in eq. (13) (NOTES item 3).
        """
        v = float(speed)
        if not math.isfinite(v):
            raise ValueError(f"speed must be finite [m/s], got {speed!r}")
        return v * self.slope(x)

    def sample(self, speed: SpeedLike, dt: float, wheelbase: float) -> RoadInputs:
        """Wheel inputs at t_k = k dt, k = 0 .. n_steps - 1, for a constant speed or a profile.

        n_steps = floor(length / speed / dt + 1e-9) + 1: the run ends when the front
        wheel reaches the road end.  The front wheel is at x = v t and the rear wheel
        at x = v t - wheelbase, i.e. the same road delayed by tau = wheelbase / v,
        eq. (20); while t < tau the rear wheel is on the flat lead-in.

        ``speed`` may also be a :class:`SpeedProfile` (or its (t, v) pairs): the front
        wheel is then at x_k = distance(t_k), the rear wheel at x_k - wheelbase (it
        follows at the wheelbase in distance, so its delay varies with speed) and both
        see dz/dt = v(t_k) dy/dx; n_steps is :meth:`SpeedProfile.n_samples`.  A
        profile of one constant speed gives the constant-speed numbers bit for bit.

        Results are cached per (speed or profile, dt, wheelbase) (LRU, 8 entries): a
        repeat call returns the same read-only object.
        """
        v, step, wb = _check_run(speed, dt, wheelbase)
        key = (v, step, wb)
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None:
                self._cache.move_to_end(key)
                return hit
        table = np.asarray(self.sample_table(v, step, wb, dtype=np.float64), dtype=np.float64)
        inputs = RoadInputs(
            t=np.arange(table.shape[0], dtype=np.float64) * step,
            z_front=table[:, 0], zd_front=table[:, 1], z_rear=table[:, 2], zd_rear=table[:, 3],
            speed=v, dt=step, wheelbase=wb,
        )  # fmt: skip
        with self._lock:
            self._cache[key] = inputs
            self._cache.move_to_end(key)
            while len(self._cache) > _CACHE_SIZE:
                self._cache.popitem(last=False)
        return inputs

    def n_samples(self, speed: SpeedLike, dt: float) -> int:
        """floor(length / speed / dt + 1e-9) + 1: the run ends when the front wheel reaches the end.

        For a :class:`SpeedProfile` length / speed becomes the time the front wheel
        reaches the end (:meth:`SpeedProfile.n_samples`).  Raises ValueError above 20
        million samples, so a typo in speed or dt cannot allocate gigabytes.
        """
        v = as_speed(speed)
        step = real("dt", dt, DT_RANGE)
        if isinstance(v, SpeedProfile):
            return v.n_samples(self.length, step)
        steps = self.length / v / step + 1e-9  # inf for an absurd length: no floor() of it
        if not steps < MAX_SAMPLES:  # floor(steps) + 1 > MAX_SAMPLES
            need = math.floor(steps) + 1 if math.isfinite(steps) else steps
            raise ValueError(
                f"sampling {self.length:g} m at speed {v:g} m/s with dt {step:g} s needs "
                f"{need} steps, more than the limit {MAX_SAMPLES}; increase dt or speed"
            )
        return math.floor(steps) + 1

    def sample_table(
        self,
        speed: SpeedLike,
        dt: float,
        wheelbase: float,
        out: NDArray[np.floating] | None = None,
        dtype: type = np.float64,
    ) -> NDArray[np.floating]:
        """Uncached wheel inputs ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]`` per sample, (n, 4).

        Written straight into ``out`` if given (e.g. a float32 control-mode table);
        :meth:`sample` is the cached float64 view of the same numbers.  ``speed`` is a
        constant [m/s] or a :class:`SpeedProfile` (see :meth:`sample`).
        """
        v, step, wb = _check_run(speed, dt, wheelbase)
        n_steps = self.n_samples(v, step)
        if out is None:
            out = np.empty((n_steps, 4), dtype=dtype)
        elif out.shape[0] < n_steps or out.shape[1:] != (4,):
            raise ValueError(f"out must have shape (>= {n_steps}, 4), got {out.shape}")
        if isinstance(v, SpeedProfile):
            c = v.constant_speed
            if c is None:
                return self._profile_table(v, step, wb, out[:n_steps])
            v = c  # a constant profile takes the constant-speed path: the same numbers, bit for bit
        x_front = v * (np.arange(n_steps, dtype=np.float64) * step)
        xn, yn, sn = self.x_nodes, self.y_nodes, self.dydx_nodes
        hermite_kernel(xn, yn, sn, x_front, v, out[:n_steps, 0], out[:n_steps, 1])
        # eq. (20): the rear wheel lags by wheelbase / v; dz_R/dt = v dy/dx (NOTES item 3)
        hermite_kernel(xn, yn, sn, x_front - wb, v, out[:n_steps, 2], out[:n_steps, 3])
        return out[:n_steps]

    def _profile_table(
        self, profile: SpeedProfile, step: float, wb: float, out: NDArray[np.floating]
    ) -> NDArray[np.floating]:
        """:meth:`sample_table` rows for a time-varying speed, written into ``out`` (n, 4).

        Front wheel at x_k = distance(t_k); the rear wheel follows at the wheelbase in
        distance, x_k - wb, so its delay is wb / v (eq. 20) only where v is constant.
        Both move at v(t_k): dz_R/dt = v(t_k) dy/dx (NOTES item 3), in float64 before
        any cast to ``out``'s dtype, as the kernel does for a constant speed.
        """
        t = np.arange(out.shape[0], dtype=np.float64) * step
        x_front, v = profile.distance(t), profile.speed(t)
        for col, x in ((0, x_front), (2, x_front - wb)):
            y, s = self.evaluate(x)
            out[:, col] = y
            out[:, col + 1] = v * s
        return out

    # -------------------------------------------------------------- constructors

    @classmethod
    def iso8608(
        cls,
        classes: str | Sequence[str] = "C",
        segment_length: float | Sequence[float] = 100.0,
        seed: int | np.random.Generator | None = None,
        band: tuple[float, float] = DEFAULT_BAND,
        level: str = "mean",
        w: float = WAVINESS,
    ) -> Road:
        """Synthetic ISO 8608 road: one eq. (3) segment per class letter, in order.

        ``Road.iso8608("ABC", 100.0, seed=0)`` is the paper's section 4.3 road (300 m;
        segment lengths are not given in the paper, NOTES item 5).  ``segment_length``
        is one length for all segments or one per class [m].  ``level`` picks G_d(n0)
        from :data:`ISO8608_LIMITS` ("lower", "mean" or "upper").  ``seed`` is an int,
        a ``numpy.random.Generator`` (used and advanced in place) or None (fresh
        entropy); segments draw their phases from it in order.

        Heights are eq. (3) as it stands, so y(0) is a random, zero-mean value, not 0.
        Segments are synthesised independently and joined continuously: each is
        shifted vertically to start at the height where the previous one ended.  The
        slope is not matched; the junction node keeps the ending segment's slope, so
        the next segment's first node interval (about 2 cm) blends the two.
        """
        letters = check_classes(classes, "classes")
        lengths = list(check_segment_lengths(segment_length, len(letters)))
        band = check_band(band)
        check_min_length(lengths, band)
        w = positive("w (waviness)", w)
        if level not in LEVELS:
            raise ValueError(f"level must be one of {', '.join(map(repr, LEVELS))}, got {level!r}")
        g0s: list[float] = []
        for c in letters:
            g0 = ISO8608_LIMITS[c][LEVELS[level]]
            if g0 is None:
                raise ValueError(f"ISO 8608 class {c} has no {level} limit; choose another level")
            g0s.append(g0)
        rng, seed_int = _make_rng(seed)

        xs: list[NDArray[np.float64]] = []
        ys: list[NDArray[np.float64]] = []
        ss: list[NDArray[np.float64]] = []
        segments: list[tuple[str, float, float]] = []
        start, y_prev = 0.0, 0.0
        for k, (c, g0, seg_len) in enumerate(zip(letters, g0s, lengths)):
            x, y, s = segment_nodes(*synthesise_segment(g0, seg_len, band, w, rng))
            if k > 0:
                # Continue from the previous end height and drop the duplicated
                # junction node (x[0] + start is the previous segment's last node).
                y = y + (y_prev - y[0])
                x, y, s = x[1:] + start, y[1:], s[1:]
            xs.append(x)
            ys.append(y)
            ss.append(s)
            end = start + seg_len  # equals x[-1]: same float operation
            segments.append((c, start, end))
            start, y_prev = end, float(y[-1])

        return cls(
            np.concatenate(xs), np.concatenate(ys), np.concatenate(ss),
            road_class=letters[0] if len(set(letters)) == 1 else None,
            segments=segments, band=band, seed=seed_int, level=level, waviness=w,
        )  # fmt: skip

    # ---- road events and algebra (road/events.py)
    @classmethod
    def bump(cls, height: float, length: float, *, position: float, road_length: float) -> Road:
        """A 1-cos bump ``height/2 (1 - cos(2 pi (x - position)/length))`` [m] on a flat road."""
        from .events import bump

        return bump(height, length, position=position, road_length=road_length)

    @classmethod
    def pothole(cls, depth: float, length: float, *, position: float, road_length: float) -> Road:
        """A 1-cos pothole ``depth`` [m] deep (the road goes down)."""
        from .events import pothole

        return pothole(depth, length, position=position, road_length=road_length)

    @classmethod
    def step(cls, height: float, *, position: float, road_length: float, ramp: float = 0.2) -> Road:
        """A kerb ``height`` [m] high, reached over a half-cosine ramp of ``ramp`` [m]."""
        from .events import step

        return step(height, position=position, road_length=road_length, ramp=ramp)

    @classmethod
    def sine(cls, amplitude: float, wavelength: float, road_length: float) -> Road:
        """``amplitude sin(2 pi x / wavelength)`` [m]."""
        from .events import sine

        return sine(amplitude, wavelength, road_length)

    @classmethod
    def swept_sine(cls, amplitude: float, wavelength_start: float, wavelength_end: float, road_length: float) -> Road:
        """A sine with the spatial frequency swept linearly from 1/wavelength_start to 1/wavelength_end."""
        from .events import swept_sine

        return swept_sine(amplitude, wavelength_start, wavelength_end, road_length)

    @classmethod
    def concat(cls, roads: Sequence[Road]) -> Road:
        """Roads end to end, heights continuous."""
        from .events import concat

        return concat(roads)

    def __add__(self, other: Road) -> Road:
        """The overlay: heights add on the common length."""
        from .events import overlay

        if not isinstance(other, Road):
            return NotImplemented
        return overlay(self, other)

    @classmethod
    def from_samples(cls, x: ArrayLike, y: ArrayLike) -> Road:
        """Measured road from heights y [m] at distances x [m].

        x must be 1-D, finite and strictly increasing (by at least 1 nm), with at least
        2 points, spanning ``road.csv.LENGTH_RANGE``; it is shifted to start at 0. Heights lie in ``road.csv.HEIGHT_RANGE``.
        The curve is scipy's CubicSpline(x, y) (not-a-knot): node slopes come from the
        spline, so the Hermite curve equals that spline.
        """
        xa, ya = _check_profile(x=x, y=y)
        span = float(xa[-1]) - float(xa[0])  # Python floats: inf, not an overflow warning, for +-1e308
        if not LENGTH_RANGE.contains(span):
            raise ValueError(f"x spans {span:g} m: a measured road must be {LENGTH_RANGE.describe()} long")
        xa, _ = _check_profile(x=xa - xa[0], y=ya)  # the shift can merge near-equal points
        lo, hi = HEIGHT_RANGE.low, HEIGHT_RANGE.high
        assert lo is not None and hi is not None
        outside = (ya < lo) | (ya > hi)
        if outside.any():
            i = int(np.flatnonzero(outside)[0])
            raise ValueError(f"y[{i}] = {ya[i]!r} is outside the plausible range of road heights {HEIGHT_RANGE.describe()}")
        gaps = np.diff(xa)
        if gaps.min() < MIN_SPACING:
            i = int(np.argmin(gaps)) + 1
            raise ValueError(f"x[{i}] - x[{i - 1}] = {gaps[i - 1]!r} m: measured points must be at least {MIN_SPACING:g} m apart")
        slopes = CubicSpline(xa, ya)(xa, 1)
        if not np.isfinite(slopes).all():  # pragma: no cover - excluded by the checks above
            raise ValueError("the spline through these points has non-finite slopes")
        return cls(xa, ya, slopes)

    @classmethod
    def from_csv(cls, path: str | os.PathLike[str]) -> Road:
        """Measured road from a CSV file of ``distance [m],height [m]`` rows.

        One header row is allowed (detected as a non-numeric first row); blank lines
        are skipped.  Malformed content raises ValueError naming the line number.
        """
        x, y = read_profile(path)
        try:
            return cls.from_samples(x, y)
        except ValueError as exc:  # a problem of the profile as a whole: name the file
            raise ValueError(f"{path}: {exc}") from None

    def to_csv(self, path: str | os.PathLike[str], n_points: int | None = None) -> None:
        """Write ``distance [m],height [m]`` rows to path, atomically.

        With n_points None the nodes are written; otherwise n_points >= 2 equally
        spaced samples over [0, length].  Reading the file back with :meth:`from_csv`
        gives a spline through the same points.
        """
        if n_points is None:
            x, y = self.x_nodes, self.y_nodes
        else:
            ok = isinstance(n_points, (int, np.integer)) and not isinstance(n_points, bool)
            if not ok or n_points < 2:
                raise ValueError(f"n_points must be None or an int >= 2, got {n_points!r}")
            x = np.linspace(0.0, self.length, int(n_points))
            y = self.height(x)
        write_profile(path, x.tolist(), y.tolist())


# ----------------------------------------------------------------- validation


def _check_profile(**arrays: ArrayLike) -> list[NDArray[np.float64]]:
    """Validate equal-length 1-D finite arrays, the first strictly increasing."""
    names = ", ".join(arrays)
    if any(np.iscomplexobj(a) for a in arrays.values()):
        raise ValueError(f"{names} must be real numbers, got complex values")
    try:
        arrs = [np.asarray(a, dtype=np.float64) for a in arrays.values()]
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{names} must be arrays of numbers: {exc}") from None
    if any(a.ndim != 1 or a.shape != arrs[0].shape for a in arrs):
        raise ValueError(f"{names} must be 1-D of equal length, got {[a.shape for a in arrs]}")
    if arrs[0].size < 2:
        raise ValueError(f"a road profile needs at least 2 points, got {arrs[0].size}")
    if not all(np.isfinite(a).all() for a in arrs):
        raise ValueError(f"{names} must be finite (no NaN or inf)")
    bad = np.flatnonzero(arrs[0][1:] <= arrs[0][:-1])  # not np.diff: it overflows for +-1e308
    if bad.size:
        i, first = int(bad[0]) + 1, next(iter(arrays))
        raise ValueError(f"{first} must be strictly increasing: {first}[{i}] <= {first}[{i - 1}]")
    return arrs


def _check_run(speed: Any, dt: Any, wheelbase: Any) -> tuple[float | SpeedProfile, float, float]:
    """(speed or profile, dt, wheelbase) validated: the plausible ranges of params.py, wheelbase >= 0."""
    return as_speed(speed), real("dt", dt, DT_RANGE), positive("wheelbase", wheelbase, "m", allow_zero=True)


def _make_rng(seed: Any) -> tuple[np.random.Generator, int | None]:
    if isinstance(seed, np.random.Generator):
        return seed, None
    if seed is None:
        return np.random.default_rng(), None
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        return np.random.default_rng(int(seed)), int(seed)
    raise ValueError(f"seed must be an int >= 0, a numpy.random.Generator or None, got {seed!r}")
