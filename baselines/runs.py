"""Where a trained model's files are: ``baselines.train`` outputs and rl-zoo3 run folders.

Two layouts are read:

* ``baselines.train --out DIR``: ``DIR/model.zip``, ``DIR/vecnormalize.pkl``,
  ``DIR/config.json`` (PATH: ``DIR`` or ``DIR/model.zip``);
* ``python -m rl_zoo3.train`` (default ``--log-folder logs``):
  ``logs/ALGO/ENV_ID_N/ENV_ID.zip`` (and ``best_model.zip``) with the run's settings and
  statistics one level down, ``logs/ALGO/ENV_ID_N/ENV_ID/{config.yml, args.yml,
  vecnormalize.pkl}`` (PATH: the run folder or one of its zips).

A model trained with ``VecNormalize`` is refused when its statistics are missing: scoring
it on raw observations gives a number that means nothing, with no warning.
"""

from __future__ import annotations

import ast
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from halfcar_env import ENV_ID

__all__ = ["ALGOS", "TrainingRun", "algorithm_class", "locate_run", "read_zoo_yaml"]

#: The stable-baselines3 algorithms a model is trained with (``baselines.train``) and scored as
#: (``baselines.policies``).
ALGOS = ("ppo", "sac", "td3")


def algorithm_class(algo: str) -> Any:
    """stable-baselines3's class of ``algo`` (one of :data:`ALGOS`), imported on first use."""
    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}[algo]


@dataclass(frozen=True)
class TrainingRun:
    """The files and settings of one training run."""

    model: Path  # the SB3 zip
    statistics: Path | None  # vecnormalize.pkl (None: not normalised)
    config: dict[str, Any]  # algo, timesteps, seed, env_kwargs, normalize, env_wrapper, hyperparams
    layout: str  # "baselines.train" or "rl-zoo3"


class _ZooLoader(yaml.SafeLoader):
    """SafeLoader that reads rl-zoo3's ``!!python/object/apply:collections.OrderedDict`` as a dict."""


def _ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[str, Any]:
    pairs = loader.construct_sequence(node.value[0] if isinstance(node, yaml.SequenceNode) else node, deep=True)
    return {k: v for k, v in pairs}


_ZooLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)


def read_zoo_yaml(path: Path) -> dict[str, Any]:
    """One of rl-zoo3's ``config.yml`` / ``args.yml`` files as a plain dict."""
    data = yaml.load(path.read_text(encoding="utf-8"), Loader=_ZooLoader)  # noqa: S506 - a SafeLoader subclass
    if not isinstance(data, dict):
        raise ValueError(f"{path} is not an rl-zoo3 settings file")
    return data


def _normalize_flag(value: Any) -> bool:
    """Whether rl-zoo3's ``normalize`` hyperparameter switches observation normalisation on."""
    if isinstance(value, str):
        value = ast.literal_eval(value) if value.strip().startswith("{") else value.lower() == "true"
    if isinstance(value, dict):
        return bool(value.get("norm_obs", True))
    return bool(value)


def _zoo_run(algo: str, folder: Path, model: Path) -> TrainingRun:
    sub = folder / ENV_ID
    config_yml, args_yml = sub / "config.yml", sub / "args.yml"
    hp = read_zoo_yaml(config_yml) if config_yml.is_file() else {}
    args = read_zoo_yaml(args_yml) if args_yml.is_file() else {}
    if args.get("algo", algo) != algo:
        raise ValueError(f"{model} was trained with {args['algo']!r}, not {algo!r}")
    config = {"algo": algo, "timesteps": args.get("n_timesteps") or hp.get("n_timesteps"), "seed": args.get("seed"),
              "env_kwargs": args.get("env_kwargs") or {}, "normalize": _normalize_flag(hp.get("normalize", False)),
              "env_wrapper": hp.get("env_wrapper"), "hyperparams": hp}  # fmt: skip
    stats = sub / "vecnormalize.pkl"
    return TrainingRun(model, stats if stats.is_file() else None, config, "rl-zoo3")


def _train_run(algo: str, model: Path) -> TrainingRun:
    folder = model.parent
    config: dict[str, Any] = {}
    cfg_path = folder / "config.json"
    if cfg_path.is_file():
        try:
            config = json.loads(cfg_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"corrupt training config {cfg_path}: {exc}") from None
        if config.get("algo", algo) != algo:
            raise ValueError(f"{model} was trained with {config['algo']!r}, not {algo!r}")
        config["env_wrapper"] = (config.get("hyperparams") or {}).get("env_wrapper")
    stats = folder / "vecnormalize.pkl"
    return TrainingRun(model, stats if stats.is_file() else None, config, "baselines.train")


def locate_run(algo: str, path: str | Path) -> TrainingRun:
    """The training run at ``path`` (either layout); ValueError with what is missing."""
    p = Path(path)
    zoo_model = p / f"{ENV_ID}.zip"
    if p.is_dir():
        if (p / "model.zip").is_file():
            run = _train_run(algo, p / "model.zip")
        elif zoo_model.is_file():
            run = _zoo_run(algo, p, zoo_model)
        else:
            raise ValueError(f"no model in {p}: expected model.zip (baselines.train) or {ENV_ID}.zip (rl-zoo3)")
    elif p.is_file():
        zoo = (p.parent / ENV_ID / "config.yml").is_file() and not (p.parent / "config.json").is_file()
        run = _zoo_run(algo, p.parent, p) if zoo else _train_run(algo, p)
    else:
        raise ValueError(f"model file {p} does not exist")
    if run.config.get("normalize") and run.statistics is None:
        expected = run.model.parent / (ENV_ID if run.layout == "rl-zoo3" else "") / "vecnormalize.pkl"
        raise ValueError(f"{run.model} was trained with VecNormalize, but its statistics {expected} are missing: "
                         f"without them the policy sees unnormalised observations")  # fmt: skip
    return run
