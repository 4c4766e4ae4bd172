"""Baselines, learned policies and the benchmark leaderboard for ``HalfCarRoad-v0``.

* :mod:`baselines.controllers` -- the :class:`Controller` interface; passive,
  skyhook, groundhook and hybrid laws (active and semi-active);
* :mod:`baselines.lqr` -- LQR and preview LQR on the linear half-car model;
* :mod:`baselines.policies` -- policy specs (``"skyhook"``, ``"ppo:PATH"``) -> controllers;
* :mod:`baselines.suites` -- versioned benchmark suites (``suites/*.yaml``);
* :mod:`baselines.evaluate` -- run episodes through the env and score them;
* :mod:`baselines.leaderboard` -- ``python -m baselines.leaderboard``;
* :mod:`baselines.train` -- ``python -m baselines.train`` (stable-baselines3).

Controllers never simulate: every episode runs through the Gymnasium env.
"""

from __future__ import annotations

from .controllers import ControlContext, Controller, Groundhook, Hybrid, Passive, Skyhook
from .lqr import LQR, LQRWeights, PreviewLQR, design_lqr

__all__ = [
    "LQR",
    "ControlContext",
    "Controller",
    "Groundhook",
    "Hybrid",
    "LQRWeights",
    "Passive",
    "PreviewLQR",
    "Skyhook",
    "design_lqr",
]
