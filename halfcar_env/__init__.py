"""halfcar-env: the 5-DOF half-car ride model of Fossati & Miguel on ISO 8608 roads.

The physics core (params, road/, model, kernels/, simulate, spectral, metrics)
imports no gymnasium; the Gymnasium layer (envs/) sits on top of it and registers
``HalfCarRoad-v0`` on import.
"""

from __future__ import annotations

from . import metrics
from .envs.registration import ENV_ID
from .metrics import EpisodeMetrics, mtvv, vdv
from .model import (
    actuator_matrix,
    damping_matrix,
    mass_matrix,
    natural_frequencies,
    road_forcing,
    state_space,
    stiffness_matrix,
)
from .params import (
    DEFAULT_DESIGN,
    DESIGN_LOWER,
    DESIGN_NAMES,
    DESIGN_UNITS,
    DESIGN_UPPER,
    PAPER_DESIGNS,
    PAPER_OBJECTIVES,
    VehicleParams,
    design_from_unit,
    design_to_unit,
)
from .road import DEFAULT_BAND, ISO8608_LIMITS, ROAD_CLASSES, Road, RoadInputs, SpeedProfile
from .simulate import PAPER_SPEED, SimulationResult, evaluate_designs, simulate
from .spectral import frequency_response, spectral_objectives

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_BAND",
    "EpisodeMetrics",
    "DEFAULT_DESIGN",
    "ENV_ID",
    "DESIGN_LOWER",
    "DESIGN_NAMES",
    "DESIGN_UNITS",
    "DESIGN_UPPER",
    "ISO8608_LIMITS",
    "PAPER_DESIGNS",
    "PAPER_OBJECTIVES",
    "PAPER_SPEED",
    "ROAD_CLASSES",
    "Road",
    "RoadInputs",
    "SimulationResult",
    "SpeedProfile",
    "VehicleParams",
    "actuator_matrix",
    "damping_matrix",
    "design_from_unit",
    "design_to_unit",
    "evaluate_designs",
    "frequency_response",
    "mass_matrix",
    "metrics",
    "mtvv",
    "vdv",
    "natural_frequencies",
    "road_forcing",
    "simulate",
    "spectral_objectives",
    "state_space",
    "stiffness_matrix",
]

from .envs.registration import register_envs

register_envs()
