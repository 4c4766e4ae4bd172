"""Batched road synthesis (kernels/roads.py) gives Road.iso8608(...).sample_table(...) bit for bit;
road/eq3.py's transforms do not depend on the batch; roads agree with the previous version."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.kernels.layout import LANES
from halfcar_env.kernels.roads import road_layout, sample_iso_roads
from halfcar_env.road.eq3 import Eq3Buffers, eq3_segment, segment_sums
from halfcar_env.road.iso8608 import DEFAULT_BAND

WB = hc.VehicleParams().wheelbase
SEEDS = [0, 7, 12345, 2**63 - 2, 99]


def bits(a: np.ndarray) -> np.ndarray:
    return a.view(np.uint64 if a.dtype == np.float64 else np.uint32)


@pytest.mark.parametrize("classes, seg, speed, dt", [
    ("ABC", 100.0, 24.4, 1e-3), ("ABC", (40.0, 30.0, 20.0), 10.0, 5e-4), ("C", 37.5, 40.0, 1e-3), ("DE", (30.0, 20.0), 24.4, 1e-3),
])  # fmt: skip
def test_batched_tables_equal_road_sample_table(classes: str, seg, speed: float, dt: float) -> None:
    roads = [hc.Road.iso8608(classes, seg, seed=s) for s in SEEDS]
    layout = road_layout(classes, seg)
    assert np.array_equal(bits(layout.x_nodes), bits(roads[0].x_nodes))
    n = roads[0].n_samples(speed, dt)
    out64 = np.full((len(SEEDS), n + 3, 4), np.nan)
    assert sample_iso_roads(SEEDS, classes, seg, speed, dt, WB, out64) == n
    rng = np.random.default_rng(0)
    lanes = rng.choice(3 * LANES, size=len(SEEDS), replace=False)  # scattered lanes, partial blocks
    own = np.full((3, n + 2, 4, LANES), -7.0, dtype=np.float32)
    sample_iso_roads(SEEDS, classes, seg, speed, dt, WB, own, lanes)
    for r, road in enumerate(roads):
        np.testing.assert_array_equal(bits(out64[r, :n]), bits(road.sample_table(speed, dt, WB)))
        assert np.isnan(out64[r, n:]).all()  # samples past n untouched
        blk, d = divmod(int(lanes[r]), LANES)
        ref32 = road.sample_table(speed, dt, WB, dtype=np.float32)
        np.testing.assert_array_equal(bits(own[blk, :n, :, d]), bits(ref32))
    untouched = np.ones(3 * LANES, dtype=bool)
    untouched[lanes] = False
    free = [i for i in range(3 * LANES) if untouched[i]]
    assert all((own[i // LANES, :, :, i % LANES] == -7.0).all() for i in free)


def test_whole_blocks_and_threads() -> None:
    seeds = list(range(32))
    n = hc.Road.iso8608("ABC", 100.0, seed=0).n_samples(24.4, 1e-3)
    a = np.zeros((2, n, 4, LANES), dtype=np.float32)
    b = np.zeros_like(a)
    sample_iso_roads(seeds, "ABC", 100.0, 24.4, 1e-3, WB, a, np.arange(32))
    sample_iso_roads(seeds, "ABC", 100.0, 24.4, 1e-3, WB, b, np.arange(32), threads=2)
    np.testing.assert_array_equal(bits(a), bits(b))
    ref = hc.Road.iso8608("ABC", 100.0, seed=17).sample_table(24.4, 1e-3, WB, dtype=np.float32)
    np.testing.assert_array_equal(bits(a[1, :, :, 1]), bits(ref))


def test_envs_reset_with_the_same_roads_as_before() -> None:
    """A reset's table equals the Road of the seed it reports (single and vector env)."""
    import gymnasium as gym

    env = gym.make("HalfCarRoad-v0")
    _, info = env.reset(seed=3)
    road = hc.Road.iso8608("ABC", 100.0, seed=info["road_seed"])
    u = env.unwrapped
    np.testing.assert_array_equal(u._batch.road_inputs(0), road.sample_table(24.4, 1e-3, WB, dtype=np.float32))
    assert u.road.seed == info["road_seed"] and np.array_equal(u.road.y_nodes, road.y_nodes)  # built on first use
    venv = gym.make_vec("HalfCarRoad-v0", num_envs=3, vectorization_mode="vector_entry_point")
    _, vinfo = venv.reset(seed=3)
    assert vinfo["road_seed"][0] == info["road_seed"]
    np.testing.assert_array_equal(venv.unwrapped._batch.road_inputs(0), u._batch.road_inputs(0))


# ------------------------------------------------------------------ road/eq3.py


def test_roads_equal_the_previous_synthesis_to_1e_12() -> None:
    """Same seed, same road across versions: tests/data holds values of the scipy.fft synthesis
    (before road/eq3.py); ducc0's transforms and the direct sums round differently, so the
    roads agree to ~1e-13 of each column's largest value, not bit for bit."""
    from halfcar_env.road.lead_in import lead_in

    ref = json.loads((Path(__file__).parent / "data" / "roads_before_ducc0.json").read_text())
    assert len(ref["cases"]) == 9
    for c in ref["cases"]:
        road = hc.Road.iso8608(c["classes"], c["segment_length"], seed=c["seed"])
        table = road.sample_table(c["speed"], c["dt"], WB)
        assert table.shape[0] == c["n_samples"]
        close = _within(1e-12)
        close(table[c["sample_index"]], c["table"], np.array(c["table_scale"]))  # per column
        y_scale, s_scale = np.abs(road.y_nodes).max(), np.abs(road.dydx_nodes).max()
        close(road.y_nodes[c["node_index"]], c["y_nodes"], y_scale)
        close(road.dydx_nodes[c["node_index"]], c["dydx_nodes"], s_scale)
        lead, spectral = lead_in(road, 12.0)
        assert spectral == c["lead_spectral"]
        close(lead.y_nodes[c["lead_index"]], c["lead_y"], y_scale)
        close(lead.dydx_nodes[c["lead_index"]], c["lead_dydx"], s_scale)


def _within(rel: float):  # type: ignore[no-untyped-def]
    def check(a: np.ndarray, b: list, scale: np.ndarray | float) -> None:
        err = np.abs(a - np.asarray(b)) / scale
        assert err.max() < rel, f"{err.max():.3g} of the scale, more than {rel:g}"
    return check


@pytest.mark.parametrize("length, split", [(100.0, 4), (13.5, 2), (37.5, 1)])
def test_segment_sums_do_not_depend_on_the_batch(length: float, split: int) -> None:
    """A road's transform has the same bits alone, in any batch and any slot (eq3 docstring),
    whether its N splits by 4, by 2 or not at all (padded to whole blocks of rows)."""
    seg = eq3_segment(hc.ROAD_CLASSES["C"], length, DEFAULT_BAND, 2.0)
    assert seg.split == split
    psi = np.random.default_rng(1).uniform(0.0, 2.0 * np.pi, (9, seg.m))
    alone = [segment_sums(seg, psi[r : r + 1]) for r in range(9)]
    for roads in (2, 3, 5, 8, 9):
        sums, ends = segment_sums(seg, psi[:roads])
        for r in range(roads):
            assert sums[:, :, r].tobytes() == alone[r][0][:, :, 0].tobytes()
            assert ends[r].tobytes() == alone[r][1][0].tobytes()
    z = np.fft.ifft(_coefficients_of(seg, psi[0]), n=seg.n_fft) * seg.n_fft  # an independent transform
    np.testing.assert_allclose(alone[0][0][:, :, 0].T, z, rtol=0, atol=1e-12 * np.abs(z).max())


def _coefficients_of(seg, psi: np.ndarray) -> np.ndarray:
    c = seg.amps * np.exp(1j * psi)
    return np.stack((c, c * 2j * np.pi * seg.centres))


def test_reused_buffers_are_cleared_for_fewer_harmonics() -> None:
    """Two segments with the same transform shape but fewer harmonics in the second share buffers."""
    long, short = (eq3_segment(hc.ROAD_CLASSES["B"], L, DEFAULT_BAND, 2.0) for L in (100.0, 99.6))
    assert (long.n_fft, long.split) == (short.n_fft, short.split) and short.m < long.m
    buf = Eq3Buffers(long.split, long.n_fft, 3)
    rng = np.random.default_rng(2)
    segment_sums(long, rng.uniform(0, 2 * np.pi, (3, long.m)), buf)
    psi = rng.uniform(0, 2 * np.pi, (2, short.m))
    reused = segment_sums(short, psi, buf)[0].copy()
    assert reused.tobytes() == segment_sums(short, psi)[0].tobytes()
    with pytest.raises(ValueError, match="do not fit"):
        segment_sums(short, rng.uniform(0, 2 * np.pi, (5, short.m)), buf)
    with pytest.raises(ValueError, match="psi must be"):
        segment_sums(short, psi[:, :-1], buf)


def test_sincos_is_within_one_ulp() -> None:
    from halfcar_env.road.eq3 import _coefficients

    psi = np.concatenate(([0.0, np.pi / 4, np.pi / 2, np.pi, 1.5 * np.pi, np.nextafter(2 * np.pi, 0.0)],
                          np.random.default_rng(3).uniform(0.0, 2.0 * np.pi, 20_000)))  # fmt: skip
    m = psi.size
    x = np.zeros((1, 2, 1, m), dtype=np.complex128)
    ones = np.ones(m)
    _coefficients(psi[None], ones, ones, ones, ones, np.zeros(m), np.ones((1, m), dtype=np.complex128), x,
                  np.empty((1, 2)))  # fmt: skip
    c, s = x[0, 0, 0].real, x[0, 0, 0].imag  # A = 1: the cos and sin of the phases
    for ours, ref in ((c, np.cos(psi)), (s, np.sin(psi))):
        # within 1 ulp of libm's (itself within 1 ulp); near a zero, within 1e-25 (the
        # two-part pi/2 of the reduction): absolute errors far below a coefficient's ulp
        assert (np.abs(ours - ref) <= np.maximum(np.spacing(np.abs(ref)), 1e-25)).all()
