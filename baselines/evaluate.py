"""Run policies on suite episodes through ``HalfCarRoad-v0`` and measure them.

Every episode is a Gymnasium rollout: ``env.reset(seed, options={"road": road})``
then ``controller.act`` / ``env.step`` until the road ends. The controller never
simulates; the metrics come from the env's ``info``:

* RMS seat acceleration and RMS front/rear tire deflection (f1-f3, eqs. 22-24)
  from the env's per-interval means of the squared signals over all Newmark
  substeps (exact at the simulation rate ``dt``);
* the ISO 2631-1 Wk-weighted seat acceleration from the seat acceleration at
  the end of each control interval, weighted in the frequency domain with
  ``metrics.wk_frequency_response`` (exact below the control Nyquist frequency,
  50 Hz at 10 ms; Wk and the seat response are small above it);
* suspension travel RMS from the states at the interval ends; travel-limit hits
  and tire lift-offs (samples, counted by the env at every substep);
* mean actuator power: the mean over control intervals of the mechanical power
  the actuators put into the car (the env's per-interval mean), counted only where
  positive (regeneration not credited) [W]; a semi-active damper scores 0.

Road of an episode: ``Road.iso8608(road_classes, segment_length, rng)`` with ``rng``
seeded from (seed, road classes), so all policies meet the same road and scenarios
with other classes get independent phases.
"""

from __future__ import annotations

import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from halfcar_env import ENV_ID
from halfcar_env.envs.config import EnvConfig
from halfcar_env.metrics import mtvv, vdv, wk_frequency_response
from halfcar_env.params import VehicleParams
from halfcar_env.road import Road
from halfcar_env.road.speed import SpeedProfile

from .controllers import ControlContext, Controller
from .report import EpisodeResult
from .suites import Episode, Scenario

__all__ = ["ENV_ID", "Task", "check_env_kwargs", "compatibility", "episode_env_kwargs", "episode_road", "event_metrics", "make_tasks",
           "run_episode", "run_task", "run_tasks", "skipped"]


def episode_road(scenario: Scenario, seed: int) -> Road:
    """The road of (scenario, seed): same for every policy, independent across classes."""
    ss = np.random.SeedSequence([int(seed), zlib.crc32(scenario.road_classes.encode())])
    return Road.iso8608(scenario.road_classes, scenario.segment_length, seed=np.random.default_rng(ss))


def compatibility(ctrl: Controller, scenario: Scenario) -> str | None:
    """None if ``ctrl`` can drive ``scenario``, else the reason it cannot."""
    if scenario.actuator not in ctrl.actuators:
        return f"actuator {scenario.actuator!r} (policy: {', '.join(ctrl.actuators)})"
    if ctrl.observation is not None and not ctrl.privileged and ctrl.observation != scenario.observation:
        return f"observation {scenario.observation!r} (policy: {ctrl.observation!r})"
    reason = ctrl.incompatibility(scenario.kwargs())
    if reason is not None:
        return reason
    required = getattr(ctrl, "required_env", None)
    if callable(required):
        kw = {**_env_defaults(), **scenario.kwargs()}
        for key, value in required().items():
            if key not in ("observation", "actuator") and kw.get(key) != value:
                return f"{key} = {kw.get(key)!r} (policy trained with {value!r})"
    return None


def _env_defaults() -> dict[str, Any]:
    """The env's default kwargs (what a scenario gets for a key it does not set)."""
    return EnvConfig().as_kwargs()


def episode_env_kwargs(ctrl: Controller, scenario: Scenario) -> dict[str, Any]:
    """Env kwargs for ``ctrl`` on ``scenario``: privileged controllers get their observation.

    A privileged controller reads the exact state, so a scenario's sensor noise and bias
    (sensor imperfections) do not apply to it; an observation delay still does.
    """
    kw = scenario.kwargs()
    if ctrl.observation is not None and ctrl.privileged:
        kw["observation"] = ctrl.observation
        if ctrl.observation != "sensors":
            kw.pop("sensor_noise", None)
            kw.pop("sensor_bias", None)
    kw.update(ctrl.env_overrides)
    return kw


def check_env_kwargs(ctrl: Controller, scenario: Scenario) -> None:
    """Validate the env ``ctrl`` would drive on ``scenario`` (a ValueError naming both)."""
    try:
        EnvConfig.from_kwargs(**episode_env_kwargs(ctrl, scenario))
    except ValueError as exc:
        raise ValueError(f"policy {ctrl.name!r} on scenario {scenario.name!r}: {exc}") from None


_ENVS: dict[str, Any] = {}


def _env(kwargs: Mapping[str, Any]) -> Any:
    """One env per distinct kwargs per process (construction compiles nothing new)."""
    import gymnasium as gym

    import halfcar_env  # noqa: F401 - registers HalfCarRoad-v0

    key = repr(sorted((k, np.asarray(v).tolist() if isinstance(v, np.ndarray) else v) for k, v in kwargs.items()))
    env = _ENVS.get(key)
    if env is None:
        env = _ENVS[key] = gym.make(ENV_ID, **kwargs)
    return env


def _wk_weighted(signal: np.ndarray, fs: float) -> np.ndarray:
    """The Wk-weighted signal, the weighting applied to its DFT (f < fs/2: at the 100 Hz
    control rate the time-domain filter of ISO 2631-1 cannot be realised, the DFT can)."""
    x = np.asarray(signal, dtype=np.float64)
    X = np.fft.rfft(x)
    f = np.fft.rfftfreq(x.size, d=1.0 / fs)
    return np.fft.irfft(X * wk_frequency_response(f), n=x.size)


def _wk_rms(signal: np.ndarray, fs: float) -> float:
    """RMS of the Wk-weighted signal."""
    y = _wk_weighted(signal, fs)
    return float(np.sqrt(np.mean(y * y)))


def _seat_acc_row(ctx: ControlContext, params: VehicleParams) -> np.ndarray:
    """Row of A giving the seat acceleration from the 10-state (no input feed-through).

    The seat's spring and damper are linear in every car, so the row is exact for the
    nonlinear car too; ``params`` is the episode's (randomised) vehicle.
    """
    from halfcar_env import state_space

    return state_space(np.asarray(ctx.config.passive_design), params)[0][5]


def event_metrics(seat_acc: np.ndarray, travel: np.ndarray, dt: float) -> dict[str, float]:
    """What a road event does (ISO 2631-1): the Wk-weighted VDV [m/s^1.75] and MTVV [m/s^2]
    of the seat acceleration, its peak [m/s^2] and the peak suspension travel [m]
    (``travel``: (n, 2) front and rear), from the samples every ``dt`` [s]."""
    a_w = _wk_weighted(seat_acc, 1.0 / dt)
    return {
        "seat_acc_vdv": float(vdv(a_w, dt, weighting=None)),
        "seat_acc_mtvv": float(mtvv(a_w, dt, weighting=None)),
        "seat_acc_peak": float(np.max(np.abs(seat_acc))),
        "travel_peak": float(np.max(np.abs(travel))),
    }


def run_episode(ctrl: Controller, episode: Episode, *, record: bool = False, policy: str | None = None,
                train_seed: int | None = None) -> EpisodeResult:  # fmt: skip
    """Roll ``ctrl`` out on one episode and measure it (``record``: keep time traces).

    ``policy`` names the result (default ``ctrl.name``; a seed group's members report
    the group's name and their ``train_seed``).
    """
    sc = episode.scenario
    env = ctrl.wrap_env(_env(episode_env_kwargs(ctrl, sc)))
    road = episode_road(sc, episode.seed)
    options: dict[str, Any] = {"road": road}
    if not isinstance(sc.speed, SpeedProfile):  # a profile comes with the env's kwargs
        options["speed"] = sc.speed
    obs, info = env.reset(seed=int(episode.seed), options=options)
    ctx = ControlContext.from_env(env)
    ctrl.reset(ctx)
    p = env.unwrapped.episode_params  # the drawn car when the scenario randomises it
    acc_row = _seat_acc_row(ctx, p)
    acc2, tf2, tr2, power, states, forces, times = [], [], [], [], [], [], []
    done = False
    while not done:
        action = ctrl.act(obs, info)
        obs, _, terminated, truncated, info = env.step(action)
        done = bool(terminated or truncated)
        # -(interval means of seat acc^2, front and rear tire deflection^2) over the substeps
        rv = info["reward_vector"]
        acc2.append(-float(rv[0]))
        tf2.append(-float(rv[1]))
        tr2.append(-float(rv[2]))
        power.append(float(info["actuator_power"]))  # interval mean [W]
        states.append(np.asarray(info["state"], dtype=np.float64))
        forces.append(np.asarray(info["actuator_force"], dtype=np.float64))
        times.append(float(info["t"]))
    S = np.array(states)
    F = np.array(forces)
    seat_acc = S @ acc_row
    travel_f = S[:, 1] - p.a * S[:, 2] - S[:, 3]
    travel_r = S[:, 1] + p.b * S[:, 2] - S[:, 4]
    metrics = {
        "seat_acc_rms": float(np.sqrt(np.mean(acc2))),
        "seat_acc_wk_rms": _wk_rms(seat_acc, 1.0 / ctx.config.control_dt),
        "tire_defl_front_rms": float(np.sqrt(np.mean(tf2))),
        "tire_defl_rear_rms": float(np.sqrt(np.mean(tr2))),
        "travel_front_rms": float(np.sqrt(np.mean(travel_f**2))),
        "travel_rear_rms": float(np.sqrt(np.mean(travel_r**2))),
        "travel_limit_hits": float(info["travel_limit_hits"]),
        "tire_liftoffs": float(info["tire_liftoffs"]),
        "actuator_power_mean": float(np.mean(np.maximum(power, 0.0))),
        **force_metrics(F),
        **event_metrics(seat_acc, np.stack([travel_f, travel_r], axis=1), ctx.config.control_dt),
    }
    for k, v in metrics.items():
        if not np.isfinite(v):
            raise FloatingPointError(f"{ctrl.name} on {episode.key}: metric {k} is not finite")
    trace = None
    if record:
        trace = {"t": np.array(times), "dt": ctx.config.control_dt, "seat_acc": seat_acc,
                 "travel_front": travel_f, "force_front": F[:, 0]}  # fmt: skip
    timing = getattr(ctrl, "timing", None)
    return EpisodeResult(policy=policy or ctrl.name, scenario=sc.name, seed=episode.seed, split=episode.split,
                         metrics=metrics, n_steps=len(times), trace=trace, train_seed=train_seed,
                         timing=timing() if callable(timing) else None)  # fmt: skip


def force_metrics(forces: np.ndarray) -> dict[str, float]:
    """RMS force [N], RMS step-to-step force change [N] and their ratio, the chatter [-].

    ``forces`` (n_steps, 2) are the applied forces at the control-interval ends, both
    wheels pooled. A chatter near sqrt(2) means uncorrelated forces from step to step;
    a smooth force (well below the control rate) gives a value near 0. No force: 0.
    """
    F = np.asarray(forces, dtype=np.float64)
    rms = float(np.sqrt(np.mean(F * F))) if F.size else 0.0
    step = float(np.sqrt(np.mean(np.diff(F, axis=0) ** 2))) if len(F) > 1 else 0.0
    return {"force_rms": rms, "force_step_rms": step, "chatter": step / rms if rms > 0.0 else 0.0}


def skipped(ctrl: Controller, episode: Episode) -> EpisodeResult:
    """Placeholder result for an episode the policy cannot drive (no metrics)."""
    return EpisodeResult(policy=ctrl.name, scenario=episode.scenario.name, seed=episode.seed,
                         split=episode.split, metrics={}, n_steps=0)  # fmt: skip


@dataclass(frozen=True)
class Task:
    """A picklable unit of work: one policy spec on a few episodes.

    Time traces are kept for the ``trace_scenario``'s episodes of the ``trace_split``
    (the PSD averages over them; a seed group records its first training seed only).
    """

    policy: str  # spec, rebuilt with baselines.policies.make_policy on a worker
    episodes: tuple[Episode, ...]
    trace_scenario: str | None = None
    trace_split: str = "public"


_CONTROLLERS: dict[str, Controller] = {}


def run_task(task: Task, controller: Controller | None = None) -> tuple[list[EpisodeResult], float]:
    """Run a task's episodes in order; returns the results and the wall time [s]."""
    from .policies import make_policy

    ctrl = controller or _CONTROLLERS.get(task.policy)
    if ctrl is None:
        ctrl = _CONTROLLERS[task.policy] = make_policy(task.policy)
    t0 = time.perf_counter()
    out = []
    members = getattr(ctrl, "members", None) or ((None, ctrl),)
    for ep in task.episodes:
        if compatibility(ctrl, ep.scenario) is not None:
            out.append(skipped(ctrl, ep))
            continue
        trace = ep.scenario.name == task.trace_scenario and ep.split == task.trace_split
        for i, (train_seed, member) in enumerate(members):
            out.append(run_episode(member, ep, record=trace and i == 0, policy=ctrl.name, train_seed=train_seed))
    return out, time.perf_counter() - t0


def make_tasks(policies: Sequence[str], episodes: Sequence[Episode], trace_scenario: str | None, chunk: int,
               trace_split: str = "public") -> list[Task]:  # fmt: skip
    """Tasks of at most ``chunk`` episodes per policy (Dask overhead ~ms per task)."""
    tasks = []
    for pol in policies:
        for i in range(0, len(episodes), chunk):
            tasks.append(Task(pol, tuple(episodes[i:i + chunk]), trace_scenario, trace_split))
    return tasks


def run_tasks(tasks: Sequence[Task], controllers: Mapping[str, Controller], client: Any = None,
              on_result: Callable[[int, Any], None] | None = None) -> list[EpisodeResult]:  # fmt: skip
    """All tasks' results, in task order; on Dask when ``client`` is given."""
    from halfcar_env.util.distributed import map_tasks

    if client is None:
        parts = []
        for i, t in enumerate(tasks):
            parts.append(run_task(t, controllers[t.policy]))
            if on_result is not None:
                on_result(i, parts[-1])
    else:
        parts = map_tasks(run_task, list(tasks), client=client, on_result=on_result)
    return [r for res, _ in parts for r in res]
