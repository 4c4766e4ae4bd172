"""Registration of the env ids with Gymnasium (run when ``halfcar_env`` is imported).

* ``HalfCarRoad-v0`` -- the env (single and native vector entry points);
* ``mo-halfcar-road-v0`` -- the same env with MO-Gymnasium's vector reward (envs/mo.py);
* ``mo-halfcar-design-v0`` -- its design mode (parameter selection), vector reward.

Gymnasium 1.x has no entry-point plugins, so the package registers its ids on
import; ``gym.make("halfcar_env:HalfCarRoad-v0")`` imports the package first and so
works without a prior import. The episode ends inside the env (truncation at the
road's end), hence ``max_episode_steps=None`` and no ``TimeLimit`` wrapper: the env's
own ``spec`` reports the episode length of its configured road (``spec.max_episode_steps``,
what ``TimeAwareObservation`` reads) without anything cutting a longer road short.
The MO ids skip Gymnasium's passive checker, which expects a scalar reward
(MO-Gymnasium's ``mo_gymnasium.make`` does the same).
"""

from __future__ import annotations

from typing import Final

ENV_ID: Final[str] = "HalfCarRoad-v0"
MO_ENV_ID: Final[str] = "mo-halfcar-road-v0"
MO_DESIGN_ENV_ID: Final[str] = "mo-halfcar-design-v0"


def register_envs() -> None:
    """Register every id (idempotent: importing twice must not warn or fail)."""
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="halfcar_env.envs.single:HalfCarRoadEnv",
            vector_entry_point="halfcar_env.envs.vector:HalfCarRoadVectorEnv",
            max_episode_steps=None,
        )
    if MO_ENV_ID not in gym.registry:
        gym.register(id=MO_ENV_ID, entry_point="halfcar_env.envs.mo:MOHalfCarRoadEnv", max_episode_steps=None,
                     disable_env_checker=True)  # fmt: skip
    if MO_DESIGN_ENV_ID not in gym.registry:
        gym.register(id=MO_DESIGN_ENV_ID, entry_point="halfcar_env.envs.mo:MOHalfCarRoadEnv",
                     max_episode_steps=None, disable_env_checker=True, kwargs={"mode": "design"})  # fmt: skip
