"""Reward terms of ``HalfCarRoad-v0``: names, normalisers, default weights, design reward.

Control mode, per step, from the interval means of the ``n_sub`` substeps (all
terms <= 0)::

    r = -(w_acc <a_seat^2>/(1 m/s^2)^2 + w_f <e_f^2>/(0.005 m)^2 + w_r <e_r^2>/(0.005 m)^2
          + w_u <(u_f^2 + u_r^2)/2>/max_force^2)

with a_seat the seat acceleration (eq. 22's signal), e_f, e_r the tire deflections
z_t - z_R (eqs. 23-24) and u the applied actuator forces. The kernel computes it
with the factors ``w / scale^2`` of :func:`reward_factors` (passed in its constant
vector); :func:`reward_terms` is the reference the tests hold it to.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..kernels.layout import REWARD_TERMS

__all__ = [
    "DEFAULT_REWARD_WEIGHTS",
    "REWARD_INFO_KEYS",
    "REWARD_SCALES",
    "REWARD_TERMS",
    "design_reward",
    "reward_terms",
]

#: Default reward weights, one per term of :data:`REWARD_TERMS`.
DEFAULT_REWARD_WEIGHTS: Final[dict[str, float]] = {
    "seat_acc": 1.0, "tire_front": 0.5, "tire_rear": 0.5, "effort": 0.1,
}  # fmt: skip
assert tuple(DEFAULT_REWARD_WEIGHTS) == REWARD_TERMS
#: The step-info keys of the weighted terms (flat, so vector infos are arrays only).
REWARD_INFO_KEYS: Final[tuple[str, ...]] = tuple(f"reward_{term}" for term in REWARD_TERMS)
#: Normalisers of the objective terms: seat acceleration [m/s^2], tire deflections [m].
#: (The effort term is normalised by ``max_force``.)
REWARD_SCALES: Final[dict[str, float]] = {"seat_acc": 1.0, "tire_front": 0.005, "tire_rear": 0.005}


def reward_terms(
    mean_acc2: ArrayLike, mean_tire_front2: ArrayLike, mean_tire_rear2: ArrayLike,
    mean_effort: ArrayLike, weights: Sequence[float], max_force: float,
) -> NDArray[np.float64]:  # fmt: skip
    """The four weighted reward terms (all <= 0), stacked on the last axis."""
    w = [float(x) for x in weights]
    return np.stack(
        [
            -w[0] * np.asarray(mean_acc2) / REWARD_SCALES["seat_acc"] ** 2,
            -w[1] * np.asarray(mean_tire_front2) / REWARD_SCALES["tire_front"] ** 2,
            -w[2] * np.asarray(mean_tire_rear2) / REWARD_SCALES["tire_rear"] ** 2,
            -w[3] * np.asarray(mean_effort) / max_force**2,
        ],
        axis=-1,
    )


def design_reward(normalised_objectives: NDArray[np.float64], weights: Sequence[float]) -> NDArray[np.float64]:
    """Design mode: ``-sum_i w_i f_i / f_i(DEFAULT_DESIGN) / sum_i w_i`` over f1-f3 (-1: the default)."""
    w = np.asarray(weights[:3], dtype=np.float64)
    return -(np.asarray(normalised_objectives) @ w) / w.sum()
