"""``numpy.random.default_rng(seed).uniform(low, high, m)`` for many integer seeds, compiled.

Building a Generator costs ~15-25 us a seed (SeedSequence, PCG64 and Generator
objects, all under the GIL): more than the rest of a road's phases. This module runs
the same algorithms in one nogil numba kernel and gives the same doubles bit for bit
(tests/test_pcg64.py checks thousands of seeds, small and large, against numpy):

* ``SeedSequence(seed)``: the seed's 32-bit words (little-endian, ``[0]`` for 0) are
  hashed into a 4-word pool (``mix_entropy``), which ``generate_state(4, uint64)``
  expands into 8 words, read as 4 little-endian uint64 (numpy/random/bit_generator.pyx);
* ``PCG64``: ``pcg_setseq_128_srandom_r(state = w0:w1, seq = w2:w3)``, then per draw
  the 128-bit LCG step s <- s a + inc and the XSL-RR output
  rotr64(hi(s) ^ lo(s), s >> 122) (numpy/random/src/pcg64/pcg64.h);
* ``uniform``: low + (high - low) (next64 >> 11) 2^-53 (distributions.c).

The 128-bit products are formed from 32-bit halves in uint64 arithmetic (numba has
no 128-bit integer). Every constant is a ``np.uint64``: numba types uint64 mixed with
a signed literal as float64.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np
from numpy.typing import NDArray

from .numba_cache import cached_njit

__all__ = ["seed_words", "uniform_streams"]

_U = np.uint64
_M32 = _U(0xFFFFFFFF)
_INIT_A, _MULT_A = _U(0x43B0D7E5), _U(0x931E8875)
_INIT_B, _MULT_B = _U(0x8B51F9DD), _U(0x58F38DED)
_MIX_L, _MIX_R = _U(0xCA01F9DD), _U(0x4973F715)
_POOL = 4
_MUL_HI, _MUL_LO = _U(2549297995355413924), _U(4865540595714422341)  # PCG_DEFAULT_MULTIPLIER_128


def seed_words(seeds: Sequence[int]) -> tuple[NDArray[np.uint64], NDArray[np.int64]]:
    """(words (n, w), counts (n,)): each seed's 32-bit words, as SeedSequence coerces an int.

    ValueError for anything but an int >= 0.
    """
    if all(type(seed) is int for seed in seeds):  # plain ints (a vector env's resets): split at once
        try:
            values = np.array(seeds, dtype=np.uint64)  # OverflowError for a negative int or one >= 2**64
        except OverflowError:
            pass  # the loop below says which seed is wrong, or splits the wide ones
        else:
            high = values >> 32
            wide = bool(high.any())
            split = np.empty((values.size, 2 if wide else 1), dtype=np.uint64)
            split[:, 0] = values & 0xFFFFFFFF
            if wide:
                split[:, 1] = high
            return split, np.where(high > 0, 2, 1).astype(np.int64)
    lists = []
    for seed in seeds:
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seeds must be ints >= 0, got {seed!r}")
        x = int(seed)
        words = [0] if x == 0 else []
        while x > 0:
            words.append(x & 0xFFFFFFFF)
            x >>= 32
        lists.append(words)
    width = max((len(w) for w in lists), default=1)
    out = np.zeros((len(lists), width), dtype=np.uint64)
    for i, w in enumerate(lists):
        out[i, : len(w)] = w
    return out, np.array([len(w) for w in lists], dtype=np.int64)


@nb.njit(inline="always")
def _hashmix(value, hc):  # pragma: no cover - compiled
    value ^= hc
    hc = (hc * _MULT_A) & _M32
    value = (value * hc) & _M32
    return value ^ (value >> _U(16)), hc


@nb.njit(inline="always")
def _mix(x, y):  # pragma: no cover - compiled
    r = (_MIX_L * x - _MIX_R * y) & _M32
    return r ^ (r >> _U(16))


@nb.njit(inline="always")
def _mul64(a, b):  # pragma: no cover - compiled
    """The 128-bit product of two uint64 as (hi, lo)."""
    a0, a1, b0, b1 = a & _M32, a >> _U(32), b & _M32, b >> _U(32)
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> _U(32)) + (p01 & _M32) + (p10 & _M32)
    return p11 + (p01 >> _U(32)) + (p10 >> _U(32)) + (mid >> _U(32)), (p00 & _M32) | (mid << _U(32))


@nb.njit(inline="always")
def _step(sh, sl, ih, il):  # pragma: no cover - compiled
    """s <- s * PCG_DEFAULT_MULTIPLIER_128 + inc (mod 2^128)."""
    hi, lo = _mul64(sl, _MUL_LO)
    hi = hi + sl * _MUL_HI + sh * _MUL_LO
    lo2 = lo + il
    return hi + ih + (_U(1) if lo2 < lo else _U(0)), lo2


@nb.njit(inline="always")
def _pcg64_state(words, count):  # pragma: no cover - compiled
    """PCG64(SeedSequence(seed)) state and increment, each as (hi, lo)."""
    pool = np.zeros(_POOL, dtype=np.uint64)
    hc = _INIT_A
    for i in range(_POOL):
        pool[i], hc = _hashmix(words[i] if i < count else _U(0), hc)
    for i_src in range(_POOL):
        for i_dst in range(_POOL):
            if i_src != i_dst:
                h, hc = _hashmix(pool[i_src], hc)
                pool[i_dst] = _mix(pool[i_dst], h)
    for i_src in range(_POOL, count):
        for i_dst in range(_POOL):
            h, hc = _hashmix(words[i_src], hc)
            pool[i_dst] = _mix(pool[i_dst], h)
    state = np.zeros(8, dtype=np.uint64)  # generate_state(4, uint64): 8 words
    hb = _INIT_B
    for i in range(8):
        v = pool[i % _POOL] ^ hb
        hb = (hb * _MULT_B) & _M32
        v = (v * hb) & _M32
        state[i] = v ^ (v >> _U(16))
    s_hi, s_lo = state[0] | (state[1] << _U(32)), state[2] | (state[3] << _U(32))
    q_hi, q_lo = state[4] | (state[5] << _U(32)), state[6] | (state[7] << _U(32))
    ih, il = (q_hi << _U(1)) | (q_lo >> _U(63)), (q_lo << _U(1)) | _U(1)  # inc = (seq << 1) | 1
    sh, sl = _step(_U(0), _U(0), ih, il)
    lo = sl + s_lo
    sh, sl = sh + s_hi + (_U(1) if lo < sl else _U(0)), lo  # state += initstate
    sh, sl = _step(sh, sl, ih, il)
    return sh, sl, ih, il


@cached_njit(nogil=True)
def _uniform_streams(words, counts, low, span, out):  # pragma: no cover - compiled
    """Four streams in lockstep: their LCG steps are independent (the latency of one chain
    of 128-bit products would idle the multiplier)."""
    n = out.shape[0]
    st = np.zeros((4, 4), dtype=np.uint64)  # per stream: state hi, lo, inc hi, lo
    for r0 in range(0, n, 4):
        lanes = min(4, n - r0)
        for i in range(lanes):
            st[i, 0], st[i, 1], st[i, 2], st[i, 3] = _pcg64_state(words[r0 + i], counts[r0 + i])
        for k in range(out.shape[1]):
            for i in range(lanes):
                sh, sl = _step(st[i, 0], st[i, 1], st[i, 2], st[i, 3])
                st[i, 0], st[i, 1] = sh, sl
                x = sh ^ sl
                rot = sh >> _U(58)
                x = (x >> rot) | (x << ((_U(64) - rot) & _U(63)))
                u = np.float64(np.int64(x >> _U(11))) * (1.0 / 9007199254740992.0)  # < 2^53: exact as int64
                out[r0 + i, k] = low + span * u


def uniform_streams(words: NDArray[np.uint64], counts: NDArray[np.int64], low: float, high: float,
                    out: NDArray[np.float64]) -> NDArray[np.float64]:  # fmt: skip
    """out[r] = ``default_rng(seed_r).uniform(low, high, out.shape[1])`` for the seeds of
    :func:`seed_words` (releases the GIL)."""
    _uniform_streams(words, counts, float(low), float(high) - float(low), out)
    return out
