"""Expected RMS objectives on a stationary ISO 8608 road, from the frequency response.

For a road of one class the front input is a stationary process with the one-sided
temporal PSD of eq. (2), G_y(f) = G_d(f/v) / v, and the rear input is the same
process delayed by tau = (a + b)/v, eq. (20). For any output o of the linear model

    E[o^2] = integral over the band of |H_o(f)|^2 G_y(f) df
           = integral over n of |H_o(v n)|^2 G_d(n) dn          (spatial form)

where H_o is the response to Y_f = 1, Y_r = exp(-i omega tau). This is the exact
oracle the time-domain path is tested against, and a fast objective of its own.

Solving (K - omega^2 M + i omega C) Z = F at every frequency is done by static
condensation, because the seat and both wheels connect only to the body. With the
complex element impedances Z_e = k_e + i omega c_e and the tires T = k_t + i omega c_t:

    seat:   z_c  = Z_c u_c / D_c,                D_c = Z_c - omega^2 m_c
    wheels: z_tf = (Z_f u_f + T_f Y_f) / D_f,    D_f = Z_f + T_f - omega^2 m_tf
    (u_c = z_s - r theta, u_f = z_s - a theta, u_r = z_s + b theta)

and the forces they put on the body are S_c u_c (seat) and P_f Y_f - S_f u_f
(front), with S_c = omega^2 m_c Z_c / D_c, S_f = Z_f (T_f - omega^2 m_tf) / D_f,
P_f = Z_f T_f / D_f (rear likewise). That leaves a symmetric 2x2 system in
(z_s, theta):

    [-w^2 m_s - S_c + S_f + S_r         r S_c - a S_f + b S_r      ] [z_s  ]   [   P_f Y_f + P_r Y_r]
    [ r S_c - a S_f + b S_r     -w^2 I_s - r^2 S_c + a^2 S_f + b^2 S_r] [theta] = [-a P_f Y_f + b P_r Y_r]

The integral over ln n uses Gauss-Legendre panels; the kernel works on 16-design
lanes in real arithmetic so it vectorises like the Newmark kernel.
"""

from __future__ import annotations

from functools import lru_cache

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import VehicleParams, as_design_array
from .iso8608 import DEFAULT_BAND, ISO8608_LIMITS, ROAD_CLASSES, psd_displacement

LANES = 16
_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


@lru_cache(maxsize=16)
def _log_gauss_grid(n_lo: float, n_hi: float, panels: int, order: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes n and weights for integral of g(n) dn = integral of g(n) n d(ln n)."""
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(np.log(n_lo), np.log(n_hi), panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    u = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wu = (half[:, None] * w[None, :]).ravel()
    n = np.exp(u)
    n.flags.writeable = False
    weights = wu * n
    weights.flags.writeable = False
    return n, weights


@nb.njit(inline="always", fastmath=_FASTMATH)
def _cdiv(ar, ai, br, bi):  # pragma: no cover - compiled
    inv = 1.0 / (br * br + bi * bi)
    return (ar * br + ai * bi) * inv, (ai * br - ar * bi) * inv


@nb.njit(inline="always", fastmath=_FASTMATH)
def _wheel(Z_r, Z_i, T_r, T_i, w2m):  # pragma: no cover - compiled
    """One wheel condensed onto the body: 1/D, S = Z (T - w^2 m)/D, P = Z T / D."""
    D_r, D_i = Z_r + T_r - w2m, Z_i + T_i
    inv = 1.0 / (D_r * D_r + D_i * D_i)
    iD_r, iD_i = D_r * inv, -D_i * inv
    ZiD_r = Z_r * iD_r - Z_i * iD_i
    ZiD_i = Z_r * iD_i + Z_i * iD_r
    S_r = ZiD_r * (T_r - w2m) - ZiD_i * T_i
    S_i = ZiD_r * T_i + ZiD_i * (T_r - w2m)
    P_r = ZiD_r * T_r - ZiD_i * T_i
    P_i = ZiD_r * T_i + ZiD_i * T_r
    return iD_r, iD_i, S_r, S_i, P_r, P_i


@nb.njit(parallel=True, fastmath=_FASTMATH, cache=True)
def _spectral_kernel(X, veh, omega, weight, delay_re, delay_im):  # pragma: no cover - compiled
    """Sum of weight * |H_o|^2 over the frequency grid for every design: (3, n)."""
    W = LANES
    m_c, m_s, I_s, m_tf, m_tr, k_tf, k_tr, c_tf, c_tr, a, b, r = veh
    n_lanes = X.shape[0]
    out = np.zeros((3, n_lanes))
    n_blocks = (n_lanes + W - 1) // W
    for blk in nb.prange(n_blocks):
        lo = blk * W
        hi = min(lo + W, n_lanes)
        B = np.zeros(9 * W)  # rows: k_s c_s k_f c_f k_r c_r, then three sums
        for d in range(W):
            j = lo + d if lo + d < hi else lo
            for i in range(6):
                B[i * W + d] = X[j, i]
        for kf in range(omega.shape[0]):
            w = omega[kf]
            w2 = w * w
            g = weight[kf]
            Tf_r, Tf_i = k_tf, w * c_tf
            Tr_r, Tr_i = k_tr, w * c_tr
            Yr_r, Yr_i = delay_re[kf], delay_im[kf]
            for d in range(W):
                Zc_r, Zc_i = B[d], w * B[W + d]
                Zf_r, Zf_i = B[2 * W + d], w * B[3 * W + d]
                Zr_r, Zr_i = B[4 * W + d], w * B[5 * W + d]
                # seat: S_c = w^2 m_c Z_c / D_c
                Dc_r, Dc_i = Zc_r - w2 * m_c, Zc_i
                Sc_r, Sc_i = _cdiv(w2 * m_c * Zc_r, w2 * m_c * Zc_i, Dc_r, Dc_i)
                # wheels: 1/D, S = Z (T - w^2 m)/D, P = Z T / D
                iDf_r, iDf_i, Sf_r, Sf_i, Pf_r, Pf_i = _wheel(Zf_r, Zf_i, Tf_r, Tf_i, w2 * m_tf)
                iDr_r, iDr_i, Sr_r, Sr_i, Pr_r, Pr_i = _wheel(Zr_r, Zr_i, Tr_r, Tr_i, w2 * m_tr)
                # body 2x2 system
                A11_r = -w2 * m_s - Sc_r + Sf_r + Sr_r
                A11_i = -Sc_i + Sf_i + Sr_i
                A12_r = r * Sc_r - a * Sf_r + b * Sr_r
                A12_i = r * Sc_i - a * Sf_i + b * Sr_i
                A22_r = -w2 * I_s - r * r * Sc_r + a * a * Sf_r + b * b * Sr_r
                A22_i = -r * r * Sc_i + a * a * Sf_i + b * b * Sr_i
                PrY_r = Pr_r * Yr_r - Pr_i * Yr_i
                PrY_i = Pr_r * Yr_i + Pr_i * Yr_r
                b1_r, b1_i = Pf_r + PrY_r, Pf_i + PrY_i
                b2_r, b2_i = -a * Pf_r + b * PrY_r, -a * Pf_i + b * PrY_i
                det_r = A11_r * A22_r - A11_i * A22_i - (A12_r * A12_r - A12_i * A12_i)
                det_i = A11_r * A22_i + A11_i * A22_r - 2.0 * A12_r * A12_i
                num_s_r = b1_r * A22_r - b1_i * A22_i - (A12_r * b2_r - A12_i * b2_i)
                num_s_i = b1_r * A22_i + b1_i * A22_r - (A12_r * b2_i + A12_i * b2_r)
                num_t_r = A11_r * b2_r - A11_i * b2_i - (A12_r * b1_r - A12_i * b1_i)
                num_t_i = A11_r * b2_i + A11_i * b2_r - (A12_r * b1_i + A12_i * b1_r)
                zs_r, zs_i = _cdiv(num_s_r, num_s_i, det_r, det_i)
                th_r, th_i = _cdiv(num_t_r, num_t_i, det_r, det_i)
                uc_r, uc_i = zs_r - r * th_r, zs_i - r * th_i
                uf_r, uf_i = zs_r - a * th_r, zs_i - a * th_i
                ur_r, ur_i = zs_r + b * th_r, zs_i + b * th_i
                # seat acceleration -w^2 z_c, z_c = Z_c u_c / D_c
                zc_r, zc_i = _cdiv(Zc_r * uc_r - Zc_i * uc_i, Zc_r * uc_i + Zc_i * uc_r, Dc_r, Dc_i)
                # tire deflections z_t - Y
                nf_r = Zf_r * uf_r - Zf_i * uf_i + Tf_r
                nf_i = Zf_r * uf_i + Zf_i * uf_r + Tf_i
                df_r = nf_r * iDf_r - nf_i * iDf_i - 1.0
                df_i = nf_r * iDf_i + nf_i * iDf_r
                nr_r = Zr_r * ur_r - Zr_i * ur_i + (Tr_r * Yr_r - Tr_i * Yr_i)
                nr_i = Zr_r * ur_i + Zr_i * ur_r + (Tr_r * Yr_i + Tr_i * Yr_r)
                dr_r = nr_r * iDr_r - nr_i * iDr_i - Yr_r
                dr_i = nr_r * iDr_i + nr_i * iDr_r - Yr_i
                B[6 * W + d] += g * w2 * w2 * (zc_r * zc_r + zc_i * zc_i)
                B[7 * W + d] += g * (df_r * df_r + df_i * df_i)
                B[8 * W + d] += g * (dr_r * dr_r + dr_i * dr_i)
        for d in range(hi - lo):
            for i in range(3):
                out[i, lo + d] = B[(6 + i) * W + d]
    return out


def resolve_class_level(road_class: str | float, level: str = "mean") -> float:
    """G_d(n0) [m^3] of an ISO 8608 class letter, or a value given directly."""
    if isinstance(road_class, str):
        key = road_class.strip().upper()
        if key not in ROAD_CLASSES:
            raise ValueError(f"unknown ISO 8608 road class {road_class!r}; valid: {', '.join(ROAD_CLASSES)}")
        idx = {"lower": 0, "mean": 1, "upper": 2}
        if level not in idx:
            raise ValueError(f"level must be one of {list(idx)}, got {level!r}")
        value = ISO8608_LIMITS[key][idx[level]]
        if value is None:
            raise ValueError(f"ISO 8608 class {key} has no {level} limit")
        return float(value)
    value = float(road_class)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"G_d(n0) must be a positive finite value [m^3], got {road_class!r}")
    return value


def spectral_objectives(
    designs: ArrayLike,
    road_class: str | float = "C",
    speed: float = 24.4,
    params: VehicleParams | None = None,
    *,
    band: tuple[float, float] = DEFAULT_BAND,
    level: str = "mean",
    panels: int = 48,
    order: int = 6,
    check_bounds: bool = True,
) -> NDArray[np.float64]:
    """Expected RMS [f1 (m/s^2), f2 (m), f3 (m)] on a stationary road, shape (n, 3).

    ``road_class`` is an ISO 8608 letter (its ``level`` G_d(n0)) or G_d(n0) in m^3.
    The band [n_lo, n_hi] (cycles/m) is the one the road synthesis uses, so the
    time-domain objectives on a long single-class road converge to these.
    """
    params = params or VehicleParams()
    X = as_design_array(designs, check_bounds=check_bounds)
    gd = resolve_class_level(road_class, level)
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be a positive finite number [m/s], got {speed!r}")
    n_lo, n_hi = float(band[0]), float(band[1])
    if not (0 < n_lo < n_hi and np.isfinite(n_hi)):
        raise ValueError(f"band must be (n_lo, n_hi) with 0 < n_lo < n_hi [cycle/m], got {band!r}")
    if panels < 1 or order < 1:
        raise ValueError(f"panels and order must be >= 1, got {panels}, {order}")
    n, wn = _log_gauss_grid(n_lo, n_hi, int(panels), int(order))
    omega = 2.0 * np.pi * speed * n  # eq. (2): f = v n
    weight = wn * psd_displacement(n, gd)  # spatial form: G_d(n) dn
    tau = params.wheelbase / speed  # eq. (20)
    p = params
    veh = (p.m_c, p.m_s, p.I_s, p.m_tf, p.m_tr, p.k_tf, p.k_tr, p.c_tf, p.c_tr, p.a, p.b, p.r)
    sums = _spectral_kernel(
        np.ascontiguousarray(X), veh, omega, weight, np.cos(omega * tau), -np.sin(omega * tau)
    )
    return np.sqrt(sums.T)


def frequency_response(
    design: ArrayLike, frequencies: ArrayLike, speed: float, params: VehicleParams | None = None
) -> NDArray[np.complex128]:
    """Complex response of z (5 DOF) to Y_f = 1, Y_r = exp(-i omega tau), shape (n_f, 5).

    A dense reference solve of (K - omega^2 M + i omega C) Z = F, used by tests and by
    anyone who wants the transfer functions themselves.
    """
    from .model import damping_matrix, mass_matrix, stiffness_matrix

    params = params or VehicleParams()
    X = as_design_array(design, check_bounds=False)
    f = np.atleast_1d(np.asarray(frequencies, dtype=np.float64))
    w = 2.0 * np.pi * f
    K, C, M = stiffness_matrix(X, params)[0], damping_matrix(X, params)[0], mass_matrix(params)
    D = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    Yr = np.exp(-1j * w * params.wheelbase / speed)
    F = np.zeros((f.size, 5), dtype=np.complex128)
    F[:, 3] = params.k_tf + 1j * w * params.c_tf
    F[:, 4] = (params.k_tr + 1j * w * params.c_tr) * Yr
    return np.linalg.solve(D, F[..., None])[..., 0]
