"""Leaderboard statistics against hand-computed cases: stratified bootstrap, profiles, P(improvement)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats

from baselines.stats import (
    iqm,
    performance_profile,
    probability_of_improvement,
    profile_ci,
    stratified_ci,
    stratified_replicates,
)


def test_iqm_is_the_mean_of_the_middle_half() -> None:
    x = np.array([0.0, 1.0, 2.0, 3.0, 100.0, -100.0, 1.5, 2.5])
    assert iqm(x) == pytest.approx(np.mean([1.0, 1.5, 2.0, 2.5]))


def test_stratified_bootstrap_keeps_every_stratum() -> None:
    """Two scenarios with constant but different values: every stratified replicate has the
    same mean, so the CI collapses to it; pooling the episodes would give a wide CI."""
    values = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    strata = ["a", "a", "a", "b", "b", "b"]
    reps = stratified_replicates(values, strata, n_boot=200)
    assert reps.shape == (200, 6)
    np.testing.assert_array_equal(np.sort(reps, axis=1)[:, :3], 0.0)  # three draws from "a" in every replicate
    assert stratified_ci(values, strata, statistic=np.mean) == (0.5, 0.5, 0.5)
    pooled = scipy.stats.bootstrap((values,), np.mean, n_resamples=2000, method="percentile",
                                   rng=np.random.default_rng(0)).confidence_interval  # fmt: skip
    assert pooled.high - pooled.low > 0.5


def test_training_seeds_are_resampled() -> None:
    """Seed 0 scores 0 everywhere, seed 1 scores 1: a replicate draws both seeds as the same
    one with probability 1/2, so the 95 % CI of the mean spans [0, 1]."""
    values = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 1.0, 1.0, 1.0]])
    point, lo, hi = stratified_ci(values, ["a", "a", "b", "b"], statistic=np.mean)
    assert (point, lo, hi) == (0.5, 0.0, 1.0)
    reps = stratified_replicates(values, ["a", "a", "b", "b"], n_boot=4000).mean(axis=1)
    np.testing.assert_allclose([np.mean(reps == 0.0), np.mean(reps == 0.5), np.mean(reps == 1.0)],
                               [0.25, 0.5, 0.25], atol=0.03)  # fmt: skip


def test_stratified_ci_is_reproducible_and_covers_the_point() -> None:
    rng = np.random.default_rng(1)
    values = rng.normal(1.0, 0.1, size=(3, 40))
    strata = np.repeat(["a", "b", "c", "d"], 10)
    a, b = stratified_ci(values, strata), stratified_ci(values, strata)
    assert a == b
    assert a[1] < a[0] < a[2]
    assert stratified_ci(np.ones(5), ["a"] * 5) == (1.0, 1.0, 1.0)


def test_performance_profile_counts_scores_below_tau() -> None:
    v = np.array([0.5, 0.7, 0.9, 1.1])
    np.testing.assert_allclose(performance_profile(v, [0.4, 0.5, 0.8, 1.0, 1.2]), [0.0, 0.0, 0.5, 0.75, 1.0])
    point, lo, hi = profile_ci(v, ["a", "a", "b", "b"], [0.8])
    assert point[0] == 0.5 and lo[0] <= 0.5 <= hi[0]


def test_probability_of_improvement_hand_computed() -> None:
    # one scenario: pairs (1,3) (1,0) (2,3) (2,0) -> X lower in 2 of 4
    assert probability_of_improvement([1.0, 2.0], [3.0, 0.0], ["a", "a"])[0] == pytest.approx(0.5)
    # ties count one half
    assert probability_of_improvement([1.0], [1.0], ["a"])[0] == pytest.approx(0.5)
    # two scenarios are averaged, not pooled: P_a = 1, P_b = 0.25
    x, y = [0.1, 0.2, 5.0, 6.0], [0.3, 0.4, 5.5, 4.0]
    assert probability_of_improvement(x, y, ["a", "a", "b", "b"])[0] == pytest.approx((1.0 + 0.25) / 2)
    # it is the Mann-Whitney U statistic over n m
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=7), rng.normal(size=7)
    u = scipy.stats.mannwhitneyu(b, a).statistic  # counts b > a, i.e. a < b
    assert probability_of_improvement(a, b, ["s"] * 7)[0] == pytest.approx(u / 49)


def test_probability_of_improvement_ci() -> None:
    x = np.array([[0.1, 0.2, 0.3, 0.4]])
    y = np.array([[1.0, 1.1, 1.2, 1.3], [1.0, 1.0, 1.0, 1.0]])  # two training seeds of Y
    p, lo, hi = probability_of_improvement(x, y, ["a", "a", "b", "b"])
    assert (p, lo, hi) == (1.0, 1.0, 1.0)  # X better on every pair in every replicate
    p, lo, hi = probability_of_improvement([0.0, 1.0, 0.0, 1.0], [0.5] * 4, ["a", "a", "b", "b"])
    assert p == 0.5 and lo < 0.5 < hi
