"""Fast clearance for optimizers: a sampled signed distance field of the terrain, threats exact.

:func:`worlds.geometry.clearance` is exact (to 1e-3 m) but costs 10-20 us per point (far more
for ``combine="sum"``); optimizers and sampling planners call clearance millions of times, and
only need it to a known accuracy.  :class:`ClearanceField` answers at several million points/s
with a stated error bound; every verdict on a plan (``planner.paths.path3d.certify``) still uses
the exact method.

What is stored
    The terrain's signed distance ``d`` (negative below the surface), clipped to
    ``[-below_m, cap_m]``, at the nodes of a regular grid of spacing ``h`` covering the world's
    box from its floor up to ``max terrain height + cap_m`` (above that ``d >= cap_m`` is known).
    Only nodes in the *band* where the clipped value is not trivially ``cap_m`` or ``-below_m``
    are computed: a column's band ends ``cap_m`` above the highest terrain within ``cap_m``
    horizontally (a point higher than that is ``>= cap_m`` from the terrain) and starts
    ``below_m`` under the lowest.  Threats (capped cylinders, spheres) are evaluated exactly in
    closed form at query time and combined by ``min``.

How nodes are computed
    ``d(p)^2 = min_{x', y'} (x - x')^2 + (y - y')^2 + (z - Z(x', y'))^2`` is separable: a pass
    along x, ``g(x, y', z) = min_{x'} (x - x')^2 + (z - Z(x', y'))^2``, then a pass along y,
    ``d^2 = min_{y'} (y - y')^2 + g(x, y', z)``.  Each pass takes the minimum over the grid
    offsets within ``cap_m`` (exact heights ``Z`` at the grid columns, computed once), which is
    the distance to the nearest *sampled* surface point: never below the truth, but coarse on
    steep walls (samples ``h sqrt(1 + slope^2)`` apart).  The parabola through each pass's
    minimum and its neighbours gives a foot estimate between columns, and three damped Newton
    steps on the exact terrain (the two highest peaks there, one at a time, for ``max``; the six
    highest for ``sum``, then the exact height) move it onto the surface.  Every node value
    above the terrain is the distance to a point on or under the surface, so it is an upper
    bound of the true distance; below the surface the sampled value (deeper than the truth) is
    kept.  (Work saved: pass 1 skips the nodes whose every offset is ``>= cap + h`` away
    vertically, about 40 % of them, and each pass's window ends one cell past the offset-0
    value's reach; the Newton steps run in float32, the distance at the point they reach in
    float64.  This moves a few node values, because a Newton start can change: 4-139 nodes by
    more than 1 mm on case1/case2 at 4 m spacing against the build before it, by up to 2.3 m,
    each time towards the exact distance; the figures below are measured on this build.)  On ``max`` terrain a node's pass minimum can land in the wrong basin (near a medial
    surface, where two foot points are almost equally near, or on a steep wall, where the samples
    are far apart): 0.03-0.12 % of the relevant band nodes were off by more than 0.05 m, by
    up to 4.6 m, on the benchmark set (8 m on crowded steep test worlds).  So the feet are then
    propagated: a node's distance to a face neighbour's foot point (also on or under the
    surface, so also an upper bound) replaces its value where smaller, polished by Newton from
    that foot, repeated from the changed nodes (``_propagate_feet``; values only decrease;
    about +10 % build time on ``max``).  The error left, measured at every relevant band node
    against the exact method by ``scripts/field_nodes.py`` (``results/worlds/field_nodes.md``):
    below 1e-5 m at almost every node; at most 0.30 m at nodes ``>= h sqrt 3`` from the terrain
    (:data:`NODE_TOL_M` = 0.35 m), at most 1.9 m at a few in 10^5 nodes nearer (steep walls
    within a cell of the node; :data:`NODE_TOL_NEAR_M`
    = 2.5 m).  ``sum`` terrain: below 1e-4 m at the sampled nodes.

Query and error bound
    Trilinear interpolation of the node values (weights ``w_i >= 0``, ``sum w_i c_i = p``,
    ``sum w_i |c_i - p|^2 <= 3 h^2 / 4``).  Let ``F`` be the field value and ``D`` the clipped
    exact terrain distance at a point in the box, and ``e`` the node error (``node_tol_m`` where
    ``d >= 2 h sqrt 3``, since every corner of the point's cell is then ``>= h sqrt 3`` from
    the terrain; ``node_tol_near_m`` nearer).  Because ``D`` is
    1-Lipschitz, ``|F - D| <= h sqrt(3) / 2 + e`` everywhere.  Above the terrain the distance
    is *semiconcave*: each ``|p - q|`` (``q`` a surface point) has Hessian ``<= I / |p - q|``, so on
    a cell where ``d >= rho > 0`` the function ``d - |p|^2 / (2 rho)`` is concave, and the
    interpolant can exceed the truth (the unsafe side) by at most
    ``3 h^2 / (8 rho) + e``, with ``rho >= d(p) - h sqrt(3)`` (every corner lies within
    ``h sqrt(3)`` of ``p``).  So at the clearance a planner tests (``d ~ d_s = 10 m``, ``h = 2.5
    m``) the field is at most 0.41 m + 0.35 m too optimistic (``optimistic_bound_at(10)`` = 0.76
    m; it was stated as 0.46 m with ``e`` = 0.05 m, which those wrong-basin nodes broke) and at
    most 2.17 m + ``e`` too pessimistic; :meth:`ClearanceField.error_bound` returns both sides per point.  The
    pessimistic side is reached only at the medial surfaces (points with two nearest surface
    points), where interpolation cuts the corner.

Memory and build time
    Float32 nodes: a 500 m box with 380 m peaks and ``cap_m = 15`` at ``h = 2 m`` is about
    251 x 251 x 201 nodes (51 MB).  The spacing grows (``h ~ n_max^(-1/3)``) when the box would
    need more than ``max_nodes``; the figures per box size are in ``results/worlds/field.md``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass

import numpy as np

from worlds.model import Cylinder, World3D

__all__ = [
    "ClearanceField",
    "field_for",
    "field_key",
    "grid_shape",
    "DEFAULT_MAX_NODES",
    "NODE_TOL_M",
    "NODE_TOL_NEAR_M",
]

#: largest number of grid nodes before the spacing is coarsened (float32: 4 bytes per node)
DEFAULT_MAX_NODES = 40_000_000
#: node error (optimistic side) the error bound uses at nodes at least ``h sqrt 3`` from the
#: terrain, i.e. for every point at ``d >= 2 h sqrt 3`` (all its cell's corners are such
#: nodes), which covers the planner's ``d_s``; measured worst on the benchmark set and the test
#: worlds plus a margin: scripts/field_nodes.py -> results/worlds/field_nodes.md
NODE_TOL_M = 0.35
#: node error the bound uses nearer the terrain (steep walls, a node within a cell of the
#: surface: its own foot estimate and its neighbours' can all miss the nearest basin)
NODE_TOL_NEAR_M = 2.5
_SQRT3 = float(np.sqrt(3.0))
_CHUNK = 65536


@dataclass(frozen=True)
class _Threats:
    cyl: np.ndarray  # (Mc, 5): x, y, r, z_min, z_max
    sph: np.ndarray  # (Ms, 4): x, y, z, r


def _threats(world: World3D) -> _Threats:
    cyl = [(t.x, t.y, t.r, t.z_min, t.z_max) for t in world.threats if isinstance(t, Cylinder)]
    sph = [(t.x, t.y, t.z, t.r) for t in world.threats if not isinstance(t, Cylinder)]
    return _Threats(np.array(cyl, float).reshape(-1, 5), np.array(sph, float).reshape(-1, 4))


def _parabola_min(a: np.ndarray, b: np.ndarray, c: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Minimum of the parabola through (-1, a), (0, b), (1, c) where ``ok`` and it is convex."""
    curv = a - 2.0 * b + c
    good = ok & (curv > 0) & (a >= b) & (c >= b)
    drop = np.where(good, (a - c) ** 2 / (8.0 * np.where(good, curv, 1.0)), 0.0)
    return b - drop


class ClearanceField:
    """Signed clearance to terrain (sampled field) and threats (closed form) of one world.

    Parameters
    ----------
    world : World3D
    spacing_m : float or None
        Grid spacing ``h``; default ``clip(d_s / 4, 1, 4)`` m, coarsened to fit ``max_nodes``.
    cap_m : float or None
        Terrain distances above it are stored as ``cap_m`` (default ``d_s + 5`` m).  Values a
        planner needs exactly (the violation test) must lie below it.
    below_m : float or None
        Depth below the surface down to which the field is signed-exact (default ``d_s / 2``,
        at least ``2 h``); deeper points read ``-below_m``.
    max_nodes : int
        Memory guard (4 bytes per node).

    Attributes
    ----------
    h, cap_m, below_m : float
    shape : tuple (nx, ny, nz)
    origin : ndarray (3,)
    n_band : int
        Nodes computed by the transform (the rest are constant).
    build_time_s : float
    node_tol_m, node_tol_near_m : float
        Node error the bound assumes at ``d >= 2 h sqrt 3`` (:data:`NODE_TOL_M`) and nearer
        the terrain (:data:`NODE_TOL_NEAR_M`).
    """

    def __init__(
        self,
        world: World3D,
        spacing_m: float | None = None,
        cap_m: float | None = None,
        below_m: float | None = None,
        max_nodes: int = DEFAULT_MAX_NODES,
    ):
        t0 = time.perf_counter()
        self.world = world
        d_s = float(world.safe_distance_m)
        self.cap_m = float(cap_m) if cap_m is not None else d_s + 5.0
        lo = np.asarray(world.bounds_min, float)
        hi = np.asarray(world.bounds_max, float)
        from worlds import geometry

        h, (nx, ny, _) = grid_shape(world, spacing_m, self.cap_m, max_nodes)
        self.h = h
        self.below_m = float(below_m) if below_m is not None else max(d_s / 2.0, 2.0 * h)
        W = int(np.ceil(self.cap_m / h)) + 1  # window half-width (cells)
        self._W = W
        # exact heights on the grid columns, padded by W cells (the terrain goes on outside)
        gx = lo[0] + h * np.arange(-W, nx + W)
        gy = lo[1] + h * np.arange(-W, ny + W)
        XX, YY = np.meshgrid(gx, gy, indexing="ij")
        Zp = geometry.terrain_height(world, np.column_stack([XX.ravel(), YY.ravel()]))
        Zp = Zp.reshape(XX.shape)
        z_max = float(Zp.max()) if Zp.size else 0.0
        top = min(hi[2], z_max + self.cap_m + 2 * h)
        nz = max(2, int(np.ceil((top - lo[2]) / h)) + 1)
        self.shape = (nx, ny, nz)
        self.origin = lo.copy()
        self.z_top = lo[2] + (nz - 1) * h
        self.values = self._build(Zp, nx, ny, nz, W)
        self._flat = self.values.reshape(-1)
        # flat offsets of a cell's eight corners, x-major ((0,0,0), (0,0,1), (0,1,0), ...)
        self._corners = np.array([a * ny * nz + b * nz + c for a in (0, 1) for b in (0, 1) for c in (0, 1)])
        self._threats = _threats(world)
        c, sp = self._threats.cyl, self._threats.sph
        # (6, M): x, y, radius, z_0, z_1, offset; cylinders then spheres (see _threat_dist)
        self._unified = np.vstack(
            [
                np.concatenate([c[:, 0], sp[:, 0]]),
                np.concatenate([c[:, 1], sp[:, 1]]),
                np.concatenate([c[:, 2], np.zeros(sp.shape[0])]),
                np.concatenate([c[:, 3], sp[:, 2]]),
                np.concatenate([c[:, 4], sp[:, 2]]),
                np.concatenate([np.zeros(c.shape[0]), sp[:, 3]]),
            ]
        )
        self.node_tol_m = NODE_TOL_M
        self.node_tol_near_m = max(NODE_TOL_NEAR_M, NODE_TOL_M)
        self.build_time_s = time.perf_counter() - t0

    # ------------------------------------------------------------------------------ build
    def _build(self, Zp: np.ndarray, nx: int, ny: int, nz: int, W: int) -> np.ndarray:
        h, cap, below = self.h, self.cap_m, self.below_m
        lo_xy = self.origin[:2]
        if self.world.combine == "sum":  # Z and its derivatives at every column, all peaks
            top = _column_jets(self.world, Zp.shape, lo_xy - W * h, h)
            if top is not None:  # the Newton steps read them in float32
                top = top.astype(np.float32)
        else:  # the highest peaks per column
            top = _top_peaks(self.world, Zp.shape, lo_xy - W * h, h)
        klo, khi, klo1, khi1 = self._band(Zp, nz, W)
        kk = np.arange(nz)
        out = np.where(kk[None, None, :] > khi[:, :, None], np.float32(cap), np.float32(-below))
        Zf = Zp.astype(np.float32).reshape(-1)
        out_flat = out.reshape(-1)
        n_band = 0
        feet_at: list = []  # nodes and foot points of the polished nodes (max), to propagate
        feet_xyz: list = []
        slab = 8  # x columns per slab: keeps every temporary in cache
        for i0 in range(0, nx, slab):
            i1 = min(nx, i0 + slab)
            il, jj, k = _band_nodes(klo[i0:i1], khi[i0:i1], nz)
            if il.size == 0:
                continue
            G, GX = self._pass_x(Zf, klo1[i0:i1], khi1[i0:i1], i0, ny + 2 * W, nz, W)
            d, zc, zk, feet = self._pass_y(Zp, G, GX, top, il, jj, k, i0, nz, W)
            sign = np.where(zk < zc, -1.0, 1.0)
            flat = ((i0 + il) * ny + jj) * nz + k
            out_flat[flat] = np.clip(sign * d, -below, cap)
            if feet is not None:
                has = np.isfinite(feet[:, 0])
                feet_at.append(flat[has])
                feet_xyz.append(feet[has])
            n_band += il.size
        if feet_at:
            self._propagate_feet(
                out_flat, np.concatenate(feet_at), np.concatenate(feet_xyz), top, Zp.shape, W
            )
        self.n_band = n_band
        return out

    def _band(self, Zp: np.ndarray, nz: int, W: int):
        """Per column the band of nodes to compute, ``klo <= k <= khi`` ``(nx, ny)``, and the
        band of pass 1 (``klo1``, ``khi1``: the extremes over the rows within ``W``, ``(nx, ny +
        2 W)``).  The clipped distance is ``cap`` above ``zhi`` and ``-below`` under ``zlo``: a
        point is ``>= cap`` from the sampled surface when it lies above every sample's dome
        ``Z(q) + sqrt(cap^2 - r^2)`` (a grey dilation); ``2 h`` covers the surface between
        samples."""
        h, z0 = self.h, self.origin[2]
        zhi = _dome(Zp, h, self.cap_m, W, +1)[W:-W, W:-W] + 2 * h
        wb = int(np.ceil(self.below_m / h)) + 1
        zlo = _dome(Zp, h, self.below_m, wb, -1)[W:-W, W:-W] - 2 * h
        khi = np.clip(np.ceil((zhi - z0) / h), -1, nz - 1).astype(np.int64)
        klo = np.clip(np.floor((zlo - z0) / h), 0, nz).astype(np.int64)
        khi1 = _sliding(np.pad(khi, ((0, 0), (W, W)), constant_values=-1), W, np.maximum, -1)
        klo1 = _sliding(np.pad(klo, ((0, 0), (W, W)), constant_values=nz), W, np.minimum, nz)
        # pass 1 is not needed where every offset is >= cap + h away vertically: such a value
        # can only give a node d >= cap + h, which is clipped to cap (or -below) and not
        # polished, whatever it is; it stays inf (about 40 % of pass 1's nodes)
        reach = self.cap_m + h
        zmax = _sliding(Zp.T, W, np.maximum, -np.inf).T[W:-W]  # (nx, ny + 2W), over x offsets
        zmin = _sliding(Zp.T, W, np.minimum, np.inf).T[W:-W]
        khi1 = np.minimum(khi1, np.floor((zmax + reach - z0) / h).astype(np.int64))
        klo1 = np.maximum(klo1, np.ceil((zmin - reach - z0) / h).astype(np.int64))
        return klo, khi, klo1, khi1

    def _pass_x(self, Zf: np.ndarray, klo1, khi1, i0: int, nyp: int, nz: int, W: int):
        """Pass 1 (along x) on the slab of columns ``i0 ..``: ``G[i, j', k] = min_o (o h)^2 +
        (z_k - Z[i + o, j'])^2`` on the rows within ``W`` of the band (full window) and the
        foot's x offset ``GX`` (cells); ``inf`` elsewhere."""
        h, z0 = self.h, self.origin[2]
        G = np.full((klo1.shape[0], nyp, nz), np.inf, dtype=np.float32)
        GX = np.zeros((klo1.shape[0], nyp, nz), dtype=np.float32)
        il1, jj1, k1 = _band_nodes(klo1, khi1, nz)
        f1 = (il1 * nyp + jj1) * nz + k1
        z = (z0 + h * k1).astype(np.float32)
        zb = (W + i0 + il1) * nyp + jj1  # flat index of Z[W + i, j']
        g, _, fx = _min_plus(Zf, zb, nyp, h, W, np.full(f1.size, W), z)
        G.reshape(-1)[f1] = g
        GX.reshape(-1)[f1] = fx
        return G, GX

    def _pass_y(self, Zp, G, GX, top, il, jj, k, i0: int, nz: int, W: int):
        """Pass 2 (along y), ``d^2 = min_o (o h)^2 + G[i, j + W + o, k]``, on the band nodes
        ``(il, jj, k)`` of the slab, then the Newton polish of the foot (the sampled surface is
        coarse on steep walls).  Returns ``d`` (unsigned), the column heights and node heights."""
        h, cap, lo_xy = self.h, self.cap_m, self.origin[:2]
        nyp = G.shape[1]
        # the offset 0 gives the node's own row, G[i, j, k] (<= its vertical clearance^2), so
        # no row farther than sqrt(G[i, j, k]) can win: the window ends one row past it (the
        # minimum and both its neighbours, which the parabola reads, stay inside; the same
        # minimum as the full window), and at W (beyond cap nothing is needed)
        zc = Zp[W + i0 + il, W + jj]
        zk = self.origin[2] + h * k
        tgt = (il * nyp + jj + W) * nz + k
        own = np.sqrt(G.reshape(-1)[tgt])
        win = np.minimum(W, np.ceil(np.minimum(own, cap) / h).astype(np.int64) + 1)
        order = np.argsort(-win.astype(np.int16), kind="stable")  # a radix sort (16 bits)
        inv = np.empty_like(order)
        inv[order] = np.arange(order.size)
        d2, ay, fy = _min_plus(G.reshape(-1), tgt[order], nz, h, W, win[order])
        d = np.sqrt(np.maximum(d2[inv], 0.0))
        sl = np.flatnonzero((d < cap + h) & (zk >= zc) & (top is not None))  # to polish
        feet = np.full((d.size, 3), np.nan) if self.world.combine == "max" else None
        if sl.size:
            o = inv[sl]
            fx = GX.reshape(-1)[tgt[sl] + ay[o] * nz].astype(np.float64)
            px, py = lo_xy[0] + h * (i0 + il[sl]), lo_xy[1] + h * jj[sl]
            p = np.column_stack([px, py, zk[sl]])
            foot = np.column_stack([px + h * fx, py + h * fy[o]])
            if feet is None:
                d[sl] = np.minimum(d[sl], self._polished_distance(p, foot, top, Zp.shape, W))
            else:
                dn, fp = self._polished_distance(p, foot, top, Zp.shape, W, feet=True)
                won = dn < d[sl]
                d[sl[won]] = dn[won]
                feet[sl[won]] = fp[won]
        return d, zc, zk, feet

    def _propagate_feet(self, out_flat, src, Fs, top, shape, W: int, sweeps: int = 6):
        """Foot propagation (``max``): a node's distance to a neighbour's foot point (on or
        under the surface, so an upper bound of its distance too) replaces its value where
        smaller, polished again by Newton from that foot.  This repairs nodes whose own pass
        minimum landed in the wrong basin (near a medial surface, or on a steep wall where the
        samples are far apart); values only decrease, and stay upper bounds above the terrain.
        ``src`` are flat node indices with foot points ``Fs (K, 3)``; each sweep starts from the
        nodes changed in the last one."""
        nx, ny, nz = self.shape
        h, cap = self.h, self.cap_m
        o0 = self.origin
        # (flat offset, axis, sign): the six face neighbours
        steps = ((ny * nz, 0, 1), (-ny * nz, 0, -1), (nz, 1, 1), (-nz, 1, -1), (1, 2, 1), (-1, 2, -1))
        n_axis = (nx, ny, nz)
        for _ in range(sweeps):
            best_t, best_s = [], []
            for a in range(0, src.size, _CHUNK):  # chunks: temporaries stay in cache
                sc = src[a : a + _CHUNK]
                col, k = np.divmod(sc, nz)
                i, j = np.divmod(col, ny)
                ijk = (i, j, k)
                F = Fs[a : a + _CHUNK]
                r = (o0[0] + h * i - F[:, 0], o0[1] + h * j - F[:, 1], o0[2] + h * k - F[:, 2])
                base = r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + h * h
                for off, ax, sg in steps:
                    m = ijk[ax] + sg
                    ok = (m >= 0) & (m < n_axis[ax])
                    # |p + sg h e_ax - foot|^2 = |p - foot|^2 + 2 sg h (p - foot)_ax + h^2
                    dd2 = base + (2.0 * sg * h) * r[ax]
                    t = np.where(ok, sc + off, 0)
                    cur = out_flat[t]
                    imp = np.flatnonzero(ok & (cur > 0) & (dd2 < (cur - 1e-3) ** 2))
                    if imp.size:
                        best_t.append(t[imp])
                        best_s.append(a + imp)
            if not best_t:
                break
            t, s = np.concatenate(best_t), np.concatenate(best_s)
            col, k = np.divmod(t, nz)
            i, j = np.divmod(col, ny)
            q = o0 + h * np.column_stack([i, j, k])
            F = Fs[s].astype(np.float64)
            dd = np.sqrt(((q - F) ** 2).sum(axis=1))
            o = np.lexsort((dd, t))  # per target, the nearest neighbour foot
            o = o[np.r_[True, t[o][1:] != t[o][:-1]]]
            t, q, F, dd = t[o], q[o], F[o], dd[o]
            dn, fp = self._polished_distance(q, F[:, :2], top, shape, W, feet=True)
            won = dn < dd
            dnew = np.where(won, dn, dd)
            better = dnew < out_flat[t] - 1e-3
            t, dnew = t[better], dnew[better]
            out_flat[t] = np.minimum(dnew, cap)
            src, Fs = t, np.where(won[better, None], fp[better], F[better])

    def _polished_distance(self, p: np.ndarray, foot: np.ndarray, top: np.ndarray, shape, W: int, feet=False):
        """Distance from ``p (K, 3)`` to the surface point that Newton steps on the exact
        terrain reach from the foot estimates ``foot (K, 2)``: on the columns' Taylor jets for
        ``sum`` (``top`` from :func:`_column_jets`), on the highest peaks one at a time for
        ``max`` (``top`` from :func:`_top_peaks`: the second only near a crease).  With
        ``feet`` (``max`` only), also the points reached ``(K, 3)``."""
        h, lo_xy = self.h, self.origin[:2]
        if self.world.combine == "sum":
            return _newton_distance_jets(self.world, p, foot, top, lo_xy - W * h, h)
        ci = np.clip(np.rint((foot[:, 0] - lo_xy[0]) / h) + W, 0, shape[0] - 1)
        cj = np.clip(np.rint((foot[:, 1] - lo_xy[1]) / h) + W, 0, shape[1] - 1)
        near = top[ci.astype(np.int64), cj.astype(np.int64)]
        dn, fp = _newton_distance(self.world, p, foot, near[:, :1], h, feet=True)
        for c in range(1, near.shape[1]):
            s2 = np.flatnonzero(near[:, c] >= 0)  # near a crease only
            if s2.size:
                d2, f2 = _newton_distance(self.world, p[s2], foot[s2], near[s2, c : c + 1], h, feet=True)
                better = d2 < dn[s2]
                dn[s2[better]] = d2[better]
                fp[s2[better]] = f2[better]
        return (dn, fp) if feet else dn

    # ------------------------------------------------------------------------------ query
    def terrain(self, points) -> np.ndarray:
        """Field value of the terrain distance (clipped to ``[-below_m, cap_m]``), ``(N,)``."""
        p = _as_points(points)
        out = np.empty(p.shape[0])
        for a in range(0, p.shape[0], _CHUNK):
            out[a : a + _CHUNK] = self._terrain(p[a : a + _CHUNK])[0]
        return out

    def _terrain(self, p: np.ndarray, grad: bool = False):
        if p.shape[0] <= 2048:
            return self._terrain_few(p, grad)
        nx, ny, nz = self.shape
        inv = 1.0 / self.h
        f = (p - self.origin) * inv
        fx = np.clip(f[:, 0], 0.0, nx - 1.000001)
        fy = np.clip(f[:, 1], 0.0, ny - 1.000001)
        fz = np.clip(f[:, 2], 0.0, nz - 1.000001)
        i, j, k = fx.astype(np.intp), fy.astype(np.intp), fz.astype(np.intp)
        tx, ty, tz = fx - i, fy - j, fz - k
        base = (i * ny + j) * nz + k
        v = self._flat
        sy, sx = nz, ny * nz
        c000, c001 = v[base], v[base + 1]
        c010, c011 = v[base + sy], v[base + sy + 1]
        c100, c101 = v[base + sx], v[base + sx + 1]
        c110, c111 = v[base + sx + sy], v[base + sx + sy + 1]
        e00 = c000 + (c001 - c000) * tz
        e01 = c010 + (c011 - c010) * tz
        e10 = c100 + (c101 - c100) * tz
        e11 = c110 + (c111 - c110) * tz
        e0 = e00 + (e01 - e00) * ty
        e1 = e10 + (e11 - e10) * ty
        val = e0 + (e1 - e0) * tx
        above = p[:, 2] > self.z_top
        if above.any():
            val = np.where(above, self.cap_m, val)
        if not grad:
            return val, None
        gx = (e1 - e0) * inv
        gy = ((e01 - e00) + ((e11 - e10) - (e01 - e00)) * tx) * inv
        d00 = c001 - c000
        d01 = c011 - c010
        d10 = c101 - c100
        d11 = c111 - c110
        d0 = d00 + (d01 - d00) * ty
        d1 = d10 + (d11 - d10) * ty
        gz = (d0 + (d1 - d0) * tx) * inv
        g = np.column_stack([gx, gy, gz])
        g[above] = 0.0
        return val, g

    def _terrain_few(self, p: np.ndarray, grad: bool = False):
        """:meth:`_terrain` for a few points (a polish calls it thousands of times on ~100):
        the eight corners in one gather and the weights as products, about half the numpy
        calls of the lerp form (the same interpolant, rounding aside)."""
        nx, ny, nz = self.shape
        inv = 1.0 / self.h
        f = (p - self.origin) * inv
        np.clip(f, 0.0, (nx - 1.000001, ny - 1.000001, nz - 1.000001), out=f)
        ijk = f.astype(np.intp)
        t = f - ijk
        C = self._flat[(ijk @ (ny * nz, nz, 1))[:, None] + self._corners]  # (N, 8), x-major
        T = np.stack([1.0 - t, t], axis=2)  # (N, 3, 2): weights of the two cells per axis
        Cyz = (C.reshape(-1, 2, 4) * (T[:, 1, :, None] * T[:, 2, None, :]).reshape(-1, 1, 4)).sum(axis=2)
        val = Cyz[:, 0] + (Cyz[:, 1] - Cyz[:, 0]) * t[:, 0]  # (N,); Cyz: the x = 0, 1 faces
        above = p[:, 2] > self.z_top
        if above.any():
            val = np.where(above, self.cap_m, val)
        if not grad:
            return val, None
        g = np.empty((p.shape[0], 3))
        g[:, 0] = (Cyz[:, 1] - Cyz[:, 0]) * inv
        Cx = (C.reshape(-1, 2, 2, 2) * T[:, 0, :, None, None]).sum(axis=1)  # (N, 2, 2): y, z
        ey = (Cx * T[:, 2, None, :]).sum(axis=2)
        ez = (Cx * T[:, 1, :, None]).sum(axis=1)
        g[:, 1] = (ey[:, 1] - ey[:, 0]) * inv
        g[:, 2] = (ez[:, 1] - ez[:, 0]) * inv
        g[above] = 0.0
        return val, g

    def threats(self, points) -> np.ndarray:
        """Exact signed distance to the nearest threat, ``(N,)`` (+inf without threats)."""
        return self._threat_dist(_as_points(points))[0]

    def _threat_dist(self, p: np.ndarray, grad: bool = False):
        """Exact distance to the nearest threat ``(N,)`` and, with ``grad``, its gradient
        ``(N, 3)``: every threat at once as ``(N, M)`` arrays (cylinders first, then spheres;
        the first of equal distances wins).

        One formula for both kinds (the polish calls this thousands of times on ~100 points,
        where the count of numpy calls is the cost): the distance to a capped cylinder
        ``(x, y, r, z_0, z_1)`` minus ``s``; a sphere is the cylinder ``(x, y, 0, z, z)``, a
        point, with ``s = r``."""
        n = p.shape[0]
        U = self._unified
        g = np.zeros((n, 3)) if grad else None
        if U.shape[1] == 0:
            return np.full(n, np.inf), g
        X, Y, R, Z0, Z1, S = U
        x, y, z = p[:, 0, None], p[:, 1, None], p[:, 2, None]
        dx, dy = x - X, y - Y
        rho = np.sqrt(dx * dx + dy * dy)
        dr = rho - R
        dz = np.maximum(Z0 - z, z - Z1)
        pr, pz = np.maximum(dr, 0.0), np.maximum(dz, 0.0)
        # outside (dr > 0 or dz > 0): the distance to the solid; inside: max(dr, dz) <= 0
        D = np.sqrt(pr * pr + pz * pz) + np.minimum(np.maximum(dr, dz), 0.0) - S  # (N, M)
        j = D.argmin(axis=1)
        best = np.take_along_axis(D, j[:, None], axis=1)[:, 0]
        if grad:
            assert g is not None
            # the nearest threat's gradient, from its parameters (radial and vertical parts)
            xj, yj, zj = p[:, 0] - X[j], p[:, 1] - Y[j], p[:, 2]
            rj = np.sqrt(xj * xj + yj * yj)
            drj = rj - R[j]
            dzj = np.maximum(Z0[j] - zj, zj - Z1[j])
            prj, pzj = np.maximum(drj, 0.0), np.maximum(dzj, 0.0)
            od = np.maximum(np.sqrt(prj * prj + pzj * pzj), 1e-12)
            inside = (drj <= 0) & (dzj <= 0)
            wr = np.where(inside, (drj >= dzj).astype(float), prj / od)
            wz = np.where(inside, (dzj > drj).astype(float), pzj / od)
            wz = np.where(zj > (Z0[j] + Z1[j]) / 2, wz, -wz)
            wr = wr / np.maximum(rj, 1e-12)
            g[:, 0] = wr * xj
            g[:, 1] = wr * yj
            g[:, 2] = wz
        return best, g

    def clearance(self, points) -> np.ndarray:
        """Signed clearance ``min(terrain field, exact threats)``, ``(N,)``.

        Terrain values are clipped to ``[-below_m, cap_m]`` (``cap_m`` means "at least about
        ``cap_m``"); see :meth:`error_bound` for the accuracy.  Points must lie in the box.
        """
        p = _as_points(points)
        out = np.empty(p.shape[0])
        for a in range(0, p.shape[0], _CHUNK):
            q = p[a : a + _CHUNK]
            out[a : a + _CHUNK] = np.minimum(self._terrain(q)[0], self._threat_dist(q)[0])
        return out

    __call__ = clearance

    def clearance_and_gradient(self, points) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`clearance` and the gradient of the nearer obstacle's distance, ``(N, 3)``
        (the trilinear interpolant's gradient for the terrain, exact for threats)."""
        p = _as_points(points)
        tv, tg = self._terrain(p, grad=True)
        dv, dg = self._threat_dist(p, grad=True)
        use = dv < tv
        return np.where(use, dv, tv), np.where(use[:, None], dg, tg)

    def error_bound(self, d, nodes: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Bounds ``(pessimistic, optimistic)`` of the terrain error at true distance ``d``:
        ``-pessimistic <= F - clip(d, -below_m, cap_m) <= optimistic``.

        ``pessimistic = h sqrt(3)/2 + e``; ``optimistic = min(h sqrt(3)/2, 3 h^2 / (8 rho)) + e``
        with ``rho = d - h sqrt(3)`` where positive (semiconcavity, see the module text), and
        ``e = node_tol_m`` where ``d >= 2 h sqrt 3``, ``node_tol_near_m`` nearer.  With
        ``nodes=False``, ``e = 0``: the interpolation's bound alone, which holds wherever the
        cell's nodes are exact (all but about 2 in 10^4 band nodes, see the module text)."""
        d = np.asarray(d, float)
        lip = self.h * _SQRT3 / 2.0
        rho = d - self.h * _SQRT3
        semi = np.where(rho > 0, 3.0 * self.h**2 / (8.0 * np.where(rho > 0, rho, 1.0)), np.inf)
        e = np.where(d >= 2.0 * self.h * _SQRT3, self.node_tol_m, self.node_tol_near_m)
        if not nodes:
            e = np.zeros_like(e)
        return lip + e, np.minimum(lip, semi) + e

    def optimistic_bound_at(self, d: float, nodes: bool = True) -> float:
        """How far the field can read *above* the truth at distance ``d`` (m); ``nodes=False``:
        the interpolation's part only (:meth:`error_bound`)."""
        return float(self.error_bound(np.array([d]), nodes=nodes)[1][0])

    def point_checker(self, threshold_m: float):
        """A scalar test ``ok(x, y, z) -> bool``: clearance ``>= threshold_m`` by the field
        (for sampling planners' per-state callbacks; pure Python floats, no numpy call)."""
        import math

        mv = memoryview(self._flat)  # type: ignore[arg-type]
        ox, oy, oz = (float(v) for v in self.origin)
        inv = 1.0 / self.h
        nx, ny, nz = self.shape
        sy, sx = nz, ny * nz
        mx, my, mz = nx - 1.000001, ny - 1.000001, nz - 1.000001
        cap, ztop, thr = self.cap_m, self.z_top, float(threshold_m)
        cyl = [tuple(map(float, c)) for c in self._threats.cyl]
        sph = [tuple(map(float, c)) for c in self._threats.sph]
        sqrt = math.sqrt

        def ok(x: float, y: float, z: float) -> bool:
            for cx, cy, r, z0, z1 in cyl:
                dx, dy = x - cx, y - cy
                dr = sqrt(dx * dx + dy * dy) - r
                dz = z0 - z if z0 - z > z - z1 else z - z1
                if dr > 0 or dz > 0:
                    pr, pz = (dr if dr > 0 else 0.0), (dz if dz > 0 else 0.0)
                    if pr * pr + pz * pz < thr * thr:
                        return False
                elif thr > (dr if dr > dz else dz):
                    return False
            for cx, cy, cz, r in sph:
                dx, dy, dz = x - cx, y - cy, z - cz
                if sqrt(dx * dx + dy * dy + dz * dz) - r < thr:
                    return False
            if z > ztop:
                return cap >= thr
            fx, fy, fz = (x - ox) * inv, (y - oy) * inv, (z - oz) * inv
            fx = 0.0 if fx < 0.0 else (mx if fx > mx else fx)
            fy = 0.0 if fy < 0.0 else (my if fy > my else fy)
            fz = 0.0 if fz < 0.0 else (mz if fz > mz else fz)
            i, j, k = int(fx), int(fy), int(fz)
            tx, ty, tz = fx - i, fy - j, fz - k
            b = i * sx + j * sy + k
            c000, c001, c010, c011 = mv[b], mv[b + 1], mv[b + sy], mv[b + sy + 1]
            b += sx
            c100, c101, c110, c111 = mv[b], mv[b + 1], mv[b + sy], mv[b + sy + 1]
            e00 = c000 + (c001 - c000) * tz
            e01 = c010 + (c011 - c010) * tz
            e10 = c100 + (c101 - c100) * tz
            e11 = c110 + (c111 - c110) * tz
            e0 = e00 + (e01 - e00) * ty
            e1 = e10 + (e11 - e10) * ty
            return e0 + (e1 - e0) * tx >= thr

        return ok

    @property
    def nbytes(self) -> int:
        return int(self.values.nbytes)


def grid_shape(
    world: World3D,
    spacing_m: float | None = None,
    cap_m: float | None = None,
    max_nodes: int = DEFAULT_MAX_NODES,
) -> tuple[float, tuple[int, int, int]]:
    """The spacing and the largest grid ``(nx, ny, nz)`` a field of ``world`` may use (the z
    extent from the bound on the terrain height: the highest peak, or the sum of all for
    ``combine="sum"``); the spacing grows by 10 % steps until the grid has at most
    ``max_nodes`` nodes."""
    d_s = float(world.safe_distance_m)
    cap = float(cap_m) if cap_m is not None else d_s + 5.0
    lo = np.asarray(world.bounds_min, float)
    hi = np.asarray(world.bounds_max, float)
    heights = [p.h for p in world.peaks]
    z_peak = float(sum(heights) if world.combine == "sum" else max(heights, default=0.0))
    h = float(spacing_m) if spacing_m else float(np.clip(d_s / 4.0, 1.0, 4.0))
    while True:
        nx, ny = (int(v) + 1 for v in np.ceil((hi[:2] - lo[:2]) / h))
        top = min(hi[2], z_peak + cap + 2 * h)
        nz = max(2, int(np.ceil((top - lo[2]) / h)) + 1)
        if nx * ny * nz <= max_nodes:
            return h, (nx, ny, nz)
        h *= 1.1


def _as_points(points) -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim == 1 and p.shape[0] == 3:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points: expected shape (N, 3), got {p.shape}")
    return p


def _newton_distance(
    world: World3D,
    p: np.ndarray,
    foot: np.ndarray,
    peaks: np.ndarray,
    h: float,
    n_iter: int = 3,
    feet: bool = False,
):
    """Distance from ``p (K, 3)`` (above the terrain) to the surface point reached by damped
    Newton steps on ``|(u, Z'(u)) - p|^2`` from the foot estimate ``foot (K, 2)``.

    ``Z'`` is the sum (``combine="sum"``) or the single peak (``"max"``) of the peaks listed per
    point in ``peaks (K, m)`` (the ones that shape the terrain near the estimate).  The result
    is the distance to ``(u, Z(u))`` (``sum``: a surface point) or to ``(u, Z_i(u))`` (``max``:
    on or under the terrain, so the segment to it crosses the surface); either way it is never
    below the true distance.  Steps are at most ``h`` long.  With ``feet``, also that point
    ``(K, 3)``.

    The steps run in float32 (coordinates relative to ``p``, so a few um; three times faster
    than float64, mostly ``exp``): they only choose ``u``.  The height at the final ``u`` and the
    distance are evaluated in float64, so the value is the distance to a point on or under the
    surface whatever rounding did to ``u`` (a foot off by ``delta`` along the surface changes
    the distance by ``O(delta^2)``)."""
    from worlds.geometry import _peaks

    pk = _peaks(world)
    f4 = np.float32
    one = peaks.shape[1] == 1  # a single peak: 1-D arrays, no reductions
    sel = peaks[:, 0] if one else peaks
    px, py, ph, ax, by = (a[sel] for a in (pk.x, pk.y, pk.h, pk.alpha, pk.beta))
    red = (lambda a: a) if one else (lambda a: a.sum(1))
    # float32 iteration in coordinates relative to p: u - p and each peak's centre - p
    q = np.zeros((p.shape[0], 3), dtype=f4)
    rx, ry = (foot[:, 0] - p[:, 0]).astype(f4), (foot[:, 1] - p[:, 1]).astype(f4)
    cx = ((px - p[:, 0]) if one else (px - p[:, 0, None])).astype(f4)
    cy = ((py - p[:, 1]) if one else (py - p[:, 1, None])).astype(f4)
    ph4, ax4, by4 = ph.astype(f4), ax.astype(f4), by.astype(f4)
    pz4 = p[:, 2].astype(f4)

    for _ in range(n_iter):
        du = (rx - cx) if one else (rx[:, None] - cx)
        dv = (ry - cy) if one else (ry[:, None] - cy)
        w = ph4 * np.exp(-ax4 * du * du - by4 * dv * dv)
        a_du, b_dv = ax4 * du, by4 * dv
        zx = red(f4(-2) * a_du * w)
        zy = red(f4(-2) * b_dv * w)
        zxx = red(w * (f4(4) * a_du * a_du - f4(2) * ax4))
        zyy = red(w * (f4(4) * b_dv * b_dv - f4(2) * by4))
        zxy = red(w * f4(4) * a_du * b_dv)
        sx, sy = _foot_step(q, rx, ry, red(w) - pz4, zx, zy, zxx, zyy, zxy, h)
        rx = rx - sx
        ry = ry - sy
    ux = p[:, 0] + rx.astype(np.float64)
    uy = p[:, 1] + ry.astype(np.float64)
    if world.combine == "sum":  # the surface point itself (all peaks)
        from worlds.geometry import terrain_height

        Z = terrain_height(world, np.column_stack([ux, uy]))
    else:
        du = (ux - px) if one else (ux[:, None] - px)
        dv = (uy - py) if one else (uy[:, None] - py)
        Z = red(ph * np.exp(-ax * du * du - by * dv * dv))
    d = np.sqrt((ux - p[:, 0]) ** 2 + (uy - p[:, 1]) ** 2 + (Z - p[:, 2]) ** 2)
    return (d, np.column_stack([ux, uy, Z])) if feet else d


def _foot_step(p, ux, uy, e, zx, zy, zxx, zyy, zxy, h: float):
    """The damped Newton move on ``|(u, Z(u)) - p|^2`` at ``u = (ux, uy)`` from the terrain's
    height error ``e = Z(u) - p_z`` and derivatives (Gauss-Newton where the Hessian is not
    positive, which is always a descent direction); at most ``h`` long.  To be subtracted."""
    gx = (ux - p[:, 0]) + e * zx
    gy = (uy - p[:, 1]) + e * zy
    hxx, hyy, hxy = 1 + zx * zx + e * zxx, 1 + zy * zy + e * zyy, zx * zy + e * zxy
    det = hxx * hyy - hxy * hxy
    ok = (det > 1e-9) & (hxx > 0)
    hxx = np.where(ok, hxx, 1 + zx * zx)
    hyy = np.where(ok, hyy, 1 + zy * zy)
    hxy = np.where(ok, hxy, zx * zy)
    det = hxx * hyy - hxy * hxy
    sx = (hyy * gx - hxy * gy) / det
    sy = (hxx * gy - hxy * gx) / det
    scale = np.minimum(1.0, h / np.maximum(np.sqrt(sx * sx + sy * sy), 1e-30))
    return scale * sx, scale * sy


def _column_jets(world: World3D, shape, origin, h: float, chunk: int = 4096):
    """Per grid column ``(shape[0], shape[1], 6)``: ``Z, Z_x, Z_y, Z_xx, Z_yy, Z_xy`` of the
    summed terrain (every peak, exact); ``None`` without peaks."""
    from worlds.geometry import _peaks

    pk = _peaks(world)
    if pk.h.size == 0:
        return None
    gx = origin[0] + h * np.arange(shape[0])
    gy = origin[1] + h * np.arange(shape[1])
    X, Y = (a.ravel() for a in np.meshgrid(gx, gy, indexing="ij"))
    out = np.empty((X.size, 6))
    for a in range(0, X.size, chunk):
        du = X[a : a + chunk, None] - pk.x
        dv = Y[a : a + chunk, None] - pk.y
        w = pk.h * np.exp(-pk.alpha * du * du - pk.beta * dv * dv)
        a_du, b_dv = pk.alpha * du, pk.beta * dv
        out[a : a + chunk, 0] = w.sum(1)
        out[a : a + chunk, 1] = (-2 * a_du * w).sum(1)
        out[a : a + chunk, 2] = (-2 * b_dv * w).sum(1)
        out[a : a + chunk, 3] = (w * (4 * a_du * a_du - 2 * pk.alpha)).sum(1)
        out[a : a + chunk, 4] = (w * (4 * b_dv * b_dv - 2 * pk.beta)).sum(1)
        out[a : a + chunk, 5] = (w * 4 * a_du * b_dv).sum(1)
    return out.reshape(shape[0], shape[1], 6)


def _newton_distance_jets(
    world: World3D, p: np.ndarray, foot: np.ndarray, jets: np.ndarray, origin, h: float, n_iter: int = 3
) -> np.ndarray:
    """:func:`_newton_distance` for ``combine="sum"``, the terrain near the iterate taken from
    the second-order Taylor expansion at the nearest column (``jets`` of :func:`_column_jets`,
    at most ``h / sqrt 2`` away: off by the third derivative times ``h^3``, a few mm) instead
    of every peak.  The result is the distance to ``(u, Z(u))`` with the exact ``Z`` (a surface
    point, so never below the true distance)."""
    from worlds.geometry import terrain_height

    nxp, nyp = jets.shape[:2]
    f4 = np.float32
    J4 = jets.astype(f4) if jets.dtype != f4 else jets
    # float32 steps in coordinates relative to p (see _newton_distance), float64 result
    q = np.zeros((p.shape[0], 3), dtype=f4)
    rx, ry = (foot[:, 0] - p[:, 0]).astype(f4), (foot[:, 1] - p[:, 1]).astype(f4)
    # the column centres relative to p: origin + h c - p
    ox, oy = (origin[0] - p[:, 0]).astype(f4), (origin[1] - p[:, 1]).astype(f4)
    pz4 = p[:, 2].astype(f4)
    inv, h4 = f4(1.0 / h), f4(h)
    for _ in range(n_iter):
        ci = np.clip(np.rint((rx - ox) * inv), 0, nxp - 1).astype(np.intp)
        cj = np.clip(np.rint((ry - oy) * inv), 0, nyp - 1).astype(np.intp)
        J = J4[ci, cj]
        dx, dy = rx - (ox + h4 * ci), ry - (oy + h4 * cj)
        zxx, zyy, zxy = J[:, 3], J[:, 4], J[:, 5]
        zx = J[:, 1] + zxx * dx + zxy * dy
        zy = J[:, 2] + zxy * dx + zyy * dy
        Z = J[:, 0] + J[:, 1] * dx + J[:, 2] * dy + f4(0.5) * (zxx * dx * dx + zyy * dy * dy) + zxy * dx * dy
        sx, sy = _foot_step(q, rx, ry, Z - pz4, zx, zy, zxx, zyy, zxy, h)
        rx = rx - sx
        ry = ry - sy
    ux = p[:, 0] + rx.astype(np.float64)
    uy = p[:, 1] + ry.astype(np.float64)
    Z = terrain_height(world, np.column_stack([ux, uy]))
    return np.sqrt((ux - p[:, 0]) ** 2 + (uy - p[:, 1]) ** 2 + (Z - p[:, 2]) ** 2)


def _top_peaks(world: World3D, shape, origin, h: float, m_max: int = 2, m_sum: int = 12):
    """Per grid column, the indices of the peaks that shape the terrain there, highest first:
    the highest and the second (``combine="max"``; -1 where the second is too low to own a
    foot point nearby) or the ``m_sum`` highest (``"sum"``)."""
    from worlds.geometry import _peak_heights, _peaks

    pk = _peaks(world)
    if pk.h.size == 0:
        return None
    gx = origin[0] + h * np.arange(shape[0])
    gy = origin[1] + h * np.arange(shape[1])
    X, Y = np.meshgrid(gx, gy, indexing="ij")
    Zi = _peak_heights(pk, X.ravel(), Y.ravel())
    m = min(m_max if world.combine == "max" else m_sum, pk.h.size)
    if m == pk.h.size:
        idx = np.broadcast_to(np.arange(m), (Zi.shape[0], m))
    else:
        idx = np.argpartition(-Zi, m - 1, axis=1)[:, :m]
    rows = np.arange(Zi.shape[0])[:, None]
    idx = np.take_along_axis(idx, np.argsort(-Zi[rows, idx], axis=1), axis=1)  # highest first
    if world.combine == "max" and m > 1:
        # the second peak can own the foot only near a crease: where it is within reach of
        # the first over a few cells (slope bounds of both)
        gap = Zi[rows[:, 0], idx[:, 0]] - Zi[rows[:, 0], idx[:, 1]]
        reach = 4.0 * h * (pk.slope[idx[:, 0]] + pk.slope[idx[:, 1]])
        idx[:, 1] = np.where(gap <= reach, idx[:, 1], -1)
    return np.ascontiguousarray(idx).reshape(shape[0], shape[1], m)


def _dome(Z: np.ndarray, h: float, radius: float, w: int, sign: int) -> np.ndarray:
    """``max_q Z(q) + sqrt(radius^2 - |q - p|^2)`` over grid columns ``q`` within ``radius``
    (``sign = +1``), or ``min_q Z(q) - sqrt(...)`` (``sign = -1``); beyond the edge the edge
    columns repeat (a grey dilation / erosion, in numpy: one shifted maximum per offset)."""
    nx, ny = Z.shape
    Zp = np.pad(Z, w, mode="edge")
    out = np.full(Z.shape, -np.inf if sign > 0 else np.inf)
    for a in range(-w, w + 1):
        for b in range(-w, w + 1):
            r2 = (a * h) ** 2 + (b * h) ** 2
            if r2 > radius**2:
                continue
            sl = Zp[w + a : w + a + nx, w + b : w + b + ny]
            c = float(np.sqrt(radius**2 - r2))
            if sign > 0:
                np.maximum(out, sl + c, out=out)
            else:
                np.minimum(out, sl - c, out=out)
    return out


def _sliding(a: np.ndarray, w: int, op, fill) -> np.ndarray:
    """``op`` (``np.maximum`` / ``np.minimum``) over the window ``[j - w, j + w]`` along axis 1,
    ``fill`` beyond the ends."""
    out = a.copy()
    for o in range(1, w + 1):
        op(out[:, :-o], a[:, o:], out=out[:, :-o])
        op(out[:, o:], a[:, :-o], out=out[:, o:])
    return out


def _band_nodes(klo: np.ndarray, khi: np.ndarray, nz: int):
    """Index arrays ``(i, j, k)`` of every node with ``klo[i, j] <= k <= khi[i, j]``."""
    kk = np.arange(nz, dtype=np.int32)
    mask = (kk >= klo[:, :, None]) & (kk <= khi[:, :, None])
    flat = np.flatnonzero(mask)
    col, k = np.divmod(flat, nz)
    i, j = np.divmod(col, klo.shape[1])
    return i, j, k


def _min_plus(
    src: np.ndarray,
    base: np.ndarray,
    stride: int,
    h: float,
    W: int,
    win: np.ndarray,
    z: np.ndarray | None = None,
):
    """One separable pass: ``min_{|o| <= win} (o h)^2 + s(o)`` per element.

    ``s(o) = src[base + o stride]`` (pass along y) or ``(z - src[base + o stride])^2`` (pass
    along x, ``src`` the heights).  ``win`` must be sorted in decreasing order; elements are
    processed in blocks of equal window.  Returns the sampled minimum (the squared distance to
    a sampled surface point, never below the truth), the minimizing offset and that offset
    moved to the vertex of the parabola through its neighbours (a foot estimate between
    columns, in cells).
    """
    n = base.size
    out = np.empty(n)
    arg = np.empty(n, np.int64)
    frac = np.empty(n)
    block = 8192  # temporaries stay in cache
    if src.size < 2**31 - (W + 1) * stride:
        base = base.astype(np.int32)  # half the index traffic
    for a in range(0, n, block):
        b = slice(a, min(n, a + block))
        w = int(win[b.start]) if win.size else W
        offs = np.arange(-w, w + 1, dtype=base.dtype)
        idx = offs[:, None] * stride + base[None, b]  # (2w + 1, B): one row per offset
        V = np.take(src, idx)
        if z is not None:
            np.subtract(z[None, b], V, out=V)
            np.square(V, out=V)
        V += ((offs * h) ** 2).astype(np.float32)[:, None]  # also turns -0.0 into +0.0
        # the first minimum over the offsets in one integer reduction: a non-negative float32
        # orders as its bit pattern, so (bits << sh | row) has the minimum value with the
        # lowest row (np.argmin along the short axis is several times slower)
        sh = int(2 * w).bit_length()
        key = (V.view(np.int32).astype(np.int64) << sh) | np.arange(2 * w + 1, dtype=np.int64)[:, None]
        mk = key.min(axis=0)
        j = (mk & ((1 << sh) - 1)).astype(np.intp)
        best = (mk >> sh).astype(np.int32).view(np.float32).astype(np.float64)
        cols = np.arange(V.shape[1])
        va = V[np.maximum(j - 1, 0), cols].astype(np.float64)
        vc = V[np.minimum(j + 1, 2 * w), cols].astype(np.float64)
        with np.errstate(invalid="ignore"):  # inf - inf where a window holds no value
            curv = va - 2.0 * best + vc
            ok = (j > 0) & (j < 2 * w) & np.isfinite(curv) & (curv > 0)
            shift = np.where(ok, (va - vc) / (2.0 * np.where(ok, curv, 1.0)), 0.0)
        out[b] = best
        arg[b] = j - w
        frac[b] = (j - w) + np.clip(shift, -0.5, 0.5)
    return out, arg, frac


@functools.lru_cache(maxsize=4)
def _cached(world: World3D, spacing_m, cap_m, below_m) -> ClearanceField:
    return ClearanceField(world, spacing_m=spacing_m, cap_m=cap_m, below_m=below_m)


def field_key(world: World3D) -> World3D:
    """``world`` without what a field does not read (name, start, goal): worlds that differ only
    there (a mission's legs, many start/goal pairs on one map) share one cached field."""
    x, y, z = (float(v) for v in world.bounds_min)
    lo = (x, y, z)
    return dataclasses.replace(world, name="", start=lo, goal=lo)


def field_for(
    world: World3D, spacing_m: float | None = None, cap_m: float | None = None, below_m: float | None = None
) -> ClearanceField:
    """A :class:`ClearanceField` of ``world``'s terrain and threats, built once per (geometry,
    parameters) and cached (the last 4; the key is :func:`field_key`, so the start and goal do
    not count).  Built in a parent process, it is inherited by forked workers."""
    return _cached(field_key(world), spacing_m, cap_m, below_m)
