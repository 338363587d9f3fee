"""Termination criteria: evaluations, iterations, wall time and stall, composable.

A :class:`Termination` stops a run as soon as any of its set limits is reached.
Compare optimizers at equal *evaluation* budgets; iterations cost different
numbers of evaluations in different algorithms.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from kernel.files import InputError

__all__ = ["Termination", "as_termination"]


@dataclass(frozen=True)
class Termination:
    """Stop when any set limit is reached.

    Parameters
    ----------
    max_evals : int or None
        Exact cap on objective evaluations (never exceeded).
    max_iter : int or None
        Cap on completed iterations of the optimizer.
    max_time_s : float or None
        Wall-clock cap in seconds (runs stopped by time are not reproducible).
    stall_iter : int or None
        Stop after this many iterations without an improvement larger than
        ``stall_tol`` in the best cost.
    stall_tol : float
        Improvement that resets the stall counter.
    target : float or None
        Stop as soon as a cost ``<= target`` has been found.
    """

    max_evals: int | None = None
    max_iter: int | None = None
    max_time_s: float | None = None
    stall_iter: int | None = None
    stall_tol: float = 0.0
    target: float | None = None

    def __post_init__(self):
        for field, value in (
            ("max_evals", self.max_evals),
            ("max_iter", self.max_iter),
            ("stall_iter", self.stall_iter),
        ):
            if value is not None and (int(value) != value or value < 1):
                raise InputError(f"termination: {field} must be a positive integer, got {value!r}")
        if self.max_time_s is not None and not (np.isfinite(self.max_time_s) and self.max_time_s > 0):
            raise InputError(f"termination: max_time_s must be positive, got {self.max_time_s!r}")
        if self.stall_tol < 0:
            raise InputError("termination: stall_tol must be >= 0")
        if all(
            v is None for v in (self.max_evals, self.max_iter, self.max_time_s, self.stall_iter, self.target)
        ):
            raise ValueError(
                "termination: set at least one of max_evals, max_iter, max_time_s, stall_iter, target"
            )

    def __or__(self, other: Termination) -> Termination:
        """Combine two criteria: stop when either would stop (the tighter limit of each kind)."""

        def tight(a, b):
            if a is None:
                return b
            if b is None:
                return a
            return min(a, b)

        return replace(
            self,
            max_evals=tight(self.max_evals, other.max_evals),
            max_iter=tight(self.max_iter, other.max_iter),
            max_time_s=tight(self.max_time_s, other.max_time_s),
            stall_iter=tight(self.stall_iter, other.stall_iter),
            stall_tol=max(self.stall_tol, other.stall_tol),
            target=self.target
            if other.target is None
            else (other.target if self.target is None else max(self.target, other.target)),
        )

    def reason(self, n_evals: int, n_iter: int, elapsed_s: float, stall: int, best: float) -> str | None:
        """The stop reason, or ``None`` to go on."""
        if self.target is not None and best <= self.target:
            return "target"
        if self.max_evals is not None and n_evals >= self.max_evals:
            return "max_evals"
        if self.max_iter is not None and n_iter >= self.max_iter:
            return "max_iter"
        if self.max_time_s is not None and elapsed_s >= self.max_time_s:
            return "max_time"
        if self.stall_iter is not None and stall >= self.stall_iter:
            return "stall"
        return None


def as_termination(budget) -> Termination:
    """Normalise ``int`` (evaluations), ``dict`` or :class:`Termination` to a Termination."""
    if isinstance(budget, Termination):
        return budget
    if isinstance(budget, dict):
        return Termination(**budget)
    if isinstance(budget, (int, np.integer)) and not isinstance(budget, bool):
        return Termination(max_evals=int(budget))
    raise TypeError(f"termination: cannot make a termination from {budget!r}")
