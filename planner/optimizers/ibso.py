"""IBSO: improved beetle swarm optimization, as the paper describes it and as a DE/bee-colony hybrid.

Reference: Lyu, L., Mo, Y., Yue, C., Hong, X. An improved beetle swarm optimization
algorithm for path planning. Journal of Intelligent & Fuzzy Systems (DOI
10.3233/JIFS-224163); built on beetle antennae search (Jiang, X. & Li, S. (2017),
BAS: Beetle antennae search algorithm for optimization problems, arXiv:1710.10724),
Mantegna Levy flights, and the employed/onlooker bees of the artificial bee colony
(Karaboga, D. (2005), An idea based on honey bee swarm for numerical optimization,
TR06, Erciyes University; gbest guidance after Zhu, G. & Kwong, S. (2010),
Gbest-guided artificial bee colony algorithm, Applied Mathematics and Computation 217).

Two presets, two algorithms on one loop (``docs/ibso.md`` lists what each one adds):

``paper`` -- the reconstruction of the paper (``IBSO-SPEC.md`` section 1).  Per iteration,
for a swarm ``X`` of ``N`` beetles, each phase one batch of evaluations:

1. unit directions ``b = u / ||u||``, ``u ~ U(-1, 1)^D``; antennae ``x +- (d_t / 2) b`` (``2N``);
2. move ``x - step_t sign(f(x_l) - f(x_r)) (b (x) L(beta)) + r_t step_t b``, unconditional,
   with the Mantegna Levy vector ``L`` and the disturbance
   ``r_t = N(0, 1) sin((pi / 2)(1 - t / T))^omega``; clipped into the box (``N``);
3. employed bees: one coordinate ``j`` of each beetle moves to ``x_j + phi (x_j - x_kj)``,
   kept only if better (``N``);
4. onlooker bees, the same around sources drawn by rank (``N``);
   ``step_t = step0 eta^t``, ``d_t = d0 eta^t`` (absolute units).

``hybrid`` (the default) -- a DE/bee-colony hybrid on the same four phases: the antenna
direction and the step come from the difference of two other random beetles
(``step = diff_scale ||x_r1 - x_r2||``, DE's scale-free mutation), the beetle keeps the best
of {old position, move, better antenna} (greedy acceptance), the bees are pulled towards the
best beetle (gbest guidance), bound repair goes half-way back to the crossed bound, and the
whole swarm restarts when its best has not improved for ``restart`` iterations.  The last
``local`` share of the budget is an end phase that is no beetle swarm: a ``(mu/mu_w,
lambda)`` evolution strategy with cumulative step-size adaptation (:class:`CSA`) from the run's
best point, its first step the swarm's spread, restarted IPOP-style (a random point, twice the
offspring) when it has converged.  The swarm moves along difference vectors of too few beetles
to span the space (``N <= D`` at most budgets) and its bees move one coordinate at a time, so
on rotated ill-conditioned functions it stalls where a step-adapted isotropic search does not.

Schedules use the base loop's ``progress()`` (fraction of the budget used) as ``t / T``,
so the same code runs under an evaluation, iteration or time budget.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.levy import check_beta, levy_sampler
from planner.optimizers.registry import register

__all__ = [
    "IBSO",
    "PRESETS",
    "CSA",
    "local_offspring",
    "swarm_only",
    "random_directions",
    "difference_vectors",
    "difference_directions",
    "antennae",
    "bas_move",
    "disturbance_amplitude",
    "neighbour_search",
    "greedy_select",
    "repair",
    "best_of",
    "step_schedule",
    "onlooker_sources",
    "best_per_source",
]


# ---------------------------------------------------------------- pure update rules
def random_directions(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    """Unit directions ``b = u / ||u||`` with ``u ~ U(-1, 1)^dim``, shape ``(n, dim)``."""
    U = rng.uniform(-1.0, 1.0, size=(n, dim))
    norm = np.sqrt(np.einsum("ij,ij->i", U, U))[:, None]
    return U / np.maximum(norm, 1e-300)


def difference_vectors(X: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``x_r1 - x_r2`` for two random beetles ``r1 != r2`` per row, shape ``(N, D)``.

    The hybrid's antenna direction is this vector's direction and its step a fraction of
    its length, so ``step * b`` is simply a multiple of the vector (no normalisation).
    """
    n = X.shape[0]
    R = rng.random((2, n))
    r1 = (R[0] * n).astype(np.intp)
    r2 = (r1 + 1 + (R[1] * (n - 1)).astype(np.intp)) % n  # r2 != r1
    return X[r1] - X[r2]


def difference_directions(X: np.ndarray, rng: np.random.Generator):
    """Unit directions along :func:`difference_vectors` and their lengths.

    Returns
    -------
    B : ndarray, shape (N, D)
        Unit rows (a random direction where two beetles coincide).
    length : ndarray, shape (N, 1)
    """
    U = difference_vectors(X, rng)
    length = np.sqrt(np.einsum("ij,ij->i", U, U))[:, None]
    bad = length[:, 0] <= 0
    if bad.any():  # coincident beetles: a random direction of zero length
        U[bad] = random_directions(rng, int(bad.sum()), X.shape[1])
    return U / np.sqrt(np.einsum("ij,ij->i", U, U))[:, None], length


def antennae(X: np.ndarray, B: np.ndarray, d) -> tuple[np.ndarray, np.ndarray]:
    """Left and right antennae ``X + (d/2) B`` and ``X - (d/2) B``.

    Parameters
    ----------
    X, B : ndarray, shape (N, D)
        Positions and directions.
    d : float or ndarray broadcastable to (N, D)
        Antenna length.
    """
    half = 0.5 * np.asarray(d) * B
    return X + half, X - half


def toward_better(FL: np.ndarray, FR: np.ndarray) -> np.ndarray:
    """``-sign(FL - FR)`` as ``(N, 1)`` floats: +1 towards the left antenna when it costs less.

    Comparisons, not a subtraction, so two infinite costs give 0 (no information, no move).
    """
    return np.subtract(FL < FR, FL > FR, dtype=float)[:, None]


def bas_move(
    X: np.ndarray,
    B: np.ndarray,
    FL: np.ndarray,
    FR: np.ndarray,
    step,
    L: np.ndarray | None = None,
    r: np.ndarray | None = None,
) -> np.ndarray:
    """The IBSO position update (Eq. 29, reconstructed), for minimisation.

    ``X - step sign(FL - FR) (B (x) L) + r step B``: towards the antenna that smells
    better (lower cost), with the Levy factor ``L`` multiplied element-wise and the
    disturbance ``r`` along ``B``.

    Parameters
    ----------
    X, B : ndarray, shape (N, D)
    FL, FR : ndarray, shape (N,)
        Costs at the left (``X + d/2 B``) and right (``X - d/2 B``) antennae.
    step : float or ndarray broadcastable to (N, D)
    L : ndarray, shape (N, D), optional
        Levy factors (``None``: plain BAS move, ``L = 1``).
    r : ndarray, shape (N,), optional
        Disturbance per beetle (``None``: none).

    Returns
    -------
    ndarray, shape (N, D)
        Unrepaired new positions.
    """
    D = B if L is None else B * L
    Xn = X + (step * toward_better(FL, FR)) * D
    if r is not None:
        Xn += (step * np.asarray(r)[:, None]) * B
    return Xn


def disturbance_amplitude(progress, omega: float = 2.0):
    """The sinusoidal envelope ``sin((pi / 2)(1 - t/T))^omega``: 1 at the start, 0 at the end."""
    if isinstance(progress, float):  # the loop's scalar, without array overhead
        return math.sin(0.5 * math.pi * (1.0 - min(1.0, max(0.0, progress)))) ** omega
    p = np.clip(np.asarray(progress, dtype=float), 0.0, 1.0)
    return np.sin(0.5 * np.pi * (1.0 - p)) ** omega


def step_schedule(step0: float, progress: float, n_iter: int, step_min: float | None, eta: float) -> float:
    """Step length at the current point of the run.

    With ``step_min`` the step decays exponentially in the budget fraction,
    ``step0 (step_min / step0)^progress``; without it, per iteration as in Jiang & Li,
    ``step0 eta^n_iter`` (the ``paper`` preset).
    """
    if step_min is not None:
        return step0 * (step_min / step0) ** float(np.clip(progress, 0.0, 1.0))
    return step0 * eta**n_iter


def neighbour_search(
    X: np.ndarray,
    rng: np.random.Generator,
    idx: np.ndarray | None = None,
    best: np.ndarray | None = None,
    psi_max: float = 1.5,
    box: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Bee candidates: one random coordinate of each source moves relative to a partner.

    ``v_ij = x_ij + phi (x_ij - x_kj)``, ``phi ~ U(-1, 1)``, ``k != i`` random, ``j``
    random; with ``best`` (gbest guidance) ``+ psi (best_j - x_ij)``, ``psi ~ U(0, psi_max)``.

    Parameters
    ----------
    X : ndarray, shape (N, D)
        Food sources (beetle positions), ``N >= 2``.
    idx : ndarray of int, shape (M,), optional
        Which sources to search around (default: all, ``M = N``); onlookers repeat indices.
    best : ndarray, shape (D,), optional
    box : (lb, ub), optional
        Clip the moved coordinate into the box (the other coordinates are the sources' own,
        inside it when the sources are).

    Returns
    -------
    ndarray, shape (M, D)
    """
    n, dim = X.shape
    m = n if idx is None else len(idx)
    R = rng.random((4, m))  # partner, coordinate, phi, psi: one draw
    k = (R[0] * (n - 1)).astype(np.intp)
    k += k >= (np.arange(n) if idx is None else idx)  # a partner different from the source itself
    j = (R[1] * dim).astype(np.intp)
    V = X.copy() if idx is None else X[idx]
    at = np.arange(0, m * dim, dim)  # flat index of (row, j) in V
    at += j
    Vf = V.reshape(-1)  # a view: V is a fresh contiguous copy
    xij = Vf[at]
    vij = xij + (2.0 * R[2] - 1.0) * (xij - X.reshape(-1)[k * dim + j])
    if best is not None:
        vij += (psi_max * R[3]) * (best[j] - xij)
    if box is not None:
        np.maximum(vij, box[0][j], out=vij)
        np.minimum(vij, box[1][j], out=vij)
    Vf[at] = vij
    return V


class CSA:
    """A ``(mu/mu_w, lambda)`` evolution strategy with cumulative step-size adaptation
    (Hansen & Ostermeier 2001; the parameter settings of Hansen's tutorial, arXiv:1604.00772,
    without the covariance matrix): the hybrid's local phase.

    ``ask`` gives ``lambda`` points ``m + sigma z``, ``z ~ N(0, I)``, clipped into the box;
    ``tell`` moves the mean to the weighted mean of the best ``mu`` (the clipped steps) and
    scales ``sigma`` by ``exp((c_s / d_s)(||p_s|| / E||N(0, I)|| - 1))``.  ``converged``: its
    best has not improved (relative 1e-12) for ``10 + 30 D / lambda`` iterations (pycma's
    ``tolstagnation`` horizon, shortened) or ``sigma`` is below ``tol_sigma``.
    """

    def __init__(self, mean: np.ndarray, sigma: float, lam: int):
        dim = mean.size
        self.m, self.sigma, self.lam = mean.astype(float).copy(), float(sigma), int(lam)
        mu = self.lam // 2
        w = math.log(mu + 0.5) - np.log(np.arange(1, mu + 1))
        self.w = w / w.sum()
        self.mueff = 1.0 / float(self.w @ self.w)
        self.cs = (self.mueff + 2) / (dim + self.mueff + 5)
        self.ds = 1 + 2 * max(0.0, math.sqrt((self.mueff - 1) / (dim + 1)) - 1) + self.cs
        self.chi = math.sqrt(dim) * (1 - 1 / (4 * dim) + 1 / (21 * dim * dim))
        self.ps = np.zeros(dim)
        self._c = math.sqrt(self.cs * (2 - self.cs) * self.mueff)
        self.best, self.stale = math.inf, 0
        self._patience = 10 + 30 * dim / self.lam

    def ask(self, rng: np.random.Generator, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
        Y = rng.standard_normal((self.lam, self.m.size))
        Y *= self.sigma
        Y += self.m
        return _into_box(Y, lb, ub)

    def tell(self, Y: np.ndarray, FY: np.ndarray) -> None:
        top = np.argsort(FY, kind="stable")[: self.w.size]
        zm = self.w @ (Y[top] - self.m) / self.sigma
        self.m = self.m + self.sigma * zm
        self.ps *= 1 - self.cs
        self.ps += self._c * zm
        self.sigma *= math.exp((self.cs / self.ds) * (math.sqrt(float(self.ps @ self.ps)) / self.chi - 1))
        f = float(FY[top[0]])
        if f < self.best - 1e-12 * abs(self.best) or not math.isfinite(self.best):
            self.best, self.stale = f, 0
        else:
            self.stale += 1

    def converged(self, tol_sigma: float) -> bool:
        return self.stale > self._patience or self.sigma < tol_sigma


def local_offspring(dim: int) -> int:
    """Offspring per iteration of the local phase: ``4 + floor(3 ln D)`` (Hansen's default)."""
    return 4 + int(3 * math.log(dim))


def greedy_select(X: np.ndarray, F: np.ndarray, V: np.ndarray, FV: np.ndarray):
    """Keep ``V`` where it is strictly better.

    Returns
    -------
    X, F : new arrays, shapes (N, D) and (N,)
    improved : ndarray of bool, shape (N,)
    """
    better = FV < F
    return np.where(better[:, None], V, X), np.where(better, FV, F), better


def best_of(*pairs):
    """Per row, the cheapest of several candidate populations; ties go to the earlier one.

    Parameters
    ----------
    *pairs : X0, F0, X1, F1, ...
        Populations ``(N, D)`` and their costs ``(N,)``.

    Returns
    -------
    X, F : ndarrays, shapes (N, D) and (N,)
    """
    n = pairs[1].size
    Fs = np.concatenate(pairs[1::2])
    flat = Fs.reshape(-1, n).argmin(axis=0)
    flat *= n
    flat += np.arange(n)  # row i of candidate k sits at k n + i
    return np.concatenate(pairs[0::2])[flat], Fs[flat]


def repair(
    Xn: np.ndarray, Xold: np.ndarray, lb: np.ndarray, ub: np.ndarray, mode: str = "clip"
) -> np.ndarray:
    """Bound repair: ``clip`` projects onto the box; ``midpoint`` puts a coordinate that left
    the box half-way between its old value and the bound it crossed."""
    if mode == "clip":
        return np.minimum(np.maximum(Xn, lb), ub)
    low, high = Xn < lb, Xn > ub
    if not (low.any() or high.any()):
        return Xn
    out = np.where(low, 0.5 * (Xold + lb), Xn)
    out = np.where(high, 0.5 * (Xold + ub), out)
    return np.minimum(np.maximum(out, lb), ub)


def _into_box(X: np.ndarray, lb: np.ndarray, ub: np.ndarray) -> np.ndarray:
    """Clip a freshly made array into the box in place (two ufuncs: cheaper than ``np.clip``)."""
    np.maximum(X, lb, out=X)
    return np.minimum(X, ub, out=X)


def onlooker_sources(order: np.ndarray, cum_weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Sources for ``N`` onlookers drawn by rank: source of rank ``k`` (0 = best) with weight
    ``(N - k) / (N (N + 1) / 2)``.

    Parameters
    ----------
    order : ndarray of int, shape (N,)
        Beetle indices sorted from best to worst.
    cum_weights : ndarray, shape (N,)
        Cumulative rank weights (the last one 1).
    """
    pos = cum_weights.searchsorted(rng.random(order.size), side="right")
    return order[np.minimum(pos, order.size - 1, out=pos)]


def best_per_source(idx: np.ndarray, FV: np.ndarray, F: np.ndarray):
    """Which onlooker candidates replace their source: the best candidate of each source, if it
    beats the source.

    Returns
    -------
    sel : ndarray of int
        Indices into the candidates.
    src : ndarray of int
        Their sources (distinct).
    """
    better = (FV < F[idx]).nonzero()[0]
    if better.size == 0:
        return better, better
    order = better[np.lexsort((FV[better], idx[better]))]
    first = np.ones(order.size, dtype=bool)
    first[1:] = idx[order][1:] != idx[order][:-1]
    sel = order[first]
    return sel, idx[sel]


# ------------------------------------------------------------------------ presets
AUTO_POP_NO_BUDGET = 20
#: Improvement of the swarm's best, relative to it, that resets the restart counter.
RESTART_TOL = 1e-9

#: Every preset's knobs (and only those: a knob not listed for a preset is refused, since it
#: would change nothing).  ``hybrid`` is the default, chosen by ``scripts/ablation_ibso.py``
#: (results/ablation/); ``paper`` is the reconstruction (docs/ibso.md, "Presets").
PRESETS: dict[str, dict] = {
    "hybrid": dict(
        pop_size="auto",
        diff_scale=0.3,
        antenna=2.0,
        beta=1.5,
        omega=2.0,
        levy=True,
        disturbance=True,
        bee_search=True,
        onlooker=True,
        greedy=True,
        antenna_select=True,
        elite=True,
        repair="midpoint",
        restart=40,
        local=0.25,
    ),
    "paper": dict(
        pop_size=100,
        step0=1.0,
        d0=3.0,
        eta=0.95,
        beta=2.0,
        omega=2.0,
        levy=True,
        disturbance=True,
        bee_search=True,
        onlooker=True,
    ),
}
#: older name of the default preset, still accepted
ALIASES = {"tuned": "hybrid"}


def swarm_only(optimizer, hyper: dict) -> dict:
    """``hyper`` with the hybrid's ES end phase switched off (``local=0``) when ``optimizer`` is
    the registry's ``ibso`` (by name or class) under the default preset and the caller did not
    choose ``local``; an optimizer instance already has its knobs and is passed through.

    The path planners call this: their figures (docs/path3d.md, docs/path2d.md) were measured
    with the swarm alone, and the end phase was chosen on benchmark functions, not on paths.
    """
    preset = hyper.get("preset", "hybrid")
    is_ibso = optimizer == "ibso" or (isinstance(optimizer, type) and issubclass(optimizer, IBSO))
    if not is_ibso or "local" in hyper or ALIASES.get(preset, preset) != "hybrid":
        return hyper
    return {**hyper, "local": 0.0}


@register("ibso")
class IBSO(Optimizer):
    """Improved beetle swarm optimization (see the module docstring).

    Parameters
    ----------
    preset : str
        ``hybrid`` (default; ``tuned`` is its older name) or ``paper``; the keyword arguments
        override the preset's knobs, and a knob the preset does not use is refused.
    pop_size : int or "auto"
        Beetles ``N >= 2``; one iteration costs ``5N`` evaluations (``4N`` without onlookers,
        ``3N`` without bees).  ``auto`` (hybrid) sizes the swarm to the evaluation budget,
        ``N = clip(max_evals // 4000, 10, 40)``, and 20 without an evaluation budget.
    diff_scale : float
        hybrid: step as a fraction of the difference vector's length.
    antenna : float
        hybrid: antenna length as a multiple of the step.
    step0, d0, eta : float
        paper: initial step and antenna length (absolute units) and their per-iteration
        decay factor in ``(0, 1]``.
    beta : float
        Levy stability index in ``(0, 2]``; 2 is the Gaussian limit (standard normal factors).
    omega : float
        Exponent of the sinusoidal disturbance envelope (> 0).
    levy, disturbance, bee_search : bool
        The paper's three mechanisms on top of the beetle swarm.
    onlooker : bool
        Onlooker bees (``N`` more evaluations per iteration, sources by rank).
    greedy : bool
        hybrid: accept the beetle move only if it improves (the paper's move is unconditional).
    antenna_select : bool
        hybrid: the beetle may also move to its better antenna when that beats the move.
    elite : bool
        hybrid: gbest guidance in the bee search, ``psi ~ U(0, 1.5)``.
    repair : str
        hybrid: ``midpoint`` or ``clip`` (see :func:`repair`); paper: clip.
    restart : int or None
        hybrid: re-draw the whole swarm when its best has not improved (by more than
        ``RESTART_TOL`` relative) for this many iterations; ``None``: never.  The run's
        best is kept by the loop.  ``n_restarts`` counts them.
    local : float
        hybrid: share of the budget (``progress()`` from ``1 - local`` on) spent by the ES end
        phase, in ``[0, 1)``; 0: the swarm spends it all.  Each ES iteration costs
        :func:`local_offspring` evaluations (twice as many after each of its restarts,
        counted by ``n_local_restarts``).
    """

    # switches set in __init__ from the preset (via setattr)
    levy: bool
    disturbance: bool
    bee_search: bool
    onlooker: bool
    greedy: bool
    antenna_select: bool
    elite: bool

    def __init__(self, preset: str = "hybrid", **hyper):
        preset = ALIASES.get(preset, preset)
        if preset not in PRESETS:
            raise InputError(f"ibso: unknown preset {preset!r}; known: {', '.join(PRESETS)}")
        known = PRESETS[preset]
        unknown = set(hyper) - set(known)
        if unknown:
            other = [k for k in unknown if any(k in p for p in PRESETS.values())]
            why = f" ({', '.join(sorted(other))} act only under another preset)" if other else ""
            raise InputError(
                f"ibso: unknown hyper-parameter(s) {', '.join(sorted(unknown))} for "
                f"preset {preset!r}{why}; its knobs: {', '.join(known)}"
            )
        p = {**known, **hyper}
        self.preset = preset
        self._knobs = tuple(known)
        self.pop_size: int | str = (
            "auto" if p["pop_size"] == "auto" else _int_at_least("pop_size", p["pop_size"], 2)
        )
        try:
            self.beta = check_beta(p["beta"])
        except ValueError as exc:
            raise InputError(f"ibso: {exc}") from None
        self.omega = _positive("omega", p["omega"])
        for flag in ("levy", "disturbance", "bee_search", "onlooker", "greedy", "antenna_select", "elite"):
            setattr(self, flag, bool(p.get(flag, False)))
        if preset == "paper":
            self.step0 = _positive("step0", p["step0"])
            self.d0 = _positive("d0", p["d0"])
            self.eta = float(p["eta"])
            if not (0.0 < self.eta <= 1.0):
                raise InputError(f"ibso: eta must be in (0, 1], got {p['eta']!r}")
            self.repair, self.restart = "clip", None
        else:
            self.diff_scale = _positive("diff_scale", p["diff_scale"])
            self.antenna = _positive("antenna", p["antenna"])
            if p["repair"] not in ("clip", "midpoint"):
                raise InputError(f"ibso: repair must be 'clip' or 'midpoint', got {p['repair']!r}")
            self.repair = p["repair"]
            self.restart = None if p["restart"] is None else _int_at_least("restart", p["restart"], 1)
            self.local = float(p["local"])
            if not (0.0 <= self.local < 1.0):
                raise InputError(f"ibso: local must be in [0, 1), got {p['local']!r}")
        self.n_restarts = self.n_local_restarts = 0

    def evals_per_iteration(self) -> int:
        """Evaluations one full swarm iteration costs (restarts and the local phase excluded)."""
        return self.swarm_size() * (3 + self.bee_search + self.onlooker)

    def swarm_size(self) -> int:
        """``N`` for the current run (resolves ``pop_size="auto"`` against the budget)."""
        if self.pop_size != "auto":
            return cast(int, self.pop_size)
        term = getattr(self, "termination", None)
        if term is None or term.max_evals is None:
            return AUTO_POP_NO_BUDGET
        return int(np.clip(term.max_evals // 4000, 10, 40))

    def hyper(self) -> dict:
        """The hyper-parameters in effect (for reports): the preset's knobs, without those that a
        switched-off mechanism makes irrelevant."""
        idle = set()
        if not self.levy:
            idle.add("beta")
        if not self.disturbance:
            idle.add("omega")
        if not (self.bee_search or self.onlooker):
            idle.add("elite")
        return {k: getattr(self, k) for k in self._knobs if k not in idle} | {"preset": self.preset}

    # ---------------------------------------------------------------- the search
    def _search(self, problem, rng):
        self.n_restarts = self.n_local_restarts = 0
        n, dim = self.swarm_size(), problem.n_var
        lb, ub = problem.lb, problem.ub
        # onlooker rank weights (N - k) / (N (N + 1) / 2), cumulated once
        cum_w = np.cumsum(np.arange(n, 0, -1, dtype=float)) / (n * (n + 1) / 2)
        cum_w[-1] = 1.0
        hybrid = self.preset == "hybrid"
        levy_steps = levy_sampler(self.beta)

        X = initial_population(problem, n, rng)
        F = yield X
        ref, stale = np.inf, 0
        while True:
            p = self.progress()
            if hybrid and self.local > 0 and p >= 1.0 - self.local:
                break
            # 1. antennae
            if hybrid:  # direction and step from the difference of two other beetles
                U = difference_vectors(X, rng)
                S = self.diff_scale * U  # step * b
                half = (0.5 * self.antenna) * S  # (d / 2) * b
            else:
                B = random_directions(rng, n, dim)
                S = step_schedule(self.step0, p, self.n_iter, None, self.eta) * B
                half = (0.5 * self.d0 * self.eta**self.n_iter) * B
            XLR = np.empty((2 * n, dim))
            np.add(X, half, out=XLR[:n])
            np.subtract(X, half, out=XLR[n:])
            _into_box(XLR, lb, ub)
            XL, XR = XLR[:n], XLR[n:]
            FLR = yield XLR
            FL, FR = FLR[:n], FLR[n:]
            # 2. the beetle move: x + step sign (b (x) L) + r step b
            g = toward_better(FL, FR)
            if self.levy:
                Xm = g * S
                Xm *= levy_steps(rng, (n, dim))
                Xm += X
            else:
                Xm = X + g * S
            if self.disturbance:
                r = rng.standard_normal(n)
                r *= disturbance_amplitude(p, self.omega)
                Xm += r[:, None] * S
            Xm = repair(Xm, X, lb, ub, self.repair)
            FM = yield Xm
            if hybrid and self.greedy and self.antenna_select:
                X, F = best_of(X, F, Xm, FM, XL, FL, XR, FR)
            elif hybrid and self.greedy:
                X, F, _ = greedy_select(X, F, Xm, FM)
            elif hybrid and self.antenna_select:  # the better antenna replaces a worse move
                X, F = best_of(Xm, FM, XL, FL, XR, FR)
            else:  # unconditional move (the paper's, as in BAS)
                X, F = Xm, FM
            # 3. employed bees around every beetle, greedy per source
            if self.bee_search:
                best = X[F.argmin()] if self.elite else None
                V = neighbour_search(X, rng, None, best, box=(lb, ub))  # the swarm is in the box
                FV = yield V
                X, F, _ = greedy_select(X, F, V, FV)
            # 4. onlookers around good beetles (by rank); several at one source: the best wins
            if self.onlooker:
                order = F.argsort(kind="stable")
                idx = onlooker_sources(order, cum_w, rng)
                best = X[order[0]] if self.elite else None
                V = neighbour_search(X, rng, idx, best, box=(lb, ub))
                FV = yield V
                sel, src = best_per_source(idx, FV, F)
                if sel.size:
                    X, F = X.copy(), F.copy()
                    X[src], F[src] = V[sel], FV[sel]
            self._end_iteration(F)
            # 5. restart a stalled swarm (hybrid)
            if self.restart is not None:
                fmin = float(F.min())
                if fmin < ref - RESTART_TOL * abs(ref) or not math.isfinite(ref):
                    ref, stale = fmin, 0
                else:
                    stale += 1
                if stale >= self.restart:
                    X = initial_population(problem, n, rng)
                    F = yield X
                    ref, stale = np.inf, 0
                    self.n_restarts += 1
        # 6. the local phase (hybrid): an evolution strategy from the run's best, its step the
        # swarm's spread; when it has converged, IPOP-style restarts from a random point with
        # twice the offspring
        width = float(np.mean(ub - lb))
        es = CSA(
            self.best_x, max(math.sqrt(float(X.var(axis=0).mean())), 1e-12 * width), local_offspring(dim)
        )
        while True:
            Y = es.ask(rng, lb, ub)
            FY = yield Y
            es.tell(Y, FY)
            self._end_iteration(FY)
            if es.converged(1e-14 * width):
                es = CSA(lb + rng.random(dim) * (ub - lb), 0.25 * width, 2 * es.lam)
                self.n_local_restarts += 1


def _positive(name: str, value) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"ibso: {name} must be a positive number, got {value!r}")
    return v


def _int_at_least(name: str, value, low: int) -> int:
    if isinstance(value, bool) or int(value) != value or value < low:
        raise InputError(f"ibso: {name} must be an integer >= {low}, got {value!r}")
    return int(value)
