"""Lane state of the control driver: :class:`LaneBatch`, road tables, rest states.

:class:`LaneBatch` owns the arrays the compiled functions of kernels/interval.py read
and write (lane blocks, road tables, delay lines, bookkeeping) and is the only thing
the single env and the native vector env step, so both run the same code and get
the same bits. No gymnasium import.

Road storage. Lanes read their road inputs ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]`` per
substep from float32 tables; the tire forcing of eq. (13), ``k_t z_R + c_t dz_R/dt``,
is formed in float64 inside the kernel. Lanes on one road (a fixed ``road_seed``,
the single env) share one (n, 4) table; lanes with their own roads keep them in a
lane-interleaved (n_blocks, n, 4, 16) table, so the 16 lanes of a block in step read
each substep's inputs as 4 contiguous runs. At the paper's road (12 296 samples)
that is 197 kB per lane, **201 MB for 1024 envs** (float64 would double it; a
node-level Hermite road would cost 326 kB per lane). float32 keeps 7 significant
digits: the height error is < 1e-9 m, far below the mm-scale responses, yet it moves
f1-f3 by ~1e-9 to 1e-7 relative. ``road_precision="float64"`` (an env option) keeps
the tables in float64: the same compiled kernels (a float64 specialisation), twice the
memory, and the objectives of ``hc.evaluate_designs`` to rounding (~1e-15).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any, Final, NamedTuple, Protocol

import numba as nb
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..model import equilibrium_states
from ..params import VehicleParams
from ..road import Road, SpeedProfile
from ..road.speed import top_speed
from ..util.memory import check_memory
from .bank import RoadBank
from .constants import ControlSettings, kernel_constants, lane_physics
from .interval import gather_states, interval_parallel, interval_serial, reset_lanes, set_coefficients, set_physics
from .layout import (
    CONTROL_ROWS,
    LANE_K,
    LANE_NLEN,
    LANE_ROAD,
    LANES,
    N_COUNT,
    N_FLAG,
    N_LANE_INTS,
    N_OUT,
    N_PHYS,
    N_STATE,
    N_VEC,
)
from .newmark import lane_coefficients, newmark_constants
from .prefetch import RoadPrefetch
from .roads import road_layout, sample_iso_roads, sampling_plan
from .sensors import perturb, preview_table

__all__ = ["ROAD_PRECISIONS", "BuildChooser", "LaneBatch", "StepResult", "equilibrium", "passive_coefficients"]

#: dtype of the road-input tables per ``road_precision`` setting (the default first).
ROAD_PRECISIONS: Final[dict[str, type[np.floating[Any]]]] = {"float32": np.float32, "float64": np.float64}


class StepResult(NamedTuple):
    """What one control step of a :class:`LaneBatch` returns: fresh arrays (but see
    ``step(fresh=False)``), each in the dtype the envs hand out (the kernel writes them
    so; nothing is converted after it)."""

    obs: NDArray[np.float32]  # (n, obs_dim)
    reward: NDArray[np.float64]  # (n,)
    flags: NDArray[np.bool_]  # (layout.N_FLAG, n), rows layout.FLAG_*: truncated, terminated
    counts: NDArray[np.int64]  # (layout.N_COUNT, n), rows layout.COUNT_*: the episode's hits and lift-offs
    out: NDArray[np.float64]  # (layout.N_OUT, n), rows layout.OUT_*
    vec: NDArray[np.float64]  # (n, layout.N_VEC), columns layout.VEC
    ended: int  # how many lanes are truncated or terminated


#: A step's (reward, flags, counts, out rows as the kernel writes them, out).
_Scalars = tuple[NDArray[np.float64], NDArray[np.bool_], NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]

#: Builds a StepResult from a tuple of its fields without NamedTuple's Python-level __new__
#: (0.2 against 0.5 us: a step of the single env takes ~10 us).
_new_result = tuple.__new__


# ------------------------------------------------------------------ the container


class BatchSettings(ControlSettings, Protocol):
    """:class:`ControlSettings` plus what a :class:`LaneBatch` sets up once."""

    @property
    def passive_design(self) -> tuple[float, ...]: ...  # [k_s, c_s, k_f, c_f, k_r, c_r], eq. (19)
    @property
    def actuator_delay(self) -> int: ...  # [control steps]
    @property
    def obs_dim(self) -> int: ...
    @property
    def n_preview(self) -> int: ...
    @property
    def sensor_noise(self) -> float: ...  # std of the white observation noise [obs units]
    @property
    def observation_delay(self) -> int: ...  # [control steps]
    def reset_command(self) -> NDArray[np.float64]: ...  # (2,) actuator command before the first
    @property
    def road_precision(self) -> str: ...  # a key of ROAD_PRECISIONS: dtype of the road tables


class LaneBatch:
    """The arrays of N control lanes and the calls that advance them.

    Not thread safe; pickles (plain numpy arrays). Typical use::

        batch = LaneBatch(n, settings)                     # e.g. an EnvConfig
        batch.load_road(lane_ids, road, speed, dt, wheelbase)   # per lane, or shared
        obs = batch.reset(lane_ids, S0)                    # S0: equilibrium states
        res = batch.step(actions)                          # (n, 2) in [-1, 1]: a StepResult
    """

    #: Above this many lanes the prange build runs (thread wake-up ~10 us).
    PARALLEL_MIN_LANES: Final[int] = 64

    def __init__(self, n_lanes: int, settings: BatchSettings) -> None:
        if n_lanes < 1:
            raise ValueError(f"n_lanes must be >= 1, got {n_lanes}")
        self.n_lanes = int(n_lanes)
        self.consts = kernel_constants(settings)
        self.obs_dim = int(settings.obs_dim)
        n_blocks = -(-self.n_lanes // LANES)
        depth = int(settings.actuator_delay) + 1
        per_lane = 8.0 * (CONTROL_ROWS + N_LANE_INTS + 2 * depth + 1) + 4.0 * settings.obs_dim
        check_memory(n_blocks * LANES * per_lane, f"{self.n_lanes} control lanes", "use fewer envs")
        self._n_blocks = n_blocks
        self.blocks = np.zeros((n_blocks, CONTROL_ROWS * LANES))
        self.lanes = np.zeros((self.n_lanes, N_LANE_INTS), dtype=np.int64)
        self._loaded = False  # every lane has a road (``loaded``)
        self.vdt = np.ones(self.n_lanes)
        self.queue = np.zeros((self.n_lanes, depth, 2))
        self.head = 0
        self.cmd0 = np.asarray(settings.reset_command(), dtype=np.float64)
        self.road_dtype = ROAD_PRECISIONS[settings.road_precision]
        self.shared = np.zeros((1, 4), dtype=self.road_dtype)  # the road lanes may share
        self.own = np.zeros((0, 1, 4, LANES), dtype=self.road_dtype)  # per-lane roads, lazily
        self.prefetch = RoadPrefetch(self.n_lanes)  # next episodes' roads, in the background
        self._shared_src: tuple[object, ...] | None = None
        # speed profiles: the sample each preview point is reached at, per sample (empty: constant speed)
        self.ptab = np.zeros((0, max(1, int(settings.n_preview))))
        self._ptab_src: tuple[SpeedProfile, float] | None = None
        self._n_preview, self._preview_distance = int(settings.n_preview), float(settings.preview_distance)
        # sensor noise and bias: a noise key (uint64) and a bias row per lane, drawn by the env at reset
        self.noise = float(settings.sensor_noise)
        self.noise_keys = np.zeros(self.n_lanes, dtype=np.uint64)
        self.bias = np.zeros((self.n_lanes, self.obs_dim))
        self._perturbed = False
        # observation delay: the last delay + 1 observations of every lane (a ring, slot head % depth)
        obs_depth = int(settings.observation_delay) + 1
        self._obs_ring = np.zeros((self.n_lanes, obs_depth, self.obs_dim), dtype=np.float32) if obs_depth > 1 else None
        # which build steps a large batch (None: always serial)
        self._chooser = BuildChooser() if self.n_lanes > self.PARALLEL_MIN_LANES else None
        self._scalars: _Scalars | None = None  # step(fresh=False)'s outputs
        self._design = np.array(settings.passive_design)
        self._dt = float(settings.dt)
        coef = passive_coefficients(self._design, settings.params, settings.dt)
        # Padding lanes of the last block are never stepped; they get the same
        # coefficients only so that every row of a block holds valid numbers.
        every = np.arange(n_blocks * LANES)
        set_coefficients(self.blocks, every, np.ascontiguousarray(np.repeat(coef[:, None], every.size, axis=1)))
        phys = lane_physics(settings.params)
        set_physics(self.blocks, every, np.ascontiguousarray(np.repeat(phys[:, None], every.size, axis=1)))

    # ---- per-lane vehicles and sensors (the env's randomize, sensor_noise, sensor_bias)
    def set_vehicles(self, lane_ids: ArrayLike, params: Sequence[VehicleParams]) -> None:
        """Give each lane its own vehicle (kernel constants and passive K_hat^-1); read by
        the kernel only when the settings' ``per_lane_physics`` is set."""
        ids = np.ascontiguousarray(np.atleast_1d(np.asarray(lane_ids, dtype=np.int64)))
        if len(params) != ids.size:
            raise ValueError(f"need one VehicleParams per lane: {ids.size} lanes, {len(params)} params")
        phys = np.empty((N_PHYS, ids.size))
        coef = np.empty((passive_coefficients(self._design, params[0], self._dt).size, ids.size))
        for m, p in enumerate(params):
            phys[:, m] = lane_physics(p)
            coef[:, m] = passive_coefficients(self._design, p, self._dt)
        set_physics(self.blocks, ids, phys)
        set_coefficients(self.blocks, ids, coef)

    def set_sensors(self, lane_ids: ArrayLike, keys: ArrayLike, bias: ArrayLike) -> None:
        """Noise keys (uint64 per lane) and biases ((m, obs_dim), obs units) of lanes, for
        their next episodes."""
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        self.noise_keys[ids] = np.asarray(keys, dtype=np.uint64)
        self.bias[ids] = bias
        self._perturbed = self._perturbed or self.noise > 0.0 or bool(np.any(self.bias[ids]))

    def set_preview_table(self, table: NDArray[np.float64]) -> None:
        """(n, n_preview) sample positions of the preview points (speed profiles; see sensors.py)."""
        self.ptab = np.ascontiguousarray(table, dtype=np.float64)

    # ---- roads
    @property
    def loaded(self) -> bool:
        """Whether every lane has a road (reset may run). Checked on every step, so once
        true it is remembered (a lane's road is replaced, never removed)."""
        if not self._loaded:
            self._loaded = bool((self.lanes[:, LANE_NLEN] > 0).all())
        return self._loaded

    def load_road(self, lane_ids: ArrayLike, road: Road, speed: float | SpeedProfile, dt: float,
                  wheelbase: float, shared: bool = False) -> None:  # fmt: skip
        """Give lanes ``lane_ids`` the road inputs of ``road`` at ``speed`` (or a speed profile).

        ``shared=True``: the lanes read the one shared table, (n, 4) float32 (or the
        settings' ``road_precision``), which is
        resampled only if (road, speed, dt, wheelbase) changed; the caller makes sure
        no other lane is still driving a different shared road. ``shared=False``:
        each lane gets its own copy in the lane-interleaved table (n_blocks, n, 4,
        16), allocated for all blocks on first use (201 MB for 1024 lanes on the
        paper's road) and grown when a longer road comes.
        """
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        n = road.n_samples(speed, dt)
        if shared:
            src = (road, speed if isinstance(speed, SpeedProfile) else float(speed), float(dt), float(wheelbase))
            cur = self._shared_src
            if cur is None or cur[0] is not road or cur[1:] != src[1:]:
                road.sample_table(speed, dt, wheelbase, out=self._shared_capacity(n))
                self._shared_src = src
        else:
            self._own_capacity(n)
            samples = road.sample_table(speed, dt, wheelbase, dtype=self.road_dtype)
            for i in ids:
                blk, d = divmod(int(i), LANES)
                self.own[blk, :n, :, d] = samples
        if isinstance(speed, SpeedProfile):
            self._profile_preview(speed, n, dt)
        self._mark(ids, n, top_speed(speed) * dt, shared)

    def _profile_preview(self, profile: SpeedProfile, n: int, dt: float) -> None:
        """The preview table of a speed profile (sensors.preview_table), for >= n samples.

        One table serves every lane: lanes on a profile all drive the env's one profile.
        """
        if self._n_preview == 0 or (self._ptab_src == (profile, dt) and self.ptab.shape[0] >= n):
            return
        x_front = profile.distance(np.arange(n) * dt)
        self.ptab = preview_table(x_front, self._preview_distance, self._n_preview)
        self._ptab_src = (profile, dt)

    def load_iso_roads(self, lane_ids: ArrayLike, seeds: Sequence[int], classes: str, segment_length: Any,
                       speed: float, dt: float, wheelbase: float, shared: bool = False) -> None:  # fmt: skip
        """Lanes ``lane_ids`` drive ``Road.iso8608(classes, segment_length, seed)``, one seed each.

        The roads are synthesised together and sampled straight into the tables
        (kernels/roads.py: the same values as ``Road.sample_table``, no Road objects).
        ``shared=True`` (one seed): the shared table, resampled only if the road or the
        run changed.
        """
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        n = sampling_plan(road_layout(classes, segment_length), speed, dt, wheelbase).n
        if shared:
            src = ("iso", classes, repr(segment_length), int(seeds[0]), float(speed), float(dt), float(wheelbase))
            if self._shared_src != src:
                sample_iso_roads([seeds[0]], classes, segment_length, speed, dt, wheelbase,
                                 self._shared_capacity(n)[None])  # fmt: skip
                self._shared_src = src
        else:
            self._own_capacity(n)
            key = _road_key(classes, segment_length, speed, dt, wheelbase)
            got, self.own = self.prefetch.take(ids, seeds, key, n, self.own)
            if not got.all():
                rest = [int(s) for s, g in zip(seeds, got) if not g]
                sample_iso_roads(rest, classes, segment_length, speed, dt, wheelbase, self.own, ids[~got],
                                 threads=_threads(len(rest)))  # fmt: skip
        self._mark(ids, n, speed * dt, shared)

    def load_bank_roads(self, lane_ids: ArrayLike, bank: RoadBank, offsets: ArrayLike, shared: bool = False) -> None:
        """Lanes ``lane_ids`` drive the episodes of ``bank`` at ``offsets`` (roads, segments)
        (kernels/bank.py: windows copied into the tables, no synthesis). ``shared=True``
        (one lane, the single env): into the shared table."""
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        if shared:
            bank.fill(self._shared_capacity(bank.n)[None], None, np.asarray(offsets))
            self._shared_src = None  # no longer a named road: the next load_road / load_iso_roads refills it
        else:
            self._own_capacity(bank.n)
            bank.fill(self.own, ids, np.asarray(offsets), threads=_threads(ids.size))
        self._mark(ids, bank.n, bank.speed * bank.dt, shared)

    def prefetch_iso_roads(self, lane_ids: ArrayLike, seeds: Sequence[int], classes: str, segment_length: Any,
                           speed: float, dt: float, wheelbase: float) -> None:  # fmt: skip
        """Start synthesising, in the background, the roads lanes ``lane_ids`` will most likely
        load next (kernels/prefetch.py); a later :meth:`load_iso_roads` of the same seeds
        takes them instead of synthesising, with the same bits."""
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        key = _road_key(classes, segment_length, speed, dt, wheelbase)
        self.prefetch.start(ids, seeds, key, classes, segment_length, self.own)

    def _shared_capacity(self, n: int) -> NDArray[np.floating[Any]]:
        """The shared table, grown to >= n samples."""
        if self.shared.shape[0] < n:
            self.shared = np.zeros((n, 4), dtype=self.road_dtype)
        return self.shared

    def _own_capacity(self, n: int) -> None:
        """The lane-interleaved table, allocated for every block and grown to >= n samples."""
        blocks, cap = self.own.shape[0], self.own.shape[1]
        if blocks < self._n_blocks or cap < n:
            itemsize = float(np.dtype(self.road_dtype).itemsize)
            check_memory(self._n_blocks * max(cap, n) * 4 * LANES * itemsize, f"road tables of {self.n_lanes} lanes")
            new = np.zeros((self._n_blocks, max(cap, n), 4, LANES), dtype=self.road_dtype)
            new[:blocks, :cap] = self.own
            self.own = new

    def _mark(self, ids: NDArray[np.int64], n: int, vdt: float, shared: bool) -> None:
        self.lanes[ids, LANE_ROAD] = 0 if shared else 1
        self.lanes[ids, LANE_NLEN] = n
        self.vdt[ids] = vdt

    def road_inputs(self, lane: int) -> NDArray[np.floating[Any]]:
        """A copy of lane's road inputs [z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt], (n, 4), the tables' dtype."""
        n = int(self.lanes[lane, LANE_NLEN])
        if self.lanes[lane, LANE_ROAD] == 0:
            return self.shared[:n].copy()
        blk, d = divmod(int(lane), LANES)
        return self.own[blk, :n, :, d].copy()

    def road_start(self, lane_ids: ArrayLike) -> NDArray[np.float64]:
        """Road inputs at sample 0 of each lane, (m, 4) float64 (as the kernel sees them)."""
        ids = np.atleast_1d(np.asarray(lane_ids, dtype=np.int64))
        out = np.empty((ids.size, 4))
        own = self.lanes[ids, LANE_ROAD] != 0
        out[~own] = self.shared[0]
        if own.any():  # all lanes at once (a loop over 1024 lanes took 2 ms of each reset)
            blk, d = np.divmod(ids[own], LANES)
            out[own] = self.own[blk, 0, :, d]
        return out

    # ---- lanes
    def reset(self, lane_ids: ArrayLike, S0: NDArray[np.float64]) -> NDArray[np.float32]:
        """Put lanes at rest in state S0 (15, m) at the start of their roads.

        Returns their observations, (m, obs_dim) float32 (a fresh array).
        """
        ids = np.ascontiguousarray(np.atleast_1d(np.asarray(lane_ids, dtype=np.int64)))
        obs = np.empty((ids.size, self.obs_dim), dtype=np.float32)
        reset_lanes(self.blocks, self.consts, self.shared, self.own, self.lanes, self.vdt, self.ptab, self.queue,
                    ids, np.ascontiguousarray(S0, dtype=np.float64), self.cmd0, obs)  # fmt: skip
        if self._perturbed:
            perturb(obs, self.lanes[ids, LANE_K], self.noise_keys[ids], self.bias[ids], self.noise)
        if self._obs_ring is not None:  # until observations arrive, the delay line holds the first
            self._obs_ring[ids] = obs[:, None, :]
        return obs

    def step(self, actions: NDArray[np.float64], fresh: bool = True) -> StepResult:
        """Advance every lane one control interval under ``actions`` (n, 2) float64.

        Returns fresh arrays (:class:`StepResult`); with ``fresh=False`` the reward,
        flags, counts and out are this batch's own, overwritten by the next such step
        (for a caller that copies their values out: the single env, whose step they
        would cost four allocations). Raises ValueError for a non-finite action
        (before any state changes).
        """
        n = self.n_lanes
        # the kernels are compiled for C-contiguous actions: a strided array (a column of a
        # user's batch) would compile a second build of the step kernel, ~2 min
        actions = np.ascontiguousarray(actions)
        obs, vec = np.empty((n, self.obs_dim), dtype=np.float32), np.empty((n, N_VEC))
        reward, flags, counts, out_rows, out = self._scalar_outputs() if not fresh else _scalar_outputs(n)
        chooser = self._chooser
        use_par = chooser is not None and chooser.choose()
        fn = interval_parallel if use_par else interval_serial
        t0 = time.perf_counter()
        bad, ended = fn(self.blocks, self.consts, self.shared, self.own, self.lanes, self.vdt, self.ptab, actions,
                        self.queue, self.head, obs, reward, flags, counts, out_rows, vec)  # fmt: skip
        if bad >= 0:
            raise ValueError(f"action of env {bad} is not finite: {actions[bad]!r}; actions must be finite numbers in [-1, 1]")
        if chooser is not None:
            chooser.record(use_par, time.perf_counter() - t0)
        if self._perturbed:
            perturb(obs, self.lanes[:, LANE_K], self.noise_keys, self.bias, self.noise)
        if self._obs_ring is not None:  # delay: hand out the observation of `delay` steps ago
            depth = self._obs_ring.shape[1]
            self._obs_ring[:, self.head % depth] = obs
            obs = self._obs_ring[:, (self.head + 1) % depth].copy()
        self.head += 1
        return _new_result(StepResult, (obs, reward, flags, counts, out, vec, ended))

    def __getstate__(self) -> dict[str, Any]:
        # step(fresh=False)'s outputs are scratch, and their out is a view of their rows:
        # pickled, the two would be copied apart (the kernel writing one, the caller reading the other)
        # and a new process times the builds afresh (its first calls load the kernels, wake its pool)
        fresh = None if self._chooser is None else BuildChooser()
        return {**self.__dict__, "_scalars": None, "_chooser": fresh}

    def __setstate__(self, state: dict[str, Any]) -> None:
        if "_chooser" not in state or state["blocks"].shape[1] != CONTROL_ROWS * LANES:
            raise ValueError("this LaneBatch was pickled by another version of halfcar_env (its lane layout "
                             "differs); make the env again")  # fmt: skip
        self.__dict__.update(state)

    def _scalar_outputs(self) -> _Scalars:
        """The batch's own (reward, flags, counts, rows, out), made on first use."""
        if self._scalars is None:
            self._scalars = _scalar_outputs(self.n_lanes)
        return self._scalars

    def states(self) -> NDArray[np.float64]:
        """x, v, a of every lane, shape (n, 15) [SI]."""
        out = np.empty((self.n_lanes, N_STATE))
        gather_states(self.blocks, self.n_lanes, out)
        return out

    def sample_index(self) -> NDArray[np.int64]:
        """The current sample index k of every lane (t = k dt)."""
        return self.lanes[:, LANE_K].copy()


class BuildChooser:
    """Which build of the step kernel (serial or parallel: the same bits) runs a large batch's next step.

    It keeps the median wall time of the last 3 timed calls of each build and takes the
    cheaper, re-timing the other now and then (every 64 calls, less often the slower it
    was, at most every 1024): on a busy machine (other processes, torch threads, a
    hypervisor taking a vCPU away) a fork-join region can wait milliseconds for a
    descheduled worker, and the serial build then wins; on a quiet one the parallel
    build is ~1.8x faster at 1024 lanes.

    A build is (re)timed in a burst of :attr:`BURST` calls in a row, and the first call
    after a switch is not timed: a parallel call after a stretch of serial ones wakes the
    thread pool (measured at 1024 lanes: 250-370 us, against 110-150 us for the calls
    after it). Timed alone, those calls kept the parallel build from being chosen again
    once a busy spell had switched to the serial one (measured: 99 % serial steps over
    5000, each ~1.8x the parallel step).
    """

    BURST: Final[int] = 3

    def __init__(self) -> None:
        self.cost = [0.0, 0.0]  # median recent wall time [s] of the (serial, parallel) build
        self.recent: tuple[list[float], list[float]] = ([], [])
        self._calls = 0
        self._next_retime = 0  # the call that re-times the other build
        self._burst = 0  # calls left in the current burst
        self._burst_par = False
        self._last = -1  # the build of the previous call (0 serial, 1 parallel)

    def choose(self) -> bool:
        """Whether the next call runs the parallel build."""
        self._calls += 1
        if self._burst:
            self._burst -= 1
            return self._burst_par
        for par in (True, False):  # time each build (twice) first
            if len(self.recent[par]) < 2:
                return self._start_burst(par)
        ser, par_cost = self.cost
        cheaper_par = par_cost <= ser
        ratio = max(ser, par_cost) / max(min(ser, par_cost), 1e-12)
        period = 64 * int(min(16.0, max(1.0, ratio)))
        if not self._next_retime:  # both builds just timed: the first re-time a period from now
            self._next_retime = self._calls + period
        if self._calls < self._next_retime:
            return cheaper_par
        self._next_retime = self._calls + period
        return self._start_burst(not cheaper_par)

    def _start_burst(self, par: bool) -> bool:
        self._burst, self._burst_par = self.BURST - 1, par
        return par

    def record(self, par: bool, seconds: float) -> None:
        """The wall time of a call of the build ``par`` (not kept for the first call after a switch)."""
        j = int(par)
        if j == self._last:
            recent = self.recent[j]
            recent.append(seconds)
            del recent[:-3]
            self.cost[j] = sorted(recent)[len(recent) // 2]  # median: one spike does not flip
        self._last = j


def _scalar_outputs(n: int) -> _Scalars:
    """Empty (reward (n,), flags (N_FLAG, n), counts (N_COUNT, n), rows, out (N_OUT, n)) for a step.

    out is the first n columns of rows (N_OUT, n + 8): a row stride that is a multiple of 4 kB
    maps the scalars of a lane to one L1 set (measured: +60 ns a lane). The kernel gets the
    whole, C-contiguous rows: as the (non-contiguous) view, its row copies did not vectorise.
    """
    rows = np.empty((N_OUT, n + 8))
    return (np.empty(n), np.empty((N_FLAG, n), dtype=np.bool_), np.empty((N_COUNT, n), dtype=np.int64), rows,
            rows[:, :n])  # fmt: skip


def _threads(n_roads: int) -> int:
    """Threads for synthesising or filling n_roads tables: numba's thread count for a few
    blocks or more (the batch's kernels use as many), else 1."""
    return nb.get_num_threads() if n_roads >= 2 * LANES else 1


def _road_key(classes: str, segment_length: Any, speed: float, dt: float, wheelbase: float) -> tuple[Any, ...]:
    """What an ISO lane table depends on besides its seed (prefetch.RoadKey)."""
    return (classes, repr(segment_length), float(speed), float(dt), float(wheelbase))


def equilibrium(design: NDArray[np.float64], params: VehicleParams, road0: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rest states (15, m) on the road heights road0 (m, 4), for one passive design.

    ``model.equilibrium_states`` of each distinct road start (lanes on a shared road
    need one), in one batched solve (1024 lanes: 13 ms as one call each).
    """
    uniq, inverse = np.unique(road0, axis=0, return_inverse=True)
    return np.ascontiguousarray(equilibrium_states(design, params, uniq)[:, np.ravel(inverse)])


def passive_coefficients(design: NDArray[np.float64], params: VehicleParams, dt: float) -> NDArray[np.float64]:
    """Kernel coefficients (N_COEF,) of one passive design: packed K_hat^-1, c_s, c_f, c_r."""
    return lane_coefficients(design[None, :], params, newmark_constants(dt))[:, 0]
