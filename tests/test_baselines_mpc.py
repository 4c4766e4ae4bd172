"""Preview MPC: the unconstrained QP is the dLQR-preview law, constraints hold, solve times are reported."""

from __future__ import annotations

import numpy as np
import pytest

import halfcar_env as hc
from baselines.controllers import ControlContext
from baselines.evaluate import run_episode
from baselines.lqr import PREVIEW, LQRWeights, PreviewLQR, design_dlqr
from baselines.mpc import MPC, MPCSettings, qp_matrices
from baselines.suites import Episode, Scenario

WEIGHTS = LQRWeights(force=0.03, force_rate=1.0, suspension_travel=0.3)


def _episode(road_classes: str, speed: float, length: float, actuator: str = "active", seed: int = 0) -> Episode:
    kw = {"mode": "control", "road_classes": road_classes, "speed": speed, "segment_length": length,
          "actuator": actuator, "observation": "sensors"}  # fmt: skip
    return Episode(Scenario(f"{road_classes}-{speed:g}", road_classes, speed, length, actuator, "sensors",
                            tuple(sorted(kw.items()))), seed, "public")  # fmt: skip


def test_unconstrained_qp_first_move_is_the_dlqr_law() -> None:
    """With the Riccati P as terminal cost, the condensed QP's minimiser starts with -K xi (Bellman)."""
    g = design_dlqr(hc.DEFAULT_DESIGN, speed=20.0, weights=WEIGHTS, preview=PREVIEW.distance)
    s = MPCSettings(horizon=12)
    qp = qp_matrices(g, hc.VehicleParams(), s)
    xi = np.random.default_rng(0).normal(0.0, 0.01, g.system.A.shape[0])
    du = -np.linalg.solve(qp.H, qp.F @ xi) * s.force_unit
    np.testing.assert_allclose(du[:2], -g.K @ xi, rtol=1e-6, atol=1e-9 * np.abs(g.K @ xi).max())


def test_mpc_drives_like_lqr_preview_when_no_constraint_binds() -> None:
    """On a smooth class-A road neither limit is reached: the OSQP solutions give lqr-preview's forces."""
    ep = _episode("A", 25.0, 30.0)
    a = run_episode(PreviewLQR(WEIGHTS), ep, record=True)
    b = run_episode(MPC(weights=WEIGHTS), ep, record=True)
    fa, fb = np.asarray(a.trace["force_front"]), np.asarray(b.trace["force_front"])
    assert np.abs(fa).max() < 0.5 * 3000.0  # really unconstrained
    np.testing.assert_allclose(fb, fa, atol=2e-3 * np.abs(fa).max())
    assert b.timing is not None and b.timing["fallbacks"] == 0 and b.timing["steps"] == b.n_steps
    assert 0.0 < b.timing["solve_ms_mean"] < 50.0


def test_mpc_keeps_the_travel_limit_where_lqr_preview_hits_it() -> None:
    """A semi-active car on a class-E road at 10 m/s: lqr-preview hits the stops, the MPC does not."""
    ep = _episode("E", 10.0, 30.0, "semi_active", seed=1)
    hits = {c.name: run_episode(c, ep).metrics["travel_limit_hits"] for c in (PreviewLQR(WEIGHTS), MPC(weights=WEIGHTS))}
    assert hits["lqr-preview"] > 0
    assert hits["mpc"] < 0.2 * hits["lqr-preview"]


def test_mpc_force_bounds() -> None:
    """Active: |u| <= max_force over the horizon; semi-active: the first step is what the damper can do."""
    ctx = ControlContext.from_options(actuator="semi_active", observation="full_state", **PREVIEW.env_kwargs())
    m = MPC(weights=WEIGHTS)
    m.reset(ctx)
    obs = np.zeros(14 + PREVIEW.points)
    obs[5 + 1], obs[5 + 3] = 0.2, -0.1  # body up, wheel down: the front suspension extends at 0.3 m/s
    lo, hi = m._force_bounds(obs, {})
    d = ctx.config.passive_design
    rate = 0.3 - hc.VehicleParams().a * 0.0
    assert lo[0] == pytest.approx((d[3] - ctx.config.c_max) * rate) and hi[0] == pytest.approx((d[3] - ctx.config.c_min) * rate)
    assert np.isinf(lo[2:]).all() and np.isinf(hi[2:]).all()
    with pytest.raises(ValueError, match="horizon"):
        MPCSettings(horizon=0)
