"""Random search: uniform samples in the box.  The floor every optimizer must beat.

Reference: Brooks, S. H. (1958). A discussion of random methods for seeking maxima.
Operations Research 6(2), 244-251.
"""
from __future__ import annotations

from .base import Optimizer, uniform_population
from .registry import register


@register("random")
class RandomSearch(Optimizer):
    """Sample ``batch`` uniform points per iteration and keep the best.

    Parameters
    ----------
    batch : int
        Points per iteration.
    """

    def __init__(self, batch: int = 100):
        if batch < 1:
            raise ValueError("random: batch must be >= 1")
        self.batch = int(batch)

    def _search(self, problem, rng):
        while True:
            F = yield uniform_population(problem, self.batch, rng)
            self._end_iteration(F)
