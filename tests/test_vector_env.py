"""The native vector env and the SB3 adapter: same dynamics as the single env, bit for bit."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import halfcar_env as hc
from halfcar_env.envs.vector import HalfCarRoadVectorEnv

SHORT = {"road_classes": "AB", "segment_length": 10.0}  # 81 steps per episode
#: Every realistic-scenario option at once (issue 12): events, a speed profile, a randomised
#: nonlinear car, sensor noise, bias and delay.
REALISTIC = {
    "road_events": [{"kind": "bump", "height": 0.04, "length": 0.5, "position": 8.0},
                    {"kind": "pothole", "depth": 0.03, "length": 0.4, "position": 14.0}],
    "speed_profile": [(0.0, 15.0), (0.5, 25.0), (1.0, 20.0)],
    "randomize": {"m_s": (0.8, 1.3), "k_tf": (0.9, 1.1), "c_tr": (0.7, 1.3)},
    "params": {"tire_liftoff": True, "bump_stop_travel": 0.03, "bump_stop_stiffness": 1e5,
               "damper_rebound_ratio": 2.0, "spring_progressive": 2e6},
    "sensor_noise": 0.05, "sensor_bias": 0.02, "observation_delay": 2, "preview_distance": 2.0,
}  # fmt: skip


def make_vec(n: int, **kwargs) -> gym.vector.VectorEnv:
    return gym.make_vec("HalfCarRoad-v0", num_envs=n, vectorization_mode="vector_entry_point", **{**SHORT, **kwargs})


def test_make_vec_uses_the_native_vector_env() -> None:
    venv = make_vec(4)
    assert isinstance(venv.unwrapped, HalfCarRoadVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert venv.observation_space.shape == (4, 11) and venv.action_space.shape == (4, 2)
    obs, info = venv.reset(seed=0)
    assert obs.dtype == np.float32 and venv.observation_space.contains(obs)
    assert info["road_seed"].shape == (4,)


@pytest.mark.parametrize(
    "n, kwargs",
    [
        (3, {}),
        (3, {"actuator": "semi_active", "actuator_lag": 0.02, "actuator_delay": 1}),
        (70, {"observation": "full_state", "preview_distance": 1.5, "actuator_delay": 2}),  # > 64: parallel build
        (70, {"actuator": "semi_active", "terminate_on_limit": True, "travel_limit": 0.01}),
        (3, REALISTIC),
        (70, {**REALISTIC, "actuator": "semi_active"}),
    ],
)
def test_vector_env_equals_single_envs(n: int, kwargs: dict) -> None:
    """Sub-env i of a vector env seeded s == a single env seeded s + i, autoresets included."""
    venv = make_vec(n, **kwargs)
    lanes = [0, n // 2, n - 1]
    singles = {i: gym.make("HalfCarRoad-v0", **{**SHORT, **kwargs}) for i in lanes}
    obs, _ = venv.reset(seed=100)
    for i, env in singles.items():
        np.testing.assert_array_equal(env.reset(seed=100 + i)[0], obs[i])
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(200):  # two episode ends per env
        actions = rng.uniform(-1.5, 1.5, (n, 2)).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(actions)
        assert rew.dtype == np.float64 and term.dtype == np.bool_ and trunc.dtype == np.bool_
        for i, env in singles.items():
            o1, r1, te1, tr1, i1 = env.step(actions[i])
            assert (r1, te1, tr1) == (rew[i], term[i], trunc[i])
            step_info = info["final_info"] if te1 or tr1 else info  # Sync semantics: reset info on top
            np.testing.assert_array_equal(i1["state"], step_info["state"][i])
            np.testing.assert_array_equal(i1["reward_vector"], step_info["reward_vector"][i])
            assert i1["tire_liftoffs"] == step_info["tire_liftoffs"][i]
            if te1 or tr1:
                ends += 1
                np.testing.assert_array_equal(o1, info["final_obs"][i])
                assert info["_final_obs"][i] and info["final_info"]["_state"][i]
                o1, _ = env.reset()
            np.testing.assert_array_equal(o1, obs[i])
    assert ends >= len(lanes)


def assert_infos_equal(a: dict, b: dict, where: str = "info") -> None:
    """Same keys, and per key the same values, dtypes and shapes (recursively)."""
    assert set(a) == set(b), (where, sorted(set(a) ^ set(b)))
    for key in a:
        x, y = a[key], b[key]
        if isinstance(x, dict):
            assert_infos_equal(x, y, f"{where}[{key!r}]")
        elif isinstance(x, np.ndarray) and x.dtype == object:
            assert y.dtype == object and x.shape == y.shape, (where, key)
            for u, v in zip(x, y):
                assert (u is None and v is None) or np.array_equal(u, v), (where, key)
        else:
            x, y = np.asarray(x), np.asarray(y)
            assert x.dtype == y.dtype and x.shape == y.shape, (where, key, x.dtype, y.dtype, x.shape, y.shape)
            np.testing.assert_array_equal(x, y, err_msg=f"{where}[{key!r}]")


@pytest.mark.parametrize("autoreset", ["same_step", "next_step"])
@pytest.mark.parametrize("kwargs", [{}, {"actuator": "semi_active", "terminate_on_limit": True, "travel_limit": 0.01},
                                    {"mode": "design"}, REALISTIC])
def test_infos_match_sync_vector_env_key_for_key(autoreset: str, kwargs: dict) -> None:
    """Native vector env == Gymnasium's SyncVectorEnv of single envs: obs, rewards, flags and
    infos (masks, final_obs, final_info, reset infos on autoreset steps), in both modes."""
    n = 3
    native = make_vec(n, autoreset_mode=autoreset, **kwargs)
    sync = gym.make_vec("HalfCarRoad-v0", num_envs=n, vectorization_mode="sync",
                        vector_kwargs={"autoreset_mode": AutoresetMode[autoreset.upper()]}, **{**SHORT, **kwargs})  # fmt: skip
    (o1, i1), (o2, i2) = native.reset(seed=5), sync.reset(seed=5)
    np.testing.assert_array_equal(o1, o2)
    assert_infos_equal(i1, i2, "reset")
    rng = np.random.default_rng(3)
    ends = 0
    for k in range(3 if kwargs.get("mode") == "design" else 180):
        actions = rng.uniform(-1.2, 1.2, native.action_space.shape).astype(np.float32)
        r1, r2 = native.step(actions), sync.step(actions)
        for x, y in zip(r1[:4], r2[:4]):
            np.testing.assert_array_equal(x, y)
        assert_infos_equal(r1[4], r2[4], f"step {k}")
        ends += int((r1[2] | r1[3]).sum())
    assert ends >= n


def test_next_step_autoreset_and_vector_wrappers() -> None:
    venv = make_vec(5, autoreset_mode="next_step")
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    norm = gym.wrappers.vector.NormalizeObservation(gym.wrappers.vector.RecordEpisodeStatistics(venv))
    norm.reset(seed=0)
    done_prev = np.zeros(5, bool)
    episodes = 0
    for _ in range(170):
        obs, rew, term, trunc, info = norm.step(norm.action_space.sample())
        assert np.isfinite(obs).all()
        assert (rew[done_prev] == 0).all() and not (term | trunc)[done_prev].any()
        if "episode" in info:
            episodes += int(info["_episode"].sum())
            np.testing.assert_array_equal(info["episode"]["l"][info["_episode"]], 81)
        done_prev = term | trunc
    assert episodes == 10
    with pytest.raises(ValueError, match="autoreset_mode must be"):
        make_vec(2, autoreset_mode="sometimes")


def test_same_step_record_episode_statistics() -> None:
    venv = gym.wrappers.vector.RecordEpisodeStatistics(make_vec(3))
    venv.reset(seed=0)
    lengths = []
    for _ in range(162):
        *_, info = venv.step(venv.action_space.sample())
        if "episode" in info:
            lengths += list(info["episode"]["l"][info["_episode"]])
    assert lengths == [81] * 6


def test_fixed_road_is_shared_and_seeds_are_per_env() -> None:
    fixed = make_vec(40, road_seed=3).unwrapped
    fixed.reset(seed=0)
    assert fixed._batch.own.shape[0] == 0  # one float32 copy for all sub-envs, no per-env table
    assert (fixed.road_seeds == 3).all()
    varied = make_vec(4).unwrapped
    varied.reset(seed=[5, 6, 7, 8])
    seeds = varied.road_seeds.copy()
    assert len(set(seeds)) == 4
    single = gym.make("HalfCarRoad-v0", **SHORT)
    single.reset(seed=7)
    assert single.unwrapped.road_seed == seeds[2]


def test_vector_design_mode() -> None:
    venv = make_vec(6, mode="design")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (6, 3) and not obs.any()
    actions = np.random.default_rng(1).uniform(-1, 1, (6, 6)).astype(np.float32)
    obs, rew, term, trunc, info = venv.step(actions)
    assert term.all() and not trunc.any() and not obs.any()  # SAME_STEP: already reset
    u = venv.unwrapped
    road = u._roads[0]
    ref = hc.evaluate_designs(hc.design_from_unit(actions), road, u.speed, u.dt, u.params)
    np.testing.assert_array_equal(info["final_info"]["objectives"], ref)  # SAME_STEP: the step's info
    single = gym.make("HalfCarRoad-v0", mode="design", **SHORT)
    single.reset(seed=0)
    for i in range(6):
        o1, r1, *_ = single.step(actions[i])
        np.testing.assert_array_equal(o1, info["final_obs"][i])
        assert r1 == pytest.approx(rew[i], rel=1e-14)
    np.testing.assert_array_equal(u.evaluate(hc.design_from_unit(actions)), ref)


def test_bad_actions_and_seeds() -> None:
    venv = make_vec(3)
    venv.reset(seed=0)
    for bad in (np.zeros((3, 3)), np.zeros(2), np.array([[0, 0], [np.nan, 0], [0, 0]])):
        with pytest.raises(ValueError):
            venv.step(bad)
    with pytest.raises(ValueError, match="seed must be"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match="num_envs"):
        HalfCarRoadVectorEnv(num_envs=0)


def test_clipping_and_fresh_arrays() -> None:
    a, b = make_vec(2), make_vec(2)
    oa, _ = a.reset(seed=0)
    b.reset(seed=0)
    big = np.array([[4.0, -4.0], [0.5, 9.0]], np.float32)
    sa, sb = a.step(big), b.step(np.clip(big, -1, 1))
    np.testing.assert_array_equal(sa[0], sb[0])
    np.testing.assert_array_equal(sa[1], sb[1])
    assert not np.shares_memory(sa[0], oa)
    assert not np.shares_memory(a.step(big)[0], sa[0])


def test_pickle_vector_env() -> None:
    venv = make_vec(3, actuator_delay=1).unwrapped
    venv.reset(seed=2)
    for _ in range(5):
        venv.step(np.full((3, 2), 0.3))
    clone = pickle.loads(pickle.dumps(venv))
    for _ in range(100):
        x, y = venv.step(np.full((3, 2), -0.2)), clone.step(np.full((3, 2), -0.2))
        np.testing.assert_array_equal(x[0], y[0])
        np.testing.assert_array_equal(x[1], y[1])


def test_vector_render() -> None:
    venv = make_vec(2, render_mode="rgb_array")
    venv.reset(seed=0)
    frames = venv.render()
    assert len(frames) == 2 and frames[0].shape == (240, 480, 3) and frames[0].dtype == np.uint8


# ---------------------------------------------------------------------- SB3 adapter


def test_sb3_adapter_conventions() -> None:
    from stable_baselines3.common.vec_env import VecEnv

    from halfcar_env.sb3 import make_sb3_vec_env

    venv = make_sb3_vec_env(3, **SHORT)
    assert isinstance(venv, VecEnv) and venv.num_envs == 3
    venv.seed(4)
    obs = venv.reset()
    assert obs.shape == (3, 11)
    ref = gym.make("HalfCarRoad-v0", **SHORT)
    np.testing.assert_array_equal(ref.reset(seed=5)[0], obs[1])  # SB3 seeds env i with seed + i
    for _ in range(81):
        obs, rew, dones, infos = venv.step(np.zeros((3, 2), np.float32))
        assert rew.dtype == np.float32 and dones.dtype == np.bool_ and len(infos) == 3
    assert dones.all()
    assert all(info["TimeLimit.truncated"] for info in infos)
    assert infos[0]["terminal_observation"].shape == (11,)
    assert not np.array_equal(infos[0]["terminal_observation"], obs[0])
    assert venv.get_attr("dt") == [0.001] * 3
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 3
    with pytest.raises(ValueError, match="SAME_STEP"):
        from halfcar_env.sb3 import SB3VecEnv

        SB3VecEnv(make_vec(2, autoreset_mode="next_step"))


def test_sb3_ppo_on_vector_env() -> None:
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from halfcar_env.sb3 import make_sb3_vec_env

    venv = VecMonitor(make_sb3_vec_env(8, **SHORT))
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)
        model = PPO("MlpPolicy", venv, n_steps=32, batch_size=64, n_epochs=2, seed=0, device="cpu", verbose=0)
        model.learn(total_timesteps=512)
    assert model.num_timesteps >= 512


def test_reset_options_do_not_disturb_the_shared_road() -> None:
    """A fixed-road vector env pinned to another speed, then autoreset at the default one."""
    venv = make_vec(2, road_seed=1).unwrapped
    venv.reset(seed=0, options={"speed": 12.2})  # 161 steps at 12.2 m/s, 81 at 24.4
    ref = gym.make("HalfCarRoad-v0", road_seed=1, **SHORT)
    ref.reset(seed=0, options={"speed": 12.2})
    for _ in range(161):
        obs, *_ = venv.step(np.zeros((2, 2)))
        o1, _, _, tr, _ = ref.step(np.zeros(2))
        np.testing.assert_array_equal(obs[0], o1 if not tr else ref.reset()[0])
