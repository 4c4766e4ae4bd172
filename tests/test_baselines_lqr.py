"""The sampled half-car model and the discrete LQR: against scipy, quadrature, the env and the continuous design."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.signal

import halfcar_env as hc
from baselines.discrete import register_road, sample_plant
from baselines.lqr import LQRWeights, _cost, _outputs, _plant, design_dlqr, design_lqr

H = 0.01  # [s] the env's default control interval


def _sampled(design=hc.DEFAULT_DESIGN, weights=LQRWeights(), h=H):
    A, B, G = _plant(np.asarray(design), hc.VehicleParams(), 0.0)
    C, D = _outputs(A, hc.VehicleParams(), False)
    qy, r = _cost(weights, False)
    return A, B, G, C, D, qy, r, sample_plant(A, B, G, C, D, qy, r, h)


def test_sampled_plant_matches_scipy_zoh() -> None:
    """Force held (ZOH): Phi, Gamma as scipy's cont2discrete; a constant road enters as a held input too."""
    A, B, G, *_, sp = _sampled()
    Bz = G[:, [0, 2]]  # road heights only: with the road constant its velocity is 0
    Phi, Gam, *_ = scipy.signal.cont2discrete((A, np.hstack([B, Bz]), np.eye(10), np.zeros((10, 4))), H, "zoh")
    np.testing.assert_allclose(sp.Phi, Phi, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(sp.Gamma, Gam[:, :2], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(sp.E0 + sp.E1, Gam[:, 2:], rtol=1e-9, atol=1e-12)


def _exact_path(A, B, G, x0, u, r0, r1, h, n=2001):
    """x(t) on a fine grid for a held force and a linear road, by the matrix exponential of [x, 1, t]."""
    t = np.linspace(0.0, h, n)
    slope = (r1 - r0) / h
    w = lambda tt: np.array([r0[0] + slope[0] * tt, slope[0], r0[1] + slope[1] * tt, slope[1]])  # noqa: E731
    # dx/dt = A x + (B u + G w(0)) + G dw/dt t: augment with [1, t]
    n_x = A.shape[0]
    F = np.zeros((n_x + 2, n_x + 2))
    F[:n_x, :n_x] = A
    F[:n_x, n_x] = B @ u + G @ w(0.0)
    F[:n_x, n_x + 1] = G @ (w(1.0) - w(0.0))
    F[n_x + 1, n_x] = 1.0
    step = scipy.linalg.expm(F * (t[1] - t[0]))
    z = np.concatenate([x0, [1.0, 0.0]])
    xs = np.empty((n, n_x))
    for i in range(n):
        xs[i] = z[:n_x]
        z = step @ z
    return t, xs, np.array([w(tt) for tt in t])


def test_sampled_step_and_cost_match_the_exact_path() -> None:
    """Eq. (D1) is the exact end point and eq. (D2) the exact integral of the cost along the path."""
    A, B, G, C, D, qy, r, sp = _sampled()
    rng = np.random.default_rng(0)
    x0 = rng.normal(0.0, [0.01] * 5 + [0.1] * 5)
    u, r0, r1 = rng.normal(0.0, 500.0, 2), rng.normal(0.0, 0.01, 2), rng.normal(0.0, 0.01, 2)
    t, xs, ws = _exact_path(A, B, G, x0, u, r0, r1, H)
    np.testing.assert_allclose(sp.Phi @ x0 + sp.Gamma @ u + sp.E0 @ r0 + sp.E1 @ r1, xs[-1], rtol=1e-9, atol=1e-12)
    y = xs @ C.T + ws @ D.T
    cost = np.trapezoid(np.sum(qy * y * y, axis=1) + r * u @ u, t)
    v = np.concatenate([x0, u, r0, r1])
    assert v @ sp.W @ v == pytest.approx(cost, rel=1e-5)


def test_sampled_model_predicts_the_env() -> None:
    """One step of the sampled model from the env's own state, force and road matches the env's next state."""
    import gymnasium as gym

    env = gym.make("HalfCarRoad-v0", observation="full_state", speed=20.0)
    road = hc.Road.sine(0.01, 8.0, 60.0)  # 2.5 Hz at 20 m/s: smooth within one 10 ms interval
    obs, info = env.reset(seed=0, options={"road": road})
    sp = _sampled()[-1]
    errors, states = [], []
    for k in range(150):
        # a smooth force (3 Hz): a force jump at every step would measure Newmark's
        # trapezoidal treatment of the jump, not the model
        a = np.array([0.4 * np.sin(0.19 * k), 0.3 * np.cos(0.19 * k)], dtype=np.float32)
        x0, r0 = np.asarray(info["state"], dtype=np.float64), obs[[10, 12]].astype(np.float64)
        obs, _, term, trunc, info = env.step(a)
        u = np.asarray(info["actuator_force"], dtype=np.float64)
        pred = sp.Phi @ x0 + sp.Gamma @ u + sp.E0 @ r0 + sp.E1 @ obs[[10, 12]].astype(np.float64)
        errors.append(pred - info["state"])
        states.append(info["state"])
        assert not (term or trunc)
    env.close()
    rms = np.sqrt(np.mean(np.square(states), axis=0))
    err = np.sqrt(np.mean(np.square(errors), axis=0))
    # the env integrates eq. (9) by Newmark at 1 ms: one-step errors within 0.5 % of each state's RMS
    assert np.all(err < 5e-3 * rms), err / rms


@pytest.mark.parametrize("preview", [None, 0.0, 6.0])
@pytest.mark.parametrize("speed", [10.0, 30.0])
def test_dlqr_riccati_and_stability(preview: float | None, speed: float) -> None:
    """P solves scipy's DARE with the cross term, K is its gain, and the loop is stable."""
    w = LQRWeights(force=0.03, force_rate=1.0)
    g = design_dlqr(hc.DEFAULT_DESIGN, speed=speed, weights=w, preview=preview)
    s = g.system
    P = scipy.linalg.solve_discrete_are(s.A, s.B, s.Q, s.R, s=s.N)
    np.testing.assert_allclose(g.P, P, rtol=1e-6, atol=1e-9 * np.abs(P).max())
    K = np.linalg.solve(s.R + s.B.T @ P @ s.B, s.B.T @ P @ s.A + s.N.T)
    np.testing.assert_allclose(g.K, K, rtol=1e-5, atol=1e-8 * np.abs(K).max())
    assert np.abs(g.closed_loop_eigenvalues()).max() < 1.0


def test_dlqr_tends_to_the_continuous_design() -> None:
    """Without a rate penalty and at a short hold (0.5 ms) the dLQR law is the continuous LQR law."""
    gc = design_lqr(hc.DEFAULT_DESIGN)
    gd = design_dlqr(hc.DEFAULT_DESIGN, control_dt=0.0005)
    n = 10
    np.testing.assert_allclose(gd.K[:, n:n + 2], np.eye(2), atol=1e-6)  # u_prev cancels: u = -K_x x - K_r r
    rel = np.linalg.norm(gd.K[:, :n] - gc.K) / np.linalg.norm(gc.K)
    assert rel < 0.03
    np.testing.assert_allclose(gd.K[:, n + 2:], gc.K_road, rtol=0.05, atol=0.03 * np.abs(gc.K_road).max())


def test_register_road_shifts_the_profile() -> None:
    """S moves the grid one control step ahead; H reads the front height and interpolates the rear's."""
    v, wb = 17.0, hc.VehicleParams().wheelbase
    road = register_road(alpha=1.0, h=H, speed=v, wheelbase=wb, preview=2.0)
    z = lambda x: 0.01 * x + 0.002 * x**2  # noqa: E731
    x_k = 5.0
    rho = z(x_k + road.offsets)
    np.testing.assert_allclose((road.S @ rho)[:-1], z(x_k + v * H + road.offsets)[:-1], rtol=1e-12)
    assert road.S[-1, -1] == pytest.approx(np.exp(-H))  # beyond the horizon: the ISO 8608 prediction
    front, rear = road.H @ rho
    assert front == pytest.approx(z(x_k))
    lin = lambda x: 0.3 * x  # noqa: E731 - linear: interpolation is exact
    assert (road.H @ lin(x_k + road.offsets))[1] == pytest.approx(lin(x_k - wb))
    assert road.offsets.min() <= -wb and road.offsets.max() == pytest.approx(2.0, abs=v * H)
