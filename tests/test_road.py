"""Tests for halfcar_env.road: ISO 8608 classes, eq. (1)-(3) synthesis, sampling, CSV."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline
from scipy.signal import welch

from halfcar_env.road import (
    DEFAULT_BAND,
    ISO8608_LIMITS,
    N0,
    ROAD_CLASSES,
    WAVINESS,
    Road,
    RoadInputs,
    harmonic_amplitudes,
    psd_displacement,
    psd_integral,
    temporal_psd,
)

G_C = 256e-6  # class C geometric mean [m^3]


def band_variance(g0: float, band: tuple[float, float] = DEFAULT_BAND, w: float = 2.0) -> float:
    """Independent closed form of the integral of eq. (1) over the band."""
    a, b = band
    if w == 1.0:
        return g0 * N0 * math.log(b / a)
    return g0 * N0**w * (b ** (1.0 - w) - a ** (1.0 - w)) / (1.0 - w)


def eq3_brute(x, g0, length, seed, band=DEFAULT_BAND):
    """Eq. (3) summed term by term, phases drawn as the module documents."""
    n_k, amps, _ = harmonic_amplitudes(g0, length, band)
    psi = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, n_k.size)
    arg = 2.0 * np.pi * n_k[None, :] * np.asarray(x)[:, None] + psi
    y = (amps * np.cos(arg)).sum(axis=1)
    dydx = -(amps * 2.0 * np.pi * n_k * np.sin(arg)).sum(axis=1)
    return y, dydx, math.sqrt((amps**2 / 2).sum()), math.sqrt(((amps * 2 * np.pi * n_k) ** 2 / 2).sum())


# ------------------------------------------------------------------ constants / PSD


def test_constants():
    assert N0 == 0.1 and WAVINESS == 2.0 and DEFAULT_BAND == (0.011, 2.83)


def test_road_classes_geometric_means_each_four_times_previous():
    expected = {c: 16e-6 * 4**k for k, c in enumerate("ABCDEFGH")}
    assert list(ROAD_CLASSES) == list("ABCDEFGH")
    for c, v in expected.items():
        assert ROAD_CLASSES[c] == pytest.approx(v, rel=1e-15)
    vals = list(ROAD_CLASSES.values())
    for prev, nxt in zip(vals, vals[1:]):
        assert nxt / prev == pytest.approx(4.0, rel=1e-14)
    assert ROAD_CLASSES["D"] == pytest.approx(1024e-6)  # not the paper's 2048 typo


def test_iso8608_limits_per_notes():
    assert ISO8608_LIMITS["A"] == (None, 16e-6, 32e-6)
    assert ISO8608_LIMITS["D"] == (512e-6, 1024e-6, 2048e-6)
    assert ISO8608_LIMITS["H"] == (131072e-6, 262144e-6, None)
    letters = list("ABCDEFGH")
    for c in letters:
        lo, mean, hi = ISO8608_LIMITS[c]
        assert mean == ROAD_CLASSES[c]
        if lo is not None:
            assert lo == pytest.approx(mean / 2, rel=1e-14)
        if hi is not None:
            assert hi == pytest.approx(mean * 2, rel=1e-14)
    for prev, nxt in zip(letters, letters[1:]):
        assert ISO8608_LIMITS[prev][2] == pytest.approx(ISO8608_LIMITS[nxt][0], rel=1e-14)


def test_psd_displacement_and_temporal_psd():
    assert psd_displacement(N0, G_C) == pytest.approx(G_C)
    n = np.array([0.011, 0.1, 1.0, 2.83])
    assert np.allclose(psd_displacement(n, G_C), G_C * (n / 0.1) ** -2.0, rtol=1e-14)
    assert np.allclose(psd_displacement(n, G_C, w=2.5), G_C * (n / 0.1) ** -2.5, rtol=1e-14)
    # eq. (2): G_d(f) = G_d(f / v) / v
    f = np.array([0.5, 2.44, 10.0, 60.0])
    v = 24.4
    assert np.allclose(temporal_psd(f, G_C, v), psd_displacement(f / v, G_C) / v, rtol=1e-14)
    # same variance in either domain: integral of G_d(f) df over the band in Hz
    fq = np.geomspace(0.011 * v, 2.83 * v, 20001)
    assert np.trapezoid(temporal_psd(fq, G_C, v), fq) == pytest.approx(band_variance(G_C), rel=1e-6)
    assert float(psd_integral(0.011, 2.83, G_C)) == pytest.approx(band_variance(G_C), rel=1e-13)
    with pytest.raises(ValueError, match="n must be"):
        psd_displacement([0.0, 1.0], G_C)
    with pytest.raises(ValueError, match="speed"):
        temporal_psd(1.0, G_C, 0.0)


# ----------------------------------------------------------------------- amplitudes


@pytest.mark.parametrize("length", [20.0, 100.0, 333.3, 5000.0])
@pytest.mark.parametrize("w", [2.0, 1.0, 2.5])
def test_amplitudes_sum_to_band_variance(length, w):
    n_k, amps, dn = harmonic_amplitudes(G_C, length, DEFAULT_BAND, w)
    span = DEFAULT_BAND[1] - DEFAULT_BAND[0]
    assert n_k.size == math.ceil(span * length)
    assert dn <= 1.0 / length * (1 + 1e-12)  # never repeats within its length
    assert np.allclose(np.diff(n_k), dn, rtol=1e-9)
    assert n_k[0] == pytest.approx(DEFAULT_BAND[0] + dn / 2)
    assert (amps**2 / 2).sum() == pytest.approx(band_variance(G_C, DEFAULT_BAND, w), rel=1e-12)


def test_long_road_rms_matches_band_variance():
    road = Road.iso8608("C", segment_length=5000.0, seed=1)
    assert road.road_class == "C" and road.length == 5000.0
    y = road.height(np.arange(0.0, 5000.0, 0.05))
    assert math.sqrt(np.mean(y**2)) == pytest.approx(math.sqrt(band_variance(G_C)), rel=0.02)


@pytest.mark.parametrize("level,factor", [("lower", 0.5), ("upper", 2.0)])
def test_level_scales_variance(level, factor):
    mean = Road.iso8608("C", 500.0, seed=4)
    other = Road.iso8608("C", 500.0, seed=4, level=level)
    # same phases, amplitudes scale with sqrt(G_d(n0))
    assert np.allclose(other.y_nodes, mean.y_nodes * math.sqrt(factor), rtol=1e-12, atol=1e-15)


def test_welch_psd_matches_eq1():
    fs = 20.0  # samples per metre, Nyquist 10 cycle/m > 2.83
    psd_sum = None
    for seed in (11, 12):
        road = Road.iso8608("C", 5000.0, seed=seed)
        y = road.height(np.arange(0.0, 5000.0, 1.0 / fs))
        # 16384 samples per segment: resolution 0.0012 cycle/m, ~9 bins per 0.011
        freq, pxx = welch(y, fs=fs, nperseg=16384)
        psd_sum = pxx if psd_sum is None else psd_sum + pxx
    pxx = psd_sum / 2
    edges = np.geomspace(0.015, 2.5, 11)  # interior of the band, edges skipped
    for lo, hi in zip(edges[:-1], edges[1:]):
        k = (freq >= lo) & (freq < hi)
        ratio = pxx[k].mean() / psd_displacement(freq[k], G_C).mean()
        assert ratio == pytest.approx(1.0, abs=0.15), (lo, hi, ratio)


# -------------------------------------------------------------------- determinism


def test_same_seed_same_road_different_seed_differs():
    a = Road.iso8608("ABC", 100.0, seed=0)
    b = Road.iso8608("ABC", 100.0, seed=0)
    c = Road.iso8608("ABC", 100.0, seed=1)
    assert np.array_equal(a.x_nodes, b.x_nodes) and np.array_equal(a.y_nodes, b.y_nodes)
    assert np.array_equal(a.dydx_nodes, b.dydx_nodes)
    assert not np.allclose(a.y_nodes, c.y_nodes)
    assert a.seed == 0


def test_generator_accepted_and_segments_draw_in_order():
    composite = Road.iso8608("ABC", 100.0, seed=0)
    rng = np.random.default_rng(0)
    parts = [Road.iso8608(c, 100.0, seed=rng) for c in "ABC"]
    assert parts[0].seed is None
    x = np.linspace(0.5, 99.5, 500)  # away from the blended first interval
    for k, part in enumerate(parts):
        diff = composite.height(x + 100.0 * k) - part.height(x)
        # each segment is its own realisation, shifted vertically only
        assert np.ptp(diff) < 1e-12
    # the shift that makes the junctions continuous: start where the previous ended
    offset_b = composite.height(150.0) - parts[1].height(50.0)
    assert offset_b == pytest.approx(parts[0].height(100.0) - parts[1].height(0.0), abs=1e-15)
    offset_c = composite.height(250.0) - parts[2].height(50.0)
    assert offset_c == pytest.approx(composite.height(200.0) - parts[2].height(0.0), abs=1e-15)
    assert composite.height(100.0) == pytest.approx(parts[0].height(100.0), abs=1e-15)


# ----------------------------------------------------------------------- composite


def test_composite_abc_paper_road():
    road = Road.iso8608("abc", segment_length=100.0, seed=0)
    assert road.length == 300.0
    assert road.segments == (("A", 0.0, 100.0), ("B", 100.0, 200.0), ("C", 200.0, 300.0))
    assert road.road_class is None
    assert road.band == DEFAULT_BAND and road.level == "mean"
    assert road.x_nodes[0] == 0.0 and (np.diff(road.x_nodes) > 0).all()
    assert "ABC" in repr(road) and len(repr(road)) < 80
    max_slope = np.abs(road.dydx_nodes).max()
    for junction in (100.0, 200.0):
        assert junction in road.x_nodes  # one shared node, not duplicated
        eps = 1e-9
        jump = abs(road.height(junction + eps) - road.height(junction - eps))
        assert jump <= 3 * eps * max_slope + 1e-12 * np.std(road.y_nodes)
        # no ramp hidden in the node interval after the junction either
        x = junction + np.linspace(0.0, 0.05, 51)
        assert np.abs(road.slope(x)).max() < 1.5 * max_slope


def test_composite_rms_ordering():
    road = Road.iso8608("ABC", 100.0, seed=5)
    x = np.arange(0.0, 300.0, 0.05)
    y = road.height(x)
    std = [np.std(y[(x >= s) & (x < e)]) for _, s, e in road.segments]
    assert std[0] < std[1] < std[2]
    for lo, hi in zip(std, std[1:]):
        assert 1.5 < hi / lo < 2.7  # each class doubles the RMS


def test_per_segment_lengths():
    road = Road.iso8608(["C", "a"], segment_length=[50.0, 25.5], seed=2)
    assert road.segments == (("C", 0.0, 50.0), ("A", 50.0, 75.5))
    assert road.length == 75.5


# ----------------------------------------------------------------- interpolation


def test_slope_matches_central_difference():
    road = Road.iso8608("ABC", 100.0, seed=3)
    x = np.random.default_rng(0).uniform(0.01, 299.99, 400)
    h = 1e-5
    fd = (road.height(x + h) - road.height(x - h)) / (2 * h)
    scale = np.abs(road.dydx_nodes).max()
    assert np.allclose(road.slope(x), fd, rtol=0, atol=1e-6 * scale)


@pytest.mark.parametrize("length,band", [(20.0, DEFAULT_BAND), (7.3, (0.05, 1.0))])
def test_matches_eq3_brute_force(length, band):
    road = Road.iso8608("C", length, seed=7, band=band)
    x = np.append(np.random.default_rng(1).uniform(0.0, length, 300), [0.0, length])
    y, dydx, rms, slope_rms = eq3_brute(x, G_C, length, 7, band)
    assert np.abs(road.height(x) - y).max() < 1e-4 * rms
    # The slope is the derivative of the cubic Hermite interpolant: its error is
    # O(h^3) (~6e-4 at 16 nodes per shortest wavelength) rather than O(h^4).
    assert np.abs(road.slope(x) - dydx).max() < 2e-3 * slope_rms
    # at the nodes the slopes are eq. (3)'s exact derivative
    _, dnodes, _, _ = eq3_brute(road.x_nodes, G_C, length, 7, band)
    assert np.allclose(road.dydx_nodes, dnodes, rtol=0, atol=1e-10 * slope_rms)


def test_flat_outside_road():
    road = Road.iso8608("B", 50.0, seed=0)
    assert road.height(-1.0) == road.y_nodes[0] and road.slope(-1.0) == 0.0
    assert road.height(60.0) == road.y_nodes[-1] and road.slope(60.0) == 0.0
    assert road.height(50.0) == pytest.approx(road.y_nodes[-1], abs=1e-15)
    assert road.vertical_velocity(np.array([-2.0, 55.0]), 20.0).tolist() == [0.0, 0.0]
    x = np.array([[1.0, 2.0], [3.0, 4.0]])
    assert road.height(x).shape == (2, 2) and road.slope(x).shape == (2, 2)
    assert np.allclose(road.vertical_velocity(x, 24.4), 24.4 * road.slope(x))


@pytest.mark.parametrize("bad", [np.nan, np.inf, [0.0, np.nan]])
def test_non_finite_x_raises(bad):
    road = Road.iso8608("A", 10.0, seed=0)
    with pytest.raises(ValueError, match="finite"):
        road.height(bad)
    with pytest.raises(ValueError, match="finite"):
        road.slope(bad)


# ------------------------------------------------------------------------ sample


def test_sample_paper_case():
    road = Road.iso8608("ABC", 100.0, seed=0)
    speed, dt, wb = 24.4, 1e-3, 3.04
    inp = road.sample(speed, dt, wb)
    assert isinstance(inp, RoadInputs)
    assert inp.n_steps == 12296 == math.floor(300 / 24.4 / 1e-3) + 1
    assert inp.t[0] == 0.0 and inp.t[-1] == pytest.approx(12295 * dt)
    assert inp.tau == pytest.approx(wb / speed)
    assert np.array_equal(inp.z_front, road.height(speed * inp.t))
    assert np.allclose(inp.zd_front, speed * road.slope(speed * inp.t), rtol=1e-15, atol=0)
    # eq. (20): rear at t equals front at t - tau
    tau = wb / speed
    t = inp.t[inp.t > tau + 0.1][::97]
    assert np.allclose(np.interp(t, inp.t, inp.z_rear), road.height(speed * (t - tau)), atol=1e-12)
    assert np.allclose(road.height(speed * t - wb), road.height(speed * (t - tau)), atol=1e-12)
    # rear wheel starts behind x = 0 on the flat lead-in
    lead = inp.t < tau
    assert np.all(inp.z_rear[lead] == road.y_nodes[0]) and np.all(inp.zd_rear[lead] == 0.0)
    for arr in (inp.t, inp.z_front, inp.zd_front, inp.z_rear, inp.zd_rear):
        assert not arr.flags.writeable
        with pytest.raises(ValueError):
            arr[0] = 1.0


def test_sample_cache():
    road = Road.iso8608("A", 40.0, seed=0)
    first = road.sample(20.0, 1e-3, 3.04)
    assert road.sample(20.0, 1e-3, 3.04) is first
    other = road.sample(10.0, 1e-3, 3.04)
    assert other is not first and other.n_steps == math.floor(4000 + 1e-9) + 1
    for k in range(10):  # evict: LRU keeps a bounded number of entries
        road.sample(5.0 + k, 1e-3, 3.04)
    assert road.sample(20.0, 1e-3, 3.04) is not first


@pytest.mark.parametrize(
    "speed,dt,wb,match",
    [(0.0, 1e-3, 3.0, "speed"), (-1.0, 1e-3, 3.0, "speed"), (np.nan, 1e-3, 3.0, "speed"),
     (20.0, 0.0, 3.0, "dt"), (20.0, np.inf, 3.0, "dt"), (20.0, 1e-3, -0.1, "wheelbase"),
     (20.0, 1e-3, np.nan, "wheelbase")],
)  # fmt: skip
def test_sample_validation(speed, dt, wb, match):
    road = Road.iso8608("A", 10.0, seed=0)
    with pytest.raises(ValueError, match=match):
        road.sample(speed, dt, wb)


# ------------------------------------------------------- immutability / pickling


def test_immutable_and_picklable():
    road = Road.iso8608("ABC", 100.0, seed=0)
    inp = road.sample(24.4, 1e-3, 3.04)
    with pytest.raises(AttributeError):
        road.road_class = "D"  # type: ignore[misc]
    assert not road.x_nodes.flags.writeable and not road.y_nodes.flags.writeable
    state = road.__getstate__()
    assert not any("cache" in k or "lock" in k for k in state)
    clone = pickle.loads(pickle.dumps(road))
    assert np.array_equal(clone.y_nodes, road.y_nodes)
    assert clone.segments == road.segments and clone.seed == 0
    assert not clone.y_nodes.flags.writeable
    again = clone.sample(24.4, 1e-3, 3.04)
    assert again is not inp and np.array_equal(again.z_rear, inp.z_rear)


# ---------------------------------------------------------------- measured roads


def test_from_samples_is_cubic_spline_and_shifted():
    rng = np.random.default_rng(0)
    x = 10.0 + np.cumsum(rng.uniform(0.1, 0.5, 60))
    y = rng.normal(0.0, 0.01, 60)
    road = Road.from_samples(x, y)
    assert road.road_class is None and road.segments == () and road.band is None
    assert road.x_nodes[0] == 0.0 and road.length == pytest.approx(x[-1] - x[0])
    spline = CubicSpline(x - x[0], y)
    q = rng.uniform(0.0, road.length, 200)
    assert np.allclose(road.height(q), spline(q), atol=1e-14)
    assert np.allclose(road.slope(q), spline(q, 1), atol=1e-12)
    assert "measured" in repr(road)


@pytest.mark.parametrize(
    "x,y,match",
    [([0.0], [0.0], "at least 2"), ([0.0, 1.0], [0.0], "equal length"),
     ([0.0, 1.0, 1.0], [0.0, 0.0, 0.0], "strictly increasing"),
     ([0.0, np.nan], [0.0, 0.0], "finite"), ([0.0, 1.0], [0.0, np.inf], "finite")],
)  # fmt: skip
def test_from_samples_validation(x, y, match):
    with pytest.raises(ValueError, match=match):
        Road.from_samples(x, y)


def test_csv_round_trip(tmp_path: Path):
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.uniform(0.05, 0.2, 100))
    y = rng.normal(0.0, 0.005, 100)
    road = Road.from_samples(x, y)
    path = tmp_path / "road.csv"
    road.to_csv(path)
    assert path.read_text().splitlines()[0] == "distance [m],height [m]"
    assert [p.name for p in tmp_path.iterdir()] == ["road.csv"]  # temp file replaced
    back = Road.from_csv(path)
    assert np.array_equal(back.x_nodes, road.x_nodes) and np.array_equal(back.y_nodes, road.y_nodes)
    q = rng.uniform(0.0, road.length, 100)
    assert np.allclose(back.height(q), road.height(q), atol=1e-15)
    # resampled export of a synthetic road
    synth = Road.iso8608("C", 30.0, seed=1)
    synth.to_csv(path, n_points=3001)  # overwrites atomically
    re = Road.from_csv(path)
    assert re.x_nodes.size == 3001 and re.length == pytest.approx(30.0)
    q = np.linspace(0.0, 30.0, 777)
    assert np.abs(re.height(q) - synth.height(q)).max() < 1e-3 * np.std(synth.y_nodes)
    with pytest.raises(ValueError, match="n_points"):
        synth.to_csv(path, n_points=1)


def test_csv_without_header(tmp_path: Path):
    path = tmp_path / "plain.csv"
    path.write_text("5.0,0.1\n6.0,0.2\n\n7.5,0.0\n")
    road = Road.from_csv(path)
    assert road.x_nodes.tolist() == [0.0, 1.0, 2.5]
    assert road.y_nodes.tolist() == [0.1, 0.2, 0.0]


@pytest.mark.parametrize(
    "text,line,match",
    [("distance,height\n0,0\n1,abc\n2,0\n", 3, "not a number"),
     ("0,0\n1,nan\n2,0\n", 2, "not finite"),
     ("0,0\ninf,0\n", 2, "not finite"),
     ("d,h\n0,0\n1,0\n1,0.1\n", 4, "not greater than the previous"),
     ("0,0\n1,0,5\n2,0\n", 2, "2 columns"),
     ("0,0\n1\n", 2, "2 columns"),
     ("distance,height\n0,0\n", 2, "at least 2"),
     ("0,0\nx,y\n1,1\n", 2, "not a number"),
     ("0,abc\n1,1\n2,2\n", 1, "not a number")],
)  # fmt: skip
def test_csv_malformed(tmp_path: Path, text, line, match):
    path = tmp_path / "road.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match) as err:
        Road.from_csv(path)
    assert f"line {line}:" in str(err.value) and "road.csv" in str(err.value)


# --------------------------------------------------------------- bad iso8608 args


@pytest.mark.parametrize(
    "kwargs,match",
    [({"classes": "ABX"}, "A, B, C, D, E, F, G, H"), ({"classes": ""}, "non-empty"),
     ({"classes": 3}, "classes"), ({"level": "median"}, "level"),
     ({"classes": "A", "level": "lower"}, "no lower"),
     ({"classes": "H", "level": "upper"}, "no upper"),
     ({"segment_length": 0.0}, "segment_length"), ({"segment_length": -5.0}, "segment_length"),
     ({"segment_length": np.nan}, "segment_length"),
     ({"classes": "AB", "segment_length": [100.0]}, "entries"),
     ({"classes": "AB", "segment_length": [100.0, 0.0]}, "segment_length"),
     ({"seed": 1.5}, "seed"), ({"seed": "0"}, "seed"), ({"seed": True}, "seed"), ({"seed": -1}, "seed"),
     ({"band": (2.0, 1.0)}, "band"), ({"band": (0.0, 1.0)}, "band"), ({"w": 0.0}, "w")],
)  # fmt: skip
def test_iso8608_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Road.iso8608(**kwargs)


def test_direct_constructor_validation():
    road = Road([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0])
    assert road.height(1.0) == 1.0 and road.height(0.5) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="start at 0"):
        Road([1.0, 2.0], [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        Road([0.0, 2.0, 2.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0])


def test_evaluate_and_array_lengths():
    road = Road.iso8608("BC", segment_length=np.array([30.0, 20.0]), seed=9)
    assert road.segments == (("B", 0.0, 30.0), ("C", 30.0, 50.0))
    x = np.linspace(-5.0, 55.0, 301)
    y, s = road.evaluate(x)
    assert np.array_equal(y, road.height(x)) and np.array_equal(s, road.slope(x))
    with pytest.raises(ValueError, match="increase dt"):
        road.sample(1.0, 1e-6, 3.0)  # would allocate ~5e7 samples
    with pytest.raises(ValueError, match=r"dt must be a finite number in \[1e-06, 0.1\] s"):
        road.sample(1.0, 1e-9, 3.0)  # outside the plausible range: refused before any size estimate


def test_evaluate_order_independent_and_sample_table_matches_sample() -> None:
    road = Road.iso8608("ABC", segment_length=100.0, seed=3)
    rng = np.random.default_rng(0)
    x = rng.uniform(-5.0, 305.0, 5000)
    order = np.argsort(x)
    y, s = road.evaluate(x)
    ys, ss = road.evaluate(x[order])
    np.testing.assert_array_equal(y[order], ys)
    np.testing.assert_array_equal(s[order], ss)
    table = road.sample_table(24.4, 1e-3, 3.04)
    inputs = road.sample(24.4, 1e-3, 3.04)
    np.testing.assert_array_equal(table[:, 0], inputs.z_front)
    np.testing.assert_array_equal(table[:, 3], inputs.zd_rear)
    f32 = road.sample_table(24.4, 1e-3, 3.04, dtype=np.float32)
    assert f32.dtype == np.float32 and np.allclose(f32, table, rtol=1e-6, atol=1e-9)


def test_too_short_segment_and_too_many_samples_are_value_errors() -> None:
    with pytest.raises(ValueError, match="shortest wavelength"):
        Road.iso8608("AB", segment_length=[100.0, 1e-6], seed=0)
    road = Road.iso8608("A", segment_length=100.0, seed=0)
    with pytest.raises(ValueError, match="more than the limit"):
        road.n_samples(0.1, 1e-5)
    with pytest.raises(ValueError, match="more than the limit"):
        road.sample(0.1, 1e-5, 3.04)
    with pytest.raises(ValueError, match=r"speed must be a finite number in \[0.1, 100\] m/s"):
        road.n_samples(1e-6, 1e-3)
