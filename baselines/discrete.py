"""The half car sampled at the control interval: plant, cost and road, for dLQR and MPC.

Plant.  The linear model of :func:`halfcar_env.state_space` (eqs. 9-14; the passive
springs and dampers in place, the actuator forces on top, an optional first-order
actuator lag appended as in :mod:`baselines.lqr`)::

    dx/dt = A x + B u + G w,      w = [z_Rf, dz_Rf, z_Rr, dz_Rr]

Over one control interval h the env holds the force (zero-order hold). Each
wheel's road height is taken linear between the samples r_k = [z_Rf, z_Rr](k h)
(first-order hold), so its velocity is the constant slope (r_{k+1} - r_k) / h.
One matrix exponential of the system augmented with [u, q, sigma] (held force,
road height, road slope) gives exactly (Franklin, Powell & Workman, *Digital
Control of Dynamic Systems*, 3rd ed., sec. 6.3)::

    x_{k+1} = Phi x_k + Gamma u_k + E0 r_k + E1 r_{k+1}                    (D1)

Cost.  The continuous cost of :mod:`baselines.lqr`, ``l = y' Q_y y + r |u|^2`` with
``y = C x + D w``, integrated over the interval along that exact solution is a
quadratic form in v_k = [x_k, u_k, r_k, r_{k+1}] (Van Loan 1978, Theorem 1)::

    exp([[-F', W], [0, F]] h) = [[., E12], [0, E22]],   int_0^h l dt = chi_0' E22' E12 chi_0   (D2)

Road.  The road's future is a linear function of a road state rho,
rho_{k+1} = S rho_k, r_k = H rho_k (:class:`RoadModel`):

* ``predicted``: rho = r_k, S = exp(-alpha h) I -- the ISO 8608 prediction of
  :mod:`baselines.lqr` (waviness 2: white road velocity, the height a first-order
  process with rate alpha = 2 pi n_min v);
* ``register``: rho = profile heights on a grid v h apart from a wheelbase behind
  the front wheel to the preview horizon ahead of it; S shifts the grid by one
  step and predicts the new end point as above; the rear wheel's height is
  interpolated on the grid (wheelbase preview, eq. 20).

Force rate.  The design state is xi = [x, u_{k-1}, rho] and its input the force
increment du_k = u_k - u_{k-1}, penalised by ``q_du (du / (s_du h))^2 h`` -- the
force rate (du/dt / s_du)^2 integrated over the interval -- which keeps a gain
from chattering at the control rate (:func:`augmented_system`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["AugmentedSystem", "RoadModel", "SampledPlant", "augmented_system", "predicted_road", "register_road",
           "sample_plant"]

N_FORCES = 2  # front and rear actuator
N_ROAD = 2  # road heights under the front and rear wheel


@dataclass(frozen=True)
class SampledPlant:
    """Eqs. (D1)-(D2): the plant and its cost over one interval of ``h`` [s]."""

    Phi: NDArray[np.float64]  # (n, n)
    Gamma: NDArray[np.float64]  # (n, 2) [state per N]
    E0: NDArray[np.float64]  # (n, 2) road heights at the interval start [state per m]
    E1: NDArray[np.float64]  # (n, 2) road heights at the interval end
    W: NDArray[np.float64]  # (n + 6, n + 6) cost of v = [x, u, r_k, r_{k+1}] over the interval
    h: float  # [s]

    @property
    def n(self) -> int:
        return self.Phi.shape[0]


def sample_plant(A: NDArray[np.float64], B: NDArray[np.float64], G: NDArray[np.float64], C: NDArray[np.float64],
                 D: NDArray[np.float64], qy: NDArray[np.float64], r: float, h: float) -> SampledPlant:  # fmt: skip
    """Exact ZOH (force) / FOH (road) discretisation of plant and cost, eqs. (D1)-(D2).

    ``C, D`` map state and road input w to the cost outputs, ``qy`` weighs them,
    ``r`` weighs each force squared [1/N^2].
    """
    n = A.shape[0]
    m = N_FORCES
    N = n + m + 2 * N_ROAD  # chi = [x, u, q, sigma]
    iq, isg = n + m, n + m + N_ROAD
    F = np.zeros((N, N))
    F[:n, :n], F[:n, n:iq] = A, B
    F[:n, iq:isg], F[:n, isg:] = G[:, [0, 2]], G[:, [1, 3]]  # heights, velocities
    F[iq:isg, isg:] = np.eye(N_ROAD)  # dq/dt = sigma
    L = np.hstack([C, np.zeros((C.shape[0], m)), D[:, [0, 2]], D[:, [1, 3]]])
    W = L.T @ (np.asarray(qy)[:, None] * L)
    W[n:iq, n:iq] += r * np.eye(m)
    M = np.zeros((2 * N, 2 * N))
    M[:N, :N], M[:N, N:], M[N:, N:] = -F.T, W, F
    E = scipy.linalg.expm(M * h)
    E22 = E[N:, N:]
    Wd = E22.T @ E[:N, N:]
    # chi_0 = T v: q = r_k, sigma = (r_{k+1} - r_k) / h
    T = np.zeros((N, n + m + 2 * N_ROAD))
    T[:iq, :iq] = np.eye(iq)
    T[iq:isg, iq:isg] = np.eye(N_ROAD)
    T[isg:, iq:isg], T[isg:, isg:] = -np.eye(N_ROAD) / h, np.eye(N_ROAD) / h
    step = E22[:n] @ T
    Wv = T.T @ (0.5 * (Wd + Wd.T)) @ T
    return SampledPlant(Phi=step[:, :n], Gamma=step[:, n:iq], E0=step[:, iq:isg], E1=step[:, isg:],
                        W=0.5 * (Wv + Wv.T), h=float(h))  # fmt: skip


@dataclass(frozen=True)
class RoadModel:
    """rho_{k+1} = S rho_k, road heights under the wheels r_k = H rho_k."""

    S: NDArray[np.float64]  # (n_rho, n_rho)
    H: NDArray[np.float64]  # (2, n_rho)
    offsets: NDArray[np.float64]  # (n_rho,) register: grid positions from the front wheel [m]; predicted: empty

    @property
    def n(self) -> int:
        return self.S.shape[0]


def predicted_road(alpha: float, h: float) -> RoadModel:
    """Both wheels' heights, each predicted to decay at ``alpha`` [1/s] (ISO 8608, w = 2)."""
    return RoadModel(S=np.exp(-alpha * h) * np.eye(N_ROAD), H=np.eye(N_ROAD), offsets=np.zeros(0))


def register_road(alpha: float, h: float, speed: float, wheelbase: float, preview: float) -> RoadModel:
    """Profile heights v h apart, a wheelbase behind to ``preview`` [m] ahead of the front wheel."""
    dx = speed * h  # [m] the grid step: the distance of one control interval
    behind = int(np.floor(wheelbase / dx)) + 1  # points needed to interpolate at -wheelbase
    ahead = int(np.floor(preview / dx + 1e-9))
    offsets = dx * np.arange(-behind, ahead + 1, dtype=np.float64)
    n = offsets.size
    S = np.eye(n, k=1)
    S[-1, -1] = np.exp(-alpha * h)  # beyond the known horizon: the ISO 8608 prediction
    H = np.zeros((N_ROAD, n))
    H[0, behind] = 1.0  # the front wheel sits at offset 0
    pos = (wheelbase / dx) % 1.0  # the rear wheel between grid points i0 and i0 + 1
    i0 = behind - int(np.floor(wheelbase / dx)) - 1
    H[1, i0], H[1, i0 + 1] = pos, 1.0 - pos
    return RoadModel(S=S, H=H, offsets=offsets)


@dataclass(frozen=True)
class AugmentedSystem:
    """xi_{k+1} = A xi_k + B du_k, stage cost [xi; du]' [[Q, N], [N', R]] [xi; du]."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    Q: NDArray[np.float64]
    N: NDArray[np.float64]
    R: NDArray[np.float64]
    n_plant: int  # xi = [x (n_plant), u_prev (2), rho]

    @property
    def u_prev(self) -> slice:
        return slice(self.n_plant, self.n_plant + N_FORCES)

    @property
    def road(self) -> slice:
        return slice(self.n_plant + N_FORCES, self.A.shape[0])


def augmented_system(plant: SampledPlant, road: RoadModel, r_du: float) -> AugmentedSystem:
    """The rate-penalised design system: state [x, u_prev, rho], input du, ``r_du`` per N^2 of du."""
    n, m, nr = plant.n, N_FORCES, road.n
    nx = n + m + nr
    A = np.zeros((nx, nx))
    A[:n, :n], A[:n, n:n + m] = plant.Phi, plant.Gamma
    A[:n, n + m:] = plant.E0 @ road.H + plant.E1 @ road.H @ road.S
    A[n:n + m, n:n + m] = np.eye(m)
    A[n + m:, n + m:] = road.S
    B = np.zeros((nx, m))
    B[:n], B[n:n + m] = plant.Gamma, np.eye(m)
    # v = [x, u_prev + du, H rho, H S rho] = T [xi; du]
    T = np.zeros((n + m + 2 * N_ROAD, nx + m))
    T[:n, :n] = np.eye(n)
    T[n:n + m, n:n + m], T[n:n + m, nx:] = np.eye(m), np.eye(m)
    T[n + m:n + m + N_ROAD, n + m:nx] = road.H
    T[n + m + N_ROAD:, n + m:nx] = road.H @ road.S
    W = T.T @ plant.W @ T
    W[nx:, nx:] += r_du * np.eye(m)
    W = 0.5 * (W + W.T)
    return AugmentedSystem(A=A, B=B, Q=W[:nx, :nx], N=W[:nx, nx:], R=W[nx:, nx:], n_plant=n)
