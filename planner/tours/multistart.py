"""Multi-start local search: the discrete IBSO's local search alone, as a tour solver baseline.

Every evaluation is one start: a nearest-neighbour tour from a random city brought to a 2-opt +
Or-opt local optimum (for min-max MTSP that tour split optimally into routes and improved by the
min-max route search), exactly the starts the IBSO's beetles get.  It shows what the swarm's
moves add on top of its local search.  Registered as ``local-search``.
"""

from __future__ import annotations

from kernel.files import InputError
from planner.tours.base import TourSolver
from planner.tours.ibso_tsp import SPACE_DEFAULTS, make_space
from planner.tours.mtsp import giant_to_routes
from planner.tours.registry import register

__all__ = ["MultiStartLocalSearch"]


@register("local-search")
class MultiStartLocalSearch(TourSolver):
    """Independent local-search starts; the best one wins (options: the local search's)."""

    def __init__(self, **space_options):
        unknown = set(space_options) - set(SPACE_DEFAULTS)
        if unknown:
            raise InputError(
                f"unknown local-search option(s): {', '.join(sorted(unknown))}; "
                f"known: {', '.join(SPACE_DEFAULTS)}"
            )
        self.space_options = {**SPACE_DEFAULTS, **space_options}

    def _search(self, problem, rng):
        space = make_space(problem, **self.space_options)
        i = 0
        while not self.done:
            s = space.initial(rng, i)
            self.evaluated(space.key(s), space.value(s), lambda s=s: s)
            self.end_iteration(space.value(s))
            i += 1
        if problem.objective == "minmax":
            return self.best[0]
        return giant_to_routes(self.best[0], problem.n, problem.depot)
