"""Time-varying speed (road/speed.py): SpeedProfile, its road sampling and simulate()."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.interpolate import CubicSpline

import halfcar_env as hc
from halfcar_env.road.speed import MAX_SAMPLES, SpeedProfile, as_speed, top_speed

P = hc.VehicleParams()
WB = P.wheelbase
DT = 1e-3
# accelerate 10 -> 30 m/s, cruise, brake to 15 m/s, hold
RAMP = SpeedProfile((1.0, 3.0, 5.0, 6.0), (10.0, 30.0, 30.0, 15.0))


@pytest.fixture(scope="module")
def road() -> hc.Road:
    return hc.Road.iso8608("BC", 60.0, seed=3)


@pytest.fixture(scope="module")
def smooth_road() -> hc.Road:
    """Long waves only, so that linear interpolation between samples is accurate."""
    return hc.Road.iso8608("C", 150.0, seed=5, band=(0.02, 0.4))


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    "value, match",
    [
        ([], "non-empty sequence of \\(t \\[s\\], v \\[m/s\\]\\) pairs"),
        ([(0.0, 10.0, 1.0)], "element 0 is not a \\(t, v\\) pair"),
        ([10.0, 20.0], "element 0 is not a \\(t, v\\) pair"),
        (np.zeros((2, 3)), "element 0 is not a \\(t, v\\) pair"),
        ([(0.0, 10.0), (0.0, 20.0)], "strictly increasing: times\\[1\\]"),
        ([(0.0, 10.0), (2.0, 12.0), (1.0, 20.0)], "strictly increasing: times\\[2\\]"),
        ([(0.0, 10.0), (1.0, 200.0)], "speeds\\[1\\] must be a finite number in \\[0.1, 100\\] m/s"),
        ([(0.0, 0.0)], "speeds\\[0\\] must be a finite number in \\[0.1, 100\\] m/s"),
        ([(-1.0, 10.0)], "times\\[0\\] must be a finite number in \\[0, 1e\\+09\\] s"),
        ([(0.0, np.nan)], "speeds\\[0\\]"),
        ([(np.inf, 10.0)], "times\\[0\\]"),
        ([(0.0, True)], "speeds\\[0\\]"),
        ([(0.0, "20")], "speeds\\[0\\]"),
        ([(0.0, 1j)], "speeds\\[0\\]"),
        ({"t": 0.0}, "speed must be a finite number"),
        ("20", "speed must be a finite number"),
    ],
)
def test_bad_profiles_are_value_errors(value: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        as_speed(value)


def test_direct_construction_is_validated() -> None:
    with pytest.raises(ValueError, match="one speed per time"):
        SpeedProfile((0.0, 1.0), (10.0,))
    with pytest.raises(ValueError, match="non-empty sequence"):
        SpeedProfile((), ())
    with pytest.raises(ValueError, match="speeds\\[0\\]"):
        SpeedProfile.of(SpeedProfile((0.0,), (0.01,)))


def test_of_accepts_pairs_arrays_and_profiles() -> None:
    pairs = [(0, 10), (2.5, 20)]
    p = SpeedProfile.of(pairs)
    assert p == SpeedProfile.of(np.array(pairs, dtype=np.float64)) == SpeedProfile.of(tuple(map(list, pairs)))
    assert SpeedProfile.of(p) is p and as_speed(p) is p
    assert p.times == (0.0, 2.5) and all(type(x) is float for x in p.times + p.speeds)
    assert hash(p) == hash(SpeedProfile((0.0, 2.5), (10.0, 20.0)))
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.times = (0.0,)  # type: ignore[misc]
    assert hc.SpeedProfile is SpeedProfile and "SpeedProfile" in hc.__all__


def test_as_speed_keeps_numbers_as_today() -> None:
    assert as_speed(24.4) == 24.4 and type(as_speed(24.4)) is float and as_speed(np.float32(10.0)) == 10.0
    for bad in (0.0, 1e3, True, np.nan, None, np.array(20.0)):
        with pytest.raises(ValueError, match="speed must be a finite number in \\[0.1, 100\\] m/s"):
            as_speed(bad)
    assert top_speed(12.0) == 12.0 and top_speed(RAMP) == 30.0


# ------------------------------------------------------------ v(t), x(t), t(x)


def test_speed_is_piecewise_linear_and_held_outside_the_knots() -> None:
    t = np.array([0.0, 0.5, 1.0, 2.0, 3.0, 4.0, 5.5, 6.0, 100.0])
    np.testing.assert_allclose(RAMP.speed(t), [10, 10, 10, 20, 30, 30, 22.5, 15, 15], rtol=1e-15)
    assert RAMP.speed(2.0).shape == () and RAMP.speed(np.ones((2, 3))).shape == (2, 3)
    assert RAMP.distance(np.ones((2, 3))).shape == (2, 3) and RAMP.time_at(np.ones(4)).shape == (4,)
    assert RAMP.top_speed == 30.0 and RAMP.constant_speed is None
    with pytest.raises(ValueError, match="t must be >= 0"):
        RAMP.speed(-1.0)
    with pytest.raises(ValueError, match="x must be >= 0"):
        RAMP.time_at([1.0, -1e-3])
    with pytest.raises(ValueError, match="NaN"):
        RAMP.distance(np.nan)


def test_distance_is_the_integral_of_speed() -> None:
    ts = np.array([0.0, 0.7, 1.0, 1.3, 2.9, 3.0, 4.2, 5.0, 5.25, 6.0, 9.0])
    exact = RAMP.distance(ts)
    ref = [quad(lambda s: float(RAMP.speed(s)), 0.0, t, points=RAMP.times, epsabs=0, epsrel=1e-13)[0] for t in ts]
    np.testing.assert_allclose(exact, ref, rtol=1e-12, atol=1e-12)
    # by hand: 10 m over [0, 1], trapezoids over the knots, then 15 m/s held
    assert RAMP.distance(6.0) == pytest.approx(10 + 40 + 60 + 22.5)
    assert RAMP.distance(9.0) == pytest.approx(10 + 40 + 60 + 22.5 + 45)


def test_time_at_is_the_exact_inverse() -> None:
    t = np.linspace(0.0, 10.0, 2001)
    np.testing.assert_allclose(RAMP.time_at(RAMP.distance(t)), t, rtol=1e-13, atol=1e-13)
    x = np.linspace(0.0, 250.0, 1001)
    np.testing.assert_allclose(RAMP.distance(RAMP.time_at(x)), x, rtol=1e-13, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(
    gaps=st.lists(st.floats(1e-3, 50.0), min_size=1, max_size=6),
    speeds=st.lists(st.floats(0.1, 100.0), min_size=7, max_size=7),
    t0=st.floats(0.0, 10.0),
    frac=st.floats(0.0, 1.0),
)
def test_inverse_property(gaps: list[float], speeds: list[float], t0: float, frac: float) -> None:
    times = tuple(np.cumsum([t0, *gaps]).tolist())
    p = SpeedProfile(times, tuple(speeds[: len(times)]))
    t = frac * (times[-1] + 5.0)
    x = float(p.distance(t))
    assert float(p.time_at(x)) == pytest.approx(t, rel=1e-9, abs=1e-9)
    assert min(p.speeds) * t * (1 - 1e-12) <= x <= p.top_speed * t * (1 + 1e-12)


def test_n_samples_stops_when_the_front_wheel_reaches_the_end(road: hc.Road) -> None:
    n = road.n_samples(RAMP, DT)
    assert n == RAMP.n_samples(road.length, DT)
    t_end = (n - 1) * DT
    assert RAMP.distance(t_end) <= road.length + 1e-9 < RAMP.distance(t_end + DT)
    assert road.n_samples([(0.0, 20.0)], DT) == road.n_samples(20.0, DT) == int(road.length / 20.0 / DT) + 1
    with pytest.raises(ValueError, match=f"more than the limit {MAX_SAMPLES}"):
        SpeedProfile((0.0, 1.0), (0.1, 0.2)).n_samples(1e4, 1e-5)
    with pytest.raises(ValueError, match="dt must be"):
        road.n_samples(RAMP, 0.0)


# ------------------------------------------------------------- road sampling


@pytest.mark.parametrize(
    "profile", [[(0.0, 20.0)], [(3.0, 20.0)], [(0.0, 20.0), (1.0, 20.0), (7.0, 20.0)]], ids=["t0=0", "t0>0", "3 knots"]
)
def test_constant_profile_samples_equal_constant_speed_bit_for_bit(road: hc.Road, profile: list) -> None:
    ref = road.sample(20.0, DT, WB)
    got = road.sample(profile, DT, WB)
    assert got is not ref and got.speed == SpeedProfile.of(profile)
    for name in ("t", "z_front", "zd_front", "z_rear", "zd_rear", "x_front", "wheel_speed"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name), err_msg=name)
    assert got.tau == ref.tau == WB / 20.0
    f32 = road.sample_table(profile, DT, WB, dtype=np.float32)
    np.testing.assert_array_equal(f32, road.sample_table(20.0, DT, WB, dtype=np.float32))


def test_ramp_front_input_is_the_road_at_the_travelled_distance(road: hc.Road) -> None:
    inp = road.sample(RAMP, DT, WB)
    assert inp.speed is RAMP and road.sample(RAMP, DT, WB) is inp  # cached per profile
    assert road.sample(SpeedProfile(RAMP.times, (10.0, 30.0, 30.0, 16.0)), DT, WB) is not inp
    x = RAMP.distance(inp.t)
    np.testing.assert_array_equal(inp.x_front, x)
    np.testing.assert_array_equal(inp.wheel_speed, RAMP.speed(inp.t))
    y, s = road.evaluate(x)
    np.testing.assert_array_equal(inp.z_front, y)
    np.testing.assert_allclose(inp.zd_front, RAMP.speed(inp.t) * s, rtol=1e-15, atol=0)
    y_r, s_r = road.evaluate(x - WB)  # it follows at the wheelbase in distance
    np.testing.assert_array_equal(inp.z_rear, y_r)
    np.testing.assert_allclose(inp.zd_rear, RAMP.speed(inp.t) * s_r, rtol=1e-15, atol=0)
    lead = x < WB  # the rear wheel starts on the flat lead-in
    assert np.all(inp.z_rear[lead] == road.y_nodes[0]) and np.all(inp.zd_rear[lead] == 0.0)
    with pytest.raises(ValueError, match="undefined for a time-varying speed profile"):
        _ = inp.tau
    table = road.sample_table(RAMP, DT, WB, out=np.empty((inp.n_steps + 3, 4)))
    np.testing.assert_array_equal(table, np.stack([inp.z_front, inp.zd_front, inp.z_rear, inp.zd_rear], axis=1))


def test_rear_delay_is_eq_20_at_constant_speed_and_varies_while_accelerating(smooth_road: hc.Road) -> None:
    inp = smooth_road.sample(RAMP, DT, WB)
    t = inp.t[inp.x_front > WB + 1.0]
    t_prime = RAMP.time_at(RAMP.distance(t) - WB)  # the front wheel was where the rear is now
    scale = np.abs(inp.z_front).max()
    front_then = CubicSpline(inp.t, inp.z_front)(t_prime)  # the front history, interpolated to t'
    np.testing.assert_allclose(inp.z_rear[inp.x_front > WB + 1.0], front_then, rtol=0, atol=1e-6 * scale)
    delay = t - t_prime
    # while the speed is constant over the whole delay, eq. (20): tau = (a + b) / v
    cruise = (t_prime >= 3.0) & (t <= 5.0)
    np.testing.assert_allclose(delay[cruise], WB / 30.0, rtol=1e-9)
    held = t_prime >= 6.0
    np.testing.assert_allclose(delay[held], WB / 15.0, rtol=1e-9)
    accel = (t_prime > 1.0) & (t < 3.0)
    assert np.all(np.diff(delay[accel]) < 0)  # the faster the car, the shorter the delay
    assert np.all((WB / 30.0 < delay[accel]) & (delay[accel] < WB / 10.0))


def test_x_front_and_wheel_speed_at_constant_speed(road: hc.Road) -> None:
    inp = road.sample(24.4, DT, WB)
    np.testing.assert_array_equal(inp.x_front, 24.4 * inp.t)
    np.testing.assert_array_equal(inp.wheel_speed, np.full(inp.n_steps, 24.4))
    assert not inp.x_front.flags.writeable and not inp.wheel_speed.flags.writeable


# -------------------------------------------------------------------- simulate


def test_simulate_on_a_profile(road: hc.Road) -> None:
    res = hc.simulate(hc.DEFAULT_DESIGN, road, RAMP)
    assert res.t.size == road.n_samples(RAMP, DT) and res.road_inputs.speed is RAMP
    assert np.all(np.isfinite(res.z)) and np.all(np.isfinite(res.objectives))
    F = hc.evaluate_designs(np.stack([hc.DEFAULT_DESIGN, hc.PAPER_DESIGNS["A"]]), road, [list(k) for k in zip(RAMP.times, RAMP.speeds)])
    np.testing.assert_allclose(F[0], res.objectives, rtol=1e-10)
    assert res.metrics().as_dict()  # metrics work on a profile's inputs too


def test_constant_profile_simulates_bit_for_bit(road: hc.Road) -> None:
    ref = hc.simulate(hc.DEFAULT_DESIGN, road, 18.0)
    got = hc.simulate(hc.DEFAULT_DESIGN, road, SpeedProfile((0.0, 2.0), (18.0, 18.0)))
    for name in ("z", "zd", "zdd"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
    np.testing.assert_array_equal(got.objectives, ref.objectives)
    X = np.stack([hc.DEFAULT_DESIGN, hc.PAPER_DESIGNS["B"]])
    np.testing.assert_array_equal(hc.evaluate_designs(X, road, [(0.0, 18.0)]), hc.evaluate_designs(X, road, 18.0))


def test_time_step_check_uses_the_top_speed(road: hc.Road) -> None:
    dt = 4e-3  # Nyquist 125 Hz: the road band (n_hi = 2.83 /m) aliases above ~44 m/s
    n_hi = road.band[1] if road.band else 0.0
    assert 40.0 * n_hi < 0.5 / dt < 60.0 * n_hi
    hc.evaluate_designs(hc.DEFAULT_DESIGN, road, [(0.0, 20.0), (1.0, 40.0)], dt)
    with pytest.raises(ValueError, match="too coarse for the road: at 60 m/s"):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, road, [(0.0, 20.0), (1.0, 60.0)], dt)
    with pytest.raises(ValueError, match="too coarse for the road"):
        hc.simulate(hc.DEFAULT_DESIGN, road, SpeedProfile((0.0, 5.0), (60.0, 20.0)), dt)


def test_simulate_rejects_bad_profiles(road: hc.Road) -> None:
    with pytest.raises(ValueError, match="strictly increasing"):
        hc.simulate(hc.DEFAULT_DESIGN, road, [(1.0, 20.0), (1.0, 30.0)])
    with pytest.raises(ValueError, match="speeds\\[1\\]"):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, road, [(0.0, 20.0), (1.0, 120.0)])


# -------------------------------------------------------------------- spectral


@pytest.mark.parametrize("speed", [RAMP, [(0.0, 20.0)], np.array([[0.0, 20.0], [1.0, 25.0]])])
def test_spectral_oracle_refuses_a_profile(speed: object) -> None:
    with pytest.raises(ValueError, match="spectral oracle assumes a constant speed"):
        hc.spectral_objectives(hc.DEFAULT_DESIGN, "C", speed)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="spectral oracle assumes a constant speed"):
        hc.frequency_response(hc.DEFAULT_DESIGN, [1.0, 2.0], speed)  # type: ignore[arg-type]
