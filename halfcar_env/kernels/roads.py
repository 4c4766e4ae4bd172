"""Batched ISO 8608 roads: synthesise many seeds and sample them straight into lane tables.

``sample_iso_roads(seeds, ...)`` gives, for every integer seed, exactly the wheel inputs
of ``Road.iso8608(classes, segment_length, seed=seed).sample_table(speed, dt,
wheelbase, dtype=np.float32)`` (bit for bit: both synthesise through road/eq3.py, whose
transforms give a row the same bits whatever the batch, and the Hermite pieces are
road/hermite.py's hermite_factors and hermite_value), without building ``Road`` objects. The work splits into

* what does not depend on the seed, computed once and cached: per segment the
  harmonics, twiddles and carrier of eq. (3) (:class:`~halfcar_env.road.eq3.Eq3Segment`)
  and the joined node distances (:class:`RoadLayout`); per (layout, speed, dt,
  wheelbase) the node interval and Hermite factors of every sample of both wheels
  (:class:`SamplingPlan`);
* what does, per group of up to 16 roads (one lane block): the phases (numpy's
  ``default_rng(seed).uniform`` stream, compiled: util/pcg64.py), then per
  segment and per 8 roads eq3.segment_sums (coefficients, one ducc0 call of 8 rows a
  road) and one compiled pass that evaluates and joins the nodes of the 8
  roads into a node-major table (roads inner); then one compiled call that evaluates
  the cubic Hermite curve of all 16 roads at once (the factors depend only on the
  sample, so they are formed once and applied to 16 contiguous node columns), writing
  the table ``own[blk, k, j, d]`` of ``LaneBatch`` a whole cache line at a time.

tests/test_batched_roads.py tests the equality end to end.

Paper: Fossati & Miguel, section 2, eq. (3); road/eq3.py has the synthesis itself.
"""

from __future__ import annotations

import functools
import itertools
import math
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from dataclasses import dataclass

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..params import DT_RANGE, SPEED_RANGE
from ..road.eq3 import Eq3Buffers, Eq3Segment, eq3_segment, grid_value, segment_sums
from ..road.hermite import hermite_factors, hermite_value
from ..road.iso8608 import (
    DEFAULT_BAND,
    ISO8608_LIMITS,
    WAVINESS,
    check_band,
    check_classes,
    check_min_length,
    check_segment_lengths,
)
from ..road.profile import LEVELS, MAX_SAMPLES
from ..util.memory import check_memory
from ..util.numba_cache import cached_njit
from ..util.pcg64 import seed_words, uniform_streams
from ..util.validate import positive, real
from .layout import LANES

__all__ = ["RoadLayout", "SamplingPlan", "road_layout", "sample_iso_roads", "sampling_plan"]

_KEPT = 3  # transform buffers kept per thread
_SUB = 8  # roads per transform call: 64 transforms, 2.3 MB of buffers (measured: ~7% faster than 4, faster than 2 or 16)

# ---------------------------------------------------------------- seed-independent data


@dataclass(frozen=True, eq=False)
class RoadLayout:
    """Everything about a multi-segment ISO 8608 road that does not depend on its seed.

    Node g of the joined road (at ``x_nodes[g]``, as ``Road.iso8608`` joins the
    segments) belongs to the segment q with ``g_start[q] <= g < g_start[q + 1]``: its
    grid nodes from 0 (segment 0) or 1 (a later segment drops its first node, the
    previous end node stays), then its end node at x = L.
    """

    segments: tuple[Eq3Segment, ...]
    x_nodes: NDArray[np.float64]
    g_start: NDArray[np.int64]

    @property
    def length(self) -> float:
        """Road length [m] (the last node, as ``Road.length``)."""
        return float(self.x_nodes[-1])

    @property
    def n_harmonics(self) -> int:
        """Phases drawn per road (all segments)."""
        return sum(seg.m for seg in self.segments)


@functools.lru_cache(maxsize=16)
def _layout(letters: tuple[str, ...], lengths: tuple[float, ...], band: tuple[float, float],
            level: str, w: float) -> RoadLayout:  # fmt: skip
    segs, xs = [], []
    start = 0.0
    for q, (c, seg_len) in enumerate(zip(letters, lengths)):
        g0 = ISO8608_LIMITS[c][LEVELS[level]]
        if g0 is None:
            raise ValueError(f"ISO 8608 class {c} has no {level} limit; choose another level")
        seg = eq3_segment(g0, seg_len, band, w)
        x = seg.x_nodes
        # Road.iso8608: a later segment drops its first node (the previous end node
        # stays) and is shifted to start where the previous one ended
        xs.append(x if q == 0 else x[1:] + start)
        segs.append(seg)
        start = start + seg_len
    g_start = np.cumsum([0] + [x.size for x in xs])
    x_nodes = np.concatenate(xs)
    for a in (x_nodes, g_start):
        a.flags.writeable = False
    return RoadLayout(tuple(segs), x_nodes, g_start)


_LAYOUTS: dict[tuple[object, ...], RoadLayout] = {}  # validated raw arguments -> layout


def road_layout(classes: str | Sequence[str], segment_length: float | Sequence[float],
                band: tuple[float, float] = DEFAULT_BAND, level: str = "mean",
                w: float = WAVINESS) -> RoadLayout:  # fmt: skip
    """The (cached) :class:`RoadLayout` of ``Road.iso8608(classes, segment_length, ...)``.

    Arguments are validated as ``Road.iso8608`` validates them (once per distinct
    hashable arguments: a repeat is a dict lookup).
    """
    key = (classes, segment_length, band, level, w)
    try:
        return _LAYOUTS[key]
    except (KeyError, TypeError):  # new, or unhashable (a list of lengths)
        pass
    layout = _validated_layout(classes, segment_length, band, level, w)
    try:
        if len(_LAYOUTS) >= 64:
            _LAYOUTS.clear()
        _LAYOUTS[key] = layout
    except TypeError:
        pass
    return layout


def _validated_layout(classes: str | Sequence[str], segment_length: float | Sequence[float],
                      band: tuple[float, float], level: str, w: float) -> RoadLayout:  # fmt: skip
    letters = check_classes(classes, "classes")
    lengths = list(check_segment_lengths(segment_length, len(letters)))
    band = check_band(band)
    check_min_length(lengths, band)
    w = positive("w (waviness)", w)
    if level not in LEVELS:
        raise ValueError(f"level must be one of {', '.join(map(repr, LEVELS))}, got {level!r}")
    return _layout(tuple(letters), tuple(lengths), band, level, w)


@dataclass(frozen=True, eq=False)
class SamplingPlan:
    """Where each time sample of both wheels falls on the nodes of a layout.

    Row 0 is the front wheel at x = v k dt, row 1 the rear wheel a wheelbase behind
    (eq. (20)). ``node[w, k]`` is the Hermite interval (the last node <= x, clipped to
    [0, m - 2], as ``road.hermite.hermite_kernel`` finds it); ``th[w, k]`` its (t, h):
    the position in the interval, clipped to [0, 1], and the interval's length, from
    which the kernels form the factors by road.hermite.hermite_factors, as a Road does
    (:func:`_factors`); ``flat`` marks x < 0 or x > L (zero slope: flat lead-in and
    run-out). 0.6 MB on the paper road, shared by all roads of the layout.
    """

    n: int
    speed: float
    node: NDArray[np.int64]
    th: NDArray[np.float64]
    flat: NDArray[np.bool_]


@functools.lru_cache(maxsize=8)
def _plan(layout: RoadLayout, v: float, step: float, wb: float) -> SamplingPlan:
    xn = layout.x_nodes
    n = math.floor(layout.length / v / step + 1e-9) + 1  # as Road.n_samples
    if n > MAX_SAMPLES:
        raise ValueError(f"sampling {layout.length:g} m at speed {v:g} m/s with dt {step:g} s needs "
                         f"{n} steps, more than the limit {MAX_SAMPLES}; increase dt or speed")  # fmt: skip
    # node index, t, h, flag: ~25 bytes per sample and wheel (and ~60 while formed), shared by every road
    check_memory(2 * 80.0 * n, f"the sampling plan of a {layout.length:g} m road ({n} samples)")
    x_front = v * (np.arange(n, dtype=np.float64) * step)  # as Road.sample_table
    x = np.stack((x_front, x_front - wb))
    node = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, xn.size - 2)
    h = xn[node + 1] - xn[node]
    t = np.minimum(np.maximum((x - xn[node]) / h, 0.0), 1.0)
    flat = (x < 0.0) | (x > xn[-1])
    th = np.stack((t, h), axis=-1)
    for a in (node, th, flat):
        a.flags.writeable = False
    return SamplingPlan(n, v, np.ascontiguousarray(node), th, flat)


def sampling_plan(layout: RoadLayout, speed: float, dt: float, wheelbase: float) -> SamplingPlan:
    """The (cached) :class:`SamplingPlan` of ``layout`` at (speed, dt, wheelbase)."""
    v = real("speed", speed, SPEED_RANGE)
    step = real("dt", dt, DT_RANGE)
    wb = positive("wheelbase", wheelbase, "m", allow_zero=True)
    return _plan(layout, v, step, wb)


# ------------------------------------------------------------------ per-seed synthesis


def _phases(words: NDArray[np.uint64], counts: NDArray[np.int64], out: NDArray[np.float64]) -> NDArray[np.float64]:
    """out (roads, M_1 + M_2 + ...): ``default_rng(seed).uniform(0, 2 pi, M_q)`` for the
    segments q in order (one draw of the summed M gives the same doubles), for the seeds
    of util.pcg64.seed_words: compiled, releasing the GIL."""
    return uniform_streams(words, counts, 0.0, 2.0 * np.pi, out)


# --------------------------------------------------------------------- compiled kernels


@nb.njit(inline="always")
def _join_nodes(sums, ends, carrier, n_grid, q, g0, nodes, c0, width):  # pragma: no cover - compiled
    """:func:`_join_segment` for ``width`` roads: a literal width (the usual 8) lets LLVM
    vectorise each node's loop without a remainder (measured: 1.8x faster)."""
    first = 0 if q == 0 else 1
    delta = np.zeros(width)
    if q > 0:
        for r in range(width):
            delta[r] = nodes[0, g0 - 1, c0 + r] - grid_value(carrier[0], sums[0, 0, r])
    ys = nodes[0, :, c0 : c0 + width]
    ss = nodes[1, :, c0 : c0 + width]
    for j in range(first, n_grid):
        cj = carrier[j]
        g = g0 + j - first
        if q > 0:
            for r in range(width):
                ys[g, r] = grid_value(cj, sums[j, 0, r]) + delta[r]
        else:  # segment 0 is not shifted
            for r in range(width):
                ys[g, r] = grid_value(cj, sums[j, 0, r])
        for r in range(width):
            ss[g, r] = grid_value(cj, sums[j, 1, r])
    g = g0 + n_grid - first  # the end node at x = L
    for r in range(width):
        ys[g, r] = ends[r, 0] + delta[r] if q > 0 else ends[r, 0]
        ss[g, r] = ends[r, 1]


@cached_njit(nogil=True, noalias=True)
def _join_segment(sums, ends, carrier, n_grid, q, g0, nodes, c0):  # pragma: no cover - compiled
    """Heights and slopes of segment q's nodes of roads c0, c0 + 1, ... (sums[:, :, r],
    ends[r]) into nodes[0 / 1, g, c0 + r], from node g0 on, joined as Road.iso8608
    joins them: a later segment drops its grid node 0 and is shifted by
    y_prev - y_q(0), y_prev the previous segment's (shifted) end height at g0 - 1.
    Nodes outer, roads inner: the loads and stores are contiguous."""
    if sums.shape[2] == _SUB:
        _join_nodes(sums, ends, carrier, n_grid, q, g0, nodes, c0, _SUB)
    elif sums.shape[2] == 1:  # one road (a single env's reset): 3x faster than at a run-time width
        _join_nodes(sums, ends, carrier, n_grid, q, g0, nodes, c0, 1)
    else:
        _join_nodes(sums, ends, carrier, n_grid, q, g0, nodes, c0, sums.shape[2])


@nb.njit(inline="always")
def _factors(th, k):  # pragma: no cover - compiled
    """road.hermite.hermite_factors of sample k (its (t, h) in th). Formed per sample, so a
    block's 16 roads share them; loading 8 precomputed factors cost more memory traffic
    than forming them."""
    return hermite_factors(th[k, 0], th[k, 1])


@cached_njit(noalias=True)
def _tile_block(ys, ss, node, th, flat, scale, out, c, b, k0, k1):  # pragma: no cover - compiled
    """Samples k0 .. k1-1 of one wheel (columns c, c + 1) of a whole block (road i in slot i).

    The factors of a sample are applied to the 16 roads' contiguous node columns and
    stored as one cache line per column: the inner loop vectorises.
    """
    for k in range(k0, k1):
        j = node[k]
        flat_k = flat[k]
        c8 = _factors(th, k)  # scalars, formed once before the 16-lane loop
        for i in range(LANES):
            y, s = hermite_value(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            out[b, k, c, i] = y
            out[b, k, c + 1, i] = scale * (0.0 if flat_k else s)


@cached_njit(noalias=True)
def _tile_lanes(ys, ss, node, th, flat, scale, out, c, blk, lane, k0, k1, tmp):  # pragma: no cover
    """As _tile_block for any roads and lanes: each sample's values are formed in tmp
    (vectorised across roads), then stored lane by lane."""
    n_roads = blk.size
    for k in range(k0, k1):
        j = node[k]
        flat_k = flat[k]
        c8 = _factors(th, k)
        for i in range(n_roads):
            y, s = hermite_value(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            tmp[0, i] = y
            tmp[1, i] = scale * (0.0 if flat_k else s)
        for i in range(n_roads):
            out[blk[i], k, c, lane[i]] = tmp[0, i]
            out[blk[i], k, c + 1, lane[i]] = tmp[1, i]


@cached_njit(noalias=True)
def _tile_road(ys, ss, node, th, flat, scale, out, c, blk, lane, k0, k1):  # pragma: no cover - compiled
    """As _tile_block for a few roads, road by road along the samples."""
    for i in range(blk.size):
        b, d = blk[i], lane[i]
        for k in range(k0, k1):
            j = node[k]
            c8 = _factors(th, k)
            y, s = hermite_value(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            out[b, k, c, d] = y
            out[b, k, c + 1, d] = scale * (0.0 if flat[k] else s)


@cached_njit(nogil=True)
def _hermite_tile(nodes, node, th, flat, scale, out, blk, lane, k0, k1):  # pragma: no cover - compiled
    """Samples k0 .. k1-1 of both wheels of a group into out[blk[i], k, 0..3, lane[i]]."""
    n_roads = blk.size
    whole = n_roads == LANES and out.shape[3] == LANES
    for i in range(n_roads):
        whole = whole and blk[i] == blk[0] and lane[i] == i
    tmp = np.empty((2, n_roads))
    for wheel in range(2):  # front: columns 0, 1; rear: 2, 3
        args = (nodes[0], nodes[1], node[wheel], th[wheel], flat[wheel], scale, out, 2 * wheel)
        if whole:
            _tile_block(*args, blk[0], k0, k1)
        elif n_roads < 4:
            _tile_road(*args, blk, lane, k0, k1)
        else:
            _tile_lanes(*args, blk, lane, k0, k1, tmp)


# ---------------------------------------------------------------------------- the API


def _target(out: NDArray[np.floating], lanes: Sequence[int] | NDArray[np.integer] | None,
            n_roads: int, n: int) -> tuple[NDArray[np.floating], NDArray[np.int64], NDArray[np.int64]]:  # fmt: skip
    """out as a 4-D (blocks, samples, 4, width) array and each road's (block, slot) in it."""
    if out.ndim == 3:  # (roads, samples, 4): road r is block lanes[r], slot 0
        out4 = out[..., None]
        ids = np.arange(n_roads) if lanes is None else np.asarray(lanes, dtype=np.int64)
    elif out.ndim == 4 and lanes is not None:
        out4 = out
        ids = np.asarray(lanes, dtype=np.int64)
    else:
        raise ValueError(f"out must be (roads, n, 4), or (blocks, n, 4, {LANES}) with lanes; got {out.shape}")
    if out.dtype not in (np.float32, np.float64) or out4.shape[1] < n or out4.shape[2] != 4:
        raise ValueError(f"out must be float32/64 with >= {n} samples and 4 columns, got {out.shape} {out.dtype}")
    blk, slot = np.divmod(ids, out4.shape[3])
    if ids.shape != (n_roads,) or (ids.size and (ids.min() < 0 or blk.max() >= out4.shape[0])):
        raise ValueError(f"lanes must give one index inside out per seed, got {lanes!r}")
    if np.unique(ids).size != ids.size:
        raise ValueError("lanes must be distinct")
    return out4, blk, slot


def _groups(blk: NDArray[np.int64], slot: NDArray[np.int64], width: int) -> list[NDArray[np.int64]]:
    """Road indices in lane order, in groups of <= 16 sampled together.

    In a lane-interleaved table a group is one block (so no two threads ever write
    one); in an (m, n, 4) table, any 16 consecutive roads.
    """
    order = np.lexsort((slot, blk))
    if width == 1:
        return [order[i : i + LANES] for i in range(0, order.size, LANES)]
    return np.split(order, np.flatnonzero(np.diff(blk[order])) + 1)


_pools: dict[tuple[int, int], ThreadPoolExecutor] = {}  # (pid, threads) -> pool


def _pool(threads: int) -> ThreadPoolExecutor:
    """This process's pool of ``threads`` workers, made again after a fork (a child inherits
    an executor but not its threads: a job submitted there would never run)."""
    key = (os.getpid(), threads)
    pool = _pools.get(key)
    if pool is None:
        pool = _pools[key] = ThreadPoolExecutor(threads, thread_name_prefix="roads")
    return pool


def run_groups(run: Callable[[list[NDArray[np.int64]]], None], groups: list[NDArray[np.int64]], threads: int) -> None:
    """``run`` over the groups on up to ``threads`` threads (this one and pool threads; the
    kernels release the GIL), or here alone for one.

    Each thread takes the next group nobody has taken yet, rather than a share dealt out
    in advance: on a host that takes a vCPU away for a while, the other thread does the
    rest instead of waiting for it (with the groups dealt out, 1024 roads on two threads
    were measured slower than on one in such a spell). A group's values do not depend on
    the thread that synthesises it.
    """
    threads = max(1, min(int(threads), len(groups)))
    if threads == 1:
        run(groups)
        return
    taken = itertools.count()
    failed: list[bool] = []

    def take() -> None:
        try:
            while not failed:
                i = next(taken)  # one C call under the GIL: no two threads get the same i
                if i >= len(groups):
                    return
                run([groups[i]])
        except BaseException:
            failed.append(True)  # the others stop at their next group
            raise

    helpers = [_pool(threads - 1).submit(take) for _ in range(threads - 1)]
    try:
        take()
    finally:
        for f in helpers:
            f.cancel()  # a helper not started yet (the pool busy with another caller) has nothing left
        wait(helpers)  # before anything the helpers write is used, or an error leaves here
    for f in helpers:
        if not f.cancelled():
            f.result()


_local = threading.local()


def _scratch(name: str, shape: tuple[int, ...], dtype: type) -> NDArray:
    """A per-thread scratch array, kept between calls (a fresh 0.5-4 MB array costs page faults)."""
    a = getattr(_local, name, None)
    if a is None or a.size < math.prod(shape) or a.dtype != dtype:
        a = np.empty(math.prod(shape), dtype=dtype)
        setattr(_local, name, a)
    return a[: math.prod(shape)].reshape(shape)


def _buffers(seg: Eq3Segment, roads: int) -> Eq3Buffers:
    """This thread's transform buffers for ``roads`` (<= _SUB) roads of segments shaped as
    ``seg`` (zeroed once, kept). Sized to the batch: the output is node-major, so one
    road in a buffer for 8 would touch every cache line of it."""
    cache: dict[tuple[int, int, int], Eq3Buffers] | None = getattr(_local, "buffers", None)
    if cache is None:
        cache = _local.buffers = {}
    key = (seg.split, seg.n_fft, min(roads, _SUB))
    buf = cache.get(key)
    if buf is None:
        if len(cache) >= _KEPT:  # layouts come and go: keep a few (sample_iso_roads' memory check counts them)
            cache.clear()
        buf = cache[key] = Eq3Buffers(seg.split, seg.n_fft, key[2])
    return buf


def sample_iso_roads(
    seeds: Sequence[int],
    classes: str | Sequence[str],
    segment_length: float | Sequence[float],
    speed: float,
    dt: float,
    wheelbase: float,
    out: NDArray[np.floating],
    lanes: Sequence[int] | NDArray[np.integer] | None = None,
    *,
    band: tuple[float, float] = DEFAULT_BAND,
    level: str = "mean",
    w: float = WAVINESS,
    threads: int = 1,
) -> int:
    """Synthesise ``Road.iso8608(classes, segment_length, seed, band, level, w)`` for every
    seed and write its wheel inputs ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]`` into ``out``.

    ``out`` is either the lane-interleaved table (n_blocks, n_cap, 4, 16) of
    ``LaneBatch.own``, road r going to lane ``lanes[r]`` (block lanes[r] // 16, slot
    lanes[r] % 16), or an (m, n_cap, 4) array, road r at ``out[lanes[r]]`` (default
    r). float32 (as the env) or float64; samples beyond n are left untouched. Returns
    n, the number of samples (``Road.n_samples``). The values are those of
    ``Road.sample_table`` bit for bit.

    ``threads`` > 1 synthesises groups of 16 roads concurrently (ducc0 and the
    kernels release the GIL; each thread needs 2.3 MB of transform buffers and 3.5 MB
    of nodes on the paper road).
    """
    layout = road_layout(classes, segment_length, band, level, w)
    plan = sampling_plan(layout, speed, dt, wheelbase)
    out4, blk, slot = _target(out, lanes, len(seeds), plan.n)
    if not len(seeds):
        return plan.n
    words, counts = seed_words(seeds)
    groups = _groups(blk, slot, out4.shape[3])
    width = max((g.size for g in groups), default=0)
    n_fft = max(seg.n_fft for seg in layout.segments)
    check_memory(max(1, threads) * (64.0 * _KEPT * (_SUB + 3) * n_fft + 16.0 * width * layout.x_nodes.size),
                 f"the transforms and nodes of {width} roads of {layout.length:g} m", "use shorter segments")  # fmt: skip

    def run(part: list[NDArray[np.int64]]) -> None:
        nodes = _scratch("nodes", (2, layout.x_nodes.size, width), np.float64)
        ph_all = _scratch("phases", (width, layout.n_harmonics), np.float64)
        for rows in part:
            ph = _phases(words[rows], counts[rows], ph_all[: rows.size])
            first = 0
            for q, seg in enumerate(layout.segments):
                psi = ph[:, first : first + seg.m]
                first += seg.m
                buf = _buffers(seg, rows.size)
                for r0 in range(0, rows.size, _SUB):  # a few roads at a time: their transforms stay in cache
                    sums, ends = segment_sums(seg, psi[r0 : r0 + _SUB], buf)
                    _join_segment(sums, ends, seg.carrier, seg.n_grid, q, layout.g_start[q], nodes, r0)
            _hermite_tile(nodes, plan.node, plan.th, plan.flat, plan.speed, out4, blk[rows], slot[rows], 0, plan.n)

    run_groups(run, groups, threads)
    return plan.n
