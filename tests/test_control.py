"""The control-interval driver against the core kernel and a dense textbook reference."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest
from reference import dense_newmark

import halfcar_env as hc
from halfcar_env.envs.config import EnvConfig
from halfcar_env.envs.observations import observation_layout
from halfcar_env.envs.rewards import reward_terms
from halfcar_env.envs.single import HalfCarRoadEnv
from halfcar_env.kernels import backend as L
from halfcar_env.kernels import interval, newmark
from halfcar_env.kernels import layout as C
from halfcar_env.kernels.actuators import woodbury
from halfcar_env.kernels.backend import BuildChooser

P = hc.VehicleParams()
X = np.asarray(hc.DEFAULT_DESIGN)
DT = 1e-3
SPEED = 24.4


def short_road(seed: int = 3) -> hc.Road:
    return hc.Road.iso8608("ABC", [10.0, 10.0, 10.0], seed=seed)


def make_batch(n: int = 1, road: hc.Road | None = None, **kwargs) -> tuple[L.LaneBatch, EnvConfig]:
    kwargs.setdefault("observation", "full_state")
    cfg = EnvConfig.from_kwargs(road_seed=0, **kwargs)
    b = cfg.make_batch(n)
    road = road or short_road()
    for i in range(n):
        b.load_road([i], road, cfg.speed, cfg.dt, P.wheelbase)
    b.reset(np.arange(n), L.equilibrium(X, P, b.road_start(np.arange(n))))
    return b, cfg


class Outs:
    """Stacked step outputs of LaneBatch.step: (steps, n) rewards, (steps, N_FLAG, n) flags,
    (steps, N_COUNT, n) counts, (steps, N_OUT, n) scalars, (steps, n, N_VEC) vectors."""

    def __init__(self, steps: list[L.StepResult]) -> None:
        self.reward, self.flags, self.counts, self.out, self.vec = (
            np.array([getattr(r, f) for r in steps]) for f in ("reward", "flags", "counts", "out", "vec"))
        self.ended = np.array([r.ended for r in steps])

    def lane(self, name: str, lane: int = 0) -> np.ndarray:
        """(steps,) for the reward, a flag, a count or an OUT row; (steps, k) for a VEC column group."""
        if name == "reward":
            return self.reward[:, lane]
        if name in C.FLAG_NAMES:
            return self.flags[:, C.FLAG_NAMES.index(name), lane]
        if name in C.COUNT_NAMES:
            return self.counts[:, C.COUNT_NAMES.index(name), lane]
        if name in C.OUT:
            return self.out[:, C.OUT[name], lane]
        return self.vec[:, lane, C.VEC[name]]


def rollout(b: L.LaneBatch, actions: np.ndarray) -> tuple[np.ndarray, Outs]:
    """Obs (steps, n, obs) and outputs under actions (steps, n, 2)."""
    steps = [b.step(np.ascontiguousarray(a, dtype=np.float64)) for a in actions]
    return np.array([r.obs for r in steps]), Outs(steps)


def build_step(b: L.LaneBatch, build: str, a: np.ndarray) -> L.StepResult:
    """One control step of ``b`` through the named kernel build ("serial" or "parallel"),
    called directly (LaneBatch.step picks a build itself)."""
    n = b.n_lanes
    fn = interval.interval_serial if build == "serial" else interval.interval_parallel
    obs, reward = np.empty((n, b.obs_dim), np.float32), np.empty(n)
    flags, counts = np.empty((C.N_FLAG, n), bool), np.empty((C.N_COUNT, n), np.int64)
    out, vec = np.empty((C.N_OUT, n)), np.empty((n, C.N_VEC))  # C-contiguous, as LaneBatch.step passes them
    bad, ended = fn(b.blocks, b.consts, b.shared, b.own, b.lanes, b.vdt, b.ptab, a, b.queue, b.head, obs, reward,
                    flags, counts, out, vec)  # fmt: skip
    assert bad == -1
    b.head += 1
    return L.StepResult(obs, reward, flags, counts, out, vec, ended)


def road_table(b: L.LaneBatch, lane: int = 0) -> np.ndarray:
    return b.road_inputs(lane).astype(np.float64)


def dense_reference(table: np.ndarray, n_steps: int, C_mat: np.ndarray, u: np.ndarray) -> tuple[np.ndarray, ...]:
    """Dense Newmark on the float32 road with constant actuator forces u from t_1 on."""
    M, K = hc.mass_matrix(P), hc.stiffness_matrix(X, P)[0]
    F = np.zeros((n_steps, 5))
    F[:, 3] = P.k_tf * table[:n_steps, 0] + P.c_tf * table[:n_steps, 1]  # eq. (13)
    F[:, 4] = P.k_tr * table[:n_steps, 2] + P.c_tr * table[:n_steps, 3]
    F[1:] += hc.actuator_matrix(P) @ u
    x0 = L.equilibrium(X, P, table[:1])[:, 0]
    return dense_newmark(M, C_mat, K, F, x0[:5], x0[5:10], DT)


# ---------------------------------------------------------------------- roads


@pytest.mark.parametrize("speed", [24.4, 7.3, 41.0])
def test_sample_road_matches_road_sample(speed: float) -> None:
    for road in (short_road(1), hc.Road.from_samples([0.0, 0.7, 1.1, 3.0, 9.5, 12.0], [0, 0.01, -0.02, 0.0, 0.03, 0.01])):
        ri = road.sample(speed, DT, P.wheelbase)
        ref = np.stack([ri.z_front, ri.zd_front, ri.z_rear, ri.zd_rear], axis=1)
        got = road.sample_table(speed, DT, P.wheelbase, out=np.empty((ref.shape[0] + 5, 4)))
        assert got.shape == ref.shape
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-15)
        f32 = road.sample_table(speed, DT, P.wheelbase, dtype=np.float32)
        assert f32.dtype == np.float32
        np.testing.assert_allclose(f32, ref, rtol=1e-6, atol=1e-9)


def test_sample_road_rejects_small_buffer() -> None:
    with pytest.raises(ValueError, match="out must have shape"):
        short_road().sample_table(SPEED, DT, P.wheelbase, out=np.empty((10, 4)))


# ---------------------------------------------------------------------- dynamics


def test_zero_action_matches_simulate() -> None:
    """Passive car: the control driver and the population kernel agree (float32 road)."""
    road = short_road()
    b, cfg = make_batch(1, road)
    n_steps = (b.lanes[0, C.LANE_NLEN] - 1) // cfg.n_sub
    _, outs = rollout(b, np.zeros((n_steps, 1, 2)))
    sim = hc.simulate(X, road)
    ref = np.concatenate([sim.z, sim.zd]).T[cfg.n_sub :: cfg.n_sub][:n_steps]
    got = outs.lane("state")[:]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-6 * np.abs(ref).max())
    # interval means of the paper's signals (eqs. 22-24) from the same samples
    acc2 = (sim.zdd[0, 1 : 1 + cfg.n_sub] ** 2).mean()
    np.testing.assert_allclose(outs.lane("mean_acc2")[0], acc2, rtol=1e-4)
    ef = (sim.tire_deflection_front[1 : 1 + cfg.n_sub] ** 2).mean()
    np.testing.assert_allclose(outs.lane("mean_tire_front2")[0], ef, rtol=1e-4)


def test_active_constant_force_matches_dense_newmark() -> None:
    b, cfg = make_batch(1, actuator="active")
    u = np.array([0.3, -0.7])
    table = road_table(b)
    n_int = (table.shape[0] - 1) // cfg.n_sub
    x, v, a = dense_reference(table, n_int * cfg.n_sub + 1, hc.damping_matrix(X, P)[0], u * cfg.max_force)
    _, outs = rollout(b, np.tile(u, (n_int, 1, 1)))
    ref = np.concatenate([x, v], axis=1)[cfg.n_sub :: cfg.n_sub]
    got = outs.lane("state")[:]
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_array_equal(outs.lane("force")[:], np.tile(u * cfg.max_force, (n_int, 1)))
    # mean power u . d(deflection)/dt over the first interval's samples 1..n_sub
    rate = np.stack([v[:, 1] - P.a * v[:, 2] - v[:, 3], v[:, 1] + P.b * v[:, 2] - v[:, 4]], axis=1)
    power = (rate[1 : 1 + cfg.n_sub] @ (u * cfg.max_force)).mean()
    np.testing.assert_allclose(outs.lane("mean_power")[0], power, rtol=1e-9)


def test_semi_active_constant_damping_matches_dense_newmark() -> None:
    """Validates the in-kernel rank-2 update of K_hat^-1 for the new dampers."""
    b, cfg = make_batch(1, actuator="semi_active")
    c_f, c_r = 2000.0, 6000.0
    act = np.array([2 * (c_f - cfg.c_min) / (cfg.c_max - cfg.c_min) - 1, 2 * (c_r - cfg.c_min) / (cfg.c_max - cfg.c_min) - 1])
    Xs = X.copy()
    Xs[3], Xs[5] = c_f, c_r
    table = road_table(b)
    n_int = (table.shape[0] - 1) // cfg.n_sub
    x, v, _ = dense_reference(table, n_int * cfg.n_sub + 1, hc.damping_matrix(Xs, P)[0], np.zeros(2))
    _, outs = rollout(b, np.tile(act, (n_int, 1, 1)))
    ref = np.concatenate([x, v], axis=1)[cfg.n_sub :: cfg.n_sub]
    np.testing.assert_allclose(outs.lane("state")[:], ref, rtol=0, atol=1e-10 * np.abs(ref).max())
    np.testing.assert_allclose(outs.lane("damping")[-1], [c_f, c_r], rtol=1e-14)


def test_woodbury_inverse_matches_numpy() -> None:
    cfg = EnvConfig.from_kwargs(actuator="semi_active", road_seed=0)
    b = cfg.make_batch(3)
    rng = np.random.default_rng(0)
    nm = newmark.newmark_constants(DT)
    for lane in range(3):
        c_f, c_r = rng.uniform(cfg.c_min, cfg.c_max, 2)
        blk = b.blocks[0].reshape(C.CONTROL_ROWS, C.LANES)
        blk[C.ROW_DAMP + 1, lane], blk[C.ROW_DAMP + 2, lane] = c_f, c_r
        woodbury(b.blocks[0], lane, P.a, P.b, nm[1])
        Xs = X.copy()
        Xs[3], Xs[5] = c_f, c_r
        K_hat = hc.stiffness_matrix(Xs, P)[0] + nm[1] * hc.damping_matrix(Xs, P)[0] + nm[0] * hc.mass_matrix(P)
        ref = np.linalg.inv(K_hat)
        packed = blk[C.ROW_KINV : C.ROW_KINV + 15, lane]
        np.testing.assert_allclose(packed, [ref[i, j] for i, j in C.KINV_PACKING], rtol=1e-10, atol=1e-18)


def test_actuator_lag_first_order() -> None:
    lag = 0.02
    b, cfg = make_batch(1, actuator_lag=lag)
    _, outs = rollout(b, np.ones((5, 1, 2)))
    k = np.arange(1, 6) * cfg.n_sub
    expected = cfg.max_force * (1.0 - np.exp(-k * cfg.dt / lag))  # F_k = F (1 - e^{-k dt/lag})
    np.testing.assert_allclose(outs.lane("force")[:][:, 0], expected, rtol=1e-12)


def test_actuator_delay_shifts_commands() -> None:
    b, cfg = make_batch(1, actuator_delay=2)
    acts = np.array([[[0.1, -0.2]], [[0.3, 0.4]], [[-0.5, 0.6]], [[0.7, -0.8]], [[0.0, 0.0]]])
    _, outs = rollout(b, acts)
    applied = outs.lane("force")[:] / cfg.max_force
    np.testing.assert_allclose(applied[:2], 0.0)
    np.testing.assert_allclose(applied[2:], acts[:3, 0], rtol=1e-15)


def test_semi_active_clips_and_delay_holds_passive_damping() -> None:
    b, cfg = make_batch(1, actuator="semi_active", actuator_delay=1)
    _, outs = rollout(b, np.array([[[5.0, -9.0]], [[0.0, 0.0]]]))
    np.testing.assert_allclose(outs.lane("damping")[0], np.clip(X[[3, 5]], cfg.c_min, cfg.c_max))
    np.testing.assert_allclose(outs.lane("damping")[1], [cfg.c_max, cfg.c_min])


def test_reward_terms_match_reference_function() -> None:
    b, cfg = make_batch(2, reward_weights={"seat_acc": 2.0, "effort": 0.3})
    _, outs = rollout(b, np.random.default_rng(1).uniform(-1, 1, (6, 2, 2)))
    for reward, out, vec in zip(outs.reward, outs.out, outs.vec):  # lag 0: the force, so the effort, is constant
        eff = 0.5 * (vec[:, C.VEC["force"]] ** 2).sum(axis=1)
        means = out[C.OUT_MEAN_ACC2], out[C.OUT_MEAN_TIRE_FRONT2], out[C.OUT_MEAN_TIRE_REAR2]
        terms = reward_terms(*means, eff, cfg.reward_weights, cfg.max_force)
        r = C.OUT_REWARD_TERMS
        np.testing.assert_allclose(out[r:r + 4].T, terms, rtol=1e-12)
        np.testing.assert_allclose(reward, terms.sum(axis=1), rtol=1e-12)
        np.testing.assert_array_equal(vec[:, C.VEC["reward_vector"]], -np.stack(means, axis=1))


def test_travel_limit_and_liftoff_counts_match_recount() -> None:
    """Counts per substep and per suspension/tire, recounted from a dense reference."""
    lim = 0.004
    force = 3.0e4  # pulls both wheels up hard (negative extends = compresses): lift-off
    b, cfg = make_batch(1, max_force=force, travel_limit=lim)
    u = np.array([-1.0, -1.0])
    table = road_table(b)
    n_int = 8
    x, v, _ = dense_reference(table, n_int * cfg.n_sub + 1, hc.damping_matrix(X, P)[0], u * force)
    _, outs = rollout(b, np.tile(u, (n_int, 1, 1)))
    defl = np.stack([x[:, 1] - P.a * x[:, 2] - x[:, 3], x[:, 1] + P.b * x[:, 2] - x[:, 4]], axis=1)[1:]
    L_f, L_r = P.static_wheel_loads
    tire_f = L_f + P.k_tf * (table[1 : len(x), 0] - x[1:, 3]) + P.c_tf * (table[1 : len(x), 1] - v[1:, 3])
    tire_r = L_r + P.k_tr * (table[1 : len(x), 2] - x[1:, 4]) + P.c_tr * (table[1 : len(x), 3] - v[1:, 4])
    hits = (np.abs(defl) > lim).sum()
    lifts = (tire_f < 0).sum() + (tire_r < 0).sum()
    assert hits > 0 and lifts > 0
    assert outs.lane("episode_hits")[-1] == hits
    assert outs.lane("episode_liftoffs")[-1] == lifts
    assert outs.lane("hits")[:].sum() == hits


def test_terminate_flag_only_when_enabled() -> None:
    for term in (False, True):
        b, _ = make_batch(1, max_force=3.0e4, travel_limit=0.004, terminate_on_limit=term)
        _, outs = rollout(b, np.full((4, 1, 2), -1.0))
        assert outs.lane("terminated").any() == term
        np.testing.assert_array_equal(outs.ended, (outs.flags.any(axis=1)).sum(axis=1))


def test_truncation_and_time() -> None:
    b, cfg = make_batch(1)
    n = int(b.lanes[0, C.LANE_NLEN])
    n_int = (n - 1) // cfg.n_sub
    _, outs = rollout(b, np.zeros((n_int, 1, 2)))
    trunc = outs.lane("truncated")[:]
    assert trunc[-1] == 1.0 and not trunc[:-1].any()
    np.testing.assert_allclose(outs.lane("t")[:], np.arange(1, n_int + 1) * cfg.control_dt, rtol=1e-12)


def test_non_finite_action_raises_before_any_change() -> None:
    b, _ = make_batch(2)
    before = b.blocks.copy(), b.lanes.copy(), b.head
    with pytest.raises(ValueError, match="action of env 1 is not finite"):
        b.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    np.testing.assert_array_equal(b.blocks, before[0])
    np.testing.assert_array_equal(b.lanes, before[1])
    assert b.head == before[2]


# ---------------------------------------------------------------------- observations


def test_sensor_observation_from_state() -> None:
    road = short_road()
    bs, _ = make_batch(1, road, observation="sensors")
    bf, _ = make_batch(1, road, observation="full_state")
    rng = np.random.default_rng(2)
    acts = rng.uniform(-1, 1, (20, 1, 2))
    obs_s, _ = rollout(bs, acts)
    _, outs = rollout(bf, acts)
    states = bf.states()[0]  # last step: x, v, a
    x, v, acc = states[:5], states[5:10], states[10:15]
    a, b = P.a, P.b
    phys = np.array([
        acc[0], acc[1] - a * acc[2], acc[1] + b * acc[2],
        x[1] - a * x[2] - x[3], x[1] + b * x[2] - x[4],
        v[1] - a * v[2] - v[3], v[1] + b * v[2] - v[4],
        v[1] - a * v[2], v[1] + b * v[2], acc[3], acc[4],
    ])  # fmt: skip
    _, scales = observation_layout("sensors", 0)
    np.testing.assert_allclose(obs_s[-1, 0], (phys / scales).astype(np.float32), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(outs.lane("state")[-1], states[:10], rtol=0, atol=0)


def test_full_state_and_preview_observation() -> None:
    road = short_road()
    dist, points = 2.44, 4  # 0.61 m apart = 25 samples at 24.4 m/s and 1 ms: exact table values
    b, cfg = make_batch(1, road, observation="full_state", preview_distance=dist, preview_points=points)
    obs, _ = rollout(b, np.zeros((7, 1, 2)))
    table = road_table(b)
    k = 7 * cfg.n_sub
    np.testing.assert_array_equal(obs[-1, 0, 10:14], table[k].astype(np.float32))
    offs = np.rint(np.arange(1, points + 1) * dist / points / (SPEED * DT)).astype(int)
    np.testing.assert_allclose(obs[-1, 0, 14:], (table[k + offs, 0] - table[k, 0]).astype(np.float32), rtol=1e-5, atol=1e-9)
    # against the road itself (linear interpolation of the samples; here exact nodes)
    x = SPEED * k * DT
    np.testing.assert_allclose(obs[-1, 0, 14:], road.height(x + np.arange(1, points + 1) * dist / points) - road.height(x), atol=1e-6)


def test_preview_holds_road_end() -> None:
    b, cfg = make_batch(1, observation="full_state", preview_distance=50.0, preview_points=3)
    obs, _ = rollout(b, np.zeros((3, 1, 2)))
    table = road_table(b)
    np.testing.assert_allclose(obs[-1, 0, -1], np.float32(table[-1, 0] - table[3 * cfg.n_sub, 0]), rtol=1e-5)


# ---------------------------------------------------------------------- batches


@pytest.mark.parametrize("actuator", ["active", "semi_active"])
def test_lanes_are_independent_and_builds_bit_identical(actuator: str) -> None:
    """Lane i of a 70-lane batch (serial and parallel builds) == a 1-lane batch, bit for bit."""
    n, steps = 70, 60
    rng = np.random.default_rng(4)
    acts = rng.uniform(-1.3, 1.3, (steps, n, 2))
    roads = [short_road(s) for s in (5, 6)]
    kw = dict(actuator=actuator, actuator_lag=0.015, actuator_delay=2, observation="sensors", preview_distance=1.0)

    def batch(m: int, which: list[int]) -> L.LaneBatch:
        b, _ = make_batch(m, roads[0], **kw)
        for j, lane in enumerate(which):
            b.load_road([j], roads[lane % 2], SPEED, DT, P.wheelbase, shared=(lane % 3 == 0 and lane % 2 == 0))
        b.reset(np.arange(m), L.equilibrium(X, P, b.road_start(np.arange(m))))
        return b

    results = {}
    for build in ("serial", "parallel"):
        b = batch(n, list(range(n)))
        steps = [build_step(b, build, a) for a in acts]
        results[build] = (np.array([r.obs for r in steps]), Outs(steps))
    fields = ("reward", "flags", "counts", "out", "vec", "ended")
    np.testing.assert_array_equal(results["serial"][0], results["parallel"][0])
    for f in fields:
        np.testing.assert_array_equal(getattr(results["serial"][1], f), getattr(results["parallel"][1], f))
    for lane in (0, 17, 69):
        b1 = batch(1, [lane])
        obs1, outs1 = rollout(b1, acts[:, lane : lane + 1])
        np.testing.assert_array_equal(obs1[:, 0], results["serial"][0][:, lane])
        ser = results["serial"][1]
        for f in ("reward", "flags", "counts", "out"):
            np.testing.assert_array_equal(getattr(outs1, f)[..., 0], getattr(ser, f)[..., lane])
        np.testing.assert_array_equal(outs1.vec[:, 0], ser.vec[:, lane])


def test_batch_chooses_builds_adaptively() -> None:
    b, _ = make_batch(80)
    for _ in range(8):
        b.step(np.zeros((80, 2)))
    assert b._chooser is not None and all(len(r) >= 2 for r in b._chooser.recent)
    small, _ = make_batch(3)
    assert small._chooser is None


def _drive(chooser: BuildChooser, seconds: Callable[[bool, bool], float], calls: int) -> list[bool]:
    """The builds ``chooser`` picks over ``calls`` calls; seconds(par, first after a switch) is each call's time."""
    picks = []
    for _ in range(calls):
        par = chooser.choose()
        chooser.record(par, seconds(par, int(par) != chooser._last))
        picks.append(par)
    return picks


def test_build_chooser_times_each_build_in_bursts_and_takes_the_cheaper() -> None:
    chooser = BuildChooser()
    picks = _drive(chooser, lambda par, first: 1e-4 if par else 2e-4, 6)
    assert picks == [True] * chooser.BURST + [False] * chooser.BURST  # each build timed first
    assert chooser.cost == [2e-4, 1e-4]
    picks = _drive(chooser, lambda par, first: 1e-4 if par else 2e-4, 200)
    assert sum(not p for p in picks) <= 2 * chooser.BURST  # serial only when re-timed
    picks = _drive(chooser, lambda par, first: 3e-4 if par else 2e-4, 400)
    assert picks[-100:].count(False) > 90  # the parallel build got slower: serial now


def test_build_chooser_ignores_the_slow_first_call_after_a_switch() -> None:
    # a parallel call after serial ones wakes the thread pool; timed, it would keep the serial
    # build chosen for good although every later parallel call is faster
    chooser = BuildChooser()
    _drive(chooser, lambda par, first: 3e-4 if par else 1e-4, 6)
    assert chooser.cost[0] < chooser.cost[1]  # serial cheaper now
    picks = _drive(chooser, lambda par, first: 4e-4 if first else (1.2e-4 if par else 2e-4), 600)
    assert picks[-100:].count(True) > 90  # serial got slower; re-timed warm, parallel wins again
    assert 4e-4 not in chooser.recent[0] + chooser.recent[1]  # no first call after a switch was kept


@pytest.mark.parametrize("lag,delay", [(0.0, 0), (0.004, 1)])
def test_semi_active_time_varying_damping_with_lag_matches_dense_newmark(lag: float, delay: int) -> None:
    """Random damper commands, first-order lag and a delay, against a fresh dense solve per substep."""
    import gymnasium as gym

    from halfcar_env import model

    env = gym.make(
        "HalfCarRoad-v0", actuator="semi_active", road_seed=5, vary_road=False,
        observation="full_state", actuator_lag=lag, actuator_delay=delay,
    )  # fmt: skip
    _, info = env.reset()
    e = env.unwrapped
    p = e.params
    d = np.array(e.config.passive_design)
    table = e._batch.road_inputs(0).astype(np.float64)
    M, K = model.mass_matrix(p), model.stiffness_matrix(d, p)[0]
    dt, c_min, c_max = e.dt, e.c_min, e.c_max
    n_sub = int(round(e.control_dt / dt))

    def damping(c: np.ndarray) -> np.ndarray:
        dd = d.copy()
        dd[3], dd[5] = c
        return model.damping_matrix(dd, p)[0]

    def force(k: int) -> np.ndarray:
        return model.road_forcing(table[k, 0], table[k, 1], table[k, 2], table[k, 3], p)

    acts = np.random.default_rng(0).uniform(-1, 1, (60, 2))
    x, v = info["state"][:5].copy(), np.zeros(5)
    c_now = np.clip(np.array([d[3], d[5]]), c_min, c_max)
    queue = [c_now.copy() for _ in range(delay)]
    a = np.linalg.solve(M, force(0) - damping(c_now) @ v - K @ x)
    eta = np.exp(-dt / lag) if lag > 0 else 0.0
    worst = 0.0
    for n, act in enumerate(acts):
        queue.append(c_min + 0.5 * (act + 1.0) * (c_max - c_min))
        cmd = queue.pop(0)
        for s in range(n_sub):
            k = n * n_sub + s + 1
            c_now = cmd + (c_now - cmd) * eta
            C = damping(c_now)
            x_pred, v_pred = x + dt * v + 0.25 * dt * dt * a, v + 0.5 * dt * a
            a = np.linalg.solve(M + 0.5 * dt * C + 0.25 * dt * dt * K, force(k) - C @ v_pred - K @ x_pred)
            x, v = x_pred + 0.25 * dt * dt * a, v_pred + 0.5 * dt * a
        _, _, _, _, info = env.step(act)
        worst = max(worst, float(np.abs(info["state"] - np.r_[x, v]).max()))
        np.testing.assert_allclose(info["damping"], c_now, rtol=1e-9)
    assert worst < 1e-9 * max(1.0, float(np.abs(np.r_[x, v]).max())), worst


def test_step_fresh_false_reuses_the_scalar_outputs_with_the_same_values() -> None:
    """fresh=False (the single env's step): reward, flags, counts and out are the batch's own
    arrays, the same objects every step, with the values a fresh step gives; obs and vec
    stay fresh."""
    acts = np.random.default_rng(3).uniform(-1, 1, (3, 2, 2))
    fresh_b, _ = make_batch(2)
    own_b, _ = make_batch(2)
    kept, kept_obs, kept_vec = None, None, None
    for a in acts:
        want = fresh_b.step(a)
        got = own_b.step(a, fresh=False)
        for f in L.StepResult._fields:
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f))
        scalars = (got.reward, got.flags, got.counts, got.out)
        if kept is not None:
            assert all(x is y for x, y in zip(scalars, kept))
            assert got.obs is not kept_obs and got.vec is not kept_vec
        kept, kept_obs, kept_vec = scalars, got.obs, got.vec


def test_strided_actions_step_as_contiguous_ones_without_another_build() -> None:
    """A strided (n, 2) action array (columns of a wider batch) steps to the same bits as its
    contiguous copy, and through the step kernel's one build for C-contiguous actions: a
    second build would cost the user a ~2 min compile on first use."""
    wide = np.random.default_rng(5).uniform(-1, 1, (4, 3, 4))
    strided_b, _ = make_batch(3)
    contiguous_b, _ = make_batch(3)
    for a in wide:
        strided = a[:, ::2]
        assert not strided.flags.c_contiguous
        got, want = strided_b.step(strided), contiguous_b.step(np.ascontiguousarray(strided))
        for f in L.StepResult._fields:
            np.testing.assert_array_equal(getattr(got, f), getattr(want, f))
    env = HalfCarRoadEnv(road_seed=0)
    env.reset(seed=0)
    env.step(np.array([[0.2, 9.9, -0.4]])[0, ::2])  # a strided 1-D action of the single env
    actions_arg = 7  # interval_serial(blocks, consts, shared, own, lanes, vdt, ptab, actions, ...)
    for kernel in (interval.interval_serial, interval.interval_parallel):
        layouts = {sig[actions_arg].layout for sig in kernel.signatures}
        assert layouts <= {"C"}, f"{kernel.__name__} was compiled for actions of layout {layouts}"


def test_both_builds_count_the_lanes_that_end() -> None:
    """The kernels' second result (the prange reduction in the parallel build) is the number
    of lanes truncated or terminated this interval, lanes ending on different steps."""
    n = 80  # above PARALLEL_MIN_LANES: five blocks, the last one partial
    acts = np.random.default_rng(4).uniform(-1, 1, (12, n, 2))
    acts[:, ::3] = -1.0  # every third lane pulls its wheels up hard: hits, lift-offs, terminations
    counts = {}
    for build in ("serial", "parallel"):
        b, _ = make_batch(n, max_force=3.0e4, travel_limit=0.004, terminate_on_limit=True)
        got = []
        for a in acts:
            res = build_step(b, build, a)
            assert res.ended == int(res.flags.any(axis=0).sum())
            got.append(res.ended)
        counts[build] = got
    assert counts["serial"] == counts["parallel"]
    assert max(counts["serial"]) > 0, counts["serial"]
