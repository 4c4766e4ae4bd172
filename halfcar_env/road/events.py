"""Deterministic road events and road algebra: bumps, potholes, kerbs, sines; overlay, concat.

Every event is a :class:`~halfcar_env.road.profile.Road` (a cubic Hermite curve) whose
nodes carry the formula's exact height and slope, placed densely enough that the
Hermite interpolant is within ~1e-7 of the formula (64+ intervals per wavelength or
event length). Outside its event the road is flat at height 0.

* bump: ``h/2 (1 - cos(2 pi (x - p)/l))`` on ``[p, p + l]`` (a 1-cos bump, peak h);
* pothole: the same with ``-depth``;
* step (a kerb): ``h/2 (1 - cos(pi (x - p)/r))`` on ``[p, p + r]``, then h: a half-cosine
  ramp of length ``r`` (default 0.2 m) keeps the slope finite (peak ``pi h / (2 r)``);
* sine: ``A sin(2 pi x / lambda)``; swept sine: ``A sin(phi(x))`` with the spatial
  frequency rising linearly from ``1/lambda_0`` to ``1/lambda_1`` over the road.

``a + b`` overlays two roads (heights add on the common length ``min(L_a, L_b)``; on the
union of both node sets the sum of two piecewise cubics is again one, so the overlay
is exact), ``concat([a, b, ...])`` joins roads end to end, each shifted to start at the
height where the previous one ended. Each event records a ``band`` [cycle/m] whose
upper edge (2 / length; 2 / ramp for a kerb) the time-step check holds against Nyquist.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..util.validate import Range, real

if TYPE_CHECKING:  # pragma: no cover
    from .profile import Road

__all__ = ["EVENT_KINDS", "bump", "concat", "overlay", "pothole", "sine", "step", "swept_sine"]

#: Intervals per event length or per wavelength (Hermite error ~ (2 pi / N)^4 / 384 < 1e-7).
NODES_PER_EVENT = 128
#: Plausible event heights [m] and lengths [m].
HEIGHT = Range(0.0, 1.0, "m")
LENGTH = Range(0.0, 1e5, "m")
DEFAULT_RAMP = 0.2  # [m] a kerb's ramp


def _road(x: NDArray[np.float64], y: NDArray[np.float64], s: NDArray[np.float64],
          band: tuple[float, float]) -> Road:  # fmt: skip
    from .profile import Road

    return Road(x, y, s, band=band)


def _event(shape: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
           start: float, length: float, road_length: float, after: float = 0.0) -> Road:  # fmt: skip
    """A flat road with ``shape(u)`` (u in [0, 1] across the event) on [start, start + length]."""
    if not (0.0 <= start and start + length <= road_length):
        raise ValueError(f"the event [{start:g}, {start + length:g}] m must lie inside the road [0, {road_length:g}] m")
    u = np.linspace(0.0, 1.0, NODES_PER_EVENT + 1)
    y, dydu = shape(u)
    x = start + length * u
    xs = [x]
    ys = [y]
    ss = [dydu / length]
    if start > 0.0:
        xs.insert(0, np.array([0.0]))
        ys.insert(0, np.array([0.0]))
        ss.insert(0, np.array([0.0]))
    if start + length < road_length:
        xs.append(np.array([road_length]))
        ys.append(np.array([after]))
        ss.append(np.array([0.0]))
    return _road(np.concatenate(xs), np.concatenate(ys), np.concatenate(ss), (1.0 / road_length, 2.0 / length))


def bump(height: float, length: float, *, position: float, road_length: float) -> Road:
    """A 1-cos bump ``height/2 (1 - cos(2 pi (x - position)/length))`` [m] on a flat road."""
    h = real("height", height, Range(-1.0, 1.0, "m", low_inclusive=True))
    ell = real("length", length, LENGTH)
    p = real("position", position, Range(0.0, 1e5, "m", low_inclusive=True))
    L = real("road_length", road_length, LENGTH)

    def shape(u: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return 0.5 * h * (1.0 - np.cos(2.0 * np.pi * u)), 0.5 * h * 2.0 * np.pi * np.sin(2.0 * np.pi * u)

    return _event(shape, p, ell, L)


def pothole(depth: float, length: float, *, position: float, road_length: float) -> Road:
    """A 1-cos pothole of ``depth`` [m] (> 0; the road goes down by it)."""
    return bump(-real("depth", depth, HEIGHT), length, position=position, road_length=road_length)


def step(height: float, *, position: float, road_length: float, ramp: float = DEFAULT_RAMP) -> Road:
    """A kerb: the road rises by ``height`` [m] over a half-cosine ramp of ``ramp`` [m] from ``position``."""
    h = real("height", height, Range(-1.0, 1.0, "m", low_inclusive=True))
    r = real("ramp", ramp, Range(0.0, 10.0, "m"))
    p = real("position", position, Range(0.0, 1e5, "m", low_inclusive=True))
    L = real("road_length", road_length, LENGTH)

    def shape(u: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return 0.5 * h * (1.0 - np.cos(np.pi * u)), 0.5 * h * np.pi * np.sin(np.pi * u)

    return _event(shape, p, r, L, after=h)


def _periodic(phase: Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]],
              amplitude: float, shortest: float, road_length: float, band: tuple[float, float]) -> Road:  # fmt: skip
    n = max(2, math.ceil(road_length / shortest * NODES_PER_EVENT)) + 1
    x = np.linspace(0.0, road_length, n)
    phi, dphi = phase(x)
    return _road(x, amplitude * np.sin(phi), amplitude * np.cos(phi) * dphi, band)


def sine(amplitude: float, wavelength: float, road_length: float) -> Road:
    """``amplitude sin(2 pi x / wavelength)`` [m] over ``road_length`` [m]."""
    a = real("amplitude", amplitude, HEIGHT)
    lam = real("wavelength", wavelength, LENGTH)
    L = real("road_length", road_length, LENGTH)
    k = 2.0 * np.pi / lam
    return _periodic(lambda x: (k * x, np.full_like(x, k)), a, lam, L, (1.0 / lam, 1.0 / lam))


def swept_sine(amplitude: float, wavelength_start: float, wavelength_end: float, road_length: float) -> Road:
    """A sine whose spatial frequency rises (or falls) linearly from 1/wavelength_start to
    1/wavelength_end over the road: ``phi(x) = 2 pi (n0 x + (n1 - n0) x^2 / (2 L))``."""
    a = real("amplitude", amplitude, HEIGHT)
    n0 = 1.0 / real("wavelength_start", wavelength_start, LENGTH)
    n1 = 1.0 / real("wavelength_end", wavelength_end, LENGTH)
    L = real("road_length", road_length, LENGTH)

    def phase(x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return 2.0 * np.pi * (n0 * x + (n1 - n0) * x * x / (2.0 * L)), 2.0 * np.pi * (n0 + (n1 - n0) * x / L)

    return _periodic(phase, a, 1.0 / max(n0, n1), L, (min(n0, n1), max(n0, n1)))


def _band(roads: Sequence[Road]) -> tuple[float, float] | None:
    bands = [r.band for r in roads if r.band is not None]
    if not bands:
        return None
    return min(b[0] for b in bands), max(b[1] for b in bands)


def overlay(a: Road, b: Road) -> Road:
    """Heights of ``a`` and ``b`` added on their common length (exact: see the module docstring)."""
    from .profile import Road

    L = min(a.length, b.length)
    x = np.union1d(a.x_nodes[a.x_nodes <= L], b.x_nodes[b.x_nodes <= L])
    x = np.union1d(x, [L])
    ya, sa = a.evaluate(x)
    yb, sb = b.evaluate(x)
    return Road(x, ya + yb, sa + sb, segments=a.segments or b.segments, band=_band((a, b)),
                seed=a.seed if a.seed is not None else b.seed)  # fmt: skip


def concat(roads: Sequence[Road]) -> Road:
    """Roads end to end, each shifted to start at the height where the previous one ended.

    As ``Road.iso8608`` joins its segments: a road's first node is dropped (the previous
    road's end node stays, with its slope).
    """
    from .profile import Road

    roads = list(roads)
    if not roads or not all(isinstance(r, Road) for r in roads):
        raise ValueError("concat needs a non-empty sequence of halfcar_env.Road")
    xs, ys, ss = [roads[0].x_nodes], [roads[0].y_nodes], [roads[0].dydx_nodes]
    start, y_end = roads[0].length, float(roads[0].y_nodes[-1])
    for r in roads[1:]:
        xs.append(r.x_nodes[1:] + start)
        ys.append(r.y_nodes[1:] + (y_end - float(r.y_nodes[0])))
        ss.append(r.dydx_nodes[1:])
        start, y_end = start + r.length, float(ys[-1][-1])
    return Road(np.concatenate(xs), np.concatenate(ys), np.concatenate(ss), band=_band(roads))


#: Event constructors by the ``kind`` of an env's ``road_events`` entry.
EVENT_KINDS: dict[str, Callable[..., Road]] = {
    "bump": bump, "pothole": pothole, "step": step, "sine": sine, "swept_sine": swept_sine,
}  # fmt: skip
