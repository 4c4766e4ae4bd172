"""The Gymnasium layer: ``HalfCarRoad-v0`` over the compiled kernels.

* :mod:`.config` -- :class:`EnvConfig`, the one list of options; validation, reset
  options, road drawing
* :mod:`.observations`, :mod:`.rewards` -- observation layouts and reward terms
* :mod:`.single` -- :class:`HalfCarRoadEnv` (control and design modes)
* :mod:`.vector` -- :class:`HalfCarRoadVectorEnv`, the native ``VectorEnv``
* :mod:`.sb3` -- a stable-baselines3 ``VecEnv`` over it (needs the ``rl`` extra)
* :mod:`.render`, :mod:`.registration`
"""

from __future__ import annotations

from .config import EnvConfig, UnknownOptionError
from .registration import ENV_ID, register_envs
from .single import HalfCarRoadEnv
from .vector import HalfCarRoadVectorEnv

__all__ = ["ENV_ID", "EnvConfig", "HalfCarRoadEnv", "HalfCarRoadVectorEnv", "UnknownOptionError", "register_envs"]
