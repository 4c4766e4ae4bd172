"""The spectral oracle: condensed kernel vs a dense solve, quadrature convergence, input checks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

import halfcar_env as hc
from halfcar_env.road import psd_displacement

P = hc.VehicleParams()


def test_kernel_equals_dense_frequency_response_integral() -> None:
    rng = np.random.default_rng(0)
    X = hc.DESIGN_LOWER + rng.random((3, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)
    speed, gd = 24.4, hc.ROAD_CLASSES["C"]
    n_lo, n_hi = hc.DEFAULT_BAND
    for x in X:
        expected = []
        for out in range(3):
            def integrand(log_n: float, x: np.ndarray = x, out: int = out) -> float:
                n = np.exp(log_n)
                f = speed * n
                H = hc.frequency_response(x, f, speed, P)[0]
                w = 2 * np.pi * f
                h = [-(w**2) * H[0], H[3] - 1.0, H[4] - np.exp(-1j * w * P.wheelbase / speed)][out]
                return float(abs(h) ** 2 * psd_displacement(n, gd) * n)

            val, _ = quad(integrand, np.log(n_lo), np.log(n_hi), limit=400, epsabs=0, epsrel=1e-9)
            expected.append(np.sqrt(val))
        got = hc.spectral_objectives(x, "C", speed, P)[0]
        np.testing.assert_allclose(got, expected, rtol=2e-3)
        fine = hc.spectral_objectives(x, "C", speed, P, panels=400, order=8)[0]
        np.testing.assert_allclose(fine, expected, rtol=1e-6)


def test_scales_with_class_level() -> None:
    x = hc.DEFAULT_DESIGN
    a, c = hc.spectral_objectives(x, "A")[0], hc.spectral_objectives(x, "C")[0]
    np.testing.assert_allclose(c / a, 4.0, rtol=1e-12)  # RMS ~ sqrt(G_d(n0)): 16x the PSD
    np.testing.assert_allclose(hc.spectral_objectives(x, 256e-6)[0], c, rtol=1e-12)


def test_rigid_car_limit_has_no_tire_deflection_at_low_frequency() -> None:
    # far below the body modes the car follows the road: deflection -> 0, acceleration -> 0
    H = hc.frequency_response(hc.DEFAULT_DESIGN, 0.001, 24.4, P)[0]
    assert abs(H[3] - 1.0) < 1e-3 and abs(H[0] - 1.0) < 1e-3


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"road_class": "Q"}, "unknown ISO 8608"),
        ({"road_class": -1.0}, r"G_d\(n0\) must be a finite number in \[1e-09, 10\] m\^3"),
        ({"speed": 0.0}, "speed"),
        ({"band": (3.0, 1.0)}, "band"),
        ({"road_class": "A", "level": "lower"}, "no lower"),
        ({"level": "median"}, "level"),
    ],
)
def test_bad_input(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        hc.spectral_objectives(hc.DEFAULT_DESIGN, **kwargs)
