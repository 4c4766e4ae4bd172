"""The road before x = 0, and the wheel inputs of a run with a run-in (issue 14).

A run-in of ``run_in`` metres drives the car over a lead-in *before* x = 0, from
rest in static equilibrium, so that the start-up transient has decayed when the
objectives begin to accumulate. The samples from x = 0 on are exactly those of the
same run without run-in (t_k = k dt, k >= 0), so f1-f3 stay comparable; only the
state at t = 0 and the rear wheel's input while it is still behind x = 0 change.

The lead-in (:func:`lead_in`):

* an ISO 8608 road of :meth:`Road.iso8608` with an int seed: the first segment's own
  harmonic sum, eq. (3), evaluated at x < 0. Its phases are the first draw of the
  road's seed, so the continuation is deterministic, and it is the same stationary
  process as the road: height and slope are continuous at x = 0 (the same node);
* any other road (measured or CSV roads, event roads, overlays, ISO roads drawn from
  a Generator or fresh entropy): the point reflection y(x) = 2 y(0) - y(-x) of the
  road's first metres. It is C1 at x = 0 (height and slope continue) and, for a
  measured road, statistically alike (a reflected stationary profile has the same
  PSD). An event within the first run_in + wheelbase metres therefore appears,
  mirrored, in the lead-in; beyond the road's length the lead-in holds its last height.

Time: the run-in takes N = ceil(run_in / (v0 dt)) steps before t = 0, so the distance
driven is N v0 dt >= run_in (rounded up to whole steps). v0 is the speed, or for a
:class:`SpeedProfile` its initial speed: the run-in is driven at the profile's
initial speed before t = 0, and the profile starts at t = 0 as without run-in. The
front wheel is at x = v0 t < 0 for t < 0, the rear wheel a wheelbase behind it; with
run_in >= 0 the rear wheel drives the lead-in (never the flat lead-in of Road).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from ..params import DT_RANGE
from ..util.validate import Range, positive, real
from .eq3 import _carrier, grid_values, segment_sums, synthesise_segment
from .iso8608 import ISO8608_LIMITS
from .profile import LEVELS, Road, RoadInputs
from .speed import MAX_SAMPLES, SpeedLike, SpeedProfile, as_speed

__all__ = ["RUN_IN_RANGE", "RunIn", "check_run_in", "lead_in", "run_in_steps", "sample_with_run_in"]

#: Plausible run-in distance [m] (0: the paper's start at rest at x = 0).
RUN_IN_RANGE: Final[Range] = Range(0.0, 1e5, "m", low_inclusive=True)
_MIN_GAP: Final[float] = 1e-9  # [m] lead-in nodes closer than this are merged


def check_run_in(value: Any, name: str = "run_in") -> float:
    """A run-in distance [m] in :data:`RUN_IN_RANGE` (ValueError naming the range otherwise)."""
    return real(name, value, RUN_IN_RANGE)


def run_in_steps(run_in: float, speed: float, dt: float) -> int:
    """N = ceil(run_in / (v0 dt)): whole steps before t = 0 covering at least ``run_in`` [m]."""
    if run_in <= 0.0:
        return 0
    steps = run_in / (speed * dt) - 1e-9  # the tolerance of Road.n_samples: 100 m at 25 m/s is 4000 steps
    if not steps < MAX_SAMPLES:
        raise ValueError(f"a run-in of {run_in:g} m at {speed:g} m/s with dt {dt:g} s needs more than "
                         f"{MAX_SAMPLES} steps; shorten run_in or increase dt")  # fmt: skip
    return max(1, math.ceil(steps))


# --------------------------------------------------------------------- lead-in


def spectral_first_segment(road: Road) -> tuple[float, float, tuple[float, float], float, int] | None:
    """(G_d(n0) [m^3], length [m], band, waviness, seed) of an ISO road's first segment, else None."""
    if not road.segments or road.seed is None or road.band is None or road.level is None or road.waviness is None:
        return None
    letter, start, end = road.segments[0]
    limits = ISO8608_LIMITS.get(letter)
    g0 = None if limits is None or road.level not in LEVELS else limits[LEVELS[road.level]]
    if g0 is None or start != 0.0:
        return None
    return float(g0), float(end - start), road.band, float(road.waviness), int(road.seed)


@lru_cache(maxsize=16)
def _iso_nodes(
    gd_n0: float, length: float, band: tuple[float, float], w: float, seed: int, distance: float
) -> tuple[NDArray[np.float64], ...]:
    """Nodes (x, y, dy/dx), x from -J h to 0, of eq. (3) for the first segment, J h >= distance.

    The segment's transform is periodic in the grid index (eq3.segment_sums), so
    x_j = -j h is index N - j (mod N), times the carrier exp(-2 pi i n_s j h).
    """
    seg, psi = synthesise_segment(gd_n0, length, band, w, np.random.default_rng(seed))
    sums, _ = segment_sums(seg, psi[None, :])
    h = seg.h
    J = math.ceil(distance / h) + 1
    j = np.arange(J, -1, -1)  # x ascending: -J h ... 0
    carrier = np.conj(_carrier(2.0 * np.pi * (band[0] + 0.5 * seg.dn) * h, J + 1))[j]  # exp(2 pi i n_s x_j)
    values = grid_values(seg, sums[:, :, 0], -j, carrier)
    nodes = tuple(np.ascontiguousarray(v, dtype=np.float64) for v in (-j * h, values[0], values[1]))
    for arr in nodes:
        arr.flags.writeable = False
    return nodes


def _mirrored_nodes(road: Road, distance: float) -> tuple[NDArray[np.float64], ...]:
    """Nodes (x, y, dy/dx), x from -distance to 0, of y(x) = 2 y(0) - y(-x)."""
    s = road.x_nodes[road.x_nodes < distance - _MIN_GAP]
    s = np.asarray(np.r_[s, distance], dtype=np.float64)  # the far end: on the road (its Hermite value) or past it (its end height)
    y, slope = road.evaluate(s)
    y0 = float(road.y_nodes[0])
    return -s[::-1], np.asarray(2.0 * y0 - y, dtype=np.float64)[::-1], np.asarray(slope, dtype=np.float64)[::-1]


def lead_in(road: Road, distance: float) -> tuple[Road, bool]:
    """The road before x = 0 as a Road over x' = x + D, D >= ``distance`` [m], and whether it is eq. (3).

    The returned road ends (x' = D) where ``road`` begins (x = 0): its last node is
    the road's first, so height and slope are continuous there (module docstring).
    """
    distance = positive("lead-in distance", distance, "m")
    spec = spectral_first_segment(road)
    nodes = None
    if spec is not None:
        x, y, s = _iso_nodes(*spec, distance)
        if y[-1] == road.y_nodes[0] and s[-1] == road.dydx_nodes[0]:  # guard: really this road's segment
            nodes = (x, y, s)
    spectral = nodes is not None
    x, y, s = nodes if nodes is not None else _mirrored_nodes(road, distance)
    return Road(x - x[0], y, s), spectral


# ----------------------------------------------------------------- sampling


@dataclass(frozen=True, eq=False)
class RunIn:
    """Wheel inputs of a run with a run-in: the steps before t = 0 and the objectives' samples.

    ``table`` holds [z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt] at t_k = k dt for k = -steps .. 0
    (its last row is ``inputs``' first); ``inputs`` the samples k >= 0, the rear wheel
    on the lead-in while it is behind x = 0.
    """

    steps: int  # N steps of dt before t = 0
    distance: float  # [m] driven before x = 0: N v0 dt >= run_in
    spectral: bool  # the lead-in is eq. (3)'s continuation (else the mirrored road)
    table: NDArray[np.float64]  # (steps + 1, 4)
    inputs: RoadInputs


def _lead_values(lead: Road, x: NDArray[np.float64], v: NDArray[np.float64] | float) -> NDArray[np.float64]:
    """[height, v slope] of the lead-in at road distances x < 0 [m], (len(x), 2)."""
    y, s = lead.evaluate(x + lead.length)
    return np.stack([y, v * s], axis=1)


def sample_with_run_in(road: Road, speed: SpeedLike, dt: float, wheelbase: float, run_in: float) -> RunIn:
    """The wheel inputs of ``road`` driven at ``speed`` after a run-in of ``run_in`` [m] > 0.

    ``speed`` is a constant [m/s] or a :class:`SpeedProfile`, whose initial speed
    drives the run-in (module docstring).
    """
    v = as_speed(speed)
    step = real("dt", dt, DT_RANGE)
    wb = positive("wheelbase", wheelbase, "m", allow_zero=True)
    run_in = positive("run_in", check_run_in(run_in), "m")
    v0 = v.speeds[0] if isinstance(v, SpeedProfile) else v
    n_run = run_in_steps(run_in, v0, step)
    driven = n_run * v0 * step
    lead, spectral = lead_in(road, driven + wb + v0 * step)  # one step of margin behind the rear wheel
    base = road.sample(v, step, wb)  # the samples without run-in (cached), front wheel unchanged
    k = np.arange(-n_run, 1, dtype=np.float64)
    x_front = v0 * (k * step)
    table = np.hstack([_lead_values(lead, x_front, v0), _lead_values(lead, x_front - wb, v0)])
    x_rear = base.x_front - wb
    behind = np.flatnonzero(x_rear < 0.0)
    z_rear, zd_rear = np.array(base.z_rear), np.array(base.zd_rear)
    if behind.size:
        rear = _lead_values(lead, x_rear[behind], base.wheel_speed[behind])
        z_rear[behind], zd_rear[behind] = rear[:, 0], rear[:, 1]
    table[-1] = (base.z_front[0], base.zd_front[0], z_rear[0], zd_rear[0])  # t = 0: the road's own first sample
    inputs = RoadInputs(t=base.t, z_front=base.z_front, zd_front=base.zd_front, z_rear=z_rear, zd_rear=zd_rear,
                        speed=base.speed, dt=base.dt, wheelbase=base.wheelbase)  # fmt: skip
    table.flags.writeable = False
    return RunIn(steps=n_run, distance=driven, spectral=spectral, table=table, inputs=inputs)
