"""Road profiles: ISO 8608 spectra and synthesis (eqs. 1-3), profiles and their sampling.

* :mod:`.iso8608` -- classes, PSD (eqs. 1-2), harmonic amplitudes of eq. (3)
* :mod:`.eq3` -- eq. (3) on the node grid: the one synthesis of every ISO road (ducc0 transforms)
* :mod:`.profile` -- :class:`Road` (Hermite curve, composite and measured roads),
  :class:`RoadInputs` (the time-domain wheel inputs of eq. 20)
* :mod:`.csv` -- measured profiles as ``distance [m],height [m]`` files
* :mod:`.speed` -- :class:`SpeedProfile`, a piecewise linear speed v(t) and its distance
"""

from __future__ import annotations

from .iso8608 import (
    DEFAULT_BAND,
    ISO8608_LIMITS,
    N0,
    ROAD_CLASSES,
    WAVINESS,
    harmonic_amplitudes,
    psd_displacement,
    psd_integral,
    temporal_psd,
)
from .profile import Road, RoadInputs
from .speed import SpeedProfile

__all__ = [
    "DEFAULT_BAND", "ISO8608_LIMITS", "N0", "ROAD_CLASSES", "WAVINESS", "Road", "RoadInputs", "SpeedProfile",
    "harmonic_amplitudes", "psd_displacement", "psd_integral", "temporal_psd",
]  # fmt: skip
