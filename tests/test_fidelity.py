"""Fidelity beyond the paper (issue 14): the spectral quadrature, the run-in, the Lyapunov oracle.

Three independent references of the same expected RMS: the time domain (Newmark on a
synthesised road), the spectral integral and the Lyapunov equation for waviness 2.
"""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env import lyapunov as ly
from halfcar_env.road.eq3 import eq3_direct, synthesise_segment
from halfcar_env.road.iso8608 import N0
from halfcar_env.road.lead_in import RUN_IN_RANGE, lead_in, sample_with_run_in

P = hc.VehicleParams()
LO, HI = hc.DESIGN_LOWER, hc.DESIGN_UPPER


def box_designs(n_random: int, seed: int = 0) -> np.ndarray:
    """The 64 corners, the centre, random designs and random designs with every damper at its minimum."""
    rng = np.random.default_rng(seed)
    corners = np.array(list(itertools.product(*zip(LO, HI))))
    face = LO + rng.random((n_random, 6)) * (HI - LO)
    face[:, [1, 3, 5]] = LO[[1, 3, 5]]
    return np.vstack([corners, 0.5 * (LO + HI), LO + rng.random((n_random, 6)) * (HI - LO), face])


def lightly_damped(n: int, seed: int = 7) -> np.ndarray:
    X = LO + np.random.default_rng(seed).random((n, 6)) * (HI - LO)
    X[:, [1, 3, 5]] = LO[[1, 3, 5]]
    return X


# ----------------------------------------------------------------- quadrature


@pytest.mark.parametrize("speed", [5.0, 12.0, 24.4, 40.0])
def test_default_quadrature_is_within_1e_4_over_the_box(speed: float) -> None:
    X = box_designs(40)
    ref = hc.spectral_objectives(X, "C", speed, panels=400, order=8)  # converged to ~1e-13 (issue 14)
    err = np.abs(hc.spectral_objectives(X, "C", speed) / ref - 1.0).max(axis=0)
    assert (err < 1.5e-4).all(), err  # measured <= 8.5e-5 (README "Accuracy"); the issue asks <= 1e-3
    old = np.abs(hc.spectral_objectives(X, "C", speed, panels=48, order=6) / ref - 1.0).max()
    assert old > 3e-3  # the old uniform default: what the resonance grid fixes


def test_default_quadrature_scales_with_the_class_and_is_shared_by_every_design() -> None:
    X = box_designs(4)
    a, d = hc.spectral_objectives(X, "A", 30.0), hc.spectral_objectives(X, "D", 30.0)
    np.testing.assert_allclose(d / a, 8.0, rtol=1e-12)  # RMS ~ sqrt(G_d(n0)): 64x the PSD
    # one grid for the whole box: a design's result does not depend on its batch
    np.testing.assert_array_equal(hc.spectral_objectives(X[:1], "C", 30.0), hc.spectral_objectives(X, "C", 30.0)[:1])


def test_uniform_grid_is_kept_bit_for_bit() -> None:
    X = np.array([hc.DEFAULT_DESIGN, hc.PAPER_DESIGNS["A"], hc.PAPER_DESIGNS["D"]])
    old = [[1.0670853399402438, 0.006047203419382912, 0.005213680074026614],
           [0.8232838238019485, 0.004443019673474753, 0.004222226411702074],
           [0.9715128408765363, 0.006855805636007528, 0.0038194888213951917]]  # fmt: skip  # HEAD before issue 14
    np.testing.assert_allclose(hc.spectral_objectives(X, "C", 24.4, panels=48, order=6), old, rtol=1e-13)
    np.testing.assert_array_equal(hc.spectral_objectives(X, "C", 24.4, panels=48),
                                  hc.spectral_objectives(X, "C", 24.4, panels=48, order=6))  # fmt: skip


def test_designs_outside_the_box_widen_it() -> None:
    x = HI * 3.0
    got = hc.spectral_objectives(x, "C", 20.0, check_bounds=False)
    ref = hc.spectral_objectives(x, "C", 20.0, check_bounds=False, panels=400, order=8)
    np.testing.assert_allclose(got, ref, rtol=2e-4)


# --------------------------------------------------------------------- run-in


@pytest.fixture(scope="module")
def paper_road() -> hc.Road:
    return hc.Road.iso8608("ABC", segment_length=100.0, seed=0)


def test_run_in_zero_is_the_paper_start_bit_for_bit(paper_road: hc.Road) -> None:
    X = np.array([hc.DEFAULT_DESIGN, hc.PAPER_DESIGNS["A"], hc.PAPER_DESIGNS["D"]])
    old = [[0.6928969508746399, 0.003967783006124178, 0.0033048238469371677],
           [0.5138177190127868, 0.0029203220429508967, 0.0027151687197669253],
           [0.5567823226806176, 0.00388887558096075, 0.00248898940530967]]  # fmt: skip  # HEAD before issue 14
    F = hc.evaluate_designs(X, paper_road)
    # 1e-13 on the CPU the values were recorded on (a Xeon, AVX2); on AVX-512 NumPy's SIMD
    # sin/cos/exp in the road synthesis differ in the last bits: 9e-13 measured
    np.testing.assert_allclose(F, old, rtol=5e-12)
    np.testing.assert_array_equal(hc.evaluate_designs(X, paper_road, run_in=0.0), F)
    a, b = hc.simulate(X[0], paper_road), hc.simulate(X[0], paper_road, run_in=0)
    np.testing.assert_array_equal(a.z, b.z)
    np.testing.assert_array_equal(a.zdd, b.zdd)


def test_run_in_removes_the_start_up_bias() -> None:
    """32 lightly damped designs at 40 m/s on 5 km of class A: from rest the RMS is biased."""
    X = lightly_damped(32)
    S = hc.spectral_objectives(X, "A", 40.0)
    road = hc.Road.iso8608("A", 5000.0, seed=0)
    F0 = hc.evaluate_designs(X, road, 40.0)
    F1 = hc.evaluate_designs(X, road, 40.0, run_in=2000.0)
    assert np.abs(F0 / S - 1.0).max() > 0.05  # measured 10.6 % (f1), 13.6 % (f2)
    assert np.abs(F1 / S - 1.0).max() < 2e-4  # measured <= 4.9e-5 (random phases, exact amplitudes)
    # the transient is gone: a longer run-in changes nothing that matters
    F2 = hc.evaluate_designs(X, road, 40.0, run_in=4000.0)
    assert np.abs(F2 / F1 - 1.0).max() < 1e-4  # measured 1.6e-5


def test_run_in_keeps_the_samples_and_continues_the_state(paper_road: hc.Road) -> None:
    x = hc.DEFAULT_DESIGN
    sim = hc.simulate(x, paper_road, run_in=120.0)
    base = hc.simulate(x, paper_road)
    np.testing.assert_array_equal(sim.t, base.t)
    np.testing.assert_array_equal(sim.road_inputs.z_front, base.road_inputs.z_front)
    assert np.abs(sim.zd[:, 0]).max() > 0.0  # no longer at rest at t = 0
    # the two drivers agree with a run-in too
    np.testing.assert_allclose(hc.evaluate_designs(x, paper_road, run_in=120.0)[0], sim.objectives, rtol=1e-10)
    # the rear wheel is on the lead-in (not the flat start) until it reaches x = 0
    tau_steps = int(P.wheelbase / 24.4 / 1e-3)
    assert np.ptp(sim.road_inputs.z_rear[:tau_steps]) > 0.0 and np.ptp(base.road_inputs.z_rear[:tau_steps]) == 0.0
    # distance rounded up to whole steps, speed profiles drive it at their initial speed
    lead = sample_with_run_in(paper_road, 24.4, 1e-3, P.wheelbase, 100.0)
    assert lead.steps == math.ceil(100.0 / (24.4e-3) - 1e-9) and lead.distance >= 100.0 and lead.spectral
    prof = hc.evaluate_designs(x, paper_road, [(0.0, 15.0), (10.0, 25.0)], run_in=50.0)
    assert np.isfinite(prof).all()


def test_iso_lead_in_is_eq_3_continued_and_continuous_at_x0() -> None:
    road = hc.Road.iso8608("BC", segment_length=150.0, seed=5)
    lead, spectral = lead_in(road, 80.0)
    assert spectral and lead.length >= 80.0
    y0, s0 = road.evaluate(np.array([0.0]))
    yl, sl = lead.evaluate(np.array([lead.length]))
    assert yl[0] == y0[0] and sl[0] == s0[0]  # the same node: height and slope continuous
    eps = 1e-4
    y_left = lead.evaluate(np.array([lead.length - eps]))[0][0]
    y_right = road.evaluate(np.array([eps]))[0][0]
    assert abs((y_right - y_left) / (2 * eps) - s0[0]) < 1e-3 * max(abs(s0[0]), 1e-3)
    # the nodes are eq. (3) of the first segment, evaluated at x < 0
    seg, phases = synthesise_segment(hc.ROAD_CLASSES["B"], 150.0, road.band, 2.0, np.random.default_rng(5))
    for k in (1, 17, 200):
        x = lead.x_nodes[-1 - k] - lead.length
        y, s = eq3_direct(x, seg.centres, seg.amps, phases)
        np.testing.assert_allclose([lead.y_nodes[-1 - k], lead.dydx_nodes[-1 - k]], [y, s], rtol=1e-9, atol=1e-12)


def test_other_roads_are_mirrored_before_x0() -> None:
    road = hc.Road.bump(height=0.05, length=2.0, position=10.0, road_length=40.0)
    lead, spectral = lead_in(road, 30.0)
    assert not spectral
    s = np.array([0.5, 9.0, 11.0, 25.0])
    y_lead = lead.evaluate(lead.length - s)[0]
    y_road = road.evaluate(s)[0]
    np.testing.assert_allclose(y_lead, 2.0 * road.evaluate(np.array([0.0]))[0][0] - y_road, atol=1e-15)
    # a generator-drawn ISO road has no seed to continue: mirrored, documented
    assert not lead_in(hc.Road.iso8608("C", 100.0, seed=np.random.default_rng(1)), 10.0)[1]


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf"), 1e9, True, "5"])
def test_bad_run_in_names_the_range(bad: object, paper_road: hc.Road) -> None:
    with pytest.raises(ValueError, match=r"run_in must be a finite number in \[0, 100000\] m"):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, paper_road, run_in=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="run_in"):
        hc.simulate(hc.DEFAULT_DESIGN, paper_road, run_in=bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="run_in"):
        gym.make("HalfCarRoad-v0", mode="design", run_in=bad)
    assert RUN_IN_RANGE.describe() == "in [0, 100000] m"


def test_run_in_too_many_steps_is_a_value_error(paper_road: hc.Road) -> None:
    with pytest.raises(ValueError, match="run-in of 100000 m"):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, paper_road, 0.1, 1e-4, run_in=1e5)


def test_env_design_mode_run_in() -> None:
    env = gym.make("HalfCarRoad-v0", mode="design", run_in=150.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(6, dtype=np.float32))
    u = env.unwrapped
    expected = hc.evaluate_designs(info["design"], u.road, u.speed, u.config.dt, run_in=150.0)[0]
    np.testing.assert_array_equal(info["objectives"], expected)
    assert not np.array_equal(expected, hc.evaluate_designs(info["design"], u.road, u.speed, u.config.dt)[0])
    venv = gym.make_vec("HalfCarRoad-v0", num_envs=2, vectorization_mode="vector_entry_point", mode="design",
                        run_in=150.0)  # fmt: skip
    venv.reset(seed=0)
    _, _, _, _, vinfo = venv.step(np.zeros((2, 6), dtype=np.float32))
    np.testing.assert_array_equal(vinfo["final_info"]["objectives"][0], expected)
    with pytest.raises(ValueError, match="run_in = 10 m applies to mode='design'"):
        gym.make("HalfCarRoad-v0", run_in=10.0)


def test_study_cli_run_in_reaches_the_settings() -> None:
    from nsga2_study.problem import StudySettings
    from nsga2_study.run import build_parser

    args = build_parser().parse_args(["run", "--out", "x", "--run-in", "250"])
    assert args.run_in == 250.0
    s = StudySettings(run_in=250.0)
    assert s.env.run_in == 250.0 and s.differences(StudySettings()) == [("run_in", 250.0, 0.0)]
    old = {k: v for k, v in StudySettings().to_dict().items() if k != "run_in"}  # a study saved before issue 14
    assert StudySettings.from_dict(old, complete=True).run_in == 0.0
    with pytest.raises(ValueError, match="run_in"):
        StudySettings(run_in=-5.0)
    with pytest.raises(SystemExit):
        build_parser().parse_args(["run", "--out", "x", "--run-in", "nan"])


# ------------------------------------------------------------------ Lyapunov


def spectral_tail(gd: float) -> np.ndarray:
    """Mean square beyond n_hi of a wide band, to first order in 1 / n_hi: the wheels stand still there."""
    return np.array([0.0, 1.0, 1.0]) * gd * N0**2


@pytest.mark.parametrize("speed", [5.0, 24.4, 40.0])
def test_lyapunov_equals_the_unbounded_spectral_integral(speed: float) -> None:
    X = np.vstack([hc.DEFAULT_DESIGN, LO, HI, lightly_damped(2)])
    L = ly.lyapunov_objectives(X, "C", speed)
    n_hi = 1e4
    S = hc.spectral_objectives(X, "C", speed, band=(1e-7, n_hi), panels=3000, order=8)
    S = np.sqrt(S**2 + spectral_tail(hc.ROAD_CLASSES["C"]) / n_hi)
    np.testing.assert_allclose(L, S, rtol=1e-6)  # measured ~1e-9 in f1
    np.testing.assert_allclose(ly.lyapunov_objectives(X, "C", speed, delay="pade"), L, rtol=1e-7)


def test_quarter_car_closed_form() -> None:
    """I_s = m_s a b splits the body into point masses over the axles; a light seat above the front axle."""
    p = P.with_changes(I_s=P.m_s * P.a * P.b, m_c=0.01, c_tf=1e-6, c_tr=1e-6, r=P.a)
    x = hc.DEFAULT_DESIGN
    speed, gd = 20.0, hc.ROAD_CLASSES["C"]
    q = ly.road_velocity_intensity(gd, speed)
    assert q == pytest.approx(2 * math.pi**2 * gd * N0**2 * speed, rel=1e-15)
    R = ly.stationary_rms(x, "C", speed, p)[0]
    M, m, k, c, kt = P.m_s * P.b / P.wheelbase, P.m_tf, x[2], x[3], P.k_tf
    acc = math.sqrt(q * (kt * c**2 + k**2 * (M + m)) / (2 * M**2 * c))
    travel = math.sqrt(q * (M + m) / (2 * c))
    assert R[0] == pytest.approx(acc, rel=1e-4)  # measured 8e-6 (the 10 g seat, the 1e-6 N s/m tires)
    assert R[3] == pytest.approx(travel, rel=1e-4)
    M_r = P.m_s * P.a / P.wheelbase
    assert R[4] == pytest.approx(math.sqrt(q * (M_r + P.m_tr) / (2 * x[5])), rel=1e-6)
    # decoupled axles: the wheelbase correlation does not matter
    np.testing.assert_allclose(ly.stationary_rms(x, "C", speed, p, delay="independent")[0], R, rtol=1e-9)


def test_three_references_agree_in_the_time_domain() -> None:
    """Newmark on a wide-band class-C road vs Lyapunov (white) vs spectral on the same band."""
    X = np.array([hc.DEFAULT_DESIGN, hc.PAPER_DESIGNS["B"]])
    speed, band = 10.0, (0.011, 20.0)
    road = hc.Road.iso8608("C", 3000.0, seed=2, band=band)
    F = hc.evaluate_designs(X, road, speed, 1e-3, run_in=300.0)
    S = hc.spectral_objectives(X, "C", speed, band=band)
    L = ly.lyapunov_objectives(X, "C", speed)
    tail = spectral_tail(hc.ROAD_CLASSES["C"]) / band[1]
    np.testing.assert_allclose(np.sqrt(S**2 + tail), L, rtol=3e-4)  # measured 5.5e-5: the band's lower edge
    np.testing.assert_allclose(F, S, rtol=5e-4)  # measured 8.4e-5: random phases, exact amplitudes
    np.testing.assert_allclose(np.sqrt(F**2 + tail), L, rtol=5e-4)  # measured 1.1e-4


def _lqr_expected(speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    from baselines.lqr import design_lqr

    g = design_lqr(hc.DEFAULT_DESIGN, P, speed)
    expected = ly.stationary_rms(hc.DEFAULT_DESIGN, "C", speed, gain=g.K, road_gain=g.K_road, road="ou")[0]
    passive = ly.stationary_rms(hc.DEFAULT_DESIGN, "C", speed, road="ou")[0]
    assert expected[0] < 0.9 * passive[0]  # the controller does something
    return np.array(g.K), np.array(g.K_road), expected, passive


@pytest.mark.slow
def test_closed_loop_lqr_matches_a_short_simulation() -> None:
    """The continuous LQR of baselines/lqr.py (u = -K x - K_road z_R) in the env's closed loop at dt = 1 ms."""
    from baselines.oracle import simulated_rms

    K, K_road, expected, passive = _lqr_expected(10.0)
    sim, sim_passive = simulated_rms(K, K_road, speed=10.0, length=300.0, seed=3, settle=5.0)
    # the same road for both: the ratio controlled / passive cancels most of the road's scatter
    np.testing.assert_allclose(sim[:5] / sim_passive[:5], expected[:5] / passive[:5], rtol=0.04)


@pytest.mark.slow
def test_closed_loop_lqr_matches_simulation() -> None:
    from baselines.oracle import simulated_rms

    K, K_road, expected, passive = _lqr_expected(10.0)
    sim, sim_passive = simulated_rms(K, K_road, speed=10.0, length=1500.0, seed=3)
    np.testing.assert_allclose(sim[:5] / sim_passive[:5], expected[:5] / passive[:5], rtol=0.015)  # measured < 1 %
    np.testing.assert_allclose(sim[:7], expected[:7], rtol=0.02)  # measured < 0.7 %


def test_lyapunov_feedback_of_the_deflection_rate_is_a_damper() -> None:
    """u = -c d(travel)/dt at each axle is the passive car with c more damping (sign and path of the feedback)."""
    c = 1500.0
    K = np.zeros((2, 10))
    K[0, [6, 7, 8]] = c * np.array([1.0, -P.a, -1.0])
    K[1, [6, 7, 9]] = c * np.array([1.0, P.b, -1.0])
    x = hc.DEFAULT_DESIGN
    stiffer = x + np.array([0.0, 0.0, 0.0, c, 0.0, c])
    for road in ("white", "ou"):
        got = ly.stationary_rms(x, "C", 24.4, gain=K, road=road)[0]
        np.testing.assert_allclose(got[:5], ly.stationary_rms(stiffer, "C", 24.4, road=road)[0][:5], rtol=1e-9)
    # a first-order actuator lag -> 0 is the instantaneous force
    lagged = ly.stationary_rms(x, "C", 24.4, gain=K, actuator_lag=1e-6)[0]
    np.testing.assert_allclose(lagged, ly.stationary_rms(x, "C", 24.4, gain=K)[0], rtol=1e-4)


def test_lyapunov_bad_input() -> None:
    x = hc.DEFAULT_DESIGN
    with pytest.raises(ValueError, match="waviness"):
        ly.stationary_rms(x, waviness=2.5)
    with pytest.raises(ValueError, match="nonlinear"):
        ly.stationary_rms(x, params=P.with_changes(tire_liftoff=True))
    with pytest.raises(ValueError, match="not asymptotically stable"):
        ly.stationary_rms(x, road="ou", gain=np.hstack([np.zeros((2, 5)), -1e5 * np.eye(2, 5, 1)]))
    with pytest.raises(ValueError, match="translation-invariant"):
        ly.stationary_rms(x, road_gain=np.eye(2) * 1e4)
    with pytest.raises(ValueError, match="delay"):
        ly.stationary_rms(x, delay="none")
    with pytest.raises(ValueError, match="gain must have shape"):
        ly.stationary_rms(x, gain=np.zeros((2, 12)))
    with pytest.raises(ValueError, match="speed"):
        ly.stationary_rms(x, speed=[(0.0, 10.0), (5.0, 20.0)])  # type: ignore[arg-type]
