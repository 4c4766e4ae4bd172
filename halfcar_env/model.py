"""The 5-DOF half-car ride model: M, C, K and the forcing vector, eqs. (9)-(14).

Generalised coordinates, eq. (14)::

    z = [z_c, z_s, theta_s, z_tf, z_tr]      [m, m, rad, m, m]

all measured from static equilibrium, so gravity drops out of eq. (9).

The matrices of eqs. (10)-(12) are authoritative (NOTES item 2). They are exactly
the sum of one rank-one term per spring or damper,

    K = sum_e  k_e * e e^T,       C = sum_e  c_e * e e^T,

where ``e`` maps z onto the element's extension. With the attachment points
seat ``z_s - r*theta``, front ``z_s - a*theta``, rear ``z_s + b*theta``:

    e_seat  = [1, -1,  r,  0,  0]      extension z_c - (z_s - r theta)
    e_front = [0,  1, -a, -1,  0]      extension (z_s - a theta) - z_tf
    e_rear  = [0,  1,  b,  0, -1]      extension (z_s + b theta) - z_tr
    e_tf    = [0,  0,  0,  1,  0]      tire: z_tf - z_Rf
    e_tr    = [0,  0,  0,  0,  1]      tire: z_tr - z_Rr

Expanding, e.g. K[1, 2] = -r k_s - a k_f + b k_r and K[2, 3] = a k_f, as printed
in eq. (12). A force ``u`` that extends a suspension (an actuator between body and
wheel) enters eq. (9) as the generalised force ``u * e``.
"""

from __future__ import annotations

from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .params import VehicleParams, as_design_array, as_params

N_DOF: Final[int] = 5
DOF_NAMES: Final[tuple[str, ...]] = ("z_c", "z_s", "theta_s", "z_tf", "z_tr")
DOF_UNITS: Final[tuple[str, ...]] = ("m", "m", "rad", "m", "m")


def connectivity(params: VehicleParams) -> dict[str, NDArray[np.float64]]:
    """Extension vectors ``e`` of every spring/damper element (module docstring)."""
    a, b, r = params.a, params.b, params.r
    return {
        "seat": np.array([1.0, -1.0, r, 0.0, 0.0]),
        "front": np.array([0.0, 1.0, -a, -1.0, 0.0]),
        "rear": np.array([0.0, 1.0, b, 0.0, -1.0]),
        "tire_front": np.array([0.0, 0.0, 0.0, 1.0, 0.0]),
        "tire_rear": np.array([0.0, 0.0, 0.0, 0.0, 1.0]),
    }


def mass_matrix(params: VehicleParams | None = None) -> NDArray[np.float64]:
    """M of eq. (10), shape (5, 5)."""
    params = as_params(params)
    return np.diag(params.mass_diagonal)


def _assemble(
    seat: NDArray[np.float64],
    front: NDArray[np.float64],
    rear: NDArray[np.float64],
    tire_front: float,
    tire_rear: float,
    params: VehicleParams,
) -> NDArray[np.float64]:
    e = connectivity(params)
    out = (
        seat[:, None, None] * np.outer(e["seat"], e["seat"])
        + front[:, None, None] * np.outer(e["front"], e["front"])
        + rear[:, None, None] * np.outer(e["rear"], e["rear"])
    )
    out[:, 3, 3] += tire_front
    out[:, 4, 4] += tire_rear
    return out


def stiffness_matrix(designs: ArrayLike, params: VehicleParams | None = None) -> NDArray[np.float64]:
    """K of eq. (12) for each design of eq. (19): shape (n, 5, 5)."""
    params = as_params(params)
    X = as_design_array(designs, check_bounds=False)
    return _assemble(X[:, 0], X[:, 2], X[:, 4], params.k_tf, params.k_tr, params)


def damping_matrix(designs: ArrayLike, params: VehicleParams | None = None) -> NDArray[np.float64]:
    """C of eq. (11) for each design of eq. (19): shape (n, 5, 5)."""
    params = as_params(params)
    X = as_design_array(designs, check_bounds=False)
    return _assemble(X[:, 1], X[:, 3], X[:, 5], params.c_tf, params.c_tr, params)


def road_forcing(
    z_front: ArrayLike,
    zd_front: ArrayLike,
    z_rear: ArrayLike,
    zd_rear: ArrayLike,
    params: VehicleParams | None = None,
) -> NDArray[np.float64]:
    """Forcing vector F of eq. (13) (all five entries, NOTES item 3), shape (..., 5).

    F = [0, 0, 0, k_tf z_Rf + c_tf dz_Rf/dt, k_tr z_Rr + c_tr dz_Rr/dt]^T
    """
    params = as_params(params)
    front = params.k_tf * np.asarray(z_front) + params.c_tf * np.asarray(zd_front)
    rear = params.k_tr * np.asarray(z_rear) + params.c_tr * np.asarray(zd_rear)
    front, rear = np.broadcast_arrays(front, rear)
    F = np.zeros(front.shape + (N_DOF,))
    F[..., 3] = front
    F[..., 4] = rear
    return F


def actuator_matrix(params: VehicleParams | None = None) -> NDArray[np.float64]:
    """Generalised-force directions of the front and rear actuators, shape (5, 2).

    Column j is e_front / e_rear: a positive force extends that suspension, pushing
    the body up at its attachment point and the wheel down.
    """
    params = as_params(params)
    e = connectivity(params)
    return np.stack([e["front"], e["rear"]], axis=1)


def natural_frequencies(designs: ArrayLike, params: VehicleParams | None = None) -> NDArray[np.float64]:
    """Undamped natural frequencies [Hz] of each design, ascending, shape (n, 5)."""
    params = as_params(params)
    K = stiffness_matrix(designs, params)
    m_inv_sqrt = 1.0 / np.sqrt(params.mass_diagonal)
    # M^-1/2 K M^-1/2 is symmetric and has the eigenvalues omega^2 of (K, M).
    A = K * m_inv_sqrt[None, :, None] * m_inv_sqrt[None, None, :]
    omega2 = np.linalg.eigvalsh(A)
    return np.sqrt(np.clip(omega2, 0.0, None)) / (2.0 * np.pi)


def state_space(
    design: ArrayLike, params: VehicleParams | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Continuous-time state space of eq. (9) for one design.

    State s = [z, dz/dt] (10 entries); ``ds/dt = A s + B_u u + B_w w`` with actuator
    forces u = [u_front, u_rear] [N] and road inputs w = [z_Rf, dz_Rf, z_Rr, dz_Rr].
    Returns (A (10, 10), B_u (10, 2), B_w (10, 4)).
    """
    params = as_params(params)
    X = as_design_array(design, check_bounds=False)
    if X.shape[0] != 1:
        raise ValueError(f"state_space takes one design, got {X.shape[0]}")
    M_inv = np.diag(1.0 / params.mass_diagonal)
    K = stiffness_matrix(X, params)[0]
    C = damping_matrix(X, params)[0]
    A = np.zeros((10, 10))
    A[:5, 5:] = np.eye(5)
    A[5:, :5] = -M_inv @ K
    A[5:, 5:] = -M_inv @ C
    B_u = np.zeros((10, 2))
    B_u[5:, :] = M_inv @ actuator_matrix(params)
    road_to_force = np.zeros((5, 4))
    road_to_force[3, 0], road_to_force[3, 1] = params.k_tf, params.c_tf
    road_to_force[4, 2], road_to_force[4, 3] = params.k_tr, params.c_tr
    B_w = np.zeros((10, 4))
    B_w[5:, :] = M_inv @ road_to_force
    return A, B_u, B_w


def equilibrium_state(
    X: NDArray[np.float64],
    params: VehicleParams,
    z_front: float,
    zd_front: float,
    z_rear: float,
    zd_rear: float,
) -> NDArray[np.float64]:
    """Initial Newmark states (15, n) [x, v, a]: at rest in static equilibrium on the road.

    K z_0 = [0, 0, 0, k_tf z_Rf(0), k_tr z_Rr(0)] (gravity is out of eq. 9, so this is
    the static offset from the road); at rest dz/dt = 0 and eq. (9) at t = 0 gives
    M a_0 = F(0) - K z_0 = the tire damper forces c_t dz_R/dt only.
    """
    n = X.shape[0]
    if z_front == z_rear:
        # the whole car lifted rigidly: no spring is stretched (K e_rigid = tire terms)
        x0 = np.tile(np.array([z_front, z_front, 0.0, z_front, z_front])[:, None], (1, n))
    else:
        K = stiffness_matrix(X, params)
        rhs = np.zeros((n, N_DOF))
        rhs[:, 3] = params.k_tf * z_front
        rhs[:, 4] = params.k_tr * z_rear
        x0 = np.linalg.solve(K, rhs[..., None])[..., 0].T
    S0 = np.zeros((3 * N_DOF, n))
    S0[0:N_DOF] = x0
    S0[2 * N_DOF + 3] = params.c_tf * zd_front / params.m_tf
    S0[2 * N_DOF + 4] = params.c_tr * zd_rear / params.m_tr
    return S0


def equilibrium_states(design: NDArray[np.float64], params: VehicleParams, road0: NDArray[np.float64]
                       ) -> NDArray[np.float64]:  # fmt: skip
    """Rest states (15, m) of one design on m road starts ``road0`` (m, 4) ``[z_Rf, dz_Rf/dt,
    z_Rr, dz_Rr/dt]``: :func:`equilibrium_state` of each row, with the same arithmetic (one
    batched solve of the same K for every row that is not a rigid lift), the same bits."""
    road0 = np.asarray(road0, dtype=np.float64)  # float64 arithmetic, as equilibrium_state's floats
    m = road0.shape[0]
    z_f, zd_f, z_r, zd_r = road0.T
    x0 = np.empty((N_DOF, m))
    rigid = z_f == z_r
    x0[:, rigid] = np.array([z_f[rigid], z_f[rigid], np.zeros(int(rigid.sum())), z_f[rigid], z_f[rigid]])
    if not rigid.all():
        K = stiffness_matrix(design[None, :], params)  # (1, 5, 5): the same matrix for every row
        rhs = np.zeros((int((~rigid).sum()), N_DOF))
        rhs[:, 3] = params.k_tf * z_f[~rigid]
        rhs[:, 4] = params.k_tr * z_r[~rigid]
        x0[:, ~rigid] = np.linalg.solve(np.broadcast_to(K, (rhs.shape[0], N_DOF, N_DOF)), rhs[..., None])[..., 0].T
    S0 = np.zeros((3 * N_DOF, m))
    S0[0:N_DOF] = x0
    S0[2 * N_DOF + 3] = params.c_tf * zd_f / params.m_tf
    S0[2 * N_DOF + 4] = params.c_tr * zd_r / params.m_tr
    return S0


def max_stable_dt(designs: ArrayLike, params: VehicleParams | None = None, samples_per_period: float = 10.0) -> float:
    """Largest time step [s] that resolves every design's highest mode.

    Newmark's average-acceleration rule is unconditionally stable, but its period
    error grows like (omega dt)^2 / 12; ten steps per period of the highest mode
    keeps it below 3 %.
    """
    f_max = float(natural_frequencies(designs, params).max())
    return 1.0 / (samples_per_period * f_max)
