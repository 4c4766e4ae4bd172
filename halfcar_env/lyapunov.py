"""Exact stationary RMS of the linear half car on an ISO 8608 road of waviness 2, by Lyapunov.

A third reference beside the spectral oracle (spectral.py) and the time domain
(simulate.py), and the expected RMS of any linear controller (issue 14).

Conventions (every PSD of the project is one-sided):

    spatial height PSD    G_d(n)  = G_d(n0) (n / n0)^-2                  eq. (1), w = 2
    temporal height PSD   G_z(f)  = G_d(f / v) / v = G_d(n0) n0^2 v / f^2   eq. (2)
    road velocity PSD     G_zd(f) = (2 pi f)^2 G_z(f) = (2 pi)^2 G_d(n0) n0^2 v   (flat)

so for w = 2 the road *velocity* under a wheel is white noise. A flat one-sided
PSD G is a white noise xi with E[xi(t) xi(t + s)] = q delta(s), q = G / 2:

    q = 2 pi^2 G_d(n0) n0^2 v  [m^2/s]                       (road_velocity_intensity)

and the state of dx/dt = A x + b xi has the stationary covariance P of
A P + P A' + q b b' = 0 (``scipy.linalg.solve_continuous_lyapunov``). The quarter
car's closed forms follow with this q: sigma^2_acc = q (k_t c^2 + k^2 (M + m)) /
(2 M^2 c) and sigma^2_travel = q (M + m) / (2 c) (tire damping 0).

Road models (the spectral integral each one equals exactly):

* ``road="white"``: dz_R/dt = xi, i.e. G_d(n) on 0 < n < inf: the spectral oracle with
  band (0, inf). z_R is a random walk, so the car is written relative to the road's
  quasi-static rigid follow-up z = e + G z_R (``quasi_static_follow``: no spring
  stretched), with absolute velocities v:  de/dt = v - G xi,  M dv/dt = -K e - C v +
  c_t xi + E u  (eqs. 9-13). Tire deflections, travels and the seat acceleration are
  stationary functions of (e, v). A feedback must then be translation invariant,
  K[:, :5] G + K_road = 0, else the variances are infinite (ValueError).
* ``road="ou"``: dz_R/dt = -alpha z_R + xi, alpha = 2 pi n_lo v (the road model of
  baselines/lqr.py), i.e. the spatial PSD G_d(n) n^2 / (n^2 + n_lo^2) on 0 < n < inf.
  The road heights are states, so any road-height feedback K_road is allowed.

Neither model has the ISO band's upper cut-off n_hi (DEFAULT_BAND): the band-limited
spectral oracle is lower, mostly in the tire deflections at low speed (up to 24 % in
f3 at 5 m/s, under 3 % at 24.4 m/s).

Wheelbase delay, xi_r(t) = xi_f(t - tau), tau = (a + b) / v (eq. 20):

* ``delay="exact"`` (default): from x = integral_0^inf e^{As} (b_f xi(t-s) + b_r xi(t-tau-s)) ds,
  P = q [P0 + e^{A tau} X + (e^{A tau} X)'] with A P0 + P0 A' + b_f b_f' + b_r b_r' = 0
  and A X + X A' + b_f b_r' = 0. No approximation.
* ``delay="pade"``: xi_r = R(s) xi_f, R a cascade of [4/4] Pade sections of
  exp(-s tau / k), each realised in p = s tau / k (well conditioned); one augmented
  Lyapunov equation. The automatic order 4 ceil(tau / 12.5 ms) (>= 8) is within 1e-8
  of "exact" over the design box at 5-40 m/s.
* ``delay="independent"``: the front and rear roads uncorrelated (each axle alone).

The equations are solved in element-extension coordinates (seat, suspensions, tires;
model.connectivity) so that the seat acceleration is no difference of large numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Final

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from .model import connectivity, state_space
from .params import SPEED_RANGE, VehicleParams, as_design_array, as_params
from .road.iso8608 import DEFAULT_BAND, N0, WAVINESS
from .spectral import _refuse_profile, resolve_class_level
from .util.validate import Range, choice, integer, real, shown

__all__ = [
    "DELAYS", "OUTPUT_NAMES", "OUTPUT_UNITS", "ROAD_MODELS", "Feedback", "LyapunovOptions",
    "default_pade_order", "lyapunov_objectives", "pade_delay", "quasi_static_follow",
    "road_velocity_intensity", "stationary_rms",
]  # fmt: skip

Array = NDArray[np.float64]
System = tuple[Array, Array, Array]  # (A, B, C) of one linear set-up

#: Outputs of :func:`stationary_rms`, in column order, and their units.
OUTPUT_NAMES: Final[tuple[str, ...]] = (
    "seat_acc", "tire_front", "tire_rear", "travel_front", "travel_rear", "force_front", "force_rear",
)  # fmt: skip
OUTPUT_UNITS: Final[tuple[str, ...]] = ("m/s^2", "m", "m", "m", "m", "N", "N")
DELAYS: Final[tuple[str, ...]] = ("exact", "pade", "independent")
ROAD_MODELS: Final[tuple[str, ...]] = ("white", "ou")
PADE_SECTION: Final[int] = 4  # order m of each cascaded [m/m] Pade section
PADE_SECTION_DELAY: Final[float] = 0.0125  # [s] largest delay per section of the automatic order
MAX_PADE_ORDER: Final[int] = 2000
#: Plausible ranges: the OU road's corner [cycle/m] and an actuator lag [s].
N_LO_RANGE: Final[Range] = Range(0.0, 100.0, "cycle/m")
LAG_RANGE: Final[Range] = Range(0.0, 10.0, "s", low_inclusive=True)


@dataclass(frozen=True)
class LyapunovOptions:
    """How the road and the wheelbase delay are modelled (module docstring)."""

    road: str = "white"  # "white": G_d(n) on (0, inf); "ou": G_d(n) n^2 / (n^2 + n_lo^2)
    n_lo: float = DEFAULT_BAND[0]  # [cycle/m] corner of the "ou" road
    delay: str = "exact"  # "exact", "pade" or "independent"
    pade_order: int | None = None  # [-] order of the Pade delay; None: default_pade_order(tau)
    level: str = "mean"  # G_d(n0) of a class letter: "lower", "mean" or "upper" limit

    def __post_init__(self) -> None:
        choice("road", self.road, ROAD_MODELS)
        choice("delay", self.delay, DELAYS)
        object.__setattr__(self, "n_lo", real("n_lo", self.n_lo, N_LO_RANGE))
        if self.pade_order is not None:
            object.__setattr__(self, "pade_order", integer("pade_order", self.pade_order, low=1, high=MAX_PADE_ORDER))


@dataclass(frozen=True, eq=False)
class Feedback:
    """A linear controller: u = -K x - K_road [z_Rf, z_Rr] [N], u the actuator forces.

    x is the 10-state vector of :func:`halfcar_env.model.state_space`
    ([z, dz/dt]), followed by the two actuator forces [N] when ``actuator_lag`` > 0:
    the forces then follow the command u through df/dt = (u - f) / lag. K is (2, 10)
    or, with a lag, (2, 10) or (2, 12); K_road is (2, 2) [N/m].
    """

    gain: Array  # K (2, n_x)
    road_gain: Array  # K_road (2, 2) [N/m]
    actuator_lag: float = 0.0  # [s]

    @classmethod
    def of(cls, gain: ArrayLike | None, road_gain: ArrayLike | None, actuator_lag: float = 0.0) -> Feedback:
        """Validated gains; None is no feedback (the passive car)."""
        lag = real("actuator_lag", actuator_lag, LAG_RANGE)
        n_x = 12 if lag > 0.0 else 10
        K = np.zeros((2, n_x)) if gain is None else _matrix("gain", gain)
        if lag > 0.0 and K.shape == (2, 10):
            K = np.hstack([K, np.zeros((2, 2))])  # no feedback of the lag forces
        if K.shape != (2, n_x):
            want = "(2, 10) or (2, 12)" if lag > 0.0 else "(2, 10) (a (2, 12) gain needs actuator_lag > 0)"
            raise ValueError(f"gain must have shape {want} (model.state_space order), got {K.shape}")
        K_road = np.zeros((2, 2)) if road_gain is None else _matrix("road_gain", road_gain)
        if K_road.shape != (2, 2):
            raise ValueError(f"road_gain must have shape (2, 2) [N/m], got {K_road.shape}")
        return cls(K, K_road, lag)


def _matrix(name: str, value: ArrayLike) -> Array:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a matrix of real numbers, got {shown(value)}") from None
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite (no NaN or inf)")
    return arr


# ------------------------------------------------------------------ building blocks


def road_velocity_intensity(gd_n0: float, speed: float) -> float:
    """q = 2 pi^2 G_d(n0) n0^2 v [m^2/s]: E[dz_R(t) dz_R(t + s)] = q delta(s) for w = 2 (eqs. 1-2)."""
    return 2.0 * math.pi**2 * gd_n0 * N0**2 * speed


def quasi_static_follow(params: VehicleParams | None = None) -> Array:
    """G (5, 2): z = G [z_Rf, z_Rr] moves the car rigidly with no spring stretched.

    z_s - a theta = z_Rf, z_s + b theta = z_Rr, so theta = (z_Rr - z_Rf) / L,
    z_s = (b z_Rf + a z_Rr) / L, z_c = z_s - r theta, z_tf = z_Rf, z_tr = z_Rr (L = a + b).
    """
    p = as_params(params)
    a, b, r, L = p.a, p.b, p.r, p.wheelbase
    return np.array([[(b + r) / L, (a - r) / L], [b / L, a / L], [-1 / L, 1 / L], [1.0, 0.0], [0.0, 1.0]])


def default_pade_order(tau: float) -> int:
    """4 ceil(tau / 12.5 ms), at least 8: within 1e-8 of the exact delay over the box at 5-40 m/s."""
    return PADE_SECTION * max(2, math.ceil(tau / PADE_SECTION_DELAY))


def _pade_section(tau: float, m: int) -> tuple[Array, Array, Array, Array]:
    """(A, B, C, D) of the [m/m] Pade approximant of exp(-s tau), R(p) = P(-p) / P(p), p = s tau.

    Realised in p (O(1) coefficients, controllable canonical form), then time-scaled
    (A = a / tau, B = b / tau): well conditioned at any tau.
    """
    c = [math.factorial(2 * m - j) * math.factorial(m)
         / (math.factorial(2 * m) * math.factorial(j) * math.factorial(m - j)) for j in range(m + 1)]  # fmt: skip
    den = np.array(c[::-1]) / c[m]  # monic, highest power of p first
    num = den * np.array([(-1.0) ** j for j in range(m, -1, -1)])
    a = np.zeros((m, m))
    a[0, :] = -den[1:]
    a[1:, :-1] = np.eye(m - 1)
    b = np.zeros((m, 1))
    b[0, 0] = 1.0
    C = (num[1:] - num[0] * den[1:])[None, :]
    return a / tau, b / tau, C, np.array([[num[0]]])


def pade_delay(tau: float, order: int) -> tuple[Array, Array, Array, Array]:
    """(A, B, C, D) of exp(-s tau) [tau in s] as a cascade of [m/m] Pade sections, m <= 4."""
    tau = real("tau", tau, Range(0.0, None, "s"))
    order = integer("order", order, low=1, high=MAX_PADE_ORDER)
    k = max(1, math.ceil(order / PADE_SECTION))
    orders = [order // k + (1 if i < order % k else 0) for i in range(k)]
    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1)
    for m in orders:  # series connection: the output of one section drives the next
        a2, b2, c2, d2 = _pade_section(tau / k, m)
        n1 = A.shape[0]
        A = np.block([[A, np.zeros((n1, m))], [b2 @ C, a2]])
        B = np.vstack([B, b2 @ D])
        C = np.hstack([d2 @ C, c2])
        D = d2 @ D
    return A, B, C, D


def _plant(design: Array, params: VehicleParams, lag: float) -> System:
    """(A, B_u, B_w) of model.state_space (eq. 9), the actuator lag's two force states appended."""
    A, B_u, B_w = state_space(design, params)
    if lag <= 0.0:
        return A, B_u, B_w
    A = np.block([[A, B_u], [np.zeros((2, 10)), -np.eye(2) / lag]])
    return A, np.vstack([np.zeros((10, 2)), np.eye(2) / lag]), np.vstack([B_w, np.zeros((2, 4))])


def _output_rows(A: Array, n: int, params: VehicleParams) -> Array:
    """Rows (5, n) of seat acc, z_tf, z_tr and the two travels on the plant state."""
    C = np.zeros((5, n))
    C[0, :10] = A[5, :10]  # seat acc d2z_c/dt2 = (A x)[5]: no input reaches the seat directly
    C[1, 3], C[2, 4] = 1.0, 1.0
    C[3, [1, 2, 3]] = (1.0, -params.a, -1.0)  # z_s - a theta - z_tf
    C[4, [1, 2, 4]] = (1.0, params.b, -1.0)  # z_s + b theta - z_tr
    return C


def _force_rows(fb: Feedback, n: int, road_cols: int | None) -> Array:
    """Rows (2, n) of the actuator forces: the lag states, or u = -K x (- K_road z_R)."""
    rows = np.zeros((2, n))
    if fb.actuator_lag > 0.0:
        rows[:, 10:12] = np.eye(2)
        return rows
    rows[:, :10] = -fb.gain
    if road_cols is not None:
        rows[:, road_cols : road_cols + 2] = -fb.road_gain
    return rows


def _white_system(plant: System, fb: Feedback, params: VehicleParams) -> System:
    """(A_cl, B_xi (n, 2), C_out) in road-relative coordinates [e, v, (f)] (module doc)."""
    A, B_u, B_w = plant
    n = A.shape[0]
    G = quasi_static_follow(params)
    leak = fb.gain[:, :5] @ G + fb.road_gain  # force per absolute road height: must vanish
    if np.abs(leak).max() > 1e-9 * max(np.abs(fb.gain[:, :5] @ G).max(), np.abs(fb.road_gain).max(), 1.0):
        raise ValueError(
            "road='white' needs a translation-invariant feedback, gain[:, :5] @ G + road_gain = 0 "
            "(G = quasi_static_follow(params)); use road='ou' for a feedback of absolute road heights"
        )
    B = np.zeros((n, 2))
    B[:5] = -G  # de/dt = v - G xi
    B[:, 0] += B_w[:, 1]  # tire damper c_tf xi_f / m_tf
    B[:, 1] += B_w[:, 3]
    C = np.vstack([_output_rows(A, n, params), _force_rows(fb, n, None)])  # all invariant under z -> z + G z_R
    return A - B_u @ fb.gain, B, C


def _ou_system(plant: System, fb: Feedback, params: VehicleParams, alpha: float) -> System:
    """(A_cl, B_xi, C_out) with the road heights [z_Rf, z_Rr] appended as first-order states."""
    A, B_u, B_w = plant
    n = A.shape[0]
    H = np.array([[1.0, 0.0], [-alpha, 0.0], [0.0, 1.0], [0.0, -alpha]])  # w = H z_R + E xi
    E = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    A_cl = np.block([[A - B_u @ fb.gain, B_w @ H - B_u @ fb.road_gain], [np.zeros((2, n)), -alpha * np.eye(2)]])
    B = np.vstack([B_w @ E, np.eye(2)])
    C = np.hstack([_output_rows(A, n, params), np.zeros((5, 2))])
    C[1, n], C[2, n + 1] = -1.0, -1.0  # tire deflections z_t - z_R
    return A_cl, B, np.vstack([C, _force_rows(fb, n + 2, n)])


def _extension_coordinates(system: System, params: VehicleParams, lag: bool) -> System:
    """Similarity x' = T x, T = diag(E, E, I): the first 10 states become element extensions.

    E stacks the extension vectors of model.connectivity, so outputs such as the seat
    acceleration -(k_s u_c + c_s du_c/dt) / m_c need no cancellation of large absolute
    displacements. Lag forces [N] are scaled by 1 / k_tf to metres like the other states.
    """
    A, B, C = system
    e = connectivity(params)
    E = np.stack([e["seat"], e["front"], e["rear"], e["tire_front"], e["tire_rear"]])
    T = np.eye(A.shape[0])
    T[:5, :5] = T[5:10, 5:10] = E
    if lag:
        T[10, 10] = T[11, 11] = 1.0 / params.k_tf
    T_inv = np.linalg.inv(T)
    return T @ A @ T_inv, T @ B, C @ T_inv


def _lyap(A: Array, Q: Array) -> Array:
    """X with A X + X A' + Q = 0."""
    return np.asarray(sla.solve_continuous_lyapunov(A, -Q), dtype=np.float64)


def _covariance(A: Array, B: Array, tau: float, opts: LyapunovOptions) -> Array:
    """State covariance per unit q when xi_f = xi(t) drives B[:, 0] and xi_r = xi(t - tau) B[:, 1]."""
    b_f, b_r = B[:, :1], B[:, 1:]
    if opts.delay == "pade":
        Ad, Bd, Cd, Dd = pade_delay(tau, opts.pade_order or default_pade_order(tau))
        A_aug = np.block([[A, b_r @ Cd], [np.zeros((Ad.shape[0], A.shape[0])), Ad]])
        b = np.vstack([b_f + b_r @ Dd, Bd])
        return _lyap(A_aug, b @ b.T)[: A.shape[0], : A.shape[0]]
    P0 = _lyap(A, b_f @ b_f.T + b_r @ b_r.T)
    if opts.delay == "independent":
        return P0
    S = sla.expm(A * tau) @ _lyap(A, b_f @ b_r.T)
    return np.asarray(P0 + S + S.T, dtype=np.float64)


def _one_design(x: Array, params: VehicleParams, q: float, speed: float, fb: Feedback,
                opts: LyapunovOptions) -> Array:  # fmt: skip
    """RMS of OUTPUT_NAMES for one design, shape (7,)."""
    plant = _plant(x[None, :], params, fb.actuator_lag)
    if opts.road == "white":
        system = _white_system(plant, fb, params)
    else:
        system = _ou_system(plant, fb, params, 2.0 * math.pi * opts.n_lo * speed)
    abscissa = float(np.linalg.eigvals(system[0]).real.max())
    if abscissa >= 0.0:
        raise ValueError(f"the (closed-loop) system is not asymptotically stable: max Re(eigenvalue) = {abscissa:.3g} 1/s")
    A, B, C = _extension_coordinates(system, params, fb.actuator_lag > 0.0)
    P = q * _covariance(A, B, params.wheelbase / speed, opts)
    var = np.einsum("ij,jk,ik->i", C, P, C)
    scale = np.abs(C) @ np.sqrt(np.abs(np.diag(P)))  # a variance below rounding of its terms is 0
    if not (np.isfinite(var).all() and (var[:5] > 0.0).all() and (var[5:] >= -1e-9 * scale[5:] ** 2).all()):
        raise FloatingPointError(f"the Lyapunov solve failed (ill-conditioned system?): variances {var}")
    return np.sqrt(np.maximum(var, 0.0))


# ----------------------------------------------------------------------- public


def stationary_rms(
    designs: ArrayLike,
    road_class: str | float = "C",
    speed: float = 24.4,
    params: VehicleParams | None = None,
    *,
    gain: ArrayLike | None = None,
    road_gain: ArrayLike | None = None,
    actuator_lag: float = 0.0,
    road: str = "white",
    n_lo: float = DEFAULT_BAND[0],
    delay: str = "exact",
    pade_order: int | None = None,
    level: str = "mean",
    waviness: float = WAVINESS,
    check_bounds: bool = True,
) -> Array:
    """Stationary RMS of :data:`OUTPUT_NAMES` per design, shape (n, 7) (units :data:`OUTPUT_UNITS`).

    Seat acceleration [m/s^2], front and rear tire deflection [m], front and rear
    suspension travel [m], front and rear actuator force [N] (0 for the passive car),
    exact for the road model chosen (module docstring). ``road_class`` is an ISO 8608
    letter (its ``level`` G_d(n0)) or G_d(n0) [m^3]; ``speed`` [m/s] is constant.
    ``gain`` K, ``road_gain`` K_road and ``actuator_lag`` [s] give the controller
    u = -K x - K_road [z_Rf, z_Rr] (:class:`Feedback`; the same for every design).
    Only waviness 2 makes the road velocity white; other values are a ValueError.
    """
    if real("waviness", waviness) != WAVINESS:
        raise ValueError(f"waviness must be {WAVINESS:g} for the Lyapunov oracle (a white road velocity), "
                         f"got {waviness!r}")  # fmt: skip
    params = as_params(params)
    if params.nonlinear:
        raise ValueError("the Lyapunov oracle is linear: params has nonlinear elements on (VehicleParams.nonlinear)")
    X = as_design_array(designs, check_bounds=check_bounds)
    _refuse_profile(speed)
    speed = real("speed", speed, SPEED_RANGE)
    opts = LyapunovOptions(road=road, n_lo=n_lo, delay=delay, pade_order=pade_order, level=level)
    fb = Feedback.of(gain, road_gain, actuator_lag)
    q = road_velocity_intensity(resolve_class_level(road_class, level), speed)
    return np.stack([_one_design(x, params, q, speed, fb, opts) for x in X])


def lyapunov_objectives(
    designs: ArrayLike,
    road_class: str | float = "C",
    speed: float = 24.4,
    params: VehicleParams | None = None,
    *,
    gain: ArrayLike | None = None,
    road_gain: ArrayLike | None = None,
    actuator_lag: float = 0.0,
    road: str = "white",
    n_lo: float = DEFAULT_BAND[0],
    delay: str = "exact",
    pade_order: int | None = None,
    level: str = "mean",
    waviness: float = WAVINESS,
    check_bounds: bool = True,
) -> Array:
    """Expected [f1 (m/s^2), f2 (m), f3 (m)] (eqs. 22-24) per design, shape (n, 3).

    The first three columns of :func:`stationary_rms` (same arguments). With
    ``road="white"`` this is :func:`halfcar_env.spectral_objectives` on the band
    (0, inf), exactly.
    """
    rms = stationary_rms(
        designs, road_class, speed, params, gain=gain, road_gain=road_gain, actuator_lag=actuator_lag,
        road=road, n_lo=n_lo, delay=delay, pade_order=pade_order, level=level, waviness=waviness,
        check_bounds=check_bounds,
    )  # fmt: skip
    return np.ascontiguousarray(rms[:, :3])
