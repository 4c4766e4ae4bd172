"""Training CLI: a small PPO model is trained, saved with its statistics, loaded and scored."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from baselines import train
from baselines.evaluate import compatibility
from baselines.leaderboard import main as leaderboard
from baselines.policies import LearnedPolicy, PolicyError, make_policy
from baselines.suites import load_suite

SMALL_PPO = """\
HalfCarRoad-v0:
  n_envs: 2
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 64
  batch_size: 64
  n_epochs: 2
  learning_rate: !!float 3e-4
  policy_kwargs: "dict(log_std_init=-1.5, net_arch=dict(pi=[16], vf=[16]))"
"""

TINY = """\
suite: tiny
version: 1
defaults: {segment_length: 40.0, observation: sensors}
scenarios:
  - {name: C-20, road_classes: C, speed: 20.0, actuator: active}
  - {name: C-20-semi, road_classes: C, speed: 20.0, actuator: semi_active}
seeds: {public: [0, 1]}
"""


@pytest.fixture(scope="module")
def ppo_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("ppo")
    hp = d / "hp.yml"
    hp.write_text(SMALL_PPO)
    code = train.main(["--algo", "ppo", "--timesteps", "256", "--seed", "1", "--out", str(d / "run"),
                       "--hyperparams", str(hp), "--no-progress",
                       "--env-kwargs", "road_classes=C", "segment_length=30.0"])  # fmt: skip
    assert code == 0
    return d / "run"


@pytest.fixture(scope="module")
def ppo_seed2(ppo_dir: Path) -> Path:
    """A second training seed next to ``ppo_dir`` (run1 is seed 1, run2 seed 2)."""
    hp = ppo_dir.parent / "hp.yml"
    code = train.main(["--algo", "ppo", "--timesteps", "256", "--seed", "2", "--out", str(ppo_dir.parent / "run2"),
                       "--hyperparams", str(hp), "--no-progress",
                       "--env-kwargs", "road_classes=C", "segment_length=30.0"])  # fmt: skip
    assert code == 0
    return ppo_dir.parent / "run2"


def test_training_seeds_are_one_row(ppo_dir: Path, ppo_seed2: Path, tmp_path: Path) -> None:
    """``ppo:DIR/run*`` expands to the training seeds: every seed drives every episode, one row."""
    suite = tmp_path / "tiny.yaml"
    suite.write_text(TINY)
    out = tmp_path / "lb"
    spec = f"ppo:{ppo_dir.parent}/run*"
    code = leaderboard(["--suite", str(suite), "--policies", f"{spec},ppo:{ppo_dir}", "--out", str(out),
                        "--no-progress", "--no-plots"])  # fmt: skip
    assert code == 0
    rows = {r["policy"]: r for r in csv.DictReader((out / "leaderboard.csv").open())}
    group = rows[spec]
    assert rows[f"ppo:{ppo_dir}"]["n_episodes"] == "2"
    assert group["train_seeds"] == "1 2" and group["n_episodes"] == "4"  # 2 roads x 2 seeds
    doc = json.loads((out / "leaderboard.json").read_text())
    mine = [e for e in doc["episodes"] if e["policy"] == spec and e["metrics"]]
    assert sorted((e["train_seed"], e["seed"]) for e in mine) == [(1, 0), (1, 1), (2, 0), (2, 1)]
    # the seed-1 member drives exactly like the single seed-1 model
    solo = {e["seed"]: e["metrics"] for e in doc["episodes"] if e["policy"] == f"ppo:{ppo_dir}" and e["metrics"]}
    assert all(e["metrics"] == solo[e["seed"]] for e in mine if e["train_seed"] == 1)
    assert "seeds 1, 2" in next(p["description"] for p in doc["policies"] if p["policy"] == spec)
    with pytest.raises(PolicyError, match="no training runs match"):
        make_policy(f"ppo:{tmp_path}/nothing*")


def test_training_saves_model_statistics_and_config(ppo_dir: Path) -> None:
    for name in ("model.zip", "vecnormalize.pkl", "config.json"):
        assert (ppo_dir / name).stat().st_size > 0
    cfg = json.loads((ppo_dir / "config.json").read_text())
    assert cfg["algo"] == "ppo" and cfg["timesteps"] == 256 and cfg["seed"] == 1
    assert cfg["env_kwargs"] == {"road_classes": "C", "segment_length": 30.0}
    assert cfg["versions"]["halfcar_env"]
    assert not list(ppo_dir.glob(".train-*"))  # no temporaries left behind


def test_learned_policy_uses_saved_normalisation(ppo_dir: Path) -> None:
    pol = make_policy(f"ppo:{ppo_dir}")
    assert isinstance(pol, LearnedPolicy) and pol.obs_rms is not None
    mean, var, clip, eps = pol.obs_rms
    assert mean.shape == (11,) and np.all(var > 0)  # 256 steps of sensor statistics
    x = mean + np.sqrt(var + eps)  # one standard deviation above the mean -> 1
    np.testing.assert_allclose(pol.normalise(x), 1.0, rtol=1e-5)
    a = pol.act(np.zeros(11, np.float32), {})
    assert a.shape == (2,) and a.dtype == np.float32 and np.all(np.abs(a) <= 1)


def test_small_ppo_model_is_scored(ppo_dir: Path, tmp_path: Path) -> None:
    suite = tmp_path / "tiny.yaml"
    suite.write_text(TINY)
    out = tmp_path / "lb"
    code = leaderboard(["--suite", str(suite), "--policies", f"passive,skyhook,ppo:{ppo_dir}", "--out", str(out),
                        "--no-progress", "--no-plots"])  # fmt: skip
    assert code == 0
    rows = {r["policy"]: r for r in csv.DictReader((out / "leaderboard.csv").open())}
    ppo = rows[f"ppo:{ppo_dir}"]
    # trained on the active actuator: it drives the active scenario only
    assert ppo["n_episodes"] == "2" and rows["skyhook"]["n_episodes"] == "4"
    assert math.isfinite(float(ppo["score"])) and float(ppo["seat_acc_rms"]) > 0
    assert "C-20-semi" in (out / "leaderboard.md").read_text().split("Not run")[1]


def test_learned_policy_compatibility(ppo_dir: Path) -> None:
    pol = make_policy(f"ppo:{ppo_dir}")
    sc = {s.name: s for s in load_suite("standard").scenarios}
    assert compatibility(pol, sc["C-20-active"]) is None
    assert "actuator" in compatibility(pol, sc["C-20-semi"])


def test_hyperparameter_files_parse() -> None:
    for algo in train.ALGOS:
        hp, path = train.load_hyperparams(algo)
        assert Path(path).name == f"{algo}.yml" and "policy" in hp
        kwargs = train._algo_kwargs(algo, hp, 2)
        assert isinstance(kwargs.get("policy_kwargs", {}), dict)
    assert train._safe_literal("dict(a=1, b=dict(c=[1, -2]))") == {"a": 1, "b": {"c": [1, -2]}}
    with pytest.raises(ValueError, match="unsupported"):
        train._safe_literal("__import__('os').system('true')")


def test_env_kwargs_parsing() -> None:
    kw = train.parse_env_kwargs(["actuator=semi_active", "speed=20", "preview_distance=2.5", "road_classes=ABC"])
    assert kw == {"actuator": "semi_active", "speed": 20, "preview_distance": 2.5, "road_classes": "ABC"}
    with pytest.raises(ValueError, match="key=value"):
        train.parse_env_kwargs(["speed"])


def test_train_cli_rejects_bad_input(tmp_path: Path, capsys) -> None:
    assert train.main(["--algo", "ppo", "--out", str(tmp_path), "--hyperparams", str(tmp_path / "no.yml")]) == 2
    assert "cannot read hyperparameter file" in capsys.readouterr().err
    assert _exit_status(["--algo", "ppo", "--out", str(tmp_path), "--timesteps", "0"]) == 2
    assert "--timesteps" in capsys.readouterr().err


def _exit_status(argv: list[str]) -> int:
    """What ``python -m baselines.train ARGV`` exits with (argparse errors raise SystemExit)."""
    try:
        return train.main(argv)
    except SystemExit as exc:
        return int(exc.code or 0)


@pytest.fixture(scope="module")
def zoo_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """README's rl-zoo3 command (our hyperparameters, VecNormalize), a tiny budget."""
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    tmp = tmp_path_factory.mktemp("zoo")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "HalfCarRoad-v0", "--gym-packages",
           "halfcar_env", "-n", "1024", "-conf", str(root / "baselines" / "hyperparams" / "ppo.yml"), "-f",
           str(tmp / "logs"), "--seed", "0", "--device", "cpu", "--eval-freq", "-1",
           "--env-kwargs", "segment_length:20.0"]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(root)})  # fmt: skip
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]
    (run,) = (tmp / "logs" / "ppo").glob("HalfCarRoad-v0_*")
    return run


@pytest.mark.slow
def test_zoo_run_is_scored_with_its_normalisation(zoo_run: Path) -> None:
    policy = LearnedPolicy("ppo", zoo_run)
    assert policy.obs_rms is not None  # found under HalfCarRoad-v0/vecnormalize.pkl
    assert policy.train_env_kwargs == {"segment_length": 20.0}
    same = LearnedPolicy("ppo", zoo_run / "HalfCarRoad-v0.zip")
    np.testing.assert_array_equal(same.obs_rms[0], policy.obs_rms[0])


@pytest.mark.slow
def test_zoo_run_without_its_statistics_is_refused(zoo_run: Path, tmp_path: Path) -> None:
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(zoo_run, copy)
    (copy / "HalfCarRoad-v0" / "vecnormalize.pkl").unlink()
    with pytest.raises(PolicyError, match="trained with VecNormalize, but its statistics .* are missing"):
        make_policy(f"ppo:{copy}")


@pytest.mark.slow
def test_zoo_enjoy_runs(zoo_run: Path) -> None:
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    cmd = [sys.executable, "-m", "rl_zoo3.enjoy", "--algo", "ppo", "--env", "HalfCarRoad-v0", "--gym-packages",
           "halfcar_env", "-f", str(zoo_run.parent.parent), "-n", "100", "--no-render", "--device", "cpu",
           "--env-kwargs", "segment_length:20.0"]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=zoo_run.parent.parent.parent, timeout=600,
                         env={**os.environ, "PYTHONPATH": str(root)})  # fmt: skip
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-3000:]


@pytest.mark.slow
def test_train_supports_rl_zoo3_env_wrapper(tmp_path: Path) -> None:
    hp = tmp_path / "ppo.yml"
    hp.write_text("HalfCarRoad-v0:\n  n_envs: 2\n  policy: MlpPolicy\n  n_steps: 64\n  batch_size: 64\n"
                  "  env_wrapper:\n    - gymnasium.wrappers.TimeAwareObservation:\n        normalize_time: true\n")
    out = tmp_path / "run"
    code = train.main(["--algo", "ppo", "--timesteps", "128", "--out", str(out), "--hyperparams", str(hp),
                       "--env-kwargs", "segment_length=20.0", "--no-progress"])  # fmt: skip
    assert code == 0
    policy = LearnedPolicy("ppo", out)
    assert policy.model.observation_space.shape == (12,)  # 11 sensors + the time entry
    env = policy.wrap_env(gym.make("HalfCarRoad-v0", segment_length=20.0))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (12,) and policy.act(obs, {}).shape == (2,)
