"""Road banks (kernels/bank.py, ``road_bank=K``): episode roads cut from long pre-synthesised roads.

The windows are checked against the bank's Road objects evaluated independently
(Road.height / Road.slope at the mapped distances), the statistics against fresh
roads, and the env paths (single, vector, options, errors) as users meet them.
"""

from __future__ import annotations

import multiprocessing
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import halfcar_env as hc
from halfcar_env.envs.single import HalfCarRoadEnv
from halfcar_env.envs.vector import HalfCarRoadVectorEnv
from halfcar_env.kernels.bank import BANK_RANGE, _bank_road, road_bank
from halfcar_env.util.memory import set_memory_budget

V, DT = 24.4, 1e-3
WB = hc.VehicleParams().wheelbase
SMALL = {"road_classes": "ABC", "segment_length": 20.0}


def _expected(bank_seed: int, classes: str, lengths: tuple[float, ...], count: int, offsets: np.ndarray) -> np.ndarray:
    """The episode's [z_f, dz_f/dt, z_r, dz_r/dt] from the module docstring's mapping, evaluated on
    the bank's Road objects (not the bank's sampled tables)."""
    roads = [_bank_road(c, count * seg, bank_seed) for c, seg in zip(classes, lengths)]
    s = V * DT
    bounds = np.concatenate(([0.0], np.cumsum(lengths)))
    n = int(np.floor(bounds[-1] / V / DT + 1e-9)) + 1
    x = V * (np.arange(n) * DT)
    k0 = [int(np.argmax(x >= bounds[q])) if q else 0 for q in range(len(classes))]
    shift = [(offsets[q] - k0[q]) * s for q in range(len(classes))]
    delta = [0.0]
    for q in range(1, len(classes)):
        b = k0[q] * s
        delta.append(delta[-1] + float(roads[q - 1].height(b + shift[q - 1])) - float(roads[q].height(b + shift[q])))
    out = np.empty((n, 4))
    for col, pos in ((0, x), (2, x - WB)):
        for k, p in enumerate(pos):
            if p < 0.0:  # the rear wheel's lead-in
                out[k, col : col + 2] = roads[0].height(offsets[0] * s), 0.0
                continue
            q = max(j for j in range(len(classes)) if p >= k0[j] * s - 1e-9)
            out[k, col] = float(roads[q].height(p + shift[q])) + delta[q]
            out[k, col + 1] = float(roads[q].slope(p + shift[q])) * V
    return out


@pytest.mark.parametrize(
    ("classes", "lengths"),
    [("ABC", (20.0,) * 3), ("C", (20.0,)), ("CA", (20.0, 20.0)), ("CCC", (20.0,) * 3),  # one bank road for all
     ("BD", (20.0, 2.0)),  # the last segment shorter than the wheelbase: the rear never reaches it
     ("ABA", (20.0, 30.0, 10.0))],  # per-segment lengths, a class twice with two lengths
)  # fmt: skip
def test_windows_are_the_bank_roads_at_the_drawn_offsets(classes: str, lengths: tuple[float, ...]) -> None:
    bank = road_bank(classes, lengths, 5, 7, V, DT, WB, np.float64)
    drawn = [bank.draw_offsets(np.random.default_rng(r)) for r in range(3)]
    offsets = np.array([np.zeros_like(bank.max_offset), bank.max_offset, *drawn])  # the extremes and 3 draws
    assert (offsets >= 0).all() and (offsets <= bank.max_offset).all()
    out = np.empty((len(offsets), bank.n, 4))
    bank.fill(out, None, offsets)
    for r in range(len(offsets)):
        want = _expected(7, classes, lengths, 5, offsets[r])
        np.testing.assert_allclose(out[r, :, 0::2], want[:, 0::2], rtol=0, atol=1e-12)  # heights [m]
        np.testing.assert_allclose(out[r, :, 1::2], want[:, 1::2], rtol=0, atol=1e-10)  # vertical speeds [m/s]


def test_lane_tables_and_float32_match_the_float64_windows() -> None:
    b64 = road_bank("ABC", 20.0, 5, 3, V, DT, WB, np.float64)
    b32 = road_bank("ABC", 20.0, 5, 3, V, DT, WB, np.float32)
    offsets = np.array([b64.draw_offsets(np.random.default_rng(r)) for r in range(20)])
    ref = np.empty((20, b64.n, 4))
    b64.fill(ref, None, offsets)
    lanes = np.array([3, 17, 16, 0, *range(18, 34)])  # two blocks, one of them whole, and lanes out of order
    own = np.full((3, b32.n + 5, 4, 16), np.nan, dtype=np.float32)
    b32.fill(own, lanes, offsets, threads=2)
    for r, lane in enumerate(lanes):
        got = own[lane // 16, : b32.n, :, lane % 16]
        for c in range(4):  # float32 rounding of each column's values
            np.testing.assert_allclose(got[:, c], ref[r, :, c], rtol=0, atol=2e-7 * np.abs(ref[r, :, c]).max())
    assert np.isnan(own[:, b32.n :]).all()  # samples past n untouched
    assert np.isnan(own[0, :, :, 1:3]).all()  # lanes not named untouched


def test_bank_episodes_have_the_statistics_of_fresh_roads() -> None:
    """Per-episode mean squares of height (demeaned) and of vertical speed: bank windows against
    fresh Road.iso8608 roads, 200 episodes each."""
    bank = road_bank("C", 100.0, 50, 0, V, DT, WB, np.float64)
    rng = np.random.default_rng(0)
    offsets = np.array([bank.draw_offsets(rng) for _ in range(200)])
    banked = np.empty((200, bank.n, 4))
    bank.fill(banked, None, offsets)
    fresh = np.array([hc.Road.iso8608("C", 100.0, seed=s).sample_table(V, DT, WB) for s in range(200)])

    def stats(t: np.ndarray) -> tuple[float, float]:
        z = t[:, :, 0]
        return float(((z - z.mean(axis=1, keepdims=True)) ** 2).mean()), float((t[:, :, 1] ** 2).mean())

    (hb, sb), (hf, sf) = stats(banked), stats(fresh)
    assert sb == pytest.approx(sf, rel=0.05)  # short wavelengths: tight
    assert hb == pytest.approx(hf, rel=0.3)  # dominated by wavelengths near the window length: loose


def test_same_seed_same_episodes_single_and_vector() -> None:
    n = 4  # fills lane by lane
    vec = HalfCarRoadVectorEnv(num_envs=n, road_bank=5, **SMALL)
    obs_v, _ = vec.reset(seed=11)
    singles = [gym.make("HalfCarRoad-v0", road_bank=5, **SMALL) for _ in range(n)]
    obs_s = np.array([e.reset(seed=11 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs_v, obs_s)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(vec._batch.road_inputs(i), e.unwrapped._batch.road_inputs(0))
    rng = np.random.default_rng(0)
    for _ in range(250):  # through each sub-env's autoreset (an episode is 82 steps)
        a = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        obs_v, r_v, term_v, trunc_v, _ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, term, trunc, _ = e.step(a[i])
            if term or trunc:
                o, _ = e.reset()
            np.testing.assert_array_equal(obs_v[i], o)
            assert r_v[i] == r
    again = HalfCarRoadVectorEnv(num_envs=n, road_bank=5, **SMALL)
    again.reset(seed=11)
    other = HalfCarRoadVectorEnv(num_envs=n, road_bank=5, road_bank_seed=1, **SMALL)
    other.reset(seed=11)
    first = HalfCarRoadVectorEnv(num_envs=n, road_bank=5, **SMALL)
    first.reset(seed=11)
    assert np.array_equal(again._batch.road_inputs(2), first._batch.road_inputs(2))
    assert not np.array_equal(other._batch.road_inputs(2), first._batch.road_inputs(2))  # another bank
    assert not np.array_equal(first._batch.road_inputs(1), first._batch.road_inputs(2))  # other offsets


def test_many_lanes_fill_on_threads_as_single_envs() -> None:
    """33 lanes (three blocks, one partial: the threaded fill) against 33 single envs."""
    n = 33
    vec = HalfCarRoadVectorEnv(num_envs=n, road_bank=5, **SMALL)
    obs_v, _ = vec.reset(seed=5)
    singles = [HalfCarRoadEnv(road_bank=5, **SMALL) for _ in range(n)]
    obs_s = np.array([e.reset(seed=5 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs_v, obs_s)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(vec._batch.road_inputs(i), e._batch.road_inputs(0))
    offsets = np.array([vec._road_specs[i][1] for i in range(n)])
    assert len({tuple(o) for o in offsets}) == n  # every lane its own window


def test_pickles_rebuild_the_bank_instead_of_copying_it() -> None:
    env = HalfCarRoadEnv(road_bank=200, **SMALL)  # a 7.9 MB bank
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.full(2, 0.3, np.float32))
    blob = pickle.dumps(env)
    assert len(blob) < 1_000_000
    clone = pickle.loads(blob)
    assert clone._road_spec[0] is env._road_spec[0]  # the process's cached bank
    for _ in range(100):  # through the next reset
        a = np.full(2, -0.2, np.float32)
        o1, r1, t1, u1, _ = env.step(a)
        o2, r2, t2, u2, _ = clone.step(a)
        np.testing.assert_array_equal(o1, o2)
        assert (r1, t1, u1) == (r2, t2, u2)
        if t1 or u1:
            np.testing.assert_array_equal(env.reset()[0], clone.reset()[0])


def test_float64_tables_are_the_float64_windows() -> None:
    env = HalfCarRoadEnv(road_bank=5, road_precision="float64", **SMALL)
    env.reset(seed=4)
    bank, offsets = env._road_spec
    want = np.empty((1, bank.n, 4))
    road_bank("ABC", 20.0, 5, 0, V, DT, WB, np.float64).fill(want, None, offsets[None])
    np.testing.assert_array_equal(env._batch.road_inputs(0), want[0])


def test_a_forked_child_resets_many_lanes() -> None:
    """The fill's thread pool is made again in a child (an inherited executor has no threads)."""
    vec = HalfCarRoadVectorEnv(num_envs=32, road_bank=5, **SMALL)
    vec.reset(seed=0)
    fresh = HalfCarRoadVectorEnv(num_envs=32, **SMALL)
    fresh.reset(seed=0)
    ctx = multiprocessing.get_context("fork")
    child = ctx.Process(target=_reset_in_child)
    child.start()
    child.join(120)
    if child.is_alive():
        child.kill()
    assert child.exitcode == 0


def _reset_in_child() -> None:
    for kwargs in ({"road_bank": 5}, {}):
        HalfCarRoadVectorEnv(num_envs=32, **SMALL, **kwargs).reset(seed=1)


def test_reset_options_and_infos() -> None:
    env = HalfCarRoadEnv(road_bank=5, **SMALL)
    _, info = env.reset(seed=0)
    assert info["road_seed"] == -1
    assert env.road is not None and env.road.length == pytest.approx(60.0, abs=V * DT)
    np.testing.assert_allclose(env.road.height(V * DT * np.arange(10)), env._batch.road_inputs(0)[:10, 0], atol=1e-9)
    _, info = env.reset(options={"seed": 5})  # a named road is that road, synthesised
    assert info["road_seed"] == 5
    want = hc.Road.iso8608("ABC", 20.0, seed=5).sample_table(V, DT, WB, dtype=np.float32)
    np.testing.assert_array_equal(env._batch.road_inputs(0), want)
    _, info = env.reset(options={"speed": 15.0, "road_classes": "B"})  # another layout and speed: its own bank
    assert info["road_seed"] == -1
    other = road_bank("B", 20.0, 5, 0, 15.0, DT, WB)
    assert env._road_spec[0] is other
    want = np.empty((1, other.n, 4), np.float32)
    other.fill(want, None, env._road_spec[1][None])
    np.testing.assert_array_equal(env._batch.road_inputs(0), want[0])
    env.reset()
    assert env._road_spec[0] is env._bank[0] and env._batch.road_inputs(0).shape[0] == env._bank[0].n


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"road_bank": 1}, r"road_bank must be 0 \(off\) or an int in \[2, 100000\], got 1"),
        ({"road_bank": -3}, "road_bank must be 0"),
        ({"road_bank": True}, "road_bank must be 0"),
        ({"road_bank": 2.0}, "road_bank must be 0"),
        ({"road_bank": BANK_RANGE[1] + 1}, "road_bank must be 0"),
        ({"road_bank_seed": -1}, r"road_bank_seed must be an int in \[0, 2\*\*63 - 1\]"),
        ({"road_bank": 5, "road_seed": 3}, "does not combine with a fixed road"),
        ({"road_bank": 5, "vary_road": False}, "does not combine with a fixed road"),
        ({"road_bank": 5, "mode": "design"}, "does not combine with mode='design'"),
        ({"road_bank": 5, "speed_profile": [(0.0, 10.0), (2.0, 20.0)]}, "does not combine with speed_profile"),
        ({"road_bank": 5, "road_events": [{"kind": "bump", "height": 0.05, "length": 1.0, "position": 5.0}]},
         "does not combine with road_events"),
    ],
)  # fmt: skip
def test_bad_bank_options_are_refused(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("HalfCarRoad-v0", **{**SMALL, **kwargs})


def test_bank_errors_name_the_problem() -> None:
    """At construction, before any synthesis (and for banks of reset options, at that reset)."""
    with pytest.raises(ValueError, match="road_prefetch .* road_bank .* pass one of them"):
        HalfCarRoadVectorEnv(num_envs=2, road_bank=5, road_prefetch=True)
    with pytest.raises(ValueError, match=r"road_bank=2 is too short for segments of \[2.0, 2.0, 2.0\] m: "
                                         r".*use road_bank >= 3"):  # fmt: skip
        HalfCarRoadEnv(road_bank=2, road_classes="CCC", segment_length=2.0)  # the rear leaves segment 0 after 5 m
    HalfCarRoadEnv(road_bank=3, road_classes="CCC", segment_length=2.0).reset(seed=0)  # the K it names works
    with pytest.raises(ValueError, match=r"bank roads of 1e\+07 m; .* use road_bank <= 1000"):
        HalfCarRoadEnv(road_bank=100_000)
    with pytest.raises(ValueError, match=r"samples its bank roads 100000001 times, more than the limit 20000000"):
        HalfCarRoadEnv(road_bank=1000, speed=1.0)
    set_memory_budget(50_000_000)
    try:
        with pytest.raises(ValueError, match="a road bank of 1000 x 100 m"):
            HalfCarRoadEnv(road_bank=1000)
    finally:
        set_memory_budget(None)
    env = HalfCarRoadEnv(road_bank=1000, segment_length=100.0)
    with pytest.raises(ValueError, match=r"bank roads of 200000 m; .* use road_bank <= 500"):
        env.reset(seed=0, options={"segment_length": 200.0})  # a longer segment from the reset options
    bank = road_bank("ABC", 20.0, 5, 0, V, DT, WB)
    with pytest.raises(ValueError, match="bank offsets must lie in"):
        bank.fill(np.empty((1, bank.n, 4), np.float32), None, bank.max_offset[None] + 1)
    with pytest.raises(ValueError, match="out must have the bank's dtype float32"):
        bank.fill(np.empty((1, bank.n, 4)), None, np.zeros((1, 3), dtype=np.int64))


def test_check_env_and_rendering_with_a_bank() -> None:
    check_env(HalfCarRoadEnv(road_bank=5, **SMALL), skip_render_check=True)
    vec = HalfCarRoadVectorEnv(num_envs=2, road_bank=5, render_mode="rgb_array", **SMALL)
    vec.reset(seed=0)
    vec.step(np.zeros((2, 2), np.float32))
    frames = vec.render()
    assert frames is not None and len(frames) == 2 and frames[0].ndim == 3 and frames[0].std() > 0
