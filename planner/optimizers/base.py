"""The optimizer loop shared by every algorithm: ask/tell, budgets, counting, history.

An algorithm subclasses :class:`Optimizer` and writes its search as a generator
``_search(problem, rng)`` that ``yield``\\ s populations to evaluate and receives
their costs back::

    def _search(self, problem, rng):
        X = uniform(problem, self.pop_size, rng)
        F = yield X
        while True:
            V = ...
            FV = yield V
            ...
            self._end_iteration(F)       # one history row; F = costs of the kept population

The base class turns that generator into ``ask()``/``tell()``, so driving an
optimizer by hand and calling ``run()`` go through exactly the same code.  The
base class, not the algorithm, keeps the best point ever evaluated, counts
evaluations and enforces the budget *exactly*: when fewer evaluations remain
than the algorithm asks for, only the first rows are evaluated and the rest are
handed back as ``+inf`` (and the run stops).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Generator
from typing import Any

import numpy as np

from kernel.files import InputError
from planner.core.problem import Problem
from planner.core.result import History, Result
from planner.core.termination import as_termination

__all__ = ["Optimizer", "normalize_rng", "clip_to_bounds", "uniform_population", "initial_population"]


def normalize_rng(rng) -> tuple[np.random.Generator, int | None]:
    """``int | Generator | None`` -> (Generator, the integer seed or None)."""
    if isinstance(rng, np.random.Generator):
        return rng, None
    if rng is None:
        return np.random.default_rng(), None
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        if rng < 0:
            raise InputError(f"seed must be >= 0, got {rng}")
        return np.random.default_rng(int(rng)), int(rng)
    if isinstance(rng, np.random.SeedSequence):
        return np.random.default_rng(rng), None
    raise TypeError(f"rng must be an int, a numpy Generator or None, got {type(rng).__name__}")


def clip_to_bounds(X: np.ndarray, problem: Problem) -> np.ndarray:
    """Bound repair by projection onto the box."""
    return np.clip(X, problem.lb, problem.ub)


def uniform_population(problem: Problem, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points uniform in the problem's box, shape ``(n, n_var)``."""
    return problem.lb + rng.random((n, problem.n_var)) * problem.width


def initial_population(problem: Problem, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` starting points, shape ``(n, n_var)``: the problem's own ``initial_population(n, rng)``
    when it defines one (in the box; the 2D SE-line model draws smooth paths, :mod:`planner.paths.path2d`),
    else :func:`uniform_population`.  Every algorithm draws its starts and restarts here.
    """
    init = getattr(problem, "initial_population", None)
    if init is not None:
        return np.asarray(init(n, rng), dtype=float).reshape(n, problem.n_var)
    return uniform_population(problem, n, rng)


class Optimizer:
    """Base class: hyper-parameters in ``__init__``, run state from :meth:`setup`."""

    #: registry name, set by :func:`planner.optimizers.registry.register`
    name: str = "optimizer"

    # ------------------------------------------------------------------ public API
    def setup(self, problem: Problem, termination=None, rng=None) -> Optimizer:
        """Start a run; returns ``self`` for chaining."""
        self.problem = problem
        self.termination = as_termination(termination) if termination is not None else None
        self.rng, self.seed = normalize_rng(rng)
        self.n_evals = 0
        self.n_iter = 0
        self.best_x = None
        self.best_f = np.inf
        self.evals_to_best = 0
        self.iter_to_best = 0
        self._stall = 0
        self._best_at_last_iter = np.inf
        self._hist_evals: list[int] = []
        self._hist_best: list[float] = []
        self._hist_mean: list[float] = []
        self._t0 = time.perf_counter()
        self._gen: Generator[np.ndarray, Any, Any] = self._search(problem, self.rng)
        self._pending: np.ndarray | None = None
        self._n_asked = 0
        self._stop_reason: str | None = None
        self._started = False
        return self

    def ask(self) -> np.ndarray:
        """The next population to evaluate, shape ``(s, n_var)``.

        Under an evaluation budget ``s`` may be smaller than the algorithm asked
        for (only what the budget still allows).
        """
        if self._pending is not None:
            raise RuntimeError(f"{self.name}: ask() called twice without tell()")
        if self._stop_reason is not None:
            raise RuntimeError(f"{self.name}: the run has stopped ({self._stop_reason})")
        X = next(self._gen) if not self._started else self._gen.send(self._last_F)
        self._started = True
        X = np.asarray(X, dtype=float)
        if X.ndim != 2:
            X = np.atleast_2d(X)
        self._pending = X
        remaining = self._remaining_evals()
        self._n_asked = X.shape[0] if remaining is None else min(X.shape[0], remaining)
        if self._stop_reason is not None:  # an iteration limit was reached while advancing
            self._n_asked = 0
        return X[: self._n_asked]

    def tell(self, F) -> None:
        """Give the costs of the last :meth:`ask`, shape ``(s,)``."""
        if self._pending is None:
            raise RuntimeError(f"{self.name}: tell() called without ask()")
        F = np.asarray(F, dtype=float).reshape(-1)
        if F.size != self._n_asked:
            raise ValueError(f"{self.name}: expected {self._n_asked} costs, got {F.size}")
        total = F.sum()
        if total != total:  # a NaN somewhere (or inf - inf): NaN costs count as worst
            F = np.where(np.isnan(F), np.inf, F)
        X = self._pending
        if F.size:
            i = int(F.argmin())
            if F[i] < self.best_f or self.best_x is None:  # all-infinite costs still give a best
                self.best_f = float(F[i])
                self.best_x = X[i].copy()
                self.evals_to_best = self.n_evals + i + 1
                self.iter_to_best = self.n_iter + 1
        self.n_evals += F.size
        if F.size < X.shape[0]:  # budget cut the batch: the rest count as worst, never evaluated
            F = np.concatenate([F, np.full(X.shape[0] - F.size, np.inf)])
        self._last_F = F
        self._pending = None
        self._check_stop()

    @property
    def done(self) -> bool:
        return self._stop_reason is not None

    @property
    def stop_reason(self) -> str | None:
        return self._stop_reason

    def result(self) -> Result:
        """The result so far (valid at any time after the first tell)."""
        if self.best_x is None:
            raise RuntimeError(f"{self.name}: nothing has been evaluated yet")
        problem = self.problem
        h_evals, h_best, h_mean = self._hist_evals, self._hist_best, self._hist_mean
        if not h_evals or h_evals[-1] < self.n_evals:  # a last, partial iteration
            h_evals = h_evals + [self.n_evals]
            h_best = h_best + [self.best_f]
            h_mean = h_mean + [h_mean[-1] if h_mean else np.inf]
        terms = {}
        if (
            hasattr(problem, "_evaluate_terms")
            and type(problem)._evaluate_terms is not Problem._evaluate_terms
        ):
            terms = {k: float(v[0]) for k, v in problem.evaluate_terms(self.best_x[None, :]).items()}
        return Result(
            x=self.best_x.copy(),
            f=self.best_f,
            n_evals=self.n_evals,
            n_iter=self.n_iter,
            wall_time_s=time.perf_counter() - self._t0,
            seed=self.seed,
            stop_reason=self._stop_reason or "running",
            history=History(
                np.asarray(h_evals, dtype=int),
                np.asarray(h_best, dtype=float),
                np.asarray(h_mean, dtype=float),
            ),
            optimizer=self.name,
            problem=problem.name,
            terms=terms,
            evals_to_best=self.evals_to_best,
            iter_to_best=self.iter_to_best,
        )

    def run(
        self, problem: Problem, termination, rng=None, callback: Callable[[Optimizer], object] | None = None
    ) -> Result:
        """Run to termination; ``callback(self)`` after every tell (return True to stop)."""
        self.setup(problem, termination, rng)
        while not self.done:
            X = self.ask()
            self.tell(problem.evaluate(X) if X.shape[0] else np.empty(0))
            if callback is not None and callback(self) and not self.done:
                self._stop_reason = "callback"
        return self.result()

    # ------------------------------------------------------------ for algorithms
    def _search(self, problem: Problem, rng: np.random.Generator):  # pragma: no cover
        raise NotImplementedError
        yield

    def _end_iteration(self, F_pop) -> None:
        """Record one iteration: call once per iteration with the kept population's costs."""
        F_pop = np.asarray(F_pop, dtype=float)
        total = F_pop.sum()  # the mean's own sum (np.mean is a slow wrapper at swarm sizes)
        if not np.isfinite(total):
            finite = F_pop[np.isfinite(F_pop)]
            total = finite.sum() if finite.size else np.inf
            size = max(finite.size, 1)
        else:
            size = F_pop.size
        self.n_iter += 1
        self._hist_evals.append(self.n_evals)
        self._hist_best.append(self.best_f)
        self._hist_mean.append(float(total / size))
        tol = self.termination.stall_tol if self.termination is not None else 0.0
        if self.best_f < self._best_at_last_iter - tol:
            self._stall = 0
            self._best_at_last_iter = self.best_f
        else:
            self._stall += 1
        self._check_stop()

    def progress(self) -> float:
        """Fraction of the budget used, in [0, 1] (for schedules such as step decay).

        Taken from the tightest of the evaluation, iteration and time limits; an
        algorithm whose schedule needs a horizon uses this, so the same code runs
        under any budget.
        """
        term = self.termination
        if term is None:
            return 0.0
        fr = []
        if term.max_evals is not None:
            fr.append(self.n_evals / term.max_evals)
        if term.max_iter is not None:
            fr.append(self.n_iter / term.max_iter)
        if term.max_time_s is not None:
            fr.append((time.perf_counter() - self._t0) / term.max_time_s)
        return float(min(1.0, max(fr))) if fr else 0.0

    # --------------------------------------------------------------- internals
    def _remaining_evals(self) -> int | None:
        if self.termination is None or self.termination.max_evals is None:
            return None
        return max(0, self.termination.max_evals - self.n_evals)

    def _check_stop(self) -> None:
        if self._stop_reason is not None or self.termination is None:
            return
        self._stop_reason = self.termination.reason(
            self.n_evals, self.n_iter, time.perf_counter() - self._t0, self._stall, self.best_f
        )

    def __repr__(self) -> str:
        params = ", ".join(
            f"{k}={v!r}"
            for k, v in vars(self).items()
            if not k.startswith("_")
            and k
            not in {
                "problem",
                "termination",
                "rng",
                "seed",
                "n_evals",
                "n_iter",
                "best_x",
                "best_f",
                "evals_to_best",
                "iter_to_best",
            }
        )
        return f"{type(self).__name__}({params})"
