"""Random search: independent samples from the problem's start distribution (uniform in the box
unless the problem defines ``initial_population``).  The floor every optimizer must beat.

Reference: Brooks, S. H. (1958). A discussion of random methods for seeking maxima.
Operations Research 6(2), 244-251.
"""

from __future__ import annotations

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.registry import register


@register("random")
class RandomSearch(Optimizer):
    """Sample ``batch`` points per iteration (:func:`initial_population`) and keep the best.

    Parameters
    ----------
    batch : int
        Points per iteration.
    """

    def __init__(self, batch: int = 100):
        if batch < 1:
            raise InputError("random: batch must be >= 1")
        self.batch = int(batch)

    def _search(self, problem, rng):
        while True:
            F = yield initial_population(problem, self.batch, rng)
            self._end_iteration(F)
