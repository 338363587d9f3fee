"""A TSP / single-depot MTSP as a problem for the tour solvers, and their result type.

:class:`TourProblem` holds the distance matrix, the number of salesmen, the objective and the
depot; :class:`TourResult` is the core's :class:`planner.core.result.Result` (best ``x``, its
cost ``f``, evaluations, iterations, stop reason in the core's vocabulary, a
:class:`~planner.core.result.History`) with the routes and both objective values added.  ``x``
is the best solution as a transformed-graph tour (0-based, starting at the depot; ids
``n .. n+m-2`` are the depot copies that open routes 2..m, :func:`planner.tours.mtsp.routes_to_giant`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from kernel.files import InputError
from planner.core.result import Result
from planner.tours.mtsp import routes_to_giant

__all__ = ["TourProblem", "TourResult", "OBJECTIVES"]

OBJECTIVES = ("minsum", "minmax")


class TourProblem:
    """Visit every city of ``D`` once with ``salesmen`` closed routes from ``depot``.

    Parameters
    ----------
    D : ndarray of int, shape (n, n)
        Symmetric integer distances.
    salesmen : int
        ``1 <= m <= n - 1``; every salesman visits at least one city (``m = 1``: the TSP).
    objective : {"minsum", "minmax"}
        Total length or the longest route (ignored for the TSP).
    depot : int
        0-based depot.
    name : str
    """

    def __init__(self, D, salesmen: int = 1, objective: str = "minsum", depot: int = 0, name: str = "tour"):
        D = np.asarray(D)
        n = len(D)
        if D.ndim != 2 or D.shape != (n, n) or n < 2:
            raise InputError(f"{name}: the distance matrix must be square with >= 2 cities")
        if objective not in OBJECTIVES:
            raise InputError(f"objective must be minsum or minmax, got {objective!r}")
        if not 1 <= salesmen <= n - 1:
            raise InputError(f"salesmen must be in 1..{n - 1} for {name} ({n} cities), got {salesmen}")
        if not 0 <= depot < n:
            raise InputError(f"depot must be in 0..{n - 1}, got {depot}")
        self.D = D
        self.n = n
        self.salesmen = int(salesmen)
        self.objective = "minsum" if salesmen == 1 else objective
        self.depot = int(depot)
        self.name = name
        #: EUC_2D coordinates whose TSPLIB distances are ``D`` (set by :meth:`from_instance`), or
        #: None; the compiled local search computes distances from them
        self.euc2d_coords: np.ndarray | None = None

    @classmethod
    def from_instance(cls, inst, salesmen: int = 1, objective: str = "minsum", depot: int = 0) -> TourProblem:
        """From a TSPLIB :class:`~planner.tours.tsplib.Instance`."""
        p = cls(inst.weights, salesmen, objective, depot, name=inst.name)
        if inst.edge_weight_type == "EUC_2D" and inst.coords is not None:
            p.euc2d_coords = np.asarray(inst.coords, dtype=float)
        return p

    def route_lengths(self, routes) -> np.ndarray:
        from planner.tours.validate import route_lengths

        return route_lengths(self.D, routes, self.depot)

    def value(self, routes) -> int:
        """The objective of a route set."""
        lens = self.route_lengths(routes)
        return int(lens.sum() if self.objective == "minsum" else lens.max())


@dataclass(frozen=True)
class TourResult(Result):
    """A :class:`~planner.core.result.Result` of a tour solver, with its routes.

    Attributes (beyond the core's)
    ------------------------------
    routes : list of list of int
        0-based cities per salesman, depot excluded; for the TSP one route of the other cities.
    route_lengths : list of int
    length, longest : int
        Min-sum (total) and min-max (longest route) values; ``f`` is the objective's one.
    salesmen, objective, depot
        As in the :class:`TourProblem`.
    time_to_best_s : float
        Wall time when the best was first found.
    options : dict
        The solver's hyper-parameters as given.
    """

    routes: list = field(default_factory=list)
    route_lengths: list = field(default_factory=list)
    length: int = 0
    longest: int = 0
    salesmen: int = 1
    objective: str = "minsum"
    depot: int = 0
    time_to_best_s: float = 0.0
    options: dict = field(default_factory=dict)

    @property
    def value(self) -> int:
        """The objective's value (``length`` or ``longest``), an integer."""
        return self.length if self.objective == "minsum" else self.longest

    @property
    def instance(self) -> str:
        return self.problem

    @property
    def tour(self) -> np.ndarray:
        """The TSP tour as 0-based cities starting at the depot, shape (n,) (``salesmen == 1``)."""
        return np.array([self.depot] + [c for r in self.routes for c in r], dtype=np.intp)

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d["x"] = [int(v) for v in self.x]
        d.update(
            routes=self.routes,
            routes_1based=[[c + 1 for c in r] for r in self.routes],
            route_lengths=self.route_lengths,
            length=self.length,
            longest=self.longest,
            value=self.value,
            salesmen=self.salesmen,
            objective=self.objective,
            depot=self.depot,
            time_to_best_s=self.time_to_best_s,
            options=self.options,
        )
        return d


def giant_x(routes, n: int, depot: int) -> np.ndarray:
    """``x`` of a :class:`TourResult`: the route set as a transformed-graph tour."""
    return np.asarray(routes_to_giant(routes, n, depot), dtype=np.intp)
