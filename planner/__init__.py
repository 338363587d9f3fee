"""planner: problems, encodings, B-splines, optimizers (IBSO and baselines), TSP/MTSP.

The one-call entry point is :func:`minimize`::

    from planner import minimize
    from planner.core.functions import get_function
    res = minimize(get_function("rastrigin").problem(30), "ibso", 80_000, rng=1)
"""

from __future__ import annotations

from planner.core.problem import FunctionProblem, Problem
from planner.core.result import History, Result
from planner.core.termination import Termination, as_termination
from planner.optimizers.base import Optimizer

__all__ = [
    "minimize",
    "Problem",
    "FunctionProblem",
    "Result",
    "History",
    "Termination",
    "as_termination",
    "Optimizer",
]

__version__ = "0.1.0"


def minimize(problem: Problem, optimizer="ibso", budget=None, rng=None, callback=None, **options) -> Result:
    """Minimise ``problem`` with ``optimizer`` under ``budget``.

    Parameters
    ----------
    problem : Problem
    optimizer : str or Optimizer
        A registry name (hyper-parameters from ``options``) or an instance.
    budget : int, dict or Termination
        An ``int`` is an exact evaluation budget.
    rng : int, numpy.random.Generator or None
        Same seed, same result.
    callback : callable, optional
        ``callback(optimizer)`` after every evaluated batch; return True to stop.
    """
    from planner.optimizers.registry import create

    if budget is None:
        raise ValueError("minimize: a budget is required (evaluations, or a Termination)")
    opt = create(optimizer, **options) if isinstance(optimizer, str) else optimizer
    if options and not isinstance(optimizer, str):
        raise ValueError("minimize: options are only accepted with an optimizer name")
    return opt.run(problem, as_termination(budget), rng=rng, callback=callback)
