"""LQR and preview-LQR gains for the 5-DOF half car (model of eqs. 9-14).

The plant is the linear model of :func:`halfcar_env.state_space` (passive springs
and dampers of the env's ``passive_design`` in place, actuator forces on top)::

    ds/dt = A s + B_u u + B_w w,      w = [z_Rf, dz_Rf, z_Rr, dz_Rr]

optionally extended by a first-order actuator lag ``df/dt = (u - f)/tau`` (then the
plant state is [s, f] and the input is the force command).

Cost (all terms normalised by a typical scale so the weights are O(1))::

    J = int  q_a (a_seat/a0)^2 + q_t ((z_tf - z_Rf)^2 + (z_tr - z_Rr)^2)/d0^2
             + q_s (travel_f^2 + travel_r^2)/s0^2 + q_u |f|^2/f0^2   dt

The seat acceleration a_seat = row z_c of A (no actuator or road feed-through, so
the cost has no cross term in u). The tire deflections contain the road, so the
road is an exogenous input with a cross term s'S w.

Road as disturbance.  The Hamiltonian conditions give the classic preview
solution (Bender 1968, Tomizuka 1976)::

    u(t) = -K x(t) - R^-1 B' g(t),   g(t) = int_0^inf exp(A_c' tau) (P G + S) w(t + tau) d tau

with P from the continuous algebraic Riccati equation (solved by python-control,
no hand-written solver) and A_c = A - B K.  Without preview the future road is
replaced by its prediction under the ISO 8608 model: with waviness w = 2 the road
velocity is white, and the band's low cut-off n_min makes the height a first-order
(Ornstein-Uhlenbeck) process with rate alpha = 2 pi n_min v, so
E[z_R(t + tau)] = exp(-alpha tau) z_R(t) and the integral has a closed form
(a Sylvester solve): the result equals LQR on the plant augmented with the two
road-height states.  With preview, the integral is evaluated by quadrature over the
known profile ahead of the front wheel; the rear wheel's road over the next
wheelbase / v seconds is the front wheel's past (eq. 20), which the controller
buffers, so even ``preview_distance = 0`` gains "wheelbase preview".

Gains are continuous-time and applied with a zero-order hold at ``control_dt``;
:meth:`LQRGains.sampled_closed_loop_eigenvalues` checks that loop.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from collections.abc import Mapping
from typing import Any

from halfcar_env import state_space
from halfcar_env.params import SPEED_RANGE, VehicleParams
from halfcar_env.util.validate import positive, real
from halfcar_env.road import DEFAULT_BAND

from .controllers import ControlContext, Controller, force_action, measure, semi_active_action

__all__ = ["LQR", "LQRGains", "LQRWeights", "PreviewLQR", "PreviewKernels", "design_lqr", "preview_kernels"]


@dataclass(frozen=True)
class LQRWeights:
    """Cost weights and normalisation scales of the LQR design."""

    seat_acc: float = 1.0  # [-] weight q_a on (a_seat / acc_scale)^2
    tire_deflection: float = 0.5  # [-] weight q_t on each (tire deflection / tire_scale)^2
    suspension_travel: float = 0.05  # [-] weight q_s on each (travel / travel_scale)^2
    force: float = 0.3  # [-] weight q_u on each (force / force_scale)^2
    acc_scale: float = 1.0  # [m/s^2] a0
    tire_scale: float = 0.002  # [m] d0
    travel_scale: float = 0.02  # [m] s0
    force_scale: float = 1000.0  # [N] f0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            if not np.isfinite(value) or value < 0.0:
                raise ValueError(f"LQRWeights.{name} must be finite and >= 0, got {value!r}")
        for name in ("force", "acc_scale", "tire_scale", "travel_scale", "force_scale"):
            if getattr(self, name) <= 0.0:
                raise ValueError(f"LQRWeights.{name} must be > 0 (R must be positive definite)")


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

    def closed_loop_eigenvalues(self) -> NDArray[np.complex128]:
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


def _plant(design: NDArray[np.float64], params: VehicleParams, actuator_lag: float):
    """(A, B, G, n_s) of the plant, with the lag states appended when tau > 0."""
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
    lag = actuator_lag > 0.0
    C, D = _outputs(A, params, lag)
    w = weights
    qy = np.array(
        [
            w.seat_acc / w.acc_scale**2,
            w.tire_deflection / w.tire_scale**2,
            w.tire_deflection / w.tire_scale**2,
            w.suspension_travel / w.travel_scale**2,
            w.suspension_travel / w.travel_scale**2,
            w.force / w.force_scale**2 if lag else 0.0,
            w.force / w.force_scale**2 if lag else 0.0,
        ]
    )
    Q = C.T @ (qy[:, None] * C)
    S = C.T @ (qy[:, None] * D)
    # Without a lag the input is the force; with one, the command is penalised like
    # the force (a cheaper command makes the gains too fast for a 10 ms hold).
    r = w.force / w.force_scale**2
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
    key = tuple(float(v) for v in np.asarray(design, dtype=np.float64).ravel())
    if len(key) != 6:
        raise ValueError(f"design must have 6 values [k_s, c_s, k_f, c_f, k_r, c_r], got {len(key)}")
    return _design_cached(key, params or VehicleParams(), float(speed), weights or LQRWeights(),
                          float(actuator_lag), float(band[0]))  # fmt: skip


@dataclass(frozen=True)
class PreviewKernels:
    """Quadrature of g(t) on a fixed look-ahead grid, one set per wheel.

    ``u_ff = -(sum_j W_f[j] @ [z, dz]_front(tau_j) + sum_j W_r[j] @ [z, dz]_rear(tau_j)
    + T_f z_front(T_front) + T_r z_rear(T_rear))`` where the T terms are the
    exponential-prediction tails beyond the known horizon.
    """

    tau_front: NDArray[np.float64]  # (n_f,) look-ahead times [s]
    tau_rear: NDArray[np.float64]  # (n_r,)
    W_front: NDArray[np.float64]  # (n_f, 2, 2) on [z_Rf, dz_Rf]
    W_rear: NDArray[np.float64]  # (n_r, 2, 2) on [z_Rr, dz_Rr]
    tail_front: NDArray[np.float64]  # (2,) on z_Rf at the horizon
    tail_rear: NDArray[np.float64]  # (2,)


def preview_kernels(gains: LQRGains, horizon_front: float, horizon_rear: float,
                    step: float) -> PreviewKernels:  # fmt: skip
    """Trapezoid weights of the preview integral up to the given horizons [s]."""
    A_ct = gains.closed_loop.T
    n = A_ct.shape[0]

    def wheel(horizon: float, cols: list[int]) -> tuple[NDArray, NDArray, NDArray]:
        m = max(int(np.ceil(horizon / step)), 1) if horizon > 0 else 0
        tau = np.linspace(0.0, horizon, m + 1) if m else np.zeros(1)
        E1 = scipy.linalg.expm(A_ct * (tau[1] - tau[0])) if m else np.eye(n)
        W = np.empty((tau.size, 2, 2))
        E = np.eye(n)
        h = tau[1] - tau[0] if m else 0.0
        for j in range(tau.size):
            wt = h * (0.5 if j in (0, tau.size - 1) else 1.0)
            W[j] = wt * (gains.R_inv_Bt @ E @ gains.M[:, cols])
            if j < tau.size - 1:
                E = E @ E1
        # E = exp(A_c' horizon) now; the tail predicts exp(-alpha s) decay after it.
        Hc = np.array([1.0, -gains.alpha])
        tail = -np.linalg.solve(A_ct - gains.alpha * np.eye(n), gains.M[:, cols] @ Hc)
        return tau, W, gains.R_inv_Bt @ E @ tail

    tf, Wf, Tf = wheel(horizon_front, [0, 1])
    tr, Wr, Tr = wheel(horizon_rear, [2, 3])
    return PreviewKernels(tau_front=tf, tau_rear=tr, W_front=Wf, W_rear=Wr,
                          tail_front=Tf, tail_rear=Tr)  # fmt: skip


# ---------------------------------------------------------------------- controllers


class LQR(Controller):
    """LQR on the full-state linear model, the road as a predicted disturbance.

    Reads the 10 states and the road inputs (``observation="full_state"``), so it
    is privileged. Active: the force is applied directly. Semi-active: the design
    force plus the passive damper's is realised by the variable damper (clipped
    optimal, Tseng & Hedrick 1994).
    """

    name = "lqr"
    observation = "full_state"
    privileged = True
    description = "LQR on the full state, road predicted by its ISO 8608 model"

    def __init__(self, weights: LQRWeights | None = None, name: str | None = None) -> None:
        super().__init__()
        self.weights = weights or LQRWeights()
        if name is not None:
            self.name = name
        self.gains: LQRGains | None = None

    def incompatibility(self, env_kwargs: Mapping[str, Any]) -> str | None:
        if env_kwargs.get("actuator_delay", 0):
            return "actuator_delay > 0 (not in the LQR design model)"
        return None

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        ctx = self.context
        if ctx.config.actuator_delay:
            raise ValueError(f"{self.name}: actuator_delay > 0 is not modelled by the LQR design")
        self.gains = design_lqr(ctx.config.passive_design, ctx.config.params, ctx.speed, self.weights, ctx.config.actuator_lag)

    def _plant_state(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        s = obs[:10]
        if self.context.config.actuator_lag > 0.0:
            f = np.asarray(info.get("actuator_force", np.zeros(2)), dtype=np.float64)
            return np.concatenate([s, f])
        return s

    def feedforward(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        """Road term of the force [N] (exponential prediction of the road ahead)."""
        assert self.gains is not None
        return -self.gains.K_road @ obs[[10, 12]]

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        if self.gains is None:
            self.reset()
        assert self.gains is not None
        obs = np.asarray(observation, dtype=np.float64)
        u = -self.gains.K @ self._plant_state(obs, info) + self.feedforward(obs, info)
        ctx = self.context
        if ctx.config.actuator == "semi_active":
            m = measure(obs, info, ctx)
            d = ctx.config.passive_design
            total = u - np.array([d[3], d[5]]) * m.deflection_rate
            return semi_active_action(total, m.deflection_rate, ctx, "continuous")
        return force_action(u, ctx)


class PreviewLQR(LQR):
    """LQR plus the optimal feedforward of the known road ahead (preview control).

    The road ahead of the front wheel comes from the preview heights
    (``preview_distance`` > 0) and the current input; the rear wheel's road
    ahead is the front wheel's past over one wheelbase (buffered here). Beyond
    the known horizon the ISO 8608 prediction takes over, so with no preview
    at all this reduces to a "wheelbase preview" LQR.
    """

    name = "lqr-preview"
    description = "LQR with road preview (and wheelbase preview for the rear)"

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        ctx = self.context
        assert self.gains is not None
        self._wb = ctx.config.params.wheelbase
        h_front = ctx.config.preview_distance / ctx.speed
        step = min(ctx.config.control_dt, 0.005)  # quadrature step [s]; well below the 13 Hz wheel hop
        self.kernels = preview_kernels(self.gains, h_front, h_front + self._wb / ctx.speed, step)
        # road heights seen so far: (distance of the front wheel [m], height [m])
        self._x_hist: list[float] = []
        self._y_hist: list[float] = []
        n = ctx.config.preview_points if ctx.config.preview_distance > 0.0 else 0
        self._preview_x = (np.arange(1, n + 1) * ctx.config.preview_distance / n) if n else np.zeros(0)

    def _profile(self, x_now: float, obs: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        xs = np.array(self._x_hist[-400:] + list(x_now + self._preview_x))
        # the env gives preview heights relative to the current front-wheel height
        ys = np.array(self._y_hist[-400:] + list(obs[10] + obs[14:14 + self._preview_x.size]))
        return xs, ys

    def feedforward(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        ctx, k = self.context, self.kernels
        v = ctx.speed
        x_now = v * float(info.get("t", len(self._x_hist) * ctx.config.control_dt))
        if not self._x_hist or x_now > self._x_hist[-1]:
            self._x_hist.append(x_now)
            self._y_hist.append(float(obs[10]))
            if len(self._x_hist) > 800:  # keep the last 400 (> one wheelbase at >= 0.8 m/s)
                del self._x_hist[:400], self._y_hist[:400]
        xs, ys = self._profile(x_now, obs)
        # front wheel at x_now + v tau, rear at x_now - wb + v tau; np.interp holds the
        # ends (the rear's flat lead-in before x = 0, the last preview point beyond)
        xf = x_now + v * k.tau_front
        xr = x_now - self._wb + v * k.tau_rear
        zf, zr = np.interp(xf, xs, ys), np.interp(xr, xs, ys)
        zdf = v * np.gradient(zf, xf) if xf.size > 1 else obs[[11]]
        zdr = v * np.gradient(zr, xr) if xr.size > 1 else obs[[13]]
        u = -(np.einsum("jab,jb->a", k.W_front, np.stack([zf, zdf], axis=1))
              + np.einsum("jab,jb->a", k.W_rear, np.stack([zr, zdr], axis=1))
              + k.tail_front * zf[-1] + k.tail_rear * zr[-1])  # fmt: skip
        return u
