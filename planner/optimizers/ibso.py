"""IBSO: improved beetle swarm optimization.

Reference: Lyu, L., Mo, Y., Yue, C., Hong, X. An improved beetle swarm optimization
algorithm for path planning. Journal of Intelligent & Fuzzy Systems (DOI
10.3233/JIFS-224163); built on beetle antennae search (Jiang, X. & Li, S. (2017),
BAS: Beetle antennae search algorithm for optimization problems, arXiv:1710.10724),
Mantegna Levy flights, and the employed-bee neighbourhood search of the artificial bee
colony (Karaboga, D. (2005), An idea based on honey bee swarm for numerical
optimization, TR06, Erciyes University; gbest guidance after Zhu, G. & Kwong, S. (2010),
Gbest-guided artificial bee colony algorithm, Applied Mathematics and Computation 217).

One iteration (the reconstruction of ``IBSO-SPEC.md`` section 1), for a swarm ``X`` of
``N`` beetles, each phase one batch of evaluations:

1. unit directions ``b = u / ||u||``, ``u ~ U(-1, 1)^D``; antennae ``x +- (d_t / 2) b``
   (``2N`` evaluations);
2. move ``x - step_t sign(f(x_l) - f(x_r)) (b (x) L(beta)) + r_t step_t b`` with the
   Mantegna Levy vector ``L`` and the sinusoidal disturbance
   ``r_t = N(0, 1) sin((pi / 2)(1 - t / T))^omega``, then bound repair (``N``);
3. employed-bee neighbourhood search: one coordinate ``j`` of each beetle moves to
   ``x_j + phi (x_j - x_kj)`` (``+ psi (best_j - x_j)`` with elite guidance), kept only
   if better (``N``);
4. optional onlooker bees (``N``) and a scout (abandon a beetle that has not improved
   for ``limit`` trials); step and antenna decay.

The tuned default adds named extras, each ablated: directions and step lengths from
differences of two other beetles (``diff_direction``), greedy acceptance of the move
(``greedy``), moving to the better antenna when it beats the move (``antenna_select``),
gbest guidance in the bee search (``elite``), onlookers (``onlooker``) and
midpoint bound repair.

Every mechanism is a named switch so the ablation (``scripts/ablation_ibso.py``) can
turn each off.  Schedules use the base loop's ``progress()`` (fraction of the budget
used) as ``t / T``, so the same code runs under an evaluation, iteration or time
budget.  The default preset is the one chosen by the ablation; ``preset="paper"`` keeps
the paper's absolute values (see :data:`PRESETS`).
"""
from __future__ import annotations

import math

import numpy as np

from kernel.files import InputError
from planner.optimizers.base import Optimizer, initial_population
from planner.optimizers.levy import check_beta, levy
from planner.optimizers.registry import register

__all__ = ["IBSO", "PRESETS", "random_directions", "antennae", "bas_move", "disturbance_amplitude",
           "neighbour_search", "greedy_select", "repair", "step_schedule"]


# ---------------------------------------------------------------- pure update rules
def random_directions(rng: np.random.Generator, n: int, dim: int) -> np.ndarray:
    """Unit directions ``b = u / ||u||`` with ``u ~ U(-1, 1)^dim``, shape ``(n, dim)``."""
    U = rng.uniform(-1.0, 1.0, size=(n, dim))
    norm = np.linalg.norm(U, axis=1, keepdims=True)
    return U / np.maximum(norm, 1e-300)


def difference_directions(X: np.ndarray, rng: np.random.Generator,
                          best: np.ndarray | None = None):
    """Unit directions along differences of two other random beetles, and their lengths.

    With ``best`` the vector is ``(best - x_i) + (x_r1 - x_r2)`` (DE's current-to-best).

    Returns
    -------
    B : ndarray, shape (N, D)
    length : ndarray, shape (N, 1)
        ``||x_r1 - x_r2||``, the swarm's spread along ``B``.
    """
    n = X.shape[0]
    r1 = rng.integers(0, n, size=n)
    r2 = (r1 + rng.integers(1, n, size=n)) % n  # r2 != r1
    U = X[r1] - X[r2]
    if best is not None:
        U = U + (best - X)
    length = np.linalg.norm(U, axis=1, keepdims=True)
    bad = length[:, 0] <= 0
    if bad.any():  # coincident beetles: a random direction of zero length
        U[bad] = random_directions(rng, int(bad.sum()), X.shape[1])
    return U / np.maximum(np.linalg.norm(U, axis=1, keepdims=True), 1e-300), length


def antennae(X: np.ndarray, B: np.ndarray, d) -> tuple[np.ndarray, np.ndarray]:
    """Left and right antennae ``X + (d/2) B`` and ``X - (d/2) B``.

    Parameters
    ----------
    X, B : ndarray, shape (N, D)
        Positions and unit directions.
    d : float or ndarray broadcastable to (N, D)
        Antenna length (per coordinate when the box is scaled).
    """
    half = 0.5 * np.asarray(d) * B
    return X + half, X - half


def bas_move(X: np.ndarray, B: np.ndarray, FL: np.ndarray, FR: np.ndarray, step,
             L: np.ndarray | None = None, r: np.ndarray | None = None) -> np.ndarray:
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
    with np.errstate(invalid="ignore"):  # inf - inf: no information, no move
        s = np.sign(np.nan_to_num(FL - FR, nan=0.0, posinf=1.0, neginf=-1.0))[:, None]
    D = B if L is None else B * L
    Xn = X - step * s * D
    if r is not None:
        Xn = Xn + step * np.asarray(r)[:, None] * B
    return Xn


def disturbance_amplitude(progress, omega: float = 2.0):
    """The sinusoidal envelope ``sin((pi / 2)(1 - t/T))^omega``: 1 at the start, 0 at the end."""
    p = np.clip(np.asarray(progress, dtype=float), 0.0, 1.0)
    return np.sin(0.5 * np.pi * (1.0 - p)) ** omega


def step_schedule(step0: float, progress: float, n_iter: int, step_min: float | None,
                  eta: float) -> float:
    """Step length at the current point of the run.

    With ``step_min`` the step decays exponentially in the budget fraction,
    ``step0 (step_min / step0)^progress`` (reaching ``step_min`` at the end of any
    budget); without it, per iteration as in Jiang & Li, ``step0 eta^n_iter``.
    """
    if step_min is not None:
        return step0 * (step_min / step0) ** float(np.clip(progress, 0.0, 1.0))
    return step0 * eta ** n_iter


def neighbour_search(X: np.ndarray, rng: np.random.Generator, idx: np.ndarray | None = None,
                     best: np.ndarray | None = None, psi_max: float = 1.5) -> np.ndarray:
    """Employed-bee candidates: one random coordinate of each source moves relative to a partner.

    ``v_ij = x_ij + phi (x_ij - x_kj)``, ``phi ~ U(-1, 1)``, ``k != i`` random, ``j``
    random; with ``best`` (gbest guidance) ``+ psi (best_j - x_ij)``, ``psi ~ U(0, psi_max)``.

    Parameters
    ----------
    X : ndarray, shape (N, D)
        Food sources (beetle positions), ``N >= 2``.
    idx : ndarray of int, shape (M,), optional
        Which sources to search around (default: all, ``M = N``); onlookers repeat indices.
    best : ndarray, shape (D,), optional

    Returns
    -------
    ndarray, shape (M, D)
    """
    n, dim = X.shape
    idx = np.arange(n) if idx is None else np.asarray(idx)
    m = idx.size
    k = rng.integers(0, n - 1, size=m)
    k = k + (k >= idx)  # a partner different from the source itself
    j = rng.integers(0, dim, size=m)
    rows = np.arange(m)
    V = X[idx].copy()
    xij = V[rows, j]
    V[rows, j] = xij + rng.uniform(-1.0, 1.0, size=m) * (xij - X[k, j])
    if best is not None:
        V[rows, j] += rng.uniform(0.0, psi_max, size=m) * (best[j] - xij)
    return V


def greedy_select(X: np.ndarray, F: np.ndarray, V: np.ndarray, FV: np.ndarray):
    """Keep ``V`` where it is strictly better.

    Returns
    -------
    X, F : new arrays, shapes (N, D) and (N,)
    improved : ndarray of bool, shape (N,)
    """
    better = FV < F
    return np.where(better[:, None], V, X), np.where(better, FV, F), better


def repair(Xn: np.ndarray, Xold: np.ndarray, lb: np.ndarray, ub: np.ndarray,
           mode: str = "clip") -> np.ndarray:
    """Bound repair: ``clip`` projects onto the box; ``midpoint`` puts a coordinate that left
    the box half-way between its old value and the bound it crossed."""
    if mode == "clip":
        return np.clip(Xn, lb, ub)
    low, high = Xn < lb, Xn > ub
    out = np.where(low, 0.5 * (Xold + lb), Xn)
    out = np.where(high, 0.5 * (Xold + ub), out)
    return np.clip(out, lb, ub)


# ------------------------------------------------------------------------ presets
AUTO_POP_NO_BUDGET = 20
#: Named hyper-parameter sets.  ``tuned`` (the default) is chosen by
#: ``scripts/ablation_ibso.py`` (results/ablation/); ``paper`` keeps the paper's values
#: (N = 100, step 1, d0 = 3, eta = 0.95 per iteration, omega = 2, absolute units, plain
#: moves, employed bees only) with its beta = 2 read as the Gaussian limit.
PRESETS: dict[str, dict] = {
    "tuned": dict(pop_size="auto", step0=0.2, d0=0.4, step_min=1e-8, eta=0.95, relative=True,
                  beta=1.5, omega=2.0, levy=True, disturbance=True, bee_search=True,
                  onlooker=True, scout=False, limit=None, greedy=True, elite=True,
                  antenna_select=True, repair="midpoint", adapt_step=False, adapt_up=1.5,
                  diff_direction=True, diff_scale=0.3, levy_raw=False,
                  elite_direction=False),
    "paper": dict(pop_size=100, step0=1.0, d0=3.0, step_min=None, eta=0.95, relative=False,
                  beta=2.0, omega=2.0, levy=True, disturbance=True, bee_search=True,
                  onlooker=False, scout=False, limit=None, greedy=False, elite=False,
                  antenna_select=False, repair="clip", adapt_step=False, adapt_up=1.5,
                  diff_direction=False, diff_scale=0.5, levy_raw=False,
                  elite_direction=False),
}


@register("ibso")
class IBSO(Optimizer):
    """Improved beetle swarm optimization (see the module docstring).

    Parameters
    ----------
    preset : str
        ``tuned`` (default) or ``paper``; the other arguments override it.
    pop_size : int or "auto"
        Beetles ``N >= 2``; one iteration costs ``4N`` evaluations (``5N`` with onlookers).
        ``auto`` (the tuned default) sizes the swarm to the evaluation budget,
        ``N = clip(max_evals // 4000, 10, 40)`` (20 at 80,000 evaluations, 10 up to 40,000:
        small swarms converge faster on small budgets), and 20 without an evaluation budget.
    step0 : float
        Initial step (a fraction of each coordinate's box width when ``relative``).
    d0 : float
        Initial antenna length (same units as ``step0``); it decays with the step.
    step_min : float or None
        Final step at the end of the budget (exponential decay in ``progress()``);
        ``None``: the per-iteration decay ``step0 eta^t``.
    eta : float
        Per-iteration decay factor in ``(0, 1]`` (used when ``step_min`` is None).
    relative : bool
        Step and antenna in units of the box width (per coordinate) instead of absolute.
    beta : float
        Levy stability index in ``(0, 2]``; 2 is the Gaussian limit.
    omega : float
        Exponent of the sinusoidal disturbance envelope (> 0).
    levy, disturbance, bee_search : bool
        The paper's three mechanisms on top of the beetle swarm.
    onlooker : bool
        ABC onlooker phase (``N`` more evaluations per iteration, sources by rank).
    scout : bool
        ABC scout: the beetle with the most failed trials beyond ``limit`` restarts.
    limit : int or None
        Scout limit (default ``N * D / 2``, the ABC convention).
    greedy : bool
        Accept the beetle move only if it improves (otherwise moves are unconditional).
    elite : bool
        gbest guidance in the neighbourhood search.
    antenna_select : bool
        The beetle may also move to its better antenna when that beats the move
        (the antennae are evaluated anyway).
    repair : str
        ``clip`` or ``midpoint`` (see :func:`repair`).
    adapt_step : bool
        Per-beetle step multipliers by the 1/5th success rule (factor ``adapt_up`` up on
        an improving move, ``adapt_up^-1/4`` down otherwise).
    adapt_up : float
        ``> 1``.
    diff_direction : bool
        Antenna directions along the difference of two other random beetles, with step
        ``diff_scale`` times that difference's length and antenna ``d0 / step0`` times the
        step (the swarm's spread sets the scale, as in differential evolution); off: the
        spec's random unit directions with the scheduled relative step.
    diff_scale : float
        Step as a fraction of the difference length.
    levy_raw : bool
        Draw the Levy factors through Mantegna's raw formula even at ``beta = 2`` (factors
        of about 1e-8, the paper's degeneracy; for the ablation only).
    """

    def __init__(self, preset: str = "tuned", **hyper):
        if preset not in PRESETS:
            raise InputError(f"ibso: unknown preset {preset!r}; known: {', '.join(PRESETS)}")
        unknown = set(hyper) - set(PRESETS[preset])
        if unknown:
            raise InputError(f"ibso: unknown hyper-parameter(s) {', '.join(sorted(unknown))}; "
                             f"known: {', '.join(PRESETS[preset])}")
        p = {**PRESETS[preset], **hyper}
        self.preset = preset
        self.pop_size = "auto" if p["pop_size"] == "auto" else _int_at_least("pop_size", p["pop_size"], 2)
        self.step0 = _positive("step0", p["step0"])
        self.d0 = _positive("d0", p["d0"])
        self.step_min = None if p["step_min"] is None else _positive("step_min", p["step_min"])
        self.eta = float(p["eta"])
        if not (0.0 < self.eta <= 1.0):
            raise InputError(f"ibso: eta must be in (0, 1], got {p['eta']!r}")
        self.relative = bool(p["relative"])
        try:
            self.beta = check_beta(p["beta"])
        except ValueError as exc:
            raise InputError(f"ibso: {exc}") from None
        self.omega = _positive("omega", p["omega"])
        for flag in ("levy", "disturbance", "bee_search", "onlooker", "scout", "greedy", "elite",
                     "antenna_select", "adapt_step", "diff_direction", "levy_raw",
                     "elite_direction"):
            setattr(self, flag, bool(p[flag]))
        self.limit = None if p["limit"] is None else _int_at_least("limit", p["limit"], 1)
        if p["repair"] not in ("clip", "midpoint"):
            raise InputError(f"ibso: repair must be 'clip' or 'midpoint', got {p['repair']!r}")
        self.repair = p["repair"]
        self.diff_scale = _positive("diff_scale", p["diff_scale"])
        self.adapt_up = float(p["adapt_up"])
        if not (math.isfinite(self.adapt_up) and self.adapt_up > 1.0):
            raise InputError(f"ibso: adapt_up must be > 1, got {p['adapt_up']!r}")

    def evals_per_iteration(self) -> int:
        """Evaluations one full iteration costs (scouts excluded)."""
        return self.swarm_size() * (3 + self.bee_search + self.onlooker)

    def swarm_size(self) -> int:
        """``N`` for the current run (resolves ``pop_size="auto"`` against the budget)."""
        if self.pop_size != "auto":
            return self.pop_size
        term = getattr(self, "termination", None)
        if term is None or term.max_evals is None:
            return AUTO_POP_NO_BUDGET
        return int(np.clip(term.max_evals // 4000, 10, 40))

    def hyper(self) -> dict:
        """The effective hyper-parameters (for reports)."""
        return {k: getattr(self, k) for k in PRESETS["tuned"]} | {"preset": self.preset}

    # ---------------------------------------------------------------- the search
    def _search(self, problem, rng):
        n, dim = self.swarm_size(), problem.n_var
        lb, ub = problem.lb, problem.ub
        scale = problem.width if self.relative else 1.0
        limit = self.limit if self.limit is not None else max(1, n * dim // 2)

        X = initial_population(problem, n, rng)
        F = yield X
        trials = np.zeros(n, dtype=int)
        mult = np.ones((n, 1))  # per-beetle step multipliers (adapt_step)
        max_mult = 1.0 / self.step0 if self.relative else np.max(problem.width) / self.step0
        while True:
            p = self.progress()
            step = step_schedule(self.step0, p, self.n_iter, self.step_min, self.eta)
            if self.adapt_step:
                step = step * mult
            d = self.d0 * step / self.step0
            # 1. antennae
            if self.diff_direction:  # directions and lengths from the swarm's own spread
                B, length = difference_directions(
                    X, rng, X[int(np.argmin(F))] if self.elite_direction else None)
                step_v = self.diff_scale * length * (mult if self.adapt_step else 1.0)
                d_v = step_v * (self.d0 / self.step0)
            else:
                B = random_directions(rng, n, dim)
                step_v, d_v = step * scale, d * scale
            XL, XR = antennae(X, B, d_v)
            XL, XR = np.clip(XL, lb, ub), np.clip(XR, lb, ub)  # antennae are evaluated in the box
            FLR = yield np.concatenate([XL, XR])
            FL, FR = FLR[:n], FLR[n:]
            # 2. the beetle move (Levy, disturbance)
            L = levy(rng, (n, dim), self.beta, raw=self.levy_raw) if self.levy else None
            r = (rng.standard_normal(n) * disturbance_amplitude(p, self.omega)
                 if self.disturbance else None)
            Xm = repair(bas_move(X, B, FL, FR, step_v, L, r), X, lb, ub, self.repair)
            FM = yield Xm
            if self.antenna_select:
                left = FL <= FR
                XA = np.where(left[:, None], XL, XR)
                FA = np.where(left, FL, FR)
                Xm, FM, _ = greedy_select(Xm, FM, XA, FA)
            if self.greedy:
                X, F, better = greedy_select(X, F, Xm, FM)
            else:
                better = FM < F
                X, F = Xm, FM
            trials = np.where(better, 0, trials + 1)
            if self.adapt_step:  # 1/5th success rule per beetle
                up = self.adapt_up
                mult = np.clip(mult * np.where(better, up, up ** -0.25)[:, None], 1e-12, max_mult)
            # 3. employed bees around every beetle
            if self.bee_search:
                X, F, trials = yield from self._bees(X, F, trials, np.arange(n), rng)
            # 4. onlookers around good beetles (by rank)
            if self.onlooker:
                ranks = np.empty(n)
                ranks[np.argsort(F, kind="stable")] = np.arange(n)
                w = (n - ranks) / (n * (n + 1) / 2)
                idx = rng.choice(n, size=n, p=w)
                X, F, trials = yield from self._bees(X, F, trials, idx, rng)
            # 5. scout
            stale = np.where(np.arange(n) == np.argmin(F), -1, trials)  # never the best beetle
            if self.scout and stale.max() > limit:
                i = int(np.argmax(stale))
                xs = initial_population(problem, 1, rng)
                fs = yield xs
                X[i], F[i], trials[i] = xs[0], fs[0], 0
            self._end_iteration(F)

    def _bees(self, X, F, trials, idx, rng):
        """Neighbourhood search around sources ``idx`` (with repeats), greedy per source."""
        best = X[int(np.argmin(F))] if self.elite else None
        V = np.clip(neighbour_search(X, rng, idx, best), self.problem.lb, self.problem.ub)
        FV = yield V
        n = X.shape[0]
        if idx.size == n and np.array_equal(idx, np.arange(n)):  # employed bees: one per source
            X, F, better = greedy_select(X, F, V, FV)
            return X, F, np.where(better, 0, trials + 1)
        # several onlookers may pick one source: keep the best candidate of each source
        order = np.lexsort((FV, idx))
        first = np.ones(order.size, dtype=bool)
        first[1:] = idx[order][1:] != idx[order][:-1]
        sel = order[first]
        src = idx[sel]
        better = FV[sel] < F[src]
        win = src[better]
        X, F, trials = X.copy(), F.copy(), trials.copy()
        tried = np.zeros(n, dtype=bool)
        tried[idx] = True
        tried[win] = False
        trials[tried] += 1
        X[win], F[win], trials[win] = V[sel][better], FV[sel][better], 0
        return X, F, trials


def _positive(name: str, value) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"ibso: {name} must be a positive number, got {value!r}")
    return v


def _int_at_least(name: str, value, low: int) -> int:
    if isinstance(value, bool) or int(value) != value or value < low:
        raise InputError(f"ibso: {name} must be an integer >= {low}, got {value!r}")
    return int(value)
