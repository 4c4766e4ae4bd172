"""Expected RMS of the linear controllers from the Lyapunov oracle, beside the simulated RMS (issue 14).

Every controller here is a linear feedback of the car's state and the road under
the wheels, ``u = -K x - K_road [z_Rf, z_Rr]`` [N] (:class:`halfcar_env.lyapunov.Feedback`),
so on an ISO 8608 road of waviness 2, where the road velocity is white, its
stationary RMS follows exactly from one Lyapunov equation
(:func:`halfcar_env.lyapunov.stationary_rms`, the wheelbase delay exact):

* ``passive``: the env's passive design, no force;
* ``skyhook``, ``groundhook``, ``hybrid`` (active, continuous law): velocity feedback
  with the tuned gains of :mod:`baselines.controllers`;
* ``lqr-ct``: the continuous LQR of :mod:`baselines.lqr` with its road feed-forward,
  whose road model is the first-order one of the gains (``road="ou"``, the band's
  lower edge as the corner); the velocity laws and ``passive`` use ``road="white"``.

The discrete designs (``lqr``, ``lqr-preview``, ``mpc``) hold their force for
``control_dt`` and carry the previous force and a road register as states: a
sampled-data loop that this continuous oracle does not cover.

"Simulated" is the env's Newmark closed loop (``HalfCarRoad-v0``, ``full_state``,
active) applying the same law every ``dt`` = ``control_dt`` = 1 ms (the continuous law
the oracle models; the leaderboard holds it for 10 ms) on a synthesised class-C road
whose band reaches ``TOP_FREQUENCY`` so the wheels' high-frequency tail is in it; the
first ``SETTLE`` seconds (the start from rest) are not counted.

Run:  .venv/bin/python -m baselines.oracle [--speed 24.4] [--length 3000] [--seed 0]
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Final

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import halfcar_env as hc
from halfcar_env import lyapunov as ly
from halfcar_env.road import DEFAULT_BAND

__all__ = ["LINEAR_CONTROLLERS", "TOP_FREQUENCY", "LinearLaw", "linear_laws", "oracle_table", "simulated_rms"]

TOP_FREQUENCY: Final[float] = 200.0  # [Hz] the simulated road's band reaches v n_hi = 200 Hz
SETTLE: Final[float] = 20.0  # [s] of the start from rest left out of the simulated RMS
MAX_FORCE: Final[float] = 1e5  # [N] the env's largest force limit: the linear law is never clipped
LINEAR_CONTROLLERS: Final[tuple[str, ...]] = ("passive", "skyhook", "groundhook", "hybrid", "lqr-ct")
COLUMNS: Final[tuple[str, ...]] = ("seat_acc", "tire_front", "tire_rear", "travel_front", "travel_rear",
                                   "force_front", "force_rear")  # fmt: skip


@dataclass(frozen=True, eq=False)
class LinearLaw:
    """One controller as u = -K x - K_road z_R [N], and the Lyapunov road model its gains allow."""

    name: str
    gain: NDArray[np.float64]  # (2, 10) on [z, dz/dt] of hc.state_space
    road_gain: NDArray[np.float64]  # (2, 2) [N/m]
    road: str  # "white" or "ou" (lyapunov.ROAD_MODELS)


def _velocity_gain(c_body: float, c_wheel: float, params: hc.VehicleParams) -> NDArray[np.float64]:
    """K of u = -c_body v_body + c_wheel v_wheel at each axle (v_body at the attachment point)."""
    K = np.zeros((2, 10))
    K[0, [6, 7]] = c_body * np.array([1.0, -params.a])  # dz_s - a dtheta
    K[1, [6, 7]] = c_body * np.array([1.0, params.b])
    K[0, 8] -= c_wheel
    K[1, 9] -= c_wheel
    return K


def linear_laws(design: NDArray[np.float64], params: hc.VehicleParams, speed: float) -> list[LinearLaw]:
    """The linear controllers of baselines/ for one passive design at ``speed`` [m/s]."""
    from .controllers import Groundhook, Hybrid, Skyhook
    from .lqr import design_lqr

    zero = np.zeros((2, 2))
    sky = Skyhook().gains["c_sky"]
    gnd = Groundhook().gains["c_gnd"]
    hyb = Hybrid().gains
    g = design_lqr(design, params, speed)
    return [
        LinearLaw("passive", np.zeros((2, 10)), zero, "white"),
        LinearLaw("skyhook", _velocity_gain(sky, 0.0, params), zero, "white"),
        LinearLaw("groundhook", _velocity_gain(0.0, gnd, params), zero, "white"),
        LinearLaw("hybrid", _velocity_gain(hyb["alpha"] * hyb["c_sky"], (1 - hyb["alpha"]) * hyb["c_gnd"], params),
                  zero, "white"),  # fmt: skip
        LinearLaw("lqr-ct", np.array(g.K), np.array(g.K_road), "ou"),
    ]


def simulated_rms(
    gain: NDArray[np.float64] | None,
    road_gain: NDArray[np.float64] | None,
    *,
    design: NDArray[np.float64] | None = None,
    params: hc.VehicleParams | None = None,
    speed: float = 24.4,
    length: float = 3000.0,
    seed: int = 0,
    road_class: str = "C",
    dt: float = 1e-3,
    settle: float = SETTLE,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(RMS of the law, RMS of the passive car) [COLUMNS] on one road, in the env at ``control_dt = dt``.

    The first ``settle`` [s] (the start from rest) are left out of both.
    """
    design = np.asarray(hc.DEFAULT_DESIGN if design is None else design, dtype=np.float64)
    params = params or hc.VehicleParams()
    band = (DEFAULT_BAND[0], TOP_FREQUENCY / speed)
    road = hc.Road.iso8608(road_class, length, seed=seed, band=band)
    env = gym.make("HalfCarRoad-v0", observation="full_state", actuator="active", dt=dt, control_dt=dt,
                   max_force=MAX_FORCE, passive_design=tuple(design), params=params, speed=speed)  # fmt: skip
    K = np.zeros((2, 10)) if gain is None else np.asarray(gain, dtype=np.float64)
    K_road = np.zeros((2, 2)) if road_gain is None else np.asarray(road_gain, dtype=np.float64)
    zero = (np.zeros((2, 10)), np.zeros((2, 2)))
    out = [_run(env, road, K, K_road, params, dt, settle), _run(env, road, *zero, params, dt, settle)]
    env.close()
    return out[0], out[1]


def _run(env: Any, road: hc.Road, K: NDArray[np.float64], K_road: NDArray[np.float64], params: hc.VehicleParams,
         dt: float, settle: float) -> NDArray[np.float64]:  # fmt: skip
    obs, _ = env.reset(seed=0, options={"road": road})
    skip = int(round(settle / dt))
    sums, n, k, done = np.zeros(7), 0, 0, False
    a, b = params.a, params.b
    while not done:
        u = -K @ obs[:10] - K_road @ obs[[10, 12]]
        obs, _, terminated, truncated, info = env.step((u / MAX_FORCE).astype(np.float32))
        done = bool(terminated or truncated)
        k += 1
        if k <= skip:
            continue
        z = np.asarray(info["state"], dtype=np.float64)[:5]
        rv = -np.asarray(info["reward_vector"], dtype=np.float64)  # this step's a^2, e_f^2, e_r^2
        f = np.asarray(info["actuator_force"], dtype=np.float64)
        sums += np.r_[rv, (z[1] - a * z[2] - z[3]) ** 2, (z[1] + b * z[2] - z[4]) ** 2, f**2]
        n += 1
    if n == 0:
        raise ValueError(f"the road is shorter than the {settle:g} s left out at the start")
    return np.asarray(np.sqrt(sums / n), dtype=np.float64)


def oracle_table(speed: float = 24.4, length: float = 3000.0, seed: int = 0, road_class: str = "C") -> list[dict[str, Any]]:
    """Per linear controller: expected (Lyapunov) and simulated RMS of COLUMNS, and their ratio."""
    design, params = np.asarray(hc.DEFAULT_DESIGN), hc.VehicleParams()
    rows = []
    for law in linear_laws(design, params, speed):
        expected = ly.stationary_rms(design, road_class, speed, params, gain=law.gain, road_gain=law.road_gain,
                                     road=law.road)[0]  # fmt: skip
        sim, _ = simulated_rms(law.gain, law.road_gain, design=design, params=params, speed=speed, length=length,
                               seed=seed, road_class=road_class)  # fmt: skip
        rows.append({"controller": law.name, "road_model": law.road, "expected": expected.tolist(),
                     "simulated": sim.tolist()})  # fmt: skip
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=24.4, help="[m/s] (default 24.4)")
    ap.add_argument("--length", type=float, default=3000.0, help="simulated road length [m] (default 3000)")
    ap.add_argument("--seed", type=int, default=0, help="road seed (default 0)")
    args = ap.parse_args(argv)
    rows = oracle_table(args.speed, args.length, args.seed)
    print(f"class C, {args.speed:g} m/s, hc.DEFAULT_DESIGN; expected = Lyapunov (exact delay), simulated = env "
          f"closed loop at 1 ms on {args.length:g} m (band to {TOP_FREQUENCY:g} Hz, first {SETTLE:g} s left out)")
    print(f"| controller | road model | {' | '.join(f'{c} exp / sim' for c in COLUMNS[:5])} | force exp / sim [N] |")
    print("|---|---|" + "---|" * 6)
    for r in rows:
        e, s = r["expected"], r["simulated"]
        cells = [f"{e[j]:.4g} / {s[j]:.4g} ({100 * (s[j] / e[j] - 1):+.1f} %)" for j in range(5)]
        force = f"{e[5]:.0f} / {s[5]:.0f}"
        print(f"| {r['controller']} | {r['road_model']} | {' | '.join(cells)} | {force} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
