"""Analytic geometry of worlds, vectorized over points.

Terrain (see :mod:`worlds.model`): peak ``i`` is
``Z_i(x, y) = h_i exp(-alpha_i (x - x_i)^2 - beta_i (y - y_i)^2)`` with
``alpha_i = k1 / sx_i^2``, ``beta_i = k2 / sy_i^2``; the terrain is
``Z = max(0, max_i Z_i)`` (``combine="max"``) or ``Z = sum_i Z_i``
(``combine="sum"``), above the ground plane ``z = 0``.

Signed clearance
----------------
:func:`clearance` is the signed Euclidean distance from a point to the nearest
obstacle surface: the terrain surface ``z = Z(x, y)`` or a threat (finite vertical
cylinder with its caps, or sphere); negative inside.

*Accuracy statement.*  For points on or above the terrain the terrain distance is
exact to 1e-3 m (measured against a brute-force reference: below 1e-4 m, see
``results/worlds/``; a pair is skipped when its lower bound is within 1e-5 m of
the distance already known); threat
distances are exact in closed form.  With ``max_distance=D`` every returned
value below ``D`` is exact in the same sense, while values at or above ``D``
may be lower bounds of the true distance (never above it).  Inside the terrain
the value is negative and its magnitude is a lower bound of the depth (the
vertical depth divided by ``sqrt(1 + L^2)``, ``L`` the terrain's maximum slope);
inside threats it is exact.

*Method (combine="max").*  The region under the terrain is the union of the
regions under each peak, so for a point above the terrain the distance is the
minimum of the distances to the single-peak surfaces.  For one peak the
foot point ``(u, v)`` (relative to the peak centre) satisfies
``u (1 + 2 alpha s) = p_u``, ``v (1 + 2 beta s) = p_v`` with
``s = Z (p_z - Z) >= 0``, so all candidate foot points lie on the curve
``s -> (p_u / (1 + 2 alpha s), p_v / (1 + 2 beta s))``, ``s >= 0``.  The squared
distance is sampled densely along that curve (24 samples of
``t = 1 / (1 + a_max s)`` in [0, 1]) and the two best sampled local minima are
refined by golden-section search in their brackets (18 steps).  A pair (point, peak) is computed
only where a cheap lower bound ``max(dz / sqrt(1 + L_i^2), p_z - h_i)``
(``dz`` = height above peak ``i``, ``L_i`` = its maximum slope) is below the
best upper bound known for the point (its vertical clearance, the nearest
threat, the nearest exact peak distance so far, or ``max_distance``).

*Method (combine="sum").*  The foot point lies within the vertical clearance of
``(p_x, p_y)``; a 21 x 21 grid there is searched and refined by damped
Newton iterations on the squared distance.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from worlds.model import Cylinder, World2D, World3D

__all__ = [
    "terrain_height",
    "terrain_gradient",
    "max_slope",
    "clearance",
    "clearance_details",
    "Clearance",
    "terrain_clearance",
    "threat_clearance",
    "clearance_2d",
    "segment_clearance_2d",
    "segment_circle_intersections",
    "TERRAIN",
]

TERRAIN = -1
_N_SAMPLES = 24
_N_GOLDEN = 18
_CHUNK = 4096  # pairs per block (keeps the (K, samples) temporaries in cache)
_N_REFINE = 2  # sampled local minima refined per (point, peak) pair
_TOL = 1e-5  # a pair is skipped when its lower bound is within this of the known distance
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class _Peaks:
    x: np.ndarray  # (P,)
    y: np.ndarray
    h: np.ndarray
    alpha: np.ndarray  # k1 / sx^2
    beta: np.ndarray  # k2 / sy^2
    slope: np.ndarray  # max |grad Z_i|


@functools.lru_cache(maxsize=64)
def _peaks(world: World3D) -> _Peaks:
    arr = np.array([[p.x, p.y, p.h, p.sx, p.sy] for p in world.peaks], dtype=float).reshape(-1, 5)
    alpha = world.k1 / arr[:, 3] ** 2
    beta = world.k2 / arr[:, 4] ** 2
    # |grad Z_i|^2 = 4 h^2 e^{-2T} (alpha A + beta B) <= 2 h^2 max(alpha, beta) / e  (T = A + B)
    slope = arr[:, 2] * np.sqrt(2.0 * np.maximum(alpha, beta) / np.e)
    return _Peaks(arr[:, 0], arr[:, 1], arr[:, 2], alpha, beta, slope)


def _as_points(points, dim: int, name: str = "points") -> np.ndarray:
    p = np.asarray(points, dtype=float)
    if p.ndim == 1 and p.shape[0] == dim:
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != dim:
        raise ValueError(f"{name}: expected shape (N, {dim}), got {p.shape}")
    return p


def _peak_heights(pk: _Peaks, x: np.ndarray, y: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """(N, P) heights of every peak at every (x, y) (in row blocks: the temporaries stay in
    the CPU cache, same values)."""
    if x.shape[0] <= chunk:
        du = x[:, None] - pk.x
        dv = y[:, None] - pk.y
        return pk.h * np.exp(-pk.alpha * du * du - pk.beta * dv * dv)
    out = np.empty((x.shape[0], pk.h.size))
    for a in range(0, x.shape[0], chunk):
        out[a : a + chunk] = _peak_heights(pk, x[a : a + chunk], y[a : a + chunk], chunk)
    return out


def _combine(world: World3D, Zi: np.ndarray) -> np.ndarray:
    if Zi.shape[1] == 0:
        return np.zeros(Zi.shape[0])
    if world.combine == "sum":
        return Zi.sum(axis=1)
    return np.maximum(Zi.max(axis=1), 0.0)


def terrain_height(world: World3D, xy) -> np.ndarray:
    """Terrain height Z at ``xy``.

    Parameters
    ----------
    world : World3D
    xy : array (N, 2)

    Returns
    -------
    array (N,)
    """
    xy = _as_points(xy, 2, "xy")
    return _combine(world, _peak_heights(_peaks(world), xy[:, 0], xy[:, 1]))


def terrain_gradient(world: World3D, xy) -> np.ndarray:
    """Gradient (dZ/dx, dZ/dy) of the terrain at ``xy``, shape (N, 2).

    For ``combine="max"`` it is the gradient of the highest peak (a one-sided
    value on the ridges where two peaks meet).
    """
    xy = _as_points(xy, 2, "xy")
    pk = _peaks(world)
    n = xy.shape[0]
    if pk.h.size == 0:
        return np.zeros((n, 2))
    Zi = _peak_heights(pk, xy[:, 0], xy[:, 1])
    gx = -2.0 * pk.alpha * (xy[:, 0, None] - pk.x) * Zi
    gy = -2.0 * pk.beta * (xy[:, 1, None] - pk.y) * Zi
    if world.combine == "sum":
        return np.stack([gx.sum(1), gy.sum(1)], axis=1)
    k = Zi.argmax(axis=1)
    rows = np.arange(n)
    return np.stack([gx[rows, k], gy[rows, k]], axis=1)


def max_slope(world: World3D) -> float:
    """An upper bound L on |grad Z| over the plane (exact per peak; summed for ``sum``)."""
    s = _peaks(world).slope
    if s.size == 0:
        return 0.0
    return float(s.sum() if world.combine == "sum" else s.max())


# ----------------------------------------------------------------------------- threats
def threat_clearance(world: World3D, points) -> tuple[np.ndarray, np.ndarray]:
    """Exact signed distance of each point to each threat surface.

    Returns
    -------
    distance : array (N, M)
    nearest_point : array (N, M, 3)
    """
    p = _as_points(points, 3)
    n, m = p.shape[0], len(world.threats)
    dist = np.empty((n, m))
    near = np.empty((n, m, 3))
    for j, t in enumerate(world.threats):
        if isinstance(t, Cylinder):
            dist[:, j], near[:, j] = _cylinder(p, t)
        else:
            c = np.array([t.x, t.y, t.z])
            d = p - c
            rho = np.linalg.norm(d, axis=1)
            dist[:, j] = rho - t.r
            unit = np.where(
                rho[:, None] > 0, d / np.where(rho > 0, rho, 1.0)[:, None], np.array([0.0, 0.0, 1.0])
            )
            near[:, j] = c + t.r * unit
    return dist, near


def _cylinder(p: np.ndarray, t: Cylinder) -> tuple[np.ndarray, np.ndarray]:
    dxy = p[:, :2] - (t.x, t.y)
    rho = np.hypot(dxy[:, 0], dxy[:, 1])
    dr = rho - t.r
    dz = np.maximum(t.z_min - p[:, 2], p[:, 2] - t.z_max)
    outside = (dr > 0) | (dz > 0)
    dist = np.where(outside, np.hypot(np.maximum(dr, 0), np.maximum(dz, 0)), np.maximum(dr, dz))
    side = ~outside & (dr >= dz)
    rho_t = np.where(outside, np.minimum(rho, t.r), np.where(side, t.r, rho))
    near_cap = np.where(p[:, 2] - t.z_min < t.z_max - p[:, 2], t.z_min, t.z_max)
    z_t = np.where(outside, np.clip(p[:, 2], t.z_min, t.z_max), np.where(side, p[:, 2], near_cap))
    unit = np.where(rho[:, None] > 0, dxy / np.where(rho > 0, rho, 1.0)[:, None], np.array([1.0, 0.0]))
    near = np.column_stack([t.x + rho_t * unit[:, 0], t.y + rho_t * unit[:, 1], z_t])
    return dist, near


# ----------------------------------------------------------------------------- terrain
def _golden(f, lo: np.ndarray, hi: np.ndarray, n_iter: int):
    """Vectorized golden-section minimisation of ``f`` on brackets [lo, hi]; (t, f(t))."""
    c1 = hi - _INV_PHI * (hi - lo)
    c2 = lo + _INV_PHI * (hi - lo)
    f1, f2 = f(c1), f(c2)
    for _ in range(n_iter):
        left = f1 < f2
        hi = np.where(left, c2, hi)
        lo = np.where(left, lo, c1)
        newc = np.where(left, hi - _INV_PHI * (hi - lo), lo + _INV_PHI * (hi - lo))
        fnew = f(newc)
        c2, f2, c1, f1 = (
            np.where(left, c1, newc),
            np.where(left, f1, fnew),
            np.where(left, newc, c2),
            np.where(left, fnew, f2),
        )
    return np.where(f1 < f2, c1, c2), np.minimum(f1, f2)


def _peak_curve(t, pu, pv, ra, rb):
    """Foot-point candidates on the curve of one peak, t in [0, 1] (broadcasting)."""
    u = pu * t / (t + ra * (1.0 - t))
    v = pv * t / (t + rb * (1.0 - t))
    return u, v


def _peak_sqdist(t, pu, pv, pz, ra, rb, h, alpha, beta):
    u, v = _peak_curve(t, pu, pv, ra, rb)
    z = h * np.exp(-alpha * u * u - beta * v * v)
    return (u - pu) ** 2 + (v - pv) ** 2 + (z - pz) ** 2


def _single_peak_distance(p: np.ndarray, pk: _Peaks, idx: np.ndarray):
    """Exact distance from points ``p`` (K, 3), above peak ``idx`` (K,), to that peak's surface.

    Returns distance (K,) and foot point (K, 3).  Works in chunks that fit in the CPU cache.
    """
    if len(idx) <= _CHUNK:
        return _single_peak_chunk(p, pk, idx)
    dist = np.empty(len(idx))
    foot = np.empty((len(idx), 3))
    for a in range(0, len(idx), _CHUNK):
        dist[a : a + _CHUNK], foot[a : a + _CHUNK] = _single_peak_chunk(
            p[a : a + _CHUNK], pk, idx[a : a + _CHUNK]
        )
    return dist, foot


def _single_peak_chunk(p: np.ndarray, pk: _Peaks, idx: np.ndarray):
    pu = p[:, 0] - pk.x[idx]
    pv = p[:, 1] - pk.y[idx]
    pz = p[:, 2]
    alpha, beta, h = pk.alpha[idx], pk.beta[idx], pk.h[idx]
    amax = np.maximum(alpha, beta)
    ra, rb = alpha / amax, beta / amax
    args = (pu, pv, pz, ra, rb, h, alpha, beta)
    ts = np.linspace(0.0, 1.0, _N_SAMPLES)
    G = _peak_sqdist(ts[None, :], *(a[:, None] for a in args))
    # the curve may hold several local minima: refine the best few sampled ones
    padded = np.pad(G, ((0, 0), (1, 1)), constant_values=np.inf)
    is_min = (G <= padded[:, :-2]) & (G <= padded[:, 2:])
    n_ref = min(_N_REFINE, _N_SAMPLES)
    cand = np.argpartition(np.where(is_min, G, np.inf), n_ref - 1, axis=1)[:, :n_ref]  # (K, R)
    lo = ts[np.maximum(cand - 1, 0)].ravel()
    hi = ts[np.minimum(cand + 1, _N_SAMPLES - 1)].ravel()
    flat = tuple(np.repeat(a, n_ref) for a in args)
    tr, fr = _golden(lambda t: _peak_sqdist(t, *flat), lo, hi, _N_GOLDEN)
    tr, fr = tr.reshape(-1, n_ref), fr.reshape(-1, n_ref)
    j = fr.argmin(axis=1)
    rows = np.arange(len(pu))
    tb, fb = tr[rows, j], fr[rows, j]
    ks = G.argmin(axis=1)
    use_sample = G[rows, ks] < fb
    tb = np.where(use_sample, ts[ks], tb)
    fb = np.where(use_sample, G[rows, ks], fb)
    u, v = _peak_curve(tb, pu, pv, ra, rb)
    foot = np.column_stack([pk.x[idx] + u, pk.y[idx] + v, h * np.exp(-alpha * u * u - beta * v * v)])
    return np.sqrt(fb), foot


def _local_lower_bound(pk: _Peaks, p, dz, lb, radius):
    """Tighter lower bounds (N, P) of the distance to each peak, valid below ``radius`` (N,).

    A foot point nearer than ``radius`` lies in the disk of that radius around
    (p_x, p_y).  In the peak's scaled coordinates (sqrt(alpha) u, sqrt(beta) v)
    the disk stays at scaled distance >= R0 = max(0, R - sqrt(a_max) radius) from
    the centre, so there ``Z_i <= h e^{-R0^2}`` and
    ``|grad Z_i| <= 2 h sqrt(a_max) sqrt(T e^{-2T})`` with ``T = max(1/2, R0^2)``.
    Bounds at or above ``radius`` are only reported as ``radius``-or-more.
    """
    out = lb.copy()
    rows, cols = np.nonzero(lb < radius[:, None] - _TOL)  # only pairs still undecided
    if rows.size == 0:
        return out
    alpha, beta, h = pk.alpha[cols], pk.beta[cols], pk.h[cols]
    du = p[rows, 0] - pk.x[cols]
    dv = p[rows, 1] - pk.y[cols]
    R = np.sqrt(alpha * du * du + beta * dv * dv)
    amax = np.maximum(alpha, beta)
    rad = np.where(np.isfinite(radius), radius, 1e300)[rows]
    R0 = np.maximum(0.0, R - np.sqrt(amax) * rad)
    T = np.maximum(0.5, R0 * R0)
    slope = 2.0 * h * np.sqrt(amax * T * np.exp(-2.0 * T))
    top = h * np.exp(-R0 * R0)
    local = np.maximum(dz[rows, cols] / np.sqrt(1.0 + slope * slope), p[rows, 2] - top)
    out[rows, cols] = np.maximum(lb[rows, cols], np.minimum(local, rad))
    return out


def _terrain_max(world: World3D, p: np.ndarray, Zi: np.ndarray, cutoff: np.ndarray):
    """Terrain distance for ``combine="max"`` at points above the terrain.

    Pairs whose lower bound reaches ``cutoff`` (N,) are not computed; such a
    point gets the lower bound (>= cutoff) and foot point NaN if nothing is below.
    """
    pk = _peaks(world)
    n = p.shape[0]
    dist = p[:, 2].copy()  # the ground plane z = 0
    foot = np.column_stack([p[:, 0], p[:, 1], np.zeros(n)])
    if pk.h.size == 0:
        return dist, foot
    dz = p[:, 2, None] - Zi
    lb = np.maximum(dz / np.sqrt(1.0 + pk.slope**2), p[:, 2, None] - pk.h)
    rows = np.arange(n)
    k_top = dz.argmin(axis=1)  # the point straight below, on the top peak
    vert = dz[rows, k_top]
    below = vert < dist
    dist[below] = vert[below]
    foot[below, 2] = Zi[rows, k_top][below]
    ub = np.minimum(cutoff, dist)
    lb = _local_lower_bound(pk, p, dz, lb, ub)
    computed = np.zeros_like(lb, dtype=bool)
    # phase 1: the most promising peak of every point, phase 2: the rest still below the bound
    first = lb.argmin(axis=1)
    for phase in (1, 2):
        if phase == 1:
            todo = lb[rows, first] < ub - _TOL
            pi, ki = rows[todo], first[todo]
        else:
            pi, ki = np.nonzero(~computed & (lb < ub[:, None] - _TOL))
        if pi.size == 0:
            continue
        computed[pi, ki] = True
        d, f = _single_peak_distance(p[pi], pk, ki)
        order = np.lexsort((d, pi))  # per point, keep the smallest
        pi, d, f = pi[order], d[order], f[order]
        keep = np.ones(pi.size, bool)
        keep[1:] = pi[1:] != pi[:-1]
        pi, d, f = pi[keep], d[keep], f[keep]
        better = d < dist[pi]
        dist[pi[better]] = d[better]
        foot[pi[better]] = f[better]
        ub[pi] = np.minimum(ub[pi], d)
    # pairs never computed have lb >= the bound that pruned them; where that bound was
    # only the cutoff, the lower bound is what we know
    low = np.where(computed, np.inf, lb).min(axis=1)
    bound_only = low < dist - _TOL
    dist = np.where(bound_only, low, dist)
    foot[bound_only] = np.nan
    return dist, foot


def _newton_foot(
    pk: _Peaks, q: np.ndarray, x: np.ndarray, y: np.ndarray, max_step: np.ndarray, n_iter: int = 12
):
    """Damped Newton iterations on ``|(x, y, Z_sum(x, y)) - q|^2`` from (x, y), all (K,).

    An iterate whose step fell below 1e-9 m has converged and is not iterated further (the
    remaining steps would move it by less than that)."""
    x, y = np.array(x, float), np.array(y, float)
    act = np.arange(x.size)
    for _ in range(n_iter):
        if act.size == 0:
            break
        sx, sy = _newton_step(pk, q[act], x[act], y[act], max_step[act])
        x[act] -= sx
        y[act] -= sy
        act = act[sx * sx + sy * sy > 1e-18]
    return x, y


def _newton_step(pk: _Peaks, q: np.ndarray, x: np.ndarray, y: np.ndarray, max_step: np.ndarray):
    """One damped Newton step of :func:`_newton_foot` (the move, to be subtracted)."""
    du = x[:, None] - pk.x
    dv = y[:, None] - pk.y
    Zi = pk.h * np.exp(-pk.alpha * du * du - pk.beta * dv * dv)
    zx = (-2 * pk.alpha * du * Zi).sum(1)
    zy = (-2 * pk.beta * dv * Zi).sum(1)
    zxx = (Zi * (4 * pk.alpha**2 * du * du - 2 * pk.alpha)).sum(1)
    zyy = (Zi * (4 * pk.beta**2 * dv * dv - 2 * pk.beta)).sum(1)
    zxy = (Zi * 4 * pk.alpha * pk.beta * du * dv).sum(1)
    e = Zi.sum(1) - q[:, 2]
    gxv = (x - q[:, 0]) + e * zx
    gyv = (y - q[:, 1]) + e * zy
    hxx = 1 + zx * zx + e * zxx
    hyy = 1 + zy * zy + e * zyy
    hxy = zx * zy + e * zxy
    det = hxx * hyy - hxy * hxy
    ok = (det > 1e-12) & (hxx > 0)
    sx = np.where(ok, (hyy * gxv - hxy * gyv) / np.where(ok, det, 1), gxv)
    sy = np.where(ok, (hxx * gyv - hxy * gxv) / np.where(ok, det, 1), gyv)
    scale = np.minimum(1.0, max_step / np.maximum(np.hypot(sx, sy), 1e-300))
    return scale * sx, scale * sy


def _terrain_sum(world: World3D, p: np.ndarray, dz: np.ndarray, cutoff: np.ndarray):
    """Terrain distance for ``combine="sum"``.

    Seeds: the best 4 points of a 21 x 21 grid over the disk that must hold the
    foot point (radius = vertical clearance) and every single-peak foot point;
    damped Newton from each seed; the best surface point found wins.
    """
    n = p.shape[0]
    pk = _peaks(world)
    L = max_slope(world)
    dist = dz / np.sqrt(1.0 + L * L)
    foot = np.full((n, 3), np.nan)
    idx = np.nonzero(dist < cutoff)[0]
    if idx.size == 0:
        return dist, foot
    q = p[idx]
    k_n = idx.size
    radius = np.maximum(dz[idx], 1e-9)
    g = np.linspace(-1.0, 1.0, 21)
    gx, gy = np.meshgrid(g, g)
    X = q[:, 0, None] + radius[:, None] * gx.ravel()
    Y = q[:, 1, None] + radius[:, None] * gy.ravel()
    Z = terrain_height(world, np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    G = (X - q[:, 0, None]) ** 2 + (Y - q[:, 1, None]) ** 2 + (Z - q[:, 2, None]) ** 2
    best = np.argpartition(G, 3, axis=1)[:, :4]
    r = np.arange(k_n)[:, None]
    sx_parts, sy_parts = [X[r, best]], [Y[r, best]]
    n_peaks = pk.h.size
    _, pf = _single_peak_distance(np.repeat(q, n_peaks, axis=0), pk, np.tile(np.arange(n_peaks), k_n))
    sx_parts.append(pf[:, 0].reshape(k_n, n_peaks))
    sy_parts.append(pf[:, 1].reshape(k_n, n_peaks))
    sx, sy = np.concatenate(sx_parts, axis=1), np.concatenate(sy_parts, axis=1)  # (K, S)
    n_seeds = sx.shape[1]
    qq = np.repeat(q, n_seeds, axis=0)
    x, y = _newton_foot(pk, qq, sx.ravel(), sy.ravel(), np.repeat(radius / 4, n_seeds))
    cand_x = np.concatenate([x.reshape(k_n, n_seeds), sx], axis=1)
    cand_y = np.concatenate([y.reshape(k_n, n_seeds), sy], axis=1)
    cand_z = terrain_height(world, np.column_stack([cand_x.ravel(), cand_y.ravel()])).reshape(cand_x.shape)
    d2 = (cand_x - q[:, 0, None]) ** 2 + (cand_y - q[:, 1, None]) ** 2 + (cand_z - q[:, 2, None]) ** 2
    j = d2.argmin(axis=1)
    rr = np.arange(k_n)
    dist[idx] = np.sqrt(d2[rr, j])
    foot[idx] = np.column_stack([cand_x[rr, j], cand_y[rr, j], cand_z[rr, j]])
    below = dz[idx] < dist[idx]  # straight down is a surface point too
    dist[idx[below]] = dz[idx][below]
    foot[idx[below]] = np.column_stack([q[below, 0], q[below, 1], q[below, 2] - dz[idx][below]])
    return dist, foot


def terrain_clearance(
    world: World3D, points, max_distance: float | None = None, _cutoff: np.ndarray | None = None
):
    """Signed distance to the terrain surface and the foot point.

    Returns
    -------
    distance : array (N,)
    vertical : array (N,)
        ``p_z - Z(p_x, p_y)``.
    foot : array (N, 3)
        Nearest terrain point (NaN where only a bound was computed or inside).
    """
    p = _as_points(points, 3)
    n = p.shape[0]
    pk = _peaks(world)
    Zi = _peak_heights(pk, p[:, 0], p[:, 1])
    Z = _combine(world, Zi)
    vertical = p[:, 2] - Z
    cutoff = np.full(n, np.inf) if _cutoff is None else _cutoff.copy()
    if max_distance is not None:
        cutoff = np.minimum(cutoff, float(max_distance))
    above = vertical >= 0
    dist = np.empty(n)
    foot = np.full((n, 3), np.nan)
    if above.any():
        pa = p[above]
        if world.combine == "sum":
            d, f = _terrain_sum(world, pa, vertical[above], cutoff[above])
        else:
            d, f = _terrain_max(world, pa, Zi[above], cutoff[above])
        dist[above], foot[above] = d, f
    inside = ~above
    if inside.any():
        L = max_slope(world)
        dist[inside] = vertical[inside] / np.sqrt(1.0 + L * L)
    return dist, vertical, foot


@dataclass(frozen=True)
class Clearance:
    """Per-point clearance details.

    Attributes
    ----------
    distance : array (N,)
        Signed distance to the nearest obstacle surface (see :func:`clearance`).
    vertical : array (N,)
        Height above the terrain, ``p_z - Z(p_x, p_y)``.
    nearest : array (N,) of int
        -1 for the terrain, ``i >= 0`` for ``world.threats[i]``.
    nearest_point : array (N, 3)
        The nearest surface point (NaN only inside the terrain).
    terrain : array (N,)
        Signed distance to the terrain alone.
    threat : array (N,)
        Signed distance to the nearest threat alone (+inf without threats).
    """

    distance: np.ndarray
    vertical: np.ndarray
    nearest: np.ndarray
    nearest_point: np.ndarray
    terrain: np.ndarray
    threat: np.ndarray


def _details(world: World3D, points, max_distance, prune: bool) -> Clearance:
    p = _as_points(points, 3)
    n = p.shape[0]
    td, tnear = threat_clearance(world, p)
    if td.shape[1]:
        j = td.argmin(axis=1)
        threat = td[np.arange(n), j]
        threat_pt = tnear[np.arange(n), j]
    else:
        j = np.zeros(n, int)
        threat = np.full(n, np.inf)
        threat_pt = np.full((n, 3), np.nan)
    # a terrain pair farther than the nearest threat cannot change the minimum
    cutoff = np.where(threat > 0, threat, np.inf) if prune else None
    terr, vertical, foot = terrain_clearance(world, p, max_distance, _cutoff=cutoff)
    use_threat = threat <= terr
    return Clearance(
        distance=np.where(use_threat, threat, terr),
        vertical=vertical,
        nearest=np.where(use_threat, j, TERRAIN).astype(int),
        nearest_point=np.where(use_threat[:, None], threat_pt, foot),
        terrain=terr,
        threat=threat,
    )


def clearance(world: World3D, points, max_distance: float | None = None) -> np.ndarray:
    """Signed Euclidean distance from each point to the nearest obstacle surface.

    Parameters
    ----------
    world : World3D
    points : array (N, 3)
    max_distance : float, optional
        Values at or above it may be returned as lower bounds (faster); every
        value below it is exact.

    Returns
    -------
    array (N,)
        Negative inside terrain or a threat.  See the module docstring for the
        accuracy statement.
    """
    return _details(world, points, max_distance, prune=True).distance


def clearance_details(world: World3D, points, max_distance: float | None = None) -> Clearance:
    """:func:`clearance` with the vertical clearance, the nearest obstacle and point.

    Unlike :func:`clearance`, the terrain distance is computed exactly even where
    a threat is nearer (so ``terrain`` is exact below ``max_distance``).
    """
    return _details(world, points, max_distance, prune=False)


# ----------------------------------------------------------------------------- 2D
def _circles(world: World2D) -> tuple[np.ndarray, np.ndarray]:
    c = np.array([[o.x, o.y, o.r] for o in world.obstacles], dtype=float).reshape(-1, 3)
    return c[:, :2], c[:, 2]


def clearance_2d(world: World2D, points, return_index: bool = False):
    """Signed distance from 2D points (N, 2) to the nearest circle (negative inside).

    Returns (N,) distances, and with ``return_index`` also the (N,) index of the
    nearest circle (-1 and +inf without obstacles).
    """
    p = _as_points(points, 2)
    centers, radii = _circles(world)
    if radii.size == 0:
        d, k = np.full(p.shape[0], np.inf), np.full(p.shape[0], -1)
    else:
        all_d = np.linalg.norm(p[:, None, :] - centers[None], axis=2) - radii
        k = all_d.argmin(axis=1)
        d = all_d[np.arange(p.shape[0]), k]
    return (d, k) if return_index else d


def _segment_params(P0, P1, centers):
    """Closest-point parameter t in [0, 1] of every segment to every centre, (N, M)."""
    d = P1 - P0
    dd = np.einsum("ij,ij->i", d, d)
    w = centers[None, :, :] - P0[:, None, :]
    t = np.einsum("nmj,nj->nm", w, d) / np.where(dd > 0, dd, 1.0)[:, None]
    return np.clip(np.where(dd[:, None] > 0, t, 0.0), 0.0, 1.0), d


def segment_clearance_2d(world: World2D, P0, P1) -> np.ndarray:
    """Exact minimum signed distance of each segment P0[i]-P1[i] to the circles, (N,)."""
    P0 = _as_points(P0, 2, "P0")
    P1 = _as_points(P1, 2, "P1")
    centers, radii = _circles(world)
    if radii.size == 0:
        return np.full(P0.shape[0], np.inf)
    t, d = _segment_params(P0, P1, centers)
    closest = P0[:, None, :] + t[:, :, None] * d[:, None, :]
    return (np.linalg.norm(closest - centers[None], axis=2) - radii).min(axis=1)


def segment_circle_intersections(P0, P1, centers, radii) -> np.ndarray:
    """Number of intersection points of each segment with the circle boundaries.

    Parameters
    ----------
    P0, P1 : array (N, 2)
    centers : array (M, 2)
    radii : array (M,)

    Returns
    -------
    array (N,) of int
        Sum over circles of the roots of ``|P0 + t (P1 - P0) - c| = r`` with
        ``t`` in [0, 1] (a tangent point counts once).
    """
    P0 = _as_points(P0, 2, "P0")
    P1 = _as_points(P1, 2, "P1")
    centers = np.asarray(centers, dtype=float).reshape(-1, 2)
    radii = np.asarray(radii, dtype=float).reshape(-1)
    d = P1 - P0
    A = np.einsum("ij,ij->i", d, d)[:, None]
    w = P0[:, None, :] - centers[None]
    B = 2.0 * np.einsum("nmj,nj->nm", w, d)
    C = np.einsum("nmj,nmj->nm", w, w) - radii**2
    disc = B * B - 4.0 * A * C
    valid = (A > 0) & (disc >= 0)
    sq = np.sqrt(np.where(valid, disc, 0.0))
    denom = np.where(A > 0, 2.0 * A, 1.0)
    t1 = (-B - sq) / denom
    t2 = (-B + sq) / denom
    in1 = valid & (t1 >= 0) & (t1 <= 1)
    in2 = valid & (disc > 0) & (t2 >= 0) & (t2 <= 1)
    return (in1.astype(int) + in2.astype(int)).sum(axis=1)
