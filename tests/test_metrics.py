"""Tests for halfcar_env.metrics (objectives, working space, loads, ISO 2631 Wk)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.signal

from halfcar_env.metrics import (
    EpisodeMetrics,
    dynamic_tire_force,
    dynamic_tire_load_ratio,
    episode_metrics,
    paper_objectives,
    rms,
    static_wheel_loads,
    tire_liftoff_count,
    wk_frequency_response,
    wk_sos,
    wk_weighted_rms,
    working_space,
)
from halfcar_env.params import VehicleParams

G = 9.80665
# Table 2 of the paper (geometry per NOTES item 1).
PAPER = dict(m_c=132.0, m_s=2040.0, I_s=4630.0, m_tf=44.0, m_tr=44.0,
             k_tf=262700.0, k_tr=262700.0, c_tf=876.0, c_tr=876.0,
             a=1.01, b=2.03, r=0.25)

# ISO 2631-1:1997, Table 3 (principal frequency weightings), column Wk,
# factors x 1000 at the nominal one-third-octave centre frequencies.
# The standard is not freely available; these values were taken from two
# independent public transcriptions of Table 3 found in the stored code
# corpus (an "ISO2631Analyzer" class, "Exact frequency weightings from ISO
# 2631-1 Tables 3 and 4", 0.1-80 Hz, and an `overall_aw_value` helper listing
# all 37 bands 0.1-400 Hz); both agree with each other value for value.
WK_TABLE_3 = {
    0.1: 31.2, 0.125: 48.6, 0.16: 79.0, 0.2: 121, 0.25: 182, 0.315: 263,
    0.4: 352, 0.5: 418, 0.63: 459, 0.8: 477, 1.0: 482, 1.25: 484, 1.6: 494,
    2.0: 531, 2.5: 631, 3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036,
    10.0: 988, 12.5: 902, 16.0: 768, 20.0: 636, 25.0: 513, 31.5: 405,
    40.0: 314, 50.0: 246, 63.0: 186, 80.0: 132, 100.0: 88.7, 125.0: 54.0,
    160.0: 28.5, 200.0: 15.2, 250.0: 7.90, 315.0: 3.98, 400.0: 1.95,
}


# ------------------------------------------------------------------ rms
def test_rms_of_sine_over_whole_periods() -> None:
    t = np.arange(1000) / 1000.0
    x = 3.0 * np.sin(2 * np.pi * 5.0 * t)
    assert rms(x) == pytest.approx(3.0 / np.sqrt(2.0), rel=1e-12)


def test_rms_axis_and_constant() -> None:
    x = np.array([[1.0, -1.0, 1.0, -1.0], [2.0, 2.0, 2.0, 2.0]])
    np.testing.assert_allclose(rms(x), [1.0, 2.0])
    np.testing.assert_allclose(rms(x, axis=0), np.sqrt([2.5, 2.5, 2.5, 2.5]))
    # all samples count: [3, 4] -> sqrt((9 + 16)/2)
    assert rms([3.0, 4.0]) == pytest.approx(np.sqrt(12.5))


@pytest.mark.parametrize("bad", [[], [1.0, np.nan], [np.inf], 5.0, "abc"])
def test_rms_bad_input(bad: object) -> None:
    with pytest.raises(ValueError):
        rms(bad)  # type: ignore[arg-type]


# ------------------------------------------------------------------ objectives
def test_paper_objectives_hand_computed() -> None:
    acc = np.array([1.0, -2.0, 2.0, -1.0])            # rms sqrt(10/4)
    z_tf = np.array([0.01, 0.02, 0.00, 0.01])
    z_rf = np.array([0.00, 0.00, 0.02, 0.01])          # diff .01 .02 -.02 0
    z_tr = np.array([0.03, 0.03, 0.03, 0.03])
    z_rr = np.zeros(4)                                 # diff const 0.03
    f = paper_objectives(acc, z_tf, z_rf, z_tr, z_rr)
    np.testing.assert_allclose(f, [np.sqrt(2.5), np.sqrt((1e-4 + 4e-4 + 4e-4 + 0) / 4), 0.03])


def test_paper_objectives_batch() -> None:
    rng = np.random.default_rng(0)
    acc = rng.normal(size=(3, 2, 50))
    road = rng.normal(size=50) * 0.01                  # broadcast over batch
    z_tf = rng.normal(size=(3, 2, 50)) * 0.01
    z_tr = rng.normal(size=(3, 2, 50)) * 0.01
    f = paper_objectives(acc, z_tf, road, z_tr, road)
    assert f.shape == (3, 2, 3)
    assert f[1, 0, 0] == pytest.approx(np.sqrt(np.mean(acc[1, 0] ** 2)))
    assert f[2, 1, 2] == pytest.approx(np.sqrt(np.mean((z_tr[2, 1] - road) ** 2)))


def test_paper_objectives_length_mismatch() -> None:
    with pytest.raises(ValueError, match="time samples"):
        paper_objectives(np.zeros(10), np.zeros(10), np.zeros(9), np.zeros(10), np.zeros(10))


# ------------------------------------------------------------------ working space
def test_working_space_pure_pitch_opposite_signs() -> None:
    z = np.zeros((5, 4))
    z[2] = 0.01                                        # theta > 0, nose down
    ws = working_space(z, PAPER["a"], PAPER["b"])
    np.testing.assert_allclose(ws.front, -1.01 * 0.01)
    np.testing.assert_allclose(ws.rear, +2.03 * 0.01)
    assert np.all(np.sign(ws.front) == -np.sign(ws.rear))
    assert float(ws.rear_max_abs) == pytest.approx(0.0203)


def test_working_space_bounce_and_wheels() -> None:
    z = np.zeros((2, 5, 3))
    z[:, 1] = 0.02                                     # body up
    z[1, 3] = 0.005                                    # batch 1: front wheel up
    ws = working_space(z, 1.0, 2.0)
    np.testing.assert_allclose(ws.front, [[0.02] * 3, [0.015] * 3])
    np.testing.assert_allclose(ws.rear, 0.02)
    np.testing.assert_allclose(ws.front_rms, [0.02, 0.015])


def test_working_space_bad_shape() -> None:
    with pytest.raises(ValueError, match=r"\(\.\.\., 5, n_t\)"):
        working_space(np.zeros((4, 10)), 1.0, 2.0)


# ------------------------------------------------------------------ loads
def test_static_loads_paper_values_and_balance() -> None:
    front, rear = static_wheel_loads(132, 2040, 44, 44, 1.01, 2.03, 0.25)
    # by hand: g*(2040*2.03 + 132*2.28)/3.04 + 44 g; g*(2040*1.01 + 132*0.76)/3.04 + 44 g
    assert front == pytest.approx(14761.33, abs=0.01)
    assert rear == pytest.approx(7401.70, abs=0.01)
    total = (132 + 2040 + 44 + 44) * G
    assert front + rear == pytest.approx(total, rel=1e-12)
    # moments about the CG of the sprung forces (front +a, seat +r, rear -b)
    f_s, r_s = front - 44 * G, rear - 44 * G
    assert 1.01 * f_s - 2.03 * r_s - 0.25 * 132 * G == pytest.approx(0.0, abs=1e-8)


def test_static_loads_symmetric_case() -> None:
    front, rear = static_wheel_loads(0.0, 1000.0, 10.0, 10.0, 1.5, 1.5, 0.0, g=10.0)
    assert front == pytest.approx(5100.0)
    assert rear == pytest.approx(5100.0)


@pytest.mark.parametrize("kwargs", [dict(m_s=-1.0), dict(a=0.0), dict(r=1.5), dict(g=np.nan)])
def test_static_loads_bad_input(kwargs: dict[str, float]) -> None:
    args = dict(m_c=132, m_s=2040, m_tf=44, m_tr=44, a=1.01, b=2.03, r=0.25) | kwargs
    with pytest.raises(ValueError):
        static_wheel_loads(**args)  # type: ignore[arg-type]


def test_dynamic_tire_force_and_ratio() -> None:
    f = dynamic_tire_force(1000.0, 10.0, np.array([0.01, 0.0]), np.array([0.0, 1.0]),
                           np.array([0.0, 0.02]), np.array([0.5, 0.0]))
    np.testing.assert_allclose(f, [1000 * 0.01 - 10 * 0.5, -1000 * 0.02 + 10 * 1.0])
    ratio = dynamic_tire_load_ratio(np.array([300.0, -300.0]), 1000.0)
    assert float(ratio) == pytest.approx(0.3)
    with pytest.raises(ValueError, match="static_load"):
        dynamic_tire_load_ratio(np.ones(3), 0.0)


def test_liftoff_count_synthetic() -> None:
    static = 14761.33
    force = np.array([-20000.0, 0.0, -15000.0, 5000.0, -static, -14761.0])
    # strictly negative total only: samples 0 and 2 (-static gives exactly 0)
    assert tire_liftoff_count(force, static) == 2


# ------------------------------------------------------------------ ISO 2631 Wk
def test_wk_analog_matches_iso_table_3() -> None:
    f = np.array(sorted(WK_TABLE_3))
    table = np.array([WK_TABLE_3[k] for k in f]) / 1000.0
    mag = np.abs(wk_frequency_response(f))
    band = (f >= 0.5) & (f <= 80.0)
    # the table is rounded to 3 significant figures (<0.3 %); allow 3 %
    np.testing.assert_allclose(mag[band], table[band], rtol=0.03)
    # the filter formulas hold the table over the whole 0.1-400 Hz range too
    np.testing.assert_allclose(mag, table, rtol=0.03)


def test_wk_analog_limits() -> None:
    h = wk_frequency_response([0.0, 1e-4, 1e5])
    assert abs(h[0]) == 0.0 and abs(h[1]) < 1e-6 and abs(h[2]) < 1e-4


def test_wk_digital_matches_analog_at_1khz() -> None:
    fs = 1000.0
    f = np.logspace(np.log10(0.1), np.log10(50.0), 400)
    _, h = scipy.signal.sosfreqz(wk_sos(fs), worN=f, fs=fs)
    err_db = 20 * np.log10(np.abs(h) / np.abs(wk_frequency_response(f)))
    assert np.max(np.abs(err_db)) < 1.0
    assert np.max(np.abs(err_db)) < 0.1      # what the docstring promises


def test_wk_digital_prewarping_near_band_limit() -> None:
    # Pre-warping keeps the high end close; a plain bilinear transform gives
    # about 0.30 dB at 80 Hz (fs = 1 kHz) and 0.34 dB at 50 Hz (fs = 500 Hz).
    for fs, f0, tol_db in ((1000.0, 80.0, 0.2), (500.0, 50.0, 0.25)):
        _, h = scipy.signal.sosfreqz(wk_sos(fs), worN=[f0], fs=fs)
        err = 20 * np.log10(abs(h[0]) / abs(wk_frequency_response(f0)))
        assert abs(err) < tol_db, (fs, f0, err)


def test_wk_digital_against_table_3() -> None:
    fs = 1000.0
    f = np.array([k for k in WK_TABLE_3 if 0.5 <= k <= 50.0])
    _, h = scipy.signal.sosfreqz(wk_sos(fs), worN=f, fs=fs)
    table = np.array([WK_TABLE_3[k] for k in f]) / 1000.0
    np.testing.assert_allclose(np.abs(h), table, rtol=0.03)


def test_wk_sos_cached_read_only_and_shape() -> None:
    sos = wk_sos(1000)
    assert sos.shape == (4, 6)
    assert sos is wk_sos(1000.0)
    assert not sos.flags.writeable
    with pytest.raises(ValueError):
        sos[0, 0] = 2.0


@pytest.mark.parametrize("fs", [200.0, 100.0, 0.0, -5.0, np.nan, "x"])
def test_wk_sos_rejects_low_fs(fs: object) -> None:
    with pytest.raises(ValueError, match="fs"):
        wk_sos(fs)  # type: ignore[arg-type]


def test_wk_weighted_rms_sine_4hz() -> None:
    fs, amp = 1000.0, 2.0
    t = np.arange(int(20 * fs)) / fs
    x = amp * np.sin(2 * np.pi * 4.0 * t)
    got = float(wk_weighted_rms(x, fs, skip=5.0))    # 0.4 Hz high-pass transient gone
    expected = amp / np.sqrt(2) * abs(wk_frequency_response(4.0))
    assert got == pytest.approx(expected, rel=5e-3)
    assert got == pytest.approx(amp / np.sqrt(2) * 0.967, rel=0.01)  # Table 3


def test_wk_weighted_rms_batch_and_bad_skip() -> None:
    fs = 500.0
    t = np.arange(2000) / fs
    x = np.stack([np.sin(2 * np.pi * 8 * t), 2 * np.sin(2 * np.pi * 8 * t)])
    out = wk_weighted_rms(x, fs, skip=2.0)
    assert out.shape == (2,)
    assert out[1] == pytest.approx(2 * out[0])
    with pytest.raises(ValueError, match="skip"):
        wk_weighted_rms(x, fs, skip=10.0)


# ------------------------------------------------------------------ episode
def _episode(n_t: int = 4000, dt: float = 1e-3) -> dict[str, np.ndarray]:
    t = np.arange(n_t) * dt
    z = np.zeros((5, n_t))
    zd = np.zeros((5, n_t))
    zdd = np.zeros((5, n_t))
    zdd[0] = 1.5 * np.sin(2 * np.pi * 4.0 * t)         # seat acceleration
    z[1] = 0.03 * np.sin(2 * np.pi * 1.0 * t)          # body bounce
    z[3] = 0.07 * np.sin(2 * np.pi * 2.0 * t)          # front wheel, big
    z[4] = 0.01 * np.sin(2 * np.pi * 2.0 * t)          # rear wheel
    return dict(t=t, z=z, zd=zd, zdd=zdd, road=np.zeros((4, n_t)))


def test_episode_metrics_values() -> None:
    ep = _episode()
    m = episode_metrics(**ep, params=VehicleParams(), travel_limit=0.05)
    assert isinstance(m, EpisodeMetrics)
    assert m.seat_acc_rms == pytest.approx(1.5 / np.sqrt(2), rel=1e-9)
    assert m.seat_acc_wk_rms == pytest.approx(float(wk_weighted_rms(ep["zdd"][0], 1000.0)))
    assert 0.3 * m.seat_acc_rms < m.seat_acc_wk_rms < 1.05 * m.seat_acc_rms
    assert m.tire_defl_front_rms == pytest.approx(0.07 / np.sqrt(2), rel=1e-9)
    assert m.tire_defl_rear_rms == pytest.approx(0.01 / np.sqrt(2), rel=1e-9)
    front_ws = ep["z"][1] - ep["z"][3]
    rear_ws = ep["z"][1] - ep["z"][4]
    assert m.working_space_front_max == pytest.approx(np.max(np.abs(front_ws)))
    assert m.working_space_rear_rms == pytest.approx(np.sqrt(np.mean(rear_ws ** 2)))
    expected_hits = np.count_nonzero(np.abs(front_ws) > 0.05) + np.count_nonzero(
        np.abs(rear_ws) > 0.05)
    assert m.travel_limit_hits == expected_hits > 0
    # front: 262700*0.07*sin > 14761.33 N lifts off; rear never (2627 N < 7401.7 N)
    lift = np.count_nonzero(262700.0 * ep["z"][3] > 14761.33)
    assert m.tire_liftoff_count == lift > 0
    assert m.dynamic_tire_load_ratio_front == pytest.approx(
        262700 * 0.07 / np.sqrt(2) / 14761.33, rel=1e-5)
    assert set(m.as_dict()) >= {"seat_acc_rms", "tire_liftoff_count"}


def test_episode_metrics_params_and_no_limit() -> None:
    ep = _episode(n_t=600)
    m_obj = episode_metrics(**ep, params=VehicleParams())
    m_kw = episode_metrics(**ep, params=VehicleParams(**PAPER))
    assert m_obj == m_kw
    assert m_kw.travel_limit_hits == 0
    # the params decide: a stiffer tire raises the load ratio
    m_stiff = episode_metrics(**ep, params=VehicleParams().with_changes(k_tf=2 * 262700.0))
    assert m_stiff.dynamic_tire_load_ratio_front == pytest.approx(
        2 * m_obj.dynamic_tire_load_ratio_front)


def test_episode_metrics_gravity_from_params() -> None:
    ep = _episode(n_t=600)
    base = episode_metrics(**ep, params=VehicleParams())
    heavy = episode_metrics(**ep, params=VehicleParams(g=2 * G))
    # doubling g doubles the static loads, halving the dynamic load ratio
    assert heavy.dynamic_tire_load_ratio_front == pytest.approx(
        base.dynamic_tire_load_ratio_front / 2)
    assert episode_metrics(**ep, params=VehicleParams(g=G)) == base


def test_episode_metrics_bad_inputs() -> None:
    ep = _episode(n_t=600)
    P = VehicleParams()
    with pytest.raises(ValueError, match="params must be a halfcar_env.VehicleParams"):
        episode_metrics(**ep, params=dict(PAPER))  # type: ignore[arg-type]
    bad = dict(ep, z=ep["z"][:4])
    with pytest.raises(ValueError, match=r"z must have shape \(5, n_t\)"):
        episode_metrics(**bad, params=P)
    bad = dict(ep, road=ep["road"][:, :-1])
    with pytest.raises(ValueError, match="z_road_f"):
        episode_metrics(**bad, params=P)
    zdd = ep["zdd"].copy()
    zdd[0, 10] = np.nan
    with pytest.raises(ValueError, match="zdd.*NaN"):
        episode_metrics(**dict(ep, zdd=zdd), params=P)
    t = ep["t"].copy()
    t[5] += 3e-4
    with pytest.raises(ValueError, match="uniformly"):
        episode_metrics(**dict(ep, t=t), params=P)
    with pytest.raises(ValueError, match="fs"):
        episode_metrics(**_episode(n_t=600, dt=0.01), params=P)
    with pytest.raises(ValueError, match="travel_limit"):
        episode_metrics(**ep, params=P, travel_limit=-0.1)
