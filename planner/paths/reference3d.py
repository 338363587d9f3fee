"""A reference shortest feasible path length per 3D world, by a method independent of the
B-spline planners: a grid search for the route, then a projected elastic band.

References: Dijkstra, E. W. (1959). A note on two problems in connexion with graphs. Numerische
Mathematik 1, 269-271 (the grid search, :func:`worlds.search.grid_shortest_path`); Quinlan, S. &
Khatib, O. (1993). Elastic bands: connecting path planning and control. ICRA (the band); the
projection step is Rosen's gradient projection (1960) for the clearance constraint.

Method
    1. Route: the shortest path on a 3D grid of spacing ``h`` whose free nodes have clearance
       ``>= d_s + h sqrt(3)/2``, shortcut and relaxed (`worlds.search`).  It fixes the
       homotopy class (which side of each peak and threat the path passes).
    2. Band: the route is resampled into a polyline with ``K`` vertices and pulled taut:
       each iteration moves every interior vertex half-way toward the midpoint of its
       neighbours (a gradient step on the sum of squared segment lengths, which at equal
       spacing shortens the path) and then projects every vertex whose clearance ``d`` is below
       the target ``tau`` outward along the surface normal ``(p - nearest) / |p - nearest|`` by
       ``tau - d`` (exact for locally flat surfaces, repeated until it holds); every ``25``
       iterations the vertices are re-spaced evenly by arc length.
    3. Two bands give a bracket for the *local* optimum of that homotopy class:
       upper: ``tau = d_s + 0.02 m`` (then 0.1, 0.5 m, and finally ``ell/2``, ``ell`` the
       longest segment, if a tighter band cannot be certified); :func:`polyline_feasible`
       proves clearance ``>= d_s`` on every segment by Lipschitz bisection (clearance is
       1-Lipschitz, a straight piece of length ``ell`` between clearances ``d_a``, ``d_b`` keeps
       ``(d_a + d_b - ell)/2``): the polyline is a certified feasible path and its length
       ``L_up`` an upper bound of the optimum.
       relaxed: ``tau = d_s`` at the vertices only.  Any feasible curve, sampled at vertices
       on it, gives a polyline that satisfies this constraint and is no longer than the
       curve, so this relaxation's optimum is ``<= OPT``; the band's local result ``L_lo`` is
       that optimum up to the band's own convergence (reported ``L_lo`` is an *estimate* of a
       lower bound, not a proof: the band is a local method).
    The reference is ``L_up`` with the bracket ``[L_lo, L_up]``; global optimality rests on the
    grid search having picked the best homotopy class (also tried: several grid spacings,
    the shortest is kept).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from kernel.files import InputError
from worlds.model import World3D

__all__ = ["Reference", "reference_length", "elastic_band", "polyline_feasible", "proven_lower_bound"]

log = logging.getLogger(__name__)
TOL_M = 1e-3


@dataclass(frozen=True)
class Reference:
    """A reference optimum with its bracket.

    Attributes
    ----------
    length_m : float
        ``L_up``: length of a certified feasible polyline.
    lower_m : float
        ``L_lo``: relaxed band length (estimate of a lower bound of the local optimum).
    grid_length_m : float
        Length of the grid route before the band.
    points : ndarray, shape (K, 3)
        The certified polyline.
    grid_spacing_m : float or None
        Spacing of the grid route the band started from (None for an extra route).
    n_vertices : int
    start : str
        Which start route gave the shortest band.
    """

    length_m: float
    lower_m: float
    grid_length_m: float
    points: np.ndarray
    grid_spacing_m: float | None
    n_vertices: int
    start: str = ""

    def to_dict(self) -> dict:
        return {
            "length_m": self.length_m,
            "lower_m": self.lower_m,
            "bracket_width_m": self.length_m - self.lower_m,
            "grid_length_m": self.grid_length_m,
            "grid_spacing_m": self.grid_spacing_m,
            "n_vertices": self.n_vertices,
            "start": self.start,
            "points": self.points.tolist(),
        }


def _length(p: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _respace(p: np.ndarray, k: int) -> np.ndarray:
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    t = np.linspace(0.0, s[-1], k)
    return np.column_stack([np.interp(t, s, p[:, j]) for j in range(3)])


def polyline_feasible(world: World3D, p: np.ndarray, max_levels: int = 30) -> tuple[bool, float]:
    """Certify a polyline: clearance ``>= d_s`` on every point of every segment.

    A straight piece of length ``ell`` between points of clearance ``d_a``, ``d_b`` keeps
    ``(d_a + d_b - ell)/2 - tol`` (1-Lipschitz); pieces whose bound is below ``d_s`` are bisected
    until proven, or until a sample below ``d_s`` (or the depth limit) disproves it.

    Returns
    -------
    feasible : bool
    lower_bound_m : float
        Proven lower bound of the clearance along the polyline (when feasible).
    """
    from worlds.geometry import clearance

    d_s = float(world.safe_distance_m)
    a, b = np.asarray(p[:-1], float), np.asarray(p[1:], float)
    da, db = clearance(world, a), clearance(world, b)
    lb_all = []
    for _ in range(max_levels + 1):
        ell = np.linalg.norm(b - a, axis=1)
        lb = (da + db - ell) / 2 - TOL_M
        ok = lb >= d_s
        lb_all.append(lb[ok])
        if min(da.min(initial=np.inf), db.min(initial=np.inf)) < d_s:
            return False, float(min(da.min(), db.min()))
        if ok.all():
            return True, float(np.concatenate(lb_all).min())
        a, b, da, db = a[~ok], b[~ok], da[~ok], db[~ok]
        m = (a + b) / 2
        dm = clearance(world, m)
        a, b = np.vstack([a, m]), np.vstack([m, b])
        da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
    return False, float(lb.min())


def elastic_band(
    world: World3D,
    route: np.ndarray,
    n_vertices: int = 400,
    margin_m: float | None = None,
    n_iter: int = 400,
    rel_tol: float = 1e-6,
    field=None,
) -> np.ndarray:
    """Pull a route taut under the clearance constraint (see the module text).

    Coarse to fine: the band is solved with 25, 50, 100, ... vertices up to ``n_vertices``,
    each level started from the previous one (plain Laplacian shortening needs O(K^2)
    iterations from scratch).

    Parameters
    ----------
    world : World3D
    route : ndarray, shape (k, 3)
        A start-to-goal polyline in the homotopy class to refine.
    n_vertices : int
    margin_m : float or None
        Vertex target ``d_s + margin_m``; ``None`` means ``ell/2 + 2 tol`` with ``ell`` the
        longest segment (feasible by the plain Lipschitz rule), ``0`` the relaxation.
    n_iter : int
        Iterations per level at most.
    rel_tol : float
        A level stops when 25 iterations shorten the band by less than this fraction.
    field : object or None
        A fast clearance (``clearance_and_gradient``, ``optimistic_bound_at``, e.g.
        ``worlds.field.ClearanceField``) for the band's moves, with the target raised by its
        optimistic error; ``None``: the exact clearance.  Only the moves use it: the
        certification of the result (:func:`polyline_feasible`) is exact either way.

    Returns
    -------
    points : ndarray, shape (n_vertices, 3)
    """
    levels = []
    k = int(n_vertices)
    while k > 25:
        levels.append(k)
        k //= 2
    levels.append(max(k, 3))
    p = np.asarray(route, float)
    for k in levels[::-1]:
        p = _band_level(world, _respace(p, k), margin_m, n_iter, rel_tol, field)
    return p


def _band_level(
    world: World3D, p: np.ndarray, margin_m: float | None, n_iter: int, rel_tol: float, field=None
) -> np.ndarray:
    from worlds.geometry import clearance, clearance_details

    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    d_s = float(world.safe_distance_m)
    last = _length(p)
    for it in range(n_iter):
        if it % 25 == 0 and it:
            now = _length(p)
            if last - now < rel_tol * now:
                break  # (before re-spacing: the projected band is kept)
            last = now
            p = _respace(p, p.shape[0])
        p[1:-1] += 0.5 * ((p[:-2] + p[2:]) / 2 - p[1:-1])
        ell = float(np.linalg.norm(np.diff(p, axis=0), axis=1).max())
        tau = d_s + (ell / 2 + 2 * TOL_M if margin_m is None else margin_m)
        if field is not None:
            tau += float(field.optimistic_bound_at(tau))
        for _ in range(8):
            inner = p[1:-1]
            if field is not None:
                d, grad = field.clearance_and_gradient(inner)
                low = np.flatnonzero(d < tau)
                if low.size == 0:
                    break
                g = grad[low]
                gn = np.linalg.norm(g, axis=1)
                g = np.where(
                    gn[:, None] > 1e-12, g / np.maximum(gn, 1e-12)[:, None], np.array([0.0, 0.0, 1.0])
                )
                step = (tau - d[low])[:, None] * 1.02 + TOL_M
                inner[low] = np.clip(inner[low] + g * step, lo, hi)
                continue
            d = clearance(world, inner, max_distance=tau + 1.0)
            low = np.flatnonzero(d < tau)
            if low.size == 0:
                break
            c = clearance_details(world, inner[low])
            normal = inner[low] - c.nearest_point
            norm = np.linalg.norm(normal, axis=1)
            ok = np.isfinite(norm) & (norm > 1e-12)
            normal = np.where(
                ok[:, None], normal / np.where(ok, norm, 1.0)[:, None], np.array([0.0, 0.0, 1.0])
            )  # inside terrain: straight up
            sign = np.where(c.distance < 0, -1.0, 1.0)[:, None]
            step = (tau - c.distance)[:, None] * 1.02 + TOL_M
            inner[low] = np.clip(inner[low] + sign * normal * step, lo, hi)
    return p


def reference_length(
    world: World3D,
    grid_spacings=(10.0,),
    n_vertices: int = 400,
    n_iter: int = 400,
    extra_routes=(),
    relaxed: bool = True,
    field=None,
) -> Reference:
    """The reference optimum of ``world`` (see the module text).

    The band starts from the grid route at each spacing and from every polyline in
    ``extra_routes`` (routes found by other methods, which only choose homotopy classes: the
    band's result does not depend on how a route was found); the shortest certified band wins.
    ``relaxed=False`` skips the relaxed band (``lower_m`` is then NaN); ``field`` moves the
    bands with a fast clearance (see :func:`elastic_band`; certification stays exact).

    Raises
    ------
    ValueError
        When no grid route exists at any spacing.
    """
    from worlds.search import grid_shortest_path

    starts = []
    for h in grid_spacings:
        grid = grid_shortest_path(world, spacing_m=h)
        if grid is None:
            log.info("reference3d: no grid route at spacing %g m", h)
            continue
        starts.append((f"grid {h:g} m", grid.points, float(grid.length_m), h))
    for i, route in enumerate(extra_routes):
        starts.append((f"route {i}", np.asarray(route, float), _length(np.asarray(route)), None))
    best: Reference | None = None
    for label, route, route_len, h in starts:
        # the tightest vertex margin whose polyline can still be certified segment by segment
        up, ok = route, False  # each margin starts from the previous margin's band
        for margin in (0.02, 0.1, 0.5, None):
            up = elastic_band(world, up, n_vertices, margin_m=margin, n_iter=n_iter, field=field)
            ok, _ = polyline_feasible(world, up)
            if ok:
                break
        if not ok or _length(up) > _length(route):
            # a band that cannot be certified, or came out longer than its start: the start
            # route itself, when it is certified (grid routes are feasible by construction)
            if polyline_feasible(world, np.asarray(route, float))[0]:
                up, ok = np.asarray(route, float), True
        if not ok:
            log.info("reference3d: %s: band not certified, skipped", label)
            continue
        if relaxed:
            lo_pts = elastic_band(world, up, n_vertices, margin_m=0.0, n_iter=n_iter, field=field)
            lower = min(_length(lo_pts), _length(up))
        else:
            lower = float("nan")
        ref = Reference(
            length_m=_length(up),
            lower_m=lower,
            grid_length_m=route_len,
            points=up,
            grid_spacing_m=h,
            n_vertices=len(up),
            start=label,
        )
        log.info(
            "reference3d: %s: route %.2f m -> band [%.2f, %.2f] m",
            label,
            route_len,
            ref.lower_m,
            ref.length_m,
        )
        if best is None or ref.length_m < best.length_m:
            best = ref
    if best is None:
        raise InputError(f"world {world.name!r}: no feasible grid route between start and goal")
    return best


def proven_lower_bound(world: World3D) -> tuple[float, str]:
    """A proven lower bound of the shortest feasible path length, and how it was obtained.

    Always ``|goal - start|``.  When the world has *full-height* cylinders (from the box floor
    or below to the box top or above), no path in the box can pass over or under them, so its
    ground projection avoids their discs grown by ``d_s``; dropping every other obstacle (and
    the box walls) only shortens the optimum, so the exact 2D shortest path ``L_2`` among those
    discs (:mod:`planner.paths.exact2d`) bounds the projection, and by Minkowski's inequality
    ``L >= int sqrt(|xy'|^2 + z'^2) >= sqrt(L_2^2 + (z_goal - z_start)^2)``.

    Returns
    -------
    length_m : float
    kind : str
        ``"straight line"`` or ``"2D, n full-height cylinders"``.
    """
    from planner.paths.exact2d import shortest_path
    from worlds.model import Cylinder

    s, g = np.asarray(world.start, float), np.asarray(world.goal, float)
    straight = float(np.linalg.norm(g - s))
    zlo, zhi = float(world.bounds_min[2]), float(world.bounds_max[2])
    full = [t for t in world.threats if isinstance(t, Cylinder) and t.z_min <= zlo and t.z_max >= zhi]
    if not full:
        return straight, "straight line"
    C = np.array([[t.x, t.y] for t in full], float)
    R = np.array([t.r for t in full], float) + float(world.safe_distance_m)
    path2 = shortest_path(s[:2], g[:2], C, R)
    if not np.isfinite(path2.length_m):
        return straight, "straight line"
    bound = float(np.hypot(path2.length_m, g[2] - s[2]))
    if bound <= straight:
        return straight, "straight line"
    return bound, f"2D, {len(full)} full-height cylinders"
