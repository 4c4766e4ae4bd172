"""Linear MPC with road preview, force limits and a suspension-travel constraint (OSQP).

The prediction model and the cost are those of ``lqr-preview``
(:mod:`baselines.discrete`, :mod:`baselines.lqr`): the augmented system
xi = [x, u_prev, rho] with the road register rho, input the force increment du,
sampled exactly at ``control_dt``. Over a fixed horizon of N steps the MPC solves
(condensed, decision variables du_0..du_{N-1} and travel slacks e_1..e_N)::

    min  sum_{i<N} [xi_i; du_i]' [[Q, N], [N', R]] [xi_i; du_i] + xi_N' P xi_N + w_e |e|^2 + l_e 1'e
    s.t. xi_{i+1} = A xi_i + B du_i                   (the known road ahead is in rho)
         u_lo <= u_i = u_prev + sum_{j<=i} du_j <= u_hi      (force limits)
         |travel_i| <= margin * travel_limit + e_i,  e_i >= 0   (suspension travel, soft)

with P the dLQR Riccati solution, so with no active constraint the first move is
exactly ``lqr-preview``'s (a test checks it) and the constraints are what the MPC
adds. Force limits: ``max_force`` when active; semi-active, the first step's
force must be realisable by the damper at the current deflection rate
(c in [c_min, c_max]), later steps are free. The QP matrices are built once per
design (speed), OSQP is set up once per episode and warm-started from the shifted
previous solution at every step; the solve time per step (CPU time of the solving
thread, and wall clock) is recorded (:meth:`MPC.timing`).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .controllers import ControlContext, measure
from .lqr import DLQRGains, PreviewLQR

__all__ = ["MPC", "MPCSettings", "QPMatrices", "qp_matrices"]

_SOLVED = (1, 2)  # OSQP status_val: solved, solved inaccurate
#: OSQP's rho adaptation every 25 iterations. Its default (0) times the setup and adapts
#: after a fraction of it, so the iterates, and the MPC's forces at ~1e-6, varied run to run.
ADAPTIVE_RHO_INTERVAL = 25


@dataclass(frozen=True)
class MPCSettings:
    """Horizon, constraint and solver settings of the MPC."""

    horizon: int = 20  # [steps] N: 0.2 s at 10 ms
    travel_margin: float = 0.9  # [-] travel constrained to margin * travel_limit
    slack_weight: float = 1e4  # [-] w_e and l_e relative to the largest travel weight of the stage cost
    eps: float = 1e-5  # [-] OSQP absolute and relative tolerance (scaled problem)
    max_iter: int = 2000  # OSQP iterations per step
    force_unit: float = 1000.0  # [N] decision variables du in kN (conditioning)
    travel_unit: float = 0.01  # [m] slacks in cm

    def __post_init__(self) -> None:
        if self.horizon < 1 or not 0.0 < self.travel_margin <= 1.0 or self.slack_weight <= 0.0:
            raise ValueError(f"MPCSettings: horizon >= 1, 0 < travel_margin <= 1, slack_weight > 0; got {self}")


@dataclass(frozen=True)
class QPMatrices:
    """The condensed QP of one design: cost, prediction of the travel, force sums."""

    H: NDArray[np.float64]  # (2N, 2N) Hessian in du [kN]
    F: NDArray[np.float64]  # (2N, n_xi) linear term q = F xi_0
    T_du: NDArray[np.float64]  # (2N, 2N) predicted travels at steps 1..N from du [m per kN]
    T_xi: NDArray[np.float64]  # (2N, n_xi) ... and from xi_0 [m]
    slack: float  # w_e in the scaled problem


def _travel_rows(gains: DLQRGains, params: Any) -> NDArray[np.float64]:
    """(2, n_xi): front and rear suspension travel (z_s -/+ a, b theta - z_t) of xi."""
    n_xi = gains.system.A.shape[0]
    C = np.zeros((2, n_xi))
    C[0, [1, 2, 3]] = (1.0, -params.a, -1.0)
    C[1, [1, 2, 4]] = (1.0, params.b, -1.0)
    return C


@functools.lru_cache(maxsize=32)
def _qp_cached(gains: DLQRGains, params: Any, settings: MPCSettings) -> QPMatrices:
    sys, N, m = gains.system, settings.horizon, 2
    n = sys.A.shape[0]
    Bs = sys.B * settings.force_unit  # du in kN
    Ct = _travel_rows(gains, params)
    H = np.zeros((N * m, N * m))
    F = np.zeros((N * m, n))
    T_du = np.zeros((N * m, N * m))
    T_xi = np.zeros((N * m, n))
    Sx = np.eye(n)  # xi_i = Sx xi_0 + Su du
    Su = np.zeros((n, N * m))
    Ns = sys.N * settings.force_unit
    Rs = sys.R * settings.force_unit**2
    for i in range(N + 1):
        W = sys.Q if i < N else gains.P
        H += Su.T @ W @ Su
        F += Su.T @ W @ Sx
        if i < N:
            cols = slice(i * m, (i + 1) * m)
            H[cols, :] += Ns.T @ Su
            H[:, cols] += Su.T @ Ns
            H[cols, cols] += Rs
            F[cols] += Ns.T @ Sx
            Su = sys.A @ Su
            Su[:, cols] += Bs
            Sx = sys.A @ Sx
            rows = slice(i * m, (i + 1) * m)  # travel at step i + 1
            T_du[rows], T_xi[rows] = Ct @ Su, Ct @ Sx
    scale = 1.0 / np.max(np.abs(np.diag(H)))
    travel_w = float(np.max(np.abs(np.diag(Ct @ sys.Q @ Ct.T)))) * settings.travel_unit**2
    return QPMatrices(H=0.5 * (H + H.T) * scale, F=F * scale, T_du=T_du, T_xi=T_xi,
                      slack=settings.slack_weight * max(travel_w * scale, 1e-12))  # fmt: skip


def qp_matrices(gains: DLQRGains, params: Any, settings: MPCSettings) -> QPMatrices:
    """The condensed QP for one dLQR design (cached per design and settings)."""
    return _qp_cached(gains, params, settings)


class MPC(PreviewLQR):
    """Preview MPC (privileged like ``lqr-preview``: full state and the road ahead)."""

    name = "mpc"
    description = "linear MPC with road preview, force and travel limits (OSQP)"

    def __init__(self, settings: MPCSettings | None = None, name: str | None = None, **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.settings = settings or MPCSettings()
        self._times: list[tuple[float, float, int]] = []
        self._fallbacks = 0

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        assert self.gains is not None
        import osqp

        s, ctx = self.settings, self.context
        self.qp = qp_matrices(self.gains, ctx.config.params, s)
        N2 = 2 * s.horizon
        I, Z = np.eye(N2), np.zeros((N2, N2))
        L = np.kron(np.tril(np.ones((s.horizon, s.horizon))), np.eye(2))  # u_i - u_prev = L du
        T = self.qp.T_du / s.travel_unit  # travel in slack units
        self._A = np.block([[L, Z], [T, -I], [T, I], [Z, I]])
        P = np.block([[self.qp.H, Z], [Z, self.qp.slack * I]])
        self._q_slack = np.full(N2, self.qp.slack)  # linear slack cost: exact penalty
        self._limit = s.travel_margin * ctx.config.travel_limit / s.travel_unit
        self._solver = osqp.OSQP()
        self._solver.setup(P=sp.csc_matrix(np.triu(P)), q=np.zeros(2 * N2), A=sp.csc_matrix(self._A),
                           l=np.full(4 * N2, -np.inf), u=np.full(4 * N2, np.inf), eps_abs=s.eps, eps_rel=s.eps,
                           max_iter=s.max_iter, warm_starting=True, polishing=False, verbose=False,
                           adaptive_rho_interval=ADAPTIVE_RHO_INTERVAL)  # fmt: skip
        self._z: NDArray[np.float64] | None = None
        self._times, self._fallbacks = [], 0

    def _force_bounds(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> tuple[NDArray, NDArray]:
        """Bounds on u_i [N], i < N, stacked (2N,)."""
        ctx, N = self.context, self.settings.horizon
        if ctx.config.actuator == "active":
            f = ctx.config.max_force
            return np.full(2 * N, -f), np.full(2 * N, f)
        rate = measure(obs, info, ctx).deflection_rate
        d = ctx.config.passive_design
        c_p = np.array([d[3], d[5]])
        a, b = (c_p - ctx.config.c_max) * rate, (c_p - ctx.config.c_min) * rate
        lo, hi = np.full(2 * N, -np.inf), np.full(2 * N, np.inf)
        lo[:2], hi[:2] = np.minimum(a, b), np.maximum(a, b)
        return lo, hi

    def model_force(self, obs: NDArray[np.float64], info: Mapping[str, Any]) -> NDArray[np.float64]:
        assert self.gains is not None
        xi = self.design_state(obs, info)
        s, qp, N2 = self.settings, self.qp, 2 * self.settings.horizon
        lo, hi = self._force_bounds(obs, info)
        u_prev = np.tile(self.u_prev, s.horizon)
        c = qp.T_xi @ xi / s.travel_unit
        inf = np.full(N2, np.inf)
        l = np.concatenate([(lo - u_prev) / s.force_unit, -inf, -self._limit - c, np.zeros(N2)])
        u = np.concatenate([(hi - u_prev) / s.force_unit, self._limit - c, inf, inf])
        t0, c0 = time.perf_counter(), time.thread_time()
        self._solver.update(q=np.concatenate([qp.F @ xi, self._q_slack]), l=l, u=u)
        if self._z is not None:
            self._solver.warm_start(x=self._z)
        res = self._solver.solve(raise_error=False)
        self._times.append((time.thread_time() - c0, time.perf_counter() - t0, res.info.iter))
        if res.info.status_val not in _SOLVED or not np.all(np.isfinite(res.x)):
            self._fallbacks += 1
            self._z = None
            return np.clip(self.gains.force(xi), lo[:2], hi[:2])  # the dLQR law, clipped
        z = np.asarray(res.x, dtype=np.float64)
        self._z = np.concatenate([z[2:N2], np.zeros(2), z[N2 + 2:], np.zeros(2)])  # shifted: next warm start
        return self.u_prev + z[:2] * s.force_unit

    def timing(self) -> dict[str, float]:
        """Per control step of the last episode: QP update + solve time [ms], OSQP iterations, dLQR fallbacks.

        ``solve_ms_*`` is the CPU time of the solving thread (``time.thread_time``), which
        a busy shared machine does not inflate; ``wall_ms_mean`` is the wall-clock time.
        """
        if not self._times:
            return {}
        cpu, wall, iters = (np.array(v, dtype=np.float64) for v in zip(*self._times))
        cpu, wall = cpu * 1e3, wall * 1e3
        return {"solve_ms_mean": float(cpu.mean()), "solve_ms_p95": float(np.percentile(cpu, 95)),
                "solve_ms_max": float(cpu.max()), "wall_ms_mean": float(wall.mean()), "iterations_mean": float(iters.mean()),
                "steps": float(cpu.size), "fallbacks": float(self._fallbacks)}  # fmt: skip
