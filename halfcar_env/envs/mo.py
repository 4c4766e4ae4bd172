"""Multi-objective variants for MO-Gymnasium: ``mo-halfcar-road-v0`` and ``mo-halfcar-design-v0``.

The same env as ``HalfCarRoad-v0`` (every option, every info key), with MO-Gymnasium's
interface: a ``reward_space`` ``Box(-inf, 0, (3,), float32)`` and ``step`` returning the
vector reward of the paper's three objectives, each normalised to O(1) so that a linear
scalarisation weighs them comparably (the raw SI terms differ by about 1e9):

* control mode, per step: ``-[<a_seat^2>/(1 m/s^2)^2, <e_f^2>/(5 mm)^2, <e_r^2>/(5 mm)^2]``
  (the normalisers of :data:`halfcar_env.envs.rewards.REWARD_SCALES`; the passive centre
  design scores about -0.5, -1.5, -1 per step on the paper road). The episode sum of term i
  divided by the number of steps is -(f_i / scale_i)^2.
* design mode: ``-[f1, f2, f3] / f(DEFAULT_DESIGN)`` (-1 each for the default design).

The scalar reward of the parent env stays in ``info["scalar_reward"]``. The actuator
effort is not an objective here (the weighted scalar reward has it).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from .rewards import REWARD_SCALES
from .single import HalfCarRoadEnv

__all__ = ["MOHalfCarRoadEnv", "OBJECTIVE_NAMES"]

#: The objectives of the vector reward, in order (eqs. 22-24).
OBJECTIVE_NAMES = ("seat_acc", "tire_front", "tire_rear")
_INV_SCALES2 = np.array([1.0 / REWARD_SCALES[k] ** 2 for k in OBJECTIVE_NAMES])


class MOHalfCarRoadEnv(HalfCarRoadEnv):
    """``HalfCarRoad-v0`` with a 3-objective vector reward (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.reward_space = spaces.Box(-np.inf, 0.0, (len(OBJECTIVE_NAMES),), np.float32)
        self.reward_dim = len(OBJECTIVE_NAMES)

    def step(self, action: ArrayLike) -> tuple[NDArray[np.float32], NDArray[np.float32], bool, bool, dict[str, Any]]:  # type: ignore[override]
        obs, reward, terminated, truncated, info = super().step(action)
        if self._design_mode:
            vector = -np.asarray(info["normalised_objectives"])
        else:
            vector = np.asarray(info["reward_vector"]) * _INV_SCALES2  # -<signal^2> / scale^2
        info["scalar_reward"] = reward
        return obs, vector.astype(np.float32), terminated, truncated, info
