"""A linear-weight sweep on the MO variant of HalfCarRoad-v0 with MO-Gymnasium and SB3.

For each weighting of the three objectives (seat acceleration, front and rear tire
deflection) a PPO policy is trained on ``LinearReward(mo-halfcar-road-v0, w)`` and its
vector return is recorded by ``MORecordEpisodeStatistics``: a small picture of how the
learned trade-off moves with the weights.

    .venv/bin/python examples/mo_gymnasium_weights.py --timesteps 20000

Needs the ``mo`` and ``rl`` extras. Prints one row per weighting: the weights and the
mean per-step objectives -<signal^2>/scale^2 of an evaluation episode.
"""

from __future__ import annotations

import argparse

import mo_gymnasium as mo_gym
import numpy as np
from mo_gymnasium.wrappers import LinearReward, MORecordEpisodeStatistics
from stable_baselines3 import PPO

import halfcar_env  # noqa: F401  (registers mo-halfcar-road-v0)

WEIGHTS = ((1.0, 0.0, 0.0), (1.0, 0.5, 0.5), (0.2, 1.0, 1.0))


def evaluate(model: PPO, weights: np.ndarray, kwargs: dict) -> tuple[np.ndarray, int]:
    """Mean per-step vector reward and length of one deterministic episode."""
    env = LinearReward(MORecordEpisodeStatistics(mo_gym.make("mo-halfcar-road-v0", **kwargs), gamma=1.0), weight=weights)
    obs, _ = env.reset(seed=1234)
    done = False
    while not done:
        action, _ = model.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    episode = info["episode"]
    return np.asarray(episode["r"]) / episode["l"], int(episode["l"])


def main() -> list[np.ndarray]:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--timesteps", type=int, default=20_000)
    ap.add_argument("--segment-length", type=float, default=100.0)
    args = ap.parse_args()
    kwargs = {"segment_length": args.segment_length}
    rows = []
    print("weights (seat, tire f, tire r) | per-step objectives -<a^2>/1, -<e_f^2>/(5 mm)^2, -<e_r^2>/(5 mm)^2")
    for w in WEIGHTS:
        weights = np.array(w, dtype=np.float32)
        env = LinearReward(mo_gym.make("mo-halfcar-road-v0", **kwargs), weight=weights)
        model = PPO("MlpPolicy", env, n_steps=512, batch_size=128, seed=0, device="cpu", verbose=0)
        model.learn(args.timesteps)
        vector, steps = evaluate(model, weights, kwargs)
        rows.append(vector)
        print(f"{w} | {np.array2string(vector, precision=4)}  ({steps} steps)")
    return rows


if __name__ == "__main__":
    main()
