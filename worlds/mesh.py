"""Meshes of worlds (trimesh) and their export: OBJ, STL, GLB, URDF, GeoJSON.

Exports, scenes and the simulator use the tight adaptive mesh (:func:`tight_terrain_mesh`,
:mod:`worlds.terrain_mesh`: crease vertices and local refinement, two-sided bound <= 0.1 m at a
2 m base spacing).  The regular grid below (:func:`terrain_mesh`) stays for heightfields and as
the reference it is compared with; its bound is the loose one described here.

The regular terrain mesh samples the analytic terrain on a regular grid of spacing
``h`` over the world's bounds (vertex heights are exactly ``Z``) and splits each
cell into two right triangles (legs ``h``).

Height error bound (:func:`height_error_bound`)
-----------------------------------------------
For a triangle with vertices ``x_i`` and barycentric weights ``l_i`` at ``x``,
``sum_i l_i (x_i - x) = 0`` and ``sum_i l_i |x_i - x|^2 <= R^2`` (``R`` the
circumradius, ``R^2 = h^2 / 2`` here).  For one smooth peak ``g`` with Hessian
norm at most ``M`` (``M_i = 2 h_i max(alpha_i, beta_i)``, proved in the README),
Taylor's theorem gives ``|I g(x) - g(x)| <= M R^2 / 2 = M h^2 / 4``; for
``combine="sum"`` ``M = sum_i M_i``.  For ``combine="max"`` the mesh is never
below the terrain by more than ``M h^2 / 4`` (``M = max_i M_i``); above it, in a
triangle whose vertices take their height from different peaks (a valley
kink), it may exceed that by at most ``D * R`` (Cauchy-Schwarz:
``sum_i l_i |x_i - x| <= R``) where ``D`` bounds the
differences of those peaks' gradients in the triangle (the largest difference
at its vertices plus ``2 M diam``, the gradients being M-Lipschitz) and
``diam = h sqrt(2)``, ``R = diam / 2``.  The bound is computed per triangle and
the maximum is returned (:func:`height_error_bound_below` gives the one-sided
``M h^2 / 4``: the mesh is never lower than that below the terrain); ``tests/worlds/test_mesh.py`` checks it against dense samples.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from kernel.files import InputError, atomic_write, atomic_write_text
from kernel.limits import MAX_GRID_CELLS
from worlds.geometry import _peaks, terrain_height
from worlds.model import Cylinder, World2D, World3D
from worlds.terrain_mesh import check_cells, grid_axis

__all__ = [
    "terrain_grid",
    "terrain_mesh",
    "tight_terrain_mesh",
    "terrain_solid",
    "height_error_bound",
    "height_error_bound_below",
    "mesh_height",
    "threat_meshes",
    "scene",
    "export",
    "geojson",
    "FORMATS",
]

FORMATS = ("obj", "stl", "glb", "urdf", "geojson")
_CYLINDER_SECTIONS = 64


_axis = grid_axis


def terrain_grid(world: World3D, spacing_m: float):
    """Grid axes and heights: xs (nx,), ys (ny,), Z (ny, nx); spacing at most ``spacing_m``."""
    if not (np.isfinite(spacing_m) and spacing_m > 0):
        raise InputError(f"spacing_m: must be a finite number > 0, got {spacing_m}")
    check_cells(world, spacing_m, MAX_GRID_CELLS, "cells of the terrain grid")
    xs = _axis(world.bounds_min[0], world.bounds_max[0], spacing_m)
    ys = _axis(world.bounds_min[1], world.bounds_max[1], spacing_m)
    X, Y = np.meshgrid(xs, ys)
    Z = terrain_height(world, np.column_stack([X.ravel(), Y.ravel()])).reshape(X.shape)
    return xs, ys, Z


def _grid_faces(nx: int, ny: int) -> np.ndarray:
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    return np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])])  # counter-clockwise


def terrain_mesh(world: World3D, spacing_m: float = 2.0):
    """Terrain surface as a ``trimesh.Trimesh`` (vertex heights = analytic terrain, normals up)."""
    import trimesh

    xs, ys, Z = terrain_grid(world, spacing_m)
    X, Y = np.meshgrid(xs, ys)
    vertices = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    return trimesh.Trimesh(vertices=vertices, faces=_grid_faces(len(xs), len(ys)), process=False)


def mesh_height(world: World3D, spacing_m: float, xy) -> np.ndarray:
    """Height (N,) of :func:`terrain_mesh` at ``xy`` (N, 2): linear on its triangles."""
    xs, ys, Z = terrain_grid(world, spacing_m)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    hx, hy = xs[1] - xs[0], ys[1] - ys[0]
    i = np.clip(((xy[:, 0] - xs[0]) / hx).astype(int), 0, len(xs) - 2)
    j = np.clip(((xy[:, 1] - ys[0]) / hy).astype(int), 0, len(ys) - 2)
    fx, fy = (xy[:, 0] - xs[i]) / hx, (xy[:, 1] - ys[j]) / hy
    z00, z10, z01, z11 = Z[j, i], Z[j, i + 1], Z[j + 1, i], Z[j + 1, i + 1]
    # faces (a, b, d) where fx >= fy and (a, d, c) otherwise, diagonal a-d (see _grid_faces)
    return np.where(
        fx >= fy, z00 + (z10 - z00) * fx + (z11 - z10) * fy, z00 + (z11 - z01) * fx + (z01 - z00) * fy
    )


def tight_terrain_mesh(world: World3D, spacing_m: float = 2.0, target_m: float | None = None):
    """The adaptive terrain surface (:func:`worlds.terrain_mesh.adaptive_terrain`: two-sided
    height error bound <= ``target_m``, default 0.1 m, everywhere) as a ``trimesh.Trimesh``;
    ``mesh.metadata`` holds ``error_bound_m`` and where it is largest (``bound_where_xy``)."""
    from worlds.terrain_mesh import DEFAULT_TARGET_M, adaptive_terrain

    tm = adaptive_terrain(world, spacing_m, DEFAULT_TARGET_M if target_m is None else target_m)
    m = tm.to_trimesh()
    m.metadata.update(
        {
            "error_bound_m": tm.bound_m,
            "error_bound_below_m": tm.bound_below_m,
            "bound_where_xy": list(tm.where_xy),
            "base_spacing_m": float(spacing_m),
        }
    )
    return m


def _closed_block(top, base_z: float):
    """Close a terrain surface over a rectangle: walls from its boundary edges to ``base_z`` and
    a bottom fanned from the centre of the rectangle (watertight)."""
    import trimesh

    V, F = np.asarray(top.vertices), np.asarray(top.faces)
    e = np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    key = np.sort(e, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    bd = e[cnt[inv.ravel()] == 1]  # boundary edges, CCW seen from above
    n = len(V)
    bottom = V.copy()
    bottom[:, 2] = base_z
    centre = np.array([[*(0.5 * (V[:, :2].min(axis=0) + V[:, :2].max(axis=0))), base_z]])
    u, v = bd[:, 0], bd[:, 1]
    walls = np.vstack([np.column_stack([u, u + n, v + n]), np.column_stack([u, v + n, v])])
    floor = np.column_stack([np.full(len(bd), 2 * n), v + n, u + n])
    return trimesh.Trimesh(
        vertices=np.vstack([V, bottom, centre]), faces=np.vstack([F, walls, floor]), process=False
    )


def terrain_solid(
    world: World3D,
    spacing_m: float = 2.0,
    base_z: float = -5.0,
    tight: bool = True,
    target_m: float | None = None,
):
    """A closed (watertight) terrain block: the surface (the tight adaptive mesh, or the regular
    grid with ``tight=False``), side walls and a bottom at ``base_z``."""
    import trimesh

    if tight:
        return _closed_block(tight_terrain_mesh(world, spacing_m, target_m), base_z)
    xs, ys, Z = terrain_grid(world, spacing_m)
    nx, ny = len(xs), len(ys)
    X, Y = np.meshgrid(xs, ys)
    top = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    bottom = top.copy()
    bottom[:, 2] = base_z
    n = nx * ny
    faces = [_grid_faces(nx, ny), _grid_faces(nx, ny)[:, ::-1] + n]
    idx = np.arange(n).reshape(ny, nx)
    # boundary loop counter-clockwise seen from above
    ring = np.concatenate([idx[0, :], idx[1:, -1], idx[-1, -2::-1], idx[-2:0:-1, 0]])
    nxt = np.roll(ring, -1)
    faces.append(np.column_stack([ring, ring + n, nxt + n]))
    faces.append(np.column_stack([ring, nxt + n, nxt]))
    return trimesh.Trimesh(vertices=np.vstack([top, bottom]), faces=np.vstack(faces), process=False)


def _smooth_bound(world: World3D, spacing_m: float):
    """``M h^2 / 4`` and the pieces the crease term needs: (bound, h, M_i, xs, ys)."""
    pk = _peaks(world)
    xs, ys, _ = terrain_grid(world, spacing_m)
    h = max(np.diff(xs).max(), np.diff(ys).max())
    Mi = 2.0 * pk.h * np.maximum(pk.alpha, pk.beta)
    M = Mi.sum() if world.combine == "sum" else (Mi.max() if Mi.size else 0.0)
    return float(M * h * h / 4.0), h, Mi, xs, ys


def height_error_bound_below(world: World3D, spacing_m: float) -> float:
    """Bound on how far :func:`terrain_mesh` can lie *below* the terrain (the unsafe side), m."""
    return _smooth_bound(world, spacing_m)[0]


def height_error_bound(world: World3D, spacing_m: float) -> float:
    """Upper bound on ``|mesh height - terrain height|`` for :func:`terrain_mesh` (m)."""
    pk = _peaks(world)
    smooth, h, Mi, xs, ys = _smooth_bound(world, spacing_m)
    if world.combine == "sum" or pk.h.size <= 1:
        return smooth
    M = Mi.max()
    diam = h * np.sqrt(2.0)
    X, Y = np.meshgrid(xs, ys)
    du = X.ravel()[:, None] - pk.x
    dv = Y.ravel()[:, None] - pk.y
    Zi = pk.h * np.exp(-pk.alpha * du * du - pk.beta * dv * dv)
    arg = Zi.argmax(axis=1)
    gx = -2.0 * pk.alpha * du * Zi
    gy = -2.0 * pk.beta * dv * Zi
    faces = _grid_faces(len(xs), len(ys))
    ka = arg[faces]  # (F, 3) peak owning each vertex
    mixed = ~((ka[:, 0] == ka[:, 1]) & (ka[:, 1] == ka[:, 2]))
    if not mixed.any():
        return float(smooth)
    f, k = faces[mixed], ka[mixed]
    worst = np.zeros(f.shape[0])
    for a in range(3):  # gradient differences between the owning peaks, at every vertex
        for b in range(a + 1, 3):
            for v in range(3):
                ddx = gx[f[:, v], k[:, a]] - gx[f[:, v], k[:, b]]
                ddy = gy[f[:, v], k[:, a]] - gy[f[:, v], k[:, b]]
                worst = np.maximum(worst, np.hypot(ddx, ddy))
    kink = ((worst + 2.0 * M * diam) * diam / 2.0).max()
    return float(smooth + kink)


def threat_meshes(world: World3D) -> list:
    """One closed mesh per threat, circumscribing it (the mesh contains the true shape)."""
    import trimesh

    out = []
    for t in world.threats:
        if isinstance(t, Cylinder):
            r = t.r / np.cos(np.pi / _CYLINDER_SECTIONS)  # polygon around the circle
            m = trimesh.creation.cylinder(radius=r, height=t.z_max - t.z_min, sections=_CYLINDER_SECTIONS)
            m.apply_translation([t.x, t.y, 0.5 * (t.z_min + t.z_max)])
        else:
            m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
            inner = np.min(np.abs(np.einsum("ij,ij->i", m.face_normals, m.triangles[:, 0])))
            m.apply_scale(t.r / inner)  # faces tangent-or-outside the sphere
            m.apply_translation([t.x, t.y, t.z])
        out.append(m)
    return out


def scene(world: World3D, spacing_m: float = 2.0, target_m: float | None = None):
    """A ``trimesh.Scene`` with the terrain (``terrain``) and threats (``threat_0`` ...)."""
    import trimesh

    sc = trimesh.Scene()
    sc.add_geometry(tight_terrain_mesh(world, spacing_m, target_m), geom_name="terrain")
    for i, m in enumerate(threat_meshes(world)):
        sc.add_geometry(m, geom_name=f"threat_{i}")
    return sc


def geojson(world: World2D, n_vertices: int = 64) -> dict:
    """A GeoJSON FeatureCollection (planar coordinates): circles as polygons, start and goal points."""
    th = np.linspace(0.0, 2.0 * np.pi, n_vertices + 1)
    feats = []
    for i, o in enumerate(world.obstacles):
        ring = np.column_stack([o.x + o.r * np.cos(th), o.y + o.r * np.sin(th)])
        ring[-1] = ring[0]
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": "obstacle", "index": i, "x": o.x, "y": o.y, "r": o.r},
                "geometry": {"type": "Polygon", "coordinates": [ring.tolist()]},
            }
        )
    for key in ("start", "goal"):
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": key},
                "geometry": {"type": "Point", "coordinates": list(getattr(world, key))},
            }
        )
    return {
        "type": "FeatureCollection",
        "name": world.name,
        "properties": {
            "safe_distance_m": world.safe_distance_m,
            "bounds": [*world.bounds_min, *world.bounds_max],
        },
        "features": feats,
    }


_URDF = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="terrain">
    <inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><mesh filename="{mesh}" scale="1 1 1"/></geometry></visual>
    <collision concave="yes"><geometry><mesh filename="{mesh}" scale="1 1 1"/></geometry></collision>
  </link>
</robot>
"""


def _export_mesh(mesh, path: Path, file_type: str) -> Path:
    return atomic_write(path, lambda p: mesh.export(p, file_type=file_type))


def export(world, fmt: str, out_dir, spacing_m: float = 2.0, target_m: float | None = None) -> list[Path]:
    """Write ``world`` in ``fmt`` into ``out_dir``; returns the files written.

    * ``obj``, ``stl``: ``terrain.<fmt>`` and ``threats.<fmt>`` (all threats in one mesh)
    * ``glb``: ``scene.glb`` (terrain and threats as named nodes)
    * ``urdf``: ``terrain_solid.obj`` (closed block, base at z = -5 m) and ``terrain.urdf``
      (a static link loading it; ``concave`` collision)
    * ``geojson``: ``world.geojson`` (2D worlds only)

    Terrain surfaces are the tight adaptive mesh on a ``spacing_m`` base grid with a two-sided
    height error bound of at most ``target_m`` (default 0.1 m) everywhere.
    """
    out = Path(out_dir)
    if fmt not in FORMATS:
        raise InputError(f"--format: must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if fmt == "geojson":
        if not isinstance(world, World2D):
            raise InputError(f"--format geojson: only for circles2d worlds, got {world.kind}")
        return [atomic_write_text(out / "world.geojson", json.dumps(geojson(world), indent=1) + "\n")]
    if not isinstance(world, World3D):
        raise InputError(f"--format {fmt}: only for peaks3d worlds, got {world.kind} (use geojson)")
    import trimesh

    written = []
    if fmt in ("obj", "stl"):
        surface = tight_terrain_mesh(world, spacing_m, target_m)
        written.append(_export_mesh(surface, out / f"terrain.{fmt}", fmt))
        threats = threat_meshes(world)
        if threats:
            written.append(_export_mesh(trimesh.util.concatenate(threats), out / f"threats.{fmt}", fmt))
    elif fmt == "glb":
        sc = scene(world, spacing_m, target_m)
        written.append(atomic_write(out / "scene.glb", lambda p: sc.export(p, file_type="glb")))
    else:
        solid = terrain_solid(world, spacing_m, target_m=target_m)
        written.append(_export_mesh(solid, out / "terrain_solid.obj", "obj"))
        written.append(
            atomic_write_text(out / "terrain.urdf", _URDF.format(name=world.name, mesh="terrain_solid.obj"))
        )
    return written
