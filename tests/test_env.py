"""HalfCarRoad-v0, the single env: Gymnasium/SB3 conventions, modes, options, bad input."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import halfcar_env as hc
from halfcar_env.envs.single import HalfCarRoadEnv
from halfcar_env.kernels.layout import SENSOR_NAMES

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"road_classes": "AB", "segment_length": 10.0}  # 20 m: 81 steps at 24.4 m/s
MODES = {
    "active": {},
    "semi_active": {"actuator": "semi_active"},
    "full_state": {"observation": "full_state"},
    "preview": {"preview_distance": 2.0, "preview_points": 5},
    "lag_delay": {"actuator": "semi_active", "actuator_lag": 0.02, "actuator_delay": 2},
    "design": {"mode": "design"},
    # every realistic-scenario option at once (issue 12)
    "realistic": {"road_events": [{"kind": "bump", "height": 0.05, "length": 0.5, "position": 12.0}],
                  "speed_profile": [(0.0, 15.0), (5.0, 28.0)], "randomize": {"m_s": (0.8, 1.2), "k_tf": (0.9, 1.1)},
                  "params": {"tire_liftoff": True, "bump_stop_travel": 0.05, "bump_stop_stiffness": 2e5,
                             "damper_rebound_ratio": 2.0},
                  "sensor_noise": 0.05, "sensor_bias": 0.02, "observation_delay": 1, "preview_distance": 2.0},
}


def make(**kwargs) -> gym.Env:
    return gym.make("HalfCarRoad-v0", **{**SHORT, **kwargs})


def rollout(env: gym.Env, seed: int, n: int, actions: np.ndarray | None = None) -> list:
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    rng = np.random.default_rng(seed)
    for k in range(n):
        a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32) if actions is None else actions[k]
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


def assert_same(a, b) -> None:
    assert gym.utils.env_checker.data_equivalence(a, b, exact=True)


# ---------------------------------------------------------------------- API checks


@pytest.mark.parametrize("mode", MODES)
def test_gymnasium_check_env_no_warnings(mode: str) -> None:
    env = make(**MODES[mode], render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)


@pytest.mark.parametrize("mode", MODES)
def test_sb3_check_env_no_warnings(mode: str) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = make(**MODES[mode])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env.unwrapped, warn=True)


@pytest.mark.slow
def test_registration_and_make_without_import() -> None:
    code = "import gymnasium as gym; e = gym.make('halfcar_env:HalfCarRoad-v0'); print(type(e.unwrapped).__name__)"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "HalfCarRoadEnv"
    spec = gym.spec("HalfCarRoad-v0")
    assert spec.entry_point == "halfcar_env.envs.single:HalfCarRoadEnv"
    assert spec.vector_entry_point == "halfcar_env.envs.vector:HalfCarRoadVectorEnv"
    assert spec.max_episode_steps is None
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hc.register_envs()  # idempotent: no "overriding environment" warning


@pytest.mark.parametrize("mode", MODES)
def test_step_types_and_fresh_observations(mode: str) -> None:
    env = make(**MODES[mode])
    obs0, info = env.reset(seed=1)
    assert obs0.dtype == np.float32 and obs0.shape == env.observation_space.shape
    seen = [obs0]
    for _ in range(3):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert type(reward) is float
        assert type(terminated) is bool and type(truncated) is bool
        assert obs.dtype == np.float32 and env.observation_space.contains(obs)
        assert not any(np.shares_memory(obs, o) for o in seen)
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            assert not any(np.shares_memory(obs, o) for o in seen)
            seen.append(obs)


def test_info_contents_control() -> None:
    env = make(actuator_lag=0.01)
    _, info = env.reset(seed=0)
    assert set(info) >= {"state", "t", "road_seed"}
    _, reward, _, _, info = env.step(np.array([0.5, -0.5], np.float32))
    terms = ("reward_seat_acc", "reward_tire_front", "reward_tire_rear", "reward_effort")
    assert set(info) >= {*terms, "reward_vector", "state", "travel_limit_hits", "tire_liftoffs",
                         "actuator_force", "actuator_power", "damping", "t", "road_seed"}  # fmt: skip
    assert set(info) >= {"state", "t", "road_seed"}  # every reset-info key is a step-info key too
    np.testing.assert_allclose(sum(info[k] for k in terms), reward, rtol=1e-12)
    assert info["reward_vector"].shape == (3,) and (info["reward_vector"] <= 0).all()
    assert info["state"].shape == (10,) and info["state"].dtype == np.float64
    # lag 10 ms, 10 substeps of 1 ms: the force reached 1 - e^-1 of the command
    np.testing.assert_allclose(info["actuator_force"], np.array([1500.0, -1500.0]) * (1 - np.exp(-1.0)), rtol=1e-9)
    assert info["t"] == pytest.approx(0.01)
    assert isinstance(info["travel_limit_hits"], int) and isinstance(info["tire_liftoffs"], int)


def test_reward_formula_and_weights() -> None:
    env = make(reward_weights={"seat_acc": 2.0, "tire_front": 0.0, "tire_rear": 1.0, "effort": 0.5})
    env.reset(seed=0)
    _, reward, _, _, info = env.step(np.array([0.2, 0.0], np.float32))
    acc2, ef2, er2 = -info["reward_vector"]
    effort = 0.5 * float(np.float32(0.2)) ** 2  # lag 0: the applied force is the command all interval
    expected = -(2.0 * acc2 + 0.0 * ef2 / 0.005**2 + 1.0 * er2 / 0.005**2 + 0.5 * effort)
    assert reward == pytest.approx(expected, rel=1e-12)
    assert env.unwrapped.reward_weights == {"seat_acc": 2.0, "tire_front": 0.0, "tire_rear": 1.0, "effort": 0.5}


def test_passive_episode_reward_near_minus_one_on_paper_road() -> None:
    env = gym.make("HalfCarRoad-v0")
    env.reset(seed=0)
    total, n, done = 0.0, 0, False
    while not done:
        _, r, te, tr, _ = env.step(np.zeros(2, np.float32))
        total, n, done = total + r, n + 1, te or tr
    assert n == 1229  # (12 296 samples - 1) // 10 substeps
    assert -1.5 < total / n < -0.6


# ---------------------------------------------------------------------- determinism, pickling


@pytest.mark.parametrize("mode", ["active", "lag_delay", "preview", "design"])
def test_same_seed_same_rollout(mode: str) -> None:
    n = 10 if mode == "design" else 100  # a design step simulates the whole road
    a = rollout(make(**MODES[mode]), seed=7, n=n)
    b = rollout(make(**MODES[mode]), seed=7, n=n)
    assert_same(a, b)
    c = rollout(make(**MODES[mode]), seed=8, n=5)
    if mode != "design":  # design mode keeps its road (road_seed=0) whatever the seed
        assert not np.array_equal(a[1][0], c[1][0])


def test_new_road_every_reset_unless_fixed() -> None:
    env = make()
    env.reset(seed=0)
    s1 = env.unwrapped.road_seed
    env.reset()
    assert env.unwrapped.road_seed != s1
    fixed = make(road_seed=5)
    fixed.reset(seed=0)
    r1 = fixed.unwrapped.road
    fixed.reset(seed=1)
    assert fixed.unwrapped.road is r1 and fixed.unwrapped.road_seed == 5
    with pytest.raises(ValueError, match="road_seed fixes the road"):
        make(road_seed=5, vary_road=True)


def test_steps_build_no_road_objects(monkeypatch: pytest.MonkeyPatch) -> None:
    """An episode's ISO road is synthesised once, into the lane table at reset: stepping must
    not synthesise it again as a Road (it did on every episode's first step, ~1 ms); the Road
    is built only when asked for (env.road, rendering)."""
    env = make(segment_length=20.0)
    env.reset(seed=0)
    built = []
    original = hc.Road.iso8608
    monkeypatch.setattr(hc.Road, "iso8608", classmethod(lambda cls, *a, **k: built.append(a) or original(*a, **k)))
    for _ in range(3):
        env.reset()
        for _ in range(5):
            env.step(np.zeros(2, np.float32))
    assert built == []
    assert env.unwrapped.road is not None and len(built) == 1


@pytest.mark.parametrize("wrapped", [False, True])
@pytest.mark.parametrize("kwargs", [{"actuator": "semi_active", "actuator_lag": 0.01, "actuator_delay": 1,
                                     "preview_distance": 1.0}, MODES["realistic"]])
def test_pickle_round_trip(wrapped: bool, kwargs: dict) -> None:
    env = make(**kwargs)
    env = env if wrapped else env.unwrapped
    env.reset(seed=3)
    for _ in range(10):
        env.step(np.array([0.3, -0.1], np.float32))
    clone = pickle.loads(pickle.dumps(env))
    acts = np.random.default_rng(0).uniform(-1, 1, (120, 2)).astype(np.float32)
    assert_same(rollout_from(env, acts), rollout_from(clone, acts))


def rollout_from(env: gym.Env, actions: np.ndarray) -> list:
    out = []
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    return out


# ---------------------------------------------------------------------- actions


def test_out_of_bound_actions_are_clipped() -> None:
    for kw in (MODES["active"], MODES["semi_active"], MODES["design"]):
        env1, env2 = make(**kw), make(**kw)
        env1.reset(seed=0)
        env2.reset(seed=0)
        n = env1.action_space.shape[0]
        big = np.array([5.0, -7.0, 3.0, -2.0, 9.0, -9.0][:n], np.float32)
        assert_same(env1.step(big), env2.step(np.clip(big, -1, 1)))


@pytest.mark.parametrize("bad", [np.array([np.nan, 0.0]), np.array([0.0, np.inf]), np.zeros(3), np.zeros((1, 2)),
                                 [0.0], "ab", None, np.array([-np.inf, 1.0], np.float32)])  # fmt: skip
def test_bad_actions_raise_and_leave_state_unchanged(bad) -> None:
    env, ref = make(), make()
    env.reset(seed=0)
    ref.reset(seed=0)
    with pytest.raises(ValueError):
        env.step(bad)
    assert_same(env.step(np.array([0.1, 0.2], np.float32)), ref.step(np.array([0.1, 0.2], np.float32)))


def test_design_mode_bad_action() -> None:
    env = make(mode="design")
    env.reset(seed=0)
    for bad in (np.full(6, np.nan), np.zeros(2)):
        with pytest.raises(ValueError):
            env.step(bad)


def test_python_list_and_float64_actions() -> None:
    env1, env2 = make(), make()
    env1.reset(seed=0)
    env2.reset(seed=0)
    assert_same(env1.step([0.25, -0.5]), env2.step(np.array([0.25, -0.5], np.float32)))


# ---------------------------------------------------------------------- options


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"foo": 1}, "unknown option.*'foo'.*valid options are mode"),
        ({"mode": "train"}, "mode must be one of 'control', 'design'"),
        ({"actuator": "magnetic"}, "actuator must be one of 'active', 'semi_active'"),
        ({"observation": "pixels"}, "observation must be one of"),
        ({"control_dt": 0.0105}, "integer multiple"),
        ({"dt": -1e-3}, r"dt must be a finite number in \[1e-06, 0.1\] s"),
        ({"max_force": 0.0}, r"max_force must be a finite number in \[0.001, 100000\] N"),
        ({"c_min": 900.0, "c_max": 800.0}, "c_max .* must be greater than c_min"),
        ({"actuator_lag": -0.1}, r"actuator_lag must be a finite number in \[0, 10\] s"),
        ({"actuator_delay": 1.5}, "actuator_delay must be an int >= 0 and <= 1000"),
        ({"preview_points": 0}, "preview_points must be an int >= 1 and <= 1000"),
        ({"passive_design": [1.0, 2.0]}, "passive_design"),
        ({"road_classes": "AZ"}, "road_classes must be a non-empty string"),
        ({"segment_length": [10.0]}, "segment_length has 1 entries"),
        ({"speed": float("nan")}, r"speed must be a finite number in \[0.1, 100\] m/s"),
        ({"speed": 60.0, "dt": 0.005}, "dt/speed"),
        ({"road_seed": -1}, "road_seed must be None or an int"),
        ({"reward_weights": {"comfort": 1.0}}, "unknown reward_weights key"),
        ({"reward_weights": {"seat_acc": -1.0}}, r"must be a finite number in \[0, 1e\+06\]"),
        ({"travel_limit": 0.0}, "travel_limit must be"),
        ({"terminate_on_limit": "yes"}, "terminate_on_limit must be True or False"),
        ({"params": {"mass": 1.0}}, "unknown VehicleParams field"),
        ({"params": 3}, "params must be a halfcar_env.VehicleParams or a dict"),
        ({"params": {"m_s": -1.0}}, "VehicleParams.m_s must be"),
        ({"render_mode": "human"}, "render_mode must be one of None, 'rgb_array'"),
    ],
)
def test_bad_kwargs_raise_value_error(kwargs, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        HalfCarRoadEnv(**kwargs)  # what gym.make calls (it diverts render_mode="human" first)
    if "render_mode" not in kwargs:
        with pytest.raises(ValueError, match=match):
            gym.make("HalfCarRoad-v0", **kwargs)


def test_attributes() -> None:
    params = hc.VehicleParams(m_s=1800.0)
    env = make(control_dt=0.005, dt=0.0005, params=params, speed=20.0)
    env.reset(seed=0)
    u = env.unwrapped
    assert (u.dt, u.control_dt, u.speed, u.params) == (0.0005, 0.005, 20.0, params)
    assert isinstance(u.road, hc.Road) and u.road.length == pytest.approx(20.0)
    np.testing.assert_array_equal(u.passive_design, hc.DEFAULT_DESIGN)
    names, scales = u.observation_names, u.observation_scales
    assert names[:3] == ("seat_acc", "body_acc_front", "body_acc_rear") and len(scales) == len(names)


def test_reset_options() -> None:
    env = make()
    env.reset(seed=0, options={"seed": 11})
    road11 = env.unwrapped.road
    assert env.unwrapped.road_seed == 11
    env.reset(options={"seed": 11})
    np.testing.assert_array_equal(env.unwrapped.road.y_nodes, road11.y_nodes)
    env.reset(options={"road_classes": "C", "segment_length": 5.0, "speed": 10.0})
    u = env.unwrapped
    assert u.road.length == pytest.approx(5.0) and u.speed == 10.0
    steps = 0
    while True:
        steps += 1
        if any(env.step(np.zeros(2, np.float32))[2:4]):
            break
    assert steps == (int(5.0 / 10.0 / 1e-3 + 1e-9)) // 10  # 50 steps at 10 m/s
    env.reset()  # options last one episode
    assert env.unwrapped.speed == 24.4 and env.unwrapped.road.length == pytest.approx(20.0)
    measured = hc.Road.from_samples(np.linspace(0, 8, 50), 0.01 * np.sin(np.linspace(0, 8, 50)))
    env.reset(options={"road": measured})
    assert env.unwrapped.road is measured and env.unwrapped.road_seed is None
    for bad, match in [({"colour": 1}, "unknown reset option"), ({"road": 3}, "must be a halfcar_env.Road"),
                       ({"road": measured, "seed": 1}, "cannot be combined"), ({"speed": 0}, "speed")]:  # fmt: skip
        with pytest.raises(ValueError, match=match):
            env.reset(options=bad)


def test_terminate_on_limit() -> None:
    env = make(travel_limit=0.002, terminate_on_limit=True)
    env.reset(seed=0)
    for _ in range(80):
        _, _, terminated, truncated, info = env.step(np.array([1.0, 1.0], np.float32))
        if terminated:
            break
    assert terminated and not truncated and info["travel_limit_hits"] > 0
    free = make(travel_limit=0.002)
    free.reset(seed=0)
    flags = [free.step(np.array([1.0, 1.0], np.float32))[2] for _ in range(20)]
    assert not any(flags)


# ---------------------------------------------------------------------- design mode


def test_design_mode_objectives_identical_to_evaluate_designs() -> None:
    env = gym.make("HalfCarRoad-v0", mode="design")
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, np.zeros(3, np.float32))
    u = env.unwrapped
    assert u.road_seed == 0
    a = np.array([0.5, -0.2, 0.1, 0.9, -1.0, 0.0], np.float32)
    obs, reward, terminated, truncated, info = env.step(a)
    assert terminated and not truncated
    np.testing.assert_array_equal(info["design"], hc.design_from_unit(a))
    ref = hc.evaluate_designs(info["design"], u.road, u.speed, u.dt, u.params)[0]
    np.testing.assert_array_equal(info["objectives"], ref)
    base = hc.evaluate_designs(hc.DEFAULT_DESIGN, u.road, u.speed, u.dt, u.params)[0]
    np.testing.assert_allclose(obs, (ref / base).astype(np.float32))
    assert reward == pytest.approx(-(1.0 * ref[0] / base[0] + 0.5 * ref[1] / base[1] + 0.5 * ref[2] / base[2]) / 2.0)
    _, r0, *_ = env.step(np.zeros(6, np.float32))
    assert r0 == pytest.approx(-1.0)


def test_design_mode_batched_evaluate() -> None:
    env = gym.make("HalfCarRoad-v0", mode="design", road_classes="C", segment_length=30.0)
    env.reset(seed=0)
    u = env.unwrapped
    X = hc.design_from_unit(np.random.default_rng(0).uniform(-1, 1, (17, 6)))
    np.testing.assert_array_equal(u.evaluate(X), hc.evaluate_designs(X, u.road, u.speed, u.dt, u.params))
    varied = gym.make("HalfCarRoad-v0", mode="design", vary_road=True, **SHORT)
    varied.reset(seed=0)
    s0 = varied.unwrapped.road_seed
    varied.reset()
    assert varied.unwrapped.road_seed != s0


# ---------------------------------------------------------------------- render, wrappers, training


def test_render_rgb_array() -> None:
    env = make(render_mode="rgb_array")
    env.reset(seed=0)
    f0 = env.render()
    for _ in range(30):
        env.step(np.array([1.0, -1.0], np.float32))
    f1 = env.render()
    assert f0.shape == f1.shape == (240, 480, 3) and f0.dtype == np.uint8
    assert not np.array_equal(f0, f1)
    assert make(mode="design", render_mode="rgb_array").unwrapped.render().shape == (240, 480, 3)


def test_record_episode_statistics_and_normalize_observation() -> None:
    env = gym.wrappers.NormalizeObservation(gym.wrappers.RecordEpisodeStatistics(make()))
    env.reset(seed=0)
    lengths = []
    for _ in range(200):
        obs, _, te, tr, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all()
        if te or tr:
            lengths.append(info["episode"]["l"])
            env.reset()
    assert lengths and lengths[0] == 81


def test_sb3_ppo_smoke_training() -> None:
    from stable_baselines3 import PPO

    env = make()
    model = PPO("MlpPolicy", env, n_steps=128, batch_size=64, n_epochs=2, seed=0, verbose=0, device="cpu")
    model.learn(total_timesteps=256)
    action, _ = model.predict(env.reset(seed=0)[0], deterministic=True)
    assert env.action_space.contains(action)


@pytest.mark.slow
def test_rl_zoo3_train_starts(tmp_path: Path) -> None:
    """The documented command (rl-zoo3's default PPO settings) trains ~2k steps, ~6 s."""
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "HalfCarRoad-v0",
           "--gym-packages", "halfcar_env", "-n", "256", "-f", str(tmp_path / "logs"),
           "--seed", "0", "--device", "cpu", "--eval-freq", "-1"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=240, env=env)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    assert "total_timesteps" in res.stdout
    assert list((tmp_path / "logs" / "ppo").glob("HalfCarRoad-v0_*"))


def test_env_class_docstring_documents_every_entry() -> None:
    doc = HalfCarRoadEnv.__doc__
    for section in ("## Description", "## Action Space", "## Observation Space", "## Rewards", "## Episode End",
                    "## Arguments", "## Version History"):  # fmt: skip
        assert section in doc
    for name in SENSOR_NAMES:
        assert f"| {name} |" in doc
    for kw in ("mode", "actuator", "observation", "preview_distance", "control_dt", "max_force", "actuator_lag",
               "actuator_delay", "passive_design", "road_classes", "segment_length", "road_seed", "vary_road",
               "reward_weights", "travel_limit", "terminate_on_limit", "params", "render_mode"):  # fmt: skip
        assert f"| {kw}" in doc
