"""Corridor seeds for the 3D path search, and distinct corridors among everything it evaluated.

The global search (IBSO) chooses which side of each peak and threat the path takes; its start
population decides which corridors it sees at all.  This module gives it one seed per *detour*
of every obstacle that interferes with the straight start-goal line: left of it, right of it
and over it (threats: cylinders and spheres; peaks: around at the height of the line, or over
the summit), each a start -> via point -> goal polyline turned into a control polygon and lifted
``2 d_s`` above the terrain; and one seed per *altitude slice*, a route around the obstacles'
cross-sections at the line's height plus an offset, which combines the choices for all
obstacles at once, of two kinds (``slices="both"``, default): the exact 2D shortest path
around one circle per obstacle at offsets 0, 40, 80, 140 m (:func:`slice_routes`), and the
shortest lattice path through the true cross-sections at the lowest offset where start and goal
connect and 40 and 100 m above it (:func:`grid_slice_routes`; the circles close valleys between
elongated peaks, the lattice misses gaps narrower than a cell: each finds corridors the other
does not).  The best seeds by
cost replace up to half of the start population.  Nothing here decides the route: the seeds
only widen the start, and the slice routes are also starts of the multi-start polish
(:mod:`planner.paths.refine3d`).

Corridor signature
    For each such obstacle, the side of the curve at its closest horizontal approach to the
    obstacle's centre (-1 right, +1 left, 0 over: nearer than the obstacle's footprint).  Two
    curves with different signatures are in different corridors (a coarse, conservative
    reading of homotopy: curves with the same signature may still differ).
    :meth:`CorridorMixin.distinct_candidates` returns the best evaluated curve of each of the
    ``k`` best signatures, for a multi-start local polish.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

__all__ = [
    "interfering_obstacles",
    "corridor_seeds",
    "slice_routes",
    "grid_slice_routes",
    "fit_route",
    "CorridorMixin",
    "SLICES",
]

#: how the altitude-slice routes are made (:meth:`CorridorMixin.routes`)
SLICES = ("both", "grid", "circles")


def _line(world):
    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    dh = (g - s)[:2]
    dh = dh / max(np.linalg.norm(dh), 1e-12)
    side = np.array([-dh[1], dh[0]])
    return s, g, dh, side


def interfering_obstacles(world, reach_m: float = 60.0) -> list[dict]:
    """Obstacles near the straight start-goal line: ``kind``, ``index``, centre ``xy``,
    footprint ``radius_m`` (threat: ``r + d_s``; peak: where it drops below the line's height
    minus ``2 d_s``), ``top_m``, and ``t`` (fraction along the line of the closest approach)."""
    s, g, dh, side = _line(world)
    ds = float(world.safe_distance_m)
    seg = g[:2] - s[:2]
    L2 = max(float(seg @ seg), 1e-12)
    out = []
    for i, th in enumerate(world.threats):
        c = np.array([th.x, th.y])
        t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
        base = s + t * (g - s)
        dist = float(np.linalg.norm(c - base[:2]))
        top = th.z_max if th.type == "cylinder" else th.z + th.r
        low = th.z_min if th.type == "cylinder" else th.z - th.r
        if dist < th.r + ds + reach_m and low - ds < base[2] < top + ds + reach_m:
            out.append(
                {"kind": "threat", "index": i, "xy": c, "radius_m": th.r + ds, "top_m": float(top), "t": t}
            )
    for i, pk in enumerate(world.peaks):
        c = np.array([pk.x, pk.y])
        t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
        base = s + t * (g - s)
        level = max(base[2] - 2.0 * ds, 1.0)
        if pk.h <= level:
            continue
        sig = max(pk.sx / np.sqrt(world.k1), pk.sy / np.sqrt(world.k2))
        foot = sig * np.sqrt(np.log(pk.h / level))
        if float(np.linalg.norm(c - base[:2])) < foot + reach_m:
            out.append(
                {"kind": "peak", "index": i, "xy": c, "radius_m": float(foot), "top_m": float(pk.h), "t": t}
            )
    return out


def corridor_seeds(world, n_ctrl: int, clearance_m: float = 15.0) -> tuple[np.ndarray, list]:
    """One control polygon per detour (left, right, over) of every interfering obstacle.

    Returns
    -------
    ctrl : ndarray, shape (K, n_ctrl + 2, 3)
        Start and goal included, inside the box, every control point at least ``d_s`` above
        the terrain below it.
    labels : list of str
        ``"threat 2 left"``, ``"peak 0 over"``, ...
    """
    from worlds.geometry import terrain_height

    s, g, dh, side = _line(world)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    ds = float(world.safe_distance_m)
    polys, labels = [], []
    frac = np.linspace(0.0, 1.0, n_ctrl + 2)[1:-1]
    for ob in interfering_obstacles(world):
        base = s + ob["t"] * (g - s)
        vias = {}
        for name, sgn in (("left", 1.0), ("right", -1.0)):
            xy = ob["xy"] + sgn * side * (ob["radius_m"] + clearance_m)
            vias[name] = np.array([xy[0], xy[1], base[2]])
        z_over = ob["top_m"] + ds + clearance_m
        if z_over < hi[2] - ds:
            vias["over"] = np.array([ob["xy"][0], ob["xy"][1], z_over])
        for name, v in vias.items():
            # the curve stays inside the control polygon's hull: push the via point outward
            v = base + 1.3 * (v - base)
            a, b = np.linalg.norm(v - s), np.linalg.norm(g - v)
            f = a / (a + b)
            pts = np.array(
                [s + (q / f) * (v - s) if q <= f else v + ((q - f) / (1 - f)) * (g - v) for q in frac]
            )
            pts = np.clip(pts, lo, hi)
            ground = terrain_height(world, pts[:, :2])
            pts[:, 2] = np.clip(np.maximum(pts[:, 2], ground + 2.0 * ds), lo[2], hi[2])
            polys.append(np.vstack([s, pts, g]))
            labels.append(f"{ob['kind']} {ob['index']} {name}")
    if not polys:
        return np.zeros((0, n_ctrl + 2, 3)), []
    return np.array(polys), labels


class CorridorMixin:
    """Mixed into :class:`~planner.paths.path3d.Path3DProblem` (``class P(CorridorMixin,
    Path3DProblem)``; a mixin, so that this module does not import the one that uses it):
    corridor seeds in the start population and an archive of every evaluated candidate (for
    :meth:`distinct_candidates`).

    Parameters
    ----------
    world, n_ctrl, **options
        As for ``Path3DProblem``.
    seeds : bool
        Put corridor seeds into the start population (the best of them by cost, up to half of
        the population, replacing uniform members).
    """

    # provided by the host class (Path3DProblem), declared for the type checker only
    world: Any
    n_ctrl: int
    B: np.ndarray
    encode: Callable[..., np.ndarray]
    decode: Callable[..., np.ndarray]

    def __init__(self, world, n_ctrl=None, seeds: bool = True, slices: str = "both", **options):
        super().__init__(world, n_ctrl=n_ctrl, **options)  # type: ignore[call-arg]
        if slices not in SLICES:
            from kernel.files import InputError

            raise InputError(f"path3d: slices must be one of {', '.join(SLICES)}, got {slices!r}")
        self.use_seeds = bool(seeds)
        self.slices = slices
        self.obstacles = interfering_obstacles(world)
        self._arch_X: list[np.ndarray] = []
        self._arch_F: list[np.ndarray] = []
        self.seed_labels: list[str] = []
        self.n_seed_evals = 0
        self._routes: list | None = None

    def routes(self) -> list:
        """The world's altitude-slice routes (computed once): :func:`slice_routes` and then
        :func:`grid_slice_routes` (``slices="both"``, default), or one of them (``"circles"``,
        ``"grid"``)."""
        if self._routes is None:
            routes = slice_routes(self.world) if self.slices in ("both", "circles") else []
            if self.slices in ("both", "grid"):
                routes += grid_slice_routes(self.world)
            self._routes = routes
        return self._routes

    def corridor_starts(self, k: int, n_ctrl: int) -> list[np.ndarray]:
        """Starts for a multi-start polish: the best evaluated candidates of the 2nd to
        ``k``-th corridor signatures (the 1st is the search's best) and every slice route
        fitted with ``n_ctrl`` interior control points."""
        out = self.distinct_candidates(k)[1:]
        return out + [fit_route(self.world, r, n_ctrl) for r in self.routes()]

    def initial_population(self, n: int, rng: np.random.Generator) -> np.ndarray:
        X = super().initial_population(n, rng)  # type: ignore[misc]
        if not self.use_seeds or n < 2:
            return X
        ctrl, labels = corridor_seeds(self.world, self.n_ctrl)
        routes = self.routes()
        if routes:
            ctrl = np.concatenate([ctrl, np.array([fit_route(self.world, r, self.n_ctrl) for r in routes])])
            labels = labels + [f"slice {i}" for i in range(len(routes))]
        if not labels:
            return X
        S = self.encode(ctrl)
        F = self._terms(S)["cost"]  # counted by the problem, reported as seed evaluations
        self.n_seed_evals += S.shape[0]
        keep = np.argsort(F, kind="stable")[: max(1, n // 2)]
        X[n - keep.size :] = S[keep]
        self.seed_labels = [labels[i] for i in keep]
        return X

    def _terms(self, X):
        terms = super()._terms(X)
        self._arch_X.append(np.array(X, float))
        self._arch_F.append(np.array(terms["cost"], float))
        return terms

    # ------------------------------------------------------------------ corridors
    def signature(self, X) -> np.ndarray:
        """Corridor signatures ``(S, n_obstacles)`` in {-1, 0, +1} (see the module text)."""
        X = np.atleast_2d(np.asarray(X, float))
        if not self.obstacles:
            return np.zeros((X.shape[0], 0), int)
        pts = (self.B @ self.decode(X))[..., :2]  # (S, m, 2)
        _, _, dh, side = _line(self.world)
        out = np.empty((X.shape[0], len(self.obstacles)), int)
        for j, ob in enumerate(self.obstacles):
            rel = pts - ob["xy"]
            dist = np.linalg.norm(rel, axis=2)
            k = dist.argmin(axis=1)
            r = rel[np.arange(X.shape[0]), k]
            sgn = np.where(r @ side > 0, 1, -1)
            out[:, j] = np.where(dist[np.arange(X.shape[0]), k] < ob["radius_m"], 0, -sgn)
        return out

    def distinct_candidates(self, k: int, pool: int = 400) -> list[np.ndarray]:
        """Control polygons of the best evaluated candidate of each of the ``k`` best
        corridor signatures (best first); looks at the ``pool`` best evaluations."""
        if not self._arch_X:
            return []
        X = np.concatenate(self._arch_X)
        F = np.concatenate(self._arch_F)
        order = np.argsort(F, kind="stable")[:pool]
        sig = self.signature(X[order])
        out, seen = [], set()
        for row, i in zip(sig, order):
            key = tuple(row)
            if key in seen:
                continue
            seen.add(key)
            out.append(self.decode(X[i]))
            if len(out) >= k:
                break
        return out


def slice_routes(world, lifts_m=(0.0, 40.0, 80.0, 140.0), spacing_m: float = 10.0) -> list:
    """Start-goal routes, one per altitude offset: the exact 2D shortest path
    (:mod:`planner.paths.exact2d`) around the horizontal cross-sections of the obstacles at the
    straight line's height plus the offset (each cross-section taken as a circle: a threat
    ``r + d_s``, a peak the circle around its ellipse where it rises above that height minus
    ``d_s``), flown at that height (the offset ramps in and out over the first and last
    quarter).  Different offsets give different corridors (higher: fewer, smaller obstacles);
    routes are only starts, the local polish and the certification decide.

    Returns
    -------
    list of ndarray (k, 3)
        Polylines from start to goal (duplicates removed).
    """
    from planner.paths.exact2d import shortest_path

    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    ds = float(world.safe_distance_m)
    seg = g[:2] - s[:2]
    L2 = max(float(seg @ seg), 1e-12)
    routes, seen = [], set()
    for lift in lifts_m:
        cs: list[np.ndarray] = []
        rs: list[float] = []
        for th in world.threats:
            c = np.array([th.x, th.y])
            t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
            z = s[2] + t * (g[2] - s[2]) + lift
            top = th.z_max if th.type == "cylinder" else th.z + th.r
            low = th.z_min if th.type == "cylinder" else th.z - th.r
            if low - ds <= z <= top + ds:
                rr = th.r if th.type == "cylinder" else np.sqrt(max(th.r**2 - (z - th.z) ** 2, 0.0))
                cs.append(c)
                rs.append(rr + ds)
        for pk in world.peaks:
            c = np.array([pk.x, pk.y])
            t = float(np.clip((c - s[:2]) @ seg / L2, 0.0, 1.0))
            level = s[2] + t * (g[2] - s[2]) + lift - ds
            if pk.h <= max(level, 1.0):
                continue
            sig = max(pk.sx / np.sqrt(world.k1), pk.sy / np.sqrt(world.k2))
            cs.append(c)
            rs.append(sig * np.sqrt(np.log(pk.h / max(level, 1.0))) + ds)
        C, R = np.array(cs, float).reshape(-1, 2), np.array(rs, float)
        free = (np.linalg.norm(C - s[:2], axis=1) > R) & (np.linalg.norm(C - g[:2], axis=1) > R)
        try:
            p2 = shortest_path(s[:2], g[:2], C[free], R[free], spacing_m=spacing_m)
        except ValueError:
            continue
        if not np.isfinite(p2.length_m):
            continue
        xy = np.clip(p2.polyline, lo[:2], hi[:2])
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        t = arc / max(arc[-1], 1e-12)
        z = s[2] + t * (g[2] - s[2]) + lift * np.minimum(1.0, np.minimum(4 * t, 4 * (1 - t)))
        route = np.column_stack([xy, np.clip(z, lo[2], hi[2])])
        key = tuple(
            np.round(route[len(route) // 4 :: max(1, len(route) // 4), :2] / 20.0).astype(int).ravel()
        )
        if key in seen:
            continue
        seen.add(key)
        routes.append(route)
    return routes


def _ramp_route(world, xy: np.ndarray, lift: float) -> np.ndarray:
    """A polyline ``xy (k, 2)`` from start to goal flown at the straight line's height plus
    ``lift`` (ramping in and out over the first and last quarter), clipped into the box."""
    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    xy = np.clip(xy, lo[:2], hi[:2])
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    t = arc / max(arc[-1], 1e-12)
    z = s[2] + t * (g[2] - s[2]) + lift * np.minimum(1.0, np.minimum(4 * t, 4 * (1 - t)))
    return np.column_stack([xy, np.clip(z, lo[2], hi[2])])


def grid_slice_routes(
    world,
    offsets_m=(0.0, 40.0, 100.0),
    step_m: float = 20.0,
    spacing_m: float = 10.0,
    max_nodes: int = 40_000,
) -> list:
    """Altitude-slice routes on the true cross-sections: at a level ``lift`` above the straight
    start-goal line (the line's height where each point projects onto it), a lattice node is
    free when the terrain under it is at least ``d_s`` below the level and no threat grown by
    ``d_s`` cuts the level there (a sphere's cross-section at that height, a cylinder's disc
    within its height band); the shortest 8-connected lattice path from start to goal
    (Dijkstra), pulled taut along lines of sight in the free lattice, flown at that level
    (ramped as in :func:`slice_routes`).  The levels: the lowest ``lift`` (in ``step_m``
    steps from 0) at which start and goal are connected, and that plus each of ``offsets_m``.

    Unlike :func:`slice_routes`, whose circles around each peak's ellipse can close a valley
    between elongated peaks, this reads the terrain itself, so the lowest open level is the
    valley corridor when one exists.  Lattice spacing ``spacing_m`` (coarsened to keep at most
    ``max_nodes`` nodes); a lattice can miss a gap narrower than a cell or see one that the
    curve cannot use: routes are only starts, the polish and the exact certification decide.

    Returns
    -------
    list of ndarray (k, 3)
        Polylines from start to goal (duplicates removed); empty when no level connects them.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, dijkstra

    from worlds.geometry import terrain_height

    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    ds = float(world.safe_distance_m)
    ext = hi[:2] - lo[:2]
    h = max(float(spacing_m), float(np.sqrt(ext[0] * ext[1] / max_nodes)))
    nx, ny = (int(v) + 1 for v in np.ceil(ext / h))
    xs, ys = lo[0] + h * np.arange(nx), lo[1] + h * np.arange(ny)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = terrain_height(world, np.column_stack([X.ravel(), Y.ravel()])).reshape(nx, ny)
    seg = g[:2] - s[:2]
    t = np.clip(((X - s[0]) * seg[0] + (Y - s[1]) * seg[1]) / max(float(seg @ seg), 1e-12), 0.0, 1.0)
    base = s[2] + t * (g[2] - s[2])  # the line's height at each node's projection
    ends = [tuple(np.clip(np.rint((p[:2] - lo[:2]) / h).astype(int), 0, (nx - 1, ny - 1))) for p in (s, g)]
    th = [(t_.type == "cylinder", t_) for t_ in world.threats]
    r2 = [(X - t_.x) ** 2 + (Y - t_.y) ** 2 for _, t_ in th]

    def free_at(lift: float) -> np.ndarray:
        zl = base + lift
        free = Z <= zl - ds
        for (cyl, t_), d2 in zip(th, r2):
            if cyl:
                free &= ~((zl >= t_.z_min - ds) & (zl <= t_.z_max + ds) & (d2 < (t_.r + ds) ** 2))
            else:
                free &= ~(d2 < (t_.r + ds) ** 2 - (zl - t_.z) ** 2)
        for i, j in ends:  # the ramp leaves and reaches the ends at their own heights
            free[max(0, i - 1) : i + 2, max(0, j - 1) : j + 2] = True
        return free

    idx = np.arange(nx * ny).reshape(nx, ny)
    src, dst = idx[ends[0]], idx[ends[1]]

    def lattice(free: np.ndarray):
        rows, cols, w = [], [], []
        for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
            j0, j1 = max(0, -dj), ny - max(0, dj)
            ok = free[: nx - di, j0:j1] & free[di:, j0 + dj : j1 + dj]
            rows.append(idx[: nx - di, j0:j1][ok])
            cols.append(idx[di:, j0 + dj : j1 + dj][ok])
            w.append(np.full(int(ok.sum()), h * np.hypot(di, dj)))
        r, c, ww = np.concatenate(rows), np.concatenate(cols), np.concatenate(w)
        return coo_matrix((np.r_[ww, ww], (np.r_[r, c], np.r_[c, r])), shape=(nx * ny, nx * ny)).tocsr()

    top = float(hi[2] - min(s[2], g[2]))
    first = None
    for lift in np.arange(0.0, top + 1e-9, float(step_m)):
        _, comp = connected_components(lattice(free_at(lift)), directed=False)
        if comp[src] == comp[dst]:
            first = float(lift)
            break
    if first is None:
        return []
    routes, seen = [], set()
    for lift in (first + float(o) for o in offsets_m):
        free = free_at(lift)
        dist, pred = dijkstra(lattice(free), indices=src, return_predecessors=True)
        if not np.isfinite(dist[dst]):
            continue
        path = [int(dst)]
        while path[-1] != src:
            path.append(int(pred[path[-1]]))
        P = np.column_stack([xs[np.array(path[::-1]) // ny], ys[np.array(path[::-1]) % ny]])
        P[0], P[-1] = s[:2], g[:2]
        xy = _pull_taut(P, free, lo[:2], h)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
        u = np.linspace(0.0, arc[-1], 60)
        xy = np.column_stack([np.interp(u, arc, xy[:, 0]), np.interp(u, arc, xy[:, 1])])
        route = _ramp_route(world, xy, lift)
        key = tuple(np.round(route[15::15, :2] / 20.0).astype(int).ravel())
        if key in seen:
            continue
        seen.add(key)
        routes.append(route)
    return routes


def _pull_taut(P: np.ndarray, free: np.ndarray, lo: np.ndarray, h: float) -> np.ndarray:
    """Greedy line-of-sight shortcuts of the lattice path ``P (k, 2)``: from each kept vertex,
    the farthest later one whose segment (sampled every ``h / 2``) stays on free nodes."""
    nx, ny = free.shape

    def visible(a, b) -> bool:
        n = int(np.ceil(np.linalg.norm(b - a) / (h / 2))) + 1
        q = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        i = np.clip(np.rint((q[:, 0] - lo[0]) / h).astype(int), 0, nx - 1)
        j = np.clip(np.rint((q[:, 1] - lo[1]) / h).astype(int), 0, ny - 1)
        return bool(free[i, j].all())

    keep, k = [0], 0
    while k < len(P) - 1:
        m = len(P) - 1
        while m > k + 1 and not visible(P[k], P[m]):
            m -= 1
        keep.append(m)
        k = m
    return P[keep]


def fit_route(world, route: np.ndarray, n_ctrl: int, n_samples: int = 200) -> np.ndarray:
    """A control polygon ``(n_ctrl + 2, 3)`` whose curve follows ``route`` (least squares at
    equal arc length, ends pinned), every control point lifted ``2 d_s`` above the terrain."""
    from planner.paths.bspline import ClampedBSpline
    from worlds.geometry import terrain_height

    route = np.asarray(route, float)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))])
    u = np.linspace(0.0, 1.0, n_samples)
    target = np.column_stack([np.interp(u * arc[-1], arc, route[:, k]) for k in range(3)])
    sp = ClampedBSpline(n_ctrl + 2, 3)
    B = sp.design(u)
    rhs = target - np.outer(B[:, 0], route[0]) - np.outer(B[:, -1], route[-1])
    inner, *_ = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)
    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    inner = np.clip(inner, lo, hi)
    ground = terrain_height(world, inner[:, :2])
    inner[:, 2] = np.clip(np.maximum(inner[:, 2], ground + 2.0 * float(world.safe_distance_m)), lo[2], hi[2])
    return np.vstack([route[:1], inner, route[-1:]])
