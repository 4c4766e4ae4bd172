"""Leaderboard statistics as rliable recommends (Agarwal et al. 2021), in NumPy and SciPy.

(``rliable`` itself does not import next to pandas 3.) Lower scores are better
throughout: a score is a ratio to the passive car on the same road.

* **IQM**: the interquartile mean, ``scipy.stats.trim_mean(x, 0.25)``.
* **Stratified bootstrap**: a policy's values form an array (training seeds x
  episodes); each bootstrap replicate draws the training seeds with replacement,
  then, within every scenario (stratum), that scenario's episodes with
  replacement, and takes the statistic of everything drawn. The scenarios are
  fixed by the suite, so they are not resampled: the CI is about the seeds, of the
  roads and of training. 95 % percentile intervals, fixed seed (reproducible).
* **Performance profile**: F(tau) = the fraction of a policy's episodes whose
  score is below tau (an empirical CDF: higher and further left is better).
* **Probability of improvement**: P(X < Y), per scenario the Mann-Whitney
  statistic U / (n m) over all pairs of X's and Y's episodes (ties count 1/2),
  averaged over the scenarios both policies ran; the bootstrap resamples the
  roads jointly (both policies drove the same roads) and each policy's training
  seeds independently.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.stats
from numpy.typing import ArrayLike, NDArray

__all__ = ["BOOT_SEED", "N_BOOT", "iqm", "performance_profile", "probability_of_improvement", "profile_ci",
           "stratified_ci", "stratified_replicates"]

BOOT_SEED = 20240605  # fixed: identical inputs give identical CIs
N_BOOT = 2000  # bootstrap replicates
CONFIDENCE = 0.95


def iqm(x: ArrayLike, axis: int = -1) -> NDArray[np.float64]:
    """Interquartile mean: the mean of the middle 50 % (``trim_mean(x, 0.25)``)."""
    return scipy.stats.trim_mean(np.asarray(x, dtype=np.float64), 0.25, axis=axis)


def _as_groups(values: ArrayLike) -> NDArray[np.float64]:
    v = np.asarray(values, dtype=np.float64)
    return v[None, :] if v.ndim == 1 else v


def _road_indices(strata: ArrayLike, n_boot: int, rng: np.random.Generator) -> NDArray[np.intp]:
    """(n_boot, n_episodes): each replicate's episodes, drawn within their stratum."""
    s = np.asarray(strata)
    idx = np.empty((n_boot, s.size), dtype=np.intp)
    for label in dict.fromkeys(s.tolist()):  # first-seen order: reproducible
        members = np.flatnonzero(s == label)
        idx[:, members] = members[rng.integers(0, members.size, size=(n_boot, members.size))]
    return idx


def stratified_replicates(values: ArrayLike, strata: ArrayLike, n_boot: int = N_BOOT,
                          seed: int = BOOT_SEED) -> NDArray[np.float64]:  # fmt: skip
    """(n_boot, n_groups * n_episodes): the resampled values of every replicate.

    ``values`` is (n_episodes,) or (n_groups, n_episodes) -- groups are training
    seeds, drawn with replacement first; ``strata`` (n_episodes,) labels each
    episode's scenario.
    """
    v = _as_groups(values)
    rng = np.random.default_rng(seed)
    g = rng.integers(0, v.shape[0], size=(n_boot, v.shape[0]))
    idx = _road_indices(strata, n_boot, rng)
    return v[g[:, :, None], idx[:, None, :]].reshape(n_boot, -1)


def _interval(point: float, reps: NDArray[np.float64]) -> tuple[float, float, float]:
    lo, hi = np.percentile(reps, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)])
    return float(point), float(min(lo, point)), float(max(hi, point))


def stratified_ci(values: ArrayLike, strata: ArrayLike, statistic: Callable[..., NDArray] = iqm,
                  n_boot: int = N_BOOT, seed: int = BOOT_SEED) -> tuple[float, float, float]:  # fmt: skip
    """(statistic, 95 % CI low, high) by the stratified (two-level) bootstrap."""
    v = _as_groups(values)
    point = float(statistic(v.ravel()))
    if v.size < 2 or np.ptp(v) == 0.0:
        return point, point, point  # a bootstrap of a constant sample is degenerate
    return _interval(point, statistic(stratified_replicates(v, strata, n_boot, seed), axis=1))


def performance_profile(values: ArrayLike, taus: ArrayLike) -> NDArray[np.float64]:
    """F(tau): the fraction of ``values`` (any shape) strictly below each tau."""
    v = np.sort(np.asarray(values, dtype=np.float64).ravel())
    return np.searchsorted(v, np.asarray(taus, dtype=np.float64), side="left") / v.size


def profile_ci(values: ArrayLike, strata: ArrayLike, taus: ArrayLike, n_boot: int = 500,
               seed: int = BOOT_SEED) -> tuple[NDArray, NDArray, NDArray]:  # fmt: skip
    """The profile and its pointwise 95 % stratified-bootstrap band, each (n_taus,)."""
    t = np.asarray(taus, dtype=np.float64)
    reps = np.sort(stratified_replicates(values, strata, n_boot, seed), axis=1)
    frac = np.stack([np.searchsorted(r, t, side="left") for r in reps]) / reps.shape[1]
    lo, hi = np.percentile(frac, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)], axis=0)
    return performance_profile(values, t), lo, hi


def _p_less(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
    """U / (n m) over the last axis pairs: P(x < y) + P(x = y) / 2, batched over leading axes."""
    a, b = x[..., :, None], y[..., None, :]
    return np.mean((a < b) + 0.5 * (a == b), axis=(-2, -1))


def probability_of_improvement(x: ArrayLike, y: ArrayLike, strata: ArrayLike, n_boot: int = 1000,
                               seed: int = BOOT_SEED) -> tuple[float, float, float]:  # fmt: skip
    """P(X < Y) averaged over strata, with its 95 % bootstrap CI.

    ``x`` (n_groups_x, n_episodes) and ``y`` (n_groups_y, n_episodes) hold the two
    policies' values on the same episodes (same order); ``strata`` their scenarios.
    """
    X, Y, s = _as_groups(x), _as_groups(y), np.asarray(strata)
    labels = list(dict.fromkeys(s.tolist()))
    cols = [np.flatnonzero(s == lab) for lab in labels]
    point = float(np.mean([_p_less(X[:, c].ravel(), Y[:, c].ravel()) for c in cols]))
    rng = np.random.default_rng(seed)
    gx = rng.integers(0, X.shape[0], size=(n_boot, X.shape[0]))
    gy = rng.integers(0, Y.shape[0], size=(n_boot, Y.shape[0]))
    idx = _road_indices(s, n_boot, rng)
    per = []
    for c in cols:
        ix = idx[:, c]  # the same roads for both policies
        xs = X[gx[:, :, None], ix[:, None, :]].reshape(n_boot, -1)
        ys = Y[gy[:, :, None], ix[:, None, :]].reshape(n_boot, -1)
        per.append(_p_less(xs, ys))
    return _interval(point, np.mean(per, axis=0))
