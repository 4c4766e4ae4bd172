"""The spectral oracle's default quadrature grid: Gauss-Legendre panels placed at the resonances.

Why a uniform ln n grid is not enough.  The integrand of spectral.py,
|H_o(v n)|^2 G_d(n), has poles at the damped eigenvalues of the model,
f = f_d +- i sigma [Hz].  Over the design box (eqs. 25-30) the body modes (0.5-2 Hz)
have sigma down to 0.024 Hz, the seat mode (2-4.5 Hz) 0.23 Hz and the wheel hop
(12-16 Hz) 3.2 Hz.  A rule with local node spacing h on a function whose nearest
singularity lies a distance d from the real axis errs like exp(-c d / h), so the
spacing must follow d(f), not ln f.  48 panels x 6 nodes even in ln n starve the
lightly damped body modes: up to 1.8 % off at c_s = 350, c_f = c_r = 875 N s/m.

The grid here is shared by every design (the compiled kernel is unchanged):

1. pole envelope: the damped eigenvalues of the state matrix for a deterministic
   sample of the box (its 64 corners, the face with every damper at its minimum and
   the interior); per 0.01 Hz bin of f_d the pole of least sigma, p_j = f_j + i s_j,
   plus p_0 = 0 (the n^-2 PSD of eq. 1 and the power-law tails);
2. node density [nodes/Hz], a smooth maximum over the poles
   ``rho(f) = BETA tau + KAPPA (sum_j |f - p_j|^-m)^(1/m)``, m = SHARPNESS:
   about KAPPA nodes per distance to the nearest singularity, and BETA nodes per
   period 1/tau of the wheelbase factor exp(-i 2 pi f tau), tau = (a + b)/v (eq. 20);
   the m-norm keeps rho smooth (a hard minimum stalls near 1e-3: kinks in rho cap the
   rule at algebraic accuracy);
3. map: u(f) = integral of rho df; panels of equal width ORDER in u with
   Gauss-Legendre of that order in each; ln f(u) is the C2 cubic spline of the
   tabulated inverse, and the weights carry its exact derivative, so
   sum w g(n) is a Gauss rule for integral g(n(u)) n'(u) du.

Everything lives in temporal frequency, so the node count hardly depends on the
speed (about 204 nodes for the ISO band against 288 before).  Measured (issue 14):
at most 9.8e-5 relative against a converged grid (2000 x 8 panels in ln n) over 1564
designs (the corners, the interior, the minimum-damping face) at 5-40 m/s.  The
grid is built once per (band, speed, params, box) and cached (~0.1 s the first time).
"""

from __future__ import annotations

import itertools
from functools import lru_cache
from typing import Final

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from .model import damping_matrix, stiffness_matrix
from .params import DESIGN_LOWER, DESIGN_UPPER, VehicleParams

__all__ = ["BETA", "KAPPA", "ORDER", "box_pole_envelope", "node_density", "resonance_gauss_grid"]

KAPPA: Final[float] = 2.5  # nodes per distance to the nearest singularity (tuned: <= 1e-4 relative)
BETA: Final[float] = 2.0  # nodes per period 1/tau of the wheelbase factor
ORDER: Final[int] = 6  # Gauss-Legendre nodes per panel
SHARPNESS: Final[int] = 8  # m of the smooth maximum: larger is closer to the hard max, less smooth
_FINE: Final[int] = 2000  # tabulation points of u(f) over the band
_BOX_SAMPLES: Final[int] = 1024  # designs on the minimum-damping face and in the interior each
_BIN_HZ: Final[float] = 0.01  # [Hz] envelope bin of damped frequency
_FAR: Final[float] = 4.0  # poles above _FAR times the band's top frequency are left out of rho

Envelope = tuple[NDArray[np.float64], NDArray[np.float64]]
Grid = tuple[NDArray[np.float64], NDArray[np.float64]]


def _box_samples(lower: NDArray[np.float64], upper: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """Corners, the minimum-damping face and the interior of the box, shape (64 + 2 n, 6)."""
    rng = np.random.default_rng(0)  # fixed: the grid is deterministic
    corners = np.array(list(itertools.product(*zip(lower, upper))), dtype=np.float64)
    face = lower + rng.random((n, 6)) * (upper - lower)
    face[:, [1, 3, 5]] = lower[[1, 3, 5]]  # least damping: the narrowest peaks
    inner = lower + rng.random((n, 6)) * (upper - lower)
    return np.vstack([corners, face, inner])


def _damped_poles(X: NDArray[np.float64], params: VehicleParams) -> NDArray[np.complex128]:
    """Eigenvalues of A = [[0, I], [-M^-1 K, -M^-1 C]] (eqs. 9-12) for every design, flattened."""
    m_inv = 1.0 / params.mass_diagonal
    K = stiffness_matrix(X, params) * m_inv[None, :, None]
    C = damping_matrix(X, params) * m_inv[None, :, None]
    A = np.zeros((X.shape[0], 10, 10))
    A[:, :5, 5:] = np.eye(5)
    A[:, 5:, :5], A[:, 5:, 5:] = -K, -C
    return np.asarray(np.linalg.eigvals(A).ravel(), dtype=np.complex128)


@lru_cache(maxsize=8)
def box_pole_envelope(
    params: VehicleParams,
    lower: tuple[float, ...] = tuple(DESIGN_LOWER.tolist()),
    upper: tuple[float, ...] = tuple(DESIGN_UPPER.tolist()),
) -> Envelope:
    """(f_j, sigma_j) [Hz]: the least-damped pole per 0.01 Hz of damped frequency over the box.

    A pole s = -2 pi sigma + i 2 pi f_d of the state matrix is a singularity of
    |H(f)|^2 at f = f_d +- i sigma, a distance sigma from the real f axis.
    """
    X = _box_samples(np.asarray(lower, dtype=np.float64), np.asarray(upper, dtype=np.float64), _BOX_SAMPLES)
    s = _damped_poles(X, params)
    s = s[s.imag > 0.0]
    fd, sig = s.imag / (2 * np.pi), -s.real / (2 * np.pi)
    key = np.floor(fd / _BIN_HZ).astype(np.int64)
    order = np.lexsort((sig, key))  # by bin, then sigma ascending
    first = np.r_[True, key[order][1:] != key[order][:-1]]
    keep = order[first]
    f_j, s_j = np.ascontiguousarray(fd[keep]), np.ascontiguousarray(sig[keep])
    for arr in (f_j, s_j):
        arr.flags.writeable = False
    return f_j, s_j


def node_density(
    f: NDArray[np.float64], tau: float, envelope: Envelope, kappa: float = KAPPA, beta: float = BETA
) -> NDArray[np.float64]:
    """rho(f) [nodes/Hz] = beta tau + kappa (sum_j |f - p_j|^-m)^(1/m), with p_0 = 0 (module doc)."""
    f_j = np.r_[0.0, envelope[0]]
    s_j = np.r_[0.0, envelope[1]]
    d2 = (f[:, None] - f_j[None, :]) ** 2 + s_j[None, :] ** 2  # |f - p_j|^2
    near = d2.min(axis=1)
    r = near[:, None] / d2  # in (0, 1]; the nearest pole gives 1
    q = (r ** (0.5 * SHARPNESS)).sum(axis=1)  # >= 1
    return np.asarray(beta * tau + kappa * q ** (1.0 / SHARPNESS) / np.sqrt(near), dtype=np.float64)


@lru_cache(maxsize=64)
def resonance_gauss_grid(
    n_lo: float,
    n_hi: float,
    speed: float,
    params: VehicleParams,
    lower: tuple[float, ...] = tuple(DESIGN_LOWER.tolist()),
    upper: tuple[float, ...] = tuple(DESIGN_UPPER.tolist()),
) -> Grid:
    """Nodes n [cycle/m] and weights of a rule for integral of g(n) dn over [n_lo, n_hi].

    The contract of spectral.py's uniform ln n grid (read-only arrays), plus the
    speed [m/s] (the grid lives in temporal frequency f = v n, eq. 2) and the design
    box whose poles it resolves.
    """
    f_j, s_j = box_pole_envelope(params, lower, upper)
    near = f_j < _FAR * speed * n_hi  # a pole beyond 4 f_hi adds < (1/3)^m of the origin's share anywhere in the band
    env = (f_j[near], s_j[near])
    lf = np.linspace(np.log(speed * n_lo), np.log(speed * n_hi), _FINE)
    r = node_density(np.exp(lf), params.wheelbase / speed, env) * np.exp(lf)  # d u / d ln f
    U = np.r_[0.0, np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(lf))]  # u at each ln f
    panels = max(1, int(np.ceil(U[-1] / ORDER)))
    to_lnf = CubicSpline(U, lf)  # C2 map u -> ln f (PCHIP, only C1, was 1.5x less accurate)
    x, w = np.polynomial.legendre.leggauss(ORDER)
    edges = np.linspace(0.0, U[-1], panels + 1)
    half, mid = 0.5 * np.diff(edges), 0.5 * (edges[1:] + edges[:-1])
    u = (mid[:, None] + half[:, None] * x[None, :]).ravel()
    wu = (half[:, None] * w[None, :]).ravel()
    n = np.exp(to_lnf(u)) / speed
    weights = wu * to_lnf.derivative()(u) * n  # dn = n d(ln f) = n (d ln f / du) du
    for arr in (n, weights):
        arr.flags.writeable = False
    return n, weights
