"""The options of ``HalfCarRoad-v0``: the one list (:class:`EnvConfig`), validation, roads.

:class:`EnvConfig` is the single owner of the env's options. Every derived list
comes from ``dataclasses.fields(EnvConfig)`` and the field metadata declared here:
the kwargs ``gym.make`` accepts, the env docstring's Arguments table, the keys a
benchmark suite may set (``scenario``), the keys that define a learned policy's
spaces (``space``), and what a controller may read. Reset options, the road drawn
for an episode and the kernel's settings (``EnvConfig`` satisfies
:class:`halfcar_env.kernels.backend.BatchSettings`) are defined here too, so the
single env and the native vector env share them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any, Final

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from ..kernels.backend import ROAD_PRECISIONS, LaneBatch
from ..kernels.bank import RoadBank, bank_count, check_bank, road_bank
from ..params import (
    DEFAULT_DESIGN,
    DT_RANGE,
    SPEED_RANGE,
    VehicleParams,
    as_design_array,
)
from ..road import DEFAULT_BAND, Road, SpeedProfile
from ..road.iso8608 import check_classes, check_segment_lengths
from ..road.lead_in import check_run_in
from ..road.speed import top_speed
from ..simulate import PAPER_SPEED, check_time_step
from ..util.validate import MAX_SEED, Range, choice, flag, integer, real, seed, shown
from .episode import NOISE_RANGE, check_events, check_randomize, events_road, extreme_params, with_events
from .observations import OBS_BOUND, OBSERVATIONS, PREVIEW_SCALE, SENSOR_SCALES
from .rewards import DEFAULT_REWARD_WEIGHTS, REWARD_SCALES

__all__ = [
    "ACTUATORS",
    "MODES",
    "RENDER_MODES",
    "RESET_OPTIONS",
    "EnvConfig",
    "UnknownOptionError",
    "draw_road",
    "env_options",
    "parse_reset_options",
    "scenario_options",
    "space_options",
]

MODES: Final[tuple[str, ...]] = ("control", "design")
ACTUATORS: Final[tuple[str, ...]] = ("active", "semi_active")
RENDER_MODES: Final[tuple[str | None, ...]] = (None, "rgb_array")
RESET_OPTIONS: Final[tuple[str, ...]] = ("road", "seed", "road_classes", "segment_length", "speed")

# Plausible ranges of the options (README "Guarantees"); outside them -> ValueError.
PREVIEW_RANGE: Final[Range] = Range(0.0, 100.0, "m", low_inclusive=True)
CONTROL_DT_RANGE: Final[Range] = Range(1e-6, 1.0, "s", low_inclusive=True)
FORCE_RANGE: Final[Range] = Range(1e-3, 1e5, "N", low_inclusive=True)  # below ~1e-154 N, w / max_force**2 overflows
DAMPING_RANGE: Final[Range] = Range(0.0, 1e5, "N s/m", low_inclusive=True)
LAG_RANGE: Final[Range] = Range(0.0, 10.0, "s", low_inclusive=True)
WEIGHT_RANGE: Final[Range] = Range(0.0, 1e6, "", low_inclusive=True)
TRAVEL_RANGE: Final[Range] = Range(0.0, 1.0, "m")
MAX_PREVIEW_POINTS: Final[int] = 1000
MAX_DELAY: Final[int] = 1000  # [control steps]


class UnknownOptionError(TypeError, ValueError):
    """An option ``HalfCarRoad-v0`` does not have.

    Both a ``TypeError`` (what Python and Gymnasium's own envs raise for an unexpected
    keyword argument, which clients such as TorchRL rely on) and a ``ValueError``
    (the env's promise for every bad option).
    """


def _option(default: Any = None, *, doc: str, unit: str = "", space: bool = False, scenario: bool = True,
            factory: Callable[[], Any] | None = None) -> Any:  # fmt: skip
    """A field of EnvConfig with its documentation and its roles in derived lists."""
    meta = {"doc": doc, "unit": unit, "space": space, "scenario": scenario}
    if factory is not None:
        return field(default_factory=factory, metadata=meta)
    return field(default=default, metadata=meta)


_DEFAULT_DESIGN = tuple(float(v) for v in DEFAULT_DESIGN)


@dataclass(frozen=True)
class EnvConfig:
    """Validated options of ``HalfCarRoad-v0`` (units in brackets; see the env docstring)."""

    mode: str = _option("control", doc='"control" or "design"', scenario=False)
    actuator: str = _option("active", doc='"active" or "semi_active"', space=True)
    observation: str = _option("sensors", doc='"sensors" or "full_state"', space=True)
    preview_distance: float = _option(0.0, doc="road preview ahead of the front wheel (0: none)", unit="m", space=True)
    preview_points: int = _option(10, doc="preview samples P", space=True)
    control_dt: float = _option(0.01, doc="control interval, an integer multiple of dt", unit="s", space=True)
    dt: float = _option(0.001, doc="Newmark step", unit="s")
    max_force: float = _option(3000.0, doc="active force at action +-1", unit="N", space=True)
    c_min: float = _option(500.0, doc="semi-active damping at action -1", unit="N s/m", space=True)
    c_max: float = _option(8000.0, doc="semi-active damping at action +1", unit="N s/m", space=True)
    actuator_lag: float = _option(0.0, doc="first-order lag time constant", unit="s")
    actuator_delay: int = _option(0, doc="command delay", unit="control steps")
    passive_design: tuple[float, ...] = _option(_DEFAULT_DESIGN, doc="[k_s, c_s, k_f, c_f, k_r, c_r] (eq. 19), "
                                                "default hc.DEFAULT_DESIGN", unit="N/m, N s/m")  # fmt: skip
    road_classes: str = _option("ABC", doc="ISO 8608 classes of the segments, in order")
    segment_length: float | tuple[float, ...] = _option(100.0, doc="one value or one per class", unit="m")
    speed: float = _option(PAPER_SPEED, doc="driving speed", unit="m/s")
    speed_profile: SpeedProfile | None = _option(None, doc="[(t0, v0), (t1, v1), ...]: a piecewise-linear speed "
                                                 "instead of speed", unit="s, m/s")  # fmt: skip
    road_seed: int | None = _option(None, doc="fixes the road (design mode: 0)", scenario=False)
    vary_road: bool = _option(True, doc="a new road per episode (default: not road_seed; design: False)",
                              scenario=False)  # fmt: skip
    road_bank: int = _option(0, doc="0: a freshly synthesised road per episode; K in [2, 100000]: each segment a "
                             "window, at an offset drawn each reset, of one pre-synthesised ISO road of its class "
                             "K segments long (faster resets, correlated episodes; README \"Road banks\")",
                             scenario=False)  # fmt: skip
    road_bank_seed: int = _option(0, doc="seed of the road bank's roads (with road_bank)", scenario=False)
    reward_weights: tuple[float, ...] = _option(tuple(DEFAULT_REWARD_WEIGHTS.values()),
                                                doc="dict of the weights of seat_acc, tire_front, tire_rear, effort")
    travel_limit: float = _option(0.08, doc="suspension travel limit", unit="m")
    terminate_on_limit: bool = _option(False, doc="end the episode on a travel-limit hit or a tire lift-off")
    run_in: float = _option(0.0, doc="design mode: distance driven over the road's lead-in before f1-f3 accumulate "
                            "(hc.evaluate_designs run_in; 0: the paper's start at rest)", unit="m",
                            scenario=False)  # fmt: skip
    road_events: tuple[dict[str, Any], ...] = _option((), doc="events overlaid on every episode's road: dicts with "
                                                      "a kind (bump, pothole, step, sine, swept_sine) and its "
                                                      "arguments (hc.Road.bump ...)", unit="m")  # fmt: skip
    randomize: tuple[tuple[str, float, float], ...] = _option((), doc="multiplicative ranges of VehicleParams "
                                                              "fields drawn each reset, {'m_s': (0.8, 1.2)}")  # fmt: skip
    sensor_noise: float = _option(0.0, doc="std of white noise on every observation entry, relative to its scale")
    sensor_bias: float = _option(0.0, doc="std of a per-episode bias on every observation entry, relative to its scale")
    observation_delay: int = _option(0, doc="observation delay", unit="control steps")
    params: VehicleParams = _option(doc="vehicle constants (Table 2) and nonlinear elements: a VehicleParams or a "
                                    "dict of its fields", factory=VehicleParams)  # fmt: skip
    road_precision: str = _option("float32", doc='road-input tables: "float32" (half the memory) or "float64" (the '
                                  'numbers of hc.evaluate_designs to rounding)')  # fmt: skip
    render_mode: str | None = _option(None, doc='None or "rgb_array"', scenario=False)

    # ---- derived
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
        base = len(SENSOR_SCALES) if self.observation == "sensors" else 14
        return base + self.n_preview

    def road_length(self) -> float:
        """Length [m] of this config's ISO road."""
        seg = self.segment_length
        return float(sum(seg)) if isinstance(seg, tuple) else seg * len(self.road_classes)

    @property
    def drive_speed(self) -> float | SpeedProfile:
        """The speed episodes drive at: ``speed_profile`` if given, else ``speed``."""
        return self.speed if self.speed_profile is None else self.speed_profile

    def road_samples(self) -> int:
        """Time samples of this config's road at its speed and dt (eq. 20's run)."""
        if self.speed_profile is not None:
            return self.speed_profile.n_samples(self.road_length(), self.dt)
        return math.floor(self.road_length() / self.speed / self.dt + 1e-9) + 1  # as Road.n_samples counts

    @property
    def per_lane_physics(self) -> bool:
        """Whether each lane carries its own vehicle (``randomize``)."""
        return bool(self.randomize)

    @property
    def road_objects(self) -> bool:
        """Whether episodes need Road objects (events overlaid, or a speed profile, which the
        batched ISO synthesis does not sample), not only the batched ISO tables."""
        return bool(self.road_events) or self.speed_profile is not None

    @property
    def draws_episode(self) -> bool:
        """Whether a reset draws vehicle or sensor values (episode.py) besides the road."""
        return bool(self.randomize) or self.sensor_noise > 0.0 or self.sensor_bias > 0.0

    @property
    def weights(self) -> dict[str, float]:
        """The reward weights by term name."""
        return dict(zip(DEFAULT_REWARD_WEIGHTS, self.reward_weights))

    @property
    def sensor_scales(self) -> tuple[float, ...]:
        return SENSOR_SCALES

    @property
    def preview_scale(self) -> float:
        return PREVIEW_SCALE if self.observation == "sensors" else 1.0

    @property
    def reward_scales(self) -> tuple[float, ...]:
        return tuple(REWARD_SCALES.values())

    def reset_command(self) -> NDArray[np.float64]:
        """The actuator command before the first (delayed) action: 0 N, or the passive
        dampers clipped to [c_min, c_max]."""
        if self.actuator == "active":
            return np.zeros(2)
        d = self.passive_design
        return np.clip(np.array([d[3], d[5]]), self.c_min, self.c_max)

    def make_batch(self, n: int) -> LaneBatch:
        """A :class:`LaneBatch` of ``n`` lanes with these settings."""
        return LaneBatch(n, self)

    def spaces(self) -> tuple[spaces.Box, spaces.Box]:
        """(action space, observation space) of one env."""
        n_act = 6 if self.mode == "design" else 2
        act = spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        low = 0.0 if self.mode == "design" else -OBS_BOUND
        obs = spaces.Box(low, OBS_BOUND, (self.obs_dim,), np.float32)
        return act, obs

    # ---- validation
    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> EnvConfig:
        """Validate keyword options; ValueError names the valid options or range."""
        names = env_options()
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            plural = "s" if len(unknown) > 1 else ""
            raise UnknownOptionError(
                f"HalfCarRoad-v0 got an unexpected keyword argument{plural} {', '.join(map(repr, unknown))}; "
                f"unknown option{plural} {', '.join(map(repr, unknown))}; valid options are {', '.join(names)}"
            )
        k = {f.name: kwargs.get(f.name, f.default) for f in fields(cls) if f.name not in ("params",)}
        out: dict[str, Any] = {"mode": choice("mode", k["mode"], MODES)}
        out["actuator"] = choice("actuator", k["actuator"], ACTUATORS)
        out["observation"] = choice("observation", k["observation"], OBSERVATIONS)
        out["preview_distance"] = real("preview_distance", k["preview_distance"], PREVIEW_RANGE)
        out["preview_points"] = integer("preview_points", k["preview_points"], low=1, high=MAX_PREVIEW_POINTS)
        out["dt"], out["control_dt"] = _time_steps(k["dt"], k["control_dt"])
        out["max_force"] = real("max_force", k["max_force"], FORCE_RANGE)
        out["c_min"], out["c_max"] = _damping_range(k["c_min"], k["c_max"])
        out["actuator_lag"] = real("actuator_lag", k["actuator_lag"], LAG_RANGE)
        out["actuator_delay"] = integer("actuator_delay", k["actuator_delay"], low=0, high=MAX_DELAY)
        out["passive_design"] = _passive_design(k["passive_design"])
        out["road_classes"] = check_classes(k["road_classes"])
        out["segment_length"] = _lengths("segment_length", k["segment_length"], len(out["road_classes"]))
        out["speed"] = real("speed", k["speed"], SPEED_RANGE)
        out["speed_profile"] = None if k["speed_profile"] is None else SpeedProfile.of(k["speed_profile"])
        if out["speed_profile"] is not None and "speed" in kwargs:
            raise ValueError("pass speed (constant) or speed_profile, not both")
        out["vary_road"], out["road_seed"] = _road_choice(out["mode"], kwargs.get("vary_road"), k["road_seed"])
        out["road_bank"], out["road_bank_seed"] = _road_bank(out, k["road_bank"], k["road_bank_seed"], k)
        out["reward_weights"] = _reward_weights(out["mode"], kwargs.get("reward_weights"))
        out["travel_limit"] = real("travel_limit", k["travel_limit"], TRAVEL_RANGE)
        out["terminate_on_limit"] = flag("terminate_on_limit", k["terminate_on_limit"])
        out["run_in"] = check_run_in(k["run_in"])
        if out["run_in"] > 0.0 and out["mode"] != "design":
            raise ValueError(f"run_in = {out['run_in']:g} m applies to mode='design' (control episodes start at "
                             "rest, as the paper's runs do)")  # fmt: skip
        out["params"] = params = _params(kwargs.get("params"))
        out["road_events"] = check_events(k["road_events"])
        out["randomize"] = check_randomize(kwargs.get("randomize"), params)
        out["sensor_noise"] = real("sensor_noise", k["sensor_noise"], NOISE_RANGE)
        out["sensor_bias"] = real("sensor_bias", k["sensor_bias"], NOISE_RANGE)
        out["observation_delay"] = integer("observation_delay", k["observation_delay"], low=0, high=MAX_DELAY)
        perturbing = [name for name in ("randomize", "sensor_noise", "sensor_bias", "observation_delay") if out[name]]
        if perturbing and out["mode"] == "design":
            raise ValueError(f"{', '.join(perturbing)} apply to mode='control' (design mode evaluates a design "
                             f"on the configured car)")  # fmt: skip
        if (out["sensor_noise"] or out["sensor_bias"]) and out["observation"] != "sensors":
            raise ValueError("sensor_noise and sensor_bias apply to observation='sensors' "
                             "(full_state is the exact, privileged state)")  # fmt: skip
        out["road_precision"] = choice("road_precision", k["road_precision"], ROAD_PRECISIONS)
        out["render_mode"] = choice("render_mode", k["render_mode"], RENDER_MODES)
        cfg = cls(**out)
        if cfg.road_bank:  # the bank's length, samples and memory, before anything is synthesised
            check_bank(cfg.road_classes, cfg.segment_length, cfg.road_bank, cfg.speed, cfg.dt, params.wheelbase,
                       ROAD_PRECISIONS[cfg.road_precision])  # fmt: skip
        if cfg.road_events:  # the events must fit the configured road (a longer road from options is checked then)
            events_road(cfg.road_events, cfg.road_length())
        try:  # dt must resolve the model's highest mode and the road's band at this speed
            stiffest = extreme_params(params, cfg.randomize)
            check_time_step(np.array(cfg.passive_design)[None], DEFAULT_BAND, top_speed(cfg.drive_speed), cfg.dt,
                            stiffest)  # fmt: skip
        except ValueError as exc:
            raise ValueError(f"dt/speed: {exc}") from None
        return cfg

    def as_kwargs(self) -> dict[str, Any]:
        """The options as ``gym.make`` kwargs (``from_kwargs(**cfg.as_kwargs()) == cfg``)."""
        kw = {f.name: getattr(self, f.name) for f in fields(self)}
        kw["reward_weights"] = self.weights
        kw["randomize"] = {name: (lo, hi) for name, lo, hi in self.randomize}
        return kw


def env_options() -> tuple[str, ...]:
    """Every option of ``HalfCarRoad-v0``, in declaration order."""
    return tuple(f.name for f in fields(EnvConfig))


def scenario_options() -> frozenset[str]:
    """The options a benchmark scenario may set (episodes supply roads and the mode)."""
    return frozenset(f.name for f in fields(EnvConfig) if f.metadata["scenario"])


def space_options() -> tuple[str, ...]:
    """The options that define the observation/action spaces or their meaning."""
    return tuple(f.name for f in fields(EnvConfig) if f.metadata["space"])


def arguments_table() -> str:
    """The Markdown Arguments table of the env docstring, from the field metadata."""
    rows = ["| kwarg | default | meaning |", "|-------|---------|---------|"]
    defaults = EnvConfig()
    for f in fields(EnvConfig):
        default = "VehicleParams()" if f.name == "params" else repr(getattr(defaults, f.name))
        if f.name == "passive_design":
            default = "hc.DEFAULT_DESIGN"
        unit = f" [{f.metadata['unit']}]" if f.metadata["unit"] else ""
        rows.append(f"| {f.name} | {default} | {f.metadata['doc']}{unit} |")
    return "\n".join(rows)


# ------------------------------------------------------------------ option checks


def _time_steps(dt: Any, control_dt: Any) -> tuple[float, float]:
    step = real("dt", dt, DT_RANGE)
    cdt = real("control_dt", control_dt, CONTROL_DT_RANGE)
    n_sub = round(cdt / step)
    if n_sub < 1 or abs(n_sub * step - cdt) > 1e-9 * cdt:
        raise ValueError(f"control_dt = {cdt:g} s must be an integer multiple (>= 1) of dt = {step:g} s")
    return step, cdt


def _damping_range(c_min: Any, c_max: Any) -> tuple[float, float]:
    lo = real("c_min", c_min, DAMPING_RANGE)
    hi = real("c_max", c_max, DAMPING_RANGE)
    if hi <= lo:
        raise ValueError(f"c_max ({hi:g}) must be greater than c_min ({lo:g}) [N s/m]")
    return lo, hi


def _passive_design(value: Any) -> tuple[float, ...]:
    try:
        X = as_design_array(value, check_bounds=False)
    except ValueError as exc:
        raise ValueError(f"passive_design: {exc}") from None
    if X.shape[0] != 1 or not (X > 0).all():
        raise ValueError("passive_design must be 6 positive values [k_s, c_s, k_f, c_f, k_r, c_r] (eq. 19)")
    return tuple(float(v) for v in X[0])


def _lengths(name: str, value: Any, n: int) -> float | tuple[float, ...]:
    """One length for every class (kept a number) or one per class."""
    vals = check_segment_lengths(value, n, name)
    return vals[0] if np.ndim(value) == 0 else vals


def _road_bank(out: Mapping[str, Any], count: Any, bank_seed: Any, k: Mapping[str, Any]) -> tuple[int, int]:
    """(road_bank, road_bank_seed): 0 or a count in BANK_RANGE, for varied ISO roads at a constant speed."""
    count = bank_count(count)
    s = seed("road_bank_seed", bank_seed, optional=False)
    assert s is not None
    if count:
        clash = [why for why, bad in (("mode='design'", out["mode"] == "design"),
                                      ("a fixed road (road_seed / vary_road=False)", not out["vary_road"]),
                                      ("speed_profile", out["speed_profile"] is not None),
                                      ("road_events", bool(k["road_events"]))) if bad]  # fmt: skip
        if clash:
            raise ValueError(f"road_bank draws varied ISO roads at a constant speed in mode='control'; "
                             f"it does not combine with {', '.join(clash)}")  # fmt: skip
    return count, s


def _road_choice(mode: str, vary: Any, road_seed: Any) -> tuple[bool, int | None]:
    """(vary_road, road_seed): control varies the road unless a seed pins it; design fixes it."""
    if vary is not None:
        vary = flag("vary_road", vary)
    s = seed("road_seed", road_seed)
    if vary is None:
        vary = s is None and mode == "control"
    if vary and s is not None:
        raise ValueError("road_seed fixes the road, vary_road=True asks for a new one per episode: pass one of them")
    return bool(vary), (None if vary else (0 if s is None else s))


def _params(value: Any) -> VehicleParams:
    """A VehicleParams, or a dict of its fields (defaults for the rest)."""
    if value is None:
        return VehicleParams()
    if isinstance(value, VehicleParams):
        return value
    if isinstance(value, Mapping):
        names = [f.name for f in fields(VehicleParams)]
        bad = sorted(set(value) - set(names), key=str)
        if bad:
            raise ValueError(f"params: unknown VehicleParams field(s) {bad}; valid fields are {', '.join(names)}")
        return VehicleParams(**value)
    raise ValueError(f"params must be a halfcar_env.VehicleParams or a dict of its fields, got {type(value).__name__}")


def _reward_weights(mode: str, value: Any) -> tuple[float, ...]:
    w = {} if value is None else value
    keys = ", ".join(DEFAULT_REWARD_WEIGHTS)
    if not isinstance(w, Mapping):
        raise ValueError(f"reward_weights must be a dict with keys {keys}, got {shown(w)}")
    bad = sorted(set(w) - set(DEFAULT_REWARD_WEIGHTS), key=str)
    if bad:
        raise ValueError(f"unknown reward_weights key(s) {bad}; valid keys are {keys}")
    ws = {n: real(f"reward_weights[{n!r}]", w.get(n, d), WEIGHT_RANGE) for n, d in DEFAULT_REWARD_WEIGHTS.items()}
    if mode == "design" and ws["seat_acc"] + ws["tire_front"] + ws["tire_rear"] == 0.0:
        raise ValueError("design mode needs a positive reward weight on seat_acc, tire_front or tire_rear")
    return tuple(ws.values())


# ------------------------------------------------------------------ reset options and roads


def parse_reset_options(options: Mapping[str, Any] | None, cfg: EnvConfig) -> dict[str, Any]:
    """Validate ``reset(options=...)``; they apply to the episode this reset starts."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a dict with keys among {', '.join(RESET_OPTIONS)}, got {shown(options)}")
    if not options:
        return {}
    bad = sorted(set(options) - set(RESET_OPTIONS), key=str)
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
        out["seed"] = seed("options['seed']", options["seed"])
    classes = check_classes(options["road_classes"], "options['road_classes']") if "road_classes" in options else cfg.road_classes
    if "road_classes" in options:
        out["road_classes"] = classes
    if "segment_length" in options or "road_classes" in options:
        seg = options.get("segment_length", cfg.segment_length if np.ndim(cfg.segment_length) == 0 else 100.0)
        out["segment_length"] = _lengths("options['segment_length']", seg, len(classes))
    if "speed" in options:
        if cfg.speed_profile is not None:
            raise ValueError("options['speed'] cannot change the speed of an env made with a speed_profile")
        out["speed"] = real("options['speed']", options["speed"], SPEED_RANGE)
    return out


def draw_road(cfg: EnvConfig, rng: np.random.Generator, opts: Mapping[str, Any],
              cache: dict[Any, Road]) -> tuple[Road, int | None]:  # fmt: skip
    """The road of a new episode and its seed (None for a given Road).

    ``options['road']``, else ``Road.iso8608`` of :func:`episode_road` (a fixed road
    is synthesised once and kept in ``cache``); ``road_events`` overlaid on either.
    """
    if "road" in opts:
        return with_events(opts["road"], cfg.road_events), None
    classes, seg, road_seed = episode_road(cfg, rng, opts)
    key = (classes, seg, road_seed)
    road = cache.get(key)
    if road is None:
        road = with_events(Road.iso8608(classes, seg, seed=road_seed), cfg.road_events)
        if not cfg.vary_road and "seed" not in opts:
            cache.clear()
            cache[key] = road
    return road, road_seed


def episode_road(cfg: EnvConfig, rng: np.random.Generator, opts: Mapping[str, Any]
                 ) -> tuple[str, float | tuple[float, ...], int]:  # fmt: skip
    """(classes, segment lengths, seed) of a new episode's ISO road (no ``options['road']``).

    options['seed'] > a seed drawn from ``rng`` (vary_road) > cfg.road_seed. Exactly one
    integer is drawn from ``rng`` per varied road, so N single envs seeded s + i and a
    vector env seeded s draw the same roads.
    """
    classes = opts.get("road_classes", cfg.road_classes)
    seg = opts.get("segment_length", cfg.segment_length)
    if "seed" in opts and opts["seed"] is not None:
        road_seed = opts["seed"]
    elif cfg.vary_road:
        road_seed = draw_road_seed(rng)
    else:
        assert cfg.road_seed is not None
        road_seed = cfg.road_seed
    return classes, seg, int(road_seed)


def episode_bank(cfg: EnvConfig, opts: Mapping[str, Any], pinned: list[RoadBank]) -> RoadBank | None:
    """The road bank a new episode cuts its road from, or None for a synthesised road
    (``road_bank=0``, or ``options['seed']`` naming a road).

    The bank of the env's own settings is kept in ``pinned`` (the env's), so banks that
    reset options ask for (other classes, segment lengths or speeds: each built on first
    use, 8 cached per process) never evict it."""
    if not cfg.road_bank or opts.get("seed") is not None or "road" in opts:
        return None
    own = not {"road_classes", "segment_length", "speed"} & set(opts)
    if own and pinned:
        return pinned[0]
    bank = road_bank(opts.get("road_classes", cfg.road_classes), opts.get("segment_length", cfg.segment_length),
                     cfg.road_bank, cfg.road_bank_seed, opts.get("speed", cfg.speed), cfg.dt, cfg.params.wheelbase,
                     ROAD_PRECISIONS[cfg.road_precision])  # fmt: skip
    if own:
        pinned.append(bank)
    return bank


def draw_road_seed(rng: np.random.Generator) -> int:
    """The road seed of a varied episode: one integer from the env's generator."""
    return int(rng.integers(0, MAX_SEED))


def next_road_seed(rng: np.random.Generator) -> int:
    """The seed :func:`draw_road_seed` will draw next from ``rng``, leaving ``rng`` as it was
    (road prefetching's guess: right when nothing else draws first)."""
    state = rng.bit_generator.state
    try:
        return draw_road_seed(rng)
    finally:
        rng.bit_generator.state = state


def episode_speed_check(cfg: EnvConfig, band: tuple[float, float] | None, speed: float | SpeedProfile,
                        checked: set[tuple[Any, Any]]) -> None:  # fmt: skip
    """The time-step check for a road band (None: measured) and speed not seen before
    (``checked`` remembers): at a profile's top speed, for the stiffest randomised car."""
    key = (band, speed)
    if key not in checked:
        stiffest = extreme_params(cfg.params, cfg.randomize)
        check_time_step(np.array(cfg.passive_design)[None], band, top_speed(speed), cfg.dt, stiffest)
        checked.add(key)


def wheel_motion(speed: float | SpeedProfile, t: Any) -> tuple[Any, Any]:
    """(speed [m/s], front-wheel position x [m]) at times t [s] of an episode at ``speed``
    (floats for a float t, arrays for arrays)."""
    if isinstance(speed, SpeedProfile):
        v, x = speed.speed(t), speed.distance(t)
        return (float(v), float(x)) if np.ndim(t) == 0 else (v, x)
    return speed, speed * t
