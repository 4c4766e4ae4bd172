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
