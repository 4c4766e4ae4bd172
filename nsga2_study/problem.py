"""The paper's three-objective design problem as a vectorised pymoo ``Problem``.

Design space: the six physical design variables of eq. (19),
x = [k_s, c_s, k_f, c_f, k_r, c_r], inside the box of eqs. (25)-(30). pymoo's SBX and
polynomial mutation scale every perturbation by the variable's bound width
(xu - xl), so optimising in physical units behaves exactly like optimising in
[0, 1]^6 and keeps ``front.csv`` free of a back-transformation.

Objectives: f1 (RMS seat acceleration, m/s^2), f2 and f3 (RMS front and rear tire
deflection, m), eqs. (22)-(24), computed for a whole population at once by the
environment's design mode, ``env.unwrapped.evaluate(X)`` of
``gym.make("HalfCarRoad-v0", mode="design", ...)``. The env is built once per process
from the picklable :class:`EnvSettings`, so a Dask worker builds its own copy the
first time it receives a chunk and reuses it afterwards.
"""

from __future__ import annotations

import threading
import time
from dataclasses import asdict, dataclass, fields
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from pymoo.core.problem import Problem

import halfcar_env as hc
from halfcar_env import ENV_ID
from halfcar_env.params import DT_RANGE, SPEED_RANGE
from halfcar_env.road.iso8608 import SEGMENT_RANGE, check_classes
from halfcar_env.road.lead_in import check_run_in
from halfcar_env.util.distributed import chunked_map
from halfcar_env.util.validate import integer, real, seed

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = [
    "EnvSettings",
    "HalfCarDesignProblem",
    "StudySettings",
    "design_env",
    "evaluate_chunk",
]



@dataclass(frozen=True)
class EnvSettings:
    """What the design-mode environment needs: the road and the run (all picklable).

    ``road_classes`` and ``segment_length`` describe the road of section 4.3 (NOTES
    item 5: 100 m per class is the project's documented default), ``road_seed``
    fixes its realisation, ``speed`` [m/s] and ``dt`` [s] the simulation, ``run_in``
    [m] the distance driven before the objectives accumulate (0: the paper's start at
    rest; the env's design-mode option, issue 14).
    """

    road_classes: str = "ABC"
    segment_length: float = 100.0
    road_seed: int = 0
    speed: float = hc.PAPER_SPEED
    dt: float = 1e-3
    run_in: float = 0.0


#: Settings added after the checkpoint format was fixed, with the value every study
#: saved before them ran with (``run_in``: issue 14, the paper's start at rest).
ADDED_SETTINGS: dict[str, Any] = {"run_in": 0.0}


@dataclass(frozen=True)
class StudySettings:
    """Every setting that determines a study's results; ``--resume`` compares these.

    The defaults are the paper's (section 5): population 200, 3000 generations, the
    A->B->C road at 24.4 m/s. Operators are fixed in :mod:`nsga2_study.study`.
    """

    pop_size: int = 200
    generations: int = 3000
    seed: int = 1
    road_classes: str = "ABC"
    segment_length: float = 100.0
    road_seed: int = 0
    speed: float = hc.PAPER_SPEED
    dt: float = 1e-3
    run_in: float = 0.0  # [m] --run-in: driven before f1-f3 accumulate (0: the paper's start at rest)

    def __post_init__(self) -> None:
        integer("pop_size (NSGA-II needs parents to mate)", self.pop_size, low=4)
        integer("generations", self.generations, low=1)
        seed("seed", self.seed, optional=False)
        seed("road_seed", self.road_seed, optional=False)
        real("segment_length", self.segment_length, SEGMENT_RANGE)
        real("speed", self.speed, SPEED_RANGE)
        real("dt", self.dt, DT_RANGE)
        check_run_in(self.run_in)
        object.__setattr__(self, "road_classes", check_classes(self.road_classes))

    @property
    def env(self) -> EnvSettings:
        """The environment part of the settings."""
        return EnvSettings(self.road_classes, float(self.segment_length), int(self.road_seed),
                           float(self.speed), float(self.dt), float(self.run_in))  # fmt: skip

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (JSON-friendly) of every field."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, complete: bool = False) -> StudySettings:
        """Inverse of :meth:`to_dict`; unknown keys are an error, and with ``complete``
        missing ones too (a saved study never falls back to a default), except the
        settings added later (:data:`ADDED_SETTINGS`): a study saved before one
        existed ran with the value it names."""
        if not isinstance(data, dict):
            raise ValueError(f"study settings must be a dict, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ValueError(f"unknown study settings: {', '.join(sorted(map(str, unknown)))}")
        data = {**{k: v for k, v in ADDED_SETTINGS.items() if k not in data}, **data}
        missing = names - set(data)
        if complete and missing:
            raise ValueError(f"missing study settings: {', '.join(sorted(missing))}")
        return cls(**data)

    def differences(self, other: StudySettings) -> list[tuple[str, Any, Any]]:
        """(field, self's value, other's value) for every field that differs."""
        return [
            (f.name, getattr(self, f.name), getattr(other, f.name))
            for f in fields(self)
            if getattr(self, f.name) != getattr(other, f.name)
        ]


# ------------------------------------------------------------------ environment

_ENV_CACHE: dict[EnvSettings, Any] = {}
_ENV_LOCK = threading.Lock()


def design_env(settings: EnvSettings) -> Any:
    """The design-mode environment for ``settings``, built once per process.

    Returns the *unwrapped* ``HalfCarRoadEnv`` of ``gym.make(ENV_ID, mode="design",
    ...)``: its ``evaluate(X)`` maps physical designs (n, 6) to objectives (n, 3) and
    its ``road`` is the :class:`halfcar_env.Road` in use. Cached per process because
    building the road costs milliseconds and a worker sees thousands of chunks.
    """
    with _ENV_LOCK:
        env = _ENV_CACHE.get(settings)
        if env is None:
            import gymnasium as gym  # halfcar_env registered ENV_ID on import

            env = gym.make(
                ENV_ID,
                mode="design",
                road_classes=settings.road_classes,
                segment_length=settings.segment_length,
                speed=settings.speed,
                dt=settings.dt,
                road_seed=settings.road_seed,
                run_in=settings.run_in,
            ).unwrapped
            env.reset(seed=settings.road_seed)  # builds env.road (fixed by road_seed)
            _ENV_CACHE[settings] = env
        return env


def evaluate_chunk(X: NDArray[np.float64], settings: EnvSettings) -> NDArray[np.float64]:
    """Objectives (k, 3) of k designs through the env's batched design mode.

    Module-level so Dask can ship it to workers by reference; each row's result is
    independent of the others (one compiled lane per design), so any chunking of
    a population gives bit-identical objectives.
    """
    # pymoo's operators repair offspring onto the box, so X is inside eqs. (25)-(30)
    # and the env's bound check passes; no clipping that could desync X and F.
    return np.asarray(design_env(settings).evaluate(np.ascontiguousarray(X, dtype=np.float64)), dtype=np.float64)


# ----------------------------------------------------------------------- Problem


class HalfCarDesignProblem(Problem):
    """min [f1, f2, f3](x) over the box of eqs. (25)-(30), one env call per population.

    ``client`` (a ``distributed.Client``) spreads each population over the cluster in
    ``n_chunks`` pieces (default: one per worker thread); without it evaluation is
    in-process. The client is not pickled with the problem (checkpoints hold no live
    connections); :meth:`attach` sets it again after a resume.
    """

    def __init__(
        self,
        settings: EnvSettings,
        client: Client | None = None,
        n_chunks: int | None = None,
    ) -> None:
        super().__init__(
            n_var=6,
            n_obj=3,
            xl=np.array(hc.DESIGN_LOWER),
            xu=np.array(hc.DESIGN_UPPER),
            elementwise=False,
        )
        self.settings = settings
        self._client = client
        self._n_chunks = n_chunks
        self.reset_timing()

    def attach(self, client: Client | None, n_chunks: int | None = None) -> None:
        """Use ``client`` (or in-process evaluation for None) from now on."""
        self._client = client
        self._n_chunks = n_chunks

    def reset_timing(self) -> None:
        """Zero the evaluation counters (seconds, calls, designs)."""
        self.eval_seconds = 0.0
        self.eval_calls = 0
        self.eval_designs = 0

    def _evaluate(self, X: NDArray[np.float64], out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        t0 = time.perf_counter()
        out["F"] = chunked_map(evaluate_chunk, X, self.settings, client=self._client, n_chunks=self._n_chunks)
        self.eval_seconds += time.perf_counter() - t0
        self.eval_calls += 1
        self.eval_designs += len(X)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_client"] = None  # a live connection never goes into a checkpoint
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self.reset_timing()
