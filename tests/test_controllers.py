"""Controllers: LQR gains, tuned gains, semi-active realisation, and closed-loop performance on the quick suite."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

import halfcar_env as hc
from baselines.controllers import (
    ControlContext,
    Groundhook,
    Hybrid,
    Measured,
    Passive,
    Skyhook,
    measure,
    semi_active_action,
    tuned_gains,
)
from baselines.lqr import LQR, LQRWeights, PreviewLQR, design_lqr
from baselines.policies import PolicyError, load_study_design, make_policy

DESIGNS = [hc.DEFAULT_DESIGN, *[np.array(d) for d in hc.PAPER_DESIGNS.values()]]


# ---------------------------------------------------------------- LQR gains


@pytest.mark.parametrize("design", DESIGNS, ids=["default", "A", "B", "C", "D"])
@pytest.mark.parametrize("speed", [10.0, 24.4, 30.0])
def test_lqr_gains_stabilise_closed_loop(design: np.ndarray, speed: float) -> None:
    g = design_lqr(design, speed=speed)
    A, B, _ = hc.state_space(design)
    eig = np.linalg.eigvals(A - B @ g.K)
    assert eig.real.max() < -0.5, eig  # every mode of A - B K in the open left half plane
    # held for one 10 ms control interval (ZOH) the loop stays stable too
    assert np.abs(g.sampled_closed_loop_eigenvalues(0.01)).max() < 1.0


@pytest.mark.parametrize("lag", [0.005, 0.02])
def test_lqr_with_actuator_lag_is_stable(lag: float) -> None:
    g = design_lqr(hc.DEFAULT_DESIGN, actuator_lag=lag)
    assert g.K.shape == (2, 12)
    assert g.closed_loop_eigenvalues().real.max() < 0.0
    assert np.abs(g.sampled_closed_loop_eigenvalues(0.01)).max() < 1.0


def test_lqr_riccati_solution_matches_scipy() -> None:
    """python-control's P solves the same CARE as scipy's solver, and K = R^-1 B' P."""
    g = design_lqr(hc.DEFAULT_DESIGN)
    w = LQRWeights()
    A, B, _ = hc.state_space(hc.DEFAULT_DESIGN)
    R = np.eye(2) * w.force / w.force_scale**2
    # rebuild Q from the P the design returned: the CARE residual must vanish
    Q = -(A.T @ g.P + g.P @ A - g.P @ B @ np.linalg.solve(R, B.T) @ g.P)
    P2 = scipy.linalg.solve_continuous_are(A, B, (Q + Q.T) / 2, R)
    np.testing.assert_allclose(P2, g.P, rtol=1e-6, atol=1e-9 * np.abs(g.P).max())
    np.testing.assert_allclose(g.K, np.linalg.solve(R, B.T @ g.P), rtol=1e-8)
    # the seat-acceleration weight is really in Q: zero weight changes the gains
    g0 = design_lqr(hc.DEFAULT_DESIGN, weights=LQRWeights(seat_acc=0.0))
    assert not np.allclose(g0.K, g.K)


def test_lqr_weights_reject_bad_values() -> None:
    with pytest.raises(ValueError, match="force"):
        LQRWeights(force=0.0)
    with pytest.raises(ValueError, match="seat_acc"):
        LQRWeights(seat_acc=-1.0)


# ---------------------------------------------------------------- laws


def test_semi_active_realises_feasible_forces_only() -> None:
    ctx = ControlContext.from_options(actuator="semi_active", c_min=500.0, c_max=8000.0)
    rate = np.array([0.1, 0.1])
    # desired -300 N on an extending damper: c = 3000 (feasible); +300 N: infeasible -> c_min
    a = semi_active_action(np.array([-300.0, 300.0]), rate, ctx)
    c = ctx.config.c_min + (a.astype(np.float64) + 1.0) / 2.0 * (ctx.config.c_max - ctx.config.c_min)
    np.testing.assert_allclose(c, [3000.0, 500.0], rtol=1e-5)
    # on-off: c_max when feasible; clipped continuous never exceeds c_max
    np.testing.assert_allclose(semi_active_action(np.array([-1.0, 1.0]), rate, ctx, "onoff"), [1.0, -1.0])
    np.testing.assert_allclose(semi_active_action(np.array([-1e6, -1e6]), rate, ctx), [1.0, 1.0])
    with pytest.raises(ValueError, match="law"):
        semi_active_action(rate, rate, ctx, "bang")


def test_skyhook_and_groundhook_signs() -> None:
    m = Measured(body_velocity=np.array([0.1, -0.1]), wheel_velocity=np.array([1.0, -1.0]),
                 deflection_rate=np.array([-0.9, 0.9]))  # fmt: skip
    # body moving up -> push it down (negative extension force); wheel up -> push wheel down
    assert np.all(np.sign(Skyhook(c_sky=20_000.0).desired_force(m)) == [-1, 1])
    assert np.all(np.sign(Groundhook(c_gnd=1_000.0).desired_force(m)) == [1, -1])


def _damping(a: np.ndarray, ctx: ControlContext) -> np.ndarray:
    return ctx.config.c_min + (a.astype(np.float64) + 1.0) / 2.0 * (ctx.config.c_max - ctx.config.c_min)


def test_controllers_read_the_tuned_gains_of_the_mode() -> None:
    """The spec ``skyhook`` means the tuned gains of the scenario's actuator mode (and law)."""
    sky = Skyhook()
    assert sky.gains == tuned_gains("skyhook", "active")
    sky.reset(ControlContext.from_options(actuator="semi_active"))
    assert sky.gains == tuned_gains("skyhook", "semi_active")
    onoff = Hybrid(law="onoff")
    onoff.reset(ControlContext.from_options(actuator="semi_active"))
    assert onoff.gains == tuned_gains("hybrid", "semi_active_onoff")
    assert Skyhook(c_sky=123.0).gains["c_sky"] == 123.0  # explicit gains win


@pytest.mark.parametrize("law", ["continuous", "onoff"])
def test_law_switched_off_is_the_passive_damper(law: str) -> None:
    """All gains 0 and base_damping 1: the semi-active damper holds the passive design's c_f, c_r."""
    ctx = ControlContext.from_options(actuator="semi_active")
    h = Hybrid(alpha=0.5, c_sky=0.0, c_gnd=0.0, base_damping=1.0, law=law)
    h.reset(ctx)
    obs = np.random.default_rng(0).normal(size=11).astype(np.float32)
    np.testing.assert_allclose(_damping(h.act(obs, {}), ctx), [hc.DEFAULT_DESIGN[3], hc.DEFAULT_DESIGN[5]], rtol=1e-5)
    # the textbook on-off law (base 0) is c_max while dissipative, else c_min
    sky = Skyhook(c_sky=1e4, base_damping=0.0, law="onoff")
    sky.reset(ctx)
    m = measure(obs, {}, ctx)
    want = np.where(-m.body_velocity * m.deflection_rate < 0, ctx.config.c_max, ctx.config.c_min)
    np.testing.assert_allclose(_damping(sky.act(obs, {}), ctx), want, rtol=1e-5)


def test_passive_semi_active_holds_design_damping() -> None:
    ctx = ControlContext.from_options(actuator="semi_active")
    p = Passive()
    p.reset(ctx)
    a = p.act(np.zeros(11, np.float32), {})
    c = ctx.config.c_min + (a.astype(np.float64) + 1.0) / 2.0 * (ctx.config.c_max - ctx.config.c_min)
    np.testing.assert_allclose(c, [hc.DEFAULT_DESIGN[3], hc.DEFAULT_DESIGN[5]], rtol=1e-5)


def test_study_design_loader(tmp_path) -> None:
    f = tmp_path / "extremes.csv"
    d = hc.PAPER_DESIGNS["B"]
    # the layout nsga2_study.report writes: point, role, x with units, f1-f3
    head = "point,role,k_s [N/m],c_s [N s/m],k_f [N/m],c_f [N s/m],k_r [N/m],c_r [N s/m],f1 [m/s^2],f2 [m],f3 [m]"
    a, c = ",".join(map(str, hc.PAPER_DESIGNS["A"])), ",".join(map(str, hc.PAPER_DESIGNS["D"]))
    f.write_text(f"{head}\nA,min-f1,{a},0.02,0.001,0.001\nC,min-f1 (f1-f3 plane),{c},0.02,0.001,0.001\n"
                 f"K,knee,{','.join(map(str, d))},0.03,0.001,0.001\n")  # fmt: skip
    np.testing.assert_allclose(load_study_design(tmp_path, "knee"), d)
    np.testing.assert_allclose(load_study_design(f, "min-f1"), hc.PAPER_DESIGNS["A"])
    ctrl = make_policy(f"nsga2-knee:{f}")
    np.testing.assert_allclose(ctrl.env_overrides["passive_design"], d)
    with pytest.raises(PolicyError, match="no NSGA-II extremes"):
        load_study_design(tmp_path / "nope")
    f.write_text("design,x1\nknee,1\n")
    with pytest.raises(PolicyError, match="no column"):
        load_study_design(f)


# ---------------------------------------------------------------- in the env


def test_sensor_measurements_match_the_state() -> None:
    """Skyhook reads body velocity and deflection rate from the sensor observation."""
    import gymnasium as gym

    env = gym.make("HalfCarRoad-v0", road_classes="C", segment_length=20.0)
    obs, info = env.reset(seed=3)
    ctx = ControlContext.from_env(env)
    for _ in range(20):
        obs, _, _, _, info = env.step(np.array([0.3, -0.2], np.float32))
    m = measure(obs, info, ctx)
    s = np.asarray(info["state"])
    p = ctx.config.params
    vb = np.array([s[6] - p.a * s[7], s[6] + p.b * s[7]])
    np.testing.assert_allclose(m.body_velocity, vb, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(m.wheel_velocity, s[[8, 9]], rtol=1e-4, atol=1e-5)
    env.close()


def test_context_reads_the_env() -> None:
    import gymnasium as gym

    env = gym.make("HalfCarRoad-v0", actuator="semi_active", observation="full_state", c_max=6000.0,
                   speed=15.0, control_dt=0.005)  # fmt: skip
    env.reset(seed=0)
    ctx = ControlContext.from_env(env)
    assert (ctx.config.actuator, ctx.config.observation, ctx.config.c_max, ctx.speed, ctx.config.control_dt) == (
        "semi_active", "full_state", 6000.0, 15.0, 0.005)
    np.testing.assert_allclose(ctx.config.passive_design, hc.DEFAULT_DESIGN)
    env.close()


@pytest.fixture(scope="module")
def quick_rows() -> dict[str, dict[str, float]]:
    from baselines.leaderboard import run_leaderboard
    from baselines.policies import make_policies
    from baselines.suites import load_suite

    files = run_leaderboard(load_suite("quick"), make_policies("passive,skyhook,lqr,lqr-preview"), plots=False)
    import csv
    import io

    return {r["policy"]: r for r in csv.DictReader(io.StringIO(files["leaderboard.csv"].decode()))}


@pytest.mark.parametrize("policy", ["skyhook", "lqr", "lqr-preview"])
def test_controller_beats_passive_on_seat_acceleration(quick_rows, policy: str) -> None:
    row, ref = quick_rows[policy], quick_rows["passive"]
    assert float(row["seat_acc_rms"]) < 0.9 * float(ref["seat_acc_rms"])
    assert float(row["seat_acc_rms_score_ci_high"]) < 1.0  # the whole CI below passive
    assert float(row["score"]) < 1.0


def test_lqr_beats_skyhook_and_is_labelled_privileged(quick_rows) -> None:
    assert float(quick_rows["lqr"]["score"]) < float(quick_rows["skyhook"]["score"])
    assert quick_rows["lqr"]["privileged"] == "True"
    assert quick_rows["skyhook"]["privileged"] == "False"


def test_preview_improves_on_lqr() -> None:
    """With 5 m of road preview the preview LQR beats plain LQR on the same episodes."""
    from baselines.evaluate import run_episode
    from baselines.suites import Episode, Scenario

    kw = {"mode": "control", "road_classes": "C", "speed": 24.4, "segment_length": 60.0, "actuator": "active",
          "observation": "sensors", "preview_distance": 5.0, "preview_points": 20}  # fmt: skip
    sc = Scenario("C-prev", "C", 24.4, 60.0, "active", "sensors", tuple(sorted(kw.items())))
    ep = Episode(sc, 0, "public")
    lqr = run_episode(LQR(), ep).metrics
    prev = run_episode(PreviewLQR(), ep).metrics
    f = lambda m: m["seat_acc_rms"] + m["tire_defl_front_rms"] / 0.005 + m["tire_defl_rear_rms"] / 0.005  # noqa: E731
    assert f(prev) < 0.9 * f(lqr)
