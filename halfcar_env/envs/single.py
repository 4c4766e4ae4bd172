"""``HalfCarRoad-v0``: the Gymnasium adapter over the control kernels and the core.

The physics lives below (kernels/, simulate.py); this module only shapes the
results into Gymnasium's API. Options, reset options and road drawing are
envs/config.py's, shared with the native vector env, so both run the same code path.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Final

import gymnasium as gym
import numpy as np
from gymnasium.envs.registration import EnvSpec
from numpy.typing import ArrayLike, NDArray

from ..kernels import layout as L
from ..kernels.bank import RoadBank
from ..params import DEFAULT_DESIGN, design_from_unit
from ..road import DEFAULT_BAND, Road, SpeedProfile
from ..simulate import evaluate_designs
from ..util.validate import shown
from .config import (
    EnvConfig,
    arguments_table,
    draw_road,
    env_options,
    episode_bank,
    episode_road,
    episode_speed_check,
    parse_reset_options,
    wheel_motion,
)
from .episode import draw_episode, start_lanes
from .observations import OBS_BOUND, observation_layout, sensor_table
from .rewards import REWARD_INFO_KEYS, design_reward

__all__ = ["STEP_INFO_KEYS", "HalfCarRoadEnv", "as_action", "step_info"]


_OPTIONS = frozenset(env_options())
# the layout's named outputs, bound once (module globals are cheaper than L.X lookups per step)
_TERMINATED, _TRUNCATED, _HITS, _LIFTS = L.FLAG_TERMINATED, L.FLAG_TRUNCATED, L.COUNT_HITS, L.COUNT_LIFTOFFS
_TERMS, _POWER, _T, _COST = L.OUT_REWARD_TERMS, L.OUT_MEAN_POWER, L.OUT_T, L.OUT_COST
_LANE0 = np.zeros(1, dtype=np.int64)
_RV, _STATE, _FORCE, _DAMPING = L.VEC["reward_vector"], L.VEC["state"], L.VEC["force"], L.VEC["damping"]


def _indent(text: str) -> str:
    return text.replace("\n", "\n    ")


class HalfCarRoadEnv(gym.Env[np.ndarray, np.ndarray]):
    """
    ## Description

    The 5-DOF half car of Fossati & Miguel (seat, body heave and pitch, two wheels;
    eqs. 9-14) driving at constant speed over an ISO 8608 road (default: the paper's
    A-B-C road, 3 x 100 m at 24.4 m/s). Two modes:

    * ``mode="control"`` (default): each step advances the Newmark model by one
      control interval (``control_dt`` = ``n_sub`` substeps of ``dt``) holding the
      action, which drives two actuators between body and wheels (``"active"``,
      forces) or sets the front/rear damper coefficients (``"semi_active"``). The
      passive springs, seat suspension and (active mode) dampers are
      ``passive_design``, by default ``hc.DEFAULT_DESIGN``, the centre of the design
      box of eqs. (25)-(30).
    * ``mode="design"``: the paper's parameter selection. One step picks the six
      suspension parameters of eq. (19) and simulates the whole road. With
      ``run_in`` [m] > 0 the car first drives that far over the road's lead-in
      (``hc.evaluate_designs(..., run_in=)``: no start-up transient in f1-f3).

    ## Action Space

    ``Box(-1, 1, (2,), float32)`` in control mode, [front, rear]:
    ``"active"``: force ``u * max_force`` [N] (positive extends the suspension, body
    up and wheel down); ``"semi_active"``: damping ``c_min + (u + 1)/2 (c_max - c_min)``
    [N s/m]. The applied force/damping follows the command through a first-order lag
    ``actuator_lag`` [s] and ``actuator_delay`` control steps; before a delayed
    command arrives it holds 0 N (the passive c_f, c_r clipped to [c_min, c_max]).
    Out-of-range actions are clipped; NaN/inf or a wrong shape raise ``ValueError``.

    ``Box(-1, 1, (6,), float32)`` in design mode: ``hc.design_from_unit`` maps it
    linearly onto the bounds of eqs. (25)-(30), 0 -> the centre.

    ## Observation Space

    ``float32``, clipped to +-1000. ``observation="sensors"`` (default), what a car can
    measure, physical value / scale (scales make each entry O(1) on the paper road):

    <<SENSOR_TABLE>>

    ``observation="full_state"``, SI units, unscaled: 0-4 ``z = [z_c, z_s, theta_s,
    z_tf, z_tr]`` [m, m, rad, m, m] (from static equilibrium), 5-9 their rates, 10-13
    the current road inputs ``[z_Rf, dz_Rf/dt, z_Rr, dz_Rr/dt]`` [m, m/s, m, m/s], then
    the P preview heights [m] (scale 1). Preview entries exist only if
    ``preview_distance`` > 0 (P = ``preview_points``); they are interpolated linearly
    from the sampled road (24 mm apart at 24.4 m/s) and hold the end height past the
    road's end. ``env.unwrapped.observation_names`` / ``observation_scales`` give the
    layout.

    Design mode: ``Box(0, 1000, (3,))``, the last normalised objectives
    ``f_i / f_i(DEFAULT_DESIGN)`` on the same road (zeros after reset).

    ## Rewards

    Control mode, a Python float per step from the interval means of the
    ``n_sub`` substeps (all terms <= 0):

    ``r = -(w_acc <a_seat^2>/(1 m/s^2)^2 + w_f <e_f^2>/(0.005 m)^2 + w_r <e_r^2>/(0.005 m)^2
    + w_u <(u_f^2 + u_r^2)/2>/max_force^2)``

    with a_seat the seat acceleration (eq. 22's signal), e_f, e_r the tire
    deflections z_t - z_R (eqs. 23-24) and u the applied actuator forces (semi-active:
    the controlled dampers' forces -c d(deflection)/dt). ``reward_weights`` (dict, keys
    ``seat_acc, tire_front, tire_rear, effort``) default to 1.0, 0.5, 0.5, 0.1; the
    passive centre design scores about -1 per step on the paper road.
    ``info["rewards"]`` holds the four weighted terms, ``info["reward_vector"]`` the
    unweighted per-step objective terms ``[-<a_seat^2>, -<e_f^2>, -<e_r^2>]`` [SI]
    (MO-Gymnasium style; the episode mean of term i is -f_i^2 over the samples).

    Design mode: ``r = -sum_i w_i f_i / f_i(DEFAULT_DESIGN) / sum_i w_i`` over the
    first three weights (-1 for the default design).

    ## Starting State

    At rest in static equilibrium on the road heights at t = 0 (simulate.py), the
    actuator at its reset command. Design mode with ``run_in`` > 0: at rest
    ``run_in`` metres before x = 0 on the road's lead-in (its own ISO 8608
    continuation, else the mirrored road; road/lead_in.py), the objectives from x = 0.

    ## Episode End

    One episode is one road. Truncation when the front wheel reaches the end of the
    road, i.e. fewer than ``n_sub`` road samples remain (1229 steps on the paper road
    at the defaults). Termination (``terminate_on_limit=True`` only) in the step with
    a suspension-travel-limit hit (|deflection| > ``travel_limit``) or a tire lift-off
    (static + dynamic tire force < 0). Design mode: every step terminates.

    A new road is drawn from ``self.np_random`` at every reset (``vary_road``) unless
    ``road_seed`` fixes it; design mode fixes ``road_seed=0`` by default so designs
    are compared on one road. ``reset(options=...)`` can pin, for that episode,
    ``road_classes``, ``segment_length``, ``speed`` [m/s], ``seed`` (the road's seed)
    or pass ``road`` (a ``halfcar_env.Road``).

    ## Info

    Every control step: ``rewards``, ``reward_vector``, ``state`` (z, dz/dt, float64
    [SI]), ``travel_limit_hits`` and ``tire_liftoffs`` (episode totals, counted per
    substep and per suspension/tire), ``actuator_force`` [N] (applied, after lag and
    delay; semi-active: the damper forces), ``actuator_power`` [W] (interval mean of
    the power the actuators put in), ``damping`` [N s/m] (front/rear in use), ``t`` [s].
    Reset: ``state``, ``t``, ``road_seed``. Design step: ``design`` (physical units),
    ``objectives`` [f1 m/s^2, f2 m, f3 m] (identical to ``hc.evaluate_designs`` on
    ``env.unwrapped.road`` with the env's ``run_in``), ``normalised_objectives``, ``reward_vector`` = -objectives.

    ## Arguments

    <<ARGUMENTS_TABLE>>

    An unknown kwarg or a bad value raises ``ValueError`` naming the valid options.
    ``env.unwrapped.evaluate(designs)`` evaluates a population (n, 6) [physical] in
    one kernel call (design mode or not).

    ## Version History

    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, **kwargs: Any) -> None:
        self.config = cfg = EnvConfig.from_kwargs(**kwargs)
        self.render_mode = cfg.render_mode
        self.action_space, self.observation_space = cfg.spaces()
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / cfg.control_dt))}
        self._design_mode = cfg.mode == "design"
        self._batch = None if self._design_mode else cfg.make_batch(1)
        self._road_cache: dict[Any, Road] = {}
        self._ref_objectives: tuple[Road, float | SpeedProfile, NDArray[np.float64]] | None = None
        self._checked: set[tuple[Any, Any]] = {(DEFAULT_BAND, cfg.speed)}
        self._road: Road | None = None  # the episode's Road, built on first use for ISO roads
        # (classes, segment lengths, seed) of an ISO road, or (bank, offsets) of a road-bank episode
        self._road_spec: tuple[str, Any, int] | tuple[RoadBank, NDArray[np.int64]] | None = None
        self._bank: list[RoadBank] = []  # the bank of this env's own settings (road_bank), once built
        self.road_seed: int | None = None
        self.speed: float | SpeedProfile = cfg.drive_speed  # this episode's (options['speed'] may change it)
        self.episode_params = cfg.params  # this episode's vehicle (randomize draws it at reset)
        self._act_shape = self.action_space.shape
        self._last_obs: NDArray[np.float32] | None = None

    # -- options as attributes: ``env.unwrapped.max_force`` is ``env.unwrapped.config.max_force``
    def __getattr__(self, name: str) -> Any:
        config = self.__dict__.get("config")
        if config is None or name not in _OPTIONS:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return config.weights if name == "reward_weights" else getattr(config, name)

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Name of every observation entry, in order."""
        if self._design_mode:
            return ("f1_normalised", "f2_normalised", "f3_normalised")
        return observation_layout(self.config.observation, self.config.n_preview)[0]

    @property
    def observation_scales(self) -> NDArray[np.float64]:
        """Physical value = observation * scale, per entry (SI units)."""
        if self._design_mode:
            return np.ones(3)
        return observation_layout(self.config.observation, self.config.n_preview)[1]

    # -- the spec reports this env's episode length (TimeAwareObservation reads it); no
    # TimeLimit is applied, so a longer road from reset options still runs to its end
    @property
    def spec(self) -> EnvSpec | None:
        spec = self.__dict__.get("_spec")
        return None if spec is None else replace(spec, max_episode_steps=self.max_episode_steps)

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self.__dict__["_spec"] = value

    @property
    def max_episode_steps(self) -> int:
        """Steps of an episode on the configured road at the configured speed (design mode: 1)."""
        if self._design_mode:
            return 1
        return (self.config.road_samples() - 1) // self.config.n_sub

    @property
    def _road_seed_info(self) -> int:
        """info["road_seed"]: the episode road's seed, -1 for a Road given in reset options or a
        road-bank episode."""
        return -1 if self.road_seed is None else self.road_seed

    # -- reset ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:  # fmt: skip
        super().reset(seed=seed)
        cfg = self.config
        opts = parse_reset_options(options, cfg)
        speed = opts.get("speed", cfg.drive_speed)
        batch = self._batch
        if batch is None or "road" in opts or cfg.road_objects:  # design mode, a given Road, events
            road, road_seed = draw_road(cfg, self.np_random, opts, self._road_cache)
            episode_speed_check(cfg, road.band, speed, self._checked)
            self._road, self._road_spec = road, None
            if batch is not None:  # resampled only when the road or the speed changed (LaneBatch checks)
                batch.load_road([0], road, speed, cfg.dt, cfg.params.wheelbase, shared=True)
        else:
            episode_speed_check(cfg, DEFAULT_BAND, speed, self._checked)
            bank = episode_bank(cfg, opts, self._bank)
            if bank is not None:  # windows of the road bank (kernels/bank.py)
                offsets = bank.draw_offsets(self.np_random)
                batch.load_bank_roads([0], bank, offsets[None], shared=True)
                self._road, self._road_spec, road_seed = None, (bank, offsets), None
            else:  # an ISO road by its seed: synthesised straight into the table, no Road object
                classes, seg, road_seed = episode_road(cfg, self.np_random, opts)
                batch.load_iso_roads([0], [road_seed], classes, seg, speed, cfg.dt, cfg.params.wheelbase,
                                     shared=True)  # fmt: skip
                self._road, self._road_spec = None, (classes, seg, road_seed)
        self.road_seed, self.speed = road_seed, speed
        draw = draw_episode(self.np_random, cfg) if cfg.draws_episode else None
        self.episode_params = cfg.params if draw is None else draw.params
        info: dict[str, Any] = {"road_seed": self._road_seed_info, "t": 0.0}
        if cfg.randomize:
            assert draw is not None
            info["params"] = dict(draw.drawn)
        if batch is None:
            obs = np.zeros(3, dtype=np.float32)
        else:
            obs_m, S0 = start_lanes(cfg, batch, _LANE0, None if draw is None else [draw])
            obs = obs_m[0]
            info["state"] = S0[:10, 0].copy()
        self._last_obs = obs
        return obs, info

    # -- step ------------------------------------------------------------------------
    def step(self, action: ArrayLike) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = action
        if type(a) is not np.ndarray or a.dtype != np.float64:
            a = as_action(action, self._act_shape)
        elif a.shape != self._act_shape:
            raise ValueError(f"action must have shape {self._act_shape}, got {a.shape}")
        if self._design_mode:
            return self._design_step(a)
        if self._batch is None or (self._road is None and self._road_spec is None):  # not self.road: that
            raise RuntimeError("call reset() before step()")  # would synthesise a Road the step does not need
        res = self._batch.step(a.reshape(1, 2), fresh=False)  # the scalars are copied out here
        v = res.out[:, 0].tolist()
        obs = res.obs[0]
        self._last_obs = obs
        flags = res.flags.ravel().tolist()  # one lane: (N, 1) rows -> their values (cheaper than [:, 0])
        info = step_info(v, res.vec[0], res.counts.ravel().tolist())
        info["road_seed"] = self._road_seed_info
        speed = self.speed
        if type(speed) is float:
            info["speed"], info["x"] = speed, speed * v[_T]
        else:
            info["speed"], info["x"] = wheel_motion(speed, v[_T])
        return obs, res.reward.item(), flags[_TERMINATED], flags[_TRUNCATED], info

    def _design_step(self, a: NDArray[np.float64]) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite numbers in [-1, 1], got {a!r}")
        design = design_from_unit(np.clip(a, -1.0, 1.0))
        f = self.evaluate(design[None])[0]
        norm = f / self.reference_objectives()
        reward = float(design_reward(norm, self.config.reward_weights))
        obs = np.clip(norm, 0.0, OBS_BOUND).astype(np.float32)
        self._last_obs = obs
        info = {"design": design, "objectives": f, "normalised_objectives": norm, "reward_vector": -f, "t": 0.0,
                "road_seed": self._road_seed_info}  # fmt: skip
        return obs, reward, True, False, info

    @property
    def road(self) -> Road | None:
        """The episode's road (None before the first reset); an ISO road is synthesised on
        first access (the kernel's tables are sampled without it)."""
        spec = self._road_spec
        if self._road is None and spec is not None and isinstance(spec[0], RoadBank):
            self._road = spec[0].episode_road(spec[1])  # a road-bank episode: the spline through its samples
        elif self._road is None and spec is not None and len(spec) == 3:
            classes, seg, seed = spec
            key = (classes, seg, seed)
            self._road = self._road_cache.get(key) or Road.iso8608(classes, seg, seed=seed)
            if not self.config.vary_road:  # the fixed road: keep it
                self._road_cache.clear()
                self._road_cache[key] = self._road
        return self._road

    # -- design mode helpers -------------------------------------------------------------
    def _ensure_road(self) -> Road:
        road = self.road
        if road is None:
            road, self.road_seed = draw_road(self.config, self.np_random, {}, self._road_cache)
            self._road = road
        return road

    def evaluate(self, designs: ArrayLike) -> NDArray[np.float64]:
        """Objectives [f1, f2, f3] of designs (n, 6) [physical units] on this env's road.

        One compiled call through the core kernel for the whole population, the same
        numbers as ``hc.evaluate_designs(designs, env.road, env.speed, env.dt, env.params,
        run_in=env.config.run_in)``.
        """
        road = self._ensure_road()
        return evaluate_designs(designs, road, self.speed, self.config.dt, self.config.params, run_in=self.config.run_in)

    def reference_objectives(self) -> NDArray[np.float64]:
        """[f1, f2, f3] of ``hc.DEFAULT_DESIGN`` on the current road (the design-mode normaliser)."""
        road = self._ensure_road()
        ref = self._ref_objectives
        if ref is None or ref[0] is not road or ref[1] != self.speed:
            ref = (road, self.speed, self.evaluate(np.asarray(DEFAULT_DESIGN)[None])[0])
            self._ref_objectives = ref
        return ref[2]

    # -- render ------------------------------------------------------------------------
    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; make the env with render_mode='rgb_array'")
            return None
        from .render import render_frame

        started = self._road is not None or self._road_spec is not None
        road = self._ensure_road()
        if self._batch is not None and started:
            state = self._batch.states()[0]
            t = float(self._batch.sample_index()[0]) * self.config.dt
        else:
            state, t = np.zeros(15), 0.0
        return render_frame(state, road, float(wheel_motion(self.speed, t)[1]), self.config.params)


HalfCarRoadEnv.__doc__ = (HalfCarRoadEnv.__doc__ or "").replace("<<SENSOR_TABLE>>", _indent(sensor_table())).replace(
    "<<ARGUMENTS_TABLE>>", _indent(arguments_table()))


#: The keys of a control step's info, in :func:`step_info`'s order (the single env then adds
#: road_seed, speed and x; the vector env builds the same keys as arrays from this tuple).
STEP_INFO_KEYS: Final[tuple[str, ...]] = (
    *REWARD_INFO_KEYS, "reward_vector", "state", "travel_limit_hits", "tire_liftoffs", "actuator_force",
    "actuator_power", "damping", "t", "cost",
)  # fmt: skip


def step_info(v: list[float], w: NDArray[np.float64], counts: list[int]) -> dict[str, Any]:
    """The control-step info of one env from its kernel outputs (``v``: out[:, i] as a list,
    ``w``: its fresh vec row, so slices of it are this step's own; ``counts``: counts[:, i]),
    keyed as STEP_INFO_KEYS (checked at import). A literal dict: dict(zip(STEP_INFO_KEYS,
    ...)) took 3.6 against 1.5 us (timeit). A test holds the vector env's infos to
    SyncVectorEnv's batching of these."""
    r = _TERMS
    return {
        "reward_seat_acc": v[r], "reward_tire_front": v[r + 1], "reward_tire_rear": v[r + 2],
        "reward_effort": v[r + 3],
        "reward_vector": w[_RV],
        "state": w[_STATE],
        "travel_limit_hits": counts[_HITS],
        "tire_liftoffs": counts[_LIFTS],
        "actuator_force": w[_FORCE],
        "actuator_power": v[_POWER],
        "damping": w[_DAMPING],
        "t": v[_T],
        "cost": v[_COST],
    }  # fmt: skip


assert tuple(step_info([0.0] * L.N_OUT, np.zeros(L.N_VEC), [0] * L.N_COUNT)) == STEP_INFO_KEYS, "step_info's keys"


def as_action(action: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """A float64 array of ``shape``; ValueError for a wrong shape, complex values or a non-number."""
    try:
        a = action if type(action) is np.ndarray else np.asarray(action)
        kind = a.dtype.kind
        if kind == "c":
            raise ValueError(f"action must be real numbers with shape {shape}, got complex values {shown(action)}")
        if kind not in "fiu":  # bools, strings, objects: numbers only
            if kind == "b" or kind in "SUV":
                raise TypeError
            a = np.asarray(a, dtype=np.float64)
        else:
            a = a.astype(np.float64, copy=False)
    except (TypeError, ValueError, OverflowError) as exc:  # OverflowError: ints beyond float64
        if isinstance(exc, ValueError) and "complex" in str(exc):
            raise
        raise ValueError(f"action must be an array of finite numbers with shape {shape}, got {shown(action)}") from None
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return a
