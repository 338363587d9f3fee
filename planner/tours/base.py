"""The run loop shared by the tour solvers, on the core's termination, result and rng helper.

A tour solver subclasses :class:`TourSolver` and writes ``_search(problem, rng)``, which builds
solutions, reports every evaluated one through :meth:`TourSolver.evaluated` (or a population
through :meth:`TourSolver.evaluate_population`), closes each iteration with
:meth:`TourSolver.end_iteration`, and returns when :attr:`TourSolver.done`.  The base class
counts evaluations, keeps the best solution and when it was found, records the
:class:`~planner.core.result.History`, and asks the core's
:class:`~planner.core.termination.Termination` for the stop reason (``max_evals``, ``max_iter``,
``max_time``, ``stall``, ``target``; ``callback`` when the callback stops the run), exactly as
:class:`planner.optimizers.base.Optimizer` does.

One *evaluation* is one complete candidate solution measured (for IBSO a kicked and locally
re-optimized tour, for PSO and ACO one tour of the population).  An evaluation budget is spent
exactly and a seed reproduces the run bit for bit; under a time limit the count of evaluations
depends on the machine.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from planner.core.result import History
from planner.core.termination import Termination, as_termination
from planner.optimizers.base import normalize_rng
from planner.tours.problem import TourProblem, TourResult, giant_x

__all__ = ["TourSolver"]


class TourSolver:
    """Base class: hyper-parameters in ``__init__``; :meth:`run` solves one problem."""

    #: registry name, set by :func:`planner.tours.registry.register`
    name: str = "tour-solver"

    def run(
        self,
        problem: TourProblem,
        termination,
        rng=None,
        callback: Callable[[TourSolver], object] | None = None,
    ) -> TourResult:
        """Solve ``problem`` until ``termination`` (an ``int`` is an exact evaluation budget).

        ``callback(self)`` runs after every iteration; a true return value stops the run.
        """
        self.problem = problem
        self.termination: Termination = as_termination(termination)
        self.rng, self.seed = normalize_rng(rng)
        self.callback = callback
        self.n_evals = self.n_iter = 0
        self.best = None  # the best solution, in the solver's own form
        self.best_key = None  # its comparison key (a number, or a tuple for min-max)
        self.best_f = np.inf
        self.evals_to_best = self.iter_to_best = 0
        self.time_to_best_s = 0.0
        self._stall, self._best_at_last_iter = 0, np.inf
        self._hist: tuple[list, list, list] = ([], [], [])
        self._stop_reason: str | None = None
        self._t0 = time.perf_counter()
        routes = self._search(problem, self.rng)
        return self._result(routes)

    # ------------------------------------------------------------ for solvers
    @property
    def done(self) -> bool:
        """Whether the run must stop now (checked after every evaluation)."""
        if self._stop_reason is None:
            self._stop_reason = self.termination.reason(
                self.n_evals, self.n_iter, self.elapsed(), self._stall, self.best_f
            )
        return self._stop_reason is not None

    def elapsed(self) -> float:
        return time.perf_counter() - self._t0

    def remaining(self) -> int | None:
        """Evaluations left (None without an evaluation budget)."""
        cap = self.termination.max_evals
        return None if cap is None else max(0, cap - self.n_evals)

    def progress(self) -> float:
        """Fraction of the budget used, in [0, 1]: the tightest of evaluations, iterations, time."""
        term, fr = self.termination, [0.0]
        if term.max_evals is not None:
            fr.append(self.n_evals / term.max_evals)
        if term.max_iter is not None:
            fr.append(self.n_iter / term.max_iter)
        if term.max_time_s is not None:
            fr.append(self.elapsed() / term.max_time_s)
        return float(min(1.0, max(fr)))

    def evaluated(self, key, value: float, make_solution: Callable[[], object]) -> bool:
        """Count one evaluated solution; keep ``make_solution()`` if ``key`` beats the best."""
        self.n_evals += 1
        return self._offer(key, value, make_solution, self.n_evals)

    def evaluate_population(self, cost: Callable[[np.ndarray], np.ndarray], P: np.ndarray) -> np.ndarray:
        """Costs of as many rows of ``P`` as the budget allows (the rest +inf), counted and offered."""
        left = self.remaining()
        k = len(P) if left is None else min(len(P), left)
        F = np.full(len(P), np.inf)
        if k:
            F[:k] = cost(P[:k])
            i = int(np.argmin(F))
            self._offer(F[i], F[i], lambda: P[i].copy(), self.n_evals + i + 1)
            self.n_evals += k
        return F

    def end_iteration(self, mean_value: float) -> None:
        """One history row; ``mean_value`` is the mean objective of the kept population."""
        self.n_iter += 1
        self._hist[0].append(self.n_evals)
        self._hist[1].append(self.best_f)
        self._hist[2].append(float(mean_value))
        tol = self.termination.stall_tol
        if self.best_f < self._best_at_last_iter - tol:
            self._stall, self._best_at_last_iter = 0, self.best_f
        else:
            self._stall += 1
        if self.callback is not None and self._stop_reason is None and self.callback(self):
            self._stop_reason = "callback"

    def _search(self, problem: TourProblem, rng: np.random.Generator) -> list:  # pragma: no cover
        """Run until :attr:`done`; return the best solution's routes (0-based, depot excluded)."""
        raise NotImplementedError

    # --------------------------------------------------------------- internals
    def _offer(self, key, value, make_solution, evals_at) -> bool:
        if self.best_key is None or key < self.best_key:
            self.best_key, self.best_f = key, float(value)
            self.best = make_solution()
            self.iter_to_best, self.evals_to_best = self.n_iter, evals_at
            self.time_to_best_s = self.elapsed()
            return True
        return False

    def _result(self, routes) -> TourResult:
        from planner.tours.solve import repair_routes  # the baselines' best may leave a route empty

        p = self.problem
        if any(not r for r in routes):
            routes = repair_routes(p.D, routes, p.depot)
        routes = [[int(c) for c in r] for r in routes]
        lens = [int(v) for v in p.route_lengths(routes)]
        length, longest = int(sum(lens)), int(max(lens))
        h_evals, h_best, h_mean = (list(c) for c in self._hist)
        if not h_evals or h_evals[-1] < self.n_evals:  # a last, partial iteration
            h_evals.append(self.n_evals)
            h_best.append(self.best_f)
            h_mean.append(h_mean[-1] if h_mean else np.inf)
        self.done  # noqa: B018 - settle the stop reason
        value = length if p.objective == "minsum" else longest
        return TourResult(
            x=giant_x(routes, p.n, p.depot),
            f=float(value),
            n_evals=self.n_evals,
            n_iter=self.n_iter,
            wall_time_s=self.elapsed(),
            seed=self.seed,
            stop_reason=self._stop_reason or "running",
            history=History(
                np.asarray(h_evals, dtype=int),
                np.asarray(h_best, dtype=float),
                np.asarray(h_mean, dtype=float),
            ),
            optimizer=self.name,
            problem=p.name,
            evals_to_best=self.evals_to_best,
            iter_to_best=self.iter_to_best,
            routes=routes,
            route_lengths=lens,
            length=length,
            longest=longest,
            salesmen=p.salesmen,
            objective=p.objective,
            depot=p.depot,
            time_to_best_s=self.time_to_best_s,
            options=self.options(),
        )

    def options(self) -> dict:
        """The hyper-parameters (public attributes set in ``__init__``)."""
        return {k: v for k, v in vars(self).items() if not k.startswith("_") and k not in _RUN_STATE}

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v!r}' for k, v in self.options().items())})"


_RUN_STATE = {
    "problem",
    "termination",
    "rng",
    "seed",
    "callback",
    "n_evals",
    "n_iter",
    "best",
    "best_key",
    "best_f",
    "evals_to_best",
    "iter_to_best",
    "time_to_best_s",
}
