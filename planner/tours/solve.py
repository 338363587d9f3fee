"""One entry point for TSP and single-depot MTSP solving: :func:`solve`.

``solve(instance, "ibso" | "pso" | "aco", salesmen=m, objective="minsum" | "minmax", rng=seed,
time_limit_s=T or evals=N)`` returns a :class:`TourResult` with 0-based routes (depot excluded),
both objective values, and the search's bookkeeping (evaluations, iterations, when the best was
found, a per-iteration history).  ``m = 1`` is the TSP; min-sum MTSP runs on the transformed
graph of :func:`planner.tours.mtsp.transform`; min-max MTSP with IBSO on route sets.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from kernel.files import InputError

from planner.tours.baselines import aco_search, pso_search
from planner.tours.budget import Budget, Tracker
from planner.tours.ibso_tsp import IBSO_DEFAULTS, MinMaxSpace, TourSpace, ibso_search
from planner.tours.mtsp import giant_costs, giant_to_routes, transform
from planner.tours.tsplib import Instance
from planner.tours.validate import route_lengths, tour_lengths

__all__ = ["solve", "TourResult", "OPTIMIZERS", "repair_routes", "DEFAULT_EVALS"]

OPTIMIZERS = ("ibso", "pso", "aco")
DEFAULT_EVALS = 2000
MINMAX_STEP = (8, 2)


@dataclass(frozen=True)
class TourResult:
    """The outcome of one solver run.

    Attributes
    ----------
    routes : list of list of int
        0-based cities per salesman, depot excluded; for the TSP one route of the other cities.
    length, longest : int
        Min-sum (total) and min-max (longest route) values.
    value : int
        The objective's value (``length`` or ``longest``).
    history : dict
        Column lists ``n_evals``, ``best``, ``mean`` (one row per iteration).
    """

    instance: str
    optimizer: str
    salesmen: int
    objective: str
    depot: int
    routes: list
    route_lengths: list
    length: int
    longest: int
    value: int
    n_evals: int
    n_iter: int
    wall_time_s: float
    seed: int | None
    iter_to_best: int
    evals_to_best: int
    time_to_best_s: float
    stop_reason: str
    history: dict = field(repr=False)
    options: dict = field(default_factory=dict)

    @property
    def tour(self) -> np.ndarray:
        """The TSP tour as 0-based cities starting at the depot, shape (n,) (``salesmen == 1``)."""
        return np.array([self.depot] + [c for r in self.routes for c in r], dtype=np.intp)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["routes_1based"] = [[c + 1 for c in r] for r in self.routes]
        return d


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
        _, R, q = best
        routes[k] = [routes[R].pop(q)]
    return routes


def _normalize_rng(rng):
    if isinstance(rng, np.random.Generator):
        return rng, None
    if rng is None:
        return np.random.default_rng(), None
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng)), int(rng)
    raise TypeError(f"rng must be a non-negative int, a numpy Generator or None, got {rng!r}")


def solve(inst: Instance, optimizer: str = "ibso", salesmen: int = 1, objective: str = "minsum",
          rng=None, time_limit_s: float | None = None, evals: int | None = None,
          depot: int = 0, **hyper) -> TourResult:
    """Solve a TSP (``salesmen = 1``) or a single-depot MTSP.

    Parameters
    ----------
    inst : Instance
    optimizer : {"ibso", "pso", "aco"}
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
    **hyper
        Optimizer hyper-parameters (see :data:`planner.tours.ibso_tsp.IBSO_DEFAULTS`,
        :func:`pso_search`, :func:`aco_search`).

    Returns
    -------
    TourResult
    """
    if optimizer not in OPTIMIZERS:
        raise InputError(f"optimizer must be one of {', '.join(OPTIMIZERS)}, got {optimizer!r}")
    if objective not in ("minsum", "minmax"):
        raise InputError(f"objective must be minsum or minmax, got {objective!r}")
    n = inst.dimension
    if not 1 <= salesmen <= n - 1:
        raise InputError(f"salesmen must be in 1..{n - 1} for {inst.name} ({n} cities), got {salesmen}")
    if not 0 <= depot < n:
        raise InputError(f"depot must be in 0..{n - 1}, got {depot}")
    if salesmen == 1:
        objective = "minsum"
    gen, seed = _normalize_rng(rng)
    budget = Budget(DEFAULT_EVALS if evals is None and time_limit_s is None else evals,
                    time_limit_s)
    tracker = Tracker(budget)
    D = inst.weights
    options = dict(hyper)
    if optimizer == "ibso":
        space_keys = ("k_2opt", "k_or", "max_segment") + (("p_ruin",) if objective == "minmax"
                                                          else ())
        unknown = set(hyper) - set(IBSO_DEFAULTS) - set(space_keys)
        if unknown:
            raise InputError(f"unknown IBSO option(s): {', '.join(sorted(unknown))}")
        ls_opts = {k: hyper.pop(k) for k in space_keys if k in hyper}
        params = {**IBSO_DEFAULTS, **hyper}
        if objective == "minmax":
            # the move size counts re-inserted cities here (ruin and recreate), not segment length
            params["step0"] = hyper.get("step0", MINMAX_STEP[0])
            params["step_min"] = hyper.get("step_min", MINMAX_STEP[1])
            space = MinMaxSpace(D, salesmen, depot, **ls_opts)
            best = ibso_search(space, gen, budget, tracker, **params)
            routes = best[0]
        else:
            T = transform(D, salesmen, depot) if salesmen > 1 else D
            space = TourSpace(T, **ls_opts)
            params["step0"] = min(params["step0"], max(2, len(T) // 4))
            params["step_min"] = min(params["step_min"], params["step0"])
            best = ibso_search(space, gen, budget, tracker, **params)
            routes = giant_to_routes(best[0], n, depot)
    else:
        N = n + salesmen - 1
        T = transform(D, salesmen, depot) if salesmen > 1 else D
        if salesmen == 1:
            def cost(P):
                return tour_lengths(D, P)
        else:
            def cost(P):
                return giant_costs(D, P, n, salesmen, objective, depot)
        if optimizer == "pso":
            best = pso_search(cost, N, gen, budget, tracker, **hyper)
        else:
            best = aco_search(cost, T, gen, budget, tracker, **hyper)
        routes = giant_to_routes(best, n, depot)
    if any(not r for r in routes):
        routes = repair_routes(D, routes, depot)
    lens = route_lengths(D, routes, depot).tolist()
    length, longest = int(sum(lens)), int(max(lens))
    return TourResult(inst.name, optimizer, salesmen, objective, depot,
                      [[int(c) for c in r] for r in routes], [int(v) for v in lens], length,
                      longest, length if objective == "minsum" else longest, budget.n_evals,
                      tracker.n_iter, budget.elapsed(), seed, tracker.iter_to_best,
                      tracker.evals_to_best, tracker.time_to_best_s, budget.stop_reason(),
                      tracker.history, options)
