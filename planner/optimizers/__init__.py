"""Optimizers: IBSO and its baselines on one ask/tell interface."""
from .base import Optimizer, clip_to_bounds, initial_population, normalize_rng, uniform_population
from .registry import create, get, names, register

__all__ = ["Optimizer", "clip_to_bounds", "initial_population", "normalize_rng", "uniform_population",
           "create", "get", "names", "register"]
