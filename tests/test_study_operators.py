"""nsga2_study.operators: the same results as pymoo's NSGA-II pieces they stand in for.

Each function against pymoo's own on populations built to hit every branch (ties in
crowding, infinite crowding, equal and mutually non-dominated objectives, infeasible
individuals), including the random draws a tie makes; then a whole study against one
run with pymoo's default operators.
"""

from __future__ import annotations

import copy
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

from nsga2_study.operators import StudyNSGA2, binary_tournament, decision_matrix, objectives
from nsga2_study.problem import StudySettings
from nsga2_study.study import CROSSOVER_PROB, MUTATION_PROB_VAR, StudyRun, make_algorithm, run_generations


def _population(seed: int, n: int, infeasible: float) -> Population:
    """n individuals on a coarse grid of objectives (so that ties and equal rows occur),
    crowding with ties and infinities, a share ``infeasible`` with CV > 0 (some equal)."""
    rng = np.random.default_rng(seed)
    pop = Population.new(X=rng.random((n, 6)))
    cv = np.where(rng.random(n) < infeasible, rng.integers(1, 4, n) * 0.5, 0.0)
    crowding = rng.choice([0.0, 0.5, 1.0, np.inf], n)
    pop.set(F=rng.integers(0, 3, (n, 3)).astype(float), CV=cv[:, None], crowding=crowding,
            rank=rng.integers(0, 3, n), n_gen=rng.integers(1, 4, n))  # fmt: skip
    return pop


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
def test_optimum_and_columns_are_pymoos(infeasible: float) -> None:
    pop = _population(3, 50, infeasible)
    np.testing.assert_array_equal(decision_matrix(pop), default_attr(pop))
    np.testing.assert_array_equal(objectives(pop), pop.get("F"))
    ours, theirs = StudyNSGA2(pop_size=50), NSGA2(pop_size=50)
    ours.pop, theirs.pop = pop, pop
    ours._set_optimum()
    theirs._set_optimum()
    assert [id(ind) for ind in ours.opt] == [id(ind) for ind in theirs.opt]
    assert len(ours.opt) >= 1


def test_a_study_equals_one_on_pymoos_default_operators() -> None:
    """20 generations of 40: the same populations, fronts and hypervolume rows as pymoo's
    NSGA2 with its default selection, duplicate check and optimum."""
    settings_ = StudySettings(pop_size=40, generations=20, seed=5)
    ours = StudyRun.fresh(settings_, hv_helper=False)
    theirs = StudyRun.fresh(settings_, hv_helper=False)
    plain = NSGA2(pop_size=settings_.pop_size, crossover=SBX(prob=CROSSOVER_PROB),
                  mutation=PM(prob=1.0, prob_var=MUTATION_PROB_VAR), eliminate_duplicates=True)  # fmt: skip
    plain.setup(theirs.problem, termination=("n_gen", settings_.generations), seed=settings_.seed,
                callback=copy.deepcopy(theirs.recorder), verbose=False)  # fmt: skip
    theirs.algorithm = plain
    assert type(ours.algorithm) is StudyNSGA2 and type(make_algorithm(settings_)) is StudyNSGA2
    run_generations(ours)
    run_generations(theirs)
    for key in ("X", "F"):
        np.testing.assert_array_equal(ours.algorithm.pop.get(key), theirs.algorithm.pop.get(key))
    for a, b in zip(ours.front(), theirs.front()):
        np.testing.assert_array_equal(a, b)
    assert ours.recorder.rows == theirs.recorder.rows
    assert ours.algorithm.random_state.bit_generator.state == theirs.algorithm.random_state.bit_generator.state
