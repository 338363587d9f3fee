"""One entry point for TSP and single-depot MTSP solving: :func:`solve`.

``solve(instance, "ibso" | "pso" | "aco" | "local-search", salesmen=m, objective="minsum" |
"minmax", rng=seed, time_limit_s=T or evals=N)`` builds a
:class:`~planner.tours.problem.TourProblem` and a core
:class:`~planner.core.termination.Termination`, runs the registered tour solver
(:mod:`planner.tours.registry`) and returns its :class:`~planner.tours.problem.TourResult`
(0-based routes, depot excluded; both objective values; the core's bookkeeping).  ``m = 1`` is
the TSP; min-sum MTSP runs on the transformed graph of :func:`planner.tours.mtsp.transform`;
min-max MTSP with IBSO on route sets.
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.core.termination import Termination
from planner.tours.problem import TourProblem, TourResult
from planner.tours.registry import create, names
from planner.tours.tsplib import Instance

__all__ = ["solve", "TourResult", "repair_routes", "DEFAULT_EVALS"]

DEFAULT_EVALS = 2000


def repair_routes(D: np.ndarray, routes: list, depot: int = 0) -> list:
    """Give every empty route one city: the one whose removal from a route of >= 2 saves most."""
    routes = [list(r) for r in routes]
    for k in range(len(routes)):
        if routes[k]:
            continue
        best = None
        for R, r in enumerate(routes):
            if len(r) < 2:
                continue
            for q, u in enumerate(r):
                p = r[q - 1] if q else depot
                nx = r[q + 1] if q + 1 < len(r) else depot
                save = D[p, u] + D[u, nx] - D[p, nx] - 2 * D[depot, u]
                if best is None or save > best[0]:
                    best = (save, R, q)
        if best is None:
            raise InputError(f"repair_routes: no route has two cities to give route {k} one")
        _, R, q = best
        routes[k] = [routes[R].pop(q)]
    return routes


def solve(
    inst: Instance,
    optimizer: str = "ibso",
    salesmen: int = 1,
    objective: str = "minsum",
    rng=None,
    time_limit_s: float | None = None,
    evals: int | None = None,
    depot: int = 0,
    termination: Termination | None = None,
    callback=None,
    **hyper,
) -> TourResult:
    """Solve a TSP (``salesmen = 1``) or a single-depot MTSP.

    Parameters
    ----------
    inst : Instance
    optimizer : str
        A name of :func:`planner.tours.registry.names` (``ibso``, ``pso``, ``aco``,
        ``local-search``).
    salesmen : int
        ``1 <= m <= n - 1``; every salesman visits at least one city.
    objective : {"minsum", "minmax"}
        Ignored for the TSP.
    rng : int, numpy.random.Generator or None
        Same seed and an evaluation budget: the same result, bit for bit.
    time_limit_s, evals : float, int, optional
        Wall-time limit and/or exact evaluation budget (default ``DEFAULT_EVALS`` evaluations).
    depot : int
        0-based depot.
    termination : Termination, optional
        Instead of ``time_limit_s``/``evals`` (any of the core's criteria).
    callback : callable, optional
        ``callback(solver)`` after every iteration; a true value stops the run.
    **hyper
        Solver hyper-parameters (see :data:`planner.tours.ibso_tsp.IBSO_DEFAULTS`,
        :class:`~planner.tours.baselines.SwapPSO`, :class:`~planner.tours.baselines.MaxMinACO`).

    Returns
    -------
    TourResult
    """
    from kernel.limits import MAX_SOLVE_CITIES, check_limit

    check_limit(int(inst.dimension), MAX_SOLVE_CITIES, f"{inst.name}: DIMENSION", "cities")
    known = names()
    if optimizer not in known:
        raise InputError(f"optimizer must be one of {', '.join(known)}, got {optimizer!r}")
    problem = TourProblem.from_instance(inst, salesmen, objective, depot)
    if termination is None:
        termination = Termination(
            max_evals=DEFAULT_EVALS if evals is None and time_limit_s is None else evals,
            max_time_s=time_limit_s,
        )
    elif evals is not None or time_limit_s is not None:
        raise InputError("give termination or evals/time_limit_s, not both")
    return create(optimizer, **hyper).run(problem, termination, rng, callback)
