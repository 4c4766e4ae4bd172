"""simulate() and evaluate_designs(): road + model + Newmark kernel + metrics.

Conventions, next to the equations they concern:

* Time: samples t_k = k dt from t = 0 until the front wheel reaches the end of the
  road, T = length / speed (the last sample is the last k with k dt <= T).
* Road inputs: the front wheel at x = v t sees y(x) and dy/dt = v dy/dx; the rear
  wheel sees the same road delayed by tau = (a + b)/v, eq. (20). Before it reaches
  x = 0 (t < tau) it rolls on a flat lead-in at the road's start height.
* Speed: a constant [m/s] or a :class:`~halfcar_env.road.speed.SpeedProfile` v(t)
  (or its (t, v) pairs). With a profile the front wheel is at x(t) = integral of v,
  T is the time it reaches the road end, the rear wheel follows at x(t) - (a + b)
  (its delay varies with speed), and the time-step check uses the top speed.
* Initial state: at rest (dz/dt = 0) in static equilibrium on the initial road
  heights, K z_0 = [0, 0, 0, k_tf z_Rf(0), k_tr z_Rr(0)]; the initial accelerations
  follow from eq. (9) at t = 0, M a_0 = F(0) - K z_0 (only the tire dampers act).
* Objectives f1-f3, eqs. (22)-(24): RMS over all samples, t = 0 included.
* Run-in (opt-in, ``run_in`` [m] > 0; default 0, the paper's start): the car starts
  at rest in static equilibrium ``run_in`` metres before x = 0 (rounded up to whole
  steps at the initial speed) and drives the road's lead-in first (road/lead_in.py:
  eq. (3) continued to x < 0 for an ISO road, the mirrored road otherwise); the
  objectives then accumulate over exactly the samples t_k >= 0 of the run without
  run-in, the rear wheel on the lead-in (not flat) while it is behind x = 0. With a
  SpeedProfile the run-in is driven at the profile's initial speed before t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .kernels import newmark
from .metrics import EpisodeMetrics, episode_metrics, paper_objectives
from .model import equilibrium_state, natural_frequencies
from .params import DT_RANGE, VehicleParams, as_design_array, as_params
from .road import Road, RoadInputs
from .road.lead_in import check_run_in, sample_with_run_in
from .road.speed import SpeedLike, SpeedProfile, as_speed, top_speed
from .util.validate import real

PAPER_SPEED = 24.4  # [m/s] section 4.3
DEFAULT_DT = 1e-3  # [s] (NOTES item 8: resolves the ~70 Hz input and ~13 Hz wheel hop)


def validate_run(speed: SpeedLike, dt: float) -> tuple[float | SpeedProfile, float]:
    """Speed [m/s] or SpeedProfile and dt [s] inside their plausible ranges (params.SPEED_RANGE, DT_RANGE)."""
    return as_speed(speed), real("dt", dt, DT_RANGE)


def check_time_step(
    X: NDArray[np.float64], band: tuple[float, float] | None, speed: float, dt: float, params: VehicleParams
) -> None:
    """Reject a dt that cannot resolve the model's highest mode or the road's band.

    Ten steps per period of the highest undamped mode keeps Newmark's period error
    below ~3 %; the road's highest temporal frequency v n_max (eq. 2) must lie below
    the Nyquist frequency 1/(2 dt) or the input aliases.  For a speed profile pass its
    top speed [m/s]: the input's instantaneous frequency v(t) n_max is highest there.
    """
    f_max = float(natural_frequencies(X, params).max())
    dt_max = 1.0 / (10.0 * f_max)
    if dt > dt_max * (1 + 1e-9):
        raise ValueError(
            f"dt = {dt:g} s is too coarse: the highest natural frequency of these designs is "
            f"{f_max:.1f} Hz and Newmark needs >= 10 steps per period, i.e. dt <= {dt_max:.3g} s"
        )
    if band is not None:  # a synthetic road's band [cycle/m] (None: a measured road)
        f_road = speed * band[1]
        if f_road >= 0.5 / dt:
            raise ValueError(
                f"dt = {dt:g} s is too coarse for the road: at {speed:g} m/s its band reaches "
                f"{f_road:.1f} Hz (eq. 2), above the Nyquist frequency 1/(2 dt) = {0.5 / dt:.1f} Hz; "
                f"use dt < {0.5 / f_road:.3g} s"
            )


@dataclass(frozen=True)
class Prepared:
    """Everything the kernel needs for a population on one road at one (speed, dt)."""

    inputs: RoadInputs
    S0: NDArray[np.float64]  # (15, n) initial x, v, a per lane
    coef: NDArray[np.float64]  # (N_COEF, n) packed K_hat^-1 and c_s, c_f, c_r per lane
    veh: NDArray[np.float64]
    nm: NDArray[np.float64]
    force_front: NDArray[np.float64]  # (n_steps,) k_tf z_Rf + c_tf dz_Rf, eq. (13)
    force_rear: NDArray[np.float64]
    nl: tuple[float, ...]  # newmark.nonlinear_constants (every element off: the linear kernel)


def prepare(
    designs: ArrayLike,
    road: Road,
    speed: SpeedLike,
    dt: float,
    params: VehicleParams | None = None,
    gamma: float = 0.5,
    beta: float = 0.25,
    check_bounds: bool = True,
    run_in: float = 0.0,
) -> tuple[NDArray[np.float64], Prepared]:
    """Validate everything and build the kernel's inputs (S0: the state at t = 0, after any run-in)."""
    params = as_params(params)
    if not isinstance(road, Road):
        raise ValueError(f"road must be a halfcar_env.Road, got {type(road).__name__}")
    speed, dt = validate_run(speed, dt)
    run_in = check_run_in(run_in)
    X = as_design_array(designs, check_bounds=check_bounds)
    check_time_step(X, road.band, top_speed(speed), float(dt), params)  # the band is widest at top speed
    nm = newmark.newmark_constants(float(dt), gamma, beta)
    coef, veh, nl = newmark.lane_coefficients(X, params, nm), newmark.vehicle_constants(params), newmark.nonlinear_constants(params)
    if run_in > 0.0:
        lead = sample_with_run_in(road, speed, float(dt), params.wheelbase, run_in)
        inputs, table = lead.inputs, lead.table
    else:
        inputs = road.sample(speed, float(dt), params.wheelbase)
        table = np.stack([inputs.z_front[:1], inputs.zd_front[:1], inputs.z_rear[:1], inputs.zd_rear[:1]], axis=1)
    force_front = params.k_tf * inputs.z_front + params.c_tf * inputs.zd_front  # eq. (13)
    force_rear = params.k_tr * inputs.z_rear + params.c_tr * inputs.zd_rear
    S0 = equilibrium_state(X, params, *(float(v) for v in table[0]))  # at rest where the run starts
    if table.shape[0] > 1:  # drive the run-in: nothing accumulates until t = 0
        run_f = params.k_tf * table[:, 0] + params.c_tf * table[:, 1]  # eq. (13) on the lead-in
        run_r = params.k_tr * table[:, 2] + params.c_tr * table[:, 3]
        S0 = newmark.population_advance(S0, coef, veh, nm, run_f, run_r, nl)
    prep = Prepared(inputs=inputs, S0=S0, coef=coef, veh=veh, nm=nm, force_front=force_front,
                    force_rear=force_rear, nl=nl)  # fmt: skip
    return X, prep


def evaluate_designs(
    designs: ArrayLike,
    road: Road,
    speed: SpeedLike = PAPER_SPEED,
    dt: float = DEFAULT_DT,
    params: VehicleParams | None = None,
    *,
    gamma: float = 0.5,
    beta: float = 0.25,
    check_bounds: bool = True,
    run_in: float = 0.0,
) -> NDArray[np.float64]:
    """Objectives f1, f2, f3 (eqs. 22-24) of a population, shape (n, 3).

    f1 is the RMS seat acceleration [m/s^2], f2 and f3 the RMS front and rear tire
    deflections [m]. The whole population runs through one compiled Newmark call;
    memory is O(n), no time histories are kept. ``run_in`` [m] (in
    road.lead_in.RUN_IN_RANGE, default 0) first drives that distance over the road's
    lead-in (module docstring); f1-f3 then cover the same samples as without run-in.
    """
    X, prep = prepare(designs, road, speed, dt, params, gamma, beta, check_bounds, run_in)
    sums = newmark.population_sums_of_squares(
        prep.S0, prep.coef, prep.veh, prep.nm, prep.force_front, prep.force_rear,
        prep.inputs.z_front, prep.inputs.z_rear, prep.nl,
    )
    F = np.sqrt(sums.T / prep.inputs.t.shape[0])
    if not np.all(np.isfinite(F)):
        raise FloatingPointError("the Newmark integration produced a non-finite response")
    return F


@dataclass(frozen=True)
class SimulationResult:
    """Time histories of one design on one road. Arrays are (5, n_t) for z, zd, zdd."""

    design: NDArray[np.float64]
    params: VehicleParams
    road_inputs: RoadInputs
    z: NDArray[np.float64]  # [m, m, rad, m, m]
    zd: NDArray[np.float64]  # first derivatives
    zdd: NDArray[np.float64]  # second derivatives

    @property
    def t(self) -> NDArray[np.float64]:
        return self.road_inputs.t

    @property
    def tire_force(self) -> NDArray[np.float64]:
        """Total tire contact forces [N], (2, n_t): front, rear, static load included.

        ``load + k_t (z_R - z_t) + c_t (dz_R - dz_t)``; with ``params.tire_liftoff``
        the tire cannot pull, so the force is clipped at 0 while the wheel is airborne
        (the kernel applies exactly that force).
        """
        p, ri = self.params, self.road_inputs
        loads = p.static_wheel_loads
        front = loads[0] + p.k_tf * (ri.z_front - self.z[3]) + p.c_tf * (ri.zd_front - self.zd[3])
        rear = loads[1] + p.k_tr * (ri.z_rear - self.z[4]) + p.c_tr * (ri.zd_rear - self.zd[4])
        force = np.stack([front, rear])
        if p.tire_liftoff:
            np.maximum(force, 0.0, out=force)
        force.flags.writeable = False
        return force

    @property
    def seat_acceleration(self) -> NDArray[np.float64]:
        return self.zdd[0]

    @property
    def tire_deflection_front(self) -> NDArray[np.float64]:
        """z_tf - z_Rf [m] (eq. 23's signal)."""
        return self.z[3] - self.road_inputs.z_front

    @property
    def tire_deflection_rear(self) -> NDArray[np.float64]:
        """z_tr - z_Rr [m] (eq. 24's signal)."""
        return self.z[4] - self.road_inputs.z_rear

    def metrics(self, travel_limit: float | None = None) -> EpisodeMetrics:
        """Working space, tire loads, lift-off and ISO 2631 Wk-weighted RMS (metrics.py)."""
        ri = self.road_inputs
        road = np.stack([ri.z_front, ri.zd_front, ri.z_rear, ri.zd_rear])
        return episode_metrics(ri.t, self.z, self.zd, self.zdd, road, self.params, travel_limit=travel_limit)

    @cached_property
    def objectives(self) -> NDArray[np.float64]:
        """[f1, f2, f3] of eqs. (22)-(24)."""
        ri = self.road_inputs
        return paper_objectives(self.seat_acceleration, self.z[3], ri.z_front, self.z[4], ri.z_rear)


def simulate(
    design: ArrayLike,
    road: Road,
    speed: SpeedLike = PAPER_SPEED,
    dt: float = DEFAULT_DT,
    params: VehicleParams | None = None,
    *,
    gamma: float = 0.5,
    beta: float = 0.25,
    check_bounds: bool = True,
    run_in: float = 0.0,
) -> SimulationResult:
    """Time histories of one design (6 values of eq. 19) on ``road``, from t = 0.

    ``run_in`` [m] > 0 starts the car that far before x = 0 (module docstring); the
    histories and ``road_inputs`` still begin at t = 0 (x = 0), the state there is the
    run-in's end and the rear wheel's input behind x = 0 is the lead-in.
    """
    X, prep = prepare(design, road, speed, dt, params, gamma, beta, check_bounds, run_in)
    if X.shape[0] != 1:
        raise ValueError(f"simulate takes one design of 6 values; got {X.shape[0]} (use evaluate_designs)")
    hist = newmark.history(prep.S0, prep.coef, prep.veh, prep.nm, prep.force_front, prep.force_rear, prep.nl)
    states = hist[:, :, 0].T  # (15, n_t)
    if not np.all(np.isfinite(states)):
        raise FloatingPointError("the Newmark integration produced a non-finite response")
    states.flags.writeable = False
    return SimulationResult(
        design=X[0],
        params=as_params(params),
        road_inputs=prep.inputs,
        z=states[0:5],
        zd=states[5:10],
        zdd=states[10:15],
    )
