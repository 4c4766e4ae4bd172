"""Classical suspension controllers behind one small interface.

Every controller maps the env's observation (and ``info``) to an action in
[-1, 1]^2; none of them simulates anything: episodes always run through
``gym.make("HalfCarRoad-v0", ...)`` (ARCHITECTURE: one copy of the dynamics).

Sign conventions (``halfcar_env.model``): a positive actuator force extends the
suspension (body up, wheel down); a damper's force is ``-c * (rate of extension)``.

* Active actuator (``actuator="active"``): the action is force / ``max_force``;
  the passive springs and dampers of ``passive_design`` stay in place.
* Semi-active (``actuator="semi_active"``): the action sets the front/rear damper
  coefficients linearly on [c_min, c_max]; the damper replaces the passive one.

Skyhook, groundhook and hybrid laws come in both variants: the active law is the
ideal force (e.g. ``-c_sky v_body``); the semi-active law realises it with the
damper only when the damper can (the force and the extension rate have opposite
signs), otherwise sets ``c_min`` -- either "continuous" (clipped optimal
``c = f / -rate``) or "on-off" (``c_max``).
"""

from __future__ import annotations

import functools
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from halfcar_env.envs.config import ACTUATORS, EnvConfig
from halfcar_env.envs.observations import observation_layout
from halfcar_env.params import VehicleParams
from halfcar_env.road.speed import SpeedProfile
from halfcar_env.simulate import PAPER_SPEED

__all__ = [
    "ACTUATORS",
    "ControlContext",
    "Controller",
    "Groundhook",
    "Hybrid",
    "Measured",
    "Passive",
    "Skyhook",
    "design_speed",
    "force_action",
    "measure",
    "semi_active_action",
    "tuned_gains",
    "tuning_mode",
]

#: ``python -m baselines.tune`` writes one file per controller here: the gains and the search.
TUNED_DIR = Path(__file__).resolve().parent / "tuned"

@dataclass(frozen=True)
class ControlContext:
    """What a controller may know about the env it drives (read once per reset).

    ``config`` is the env's :class:`~halfcar_env.envs.EnvConfig` (every option, one
    owner); ``speed`` the episode's speed, which a reset option may change (with a
    ``speed_profile``: its mean speed, what model-based controllers design for; the
    profile itself is ``config.speed_profile``); the observation layout names each
    entry and its scale.
    """

    config: EnvConfig = field(default_factory=EnvConfig)
    speed: float = PAPER_SPEED  # [m/s]
    observation_names: tuple[str, ...] = ()  # every observation entry, in order
    observation_scales: tuple[float, ...] = ()  # physical value = observation * scale

    @classmethod
    def from_options(cls, **options: Any) -> ControlContext:
        """A context for an env made with these ``gym.make`` options (validated)."""
        cfg = EnvConfig.from_kwargs(**options)
        names, scales = observation_layout(cfg.observation, cfg.n_preview)
        return cls(cfg, design_speed(cfg.drive_speed), names, tuple(float(v) for v in scales))

    @classmethod
    def from_env(cls, env: Any) -> ControlContext:
        """Read the context from a (wrapped) ``HalfCarRoadEnv`` after ``reset``."""
        u = getattr(env, "unwrapped", env)
        if not isinstance(getattr(u, "config", None), EnvConfig):
            raise TypeError(f"{type(u).__name__} has no EnvConfig: controllers need a HalfCarRoad-v0 env")
        return cls(u.config, design_speed(u.speed), tuple(u.observation_names),
                   tuple(float(v) for v in u.observation_scales))  # fmt: skip


def design_speed(speed: float | SpeedProfile) -> float:
    """A constant speed [m/s] as it is; a profile's mean speed over its time points."""
    if not isinstance(speed, SpeedProfile):
        return float(speed)
    t_end = float(speed.times[-1])
    return float(speed.distance(t_end) / t_end) if t_end > 0.0 else float(speed.speeds[0])


class Controller(ABC):
    """A policy: observation (+ info) -> action in [-1, 1]^2.

    Class attributes say what the controller needs: ``actuators`` it supports,
    the ``observation`` mode it reads (None: any), and whether it is
    ``privileged`` (reads states or road inputs a car cannot measure; the
    leaderboard labels those). ``env_overrides`` are env kwargs the controller
    needs (e.g. another passive design); the leaderboard applies them.
    """

    name: str = "controller"
    actuators: tuple[str, ...] = ACTUATORS
    observation: str | None = None
    privileged: bool = False
    description: str = ""

    def __init__(self) -> None:
        self.context = ControlContext()

    @property
    def env_overrides(self) -> Mapping[str, Any]:
        """Env kwargs this controller needs on top of a scenario's."""
        return {}

    def wrap_env(self, env: Any) -> Any:
        """The env this controller steps (a learned policy may need its training wrappers)."""
        return env

    def incompatibility(self, env_kwargs: Mapping[str, Any]) -> str | None:
        """Why this controller cannot drive an env made with ``env_kwargs`` (None: it can)."""
        return None

    def reset(self, context: ControlContext | None = None) -> None:
        """Start an episode; ``context`` describes the env (speed may change per reset)."""
        if context is not None:
            if context.config.actuator not in self.actuators:
                raise ValueError(
                    f"controller {self.name!r} supports actuator(s) {self.actuators}, "
                    f"not {context.config.actuator!r}"
                )
            self.context = context

    @abstractmethod
    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        """Action in [-1, 1]^2 for this control step."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


# ---------------------------------------------------------------------- tuned gains


def tuning_mode(actuator: str, law: str = "continuous") -> str:
    """The key of a tuned gain set: ``active``, ``semi_active`` or ``semi_active_onoff``."""
    return f"{actuator}_onoff" if actuator == "semi_active" and law == "onoff" else actuator


@functools.cache
def _tuned_file(controller: str) -> Mapping[str, Any]:
    path = TUNED_DIR / f"{controller}.yaml"
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise FileNotFoundError(f"no tuned gains for {controller!r} ({path}: {exc.strerror or exc}); "
                                f"run python -m baselines.tune") from None  # fmt: skip
    if not isinstance(doc, Mapping) or not isinstance(doc.get("modes"), Mapping):
        raise ValueError(f"{path} is not a tuned-gains file (no 'modes' mapping); rerun python -m baselines.tune")
    return doc


def tuned_gains(controller: str, mode: str) -> dict[str, float]:
    """The tuned gains of ``controller`` for one :func:`tuning_mode` (``baselines/tuned/*.yaml``)."""
    doc = _tuned_file(controller)
    if mode not in doc["modes"]:
        raise ValueError(f"{TUNED_DIR / controller}.yaml has no gains for {mode!r}; rerun python -m baselines.tune")
    return {str(k): float(v) for k, v in doc["modes"][mode]["gains"].items()}


# ---------------------------------------------------------------------- signals


@dataclass(frozen=True)
class Measured:
    """Suspension signals at the front and rear attachment points (SI units)."""

    body_velocity: NDArray[np.float64]  # (2,) absolute body velocity [m/s]
    wheel_velocity: NDArray[np.float64]  # (2,) absolute wheel velocity [m/s]
    deflection_rate: NDArray[np.float64]  # (2,) suspension extension rate [m/s]


def _from_state(state: NDArray[np.float64], params: VehicleParams) -> Measured:
    dz = state[5:10]
    vb = np.array([dz[1] - params.a * dz[2], dz[1] + params.b * dz[2]])
    vw = np.array([dz[3], dz[4]])
    return Measured(body_velocity=vb, wheel_velocity=vw, deflection_rate=vb - vw)


def measure(observation: NDArray[np.floating], info: Mapping[str, Any], ctx: ControlContext) -> Measured:
    """Body/wheel velocities and deflection rates from what the controller may read.

    ``full_state``: decoded from the observation (z, dz first). ``sensors``: from
    the sensor entries "body velocity front/rear" and "deflection rate front/rear"
    (an inertial sensor and a suspension potentiometer: measurable), unscaled with
    the env's documented scales.
    """
    obs = np.asarray(observation, dtype=np.float64)
    if ctx.config.observation == "full_state":
        return _from_state(obs[:10], ctx.config.params)
    names: tuple[str, ...] = ctx.observation_names
    scales: ArrayLike = ctx.observation_scales
    if not names:  # a hand-made context: the env's documented default layout
        names, scales = observation_layout(ctx.config.observation, 0)
    idx = [names.index(n) for n in ("body_velocity_front", "body_velocity_rear",
                                    "deflection_rate_front", "deflection_rate_rear")]  # fmt: skip
    phys = obs[idx] * np.asarray(scales, dtype=np.float64)[idx]
    vb, rate = phys[:2], phys[2:]
    return Measured(body_velocity=vb, wheel_velocity=vb - rate, deflection_rate=rate)


# ---------------------------------------------------------------------- actions


def force_action(force: NDArray[np.float64], ctx: ControlContext) -> NDArray[np.float32]:
    """Active action for desired forces [N] (clipped to the actuator's range)."""
    return np.clip(np.asarray(force) / ctx.config.max_force, -1.0, 1.0).astype(np.float32)


def damping_action(c: NDArray[np.float64], ctx: ControlContext) -> NDArray[np.float32]:
    """Semi-active action for damper coefficients [N s/m] on [c_min, c_max]."""
    u = 2.0 * (np.asarray(c, dtype=np.float64) - ctx.config.c_min) / (ctx.config.c_max - ctx.config.c_min) - 1.0
    return np.clip(u, -1.0, 1.0).astype(np.float32)


def semi_active_action(force: NDArray[np.float64], rate: NDArray[np.float64], ctx: ControlContext,
                       law: str = "continuous") -> NDArray[np.float32]:  # fmt: skip
    """Realise desired damper forces with a dissipative damper (clipped optimal).

    A damper gives ``-c * rate``; a desired force of the same sign as ``-rate`` is
    feasible with ``c = force / -rate`` ("continuous", clipped to [c_min, c_max])
    or with ``c_max`` ("onoff"); an infeasible one gets ``c_min``.
    """
    f = np.asarray(force, dtype=np.float64)
    v = np.asarray(rate, dtype=np.float64)
    feasible = f * v < 0.0
    if law == "onoff":
        c = np.where(feasible, ctx.config.c_max, ctx.config.c_min)
    elif law == "continuous":
        with np.errstate(divide="ignore", invalid="ignore"):
            c = np.where(feasible, -f / np.where(v == 0.0, 1.0, v), ctx.config.c_min)
    else:
        raise ValueError(f"semi-active law must be 'continuous' or 'onoff', got {law!r}")
    return damping_action(np.clip(c, ctx.config.c_min, ctx.config.c_max), ctx)


# ---------------------------------------------------------------------- classes


class Passive(Controller):
    """Fixed passive suspension: zero force, or the passive damping when semi-active.

    ``design`` (6 physical values, eq. 19) replaces the env's ``passive_design``
    (springs, dampers and the seat); None keeps the env's (the documented default,
    the centre of the design box of eqs. 25-30). :func:`baselines.policies.load_study_design`
    reads the NSGA-II study's min-f1 or knee design from its ``extremes.csv``.
    """

    description = "passive springs and dampers (no control)"

    def __init__(self, design: Any = None, name: str = "passive") -> None:
        super().__init__()
        self.name = name
        self.design = None if design is None else tuple(float(v) for v in np.ravel(design))
        if self.design is not None and len(self.design) != 6:
            raise ValueError(f"a passive design has 6 values [k_s, c_s, k_f, c_f, k_r, c_r], got {len(self.design)}")

    @property
    def env_overrides(self) -> Mapping[str, Any]:
        return {} if self.design is None else {"passive_design": np.array(self.design)}

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        ctx = self.context
        if ctx.config.actuator == "semi_active":
            # the variable damper held at the passive design's c_f, c_r
            d = ctx.config.passive_design
            return damping_action(np.array([d[3], d[5]]), ctx)
        return np.zeros(2, dtype=np.float32)


class _VelocityFeedback(Controller):
    """Shared body of skyhook, groundhook and hybrid: desired force from velocities.

    Gains not passed explicitly are the tuned ones of the episode's actuator mode
    (:func:`tuned_gains`, read at every reset). Semi-active, ``base_damping`` is the
    fraction of the passive design's damping the damper keeps (0: the textbook laws):
    the continuous law realises the law's force plus the base damper's (clipped
    optimal; 1: the law on top of the passive damper, as the active actuator acts on
    top of it); the on-off law sets ``c_max`` while the law's force is dissipative and
    the base damping (at least ``c_min``) otherwise. All law gains 0 with
    ``base_damping`` 1 is the passive car.
    """

    GAINS: ClassVar[tuple[str, ...]] = ()  # the law's gains [N s/m or -]
    family: ClassVar[str] = ""  # the tuned-gains file

    def __init__(self, law: str = "continuous", name: str | None = None, **gains: float | None) -> None:
        super().__init__()
        if law not in ("continuous", "onoff"):
            raise ValueError(f"semi-active law must be 'continuous' or 'onoff', got {law!r}")
        unknown = sorted(set(gains) - {*self.GAINS, "base_damping"})
        if unknown:
            raise ValueError(f"{type(self).__name__} has no gain(s) {unknown}; gains: {(*self.GAINS, 'base_damping')}")
        self.law = law
        if name is not None:
            self.name = name
        self.explicit = {k: float(v) for k, v in gains.items() if v is not None}
        self.gains = self._resolve(self.context.config.actuator)

    def _resolve(self, actuator: str) -> dict[str, float]:
        needed = {*self.GAINS, *(("base_damping",) if actuator == "semi_active" else ())}
        if needed <= set(self.explicit):
            return dict(self.explicit)
        return {**tuned_gains(self.family, tuning_mode(actuator, self.law)), **self.explicit}

    def reset(self, context: ControlContext | None = None) -> None:
        super().reset(context)
        self.gains = self._resolve(self.context.config.actuator)

    @abstractmethod
    def desired_force(self, m: Measured) -> NDArray[np.float64]:
        """Ideal actuator force [N], front and rear."""

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        m = measure(observation, info, self.context)
        f = self.desired_force(m)
        ctx = self.context
        if ctx.config.actuator == "semi_active":
            d = ctx.config.passive_design
            base = self.gains.get("base_damping", 0.0) * np.array([d[3], d[5]])  # [N s/m]
            rate = m.deflection_rate
            if self.law == "onoff":  # hard while the law's force is dissipative, else the base damping
                c = np.where(f * rate < 0.0, ctx.config.c_max, base)
            else:  # clipped optimal: the base plus the law's c = f / -rate (none at rest)
                with np.errstate(divide="ignore", invalid="ignore"):
                    c = base + np.where(rate == 0.0, 0.0, -f / np.where(rate == 0.0, 1.0, rate))
            return damping_action(np.clip(c, ctx.config.c_min, ctx.config.c_max), ctx)
        return force_action(f, ctx)


class Skyhook(_VelocityFeedback):
    """Skyhook (Karnopp 1974): a damper from the body to an inertial "sky".

    Active: ``u = -c_sky * v_body`` at each attachment point, on top of the
    passive damper. Semi-active: the variable damper realises that force when it
    can (clipped continuous or on-off law).
    """

    name = "skyhook"
    description = "skyhook damping of the absolute body velocity"
    GAINS = ("c_sky",)
    family = "skyhook"

    def __init__(self, c_sky: float | None = None, law: str = "continuous", name: str | None = None,
                 base_damping: float | None = None) -> None:  # fmt: skip
        super().__init__(law, name, c_sky=c_sky, base_damping=base_damping)

    @property
    def c_sky(self) -> float:
        return self.gains["c_sky"]  # [N s/m]

    def desired_force(self, m: Measured) -> NDArray[np.float64]:
        return -self.c_sky * m.body_velocity


class Groundhook(_VelocityFeedback):
    """Groundhook (Valasek et al. 1997): a damper from the wheel to the ground.

    The wheel feels ``-u``, so ``-u = -c_gnd * v_wheel`` gives ``u = c_gnd * v_wheel``.
    It targets road holding, at a cost in comfort.
    """

    name = "groundhook"
    description = "groundhook damping of the absolute wheel velocity"
    GAINS = ("c_gnd",)
    family = "groundhook"

    def __init__(self, c_gnd: float | None = None, law: str = "continuous", name: str | None = None,
                 base_damping: float | None = None) -> None:  # fmt: skip
        super().__init__(law, name, c_gnd=c_gnd, base_damping=base_damping)

    @property
    def c_gnd(self) -> float:
        return self.gains["c_gnd"]  # [N s/m]

    def desired_force(self, m: Measured) -> NDArray[np.float64]:
        return self.c_gnd * m.wheel_velocity


class Hybrid(_VelocityFeedback):
    """Hybrid skyhook-groundhook: ``alpha * skyhook + (1 - alpha) * groundhook``."""

    name = "hybrid"
    description = "blend of skyhook and groundhook"
    GAINS = ("alpha", "c_sky", "c_gnd")
    family = "hybrid"

    def __init__(self, alpha: float | None = None, c_sky: float | None = None, c_gnd: float | None = None,
                 law: str = "continuous", name: str | None = None, base_damping: float | None = None) -> None:  # fmt: skip
        if alpha is not None and not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must lie in [0, 1], got {alpha!r}")
        super().__init__(law, name, alpha=alpha, c_sky=c_sky, c_gnd=c_gnd, base_damping=base_damping)

    def desired_force(self, m: Measured) -> NDArray[np.float64]:
        g = self.gains
        return -g["alpha"] * g["c_sky"] * m.body_velocity + (1.0 - g["alpha"]) * g["c_gnd"] * m.wheel_velocity
