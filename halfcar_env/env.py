"""``HalfCarRoad-v0``: the Gymnasium adapter over the control driver and the core kernel.

The physics lives below (control.py, newmark.py, simulate.py); this module only
validates options, draws roads from ``self.np_random`` and shapes the results into
Gymnasium's API. :class:`EnvConfig` and :func:`draw_road` are shared with the native
vector env, so both run the same code path.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, Final

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from . import control, lanes
from .params import DEFAULT_DESIGN, VehicleParams, as_design_array, design_from_unit
from .road import DEFAULT_BAND, ISO8608_LIMITS, Road
from .simulate import PAPER_SPEED, check_time_step, evaluate_designs

MODES: Final[tuple[str, ...]] = ("control", "design")
RENDER_MODES: Final[tuple[str | None, ...]] = (None, "rgb_array")
#: Default reward weights (see the env docstring, "Rewards").
DEFAULT_REWARD_WEIGHTS: Final[dict[str, float]] = {
    "seat_acc": 1.0, "tire_front": 0.5, "tire_rear": 0.5, "effort": 0.1,
}  # fmt: skip
RESET_OPTIONS: Final[tuple[str, ...]] = ("road", "seed", "road_classes", "segment_length", "speed")
_MAX_SEED = 2**63 - 1


def _number(name: str, value: Any, *, low: float = 0.0, strict: bool = True, unit: str = "") -> float:
    """A finite real > low (or >= low); ValueError naming the valid range otherwise."""
    rng = f"{'>' if strict else '>='} {low:g}{' ' + unit if unit else ''}"
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a finite number {rng}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < low or (strict and v == low):
        raise ValueError(f"{name} must be a finite number {rng}, got {value!r}")
    return v


def _integer(name: str, value: Any, *, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ValueError(f"{name} must be an int >= {low}, got {value!r}")
    return int(value)


def _choice(name: str, value: Any, options: Sequence[Any]) -> Any:
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}; got {value!r}")
    return value


def _classes(value: Any) -> str:
    valid = "".join(ISO8608_LIMITS)
    letters = list(value) if isinstance(value, (str, list, tuple)) else None
    if not letters or not all(isinstance(c, str) and c.upper() in ISO8608_LIMITS for c in letters):
        raise ValueError(f"road_classes must be a non-empty string of ISO 8608 classes from {valid!r}, got {value!r}")
    return "".join(c.upper() for c in letters)


def _lengths(value: Any, n: int) -> float | tuple[float, ...]:
    if np.ndim(value) == 0:
        return _number("segment_length", value, unit="m")
    vals = tuple(_number("segment_length", v, unit="m") for v in np.ravel(value))
    if len(vals) != n:
        raise ValueError(f"segment_length has {len(vals)} entries but road_classes has {n} classes")
    return vals


def _seed(name: str, value: Any) -> int | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 0 <= value <= _MAX_SEED:
        raise ValueError(f"{name} must be None or an int in [0, 2**63 - 1], got {value!r}")
    return int(value)


@dataclass(frozen=True)
class EnvConfig:
    """Validated options of ``HalfCarRoad-v0`` (units in brackets; see the env docstring)."""

    mode: str = "control"
    actuator: str = "active"
    observation: str = "sensors"
    preview_distance: float = 0.0  # [m]
    preview_points: int = 10  # [-]
    control_dt: float = 0.01  # [s]
    dt: float = 0.001  # [s]
    max_force: float = 3000.0  # [N] active force at action +-1
    c_min: float = 500.0  # [N s/m] semi-active damping at action -1
    c_max: float = 8000.0  # [N s/m] semi-active damping at action +1
    actuator_lag: float = 0.0  # [s] first-order time constant
    actuator_delay: int = 0  # [control steps]
    passive_design: tuple[float, ...] = tuple(float(v) for v in DEFAULT_DESIGN)  # eq. (19)
    road_classes: str = "ABC"
    segment_length: float | tuple[float, ...] = 100.0  # [m]
    speed: float = PAPER_SPEED  # [m/s]
    road_seed: int | None = None
    vary_road: bool = True
    reward_weights: tuple[float, float, float, float] = (1.0, 0.5, 0.5, 0.1)  # acc, f, r, effort
    travel_limit: float = 0.08  # [m]
    terminate_on_limit: bool = False
    params: VehicleParams = field(default_factory=VehicleParams)
    render_mode: str | None = None

    @property
    def n_sub(self) -> int:
        """Newmark substeps per control step."""
        return int(round(self.control_dt / self.dt))

    @property
    def n_preview(self) -> int:
        return self.preview_points if self.preview_distance > 0.0 else 0

    @property
    def obs_dim(self) -> int:
        if self.mode == "design":
            return 3
        base = len(control.SENSOR_NAMES) if self.observation == "sensors" else len(control.FULL_STATE_NAMES)
        return base + self.n_preview

    @property
    def weights(self) -> dict[str, float]:
        return dict(zip(DEFAULT_REWARD_WEIGHTS, self.reward_weights))

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Validate keyword options; ValueError names the valid options or range."""
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise ValueError(f"unknown option(s) {', '.join(map(repr, unknown))}; valid options are {', '.join(names)}")
        k = dict(kwargs)
        mode = _choice("mode", k.get("mode", "control"), MODES)
        out: dict[str, Any] = {"mode": mode}
        out["actuator"] = _choice("actuator", k.get("actuator", "active"), control.ACTUATORS)
        out["observation"] = _choice("observation", k.get("observation", "sensors"), control.OBSERVATIONS)
        out["preview_distance"] = _number("preview_distance", k.get("preview_distance", 0.0), strict=False, unit="m")
        out["preview_points"] = _integer("preview_points", k.get("preview_points", 10), low=1)
        dt = _number("dt", k.get("dt", 0.001), unit="s")
        cdt = _number("control_dt", k.get("control_dt", 0.01), unit="s")
        n_sub = round(cdt / dt)
        if n_sub < 1 or abs(n_sub * dt - cdt) > 1e-9 * cdt:
            raise ValueError(f"control_dt = {cdt:g} s must be an integer multiple (>= 1) of dt = {dt:g} s")
        out["dt"], out["control_dt"] = dt, cdt
        out["max_force"] = _number("max_force", k.get("max_force", 3000.0), unit="N")
        c_min = _number("c_min", k.get("c_min", 500.0), strict=False, unit="N s/m")
        c_max = _number("c_max", k.get("c_max", 8000.0), unit="N s/m")
        if c_max <= c_min:
            raise ValueError(f"c_max ({c_max:g}) must be greater than c_min ({c_min:g}) [N s/m]")
        out["c_min"], out["c_max"] = c_min, c_max
        out["actuator_lag"] = _number("actuator_lag", k.get("actuator_lag", 0.0), strict=False, unit="s")
        out["actuator_delay"] = _integer("actuator_delay", k.get("actuator_delay", 0), low=0)
        try:
            X = as_design_array(k.get("passive_design", DEFAULT_DESIGN), check_bounds=False)
        except ValueError as exc:
            raise ValueError(f"passive_design: {exc}") from None
        if X.shape[0] != 1 or not (X > 0).all():
            raise ValueError("passive_design must be 6 positive values [k_s, c_s, k_f, c_f, k_r, c_r] (eq. 19)")
        out["passive_design"] = tuple(float(v) for v in X[0])
        out["road_classes"] = _classes(k.get("road_classes", "ABC"))
        out["segment_length"] = _lengths(k.get("segment_length", 100.0), len(out["road_classes"]))
        out["speed"] = _number("speed", k.get("speed", PAPER_SPEED), unit="m/s")
        vary = k.get("vary_road", None)
        if vary is not None and not isinstance(vary, (bool, np.bool_)):
            raise ValueError(f"vary_road must be None, True or False, got {vary!r}")
        seed = _seed("road_seed", k.get("road_seed", None))
        if vary is None:
            # control: a new road every episode unless a seed pins it; design: one road
            vary = seed is None and mode == "control"
        if vary and seed is not None:
            raise ValueError("road_seed fixes the road, vary_road=True asks for a new one per episode: pass one of them")
        out["vary_road"] = bool(vary)
        out["road_seed"] = None if vary else (0 if seed is None else seed)
        w = k.get("reward_weights", None) or {}
        if not isinstance(w, Mapping):
            raise ValueError(f"reward_weights must be a dict with keys {', '.join(DEFAULT_REWARD_WEIGHTS)}, got {w!r}")
        bad = sorted(set(w) - set(DEFAULT_REWARD_WEIGHTS))
        if bad:
            raise ValueError(f"unknown reward_weights key(s) {bad}; valid keys are {', '.join(DEFAULT_REWARD_WEIGHTS)}")
        ws = {n: _number(f"reward_weights[{n!r}]", w.get(n, d), strict=False) for n, d in DEFAULT_REWARD_WEIGHTS.items()}
        if mode == "design" and ws["seat_acc"] + ws["tire_front"] + ws["tire_rear"] == 0.0:
            raise ValueError("design mode needs a positive reward weight on seat_acc, tire_front or tire_rear")
        out["reward_weights"] = tuple(ws.values())
        out["travel_limit"] = _number("travel_limit", k.get("travel_limit", 0.08), unit="m")
        term = k.get("terminate_on_limit", False)
        if not isinstance(term, (bool, np.bool_)):
            raise ValueError(f"terminate_on_limit must be True or False, got {term!r}")
        out["terminate_on_limit"] = bool(term)
        params = k.get("params", None)
        if params is None:
            params = VehicleParams()
        if not isinstance(params, VehicleParams):
            raise ValueError(f"params must be a halfcar_env.VehicleParams, got {type(params).__name__}")
        out["params"] = params
        out["render_mode"] = _choice("render_mode", k.get("render_mode", None), RENDER_MODES)
        cfg = cls(**out)
        # dt must resolve the model's highest mode and the road's band at this speed
        try:
            check_time_step(X, _BandOnly(DEFAULT_BAND), cfg.speed, cfg.dt, params)  # type: ignore[arg-type]
        except ValueError as exc:
            raise ValueError(f"dt/speed: {exc}") from None
        return cfg

    def kernel_constants(self) -> NDArray[np.float64]:
        return control.kernel_constants(
            self.params, dt=self.dt, n_sub=self.n_sub, actuator=self.actuator, max_force=self.max_force,
            c_min=self.c_min, c_max=self.c_max, actuator_lag=self.actuator_lag,
            travel_limit=self.travel_limit, observation=self.observation,
            preview_distance=self.preview_distance, preview_points=self.preview_points,
            terminate_on_limit=self.terminate_on_limit, weights=self.reward_weights,
        )  # fmt: skip

    def reset_command(self) -> NDArray[np.float64]:
        """The actuator command before the first (delayed) action: 0 N, or the passive
        dampers clipped to [c_min, c_max]."""
        if self.actuator == "active":
            return np.zeros(2)
        d = self.passive_design
        return np.clip(np.array([d[3], d[5]]), self.c_min, self.c_max)

    def make_batch(self, n: int) -> lanes.LaneBatch:
        design = np.array(self.passive_design)
        return lanes.LaneBatch(
            n, self.kernel_constants(), lanes.passive_coefficients(design, self.params, self.dt),
            self.obs_dim, queue_depth=self.actuator_delay + 1, cmd0=self.reset_command(),
        )  # fmt: skip

    def spaces(self) -> tuple[spaces.Box, spaces.Box]:
        """(action space, observation space) of one env."""
        n_act = 6 if self.mode == "design" else 2
        act = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        low = 0.0 if self.mode == "design" else -control.OBS_BOUND
        obs = spaces.Box(low, control.OBS_BOUND, (self.obs_dim,), np.float32)
        return act, obs


@dataclass(frozen=True)
class _BandOnly:
    band: tuple[float, float]


def parse_reset_options(options: Mapping[str, Any] | None, cfg: EnvConfig) -> dict[str, Any]:
    """Validate ``reset(options=...)``; they apply to the episode this reset starts."""
    if not options:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict with keys among {', '.join(RESET_OPTIONS)}, got {options!r}")
    bad = sorted(set(options) - set(RESET_OPTIONS))
    if bad:
        raise ValueError(f"unknown reset option(s) {bad}; valid options are {', '.join(RESET_OPTIONS)}")
    out: dict[str, Any] = {}
    if "road" in options:
        if not isinstance(options["road"], Road):
            raise ValueError(f"options['road'] must be a halfcar_env.Road, got {type(options['road']).__name__}")
        if any(k in options for k in ("seed", "road_classes", "segment_length")):
            raise ValueError("options['road'] cannot be combined with 'seed', 'road_classes' or 'segment_length'")
        out["road"] = options["road"]
    if "seed" in options:
        out["seed"] = _seed("options['seed']", options["seed"])
    classes = _classes(options["road_classes"]) if "road_classes" in options else cfg.road_classes
    if "road_classes" in options:
        out["road_classes"] = classes
    if "segment_length" in options or "road_classes" in options:
        seg = options.get("segment_length", cfg.segment_length if np.ndim(cfg.segment_length) == 0 else 100.0)
        out["segment_length"] = _lengths(seg, len(classes))
    if "speed" in options:
        out["speed"] = _number("options['speed']", options["speed"], unit="m/s")
    return out


def draw_road(cfg: EnvConfig, rng: np.random.Generator, opts: Mapping[str, Any],
              cache: dict[Any, Road]) -> tuple[Road, int | None]:  # fmt: skip
    """The road of a new episode and its seed (None for a given Road).

    options['road'] > options['seed'] > a seed drawn from ``rng`` (vary_road) >
    cfg.road_seed (a fixed road, synthesised once and kept in ``cache``). Exactly one
    integer is drawn from ``rng`` per varied road, so N single envs seeded s + i and
    a vector env seeded s draw the same roads.
    """
    if "road" in opts:
        return opts["road"], None
    classes = opts.get("road_classes", cfg.road_classes)
    seg = opts.get("segment_length", cfg.segment_length)
    if "seed" in opts and opts["seed"] is not None:
        seed = opts["seed"]
    elif cfg.vary_road:
        seed = int(rng.integers(0, _MAX_SEED))
    else:
        seed = cfg.road_seed
    key = (classes, seg, seed)
    road = cache.get(key)
    if road is None:
        road = Road.iso8608(classes, seg, seed=seed)
        if not cfg.vary_road and "seed" not in opts:
            cache.clear()
            cache[key] = road
    return road, seed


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
      suspension parameters of eq. (19) and simulates the whole road.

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

    | # | entry | physical quantity | unit | scale |
    |---|-------|-------------------|------|-------|
    | 0 | seat_acc | seat acceleration d2z_c/dt2 | m/s^2 | 1 |
    | 1 | body_acc_front | body acceleration at the front attachment, d2/dt2 (z_s - a theta) | m/s^2 | 1 |
    | 2 | body_acc_rear | body acceleration at the rear attachment, d2/dt2 (z_s + b theta) | m/s^2 | 1 |
    | 3 | deflection_front | suspension deflection z_s - a theta - z_tf | m | 0.01 |
    | 4 | deflection_rear | suspension deflection z_s + b theta - z_tr | m | 0.01 |
    | 5 | deflection_rate_front | d/dt of entry 3 | m/s | 0.1 |
    | 6 | deflection_rate_rear | d/dt of entry 4 | m/s | 0.1 |
    | 7 | body_velocity_front | d/dt (z_s - a theta) (integrated accelerometer) | m/s | 0.1 |
    | 8 | body_velocity_rear | d/dt (z_s + b theta) | m/s | 0.1 |
    | 9 | wheel_acc_front | d2z_tf/dt2 | m/s^2 | 10 |
    | 10 | wheel_acc_rear | d2z_tr/dt2 | m/s^2 | 10 |
    | 11.. | preview_j | road height (j/P) preview_distance ahead of the front wheel minus the height under it, j = 1..P | m | 0.01 |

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
    actuator at its reset command.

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
    ``env.unwrapped.road``), ``normalised_objectives``, ``reward_vector`` = -objectives.

    ## Arguments

    | kwarg | default | meaning |
    |-------|---------|---------|
    | mode | "control" | "control" or "design" |
    | actuator | "active" | "active" or "semi_active" |
    | observation | "sensors" | "sensors" or "full_state" |
    | preview_distance | 0.0 | road preview ahead of the front wheel [m] (0: none) |
    | preview_points | 10 | preview samples P |
    | control_dt | 0.01 | control interval [s], an integer multiple of dt |
    | dt | 0.001 | Newmark step [s] |
    | max_force | 3000.0 | active force at action +-1 [N] |
    | c_min, c_max | 500.0, 8000.0 | semi-active damping range [N s/m] |
    | actuator_lag | 0.0 | first-order lag time constant [s] |
    | actuator_delay | 0 | command delay [control steps] |
    | passive_design | hc.DEFAULT_DESIGN | [k_s, c_s, k_f, c_f, k_r, c_r] [N/m, N s/m] |
    | road_classes | "ABC" | ISO 8608 classes of the segments, in order |
    | segment_length | 100.0 | [m], one value or one per class |
    | speed | 24.4 | [m/s] |
    | road_seed | None (design: 0) | fixes the road |
    | vary_road | not road_seed (design: False) | a new road per episode |
    | reward_weights | see Rewards | dict |
    | travel_limit | 0.08 | suspension travel limit [m] |
    | terminate_on_limit | False | end the episode on a limit hit or lift-off |
    | params | VehicleParams() | vehicle constants (Table 2) |
    | render_mode | None | None or "rgb_array" |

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
        self._ref_objectives: tuple[Road, float, NDArray[np.float64]] | None = None
        self._checked: set[tuple[Any, float]] = {(DEFAULT_BAND, cfg.speed)}
        self.road: Road | None = None
        self.road_seed: int | None = None
        self.speed: float = cfg.speed
        self._act_shape = self.action_space.shape
        self._last_obs: NDArray[np.float32] | None = None
        self._renderer: Any = None

    # -- attributes the baselines and the study read -------------------------------
    dt = property(lambda self: self.config.dt, doc="Newmark time step [s].")
    control_dt = property(lambda self: self.config.control_dt, doc="Control interval [s].")
    params = property(lambda self: self.config.params, doc="VehicleParams.")
    mode = property(lambda self: self.config.mode)
    actuator = property(lambda self: self.config.actuator)
    observation = property(lambda self: self.config.observation)
    passive_design = property(lambda self: np.array(self.config.passive_design), doc="[k_s, c_s, k_f, c_f, k_r, c_r]")
    max_force = property(lambda self: self.config.max_force)
    c_min = property(lambda self: self.config.c_min)
    c_max = property(lambda self: self.config.c_max)
    actuator_lag = property(lambda self: self.config.actuator_lag)
    actuator_delay = property(lambda self: self.config.actuator_delay)
    preview_distance = property(lambda self: self.config.preview_distance)
    preview_points = property(lambda self: self.config.preview_points)
    reward_weights = property(lambda self: self.config.weights)

    @property
    def observation_names(self) -> tuple[str, ...]:
        """Name of every observation entry, in order."""
        if self._design_mode:
            return ("f1_normalised", "f2_normalised", "f3_normalised")
        return control.observation_layout(self.config.observation, self.config.n_preview)[0]

    @property
    def observation_scales(self) -> NDArray[np.float64]:
        """Physical value = observation * scale, per entry (SI units)."""
        if self._design_mode:
            return np.ones(3)
        return control.observation_layout(self.config.observation, self.config.n_preview)[1]

    # -- reset ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:  # fmt: skip
        super().reset(seed=seed)
        cfg = self.config
        opts = parse_reset_options(options, cfg)
        road, road_seed = draw_road(cfg, self.np_random, opts, self._road_cache)
        speed = opts.get("speed", cfg.speed)
        self._validate_speed(road, speed)
        self.road, self.road_seed, self.speed = road, road_seed, speed
        info: dict[str, Any] = {"road_seed": road_seed, "t": 0.0}
        if self._design_mode:
            obs = np.zeros(3, dtype=np.float32)
        else:
            batch = self._batch
            assert batch is not None
            # resampled only when the road or the speed changed (LaneBatch checks)
            batch.load_road([0], road, speed, cfg.dt, cfg.params.wheelbase, shared=True)
            S0 = lanes.equilibrium(np.array(cfg.passive_design), cfg.params, batch.road_start([0]))
            obs = batch.reset([0], S0)[0]
            info["state"] = S0[:10, 0].copy()
        self._last_obs = obs
        return obs, info

    def _validate_speed(self, road: Road, speed: float) -> None:
        key = (getattr(road, "band", None), speed)
        if key not in self._checked:
            X = np.array(self.config.passive_design)[None]
            check_time_step(X, road, speed, self.config.dt, self.config.params)
            self._checked.add(key)

    # -- step ------------------------------------------------------------------------
    def step(self, action: ArrayLike) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        a = action
        if type(a) is not np.ndarray or a.dtype != np.float64:
            a = as_action(action, self._act_shape)
        elif a.shape != self._act_shape:
            raise ValueError(f"action must have shape {self._act_shape}, got {a.shape}")
        if self._design_mode:
            return self._design_step(a)
        if self._batch is None or self.road is None:
            raise RuntimeError("call reset() before step()")
        obs2, out, vec = self._batch.step(a.reshape(1, 2))
        v = out[:, 0].tolist()
        w = vec[0]  # a fresh array: its slices are this step's own
        info = {
            "rewards": {"seat_acc": v[1], "tire_front": v[2], "tire_rear": v[3], "effort": v[4]},
            "reward_vector": w[0:3],
            "state": w[7:17],
            "travel_limit_hits": int(v[11]),
            "tire_liftoffs": int(v[12]),
            "actuator_force": w[3:5],
            "actuator_power": v[8],
            "damping": w[5:7],
            "t": v[13],
        }
        obs = obs2[0]
        self._last_obs = obs
        return obs, v[0], v[15] > 0.0, v[14] > 0.0, info

    def _design_step(self, a: NDArray[np.float64]) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite numbers in [-1, 1], got {a!r}")
        design = design_from_unit(np.clip(a, -1.0, 1.0))
        f = self.evaluate(design[None])[0]
        norm = f / self.reference_objectives()
        w = np.array(self.config.reward_weights[:3])
        reward = -float(np.dot(w, norm) / w.sum())
        obs = np.clip(norm, 0.0, control.OBS_BOUND).astype(np.float32)
        self._last_obs = obs
        info = {"design": design, "objectives": f, "normalised_objectives": norm, "reward_vector": -f, "t": 0.0}
        return obs, reward, True, False, info

    # -- design mode helpers -------------------------------------------------------------
    def _ensure_road(self) -> Road:
        if self.road is None:
            self.road, self.road_seed = draw_road(self.config, self.np_random, {}, self._road_cache)
        return self.road

    def evaluate(self, designs: ArrayLike) -> NDArray[np.float64]:
        """Objectives [f1, f2, f3] of designs (n, 6) [physical units] on this env's road.

        One compiled call through the core kernel for the whole population, the same
        numbers as ``hc.evaluate_designs(designs, env.road, env.speed, env.dt, env.params)``.
        """
        road = self._ensure_road()
        return evaluate_designs(designs, road, self.speed, self.config.dt, self.config.params)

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

        road = self._ensure_road()
        if self._batch is not None and self.road is not None:
            state = self._batch.states()[0]
            t = float(self._batch.sample_index()[0]) * self.config.dt
        else:
            state, t = np.zeros(15), 0.0
        return render_frame(state, road, self.speed * t, self.config.params)

    def close(self) -> None:
        self._renderer = None


def as_action(action: ArrayLike, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """A float64 array of ``shape``; ValueError for a wrong shape or a non-number."""
    try:
        a = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"action must be an array of numbers with shape {shape}, got {action!r}") from None
    if a.shape != shape:
        raise ValueError(f"action must have shape {shape}, got {a.shape}")
    return a
