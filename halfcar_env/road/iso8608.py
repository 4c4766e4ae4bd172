"""ISO 8608 road spectra and the harmonics of Shinozuka-Jan superposition, eqs. (1)-(3).

The displacement PSD of eq. (1), its conversion to time, eq. (2), and the harmonics
(centres and amplitudes) of eq. (3) for one road segment in the *spatial* domain (so one
road serves any speed). road/eq3.py synthesises a segment from them;
:class:`halfcar_env.road.Road` builds profiles from it.

Paper: Fossati & Miguel, section 2; interpretations in NOTES.md items 4, 5, 8.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..params import SPEED_RANGE
from ..util.memory import check_memory
from ..util.validate import Range, positive, real, shown

__all__ = [
    "DEFAULT_BAND", "ISO8608_LIMITS", "N0", "ROAD_CLASSES", "WAVINESS",
    "harmonic_amplitudes", "psd_displacement", "psd_integral", "temporal_psd",
]  # fmt: skip

N0: float = 0.1
"""Reference spatial frequency n0 of eq. (1) [cycle/m]."""

WAVINESS: float = 2.0
"""Waviness w of eq. (1) (the paper's "wavelength distribution")."""

DEFAULT_BAND: tuple[float, float] = (0.011, 2.83)
"""ISO 8608 spatial-frequency band [cycle/m] (NOTES item 8)."""

# Table 1 is garbled in the paper; these are the standard's values (NOTES item 4),
# G_d(n0) in m^3 as (lower limit, geometric mean, upper limit).
ISO8608_LIMITS: dict[str, tuple[float | None, float, float | None]] = {
    "A": (None, 16e-6, 32e-6),
    "B": (32e-6, 64e-6, 128e-6),
    "C": (128e-6, 256e-6, 512e-6),
    "D": (512e-6, 1024e-6, 2048e-6),
    "E": (2048e-6, 4096e-6, 8192e-6),
    "F": (8192e-6, 16384e-6, 32768e-6),
    "G": (32768e-6, 65536e-6, 131072e-6),
    "H": (131072e-6, 262144e-6, None),
}

ROAD_CLASSES: dict[str, float] = {c: lim[1] for c, lim in ISO8608_LIMITS.items()}
"""Geometric-mean G_d(n0) [m^3] of each ISO 8608 class."""

#: Plausible length of one road segment [m] (the memory budget may refuse less).
SEGMENT_RANGE = Range(0.0, 1e5, "m")


def check_classes(value: Any, name: str = "road_classes") -> str:
    """A non-empty string (or sequence) of ISO 8608 class letters, upper-cased."""
    valid = ", ".join(ISO8608_LIMITS)
    letters = list(value) if isinstance(value, (str, list, tuple)) else None
    if not letters or not all(isinstance(c, str) and c.upper() in ISO8608_LIMITS for c in letters):
        raise ValueError(f"{name} must be a non-empty string of ISO 8608 classes ({valid}), got {shown(value)}")
    return "".join(c.upper() for c in letters)


def check_segment_lengths(value: Any, count: int, name: str = "segment_length") -> tuple[float, ...]:
    """One length per segment [m]: a single number for all, or one per class."""
    if isinstance(value, (str, bytes)) or np.ndim(value) == 0:
        items = [value] * count
    else:
        items = list(np.ravel(np.asarray(value, dtype=object)))
        if len(items) != count:
            raise ValueError(f"{name} has {len(items)} entries but road_classes has {count} classes")
    return tuple(real(name, v, SEGMENT_RANGE) for v in items)

# Node spacing of synthetic roads: 16 nodes per shortest wavelength keeps the cubic
# Hermite interpolation error near 1e-4 of that harmonic's amplitude.
_NODES_PER_WAVELENGTH = 16


# ----------------------------------------------------------------------------- PSD


def check_band(band: Any) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in band)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"band must be a pair (n_lo, n_hi) [cycle/m], got {shown(band)}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"band must satisfy 0 < n_lo < n_hi (finite) [cycle/m], got {shown(band)}")
    return lo, hi


def psd_displacement(n: ArrayLike, gd_n0: float, w: float = WAVINESS) -> NDArray[np.float64]:
    """ISO 8608 displacement PSD G_d(n) [m^3] at spatial frequencies n > 0 [cycle/m].

    eq. (1): G_d(n) = G_d(n0) (n / n0)^-w, one-sided (its integral over n >= 0 is the
    height variance).
    """
    g0 = positive("gd_n0", gd_n0)
    w = positive("w (waviness)", w)
    na = np.asarray(n, dtype=np.float64)
    if not (np.isfinite(na).all() and (na > 0.0).all()):
        raise ValueError("spatial frequencies n must be finite and > 0 [cycle/m]")
    return g0 * (na / N0) ** (-w)  # eq. (1)


def temporal_psd(
    f: ArrayLike, gd_n0: float, speed: float, w: float = WAVINESS
) -> NDArray[np.float64]:
    """Displacement PSD in time, G_d(f) [m^2 s], seen at constant speed [m/s].

    eq. (2): G_d(f) = G_d(n = f / v) / v, the spatial PSD converted to temporal
    frequency f [Hz].
    """
    v = real("speed", speed, SPEED_RANGE)
    fa = np.asarray(f, dtype=np.float64)
    if not (np.isfinite(fa).all() and (fa > 0.0).all()):
        raise ValueError("temporal frequencies f must be finite and > 0 [Hz]")
    return psd_displacement(fa / v, gd_n0, w) / v  # eq. (2)


def psd_integral(
    n_a: ArrayLike, n_b: ArrayLike, gd_n0: float, w: float = WAVINESS
) -> NDArray[np.float64]:
    """Closed-form integral of G_d(n), eq. (1), from n_a to n_b (0 < n_a <= n_b) [m^2].

    Over a whole band this is the profile's height variance.  Written with
    log1p/expm1 so that narrow bins (n_b - n_a << n_a) keep full relative precision.
    """
    g0 = positive("gd_n0", gd_n0)
    w = positive("w (waviness)", w)
    a = np.asarray(n_a, dtype=np.float64)
    b = np.asarray(n_b, dtype=np.float64)
    if not (np.isfinite(a).all() and np.isfinite(b).all() and (a > 0).all() and (b >= a).all()):
        raise ValueError("psd_integral needs finite 0 < n_a <= n_b [cycle/m]")
    log_ratio = np.log1p((b - a) / a)  # ln(n_b / n_a)
    if w == 1.0:
        return g0 * N0 * log_ratio  # integral of n^-1 is ln n
    # integral of n^-w is n^(1-w) / (1-w): a^(1-w) [(b/a)^(1-w) - 1] / (1-w)
    return g0 * N0**w * a ** (1.0 - w) * np.expm1((1.0 - w) * log_ratio) / (1.0 - w)


def harmonic_amplitudes(
    gd_n0: float, length: float, band: tuple[float, float] = DEFAULT_BAND, w: float = WAVINESS
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Harmonics of eq. (3) for one road segment: (centres n_k, amplitudes A_k, dn).

    The band is cut into M = ceil((n_hi - n_lo) L) equal bins of width
    dn = (n_hi - n_lo) / M <= 1/L, so the synthetic road's period 1/dn is at least
    its length (it never repeats).  Eq. (3)'s sqrt(2 G(f_k) df_k) is taken with
    G df replaced by the exact integral of eq. (1) over bin k, so
    sum(A_k^2 / 2) equals the band variance exactly, not only as dn -> 0.
    """
    length = positive("segment length", length)
    n_lo, n_hi = check_band(band)
    m, dn = _bins(length, (n_lo, n_hi))
    edges = n_lo + dn * np.arange(m + 1, dtype=np.float64)
    edges[-1] = n_hi
    amplitudes = np.sqrt(2.0 * psd_integral(edges[:-1], edges[1:], gd_n0, w))  # eq. (3)
    centres = n_lo + dn * (np.arange(m, dtype=np.float64) + 0.5)
    return centres, amplitudes, dn


def _bins(length: float, band: tuple[float, float]) -> tuple[int, float]:
    """The M = ceil((n_hi - n_lo) L) bins of eq. (3) and their width dn, memory checked first."""
    n_lo, n_hi = band
    span = (n_hi - n_lo) * length  # may be inf for an absurd band
    # edges, integrals, amplitudes and centres: 4 float64 arrays of M entries
    check_memory(32.0 * span, f"the {span:.3g} harmonics of a {length:g} m road segment",
                 "use shorter segments or a narrower band")  # fmt: skip
    # The tiny relative shave stops float noise (e.g. 282.00000000000006) adding a bin.
    m = max(1, math.ceil(span * (1.0 - 1e-12)))
    return m, (n_hi - n_lo) / m


def check_min_length(lengths: list[float], band: tuple[float, float]) -> None:
    """A segment must hold at least one shortest wavelength of the band, 1 / n_hi."""
    shortest = 1.0 / band[1]
    for i, length in enumerate(lengths):
        if length < shortest:
            raise ValueError(
                f"segment_length[{i}] = {length:g} m is shorter than the band's shortest "
                f"wavelength 1/n_hi = {shortest:.3g} m; use segments of at least that length"
            )
