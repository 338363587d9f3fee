"""Name -> tour solver class (the permutation counterpart of :mod:`planner.optimizers.registry`,
built on the same :class:`~planner.optimizers.registry.Registry`)."""

from __future__ import annotations

from planner.optimizers.registry import Registry

__all__ = ["TOUR_SOLVERS", "register", "get", "create", "names"]

TOUR_SOLVERS = Registry(__package__, ("ibso_tsp", "baselines", "multistart"), kind="tour solver")
register = TOUR_SOLVERS.register
names = TOUR_SOLVERS.names
get = TOUR_SOLVERS.get
create = TOUR_SOLVERS.create
