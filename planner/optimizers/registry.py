"""Name -> optimizer class, used by the commands, the benchmarks and the contract tests.

One mechanism, :class:`Registry`, serves two registries: the continuous optimizers here
(:data:`OPTIMIZERS`, the module-level :func:`register`, :func:`get`, :func:`create`,
:func:`names`) and the permutation (tour) solvers in :mod:`planner.tours.registry`.
"""

from __future__ import annotations

import importlib

from kernel.files import UnknownNameError

__all__ = ["Registry", "OPTIMIZERS", "register", "get", "create", "names"]


class Registry:
    """Name -> class, filled by the ``@register(name)`` decorator of modules loaded on first use.

    Parameters
    ----------
    package : str
        The package whose modules register classes.
    modules : tuple of str
        Those modules (imported on the first look-up).
    kind : str
        What the entries are, for error messages ("optimizer", "tour solver").
    """

    def __init__(self, package: str, modules: tuple[str, ...], kind: str = "optimizer"):
        self.package, self.modules, self.kind = package, modules, kind
        self._classes: dict[str, type] = {}
        self._loaded = False

    def register(self, name: str):
        """Class decorator: ``@register("pso")``."""

        def deco(cls):
            if name in self._classes and self._classes[name] is not cls:
                raise ValueError(f"{self.kind} {name!r} registered twice")
            cls.name = name
            self._classes[name] = cls
            return cls

        return deco

    def _load(self) -> None:
        if self._loaded:
            return
        for mod in self.modules:
            try:
                importlib.import_module(f"{self.package}.{mod}")
            except ModuleNotFoundError as exc:  # a module not written yet
                if exc.name != f"{self.package}.{mod}":
                    raise
        self._loaded = True

    def names(self) -> list[str]:
        """Registered names, sorted."""
        self._load()
        return sorted(self._classes)

    def get(self, name: str) -> type:
        self._load()
        try:
            return self._classes[name]
        except KeyError:
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}; known: {', '.join(sorted(self._classes))}"
            ) from None

    def create(self, name: str, **options):
        """An instance by registry name, with hyper-parameters."""
        return self.get(name)(**options)


#: the continuous optimizers (modules that register when imported, loaded on first use)
OPTIMIZERS = Registry(
    __package__, ("random_search", "ibso", "bas", "pso", "bee_colony", "ant_lion", "sooty_tern", "aco_r")
)
register = OPTIMIZERS.register
names = OPTIMIZERS.names
get = OPTIMIZERS.get
create = OPTIMIZERS.create
