"""Eq. (3) on a node grid, for one road or for many at once: the synthesis every ISO 8608 road shares.

``Road.iso8608`` (one road, segment by segment), the lead-in before x = 0
(road/lead_in.py) and the vector env's batches (kernels/roads.py) all synthesise
through the functions here, so a seed gives one road, bit for bit, whichever path
builds it.

    y(x) = sum_k A_k cos(2 pi n_k x + psi_k),   n_k = n_s + k dn,   k < M         eq. (3)

On the grid x_j = j h, h = P / N (P = 1 / dn, the period), with c_k = A_k e^{i psi_k},

    y_j = Re[ e^{2 pi i n_s x_j} Z_j ],   Z_j = sum_k c_k e^{2 pi i j k / N}

and the slope is the same with c_k 2 pi i n_k (the exact derivative of eq. (3)).
Z is one unnormalised inverse DFT of the M coefficients zero-padded to N points,
computed by ducc0 (about twice as fast here as scipy's pocketfft) as S = 4 shorter
transforms: with j = s + S a and M <= N / S,

    Z_{s + S a} = sum_k (c_k e^{2 pi i s k / N}) e^{2 pi i a k / (N / S)}

(decimation in frequency; the twiddled inputs have the same M terms). Why split at
all: ducc0 takes a call's rows in SIMD blocks of up to 8 (by output stride: here the
same row of neighbouring roads) and rounds the rows of an incomplete block
differently, so a row's bits would depend on how many rows share its call. Split by 4,
every road brings 2 x 4 = 8 transforms (heights and slopes), so every call's row count
is a whole number of blocks, whatever the batch. When 4 does not divide N the split is 2
(4 rows a road) or 1, and the roads of a call are padded to whole blocks
(:func:`row_multiple` probes the block size once).

The node at x = L comes from eq. (3) summed term by term; cos(2 pi n_k L + psi_k) is
the rotation cos a_k cos psi_k - sin a_k sin psi_k of precomputed cos a_k, sin a_k
(a_k = 2 pi n_k L is ~2e3 rad: adding psi_k to it would round the argument by ~1e-13).

Paper: Fossati & Miguel, section 2, eq. (3); Shinozuka & Jan (1972).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import ducc0
import numba as nb
import numpy as np
import scipy.fft
from numpy.typing import NDArray

from ..util.memory import check_memory
from ..util.numba_cache import cached_njit
from .iso8608 import _NODES_PER_WAVELENGTH, _bins, harmonic_amplitudes

__all__ = ["Eq3Buffers", "Eq3Segment", "eq3_direct", "eq3_segment", "grid_values", "row_multiple", "segment_nodes",
           "segment_sums", "synthesise_segment"]

_CACHE_MAX_N = 1 << 18  # segments with longer transforms are not kept (a 100 km bank road's carrier is 72 MB)


@dataclass(frozen=True, eq=False)
class Eq3Segment:
    """Everything about one eq. (3) segment that does not depend on its phases."""

    length: float  # L [m]
    centres: NDArray[np.float64]  # n_k [cycle/m], (M,)
    amps: NDArray[np.float64]  # A_k [m], (M,)
    dn: float  # bin width [cycle/m]
    h: float  # node spacing P / N [m]
    n_fft: int  # N
    n_grid: int  # grid nodes in [0, L); the node at L comes from the direct sum
    two_pi_n: NDArray[np.float64]  # 2 pi n_k [rad/m]: the slope's factor
    slope_w: NDArray[np.float64]  # A_k 2 pi n_k: weights of the slope sum at x = L
    cos_end: NDArray[np.float64]  # cos(2 pi n_k L)
    sin_end: NDArray[np.float64]  # sin(2 pi n_k L)
    twiddle: NDArray[np.complex128]  # (S, M): exp(2 pi i s k / N)
    carrier: NDArray[np.complex128]  # exp(2 pi i n_s x_j), j < n_grid

    @property
    def m(self) -> int:
        """M, the harmonics (phases drawn)."""
        return int(self.amps.size)

    @property
    def split(self) -> int:
        """S, the transforms of N / S points per row."""
        return int(self.twiddle.shape[0])

    @property
    def pad(self) -> int:
        """Roads per transform call come in multiples of this (whole SIMD vectors of rows)."""
        return _roads_per_vector(self.split)

    @property
    def x_nodes(self) -> NDArray[np.float64]:
        """The nodes' distances from the segment's start [m]: the grid j h, j < n_grid, then L."""
        x = np.empty(self.n_grid + 1)
        x[: self.n_grid] = np.arange(self.n_grid, dtype=np.float64) * self.h
        x[self.n_grid] = self.length
        return x


def _build(gd_n0: float, length: float, band: tuple[float, float], w: float) -> Eq3Segment:
    n_lo, n_hi = band
    m, dn = _bins(length, band)
    period = 1.0 / dn
    dx_max = 1.0 / (_NODES_PER_WAVELENGTH * n_hi)
    n_fft = scipy.fft.next_fast_len(max(math.ceil(period / dx_max), m))
    split = next(s for s in (4, 2, 1) if n_fft % s == 0 and n_fft // s >= m)
    # one road's transform input and output (64 bytes a grid point, times the padding to whole
    # blocks of rows), carrier, twiddles and three node rows (~48): checked before anything big
    check_memory((64.0 * _roads_per_vector(split) + 48.0) * n_fft, f"synthesising a {length:g} m road segment",
                 "use shorter segments")  # fmt: skip
    centres, amps, dn = harmonic_amplitudes(gd_n0, length, band, w)
    h = period / n_fft
    # Grid nodes strictly inside [0, L); one closer than h/100 to L is dropped so the
    # last interval never degenerates. M >= (n_hi - n_lo) L gives L <= P, so n_grid <= N.
    n_grid = math.ceil(length / h - 0.01)
    two_pi_n = 2.0 * np.pi * centres
    arg_end = two_pi_n * length
    seg = Eq3Segment(
        length=length, centres=centres, amps=amps, dn=dn, h=h, n_fft=n_fft, n_grid=n_grid,
        two_pi_n=two_pi_n, slope_w=amps * two_pi_n, cos_end=np.cos(arg_end), sin_end=np.sin(arg_end),
        twiddle=np.exp((2j * np.pi / n_fft) * np.outer(np.arange(split), np.arange(m))),
        carrier=_carrier(2.0 * np.pi * (n_lo + 0.5 * dn) * h, n_grid),
    )  # fmt: skip
    for a in (centres, amps, two_pi_n, seg.slope_w, seg.cos_end, seg.sin_end, seg.twiddle, seg.carrier):
        a.flags.writeable = False
    return seg


_SEGMENTS: dict[tuple[float, float, tuple[float, float], float], Eq3Segment] = {}  # arguments -> short segment


def eq3_segment(gd_n0: float, length: float, band: tuple[float, float], w: float) -> Eq3Segment:
    """The :class:`Eq3Segment` of a segment (validated arguments; cached unless its transform is long)."""
    key = (gd_n0, length, band, w)
    seg = _SEGMENTS.get(key)
    if seg is None:
        seg = _build(gd_n0, length, band, w)
        if seg.n_fft <= _CACHE_MAX_N:
            if len(_SEGMENTS) >= 32:
                _SEGMENTS.clear()
            _SEGMENTS[key] = seg
    return seg


@functools.cache
def row_multiple() -> int:
    """Rows per transform call come in multiples of this: the widest block of rows ducc0
    transforms together (8 here for most lengths, 4 for some). Probed once on a few
    lengths: the smallest of 4, 8, 16 whose batches give every row the bits it gets
    among 32 rows (an incomplete block is rounded differently)."""
    rng = np.random.default_rng(0)
    for rows in (4, 8, 16):
        if all(_batches_agree(rng, n, rows) for n in (378, 1134, 2187, 4536)):
            return rows
    raise RuntimeError("ducc0 transforms rows in blocks wider than 16; road/eq3.py cannot make a row's bits "
                       "independent of its batch")  # fmt: skip


def _batches_agree(rng: np.random.Generator, n: int, rows: int) -> bool:
    """32 rows transformed together and ``rows`` at a time, written as segment_sums writes
    them (node-major: the rows of a node side by side), give the same bits."""
    x = rng.standard_normal((32, n)) + 1j * rng.standard_normal((32, n))

    def transform(block: NDArray[np.complex128]) -> NDArray[np.complex128]:
        out = np.empty((n, block.shape[0]), dtype=np.complex128)
        ducc0.fft.c2c(block, axes=(1,), forward=False, inorm=0, out=out.T, nthreads=1)
        return out

    parts = [transform(x[i : i + rows]) for i in range(0, 32, rows)]
    return bool(np.array_equal(transform(x), np.concatenate(parts, axis=1)))


def _roads_per_vector(split: int) -> int:
    """Roads (2 x split transforms each) that fill whole vectors of row_multiple() rows."""
    rows = row_multiple()
    return rows // math.gcd(rows, 2 * split)


def _carrier(step: float, n: int) -> NDArray[np.complex128]:
    """exp(1j * step * j) for j = 0 .. n-1, accurate to a few ulp.

    Computed as an outer product of two short exp tables (j = q B + r) because one
    complex exp per node was the largest cost of synthesis after the FFT.
    """
    b = max(1, math.isqrt(n))
    fine = np.exp(1j * step * np.arange(b))
    coarse = np.exp(1j * (step * b) * np.arange(-(-n // b)))
    return (coarse[:, None] * fine[None, :]).ravel()[:n]


# --------------------------------------------------------------------- compiled kernels


# fdlibm's minimax polynomials for sin and cos on [-pi/4, pi/4] (k_sin.c, k_cos.c)
_S = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
      2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)  # fmt: skip
_C = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
      -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)  # fmt: skip
_PIO2_HI, _PIO2_LO, _TWO_OVER_PI = 1.57079632673412561417e00, 6.07710050650619224932e-11, 6.36619772367581382433e-01


@nb.njit(inline="always")
def _sincos(psi, cs, sn):  # pragma: no cover - compiled
    """cs[k], sn[k] = cos, sin of the phases psi[k] in [0, 2 pi), within 1 ulp.

    Reduced by the nearest multiple n pi/2 (two-part pi/2: exact for n <= 4), then
    fdlibm's kernels and the quadrant's swap and signs as selects, so the loop
    vectorises (~2 ns a pair against ~10-20 for libm's scalar calls) and the values
    are plain IEEE arithmetic, the same on every machine.
    """
    s1, s2, s3, s4, s5, s6 = _S
    c1, c2, c3, c4, c5, c6 = _C
    for k in range(psi.size):
        x = psi[k]
        fn = np.floor(x * _TWO_OVER_PI + 0.5)
        r = (x - fn * _PIO2_HI) - fn * _PIO2_LO
        z = r * r
        s = r + z * r * (s1 + z * (s2 + z * (s3 + z * (s4 + z * (s5 + z * s6)))))
        hz = 0.5 * z
        w = 1.0 - hz
        c = w + (((1.0 - w) - hz) + z * z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * c6))))))
        q = fn - 4.0 * np.floor(fn * 0.25)  # the quadrant, 0 .. 3
        odd = q == 1.0 or q == 3.0
        a = s if odd else c
        b = c if odd else s
        cs[k] = -a if (q == 1.0 or q == 2.0) else a
        sn[k] = -b if q >= 2.0 else b


@nb.njit(inline="always")
def _coefficient_rows(psi, amps, two_pi_n, slope_w, cos_end, sin_end, twiddle, x, ends, split):  # pragma: no cover
    """:func:`_coefficients` for ``split`` twiddled rows (a literal 4 unrolls the row loop)."""
    m = psi.shape[1]
    cos_psi = np.empty(m)
    sin_psi = np.empty(m)
    for r in range(psi.shape[0]):
        _sincos(psi[r], cos_psi, sin_psi)
        y_end = 0.0
        s_end = 0.0
        for k in range(m):
            cs = cos_psi[k]
            sn = sin_psi[k]
            cr = amps[k] * cs  # c_k = A_k e^{i psi_k}
            ci = amps[k] * sn
            dr = -ci * two_pi_n[k]  # c_k 2 pi i n_k
            di = cr * two_pi_n[k]
            x[r, 0, 0, k] = complex(cr, ci)
            x[r, 1, 0, k] = complex(dr, di)
            for s in range(1, split):
                wr = twiddle[s, k].real
                wi = twiddle[s, k].imag
                x[r, 0, s, k] = complex(cr * wr - ci * wi, cr * wi + ci * wr)
                x[r, 1, s, k] = complex(dr * wr - di * wi, dr * wi + di * wr)
            y_end += amps[k] * (cos_end[k] * cs - sin_end[k] * sn)  # A_k cos(a_k + psi_k)
            s_end += slope_w[k] * (sin_end[k] * cs + cos_end[k] * sn)  # A_k 2 pi n_k sin(a_k + psi_k)
        ends[r, 0] = y_end
        ends[r, 1] = -s_end


@cached_njit(nogil=True, noalias=True)
def _coefficients(psi, amps, two_pi_n, slope_w, cos_end, sin_end, twiddle, x, ends):  # pragma: no cover - compiled
    """x[r, 0 / 1, s, k] = c_k, c_k 2 pi i n_k, times twiddle[s, k]; ends[r] = (y, dy/dx) at x = L.

    Complex products written out (numba compiles them without FMA contraction).
    """
    if twiddle.shape[0] == 4:  # the usual split: ~20 % faster at a literal row count (measured)
        _coefficient_rows(psi, amps, two_pi_n, slope_w, cos_end, sin_end, twiddle, x, ends, 4)
    else:
        _coefficient_rows(psi, amps, two_pi_n, slope_w, cos_end, sin_end, twiddle, x, ends, twiddle.shape[0])


@nb.njit(inline="always")
def grid_value(carrier, z):  # pragma: no cover - compiled
    """Re[carrier z]: eq. (3) (or its slope) at a grid node from the node's transform value."""
    return carrier.real * z.real - carrier.imag * z.imag


@cached_njit(nogil=True, noalias=True)
def _grid_values(sums, carrier, index, out):  # pragma: no cover - compiled
    """out[w, i] = Re[carrier[i] sums[index[i], w]] for the two rows (height, slope)."""
    for w in range(2):
        for i in range(index.size):
            out[w, i] = grid_value(carrier[i], sums[index[i], w])


# -------------------------------------------------------------------------- the API


class Eq3Buffers:
    """Transform input and output for up to ``capacity`` roads of one (S, N) shape.

    The input's columns k >= M of each twiddled row must be zero; they are zeroed
    once and re-zeroed only when a segment with fewer harmonics than the last reuses
    the buffer. The output is node-major, ``out[j, 0 / 1, r]`` (the roads of a node
    side by side, as kernels/roads.py joins them). One per thread: written in place.
    """

    def __init__(self, split: int, n_fft: int, capacity: int) -> None:
        self.split, self.n_fft = split, n_fft
        self.capacity = capacity + (-capacity) % _roads_per_vector(split)
        p = n_fft // split
        self.x = np.zeros((self.capacity, 2, split, p), dtype=np.complex128)
        self.out = np.empty((n_fft, 2, self.capacity), dtype=np.complex128)
        # the transforms' output as ducc0 writes it: [r, w, s, a] is node j = s + S a
        self._out_view = self.out.reshape(p, split, 2, self.capacity).transpose(3, 2, 1, 0)
        self.ends = np.empty((self.capacity, 2))
        self._m = 0  # columns written so far

    def fits(self, seg: Eq3Segment, roads: int) -> bool:
        return seg.split == self.split and seg.n_fft == self.n_fft and roads <= self.capacity


def segment_sums(seg: Eq3Segment, psi: NDArray[np.float64], buf: Eq3Buffers | None = None,
                 ) -> tuple[NDArray[np.complex128], NDArray[np.float64]]:  # fmt: skip
    """(Z, ends) of the roads whose phases are the rows of ``psi`` (R, M).

    ``Z[j, 0 / 1, r]`` is sum_k c_k e^{2 pi i j k / N} (heights) and the same with
    c_k 2 pi i n_k (slopes) of road r, periodic in j; ``ends[r]`` eq. (3)'s height and
    slope at x = L. Views into ``buf`` (a new one if None), valid until its next use.
    """
    if psi.ndim != 2 or psi.shape[1] != seg.m:
        raise ValueError(f"psi must be (roads, {seg.m}): the segment's phases, got shape {psi.shape}")
    roads = psi.shape[0]
    if buf is None:
        buf = Eq3Buffers(seg.split, seg.n_fft, roads)
    elif not buf.fits(seg, roads):
        raise ValueError(f"buffers for split {buf.split}, N {buf.n_fft}, {buf.capacity} roads do not fit "
                         f"split {seg.split}, N {seg.n_fft}, {roads} roads")  # fmt: skip
    m = seg.m
    if buf._m > m:
        buf.x[..., m : buf._m] = 0.0
    buf._m = m
    _coefficients(psi, seg.amps, seg.two_pi_n, seg.slope_w, seg.cos_end, seg.sin_end, seg.twiddle, buf.x, buf.ends)
    rows = roads + (-roads) % seg.pad  # whole vectors of rows (the padding rows' results are not read)
    ducc0.fft.c2c(buf.x[:rows], axes=(3,), forward=False, inorm=0, out=buf._out_view[:rows], nthreads=1)
    return buf.out[:, :, :roads], buf.ends[:roads]


def grid_values(seg: Eq3Segment, sums: NDArray[np.complex128], j: NDArray[np.int64],
                carrier: NDArray[np.complex128]) -> NDArray[np.float64]:  # fmt: skip
    """(2, len(j)): height and slope at grid indices ``j`` (any integers: Z is periodic)
    of one road's ``sums`` (N, 2), given exp(2 pi i n_s x_j) at those nodes."""
    out = np.empty((2, j.size))
    _grid_values(sums, np.ascontiguousarray(carrier), np.ascontiguousarray(j % seg.n_fft, dtype=np.int64), out)
    return out


def segment_nodes(seg: Eq3Segment, psi: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:  # fmt: skip
    """Nodes (x, y, dy/dx) of one eq. (3) realisation (phases ``psi``, (M,)) on [0, L], x from 0."""
    sums, ends = segment_sums(seg, psi[None, :])
    nodes = np.empty((3, seg.n_grid + 1))  # rows: x, y, dy/dx
    nodes[0] = seg.x_nodes
    nodes[1:, : seg.n_grid] = grid_values(seg, sums[:, :, 0], np.arange(seg.n_grid), seg.carrier)
    nodes[1:, seg.n_grid] = ends[0]
    return nodes[0], nodes[1], nodes[2]


def synthesise_segment(gd_n0: float, length: float, band: tuple[float, float], w: float, rng: np.random.Generator
                       ) -> tuple[Eq3Segment, NDArray[np.float64]]:  # fmt: skip
    """A segment's :class:`Eq3Segment` and its M phases drawn as ``rng.uniform(0, 2 pi, M)``
    (Shinozuka & Jan: independent, uniform in [0, 2 pi)); arguments already validated."""
    seg = eq3_segment(gd_n0, length, band, w)
    return seg, rng.uniform(0.0, 2.0 * np.pi, seg.m)


def eq3_direct(x: float, centres: NDArray[np.float64], amps: NDArray[np.float64],
               phases: NDArray[np.float64]) -> tuple[float, float]:  # fmt: skip
    """Height and slope of eq. (3) at one distance x, summed term by term (an independent check)."""
    arg = 2.0 * np.pi * centres * x + phases
    y = float(np.sum(amps * np.cos(arg)))  # eq. (3)
    dydx = float(-np.sum(amps * 2.0 * np.pi * centres * np.sin(arg)))  # d/dx of eq. (3)
    return y, dydx
