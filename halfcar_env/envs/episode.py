"""What an episode of ``HalfCarRoad-v0`` draws beyond its road: events, vehicles, sensors.

The realistic-scenario options (issue 12), validated here once and used by both the
single env and the native vector env, so lane i of a vector env draws exactly what a
single env seeded alike draws:

* ``road_events``: deterministic events (``road/events.py``) overlaid on every
  episode's ISO road, e.g. ``{"kind": "bump", "height": 0.05, "length": 0.5,
  "position": 50.0}``; the keys of a kind are its constructor's arguments.
* ``randomize``: multiplicative ranges over :class:`~halfcar_env.VehicleParams`
  fields, ``{"m_s": (0.8, 1.2)}``; one uniform factor per field per reset, drawn from
  the env's ``np_random`` in the order of the dataclass fields.
* ``sensor_noise`` / ``sensor_bias``: white Gaussian noise on every observation entry
  (a fresh draw each step) and a constant bias per entry (drawn at reset), both as
  standard deviations relative to the entry's scale, i.e. in observation units. The
  noise comes from a counter-based generator keyed per episode (kernels/sensors.py),
  so it does not depend on which batch a lane runs in.

Draw order at a reset, after the road seed: the randomised fields, the noise key,
the biases. Nothing is drawn for an option that is off, so the default scenario's
roads stay those of earlier versions.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields
from functools import cache, lru_cache
from typing import Any, Final, Protocol

import numpy as np
from numpy.typing import NDArray

from ..kernels.backend import equilibrium
from ..kernels.layout import N_STATE
from ..params import VehicleParams
from ..road import Road
from ..road.events import EVENT_KINDS
from ..util.validate import Range, real, shown

__all__ = [
    "GEOMETRY_FIELDS",
    "RANDOMIZABLE",
    "EpisodeDraw",
    "check_events",
    "check_randomize",
    "draw_episode",
    "events_road",
    "extreme_params",
    "start_lanes",
    "with_events",
]

#: Fields ``randomize`` may not scale: the geometry sets the wheelbase, which the road
#: tables' rear-wheel delay is sampled with (and the sensors' attachment points).
GEOMETRY_FIELDS: Final[tuple[str, ...]] = ("a", "b", "r", "g")
#: Fields ``randomize`` may scale, in draw order.
RANDOMIZABLE: Final[tuple[str, ...]] = tuple(
    f.name for f in fields(VehicleParams) if f.metadata["range"] is not None and f.name not in GEOMETRY_FIELDS
)
FACTOR_RANGE: Final[Range] = Range(0.0, 100.0)
NOISE_RANGE: Final[Range] = Range(0.0, 100.0, "", low_inclusive=True)


# ------------------------------------------------------------------ road events


@cache
def _event_keys(kind: str) -> tuple[str, ...]:
    """The keys of an event of ``kind``: its constructor's arguments but the road length."""
    params = inspect.signature(EVENT_KINDS[kind]).parameters
    return tuple(name for name in params if name != "road_length")


def check_events(value: Any) -> tuple[dict[str, Any], ...]:
    """``road_events`` as a tuple of dicts (copies), each with a known kind and its keys."""
    if value is None:
        return ()
    if isinstance(value, Mapping) or not isinstance(value, Sequence) or isinstance(value, (str, bytes)):
        raise ValueError(f"road_events must be a list of dicts such as {{'kind': 'bump', 'height': 0.05, "
                         f"'length': 0.5, 'position': 50.0}}, got {shown(value)}")  # fmt: skip
    out = []
    for i, event in enumerate(value):
        if not isinstance(event, Mapping):
            raise ValueError(f"road_events[{i}] must be a dict, got {shown(event)}")
        kind = event.get("kind")
        if kind not in EVENT_KINDS:
            raise ValueError(f"road_events[{i}]['kind'] must be one of {', '.join(map(repr, EVENT_KINDS))}, "
                             f"got {shown(kind)}")  # fmt: skip
        keys = _event_keys(kind)
        bad = sorted(set(event) - {"kind", *keys}, key=str)
        if bad:
            raise ValueError(f"road_events[{i}] ({kind}): unknown key(s) {bad}; valid keys are {', '.join(keys)}")
        out.append(dict(event))
    return tuple(out)


def with_events(road: Road, events: Sequence[Mapping[str, Any]]) -> Road:
    """``road`` with ``events`` overlaid (the events road of each length is built once)."""
    if not events:
        return road
    key = tuple(tuple(sorted(e.items())) for e in events)
    return road + _events_road_cached(key, road.length)


@lru_cache(maxsize=16)
def _events_road_cached(key: tuple[tuple[tuple[str, Any], ...], ...], road_length: float) -> Road:
    return events_road([dict(items) for items in key], road_length)


def events_road(events: Sequence[Mapping[str, Any]], road_length: float) -> Road:
    """The events of ``road_events`` on one flat road of ``road_length`` [m] (overlaid)."""
    roads = []
    for i, event in enumerate(events):
        args = {k: v for k, v in event.items() if k != "kind"}
        try:
            roads.append(EVENT_KINDS[event["kind"]](**args, road_length=road_length))
        except TypeError as exc:  # a missing argument
            raise ValueError(f"road_events[{i}] ({event['kind']}): {exc}; its keys are "
                             f"{', '.join(_event_keys(event['kind']))}") from None  # fmt: skip
        except ValueError as exc:
            raise ValueError(f"road_events[{i}] ({event['kind']}): {exc}") from None
    total = roads[0]
    for road in roads[1:]:
        total = total + road
    return total


# ------------------------------------------------------------------ randomisation


def check_randomize(value: Any, params: VehicleParams) -> tuple[tuple[str, float, float], ...]:
    """``randomize`` as ((field, low, high), ...) in draw order; every scaled value must stay
    inside the field's plausible range."""
    if value is None:
        return ()
    if not isinstance(value, Mapping):
        raise ValueError(f"randomize must be a dict such as {{'m_s': (0.8, 1.2)}}, got {shown(value)}")
    bad = sorted(set(value) - set(RANDOMIZABLE), key=str)
    if bad:
        why = " (the geometry a, b, r and g is fixed)" if set(bad) & set(GEOMETRY_FIELDS) else ""
        raise ValueError(f"randomize: unknown or fixed field(s) {bad}{why}; valid fields are {', '.join(RANDOMIZABLE)}")
    out = []
    for name in RANDOMIZABLE:  # draw order: the dataclass's
        if name not in value:
            continue
        pair = value[name]
        if isinstance(pair, (str, bytes)) or not isinstance(pair, (Sequence, np.ndarray)) or len(pair) != 2:
            raise ValueError(f"randomize[{name!r}] must be a pair (low, high) of factors, got {shown(pair)}")
        lo = real(f"randomize[{name!r}][0]", pair[0], FACTOR_RANGE)
        hi = real(f"randomize[{name!r}][1]", pair[1], FACTOR_RANGE)
        if hi < lo:
            raise ValueError(f"randomize[{name!r}]: high ({hi:g}) must be >= low ({lo:g})")
        base = float(getattr(params, name))
        if base == 0.0:
            raise ValueError(f"randomize[{name!r}]: params.{name} is 0, so a factor cannot vary it; set a base value")
        for factor in (lo, hi):  # the range check of VehicleParams, with the field's name
            params.with_changes(**{name: base * factor})
        out.append((name, lo, hi))
    return tuple(out)


def extreme_params(params: VehicleParams, ranges: Sequence[tuple[str, float, float]]) -> VehicleParams:
    """The randomised car with the highest natural frequencies: masses at their low factor,
    stiffnesses at their high one (what the time-step check must hold for)."""
    light = {"m_c", "m_s", "I_s", "m_tf", "m_tr"}
    changes = {name: getattr(params, name) * (lo if name in light else hi) for name, lo, hi in ranges
               if name in light or name.startswith("k_")}  # fmt: skip
    return params.with_changes(**changes)


# ------------------------------------------------------------------ the draws of a reset


@dataclass(frozen=True)
class EpisodeDraw:
    """The vehicle and sensor draws of one episode (:func:`draw_episode`)."""

    params: VehicleParams
    drawn: dict[str, float]  # the randomised fields' values (empty: randomize off)
    noise_key: int  # uint64 key of the episode's sensor noise
    bias: NDArray[np.float64]  # (obs_dim,) [obs units]


class EpisodeSettings(Protocol):
    """What the draws of a reset depend on (the env's ``EnvConfig`` is one)."""

    @property
    def params(self) -> VehicleParams: ...
    @property
    def randomize(self) -> tuple[tuple[str, float, float], ...]: ...
    @property
    def sensor_noise(self) -> float: ...
    @property
    def sensor_bias(self) -> float: ...
    @property
    def obs_dim(self) -> int: ...


def draw_episode(rng: np.random.Generator, cfg: EpisodeSettings) -> EpisodeDraw:
    """Randomised params (one uniform factor per ``randomize`` field), the noise key and the biases."""
    p = cfg.params
    drawn = {name: float(getattr(p, name)) * float(rng.uniform(lo, hi)) for name, lo, hi in cfg.randomize}
    key = int(rng.integers(0, 2**64, dtype=np.uint64)) if cfg.sensor_noise > 0.0 else 0
    offsets = rng.normal(0.0, cfg.sensor_bias, cfg.obs_dim) if cfg.sensor_bias > 0.0 else np.zeros(cfg.obs_dim)
    return EpisodeDraw(p.with_changes(**drawn) if drawn else p, drawn, key, offsets)


def start_lanes(cfg: Any, batch: Any, ids: NDArray[np.int64], draws: Sequence[EpisodeDraw] | None
                ) -> tuple[NDArray[np.float32], NDArray[np.float64]]:  # fmt: skip
    """Give lanes ``ids`` their episode's vehicle and sensors and put them at rest.

    ``cfg`` an EnvConfig, ``batch`` its LaneBatch (roads loaded). Returns their first
    observations (m, obs_dim) and rest states (15, m).
    """
    design = np.array(cfg.passive_design)
    road0 = batch.road_start(ids)
    if draws is None:
        S0 = equilibrium(design, cfg.params, road0)
    else:
        if cfg.per_lane_physics:
            batch.set_vehicles(ids, [d.params for d in draws])
        if cfg.sensor_noise > 0.0 or cfg.sensor_bias > 0.0:
            batch.set_sensors(ids, [d.noise_key for d in draws], np.stack([d.bias for d in draws]))
        S0 = np.empty((N_STATE, ids.size))
        for m, d in enumerate(draws):
            S0[:, m] = equilibrium(design, d.params, road0[m:m + 1])[:, 0]
    return batch.reset(ids, S0), S0
