"""The outcome of one optimizer run (in the spirit of scipy's ``OptimizeResult``)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["History", "Result"]


@dataclass(frozen=True)
class History:
    """One row per completed iteration, as column arrays.

    When a budget stops a run inside an iteration, a last row records the final
    evaluation count and best (its ``mean`` repeats the previous row's).

    Attributes
    ----------
    n_evals : ndarray of int, shape (n_iter,)
        Evaluations used when the iteration ended.
    best : ndarray, shape (n_iter,)
        Best cost found so far.
    mean : ndarray, shape (n_iter,)
        Mean finite cost of the population the optimizer kept that iteration.
    """

    n_evals: np.ndarray
    best: np.ndarray
    mean: np.ndarray

    def to_dict(self) -> dict[str, list]:
        return {
            "n_evals": self.n_evals.astype(int).tolist(),
            "best": [_finite_or_none(v) for v in self.best],
            "mean": [_finite_or_none(v) for v in self.mean],
        }

    @classmethod
    def from_dict(cls, d: dict) -> History:
        nan = lambda seq: np.array([np.inf if v is None else v for v in seq], dtype=float)
        return cls(np.asarray(d["n_evals"], dtype=int), nan(d["best"]), nan(d["mean"]))

    def __len__(self) -> int:
        return self.n_evals.size


def _finite_or_none(v):
    v = float(v)
    return v if np.isfinite(v) else None


@dataclass(frozen=True)
class Result:
    """Best point and cost of a run, what it cost, and how it went.

    Attributes
    ----------
    x : ndarray, shape (n_var,)
        Best decision vector evaluated.
    f : float
        Its cost.
    n_evals, n_iter : int
        Objective evaluations and completed iterations.
    wall_time_s : float
        Wall-clock duration of the run.
    seed : int or None
        The integer seed the run was started from (``None`` when a Generator was passed).
    stop_reason : str
        ``max_evals``, ``max_iter``, ``max_time``, ``stall`` or ``target``.
    history : History
    optimizer, problem : str
        Names.
    terms : dict
        Named cost terms of ``x`` (filled by problems that have them).
    evals_to_best : int
        Evaluations used when the best was first found.
    """

    x: np.ndarray
    f: float
    n_evals: int
    n_iter: int
    wall_time_s: float
    seed: int | None
    stop_reason: str
    history: History
    optimizer: str = ""
    problem: str = ""
    terms: dict[str, float] = field(default_factory=dict)
    evals_to_best: int = 0
    iter_to_best: int = 0

    def to_dict(self) -> dict[str, Any]:
        return {
            "optimizer": self.optimizer,
            "problem": self.problem,
            "best": _finite_or_none(self.f),
            "x": np.asarray(self.x, dtype=float).tolist(),
            "n_evals": int(self.n_evals),
            "n_iter": int(self.n_iter),
            "wall_time_s": float(self.wall_time_s),
            "seed": self.seed,
            "stop_reason": self.stop_reason,
            "evals_to_best": int(self.evals_to_best),
            "iter_to_best": int(self.iter_to_best),
            "terms": {k: _finite_or_none(v) for k, v in self.terms.items()},
            "history": self.history.to_dict(),
        }
