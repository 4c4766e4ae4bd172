"""Batched road synthesis (kernels/roads.py) gives Road.iso8608(...).sample_table(...) bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.kernels.layout import LANES
from halfcar_env.kernels.roads import road_layout, sample_iso_roads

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
