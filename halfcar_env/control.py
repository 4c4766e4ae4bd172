"""Control-interval driver: N half cars, each on its own road, under actuator commands.

Physics side of the Gymnasium environment (no gymnasium import), in the style of
Gymnasium's ``envs/phys2d/cartpole.py``: compiled pure functions over explicit
arrays. :class:`halfcar_env.lanes.LaneBatch` owns those arrays, so the single env and
the native vector env share one code path (and so step for step the same numbers).

One *control step* advances every lane by ``n_sub`` Newmark substeps of ``dt``
through :func:`halfcar_env.newmark._lane_step`, the one Newmark update of the
package (no second copy of the dynamics), holding the commanded action:

* **active**: forces ``u_f, u_r`` [N] between body and wheels; a positive force
  extends the suspension and enters eq. (9) as ``u e_front`` / ``u e_rear``
  (model.py). A first-order lag ``F_{k+1} = F_cmd + (F_k - F_cmd) exp(-dt/lag)``
  models the actuator bandwidth (lag 0: the force follows the command at once).
* **semi-active**: the front/rear damper coefficients ``c_f, c_r`` [N s/m] replace
  the passive dampers, clipped to ``[c_min, c_max]`` (a linear damper with c >= 0
  only dissipates). The same lag acts on the coefficient. Changing C changes
  ``K_hat = K + a1 C + a0 M``; since only two rank-one terms change,
  ``K_hat(c) = K_hat0 + a1 (dc_f e_f e_f^T + dc_r e_r e_r^T)`` and its inverse is a
  rank-2 Woodbury update of the passive ``K_hat0^-1`` (exact, ~100 flops, branch
  free; tested against ``numpy.linalg.inv``). It is recomputed at the first
  substep of every interval, and at every substep when the lag is positive.
* ``actuator_delay`` [control steps]: the command applied is the action of that many
  steps earlier (a ring buffer per lane); before it arrives the actuator holds its
  reset command (0 N; the passive damping, clipped, when semi-active).

Road inputs come from float32 tables (see lanes.py for the storage and its memory).

Per interval the driver accumulates the means of seat acceleration^2, front/rear
tire deflection^2 (the signals of eqs. 22-24), actuator power and effort, and
counts suspension-travel-limit hits and tire lift-offs (static + dynamic tire force
< 0; static loads from :attr:`VehicleParams.static_wheel_loads`). The observation
and the reward terms are produced in the same compiled call.

Lanes live in blocks of :data:`newmark.LANES` (= 16) in a flat per-block buffer
whose first 40 rows are newmark's layout; the rows below extend it. The block loop
is a ``prange`` (both cores for large N); N <= 64 uses a serial build of the same
code, because waking the thread pool costs more than a few blocks of work, and
larger N picks whichever build has been faster lately (``LaneBatch._choose``).

Determinism. The block function allows FMA contraction but no reassociation
(fastmath={'contract'}): a lane then gets the same bits whether LLVM vectorises its
loop or runs the scalar remainder, so the serial and parallel builds, a single env
and lane i of a vector env all agree bit for bit (tested). 'contract' alone is
~15 % faster per substep than strict IEEE; full fast-math ('reassoc') gained
nothing measurable on top and let each build reorder differently (measured: 1e-9
drifts between builds within 100 steps).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Final

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import newmark
from .newmark import LANES, ROW_DAMP, ROW_KINV, ROWS, _lane_step
from .params import VehicleParams

__all__ = [
    "ACTUATORS",
    "FULL_STATE_NAMES",
    "OBSERVATIONS",
    "OBS_BOUND",
    "OUT",
    "VEC",
    "REWARD_SCALES",
    "SENSOR_NAMES",
    "SENSOR_SCALES",
    "SENSOR_UNITS",
    "kernel_constants",
    "observation_layout",
    "reward_terms",
]

_FASTMATH = newmark._FASTMATH

ACTUATORS: Final[tuple[str, ...]] = ("active", "semi_active")
OBSERVATIONS: Final[tuple[str, ...]] = ("sensors", "full_state")

# ------------------------------------------------------------------ block rows
# newmark's rows 0..39 (state, K_hat^-1, dampers, forces, sums), then ours.
R_CMD: Final[int] = ROWS  # 2: delayed command of this interval ([N] or [N s/m])
R_ACT: Final[int] = ROWS + 2  # 2: applied force / damping (the lag filter's state)
R_K0: Final[int] = ROWS + 4  # 15: passive K_hat^-1, base of the semi-active update
R_C0: Final[int] = R_K0 + 15  # 2: passive c_f, c_r
R_ROAD: Final[int] = R_C0 + 2  # 4: current z_Rf, zd_Rf, z_Rr, zd_Rr
R_ACC: Final[int] = R_ROAD + 4  # 7: interval sums (see _ACC_*)
R_EP: Final[int] = R_ACC + 7  # 2: episode counts (travel-limit hits, lift-offs)
CROWS: Final[int] = R_EP + 2
_N_ACC = 7  # acc^2, e_f^2, e_r^2, power, effort, hits, lift-offs

# Columns of a lane's integer bookkeeping row.
L_ROAD, L_K, L_NLEN = 0, 1, 2
_N_LANE_INTS = 3

# ------------------------------------------------------------------ outputs
#: Rows of the (N_OUT, n) float64 per-lane scalars of :meth:`LaneBatch.step`.
OUT: Final[dict[str, int]] = {
    "reward": 0,
    "r_seat_acc": 1,
    "r_tire_front": 2,
    "r_tire_rear": 3,
    "r_effort": 4,
    "mean_acc2": 5,  # [m^2/s^4] interval mean of the seat acceleration^2
    "mean_tire_front2": 6,  # [m^2]
    "mean_tire_rear2": 7,  # [m^2]
    "mean_power": 8,  # [W] mean mechanical power the actuators put into the car
    "hits": 9,  # travel-limit hits in this interval (samples x suspensions)
    "liftoffs": 10,  # tire lift-offs in this interval (samples x tires)
    "episode_hits": 11,
    "episode_liftoffs": 12,
    "t": 13,  # [s] time at the end of the interval
    "truncated": 14,  # 1.0: fewer than n_sub road samples remain
    "terminated": 15,  # 1.0: terminate_on_limit and a hit or lift-off this interval
}
N_OUT: Final[int] = 16
#: Columns of the (n, N_VEC) float64 per-lane vectors of :meth:`LaneBatch.step`.
VEC: Final[dict[str, slice]] = {
    "reward_vector": slice(0, 3),  # -[<acc^2>, <e_f^2>, <e_r^2>] (SI)
    "force": slice(3, 5),  # [N] applied actuator / controlled-damper forces, end of interval
    "damping": slice(5, 7),  # [N s/m] front/rear damping in use (active: the passive c_f, c_r)
    "state": slice(7, 17),  # z [m, m, rad, m, m], dz/dt
}
N_VEC: Final[int] = 17

# ------------------------------------------------------------------ observations
#: Sensor observation entries (``observation="sensors"``), in order.
SENSOR_NAMES: Final[tuple[str, ...]] = (
    "seat_acc",
    "body_acc_front",
    "body_acc_rear",
    "deflection_front",
    "deflection_rear",
    "deflection_rate_front",
    "deflection_rate_rear",
    "body_velocity_front",
    "body_velocity_rear",
    "wheel_acc_front",
    "wheel_acc_rear",
)
SENSOR_UNITS: Final[tuple[str, ...]] = (
    "m/s^2", "m/s^2", "m/s^2", "m", "m", "m/s", "m/s", "m/s", "m/s", "m/s^2", "m/s^2",
)  # fmt: skip
#: Divisors making each sensor O(1) on the paper's road (RMS of the passive centre
#: design: seat 0.7 m/s^2, deflections 5-7 mm, rates 0.09 m/s, wheels 7 m/s^2).
SENSOR_SCALES: Final[tuple[float, ...]] = (1.0, 1.0, 1.0, 0.01, 0.01, 0.1, 0.1, 0.1, 0.1, 10.0, 10.0)
#: Divisor of the preview heights in the sensor observation [m].
PREVIEW_SCALE: Final[float] = 0.01
#: ``observation="full_state"`` entries before the preview (SI units, unscaled).
FULL_STATE_NAMES: Final[tuple[str, ...]] = (
    "z_c", "z_s", "theta_s", "z_tf", "z_tr", "dz_c", "dz_s", "dtheta_s", "dz_tf", "dz_tr",
    "z_Rf", "dz_Rf", "z_Rr", "dz_Rr",
)  # fmt: skip
FULL_STATE_UNITS: Final[tuple[str, ...]] = (
    "m", "m", "rad", "m", "m", "m/s", "m/s", "rad/s", "m/s", "m/s", "m", "m/s", "m", "m/s",
)  # fmt: skip
#: Observations are clipped to +-OBS_BOUND (a finite Box; reached only by a runaway).
OBS_BOUND: Final[float] = 1.0e3

#: Normalisers of the reward terms: seat acceleration [m/s^2], tire deflections [m].
REWARD_SCALES: Final[dict[str, float]] = {"seat_acc": 1.0, "tire_front": 0.005, "tire_rear": 0.005}

# ------------------------------------------------------------------ constants
# Layout of the float64 constant vector the kernels read once into locals.
_C_VEH = 0  # 10: newmark.vehicle_constants order
_C_NM = 10  # 8: a0..a7
(_C_KTF, _C_KTR, _C_LF, _C_LR, _C_NSUB, _C_SEMI, _C_ETA, _C_FMAX, _C_CMIN, _C_CMAX, _C_LIM,
 _C_FULL, _C_NPREV, _C_DPREV, _C_TERM, _C_WACC, _C_WF, _C_WR, _C_WU, _C_DT) = range(18, 38)  # fmt: skip
N_CONST: Final[int] = 38


def kernel_constants(
    params: VehicleParams,
    *,
    dt: float,
    n_sub: int,
    actuator: str,
    max_force: float,
    c_min: float,
    c_max: float,
    actuator_lag: float,
    travel_limit: float,
    observation: str,
    preview_distance: float,
    preview_points: int,
    terminate_on_limit: bool,
    weights: Sequence[float],
) -> NDArray[np.float64]:
    """The constant vector of the control kernels (validated by the caller).

    ``weights`` = (seat_acc, tire_front, tire_rear, effort) reward weights.
    """
    c = np.zeros(N_CONST)
    c[_C_VEH:_C_VEH + 10] = newmark.vehicle_constants(params)
    c[_C_NM:_C_NM + 8] = newmark.newmark_constants(dt)
    c[_C_KTF], c[_C_KTR] = params.k_tf, params.k_tr
    c[_C_LF], c[_C_LR] = params.static_wheel_loads
    c[_C_NSUB] = n_sub
    c[_C_SEMI] = 1.0 if actuator == "semi_active" else 0.0
    # exp(-dt/lag) of the first-order lag; 0 makes the update F = F_cmd exactly.
    c[_C_ETA] = math.exp(-dt / actuator_lag) if actuator_lag > 0.0 else 0.0
    c[_C_FMAX], c[_C_CMIN], c[_C_CMAX] = max_force, c_min, c_max
    c[_C_LIM] = travel_limit
    c[_C_FULL] = 1.0 if observation == "full_state" else 0.0
    c[_C_NPREV] = preview_points if preview_distance > 0.0 else 0
    c[_C_DPREV] = preview_distance
    c[_C_TERM] = 1.0 if terminate_on_limit else 0.0
    c[_C_WACC:_C_WU + 1] = weights
    c[_C_DT] = dt
    return c


def observation_layout(observation: str, n_preview: int) -> tuple[tuple[str, ...], NDArray[np.float64]]:
    """Names and scales (obs = physical / scale) of every observation entry."""
    if observation == "sensors":
        names = SENSOR_NAMES
        scales = list(SENSOR_SCALES)
        pscale = PREVIEW_SCALE
    else:
        names = FULL_STATE_NAMES
        scales = [1.0] * len(FULL_STATE_NAMES)
        pscale = 1.0
    names = names + tuple(f"preview_{j + 1}" for j in range(n_preview))
    return names, np.array(scales + [pscale] * n_preview)


def reward_terms(
    mean_acc2: ArrayLike, mean_tire_front2: ArrayLike, mean_tire_rear2: ArrayLike,
    mean_effort: ArrayLike, weights: Sequence[float], max_force: float,
) -> NDArray[np.float64]:  # fmt: skip
    """The four weighted reward terms (all <= 0), stacked on the last axis.

    ``-w (mean acc^2 / (1 m/s^2)^2)``, ``-w (mean defl^2 / (0.005 m)^2)`` front and
    rear, ``-w mean(u^2) / max_force^2`` (u: the two actuator forces, averaged).
    The kernel computes the same (to rounding) from :func:`_reward_factors`; this is
    the reference.
    """
    w = [float(x) for x in weights]
    return np.stack(
        [
            -w[0] * np.asarray(mean_acc2) / REWARD_SCALES["seat_acc"] ** 2,
            -w[1] * np.asarray(mean_tire_front2) / REWARD_SCALES["tire_front"] ** 2,
            -w[2] * np.asarray(mean_tire_rear2) / REWARD_SCALES["tire_rear"] ** 2,
            -w[3] * np.asarray(mean_effort) / max_force**2,
        ],
        axis=-1,
    )


# ------------------------------------------------------------------ compiled lane parts


@nb.njit(inline="always", fastmath=_FASTMATH)
def _woodbury(B, d, a, b, a1):  # pragma: no cover - compiled
    """K_hat^-1 of lane d for its current c_f, c_r: rank-2 update of the passive one.

    K_hat(c) = K_hat0 + U D U^T, U = [e_f, e_r], D = a1 diag(c_f - c0_f, c_r - c0_r);
    K_hat^-1 = K0^-1 - Y Z Y^T with Y = K0^-1 U, G = U^T Y and Z = (I + D G)^-1 D
    (symmetric 2x2). det(I + D G) = det K_hat / det K_hat0 > 0 for c >= 0.
    """
    W = LANES
    K = R_K0 * W + d
    k00, k01, k02, k03, k04 = B[K], B[K + W], B[K + 2 * W], B[K + 3 * W], B[K + 4 * W]
    k11, k12, k13, k14 = B[K + 5 * W], B[K + 6 * W], B[K + 7 * W], B[K + 8 * W]
    k22, k23, k24 = B[K + 9 * W], B[K + 10 * W], B[K + 11 * W]
    k33, k34, k44 = B[K + 12 * W], B[K + 13 * W], B[K + 14 * W]
    df = a1 * (B[(ROW_DAMP + 1) * W + d] - B[R_C0 * W + d])
    dr = a1 * (B[(ROW_DAMP + 2) * W + d] - B[(R_C0 + 1) * W + d])
    # Y = K0^-1 e_f, K0^-1 e_r with e_f = [0, 1, -a, -1, 0], e_r = [0, 1, b, 0, -1]
    f0 = k01 - a * k02 - k03
    f1 = k11 - a * k12 - k13
    f2 = k12 - a * k22 - k23
    f3 = k13 - a * k23 - k33
    f4 = k14 - a * k24 - k34
    r0 = k01 + b * k02 - k04
    r1 = k11 + b * k12 - k14
    r2 = k12 + b * k22 - k24
    r3 = k13 + b * k23 - k34
    r4 = k14 + b * k24 - k44
    g_ff = f1 - a * f2 - f3
    g_fr = r1 - a * r2 - r3
    g_rr = r1 + b * r2 - r4
    det = (1.0 + df * g_ff) * (1.0 + dr * g_rr) - df * dr * g_fr * g_fr
    inv = 1.0 / det
    z_ff = df * (1.0 + dr * g_rr) * inv
    z_fr = -df * dr * g_fr * inv
    z_rr = dr * (1.0 + df * g_ff) * inv
    # (Y Z)_i = [f_i z_ff + r_i z_fr, f_i z_fr + r_i z_rr]; K_ij -= (Y Z)_i . Y_j
    p0, q0 = f0 * z_ff + r0 * z_fr, f0 * z_fr + r0 * z_rr
    p1, q1 = f1 * z_ff + r1 * z_fr, f1 * z_fr + r1 * z_rr
    p2, q2 = f2 * z_ff + r2 * z_fr, f2 * z_fr + r2 * z_rr
    p3, q3 = f3 * z_ff + r3 * z_fr, f3 * z_fr + r3 * z_rr
    p4, q4 = f4 * z_ff + r4 * z_fr, f4 * z_fr + r4 * z_rr
    O = ROW_KINV * W + d
    B[O] = k00 - (p0 * f0 + q0 * r0)
    B[O + W] = k01 - (p0 * f1 + q0 * r1)
    B[O + 2 * W] = k02 - (p0 * f2 + q0 * r2)
    B[O + 3 * W] = k03 - (p0 * f3 + q0 * r3)
    B[O + 4 * W] = k04 - (p0 * f4 + q0 * r4)
    B[O + 5 * W] = k11 - (p1 * f1 + q1 * r1)
    B[O + 6 * W] = k12 - (p1 * f2 + q1 * r2)
    B[O + 7 * W] = k13 - (p1 * f3 + q1 * r3)
    B[O + 8 * W] = k14 - (p1 * f4 + q1 * r4)
    B[O + 9 * W] = k22 - (p2 * f2 + q2 * r2)
    B[O + 10 * W] = k23 - (p2 * f3 + q2 * r3)
    B[O + 11 * W] = k24 - (p2 * f4 + q2 * r4)
    B[O + 12 * W] = k33 - (p3 * f3 + q3 * r3)
    B[O + 13 * W] = k34 - (p3 * f4 + q3 * r4)
    B[O + 14 * W] = k44 - (p4 * f4 + q4 * r4)


@nb.njit(inline="always", fastmath=_FASTMATH)
def _accumulate(B, d, veh, kt, u_f, u_r, lim):  # pragma: no cover - compiled
    """Add the post-substep sample of lane d to the interval sums."""
    W = LANES
    a, b = veh[7], veh[8]
    c_tf, c_tr = veh[5], veh[6]
    k_tf, k_tr, load_f, load_r = kt
    x_s, x_t, x_f, x_r = B[1 * W + d], B[2 * W + d], B[3 * W + d], B[4 * W + d]
    v_s, v_t, v_f, v_r = B[6 * W + d], B[7 * W + d], B[8 * W + d], B[9 * W + d]
    acc = B[10 * W + d]
    z_f, zd_f = B[R_ROAD * W + d], B[(R_ROAD + 1) * W + d]
    z_r, zd_r = B[(R_ROAD + 2) * W + d], B[(R_ROAD + 3) * W + d]
    e_f = x_f - z_f  # tire deflections: the signals of eqs. (23)-(24)
    e_r = x_r - z_r
    rate_f = v_s - a * v_t - v_f
    rate_r = v_s + b * v_t - v_r
    defl_f = x_s - a * x_t - x_f
    defl_r = x_s + b * x_t - x_r
    tire_f = load_f + k_tf * (z_f - x_f) + c_tf * (zd_f - v_f)  # total tire force
    tire_r = load_r + k_tr * (z_r - x_r) + c_tr * (zd_r - v_r)
    A = R_ACC * W + d
    B[A] += acc * acc
    B[A + W] += e_f * e_f
    B[A + 2 * W] += e_r * e_r
    B[A + 3 * W] += u_f * rate_f + u_r * rate_r
    B[A + 4 * W] += 0.5 * (u_f * u_f + u_r * u_r)
    B[A + 5 * W] += (1.0 if abs(defl_f) > lim else 0.0) + (1.0 if abs(defl_r) > lim else 0.0)
    B[A + 6 * W] += (1.0 if tire_f < 0.0 else 0.0) + (1.0 if tire_r < 0.0 else 0.0)


@nb.njit(inline="always")
def _reward_factors(w_acc, w_f, w_r, w_u, fmax):  # pragma: no cover - compiled
    """Weights over the squared normalisers of :func:`reward_terms` (once per block:
    per-lane divisions showed in the profile)."""
    return w_acc / (1.0 * 1.0), w_f / (0.005 * 0.005), w_r / (0.005 * 0.005), w_u / (fmax * fmax)


@nb.njit(inline="always")
def _clip_obs(x):  # pragma: no cover - compiled
    return min(max(x, -OBS_BOUND), OBS_BOUND)


@nb.njit(inline="always")
def _road_z(shared, own, mode, blk, d, k):  # pragma: no cover - compiled
    """Front road height of sample k of lane (blk, d): shared road or its own."""
    return shared[k, 0] if mode == 0 else own[blk, k, 0, d]


@nb.njit
def _write_obs(B, d, c, obs, i):  # pragma: no cover - compiled
    """Observation of lane d (global lane i), all but the preview, into obs[i].

    Returns the number of entries written. (Kept free of the road tables: passing
    them costs ~30 ns a lane; the preview has its own function.)
    """
    W = LANES
    a, b = c[_C_VEH + 7], c[_C_VEH + 8]
    if c[_C_FULL] > 0.0:
        for j in range(10):
            obs[i, j] = _clip_obs(B[j * W + d])
        for j in range(4):
            obs[i, 10 + j] = _clip_obs(B[(R_ROAD + j) * W + d])
        return 14
    acc_c, acc_s, acc_t = B[10 * W + d], B[11 * W + d], B[12 * W + d]
    x_s, x_t, x_f, x_r = B[1 * W + d], B[2 * W + d], B[3 * W + d], B[4 * W + d]
    v_s, v_t, v_f, v_r = B[6 * W + d], B[7 * W + d], B[8 * W + d], B[9 * W + d]
    # sensors / SENSOR_SCALES (the table in the env docstring); multiplications by
    # 1/scale because the divisions showed in the profile
    obs[i, 0] = _clip_obs(acc_c)
    obs[i, 1] = _clip_obs(acc_s - a * acc_t)
    obs[i, 2] = _clip_obs(acc_s + b * acc_t)
    obs[i, 3] = _clip_obs((x_s - a * x_t - x_f) * 100.0)
    obs[i, 4] = _clip_obs((x_s + b * x_t - x_r) * 100.0)
    obs[i, 5] = _clip_obs((v_s - a * v_t - v_f) * 10.0)
    obs[i, 6] = _clip_obs((v_s + b * v_t - v_r) * 10.0)
    obs[i, 7] = _clip_obs((v_s - a * v_t) * 10.0)
    obs[i, 8] = _clip_obs((v_s + b * v_t) * 10.0)
    obs[i, 9] = _clip_obs(B[13 * W + d] * 0.1)
    obs[i, 10] = _clip_obs(B[14 * W + d] * 0.1)
    return 11


@nb.njit
def _write_preview(B, blk, d, c, shared, own, mode, k, n_len, vdt, obs, i, n0):  # pragma: no cover
    """Preview heights of lane (blk, d) at sample k into obs[i, n0:]."""
    W = LANES
    n_prev = int(c[_C_NPREV])
    pscale = 1.0 if c[_C_FULL] > 0.0 else 1.0 / PREVIEW_SCALE
    z_now = B[R_ROAD * W + d]
    last = n_len - 1
    step = c[_C_DPREV] / n_prev / vdt  # samples of v dt between preview points
    for j in range(n_prev):
        # distance (j+1) D / P ahead; linear interpolation of the sampled front-wheel
        # heights, held past the road's end
        pos = k + step * (j + 1)
        i0 = int(math.floor(pos))
        if i0 >= last:
            z = _road_z(shared, own, mode, blk, d, last)
        else:
            frac = pos - i0
            z = (1.0 - frac) * _road_z(shared, own, mode, blk, d, i0) + frac * _road_z(shared, own, mode, blk, d, i0 + 1)
        obs[i, n0 + j] = _clip_obs((z - z_now) * pscale)


@nb.njit(fastmath={"contract"})
def _block(B, blk, c, shared, own, lanes, vdt, actions, queue, slot_w, slot_r, obs, out, vec):  # pragma: no cover
    """One lane block through one control interval (the body of the prange)."""
    W = LANES
    n_lanes = lanes.shape[0]
    lo = blk * W
    nv = min(W, n_lanes - lo)
    veh = (c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7], c[8], c[9])
    nm = (c[10], c[11], c[12], c[13], c[14], c[15], c[16], c[17])
    kt = (c[_C_KTF], c[_C_KTR], c[_C_LF], c[_C_LR])
    a, b = c[7], c[8]
    k_tf, k_tr, c_tf, c_tr = c[_C_KTF], c[_C_KTR], c[5], c[6]
    a1 = c[11]
    n_sub = int(c[_C_NSUB])
    semi = c[_C_SEMI] > 0.0
    eta = c[_C_ETA]
    fmax, cmin, cmax, lim = c[_C_FMAX], c[_C_CMIN], c[_C_CMAX], c[_C_LIM]

    # Commands: clip to [-1, 1], map, push through the delay line.
    for d in range(nv):
        i = lo + d
        for j in range(2):
            u = min(max(actions[i, j], -1.0), 1.0)
            if semi:
                queue[i, slot_w, j] = cmin + 0.5 * (u + 1.0) * (cmax - cmin)
            else:
                queue[i, slot_w, j] = u * fmax
            B[(R_CMD + j) * W + d] = queue[i, slot_r, j]
    for r in range(R_ACC, R_ACC + _N_ACC):
        for d in range(nv):
            B[r * W + d] = 0.0

    # Road tables as flat float32 vectors: shared (cap, 4) -> k 4 + j; own (blocks,
    # cap, 4, W) -> ((blk cap + k) 4 + j) W + d, so the lanes of a block sit side by side.
    sh = shared.reshape(-1)
    ow = own.reshape(-1)
    cap = own.shape[1]
    # A block whose lanes are all on the shared road, or all on their own roads, at
    # the same sample (the usual case: episodes in step) reads each substep's
    # inputs as one broadcast or one contiguous run of W floats per channel.
    mode0, k0, last0 = lanes[lo, L_ROAD], lanes[lo, L_K], lanes[lo, L_NLEN] - 1
    sync = True
    for d in range(1, nv):
        i = lo + d
        if lanes[i, L_ROAD] != mode0 or lanes[i, L_K] != k0 or lanes[i, L_NLEN] - 1 != last0:
            sync = False
    for s in range(n_sub):
        # Gather this substep's road inputs into the block; the lane loops below then
        # touch B only (no aliasing question, so they vectorise). Past the road's
        # end (stepping after truncation) the last sample holds.
        if sync and mode0 == 0:
            o = min(k0 + 1 + s, last0) * 4
            r0, r1, r2, r3 = sh[o], sh[o + 1], sh[o + 2], sh[o + 3]
            for d in range(nv):
                B[R_ROAD * W + d] = r0
                B[(R_ROAD + 1) * W + d] = r1
                B[(R_ROAD + 2) * W + d] = r2
                B[(R_ROAD + 3) * W + d] = r3
        elif sync:
            o = (blk * cap + min(k0 + 1 + s, last0)) * 4 * W
            for j in range(4):
                for d in range(nv):
                    B[(R_ROAD + j) * W + d] = ow[o + j * W + d]
        else:
            for d in range(nv):
                i = lo + d
                kk = min(lanes[i, L_K] + 1 + s, lanes[i, L_NLEN] - 1)
                if lanes[i, L_ROAD] == 0:
                    o = kk * 4
                    for j in range(4):
                        B[(R_ROAD + j) * W + d] = sh[o + j]
                else:
                    o = (blk * cap + kk) * 4 * W + d
                    for j in range(4):
                        B[(R_ROAD + j) * W + d] = ow[o + j * W]
        if semi:
            for d in range(nv):
                cf = B[R_CMD * W + d] + (B[R_ACT * W + d] - B[R_CMD * W + d]) * eta
                cr = B[(R_CMD + 1) * W + d] + (B[(R_ACT + 1) * W + d] - B[(R_CMD + 1) * W + d]) * eta
                B[R_ACT * W + d] = cf
                B[(R_ACT + 1) * W + d] = cr
                B[(ROW_DAMP + 1) * W + d] = cf
                B[(ROW_DAMP + 2) * W + d] = cr
            if s == 0 or eta > 0.0:  # the damping changed: new K_hat^-1
                for d in range(nv):
                    _woodbury(B, d, a, b, a1)
            for d in range(nv):
                F_tf = k_tf * B[R_ROAD * W + d] + c_tf * B[(R_ROAD + 1) * W + d]  # eq. (13)
                F_tr = k_tr * B[(R_ROAD + 2) * W + d] + c_tr * B[(R_ROAD + 3) * W + d]
                _lane_step(B, d, veh, nm, 0.0, 0.0, F_tf, F_tr)
                # the damper force on the extension, -c * rate, is the "actuator force"
                cf = B[(ROW_DAMP + 1) * W + d]
                cr = B[(ROW_DAMP + 2) * W + d]
                u_f = -cf * (B[6 * W + d] - a * B[7 * W + d] - B[8 * W + d])
                u_r = -cr * (B[6 * W + d] + b * B[7 * W + d] - B[9 * W + d])
                _accumulate(B, d, veh, kt, u_f, u_r, lim)
        else:
            for d in range(nv):
                u_f = B[R_CMD * W + d] + (B[R_ACT * W + d] - B[R_CMD * W + d]) * eta
                u_r = B[(R_CMD + 1) * W + d] + (B[(R_ACT + 1) * W + d] - B[(R_CMD + 1) * W + d]) * eta
                B[R_ACT * W + d] = u_f
                B[(R_ACT + 1) * W + d] = u_r
                # u_f e_front + u_r e_rear (model.py) plus the road forcing of eq. (13)
                F_s = u_f + u_r
                F_th = b * u_r - a * u_f
                F_tf = k_tf * B[R_ROAD * W + d] + c_tf * B[(R_ROAD + 1) * W + d] - u_f
                F_tr = k_tr * B[(R_ROAD + 2) * W + d] + c_tr * B[(R_ROAD + 3) * W + d] - u_r
                _lane_step(B, d, veh, nm, F_s, F_th, F_tf, F_tr)
                _accumulate(B, d, veh, kt, u_f, u_r, lim)

    inv = 1.0 / n_sub
    g_acc, g_f, g_r, g_u = _reward_factors(c[_C_WACC], c[_C_WF], c[_C_WR], c[_C_WU], fmax)
    for d in range(nv):
        i = lo + d
        k = lanes[i, L_K] + n_sub
        lanes[i, L_K] = k
        n_len = lanes[i, L_NLEN]
        A = R_ACC * W + d
        m_acc2 = B[A] * inv
        m_ef2 = B[A + W] * inv
        m_er2 = B[A + 2 * W] * inv
        m_eff = B[A + 4 * W] * inv
        hits = B[A + 5 * W]
        lifts = B[A + 6 * W]
        B[R_EP * W + d] += hits
        B[(R_EP + 1) * W + d] += lifts
        r_acc, r_f, r_r, r_u = -g_acc * m_acc2, -g_f * m_ef2, -g_r * m_er2, -g_u * m_eff
        # out is (N_OUT, n): each scalar one contiguous row for the vector env's infos
        out[0, i] = r_acc + r_f + r_r + r_u
        out[1, i], out[2, i], out[3, i], out[4, i] = r_acc, r_f, r_r, r_u
        out[5, i], out[6, i], out[7, i] = m_acc2, m_ef2, m_er2
        out[8, i] = B[A + 3 * W] * inv
        out[9, i], out[10, i] = hits, lifts
        out[11, i], out[12, i] = B[R_EP * W + d], B[(R_EP + 1) * W + d]
        out[13, i] = k * c[_C_DT]
        out[14, i] = 1.0 if k + n_sub > n_len - 1 else 0.0
        out[15, i] = 1.0 if (c[_C_TERM] > 0.0 and hits + lifts > 0.0) else 0.0
        # vec is (n, N_VEC): the per-lane vectors, contiguous per lane
        vec[i, 0], vec[i, 1], vec[i, 2] = -m_acc2, -m_ef2, -m_er2
        if semi:
            cf, cr = B[R_ACT * W + d], B[(R_ACT + 1) * W + d]
            vec[i, 3] = -cf * (B[6 * W + d] - a * B[7 * W + d] - B[8 * W + d])
            vec[i, 4] = -cr * (B[6 * W + d] + b * B[7 * W + d] - B[9 * W + d])
            vec[i, 5], vec[i, 6] = cf, cr
        else:
            vec[i, 3], vec[i, 4] = B[R_ACT * W + d], B[(R_ACT + 1) * W + d]
            vec[i, 5], vec[i, 6] = B[(ROW_DAMP + 1) * W + d], B[(ROW_DAMP + 2) * W + d]  # passive
        for j in range(10):
            vec[i, 7 + j] = B[j * W + d]
        n0 = _write_obs(B, d, c, obs, i)
        if c[_C_NPREV] > 0.0:
            _write_preview(B, blk, d, c, shared, own, lanes[i, L_ROAD], k, n_len, vdt[i], obs, i, n0)


@nb.njit(inline="always")
def _first_bad_action(actions):  # pragma: no cover - compiled
    for i in range(actions.shape[0]):
        for j in range(actions.shape[1]):
            if not math.isfinite(actions[i, j]):
                return i
    return -1


@nb.njit(parallel=True, cache=True)
def _interval_parallel(Bs, c, shared, own, lanes, vdt, actions, queue, head, obs, out, vec):  # pragma: no cover
    bad = _first_bad_action(actions)
    if bad >= 0:
        return bad
    depth = queue.shape[1]
    slot_w = head % depth
    slot_r = (head + 1) % depth  # the command written `delay` steps ago
    for blk in nb.prange(Bs.shape[0]):
        _block(Bs[blk], blk, c, shared, own, lanes, vdt, actions, queue, slot_w, slot_r, obs, out, vec)
    return -1


@nb.njit(cache=True)
def _interval_serial(Bs, c, shared, own, lanes, vdt, actions, queue, head, obs, out, vec):  # pragma: no cover
    bad = _first_bad_action(actions)
    if bad >= 0:
        return bad
    depth = queue.shape[1]
    slot_w = head % depth
    slot_r = (head + 1) % depth
    for blk in range(Bs.shape[0]):
        _block(Bs[blk], blk, c, shared, own, lanes, vdt, actions, queue, slot_w, slot_r, obs, out, vec)
    return -1


@nb.njit(cache=True)
def _reset_kernel(Bs, c, shared, own, lanes, vdt, queue, idx, S0, cmd0, obs):  # pragma: no cover
    """Put lanes idx at rest (state S0[:, m]) at sample 0 of their road; observe them."""
    W = LANES
    semi = c[_C_SEMI] > 0.0
    for m in range(idx.shape[0]):
        i = idx[m]
        blk, d = i // W, i % W
        B = Bs[blk]
        for r in range(15):
            B[r * W + d] = S0[r, m]
        for j in range(2):
            B[(R_ACT + j) * W + d] = cmd0[j]
            B[(R_CMD + j) * W + d] = cmd0[j]
            # semi-active: the reset damping; active: the passive dampers stay
            B[(ROW_DAMP + 1 + j) * W + d] = cmd0[j] if semi else B[(R_C0 + j) * W + d]
            for q in range(queue.shape[1]):
                queue[i, q, j] = cmd0[j]
        if semi:
            _woodbury(B, d, c[7], c[8], c[11])
        else:
            for r in range(15):
                B[(ROW_KINV + r) * W + d] = B[(R_K0 + r) * W + d]
        mode = lanes[i, L_ROAD]
        for j in range(4):
            B[(R_ROAD + j) * W + d] = shared[0, j] if mode == 0 else own[blk, 0, j, d]
        for r in range(R_ACC, R_ACC + _N_ACC):
            B[r * W + d] = 0.0
        B[R_EP * W + d] = 0.0
        B[(R_EP + 1) * W + d] = 0.0
        lanes[i, L_K] = 0
        n0 = _write_obs(B, d, c, obs, m)
        if c[_C_NPREV] > 0.0:
            _write_preview(B, blk, d, c, shared, own, mode, 0, lanes[i, L_NLEN], vdt[i], obs, m, n0)


@nb.njit(cache=True)
def _set_coefficients_kernel(Bs, idx, coef):  # pragma: no cover - compiled
    """Passive K_hat^-1 and dampers of lanes idx; empty lanes of a block copy lane 0."""
    W = LANES
    for m in range(idx.shape[0]):
        i = idx[m]
        B = Bs[i // W]
        d = i % W
        for r in range(15):
            B[(ROW_KINV + r) * W + d] = coef[r, m]
            B[(R_K0 + r) * W + d] = coef[r, m]
        for r in range(3):
            B[(ROW_DAMP + r) * W + d] = coef[15 + r, m]
        B[R_C0 * W + d] = coef[16, m]
        B[(R_C0 + 1) * W + d] = coef[17, m]


@nb.njit(cache=True)
def _gather_state_kernel(Bs, n_lanes, out):  # pragma: no cover - compiled
    W = LANES
    for i in range(n_lanes):
        B = Bs[i // W]
        d = i % W
        for r in range(15):
            out[i, r] = B[r * W + d]


