"""The stable-baselines3 ``VecEnv`` of ``HalfCarRoad-v0`` (public path; see :mod:`halfcar_env.envs.sb3`)."""

from __future__ import annotations

from .envs.sb3 import SB3VecEnv, make_sb3_vec_env

__all__ = ["SB3VecEnv", "make_sb3_vec_env"]
