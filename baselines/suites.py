"""Benchmark suites: versioned YAML files of fixed scenarios x evaluation seeds.

A suite file (``baselines/suites/<name>.yaml``)::

    suite: quick            # name, must match the file name for the built-ins
    version: 1              # bump whenever a scenario, seed or default changes
    description: ...
    defaults:               # env kwargs shared by every scenario
      segment_length: 100.0 # [m] per road class letter
      actuator: active
      observation: sensors
    scenarios:              # each: name, road_classes, speed [m/s] (or speed_profile), any env kwarg
      - {name: C-24, road_classes: C, speed: 24.4}
    seeds:
      public: [0, 1, 2]     # road seed = env reset seed
      held_out: [100, 101]  # optional; reported separately
    trace_scenario: C-24    # scenario (first public seed) for the PSD and time plots

An episode is (scenario, seed): the road is ``Road.iso8608(road_classes,
segment_length, seed)``, passed to ``env.reset(seed=seed, options={"road": ...})``,
so every policy meets exactly the same road. A scenario with a ``speed_profile``
drives it instead of a constant ``speed``; its ``road_events``, ``randomize`` and
sensor options act as in ``gym.make`` (the draws come from the reset seed).
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from halfcar_env.envs.config import EnvConfig, scenario_options
from halfcar_env.road.speed import SpeedProfile
from halfcar_env.util.cli import one_line

__all__ = ["SUITE_DIR", "Episode", "Scenario", "Suite", "SuiteError", "load_suite"]

SUITE_DIR = Path(__file__).resolve().parent / "suites"

#: Env kwargs a scenario may set: every option of the env but those an episode supplies
#: (the mode, the road seed, rendering, vehicle params objects).
ENV_KEYS = scenario_options()
_SCENARIO_KEYS = ENV_KEYS | {"name"}
_TOP_KEYS = {"suite", "version", "description", "defaults", "scenarios", "seeds", "trace_scenario"}


class SuiteError(ValueError):
    """A suite name is unknown or a suite file is malformed."""


@dataclass(frozen=True)
class Scenario:
    """One fixed driving condition (env kwargs, road classes and speed included)."""

    name: str
    road_classes: str
    speed: float | SpeedProfile  # [m/s], or the speed profile the episodes drive
    segment_length: float | tuple[float, ...]  # [m] per class letter
    actuator: str
    observation: str
    env_kwargs: tuple[tuple[str, Any], ...]  # every env kwarg, sorted by key

    def kwargs(self) -> dict[str, Any]:
        """Env kwargs for ``gym.make("HalfCarRoad-v0", **kwargs)``."""
        return dict(self.env_kwargs)

    @property
    def has_events(self) -> bool:
        """Whether the road carries deterministic events (bumps, potholes, kerbs...)."""
        return bool(dict(self.env_kwargs).get("road_events"))


@dataclass(frozen=True)
class Episode:
    """One evaluation episode of a suite: a scenario on one seed."""

    scenario: Scenario
    seed: int
    split: str  # "public" or "held_out"

    @property
    def key(self) -> str:
        return f"{self.scenario.name}/{self.seed}"


@dataclass(frozen=True)
class Suite:
    """A parsed, validated suite."""

    name: str
    version: int
    description: str
    scenarios: tuple[Scenario, ...]
    seeds: Mapping[str, tuple[int, ...]]
    trace_scenario: str
    path: str
    sha256: str  # of the file's bytes: which exact suite produced a leaderboard

    def episodes(self, split: str | None = None) -> list[Episode]:
        """All (scenario, seed) episodes, public first then held-out."""
        out = []
        for sp, seeds in self.seeds.items():
            if split is None or sp == split:
                out += [Episode(sc, s, sp) for sc in self.scenarios for s in seeds]
        return out


def _fail(path: str, msg: str) -> SuiteError:
    return SuiteError(f"suite file {path}: {msg}")


def _scenario(path: str, i: int, raw: Any, defaults: Mapping[str, Any]) -> Scenario:
    if not isinstance(raw, Mapping):
        raise _fail(path, f"scenarios[{i}] must be a mapping, got {type(raw).__name__}")
    unknown = set(raw) - _SCENARIO_KEYS
    if unknown:
        raise _fail(path, f"scenarios[{i}] has unknown key(s) {sorted(unknown)}; allowed: {sorted(_SCENARIO_KEYS)}")
    name = raw.get("name")
    if not isinstance(name, str) or not name or "/" in name:
        raise _fail(path, f"scenarios[{i}] needs a non-empty 'name' without '/', got {name!r}")
    kw = {**defaults, **{k: v for k, v in raw.items() if k != "name"}}
    for key in ("road_classes", "segment_length"):
        if key not in kw:
            raise _fail(path, f"scenario {name!r} has no {key!r} (set it there or in defaults)")
    if ("speed" in kw) == ("speed_profile" in kw):
        raise _fail(path, f"scenario {name!r} needs exactly one of 'speed' and 'speed_profile' "
                          f"(set it there or in defaults)")  # fmt: skip
    kw.setdefault("actuator", "active")
    kw.setdefault("observation", "sensors")
    kw["mode"] = "control"
    try:  # the env's own validation: a suite accepts exactly what gym.make accepts
        cfg = EnvConfig.from_kwargs(**kw)
    except ValueError as exc:
        raise _fail(path, f"scenario {name!r}: {exc}") from None
    return Scenario(name=name, road_classes=cfg.road_classes, speed=cfg.drive_speed, segment_length=cfg.segment_length,
                    actuator=cfg.actuator, observation=cfg.observation,
                    env_kwargs=tuple(sorted(kw.items())))  # fmt: skip


def _seeds(path: str, raw: Any) -> dict[str, tuple[int, ...]]:
    if not isinstance(raw, Mapping) or "public" not in raw:
        raise _fail(path, "'seeds' must be a mapping with a 'public' list (and optionally 'held_out')")
    unknown = set(raw) - {"public", "held_out"}
    if unknown:
        raise _fail(path, f"'seeds' has unknown split(s) {sorted(unknown)}; allowed: public, held_out")
    out: dict[str, tuple[int, ...]] = {}
    for split in ("public", "held_out"):
        if split not in raw:
            continue
        seeds = raw[split]
        if (not isinstance(seeds, list) or not seeds
                or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in seeds)):  # fmt: skip
            raise _fail(path, f"seeds.{split} must be a non-empty list of ints >= 0, got {seeds!r}")
        if len(set(seeds)) != len(seeds):
            raise _fail(path, f"seeds.{split} repeats a seed: {seeds!r}")
        out[split] = tuple(seeds)
    if "held_out" in out and set(out["public"]) & set(out["held_out"]):
        raise _fail(path, "the public and held_out seed sets overlap")
    return out


def load_suite(name_or_path: str | Path) -> Suite:
    """Load a built-in suite by name ("quick", "standard") or a suite file by path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = SUITE_DIR / f"{name_or_path}.yaml"
        if not p.is_file():
            known = sorted(f.stem for f in SUITE_DIR.glob("*.yaml"))
            raise SuiteError(f"unknown suite {str(name_or_path)!r}; built-in suites: {', '.join(known)} "
                             f"(or pass a path to a .yaml suite file)")  # fmt: skip
    path = str(p)
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise SuiteError(f"cannot read suite file {path}: {exc.strerror or exc}") from None
    try:
        raw = yaml.safe_load(data)
    except yaml.YAMLError as exc:
        raise _fail(path, f"not valid YAML: {one_line(exc)}") from None
    if not isinstance(raw, Mapping):
        raise _fail(path, "the top level must be a mapping with suite, version, scenarios and seeds")
    unknown = set(raw) - _TOP_KEYS
    if unknown:
        raise _fail(path, f"unknown top-level key(s) {sorted(unknown)}; allowed: {sorted(_TOP_KEYS)}")
    for key in ("suite", "version", "scenarios", "seeds"):
        if key not in raw:
            raise _fail(path, f"missing required key {key!r}")
    if not isinstance(raw["suite"], str) or not raw["suite"]:
        raise _fail(path, f"'suite' must be a non-empty name, got {raw['suite']!r}")
    version = raw["version"]
    if isinstance(version, bool) or not isinstance(version, int) or version < 1:
        raise _fail(path, f"'version' must be an int >= 1, got {version!r}")
    defaults = raw.get("defaults") or {}
    if not isinstance(defaults, Mapping) or set(defaults) - ENV_KEYS:
        bad = sorted(set(defaults) - ENV_KEYS) if isinstance(defaults, Mapping) else defaults
        raise _fail(path, f"'defaults' must map env kwargs ({sorted(ENV_KEYS)}); bad: {bad!r}")
    scen = raw["scenarios"]
    if not isinstance(scen, list) or not scen:
        raise _fail(path, "'scenarios' must be a non-empty list")
    scenarios = tuple(_scenario(path, i, s, defaults) for i, s in enumerate(scen))
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise _fail(path, f"scenario names repeat: {names}")
    trace = raw.get("trace_scenario", names[0])
    if trace not in names:
        raise _fail(path, f"trace_scenario {trace!r} is not one of the scenarios {names}")
    return Suite(name=raw["suite"], version=version, description=str(raw.get("description", "")),
                 scenarios=scenarios, seeds=_seeds(path, raw["seeds"]), trace_scenario=trace,
                 path=path, sha256=hashlib.sha256(data).hexdigest())  # fmt: skip
