"""Checkpoints of a running study: the whole pymoo algorithm, pickled, written atomically.

A checkpoint holds the ``NSGA2`` object after generation g: its population, its
``random_state`` (``numpy.random.Generator``, pymoo 0.6.2 draws every random number
from it, none from the global ``np.random``), the evaluation counter, the
termination, and the per-generation recorder (hypervolume history and archive) that
rides on it as its pymoo callback. The problem inside it carries no live Dask
client (see ``HalfCarDesignProblem.__getstate__``). Unpickling it and calling
``next()`` therefore continues *exactly* as the uninterrupted run would have: the
same random draws, the same survivors, a byte-identical ``front.csv``.

Files are replaced atomically (:func:`halfcar_env.util.io.atomic_write_bytes`: write a
temporary file in the same directory, fsync, ``os.replace``), so a run killed at any
moment - SIGKILL included - leaves either the previous or the new checkpoint.

Security: a checkpoint is a Python pickle. Loading one runs whatever code the file
asks for; load only checkpoints you wrote yourself or got from a trusted place.
"""

from __future__ import annotations

import json
import pickle
import platform
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from halfcar_env.util.io import atomic_write_bytes, atomic_write_text

from .problem import StudySettings

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_NAME",
    "STUDY_NAME",
    "Checkpoint",
    "CheckpointError",
    "SettingsMismatchError",
    "check_same_settings",
    "load_checkpoint",
    "read_study_file",
    "save_checkpoint",
    "write_study_file",
]

#: Bumped whenever the pickled layout changes incompatibly.
CHECKPOINT_FORMAT = 1
#: Keys of a checkpoint's payload (all required).
_PAYLOAD_KEYS = ("format", "settings", "generation", "versions", "algorithm")
CHECKPOINT_NAME = "checkpoint.pkl"
#: Human-readable settings of the study in a directory, written when it starts.
STUDY_NAME = "study.json"

# CLI spelling of every setting, for messages that tell the user what to change.
_OPTION = {
    "pop_size": "--pop-size",
    "generations": "--generations",
    "seed": "--seed",
    "road_classes": "--road-classes",
    "segment_length": "--segment-length",
    "road_seed": "--road-seed",
    "speed": "--speed",
    "dt": "--dt",
    "run_in": "--run-in",
}


class CheckpointError(RuntimeError):
    """A checkpoint or study file cannot be read or belongs to another format."""


class SettingsMismatchError(ValueError):
    """The command line's settings differ from those a directory's study was run with."""


@dataclass
class Checkpoint:
    """What :func:`load_checkpoint` returns."""

    settings: StudySettings
    generation: int  # completed generations
    algorithm: Any  # pymoo NSGA2, ready for next()
    versions: dict[str, str]


def _versions() -> dict[str, str]:
    import numpy
    import pymoo

    return {"python": platform.python_version(), "numpy": numpy.__version__, "pymoo": pymoo.__version__}


def save_checkpoint(path: str | Path, settings: StudySettings, algorithm: Any, generation: int) -> None:
    """Pickle ``algorithm`` (after ``generation`` completed generations) to ``path`` atomically."""
    payload = {
        "format": CHECKPOINT_FORMAT,
        "settings": settings.to_dict(),
        "generation": int(generation),
        "versions": _versions(),
        "algorithm": algorithm,
    }
    atomic_write_bytes(path, pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint written by :func:`save_checkpoint` (trusted files only: pickle).

    The payload's schema is checked key by key (format, settings with every field,
    generation, versions, an NSGA-II algorithm whose recorder agrees with the
    generation); any mismatch is one :class:`CheckpointError` line.
    """
    p = Path(path)
    try:
        with open(p, "rb") as f:
            payload = pickle.load(f)  # noqa: S301 - documented: trusted checkpoints only
    except FileNotFoundError:
        raise
    except Exception as exc:  # truncated, foreign or incompatible pickle
        raise CheckpointError(f"cannot read checkpoint {str(p)!r}: {type(exc).__name__}: {exc}") from None
    return _checked(payload, p)


def _checked(payload: Any, p: Path) -> Checkpoint:
    where = f"checkpoint {str(p)!r}"
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{str(p)!r} is not a format-{CHECKPOINT_FORMAT} nsga2_study checkpoint (found {found!r})")
    missing = sorted(set(_PAYLOAD_KEYS) - set(payload))
    if missing:
        raise CheckpointError(f"{where} lacks {', '.join(missing)}: it was not written by this version")
    try:
        settings = StudySettings.from_dict(payload["settings"], complete=True)
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{where} has invalid settings: {exc}") from None
    generation, versions, algorithm = payload["generation"], payload["versions"], payload["algorithm"]
    if isinstance(generation, bool) or not isinstance(generation, int) or generation < 0:
        raise CheckpointError(f"{where}: generation must be an int >= 0, got {generation!r}")
    if not isinstance(versions, dict) or not all(isinstance(v, str) for v in versions.values()):
        raise CheckpointError(f"{where}: versions must be a dict of version strings, got {versions!r}")
    ours = _versions()
    if versions.get("pymoo") != ours["pymoo"]:
        raise CheckpointError(f"{where} was written with pymoo {versions.get('pymoo')!r}, this is pymoo "
                              f"{ours['pymoo']}: a resume would not continue the same run")  # fmt: skip
    _check_algorithm(algorithm, generation, where)
    return Checkpoint(settings, generation, algorithm, dict(versions))


def _check_algorithm(algorithm: Any, generation: int, where: str) -> None:
    from pymoo.algorithms.moo.nsga2 import NSGA2

    from .study import GenerationRecorder

    if not isinstance(algorithm, NSGA2):
        raise CheckpointError(f"{where}: algorithm must be a pymoo NSGA2, got {type(algorithm).__name__}")
    recorder = getattr(algorithm, "callback", None)
    if not isinstance(recorder, GenerationRecorder):
        raise CheckpointError(f"{where}: the algorithm carries no generation recorder")
    if recorder.generations != generation:
        raise CheckpointError(f"{where}: generation {generation} but {recorder.generations} generations recorded")


def write_study_file(path: str | Path, settings: StudySettings, extra: dict[str, Any] | None = None) -> None:
    """Write ``study.json``: the settings a directory's study runs with (plus ``extra``)."""
    data = {"format": CHECKPOINT_FORMAT, "settings": settings.to_dict(), **(extra or {})}
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def read_study_file(path: str | Path) -> StudySettings:
    """Settings recorded in a ``study.json``."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
        return StudySettings.from_dict(data["settings"], complete=True)
    except FileNotFoundError:
        raise
    except Exception as exc:
        raise CheckpointError(f"cannot read study file {str(p)!r}: {type(exc).__name__}: {exc}") from None


def check_same_settings(saved: StudySettings, requested: StudySettings, where: str) -> None:
    """Raise :class:`SettingsMismatchError` naming every setting that differs."""
    diffs = saved.differences(requested)
    if diffs:
        items = "; ".join(
            f"{_OPTION.get(name, name)}: {where} has {old!r}, the command line asks for {new!r}"
            for name, old, new in diffs
        )
        raise SettingsMismatchError(
            f"cannot resume: the settings differ from the study in {where} ({items}). "
            f"Repeat the original settings to resume, or use another --out directory "
            f"(or --overwrite to discard that study)."
        )
