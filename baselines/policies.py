"""Policy specs -> controllers: ``"skyhook"``, ``"ppo:runs/ppo0"``, ``"nsga2-knee:out/"``.

Grammar of ``--policies``: comma-separated items ``NAME`` or ``NAME:PATH``.

=====================  ==================================================================
``passive``            the env's passive design (default: centre of the design box)
``skyhook``            skyhook; semi-active: clipped continuous law (``-onoff``: on-off)
``groundhook``         groundhook (``groundhook-onoff``)
``hybrid``             hybrid skyhook-groundhook (``hybrid-onoff``)
``lqr``                discrete LQR on the full state (privileged)
``lqr-preview``        discrete LQR + road and wheelbase preview (privileged)
``nsga2-knee:PATH``    passive with the NSGA-II study's knee design (``extremes.csv``
``nsga2-min-f1:PATH``  or the study's output directory holding it); likewise min-f1
``ppo:PATH``           an SB3 model trained by ``baselines.train`` (PATH: its output
``sac:PATH``           directory or its ``model.zip``); likewise sac, td3
``ppo:GLOB``           one policy trained with several seeds (``ppo:results/standard/models/ppo-seed*``):
                       every match drives every episode; one row over all of them
``lqr-ct``             the continuous-time LQR gain held at the control step (reference)
``mpc``                preview MPC with force and travel constraints, OSQP (privileged)
=====================  ==================================================================

Classical controllers use their tuned gains for the scenario's actuator mode
(``baselines/tuned/*.yaml``). Everything is loaded when the spec is parsed, so a missing or corrupt file fails
before any episode runs. SB3 model files are pickles: load them only from trusted
places.
"""

from __future__ import annotations

import csv
import glob
import re
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from halfcar_env.envs.config import space_options
from halfcar_env.params import DESIGN_NAMES, as_design_array

from .controllers import Controller, Groundhook, Hybrid, Passive, Skyhook
from .lqr import LQR, ContinuousLQR, PreviewLQR
from .mpc import MPC
from .runs import ALGOS, algorithm_class, locate_run

__all__ = ["CLASSICAL", "LEARNED", "LearnedPolicy", "PolicyError", "SeedGroup", "load_study_design", "make_policies",
           "make_policy"]


class PolicyError(ValueError):
    """A policy spec names an unknown policy or an unusable file."""


CLASSICAL: dict[str, Callable[[], Controller]] = {
    "passive": Passive,
    "skyhook": Skyhook,
    "skyhook-onoff": lambda: Skyhook(law="onoff", name="skyhook-onoff"),
    "groundhook": Groundhook,
    "groundhook-onoff": lambda: Groundhook(law="onoff", name="groundhook-onoff"),
    "hybrid": Hybrid,
    "hybrid-onoff": lambda: Hybrid(law="onoff", name="hybrid-onoff"),
    "lqr": LQR,
    "lqr-preview": PreviewLQR,
    "lqr-ct": ContinuousLQR,
    "mpc": MPC,
}
LEARNED = ALGOS  # the learned policies: models of these algorithms
STUDY = {"nsga2-knee": "knee", "nsga2-min-f1": "min-f1"}

# Env kwargs that fix the observation/action spaces or their meaning: a learned
# policy is only scored on scenarios that agree with its training env on these.
_SPACE_KEYS = space_options()


# ---------------------------------------------------------------- NSGA-II designs


def load_study_design(path: str | Path, which: str = "knee") -> NDArray[np.float64]:
    """A design (6 physical values) from an NSGA-II study's ``extremes.csv``.

    ``which`` is "knee" or "min-f1"; the row is the one whose label (first text
    column) names it. Design columns are the names of eq. (19) (``k_s``, ... with
    or without a unit suffix) or ``x1`` .. ``x6``.
    """
    p = Path(path)
    if p.is_dir():
        p = p / "extremes.csv"
    if not p.is_file():
        raise PolicyError(f"no NSGA-II extremes file at {p} (run the study, or pass its extremes.csv)")
    want = re.sub(r"[^a-z0-9]", "", which.lower())
    try:
        with open(p, newline="", encoding="utf-8-sig") as f:
            rows = [r for r in csv.reader(f) if any(c.strip() for c in r)]
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise PolicyError(f"cannot read {p}: {exc}") from None
    if len(rows) < 2:
        raise PolicyError(f"{p} has no data rows")
    header = [re.sub(r"\s*[\[(].*$", "", h.strip()).lower() for h in rows[0]]
    cols = []
    for k, name in enumerate(DESIGN_NAMES):
        for alias in (name.lower(), f"x{k + 1}"):
            if alias in header:
                cols.append(header.index(alias))
                break
        else:
            raise PolicyError(f"{p}: no column for {name} (or x{k + 1}) in header {rows[0]}")
    for row in rows[1:]:
        labels = [re.sub(r"[^a-z0-9]", "", c.lower()) for i, c in enumerate(row) if i not in cols]
        if any(want == lab or (want == "knee" and "knee" in lab) for lab in labels):
            try:
                x = np.array([float(row[c]) for c in cols])
                return as_design_array(x)[0]
            except (ValueError, IndexError) as exc:
                raise PolicyError(f"{p}: bad {which} design row {row}: {exc}") from None
    raise PolicyError(f"{p}: no row labelled {which!r}")


# ---------------------------------------------------------------- learned policies


class LearnedPolicy(Controller):
    """An SB3 model plus its observation-normalisation statistics.

    The observation mode, actuator and other space-defining env kwargs are those
    of its training run (``config.json``); the model only drives matching
    scenarios. ``full_state`` observations make it privileged.
    """

    def __init__(self, algo: str, path: str | Path, name: str | None = None) -> None:
        super().__init__()
        self.algo = algo
        self.name = name or f"{algo}:{path}"
        self.model, self.obs_rms, self.config, self.path = _load_learned(algo, Path(path))
        env_kw = self.config.get("env_kwargs", {}) or {}
        self.train_env_kwargs: dict[str, Any] = dict(env_kw)
        self.actuators = (str(env_kw.get("actuator", "active")),)
        self.observation = str(env_kw.get("observation", "sensors"))
        self.privileged = self.observation == "full_state"
        self.description = f"{algo.upper()} ({self.config.get('timesteps', '?')} steps, seed {self.config.get('seed', '?')})"

    def wrap_env(self, env: Any) -> Any:
        """The env wrapped as in training (rl-zoo3's ``env_wrapper``, e.g. TimeAwareObservation)."""
        spec = self.config.get("env_wrapper")
        if not spec:
            return env
        from .train import env_wrapper

        return env_wrapper(spec)(env)

    def required_env(self) -> dict[str, Any]:
        """Space-defining env kwargs the scenario must share (absent: env default)."""
        return {k: self.train_env_kwargs[k] for k in _SPACE_KEYS if k in self.train_env_kwargs}

    def normalise(self, observation: NDArray[np.floating]) -> NDArray[np.float32]:
        """Observation as the network saw it in training (VecNormalize statistics)."""
        obs = np.asarray(observation, dtype=np.float64)
        if self.obs_rms is None:
            return obs.astype(np.float32)
        mean, var, clip, eps = self.obs_rms
        return np.clip((obs - mean) / np.sqrt(var + eps), -clip, clip).astype(np.float32)

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        """The deterministic action: SB3's ``predict`` without its per-call overhead (same numbers)."""
        import torch

        policy = self.model.policy
        with torch.no_grad():
            action = policy._predict(torch.as_tensor(self.normalise(observation)[None]), deterministic=True)
        a = action.cpu().numpy().reshape(1, 2)
        a = policy.unscale_action(a) if policy.squash_output else np.clip(a, -1.0, 1.0)
        return np.clip(np.asarray(a, dtype=np.float32).reshape(2), -1.0, 1.0)


class SeedGroup(Controller):
    """One learned policy trained with several seeds, scored as one leaderboard row.

    Every member drives every episode (:func:`baselines.evaluate.run_task`); the row
    aggregates over episodes and training seeds, and its bootstrap resamples both.
    The members must share the training env (the scenarios they can drive).
    """

    def __init__(self, name: str, members: list[LearnedPolicy]) -> None:
        super().__init__()
        self.name = name
        seeds = [m.config.get("seed") for m in members]
        if any(not isinstance(s, int) for s in seeds) or len(set(seeds)) != len(seeds):
            raise PolicyError(f"{name}: the matched runs need distinct integer training seeds in config.json, "
                              f"got {seeds}")  # fmt: skip
        envs = {repr(sorted(m.required_env().items())) for m in members}
        if len(envs) > 1 or len({m.algo for m in members}) > 1:
            raise PolicyError(f"{name}: the matched runs were trained on different envs or algorithms")
        order = sorted(range(len(members)), key=lambda i: int(seeds[i]))  # type: ignore[arg-type]
        self.members: tuple[tuple[int, LearnedPolicy], ...] = tuple((int(seeds[i]), members[i]) for i in order)  # type: ignore[arg-type]
        first = self.members[0][1]
        self.actuators, self.observation, self.privileged = first.actuators, first.observation, first.privileged
        steps = {m.config.get("timesteps") for m in members}
        self.description = (f"{first.algo.upper()} ({'/'.join(map(str, sorted(steps, key=str)))} steps, "
                            f"seeds {', '.join(str(s) for s, _ in self.members)})")  # fmt: skip

    def required_env(self) -> dict[str, Any]:
        return self.members[0][1].required_env()

    def act(self, observation: NDArray[np.floating], info: Mapping[str, Any]) -> NDArray[np.float32]:
        raise TypeError(f"{self.name} is a group of training seeds: run its members")


def _learned(name: str, arg: str, spec: str) -> Controller:
    """A learned policy, or a :class:`SeedGroup` when PATH is a glob pattern."""
    if not glob.has_magic(arg):
        return LearnedPolicy(name, arg, name=spec)
    paths = sorted(glob.glob(arg))
    if not paths:
        raise PolicyError(f"{name}: no training runs match {arg!r}")
    return SeedGroup(spec, [LearnedPolicy(name, p, name=f"{name}:{p}") for p in paths])


def _load_learned(algo: str, path: Path) -> tuple[Any, Any, dict[str, Any], Path]:
    """(model, (mean, var, clip, eps) or None, config, model path); PolicyError on any problem.

    ``path`` is a ``baselines.train`` output or an rl-zoo3 run (:mod:`baselines.runs`).
    """
    import pickle

    import torch

    torch.set_num_threads(1)  # one small MLP per step: threads cost more than they give

    try:
        run = locate_run(algo, path)
    except ValueError as exc:
        raise PolicyError(f"{algo}: {exc}") from None
    Algo = algorithm_class(algo)
    try:
        model = Algo.load(run.model, device="cpu")
    except Exception as exc:  # any failure to unpickle or rebuild means a corrupt or foreign file
        detail = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else ""
        raise PolicyError(f"{algo}: cannot load model {run.model} (corrupt or not a {algo.upper()} "
                          f"model): {type(exc).__name__}{': ' + detail if detail else ''}") from None  # fmt: skip
    obs_rms = None
    if run.statistics is not None:
        try:
            with open(run.statistics, "rb") as f:
                vn = pickle.load(f)  # noqa: S301 - trusted files only (module docstring)
            rms = vn.obs_rms
            obs_rms = (np.asarray(rms.mean, dtype=np.float64), np.asarray(rms.var, dtype=np.float64),
                       float(vn.clip_obs), float(vn.epsilon)) if vn.norm_obs else None  # fmt: skip
        except Exception as exc:  # any unpickling failure means a corrupt file
            raise PolicyError(f"{algo}: corrupt normalisation statistics {run.statistics}: {type(exc).__name__}") from None
    return model, obs_rms, run.config, run.model


# ---------------------------------------------------------------- specs


def make_policy(spec: str) -> Controller:
    """One controller from one spec item (see the module docstring)."""
    spec = spec.strip()
    name, sep, arg = spec.partition(":")
    name = name.strip().lower()
    if name in CLASSICAL:
        if sep:
            raise PolicyError(f"policy {name!r} takes no argument, got {spec!r}")
        return CLASSICAL[name]()
    if name in LEARNED or name in STUDY:
        if not arg:
            raise PolicyError(f"policy {name!r} needs a path: {name}:PATH")
        if name in STUDY:
            return Passive(load_study_design(arg, STUDY[name]), name=spec)
        return _learned(name, arg, spec)
    known = sorted(CLASSICAL) + [f"{n}:PATH" for n in (*LEARNED, *STUDY)]
    raise PolicyError(f"unknown policy {name!r}; known policies: {', '.join(known)}")


def make_policies(specs: str | list[str]) -> list[Controller]:
    """Controllers for a comma-separated spec string (or list); names must be unique."""
    items = [s for s in (specs.split(",") if isinstance(specs, str) else specs) if s.strip()]
    if not items:
        raise PolicyError("no policies given")
    out = [make_policy(s) for s in items]
    names = [c.name for c in out]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise PolicyError(f"policy listed twice: {', '.join(dup)}")
    return out
