"""A reference shortest-path search through a 3D world (grid Dijkstra + shortcutting).

Used to check the built-in cases (the straight line is blocked, and a given peak
or threat actively constrains the shortest path: removing it shortens the path)
and as an independent reference length for the planners.

Method: the box is sampled on a grid of spacing ``h``; a node is free when its
clearance is at least ``d_s + h sqrt(3) / 2``, which makes every edge between
free 26-neighbours feasible (clearance is 1-Lipschitz and every point of an
edge is within ``h sqrt(3) / 2`` of one of its end nodes).  Dijkstra finds the
shortest grid path; greedy shortcutting then replaces runs of grid nodes by
straight segments whose samples (spacing ``step``) keep at least
``d_s + step / 2`` clearance, so the final polyline is feasible.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from worlds.geometry import clearance
from worlds.model import World3D

__all__ = ["GridPath", "grid_shortest_path", "segment_is_clear", "polyline_length"]


@dataclass(frozen=True)
class GridPath:
    """A feasible polyline from start to goal.

    Attributes
    ----------
    points : array (K, 3)
    length_m : float
        Length of ``points`` after shortcutting.
    grid_length_m : float
        Length of the raw grid path.
    spacing_m : float
    """

    points: np.ndarray
    length_m: float
    grid_length_m: float
    spacing_m: float


def polyline_length(points) -> float:
    p = np.asarray(points, dtype=float)
    return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum())


def _segment_samples(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
    t = np.linspace(0.0, 1.0, n)[:, None]
    return a + t * (b - a)


def segment_is_clear(world: World3D, a, b, step: float = 1.0, margin: float = 0.0) -> bool:
    """True when segment a-b keeps ``d_s + margin`` clearance (samples at ``step``, Lipschitz margin)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    pts = _segment_samples(a, b, step)
    spacing = np.linalg.norm(b - a) / max(len(pts) - 1, 1)
    need = world.safe_distance_m + margin + spacing / 2
    return bool(clearance(world, pts, max_distance=need + 1.0).min() >= need)


def grid_shortest_path(world: World3D, spacing_m: float = 10.0, step_m: float = 1.0) -> GridPath | None:
    """Shortest feasible path on a grid, then shortcut; None when start and goal are not connected."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    lo, hi = np.asarray(world.bounds_min, float), np.asarray(world.bounds_max, float)
    axes = [np.arange(lo[i], hi[i] + 1e-9, spacing_m) for i in range(3)]
    shape = tuple(len(a) for a in axes)
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    margin = world.safe_distance_m + spacing_m * np.sqrt(3.0) / 2.0
    free = clearance(world, grid, max_distance=margin + 1.0) >= margin
    index = np.arange(grid.shape[0]).reshape(shape)
    rows, cols, lens = [], [], []
    for off in itertools.product((-1, 0, 1), repeat=3):
        if off <= (0, 0, 0):  # each undirected pair once
            continue
        src = tuple(slice(max(0, -o), s - max(0, o)) for o, s in zip(off, shape))
        dst = tuple(slice(max(0, o), s + min(0, o)) for o, s in zip(off, shape))
        a, b = index[src].ravel(), index[dst].ravel()
        ok = free[a] & free[b]
        rows.append(a[ok])
        cols.append(b[ok])
        lens.append(np.full(ok.sum(), spacing_m * np.sqrt(sum(o * o for o in off))))
    n = grid.shape[0]
    ends = [np.asarray(world.start, float), np.asarray(world.goal, float)]
    for e_i, e in enumerate(ends):  # connect start (node n) and goal (node n + 1)
        near = np.nonzero(free & (np.linalg.norm(grid - e, axis=1) <= 2.0 * spacing_m))[0]
        near = np.array([j for j in near if segment_is_clear(world, e, grid[j], step_m)], dtype=int)
        rows.append(np.full(len(near), n + e_i))
        cols.append(np.asarray(near, dtype=int))
        lens.append(np.linalg.norm(grid[near] - e, axis=1) if len(near) else np.zeros(0))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(lens)
    graph = coo_matrix((w, (r, c)), shape=(n + 2, n + 2)).tocsr()
    dist, pred = dijkstra(graph, directed=False, indices=n, return_predecessors=True)
    if not np.isfinite(dist[n + 1]):
        return None
    nodes = [n + 1]
    while nodes[-1] != n:
        nodes.append(pred[nodes[-1]])
    allpts = np.vstack([grid, ends[0], ends[1]])
    raw = allpts[nodes[::-1]]
    pts = _relax(world, _shortcut(world, raw, step_m))
    return GridPath(
        points=pts, length_m=polyline_length(pts), grid_length_m=float(dist[n + 1]), spacing_m=spacing_m
    )


def _resample(pts: np.ndarray, spacing: float) -> np.ndarray:
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(2, int(np.ceil(s[-1] / spacing)) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(t, s, pts[:, k]) for k in range(3)])


def _segments_ok(world: World3D, p: np.ndarray) -> np.ndarray:
    """Per segment: ``c_a + c_b - L >= 2 d_s``, which makes the whole segment feasible
    (clearance is 1-Lipschitz: a point at distance tau from a has clearance
    >= max(c_a - tau, c_b - (L - tau)) >= (c_a + c_b - L) / 2)."""
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    # lower bounds above d_s + L_max/2 make the test only stricter, never wrong
    c = clearance(world, p, max_distance=world.safe_distance_m + 0.5 * float(seg.max()) + 1.0)
    return c[:-1] + c[1:] - seg >= 2.0 * world.safe_distance_m


def _relax(world: World3D, pts: np.ndarray, spacing: float = 4.0, n_iter: int = 300) -> np.ndarray:
    """Pull the polyline taut: move interior vertices toward their neighbours' midpoint
    while every segment keeps :func:`_segments_ok`; alternate vertices move in
    alternate sweeps, and a move next to a failing segment is undone."""
    p = _resample(pts, spacing)
    if not _segments_ok(world, p).all():
        return pts
    for it in range(n_iter):
        if it and it % 50 == 0:
            q = _resample(p, spacing)
            if _segments_ok(world, q).all():
                p = q
        parity = np.zeros(len(p), bool)
        parity[1:-1] = (np.arange(len(p) - 2) % 2) == (it % 2)
        target = p.copy()
        target[1:-1] = 0.5 * p[1:-1] + 0.25 * (p[:-2] + p[2:])
        for _ in range(3):
            trial = np.where(parity[:, None], target, p)
            ok = _segments_ok(world, trial)
            if ok.all():
                p = trial
                break
            bad_vertex = np.r_[~ok, False] | np.r_[False, ~ok]
            parity &= ~bad_vertex
    return p


def _shortcut(world: World3D, raw: np.ndarray, step: float) -> np.ndarray:
    """Greedy string pulling: from each kept point jump to the farthest visible later point."""
    out = [raw[0]]
    i = 0
    while i < len(raw) - 1:
        j_best = i + 1
        lo_j, hi_j = i + 1, len(raw) - 1
        # the farthest visible point by binary search (visibility is nearly monotone along a path)
        while lo_j <= hi_j:
            mid = (lo_j + hi_j) // 2
            if segment_is_clear(world, raw[i], raw[mid], step, margin=2.0):
                j_best, lo_j = mid, mid + 1
            else:
                hi_j = mid - 1
        out.append(raw[j_best])
        i = j_best
    return np.array(out)
