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

By default the integral uses Gauss-Legendre panels whose node density follows the
distance to the nearest pole of any design in the box (quadrature.py: <= 1e-4
relative at 5-40 m/s, issue 14); ``panels``/``order`` select a uniform grid in ln n
instead. The compiled kernel (kernels/spectral_kernel.py) works on lanes of designs
in real arithmetic so it vectorises like the Newmark kernel.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kernels.spectral_kernel import spectral_sums
from .params import DESIGN_LOWER, DESIGN_UPPER, SPEED_RANGE, VehicleParams, as_design_array, as_params
from .quadrature import resonance_gauss_grid
from .road.iso8608 import DEFAULT_BAND, ISO8608_LIMITS, ROAD_CLASSES, check_band, psd_displacement
from .road.speed import SpeedProfile
from .util.validate import Range, integer, real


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


#: Plausible G_d(n0) [m^3] given as a number (class A's mean is 1.6e-5, H's 0.26); outside it the
#: objectives underflow to 0 or overflow.
GD_RANGE = Range(1e-9, 10.0, "m^3", low_inclusive=True)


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
    return real("road_class G_d(n0)", road_class, GD_RANGE)


def _refuse_profile(speed: Any) -> None:
    """A SpeedProfile (or its (t, v) pairs) is a ValueError here; anything else passes on.

    The oracle is the stationary response at one speed (eq. 2 maps n to f = v n and
    eq. 20 fixes tau = (a + b)/v); a time-varying speed has neither.
    """
    if isinstance(speed, (SpeedProfile, list, tuple)) or (isinstance(speed, np.ndarray) and speed.ndim > 0):
        v = SpeedProfile.of(speed)  # a malformed profile gets its own message
        raise ValueError(
            "the spectral oracle assumes a constant speed (a stationary response); got a speed profile "
            f"with speeds {min(v.speeds):g}..{v.top_speed:g} m/s: use simulate or evaluate_designs"
        )


def spectral_objectives(
    designs: ArrayLike,
    road_class: str | float = "C",
    speed: float = 24.4,
    params: VehicleParams | None = None,
    *,
    band: tuple[float, float] = DEFAULT_BAND,
    level: str = "mean",
    panels: int | None = None,
    order: int | None = None,
    check_bounds: bool = True,
) -> NDArray[np.float64]:
    """Expected RMS [f1 (m/s^2), f2 (m), f3 (m)] on a stationary road, shape (n, 3).

    ``road_class`` is an ISO 8608 letter (its ``level`` G_d(n0)) or G_d(n0) in m^3.
    The band [n_lo, n_hi] (cycles/m) is the one the road synthesis uses, so the
    time-domain objectives on a long single-class road converge to these.

    Quadrature: with ``panels`` and ``order`` None (default) the resonance-adapted
    grid of quadrature.py, which resolves every pole of the design box (widened to
    the designs given): <= 1e-4 relative at 5-40 m/s. Either given selects the
    uniform grid of ``panels`` Gauss-Legendre panels of ``order`` nodes in ln n
    (the other defaults to 48 panels or order 6; ``panels=400, order=8`` converges
    to ~1e-6 over the box).
    """
    params = as_params(params)
    X = as_design_array(designs, check_bounds=check_bounds)
    gd = resolve_class_level(road_class, level)
    _refuse_profile(speed)
    speed = real("speed", speed, SPEED_RANGE)
    n_lo, n_hi = check_band(band)
    n, wn = _grid(X, n_lo, n_hi, speed, params, panels, order)
    omega = 2.0 * np.pi * speed * n  # eq. (2): f = v n
    weight = wn * psd_displacement(n, gd)  # spatial form: G_d(n) dn
    tau = params.wheelbase / speed  # eq. (20)
    p = params
    veh = (p.m_c, p.m_s, p.I_s, p.m_tf, p.m_tr, p.k_tf, p.k_tr, p.c_tf, p.c_tr, p.a, p.b, p.r)
    sums = spectral_sums(
        np.ascontiguousarray(X), veh, omega, weight, np.cos(omega * tau), -np.sin(omega * tau)
    )
    return np.sqrt(sums.T)


def _grid(
    X: NDArray[np.float64], n_lo: float, n_hi: float, speed: float, params: VehicleParams,
    panels: int | None, order: int | None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Nodes n [cycle/m] and weights: the resonance grid, or the uniform ln n grid if asked for."""
    if panels is None and order is None:
        lo = tuple(np.minimum(DESIGN_LOWER, X.min(axis=0)).tolist())  # the box, widened to the designs
        hi = tuple(np.maximum(DESIGN_UPPER, X.max(axis=0)).tolist())
        return resonance_gauss_grid(n_lo, n_hi, speed, params, lo, hi)
    panels = integer("panels", 48 if panels is None else panels, low=1, high=100_000)
    order = integer("order", 6 if order is None else order, low=1, high=64)
    return _log_gauss_grid(n_lo, n_hi, int(panels), int(order))


def frequency_response(
    design: ArrayLike, frequencies: ArrayLike, speed: float, params: VehicleParams | None = None
) -> NDArray[np.complex128]:
    """Complex response of z (5 DOF) to Y_f = 1, Y_r = exp(-i omega tau), shape (n_f, 5).

    A dense reference solve of (K - omega^2 M + i omega C) Z = F, used by tests and by
    anyone who wants the transfer functions themselves.
    """
    from .model import damping_matrix, mass_matrix, stiffness_matrix

    _refuse_profile(speed)
    params = as_params(params)
    X = as_design_array(design, check_bounds=False)
    f = np.atleast_1d(np.asarray(frequencies, dtype=np.float64))
    w = 2.0 * np.pi * f
    K, C, M = stiffness_matrix(X, params)[0], damping_matrix(X, params)[0], mass_matrix(params)
    D = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
    Yr = np.exp(-1j * w * params.wheelbase / speed)
    F = np.zeros((f.size, 5), dtype=np.complex128)
    F[:, 3] = params.k_tf + 1j * w * params.c_tf
    F[:, 4] = (params.k_tr + 1j * w * params.c_tr) * Yr
    return np.asarray(np.linalg.solve(D, F[..., None])[..., 0], dtype=np.complex128)
