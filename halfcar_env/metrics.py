"""Performance metrics of the 5-DOF half-car (Fossati & Miguel, section 4.3).

Conventions
-----------
Generalized coordinates ``z = [z_c, z_s, theta, z_tf, z_tr]`` are absolute and
measured from static equilibrium. Attachment-point displacements (NOTES item 2):
seat ``z_s - r*theta``, front ``z_s - a*theta``, rear ``z_s + b*theta``, so a
positive ``theta`` lowers the front. Time is always the last axis.

Contents
--------
* paper objectives f1-f3, eqs. (22)-(24), discretised as RMS over all samples;
* suspension working space (section 4.3), static and dynamic tire loads;
* the ISO 2631-1:1997 Wk weighting (Annex A), analog response and a digital
  realisation for weighted seat-acceleration RMS;
* :func:`episode_metrics`, a one-call summary for the leaderboard.
"""

from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike, NDArray

from .params import STANDARD_GRAVITY, VehicleParams, static_wheel_loads
from .util.validate import as_finite_array, positive

__all__ = [
    "EpisodeMetrics",
    "ROAD_SIGNALS",
    "STANDARD_GRAVITY",
    "WorkingSpace",
    "WK_PARAMETERS",
    "dynamic_tire_force",
    "dynamic_tire_load_ratio",
    "episode_metrics",
    "paper_objectives",
    "rms",
    "static_wheel_loads",
    "tire_liftoff_count",
    "wk_frequency_response",
    "wk_sos",
    "wk_weighted_rms",
    "working_space",
    "mtvv",
    "vdv",
]

#: ISO 2631-1:1997 Annex A, Table A.2, row Wk (frequencies in Hz). Q1 = Q2 =
#: 1/sqrt(2) makes the band limits 2nd-order Butterworth sections.
WK_PARAMETERS: dict[str, float] = {
    "f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63,
    "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91,
}

# --------------------------------------------------------------------------
# RMS and the paper's objectives
# --------------------------------------------------------------------------
def rms(signal: ArrayLike, axis: int = -1) -> NDArray[np.float64]:
    """Root mean square ``sqrt(mean(x**2))`` over ``axis``.

    Discretisation of eqs. (22)-(24): the integral mean over [0, T] is taken
    as the plain mean over *all* samples (uniform time step), no trapezoid
    weights, so the result does not depend on how end points are treated.
    """
    x = as_finite_array("signal", signal, min_ndim=1)
    try:
        n = x.shape[axis]
    except IndexError as exc:
        raise ValueError(f"axis {axis} is out of range for signal of shape "
                         f"{x.shape}") from exc
    if n == 0:
        raise ValueError("signal has no samples along the RMS axis")
    return np.sqrt(np.mean(np.square(x), axis=axis))


def paper_objectives(seat_acc: ArrayLike, z_tf: ArrayLike, z_rf: ArrayLike,
                     z_tr: ArrayLike, z_rr: ArrayLike) -> NDArray[np.float64]:
    """Objectives ``[f1, f2, f3]`` of eq. (21).

    f1 = RMS seat acceleration [m/s^2] (eq. 22), f2 = RMS(z_tf - z_Rf) [m]
    (eq. 23), f3 = RMS(z_tr - z_Rr) [m] (eq. 24). Inputs share the time length
    (last axis) and broadcast over leading batch dimensions; the result has
    shape ``batch + (3,)``.
    """
    names = ("seat_acc", "z_tf", "z_rf", "z_tr", "z_rr")
    arrs = [as_finite_array(n, v, min_ndim=1)
            for v, n in zip((seat_acc, z_tf, z_rf, z_tr, z_rr), names)]
    lengths = {n: a.shape[-1] for n, a in zip(names, arrs)}
    if len(set(lengths.values())) != 1:
        raise ValueError(f"all inputs need the same number of time samples "
                         f"(last axis), got {lengths}")
    try:
        acc, ztf, zrf, ztr, zrr = np.broadcast_arrays(*arrs)
    except ValueError as exc:
        raise ValueError(f"batch dimensions do not broadcast: "
                         f"{[a.shape for a in arrs]}") from exc
    f1 = rms(acc)              # eq. (22)
    f2 = rms(ztf - zrf)        # eq. (23)
    f3 = rms(ztr - zrr)        # eq. (24)
    return np.stack([f1, f2, f3], axis=-1)


# --------------------------------------------------------------------------
# working space and tire loads
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class WorkingSpace:
    """Suspension deflections (section 4.3); positive = suspension extended."""

    front: NDArray[np.float64]
    rear: NDArray[np.float64]
    front_rms: NDArray[np.float64]
    rear_rms: NDArray[np.float64]
    front_max_abs: NDArray[np.float64]
    rear_max_abs: NDArray[np.float64]


def working_space(z: ArrayLike, a: float, b: float) -> WorkingSpace:
    """Front ``z_s - a*theta - z_tf`` and rear ``z_s + b*theta - z_tr``.

    ``z`` has shape ``(..., 5, n_t)``. Signs follow section 4.3 and the
    attachment points of NOTES item 2, so pure pitch gives opposite signs.
    """
    zz = as_finite_array("z", z, min_ndim=2)
    if zz.shape[-2] != 5 or zz.shape[-1] == 0:
        raise ValueError(f"z must have shape (..., 5, n_t) with n_t >= 1, "
                         f"got {zz.shape}")
    a_ = positive("a", a)
    b_ = positive("b", b)
    z_s, theta, z_tf, z_tr = zz[..., 1, :], zz[..., 2, :], zz[..., 3, :], zz[..., 4, :]
    front = z_s - a_ * theta - z_tf
    rear = z_s + b_ * theta - z_tr
    return WorkingSpace(front=front, rear=rear, front_rms=rms(front),
                        rear_rms=rms(rear),
                        front_max_abs=np.max(np.abs(front), axis=-1),
                        rear_max_abs=np.max(np.abs(rear), axis=-1))


def dynamic_tire_force(k_t: float, c_t: float, z_road: ArrayLike, zd_road: ArrayLike,
                       z_tire: ArrayLike, zd_tire: ArrayLike) -> NDArray[np.float64]:
    """Dynamic tire force ``k_t*(z_R - z_t) + c_t*(zd_R - zd_t)`` [N].

    Positive means extra compression (the road pushes the wheel up), the
    force that eqs. (7)-(8) apply to the wheel on top of the static load.
    """
    k = positive("k_t", k_t)
    c = positive("c_t", c_t, allow_zero=True)
    zr = as_finite_array("z_road", z_road)
    zdr = as_finite_array("zd_road", zd_road)
    zt = as_finite_array("z_tire", z_tire)
    zdt = as_finite_array("zd_tire", zd_tire)
    try:
        return k * (zr - zt) + c * (zdr - zdt)
    except ValueError as exc:
        raise ValueError(f"road and tire signals do not broadcast: {zr.shape}, "
                         f"{zdr.shape}, {zt.shape}, {zdt.shape}") from exc


def dynamic_tire_load_ratio(tire_force_dynamic: ArrayLike,
                            static_load: float) -> NDArray[np.float64]:
    """RMS(dynamic tire force) / static load (dimensionless, over last axis)."""
    return rms(tire_force_dynamic) / positive("static_load", static_load)


def tire_liftoff_count(tire_force_dynamic: ArrayLike, static_load: float) -> int:
    """Samples where ``static_load + dynamic force < 0`` (the tire would lift off).

    The linear tire model keeps pulling the wheel down through zero contact
    force, so this count flags episodes where that model is no longer physical.
    """
    f = as_finite_array("tire_force_dynamic", tire_force_dynamic)
    return int(np.count_nonzero(positive("static_load", static_load) + f < 0.0))


# --------------------------------------------------------------------------
# ISO 2631-1 Wk weighting
# --------------------------------------------------------------------------
def _wk_analog_sections() -> list[tuple[NDArray[np.float64], NDArray[np.float64], float]]:
    """Annex A sections as (num, den, prewarp frequency [Hz]), polynomials in s.

    Written with positive powers of s (Hh = s^2/(s^2 + sqrt2*w1*s + w1^2)
    rather than 1/(1 + sqrt2*w1/s + (w1/s)^2)) so H(0) evaluates without a
    division by zero; the two forms are algebraically identical.
    """
    p = WK_PARAMETERS
    w1, w2, w3, w4, w5, w6 = (2.0 * np.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6"))
    q1 = q2 = 1.0 / np.sqrt(2.0)
    q4, q5, q6 = p["Q4"], p["Q5"], p["Q6"]
    hh = (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / q1, w1 ** 2]), p["f1"])
    hl = (np.array([0.0, 0.0, w2 ** 2]), np.array([1.0, w2 / q2, w2 ** 2]), p["f2"])
    # Ht = (1 + s/w3)/(1 + s/(Q4 w4) + (s/w4)^2), multiplied through by w4^2.
    ht = (np.array([0.0, w4 ** 2 / w3, w4 ** 2]), np.array([1.0, w4 / q4, w4 ** 2]), p["f4"])
    # Hs = (w5/w6)^2 (1 + s/(Q5 w5) + (s/w5)^2)/(1 + s/(Q6 w6) + (s/w6)^2),
    # multiplied through by w6^2: the (w5/w6)^2 factor cancels into w5^2 terms.
    hs = (np.array([1.0, w5 / q5, w5 ** 2]), np.array([1.0, w6 / q6, w6 ** 2]),
          float(np.sqrt(p["f5"] * p["f6"])))
    return [hh, hl, ht, hs]


def wk_frequency_response(f: ArrayLike) -> NDArray[np.complex128]:
    """Complex Wk response ``H = Hh*Hl*Ht*Hs`` at ``s = j*2*pi*f`` (Annex A).

    ``|H|`` reproduces ISO 2631-1 Table 3 (e.g. 0.418 at 0.5 Hz, 1.039 at 5 Hz).
    """
    ff = as_finite_array("f", f)
    s = 2j * np.pi * ff
    h = np.ones_like(s)
    for num, den, _ in _wk_analog_sections():
        h = h * np.polyval(num, s) / np.polyval(den, s)
    return h


def _check_fs(fs: Any) -> float:
    try:
        fs_ = float(fs)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"fs must be a real number in Hz, got {fs!r}") from exc
    limit = 2.0 * WK_PARAMETERS["f2"]
    if not np.isfinite(fs_) or fs_ <= limit:
        raise ValueError(
            f"fs = {fs_} Hz is too low for the Wk filter: the sampling rate must "
            f"exceed twice the {WK_PARAMETERS['f2']:g} Hz band limit (> {limit:g} Hz), "
            f"otherwise the low-pass corner cannot be represented (time step < "
            f"{1e3 / limit:g} ms)")
    return fs_


@functools.lru_cache(maxsize=32)
def _wk_sos_cached(fs: float) -> NDArray[np.float64]:
    rows = []
    for num, den, f_warp in _wk_analog_sections():
        # Bilinear transform pre-warped at each section's own corner: passing
        # fs_eff = pi*f0/tan(pi*f0/fs) to scipy's bilinear maps f0 exactly,
        # so the 100 Hz band limit stays at 100 Hz instead of shrinking
        # towards fs/2. Lower sections barely warp but get the same treatment.
        fs_eff = np.pi * f_warp / np.tan(np.pi * f_warp / fs)
        b, a = scipy.signal.bilinear(num, den, fs=fs_eff)
        b = np.concatenate([np.zeros(3 - b.size), b])
        a = np.concatenate([np.zeros(3 - a.size), a])
        rows.append(np.concatenate([b / a[0], a / a[0]]))
    sos = np.array(rows, dtype=np.float64)
    sos.setflags(write=False)  # shared by every caller through the cache
    return sos


def wk_sos(fs: float) -> NDArray[np.float64]:
    """Second-order sections (4 x 6, read-only) of a digital Wk filter.

    Realisation: one biquad per Annex A section (Hh, Hl, Ht, Hs), each by the
    bilinear transform pre-warped at its characteristic frequency (f1, f2, f4
    and sqrt(f5*f6)). At fs = 1000 Hz it matches the analog response within
    0.05 dB below 50 Hz (0.12 dB at 80 Hz, 0.3 dB at 100 Hz; without
    pre-warping the errors double). Cached per ``fs``; ``fs`` must exceed
    200 Hz, and ~500 Hz or more keeps the error below 0.2 dB up to 50 Hz.
    """
    return _wk_sos_cached(_check_fs(fs))


def wk_weighted_rms(acc: ArrayLike, fs: float, *, skip: float = 0.0) -> NDArray[np.float64]:
    """Wk-weighted RMS of an acceleration signal (time on the last axis).

    Filters with :func:`scipy.signal.sosfilt` from rest (zero initial state,
    which matches a simulation starting at static equilibrium) and returns the
    RMS of the output after discarding the first ``skip`` seconds, e.g. to
    drop the filter transient of a test tone.
    """
    fs_ = _check_fs(fs)
    x = as_finite_array("acc", acc, min_ndim=1)
    skip_ = positive("skip", skip, allow_zero=True)
    n_skip = int(round(skip_ * fs_))
    if n_skip >= x.shape[-1]:
        raise ValueError(f"skip = {skip_} s removes all {x.shape[-1]} samples")
    # sosfilt's Cython kernel refuses read-only buffers; copying the 4x6
    # cached array is cheap and keeps the cache itself immutable.
    y = scipy.signal.sosfilt(wk_sos(fs_).copy(), x, axis=-1)
    return rms(y[..., n_skip:])


# --------------------------------------------------------------------------
# vibration dose value and MTVV (ISO 2631-1:1997, 6.3)
# --------------------------------------------------------------------------
def _weighted(signal: ArrayLike, dt: float, weighting: str | None) -> tuple[NDArray[np.float64], float]:
    x = as_finite_array("signal", signal, min_ndim=1)
    dt_ = positive("dt", dt, "s")
    if weighting not in ("wk", None):
        raise ValueError(f"weighting must be 'wk' or None, got {weighting!r}")
    if weighting == "wk":
        x = scipy.signal.sosfilt(wk_sos(1.0 / dt_).copy(), x, axis=-1)
    return x, dt_


def vdv(signal: ArrayLike, dt: float, weighting: str | None = "wk") -> NDArray[np.float64]:
    """Vibration dose value [m/s^1.75] of an acceleration signal (time on the last axis).

    ``VDV = (integral a_w(t)^4 dt)^(1/4)`` (ISO 2631-1, eq. 8), ``a_w`` the Wk-weighted
    acceleration (``weighting="wk"``) or the signal itself (None); the integral is the
    rectangle sum over the samples. For a sine of amplitude A over T (whole periods)
    it is ``(3 T / 8)^(1/4) A``.
    """
    x, dt_ = _weighted(signal, dt, weighting)
    return np.asarray((np.sum(x**4, axis=-1) * dt_) ** 0.25)


def mtvv(signal: ArrayLike, dt: float, weighting: str | None = "wk", tau: float = 1.0) -> NDArray[np.float64]:
    """Maximum transient vibration value [m/s^2]: the largest running RMS (ISO 2631-1, eq. 6).

    ``a_w(t0) = (1/tau integral_{t0 - tau}^{t0} a_w^2 dt)^(1/2)`` with the linear
    integration time ``tau`` (1 s, as the standard recommends); before ``tau`` has
    elapsed the window holds the samples so far.
    """
    x, dt_ = _weighted(signal, dt, weighting)
    w = max(1, int(round(positive("tau", tau, "s") / dt_)))
    c = np.cumsum(x * x, axis=-1)
    run = c.copy()
    run[..., w:] = c[..., w:] - c[..., :-w]
    return np.asarray(np.sqrt(run.max(axis=-1) * dt_ / (w * dt_)))


# --------------------------------------------------------------------------
# episode summary
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class EpisodeMetrics:
    """One-episode summary used by the leaderboard (SI units)."""

    seat_acc_rms: float                  # f1, eq. (22) [m/s^2]
    seat_acc_wk_rms: float               # ISO 2631-1 Wk-weighted [m/s^2]
    tire_defl_front_rms: float           # f2, eq. (23) [m]
    tire_defl_rear_rms: float            # f3, eq. (24) [m]
    working_space_front_rms: float       # [m]
    working_space_front_max: float       # max |.| [m]
    working_space_rear_rms: float        # [m]
    working_space_rear_max: float        # max |.| [m]
    travel_limit_hits: int               # samples beyond travel_limit, both sides
    tire_liftoff_count: int              # samples with negative contact force, both
    dynamic_tire_load_ratio_front: float
    dynamic_tire_load_ratio_rear: float

    def as_dict(self) -> dict[str, float | int]:
        """Plain dict (for JSON/CSV leaderboard rows)."""
        return asdict(self)


ROAD_SIGNALS = ("z_road_f", "zd_road_f", "z_road_r", "zd_road_r")


def episode_metrics(t: ArrayLike, z: ArrayLike, zd: ArrayLike, zdd: ArrayLike, road: ArrayLike,
                    params: VehicleParams, *, travel_limit: float | None = None) -> EpisodeMetrics:
    """Summarise one simulated episode.

    ``t`` is a uniform time grid (n_t,) with 1/dt > 200 Hz (Wk filter); ``z``,
    ``zd``, ``zdd`` have shape (5, n_t); ``road`` (4, n_t) holds the road inputs
    [z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt] (:data:`ROAD_SIGNALS`). Vehicle constants and
    gravity come from ``params``. ``travel_limit`` [m] counts samples where
    |working space| exceeds it (front + rear).
    """
    tt = as_finite_array("t", t)
    if tt.ndim != 1 or tt.size < 2:
        raise ValueError(f"t must be 1-D with at least 2 samples, got shape {tt.shape}")
    n_t = tt.size
    dt = np.diff(tt)
    if np.any(dt <= 0.0):
        raise ValueError("t must be strictly increasing")
    # RMS as a plain sample mean (eqs. 22-24) and the digital Wk filter both
    # assume one fixed step.
    if np.ptp(dt) > 1e-6 * np.mean(dt):
        raise ValueError(f"t must be uniformly sampled (step varies from "
                         f"{dt.min():.3g} to {dt.max():.3g} s)")
    fs = 1.0 / float(np.mean(dt))
    states = {}
    for name, val in (("z", z), ("zd", zd), ("zdd", zdd)):
        arr = as_finite_array(name, val)
        if arr.shape != (5, n_t):
            raise ValueError(f"{name} must have shape (5, n_t) = (5, {n_t}), got {arr.shape}")
        states[name] = arr
    rd = as_finite_array("road", road)
    if rd.shape != (4, n_t):
        raise ValueError(f"road must have shape (4, n_t) = (4, {n_t}), rows {', '.join(ROAD_SIGNALS)}; "
                         f"got {rd.shape}")
    if not isinstance(params, VehicleParams):
        raise ValueError(f"params must be a halfcar_env.VehicleParams, got {type(params).__name__}")
    if travel_limit is not None:
        travel_limit = positive("travel_limit", travel_limit)
    p = params
    zz, zdv = states["z"], states["zd"]
    seat_acc = states["zdd"][0]
    f1, f2, f3 = paper_objectives(seat_acc, zz[3], rd[0], zz[4], rd[2])
    ws = working_space(zz, p.a, p.b)
    hits = 0
    if travel_limit is not None:
        hits = int(np.count_nonzero(np.abs(ws.front) > travel_limit)
                   + np.count_nonzero(np.abs(ws.rear) > travel_limit))
    load_f, load_r = p.static_wheel_loads
    force_f = dynamic_tire_force(p.k_tf, p.c_tf, rd[0], rd[1], zz[3], zdv[3])
    force_r = dynamic_tire_force(p.k_tr, p.c_tr, rd[2], rd[3], zz[4], zdv[4])
    return EpisodeMetrics(
        seat_acc_rms=float(f1),
        seat_acc_wk_rms=float(wk_weighted_rms(seat_acc, fs)),
        tire_defl_front_rms=float(f2),
        tire_defl_rear_rms=float(f3),
        working_space_front_rms=float(ws.front_rms),
        working_space_front_max=float(ws.front_max_abs),
        working_space_rear_rms=float(ws.rear_rms),
        working_space_rear_max=float(ws.rear_max_abs),
        travel_limit_hits=hits,
        tire_liftoff_count=tire_liftoff_count(force_f, load_f)
        + tire_liftoff_count(force_r, load_r),
        dynamic_tire_load_ratio_front=float(dynamic_tire_load_ratio(force_f, load_f)),
        dynamic_tire_load_ratio_rear=float(dynamic_tire_load_ratio(force_r, load_r)),
    )
