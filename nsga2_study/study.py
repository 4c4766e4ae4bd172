"""Run the paper's NSGA-II study: algorithm, per-generation recorder, checkpointed loop.

Algorithm (section 5 and NOTES item 6): pymoo's ``NSGA2`` with population 200,
``SBX(prob=0.9)`` (crossover probability per mating) and
``PM(prob=1.0, prob_var=0.1)`` (each variable of each offspring mutated with
probability 0.1, as in Deb's NSGA-II). The paper gives no distribution indices, so
pymoo's defaults are used: SBX eta = 15, PM eta = 20; everything else (binary
tournament on rank and crowding, rank-and-crowding survival, duplicate elimination,
random initial sampling) is pymoo's NSGA2 default too, the tournament, the duplicate
check and the optimum computed a population at a time (:mod:`nsga2_study.operators`).

Hypervolume (``hypervolume.csv``): objectives are divided by those of
``halfcar_env.DEFAULT_DESIGN`` (the centre of the design box) on the same road, and
the reference point is (4, 4, 4) in those units: all 64 corners of the design box
evaluate inside it on the default road, so no sensible design is cut off. pymoo's
``HV`` indicator and moocore (its backend) compute it. Two columns:

* ``hv`` - HV of the archive: the non-dominated set of every design that has ever
  been on the population's first front (:mod:`nsga2_study.archive`). Points leave
  it only when dominated, so it never decreases.
* ``hv_population`` - HV of the current population's first front, the curve pymoo
  examples plot. NSGA-II's crowding truncation drops non-dominated points once the
  first front outgrows the population, so this one can dip slightly.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.callback import Callback
from pymoo.core.duplicate import DefaultDuplicateElimination
from pymoo.indicators.hv import HV
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM
from pymoo.operators.selection.tournament import TournamentSelection

import halfcar_env as hc

from .archive import HypervolumeArchive
from .operators import StudyNSGA2, binary_tournament, data_column, decision_matrix, objectives
from .problem import HalfCarDesignProblem, StudySettings, evaluate_chunk

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = [
    "CROSSOVER_PROB",
    "HV_REFERENCE",
    "MUTATION_PROB_VAR",
    "GenerationRecorder",
    "StudyRun",
    "make_algorithm",
    "objective_scale",
    "run_generations",
]

CROSSOVER_PROB = 0.9  # section 5, per mating
MUTATION_PROB_VAR = 0.1  # section 5, per variable (NOTES item 6)
#: Hypervolume reference point in units of the DEFAULT_DESIGN's objectives.
HV_REFERENCE = 4.0
#: ``hv_helper=None`` (auto) uses the helper process from this many generations on:
#: below it the archive is small and starting a process costs more than it saves.
HELPER_FROM = 500

HV_COLUMNS = (
    "generation", "evaluations", "hv", "hv_population", "n_population_front", "n_archive",
    "min_f1 [m/s^2]", "min_f2 [m]", "min_f3 [m]",
)  # fmt: skip


def make_algorithm(settings: StudySettings) -> NSGA2:
    """pymoo NSGA-II with the paper's probabilities and pymoo's default eta values.

    The selection, the duplicate check and the optimum are pymoo's defaults, read a
    whole population at a time (:mod:`nsga2_study.operators`: the same results, faster).
    """
    return StudyNSGA2(
        pop_size=settings.pop_size,
        selection=TournamentSelection(func_comp=binary_tournament),  # NSGA2's default tournament
        crossover=SBX(prob=CROSSOVER_PROB),  # eta: pymoo default (15)
        mutation=PM(prob=1.0, prob_var=MUTATION_PROB_VAR),  # eta: pymoo default (20)
        eliminate_duplicates=DefaultDuplicateElimination(func=decision_matrix),  # NSGA2's default (True)
    )


def objective_scale(settings: StudySettings) -> NDArray[np.float64]:
    """Objectives [f1, f2, f3] of DEFAULT_DESIGN on the study's road: the HV units."""
    return evaluate_chunk(np.array(hc.DEFAULT_DESIGN)[None, :], settings.env)[0]


class GenerationRecorder(Callback):
    """pymoo callback keeping one row of ``hypervolume.csv`` per generation.

    It lives inside the algorithm (``algorithm.callback``), so a checkpoint carries
    the history and the archive, and a resumed run appends to them seamlessly. Memory
    is the archive (about 2 x 10^4 points x 3 floats at the paper's scale) plus ~80
    bytes per generation; no population is copied (unlike ``save_history=True``).
    ``background`` computes the archive's hypervolume in a helper process
    (:class:`nsga2_study.archive.HypervolumeArchive`); the numbers are the same.
    """

    def __init__(self, scale: NDArray[np.float64], background: bool = False) -> None:
        super().__init__()
        self.scale = np.asarray(scale, dtype=np.float64).copy()
        self.indicator = HV(ref_point=np.full(3, HV_REFERENCE))
        self.archive = HypervolumeArchive(np.full(3, HV_REFERENCE), background)
        self.partial: list[tuple[Any, ...]] = []  # rows without the archive columns
        self.seconds = 0.0  # time spent here this session (benchmark split)

    def notify(self, algorithm: Any) -> None:
        t0 = time.perf_counter()
        gen = int(algorithm.n_iter)
        opt = algorithm.opt
        F = objectives(opt)
        # members of the first front created in this generation: the archive's news
        born = np.array(data_column(opt, "n_gen"))
        self.archive.add(gen, F[born == gen] / self.scale)
        hv_pop = float(self.indicator(F / self.scale))
        lo = F.min(axis=0)
        self.partial.append((gen, int(algorithm.evaluator.n_eval), hv_pop, int(len(F)),
                             float(lo[0]), float(lo[1]), float(lo[2])))  # fmt: skip
        self.seconds += time.perf_counter() - t0

    @property
    def generations(self) -> int:
        """Generations recorded."""
        return len(self.partial)

    @property
    def rows(self) -> list[tuple[Any, ...]]:
        """Complete rows in :data:`HV_COLUMNS` order (waits for the helper, if any)."""
        t0 = time.perf_counter()
        archive = self.archive.sync()
        self.seconds += time.perf_counter() - t0
        return [(g, ev, hv, hp, nf, na, a, b, c) for (g, ev, hp, nf, a, b, c), (hv, na) in zip(self.partial, archive)]

    @property
    def hv(self) -> float:
        """Latest archive hypervolume known without waiting (NaN before the first)."""
        return self.archive.latest()

    def close(self) -> None:
        """Stop the helper process, if any (results are kept)."""
        self.archive.sync()
        self.archive.close()


def _use_helper(hv_helper: bool | None, settings: StudySettings) -> bool:
    return settings.generations >= HELPER_FROM if hv_helper is None else bool(hv_helper)


@dataclass
class StudyRun:
    """A live study: its algorithm (fresh or resumed) and timing of this session."""

    settings: StudySettings
    algorithm: NSGA2
    start_generation: int = 0
    loop_seconds: float = 0.0
    checkpoint_seconds: float = 0.0
    checkpoints_written: int = 0
    timings: dict[str, float] = field(default_factory=dict)

    @classmethod
    def fresh(
        cls, settings: StudySettings, client: Client | None = None, n_chunks: int | None = None,
        hv_helper: bool | None = None,
    ) -> StudyRun:  # fmt: skip
        """Set up a new algorithm for ``settings`` (nothing evaluated yet).

        ``hv_helper`` computes the archive hypervolume in a helper process (None: for
        runs of at least :data:`HELPER_FROM` generations). The numbers are the same
        either way; at the paper's scale the helper saves ~20 % of the wall time.
        """
        problem = HalfCarDesignProblem(settings.env, client, n_chunks)
        algorithm = make_algorithm(settings)
        algorithm.setup(
            problem,
            termination=("n_gen", settings.generations),
            seed=settings.seed,  # -> algorithm.random_state = np.random.default_rng(seed)
            callback=GenerationRecorder(objective_scale(settings), background=_use_helper(hv_helper, settings)),
            verbose=False,
        )
        return cls(settings, algorithm)

    @classmethod
    def resumed(
        cls, settings: StudySettings, algorithm: NSGA2, generation: int,
        client: Client | None = None, n_chunks: int | None = None, hv_helper: bool | None = None,
    ) -> StudyRun:  # fmt: skip
        """Continue an unpickled algorithm; the client and the helper choice are set again."""
        algorithm.problem.attach(client, n_chunks)
        algorithm.callback.archive.background = _use_helper(hv_helper, settings)
        algorithm.callback.seconds = 0.0  # timings are per session
        return cls(settings, algorithm, start_generation=generation)

    @property
    def problem(self) -> HalfCarDesignProblem:
        return self.algorithm.problem

    @property
    def recorder(self) -> GenerationRecorder:
        return self.algorithm.callback

    @property
    def generation(self) -> int:
        """Completed generations."""
        return self.recorder.generations

    @property
    def finished(self) -> bool:
        return self.generation >= self.settings.generations

    def front(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Final (or current) non-dominated set (X, F), sorted by f1, then f2, f3."""
        opt = self.algorithm.opt
        X, F = np.asarray(opt.get("X"), dtype=np.float64), np.asarray(opt.get("F"), dtype=np.float64)
        order = np.lexsort((F[:, 2], F[:, 1], F[:, 0]))
        return X[order], F[order]


def run_generations(
    run: StudyRun,
    *,
    checkpoint: Any = None,
    checkpoint_every: int = 100,
    progress: Any = None,
) -> None:
    """Advance ``run`` to its last generation.

    ``checkpoint(run)`` is called after every ``checkpoint_every`` completed
    generations and after the last one; ``progress`` (a tqdm bar or None) is advanced
    once per generation with evaluations/s and the current hypervolume.
    """
    alg = run.algorithm
    problem = run.problem
    t_start = time.perf_counter()
    evals0 = alg.evaluator.n_eval
    last_postfix = 0.0
    while not run.finished and alg.has_next():
        alg.next()
        gen = run.generation
        if progress is not None:
            now = time.perf_counter()
            progress.update(1)
            if now - last_postfix > 0.25:  # formatting every generation is wasted work
                rate = (alg.evaluator.n_eval - evals0) / max(now - t_start, 1e-9)
                progress.set_postfix_str(f"{rate:,.0f} evals/s, hv {run.recorder.hv:.6f}", refresh=False)
                last_postfix = now
        if checkpoint is not None and (gen % checkpoint_every == 0 or run.finished):
            t0 = time.perf_counter()
            checkpoint(run)
            run.checkpoint_seconds += time.perf_counter() - t0
            run.checkpoints_written += 1
    run.recorder.close()  # waits for the helper: the loop's time includes the archive
    run.loop_seconds += time.perf_counter() - t_start
    if progress is not None and run.recorder.generations:
        rate = (alg.evaluator.n_eval - evals0) / max(run.loop_seconds, 1e-9)
        progress.set_postfix_str(f"{rate:,.0f} evals/s, hv {run.recorder.hv:.6f}", refresh=True)
    n = max(run.generation - run.start_generation, 1)
    run.timings = {
        "generations_run": float(run.generation - run.start_generation),
        "loop_seconds": run.loop_seconds,
        "evaluation_seconds": problem.eval_seconds,
        "recorder_seconds": run.recorder.seconds,
        "checkpoint_seconds": run.checkpoint_seconds,
        "ms_per_generation": 1e3 * run.loop_seconds / n,
        "evaluation_ms_per_generation": 1e3 * problem.eval_seconds / n,
        "recorder_ms_per_generation": 1e3 * run.recorder.seconds / n,
        "pymoo_ms_per_generation": 1e3 * (run.loop_seconds - problem.eval_seconds - run.recorder.seconds
                                          - run.checkpoint_seconds) / n,
        "helper_peak_rss_mb": run.recorder.archive.helper_peak_mb or 0.0,
    }  # fmt: skip
