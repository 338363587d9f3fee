"""Budgets and best-so-far bookkeeping shared by the permutation solvers.

One *evaluation* is one complete candidate solution measured (for IBSO a kicked and locally
optimized tour, for PSO and ACO one tour of the population), so budgets in evaluations compare
the solvers by solutions looked at; a time limit compares them by wall time.  Under an evaluation
budget the run is reproducible bit for bit; under a time limit it is not (the count of
evaluations depends on the machine).
"""
from __future__ import annotations

import time

__all__ = ["Budget", "Tracker"]


class Budget:
    """An exact evaluation budget and/or a wall-time limit.

    Parameters
    ----------
    evals : int, optional
    time_limit_s : float, optional
    """

    def __init__(self, evals: int | None = None, time_limit_s: float | None = None):
        if evals is None and time_limit_s is None:
            raise ValueError("give evals or time_limit_s")
        if evals is not None and evals < 1:
            raise ValueError(f"evals must be >= 1, got {evals}")
        if time_limit_s is not None and not time_limit_s > 0:
            raise ValueError(f"time_limit_s must be > 0, got {time_limit_s}")
        self.evals, self.time_limit_s = evals, time_limit_s
        self.n_evals = 0
        self.t0 = time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0

    def spend(self, k: int = 1) -> None:
        self.n_evals += k

    def remaining(self) -> int | None:
        """Evaluations left (None without an evaluation budget)."""
        return None if self.evals is None else max(0, self.evals - self.n_evals)

    def exhausted(self) -> bool:
        if self.evals is not None and self.n_evals >= self.evals:
            return True
        return self.time_limit_s is not None and self.elapsed() >= self.time_limit_s

    def progress(self) -> float:
        """Fraction of the budget used, in [0, 1] (the larger of evaluations and time)."""
        p = 0.0
        if self.evals is not None:
            p = self.n_evals / self.evals
        if self.time_limit_s is not None:
            p = max(p, self.elapsed() / self.time_limit_s)
        return min(1.0, p)

    def stop_reason(self) -> str:
        if self.evals is not None and self.n_evals >= self.evals:
            return "max_evals"
        return "time_limit"


class Tracker:
    """Best solution so far, when it was found, and a per-iteration history."""

    def __init__(self, budget: Budget):
        self.budget = budget
        self.best = None
        self.best_key = None
        self.n_iter = 0
        self.iter_to_best = 0
        self.evals_to_best = 0
        self.time_to_best_s = 0.0
        self.history = {"n_evals": [], "best": [], "mean": []}

    def offer(self, key, solution_factory) -> bool:
        """Keep ``solution_factory()`` if ``key`` beats the best; returns whether it did."""
        if self.best_key is None or key < self.best_key:
            self.best_key = key
            self.best = solution_factory()
            self.iter_to_best = self.n_iter
            self.evals_to_best = self.budget.n_evals
            self.time_to_best_s = self.budget.elapsed()
            return True
        return False

    def end_iteration(self, mean_value: float) -> None:
        self.n_iter += 1
        best = self.best_key[0] if isinstance(self.best_key, tuple) else self.best_key
        self.history["n_evals"].append(self.budget.n_evals)
        self.history["best"].append(float(best))
        self.history["mean"].append(float(mean_value))
