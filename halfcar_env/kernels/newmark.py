"""Compiled Newmark kernels for the half car: a population over a road, and control intervals.

Newmark's method (1959) for eq. (9), ``M a + C v + K x = F``, with the constants
of the incremental form (Bathe's notation)::

    a0 = 1/(beta dt^2)   a1 = gamma/(beta dt)   a2 = 1/(beta dt)
    a3 = 1/(2 beta) - 1  a4 = gamma/beta - 1    a5 = dt/2 (gamma/beta - 2)
    a6 = dt (1 - gamma)  a7 = gamma dt

    K_hat   = K + a1 C + a0 M                                 (once per design)
    R_{n+1} = F_{n+1} + M (a0 x + a2 v + a3 a) + C (a1 x + a4 v + a5 a)
    x_{n+1} = K_hat^-1 R_{n+1}
    a_{n+1} = a0 (x_{n+1} - x_n) - a2 v_n - a3 a_n
    v_{n+1} = v_n + a6 a_n + a7 a_{n+1}

gamma = 1/2, beta = 1/4 is the average-acceleration rule (unconditionally stable,
second-order accurate, no numerical damping).

``C q`` is applied element by element (model.py's ``C = sum c_e e e^T``): three
suspension rates ``e^T q`` and their forces, instead of a dense 5x5 product, so a
design step costs ~90 multiply-adds. Every design or environment is one *lane*;
lanes are the last, contiguous axis of every array, so the lane loop vectorises.
One scalar update, :func:`_lane_step`, is shared by both drivers: the population
driver below (whole road, RMS only, O(population) memory) and the control driver
(kernels/interval.py: a few substeps with actuator forces, per-lane roads). The
block layout is :mod:`halfcar_env.kernels.layout`'s.
"""

from __future__ import annotations

from typing import Final

import numba as nb
import numpy as np
from numpy.typing import NDArray

from ..model import damping_matrix, mass_matrix, stiffness_matrix
from ..params import VehicleParams
from ..util.numba_cache import cached_njit
from .layout import (
    A_C,
    A_F,
    A_R,
    A_S,
    A_T,
    KINV_PACKING,
    LANES,
    N_COEF,
    N_STATE,
    NL_K3,
    NL_KBS,
    NL_KTF,
    NL_KTR,
    NL_LIFTOFF,
    NL_LOAD_F,
    NL_LOAD_R,
    NL_NAMES,
    NL_ON,
    NL_RATIO,
    NL_TRAVEL,
    POPULATION_ROWS,
    ROW_DAMP,
    ROW_KINV,
    ROW_SUM,
    ROW_X,
    V_C,
    V_F,
    V_R,
    V_S,
    V_T,
    X_C,
    X_F,
    X_R,
    X_S,
    X_T,
)

#: Fast-math flags of the population kernels. No 'nnan'/'ninf': NaN must stay visible.
POPULATION_FASTMATH: Final[set[str]] = {"nsz", "arcp", "contract", "afn", "reassoc"}
#: The control kernels allow FMA contraction only, so every build of a lane gives the
#: same bits (kernels/interval.py, "Determinism").
CONTROL_FASTMATH: Final[set[str]] = {"contract"}


def newmark_constants(dt: float, gamma: float = 0.5, beta: float = 0.25) -> NDArray[np.float64]:
    """The constants a0..a7 of the incremental Newmark form (module docstring)."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite time step [s], got {dt!r}")
    if not (0.0 < beta <= 0.5 and 0.0 < gamma <= 1.0):
        raise ValueError(
            f"Newmark parameters need 0 < beta <= 0.5 and 0 < gamma <= 1, got gamma={gamma}, beta={beta}"
        )
    return np.array(
        [
            1.0 / (beta * dt * dt),
            gamma / (beta * dt),
            1.0 / (beta * dt),
            1.0 / (2.0 * beta) - 1.0,
            gamma / beta - 1.0,
            0.5 * dt * (gamma / beta - 2.0),
            dt * (1.0 - gamma),
            gamma * dt,
        ]
    )


def vehicle_constants(params: VehicleParams) -> NDArray[np.float64]:
    """The fixed model constants the kernels read, in their order."""
    p = params
    return np.array([p.m_c, p.m_s, p.I_s, p.m_tf, p.m_tr, p.c_tf, p.c_tr, p.a, p.b, p.r])


def nonlinear_constants(params: VehicleParams) -> tuple[float, ...]:
    """The nonlinear elements' constants the kernels read (layout.NL_NAMES order)."""
    p = params
    load_f, load_r = p.static_wheel_loads
    values = {"on": float(p.nonlinear), "liftoff": float(p.tire_liftoff), "load_front": load_f, "load_rear": load_r,
              "k_tf": p.k_tf, "k_tr": p.k_tr, "bump_travel": p.bump_stop_travel,
              "bump_stiffness": p.bump_stop_stiffness if p.bump_stop_travel > 0.0 else 0.0,
              "rebound_ratio": p.damper_rebound_ratio, "k3": p.spring_progressive}  # fmt: skip
    return tuple(float(values[name]) for name in NL_NAMES)


def effective_stiffness_inverse(
    K: NDArray[np.float64], C: NDArray[np.float64], M: NDArray[np.float64], nm: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Packed K_hat^-1 = (K + a1 C + a0 M)^-1 per design, shape (15, n) (lanes last)."""
    K_hat = K + nm[1] * C + nm[0] * M
    K_inv = np.linalg.inv(K_hat)
    return np.ascontiguousarray(np.stack([K_inv[:, i, j] for i, j in KINV_PACKING]))


def lane_coefficients(
    X: NDArray[np.float64], params: VehicleParams, nm: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Per-lane kernel coefficients (N_COEF, n): packed K_hat^-1 then c_s, c_f, c_r."""
    K = stiffness_matrix(X, params)
    C = damping_matrix(X, params)
    kinv = effective_stiffness_inverse(K, C, mass_matrix(params), nm)
    return np.ascontiguousarray(np.vstack([kinv, X[:, [1, 3, 5]].T]))


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
def _lane_step(B, d, veh, nm, F_s, F_th, F_tf, F_tr):  # pragma: no cover - compiled
    """Advance lane ``d`` of block ``B`` by one Newmark step under generalised forces F."""
    W = LANES
    m_c, m_s, I_s, m_tf, m_tr, c_tf, c_tr, a, b, r = veh
    a0, a1, a2, a3, a4, a5, a6, a7 = nm
    x_c, x_s, x_t, x_f, x_r = B[X_C * W + d], B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d]
    v_c, v_s, v_t, v_f, v_r = B[V_C * W + d], B[V_S * W + d], B[V_T * W + d], B[V_F * W + d], B[V_R * W + d]
    w_c, w_s, w_t, w_f, w_r = B[A_C * W + d], B[A_S * W + d], B[A_T * W + d], B[A_F * W + d], B[A_R * W + d]
    # p = a0 x + a2 v + a3 a (multiplies M);  q = a1 x + a4 v + a5 a (multiplies C)
    p_c = a0 * x_c + a2 * v_c + a3 * w_c
    p_s = a0 * x_s + a2 * v_s + a3 * w_s
    p_t = a0 * x_t + a2 * v_t + a3 * w_t
    p_f = a0 * x_f + a2 * v_f + a3 * w_f
    p_r = a0 * x_r + a2 * v_r + a3 * w_r
    q_c = a1 * x_c + a4 * v_c + a5 * w_c
    q_s = a1 * x_s + a4 * v_s + a5 * w_s
    q_t = a1 * x_t + a4 * v_t + a5 * w_t
    q_f = a1 * x_f + a4 * v_f + a5 * w_f
    q_r = a1 * x_r + a4 * v_r + a5 * w_r
    # C q = sum_e c_e e (e^T q), eq. (11) element by element (model.py)
    f_seat = B[(ROW_DAMP + 0) * W + d] * (q_c - q_s + r * q_t)
    f_front = B[(ROW_DAMP + 1) * W + d] * (q_s - a * q_t - q_f)
    f_rear = B[(ROW_DAMP + 2) * W + d] * (q_s + b * q_t - q_r)
    R_c = m_c * p_c + f_seat
    R_s = m_s * p_s - f_seat + f_front + f_rear + F_s
    R_t = I_s * p_t + r * f_seat - a * f_front + b * f_rear + F_th
    R_f = m_tf * p_f - f_front + c_tf * q_f + F_tf
    R_r = m_tr * p_r - f_rear + c_tr * q_r + F_tr
    # x_{n+1} = K_hat^-1 R (symmetric, packed upper triangle)
    K = ROW_KINV * W + d
    k00, k01, k02, k03, k04 = B[K], B[K + W], B[K + 2 * W], B[K + 3 * W], B[K + 4 * W]
    k11, k12, k13, k14 = B[K + 5 * W], B[K + 6 * W], B[K + 7 * W], B[K + 8 * W]
    k22, k23, k24 = B[K + 9 * W], B[K + 10 * W], B[K + 11 * W]
    k33, k34, k44 = B[K + 12 * W], B[K + 13 * W], B[K + 14 * W]
    y_c = k00 * R_c + k01 * R_s + k02 * R_t + k03 * R_f + k04 * R_r
    y_s = k01 * R_c + k11 * R_s + k12 * R_t + k13 * R_f + k14 * R_r
    y_t = k02 * R_c + k12 * R_s + k22 * R_t + k23 * R_f + k24 * R_r
    y_f = k03 * R_c + k13 * R_s + k23 * R_t + k33 * R_f + k34 * R_r
    y_r = k04 * R_c + k14 * R_s + k24 * R_t + k34 * R_f + k44 * R_r
    n_c = a0 * (y_c - x_c) - a2 * v_c - a3 * w_c
    n_s = a0 * (y_s - x_s) - a2 * v_s - a3 * w_s
    n_t = a0 * (y_t - x_t) - a2 * v_t - a3 * w_t
    n_f = a0 * (y_f - x_f) - a2 * v_f - a3 * w_f
    n_r = a0 * (y_r - x_r) - a2 * v_r - a3 * w_r
    B[X_C * W + d], B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d] = y_c, y_s, y_t, y_f, y_r
    B[V_C * W + d] = v_c + a6 * w_c + a7 * n_c
    B[V_S * W + d] = v_s + a6 * w_s + a7 * n_s
    B[V_T * W + d] = v_t + a6 * w_t + a7 * n_t
    B[V_F * W + d] = v_f + a6 * w_f + a7 * n_f
    B[V_R * W + d] = v_r + a6 * w_r + a7 * n_r
    B[A_C * W + d], B[A_S * W + d], B[A_T * W + d], B[A_F * W + d], B[A_R * W + d] = n_c, n_s, n_t, n_f, n_r


@nb.njit(inline="always")
def _element_force(delta, rate, c, nl):  # pragma: no cover - compiled
    """Nonlinear part of a suspension element's force along its extension (resisting it).

    Bump stops: ``k_bs (delta - travel)`` beyond ``+travel`` and ``k_bs (delta + travel)``
    below ``-travel`` (rebound stop as stiff as the compression stop); the progressive
    spring ``k3 delta^3``; the asymmetric damper ``(ratio - 1) c rate`` in rebound
    (extension rate > 0), so rebound damps ``ratio`` times as hard as compression.
    Branch free (min/max), so the lane loop still vectorises.
    """
    travel, k_bs, ratio, k3 = nl[NL_TRAVEL], nl[NL_KBS], nl[NL_RATIO], nl[NL_K3]
    stop = max(delta - travel, 0.0) + min(delta + travel, 0.0)
    return k3 * delta * delta * delta + k_bs * stop + (ratio - 1.0) * c * max(rate, 0.0)


@nb.njit(inline="always")
def _nonlinear_forces(nl, a, b, c_f, c_r, d_f, rho_f, d_r, rho_r, contact_f, contact_r):  # pragma: no cover
    """Generalised forces (s, theta, tf, tr) the nonlinear elements add to the linear model,
    from the suspension extensions ``d_*``, their rates ``rho_*`` and the linear tires'
    total contact forces ``contact_*`` (static load + k_t (z_R - z_t) + c_t (dz_R - dz_t)).

    A suspension element force f resisting its extension enters as ``-f e`` (model.py);
    a tire that would pull (contact < 0) gets back what the linear tire pulls, so its
    contact force is 0.
    """
    f_f = _element_force(d_f, rho_f, c_f, nl)
    f_r = _element_force(d_r, rho_r, c_r, nl)
    lift = nl[NL_LIFTOFF]  # 0 or 1
    return -f_f - f_r, a * f_f - b * f_r, f_f - lift * min(contact_f, 0.0), f_r - lift * min(contact_r, 0.0)


@nb.njit(inline="always")
def _kinv_times(B, d, R_c, R_s, R_t, R_f, R_r):  # pragma: no cover - compiled
    """K_hat^-1 R for lane d (symmetric, packed upper triangle)."""
    W = LANES
    K = ROW_KINV * W + d
    k00, k01, k02, k03, k04 = B[K], B[K + W], B[K + 2 * W], B[K + 3 * W], B[K + 4 * W]
    k11, k12, k13, k14 = B[K + 5 * W], B[K + 6 * W], B[K + 7 * W], B[K + 8 * W]
    k22, k23, k24 = B[K + 9 * W], B[K + 10 * W], B[K + 11 * W]
    k33, k34, k44 = B[K + 12 * W], B[K + 13 * W], B[K + 14 * W]
    return (k00 * R_c + k01 * R_s + k02 * R_t + k03 * R_f + k04 * R_r,
            k01 * R_c + k11 * R_s + k12 * R_t + k13 * R_f + k14 * R_r,
            k02 * R_c + k12 * R_s + k22 * R_t + k23 * R_f + k24 * R_r,
            k03 * R_c + k13 * R_s + k23 * R_t + k33 * R_f + k34 * R_r,
            k04 * R_c + k14 * R_s + k24 * R_t + k34 * R_f + k44 * R_r)  # fmt: skip


@nb.njit(inline="always")
def _kinv_times_body(B, d, R_s, R_t, R_f, R_r):  # pragma: no cover - compiled
    """Rows s, theta, tf, tr of K_hat^-1 R for an R with no seat entry (the nonlinear forces)."""
    W = LANES
    K = ROW_KINV * W + d
    k11, k12, k13, k14 = B[K + 5 * W], B[K + 6 * W], B[K + 7 * W], B[K + 8 * W]
    k22, k23, k24 = B[K + 9 * W], B[K + 10 * W], B[K + 11 * W]
    k33, k34, k44 = B[K + 12 * W], B[K + 13 * W], B[K + 14 * W]
    return (k11 * R_s + k12 * R_t + k13 * R_f + k14 * R_r,
            k12 * R_s + k22 * R_t + k23 * R_f + k24 * R_r,
            k13 * R_s + k23 * R_t + k33 * R_f + k34 * R_r,
            k14 * R_s + k24 * R_t + k34 * R_f + k44 * R_r)  # fmt: skip


@nb.njit(inline="always")
def _lane_step_nl(B, d, veh, nm, nl, F_s, F_th, F_tf, F_tr, road_f, road_r, asym):  # pragma: no cover
    """:func:`_lane_step` with the nonlinear elements: Newmark with a predictor-corrector
    for the nonlinear forces.

    The nonlinear forces N(x, v) enter eq. (9) at t_{n+1} as extra generalised forces,
    so x_{n+1} = K_hat^-1 (R_lin + N_{n+1}) = y + K_hat^-1 N_{n+1}, y the linear step.
    Predictor: N at (x_n, v_n); corrector: N at that estimate (with Newmark's velocity
    of it), which gives x_{n+1}. One fixed-point pass contracts the predictor's O(dt)
    force error by ~K_hat^-1 dN/dx = O(dt) (k dt^2 / 4m for a spring, c dt / 2m for a
    damper), so the step keeps Newmark's second order: against a DOP853 reference on
    a 10 cm bump with every element acting the error is 2.7e-3 of the peak at dt = 1
    ms, 1.7e-4 at 0.25 ms (tests/test_scenarios.py). ``asym`` (0/1) applies the damper
    asymmetry (the passive dampers; a semi-active damper is the commanded coefficient).
    """
    W = LANES
    m_c, m_s, I_s, m_tf, m_tr, c_tf, c_tr, a, b, r = veh
    a0, a1, a2, a3, a4, a5, a6, a7 = nm
    x_c, x_s, x_t, x_f, x_r = B[X_C * W + d], B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d]
    v_c, v_s, v_t, v_f, v_r = B[V_C * W + d], B[V_S * W + d], B[V_T * W + d], B[V_F * W + d], B[V_R * W + d]
    w_c, w_s, w_t, w_f, w_r = B[A_C * W + d], B[A_S * W + d], B[A_T * W + d], B[A_F * W + d], B[A_R * W + d]
    c_s, c_f, c_r = B[(ROW_DAMP + 0) * W + d], B[(ROW_DAMP + 1) * W + d], B[(ROW_DAMP + 2) * W + d]
    q_c = a1 * x_c + a4 * v_c + a5 * w_c
    q_s = a1 * x_s + a4 * v_s + a5 * w_s
    q_t = a1 * x_t + a4 * v_t + a5 * w_t
    q_f = a1 * x_f + a4 * v_f + a5 * w_f
    q_r = a1 * x_r + a4 * v_r + a5 * w_r
    f_seat = c_s * (q_c - q_s + r * q_t)
    f_front = c_f * (q_s - a * q_t - q_f)
    f_rear = c_r * (q_s + b * q_t - q_r)
    y_c, y_s, y_t, y_f, y_r = _kinv_times(
        B, d,
        m_c * (a0 * x_c + a2 * v_c + a3 * w_c) + f_seat,
        m_s * (a0 * x_s + a2 * v_s + a3 * w_s) - f_seat + f_front + f_rear + F_s,
        I_s * (a0 * x_t + a2 * v_t + a3 * w_t) + r * f_seat - a * f_front + b * f_rear + F_th,
        m_tf * (a0 * x_f + a2 * v_f + a3 * w_f) - f_front + c_tf * q_f + F_tf,
        m_tr * (a0 * x_r + a2 * v_r + a3 * w_r) - f_rear + c_tr * q_r + F_tr,
    )  # fmt: skip
    cf_nl, cr_nl = c_f * asym, c_r * asym
    k_tf, k_tr, load_f, load_r = nl[NL_KTF], nl[NL_KTR], nl[NL_LOAD_F], nl[NL_LOAD_R]
    # predictor: the nonlinear forces at the start of the step (x_n, v_n)
    N_s, N_t, N_f, N_r = _nonlinear_forces(
        nl, a, b, cf_nl, cr_nl, x_s - a * x_t - x_f, v_s - a * v_t - v_f, x_s + b * x_t - x_r, v_s + b * v_t - v_r,
        load_f + road_f - k_tf * x_f - c_tf * v_f, load_r + road_r - k_tr * x_r - c_tr * v_r)  # fmt: skip
    e_s, e_t, e_f, e_r = _kinv_times_body(B, d, N_s, N_t, N_f, N_r)
    z_s, z_t, z_f, z_r = y_s + e_s, y_t + e_t, y_f + e_f, y_r + e_r
    # one correction at that estimate. Newmark's velocity is affine in the new
    # displacement, dz/dt_{n+1} = a1 z + h with h = v + a6 w - a7 (a0 x + a2 v + a3 w)
    # (a1 = a7 a0), so rates and tire velocities follow from z directly.
    h_s = v_s + a6 * w_s - a7 * (a0 * x_s + a2 * v_s + a3 * w_s)
    h_t = v_t + a6 * w_t - a7 * (a0 * x_t + a2 * v_t + a3 * w_t)
    h_f = v_f + a6 * w_f - a7 * (a0 * x_f + a2 * v_f + a3 * w_f)
    h_r = v_r + a6 * w_r - a7 * (a0 * x_r + a2 * v_r + a3 * w_r)
    d_f = z_s - a * z_t - z_f
    d_r = z_s + b * z_t - z_r
    N_s, N_t, N_f, N_r = _nonlinear_forces(
        nl, a, b, cf_nl, cr_nl, d_f, a1 * d_f + (h_s - a * h_t - h_f), d_r, a1 * d_r + (h_s + b * h_t - h_r),
        load_f + road_f - k_tf * z_f - c_tf * (a1 * z_f + h_f), load_r + road_r - k_tr * z_r - c_tr * (a1 * z_r + h_r))  # fmt: skip
    e_c, e_s, e_t, e_f, e_r = _kinv_times(B, d, 0.0, N_s, N_t, N_f, N_r)
    z_c, z_s, z_t, z_f, z_r = y_c + e_c, y_s + e_s, y_t + e_t, y_f + e_f, y_r + e_r
    n_c = a0 * (z_c - x_c) - a2 * v_c - a3 * w_c
    n_s = a0 * (z_s - x_s) - a2 * v_s - a3 * w_s
    n_t = a0 * (z_t - x_t) - a2 * v_t - a3 * w_t
    n_f = a0 * (z_f - x_f) - a2 * v_f - a3 * w_f
    n_r = a0 * (z_r - x_r) - a2 * v_r - a3 * w_r
    B[X_C * W + d], B[X_S * W + d], B[X_T * W + d], B[X_F * W + d], B[X_R * W + d] = z_c, z_s, z_t, z_f, z_r
    B[V_C * W + d] = v_c + a6 * w_c + a7 * n_c
    B[V_S * W + d], B[V_T * W + d] = v_s + a6 * w_s + a7 * n_s, v_t + a6 * w_t + a7 * n_t
    B[V_F * W + d], B[V_R * W + d] = v_f + a6 * w_f + a7 * n_f, v_r + a6 * w_r + a7 * n_r
    B[A_C * W + d], B[A_S * W + d], B[A_T * W + d], B[A_F * W + d], B[A_R * W + d] = n_c, n_s, n_t, n_f, n_r


@nb.njit(inline="always")
def _load_block(B, S, coef, lo, hi):  # pragma: no cover - compiled
    """Copy lanes lo:hi of S (15, n) and coef (N_COEF, n) into block B; pad with lane lo."""
    W = LANES
    for d in range(W):
        j = lo + d if lo + d < hi else lo
        for i in range(N_STATE):
            B[(ROW_X + i) * W + d] = S[i, j]
        for i in range(N_COEF):
            B[(ROW_KINV + i) * W + d] = coef[i, j]


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
def _add_squares(B, d, y_f, y_r):  # pragma: no cover - compiled
    """Add lane d's f1-f3 squares at this step (eqs. 22-24: a_c^2, (z_f - z_Rf)^2, (z_r - z_Rr)^2)."""
    W = LANES
    e_f = B[X_F * W + d] - y_f
    e_r = B[X_R * W + d] - y_r
    B[ROW_SUM * W + d] += B[A_C * W + d] * B[A_C * W + d]
    B[(ROW_SUM + 1) * W + d] += e_f * e_f
    B[(ROW_SUM + 2) * W + d] += e_r * e_r


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
def _drive_linear(B, veh, nm, force_f, force_r, road_f, road_r):  # pragma: no cover - compiled
    """The linear car of block B over the road, the squares added in the step's own lane
    loop: one pass over the block a step, the new state still in registers (two passes
    cost the study about 12 %)."""
    for k in range(1, force_f.shape[0]):
        F_tf, F_tr, y_f, y_r = force_f[k], force_r[k], road_f[k], road_r[k]
        for d in range(LANES):
            _lane_step(B, d, veh, nm, 0.0, 0.0, F_tf, F_tr)
            _add_squares(B, d, y_f, y_r)


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
def _drive_nonlinear(B, veh, nm, nl, force_f, force_r, road_f, road_r):  # pragma: no cover - compiled
    """:func:`_drive_linear` for the nonlinear car, fused the same way (the same bits as
    with the squares in a second pass, which ran at 0.48-0.52x the fused linear car)."""
    for k in range(1, force_f.shape[0]):
        F_tf, F_tr, y_f, y_r = force_f[k], force_r[k], road_f[k], road_r[k]
        for d in range(LANES):
            _lane_step_nl(B, d, veh, nm, nl, 0.0, 0.0, F_tf, F_tr, F_tf, F_tr, 1.0)
            _add_squares(B, d, y_f, y_r)


@cached_njit(parallel=True, fastmath=POPULATION_FASTMATH)
def _population_rms_kernel(S0, coef, veh, nm, nl, force_f, force_r, road_f, road_r):  # pragma: no cover
    """Run every lane over the whole road; return sums of squares (3, n) of f1-f3 signals.

    The car's kind is chosen per block, outside the time loop, so each kind's loop is
    one fused pass (a branch inside it and a second pass for the squares had cost the
    linear car about 12 %).
    """
    W = LANES
    n_lanes = S0.shape[1]
    sums = np.zeros((3, n_lanes))
    nonlinear = nl[NL_ON] > 0.0
    for blk in nb.prange((n_lanes + W - 1) // W):
        lo, hi = blk * W, min(blk * W + W, n_lanes)
        B = np.zeros(POPULATION_ROWS * W)
        _load_block(B, S0, coef, lo, hi)
        for d in range(W):
            _add_squares(B, d, road_f[0], road_r[0])
        if nonlinear:
            _drive_nonlinear(B, veh, nm, nl, force_f, force_r, road_f, road_r)
        else:
            _drive_linear(B, veh, nm, force_f, force_r, road_f, road_r)
        for d in range(hi - lo):
            for i in range(3):
                sums[i, lo + d] = B[(ROW_SUM + i) * W + d]
    return sums


@cached_njit(parallel=True, fastmath=POPULATION_FASTMATH)
def _history_kernel(S0, coef, veh, nm, nl, force_f, force_r, out):  # pragma: no cover
    """Run every lane over the whole road keeping full histories: out (n_steps, 15, n)."""
    W = LANES
    n_steps = force_f.shape[0]
    n_lanes = S0.shape[1]
    n_blocks = (n_lanes + W - 1) // W
    for blk in nb.prange(n_blocks):
        lo = blk * W
        hi = min(lo + W, n_lanes)
        B = np.zeros(POPULATION_ROWS * W)
        _load_block(B, S0, coef, lo, hi)
        nonlinear = nl[NL_ON] > 0.0
        for k in range(n_steps):
            if k > 0 and nonlinear:
                for d in range(W):
                    _lane_step_nl(B, d, veh, nm, nl, 0.0, 0.0, force_f[k], force_r[k], force_f[k], force_r[k], 1.0)
            elif k > 0:
                for d in range(W):
                    _lane_step(B, d, veh, nm, 0.0, 0.0, force_f[k], force_r[k])
            for d in range(hi - lo):
                for i in range(N_STATE):
                    out[k, i, lo + d] = B[(ROW_X + i) * W + d]


@cached_njit(parallel=True, fastmath=POPULATION_FASTMATH)
def _population_advance_kernel(S0, coef, veh, nm, nl, force_f, force_r, out):  # pragma: no cover
    """Run every lane from S0 over force_f/force_r (step k uses row k); final states into out (15, n)."""
    W = LANES
    n_lanes = S0.shape[1]
    n_steps = force_f.shape[0]
    n_blocks = (n_lanes + W - 1) // W
    nonlinear = nl[NL_ON] > 0.0
    for blk in nb.prange(n_blocks):
        lo = blk * W
        hi = min(lo + W, n_lanes)
        B = np.zeros(POPULATION_ROWS * W)
        _load_block(B, S0, coef, lo, hi)
        for k in range(1, n_steps):
            F_tf = force_f[k]
            F_tr = force_r[k]
            if nonlinear:
                for d in range(W):
                    _lane_step_nl(B, d, veh, nm, nl, 0.0, 0.0, F_tf, F_tr, F_tf, F_tr, 1.0)
            else:
                for d in range(W):
                    _lane_step(B, d, veh, nm, 0.0, 0.0, F_tf, F_tr)
        for d in range(hi - lo):
            for i in range(N_STATE):
                out[i, lo + d] = B[(ROW_X + i) * W + d]


def _contiguous(*arrays: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    return [np.ascontiguousarray(a) for a in arrays]


def population_sums_of_squares(
    S0: NDArray[np.float64],
    coef: NDArray[np.float64],
    veh: NDArray[np.float64],
    nm: NDArray[np.float64],
    force_f: NDArray[np.float64],
    force_r: NDArray[np.float64],
    road_f: NDArray[np.float64],
    road_r: NDArray[np.float64],
    nl: tuple[float, ...],
) -> NDArray[np.float64]:
    """Sums over all samples of (seat acc^2, front tire defl^2, rear tire defl^2), (3, n).

    ``nl``: :func:`nonlinear_constants` (with every element off the linear update runs).
    """
    S0, coef, force_f, force_r, road_f, road_r = _contiguous(S0, coef, force_f, force_r, road_f, road_r)
    return _population_rms_kernel(S0, coef, tuple(veh), tuple(nm), nl, force_f, force_r, road_f, road_r)


def population_advance(
    S0: NDArray[np.float64],
    coef: NDArray[np.float64],
    veh: NDArray[np.float64],
    nm: NDArray[np.float64],
    force_f: NDArray[np.float64],
    force_r: NDArray[np.float64],
    nl: tuple[float, ...],
) -> NDArray[np.float64]:
    """States (15, n) after ``len(force_f) - 1`` steps from S0 (a run-in: nothing is accumulated).

    Row 0 of the forces belongs to S0's time; the same update as
    :func:`population_sums_of_squares`, so a run split here continues bit for bit.
    """
    out = np.empty_like(S0)
    S0, coef, force_f, force_r = _contiguous(S0, coef, force_f, force_r)
    _population_advance_kernel(S0, coef, tuple(veh), tuple(nm), nl, force_f, force_r, out)
    return out


def history(
    S0: NDArray[np.float64],
    coef: NDArray[np.float64],
    veh: NDArray[np.float64],
    nm: NDArray[np.float64],
    force_f: NDArray[np.float64],
    force_r: NDArray[np.float64],
    nl: tuple[float, ...],
) -> NDArray[np.float64]:
    """Full state histories (n_steps, 15, n) for a few lanes (memory O(n x steps))."""
    out = np.empty((force_f.shape[0], N_STATE, S0.shape[1]))
    S0, coef, force_f, force_r = _contiguous(S0, coef, force_f, force_r)
    _history_kernel(S0, coef, tuple(veh), tuple(nm), nl, force_f, force_r, out)
    return out
