"""Name -> optimizer class, used by the commands, the benchmarks and the contract tests."""
from __future__ import annotations

import importlib

from planner.optimizers.base import Optimizer

__all__ = ["register", "get", "create", "names"]

_REGISTRY: dict[str, type[Optimizer]] = {}

# Modules that register optimizers when imported (loaded on first use of the registry).
_MODULES = ("random_search", "ibso", "bas", "pso", "bee_colony", "ant_lion", "sooty_tern", "aco_r")
_loaded = False


def register(name: str):
    """Class decorator: ``@register("pso")``."""
    def deco(cls):
        if name in _REGISTRY and _REGISTRY[name] is not cls:
            raise ValueError(f"optimizer {name!r} registered twice")
        cls.name = name
        _REGISTRY[name] = cls
        return cls
    return deco


def _load() -> None:
    global _loaded
    if _loaded:
        return
    for mod in _MODULES:
        try:
            importlib.import_module(f"{__package__}.{mod}")
        except ModuleNotFoundError as exc:  # a module not written yet
            if exc.name != f"{__package__}.{mod}":
                raise
    _loaded = True


def names() -> list[str]:
    """Registered optimizer names, sorted."""
    _load()
    return sorted(_REGISTRY)


def get(name: str) -> type[Optimizer]:
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown optimizer {name!r}; known: {', '.join(sorted(_REGISTRY))}") from None


def create(name: str, **options) -> Optimizer:
    """An optimizer instance by registry name, with hyper-parameters."""
    return get(name)(**options)
