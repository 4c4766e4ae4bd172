"""Road prefetching (kernels/prefetch.py): the same bits as synthesising at the reset, always.

With ``road_prefetch=True`` the vector env synthesises the roads its lanes will draw
next in the background; a lane takes a prefetched table only if its seed and road key
match. These tests compare
envs with and without prefetching step by step (autoresets, reseeding, options,
whole and partial blocks) and the prefetcher's hand-over against direct synthesis.
"""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest

import halfcar_env as hc
from halfcar_env.kernels.layout import LANES
from halfcar_env.kernels.prefetch import RoadPrefetch, whole_blocks
from halfcar_env.kernels.roads import sample_iso_roads

WB = hc.VehicleParams().wheelbase
SHORT = {"segment_length": 20.0}  # 60 m, 246 control steps per episode


def _vec(n: int, prefetch: bool, **kwargs) -> gym.vector.VectorEnv:
    return gym.make_vec("HalfCarRoad-v0", num_envs=n, vectorization_mode="vector_entry_point",
                        road_prefetch=prefetch, **{**SHORT, **kwargs})  # fmt: skip


def _drive(env: gym.vector.VectorEnv, steps: int, reseed_at: tuple[int, ...] = (), options_at: tuple[int, ...] = ()):
    """Observations, rewards and road seeds of ``steps`` random-action steps (a few manual resets)."""
    rng = np.random.default_rng(1)
    obs, info = env.reset(seed=5)
    trace = [(obs.copy(), np.zeros(env.num_envs), info["road_seed"].copy())]
    for k in range(steps):
        if k in reseed_at:
            obs, info = env.reset(seed=100 + k)
            trace.append((obs.copy(), np.zeros(env.num_envs), info["road_seed"].copy()))
        if k in options_at:
            obs, info = env.reset(options={"road_classes": "D"})
            trace.append((obs.copy(), np.zeros(env.num_envs), info["road_seed"].copy()))
        obs, r, _, _, info = env.step(rng.uniform(-1, 1, (env.num_envs, 2)).astype(np.float32))
        trace.append((obs.copy(), r.copy(), info["road_seed"].copy()))
    return trace


@pytest.mark.parametrize(("n", "kwargs"), [(40, {}), (16, {"actuator": "semi_active"}), (3, {"randomize": {"m_s": (0.8, 1.2)}})])
def test_prefetching_gives_the_same_episodes_bit_for_bit(n: int, kwargs: dict) -> None:
    """Three autoresets (all lanes together; 40 lanes: two whole blocks and the last, partial one)."""
    on, off = _vec(n, True, **kwargs), _vec(n, False, **kwargs)
    a, b = _drive(on, 800), _drive(off, 800)
    for (oa, ra, sa), (ob, rb, sb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(sa, sb)
    pre = on.unwrapped._batch.prefetch
    assert pre.hits == 3 * n and pre.misses == n  # every autoreset hit; the first reset cannot
    assert len(np.unique(np.concatenate([s for _, _, s in a]))) == 4 * n  # a fresh road every episode
    assert off.unwrapped._batch.prefetch.hits == 0
    on.close()
    off.close()


def test_reseeding_and_options_miss_the_prefetch_and_change_nothing() -> None:
    on, off = _vec(20, True), _vec(20, False)
    a = _drive(on, 700, reseed_at=(100,), options_at=(400,))
    b = _drive(off, 700, reseed_at=(100,), options_at=(400,))
    for (oa, ra, sa), (ob, rb, sb) in zip(a, b, strict=True):
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(sa, sb)
    pre = on.unwrapped._batch.prefetch
    assert pre.misses >= 3 * 20 and pre.hits > 0  # the first reset, the reseed and the options missed
    on.close()
    off.close()


def test_road_prefetch_is_validated_and_the_env_pickles_while_prefetching() -> None:
    with pytest.raises(ValueError, match="road_prefetch"):
        _vec(2, "yes")  # type: ignore[arg-type]
    env = _vec(20, True)
    env.reset(seed=0)  # a prefetch is under way
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    a = np.zeros((20, 2), dtype=np.float32)
    for _ in range(300):  # through an autoreset: the clone synthesises, the original takes
        o1, r1, *_ = env.step(a)
        o2, r2, *_ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
    assert env.unwrapped._batch.prefetch.hits == 20 and clone._batch.prefetch.hits == 0
    env.close()
    clone.close()


def test_whole_blocks() -> None:
    assert whole_blocks(np.arange(40), 40).tolist() == [0, 1, 2]  # the last block has 8 lanes
    assert whole_blocks(np.arange(1, 40), 40).tolist() == [1, 2]
    assert whole_blocks(np.array([0, 16, 17]), 18).tolist() == [1]
    assert whole_blocks(np.array([], dtype=np.int64), 18).tolist() == []


def test_take_hands_over_matching_whole_blocks_only() -> None:
    """Lanes 0-47 (three blocks) prefetched; at the take, block 1 has one wrong seed and block 2
    only some lanes reset: block 0 is copied, the others synthesise. The result is direct
    synthesis, bit for bit, and lanes not reset keep their tables."""
    classes, seg, speed, dt = "C", 20.0, 24.4, 1e-3
    key = (classes, repr(seg), speed, dt, WB)
    n_lanes = 48
    n = hc.Road.iso8608(classes, seg, seed=0).n_samples(speed, dt)
    own = np.full((3, n, 4, LANES), -1.0, dtype=np.float32)
    pre = RoadPrefetch(n_lanes)
    ids = np.arange(n_lanes)
    guess = list(range(1000, 1000 + n_lanes))
    pre.start(ids, guess, key, classes, seg, own)
    seeds = list(guess)
    seeds[20] = 7  # block 1: a wrong guess for one lane
    reset = np.arange(40)  # block 2: lanes 32-39 of 32-47
    got, own2 = pre.take(reset, seeds[:40], key, n, own)
    assert own2 is own  # not every block hit: copied, not swapped
    assert got.tolist() == [True] * 16 + [False] * 24
    assert (pre.hits, pre.misses) == (16, 24)
    sample_iso_roads([s for s, g in zip(seeds[:40], got) if not g], classes, seg, speed, dt, WB, own, reset[~got])
    ref = np.zeros_like(own)
    sample_iso_roads(seeds[:40], classes, seg, speed, dt, WB, ref, reset)
    np.testing.assert_array_equal(own[:, :, :, :][0], ref[0])
    np.testing.assert_array_equal(own[1], ref[1])
    np.testing.assert_array_equal(own[2, :, :, :8], ref[2, :, :, :8])
    assert (own[2, :, :, 8:] == -1.0).all()  # lanes 40-47 were not reset
    pre.close()


def test_every_lane_hitting_swaps_the_tables_and_a_changed_key_misses() -> None:
    classes, seg, speed, dt = "B", 20.0, 20.0, 1e-3
    key = (classes, repr(seg), speed, dt, WB)
    n = hc.Road.iso8608(classes, seg, seed=0).n_samples(speed, dt)
    own = np.zeros((2, n, 4, LANES), dtype=np.float32)
    pre = RoadPrefetch(20)
    seeds = list(range(20))
    pre.start(np.arange(20), seeds, key, classes, seg, own)
    got, new = pre.take(np.arange(20), seeds, key, n, own)
    assert got.all() and new is not own and pre.table is own  # swapped
    ref = np.zeros_like(own)
    sample_iso_roads(seeds, classes, seg, speed, dt, WB, ref, np.arange(20))
    np.testing.assert_array_equal(new[:, :, :, :], ref)
    pre.start(np.arange(20), seeds, key, classes, seg, new)
    got, same = pre.take(np.arange(20), seeds, (classes, repr(seg), 21.0, dt, WB), n, new)  # another speed
    assert not got.any() and same is new
    pre.close()
