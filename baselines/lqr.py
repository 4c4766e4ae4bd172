"""LQR for the 5-DOF half car (model of eqs. 9-14): discrete-time dLQR and the continuous reference.

The plant is the linear model of :func:`halfcar_env.state_space` (passive springs
and dampers of the env's ``passive_design`` in place, actuator forces on top)::

    ds/dt = A s + B_u u + B_w w,      w = [z_Rf, dz_Rf, z_Rr, dz_Rr]

optionally extended by a first-order actuator lag ``df/dt = (u - f)/tau`` (then the
plant state is [s, f] and the input is the force command).

Cost (all terms normalised by a typical scale so the weights are O(1))::

    J = int  q_a (a_seat/a0)^2 + q_t ((z_tf - z_Rf)^2 + (z_tr - z_Rr)^2)/d0^2
             + q_s (travel_f^2 + travel_r^2)/s0^2 + q_u |f|^2/f0^2
             + q_du |df/dt|^2 / r0^2   dt                                   (L1)

The seat acceleration a_seat = row z_c of A (no actuator or road feed-through).
The tire deflections contain the road, so the road is an exogenous input.

**dLQR (``lqr``, ``lqr-preview``).** The env holds each force for ``control_dt``
(zero-order hold), so the design is discrete: plant and cost (L1) are sampled
exactly at ``control_dt`` (:mod:`baselines.discrete`, eqs. D1-D2) and
``control.dlqr`` solves the Riccati equation of the system augmented with the
previous force and the road state, whose input is the force increment (the last
term of L1, q_du > 0, stops the force chattering at the control rate)::

    du_k = -K [x_k, u_{k-1}, rho_k],   u_k = u_{k-1} + du_k

The road state rho is the road feed-forward. Without preview (``lqr``) it is the
two wheels' current heights, predicted by the ISO 8608 model: with waviness 2
the road velocity is white and the band's low cut-off n_min makes the height a
first-order process with rate alpha = 2 pi n_min v, E[z_R(t + tau)] =
exp(-alpha tau) z_R(t). With preview (``lqr-preview``) it is the profile on a grid
one control step apart, from a wheelbase behind the front wheel (the rear wheel's
road is the front wheel's past, eq. 20, buffered here) to :data:`PREVIEW` ahead of
it (read from the env's preview observation); beyond it the same prediction takes
over. The gains of the augmented system then contain the optimal preview
feed-forward (Tomizuka 1976, in discrete form).

**Continuous reference (``lqr-ct``).** The gain of the continuous Riccati equation
(``control.lqr``, q_du = 0) held at ``control_dt``: the classic design,
``u = -K s - K_road [z_Rf, z_Rr]`` with the same road prediction in closed form
(a Sylvester solve; Bender 1968). Held at 10 ms it chatters, which is why the
discrete design is the default; it is kept for comparison.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import control
import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from halfcar_env import state_space
from halfcar_env.params import SPEED_RANGE, VehicleParams
from halfcar_env.road import DEFAULT_BAND
from halfcar_env.util.validate import positive, real

from .controllers import ControlContext, Controller, force_action, measure, semi_active_action, tuned_gains, tuning_mode
from .discrete import (
    AugmentedSystem,
    RoadModel,
    SampledPlant,
    augmented_system,
    predicted_road,
    register_road,
    sample_plant,
)

__all__ = ["LQR", "PREVIEW", "ContinuousLQR", "DLQRGains", "LQRGains", "LQRWeights", "Preview", "PreviewLQR",
           "RoadBuffer", "design_dlqr", "design_lqr"]


@dataclass(frozen=True)
class LQRWeights:
    """Cost weights and normalisation scales of the LQR designs, eq. (L1)."""

    seat_acc: float = 1.0  # [-] weight q_a on (a_seat / acc_scale)^2
    tire_deflection: float = 0.5  # [-] weight q_t on each (tire deflection / tire_scale)^2
    suspension_travel: float = 0.05  # [-] weight q_s on each (travel / travel_scale)^2
    force: float = 0.3  # [-] weight q_u on each (force / force_scale)^2
    force_rate: float = 0.0  # [-] weight q_du on each (force rate / force_rate_scale)^2 (discrete design only)
    acc_scale: float = 1.0  # [m/s^2] a0
    tire_scale: float = 0.002  # [m] d0
    travel_scale: float = 0.02  # [m] s0
    force_scale: float = 1000.0  # [N] f0
    force_rate_scale: float = 100_000.0  # [N/s] r0: 1 kN per 10 ms

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"LQRWeights.{name} must be finite and >= 0, got {value!r}")
        for name in ("force", "acc_scale", "tire_scale", "travel_scale", "force_scale", "force_rate_scale"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"LQRWeights.{name} must be > 0 (R must be positive definite)")


@dataclass(frozen=True)
class Preview:
    """The road a preview controller reads ahead of the front wheel (env override)."""

    distance: float = 6.0  # [m] 0.2 s at 30 m/s, 0.6 s at 10 m/s
    points: int = 60  # preview samples (0.1 m apart)

    def env_kwargs(self) -> dict[str, Any]:
        return {"preview_distance": self.distance, "preview_points": self.points}


#: The preview of ``lqr-preview`` and ``mpc`` (both privileged: they read the road ahead).
PREVIEW = Preview()


def _plant(design: NDArray[np.float64], params: VehicleParams, actuator_lag: float):
    """(A, B, G) of the plant, with the lag states appended when tau > 0."""
    A_s, B_s, G_s = state_space(design, params)
    if actuator_lag <= 0.0:
        return A_s, B_s, G_s
    n = A_s.shape[0]
    A = np.zeros((n + 2, n + 2))
    A[:n, :n] = A_s
    A[:n, n:] = B_s  # the applied force f drives the body and wheels
    A[n:, n:] = -np.eye(2) / actuator_lag
    B = np.zeros((n + 2, 2))
    B[n:, :] = np.eye(2) / actuator_lag
    G = np.zeros((n + 2, 4))
    G[:n] = G_s
    return A, B, G


def _outputs(A: NDArray[np.float64], params: VehicleParams, lag: bool):
    """Cost outputs y = C x + D w: seat acc, 2 tire deflections, 2 travels, 2 forces."""
    n = A.shape[0]
    C = np.zeros((7, n))
    D = np.zeros((7, 4))
    C[0] = A[5]  # d(dz_c)/dt: the seat acceleration (B_u and B_w rows are zero there)
    C[1, 3], D[1, 0] = 1.0, -1.0  # z_tf - z_Rf
    C[2, 4], D[2, 2] = 1.0, -1.0  # z_tr - z_Rr
    C[3, [1, 2, 3]] = (1.0, -params.a, -1.0)  # z_s - a theta - z_tf
    C[4, [1, 2, 4]] = (1.0, params.b, -1.0)  # z_s + b theta - z_tr
    if lag:  # with a lag the applied force is a state; penalise it there
        C[5, 10], C[6, 11] = 1.0, 1.0
    return C, D


def _cost(w: LQRWeights, lag: bool) -> tuple[NDArray[np.float64], float]:
    """Output weights q_y of (L1) and the weight r of each force (command) squared."""
    tire = w.tire_deflection / w.tire_scale**2
    travel = w.suspension_travel / w.travel_scale**2
    force = w.force / w.force_scale**2
    # Without a lag the input is the force; with one, the command is penalised like
    # the force (a cheaper command makes the gains too fast for a 10 ms hold).
    lag_force = force if lag else 0.0
    return np.array([w.seat_acc / w.acc_scale**2, tire, tire, travel, travel, lag_force, lag_force]), force


# ---------------------------------------------------------------------- continuous reference


@dataclass(frozen=True)
class LQRGains:
    """Continuous-time LQR solution on the half-car plant.

    ``u = -K x - K_road [z_Rf, z_Rr]`` without preview. Plant state x is the
    10-state s, or [s, f_front, f_rear] with an actuator lag.
    """

    K: NDArray[np.float64]  # (2, n_x) state feedback [N per state unit]
    K_road: NDArray[np.float64]  # (2, 2) feedforward on road heights [N/m]
    P: NDArray[np.float64]  # (n_x, n_x) Riccati solution
    A: NDArray[np.float64]  # (n_x, n_x) plant
    B: NDArray[np.float64]  # (n_x, 2) force (command) input
    G: NDArray[np.float64]  # (n_x, 4) road input w = [z_Rf, dz_Rf, z_Rr, dz_Rr]
    M: NDArray[np.float64]  # (n_x, 4) P G + S: the road forcing of g(t)
    R_inv_Bt: NDArray[np.float64]  # (2, n_x)
    alpha: float  # [1/s] road-height decay rate of the prediction model
    speed: float  # [m/s] speed the road model was built for

    @property
    def closed_loop(self) -> NDArray[np.float64]:
        """A - B K (continuous time)."""
        return self.A - self.B @ self.K

    def closed_loop_eigenvalues(self) -> NDArray[Any]:
        """Eigenvalues of A - B K; all have negative real part for a stabilising K."""
        return np.linalg.eigvals(self.closed_loop)

    def sampled_closed_loop_eigenvalues(self, control_dt: float) -> NDArray[np.complex128]:
        """Eigenvalues of Phi - Gamma K: the gains held for ``control_dt`` [s] (ZOH)."""
        n = self.A.shape[0]
        blk = np.zeros((n + 2, n + 2))
        blk[:n, :n], blk[:n, n:] = self.A, self.B
        E = scipy.linalg.expm(blk * control_dt)
        Phi, Gam = E[:n, :n], E[:n, n:]
        return np.linalg.eigvals(Phi - Gam @ self.K)


@functools.lru_cache(maxsize=64)
def _design_cached(
    design: tuple[float, ...],
    params: VehicleParams,
    speed: float,
    weights: LQRWeights,
    actuator_lag: float,
    n_min: float,
) -> LQRGains:
    A, B, G = _plant(np.asarray(design), params, actuator_lag)
    C, D = _outputs(A, params, actuator_lag > 0.0)
    qy, r = _cost(weights, actuator_lag > 0.0)
    Q = C.T @ (qy[:, None] * C)
    S = C.T @ (qy[:, None] * D)
    R = r * np.eye(2)
    K, P, _ = control.lqr(A, B, Q, R, method="scipy")
    K, P = np.asarray(K), np.asarray(P)
    A_c = A - B @ K
    M = P @ G + S
    R_inv_Bt = B.T / r
    alpha = 2.0 * np.pi * n_min * speed
    # E[w(t+tau)] = exp(-alpha tau) H z_R(t); int exp((A_c' - alpha) tau) d tau = -(A_c' - alpha I)^-1
    H = np.array([[1.0, 0.0], [-alpha, 0.0], [0.0, 1.0], [0.0, -alpha]])
    n = A.shape[0]
    tail = -np.linalg.solve(A_c.T - alpha * np.eye(n), M @ H)
    K_road = R_inv_Bt @ tail
    for arr in (K, K_road, P, A, B, G, M, R_inv_Bt):
        arr.flags.writeable = False
    return LQRGains(K=K, K_road=K_road, P=P, A=A, B=B, G=G, M=M, R_inv_Bt=R_inv_Bt,
                    alpha=alpha, speed=speed)  # fmt: skip


def design_lqr(
    design: NDArray[np.float64] | tuple[float, ...],
    params: VehicleParams | None = None,
    speed: float = 24.4,
    weights: LQRWeights | None = None,
    actuator_lag: float = 0.0,
    band: tuple[float, float] = DEFAULT_BAND,
) -> LQRGains:
    """LQR gains for one passive design at one speed [m/s] (cached).

    ``actuator_lag`` [s] > 0 adds the first-order force lag to the plant; ``band``
    [cycle/m] is the road's spatial band, whose lower edge sets the prediction decay.
    """
    speed = real("speed", speed, SPEED_RANGE)
    actuator_lag = positive("actuator_lag", actuator_lag, "s", allow_zero=True)
    key = _design_key(design)
    return _design_cached(key, params or VehicleParams(), float(speed), weights or LQRWeights(),
                          float(actuator_lag), float(band[0]))  # fmt: skip


# ---------------------------------------------------------------------- discrete design


@dataclass(frozen=True, eq=False)
class DLQRGains:
    """dLQR solution: ``du = -K xi`` on the augmented system xi = [x, u_prev, rho].

    Compared (and hashed) by identity: :func:`design_dlqr` caches one per design.
    """

    K: NDArray[np.float64]  # (2, n_xi)
    P: NDArray[np.float64]  # (n_xi, n_xi) Riccati solution: the cost to go xi' P xi
    system: AugmentedSystem
    plant: SampledPlant
    road: RoadModel
    speed: float  # [m/s]
    alpha: float  # [1/s] road-height decay rate of the prediction model

    def closed_loop_eigenvalues(self) -> NDArray[Any]:
        """Eigenvalues of A - B K of the augmented system; all inside the unit circle."""
        return np.linalg.eigvals(self.system.A - self.system.B @ self.K)

    def force(self, xi: NDArray[np.float64]) -> NDArray[np.float64]:
        """u_k = u_{k-1} - K xi_k [N]."""
        return xi[self.system.u_prev] - self.K @ xi


@functools.lru_cache(maxsize=64)
def _dlqr_cached(design: tuple[float, ...], params: VehicleParams, speed: float, weights: LQRWeights,
                 actuator_lag: float, n_min: float, h: float, preview: float | None) -> DLQRGains:  # fmt: skip
    A, B, G = _plant(np.asarray(design), params, actuator_lag)
    C, D = _outputs(A, params, actuator_lag > 0.0)
    qy, r = _cost(weights, actuator_lag > 0.0)
    plant = sample_plant(A, B, G, C, D, qy, r, h)
    alpha = 2.0 * np.pi * n_min * speed
    road = predicted_road(alpha, h) if preview is None else register_road(alpha, h, speed, params.wheelbase, preview)
    # q_du (du / (r0 h))^2 h: the force rate of (L1) integrated over one interval
    r_du = weights.force_rate / (weights.force_rate_scale**2 * h)
    sys = augmented_system(plant, road, r_du)
    K, P, _ = control.dlqr(sys.A, sys.B, sys.Q, sys.R, sys.N, method="scipy")
    K, P = np.asarray(K), np.asarray(P)
    for arr in (K, P):
        arr.flags.writeable = False
    return DLQRGains(K=K, P=P, system=sys, plant=plant, road=road, speed=speed, alpha=alpha)


def design_dlqr(design: NDArray[np.float64] | tuple[float, ...], params: VehicleParams | None = None,
                speed: float = 24.4, weights: LQRWeights | None = None, actuator_lag: float = 0.0,
                band: tuple[float, float] = DEFAULT_BAND, control_dt: float = 0.01,
                preview: float | None = None) -> DLQRGains:  # fmt: skip
    """dLQR gains at ``control_dt`` [s] for one passive design at one speed [m/s] (cached).

    ``preview`` None: the road is predicted (``lqr``); a distance [m] >= 0: the road
    register up to that far ahead of the front wheel (``lqr-preview``; 0 is wheelbase
    preview only).
    """
    speed = real("speed", speed, SPEED_RANGE)
    actuator_lag = positive("actuator_lag", actuator_lag, "s", allow_zero=True)
    control_dt = positive("control_dt", control_dt, "s")
    if preview is not None:
        preview = positive("preview", preview, "m", allow_zero=True)
    key = _design_key(design)
    return _dlqr_cached(key, params or VehicleParams(), float(speed), weights or LQRWeights(), float(actuator_lag),
                        float(band[0]), float(control_dt), preview)  # fmt: skip


def _design_key(design: Any) -> tuple[float, ...]:
    key = tuple(float(v) for v in np.asarray(design, dtype=np.float64).ravel())
    if len(key) != 6:
        raise ValueError(f"design must have 6 values [k_s, c_s, k_f, c_f, k_r, c_r], got {len(key)}")
    return key


def _plant_state(ctx: ControlContext, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
    s = obs[:10]
    if ctx.config.actuator_lag > 0.0:
        f = np.asarray(info.get("actuator_force", np.zeros(2)), dtype=np.float64)
        return np.concatenate([s, f])
    return s


def _no_delay(env_kwargs: Mapping[str, Any]) -> str | None:
    if env_kwargs.get("actuator_delay", 0):
        return "actuator_delay > 0 (not in the LQR design model)"
    return None


class RoadBuffer:
    """The road profile a preview controller knows: the front wheel's past and the preview.

    Positions are the front wheel's travel x [m] (``info["x"]``, v t without it); the heights behind come from the
    road input of the full-state observation at every step, those ahead from the
    preview entries (relative to the current height, unscaled in ``full_state``).
    Before x = 0 and past the preview the ends are held (the road's flat lead-in).
    """

    KEEP = 2048  # samples of history kept (> a wheelbase at >= 0.2 m/s and 10 ms)

    def __init__(self, ctx: ControlContext) -> None:
        self.speed = ctx.speed
        self.dt = ctx.config.control_dt
        n = ctx.config.n_preview
        self.ahead = np.arange(1, n + 1) * ctx.config.preview_distance / n if n else np.zeros(0)
        self._x: list[float] = []
        self._y: list[float] = []

    def heights(self, obs: NDArray[np.float64], info: Mapping[str, Any], offsets: NDArray[np.float64]) -> NDArray:
        """Profile heights [m] at ``offsets`` [m] from the front wheel (records this step)."""
        x = info.get("x")  # the front wheel's position (any speed profile); else v t
        x_now = float(x) if x is not None else self.speed * float(info.get("t", len(self._x) * self.dt))
        if not self._x or x_now > self._x[-1]:
            self._x.append(x_now)
            self._y.append(float(obs[10]))
            if len(self._x) > 2 * self.KEEP:
                del self._x[:self.KEEP], self._y[:self.KEEP]
        xs = np.concatenate([self._x, x_now + self.ahead])
        ys = np.concatenate([self._y, obs[10] + obs[14:14 + self.ahead.size]])
        return np.interp(x_now + offsets, xs, ys)


# ---------------------------------------------------------------------- controllers


class LQR(Controller):
    """dLQR on the full-state linear model, the road as a predicted disturbance.

    ``weights`` None (the policy spec ``lqr``): the tuned weights of the episode's
    actuator mode, ``baselines/tuned/lqr.yaml`` (``lqr-preview`` and ``mpc`` share them).

    Reads the 10 states and the road inputs (``observation="full_state"``), so it
    is privileged. Active: the force is applied directly. Semi-active: the design
    force plus the passive damper's is realised by the variable damper (clipped
    optimal, Tseng & Hedrick 1994).
    """

    name = "lqr"
    observation = "full_state"
    privileged = True
    description = "discrete LQR on the full state, road predicted by its ISO 8608 model"
    preview: float | None = None  # [m] None: the road is predicted, not read ahead

    def __init__(self, weights: LQRWeights | None = None, name: str | None = None) -> None:
        super().__init__()
        self.explicit = weights  # None: the tuned weights of the episode's actuator mode
        self.weights = weights or LQRWeights()
        if name is not None:
            self.name = name
        self.gains: DLQRGains | None = None
        self.u_prev = np.zeros(2)

    def incompatibility(self, env_kwargs: Mapping[str, Any]) -> str | None:
        return _no_delay(env_kwargs)

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        ctx = self.context
        if ctx.config.actuator_delay:
            raise ValueError(f"{self.name}: actuator_delay > 0 is not modelled by the LQR design")
        self.weights = self.explicit or LQRWeights(**tuned_gains("lqr", tuning_mode(ctx.config.actuator)))
        self.gains = design_dlqr(ctx.config.passive_design, ctx.config.params, ctx.speed, self.weights,
                                 ctx.config.actuator_lag, control_dt=ctx.config.control_dt,
                                 preview=self.preview)  # fmt: skip
        self.u_prev = np.zeros(2)

    def plant_state(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """x: the 10 states, and the applied forces with an actuator lag."""
        return _plant_state(self.context, obs, info)

    def road_state(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """rho: the road heights under the wheels (predicted road model)."""
        return obs[[10, 12]]

    def design_state(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """xi = [x, u_prev, rho] of the augmented design system."""
        return np.concatenate([self.plant_state(obs, info), self.u_prev, self.road_state(obs, info)])

    def model_force(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """The design force [N] on top of the passive suspension, this step."""
        assert self.gains is not None
        return self.gains.force(self.design_state(obs, info))

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        if self.gains is None:
            self.reset()
        obs = np.asarray(observation, dtype=np.float64)
        u = self.model_force(obs, info)
        ctx = self.context
        if ctx.config.actuator == "semi_active":
            self.u_prev = u
            m = measure(obs, info, ctx)
            d = ctx.config.passive_design
            total = u - np.array([d[3], d[5]]) * m.deflection_rate
            return semi_active_action(total, m.deflection_rate, ctx, "continuous")
        self.u_prev = np.clip(u, -ctx.config.max_force, ctx.config.max_force)
        return force_action(u, ctx)


class PreviewLQR(LQR):
    """dLQR with the road ahead (:data:`PREVIEW`) and wheelbase preview for the rear wheel.

    The road state is the profile on the design's grid (:class:`RoadBuffer`); the
    preview is an env override, so the controller always sees :data:`PREVIEW` ahead.
    """

    name = "lqr-preview"
    description = "discrete LQR with road preview (and wheelbase preview for the rear)"
    preview = PREVIEW.distance

    @property
    def env_overrides(self) -> Mapping[str, Any]:
        return PREVIEW.env_kwargs()

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        self.buffer = RoadBuffer(self.context)

    def road_state(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        assert self.gains is not None
        return self.buffer.heights(obs, info, self.gains.road.offsets)


class ContinuousLQR(Controller):
    """The continuous-time LQR gain held at ``control_dt`` (reference; it chatters at 10 ms)."""

    name = "lqr-ct"
    observation = "full_state"
    privileged = True
    description = "continuous-time LQR gain held at the control step (reference)"

    def __init__(self, weights: LQRWeights | None = None, name: str | None = None) -> None:
        super().__init__()
        self.weights = weights or LQRWeights()
        if name is not None:
            self.name = name
        self.gains: LQRGains | None = None

    def incompatibility(self, env_kwargs: Mapping[str, Any]) -> str | None:
        return _no_delay(env_kwargs)

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        ctx = self.context
        if ctx.config.actuator_delay:
            raise ValueError(f"{self.name}: actuator_delay > 0 is not modelled by the LQR design")
        self.gains = design_lqr(ctx.config.passive_design, ctx.config.params, ctx.speed, self.weights,
                                ctx.config.actuator_lag)  # fmt: skip

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        if self.gains is None:
            self.reset()
        assert self.gains is not None
        obs = np.asarray(observation, dtype=np.float64)
        u = -self.gains.K @ _plant_state(self.context, obs, info) - self.gains.K_road @ obs[[10, 12]]
        ctx = self.context
        if ctx.config.actuator == "semi_active":
            m = measure(obs, info, ctx)
            d = ctx.config.passive_design
            return semi_active_action(u - np.array([d[3], d[5]]) * m.deflection_rate, m.deflection_rate, ctx)
        return force_action(u, ctx)
