"""M, C, K and the forcing vector against the printed eqs. (10)-(13)."""

from __future__ import annotations

import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.model import connectivity, equilibrium_state, equilibrium_states, max_stable_dt

P = hc.VehicleParams()


def random_designs(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return hc.DESIGN_LOWER + rng.random((n, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)


def box_corners() -> np.ndarray:
    bits = (np.arange(64)[:, None] >> np.arange(6)[None, :]) & 1
    return np.where(bits == 1, hc.DESIGN_UPPER, hc.DESIGN_LOWER)


def test_matrices_match_printed_entries() -> None:
    k_s, c_s, k_f, c_f, k_r, c_r = random_designs(1, seed=3)[0]
    a, b, r = P.a, P.b, P.r
    K_paper = np.array(  # eq. (12) as printed
        [
            [k_s, -k_s, r * k_s, 0, 0],
            [-k_s, k_s + k_f + k_r, -r * k_s - a * k_f + b * k_r, -k_f, -k_r],
            [r * k_s, -r * k_s - a * k_f + b * k_r, r**2 * k_s + a**2 * k_f + b**2 * k_r, a * k_f, -b * k_r],
            [0, -k_f, a * k_f, k_f + P.k_tf, 0],
            [0, -k_r, -b * k_r, 0, k_r + P.k_tr],
        ]
    )
    C_paper = np.array(  # eq. (11) as printed
        [
            [c_s, -c_s, r * c_s, 0, 0],
            [-c_s, c_s + c_f + c_r, -r * c_s - a * c_f + b * c_r, -c_f, -c_r],
            [r * c_s, -r * c_s - a * c_f + b * c_r, r**2 * c_s + a**2 * c_f + b**2 * c_r, a * c_f, -b * c_r],
            [0, -c_f, a * c_f, c_f + P.c_tf, 0],
            [0, -c_r, -b * c_r, 0, c_r + P.c_tr],
        ]
    )
    X = np.array([[k_s, c_s, k_f, c_f, k_r, c_r]])
    np.testing.assert_allclose(hc.stiffness_matrix(X, P)[0], K_paper, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(hc.damping_matrix(X, P)[0], C_paper, rtol=1e-14, atol=1e-9)
    np.testing.assert_array_equal(hc.mass_matrix(P), np.diag([132.0, 2040.0, 4630.0, 44.0, 44.0]))


def test_symmetric_and_positive_definite_over_the_box() -> None:
    X = np.vstack([box_corners(), random_designs(200)])
    K = hc.stiffness_matrix(X, P)
    C = hc.damping_matrix(X, P)
    np.testing.assert_array_equal(K, np.swapaxes(K, 1, 2))
    np.testing.assert_array_equal(C, np.swapaxes(C, 1, 2))
    assert np.linalg.eigvalsh(K).min() > 0.0
    assert np.linalg.eigvalsh(C).min() > 0.0


def test_forcing_vector_has_five_entries() -> None:
    F = hc.road_forcing(0.01, 0.2, -0.02, 0.1, P)
    np.testing.assert_allclose(F, [0, 0, 0, P.k_tf * 0.01 + P.c_tf * 0.2, P.k_tr * -0.02 + P.c_tr * 0.1])


def test_rigid_translation_stretches_no_suspension_spring() -> None:
    # Lifting the whole car by 1 m only loads the tires: K [1,1,0,1,1] = tire terms.
    K = hc.stiffness_matrix(random_designs(5), P)
    np.testing.assert_allclose(K @ np.array([1.0, 1, 0, 1, 1]), np.tile([0, 0, 0, P.k_tf, P.k_tr], (5, 1)), atol=1e-8)


def test_actuator_is_an_internal_force_pair() -> None:
    # The actuator pushes body and wheel apart: no net vertical force on the car.
    B = hc.actuator_matrix(P)
    np.testing.assert_allclose(B[[0, 1, 3, 4]].sum(axis=0), 0.0, atol=1e-15)
    np.testing.assert_allclose(B[:, 0], connectivity(P)["front"])


def test_state_space_matches_second_order_form() -> None:
    x = random_designs(1, seed=7)[0]
    A, B_u, B_w = hc.state_space(x, P)
    rng = np.random.default_rng(1)
    z, zd, u, w = rng.normal(size=5), rng.normal(size=5), rng.normal(size=2), rng.normal(size=4)
    M, C, K = hc.mass_matrix(P), hc.damping_matrix(x, P)[0], hc.stiffness_matrix(x, P)[0]
    F = hc.road_forcing(*w, P) + hc.actuator_matrix(P) @ u
    zdd = np.linalg.solve(M, F - C @ zd - K @ z)
    s_dot = A @ np.concatenate([z, zd]) + B_u @ u + B_w @ w
    np.testing.assert_allclose(s_dot, np.concatenate([zd, zdd]), rtol=1e-12, atol=1e-9)


def test_natural_frequencies_are_plausible() -> None:
    f = hc.natural_frequencies(hc.DEFAULT_DESIGN, P)[0]
    assert 0.5 < f[0] < 2.0  # body bounce/pitch near 1 Hz
    assert 9.0 < f[-1] < 20.0  # wheel hop near 13 Hz
    assert max_stable_dt(hc.DESIGN_UPPER, P) > 1e-3


def test_vehicle_params_validate() -> None:
    with pytest.raises(ValueError, match="m_s"):
        hc.VehicleParams(m_s=-1.0)
    with pytest.raises(ValueError, match="shape"):
        hc.stiffness_matrix(np.ones(5), P)


def test_batched_equilibrium_is_the_per_row_one_bit_for_bit() -> None:
    """The lane reset's batched rest states (one solve for every road start) equal
    equilibrium_state row by row, rigid lifts (z_Rf == z_Rr) included."""
    rng = np.random.default_rng(3)
    road0 = rng.normal(0.0, 0.02, (40, 4))
    road0[[4, 9], 2] = road0[[4, 9], 0]  # rigid lifts
    road0[7] = 0.0
    for design in (np.asarray(hc.DEFAULT_DESIGN, dtype=float), np.asarray(hc.DESIGN_LOWER, dtype=float)):
        got = equilibrium_states(design, hc.VehicleParams(), road0)
        want = np.stack([equilibrium_state(design[None], hc.VehicleParams(), *r)[:, 0] for r in road0.tolist()], axis=1)
        assert got.shape == (15, 40)
        np.testing.assert_array_equal(got, want)
    tables = road0.astype(np.float32)  # a float32 road table's start: float64 arithmetic all the same
    want = np.stack([equilibrium_state(design[None], hc.VehicleParams(), *r)[:, 0] for r in tables.tolist()], axis=1)
    np.testing.assert_array_equal(equilibrium_states(design, hc.VehicleParams(), tables), want)
    rigid = np.repeat(road0[:3, :1], 4, axis=1)  # every row a rigid lift
    want = np.stack([equilibrium_state(design[None], hc.VehicleParams(), *r)[:, 0] for r in rigid.tolist()], axis=1)
    np.testing.assert_array_equal(equilibrium_states(design, hc.VehicleParams(), rigid), want)
    assert equilibrium_states(design, hc.VehicleParams(), np.zeros((0, 4))).shape == (15, 0)
