"""The compiled frequency-response quadrature of :mod:`halfcar_env.spectral`.

Sum of weight * |H_o(omega)|^2 over a frequency grid for lanes of designs, with the
static condensation of spectral.py's docstring (seat and wheels onto the body, a
2x2 complex body system), in real arithmetic so the lane loop vectorises.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..util.numba_cache import cached_njit
from .layout import LANES, ROW_DESIGN, ROW_SPECTRAL_SUM, SPECTRAL_ROWS
from .newmark import POPULATION_FASTMATH

__all__ = ["spectral_sums"]


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
def _cdiv(ar, ai, br, bi):  # pragma: no cover - compiled
    inv = 1.0 / (br * br + bi * bi)
    return (ar * br + ai * bi) * inv, (ai * br - ar * bi) * inv


@nb.njit(inline="always", fastmath=POPULATION_FASTMATH)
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


@cached_njit(parallel=True, fastmath=POPULATION_FASTMATH)
def spectral_sums(X, veh, omega, weight, delay_re, delay_im):  # pragma: no cover - compiled
    """Sum of weight * |H_o|^2 over the frequency grid for every design: (3, n)."""
    W = LANES
    m_c, m_s, I_s, m_tf, m_tr, k_tf, k_tr, c_tf, c_tr, a, b, r = veh
    n_lanes = X.shape[0]
    out = np.zeros((3, n_lanes))
    n_blocks = (n_lanes + W - 1) // W
    for blk in nb.prange(n_blocks):
        lo = blk * W
        hi = min(lo + W, n_lanes)
        B = np.zeros(SPECTRAL_ROWS * W)
        for d in range(W):
            j = lo + d if lo + d < hi else lo
            for i in range(6):
                B[(ROW_DESIGN + i) * W + d] = X[j, i]
        for kf in range(omega.shape[0]):
            w = omega[kf]
            w2 = w * w
            g = weight[kf]
            Tf_r, Tf_i = k_tf, w * c_tf
            Tr_r, Tr_i = k_tr, w * c_tr
            Yr_r, Yr_i = delay_re[kf], delay_im[kf]
            for d in range(W):
                D = ROW_DESIGN * W + d
                Zc_r, Zc_i = B[D], w * B[D + W]
                Zf_r, Zf_i = B[D + 2 * W], w * B[D + 3 * W]
                Zr_r, Zr_i = B[D + 4 * W], w * B[D + 5 * W]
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
                S = ROW_SPECTRAL_SUM * W + d
                B[S] += g * w2 * w2 * (zc_r * zc_r + zc_i * zc_i)
                B[S + W] += g * (df_r * df_r + df_i * df_i)
                B[S + 2 * W] += g * (dr_r * dr_r + dr_i * dr_i)
        for d in range(hi - lo):
            for i in range(3):
                out[i, lo + d] = B[(ROW_SPECTRAL_SUM + i) * W + d]
    return out
