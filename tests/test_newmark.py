"""The compiled Newmark kernel against exact solutions and a dense textbook reference."""

from __future__ import annotations

import numpy as np
import pytest
from reference import dense_newmark

import halfcar_env as hc
from halfcar_env.kernels import newmark

P = hc.VehicleParams()


def one_dof_error(dt: float, gamma: float = 0.5, beta: float = 0.25) -> float:
    """Max error of Newmark on m x'' + c x' + k x = 0, x(0) = 1, against the exact solution."""
    m, c, k = 2.0, 0.6, 80.0
    wn = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    n = int(round(3.0 / dt)) + 1
    t = np.arange(n) * dt
    exact = np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta * wn / wd * np.sin(wd * t))
    x, _, _ = dense_newmark(
        np.array([[m]]), np.array([[c]]), np.array([[k]]), np.zeros((n, 1)), np.ones(1), np.zeros(1), dt, gamma, beta
    )
    return float(np.abs(x[:, 0] - exact).max())


def test_one_dof_exact_solution_second_order() -> None:
    errors = [one_dof_error(dt) for dt in (4e-3, 2e-3, 1e-3)]
    assert errors[-1] < 1e-4
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)  # O(dt^2)


def short_road() -> hc.Road:
    return hc.Road.iso8608("BC", segment_length=[10.0, 10.0], seed=5)


@pytest.mark.parametrize("gamma,beta", [(0.5, 0.25), (0.5, 1.0 / 6.0), (0.6, 0.3025)])
def test_kernel_matches_dense_reference(gamma: float, beta: float) -> None:
    road = short_road()
    rng = np.random.default_rng(2)
    X = hc.DESIGN_LOWER + rng.random((3, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    dt, speed = 1e-3, 20.0
    inputs = road.sample(speed, dt, P.wheelbase)
    F = hc.road_forcing(inputs.z_front, inputs.zd_front, inputs.z_rear, inputs.zd_rear, P)
    for x in X:
        res = hc.simulate(x, road, speed, dt, P, gamma=gamma, beta=beta)
        K, C, M = hc.stiffness_matrix(x, P)[0], hc.damping_matrix(x, P)[0], hc.mass_matrix(P)
        zr, _, _ = dense_newmark(M, C, K, F, res.z[:, 0], res.zd[:, 0], dt, gamma, beta)
        scale = np.abs(zr).max()
        np.testing.assert_allclose(res.z.T, zr, rtol=0, atol=1e-9 * scale)


def test_population_kernel_equals_history_kernel() -> None:
    road = short_road()
    rng = np.random.default_rng(4)
    X = hc.DESIGN_LOWER + rng.random((37, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)  # not a multiple of 16 lanes
    F = hc.evaluate_designs(X, road, 15.0)
    for i in (0, 16, 36):
        np.testing.assert_allclose(F[i], hc.simulate(X[i], road, 15.0).objectives, rtol=1e-10)


def harmonic_response_error(dt: float) -> float:
    """Relative error of the simulated steady-state amplitude on a sinusoidal road."""
    speed, wavelength, amp = 20.0, 4.0, 0.01  # 5 Hz excitation
    x = np.linspace(0.0, 400.0, 80_001)
    road = hc.Road.from_samples(x, amp * np.sin(2 * np.pi * x / wavelength))
    design = np.array([40_000.0, 3_000.0, 60_000.0, 8_000.0, 60_000.0, 8_000.0])
    res = hc.simulate(design, road, speed, dt, P)
    f = speed / wavelength
    H = hc.frequency_response(design, f, speed, P)[0]
    t = res.t
    keep = t > t[-1] - 4.0  # after the transients
    # least-squares amplitude of the seat acceleration at f over the last 4 s
    basis = np.stack([np.sin(2 * np.pi * f * t[keep]), np.cos(2 * np.pi * f * t[keep])], axis=1)
    coef, *_ = np.linalg.lstsq(basis, res.seat_acceleration[keep], rcond=None)
    simulated = np.hypot(*coef)
    expected = amp * (2 * np.pi * f) ** 2 * abs(H[0])
    return abs(simulated / expected - 1.0)


def test_harmonic_road_matches_frequency_response_second_order() -> None:
    errors = np.array([harmonic_response_error(dt) for dt in (4e-3, 2e-3, 1e-3)])
    assert errors[-1] < 2e-3
    ratios = errors[:-1] / errors[1:]
    assert np.all((ratios > 3.0) & (ratios < 5.0)), errors


def test_newmark_constants_validate() -> None:
    with pytest.raises(ValueError, match="dt"):
        newmark.newmark_constants(0.0)
    with pytest.raises(ValueError, match="beta"):
        newmark.newmark_constants(1e-3, 0.5, 0.0)
