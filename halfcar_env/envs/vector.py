"""Native Gymnasium ``VectorEnv`` of ``HalfCarRoad-v0``: N cars, one kernel call per step.

``gym.make_vec("HalfCarRoad-v0", num_envs=N, vectorization_mode="vector_entry_point",
**kwargs)`` builds it with the same kwargs as the single env (plus ``autoreset_mode``).
Every step advances all N lanes of one :class:`~halfcar_env.kernels.backend.LaneBatch` through one
compiled call (prange over lane blocks), the same code the single env runs, so
sub-env i of a vector env reset with ``seed=s`` reproduces, step for step and bit for
bit, a single env reset with ``seed=s + i`` (including later autoresets: each
sub-env draws its roads from its own generator, as a single env does).

Autoreset. ``autoreset_mode="same_step"`` (default, ``AutoresetMode.SAME_STEP``,
what stable-baselines3 expects): a sub-env that ends is reset inside the same
``step``; the returned observation is the new episode's first, the last one is in
``infos["final_obs"]`` (object array, None elsewhere) and that step's info in
``infos["final_info"]``, both masked by ``infos["_final_obs"]``/``["_final_info"]``.
``"next_step"`` (``AutoresetMode.NEXT_STEP``, needed by Gymnasium's vector
``NormalizeObservation``): the step after the end resets the sub-env, ignoring its
action, with reward 0 and both flags False.

Memory. Sub-envs on varied roads keep their roads as float32 samples (197 kB per
env on the paper road, 201 MB at 1024 envs; kernels/backend.py); on a fixed road
(``road_seed``) they share one copy. Road objects are not kept per env (326 kB
each) unless ``render_mode="rgb_array"``; ``road_seeds`` says which road each drives.
Design mode runs the N designs of a step through one ``evaluate_designs`` call when
they share a road.
"""

from __future__ import annotations

from typing import Any, Final

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from ..kernels.backend import StepResult
from ..kernels.bank import RoadBank
from ..params import DEFAULT_DESIGN, design_from_unit
from ..road import DEFAULT_BAND, Road, SpeedProfile
from ..road.speed import top_speed
from ..simulate import evaluate_designs
from ..util.memory import check_memory
from ..util.validate import flag
from .config import (
    EnvConfig,
    draw_road,
    episode_bank,
    episode_road,
    episode_speed_check,
    next_road_seed,
    parse_reset_options,
    wheel_motion,
)
from .episode import draw_episode, start_lanes
from .observations import OBS_BOUND
from .rewards import REWARD_INFO_KEYS, design_reward
from .single import (  # the layout's named outputs as the single env binds them
    _COST,
    _DAMPING,
    _FORCE,
    _HITS,
    _LIFTS,
    _POWER,
    _RV,
    _STATE,
    _T,
    _TERMINATED,
    _TERMS,
    _TRUNCATED,
    STEP_INFO_KEYS,
    as_action,
)

#: A control step's info keys (the single env's), and each followed by its mask (SyncVectorEnv's order).
_STEP_KEYS: Final[tuple[str, ...]] = (*STEP_INFO_KEYS, "road_seed", "speed", "x")
_STEP_KEYS_AND_MASKS: Final[tuple[str, ...]] = tuple(k for key in _STEP_KEYS for k in (key, "_" + key))

AUTORESET_MODES: Final[dict[str, AutoresetMode]] = {
    "same_step": AutoresetMode.SAME_STEP, "next_step": AutoresetMode.NEXT_STEP,
}  # fmt: skip
def _with_masks(infos: dict[str, NDArray[Any]], mask: NDArray[np.bool_]) -> dict[str, Any]:
    """Per-env info arrays as SyncVectorEnv batches them for the envs in ``mask``.

    Values are kept where ``mask`` holds and zero elsewhere; every key gets its ``_key``
    mask (a fresh array each, as Sync's ``_add_info`` creates them).
    """
    if mask.all():
        return _for_everyone(infos, mask.size)
    out: dict[str, Any] = {}
    masks = np.empty((len(infos), mask.size), dtype=bool)  # one allocation: a row (its own array) per key
    masks[:] = mask
    for (key, value), row in zip(infos.items(), masks):
        if isinstance(value, dict):  # a nested info dict: batched key by key, as Sync recurses
            out[key] = _with_masks(value, mask)
        else:
            out[key] = np.zeros_like(value)
            out[key][mask] = value[mask]
        out["_" + key] = row
    return out


def _for_everyone(infos: dict[str, NDArray[Any]], n: int) -> dict[str, Any]:
    """:func:`_with_masks` when all n envs report (a reset's infos, a step's in NEXT_STEP
    mode after a reset; a fresh writable mask per key, as Sync's). A control step without
    resets builds its dict directly (``step``)."""
    out: dict[str, Any] = {}
    masks = np.empty((len(infos), n), dtype=bool)
    masks.fill(True)  # measured: cheaper than np.ones
    for (key, value), row in zip(infos.items(), masks):
        out[key] = _for_everyone(value, n) if isinstance(value, dict) else value
        out["_" + key] = row
    return out


def _merged(step: dict[str, NDArray[Any]], reset: dict[str, NDArray[Any]], ids: NDArray[np.int64],
            n: int) -> dict[str, Any]:  # fmt: skip
    """Top-level infos of a step in which envs ``ids`` were reset: Sync reports their reset
    info (``reset`` holds one row per id) and masks their step-only keys out."""
    stepped = np.ones(n, dtype=bool)
    stepped[ids] = False
    out = _with_masks(step, stepped) if stepped.any() else {}  # a key no env reported is absent
    return _scatter(out, reset, ids, n)


def _scatter(out: dict[str, Any], rows: dict[str, Any], ids: NDArray[np.int64], n: int) -> dict[str, Any]:
    """Put ``rows`` (one row per id; nested dicts recursively) at ``ids`` of ``out``'s
    (n, ...) arrays, creating absent keys with zeros and their ``_key`` masks."""
    for key, value in rows.items():
        if isinstance(value, dict):
            out[key] = _scatter(out.get(key, {}), value, ids, n)
        else:
            if key not in out:
                out[key] = np.zeros((n, *value.shape[1:]), dtype=value.dtype)
            out[key][ids] = value
        if "_" + key not in out:
            out["_" + key] = np.zeros(n, dtype=bool)
        out["_" + key][ids] = True
    return out


def _final(obs: NDArray[np.float32], step: dict[str, NDArray[Any]], done: NDArray[np.bool_]) -> dict[str, Any]:
    """``final_obs`` / ``final_info`` of the envs that ended this step (SAME_STEP)."""
    final_obs = np.full(done.size, None, dtype=object)
    ids = np.flatnonzero(done)
    for i, row in zip(ids.tolist(), obs[ids]):  # disjoint rows of one copy (one allocation, not one per env)
        final_obs[i] = row
    return {"final_obs": final_obs, "_final_obs": done.copy(), "final_info": _with_masks(step, done),
            "_final_info": done.copy()}  # fmt: skip


def _autoreset_mode(value: Any) -> AutoresetMode:
    if isinstance(value, AutoresetMode) and value in AUTORESET_MODES.values():
        return value
    if isinstance(value, str):
        key = value.lower().replace("-", "_")
        key = {"samestep": "same_step", "nextstep": "next_step"}.get(key, key)
        if key in AUTORESET_MODES:
            return AUTORESET_MODES[key]
    raise ValueError(f"autoreset_mode must be 'same_step' or 'next_step' (or the AutoresetMode), got {value!r}")


class HalfCarRoadVectorEnv(VectorEnv):
    """N ``HalfCarRoad-v0`` cars stepped by one compiled call (see the module docstring).

    Observations ``(N, obs_dim)`` float32 (fresh each step), rewards ``(N,)``
    float64, terminations/truncations ``(N,)`` bool; ``infos`` holds the single
    env's step info batched over envs (dicts of arrays, with ``_key`` masks).

    Arguments besides the env's options: ``num_envs``; ``autoreset_mode``
    (``"same_step"``, default, or ``"next_step"``); ``road_prefetch`` (default False):
    synthesise the roads the sub-envs will draw at their next reset on a background
    thread (kernels/prefetch.py; the same episodes bit for bit, twice the road memory,
    whole episodes faster and the steps between resets slower).
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100,
                                "autoreset_mode": AutoresetMode.SAME_STEP}  # fmt: skip

    def __init__(self, num_envs: int = 1, autoreset_mode: Any = "same_step", road_prefetch: bool = False,
                 **kwargs: Any) -> None:  # fmt: skip
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self.road_prefetch = flag("road_prefetch", road_prefetch)
        self.config = cfg = EnvConfig.from_kwargs(**kwargs)
        if self.road_prefetch and cfg.road_bank:
            raise ValueError("road_prefetch synthesises the next fresh roads ahead; road_bank needs no synthesis "
                             "at resets: pass one of them")  # fmt: skip
        self.num_envs = n = int(num_envs)
        # before anything is allocated: spaces, lanes and per-step arrays (~2 kB per env), and
        # in control mode with varied roads every sub-env's own float32 road table
        roads = 16.0 * cfg.road_samples() if cfg.vary_road and cfg.mode == "control" else 0.0
        check_memory(n * (2048.0 + 16.0 * cfg.obs_dim + roads), f"{n} envs", "use fewer envs")
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        self.metadata = {**self.metadata, "autoreset_mode": self.autoreset_mode,
                         "render_fps": int(round(1.0 / cfg.control_dt))}  # fmt: skip
        self.render_mode = cfg.render_mode
        self.single_action_space, self.single_observation_space = cfg.spaces()
        self._actions_shape = (n, *self.single_action_space.shape)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._design_mode = cfg.mode == "design"
        self._batch = None if self._design_mode else cfg.make_batch(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._road_cache: dict[Any, Road] = {}
        self._roads: list[Road | None] = [None] * n  # kept for rendering / design mode
        # (classes, lengths, seed) of an ISO road, or (bank, offsets) of a road-bank episode
        self._road_specs: list[tuple[str, Any, int] | tuple[RoadBank, NDArray[np.int64]] | None] = [None] * n
        self.road_seeds = np.full(n, -1, dtype=np.int64)  # -1: a Road given in options, or a road-bank episode
        self._bank: list[RoadBank] = []  # the bank of this env's own settings (road_bank), once built
        self.speeds = np.full(n, cfg.speed)
        self._checked: set[tuple[Any, Any]] = {(DEFAULT_BAND, cfg.speed)}
        self._pending = np.zeros(n, dtype=bool)  # NEXT_STEP: reset at the next step
        self._pending_any = False  # whether _pending holds a True (kept beside it: a step without resets reads it)
        self._ones = np.ones(n, dtype=bool)
        self._ref: dict[tuple[int, float], NDArray[np.float64]] = {}

    # -- attributes shared with the single env ------------------------------------------
    dt = property(lambda self: self.config.dt)
    control_dt = property(lambda self: self.config.control_dt)
    params = property(lambda self: self.config.params)
    speed = property(lambda self: self.config.speed)

    # -- reset ---------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:  # fmt: skip
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ValueError(f"seed must be None, an int or a list of {n} ints/None, got {seed!r}")
        for i, s in enumerate(seeds):
            if s is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(s)
        if seeds[0] is not None:
            self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        opts = parse_reset_options(options, self.config)
        ids = np.arange(n)
        obs, info = self._reset_lanes(ids, opts)
        self._pending[:] = False
        self._pending_any = False
        return obs, _for_everyone(info, n)

    def _reset_lanes(self, ids: NDArray[np.int64], opts: dict[str, Any]
                     ) -> tuple[NDArray[np.float32], dict[str, NDArray[Any]]]:  # fmt: skip
        """Draw roads for lanes ids, put them at rest: their observations (m, obs_dim) and
        reset infos (a row per lane, the single env's reset info keys)."""
        cfg = self.config
        speed = opts.get("speed", cfg.drive_speed)
        # The shared table only ever holds the fixed road at the default speed, so lanes
        # still driving it are never overwritten; any reset option gives the lanes their
        # own copies.
        shared = not cfg.vary_road and not opts
        if self._batch is None or "road" in opts or cfg.road_objects:
            self._load_roads(ids, opts, speed, shared)
        else:
            self._load_iso_roads(ids, opts, speed, shared)
        self.speeds[ids] = top_speed(speed)
        # after the roads, as a single env draws: the vehicle and sensor draws of each lane
        draws = [draw_episode(self._rng(int(i)), cfg) for i in ids] if cfg.draws_episode else None
        if self.road_prefetch and cfg.vary_road and not opts and self._batch is not None and not cfg.road_objects:
            self._prefetch_next_roads(ids)
        info: dict[str, Any] = {"road_seed": self.road_seeds[ids], "t": np.zeros(ids.size)}
        if cfg.randomize:
            assert draws is not None
            info["params"] = {name: np.array([d.drawn[name] for d in draws]) for name, _, _ in cfg.randomize}
        if self._batch is None:
            return np.zeros((ids.size, 3), dtype=np.float32), info
        obs, S0 = start_lanes(cfg, self._batch, ids, draws)
        info["state"] = np.ascontiguousarray(S0[:10].T)
        return obs, info

    def _load_iso_roads(self, ids: NDArray[np.int64], opts: dict[str, Any], speed: float, shared: bool) -> None:
        """ISO roads by their seeds (drawn as a single env draws them), synthesised together
        straight into the lane tables; a Road object only where rendering needs one."""
        cfg = self.config
        episode_speed_check(cfg, DEFAULT_BAND, speed, self._checked)
        assert self._batch is not None
        bank = None if shared else episode_bank(cfg, opts, self._bank)
        if bank is not None:  # windows of the road bank, an offset draw per lane (kernels/bank.py)
            offsets = np.array([bank.draw_offsets(self._rng(int(i))) for i in ids])
            self._batch.load_bank_roads(ids, bank, offsets)
            self.road_seeds[ids] = -1
            for i, off in zip(ids, offsets):
                self._road_specs[i], self._roads[i] = (bank, off), None
            return
        specs = [episode_road(cfg, self._rng(int(i)), opts) for i in (ids[:1] if shared else ids)]
        classes, seg, _ = specs[0]
        seeds = [s for _, _, s in specs]
        self._batch.load_iso_roads(ids, seeds, classes, seg, speed, cfg.dt, cfg.params.wheelbase, shared=shared)
        self.road_seeds[ids] = seeds[0] if shared else seeds
        for i, spec in zip(ids, specs * len(ids) if shared else specs):
            self._road_specs[i] = spec
            self._roads[i] = None

    def _prefetch_next_roads(self, ids: NDArray[np.int64]) -> None:
        """Start synthesising the roads lanes ids will draw at their next reset without options.

        That road's seed is the first draw from the lane's generator at that reset: it is
        drawn here and the generator's state put back, so nothing any draw gives changes.
        A lane whose next reset draws otherwise (a new seed, options) misses the prefetch
        and synthesises then (kernels/prefetch.py), with the same bits either way.
        """
        cfg = self.config
        seeds = [next_road_seed(self._rng(int(i))) for i in ids]
        assert self._batch is not None
        self._batch.prefetch_iso_roads(ids, seeds, cfg.road_classes, cfg.segment_length, cfg.speed, cfg.dt,
                                       cfg.params.wheelbase)  # fmt: skip

    def _load_roads(self, ids: NDArray[np.int64], opts: dict[str, Any], speed: float, shared: bool) -> None:
        """Road objects: design mode (evaluate_designs needs them) or a Road in the options."""
        cfg = self.config
        keep = self._design_mode or self.render_mode is not None
        for k, i in enumerate(ids):
            if shared and k > 0:  # the fixed road: no draw, one sampled copy
                road, seed = self._roads[ids[0]], self.road_seeds[ids[0]]
            else:
                road, seed = draw_road(cfg, self._rng(int(i)), opts, self._road_cache)
                assert road is not None
                episode_speed_check(cfg, road.band, speed, self._checked)
                if self._batch is not None:
                    self._batch.load_road(ids if shared else [i], road, speed, cfg.dt, cfg.params.wheelbase,
                                          shared=shared)  # fmt: skip
            self.road_seeds[i] = -1 if seed is None else seed
            self._roads[i] = road if keep or shared else None
            self._road_specs[i] = None

    def _speed(self, i: int) -> float | SpeedProfile:
        """Sub-env i's speed: the env's speed profile, or its episode's constant speed."""
        profile = self.config.speed_profile
        return float(self.speeds[i]) if profile is None else profile

    def _rng(self, i: int) -> np.random.Generator:
        rng = self._rngs[i]
        if rng is None:
            rng = self._rngs[i] = seeding.np_random(None)[0]
        return rng

    def _road(self, i: int) -> Road:
        """Sub-env i's road (built from its seed on first use)."""
        road = self._roads[i]
        if road is None:
            spec = self._road_specs[i]
            if spec is None:
                raise RuntimeError("call reset() before step()")
            if isinstance(spec[0], RoadBank):  # a road-bank episode: the spline through its samples
                road = self._roads[i] = spec[0].episode_road(spec[1])
            else:
                road = self._roads[i] = Road.iso8608(spec[0], spec[1], seed=spec[2])
        return road

    # -- step ------------------------------------------------------------------------------
    def step(self, actions: ArrayLike) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_],
                                                NDArray[np.bool_], dict[str, Any]]:  # fmt: skip
        a = as_action(actions, self._actions_shape)
        if self._design_mode:
            return self._design_step(a)
        batch = self._batch
        assert batch is not None
        if not batch.loaded:
            raise RuntimeError("call reset() before step()")
        res = batch.step(a)
        values = self._step_values(res)
        terminated, truncated = res.flags[_TERMINATED], res.flags[_TRUNCATED]
        if not res.ended and not self._pending_any:  # no sub-env resets: every one reports every key
            masks = np.empty((len(_STEP_KEYS), self.num_envs), dtype=bool)  # a row (its own array) per key
            masks.fill(True)  # measured: cheaper than np.ones
            items: list[NDArray[Any]] = [masks[0]] * len(_STEP_KEYS_AND_MASKS)
            items[0::2], items[1::2] = values, masks  # key, mask, key, ...
            return res.obs, res.reward, terminated, truncated, dict(zip(_STEP_KEYS_AND_MASKS, items))
        step = dict(zip(_STEP_KEYS, values, strict=True))
        return self._autoreset(res.obs, res.reward, terminated, truncated, step, res.ended > 0)

    def _autoreset(self, obs: NDArray[np.float32], rewards: NDArray[np.float64], terminated: NDArray[np.bool_],
                   truncated: NDArray[np.bool_], step: dict[str, NDArray[Any]], ended: bool
                   ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_],
                              dict[str, Any]]:  # fmt: skip
        """Gymnasium's SyncVectorEnv autoreset semantics, key for key, over one batched step
        (``ended``: whether any sub-env terminated or truncated this step)."""
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            ids = np.flatnonzero(self._pending)  # ended last step: reset now, action ignored
            if ids.size:
                obs[ids], reset = self._reset_lanes(ids, {})
                rewards[ids] = 0.0
                terminated[ids] = False
                truncated[ids] = False
                infos = _merged(step, reset, ids, n)
            else:
                infos = _for_everyone(step, n)
            self._pending = terminated | truncated
            self._pending_any = bool(self._pending.any())
            return obs, rewards, terminated, truncated, infos
        assert ended, "a step without resets returns from step() itself"
        done = terminated | truncated
        ids = np.flatnonzero(done)
        final = _final(obs, step, done)
        obs[ids], reset = self._reset_lanes(ids, {})
        return obs, rewards, terminated, truncated, {**_merged(step, reset, ids, n), **final}

    def _step_values(self, res: StepResult) -> tuple[NDArray[Any], ...]:
        """The values of the single env's step info keys (_STEP_KEYS) as arrays over envs: rows
        and column slices of the step's arrays, handed out as they are (so the step must be
        ``batch.step(..., fresh=True)``, the default)."""
        out, vec = res.out, res.vec
        t = out[_T]
        speed, x = self._wheel_motion(t)
        return (*out[_TERMS : _TERMS + len(REWARD_INFO_KEYS)], vec[:, _RV], vec[:, _STATE], res.counts[_HITS],
                res.counts[_LIFTS], vec[:, _FORCE], out[_POWER], vec[:, _DAMPING], t, out[_COST],
                self.road_seeds.copy(), speed, x)  # fmt: skip

    def _wheel_motion(self, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(speed, front-wheel position) of every sub-env at its time t."""
        profile = self.config.speed_profile
        if profile is None:
            return self.speeds.copy(), self.speeds * t
        v, x = wheel_motion(profile, t)
        return np.asarray(v), np.asarray(x)

    def _design_step(self, a: NDArray[np.float64]) -> tuple[NDArray[np.float32], NDArray[np.float64],
                                                            NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]]:  # fmt: skip
        if not np.isfinite(a).all():
            bad = int(np.flatnonzero(~np.isfinite(a).all(axis=1))[0])
            raise ValueError(f"action of env {bad} is not finite: {a[bad]!r}")
        if self._roads[0] is None:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._pending.all():
            # the step after a one-step design episode only resets (action ignored)
            self._pending[:] = False
            self._pending_any = False
            obs, reset = self._reset_lanes(np.arange(n), {})
            zeros = np.zeros(n, dtype=bool)
            return obs, np.zeros(n), zeros, zeros.copy(), _for_everyone(reset, n)
        designs = design_from_unit(np.clip(a, -1.0, 1.0))
        f, ref = self._design_objectives(designs)
        norm = f / ref
        rewards = design_reward(norm, self.config.reward_weights)
        final = np.clip(norm, 0.0, OBS_BOUND).astype(np.float32)
        terminated = np.ones(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        step = {"design": designs, "objectives": f, "normalised_objectives": norm, "reward_vector": -f,
                "t": np.zeros(n), "road_seed": self.road_seeds.copy()}  # fmt: skip
        return self._autoreset(final, rewards, terminated, truncated, step, True)  # a design episode is one step

    def _design_objectives(self, designs: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(f, f of DEFAULT_DESIGN) per env: one evaluate_designs call per distinct (road, speed)."""
        f = np.empty((self.num_envs, 3))
        ref = np.empty((self.num_envs, 3))
        groups: dict[tuple[int, Any], list[int]] = {}
        for i, road in enumerate(self._roads):
            groups.setdefault((id(road), self._speed(i)), []).append(i)
        for (_, speed), idx in groups.items():
            road = self._roads[idx[0]]
            assert road is not None
            f[idx] = evaluate_designs(designs[idx], road, speed, self.config.dt, self.config.params,
                                      run_in=self.config.run_in)
            key = (id(road), speed)
            if key not in self._ref:
                self._ref = {key: evaluate_designs(np.asarray(DEFAULT_DESIGN), road, speed, self.config.dt,
                                                   self.config.params, run_in=self.config.run_in)[0]}  # fmt: skip
            ref[idx] = self._ref[key]
        return f, ref

    # -- misc ---------------------------------------------------------------------------------
    def evaluate(self, designs: ArrayLike) -> NDArray[np.float64]:
        """[f1, f2, f3] of designs (n, 6) [physical] on sub-env 0's road (one kernel call)."""
        return evaluate_designs(designs, self._road(0), self._speed(0), self.config.dt, self.config.params)

    def render(self) -> tuple[NDArray[np.uint8], ...] | None:
        if self.render_mode is None:
            return None
        from .render import render_frame

        if self._batch is None:
            return tuple(render_frame(np.zeros(15), r, 0.0, self.config.params) for r in self._roads if r is not None)
        states = self._batch.states()
        k = self._batch.sample_index()
        frames = []
        for i in range(self.num_envs):
            frames.append(render_frame(states[i], self._road(i), float(wheel_motion(self._speed(i), k[i] * self.config.dt)[1]),
                                       self.config.params))  # fmt: skip
        return tuple(frames)

    def close_extras(self, **kwargs: Any) -> None:
        if self._batch is not None:
            self._batch.prefetch.close()
        self._roads = [None] * self.num_envs
        self._road_specs = [None] * self.num_envs
