"""Corridor-aware search over the paper's SE-line model: which side of each circle, then how short.

The SE-line model (:mod:`planner.paths.path2d`, D = 30 offsets) has one local optimum per
*corridor*: an x'-monotone path's homotopy class among the circles is fixed by the side
(above or below in the SE frame) on which it passes each circle whose centre lies between S and
E, and inside a corridor a local method shortens the path to the corridor's optimum.  A global
optimizer alone tends to settle in whichever corridor its swarm first fills (on the built-in
2d-b every IBSO run ends in the second-best one).  This module wraps any registry optimizer
(IBSO by default) in named stages, each switchable (:class:`CorridorSettings`) and reported
separately:

``graph_seeds``
    Candidate corridors from the exact tangent visibility graph (:mod:`planner.paths.exact2d`):
    the shortest path through each graph node (Dijkstra from S and from E, the "via-node"
    alternatives of road routing), ordered by length, one per distinct side signature, up to
    ``n_corridors``.  Each candidate's crossings with the D lines become starting points of the
    swarm (at most ``seed_share`` of it; the rest are the model's smooth random starts), so the
    swarm starts in several good corridors instead of near the straight line.
``lamarck``
    Local shortening of the carried candidates inside their corridor before each swarm round:
    SLSQP on the length under the clearance constraints (:func:`planner.paths.path2d.polish`);
    the shortened encodings are what the swarm starts from (Lamarckian: the improvement goes
    back into the population, not only into the answer).
``swarm``
    The optimizer's rounds (on by default; off only to measure what the swarm adds over the
    graph seeds and the shortening, which then are the whole search).
``niching``
    The search runs in ``rounds`` swarm rounds (restarts with fresh random starts); every
    evaluated point is filed by its side signature, and the best point of each of the
    ``n_keep`` best corridors is carried into the next round (and into the final polish), so a
    corridor that is second after the swarm but first after shortening is not lost.  Off: only
    the single best point is carried.
``polish``
    SLSQP of the carried candidates after the last round (their evaluations are counted); the
    shortest collision-free one is the answer.

Evaluations of every stage count against one budget (SLSQP: ``nfev + njev``, as
:func:`planner.paths.path2d.polish`); the graph stage costs no path evaluations but its time is
in the wall time.  With every stage off this is the plain optimizer run.
"""

from __future__ import annotations

import logging
import time
from dataclasses import asdict, dataclass, fields, replace
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from kernel.files import InputError
from planner.core.problem import Problem
from planner.core.result import History, Result
from planner.paths.exact2d import tangent_graph

__all__ = [
    "CorridorSettings",
    "STAGES",
    "SideSignature",
    "corridor_candidates",
    "corridor_search",
    "CorridorSearch",
    "shorten",
]

log = logging.getLogger(__name__)

#: the switchable stages, in the order they act
STAGES = ("graph_seeds", "lamarck", "swarm", "niching", "polish")
#: feasibility tolerance on the clearance (m), as in path2d
_FEAS_TOL_M = 1e-9
#: graph nodes examined for via-node alternatives (distinct via lengths)
_VIA_LIMIT = 400


@dataclass(frozen=True)
class CorridorSettings:
    """The stages and their few knobs (defaults chosen on the tune split of the map set,
    ``scripts/bench_path2d.py``, docs/path2d.md).

    Attributes
    ----------
    graph_seeds, lamarck, swarm, niching, polish : bool
        The stages (module docstring).
    n_corridors : int
        Distinct corridors taken from the tangent graph.
    rounds : int
        Swarm rounds (the budget is split evenly between them).
    n_keep : int
        Corridors carried between rounds, shortened, polished.
    seed_share : float
        At most this share of a swarm's starting points are seeds.
    jitter : float
        Std of the seeds' copies around a seed, as a fraction of the mean line width.
    lamarck_maxiter, polish_maxiter : int
        SLSQP iterations per shortening.
    """

    graph_seeds: bool = True
    lamarck: bool = True
    swarm: bool = True
    niching: bool = True
    polish: bool = True
    n_corridors: int = 6
    rounds: int = 1
    n_keep: int = 3
    seed_share: float = 0.5
    jitter: float = 0.01
    lamarck_maxiter: int = 60
    polish_maxiter: int = 200

    def __post_init__(self):
        for name in ("n_corridors", "rounds", "n_keep", "lamarck_maxiter", "polish_maxiter"):
            v = getattr(self, name)
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise InputError(f"corridors: {name} must be an integer >= 1, got {v!r}")
        if not 0.0 < self.seed_share <= 1.0:
            raise InputError(f"corridors: seed_share must be in (0, 1], got {self.seed_share!r}")
        if not (np.isfinite(self.jitter) and self.jitter >= 0):
            raise InputError(f"corridors: jitter must be >= 0, got {self.jitter!r}")
        if not self.swarm and not self.graph_seeds:
            raise InputError("corridors: swarm=off needs graph_seeds=on (nothing would search)")

    @classmethod
    def off(cls) -> CorridorSettings:
        """Every stage off, one round: the plain optimizer."""
        return cls(graph_seeds=False, lamarck=False, niching=False, polish=False, rounds=1)

    @classmethod
    def parse(cls, spec: str, base: CorridorSettings | None = None) -> CorridorSettings:
        """``"lamarck=off,rounds=1"`` -> settings (over ``base``, default the defaults);
        ``"off"`` -> :meth:`off`.  Unknown keys or values raise :class:`InputError`."""
        s = base or cls()
        spec = spec.strip()
        if spec in ("", "default", "on"):
            return s
        if spec == "off":
            return cls.off()
        types = {f.name: f.type for f in fields(cls)}
        kw: dict[str, Any] = {}  # field name -> value of that field's type
        for item in spec.split(","):
            key, sep, value = (t.strip() for t in item.partition("="))
            if not sep or key not in types:
                raise InputError(
                    f"--corridors: expected KEY=VALUE with KEY one of {', '.join(types)}, got {item!r}"
                )
            if key in STAGES:
                if value not in ("on", "off", "true", "false", "1", "0"):
                    raise InputError(f"--corridors: {key} must be on or off, got {value!r}")
                kw[key] = value in ("on", "true", "1")
            else:
                try:
                    kw[key] = float(value) if key in ("seed_share", "jitter") else int(value)
                except ValueError:
                    raise InputError(f"--corridors: {key} must be a number, got {value!r}") from None
        return replace(s, **kw)

    def to_dict(self) -> dict:
        return asdict(self)


# --------------------------------------------------------------------- signatures
def _first_crossing(Q: np.ndarray, xs: np.ndarray):
    """y' of a local polyline ``Q (n, 2)`` where it first reaches each ``x' in xs (m,)``.

    Returns ``(y (m,), reached (m,) bool)``.
    """
    x, y = Q[:, 0], Q[:, 1]
    s = (x[None, :-1] - xs[:, None]) * (x[None, 1:] - xs[:, None]) <= 0  # (m, n-1)
    reached = s.any(axis=1)
    k = np.argmax(s, axis=1)
    dx = x[k + 1] - x[k]
    f = np.where(dx != 0, (xs - x[k]) / np.where(dx != 0, dx, 1.0), 0.0)
    return y[k] + f * (y[k + 1] - y[k]), reached


class SideSignature:
    """Which side of each circle an encoded path passes: its corridor.

    For the circles whose centre lies strictly between S and E along SE (``0 < c_x' < |SE|``)
    the signature bit is ``y'(c_x') > c_y'``, with ``y'`` the path's offset interpolated
    between the lines.  For the model's x'-monotone paths these bits fix the homotopy class.
    """

    def __init__(self, problem):
        self.problem = problem
        c = problem.frame.to_local(problem.centers).reshape(-1, 2)
        L = problem.frame.length_m
        keep = (c[:, 0] > 0) & (c[:, 0] < L)
        self.index = np.nonzero(keep)[0]
        self.cx, self.cy = c[keep, 0], c[keep, 1]
        h = problem.frame.length_m / (problem.n_lines + 1)
        k = np.minimum((self.cx // h).astype(int), problem.n_lines)
        self._k = k
        self._f = self.cx / h - k

    def of(self, X) -> np.ndarray:
        """Side bits of decision vectors ``X (P, D)``, shape ``(P, m)`` bool."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        Y = np.zeros((X.shape[0], X.shape[1] + 2))
        Y[:, 1:-1] = X
        y = (1 - self._f) * Y[:, self._k] + self._f * Y[:, self._k + 1]
        return y > self.cy

    def of_polyline(self, Q_local: np.ndarray) -> np.ndarray:
        """Side bits of a local-frame polyline from S to E, shape (m,) bool."""
        y, _ = _first_crossing(Q_local, self.cx)
        return y > self.cy


# ----------------------------------------------------------------- graph corridors
def corridor_candidates(problem, k: int, limit: int = _VIA_LIMIT):
    """Up to ``k`` corridors from the tangent graph, shortest first.

    The via-node alternatives: for each graph node ``v`` (in order of ``d(S, v) + d(v, E)``) the
    shortest path S -> v -> E, kept when its side signature is new.

    Returns
    -------
    X : ndarray, shape (k', D)
        Each corridor's crossings with the lines (clipped to the bounds), ``k' <= k``.
    lengths : ndarray, shape (k',)
        Each via path's length (m).
    """
    sig = SideSignature(problem)
    frame = problem.frame
    g = tangent_graph(frame.start, frame.goal, problem.centers, problem.radii)
    dS, pS = dijkstra(g.matrix, directed=False, indices=0, return_predecessors=True)
    dE, pE = dijkstra(g.matrix, directed=False, indices=1, return_predecessors=True)
    tot = dS + dE
    ok = np.nonzero(np.isfinite(tot))[0]
    order = ok[np.argsort(tot[ok], kind="stable")]
    # nodes on one path share its length: examine one node per distinct via length
    vals = tot[order]
    first = np.ones(order.size, dtype=bool)
    first[1:] = np.diff(vals) > 1e-9 * max(1.0, float(vals[0]) if vals.size else 1.0)
    order = order[first][:limit]
    spacing = frame.length_m / 400.0
    seen, rough_seen, X, lengths = set(), set(), [], []
    for v in order.tolist():
        seq = _walk(pS, v)[::-1] + _walk(pE, v)[1:]
        # a first, cheap signature from the node points (arcs as chords), then the exact one
        rough = sig.of_polyline(frame.to_local(g.points[seq])).tobytes()
        if rough in rough_seen:
            continue
        rough_seen.add(rough)
        Q = frame.to_local(g.polyline(g.pieces(seq), spacing))
        key = sig.of_polyline(Q).tobytes()
        if key in seen:
            continue
        seen.add(key)
        y, reached = _first_crossing(Q, problem.x_local)
        if not reached.all():
            continue
        X.append(np.clip(y, problem.lb, problem.ub))
        lengths.append(float(tot[v]))
        if len(X) == k:
            break
    D = problem.n_var
    return np.array(X).reshape(-1, D), np.array(lengths)


def _walk(pred, v) -> list[int]:
    """Nodes from ``v`` back to the Dijkstra source."""
    out = [int(v)]
    while pred[out[-1]] >= 0:
        out.append(int(pred[out[-1]]))
    return out


# ----------------------------------------------------------------- swarm rounds
class _Round(Problem):
    """The SE-line problem as one swarm round sees it: seeded first starts and an archive.

    ``initial_population`` returns the seeds (and jittered copies, up to ``share`` of the
    starts) on its first call only, then the model's own starts (scouts and restarts get
    fresh random paths); every evaluated batch is kept for :meth:`best_per_corridor`.
    """

    def __init__(self, base, seeds: np.ndarray, share: float, jitter: float):
        super().__init__(base.lb, base.ub, name=base.name)
        self.base = base
        self.seeds = np.asarray(seeds, dtype=float).reshape(-1, base.n_var)
        self.share = share
        self.jitter = jitter
        self._first = True
        self._X: list[np.ndarray] = []
        self._F: list[np.ndarray] = []

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        if not self._first or not len(self.seeds):
            return self.base.initial_population(n, rng)
        self._first = False
        m = max(1, int(self.share * n)) if n > 1 else 1
        m = max(m, min(len(self.seeds), n)) if n > 1 else 1
        idx = np.arange(m) % len(self.seeds)
        S = self.seeds[idx].copy()
        copies = np.arange(m) >= len(self.seeds)
        if copies.any():
            sd = self.jitter * float(np.mean(self.base.width))
            S[copies] += rng.normal(0.0, sd, (int(copies.sum()), self.n_var))
        S = np.clip(S, self.lb, self.ub)
        if m >= n:
            return S[:n]
        return np.vstack([S, self.base.initial_population(n - m, rng)])

    def _evaluate(self, X):
        F = self.base.evaluate(X)
        self._X.append(np.array(X))
        self._F.append(F)
        return F

    def _evaluate_terms(self, X):
        return self.base.evaluate_terms(X)

    def best_per_corridor(self, sig: SideSignature, n: int, pool: int = 4000):
        """The best evaluated point of each of the ``n`` best corridors: (X (n', D), F (n',))."""
        if not self._X:
            return np.empty((0, self.n_var)), np.empty(0)
        X, F = np.concatenate(self._X), np.concatenate(self._F)
        top = np.argsort(F, kind="stable")[:pool]
        X, F = X[top], F[top]
        keys = np.packbits(sig.of(X), axis=1) if sig.cx.size else np.zeros((len(X), 1), np.uint8)
        _, first = np.unique(keys, axis=0, return_index=True)  # first = best (sorted by F)
        first = np.sort(first)[:n]
        return X[first], F[first]


@dataclass(frozen=True)
class CorridorSearch:
    """What :func:`corridor_search` returns.

    Attributes
    ----------
    x : ndarray, shape (D,)
        The answer (after the polish stage when on).
    result : Result
        The optimizer rounds and the shortening stages merged: one history with the evaluation
        counts offset, ``n_evals`` = rounds + lamarck (the polish is in ``polish_evals``),
        ``wall_time_s`` = the whole search.
    polish_evals : int
    stages : dict
        Per stage: evaluations, seconds and what it found (JSON-able).
    """

    x: np.ndarray
    result: Result
    polish_evals: int
    stages: dict


class _OutOfBudget(Exception):
    pass


def shorten(problem, x, maxiter: int = 200, max_evals: int | None = None):
    """Shorten one path inside its corridor: SLSQP on the length under the clearance
    constraints (analytic gradients, ``SELineProblem.smooth_model``), from ``x``.

    As :func:`planner.paths.path2d.polish` (the result is kept only if it is collision-free and
    shorter, or if ``x`` collides and it does not), with a hard budget: each call of the length
    or of its gradient counts one evaluation (the constraints are evaluated at the same
    points), and SLSQP is stopped at ``max_evals``; then the shortest collision-free iterate
    seen is used.

    Returns
    -------
    x : ndarray, shape (D,)
    n_evals : int
    """
    from scipy.optimize import minimize as sp_minimize

    x = np.asarray(x, dtype=float)
    cap = np.inf if max_evals is None else int(max_evals)
    if cap < 2:
        return x, 0
    fun, jac, cons, cons_jac = problem.smooth_model(1e-7 * problem.frame.length_m)
    count = [0]
    seen = []  # (length, x) of the collision-free iterates

    def f(z):
        count[0] += 1
        if count[0] > cap:
            raise _OutOfBudget
        return fun(z)

    def g(z):
        count[0] += 1
        if count[0] > cap:
            raise _OutOfBudget
        return jac(z)

    def c(z):
        v = cons(z)
        if v.size == 0 or v.min() >= 0:
            seen.append((fun(z), np.array(z)))
        return v

    constraints = [{"type": "ineq", "fun": c, "jac": cons_jac}] if problem._k_near.size else []
    try:
        res = sp_minimize(
            f,
            x,
            jac=g,
            method="SLSQP",
            bounds=list(zip(problem.lb, problem.ub)),
            constraints=constraints,
            options={"maxiter": int(maxiter), "ftol": 1e-10},
        )
        new = res.x
    except _OutOfBudget:
        new = min(seen, key=lambda t: t[0])[1] if seen else x
    n_evals = int(min(count[0], cap))
    new = np.clip(new, problem.lb, problem.ub)
    t = problem.evaluate_terms(np.vstack([x, new]))
    ok = t["min_clearance_m"] >= problem.world.safe_distance_m - _FEAS_TOL_M
    if ok[1] and (not ok[0] or t["length_m"][1] < t["length_m"][0]):
        return new, n_evals
    return x, n_evals


def _feasible_length(problem, X):
    t = problem.evaluate_terms(np.atleast_2d(X))
    ok = t["min_clearance_m"] >= problem.world.safe_distance_m - _FEAS_TOL_M
    return np.where(ok, t["length_m"], np.inf), t["cost"]


def corridor_search(
    problem, optimizer="ibso", evals: int = 5_000, rng=None, settings: CorridorSettings | None = None, **hyper
) -> CorridorSearch:
    """Run the stages (module docstring) around ``optimizer`` under ``evals`` evaluations.

    Parameters
    ----------
    problem : SELineProblem
    optimizer : str
        Registry name; ``hyper`` are its hyper-parameters.
    evals : int
        The budget of every stage together (never exceeded; the polish reserve it does not
        use is left unspent).
    rng : numpy.random.Generator, int or None
    settings : CorridorSettings, optional
    """
    from planner.optimizers.base import normalize_rng

    s = settings or CorridorSettings()
    gen, _ = normalize_rng(rng)
    t_start = time.perf_counter()
    run = _Search(problem, s, evals)
    if s.graph_seeds:
        t0 = time.perf_counter()
        run.pool, via = corridor_candidates(problem, s.n_corridors)
        run.stages["graph_seeds"].update(
            time_s=time.perf_counter() - t0, corridors=len(run.pool), via_lengths_m=via.tolist()
        )
    n_rounds = s.rounds if (s.niching or s.rounds > 1) else 1
    for r in range(n_rounds):
        if s.lamarck and len(run.pool):
            run.lamarck(n_rounds - r + 1)
        if len(run.pool):
            run.consider(run.pool)
        budget = (evals - run.used - run.polish_reserve) // (n_rounds - r)
        if budget < 1 or not s.swarm:
            break
        run.swarm_round(optimizer, int(budget), gen, hyper)
    polish_evals = run.polish() if s.polish else 0
    best_x = run.best_x
    if best_x is None and run.results:  # nothing feasible anywhere: the optimizer's best cost
        best_x = min((res for _, res in run.results), key=lambda r: r.f).x
    elif best_x is None:
        best_x = run.pool[0]
    stages = run.stages
    result = _merge(
        run.results, problem, best_x, stages["lamarck"]["evals"], time.perf_counter() - t_start, optimizer
    )
    stages["swarm"].update(rounds=len(run.results), evals=int(sum(r.n_evals for _, r in run.results)))
    return CorridorSearch(np.asarray(best_x, dtype=float), result, polish_evals, stages)


class _Search:
    """The state of one :func:`corridor_search`: the corridor pool, the best collision-free
    answer so far (by feasible length, then cost), evaluations used and the stage reports."""

    def __init__(self, problem, settings: CorridorSettings, evals: int):
        s = settings
        self.problem, self.s, self.evals = problem, s, int(evals)
        self.sig = SideSignature(problem)
        self.stages = {name: {"on": bool(getattr(s, name)), "evals": 0, "time_s": 0.0} for name in STAGES}
        self.used = 0
        self.pool = np.empty((0, problem.n_var))
        self.polish_reserve = min(2 * s.polish_maxiter * s.n_keep, evals // 10) if s.polish else 0
        self.results: list = []
        self.best_x: np.ndarray | None = None
        self.best_key = (np.inf, np.inf)  # (feasible length, cost)

    def consider(self, X) -> None:
        Lf, cost = _feasible_length(self.problem, X)
        for x, lf, c in zip(np.atleast_2d(X), Lf, cost):
            if (lf, c) < self.best_key:
                self.best_x, self.best_key = x.copy(), (float(lf), float(c))

    def lamarck(self, rounds_left: int) -> None:
        """Shorten the first ``n_keep`` members of the pool (each within its share of what is
        left of the budget)."""
        t0 = time.perf_counter()
        out = []
        for x in self.pool[: self.s.n_keep]:
            room = (self.evals - self.used - self.polish_reserve) // rounds_left
            xn, e = shorten(self.problem, x, self.s.lamarck_maxiter, max_evals=room)
            self.used += e
            self.stages["lamarck"]["evals"] += e
            out.append(xn)
        self.pool = np.vstack([np.array(out).reshape(-1, self.problem.n_var), self.pool[self.s.n_keep :]])
        self.stages["lamarck"]["time_s"] += time.perf_counter() - t0

    def swarm_round(self, optimizer, budget: int, gen, hyper: dict) -> None:
        """One optimizer round seeded with the pool; the next pool is the round's best per
        corridor and the earlier pool's members of other corridors (niching), or the best."""
        from planner import minimize

        s, sig = self.s, self.sig
        rp = _Round(self.problem, self.pool, s.seed_share, s.jitter)
        res = minimize(rp, optimizer, budget, rng=gen, **hyper)
        self.results.append((self.used, res))
        self.used += res.n_evals
        Xc, _ = rp.best_per_corridor(sig, s.n_keep if s.niching else 1)
        self.consider(Xc)
        self.consider(res.x)
        if s.niching:
            # the carried corridors: the round's best per corridor, then the earlier pool's
            # (already shortened) members of other corridors
            keys = {np.packbits(b).tobytes() for b in sig.of(Xc)}
            rest = [x for x in self.pool if np.packbits(sig.of(x)[0]).tobytes() not in keys]
            self.pool = np.vstack([Xc] + ([np.array(rest)] if rest else []))
        else:
            self.pool = np.atleast_2d(self.best_x if self.best_x is not None else res.x)
        self.stages["niching"]["corridors_seen"] = int(len(Xc))

    def polish(self) -> int:
        """Shorten the kept corridors (niching) or the best; returns the evaluations used."""
        t0 = time.perf_counter()
        if self.s.niching:
            cands = self.pool[: self.s.n_keep]
        elif self.best_x is not None:
            cands = np.atleast_2d(self.best_x)
        else:  # nothing was evaluated (no seeds, no swarm): nothing to polish
            cands = self.pool[:0]
        polish_evals = 0
        for x in cands:
            xn, e = shorten(
                self.problem, x, self.s.polish_maxiter, max_evals=self.evals - self.used - polish_evals
            )
            polish_evals += e
            self.consider(xn)
        self.stages["polish"].update(evals=polish_evals, time_s=time.perf_counter() - t0)
        return polish_evals


def _merge(results, problem, x, lamarck_evals, wall_s, optimizer) -> Result:
    """One Result from the rounds: histories joined with their evaluation offsets."""
    f = float(problem.evaluate(np.atleast_2d(x))[0])
    terms = {k: float(v[0]) for k, v in problem.evaluate_terms(np.atleast_2d(x)).items()}
    if not results:  # swarm off: the graph seeds and their shortening
        n = int(lamarck_evals)
        return Result(
            x=np.asarray(x, dtype=float).copy(),
            f=f,
            n_evals=n,
            n_iter=0,
            wall_time_s=wall_s,
            seed=None,
            stop_reason="no swarm",
            history=History(np.array([n]), np.array([f]), np.array([f])),
            optimizer=str(optimizer),
            problem=problem.name,
            terms=terms,
        )
    ev, best, mean = [], [], []
    run_best = np.inf
    for offset, res in results:
        h = res.history
        ev.append(h.n_evals + offset)
        run_best_h = np.minimum.accumulate(np.minimum(h.best, run_best))
        best.append(run_best_h)
        mean.append(h.mean)
        run_best = float(run_best_h[-1]) if len(run_best_h) else run_best
    last = results[-1][1]
    n_evals = int(sum(r.n_evals for _, r in results)) + int(lamarck_evals)
    return Result(
        x=np.asarray(x, dtype=float).copy(),
        f=f,
        n_evals=n_evals,
        n_iter=int(sum(r.n_iter for _, r in results)),
        wall_time_s=wall_s,
        seed=last.seed,
        stop_reason=last.stop_reason,
        history=History(np.concatenate(ev).astype(int), np.concatenate(best), np.concatenate(mean)),
        optimizer=last.optimizer,
        problem=problem.name,
        terms=terms,
        evals_to_best=last.evals_to_best,
        iter_to_best=last.iter_to_best,
    )
