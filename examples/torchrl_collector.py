"""HalfCarRoad-v0 in TorchRL: the env through ``GymEnv`` and the native vector env through
``GymWrapper``, a linear policy as a ``TensorDictModule``, batches from a ``Collector``.

    .venv/bin/python examples/torchrl_collector.py --frames 20000

Needs the ``torchrl`` extra. Both paths run unmodified: TorchRL passes ``frameskip`` to
``gym.make`` and drops it on the env's TypeError ("unexpected keyword argument"), and the
vector env's infos are flat arrays TorchRL's info reader takes. Prints the mean reward per
batch and the number of episodes that ended.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import torch
from tensordict.nn import TensorDictModule
from torchrl.collectors import Collector
from torchrl.envs import GymEnv, GymWrapper
from torchrl.envs.utils import check_env_specs

import halfcar_env  # noqa: F401  (registers HalfCarRoad-v0)


def linear_policy(obs_dim: int, act_dim: int) -> TensorDictModule:
    """A small fixed linear feedback (tanh-squashed) as a TorchRL module."""
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(obs_dim, act_dim), torch.nn.Tanh())
    return TensorDictModule(net, in_keys=["observation"], out_keys=["action"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=20_000)
    ap.add_argument("--num-envs", type=int, default=8)
    ap.add_argument("--segment-length", type=float, default=100.0)
    args = ap.parse_args()
    kwargs = {"segment_length": args.segment_length}

    single = GymEnv("HalfCarRoad-v0", **kwargs)  # frameskip handled by TorchRL
    check_env_specs(single)
    print("GymEnv rollout:", single.rollout(10).batch_size)

    env = GymWrapper(gym.make_vec("HalfCarRoad-v0", num_envs=args.num_envs, vectorization_mode="vector_entry_point",
                                  **kwargs))  # fmt: skip
    policy = linear_policy(env.observation_spec["observation"].shape[-1], env.action_spec.shape[-1])
    collector = Collector(env, policy, frames_per_batch=args.num_envs * 256, total_frames=args.frames,
                          auto_register_policy_transforms=False)
    episodes = 0
    for i, batch in enumerate(collector):
        episodes += int(batch["next", "done"].sum())
        print(f"batch {i}: {batch.numel()} frames, mean reward {batch['next', 'reward'].mean().item():.4f}, "
              f"episodes ended so far {episodes}")
    collector.shutdown()
    return episodes


if __name__ == "__main__":
    main()
