"""pymoo's NSGA-II pieces that read a whole population, made whole-population fast.

pymoo keeps a population as a list of ``Individual`` objects, and its NSGA-II reads
them one attribute of one individual at a time: ``Population.get("X")`` calls
``hasattr`` and ``getattr`` on every individual (the duplicate check does so about ten
times a generation), the binary tournament reads four attributes of both contestants
per tournament in a Python loop, and ``has_feasible`` evaluates the ``FEAS`` property
twice per individual. At the paper's 200 x 3000 that was about a fifth of pymoo's own
work per generation (README, "Speed and memory").

The functions here give **the same results**, bit for bit and with the same draws from
``algorithm.random_state`` in the same order (tests/test_study_operators.py checks each
against pymoo's own and a whole study against pymoo's default operators):

* :func:`decision_matrix`: the duplicate elimination's ``pop.get("X")``, read straight
  from each individual's ``X``.
* :func:`binary_tournament`: pymoo's ``nsga2.binary_tournament`` (constraint violation
  first, then Pareto dominance, then crowding distance, a random pick on a tie) with
  its comparisons over all tournaments at once as arrays; only the ties' random picks
  stay a loop, in tournament order, so they draw what pymoo draws.
* :class:`StudyNSGA2`: pymoo's ``NSGA2`` whose ``_set_optimum`` (the first front after
  every generation) reads the constraint violations and ranks once per individual.

No new behaviour: an input these do not cover (a tournament type other than NSGA2's,
individuals without a crowding distance, an empty population) is handed to pymoo's own
function. A checkpoint of a study run before this module (pymoo's plain ``NSGA2``)
resumes on pymoo's operators, with the same numbers.
"""

from __future__ import annotations

from operator import attrgetter
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pymoo.algorithms.moo import nsga2
from pymoo.algorithms.moo.nsga2 import NSGA2

__all__ = ["StudyNSGA2", "binary_tournament", "data_column", "decision_matrix", "objectives"]

_X = attrgetter("X")
_F = attrgetter("F")


def decision_matrix(pop: Any) -> NDArray[np.float64]:
    """(n, n_var): the designs of ``pop``, as ``pop.get("X")`` (pymoo's duplicate elimination's default)."""
    return np.array(list(map(_X, pop)))


def objectives(pop: Any) -> NDArray[np.float64]:
    """(n, n_obj): the objectives of ``pop``, as ``pop.get("F")``."""
    return np.array(list(map(_F, pop)))


def data_column(pop: Any, key: str) -> list[Any]:
    """Each individual's ``data[key]`` (None where missing), as ``pop.get(key, to_numpy=False)``
    for a key that is not an ``Individual`` attribute (rank, crowding, n_gen)."""
    return [ind.data.get(key) for ind in pop]


def _violations(pop: Any) -> NDArray[np.float64]:
    """(n,): each individual's constraint violation ``CV[0]`` (pymoo's cached property)."""
    return np.array([ind.CV[0] for ind in pop], dtype=np.float64)


def _winner(a: NDArray[np.int64], b: NDArray[np.int64], a_wins: ArrayLike,
            b_wins: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:  # fmt: skip
    """(a where a wins, else b; whether either won): a tie is the second's False."""
    return np.where(a_wins, a, b), np.logical_or(a_wins, b_wins)


def binary_tournament(pop: Any, P: NDArray[np.int64], algorithm: Any, **kwargs: Any) -> NDArray[np.int64]:
    """pymoo's NSGA-II binary tournament (``pymoo.algorithms.moo.nsga2.binary_tournament``),
    its comparisons made over all tournaments at once.

    Tournament i between a = P[i, 0] and b = P[i, 1], as pymoo decides it:

    * either infeasible (CV > 0): the smaller CV wins;
    * else the one that Pareto-dominates the other wins;
    * else the larger crowding distance wins;
    * a tie at the deciding step: ``algorithm.random_state.choice([a, b])``, drawn in
      tournament order (the draws pymoo makes).
    """
    crowding = data_column(pop, "crowding")
    if P.ndim != 2 or P.shape[1] != 2 or algorithm.tournament_type != "comp_by_dom_and_crowding" \
            or not crowding or any(c is None for c in crowding):  # fmt: skip
        return nsga2.binary_tournament(pop, P, algorithm, **kwargs)  # pymoo's own (and its errors)
    a, b = P[:, 0], P[:, 1]
    cv = _violations(pop)
    f = objectives(pop)
    cd = np.array(crowding, dtype=np.float64)
    cv_a, cv_b = cv[a], cv[b]
    a_better = (f[a] < f[b]).any(axis=1)  # Dominator.get_relation: better somewhere, worse nowhere
    b_better = (f[b] < f[a]).any(axis=1)
    cv_win, cv_decided = _winner(a, b, cv_a < cv_b, cv_a > cv_b)
    dom_win, dom_decided = _winner(a, b, a_better & ~b_better, b_better & ~a_better)
    cd_win, cd_decided = _winner(a, b, cd[a] > cd[b], cd[a] < cd[b])
    infeasible = (cv_a > 0.0) | (cv_b > 0.0)
    winner = np.where(infeasible, cv_win, np.where(dom_decided, dom_win, cd_win))
    decided = np.where(infeasible, cv_decided, dom_decided | cd_decided)
    S = winner.astype(np.float64)
    random_state = algorithm.random_state
    for i in np.flatnonzero(~decided):  # ties, in order: one draw each, as pymoo's compare()
        S[i] = random_state.choice([a[i], b[i]])
    return S[:, None].astype(int, copy=False)


class StudyNSGA2(NSGA2):
    """pymoo's ``NSGA2``; its optimum (the first front) is read once per individual."""

    def _set_optimum(self, **kwargs: Any) -> None:
        pop = self.pop
        cv = _violations(pop)
        eps = np.array([ind.config.get("cv_eps", 0.0) for ind in pop], dtype=np.float64)
        if not np.any(cv <= eps):  # has_feasible(pop): no FEAS = CV <= cv_eps anywhere
            self.opt = pop[[np.argmin(cv)]]
        else:
            self.opt = pop[np.array(data_column(pop, "rank")) == 0]
