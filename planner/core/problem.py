"""Problems: a box-bounded decision space and a vectorized cost.

A :class:`Problem` owns its bounds (float arrays, checked once at construction)
and evaluates a whole population at a time: ``evaluate(X)`` takes ``X`` of shape
``(S, n_var)`` and returns costs ``F`` of shape ``(S,)``.  Subclasses implement
``_evaluate``; problems with several named cost terms (path length, violation,
...) also implement ``_evaluate_terms``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from kernel.files import InputError

__all__ = ["Problem", "FunctionProblem"]


class Problem:
    """A minimisation problem over the box ``[lb, ub]``.

    Parameters
    ----------
    lb, ub : array_like, shape (n_var,)
        Finite lower and upper bounds with ``lb < ub`` element-wise.
    name : str
        A label used in results and reports.
    optimum : float or None
        Known optimal cost, when there is one (used for gaps, never by optimizers).
    """

    def __init__(self, lb, ub, name: str = "problem", optimum: float | None = None):
        lb = np.atleast_1d(np.asarray(lb, dtype=float))
        ub = np.atleast_1d(np.asarray(ub, dtype=float))
        if lb.ndim != 1 or lb.shape != ub.shape:
            raise ValueError(f"{name}: bounds lb and ub must be 1-D arrays of equal length")
        if lb.size == 0:
            raise ValueError(f"{name}: a problem needs at least one variable")
        if not (np.all(np.isfinite(lb)) and np.all(np.isfinite(ub))):
            raise InputError(f"{name}: bounds must be finite")
        if np.any(lb >= ub):
            raise InputError(f"{name}: every lower bound must be below its upper bound")
        self.lb = lb
        self.ub = ub
        self.lb.setflags(write=False)
        self.ub.setflags(write=False)
        self.name = name
        self.optimum = optimum

    @property
    def n_var(self) -> int:
        return self.lb.size

    @property
    def width(self) -> np.ndarray:
        return self.ub - self.lb

    def evaluate(self, X) -> np.ndarray:
        """Costs of a population.

        Parameters
        ----------
        X : array_like, shape (S, n_var)

        Returns
        -------
        F : ndarray, shape (S,)
        """
        X = np.asarray(X, dtype=float)
        if X.ndim == 1:
            X = X[None, :]
        if X.ndim != 2 or X.shape[1] != self.n_var:
            raise ValueError(f"{self.name}: expected X of shape (S, {self.n_var}), got {X.shape}")
        F = np.asarray(self._evaluate(X), dtype=float).reshape(X.shape[0])
        # NaN costs would poison every comparison an optimizer makes: treat as worst
        # (one sum finds them: it is NaN if any cost is, or if +inf meets -inf).
        total = F.sum()
        return np.where(np.isnan(F), np.inf, F) if total != total else F

    def evaluate_terms(self, X) -> dict[str, np.ndarray]:
        """Named cost terms of a population, each of shape ``(S,)``."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return self._evaluate_terms(X)

    def _evaluate(self, X: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _evaluate_terms(self, X: np.ndarray) -> dict[str, np.ndarray]:
        return {"cost": self._evaluate(X)}

    def decode(self, x: np.ndarray):
        """Map a decision vector to the problem's own object (a path, ...)."""
        return np.asarray(x, dtype=float)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, n_var={self.n_var})"


class FunctionProblem(Problem):
    """A problem given by a vectorized function ``f(X) -> F``."""

    def __init__(
        self,
        func: Callable[[np.ndarray], np.ndarray],
        lb,
        ub,
        name: str = "function",
        optimum: float | None = None,
    ):
        super().__init__(lb, ub, name=name, optimum=optimum)
        self.func = func

    def _evaluate(self, X: np.ndarray) -> np.ndarray:
        return self.func(X)
