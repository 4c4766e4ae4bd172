"""Registration of ``HalfCarRoad-v0`` with Gymnasium (run when ``halfcar_env`` is imported).

Gymnasium 1.x has no entry-point plugins, so the package registers its ids on
import; ``gym.make("halfcar_env:HalfCarRoad-v0")`` imports the package first and so
works without a prior import. The episode ends inside the env (truncation at the
road's end), hence ``max_episode_steps=None`` and no ``TimeLimit`` wrapper.
"""

from __future__ import annotations

from typing import Final

ENV_ID: Final[str] = "HalfCarRoad-v0"


def register_envs() -> None:
    """Register ``HalfCarRoad-v0`` (single and native vector entry points); idempotent."""
    import gymnasium as gym

    if ENV_ID in gym.registry:  # importing twice (or reloading) must not warn or fail
        return
    gym.register(
        id=ENV_ID,
        entry_point="halfcar_env.envs.single:HalfCarRoadEnv",
        vector_entry_point="halfcar_env.envs.vector:HalfCarRoadVectorEnv",
        max_episode_steps=None,
    )
