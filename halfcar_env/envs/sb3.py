"""stable-baselines3 ``VecEnv`` over the native vector env (SB3 takes no Gymnasium VectorEnv).

Usage::

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from halfcar_env.sb3 import make_sb3_vec_env

    venv = VecMonitor(make_sb3_vec_env(16, actuator="active"))
    PPO("MlpPolicy", venv).learn(100_000)

SB3's conventions are the vector env's ``SAME_STEP`` autoreset: ``dones`` =
terminated | truncated; for a done env the returned observation is the next
episode's first, the last one is ``infos[i]["terminal_observation"]``, and
``infos[i]["TimeLimit.truncated"]`` is True when the episode ended at the road's
end rather than by termination (so value bootstrapping stays correct). Rewards are
float32. The whole batch is still one kernel call per step.

Importing this module needs stable-baselines3 (the ``rl`` extra); nothing else in
the package does.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from .vector import HalfCarRoadVectorEnv


class SB3VecEnv(VecEnv):
    """Wrap a ``SAME_STEP`` Gymnasium ``VectorEnv`` (e.g. :class:`HalfCarRoadVectorEnv`) as an SB3 VecEnv."""

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        mode = venv.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"SB3VecEnv needs a vector env with autoreset_mode SAME_STEP, got {mode!r}")
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = venv.metadata
        self._actions: np.ndarray | None = None

    def reset(self) -> VecEnvObs:
        seeds = None if all(s is None for s in self._seeds) else list(self._seeds)
        options = self._options[0] if self._options and self._options[0] else None
        obs, info = self.venv.reset(seed=cast(Any, seeds), options=options)  # Sync/native vector envs take a list
        self.reset_infos = [{} for _ in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        assert self._actions is not None, "step_async() must come first"
        obs, rewards, terminated, truncated, infos = self.venv.step(self._actions)
        dones = terminated | truncated
        out: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if dones.any():
            final_obs = infos["final_obs"]
            for i in np.flatnonzero(dones):
                out[i]["terminal_observation"] = final_obs[i]
                out[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, rewards.astype(np.float32), dones, out

    def close(self) -> None:
        self.venv.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        frames = cast("tuple[np.ndarray, ...] | None", self.venv.render())
        return list(frames) if frames is not None else [None] * self.num_envs

    # One underlying object serves every index: attributes and methods are shared.
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        value = getattr(self.venv.unwrapped, attr_name)
        return [value for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.venv.unwrapped, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:  # fmt: skip
        result = getattr(self.venv.unwrapped, method_name)(*method_args, **method_kwargs)
        return [result for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def make_sb3_vec_env(num_envs: int = 1, **kwargs: Any) -> SB3VecEnv:
    """An SB3 VecEnv of ``num_envs`` HalfCarRoad-v0 cars (kwargs as for ``gym.make``)."""
    return SB3VecEnv(HalfCarRoadVectorEnv(num_envs=num_envs, autoreset_mode="same_step", **kwargs))
