"""Baselines, learned policies and the benchmark leaderboard for ``HalfCarRoad-v0``.

* :mod:`baselines.controllers` -- the :class:`Controller` interface; passive,
  skyhook, groundhook and hybrid laws (active and semi-active), tuned gains;
* :mod:`baselines.discrete` -- the half car sampled at the control step (dLQR, MPC);
* :mod:`baselines.lqr` -- discrete LQR, preview LQR and the continuous reference;
* :mod:`baselines.mpc` -- preview MPC with force and travel constraints (OSQP);
* :mod:`baselines.tune` -- ``python -m baselines.tune``: the gains in ``tuned/*.yaml``;
* :mod:`baselines.policies` -- policy specs (``"skyhook"``, ``"ppo:PATH"``) -> controllers;
* :mod:`baselines.suites` -- versioned benchmark suites (``suites/*.yaml``);
* :mod:`baselines.evaluate` -- run episodes through the env and score them;
* :mod:`baselines.stats`, :mod:`baselines.report`, :mod:`baselines.plots` -- statistics
  (stratified bootstrap, profiles, probability of improvement), tables, figures;
* :mod:`baselines.leaderboard` -- ``python -m baselines.leaderboard``;
* :mod:`baselines.train` -- ``python -m baselines.train`` (stable-baselines3).

Controllers never simulate: every episode runs through the Gymnasium env.
"""

from __future__ import annotations

from .controllers import ControlContext, Controller, Groundhook, Hybrid, Passive, Skyhook
from .lqr import LQR, ContinuousLQR, LQRWeights, PreviewLQR, design_dlqr, design_lqr
from .mpc import MPC, MPCSettings

__all__ = [
    "LQR",
    "MPC",
    "ContinuousLQR",
    "MPCSettings",
    "ControlContext",
    "Controller",
    "Groundhook",
    "Hybrid",
    "LQRWeights",
    "Passive",
    "PreviewLQR",
    "Skyhook",
    "design_dlqr",
    "design_lqr",
]
