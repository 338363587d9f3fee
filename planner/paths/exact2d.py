"""The exact shortest collision-free path among circles: tangent visibility graph + Dijkstra.

Reference: Chen, D. Z. & Wang, H. (2015). Computing shortest paths among curved obstacles in
the plane. ACM Transactions on Algorithms 11(4); the tangent-graph construction goes back to
Lee, D. T. & Preparata, F. P. (1984), Euclidean shortest paths in the presence of rectilinear
barriers, and to the "tangent visibility graph" of Pocchiola & Vegter (1996).

A shortest path from S to E that avoids open disks is made of straight segments tangent to the
disks (or ending at S / E) and arcs along the disk boundaries between tangent points.  So:

* nodes are S, E and every tangent point: the tangent points of the lines from S and from E to
  each circle and of the four bitangents of every pair of circles (two outer, two inner);
* a segment edge joins the two ends of such a tangent if it enters no disk (the distance of every
  centre to the segment is at least its radius, up to a relative tolerance);
* an arc edge joins angularly consecutive nodes on a circle if the arc between them lies in no
  other disk (the arcs of a circle covered by an overlapping disk are computed exactly);
* Dijkstra (``scipy.sparse.csgraph``) on that graph gives the length and the node sequence.

Every path of the graph is collision-free, and the true shortest path is one of them, so the
graph's shortest path is the exact optimum.  The obstacles are the world's circles grown by the
safe distance ``d_s`` (radius ``r + d_s``); the world rectangle is not an obstacle (the returned
:attr:`ExactPath2D.inside_bounds` says whether the optimum stays inside it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from kernel.files import InputError

__all__ = [
    "ExactPath2D",
    "Piece",
    "TangentGraph",
    "tangent_graph",
    "solve_graph",
    "shortest_path",
    "shortest_path_world",
    "grown_circles",
]

TWO_PI = 2.0 * np.pi
#: relative tolerance of the "enters no disk" tests (tangent segments touch their disks)
REL_TOL = 1e-9


@dataclass(frozen=True)
class Piece:
    """One piece of the exact path.

    Attributes
    ----------
    kind : "segment" or "arc"
    start, end : tuple of 2 floats
    length_m : float
    circle : int
        Index of the circle an arc runs along (-1 for a segment).
    theta0_rad, dtheta_rad : float
        Arc start angle and signed sweep (counter-clockwise positive); 0 for a segment.
    """

    kind: str
    start: tuple[float, float]
    end: tuple[float, float]
    length_m: float
    circle: int = -1
    theta0_rad: float = 0.0
    dtheta_rad: float = 0.0

    def sample(self, spacing_m: float, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """Points along the piece, start and end included, shape (n, 2)."""
        n = max(2, int(np.ceil(self.length_m / spacing_m)) + 1)
        t = np.linspace(0.0, 1.0, n)
        if self.kind == "segment":
            a, b = np.asarray(self.start), np.asarray(self.end)
            return a + t[:, None] * (b - a)
        th = self.theta0_rad + t * self.dtheta_rad
        return centers[self.circle] + radii[self.circle] * np.column_stack([np.cos(th), np.sin(th)])


@dataclass(frozen=True)
class ExactPath2D:
    """The exact shortest path.

    Attributes
    ----------
    length_m : float
        Its length (``inf`` when S and E are not connected).
    pieces : tuple of Piece
    polyline : ndarray, shape (n, 2)
        A dense sampling (spacing ``spacing_m``), S first, E last.
    n_nodes, n_edges : int
        Size of the tangent visibility graph.
    inside_bounds : bool
        Whether the path stays inside the world rectangle (when one was given).
    """

    length_m: float
    pieces: tuple[Piece, ...]
    polyline: np.ndarray
    n_nodes: int
    n_edges: int
    inside_bounds: bool = True

    def to_dict(self) -> dict:
        return {
            "length_m": self.length_m,
            "n_nodes": self.n_nodes,
            "n_edges": self.n_edges,
            "inside_bounds": self.inside_bounds,
            "pieces": [
                {
                    "kind": p.kind,
                    "start": list(p.start),
                    "end": list(p.end),
                    "length_m": p.length_m,
                    "circle": p.circle,
                    "theta0_rad": p.theta0_rad,
                    "dtheta_rad": p.dtheta_rad,
                }
                for p in self.pieces
            ],
            "polyline": self.polyline.tolist(),
        }


# ----------------------------------------------------------------------------- tangents
def _point_tangents(p: np.ndarray, centers: np.ndarray, radii: np.ndarray):
    """Tangent points from ``p`` to every circle it lies outside of: (circle (K,), point (K, 2))."""
    d_vec = p - centers
    d = np.hypot(d_vec[:, 0], d_vec[:, 1])
    ok = d > radii * (1 + REL_TOL)
    idx = np.nonzero(ok)[0]
    phi = np.arctan2(d_vec[idx, 1], d_vec[idx, 0])
    beta = np.arccos(radii[idx] / d[idx])
    circ = np.concatenate([idx, idx])
    ang = np.concatenate([phi + beta, phi - beta])
    pts = centers[circ] + radii[circ, None] * np.column_stack([np.cos(ang), np.sin(ang)])
    return circ, pts


def _bitangents(centers: np.ndarray, radii: np.ndarray):
    """The outer and inner bitangents of every pair of circles.

    Returns
    -------
    ci, cj : ndarray of int, shape (K,)
    pi, pj : ndarray, shape (K, 2)
        The tangent points on circle ci and on circle cj.
    """
    m = len(radii)
    ia, ja = np.triu_indices(m, k=1)
    u = centers[ja] - centers[ia]
    d = np.hypot(u[:, 0], u[:, 1])
    out: tuple[list[np.ndarray], ...] = ([], [], [], [])  # ci, cj, pi, pj pieces
    for s in (1.0, -1.0):  # +1: outer tangents (both disks on one side), -1: inner
        cos_t = (s * radii[ja] - radii[ia]) / np.where(d > 0, d, 1.0)
        ok = (d > 0) & (np.abs(cos_t) < 1.0)
        if not ok.any():
            continue
        i, j, uu, dd, ct = ia[ok], ja[ok], u[ok], d[ok], cos_t[ok]
        uu = uu / dd[:, None]
        perp = np.column_stack([-uu[:, 1], uu[:, 0]])
        st = np.sqrt(1.0 - ct * ct)
        for sign in (1.0, -1.0):
            n = ct[:, None] * uu + sign * st[:, None] * perp  # unit normal of the line
            out[0].append(i)
            out[1].append(j)
            out[2].append(centers[i] - radii[i, None] * n)
            out[3].append(centers[j] - s * radii[j, None] * n)
    if not out[0]:
        e = np.empty(0, dtype=int)
        return e, e, np.empty((0, 2)), np.empty((0, 2))
    return (np.concatenate(out[0]), np.concatenate(out[1]), np.concatenate(out[2]), np.concatenate(out[3]))


def segments_free(P0: np.ndarray, P1: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Whether each segment enters no open disk (touching is allowed), shape (N,) bool.

    Parameters
    ----------
    P0, P1 : ndarray, shape (N, 2)
    centers : ndarray, shape (M, 2)
    radii : ndarray, shape (M,)
    """
    if len(radii) == 0 or len(P0) == 0:
        return np.ones(len(P0), dtype=bool)
    d = P1 - P0  # (N, 2)
    w = centers[None, :, :] - P0[:, None, :]  # (N, M, 2)
    dd = np.einsum("nk,nk->n", d, d)
    t = np.einsum("nmk,nk->nm", w, d) / np.where(dd > 0, dd, 1.0)[:, None]
    t = np.clip(t, 0.0, 1.0)
    q = w - t[:, :, None] * d[:, None, :]
    dist = np.hypot(q[..., 0], q[..., 1])
    return np.all(dist >= radii[None, :] * (1 - REL_TOL) - 1e-12, axis=1)


def _covered_intervals(i: int, centers: np.ndarray, radii: np.ndarray):
    """Angular intervals of circle i inside other disks: list of (centre angle, half-width)."""
    cov = []
    for j in range(len(radii)):
        if j == i:
            continue
        v = centers[j] - centers[i]
        d = float(np.hypot(*v))
        tol = REL_TOL * max(radii[i], radii[j])
        if d <= tol and abs(radii[i] - radii[j]) <= tol:  # the same circle twice
            continue
        if d + radii[i] <= radii[j] + tol:  # circle i inside disk j
            cov.append((0.0, np.pi + 1.0))
        elif abs(radii[i] - radii[j]) < d < radii[i] + radii[j]:
            cg = (d * d + radii[i] ** 2 - radii[j] ** 2) / (2 * d * radii[i])
            cov.append((float(np.arctan2(v[1], v[0])), float(np.arccos(np.clip(cg, -1, 1)))))
    return cov


def _arc_free(a: float, sweep: float, cov) -> bool:
    """Whether the ccw arc [a, a + sweep] avoids every open covered interval."""
    eps = 1e-9
    for c, g in cov:
        if g > np.pi:
            return False
        s = (c - g - a) % TWO_PI  # interval start, arc frame
        if s < sweep - eps or s + 2 * g > TWO_PI + eps:
            return False
    return True


# ---------------------------------------------------------------------------- solver
@dataclass(frozen=True)
class TangentGraph:
    """The tangent visibility graph of S, E and a set of disks.

    Attributes
    ----------
    start, goal : ndarray, shape (2,)
    centers : ndarray, shape (M, 2)
    radii : ndarray, shape (M,)
    points : ndarray, shape (n, 2)
        Node positions: 0 = S, 1 = E, then the tangent points.
    node_circle : ndarray of int, shape (n,)
        The circle each tangent point lies on (-1 for S and E).
    edges : dict
        ``(u, v)`` with ``u < v`` -> ``(length, info)``; ``info`` is ``("segment",)`` or
        ``("arc", circle, start angle, signed sweep)`` walked from ``u`` to ``v``.
    matrix : scipy.sparse.csr_matrix, shape (n, n)
        The edge lengths (upper triangle; use ``directed=False``).
    """

    start: np.ndarray
    goal: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    points: np.ndarray
    node_circle: np.ndarray
    edges: dict
    matrix: csr_matrix

    def pieces(self, seq) -> tuple[Piece, ...]:
        """The pieces (segments and arcs) of a node sequence."""
        out = []
        P = self.points
        for u, v in zip(seq[:-1], seq[1:]):
            wgt, info = self.edges[(min(u, v), max(u, v))]
            if u > v:
                info = _reverse(info)
            if info[0] == "segment":
                out.append(Piece("segment", tuple(P[u]), tuple(P[v]), wgt))
            else:
                out.append(Piece("arc", tuple(P[u]), tuple(P[v]), wgt, info[1], info[2], info[3]))
        return tuple(out)

    def polyline(self, pieces, spacing_m: float) -> np.ndarray:
        """A dense sampling of pieces from S to E, shape (n, 2)."""
        poly = [pieces[0].sample(spacing_m, self.centers, self.radii)]
        for p in pieces[1:]:
            poly.append(p.sample(spacing_m, self.centers, self.radii)[1:])
        out = np.concatenate(poly)
        out[0], out[-1] = self.start, self.goal
        return out


def tangent_graph(start, goal, centers, radii) -> TangentGraph:
    """Build the tangent visibility graph (see the module docstring).

    Raises
    ------
    ValueError
        If start or goal lies inside a disk, or the input shapes are wrong.
    """
    S = np.asarray(start, dtype=float).reshape(2)
    E = np.asarray(goal, dtype=float).reshape(2)
    C = np.asarray(centers, dtype=float).reshape(-1, 2)
    R = np.asarray(radii, dtype=float).reshape(-1)
    if len(C) != len(R):
        raise InputError("exact2d: centers and radii must have the same length")
    if np.any(R <= 0) or not np.all(np.isfinite(R)):
        raise InputError("exact2d: radii must be finite and > 0")
    for label, p in (("start", S), ("goal", E)):
        inside = np.hypot(*(p - C).T) < R * (1 - REL_TOL)
        if inside.any():
            raise InputError(
                f"exact2d: {label} {p.tolist()} lies inside grown obstacle {int(np.argmax(inside))}"
            )

    # nodes: 0 = S, 1 = E, then tangent points with their circle
    pts = [S[None], E[None]]
    circ = [np.array([-1, -1])]
    seg_a, seg_b = [], []
    n0 = 2
    for k, P in ((0, S), (1, E)):
        c, p = _point_tangents(P, C, R)
        ids = n0 + np.arange(len(c))
        pts.append(p)
        circ.append(c)
        seg_a.append(np.full(len(c), k))
        seg_b.append(ids)
        n0 += len(c)
    ci, cj, pi, pj = _bitangents(C, R)
    ids_i = n0 + np.arange(len(ci))
    ids_j = n0 + len(ci) + np.arange(len(cj))
    pts += [pi, pj]
    circ += [ci, cj]
    seg_a += [np.array([0]), ids_i]
    seg_b += [np.array([1]), ids_j]
    P = np.concatenate(pts)
    node_circle = np.concatenate(circ).astype(int)
    A = np.concatenate(seg_a).astype(int)
    B = np.concatenate(seg_b).astype(int)
    free = segments_free(P[A], P[B], C, R)
    A, B = A[free], B[free]
    weights: dict[tuple[int, int], tuple[float, tuple]] = {}  # (u, v), u < v -> (length, edge)

    def add(u, v, w, info):
        key = (min(u, v), max(u, v))
        if key not in weights or w < weights[key][0]:
            weights[key] = (w, info if u < v else _reverse(info))

    for u, v in zip(A.tolist(), B.tolist()):
        add(u, v, float(np.hypot(*(P[v] - P[u]))), ("segment",))
    # arcs between angularly consecutive nodes on each circle
    for i in range(len(R)):
        ids = np.nonzero(node_circle == i)[0]
        if len(ids) < 2:
            continue
        ang = np.arctan2(P[ids, 1] - C[i, 1], P[ids, 0] - C[i, 0]) % TWO_PI
        order = np.argsort(ang)
        ids, ang = ids[order], ang[order]
        cov = _covered_intervals(i, C, R)
        for k in range(len(ids)):
            u, v = int(ids[k]), int(ids[(k + 1) % len(ids)])
            sweep = (ang[(k + 1) % len(ids)] - ang[k]) % TWO_PI
            if u == v or not _arc_free(float(ang[k]), float(sweep), cov):
                continue
            add(u, v, float(R[i] * sweep), ("arc", i, float(ang[k]), float(sweep)))
    keys = np.array(list(weights.keys()), dtype=int).reshape(-1, 2)
    w = np.array([weights[tuple(k)][0] for k in keys.tolist()], dtype=float)
    n = len(P)
    # zero-length edges (coincident tangent points) must survive the sparse format
    w_store = np.where(w > 0, w, 1e-300)
    G = csr_matrix((w_store, (keys[:, 0], keys[:, 1])), shape=(n, n))
    return TangentGraph(S, E, C, R, P, node_circle, weights, G)


def shortest_path(start, goal, centers, radii, spacing_m: float | None = None, bounds=None) -> ExactPath2D:
    """Exact shortest path from ``start`` to ``goal`` avoiding the open disks.

    Parameters
    ----------
    start, goal : array_like, shape (2,)
    centers : array_like, shape (M, 2)
    radii : array_like, shape (M,)
        The (already grown) obstacle radii, > 0.
    spacing_m : float, optional
        Spacing of the dense polyline; default |SE| / 2000.
    bounds : (min (2,), max (2,)), optional
        World rectangle, only to report :attr:`ExactPath2D.inside_bounds`.

    Raises
    ------
    ValueError
        If start or goal lies inside a disk, or the input shapes are wrong.
    """
    g = tangent_graph(start, goal, centers, radii)
    return solve_graph(g, spacing_m, bounds)


def solve_graph(g: TangentGraph, spacing_m: float | None = None, bounds=None) -> ExactPath2D:
    """Dijkstra from S to E on a :class:`TangentGraph` (see :func:`shortest_path`)."""
    S, E = g.start, g.goal
    if spacing_m is None:
        spacing_m = max(float(np.hypot(*(E - S))), 1e-9) / 2000.0
    n = len(g.points)
    dist, pred = dijkstra(g.matrix, directed=False, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return ExactPath2D(np.inf, (), np.empty((0, 2)), n, len(g.edges), False)
    seq = [1]
    while seq[-1] != 0:
        seq.append(int(pred[seq[-1]]))
    seq.reverse()
    pieces = g.pieces(seq)
    polyline = g.polyline(pieces, spacing_m)
    inside = True
    if bounds is not None:
        lo, hi = np.asarray(bounds[0], float), np.asarray(bounds[1], float)
        tol = 1e-9 * float(np.max(hi - lo))
        inside = bool(np.all(polyline >= lo - tol) and np.all(polyline <= hi + tol))
    return ExactPath2D(float(sum(p.length_m for p in pieces)), pieces, polyline, n, len(g.edges), inside)


def _reverse(info):
    """The same edge walked the other way."""
    if info[0] == "segment":
        return info
    _, i, a, sweep = info
    return ("arc", i, (a + sweep) % TWO_PI, -sweep)


def grown_circles(world) -> tuple[np.ndarray, np.ndarray]:
    """Centres (M, 2) and radii (M,) of a World2D's circles grown by ``safe_distance_m``."""
    C = np.array([[o.x, o.y] for o in world.obstacles], dtype=float).reshape(-1, 2)
    R = np.array([o.r for o in world.obstacles], dtype=float) + float(world.safe_distance_m)
    return C, R


def shortest_path_world(world, spacing_m: float | None = None) -> ExactPath2D:
    """:func:`shortest_path` for a World2D, among its circles grown by ``d_s``.

    Raises
    ------
    InputError
        If the world's start or goal is not at least ``d_s`` clear of every obstacle.
    """
    C, R = grown_circles(world)
    try:
        return shortest_path(
            world.start, world.goal, C, R, spacing_m, bounds=(world.bounds_min, world.bounds_max)
        )
    except ValueError as exc:
        raise InputError(f"world {world.name!r}: {exc}") from None
