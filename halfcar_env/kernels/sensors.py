"""Compiled observation writers of the control driver: sensors, full state, road preview.

The entries and their order are :data:`layout.SENSOR_NAMES` and
:data:`layout.FULL_STATE_NAMES`; the scales come in the constant vector
(``C_SENSOR_INV``, ``C_PREVIEW_INV``, set from the env's observation tables), so no
scale is typed here. Sensors, with the attachment points of model.py (front
``z_s - a theta``, rear ``z_s + b theta``)::

    seat_acc              d2z_c/dt2
    body_acc_front/rear   d2/dt2 (z_s - a theta), d2/dt2 (z_s + b theta)
    deflection_front/rear z_s - a theta - z_tf,   z_s + b theta - z_tr
    deflection_rate_*     d/dt of the deflections
    body_velocity_*       d/dt (z_s - a theta), d/dt (z_s + b theta)
    wheel_acc_front/rear  d2z_tf/dt2, d2z_tr/dt2
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..util.numba_cache import cached_njit
from .layout import (
    A_C,
    A_F,
    A_R,
    A_S,
    A_T,
    C_DPREV,
    C_FULL,
    C_NPREV,
    C_PREVIEW_INV,
    C_SENSOR_INV,
    C_VEH,
    LANE_K,
    LANE_NLEN,
    LANE_ROAD,
    LANES,
    N_DOF,
    N_FULL_STATE,
    N_SENSORS,
    OBS_BOUND,
    ROW_ROAD,
    ROW_X,
    STEP_OBS,
    V_F,
    V_R,
    V_S,
    V_T,
    X_F,
    X_R,
    X_S,
    X_T,
)

# _inverse_scales unpacks the sensors' scales as an 11-tuple.
assert N_SENSORS == 11, "layout changed: update _inverse_scales"


@nb.njit(inline="always")
def _clip_obs(x):  # pragma: no cover - compiled
    return min(max(x, -OBS_BOUND), OBS_BOUND)


@nb.njit(inline="always")
def _road_z(shared, own, mode, blk, d, k):  # pragma: no cover - compiled
    """Front road height of sample k of lane (blk, d): shared road or its own."""
    return shared[k, 0] if mode == 0 else own[blk, k, 0, d]


@nb.njit(inline="always")
def _inverse_scales(c):  # pragma: no cover - compiled
    """The sensors' 1 / scale from the constant vector, as a tuple (read once per block)."""
    s = C_SENSOR_INV
    return (c[s], c[s + 1], c[s + 2], c[s + 3], c[s + 4], c[s + 5], c[s + 6], c[s + 7], c[s + 8], c[s + 9],
            c[s + 10])  # fmt: skip


@nb.njit(inline="always")
def _sensors(B, d, a, b, inv):  # pragma: no cover - compiled
    """The N_SENSORS entries of lane d (SENSOR_NAMES order), scaled and clipped."""
    W = LANES
    acc_c, acc_s, acc_t = B[A_C * W + d], B[A_S * W + d], B[A_T * W + d]
    x_s, x_t, x_f, x_r = B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d]
    v_s, v_t, v_f, v_r = B[V_S * W + d], B[V_T * W + d], B[V_F * W + d], B[V_R * W + d]
    # multiplications by 1/scale: the divisions showed in the profile
    return (_clip_obs(acc_c * inv[0]), _clip_obs((acc_s - a * acc_t) * inv[1]), _clip_obs((acc_s + b * acc_t) * inv[2]),
            _clip_obs((x_s - a * x_t - x_f) * inv[3]), _clip_obs((x_s + b * x_t - x_r) * inv[4]),
            _clip_obs((v_s - a * v_t - v_f) * inv[5]), _clip_obs((v_s + b * v_t - v_r) * inv[6]),
            _clip_obs((v_s - a * v_t) * inv[7]), _clip_obs((v_s + b * v_t) * inv[8]),
            _clip_obs(B[A_F * W + d] * inv[9]), _clip_obs(B[A_R * W + d] * inv[10]))  # fmt: skip


@nb.njit(inline="always")
def write_obs(B, d, c, obs, i):  # pragma: no cover - compiled
    """Observation of lane d (global lane i), all but the preview, into obs[i] (one lane:
    the reset; the step writes whole blocks, :func:`observe_block`).

    Returns the number of entries written. Inlined code compiles under its caller's flags
    (reset_lanes' strict IEEE here), so the same source serves both.
    """
    W = LANES
    if c[C_FULL] > 0.0:
        for j in range(2 * N_DOF):
            obs[i, j] = _clip_obs(B[(ROW_X + j) * W + d])
        for j in range(4):
            obs[i, 2 * N_DOF + j] = _clip_obs(B[(ROW_ROAD + j) * W + d])
        return N_FULL_STATE
    v = _sensors(B, d, c[C_VEH + 7], c[C_VEH + 8], _inverse_scales(c))
    for j in range(N_SENSORS):
        obs[i, j] = v[j]
    return N_SENSORS


@nb.njit(inline="always")
def observe_block(B, blk, lo, nv, c, shared, own, lanes, vdt, ptab, obs):  # pragma: no cover - compiled
    """The observations of the nv lanes of block B (global lanes lo ..) into obs[lo:lo + nv].

    The sensors are computed a row at a time into B's STEP_OBS rows (a lane loop over B
    alone: it vectorises), then copied to the lane-major obs, then the preview is added
    lane by lane. As one loop writing obs[i, j] directly (which may alias B, so nothing
    vectorised and every B value was reloaded after each store) the observation took a
    quarter of the default control step (measured). Inlined into the step, it compiles
    under the step's flags ('contract': a product and a sum may fuse; a 1300-step
    comparison with the lane-by-lane version gave the same bits in every config).
    """
    W = LANES
    if c[C_FULL] > 0.0:  # copies of state rows: lane by lane, as at a reset
        for d in range(nv):
            write_obs(B, d, c, obs, lo + d)
        n0 = N_FULL_STATE
    else:
        a, b, inv = c[C_VEH + 7], c[C_VEH + 8], _inverse_scales(c)
        for d in range(nv):
            v = _sensors(B, d, a, b, inv)
            for j in range(N_SENSORS):
                B[(STEP_OBS + j) * W + d] = v[j]
        for d in range(nv):
            for j in range(N_SENSORS):
                obs[lo + d, j] = B[(STEP_OBS + j) * W + d]
        n0 = N_SENSORS
    if c[C_NPREV] > 0.0:
        for d in range(nv):
            i = lo + d
            write_preview(B, blk, d, c, shared, own, lanes[i, LANE_ROAD], lanes[i, LANE_K], lanes[i, LANE_NLEN], vdt[i],
                          ptab, obs, i, n0)  # fmt: skip


@nb.njit(inline="always")
def write_preview(B, blk, d, c, shared, own, mode, k, n_len, vdt, ptab, obs, i, n0):  # pragma: no cover
    """Preview heights of lane (blk, d) at sample k into obs[i, n0:].

    Entry j (1-based) is the road height (j/P) preview_distance ahead of the front
    wheel minus the height under it, linearly interpolated between the sampled front
    wheel heights (v dt apart) and held past the road's end. Under a speed profile
    the samples are not evenly spaced in distance: ``ptab[k, j-1]`` is then the
    (fractional) sample at which the front wheel reaches that point (an empty
    ``ptab``: constant speed, ``k + j step``).
    """
    W = LANES
    n_prev = int(c[C_NPREV])
    pscale = c[C_PREVIEW_INV]
    z_now = B[ROW_ROAD * W + d]
    last = n_len - 1
    step = c[C_DPREV] / n_prev / vdt  # samples of v dt between preview points
    n_tab = ptab.shape[0]
    for j in range(n_prev):
        pos = ptab[min(k, n_tab - 1), j] if n_tab > 0 else k + step * (j + 1)
        i0 = int(math.floor(pos))
        if i0 >= last:
            z = _road_z(shared, own, mode, blk, d, last)
        else:
            frac = pos - i0
            z = (1.0 - frac) * _road_z(shared, own, mode, blk, d, i0) + frac * _road_z(shared, own, mode, blk, d, i0 + 1)
        obs[i, n0 + j] = _clip_obs((z - z_now) * pscale)


@nb.njit(inline="always")
def observe(B, blk, d, c, shared, own, mode, k, n_len, vdt, ptab, obs, i):  # pragma: no cover - compiled
    """The whole observation of lane (blk, d) into obs[i]."""
    n0 = write_obs(B, d, c, obs, i)
    if c[C_NPREV] > 0.0:
        write_preview(B, blk, d, c, shared, own, mode, k, n_len, vdt, ptab, obs, i, n0)


# ------------------------------------------------------------------ sensor noise

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_TWO_M53 = 2.0**-53


@nb.njit(inline="always")
def _splitmix64(x):  # pragma: no cover - compiled
    """SplitMix64's output function (Steele, Lea & Flood 2014): a bijective 64-bit mix."""
    z = x + _GOLDEN
    z = (z ^ (z >> np.uint64(30))) * _MIX1
    z = (z ^ (z >> np.uint64(27))) * _MIX2
    return z ^ (z >> np.uint64(31))


@nb.njit(inline="always")
def _normal(key, k, j):  # pragma: no cover - compiled
    """A standard normal draw that depends only on (key, sample k, entry j): Box-Muller on
    two counter-based uniforms, so a lane's noise is the same whichever batch it runs in."""
    base = _splitmix64(key ^ _splitmix64(np.uint64(k) * np.uint64(4096) + np.uint64(j)))
    h2 = _splitmix64(base)
    u1 = (np.float64(base >> np.uint64(11)) + 0.5) * _TWO_M53  # (0, 1): log is finite
    u2 = np.float64(h2 >> np.uint64(11)) * _TWO_M53
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@cached_njit()
def perturb(obs, ks, keys, bias, noise):  # pragma: no cover - compiled
    """Add sensor bias and white Gaussian noise to observations, in place.

    Row m of ``obs`` belongs to a lane at sample ``ks[m]`` with noise key ``keys[m]``
    (uint64, drawn at reset) and bias ``bias[m]`` (obs units, held over the episode);
    entry j gets ``bias[m, j] + noise * N(0, 1)`` (obs units, i.e. relative to the
    entry's scale), then the +-OBS_BOUND clip again.
    """
    for m in range(obs.shape[0]):
        for j in range(obs.shape[1]):
            x = obs[m, j] + bias[m, j]
            if noise > 0.0:
                x += noise * _normal(keys[m], ks[m], j)
            obs[m, j] = _clip_obs(x)


def preview_table(x_front: NDArray[np.float64], distance: float, points: int) -> NDArray[np.float64]:
    """(n, points): the fractional sample at which the front wheel, at sample k at
    ``x_front[k]``, reaches each preview point ``x_front[k] + distance j / points``.

    For speed profiles (kernels/sensors.py ``write_preview``); past the last sample the
    index is ``n`` (the kernel holds the road's end height there).
    """
    n = x_front.size
    ahead = x_front[:, None] + distance * np.arange(1, points + 1) / points
    pos = np.interp(ahead, x_front, np.arange(n, dtype=np.float64), right=math.inf)
    return np.ascontiguousarray(np.minimum(pos, float(n)))
