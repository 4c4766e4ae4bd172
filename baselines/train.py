"""Train a stable-baselines3 agent on ``HalfCarRoad-v0``.

    python -m baselines.train --algo ppo --timesteps 200000 --seed 0 --out runs/ppo0 \
        --env-kwargs actuator=active observation=sensors

Hyperparameters come from ``baselines/hyperparams/<algo>.yml`` (rl-zoo3 format,
entry ``HalfCarRoad-v0``; ``--hyperparams FILE`` picks another). Observations are
normalised by ``VecNormalize``; its statistics are saved next to the model.

Outputs in ``--out`` (written at the end as one set: a failure leaves a previous set
complete; the directory is locked while training):

* ``model.zip`` -- the SB3 model (a pickle-bearing zip: load only trusted files);
* ``vecnormalize.pkl`` -- the observation-normalisation statistics (pickle);
* ``config.json`` -- algo, seed, timesteps, env kwargs, hyperparameters, versions,
  wall time; :mod:`baselines.policies` reads it to rebuild the matching env;
* ``tensorboard/`` with ``--tensorboard``.
"""

from __future__ import annotations

import ast
import json
import platform
import shutil
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ["ALGOS", "HYPERPARAM_DIR", "TrainConfig", "load_hyperparams", "main", "parse_env_kwargs", "train"]

from halfcar_env import ENV_ID
from halfcar_env.util.cli import OneLineArgumentParser, int_option, one_line
from halfcar_env.util.io import OutputDirectoryError, check_output_path, remove_leftovers, write_file_set
from halfcar_env.util.lock import LOCK_NAME, OutputLock, OutputLockedError
from halfcar_env.util.memory import check_memory
from halfcar_env.util.validate import choice, integer

from .runs import ALGOS, algorithm_class

HYPERPARAM_DIR = Path(__file__).resolve().parent / "hyperparams"
# rl-zoo3 keys that configure the run rather than the algorithm's constructor.
_RUN_KEYS = ("n_envs", "n_timesteps", "policy", "normalize", "noise_type", "noise_std", "env_wrapper")


@dataclass(frozen=True)
class TrainConfig:
    """One training run (saved as ``config.json``)."""

    algo: str
    timesteps: int
    seed: int
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    hyperparams: Mapping[str, Any] = field(default_factory=dict)  # as read from the YAML
    hyperparams_file: str = ""


# ----------------------------------------------------------------------- parsing


def _safe_literal(text: str) -> Any:
    """Evaluate rl-zoo3's ``"dict(a=1, net_arch=dict(pi=[64]))"`` strings without eval.

    Literals, lists, tuples, dicts and ``dict(...)`` calls are allowed, plus
    ``nn.<Activation>`` names; anything else is rejected.
    """
    import torch.nn as nn

    def ev(node: ast.AST) -> Any:
        if isinstance(node, ast.Constant):
            return node.value
        if isinstance(node, (ast.List, ast.Tuple)):
            items = [ev(e) for e in node.elts]
            return items if isinstance(node, ast.List) else tuple(items)
        if isinstance(node, ast.Dict):
            return {ev(k): ev(v) for k, v in zip(node.keys, node.values)}  # type: ignore[arg-type]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
            return -ev(node.operand)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict" and not node.args:
            return {kw.arg: ev(kw.value) for kw in node.keywords}
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "nn"
                and isinstance(getattr(nn, node.attr, None), type)):  # fmt: skip
            return getattr(nn, node.attr)
        raise ValueError(f"unsupported expression {ast.unparse(node)!r}")

    try:
        return ev(ast.parse(text, mode="eval").body)
    except (SyntaxError, ValueError) as exc:
        raise ValueError(f"cannot parse {text!r}: {exc}") from None


def load_hyperparams(algo: str, path: str | Path | None = None) -> tuple[dict[str, Any], str]:
    """The ``HalfCarRoad-v0`` entry of an rl-zoo3-style YAML file, and the file's path."""
    p = Path(path) if path is not None else HYPERPARAM_DIR / f"{algo}.yml"
    try:
        raw = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ValueError(f"cannot read hyperparameter file {p}: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise ValueError(f"hyperparameter file {p} is not valid YAML: {one_line(exc)}") from None
    if not isinstance(raw, Mapping) or not isinstance(raw.get(ENV_ID), Mapping):
        raise ValueError(f"hyperparameter file {p} has no mapping entry {ENV_ID!r}")
    return dict(raw[ENV_ID]), str(p)


def parse_env_kwargs(items: Sequence[str]) -> dict[str, Any]:
    """``["actuator=semi_active", "speed=20"]`` -> kwargs; values are parsed as YAML."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--env-kwargs expects key=value, got {item!r}")
        try:
            out[key.strip()] = yaml.safe_load(value)
        except yaml.YAMLError:
            out[key.strip()] = value
    return out


def _schedule(value: Any) -> Any:
    """rl-zoo3's ``"lin_3e-4"`` learning-rate strings -> a linear schedule."""
    if isinstance(value, str) and value.startswith("lin_"):
        start = float(value[4:])
        return lambda progress_remaining: progress_remaining * start
    return value


def _algo_kwargs(algo: str, hp: Mapping[str, Any], n_actions: int) -> dict[str, Any]:
    import numpy as np
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kwargs = {k: v for k, v in hp.items() if k not in _RUN_KEYS}
    for key in ("policy_kwargs", "replay_buffer_kwargs"):
        if isinstance(kwargs.get(key), str):
            kwargs[key] = _safe_literal(kwargs[key])
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = _schedule(kwargs[key])
    noise = hp.get("noise_type")
    if noise is not None:
        std = float(hp.get("noise_std", 0.1)) * np.ones(n_actions)
        if noise == "normal":
            kwargs["action_noise"] = NormalActionNoise(np.zeros(n_actions), std)
        elif noise == "ornstein-uhlenbeck":
            kwargs["action_noise"] = OrnsteinUhlenbeckActionNoise(np.zeros(n_actions), std)
        else:
            raise ValueError(f"noise_type must be 'normal' or 'ornstein-uhlenbeck', got {noise!r}")
    return kwargs


def _normalize_kwargs(value: Any) -> dict[str, Any] | None:
    if value in (None, False):
        return None
    if value is True:
        return {"norm_obs": True, "norm_reward": True}
    if isinstance(value, str):
        value = _safe_literal(value)
    if not isinstance(value, Mapping):
        raise ValueError(f"'normalize' must be a bool or a mapping, got {value!r}")
    return dict(value)


# ----------------------------------------------------------------------- training


#: Files a training run writes (the set is replaced as a whole).
OUTPUT_FILES = ("model.zip", "vecnormalize.pkl", "config.json")
MAX_N_ENVS = 1024
MAX_SEED = 2**32 - 1  # SB3 seeds numpy's legacy RandomState and torch with it


def validate(cfg: TrainConfig) -> TrainConfig:
    """Check a training run completely before anything is created (ValueError)."""
    from halfcar_env.envs.config import EnvConfig

    choice("--algo", cfg.algo, ALGOS)
    integer("--timesteps", cfg.timesteps, low=1, high=10**10)
    integer("--seed", cfg.seed, low=0, high=MAX_SEED)
    n_envs = cfg.hyperparams.get("n_envs", 1)
    integer("n_envs", n_envs, low=1, high=MAX_N_ENVS)
    try:
        EnvConfig.from_kwargs(**dict(cfg.env_kwargs))
    except ValueError as exc:
        raise ValueError(f"--env-kwargs: {exc}") from None
    check_memory(n_envs * 1.0e6, f"{n_envs} training envs")
    return cfg


def train(cfg: TrainConfig, out: str | Path, *, progress_bar: bool = True, tensorboard: bool = False,
          verbose: int = 0, overwrite: bool = False) -> Path:  # fmt: skip
    """Train, then save model, normalisation statistics and config into ``out``.

    Everything is validated first; ``out`` is then created and locked for the run. The
    files are written as one set at the end (a failure leaves a previous run's set
    complete), and leftovers of a killed run are removed first.
    """
    validate(cfg)
    path = check_output_path(out)
    existing = [n for n in OUTPUT_FILES if (path / n).exists()]
    if existing and not overwrite:
        raise ValueError(f"--out {path} already holds a trained model ({', '.join(existing)}); "
                         f"pass --overwrite to replace it, or choose another --out")  # fmt: skip
    created = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    try:
        with OutputLock(path, "training run"):
            remove_leftovers(path)
            files = _train_files(cfg, path, progress_bar=progress_bar, tensorboard=tensorboard, verbose=verbose)
            write_file_set(path, files, remove=OUTPUT_FILES)
    except BaseException:
        if created and {p.name for p in path.iterdir()} <= {LOCK_NAME}:  # a failed run into a new directory
            shutil.rmtree(path, ignore_errors=True)
        raise
    return path


def _train_files(cfg: TrainConfig, out: Path, *, progress_bar: bool, tensorboard: bool, verbose: int) -> dict[str, bytes]:
    """Run the training; the saved files as bytes."""
    import io
    import pickle

    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    import halfcar_env

    hp = dict(cfg.hyperparams)
    n_envs = int(hp.get("n_envs", 1))
    env_kwargs = dict(cfg.env_kwargs)
    torch.set_num_threads(1)  # small MLPs: threads cost more than they give on 2 cores
    venv = make_vec_env(ENV_ID, n_envs=n_envs, seed=cfg.seed, env_kwargs=env_kwargs,
                        wrapper_class=env_wrapper(hp.get("env_wrapper")))  # fmt: skip
    norm = _normalize_kwargs(hp.get("normalize"))
    if norm is not None:
        venv = VecNormalize(venv, gamma=float(hp.get("gamma", 0.99)), **norm)
    Algo = algorithm_class(cfg.algo)
    action_shape = venv.action_space.shape
    assert action_shape is not None  # the env's Box
    kwargs = _algo_kwargs(cfg.algo, hp, action_shape[0])
    tb = str(out / "tensorboard") if tensorboard else None
    model = Algo(hp.get("policy", "MlpPolicy"), venv, seed=cfg.seed, verbose=verbose,
                 tensorboard_log=tb, device="cpu", **kwargs)  # fmt: skip
    t0 = time.perf_counter()
    model.learn(total_timesteps=cfg.timesteps, progress_bar=progress_bar)
    wall = time.perf_counter() - t0
    buf = io.BytesIO()
    model.save(buf)
    files = {"model.zip": buf.getvalue()}
    if isinstance(venv, VecNormalize):
        files["vecnormalize.pkl"] = pickle.dumps(venv)  # what VecNormalize.save writes
    record = {
        **asdict(cfg),
        "env_id": ENV_ID,
        "normalize": norm,
        "n_envs": n_envs,
        "wall_time_s": round(wall, 2),
        "steps_per_s": round(cfg.timesteps / wall, 1),
        "versions": {
            "halfcar_env": halfcar_env.__version__,
            "stable_baselines3": sb3.__version__,
            "torch": torch.__version__,
            "gymnasium": gym.__version__,
            "python": platform.python_version(),
        },
    }
    files["config.json"] = (json.dumps(record, indent=2, default=str) + "\n").encode()
    venv.close()
    return files


def env_wrapper(spec: Any) -> Any:
    """rl-zoo3's ``env_wrapper`` hyperparameter as a ``wrapper_class`` for ``make_vec_env``.

    Formats (rl-zoo3's): a dotted class name, a list of them, or list items
    ``{dotted.Class: {kwarg: value}}``; None means no wrapper.
    """
    if spec is None:
        return None
    from rl_zoo3.utils import get_wrapper_class

    try:
        return get_wrapper_class({"env_wrapper": spec})
    except (ImportError, AttributeError, ValueError, TypeError) as exc:
        raise ValueError(f"env_wrapper {spec!r} cannot be loaded: {type(exc).__name__}: {exc}") from None


def main(argv: Sequence[str] | None = None) -> int:
    """CLI entry point; returns the exit status."""
    ap = OneLineArgumentParser(
        prog="python -m baselines.train",
        description="Train a stable-baselines3 agent on HalfCarRoad-v0; saves model.zip, vecnormalize.pkl, config.json.",
    )
    ap.add_argument("--algo", required=True, choices=ALGOS)
    ap.add_argument("--timesteps", type=int_option("--timesteps", 1), default=None,
                    help="total env steps (default: n_timesteps of the YAML)")
    ap.add_argument("--seed", type=int_option("--seed", 0, MAX_SEED), default=0)
    ap.add_argument("--out", required=True, help="output directory (locked while training)")
    ap.add_argument("--overwrite", action="store_true", help="replace a model already in --out")
    ap.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                    help="env kwargs for gym.make('HalfCarRoad-v0', ...), values parsed as YAML")
    ap.add_argument("--hyperparams", default=None, help="rl-zoo3-style YAML (default: baselines/hyperparams/ALGO.yml)")
    ap.add_argument("--n-envs", type=int_option("--n-envs", 1, MAX_N_ENVS), default=None,
                    help="override n_envs of the YAML")
    ap.add_argument("--tensorboard", action="store_true", help="write TensorBoard logs to OUT/tensorboard")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    ap.add_argument("--verbose", type=int_option("--verbose", 0, 2), default=0, help="SB3 verbosity (0, 1, 2)")
    args = ap.parse_args(argv)
    try:
        hp, hp_file = load_hyperparams(args.algo, args.hyperparams)
        if args.n_envs is not None:
            hp["n_envs"] = args.n_envs
        timesteps = args.timesteps if args.timesteps is not None else int(float(hp.get("n_timesteps", 1e5)))
        cfg = TrainConfig(algo=args.algo, timesteps=timesteps, seed=args.seed,
                          env_kwargs=parse_env_kwargs(args.env_kwargs), hyperparams=hp,
                          hyperparams_file=hp_file)  # fmt: skip
        out = train(cfg, args.out, progress_bar=not args.no_progress, tensorboard=args.tensorboard,
                    verbose=args.verbose, overwrite=args.overwrite)  # fmt: skip
    except (ValueError, TypeError, KeyError, OutputDirectoryError, OutputLockedError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"saved {out / 'model.zip'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
