"""Slow, obviously-correct references the compiled kernels are tested against."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def dense_newmark(
    M: NDArray[np.float64],
    C: NDArray[np.float64],
    K: NDArray[np.float64],
    F: NDArray[np.float64],
    x0: NDArray[np.float64],
    v0: NDArray[np.float64],
    dt: float,
    gamma: float = 0.5,
    beta: float = 0.25,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Textbook Newmark on M a + C v + K x = F(t_k), one dense solve per step.

    F has shape (n_steps, n_dof); returns x, v, a of shape (n_steps, n_dof).
    """
    n_steps, n = F.shape
    x = np.zeros((n_steps, n))
    v = np.zeros((n_steps, n))
    a = np.zeros((n_steps, n))
    x[0], v[0] = x0, v0
    a[0] = np.linalg.solve(M, F[0] - C @ v0 - K @ x0)
    for k in range(n_steps - 1):
        # x_{k+1} = x_k + dt v_k + dt^2 ((1/2 - beta) a_k + beta a_{k+1})
        # v_{k+1} = v_k + dt ((1 - gamma) a_k + gamma a_{k+1})
        x_pred = x[k] + dt * v[k] + dt * dt * (0.5 - beta) * a[k]
        v_pred = v[k] + dt * (1.0 - gamma) * a[k]
        lhs = M + gamma * dt * C + beta * dt * dt * K
        a[k + 1] = np.linalg.solve(lhs, F[k + 1] - C @ v_pred - K @ x_pred)
        x[k + 1] = x_pred + beta * dt * dt * a[k + 1]
        v[k + 1] = v_pred + gamma * dt * a[k + 1]
    return x, v, a


def nonlinear_reference(design, road, speed: float, params, t_eval: NDArray[np.float64]) -> NDArray[np.float64]:
    """The nonlinear half car integrated by SciPy's DOP853 (rtol 1e-10, steps <= 0.2 ms).

    Written from the element definitions (VehicleParams' docstring), independently of
    the compiled kernel: bump stops ``k_bs (delta -+ travel)`` beyond ``+-travel``, the
    progressive spring ``k3 delta^3``, the rebound damping ``ratio c`` at extension
    rate > 0, and a tire that cannot pull. Returns (10, n): z and dz/dt at ``t_eval``.
    """
    from scipy.integrate import solve_ivp

    from halfcar_env.model import damping_matrix, equilibrium_state, mass_matrix, stiffness_matrix

    p = params
    X = np.asarray(design, dtype=np.float64)[None]
    M, K, C = mass_matrix(p), stiffness_matrix(X, p).reshape(5, 5), damping_matrix(X, p).reshape(5, 5)
    M_inv = np.linalg.inv(M)
    a, b = p.a, p.b
    c_f, c_r = X[0, 3], X[0, 5]
    load_f, load_r = p.static_wheel_loads

    def element(delta: float, rate: float, c: float) -> float:  # resists the extension delta
        f = p.spring_progressive * delta**3
        if p.bump_stop_travel > 0.0:
            excess = max(0.0, abs(delta) - p.bump_stop_travel)
            f += p.bump_stop_stiffness * np.sign(delta) * excess
        if rate > 0.0:
            f += (p.damper_rebound_ratio - 1.0) * c * rate
        return f

    def rhs(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        x, v = y[:5], y[5:]
        h, s = road.evaluate(np.array([speed * t, speed * t - (a + b)]))
        z_f, zd_f, z_r, zd_r = h[0], speed * s[0], h[1], speed * s[1]
        F = np.array([0.0, 0.0, 0.0, p.k_tf * z_f + p.c_tf * zd_f, p.k_tr * z_r + p.c_tr * zd_r])
        f_f = element(x[1] - a * x[2] - x[3], v[1] - a * v[2] - v[3], c_f)
        f_r = element(x[1] + b * x[2] - x[4], v[1] + b * v[2] - v[4], c_r)
        N = np.array([0.0, -f_f - f_r, a * f_f - b * f_r, f_f, f_r])
        if p.tire_liftoff:  # a pulling tire gives back its pull: contact force 0
            N[3] -= min(0.0, load_f + p.k_tf * (z_f - x[3]) + p.c_tf * (zd_f - v[3]))
            N[4] -= min(0.0, load_r + p.k_tr * (z_r - x[4]) + p.c_tr * (zd_r - v[4]))
        return np.concatenate([v, M_inv @ (F + N - K @ x - C @ v)])

    h0, s0 = road.evaluate(np.array([0.0, -(a + b)]))
    S0 = equilibrium_state(X, p, h0[0], speed * s0[0], h0[1], speed * s0[1])[:10, 0]
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), S0, method="DOP853", t_eval=t_eval, rtol=1e-10, atol=1e-12,
                    max_step=2e-4)  # fmt: skip
    assert sol.success, sol.message
    return sol.y
