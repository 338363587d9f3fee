"""A terrain mesh with a tight two-sided height error bound: crease vertices and local refinement.

The regular grid of :mod:`worlds.mesh` bridges the creases where two peaks of a
``combine="max"`` terrain meet, so its bound there grows linearly with the spacing (metres at
2 m).  :func:`adaptive_terrain` builds, on the same 2 m base grid:

* cells whose corners all belong to one peak (the peak that is highest there), and whose
  neighbours are at the same level, split into ``k x k`` sub-cells of two right triangles each
  (``k = 2**level``, vectorized);
* every other cell (a crease passes, or a finer neighbour leaves hanging vertices on its side)
  gets, per sub-cell, a *crease vertex* on every boundary segment whose ends belong to different
  peaks (the root of ``g_a - g_b`` on that segment, shared with the neighbour across it), a centre
  vertex on the crease inside the sub-cell (or the sub-cell centre when no crease passes), and a
  fan of triangles from that centre over the boundary ring.  The mesh is conforming (no
  T-junctions): a side is split at the same points from both sides;
* a cell whose largest triangle bound exceeds ``target_m`` goes one level finer, and the mesh is
  rebuilt, up to ``max_level``.

Bound per triangle (``rho^2`` is ``R^2`` for a non-obtuse triangle of circumradius R, and
``(L/2)^2`` for an obtuse one of longest side L: the largest ``sum_i l_i |x_i - x|^2`` over the
triangle).  ``M_i`` bounds the Hessian norm of peak i *on that triangle*: ``2 h_i max(alpha_i,
beta_i) psi(T_lo)`` with ``psi(T) = sup_{t >= T} max(1, 2t) e^-t`` and ``T_lo`` a lower bound of
``alpha u^2 + beta v^2`` over the triangle.  ``sum``: ``|I z - z| <= (sum_i M_i) rho^2 / 2``.
``max``: for any peak ``a`` (we try the owners of the three vertices and keep the best), with
``d_v = z(v) - g_a(v) >= 0`` at the vertices, ``I z = I g_a + I d``, so

* mesh above terrain: ``I z - z <= (I g_a - g_a) + I d <= M_a rho^2/2 + max_v d_v``;
* mesh below terrain: ``z - I z <= (z - g_a) + (g_a - I g_a)`` where ``z - g_a = max(0, max_b
  (g_b - g_a))`` and ``g_b - g_a <= max_v (g_b - g_a)(v) + (M_a + M_b) rho^2/2`` (the same
  interpolation bound applied to the smooth ``g_b - g_a``, whose linear interpolant is at most its
  largest vertex value).

On a triangle whose vertices all belong to ``a`` (crease vertices belong to both sides) ``d = 0``
and the bound is quadratic in the size; the crease term only appears where another peak can
actually rise above ``a`` inside the triangle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kernel.files import InputError
from worlds.geometry import _peaks
from worlds.model import World3D

__all__ = ["TerrainMesh", "adaptive_terrain", "grid_axis", "DEFAULT_TARGET_M", "DEFAULT_MAX_LEVEL"]

DEFAULT_TARGET_M = 0.1
DEFAULT_MAX_LEVEL = 3
_CHUNK = 40_000  # faces per chunk of the bound computation
_T1 = 1.0 - np.log(2.0)  # where e^-t meets 2/e


@dataclass(frozen=True)
class TerrainMesh:
    """Vertices (V, 3) with analytic heights, faces (F, 3) counter-clockwise seen from above, and
    per-face bounds (m) on ``|mesh - terrain|`` (``face_bound_m``) and on how far the mesh lies
    below the terrain (``face_bound_below_m``).  ``face_cell`` is the base cell of each face
    (``j * n_cells_x + i``); ``levels`` (n_cells_y, n_cells_x) the refinement of each cell."""

    vertices: np.ndarray
    faces: np.ndarray
    face_bound_m: np.ndarray
    face_bound_below_m: np.ndarray
    face_cell: np.ndarray
    face_sub: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    levels: np.ndarray
    target_m: float
    combine: str

    @property
    def bound_m(self) -> float:
        return float(self.face_bound_m.max()) if len(self.faces) else 0.0

    @property
    def bound_below_m(self) -> float:
        return float(self.face_bound_below_m.max()) if len(self.faces) else 0.0

    @property
    def where_xy(self) -> tuple[float, float]:
        """Centroid of the face with the largest bound."""
        f = self.faces[int(np.argmax(self.face_bound_m))]
        c = self.vertices[f, :2].mean(axis=0)
        return float(c[0]), float(c[1])

    def to_trimesh(self):
        import trimesh

        return trimesh.Trimesh(vertices=self.vertices, faces=self.faces, process=False)

    def cell_bounds(self) -> np.ndarray:
        """Largest face bound per base cell, shape (n_cells_y, n_cells_x)."""
        out = np.zeros(self.levels.size)
        np.maximum.at(out, self.face_cell, self.face_bound_m)
        return out.reshape(self.levels.shape)

    def height(self, xy) -> np.ndarray:
        """Mesh height (N,) at ``xy`` (N, 2) inside the box: linear on the face containing it."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        ncx = len(self.xs) - 1
        hx, hy = self.xs[1] - self.xs[0], self.ys[1] - self.ys[0]
        fx = (xy[:, 0] - self.xs[0]) / hx
        fy = (xy[:, 1] - self.ys[0]) / hy
        ci = np.clip(np.floor(fx).astype(int), 0, ncx - 1)
        cj = np.clip(np.floor(fy).astype(int), 0, len(self.ys) - 2)
        k = 2 ** self.levels[cj, ci]
        si = np.clip(np.floor((fx - ci) * k).astype(int), 0, k - 1)
        sj = np.clip(np.floor((fy - cj) * k).astype(int), 0, k - 1)
        key = (cj * ncx + ci).astype(np.int64) * 4096 + sj * k + si
        fkey = self.face_cell.astype(np.int64) * 4096 + self.face_sub
        order = np.argsort(fkey, kind="stable")
        sk = fkey[order]
        lo, hi = np.searchsorted(sk, key, "left"), np.searchsorted(sk, key, "right")
        out = np.full(len(xy), np.nan)
        best = np.full(len(xy), -np.inf)
        V = self.vertices
        for j in range(int((hi - lo).max(initial=0))):
            m = lo + j < hi
            idx = np.nonzero(m)[0]
            f = self.faces[order[lo[idx] + j]]
            a, b, c = V[f[:, 0]], V[f[:, 1]], V[f[:, 2]]
            p = xy[idx]
            det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
            with np.errstate(divide="ignore", invalid="ignore"):
                l1 = (
                    (p[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1])
                ) / det
                l2 = (
                    (b[:, 0] - a[:, 0]) * (p[:, 1] - a[:, 1]) - (p[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
                ) / det
            l0 = 1.0 - l1 - l2
            inside = np.minimum(np.minimum(l0, l1), l2)  # the most inside face wins (edges: ties)
            better = np.isfinite(inside) & (inside > best[idx])
            sel = idx[better]
            best[sel] = inside[better]
            out[sel] = (l0 * a[:, 2] + l1 * b[:, 2] + l2 * c[:, 2])[better]
        return out


# -- peaks ------------------------------------------------------------------------------------
class _Terrain:
    def __init__(self, world: World3D):
        pk = _peaks(world)
        self.x, self.y, self.h, self.alpha, self.beta = pk.x, pk.y, pk.h, pk.alpha, pk.beta
        self.sum = world.combine == "sum"
        self.M0 = 2.0 * self.h * np.maximum(self.alpha, self.beta)
        self.P = len(self.h)

    def peaks_at(self, x, y) -> np.ndarray:
        du = x[:, None] - self.x
        dv = y[:, None] - self.y
        return self.h * np.exp(-self.alpha * du * du - self.beta * dv * dv)

    def z(self, Zi) -> np.ndarray:
        if self.P == 0:
            return np.zeros(len(Zi))
        return Zi.sum(axis=1) if self.sum else np.maximum(Zi.max(axis=1), 0.0)

    def owner(self, x, y) -> np.ndarray:
        if self.P == 0 or self.sum:
            return np.zeros(len(x), dtype=int)
        return self.peaks_at(x, y).argmax(axis=1)

    def diff(self, a, b, x, y) -> np.ndarray:
        """``g_a - g_b`` at (x, y), element-wise peak indices a, b."""
        ga = self.h[a] * np.exp(-self.alpha[a] * (x - self.x[a]) ** 2 - self.beta[a] * (y - self.y[a]) ** 2)
        gb = self.h[b] * np.exp(-self.alpha[b] * (x - self.x[b]) ** 2 - self.beta[b] * (y - self.y[b]) ** 2)
        return ga - gb

    def diff_grad(self, a, b, x, y) -> np.ndarray:
        out = np.zeros((len(x), 2))
        for k, s in ((a, 1.0), (b, -1.0)):
            du, dv = x - self.x[k], y - self.y[k]
            g = self.h[k] * np.exp(-self.alpha[k] * du * du - self.beta[k] * dv * dv)
            out[:, 0] += s * -2.0 * self.alpha[k] * du * g
            out[:, 1] += s * -2.0 * self.beta[k] * dv * g
        return out

    def local_M(self, cx, cy, r_scaled) -> np.ndarray:
        """(N, P) Hessian-norm bounds of each peak over discs (scaled radius ``r_scaled`` (N, P))
        around (cx, cy)."""
        su = (cx[:, None] - self.x) * np.sqrt(self.alpha)
        sv = (cy[:, None] - self.y) * np.sqrt(self.beta)
        t = np.maximum(np.hypot(su, sv) - r_scaled, 0.0) ** 2
        psi = np.where(t <= _T1, np.exp(-t), np.where(t <= 1.0, 2.0 / np.e, 2.0 * t * np.exp(-t)))
        return self.M0 * psi


def grid_axis(lo: float, hi: float, spacing: float) -> np.ndarray:
    """Grid lines from ``lo`` to ``hi`` at most ``spacing`` apart (the box divided evenly)."""
    n = max(2, int(np.ceil((hi - lo) / spacing - 1e-9)) + 1)
    return np.linspace(lo, hi, n)


def check_cells(world: World3D, spacing_m: float, limit: int, what: str) -> None:
    """Refuse a grid of more than ``limit`` cells over the world's box (before allocating)."""
    from kernel.limits import check_limit

    nx = np.ceil((world.bounds_max[0] - world.bounds_min[0]) / spacing_m)
    ny = np.ceil((world.bounds_max[1] - world.bounds_min[1]) / spacing_m)
    cells = float(nx) * float(ny)
    if cells > limit:
        check_limit(int(min(cells, 1e30)), limit, f"--spacing {spacing_m:g}", what)


def _bisect(f, lo, hi, n_iter: int = 60):
    """Vectorized bisection for roots of ``f(t)`` with ``f(lo) >= 0 >= f(hi)`` element-wise."""
    for _ in range(n_iter):
        mid = 0.5 * (lo + hi)
        pos = f(mid) >= 0.0
        lo = np.where(pos, mid, lo)
        hi = np.where(pos, hi, mid)
    return 0.5 * (lo + hi)


# -- the bound --------------------------------------------------------------------------------
def _face_bounds(ter: _Terrain, V2: np.ndarray, Zi: np.ndarray, z: np.ndarray, faces: np.ndarray):
    """Two-sided and below bounds (F,) for faces on vertices V2 (V, 2) with peak heights Zi."""
    nF = len(faces)
    both, below = np.zeros(nF), np.zeros(nF)
    if ter.P == 0 or nF == 0:
        return both, below
    for s in range(0, nF, _CHUNK):
        f = faces[s : s + _CHUNK]
        p = V2[f]  # (n, 3, 2)
        e = np.stack([np.sum((p[:, (i + 1) % 3] - p[:, (i + 2) % 3]) ** 2, axis=1) for i in range(3)], 1)
        emax = e.max(axis=1)
        obtuse = 2.0 * emax >= e.sum(axis=1)  # largest^2 >= sum of the other two
        area2 = np.abs(
            (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
            - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            R2 = e.prod(axis=1) / (4.0 * area2 * area2)  # (abc)^2 / (16 A^2), area2 = 2A
        rho2 = np.where(obtuse | ~np.isfinite(R2), emax / 4.0, R2)
        c = p.mean(axis=1)
        # scaled radius around the centroid reaching every vertex, per peak
        du = p[:, :, 0] - c[:, None, 0]
        dv = p[:, :, 1] - c[:, None, 1]
        r_s = np.sqrt(np.max(du[:, :, None] ** 2 * ter.alpha + dv[:, :, None] ** 2 * ter.beta, axis=1))
        M = ter.local_M(c[:, 0], c[:, 1], r_s)  # (n, P)
        half = 0.5 * rho2
        if ter.sum:
            b = M.sum(axis=1) * half
            both[s : s + len(f)], below[s : s + len(f)] = b, b
            continue
        G = Zi[f]  # (n, 3, P) peak heights at vertices
        zv = z[f]  # (n, 3)
        best_both = np.full(len(f), np.inf)
        best_below = np.full(len(f), np.inf)
        rows = np.arange(len(f))
        for v in range(3):  # candidate a: owner of vertex v
            a = G[:, v, :].argmax(axis=1)
            ga = G[rows, :, a]  # (n, 3)
            d = np.max(zv - ga, axis=1)  # max_v (z - g_a)(v) >= 0
            Ma = M[rows, a]
            rise = np.max(G - ga[:, :, None], axis=1) + (Ma[:, None] + M) * half[:, None]  # (n, P)
            rise[rows, a] = 0.0
            excess = np.maximum(rise.max(axis=1), 0.0)
            lo = excess + Ma * half
            up = Ma * half + d
            best_below = np.minimum(best_below, lo)
            best_both = np.minimum(best_both, np.maximum(lo, up))
        both[s : s + len(f)], below[s : s + len(f)] = best_both, best_below
    # rounding: vertex heights and the interpolation itself carry ~1e-13 relative error
    scale = 1e-9 + 1e-12 * (np.abs(z).max() if len(z) else 0.0)
    return both + scale, below + scale


# -- construction -----------------------------------------------------------------------------
def _initial_levels(ter: _Terrain, xs, ys, target_m: float, max_level: int) -> np.ndarray:
    hx, hy = xs[1] - xs[0], ys[1] - ys[0]
    cx, cy = np.meshgrid(0.5 * (xs[:-1] + xs[1:]), 0.5 * (ys[:-1] + ys[1:]))
    cx, cy = cx.ravel(), cy.ravel()
    if ter.P == 0:
        return np.zeros((len(ys) - 1, len(xs) - 1), dtype=int)
    r = 0.5 * np.hypot(hx * np.sqrt(ter.alpha), hy * np.sqrt(ter.beta))[None, :]
    M = ter.local_M(cx, cy, np.broadcast_to(r, (len(cx), ter.P)))
    Mc = M.sum(axis=1) if ter.sum else M.max(axis=1)
    rho2_0 = (hx * hx + hy * hy) / 4.0
    # smallest level whose smooth bound M rho^2 / 2 is within the target
    need = np.log2(np.sqrt(np.maximum(Mc * rho2_0 / 2.0 / target_m, 1.0)))
    return np.clip(np.ceil(need - 1e-12), 0, max_level).astype(int).reshape(len(ys) - 1, len(xs) - 1)


class _Builder:
    def __init__(self, world: World3D, xs, ys, max_level: int):
        self.ter = _Terrain(world)
        self.xs, self.ys = xs, ys
        self.K = 2**max_level
        self.ncx, self.ncy = len(xs) - 1, len(ys) - 1
        self.NI = self.ncx * self.K + 1
        self.dx = (xs[1] - xs[0]) / self.K
        self.dy = (ys[1] - ys[0]) / self.K
        self._ex: np.ndarray | None = None
        self._ey: np.ndarray | None = None

    def lattice_peaks(self, key) -> np.ndarray:
        """(N, P) peak heights at lattice points: separable, ``h e^-alpha du^2 e^-beta dv^2``."""
        key = np.asarray(key, dtype=np.int64)
        if self._ex is None:
            t = self.ter
            lx = self.xs[0] + np.arange(self.NI) * self.dx
            ly = self.ys[0] + np.arange(self.ncy * self.K + 1) * self.dy
            self._ex = t.h * np.exp(-t.alpha * (lx[:, None] - t.x) ** 2)
            self._ey = np.exp(-t.beta * (ly[:, None] - t.y) ** 2)
        assert self._ex is not None and self._ey is not None
        return self._ex[key % self.NI] * self._ey[key // self.NI]

    def lattice_xy(self, key):
        key = np.asarray(key, dtype=np.int64)
        return self.xs[0] + (key % self.NI) * self.dx, self.ys[0] + (key // self.NI) * self.dy

    def build(self, levels: np.ndarray):
        """Vertices, heights, faces (with cells and sub-cells) and per-face bounds for ``levels``."""
        L = levels
        special = self._special_mask(L)
        cell_bound = self._regular_cell_bounds(L, special)
        faces, fcell, fsub, n_regular = self._regular_faces(L, special)
        extra_xy: list = []  # crease and centre vertices
        sp = self._special(L, special, extra_xy)
        if sp is not None:
            faces.append(sp[0])
            fcell.append(sp[1])
            fsub.append(sp[2])
        F = np.vstack(faces) if faces else np.zeros((0, 3), dtype=np.int64)
        cells = np.concatenate(fcell) if fcell else np.zeros(0, dtype=np.int64)
        subs = np.concatenate(fsub) if fsub else np.zeros(0, dtype=np.int64)
        V2, Zi, z, faces_idx = self._vertices(F, extra_xy)
        both, below = _face_bounds(self.ter, V2, Zi, z, faces_idx[n_regular:])
        reg = cell_bound.ravel()[cells[:n_regular]]
        return (V2, z, faces_idx, cells, subs, np.concatenate([reg, both]), np.concatenate([reg, below]))

    @staticmethod
    def _special_mask(L: np.ndarray) -> np.ndarray:
        """Cells with a finer neighbour (their sides carry extra vertices)."""
        pad = np.pad(L, 1, constant_values=-1)
        nb_max = np.maximum.reduce([pad[1:-1, :-2], pad[1:-1, 2:], pad[:-2, 1:-1], pad[2:, 1:-1]])
        return nb_max > L

    def _regular_cell_bounds(self, L: np.ndarray, special: np.ndarray) -> np.ndarray:
        """One bound per regular cell; marks cells with mixed vertex owners special (in place)."""
        # cells with a mixed owner at any of their own lattice vertices are special; the others
        # get one bound for all their faces (the per-face formula with the cell's worst terms)
        K, NI = self.K, self.NI
        cell_bound = np.zeros(L.shape)
        ter = self.ter
        hx, hy = self.dx * K, self.dy * K
        for lev in np.unique(L):
            cj, ci = np.nonzero((L == lev) & ~special)
            if len(ci) == 0 or ter.P == 0:
                continue
            k, step = 2**lev, K >> lev
            o = np.arange(k + 1) * step
            II = np.broadcast_to(ci[:, None, None] * K + o[None, None, :], (len(ci), k + 1, k + 1))
            J = np.broadcast_to(cj[:, None, None] * K + o[None, :, None], (len(ci), k + 1, k + 1))
            keys = (J * NI + II).reshape(len(ci), -1)
            G = self.lattice_peaks(keys.ravel()).reshape(len(ci), keys.shape[1], ter.P)
            cx, cy = self.xs[0] + (ci + 0.5) * hx, self.ys[0] + (cj + 0.5) * hy
            r = 0.5 * np.hypot(hx * np.sqrt(ter.alpha), hy * np.sqrt(ter.beta))
            M = ter.local_M(cx, cy, np.broadcast_to(r, (len(ci), ter.P)))
            half = 0.5 * (hx * hx + hy * hy) / (4.0 * k * k)  # rho^2 / 2 of the right triangles
            if ter.sum:
                cell_bound[cj, ci] = M.sum(axis=1) * half
                continue
            own = G.argmax(axis=2)
            mixed = (own != own[:, :1]).any(axis=1)
            special[cj[mixed], ci[mixed]] = True
            rows = np.arange(len(ci))
            a = own[:, 0]
            ga = G[rows, :, a]  # (n, V)
            Ma = M[rows, a]
            rise = np.max(G - ga[:, :, None], axis=1) + (Ma[:, None] + M) * half
            rise[rows, a] = 0.0
            cell_bound[cj, ci] = np.maximum(rise.max(axis=1), 0.0) + Ma * half
        cell_bound += 1e-9
        return cell_bound

    def _regular_faces(self, L: np.ndarray, special: np.ndarray):
        """Two triangles per sub-cell of the regular cells, vectorized per level, as lattice keys."""
        K, NI, ncx = self.K, self.NI, self.ncx
        faces, fcell, fsub = [], [], []  # faces as lattice keys or negative ids
        n_regular = 0
        for lev in np.unique(L):
            cj, ci = np.nonzero((L == lev) & ~special)
            if len(ci) == 0:
                continue
            k, step = 2**lev, K >> lev
            s = np.arange(k) * step
            shape = (len(ci), k, k)
            II = np.broadcast_to(ci[:, None, None] * K + s[None, None, :], shape).ravel()
            J = np.broadcast_to(cj[:, None, None] * K + s[None, :, None], shape).ravel()
            a = J * NI + II
            b, c, d = a + step, a + step * NI, a + step * NI + step
            cell = np.repeat(cj * ncx + ci, k * k)
            sub = np.tile((np.arange(k)[:, None] * k + np.arange(k)[None, :]).ravel(), len(ci))
            faces += [np.column_stack([a, b, d]), np.column_stack([a, d, c])]
            fcell += [cell, cell]
            fsub += [sub, sub]
            n_regular += 2 * len(cell)
        return faces, fcell, fsub, n_regular

    def _vertices(self, F: np.ndarray, extra_xy: list):
        """The used lattice points then the extra points: xy, peak heights, heights, face indices."""
        # vertices: lattice keys (>= 0) and extra points (-1 - index)
        used = np.zeros(self.NI * (self.ncy * self.K + 1), dtype=bool)
        used[F[F >= 0]] = True
        lat = np.flatnonzero(used)
        index = np.cumsum(used) - 1
        ex = np.array(extra_xy, dtype=float).reshape(-1, 2)
        lx, ly = self.lattice_xy(lat)
        V2 = np.vstack([np.column_stack([lx, ly]), ex])
        faces_idx = np.where(F >= 0, index[np.maximum(F, 0)], len(lat) + (-1 - F))
        Zi = np.vstack([self.lattice_peaks(lat), self.ter.peaks_at(ex[:, 0], ex[:, 1])])
        z = self.ter.z(Zi)
        return V2, Zi, z, faces_idx.astype(np.int64)

    def _crease_chain(self, a: int, b: int, ux, uy, vx, vy, depth: int) -> list:
        """Crease points from (u, owned by a) to (v, owned by b), in order, when other peaks
        own parts of the segment between."""
        ter = self.ter
        t = _bisect(
            lambda t: ter.diff(np.array([a]), np.array([b]), ux + t * (vx - ux), uy + t * (vy - uy)),
            np.zeros(1),
            np.ones(1),
        )[0]
        rx, ry = ux + t * (vx - ux), uy + t * (vy - uy)
        c = int(ter.owner(np.array([rx]), np.array([ry]))[0])
        if c in (a, b) or depth >= 4:
            return [(rx, ry, a, b)]
        return self._crease_chain(a, c, ux, uy, rx, ry, depth + 1) + self._crease_chain(
            c, b, rx, ry, vx, vy, depth + 1
        )

    def _special(self, L, special, extra_xy):
        """Fans over the boundary rings of the sub-cells of special cells."""
        cj_s, ci_s = np.nonzero(special)
        if len(ci_s) == 0:
            return None
        rings, meta = self._sub_cell_rings(L, cj_s, ci_s)
        own = self._ring_owners(rings)
        seg_pts, pair_of = self._crease_points(rings, own, extra_xy)
        full, owners = _rings_with_creases(rings, own, seg_pts)
        cx, cy = self._centres(meta, full, owners, extra_xy)
        base = len(extra_xy)
        extra_xy.extend(np.column_stack([cx, cy]).tolist())
        return self._fans(full, owners, meta, pair_of, extra_xy, base)

    def _sub_cell_rings(self, L, cj_s, ci_s):
        """Counter-clockwise lattice-key rings of the sub-cells of the special cells, with meta
        ``(cell, sub-cell, I0, J0, step)``; a side next to a finer cell carries its vertices."""
        K, NI = self.K, self.NI
        rings, meta = [], []
        for cj, ci in zip(cj_s.tolist(), ci_s.tolist()):
            lev = int(L[cj, ci])
            k, step = 2**lev, K >> lev
            nb = {
                "s": L[cj - 1, ci] if cj > 0 else -1,
                "n": L[cj + 1, ci] if cj + 1 < L.shape[0] else -1,
                "w": L[cj, ci - 1] if ci > 0 else -1,
                "e": L[cj, ci + 1] if ci + 1 < L.shape[1] else -1,
            }
            for sj in range(k):
                for si in range(k):
                    I0, J0 = ci * K + si * step, cj * K + sj * step
                    ring = []
                    # sides counter-clockwise: south, east, north, west
                    for (di, dj), side, edge in (
                        ((1, 0), "s", sj == 0),
                        ((0, 1), "e", si == k - 1),
                        ((-1, 0), "n", sj == k - 1),
                        ((0, -1), "w", si == 0),
                    ):
                        m = 1
                        if edge and nb[side] > lev:
                            m = 2 ** (int(nb[side]) - lev)
                        sub = step // m
                        for t in range(m):
                            ring.append((J0 + dj * t * sub) * NI + I0 + di * t * sub)
                        I0, J0 = I0 + di * step, J0 + dj * step
                    rings.append(ring)
                    meta.append(
                        (cj * self.ncx + ci, sj * k + si, ci * K + si * step, cj * K + sj * step, step)
                    )
        return rings, meta

    def _ring_owners(self, rings) -> dict:
        """Lattice key -> owning peak (0 for ``sum`` or no peaks) for every ring vertex."""
        ter = self.ter
        allk = np.unique(np.fromiter((q for r in rings for q in r), dtype=np.int64))
        own_a = (
            self.lattice_peaks(allk).argmax(axis=1)
            if ter.P and not ter.sum
            else np.zeros(len(allk), dtype=int)
        )
        return dict(zip(allk.tolist(), own_a.tolist()))

    def _crease_points(self, rings, own, extra_xy):
        """Crease points on ring segments whose ends have different owners (shared across cells),
        appended to ``extra_xy``: ``(u, v) -> crease ids`` and ``crease id -> owner pair``."""
        ter = self.ter
        segs = set()
        for r in rings:
            for u, v in zip(r, r[1:] + r[:1]):
                if own[u] != own[v]:
                    segs.add((min(u, v), max(u, v)))
        seg_pts: dict = {}  # (u, v), u < v -> crease ids u..v
        pair_of: dict = {}  # crease id -> (owner, owner)
        if not segs:
            return seg_pts, pair_of
        S = np.array(sorted(segs), dtype=np.int64)
        ux, uy = self.lattice_xy(S[:, 0])
        vx, vy = self.lattice_xy(S[:, 1])
        a = np.array([own[u] for u in S[:, 0].tolist()])
        b = np.array([own[v] for v in S[:, 1].tolist()])
        t = _bisect(
            lambda t: ter.diff(a, b, ux + t * (vx - ux), uy + t * (vy - uy)),
            np.zeros(len(S)),
            np.ones(len(S)),
        )
        rx, ry = ux + t * (vx - ux), uy + t * (vy - uy)
        top = ter.owner(rx, ry)
        for n, (u, v) in enumerate(S.tolist()):
            if top[n] in (a[n], b[n]):
                pts = [(rx[n], ry[n], int(a[n]), int(b[n]))]
            else:  # a third peak rises between: a|c ... c|b, found recursively
                pts = self._crease_chain(int(a[n]), int(b[n]), ux[n], uy[n], vx[n], vy[n], 0)
            ids = []
            for q in pts:
                ids.append(-1 - len(extra_xy))
                pair_of[ids[-1]] = (min(q[2], q[3]), max(q[2], q[3]))
                extra_xy.append([float(q[0]), float(q[1])])
            seg_pts[(u, v)] = ids
        return seg_pts, pair_of

    def _centres(self, meta, full, owners, extra_xy):
        """Fan centre of each sub-cell: its middle, moved onto the crease (two owners) or the
        triple point (three owners) when that lies inside."""
        meta_a = np.array(meta, dtype=np.int64)
        x0 = self.xs[0] + meta_a[:, 2] * self.dx
        y0 = self.ys[0] + meta_a[:, 3] * self.dy
        wx, wy = meta_a[:, 4] * self.dx, meta_a[:, 4] * self.dy
        cx, cy = x0 + 0.5 * wx, y0 + 0.5 * wy
        two = [i for i in range(len(full)) if len(owners[i]) == 2]
        if two:
            self._crease_centres(two, full, owners, extra_xy, x0, y0, wx, wy, cx, cy)
        three = [i for i in range(len(full)) if len(owners[i]) == 3]
        if three:
            self._triple_centres(three, owners, x0, y0, wx, wy, cx, cy)
        return cx, cy

    def _crease_centres(self, two, full, owners, extra_xy, x0, y0, wx, wy, cx, cy) -> None:
        """Two-owner sub-cells: centre on the crease, across from the crease points' mean (in place)."""
        ter = self.ter
        ex = np.array(extra_xy)
        idx = np.array(two)
        la: list = []
        lb: list = []
        lx: list = []
        ly: list = []
        for i in two:
            a_, b_ = sorted(owners[i])
            pts = [ex[-1 - q] for q in full[i] if q < 0]
            la.append(a_)
            lb.append(b_)
            m_ = np.mean(pts, axis=0) if pts else (cx[i], cy[i])
            lx.append(m_[0])
            ly.append(m_[1])
        pa, pb, mx, my = np.array(la), np.array(lb), np.array(lx), np.array(ly)
        g = ter.diff_grad(pa, pb, mx, my)
        gn = np.linalg.norm(g, axis=1)
        ok = gn > 0
        d = np.where(ok[:, None], g / np.where(ok, gn, 1.0)[:, None], 0.0)
        reach = 0.75 * np.hypot(wx[idx], wy[idx])
        # along d, g_a - g_b increases: f(-reach) < 0 < f(reach) when bracketed
        f = lambda t: -ter.diff(pa, pb, mx + t * d[:, 0], my + t * d[:, 1])
        bracket = ok & (f(-reach) >= 0) & (f(reach) <= 0)
        t = _bisect(f, -reach, reach)
        px, py = mx + t * d[:, 0], my + t * d[:, 1]
        mgx, mgy = 0.02 * wx[idx], 0.02 * wy[idx]
        inside = (
            bracket
            & (px > x0[idx] + mgx)
            & (px < x0[idx] + wx[idx] - mgx)
            & (py > y0[idx] + mgy)
            & (py < y0[idx] + wy[idx] - mgy)
        )
        cx[idx[inside]], cy[idx[inside]] = px[inside], py[inside]

    def _triple_centres(self, three, owners, x0, y0, wx, wy, cx, cy) -> None:
        """Three-owner sub-cells: centre at the triple point, by Newton from the middle (in place)."""
        ter = self.ter
        idx = np.array(three)
        abc = np.array([sorted(owners[i]) for i in three])
        px, py = cx[idx].copy(), cy[idx].copy()
        for _ in range(30):  # Newton on (g_a - g_b, g_a - g_c) = 0
            f1 = ter.diff(abc[:, 0], abc[:, 1], px, py)
            f2 = ter.diff(abc[:, 0], abc[:, 2], px, py)
            j1 = ter.diff_grad(abc[:, 0], abc[:, 1], px, py)
            j2 = ter.diff_grad(abc[:, 0], abc[:, 2], px, py)
            det = j1[:, 0] * j2[:, 1] - j1[:, 1] * j2[:, 0]
            det = np.where(np.abs(det) > 1e-300, det, np.inf)
            px = px - (j2[:, 1] * f1 - j1[:, 1] * f2) / det
            py = py - (-j2[:, 0] * f1 + j1[:, 0] * f2) / det
        mgx, mgy = 0.02 * wx[idx], 0.02 * wy[idx]
        inside = (
            np.isfinite(px)
            & np.isfinite(py)
            & (px > x0[idx] + mgx)
            & (px < x0[idx] + wx[idx] - mgx)
            & (py > y0[idx] + mgy)
            & (py < y0[idx] + wy[idx] - mgy)
        )
        cx[idx[inside]], cy[idx[inside]] = px[inside], py[inside]

    def _fans(self, full, owners, meta, pair_of, extra_xy, base):
        """Triangle fans (apex, u, v) over each ring, split along creases into one-owner pieces."""
        tri, cell, sub = [], [], []
        for i, fr in enumerate(full):
            pieces = _chord_pieces(fr, pair_of) if len(owners[i]) > 1 else None
            if pieces is None:
                pieces, apexes = [fr], [-1 - (base + i)]
            else:  # each piece lies in one owner's region: fan from its centroid
                apexes = []
                for pc in pieces:
                    apexes.append(-1 - len(extra_xy))
                    pts = [extra_xy[-1 - q] if q < 0 else self.lattice_xy(q) for q in pc]
                    extra_xy.append(np.mean(np.array(pts, dtype=float), axis=0).tolist())
            for pc, c in zip(pieces, apexes):
                for u, v in zip(pc, pc[1:] + pc[:1]):
                    tri.append((c, u, v))
                cell.extend([meta[i][0]] * len(pc))
                sub.extend([meta[i][1]] * len(pc))
        return (np.array(tri, dtype=np.int64), np.array(cell, dtype=np.int64), np.array(sub, dtype=np.int64))


def _rings_with_creases(rings, own, seg_pts):
    """Each ring with its crease points inserted in order, and the set of owners on it."""
    full, owners = [], []
    for r in rings:
        fr, os_ = [], set()
        for u, v in zip(r, r[1:] + r[:1]):
            fr.append(u)
            os_.add(own[u])
            if own[u] != own[v]:
                ids = seg_pts[(min(u, v), max(u, v))]
                fr.extend(ids if u < v else ids[::-1])
        full.append(fr)
        owners.append(os_)
    return full, owners


def _chord_pieces(ring: list, pair_of: dict):
    """Split a convex ring (vertex ids, crease ids negative) along chords joining the two crease
    points of each owner pair; ``None`` unless every pair has exactly two and no chords cross."""
    pos: dict = {}
    for n, q in enumerate(ring):
        if q < 0:
            pos.setdefault(pair_of[q], []).append(n)
    if not pos or any(len(v) != 2 for v in pos.values()):
        return None
    chords = [tuple(v) for v in pos.values()]
    for x in range(len(chords)):
        i1, j1 = chords[x]
        for y in range(x + 1, len(chords)):
            i2, j2 = chords[y]
            if (i1 < i2 < j1) != (i1 < j2 < j1):
                return None
    pieces = [list(range(len(ring)))]
    for i, j in chords:
        for k, pc in enumerate(pieces):
            if i in pc and j in pc:
                a, b = pc.index(i), pc.index(j)
                a, b = min(a, b), max(a, b)
                if b - a < 2 and (a + len(pc) - b) < 2:
                    break
                pieces[k : k + 1] = [pc[a : b + 1], pc[b:] + pc[: a + 1]]
                break
    return [[ring[n] for n in pc] for pc in pieces if len(pc) >= 3]


def adaptive_terrain(
    world: World3D,
    spacing_m: float = 2.0,
    target_m: float = DEFAULT_TARGET_M,
    max_level: int = DEFAULT_MAX_LEVEL,
) -> TerrainMesh:
    """The terrain mesh on a base grid of ``spacing_m`` refined until every face's two-sided
    bound is at most ``target_m`` (or the cell reached ``max_level``: the bound then says so).

    Parameters
    ----------
    world : World3D
    spacing_m : float
        Base grid spacing (at most; the cells divide the box evenly).
    target_m : float
        Bound to reach on every face (m).
    max_level : int
        Finest refinement: cells split into ``2**max_level`` per side.
    """
    if not (np.isfinite(spacing_m) and spacing_m > 0):
        raise InputError(f"spacing_m: must be a finite number > 0, got {spacing_m}")
    if not (np.isfinite(target_m) and target_m > 0):
        raise InputError(f"target_m: must be a finite number > 0, got {target_m}")
    from kernel.limits import MAX_TIGHT_MESH_CELLS

    check_cells(world, spacing_m, MAX_TIGHT_MESH_CELLS, "base cells of the tight terrain mesh")
    xs = grid_axis(world.bounds_min[0], world.bounds_max[0], spacing_m)
    ys = grid_axis(world.bounds_min[1], world.bounds_max[1], spacing_m)
    b = _Builder(world, xs, ys, max_level)
    levels = _initial_levels(b.ter, xs, ys, target_m, max_level)
    while True:
        V2, z, faces, fcell, fsub, both, below = b.build(levels)
        flat = np.zeros(levels.size)
        np.maximum.at(flat, fcell, both)
        cb = flat.reshape(levels.shape)
        grow = (cb > target_m) & (levels < max_level)
        if not grow.any():
            break
        # the bound shrinks about 4x per level (quadratic in the size): jump there at once
        step = np.ceil(np.log(np.maximum(cb / target_m, 1.0)) / np.log(4.0) - 1e-9).astype(int)
        levels = np.where(grow, np.minimum(levels + np.maximum(step, 1), max_level), levels)
    return TerrainMesh(
        np.column_stack([V2, z]),
        faces,
        both,
        below,
        fcell,
        fsub,
        xs,
        ys,
        levels,
        float(target_m),
        world.combine,
    )
