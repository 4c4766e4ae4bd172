"""simulate() / evaluate_designs(): conventions, the spectral oracle, memory, bad input."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import halfcar_env as hc

P = hc.VehicleParams()


@pytest.fixture(scope="module")
def paper_road() -> hc.Road:
    return hc.Road.iso8608("ABC", segment_length=100.0, seed=0)


def random_designs(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return hc.DESIGN_LOWER + rng.random((n, 6)) * (hc.DESIGN_UPPER - hc.DESIGN_LOWER)


def test_starts_at_rest_in_equilibrium_and_ends_at_road_end(paper_road: hc.Road) -> None:
    res = hc.simulate(hc.DEFAULT_DESIGN, paper_road)
    y0 = paper_road.height(0.0)
    np.testing.assert_allclose(res.z[:, 0], [y0, y0, 0.0, y0, y0], atol=1e-15)
    np.testing.assert_array_equal(res.zd[:, 0], 0.0)
    assert res.t.size == 12296 and res.t[-1] * 24.4 <= paper_road.length + 1e-9
    assert (res.t[-1] + 1e-3) * 24.4 > paper_road.length


def test_objectives_are_eqs_22_to_24(paper_road: hc.Road) -> None:
    res = hc.simulate(hc.DEFAULT_DESIGN, paper_road)
    f1 = np.sqrt(np.mean(res.zdd[0] ** 2))
    f2 = np.sqrt(np.mean((res.z[3] - res.road_inputs.z_front) ** 2))
    f3 = np.sqrt(np.mean((res.z[4] - res.road_inputs.z_rear) ** 2))
    np.testing.assert_allclose(res.objectives, [f1, f2, f3], rtol=1e-14)
    np.testing.assert_allclose(hc.evaluate_designs(hc.DEFAULT_DESIGN, paper_road)[0], [f1, f2, f3], rtol=1e-10)


def test_time_domain_agrees_with_spectral_oracle_on_a_long_road() -> None:
    road = hc.Road.iso8608("C", segment_length=10_000.0, seed=11)
    X = random_designs(12, seed=8)
    F = hc.evaluate_designs(X, road, 24.4)
    S = hc.spectral_objectives(X, "C", 24.4)
    np.testing.assert_allclose(F, S, rtol=0.03)


@pytest.mark.parametrize("speed", [10.0, 30.0])
def test_spectral_agreement_other_speeds_and_classes(speed: float) -> None:
    road = hc.Road.iso8608("B", segment_length=6_000.0, seed=2)
    X = random_designs(4, seed=1)
    np.testing.assert_allclose(
        hc.evaluate_designs(X, road, speed), hc.spectral_objectives(X, "B", speed), rtol=0.04
    )


def test_memory_is_O_population(paper_road: hc.Road) -> None:
    X = random_designs(64, seed=0)
    hc.evaluate_designs(X, paper_road)  # compile and fill the road-sample cache
    tracemalloc.start()
    hc.evaluate_designs(X, paper_road)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    histories = 64 * 12296 * 15 * 8  # ~94 MB if the kernel kept time histories
    assert peak < histories / 50, peak


def test_same_inputs_same_result(paper_road: hc.Road) -> None:
    X = random_designs(20, seed=3)
    np.testing.assert_array_equal(hc.evaluate_designs(X, paper_road), hc.evaluate_designs(X, paper_road))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"speed": 0.0}, "speed"),
        ({"speed": -3.0}, "speed"),
        ({"speed": float("nan")}, "speed"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"dt": 0.02}, "too coarse"),
        ({"speed": 80.0, "dt": 4e-3}, "Nyquist"),
    ],
)
def test_bad_run_settings(paper_road: hc.Road, kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, paper_road, **kwargs)


@pytest.mark.parametrize(
    "design,match",
    [
        (np.r_[hc.DEFAULT_DESIGN[:5], np.nan], "non-finite c_r"),
        (np.r_[hc.DEFAULT_DESIGN[:5], np.inf], "non-finite c_r"),
        (np.r_[1.0, hc.DEFAULT_DESIGN[1:]], "k_s = 1 .* outside"),
        (np.r_[hc.DEFAULT_DESIGN[:3], 1e6, hc.DEFAULT_DESIGN[4:]], "c_f"),
        (np.ones(5), "shape"),
        (np.zeros((0, 6)), "empty"),
    ],
)
def test_bad_designs(paper_road: hc.Road, design: np.ndarray, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        hc.evaluate_designs(design, paper_road)


def test_bad_road_argument() -> None:
    with pytest.raises(ValueError, match="Road"):
        hc.evaluate_designs(hc.DEFAULT_DESIGN, "ABC")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="class"):
        hc.Road.iso8608("Z", segment_length=10.0, seed=0)


def test_simulate_takes_one_design(paper_road: hc.Road) -> None:
    with pytest.raises(ValueError, match="one design"):
        hc.simulate(random_designs(2, 0), paper_road)


def test_result_metrics_summary(paper_road: hc.Road) -> None:
    res = hc.simulate(hc.DEFAULT_DESIGN, paper_road)
    m = res.metrics(travel_limit=0.01)
    assert m.seat_acc_rms == pytest.approx(res.objectives[0], rel=1e-12)
    assert m.tire_defl_front_rms == pytest.approx(res.objectives[1], rel=1e-12)
    assert 0.0 < m.seat_acc_wk_rms < 2.0 * m.seat_acc_rms
    ws_front = res.z[1] - hc.VehicleParams().a * res.z[2] - res.z[3]
    assert m.working_space_front_max == pytest.approx(np.abs(ws_front).max(), rel=1e-12)
    assert m.travel_limit_hits > 0 and m.tire_liftoff_count == 0
