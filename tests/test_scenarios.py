"""Realistic scenarios (issue 12): road events, nonlinear elements, randomisation, noise, VDV.

Physics against formulas and independent references; the env options against what
they promise (reproducible by seed, lane by lane in the vector env: test_vector_env.py).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from reference import nonlinear_reference
from scipy.optimize import brentq

import halfcar_env as hc
from halfcar_env.envs.episode import RANDOMIZABLE
from halfcar_env.kernels import newmark
from halfcar_env.metrics import rms, wk_frequency_response

DESIGN = np.asarray(hc.DEFAULT_DESIGN)
SHORT = {"road_classes": "AB", "segment_length": 10.0}  # 81 steps
NONLINEAR = hc.VehicleParams(tire_liftoff=True, bump_stop_travel=0.02, bump_stop_stiffness=2e5,
                             damper_rebound_ratio=3.0, spring_progressive=5e7)  # fmt: skip


# ------------------------------------------------------------------ road events


def test_bump_pothole_step_match_their_formulas() -> None:
    x = np.linspace(0.0, 20.0, 20_001)
    h, ell, p = 0.05, 0.5, 7.3
    u = np.clip((x - p) / ell, 0.0, 1.0)
    inside = (x >= p) & (x <= p + ell)
    bump = np.where(inside, 0.5 * h * (1 - np.cos(2 * np.pi * u)), 0.0)
    bump_slope = np.where(inside, 0.5 * h * 2 * np.pi / ell * np.sin(2 * np.pi * u), 0.0)
    road = hc.Road.bump(h, ell, position=p, road_length=20.0)
    y, s = road.evaluate(x)
    np.testing.assert_allclose(y, bump, atol=1e-7 * h)
    np.testing.assert_allclose(s, bump_slope, atol=1e-5 * np.pi * h / ell)  # Hermite slope: O(dx^3)
    np.testing.assert_allclose(hc.Road.pothole(h, ell, position=p, road_length=20.0).height(x), -bump, atol=1e-7 * h)
    # a kerb: a half-cosine ramp of 0.2 m (default) from p, then the full height
    ramp = 0.2
    v = np.clip((x - p) / ramp, 0.0, 1.0)
    kerb = 0.5 * h * (1 - np.cos(np.pi * v))
    y, s = hc.Road.step(h, position=p, road_length=20.0).evaluate(x)
    np.testing.assert_allclose(y, kerb, atol=1e-7 * h)
    assert s.max() == pytest.approx(np.pi * h / (2 * ramp), rel=1e-6)  # the documented peak slope


def test_sine_and_swept_sine_match_their_formulas() -> None:
    L = 30.0
    x = np.linspace(0.0, L, 30_001)
    y, s = hc.Road.sine(0.01, 2.5, L).evaluate(x)
    np.testing.assert_allclose(y, 0.01 * np.sin(2 * np.pi * x / 2.5), atol=1e-9)
    np.testing.assert_allclose(s, 0.01 * 2 * np.pi / 2.5 * np.cos(2 * np.pi * x / 2.5), atol=1e-5 * 0.01 * 2 * np.pi / 2.5)
    n0, n1 = 1 / 5.0, 1 / 0.5
    phi = 2 * np.pi * (n0 * x + (n1 - n0) * x**2 / (2 * L))
    np.testing.assert_allclose(hc.Road.swept_sine(0.01, 5.0, 0.5, L).height(x), 0.01 * np.sin(phi), atol=1e-8)


def test_overlay_adds_heights_on_the_common_length_and_concat_joins_continuously() -> None:
    iso = hc.Road.iso8608("C", 40.0, seed=3)
    bump = hc.Road.bump(0.05, 0.5, position=10.0, road_length=30.0)
    both = iso + bump
    assert both.length == 30.0
    x = np.linspace(0.0, 30.0, 7001)
    np.testing.assert_allclose(both.height(x), iso.height(x) + bump.height(x), atol=1e-12)
    np.testing.assert_allclose(both.slope(x), iso.slope(x) + bump.slope(x), atol=1e-10)
    a, b = hc.Road.sine(0.01, 3.0, 10.0), hc.Road.step(0.03, position=1.0, road_length=5.0)
    joined = hc.Road.concat([a, b, a])
    assert joined.length == pytest.approx(25.0)
    xa = np.linspace(0.0, 10.0, 1001)
    np.testing.assert_allclose(joined.height(xa), a.height(xa), atol=1e-12)
    end_a = float(a.height(10.0))
    # past each piece's first node interval (which blends the slopes at the joint, as
    # Road.iso8608 joins segments) every piece is itself, shifted to continue the height
    xb = np.linspace(1.0, 5.0, 401)  # the kerb's first interval is its flat [0, 1] m
    np.testing.assert_allclose(joined.height(10.0 + xb), end_a + b.height(xb), atol=1e-12)
    for joint in (10.0, 15.0):  # continuous at the joints
        assert abs(float(joined.height(joint + 1e-9)) - float(joined.height(joint - 1e-9))) < 1e-9
    xc = np.linspace(0.05, 10.0, 1001)
    np.testing.assert_allclose(joined.height(15.0 + xc), a.height(xc) + end_a + 0.03, atol=1e-10)
    with pytest.raises(ValueError, match="inside the road"):
        hc.Road.bump(0.05, 0.5, position=29.8, road_length=30.0)


# ------------------------------------------------------------------ nonlinear elements


def test_all_elements_off_is_the_linear_kernel() -> None:
    """Default VehicleParams: the linear update; and the nonlinear update with elements that
    never act (a bump stop beyond any travel) gives the linear numbers to rounding."""
    road = hc.Road.iso8608("C", 30.0, seed=1)
    assert not hc.VehicleParams().nonlinear
    linear = hc.simulate(DESIGN, road)
    idle = hc.simulate(DESIGN, road, params=hc.VehicleParams(bump_stop_travel=1.0, bump_stop_stiffness=1e6))
    assert hc.VehicleParams(bump_stop_travel=1.0, bump_stop_stiffness=1e6).nonlinear
    np.testing.assert_allclose(idle.z, linear.z, rtol=0, atol=1e-10 * np.abs(linear.z).max())


@pytest.mark.parametrize("params", [
    pytest.param(hc.VehicleParams(tire_liftoff=True), marks=pytest.mark.slow),
    pytest.param(hc.VehicleParams(bump_stop_travel=0.02, bump_stop_stiffness=2e5), marks=pytest.mark.slow),
    pytest.param(hc.VehicleParams(damper_rebound_ratio=3.0), marks=pytest.mark.slow),
    pytest.param(hc.VehicleParams(spring_progressive=5e7), marks=pytest.mark.slow),
    NONLINEAR,
], ids=["liftoff", "bump_stops", "rebound", "progressive", "all"])  # fmt: skip
@pytest.mark.slow
def test_nonlinear_kernel_against_a_fine_step_dense_reference(params: hc.VehicleParams) -> None:
    """The compiled Newmark with fixed-point corrections against DOP853 (rtol 1e-10): the
    error is Newmark's own (O(dt^2) in displacement) and shrinks as dt does."""
    road = hc.Road.bump(0.10, 0.6, position=6.0, road_length=24.0) + hc.Road.pothole(0.08, 0.5, position=15.0,
                                                                                       road_length=24.0)  # fmt: skip
    coarse = hc.simulate(DESIGN, road, speed=15.0, dt=1e-3, params=params)
    ref = nonlinear_reference(DESIGN, road, 15.0, params, coarse.t)[:5]
    fine = hc.simulate(DESIGN, road, speed=15.0, dt=2.5e-4, params=params)
    n = coarse.t.size
    errors = [float((np.abs(z[:, :n] - ref).max(axis=1) / np.abs(ref).max(axis=1)).max())
              for z in (coarse.z, fine.z[:, ::4])]  # the fine run at the coarse samples
    assert errors[0] < 5e-3, errors  # Newmark alone: 8e-4 (the linear car on this road)
    assert errors[1] < errors[0] / 8, errors  # second order: 16x for 4x smaller dt


def test_tire_never_pulls_and_a_drop_flies_as_the_hand_calculation() -> None:
    """Drive off an 8 cm kerb down at 10 m/s: the front wheel leaves the road, falls under its
    static load against the suspension spring and damper and lands when the tire touches.

    Hand calculation, the body held still (its front falls ~1 mm meanwhile, which makes
    the real flight ~1.5 % shorter): m x'' + c_f x' + k_f x = -L, x(0) = x'(0) = 0, lands
    when L - k_t (h + x) - c_t x' = 0.
    """
    p = hc.VehicleParams(tire_liftoff=True)
    h, speed, dt = 0.08, 10.0, 2e-5
    road = hc.Road.step(-h, position=1.0, road_length=4.0, ramp=0.002)
    r = hc.simulate(DESIGN, road, speed=speed, dt=dt, params=p)
    force = r.tire_force
    assert force.min() == 0.0 and (force >= 0.0).all()
    air = np.flatnonzero(force[0] == 0.0)
    landed = air[np.flatnonzero(np.diff(air) > 1)[0]] if (np.diff(air) > 1).any() else air[-1]
    flight = (landed - air[0] + 1) * dt
    L, m, k, c = p.static_wheel_loads[0], p.m_tf, DESIGN[2], DESIGN[3]
    r1, r2 = np.roots([m, c, k]).astype(complex)
    A, B = L / k * r2 / (r2 - r1), -L / k * r1 / (r2 - r1)

    def contact(t: float) -> float:
        x = (-L / k + A * np.exp(r1 * t) + B * np.exp(r2 * t)).real
        xd = (r1 * A * np.exp(r1 * t) + r2 * B * np.exp(r2 * t)).real
        return L - p.k_tf * (h + x) - p.c_tf * xd

    hand = brentq(contact, 1e-6, 0.5)
    assert flight == pytest.approx(hand, rel=0.03)
    assert air[0] * dt == pytest.approx(1.0 / speed, abs=5e-4)  # off at the kerb
    # the linear tire pulls the wheel down the kerb instead
    assert hc.simulate(DESIGN, road, speed=speed, dt=dt).tire_force.min() < -5000.0


def test_bump_stops_limit_the_suspension_travel() -> None:
    road = hc.Road.bump(0.12, 0.8, position=5.0, road_length=20.0)
    travel = 0.02

    def max_travel(params: hc.VehicleParams) -> float:
        r = hc.simulate(DESIGN, road, speed=12.0, params=params)
        defl = r.z[1] - params.a * r.z[2] - r.z[3]
        return float(np.abs(defl).max())

    free = max_travel(hc.VehicleParams())
    soft = max_travel(hc.VehicleParams(bump_stop_travel=travel, bump_stop_stiffness=2e5))
    stiff = max_travel(hc.VehicleParams(bump_stop_travel=travel, bump_stop_stiffness=2e7))
    assert free > 2.5 * travel
    assert travel < stiff < soft < free
    assert stiff < 1.3 * travel


def test_rebound_damping_and_progressive_spring_act_in_their_direction() -> None:
    """A rebound/compression ratio > 1 damps the extension harder (smaller rebound peaks);
    a progressive spring stiffens with travel (smaller peak deflection)."""
    road = hc.Road.bump(0.08, 0.6, position=5.0, road_length=20.0)

    def defl(params: hc.VehicleParams) -> np.ndarray:
        r = hc.simulate(DESIGN, road, speed=12.0, params=params)
        return r.z[1] - params.a * r.z[2] - r.z[3]

    base, rebound = defl(hc.VehicleParams()), defl(hc.VehicleParams(damper_rebound_ratio=3.0))
    assert rebound.max() < 0.8 * base.max()  # extension peaks
    assert np.abs(defl(hc.VehicleParams(spring_progressive=1e8))).max() < np.abs(base).max()


def test_population_and_control_kernels_agree_on_the_nonlinear_car() -> None:
    """The env (active, zero force) steps the same nonlinear Newmark as simulate()."""
    road = hc.Road.bump(0.10, 0.6, position=10.0, road_length=40.0)
    env = gym.make("HalfCarRoad-v0", params=NONLINEAR, speed=15.0, observation="full_state").unwrapped
    _, info = env.reset(seed=0, options={"road": road})
    states = [info["state"]]
    while True:
        _, _, term, trunc, info = env.step(np.zeros(2))
        states.append(info["state"])
        if term or trunc:
            break
    sim = hc.simulate(DESIGN, road, speed=15.0, params=NONLINEAR)
    ref = sim.z[:, :: env.config.n_sub][:, : len(states)].T
    np.testing.assert_allclose(np.array(states)[:, :5], ref, rtol=0, atol=1e-7 * np.abs(ref).max())
    n = (len(states) - 1) * env.config.n_sub + 1
    assert info["tire_liftoffs"] == int((sim.tire_force[:, 1:n] == 0).sum()) > 0


def test_nonlinear_constants_follow_the_layout() -> None:
    from halfcar_env.kernels.layout import NL_NAMES

    nl = newmark.nonlinear_constants(NONLINEAR)
    assert len(nl) == len(NL_NAMES)
    named = dict(zip(NL_NAMES, nl))
    assert named["bump_travel"] == 0.02 and named["rebound_ratio"] == 3.0 and named["liftoff"] == 1.0
    assert newmark.nonlinear_constants(hc.VehicleParams(bump_stop_travel=0.02))[NL_NAMES.index("bump_stiffness")] == 0


# ------------------------------------------------------------------ metrics


@pytest.mark.parametrize("A, f, T", [(1.0, 2.0, 10.0), (0.3, 7.5, 4.0)])
def test_vdv_of_a_sine_is_the_closed_form(A: float, f: float, T: float) -> None:
    dt = 1e-4
    t = np.arange(0.0, T, dt)
    a = A * np.sin(2 * np.pi * f * t)
    assert hc.vdv(a, dt, weighting=None) == pytest.approx((3 * T / 8) ** 0.25 * A, rel=1e-6)
    # Wk-weighted: the sine scaled by |W_k(f)| once the filter has settled
    w = abs(wk_frequency_response(np.array([f]))[0])
    assert hc.vdv(a, dt) == pytest.approx((3 * T / 8) ** 0.25 * A * w, rel=0.02)
    assert hc.mtvv(a, dt, weighting=None) == pytest.approx(A / np.sqrt(2), rel=1e-3)


def test_vdv_weights_peaks_more_than_rms() -> None:
    dt = 1e-3
    smooth = np.ones(10_000)
    spiky = np.zeros(10_000)
    spiky[::100] = 10.0  # the same mean square
    assert rms(smooth) == pytest.approx(rms(spiky))
    assert hc.vdv(spiky, dt, weighting=None) > 2 * hc.vdv(smooth, dt, weighting=None)
    with pytest.raises(ValueError, match="weighting"):
        hc.vdv(smooth, dt, weighting="wd")


# ------------------------------------------------------------------ env options


def _episode(env: gym.Env, seed: int, steps: int = 40) -> tuple[dict, np.ndarray, list[dict]]:
    obs, info = env.reset(seed=seed)
    out, infos = [obs], []
    for _ in range(steps):
        obs, _, term, trunc, i = env.step(np.full(2, 0.3))
        out.append(obs)
        infos.append(i)
        if term or trunc:
            break
    return info, np.array(out), infos


def test_randomisation_is_drawn_from_np_random_inside_its_ranges() -> None:
    ranges = {"m_s": (0.8, 1.2), "k_tf": (0.9, 1.1), "c_tf": (0.5, 1.5)}
    env = gym.make("HalfCarRoad-v0", randomize=ranges, **SHORT)
    base = hc.VehicleParams()
    seen = []
    for seed in range(12):
        info, obs, _ = _episode(env, seed, steps=5)
        assert set(info["params"]) == set(ranges)
        for name, (lo, hi) in ranges.items():
            assert lo * getattr(base, name) <= info["params"][name] <= hi * getattr(base, name)
        assert env.unwrapped.episode_params.m_s == info["params"]["m_s"]
        seen.append(info["params"]["m_s"])
    assert len(set(seen)) == 12
    again, obs2, _ = _episode(gym.make("HalfCarRoad-v0", randomize=ranges, **SHORT), 11, steps=5)
    assert again["params"] == info["params"]
    np.testing.assert_array_equal(obs2, obs)
    # the drawn car is the car that drives: the same as a fixed car with those values
    fixed = gym.make("HalfCarRoad-v0", params=base.with_changes(**info["params"]), **SHORT)
    fixed.reset(seed=11)  # the same road seed draw comes first
    _, obs3, _ = _episode(fixed, 11, steps=5)
    np.testing.assert_allclose(obs3, obs2, rtol=1e-6, atol=1e-6)


def test_randomize_errors_name_the_valid_fields() -> None:
    with pytest.raises(ValueError, match="geometry"):
        gym.make("HalfCarRoad-v0", randomize={"a": (0.9, 1.1)})
    with pytest.raises(ValueError, match="valid fields are " + RANDOMIZABLE[0]):
        gym.make("HalfCarRoad-v0", randomize={"mass": (0.9, 1.1)})
    with pytest.raises(ValueError, match="pair"):
        gym.make("HalfCarRoad-v0", randomize={"m_s": 1.1})
    with pytest.raises(ValueError, match="high"):
        gym.make("HalfCarRoad-v0", randomize={"m_s": (1.2, 0.8)})
    with pytest.raises(ValueError, match="is 0"):
        gym.make("HalfCarRoad-v0", randomize={"spring_progressive": (0.5, 2.0)})
    with pytest.raises(ValueError, match="mode='control'"):
        gym.make("HalfCarRoad-v0", mode="design", randomize={"m_s": (0.9, 1.1)})
    with pytest.raises(ValueError, match="too coarse"):  # the lightest, stiffest car must resolve
        gym.make("HalfCarRoad-v0", randomize={"m_tf": (0.01, 1.0)})


def test_sensor_noise_bias_and_delay() -> None:
    clean_env = gym.make("HalfCarRoad-v0", **SHORT)
    _, clean, _ = _episode(clean_env, 4, steps=60)
    _, noisy, _ = _episode(gym.make("HalfCarRoad-v0", sensor_noise=0.1, **SHORT), 4, steps=60)
    diff = (noisy - clean)[1:].ravel()  # the reset's noise key is drawn after the road: same road
    assert np.std(diff) == pytest.approx(0.1, rel=0.1) and abs(np.mean(diff)) < 0.02
    _, biased, _ = _episode(gym.make("HalfCarRoad-v0", sensor_bias=0.05, **SHORT), 4, steps=60)
    offset = biased - clean
    np.testing.assert_allclose(offset, np.broadcast_to(offset[0], offset.shape), atol=1e-6)  # constant
    assert 0.01 < np.std(offset[0]) < 0.15
    _, delayed, _ = _episode(gym.make("HalfCarRoad-v0", observation_delay=3, **SHORT), 4, steps=60)
    np.testing.assert_array_equal(delayed[3:], clean[:-3])
    np.testing.assert_array_equal(delayed[:3], np.broadcast_to(clean[0], (3, clean.shape[1])))
    with pytest.raises(ValueError, match="observation='sensors'"):
        gym.make("HalfCarRoad-v0", observation="full_state", sensor_noise=0.1)


def test_road_events_are_overlaid_on_the_episode_road() -> None:
    event = {"kind": "bump", "height": 0.05, "length": 0.5, "position": 12.0}
    env = gym.make("HalfCarRoad-v0", road_events=[event], render_mode=None, **SHORT).unwrapped
    env.reset(seed=2)
    iso = hc.Road.iso8608("AB", 10.0, seed=env.road_seed)
    x = np.linspace(0.0, 20.0, 4001)
    np.testing.assert_allclose(env.road.height(x), iso.height(x) + hc.Road.bump(0.05, 0.5, position=12.0,
                                                                                  road_length=20.0).height(x))  # fmt: skip
    with pytest.raises(ValueError, match="unknown key"):
        gym.make("HalfCarRoad-v0", road_events=[{"kind": "bump", "height": 0.05, "width": 0.5, "position": 1.0}])
    with pytest.raises(ValueError, match="kind"):
        gym.make("HalfCarRoad-v0", road_events=[{"kind": "speed_bump"}])
    with pytest.raises(ValueError, match="inside the road"):
        gym.make("HalfCarRoad-v0", road_events=[event | {"position": 19.8}], **SHORT)


def test_speed_profile_sets_speed_position_and_episode_end() -> None:
    profile = [(0.0, 10.0), (1.0, 20.0)]
    env = gym.make("HalfCarRoad-v0", speed_profile=profile, preview_distance=2.0, preview_points=4,
                   observation="full_state", **SHORT).unwrapped  # fmt: skip
    env.reset(seed=0)
    sp = hc.SpeedProfile.of(profile)
    steps, info = 0, {}
    while True:
        obs, _, term, trunc, info = env.step(np.zeros(2))
        steps += 1
        assert info["speed"] == pytest.approx(float(sp.speed(info["t"])))
        assert info["x"] == pytest.approx(float(sp.distance(info["t"])))
        # the preview: the road heights 0.5, 1, 1.5, 2 m ahead of the front wheel
        ahead = env.road.height(info["x"] + np.array([0.5, 1.0, 1.5, 2.0]))
        if info["x"] + 2.0 < 20.0:
            # linear interpolation between samples 10-20 mm apart: ~1e-6 m; a misplaced point: mm
            np.testing.assert_allclose(obs[14:], ahead - env.road.height(info["x"]), atol=1e-5)
        if term or trunc:
            break
    assert steps == env.max_episode_steps == (sp.n_samples(20.0, 1e-3) - 1) // 10
    assert 20.0 - info["x"] < 20.0 * 0.011  # ends when the front wheel reaches the end
    with pytest.raises(ValueError, match="not both"):
        gym.make("HalfCarRoad-v0", speed_profile=profile, speed=20.0)
    with pytest.raises(ValueError, match="speed_profile"):
        gym.make("HalfCarRoad-v0", speed_profile=[(0.0, 10.0), (0.0, 20.0)])


def test_cost_is_the_time_over_limits_in_the_step() -> None:
    env = gym.make("HalfCarRoad-v0", travel_limit=0.005, params={"tire_liftoff": True}, max_force=3000.0, **SHORT)
    env.reset(seed=1)
    total, hits, lifts = 0.0, 0, 0
    for _ in range(60):
        _, _, term, trunc, info = env.step(np.array([1.0, -1.0]))
        assert info["cost"] >= 0.0
        total += info["cost"]
        hits, lifts = info["travel_limit_hits"], info["tire_liftoffs"]
        if term or trunc:
            break
    assert total > 0.0
    assert total == pytest.approx((hits + lifts) * env.unwrapped.dt)
