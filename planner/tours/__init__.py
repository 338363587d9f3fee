"""TSP and single-depot MTSP: TSPLIB files, validation, a discrete IBSO and the paper's baselines.

Modules: ``tsplib`` (read/write TSPLIB TSP and TOUR files, exact integer distances), ``validate``
(tours and route sets, known optima, gaps), ``local_search`` (2-opt + Or-opt, neighbour lists),
``problem`` (:class:`TourProblem`, :class:`TourResult` - the core's ``Result``), ``base`` (the run
loop on the core's ``Termination``), ``registry`` (name -> solver), ``ibso_tsp`` (the discrete
IBSO), ``baselines`` (swap-sequence PSO, MAX-MIN ACO), ``multistart`` (local search alone),
``mtsp`` (transformed graph for min-sum, route search for min-max), ``solve`` (one entry point);
the command is :mod:`planner.commands.tour`.

    from planner.tours import read_tsp, solve
    res = solve(read_tsp("eil51.tsp"), "ibso", salesmen=5, objective="minmax", rng=1, time_limit_s=5)
"""

from __future__ import annotations

from planner.tours.problem import TourProblem, TourResult
from planner.tours.solve import solve
from planner.tours.tsplib import Instance, TsplibError, read_tour, read_tsp, write_tour, write_tsp
from planner.tours.validate import Validation, known_value, read_solution, validate_routes, validate_tour

__all__ = [
    "solve",
    "TourProblem",
    "TourResult",
    "Instance",
    "TsplibError",
    "read_tsp",
    "read_tour",
    "write_tsp",
    "write_tour",
    "Validation",
    "validate_routes",
    "validate_tour",
    "read_solution",
    "known_value",
]
