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
    LANES,
    N_DOF,
    N_FULL_STATE,
    N_SENSORS,
    OBS_BOUND,
    ROW_ROAD,
    ROW_X,
    V_F,
    V_R,
    V_S,
    V_T,
    X_F,
    X_R,
    X_S,
    X_T,
)


@nb.njit(inline="always")
def _clip_obs(x):  # pragma: no cover - compiled
    return min(max(x, -OBS_BOUND), OBS_BOUND)


@nb.njit(inline="always")
def _road_z(shared, own, mode, blk, d, k):  # pragma: no cover - compiled
    """Front road height of sample k of lane (blk, d): shared road or its own."""
    return shared[k, 0] if mode == 0 else own[blk, k, 0, d]


@nb.njit
def write_obs(B, d, c, obs, i):  # pragma: no cover - compiled
    """Observation of lane d (global lane i), all but the preview, into obs[i].

    Returns the number of entries written. (Kept free of the road tables: passing
    them costs ~30 ns a lane; the preview has its own function.)
    """
    W = LANES
    a, b = c[C_VEH + 7], c[C_VEH + 8]
    if c[C_FULL] > 0.0:
        for j in range(2 * N_DOF):
            obs[i, j] = _clip_obs(B[(ROW_X + j) * W + d])
        for j in range(4):
            obs[i, 2 * N_DOF + j] = _clip_obs(B[(ROW_ROAD + j) * W + d])
        return N_FULL_STATE
    acc_c, acc_s, acc_t = B[A_C * W + d], B[A_S * W + d], B[A_T * W + d]
    x_s, x_t, x_f, x_r = B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d]
    v_s, v_t, v_f, v_r = B[V_S * W + d], B[V_T * W + d], B[V_F * W + d], B[V_R * W + d]
    # multiplications by 1/scale: the divisions showed in the profile
    s = C_SENSOR_INV
    obs[i, 0] = _clip_obs(acc_c * c[s])
    obs[i, 1] = _clip_obs((acc_s - a * acc_t) * c[s + 1])
    obs[i, 2] = _clip_obs((acc_s + b * acc_t) * c[s + 2])
    obs[i, 3] = _clip_obs((x_s - a * x_t - x_f) * c[s + 3])
    obs[i, 4] = _clip_obs((x_s + b * x_t - x_r) * c[s + 4])
    obs[i, 5] = _clip_obs((v_s - a * v_t - v_f) * c[s + 5])
    obs[i, 6] = _clip_obs((v_s + b * v_t - v_r) * c[s + 6])
    obs[i, 7] = _clip_obs((v_s - a * v_t) * c[s + 7])
    obs[i, 8] = _clip_obs((v_s + b * v_t) * c[s + 8])
    obs[i, 9] = _clip_obs(B[A_F * W + d] * c[s + 9])
    obs[i, 10] = _clip_obs(B[A_R * W + d] * c[s + 10])
    return N_SENSORS


@nb.njit
def write_preview(B, blk, d, c, shared, own, mode, k, n_len, vdt, obs, i, n0):  # pragma: no cover
    """Preview heights of lane (blk, d) at sample k into obs[i, n0:].

    Entry j (1-based) is the road height (j/P) preview_distance ahead of the front
    wheel minus the height under it, linearly interpolated between the sampled front
    wheel heights (v dt apart) and held past the road's end.
    """
    W = LANES
    n_prev = int(c[C_NPREV])
    pscale = c[C_PREVIEW_INV]
    z_now = B[ROW_ROAD * W + d]
    last = n_len - 1
    step = c[C_DPREV] / n_prev / vdt  # samples of v dt between preview points
    for j in range(n_prev):
        pos = k + step * (j + 1)
        i0 = int(math.floor(pos))
        if i0 >= last:
            z = _road_z(shared, own, mode, blk, d, last)
        else:
            frac = pos - i0
            z = (1.0 - frac) * _road_z(shared, own, mode, blk, d, i0) + frac * _road_z(shared, own, mode, blk, d, i0 + 1)
        obs[i, n0 + j] = _clip_obs((z - z_now) * pscale)


@nb.njit(inline="always")
def observe(B, blk, d, c, shared, own, mode, k, n_len, vdt, obs, i):  # pragma: no cover - compiled
    """The whole observation of lane (blk, d) into obs[i]."""
    n0 = write_obs(B, d, c, obs, i)
    if c[C_NPREV] > 0.0:
        write_preview(B, blk, d, c, shared, own, mode, k, n_len, vdt, obs, i, n0)
