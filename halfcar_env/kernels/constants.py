"""The constants the control kernels read: one float64 vector per batch, and a lane's physics rows.

Host side of kernels/interval.py (plain Python, nothing compiled): what the env's
settings mean to the kernels, written at the offsets :mod:`halfcar_env.kernels.layout`
owns. The kernels receive sensor and reward scales through this vector, never by
importing the env's tables.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ..params import VehicleParams
from .layout import (
    C_CMAX,
    C_CMIN,
    C_DPREV,
    C_DT,
    C_ETA,
    C_FMAX,
    C_FULL,
    C_KTF,
    C_KTR,
    C_LIMIT,
    C_LOAD_F,
    C_LOAD_R,
    C_NL,
    C_NM,
    C_NPREV,
    C_NSUB,
    C_PER_LANE,
    C_PREVIEW_INV,
    C_REWARD,
    C_SEMI,
    C_SENSOR_INV,
    C_TERM,
    C_VEH,
    N_CONST,
    N_NL,
    N_NM,
    N_SENSORS,
    N_VEH,
    REWARD_TERMS,
)
from .newmark import newmark_constants, nonlinear_constants, vehicle_constants

__all__ = ["ControlSettings", "kernel_constants", "lane_physics"]


class ControlSettings(Protocol):
    """What the control kernels need to know (the env's ``EnvConfig`` is one)."""

    @property
    def params(self) -> VehicleParams: ...
    @property
    def dt(self) -> float: ...
    @property
    def n_sub(self) -> int: ...
    @property
    def actuator(self) -> str: ...
    @property
    def max_force(self) -> float: ...
    @property
    def c_min(self) -> float: ...
    @property
    def c_max(self) -> float: ...
    @property
    def actuator_lag(self) -> float: ...
    @property
    def travel_limit(self) -> float: ...
    @property
    def observation(self) -> str: ...
    @property
    def preview_distance(self) -> float: ...
    @property
    def n_preview(self) -> int: ...
    @property
    def terminate_on_limit(self) -> bool: ...
    @property
    def reward_weights(self) -> Sequence[float]: ...
    @property
    def reward_scales(self) -> Sequence[float]: ...  # seat_acc, tire_front, tire_rear [SI]
    @property
    def sensor_scales(self) -> Sequence[float]: ...  # one per layout.SENSOR_NAMES
    @property
    def preview_scale(self) -> float: ...
    @property
    def per_lane_physics(self) -> bool: ...  # lanes carry their own VehicleParams (set_physics)


def kernel_constants(cfg: ControlSettings) -> NDArray[np.float64]:
    """The constant vector (layout.N_CONST,) the control kernels read (cfg validated)."""
    p = cfg.params
    c = np.zeros(N_CONST)
    c[C_VEH:C_VEH + N_VEH] = vehicle_constants(p)
    c[C_NM:C_NM + N_NM] = newmark_constants(cfg.dt)
    c[C_KTF], c[C_KTR] = p.k_tf, p.k_tr
    c[C_LOAD_F], c[C_LOAD_R] = p.static_wheel_loads
    c[C_NSUB] = cfg.n_sub
    c[C_SEMI] = 1.0 if cfg.actuator == "semi_active" else 0.0
    # exp(-dt/lag) of the first-order lag; 0 makes the update F = F_cmd exactly.
    c[C_ETA] = math.exp(-cfg.dt / cfg.actuator_lag) if cfg.actuator_lag > 0.0 else 0.0
    c[C_FMAX], c[C_CMIN], c[C_CMAX] = cfg.max_force, cfg.c_min, cfg.c_max
    c[C_LIMIT] = cfg.travel_limit
    full = cfg.observation == "full_state"
    c[C_FULL] = 1.0 if full else 0.0
    c[C_NPREV] = cfg.n_preview
    c[C_DPREV] = cfg.preview_distance
    c[C_PREVIEW_INV] = 1.0 / cfg.preview_scale
    c[C_TERM] = 1.0 if cfg.terminate_on_limit else 0.0
    c[C_DT] = cfg.dt
    # reward factor w / scale^2 per term (the effort term's scale is max_force)
    scales = (*cfg.reward_scales, cfg.max_force)
    assert len(scales) == len(REWARD_TERMS)
    for j, (w, s) in enumerate(zip(cfg.reward_weights, scales, strict=True)):
        c[C_REWARD + j] = w / (s * s)
    c[C_SENSOR_INV:C_SENSOR_INV + N_SENSORS] = [1.0 / s for s in cfg.sensor_scales]
    c[C_NL:C_NL + N_NL] = nonlinear_constants(p)
    c[C_PER_LANE] = 1.0 if cfg.per_lane_physics else 0.0
    return c


def lane_physics(params: VehicleParams) -> NDArray[np.float64]:
    """A lane's physics rows (layout.N_PHYS,): vehicle constants, k_t and static loads, and
    the nonlinear elements, for :func:`set_physics` (the env's ``randomize``)."""
    return np.concatenate([vehicle_constants(params), [params.k_tf, params.k_tr, *params.static_wheel_loads],
                           nonlinear_constants(params)])  # fmt: skip
