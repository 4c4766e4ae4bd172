"""Third-party RL clients drive the envs unmodified: TorchRL, MO-Gymnasium, Gymnasium wrappers,
and the example scripts (CleanRL-style PPO, TorchRL, MO-Gymnasium) run as written."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import halfcar_env  # noqa: F401
from halfcar_env.envs import UnknownOptionError

ROOT = Path(__file__).resolve().parents[1]
SHORT = {"road_classes": "C", "segment_length": 20.0}  # 81 steps per episode


def test_unknown_kwarg_is_the_type_error_python_raises() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as err:
        gym.make("HalfCarRoad-v0", frameskip=1)
    assert isinstance(err.value, ValueError) and isinstance(err.value, UnknownOptionError)
    assert "valid options are mode" in str(err.value)
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'"):
        gym.make_vec("HalfCarRoad-v0", num_envs=2, vectorization_mode="vector_entry_point", frameskip=1)


# ---------------------------------------------------------------- TorchRL

@pytest.mark.slow
def test_torchrl_gym_env_and_frame_skip() -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs import GymEnv
    from torchrl.envs.utils import check_env_specs

    env = GymEnv("HalfCarRoad-v0", **SHORT)
    check_env_specs(env)
    td = env.rollout(100, break_when_any_done=False)  # through an episode end
    assert td.batch_size == (100,) and td["next", "done"].any()
    assert np.isfinite(td["next", "reward"].numpy()).all()
    skip = GymEnv("HalfCarRoad-v0", frame_skip=2, **SHORT)
    assert skip.rollout(5).batch_size == (5,)


def test_torchrl_wraps_the_native_vector_env_through_autoresets() -> None:
    pytest.importorskip("torchrl")
    from torchrl.envs import GymWrapper
    from torchrl.envs.utils import check_env_specs

    venv = gym.make_vec("HalfCarRoad-v0", num_envs=4, vectorization_mode="vector_entry_point", **SHORT)
    env = GymWrapper(venv)
    check_env_specs(env)
    td = env.rollout(200, break_when_any_done=False)
    assert td.batch_size == (4, 200)
    assert int(td["next", "done"].sum()) >= 8  # two episode ends per env
    nxt = td["next"]
    for key in ("reward_seat_acc", "reward_vector", "road_seed", "state", "t"):
        assert key in nxt.keys(), key
    assert np.isfinite(nxt["observation"].numpy()).all()


# ---------------------------------------------------------------- MO-Gymnasium

def test_mo_gymnasium_make_and_wrappers() -> None:
    mo_gym = pytest.importorskip("mo_gymnasium")
    from mo_gymnasium.wrappers import LinearReward, MORecordEpisodeStatistics

    env = mo_gym.make("mo-halfcar-road-v0", **SHORT)
    assert env.unwrapped.reward_space.shape == (3,) and env.unwrapped.reward_dim == 3
    env.reset(seed=0)
    _, r, _, _, info = env.step(np.zeros(2, np.float32))
    assert r.shape == (3,) and r.dtype == np.float32 and (r <= 0).all()
    # each term is the paper's objective signal over its normaliser: O(1), comparable
    np.testing.assert_allclose(r, np.asarray(info["reward_vector"]) * [1.0, 4e4, 4e4], rtol=1e-6)
    assert isinstance(info["scalar_reward"], float)

    stats = LinearReward(MORecordEpisodeStatistics(mo_gym.make("mo-halfcar-road-v0", **SHORT), gamma=1.0),
                         weight=np.array([1.0, 0.5, 0.5]))  # fmt: skip
    stats.reset(seed=1)
    done, total = False, 0.0
    while not done:
        _, r, te, tr, info = stats.step(np.zeros(2, np.float32))
        total += float(r)
        done = te or tr
    ep = info["episode"]
    assert ep["l"] == 81 and ep["r"].shape == (3,)
    assert total == pytest.approx(float(ep["r"] @ [1.0, 0.5, 0.5]), rel=1e-5)
    # over an episode the vector return is -(f_i / scale_i)^2 times the steps (f: control-rate RMS)
    assert ep["r"][0] < 0 and ep["r"][1] < 0


def test_mo_sync_vector_env_and_design_variant() -> None:
    mo_gym = pytest.importorskip("mo_gymnasium")
    from mo_gymnasium.wrappers.vector import MORecordEpisodeStatistics, MOSyncVectorEnv

    venv = MORecordEpisodeStatistics(MOSyncVectorEnv([lambda: mo_gym.make("mo-halfcar-road-v0", **SHORT)] * 3),
                                     gamma=1.0)  # fmt: skip
    venv.reset(seed=0)
    episodes = []
    for _ in range(90):
        _, r, _, _, info = venv.step(venv.action_space.sample())
        assert r.shape == (3, 3) and np.isfinite(r).all()
        if "episode" in info:
            episodes.append(info["episode"]["r"][info["_episode"]])
    assert episodes and all(e.shape[1:] == (3,) and (e < 0).all() for e in episodes)
    design = mo_gym.make("mo-halfcar-design-v0")
    design.reset(seed=0)
    _, r, terminated, _, _ = design.step(np.zeros(6, np.float32))
    np.testing.assert_allclose(r, [-1.0, -1.0, -1.0], rtol=1e-12)  # the default design, normalised
    assert terminated


# ---------------------------------------------------------------- Gymnasium wrappers

def test_time_aware_observation_never_cuts_a_longer_road() -> None:
    env = gym.wrappers.TimeAwareObservation(gym.make("HalfCarRoad-v0", segment_length=200.0), normalize_time=True)
    assert env.spec.max_episode_steps == 2459 and gym.spec("HalfCarRoad-v0").max_episode_steps is None
    env.reset(seed=0)
    steps = 0
    while True:
        obs, _, terminated, truncated, _ = env.step(np.zeros(2, np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert steps == 2459 and obs[-1] == pytest.approx(1.0)  # ran to the road's end, time 1 there


# ---------------------------------------------------------------- examples

def _example(name: str, *args: str) -> str:
    res = subprocess.run([sys.executable, str(ROOT / "examples" / name), *args], capture_output=True, text=True,
                         timeout=900, cwd=ROOT)  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    return res.stdout


@pytest.mark.slow
def test_cleanrl_style_ppo_example_runs() -> None:
    pytest.importorskip("torch")
    out = _example("cleanrl_ppo_continuous.py", "--total-timesteps", "4096", "--num-steps", "512",
                   "--segment-length", "20")  # fmt: skip
    last = [ln for ln in out.splitlines() if ln.startswith("mean episodic return over the last")][-1]
    assert "last 10 episodes" in last and np.isfinite(float(last.rsplit(":", 1)[1]))


@pytest.mark.slow
def test_torchrl_example_runs() -> None:
    pytest.importorskip("torchrl")
    out = _example("torchrl_collector.py", "--frames", "4096", "--segment-length", "20")
    assert "batch 1: 2048 frames" in out and "episodes ended so far 16" in out


@pytest.mark.slow
def test_mo_gymnasium_example_runs() -> None:
    pytest.importorskip("mo_gymnasium")
    out = _example("mo_gymnasium_weights.py", "--timesteps", "1024", "--segment-length", "20")
    rows = [ln for ln in out.splitlines() if ln.startswith("(")]
    assert len(rows) == 3 and all("(245 steps)" in r for r in rows)
