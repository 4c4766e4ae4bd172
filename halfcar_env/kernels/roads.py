"""Batched ISO 8608 roads: synthesise many seeds and sample them straight into lane tables.

``sample_iso_roads(seeds, ...)`` gives, for every integer seed, exactly the wheel inputs
of ``Road.iso8608(classes, segment_length, seed=seed).sample_table(speed, dt,
wheelbase, dtype=np.float32)`` (the same floating-point operations in the same order,
so even the float64 values before the float32 cast agree bit for bit), without
building ``Road`` objects. The work splits into

* what does not depend on the seed, computed once and cached: per segment the
  harmonics of eq. (3), the FFT grid and its carrier, the joined node distances
  (:class:`RoadLayout`); per (layout, speed, dt, wheelbase) the node interval and
  Hermite parameter of every sample of both wheels (:class:`SamplingPlan`);
* what does, per group of up to 16 roads (one lane block): the phases (one
  ``default_rng(seed)`` per road, drawn as today), one in-place 2-D
  ``scipy.fft.ifft`` per segment over the group, the direct eq. (3) sum at each
  segment end, and one compiled call that joins the segments and evaluates the
  cubic Hermite curve of all 16 roads at once (the basis depends only on the sample,
  so it is formed once and applied to 16 contiguous node columns), writing the
  table ``own[blk, k, j, d]`` of ``LaneBatch`` a whole cache line at a time.

Exactness rests on facts that check_batched.py tests end to end: numpy ufuncs
(complex multiply, exp, cos, sin, pairwise sum along the last axis) give the same bits
for a row whatever the number of rows, pocketfft transforms each row independently,
``uniform(0, 2pi, M)`` drawn per segment equals one draw of the summed M, and numba
compiles the Hermite arithmetic without FMA contraction, as it does road/profile.py's.

Paper: Fossati & Miguel, section 2, eq. (3); road/iso8608.py has the synthesis itself.
"""

from __future__ import annotations

import functools
import math
import os
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numba as nb
import numpy as np
import scipy.fft
from numpy.typing import NDArray

from ..params import DT_RANGE, SPEED_RANGE
from ..road.iso8608 import (
    _NODES_PER_WAVELENGTH,
    DEFAULT_BAND,
    ISO8608_LIMITS,
    WAVINESS,
    _carrier,
    check_band,
    check_classes,
    check_min_length,
    check_segment_lengths,
    harmonic_amplitudes,
)
from ..road.profile import LEVELS, MAX_SAMPLES
from ..util.memory import check_memory
from ..util.numba_cache import cached_njit
from ..util.validate import positive, real
from .layout import LANES

__all__ = ["RoadLayout", "SamplingPlan", "road_layout", "sample_iso_roads", "sampling_plan"]

_TILE = 256  # samples per tile: the nodes a tile needs are joined just before it
_SUB = 4  # roads synthesised per numpy/scipy call (measured: 4 is ~6% faster than 16)
# Factors of the cubic Hermite y(t) = a0 y0 + a1 m0 + a2 y1 + a3 m1 (h00, h10 h, h01,
# h11 h) and of its x-derivative s = d0 (y0 - y1) / h + d1 m0 + d3 m1, per sample.
_BASIS = ("a0", "a1", "a2", "a3", "d0", "d1", "d3", "h")

# ---------------------------------------------------------------- seed-independent data


@dataclass(frozen=True, eq=False)
class _Segment:
    """Seed-independent data of one eq. (3) segment, as ``_synthesise_segment`` forms it."""

    amps: NDArray[np.float64]  # A_k, (M,)
    deriv: NDArray[np.complex128]  # 2 pi i n_k: d/dx of each harmonic
    arg_end: NDArray[np.float64]  # 2 pi n_k L: the eq. (3) argument at x = L, less the phase
    slope_w: NDArray[np.float64]  # A_k 2 pi n_k: weights of the slope sum at x = L
    carrier: NDArray[np.complex128]  # exp(2 pi i n_s x_j) at the grid nodes, (n_grid,)
    n_fft: int
    n_grid: int  # grid nodes in [0, L); the node at L comes from the direct sum


@dataclass(frozen=True, eq=False)
class RoadLayout:
    """Everything about a multi-segment ISO 8608 road that does not depend on its seed.

    Segment q occupies the n_fft + 1 columns from ``offsets[q]`` of a road's
    (2, n_cols) spectrum buffer (row 0 heights, row 1 slopes): the FFT, and at local
    column ``n_grid[q]`` (past the grid nodes used) the height and slope at x = L.
    Node g of the joined road (at ``x_nodes[g]``, as ``Road.iso8608`` joins the
    segments) belongs to the segment q with ``g_start[q] <= g < g_start[q + 1]`` and
    reads column ``col_base[q] + g``.
    """

    segments: tuple[_Segment, ...]
    x_nodes: NDArray[np.float64]
    offsets: NDArray[np.int64]
    n_grid: NDArray[np.int64]
    g_start: NDArray[np.int64]
    col_base: NDArray[np.int64]
    n_cols: int

    @property
    def length(self) -> float:
        """Road length [m] (the last node, as ``Road.length``)."""
        return float(self.x_nodes[-1])

    @property
    def n_harmonics(self) -> int:
        """Phases drawn per road (all segments)."""
        return sum(seg.amps.size for seg in self.segments)


def _segment(gd_n0: float, length: float, band: tuple[float, float], w: float) -> tuple[_Segment, NDArray[np.float64]]:
    """One segment's constants and node distances from 0 (the grid j h, then L).

    The expressions of iso8608._synthesise_segment.
    """
    n_lo, n_hi = band
    centres, amps, dn = harmonic_amplitudes(gd_n0, length, band, w)
    period = 1.0 / dn
    dx_max = 1.0 / (_NODES_PER_WAVELENGTH * n_hi)
    n_fft = scipy.fft.next_fast_len(max(math.ceil(period / dx_max), centres.size))
    h = period / n_fft
    n_grid = math.ceil(length / h - 0.01)
    x = np.concatenate((np.arange(n_grid) * h, [length]))
    return _Segment(
        amps=amps,
        deriv=np.asarray(2j * np.pi * centres, dtype=np.complex128),
        arg_end=2.0 * np.pi * centres * length,
        slope_w=amps * 2.0 * np.pi * centres,
        carrier=_carrier(2.0 * np.pi * (n_lo + 0.5 * dn) * h, n_grid),
        n_fft=n_fft,
        n_grid=n_grid,
    ), x


@functools.lru_cache(maxsize=16)
def _layout(letters: tuple[str, ...], lengths: tuple[float, ...], band: tuple[float, float],
            level: str, w: float) -> RoadLayout:  # fmt: skip
    segs, xs = [], []
    start = 0.0
    for q, (c, seg_len) in enumerate(zip(letters, lengths)):
        g0 = ISO8608_LIMITS[c][LEVELS[level]]
        if g0 is None:
            raise ValueError(f"ISO 8608 class {c} has no {level} limit; choose another level")
        seg, x = _segment(g0, seg_len, band, w)
        # Road.iso8608: a later segment drops its first node (the previous end node
        # stays) and is shifted to start where the previous one ended
        xs.append(x if q == 0 else x[1:] + start)
        segs.append(seg)
        start = start + seg_len
    n_grid = np.array([s.n_grid for s in segs])
    offsets = np.cumsum([0] + [s.n_fft + 1 for s in segs[:-1]])
    g_start = np.cumsum([0] + [x.size for x in xs])
    col_base = offsets - g_start[:-1] + (np.arange(len(segs)) > 0)  # node g_start[q] is column 0 / 1
    x_nodes = np.concatenate(xs)
    for a in (x_nodes, offsets, n_grid, g_start, col_base, *(getattr(s, f) for s in segs
              for f in ("amps", "deriv", "arg_end", "slope_w", "carrier"))):  # fmt: skip
        a.flags.writeable = False
    n_cols = int(offsets[-1]) + segs[-1].n_fft + 1
    return RoadLayout(tuple(segs), x_nodes, offsets, n_grid, g_start, col_base, n_cols)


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
    [0, m - 2], as ``road.profile._hermite_kernel`` finds it); ``basis[w, k]`` holds the
    factors of road.profile._hermite_kernel's cubic in that interval, formed by its
    expressions from t and h (:data:`_BASIS`); ``flat`` marks x < 0 or x > L (zero
    slope: flat lead-in and run-out); the samples of tile i read nodes < ``need[i]``.
    1.8 MB on the paper road, shared by all roads of the layout.
    """

    n: int
    speed: float
    node: NDArray[np.int64]
    basis: NDArray[np.float64]
    flat: NDArray[np.bool_]
    need: NDArray[np.int64]


@functools.lru_cache(maxsize=8)
def _plan(layout: RoadLayout, v: float, step: float, wb: float) -> SamplingPlan:
    xn = layout.x_nodes
    n = math.floor(layout.length / v / step + 1e-9) + 1  # as Road.n_samples
    if n > MAX_SAMPLES:
        raise ValueError(f"sampling {layout.length:g} m at speed {v:g} m/s with dt {step:g} s needs "
                         f"{n} steps, more than the limit {MAX_SAMPLES}; increase dt or speed")  # fmt: skip
    # node index, 8 factors, flag: ~80 bytes per sample and wheel, shared by every road of the layout
    check_memory(2 * 80.0 * n, f"the sampling plan of a {layout.length:g} m road ({n} samples)")
    x_front = v * (np.arange(n, dtype=np.float64) * step)  # as Road.sample_table
    x = np.stack((x_front, x_front - wb))
    node = np.clip(np.searchsorted(xn, x, side="right") - 1, 0, xn.size - 2)
    h = xn[node + 1] - xn[node]
    t = np.minimum(np.maximum((x - xn[node]) / h, 0.0), 1.0)
    flat = (x < 0.0) | (x > xn[-1])
    t2 = t * t
    t3 = t2 * t
    basis = np.stack([  # _BASIS; elementwise IEEE operations, as in the compiled kernel
        2.0 * t3 - 3.0 * t2 + 1.0, (t3 - 2.0 * t2 + t) * h, 3.0 * t2 - 2.0 * t3, (t3 - t2) * h,
        6.0 * t2 - 6.0 * t, 3.0 * t2 - 4.0 * t + 1.0, 3.0 * t2 - 2.0 * t, h,
    ], axis=-1)  # fmt: skip
    need = node.max(axis=0)[np.minimum(np.arange(_TILE, n + _TILE, _TILE), n) - 1] + 2
    for a in (node, basis, flat, need):
        a.flags.writeable = False
    return SamplingPlan(n, v, np.ascontiguousarray(node), basis, flat, need)


def sampling_plan(layout: RoadLayout, speed: float, dt: float, wheelbase: float) -> SamplingPlan:
    """The (cached) :class:`SamplingPlan` of ``layout`` at (speed, dt, wheelbase)."""
    v = real("speed", speed, SPEED_RANGE)
    step = real("dt", dt, DT_RANGE)
    wb = positive("wheelbase", wheelbase, "m", allow_zero=True)
    return _plan(layout, v, step, wb)


# ------------------------------------------------------------------ per-seed synthesis


def _phases(seeds: Sequence[int], m: int) -> NDArray[np.float64]:
    """(roads, m): ``default_rng(seed).uniform(0, 2 pi, M_q)`` for the segments q in order.

    One call drawing the summed M gives the same doubles in the same order.
    """
    out = np.empty((len(seeds), m))
    for r, seed in enumerate(seeds):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seeds must be ints >= 0, got {seed!r}")
        out[r] = np.random.default_rng(int(seed)).uniform(0.0, 2.0 * np.pi, m)
    return out


def _synthesise(layout: RoadLayout, phases: NDArray[np.float64], spec: NDArray[np.complex128],
                workers: int) -> None:  # fmt: skip
    """Eq. (3), y(x) = sum_k A_k cos(2 pi n_k x + psi_k), and its slope at the nodes of
    every segment, for a group of roads (the rows of ``phases``).

    ``spec[r, 0 / 1, offset + j]`` gets the complex sums whose real parts are the
    height / slope at grid node j (j < n_grid), and column n_grid eq. (3) summed term
    by term at x = L. The expressions of iso8608._synthesise_segment, over all rows.
    """
    first = 0
    for q, seg in enumerate(layout.segments):
        m, n_fft, off = seg.amps.size, seg.n_fft, int(layout.offsets[q])
        psi = phases[:, first : first + m]
        first += m
        view = spec[:, :, off : off + n_fft]
        view[:, 0, :m] = seg.amps * np.exp(1j * psi)  # c_k = A_k e^{i psi_k}
        view[:, 1, :m] = view[:, 0, :m] * seg.deriv  # c_k 2 pi i n_k: the slope's terms
        view[:, :, m:] = 0.0
        res = scipy.fft.ifft(view, axis=-1, overwrite_x=True, workers=workers)
        if res is not view:  # not expected: scipy transforms an aligned complex view in place
            view[...] = res
        grid = view[:, :, : seg.n_grid]
        flat = grid.view(np.float64)
        np.multiply(flat, n_fft, out=flat)  # sums *= n_fft (same bits as the complex product)
        np.multiply(grid, seg.carrier, out=grid)  # its real part: eq. (3) at the grid nodes
        arg = seg.arg_end + psi
        spec[:, 0, off + seg.n_grid] = np.sum(seg.amps * np.cos(arg), axis=-1)  # eq. (3) at x = L
        spec[:, 1, off + seg.n_grid] = -np.sum(seg.slope_w * np.sin(arg), axis=-1)  # d/dx of it


# --------------------------------------------------------------------- compiled kernels


@cached_njit()
def _join_offsets(spec, offsets, n_grid, delta):  # pragma: no cover - compiled
    """delta[r, q]: the shift of segment q > 0 of road r, y_prev - y_q(0) (Road.iso8608)."""
    for r in range(spec.shape[0]):
        delta[r, 0] = 0.0
        y_prev = spec[r, 0, offsets[0] + n_grid[0]].real
        for q in range(1, offsets.size):
            d = y_prev - spec[r, 0, offsets[q]].real
            delta[r, q] = d
            y_prev = spec[r, 0, offsets[q] + n_grid[q]].real + d


@cached_njit()
def _join_nodes(spec, delta, g_start, col_base, nodes, g0, g1):  # pragma: no cover - compiled
    """Heights and slopes of nodes g0 .. g1-1 of every road into nodes[0 / 1, g, r]
    (node by node, roads inner: the stores are contiguous)."""
    for q in range(col_base.size):
        lo, hi, cb = max(g0, g_start[q]), min(g1, g_start[q + 1]), col_base[q]
        for g in range(lo, hi):
            for r in range(spec.shape[0]):
                y = spec[r, 0, cb + g].real
                nodes[0, g, r] = y + delta[r, q] if q > 0 else y  # segment 0 is not shifted
                nodes[1, g, r] = spec[r, 1, cb + g].real


@nb.njit(inline="always")
def _factors(basis, k):  # pragma: no cover - compiled
    """The _BASIS factors of sample k as 8 scalars."""
    return basis[k, 0], basis[k, 1], basis[k, 2], basis[k, 3], basis[k, 4], basis[k, 5], basis[k, 6], basis[k, 7]


@nb.njit(inline="always")
def _hermite(y0, y1, m0, m1, c8):  # pragma: no cover - compiled
    """Height and slope of road.profile._hermite_kernel's cubic (factors c8, _BASIS), term by term:
    the same rounding."""
    a0, a1, a2, a3, d0, d1, d3, h = c8
    y = a0 * y0 + a1 * m0
    y += a2 * y1 + a3 * m1
    s = d0 * (y0 - y1) / h + d1 * m0
    s += d3 * m1
    return y, s


@cached_njit()
def _tile_block(ys, ss, node, basis, flat, scale, out, c, b, k0, k1):  # pragma: no cover - compiled
    """Samples k0 .. k1-1 of one wheel (columns c, c + 1) of a whole block (road i in slot i).

    The basis of a sample is applied to the 16 roads' contiguous node columns and
    stored as one cache line per column: the inner loop vectorises.
    """
    for k in range(k0, k1):
        j = node[k]
        flat_k = flat[k]
        c8 = _factors(basis, k)  # scalars, loaded before the loop (LLVM cannot rule out aliasing)
        for i in range(LANES):
            y, s = _hermite(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            out[b, k, c, i] = y
            out[b, k, c + 1, i] = scale * (0.0 if flat_k else s)


@cached_njit()
def _tile_lanes(ys, ss, node, basis, flat, scale, out, c, blk, lane, k0, k1, tmp):  # pragma: no cover
    """As _tile_block for any roads and lanes: each sample's values are formed in tmp
    (vectorised across roads), then stored lane by lane."""
    n_roads = blk.size
    for k in range(k0, k1):
        j = node[k]
        flat_k = flat[k]
        c8 = _factors(basis, k)
        for i in range(n_roads):
            y, s = _hermite(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            tmp[0, i] = y
            tmp[1, i] = scale * (0.0 if flat_k else s)
        for i in range(n_roads):
            out[blk[i], k, c, lane[i]] = tmp[0, i]
            out[blk[i], k, c + 1, lane[i]] = tmp[1, i]


@cached_njit()
def _tile_road(ys, ss, node, basis, flat, scale, out, c, blk, lane, k0, k1):  # pragma: no cover - compiled
    """As _tile_block for a few roads, road by road along the samples."""
    for i in range(blk.size):
        b, d = blk[i], lane[i]
        for k in range(k0, k1):
            j = node[k]
            c8 = _factors(basis, k)
            y, s = _hermite(ys[j, i], ys[j + 1, i], ss[j, i], ss[j + 1, i], c8)
            out[b, k, c, d] = y
            out[b, k, c + 1, d] = scale * (0.0 if flat[k] else s)


@cached_njit()
def _hermite_tile(nodes, node, basis, flat, scale, out, blk, lane, k0, k1):  # pragma: no cover - compiled
    """Samples k0 .. k1-1 of both wheels of a group into out[blk[i], k, 0..3, lane[i]]."""
    n_roads = blk.size
    whole = n_roads == LANES and out.shape[3] == LANES
    for i in range(n_roads):
        whole = whole and blk[i] == blk[0] and lane[i] == i
    tmp = np.empty((2, n_roads))
    for wheel in range(2):  # front: columns 0, 1; rear: 2, 3
        args = (nodes[0], nodes[1], node[wheel], basis[wheel], flat[wheel], scale, out, 2 * wheel)
        if whole:
            _tile_block(*args, blk[0], k0, k1)
        elif n_roads < 4:
            _tile_road(*args, blk, lane, k0, k1)
        else:
            _tile_lanes(*args, blk, lane, k0, k1, tmp)


@cached_njit(nogil=True)
def _sample_group(spec, offsets, n_grid, g_start, col_base, nodes, node, basis, flat, need,
                  scale, out, blk, lane):  # pragma: no cover - compiled  # fmt: skip
    """Join and sample one group of roads, tile by tile (a tile's nodes are joined just before)."""
    n_roads = spec.shape[0]
    delta = np.empty((n_roads, offsets.size))
    _join_offsets(spec, offsets, n_grid, delta)
    n = node.shape[1]
    done = 0
    for i in range((n + _TILE - 1) // _TILE):
        if need[i] > done:
            _join_nodes(spec, delta, g_start, col_base, nodes, done, need[i])
            done = need[i]
        _hermite_tile(nodes, node, basis, flat, scale, out, blk, lane, i * _TILE, min(n, (i + 1) * _TILE))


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
    """``run`` over the groups, on up to ``threads`` pool threads (every ``threads``-th group
    each; the kernels release the GIL), or here for one."""
    threads = max(1, min(int(threads), len(groups)))
    if threads == 1:
        run(groups)
    else:
        for f in [_pool(threads).submit(run, groups[i::threads]) for i in range(threads)]:
            f.result()


_local = threading.local()


def _scratch(name: str, shape: tuple[int, ...], dtype: type) -> NDArray:
    """A per-thread scratch array, kept between calls (a fresh 0.5-4 MB array costs page faults)."""
    a = getattr(_local, name, None)
    if a is None or a.size < math.prod(shape) or a.dtype != dtype:
        a = np.empty(math.prod(shape), dtype=dtype)
        setattr(_local, name, a)
    return a[: math.prod(shape)].reshape(shape)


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
    workers: int = 1,
) -> int:
    """Synthesise ``Road.iso8608(classes, segment_length, seed, band, level, w)`` for every
    seed and write its wheel inputs ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]`` into ``out``.

    ``out`` is either the lane-interleaved table (n_blocks, n_cap, 4, 16) of
    ``LaneBatch.own``, road r going to lane ``lanes[r]`` (block lanes[r] // 16, slot
    lanes[r] % 16), or an (m, n_cap, 4) array, road r at ``out[lanes[r]]`` (default
    r). float32 (as the env) or float64; samples beyond n are left untouched. Returns
    n, the number of samples (``Road.n_samples``). The values are those of
    ``Road.sample_table`` bit for bit.

    ``threads`` > 1 synthesises groups of 16 roads concurrently (numpy, scipy and
    the kernel release the GIL; each thread needs 7 MB of spectra and 3.5 MB of
    nodes on the paper road); ``workers`` is scipy.fft's thread count per FFT.
    """
    layout = road_layout(classes, segment_length, band, level, w)
    plan = sampling_plan(layout, speed, dt, wheelbase)
    out4, blk, slot = _target(out, lanes, len(seeds), plan.n)
    if not len(seeds):
        return plan.n
    phases = _phases(seeds, layout.n_harmonics)
    groups = _groups(blk, slot, out4.shape[3])
    width = max((g.size for g in groups), default=0)
    check_memory(max(1, threads) * width * (32.0 * layout.n_cols + 16.0 * layout.x_nodes.size),
                 f"the spectra of {width} roads of {layout.length:g} m", "use shorter segments")  # fmt: skip

    def run(part: list[NDArray[np.int64]]) -> None:
        spec = _scratch("spec", (width, 2, layout.n_cols), np.complex128)
        nodes = _scratch("nodes", (2, layout.x_nodes.size, width), np.float64)
        for rows in part:
            s = spec[: rows.size]
            for r0 in range(0, rows.size, _SUB):  # a few roads at a time: their spectra stay in L2
                _synthesise(layout, phases[rows[r0 : r0 + _SUB]], s[r0 : r0 + _SUB], workers)
            _sample_group(s, layout.offsets, layout.n_grid, layout.g_start, layout.col_base, nodes,
                          plan.node, plan.basis, plan.flat, plan.need, plan.speed, out4,
                          blk[rows], slot[rows])  # fmt: skip

    run_groups(run, groups, threads)
    return plan.n
