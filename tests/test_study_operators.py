"""nsga2_study.operators: the same results as pymoo's NSGA-II pieces they stand in for.

Each function against pymoo's own on populations built to hit every branch (ties in
crowding, infinite and NaN values, -0.0, equal and mutually non-dominated objectives,
infeasible individuals, per-individual cv_eps, missing ranks), including the random
draws a tie makes; then a whole study against one run with pymoo's default operators,
and a study resumed from a checkpoint made with pymoo's plain NSGA2.
"""

from __future__ import annotations

import copy
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymoo.algorithms.moo import nsga2
from pymoo.algorithms.moo.nsga2 import NSGA2
from pymoo.core.duplicate import default_attr
from pymoo.core.population import Population
from pymoo.operators.crossover.sbx import SBX
from pymoo.operators.mutation.pm import PM

from nsga2_study.checkpoint import CHECKPOINT_NAME, load_checkpoint, save_checkpoint
from nsga2_study.operators import StudyNSGA2, binary_tournament, data_column, decision_matrix, objectives
from nsga2_study.problem import StudySettings
from nsga2_study.study import CROSSOVER_PROB, MUTATION_PROB_VAR, StudyRun, make_algorithm, run_generations

_ODD = np.array([np.nan, np.inf, -np.inf, -0.0])


def _population(seed: int, n: int, infeasible: float) -> Population:
    """n individuals on a coarse grid of objectives (so that ties and equal rows occur),
    a few NaN, +-inf and -0.0 among them; crowding with ties, infinities and NaN; a share
    ``infeasible`` with CV > 0 (some equal, a few NaN); cv_eps 0.5 for some individuals."""
    rng = np.random.default_rng(seed)
    pop = Population.new(X=rng.random((n, 6)))
    f = rng.integers(0, 3, (n, 3)).astype(float)
    odd = rng.random((n, 3)) < 0.05
    f[odd] = rng.choice(_ODD, odd.sum())
    cv = np.where(rng.random(n) < infeasible, rng.choice([0.5, 1.0, 1.5, np.nan, -0.0], n), 0.0)
    crowding = rng.choice([0.0, -0.0, 0.5, 1.0, np.inf, np.nan], n, p=[0.2, 0.1, 0.2, 0.2, 0.2, 0.1])
    pop.set(F=f, CV=cv[:, None], crowding=crowding, rank=rng.integers(0, 3, n), n_gen=rng.integers(1, 4, n))
    for ind in pop[rng.random(n) < 0.2]:
        ind.config = {**ind.config, "cv_eps": 0.5}
    return pop


def _on_plain_nsga2(run: StudyRun) -> StudyRun:
    """``run`` with its algorithm replaced by pymoo's plain NSGA2 (the study's settings,
    pymoo's default selection, duplicate check and optimum), set up as StudyRun.fresh does."""
    settings_ = run.settings
    plain = NSGA2(pop_size=settings_.pop_size, crossover=SBX(prob=CROSSOVER_PROB),
                  mutation=PM(prob=1.0, prob_var=MUTATION_PROB_VAR), eliminate_duplicates=True)  # fmt: skip
    plain.setup(run.problem, termination=("n_gen", settings_.generations), seed=settings_.seed,
                callback=copy.deepcopy(run.recorder), verbose=False)  # fmt: skip
    run.algorithm = plain
    return run


def _optima(pop: Population) -> tuple[list[int], list[int]]:
    """The individuals (by id) StudyNSGA2's and pymoo's NSGA2's _set_optimum pick from ``pop``."""
    ours, theirs = StudyNSGA2(pop_size=len(pop)), NSGA2(pop_size=len(pop))
    ours.pop = theirs.pop = pop
    ours._set_optimum()
    theirs._set_optimum()
    return [id(ind) for ind in ours.opt], [id(ind) for ind in theirs.opt]


def _algorithm(seed: int) -> SimpleNamespace:
    return SimpleNamespace(tournament_type="comp_by_dom_and_crowding", random_state=np.random.default_rng(seed))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 40), infeasible=st.sampled_from([0.0, 0.3, 1.0]))
def test_binary_tournament_is_pymoos(seed: int, n: int, infeasible: float) -> None:
    pop = _population(seed, n, infeasible)
    P = np.random.default_rng(seed + 1).integers(0, n, (3 * n, 2))
    ours, theirs = _algorithm(seed), _algorithm(seed)
    got = binary_tournament(pop, P, ours)
    want = nsga2.binary_tournament(pop, P, theirs)
    assert got.dtype == want.dtype and got.shape == want.shape == (3 * n, 1)
    np.testing.assert_array_equal(got, want)
    # the same draws, in the same order: the generators are left in the same state
    assert ours.random_state.bit_generator.state == theirs.random_state.bit_generator.state


def test_binary_tournament_hands_other_cases_to_pymoo() -> None:
    pop = _population(0, 10, 0.3)
    P = np.random.default_rng(1).integers(0, 10, (20, 2))
    ours, theirs = _algorithm(0), _algorithm(0)
    ours.tournament_type = theirs.tournament_type = "comp_by_rank_and_crowding"  # not NSGA2's
    np.testing.assert_array_equal(binary_tournament(pop, P, ours), nsga2.binary_tournament(pop, P, theirs))
    assert ours.random_state.bit_generator.state == theirs.random_state.bit_generator.state
    with pytest.raises(ValueError, match="Only implemented for binary tournament"):
        binary_tournament(pop, np.zeros((4, 3), dtype=int), _algorithm(0))


@pytest.mark.parametrize("infeasible", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("ranked", [True, False])
def test_optimum_and_columns_are_pymoos(infeasible: float, ranked: bool) -> None:
    pop = _population(3, 50, infeasible)
    if not ranked:  # some individuals without a rank: pymoo's get gives None for them
        for ind in pop[::3]:
            del ind.data["rank"]
    np.testing.assert_array_equal(decision_matrix(pop), default_attr(pop))
    np.testing.assert_array_equal(objectives(pop), pop.get("F"))
    assert data_column(pop, "rank") == list(pop.get("rank", to_numpy=False))
    ours, theirs = _optima(pop)
    assert ours == theirs
    assert len(ours) >= 1


def test_a_study_equals_one_on_pymoos_default_operators() -> None:
    """20 generations of 40: the same populations, fronts and hypervolume rows as pymoo's
    NSGA2 with its default selection, duplicate check and optimum."""
    settings_ = StudySettings(pop_size=40, generations=20, seed=5)
    ours = StudyRun.fresh(settings_, hv_helper=False)
    theirs = _on_plain_nsga2(StudyRun.fresh(settings_, hv_helper=False))
    assert type(ours.algorithm) is StudyNSGA2 and type(make_algorithm(settings_)) is StudyNSGA2
    run_generations(ours)
    run_generations(theirs)
    for key in ("X", "F"):
        np.testing.assert_array_equal(ours.algorithm.pop.get(key), theirs.algorithm.pop.get(key))
    for a, b in zip(ours.front(), theirs.front()):
        np.testing.assert_array_equal(a, b)
    assert ours.recorder.rows == theirs.recorder.rows
    assert ours.algorithm.random_state.bit_generator.state == theirs.algorithm.random_state.bit_generator.state


def test_a_checkpoint_of_pymoos_plain_nsga2_resumes_to_the_same_study(tmp_path: Path) -> None:
    """A study checkpointed by the code before nsga2_study.operators (pymoo's plain NSGA2)
    and resumed by this one gives the numbers of an uninterrupted run."""
    settings_ = StudySettings(pop_size=30, generations=16, seed=2)
    whole = StudyRun.fresh(settings_, hv_helper=False)
    run_generations(whole)
    first = _on_plain_nsga2(StudyRun.fresh(settings_, hv_helper=False))
    first.settings = StudySettings(pop_size=30, generations=8, seed=2)  # stop half-way
    run_generations(first)
    path = tmp_path / CHECKPOINT_NAME
    save_checkpoint(path, settings_, first.algorithm, first.generation)
    ck = load_checkpoint(path)
    assert type(ck.algorithm) is NSGA2 and ck.generation == 8
    resumed = StudyRun.resumed(settings_, ck.algorithm, ck.generation)
    run_generations(resumed)
    for a, b in zip(resumed.front(), whole.front()):
        np.testing.assert_array_equal(a, b)
    assert resumed.recorder.rows == whole.recorder.rows


@pytest.mark.parametrize("eps_somewhere", [True, False])
def test_optimum_counts_cv_eps_as_pymoo_does(eps_somewhere: bool) -> None:
    """Every CV > 0: the population is feasible only where an individual's cv_eps covers
    its CV (then the first front), else pymoo takes the smallest CV."""
    pop = _population(4, 30, 0.0)
    pop.set(CV=(0.5 + 0.5 * (np.arange(30) % 4))[:, None])
    for ind in pop:
        ind.config = {**ind.config, "cv_eps": 0.0}
    if eps_somewhere:
        pop[7].config = {**pop[7].config, "cv_eps": 0.5}  # CV 1.5 > 0.5: still infeasible
        pop[8].config = {**pop[8].config, "cv_eps": 0.5}  # CV 0.5 <= 0.5: feasible
    ours, theirs = _optima(pop)
    assert ours == theirs
    if eps_somewhere:  # the first front
        assert ours == [id(ind) for ind in pop if ind.data["rank"] == 0]
    else:  # the first individual with the smallest CV (0.5)
        assert ours == [id(pop[0])]
