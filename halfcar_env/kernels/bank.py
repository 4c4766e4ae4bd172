"""Road banks: episode roads cut from a few long, pre-synthesised ISO 8608 roads.

The env's default draws a fresh eq. (3) road per episode (kernels/roads.py, 0.2-0.35 ms
of CPU per road). With ``road_bank=K`` (an env option) each segment q of the
episode's layout (class c_q, length L_q) is instead a *window* of one long road of
its class, ``Road.iso8608(c_q, K L_q, seed=default_rng([road_bank_seed, class index,
round(L_q [mm])]))``, synthesised once per process and sampled once at the run's
(speed, dt, wheelbase): the bank. A reset draws one start offset per segment from
the env's generator and copies the windows into the lane's table (60-100 us a road,
memory-bound; no synthesis), shifted in height so the joined road is continuous, as
``Road.iso8608`` joins its segments.

Sampling. Let s = v dt (the distance between samples) and k_q the first sample whose
front-wheel position v k dt reaches segment q's start. Segment q's window maps
road distance x in [k_q s, k_{q+1} s) to bank distance x + (o_q - k_q) s, so the
front wheel at sample k reads the bank's front column at row k + o_q - k_q, and the
rear wheel (at v k dt - wb) the bank's rear column at the same row: the rear wheel
drives over exactly what the front wheel drove over. The rear wheel switches segment
at r_q, the first sample whose rear position reaches k_q s. Before the road starts
(rear position < 0) the rear input is flat at the road's height at x = 0, as a Road's
lead-in. Heights are shifted by delta_q = delta_{q-1} + y_{q-1}(end) - y_q(start).

Statistics (README "Road banks"): each window is a stretch of a stationary ISO 8608
realisation of the right class, so every episode's road has the class's PSD; but
windows of one bank road overlap, so episodes are not independent: a class's bank
holds about K independent segment lengths. Use fresh roads (the default) to evaluate.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import numpy as np
from numpy.typing import NDArray

from ..road import Road
from ..road.iso8608 import SEGMENT_RANGE, check_classes, check_segment_lengths
from ..road.speed import MAX_SAMPLES
from ..util.memory import check_memory
from ..util.numba_cache import cached_njit
from ..util.validate import shown
from .roads import _groups, _target, run_groups

__all__ = ["BANK_RANGE", "BankPlan", "RoadBank", "bank_count", "bank_plan", "check_bank", "road_bank"]

#: Valid ``road_bank`` values besides 0 (off): segment lengths per class bank road.
BANK_RANGE: Final[tuple[int, int]] = (2, 100_000)


@dataclass(frozen=True, eq=False)
class RoadBank:
    """The bank roads of one layout at one (speed, dt, wheelbase), and where windows go.

    ``table`` stacks the sampled bank road of every segment (rows ``table_start[q]``
    on, ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]``; segments with the same class and length
    share one); ``starts`` (Q + 1,) are the k_q of the module docstring (k_Q = n) and
    ``rear_starts`` the r_q (r_Q = n); segment q's offset lies in [0, ``max_offset[q]``].
    """

    n: int
    speed: float  # [m/s]
    dt: float  # [s]
    table: NDArray[np.floating[Any]]
    table_start: NDArray[np.int64]
    starts: NDArray[np.int64]
    rear_starts: NDArray[np.int64]
    max_offset: NDArray[np.int64]
    key: tuple[Any, ...]  # road_bank's arguments: pickles rebuild (or find) the bank, not copy it

    def __reduce__(self) -> tuple[Any, ...]:
        return (road_bank, self.key)

    @property
    def nbytes(self) -> int:
        """Bytes held by the bank tables."""
        return int(self.table.nbytes)

    def draw_offsets(self, rng: np.random.Generator) -> NDArray[np.int64]:
        """One episode's window offsets [samples], one per segment, uniform on [0, max_offset]
        from one ``rng.random(Q)`` draw (floor(u (max + 1)): 3 us a lane, where
        ``rng.integers`` with an array bound takes 11 us)."""
        return np.minimum((rng.random(self.max_offset.size) * (self.max_offset + 1)).astype(np.int64),
                          self.max_offset)  # fmt: skip

    def fill(self, out: NDArray[np.floating[Any]], lanes: Sequence[int] | NDArray[np.integer] | None,
             offsets: NDArray[np.int64], threads: int = 1) -> None:  # fmt: skip
        """Write the episodes of ``offsets`` (roads, Q) into ``out``, as ``sample_iso_roads``
        writes roads: a lane-interleaved (blocks, n_cap, 4, 16) table with ``lanes``, or
        an (m, n_cap, 4) one (road r at ``out[lanes[r]]``, default r); ``threads`` > 1
        fills blocks concurrently (the kernel releases the GIL)."""
        offsets = np.ascontiguousarray(offsets, dtype=np.int64).reshape(-1, self.max_offset.size)
        if ((offsets < 0) | (offsets > self.max_offset)).any():
            raise ValueError(f"bank offsets must lie in [0, {self.max_offset.tolist()}] per segment")
        if out.dtype != self.table.dtype:
            raise ValueError(f"out must have the bank's dtype {self.table.dtype}, got {out.dtype}")
        out4, blk, slot = _target(out, lanes, offsets.shape[0], self.n)
        groups = _groups(blk, slot, out4.shape[3])

        def run(part: list[NDArray[np.int64]]) -> None:
            for rows in part:
                _fill_group(self.table, self.table_start, self.starts, self.rear_starts, offsets[rows],
                            out4, blk[rows], slot[rows])  # fmt: skip

        run_groups(run, groups, threads)

    def episode_road(self, offsets: NDArray[np.int64]) -> Road:
        """The episode's road as a Road (for rendering): the spline through its front-wheel
        heights, sample by sample."""
        z = np.empty((1, self.n, 4), dtype=self.table.dtype)
        self.fill(z, None, offsets)
        x = self.speed * (np.arange(self.n) * self.dt)  # as Road.sample_table
        return Road.from_samples(x, z[0, :, 0].astype(np.float64))


@cached_njit(nogil=True)
def _windows(table, base, delta, starts, rear_starts, ob):  # pragma: no cover - compiled
    """The windows of roads i into ob[k, :, i] (one block, or one lane's width-1 view):
    bank row base[i, q] + k is sample k of segment q, shifted in height by delta[i, q]."""
    m, nq = base.shape
    for q in range(nq):  # the front wheel, columns 0 and 1
        for k in range(starts[q], starts[q + 1]):
            for i in range(m):
                r = base[i, q] + k
                ob[k, 0, i] = table[r, 0] + delta[i, q]
                ob[k, 1, i] = table[r, 1]
    for k in range(rear_starts[0]):  # the rear wheel's lead-in: flat at the road's start height
        for i in range(m):
            ob[k, 2, i] = table[base[i, 0], 0]
            ob[k, 3, i] = 0.0
    for q in range(nq):  # the rear wheel, columns 2 and 3: the same rows as the front's
        for k in range(rear_starts[q], rear_starts[q + 1]):
            for i in range(m):
                r = base[i, q] + k
                ob[k, 2, i] = table[r, 2] + delta[i, q]
                ob[k, 3, i] = table[r, 3]


@cached_njit(nogil=True)
def _fill_group(table, table_start, starts, rear_starts, offsets, out, blk, slot):  # pragma: no cover - compiled
    """Windows of the bank into out[blk[i], k, :, slot[i]] for the roads i of one group;
    a whole block at once (a sample's 16 values of a column are one cache line)."""
    m, nq = offsets.shape
    delta = np.zeros((m, nq), dtype=table.dtype)  # added in the table's precision: vectorises
    base = np.empty((m, nq), dtype=np.int64)  # bank row of sample k is base + k
    for i in range(m):
        d = 0.0  # continuous heights: y_{q-1}(k_q s) + delta_{q-1} = y_q(k_q s) + delta_q
        for q in range(nq):
            base[i, q] = table_start[q] + offsets[i, q] - starts[q]
            if q > 0:
                d += np.float64(table[base[i, q - 1] + starts[q], 0]) - np.float64(table[base[i, q] + starts[q], 0])
            delta[i, q] = d
    whole = out.shape[3] == m
    for i in range(m):
        whole = whole and blk[i] == blk[0] and slot[i] == i
    if whole:
        _windows(table, base, delta, starts, rear_starts, out[blk[0]])
    else:
        for i in range(m):
            _windows(table, base[i : i + 1], delta[i : i + 1], starts, rear_starts,
                     out[blk[i], :, :, slot[i] : slot[i] + 1])  # fmt: skip


def _bank_road(letter: str, length: float, seed: int) -> Road:
    """The bank road of one class and segment length (its own generator per class and length)."""
    rng = np.random.default_rng([seed, "ABCDEFGH".index(letter), round(length * 1000.0)])
    return Road.iso8608(letter, length, seed=rng)


@dataclass(frozen=True, eq=False)
class BankPlan:
    """Where the windows of a bank go, computed (and checked) before any synthesis."""

    n: int  # samples of an episode
    starts: NDArray[np.int64]  # k_q, (Q + 1,), k_Q = n
    rear_starts: NDArray[np.int64]  # r_q, (Q + 1,), r_Q = n
    keys: tuple[tuple[str, float], ...]  # the distinct (class, segment length): one bank road each
    rows: tuple[int, ...]  # samples of each bank road
    table_start: NDArray[np.int64]  # first row of segment q's bank road in the stacked table
    max_offset: NDArray[np.int64]  # segment q's offsets lie in [0, max_offset[q]]


def bank_plan(classes: str, lengths: tuple[float, ...], count: int, speed: float, dt: float, wheelbase: float,
              itemsize: int = 4) -> BankPlan:  # fmt: skip
    """The :class:`BankPlan` of validated settings; ValueError (before anything is synthesised)
    for a bank road longer than one ISO 8608 segment, or with too many samples, beyond the
    memory budget, or too short for its windows."""
    bounds = np.concatenate(([0.0], np.cumsum(lengths)))  # as Road.iso8608 places the segments
    n = math.floor(bounds[-1] / speed / dt + 1e-9) + 1  # as Road.n_samples
    x_front = speed * (np.arange(n, dtype=np.float64) * dt)  # as Road.sample_table
    starts = np.append(np.searchsorted(x_front, bounds[:-1], side="left"), n).astype(np.int64)
    rear_starts = np.searchsorted(x_front - wheelbase, x_front[np.minimum(starts[:-1], n - 1)], side="left")
    rear_starts[starts[:-1] >= n] = n
    rear_starts = np.append(rear_starts, n).astype(np.int64)
    # rows a window reads past its offset: the front's up to the next segment's start
    # (the join height), the rear's up to its own switch
    span = np.maximum(starts[1:], rear_starts[1:] - 1) - starts[:-1]
    keys = tuple(dict.fromkeys(zip(classes, lengths)))
    longest = count * max(lengths)
    if not SEGMENT_RANGE.contains(longest):
        assert SEGMENT_RANGE.high is not None
        raise ValueError(f"road_bank={count} asks for bank roads of {longest:g} m; one ISO 8608 segment must be "
                         f"{SEGMENT_RANGE.describe()}: use road_bank <= {int(SEGMENT_RANGE.high // max(lengths))}")  # fmt: skip
    rows = tuple(math.floor(count * seg / speed / dt + 1e-9) + 1 for _, seg in keys)
    if max(rows) > MAX_SAMPLES:
        raise ValueError(f"road_bank={count} at speed {speed:g} m/s and dt {dt:g} s samples its bank roads "
                         f"{max(rows)} times, more than the limit {MAX_SAMPLES}; use a smaller road_bank")  # fmt: skip
    where = {key: (int(r0), nr) for key, r0, nr in zip(keys, np.cumsum((0,) + rows[:-1]), rows)}
    table_start = np.array([where[key][0] for key in zip(classes, lengths)], dtype=np.int64)
    max_offset = np.array([where[key][1] for key in zip(classes, lengths)], dtype=np.int64) - 1 - span
    if (max_offset < 0).any():
        need = max(_count_for(int(sp), seg, speed, dt) for sp, seg in zip(span, lengths))
        raise ValueError(f"road_bank={count} is too short for segments of {list(lengths)} m: a window reads "
                         f"up to {int(span.max()) + 1} samples; use road_bank >= {need}")  # fmt: skip
    # the bank tables, and while one bank road is made: its Road (nodes ~3x the samples) and
    # its sampling (~80 B a sample)
    check_memory(4.0 * itemsize * sum(rows) + 200.0 * max(rows),
                 f"a road bank of {count} x {', '.join(f'{seg:g} m' for seg in dict.fromkeys(lengths))}",
                 "use a smaller road_bank")  # fmt: skip
    for a in (starts, rear_starts, table_start, max_offset):
        a.flags.writeable = False
    return BankPlan(n, starts, rear_starts, keys, rows, table_start, max_offset)


def _count_for(span: int, length: float, speed: float, dt: float) -> int:
    """The least count whose bank road of count x length has a row past ``span`` (rows - 1 >= span)."""
    count = max(BANK_RANGE[0], math.ceil(span * speed * dt / length))
    while math.floor(count * length / speed / dt + 1e-9) < span:
        count += 1
    return count


@functools.lru_cache(maxsize=8)
def _bank(classes: str, lengths: tuple[float, ...], count: int, seed: int, speed: float, dt: float,
          wheelbase: float, dtype: type) -> RoadBank:  # fmt: skip
    plan = bank_plan(classes, lengths, count, speed, dt, wheelbase, np.dtype(dtype).itemsize)
    table: NDArray[np.floating[Any]] = np.empty((sum(plan.rows), 4), dtype=dtype)
    r0 = 0
    for (letter, seg), nr in zip(plan.keys, plan.rows):
        _bank_road(letter, count * seg, seed).sample_table(speed, dt, wheelbase, out=table[r0 : r0 + nr])
        r0 += nr
    table.flags.writeable = False
    key = (classes, lengths, count, seed, speed, dt, wheelbase, dtype)
    return RoadBank(plan.n, speed, dt, table, plan.table_start, plan.starts, plan.rear_starts, plan.max_offset, key)


def bank_count(value: Any) -> int:
    """A valid ``road_bank``: 0 (off) or an int in :data:`BANK_RANGE`."""
    lo, hi = BANK_RANGE
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not (value == 0 or lo <= value <= hi):
        raise ValueError(f"road_bank must be 0 (off) or an int in [{lo}, {hi}], got {shown(value)}")
    return int(value)


def _settings(classes: str, segment_length: float | Sequence[float], count: int) -> tuple[str, tuple[float, ...], int]:
    """Validated (classes, one length per segment, count)."""
    classes = check_classes(classes, "classes")
    lengths = check_segment_lengths(segment_length, len(classes))
    if bank_count(count) == 0:
        raise ValueError(f"road_bank=0 is off: a bank needs a count in [{BANK_RANGE[0]}, {BANK_RANGE[1]}]")
    return classes, lengths, int(count)


def check_bank(classes: str, segment_length: float | Sequence[float], count: int, speed: float, dt: float,
               wheelbase: float, dtype: type = np.float32) -> None:  # fmt: skip
    """Raise the ValueError :func:`road_bank` would raise for these settings, without synthesising."""
    c, lengths, k = _settings(classes, segment_length, count)
    bank_plan(c, lengths, k, float(speed), float(dt), float(wheelbase), np.dtype(dtype).itemsize)


def road_bank(classes: str, segment_length: float | Sequence[float], count: int, seed: int, speed: float,
              dt: float, wheelbase: float, dtype: type = np.float32) -> RoadBank:  # fmt: skip
    """The (cached: 8 per process) :class:`RoadBank` of ``count`` segment lengths per segment's class.

    ``classes`` and ``segment_length`` are validated ISO 8608 settings (the env's);
    ``count`` in :data:`BANK_RANGE`; ``seed`` the bank's seed (``road_bank_seed``).
    Building one synthesises ``count`` x each segment of road (4.5 s for 1000 x the
    paper road's three 100 m segments).
    """
    c, lengths, k = _settings(classes, segment_length, count)
    return _bank(c, lengths, k, int(seed), float(speed), float(dt), float(wheelbase), dtype)
