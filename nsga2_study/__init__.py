"""The paper's NSGA-II study on the half-car environment (Fossati & Miguel, section 5).

``python -m nsga2_study run --quick --out runs/quick`` runs the quick profile;
``python -m nsga2_study run --out runs/paper`` the paper's 200 x 3000. The pieces:

* :mod:`.problem`    the vectorised pymoo Problem over the env's design mode
* :mod:`.study`      NSGA-II with the paper's settings, the per-generation recorder
* :mod:`.operators`  pymoo's tournament, duplicate check and optimum, a population at a time
* :mod:`.checkpoint` atomic pickled checkpoints and resume checks
* :mod:`.report`, :mod:`.compare`, :mod:`.figures`  outputs beside the paper's Table 3
* :mod:`.run`        the command line
"""

from __future__ import annotations

from typing import Any

__all__ = ["EnvSettings", "HalfCarDesignProblem", "RunOptions", "StudySettings", "main", "run_study"]

_LAZY = {"EnvSettings": "problem", "HalfCarDesignProblem": "problem", "StudySettings": "problem",
         "RunOptions": "run", "main": "run", "run_study": "run"}  # fmt: skip


def __getattr__(name: str) -> Any:
    # Lazy: the archive's helper process imports nsga2_study.archive, which must not
    # pull in pymoo, numba and the core just to run NumPy and moocore.
    if name in _LAZY:
        from importlib import import_module

        return getattr(import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
