"""The realistic suite (issue 12): what it holds, episodes on it, and VDV/peaks on event scenarios."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import halfcar_env as hc
from baselines.evaluate import episode_env_kwargs, event_metrics, run_episode
from baselines.leaderboard import main
from baselines.policies import make_policy
from baselines.suites import SuiteError, load_suite
from halfcar_env.road.speed import SpeedProfile

# One event scenario with every realistic option, short enough for a CLI test.
TINY_REALISTIC = """\
suite: tiny-realistic
version: 1
defaults:
  segment_length: 60.0
  observation: sensors
  sensor_noise: 0.02
  randomize: {m_s: [0.9, 1.25], k_tf: [0.9, 1.1]}
  params: {tire_liftoff: true, bump_stop_travel: 0.07, bump_stop_stiffness: 300000.0}
scenarios:
  - name: C-bump
    road_classes: C
    speed: 15.0
    road_events: [{kind: bump, height: 0.05, length: 1.0, position: 20.0}]
  - name: C-plain
    road_classes: C
    speed: 15.0
seeds: {public: [0, 1]}
"""


def test_realistic_suite_holds_what_issue_12_names() -> None:
    suite = load_suite("realistic")
    assert (suite.name, suite.version) == ("realistic", 1)
    kinds = set()
    for sc in suite.scenarios:
        kw = sc.kwargs()
        kinds |= {e["kind"] for e in kw["road_events"]}
        assert set(kw["randomize"]) >= {"m_s", "I_s", "m_c"}  # payload
        assert kw["sensor_noise"] > 0 and kw["observation"] == "sensors"
        assert kw["params"]["tire_liftoff"] and kw["params"]["bump_stop_stiffness"] > 0
        assert kw["params"]["damper_rebound_ratio"] != 1.0
        assert sc.has_events
    assert kinds >= {"bump", "pothole", "step"}
    assert any(isinstance(sc.speed, SpeedProfile) for sc in suite.scenarios)
    assert {sc.actuator for sc in suite.scenarios} == {"active", "semi_active"}
    assert suite.seeds["public"] and suite.seeds["held_out"]
    assert not set(suite.seeds["public"]) & set(suite.seeds["held_out"])


def test_existing_suites_keep_their_version() -> None:
    # their numbers are pinned by the committed results and tuned gains (sha256 of the files)
    assert load_suite("quick").version == 1 and load_suite("standard").version == 1
    assert not any(sc.has_events for sc in load_suite("standard").scenarios)


def test_a_scenario_needs_exactly_one_speed(tmp_path: Path) -> None:
    both = TINY_REALISTIC.replace("speed: 15.0\n    road_events", "speed: 15.0\n    speed_profile: [[0, 10], [5, 20]]\n    road_events")
    neither = TINY_REALISTIC.replace("    speed: 15.0\n    road_events", "    road_events")
    for text in (both, neither):
        p = tmp_path / "s.yaml"
        p.write_text(text)
        with pytest.raises(SuiteError, match="exactly one of 'speed' and 'speed_profile'"):
            load_suite(p)


@pytest.fixture(scope="module")
def realistic_episodes() -> dict:
    suite = load_suite("realistic")
    return {ep.key: ep for ep in suite.episodes()}


@pytest.mark.parametrize("key", ["C-profile-active/0", "D-kerb-semi/2000"])
def test_realistic_episode_is_reproducible_and_finite(realistic_episodes: dict, key: str) -> None:
    ep = realistic_episodes[key]
    a = run_episode(make_policy("skyhook"), ep)
    b = run_episode(make_policy("skyhook"), ep)
    assert a.metrics == b.metrics
    assert all(np.isfinite(v) for v in a.metrics.values())
    assert a.metrics["seat_acc_vdv"] > 0 and a.metrics["travel_peak"] > 0
    if key.startswith("C-profile"):  # the nonlinear car leaves the road on class C at 20 m/s
        assert run_episode(make_policy("passive"), ep).metrics["tire_liftoffs"] > 0


def test_the_reset_seed_draws_the_car(realistic_episodes: dict) -> None:
    import gymnasium as gym

    ep0, ep1 = realistic_episodes["B-bumps-active/0"], realistic_episodes["B-bumps-active/1"]
    env = gym.make("HalfCarRoad-v0", **episode_env_kwargs(make_policy("passive"), ep0.scenario))
    p0 = env.reset(seed=ep0.seed)[1]["params"]
    p1 = env.reset(seed=ep1.seed)[1]["params"]
    assert p0 == env.reset(seed=ep0.seed)[1]["params"] and p0 != p1
    assert 0.9 * 2040.0 <= p0["m_s"] <= 1.25 * 2040.0


def test_privileged_controllers_drive_the_exact_state(realistic_episodes: dict) -> None:
    """LQR reads the true state: sensor noise/bias do not apply; it follows the speed profile by info['x']."""
    ep = realistic_episodes["C-profile-active/0"]
    kw = episode_env_kwargs(make_policy("lqr-preview"), ep.scenario)
    assert kw["observation"] == "full_state" and "sensor_noise" not in kw and "sensor_bias" not in kw
    lqr = run_episode(make_policy("lqr-preview"), ep).metrics
    passive = run_episode(make_policy("passive"), ep).metrics
    assert lqr["seat_acc_rms"] < 0.8 * passive["seat_acc_rms"]


def test_event_metrics_against_iso_2631_at_a_fine_step() -> None:
    """VDV/MTVV from the 100 Hz control samples (DFT weighting) agree with hc.vdv/mtvv's Wk
    filter on the same signal at 1 kHz, and the peaks are the signal's."""
    t_fine = np.arange(0.0, 8.0, 1e-3)
    burst = np.exp(-((t_fine - 3.0) / 0.4) ** 2)
    signal = burst * np.sin(2 * np.pi * 3.0 * t_fine) + 0.3 * np.sin(2 * np.pi * 1.3 * t_fine)
    coarse = signal[::10]
    m = event_metrics(coarse, np.stack([0.02 * coarse, -0.03 * coarse], axis=1), 0.01)
    assert m["seat_acc_vdv"] == pytest.approx(float(hc.vdv(signal, 1e-3)), rel=0.02)
    assert m["seat_acc_mtvv"] == pytest.approx(float(hc.mtvv(signal, 1e-3)), rel=0.02)
    assert m["seat_acc_peak"] == np.max(np.abs(coarse))
    assert m["travel_peak"] == pytest.approx(0.03 * np.max(np.abs(coarse)))


def test_leaderboard_reports_vdv_and_peaks_on_event_scenarios(tmp_path: Path, capsys) -> None:
    suite = tmp_path / "tiny.yaml"
    suite.write_text(TINY_REALISTIC)
    out = tmp_path / "lb"
    code = main(["--suite", str(suite), "--policies", "passive,skyhook,lqr", "--out", str(out), "--no-plots",
                 "--no-progress"])  # fmt: skip
    assert code == 0, capsys.readouterr().err
    md = (out / "leaderboard.md").read_text()
    assert "VDV [m/s^1.75]" in md and "peak travel [mm]" in md
    rows = {r["policy"]: r for r in csv.DictReader((out / "leaderboard.csv").open())}
    doc = json.loads((out / "leaderboard.json").read_text())
    bump = [e for e in doc["episodes"] if e["policy"] == "skyhook" and e["scenario"] == "C-bump"]
    expected = np.mean([e["metrics"]["seat_acc_vdv"] for e in bump])  # means over the event scenario only
    assert float(rows["skyhook"]["events_seat_acc_vdv"]) == pytest.approx(expected, rel=1e-5)
    assert float(rows["skyhook"]["events_seat_acc_vdv"]) < float(rows["passive"]["events_seat_acc_vdv"])
    assert doc["units"]["seat_acc_vdv"] == "m/s^1.75"


def test_standard_leaderboard_has_no_event_columns(tmp_path: Path, capsys) -> None:
    suite = tmp_path / "plain.yaml"
    suite.write_text(TINY_REALISTIC.split("  - name: C-bump")[0] + "  - {name: C-plain, road_classes: C, speed: 15.0}\n"
                     "seeds: {public: [0]}\n")  # fmt: skip
    out = tmp_path / "lb"
    assert main(["--suite", str(suite), "--policies", "passive", "--out", str(out), "--no-plots", "--no-progress"]) == 0
    assert "VDV" not in (out / "leaderboard.md").read_text()
    assert "events_seat_acc_vdv" not in (out / "leaderboard.csv").read_text()


def test_a_bad_realistic_combination_fails_before_any_episode(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(TINY_REALISTIC.replace("observation: sensors", "observation: full_state"))
    out = tmp_path / "lb"
    assert main(["--suite", str(bad), "--policies", "passive", "--out", str(out), "--no-progress"]) == 2
    assert "sensor_noise" in capsys.readouterr().err and not out.exists()
