"""Optimizers: IBSO and its baselines on one ask/tell interface."""

from planner.optimizers.base import (
    Optimizer,
    clip_to_bounds,
    initial_population,
    normalize_rng,
    uniform_population,
)
from planner.optimizers.registry import create, get, names, register

__all__ = [
    "Optimizer",
    "clip_to_bounds",
    "initial_population",
    "normalize_rng",
    "uniform_population",
    "create",
    "get",
    "names",
    "register",
]
