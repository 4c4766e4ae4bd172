"""Observation layouts of ``HalfCarRoad-v0``: names, units, scales and descriptions.

The kernel (kernels/sensors.py) writes the entries in the order of
:data:`halfcar_env.kernels.layout.SENSOR_NAMES` / ``FULL_STATE_NAMES`` and divides
each by the scale given here (passed in the kernel's constant vector); this module
owns everything else about them. Scales make each sensor O(1) on the paper's road
(RMS of the passive centre design: seat 0.7 m/s^2, deflections 5-7 mm, rates
0.09 m/s, wheels 7 m/s^2).
"""

from __future__ import annotations

from typing import Final, NamedTuple

import numpy as np
from numpy.typing import NDArray

from ..kernels.layout import FULL_STATE_NAMES, OBS_BOUND, SENSOR_NAMES

__all__ = [
    "FULL_STATE_UNITS",
    "OBSERVATIONS",
    "OBS_BOUND",
    "PREVIEW_SCALE",
    "SENSORS",
    "SENSOR_SCALES",
    "SensorSpec",
    "observation_layout",
    "sensor_table",
]

#: Values of the ``observation`` option.
OBSERVATIONS: Final[tuple[str, ...]] = ("sensors", "full_state")


class SensorSpec(NamedTuple):
    """One sensor entry: what it measures, its unit and its scale (obs = value / scale)."""

    quantity: str
    unit: str
    scale: float


#: Every sensor of ``observation="sensors"``, in kernel order.
SENSORS: Final[dict[str, SensorSpec]] = {
    "seat_acc": SensorSpec("seat acceleration d2z_c/dt2", "m/s^2", 1.0),
    "body_acc_front": SensorSpec("body acceleration at the front attachment, d2/dt2 (z_s - a theta)", "m/s^2", 1.0),
    "body_acc_rear": SensorSpec("body acceleration at the rear attachment, d2/dt2 (z_s + b theta)", "m/s^2", 1.0),
    "deflection_front": SensorSpec("suspension deflection z_s - a theta - z_tf", "m", 0.01),
    "deflection_rear": SensorSpec("suspension deflection z_s + b theta - z_tr", "m", 0.01),
    "deflection_rate_front": SensorSpec("d/dt of deflection_front", "m/s", 0.1),
    "deflection_rate_rear": SensorSpec("d/dt of deflection_rear", "m/s", 0.1),
    "body_velocity_front": SensorSpec("d/dt (z_s - a theta) (integrated accelerometer)", "m/s", 0.1),
    "body_velocity_rear": SensorSpec("d/dt (z_s + b theta)", "m/s", 0.1),
    "wheel_acc_front": SensorSpec("d2z_tf/dt2", "m/s^2", 10.0),
    "wheel_acc_rear": SensorSpec("d2z_tr/dt2", "m/s^2", 10.0),
}
assert tuple(SENSORS) == SENSOR_NAMES, "SENSORS must list layout.SENSOR_NAMES in kernel order"
SENSOR_SCALES: Final[tuple[float, ...]] = tuple(s.scale for s in SENSORS.values())
#: Divisor of the preview heights in the sensor observation [m].
PREVIEW_SCALE: Final[float] = 0.01
#: Units of the ``observation="full_state"`` entries before the preview (SI, unscaled).
FULL_STATE_UNITS: Final[dict[str, str]] = dict(zip(FULL_STATE_NAMES, (
    "m", "m", "rad", "m", "m", "m/s", "m/s", "rad/s", "m/s", "m/s", "m", "m/s", "m", "m/s",
), strict=True))  # fmt: skip


def observation_layout(observation: str, n_preview: int) -> tuple[tuple[str, ...], NDArray[np.float64]]:
    """Names and scales (physical value = observation * scale) of every entry."""
    if observation == "sensors":
        names, scales, pscale = SENSOR_NAMES, list(SENSOR_SCALES), PREVIEW_SCALE
    else:
        names, scales, pscale = FULL_STATE_NAMES, [1.0] * len(FULL_STATE_NAMES), 1.0
    names = names + tuple(f"preview_{j + 1}" for j in range(n_preview))
    return names, np.array(scales + [pscale] * n_preview)


def sensor_table() -> str:
    """The Markdown table of the sensor observation (for the env docstring)."""
    rows = ["| # | entry | physical quantity | unit | scale |", "|---|-------|-------------------|------|-------|"]
    for i, (name, s) in enumerate(SENSORS.items()):
        rows.append(f"| {i} | {name} | {s.quantity} | {s.unit} | {s.scale:g} |")
    rows.append(f"| {len(SENSORS)}.. | preview_j | road height (j/P) preview_distance ahead of the front "
                f"wheel minus the height under it, j = 1..P | m | {PREVIEW_SCALE:g} |")
    return "\n".join(rows)
