"""Beetle antennae search (BAS): one beetle, and a swarm of independent beetles.

Reference: Jiang, X. and Li, S. (2017). BAS: Beetle antennae search algorithm for
optimization problems. International Journal of Robotics and Control 1(1), 1-5.
arXiv:1710.10724.

Update rule (minimisation), for a beetle at ``x`` with step ``delta_t`` and
antenna length ``d_t``:

* random direction ``b = u / ||u||`` with ``u ~ U(-1, 1)^D``;
* antennae ``x_l = x + d_t b`` and ``x_r = x - d_t b`` (two evaluations);
* move ``x <- x - delta_t * sign(f(x_l) - f(x_r)) * b`` (towards the better
  antenna), projected onto the box, then evaluated so the best is tracked;
* decay: Jiang & Li use ``delta_t = eta * delta_{t-1}`` and
  ``d_t = 0.95 d_{t-1} + 0.01`` (absolute units).

[decide] With absolute units a beetle with ``delta_0 = 1``, ``eta = 0.95`` travels
at most 20 units in total and cannot cross a [-100, 100] box.  By default the step
is therefore a fraction of the box width decaying geometrically with the budget
progress, from ``step0`` to ``step_end`` (both relative to the width), with the
antenna length ``d_t = d_ratio * delta_t``.  The paper's absolute values are the
``preset="paper"`` (``step0 = 1``, ``d0 = 3``, ``eta = 0.95``, per-iteration decay).

Each iteration costs 3 evaluations per beetle (the position and its two antennae).
"""

from __future__ import annotations

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, clip_to_bounds, initial_population
from planner.optimizers.registry import register

__all__ = ["BAS", "BASSwarm", "random_directions", "bas_move", "BAS_PRESETS"]

#: named parameter sets; ``None`` is the relative default
BAS_PRESETS = {
    "relative": dict(relative=True, step0=0.2, step_end=1e-6, d_ratio=1.0),
    "paper": dict(relative=False, step0=1.0, d0=3.0, eta=0.95),
}


def random_directions(n: int, dim: int, rng: np.random.Generator) -> np.ndarray:
    """Unit directions ``u / ||u||``, ``u ~ U(-1, 1)^dim``; shape ``(n, dim)``."""
    U = rng.uniform(-1.0, 1.0, size=(n, dim))
    norm = np.sqrt(np.einsum("ij,ij->i", U, U))[:, None]
    return U / np.where(norm > 0, norm, 1.0)


def bas_move(X: np.ndarray, B: np.ndarray, f_left: np.ndarray, f_right: np.ndarray, step) -> np.ndarray:
    """The BAS position update ``X - step * sign(f_l - f_r) * B``.

    Parameters
    ----------
    X, B : ndarray, shape (n, dim)
        Positions and unit directions (left antenna at ``X + d B``).
    f_left, f_right : ndarray, shape (n,)
        Antenna costs.
    step : float or ndarray, shape (n, 1) or (dim,)
        Step length (absolute units).

    Returns
    -------
    ndarray, shape (n, dim)
        Unrepaired new positions.
    """
    with np.errstate(invalid="ignore"):
        s = np.sign(f_left - f_right)
    s[np.isnan(s)] = 0.0  # inf - inf: no information, stay
    return X - step * s[:, None] * B


class _BeetleBase(Optimizer):
    """Shared by :class:`BAS` and :class:`BASSwarm`: the schedule and the loop."""

    _n_beetles = 1

    def __init__(
        self,
        preset: str | None = None,
        relative: bool | None = None,
        step0: float | None = None,
        step_end: float | None = None,
        d_ratio: float | None = None,
        d0: float | None = None,
        eta: float | None = None,
    ):
        key = preset or "relative"
        if key not in BAS_PRESETS:
            raise InputError(f"{self.name}: unknown preset {preset!r}; known: {', '.join(BAS_PRESETS)}")
        p = dict(BAS_PRESETS[key])
        for k, v in (
            ("relative", relative),
            ("step0", step0),
            ("step_end", step_end),
            ("d_ratio", d_ratio),
            ("d0", d0),
            ("eta", eta),
        ):
            if v is not None:
                p[k] = v
        self.preset = key
        self.relative = bool(p["relative"])
        self.step0 = float(p["step0"])
        self.step_end = float(p.get("step_end", 1e-6))
        self.d_ratio = float(p.get("d_ratio", 1.0))
        self.d0 = float(p.get("d0", 3.0))
        self.eta = float(p.get("eta", 0.95))
        if self.step0 <= 0 or self.step_end <= 0 or self.d_ratio <= 0 or self.d0 <= 0:
            raise InputError(f"{self.name}: step0, step_end, d_ratio and d0 must be positive")
        if not 0 < self.eta <= 1:
            raise InputError(f"{self.name}: eta must be in (0, 1]")

    def _schedule(self, problem, t: int, state: dict) -> tuple[np.ndarray, np.ndarray]:
        """(step, antenna length) for iteration ``t``, each of shape ``(dim,)`` or scalar."""
        if self.relative:
            frac = self.step0 * (self.step_end / self.step0) ** self.progress()
            step = frac * problem.width
            return step, self.d_ratio * step
        if t > 0:  # Jiang & Li's absolute decay
            state["step"] *= self.eta
            state["d"] = 0.95 * state["d"] + 0.01
        return np.float64(state["step"]), np.float64(state["d"])

    def _search(self, problem, rng):
        # Each batch is [positions; left antennae; right antennae]: the antennae of the
        # next move do not depend on the cost of the position, so one batch per iteration.
        n, dim = self._n_beetles, problem.n_var
        X = initial_population(problem, n, rng)
        state = {"step": self.step0, "d": self.d0}
        t = 0
        while True:
            step, d = self._schedule(problem, t, state)
            B = random_directions(n, dim, rng)
            left = clip_to_bounds(X + d * B, problem)
            right = clip_to_bounds(X - d * B, problem)
            F = yield np.concatenate([X, left, right])
            if t > 0:
                self._end_iteration(F[:n])
            X = clip_to_bounds(bas_move(X, B, F[n : 2 * n], F[2 * n :], step), problem)
            t += 1


@register("bas")
class BAS(_BeetleBase):
    """Beetle antennae search with a single beetle (Jiang & Li 2017).

    Parameters
    ----------
    preset : {"relative", "paper"} or None
        ``None``/"relative": step relative to the box width, decaying with the
        budget; "paper": Jiang & Li's absolute ``step0 = 1``, ``d0 = 3``, ``eta = 0.95``.
    relative : bool, optional
        Override the preset's unit system.
    step0, step_end : float, optional
        Initial and final step (fractions of the box width when relative;
        ``step0`` absolute otherwise).
    d_ratio : float, optional
        Antenna length as a multiple of the step (relative mode).
    d0, eta : float, optional
        Initial antenna length and step decay factor (absolute mode).
    """


@register("bas-swarm")
class BASSwarm(_BeetleBase):
    """A swarm of ``pop_size`` independent BAS beetles, evaluated as arrays.

    The beetles do not communicate; the swarm only multiplies the samples.  All
    parameters as :class:`BAS`, plus ``pop_size``.
    """

    def __init__(self, pop_size: int = 10, **kwargs):
        super().__init__(**kwargs)
        if pop_size < 1:
            raise InputError("bas-swarm: pop_size must be >= 1")
        self.pop_size = int(pop_size)

    @property
    def _n_beetles(self) -> int:  # type: ignore[override]
        return self.pop_size
