"""PyBullet scenes built from worlds: terrain collision meshes, threat primitives, 2D obstacles.

PyBullet runs only in DIRECT mode here (no display, ever); every call names its
``physicsClientId``.  :class:`Simulation` is a context manager that connects, owns a temporary
directory (generated URDF and OBJ files) and disconnects on exit.

Terrain is the :func:`worlds.terrain_mesh.adaptive_terrain` of the world (a 2 m base grid with
vertices on the creases between peaks and local refinement, so that its two-sided height error
bound is at most 0.1 m everywhere), loaded as static concave triangle meshes (``GEOM_MESH`` +
``GEOM_FORCE_CONCAVE_TRIMESH``), cut into column strips that fit PyBullet's direct limits.  PyBullet accepts at
most 131,072 vertices and 524,288 indices through ``vertices=``/``indices=``; a larger mesh goes
through an OBJ file written to the temporary directory.  Besides the global bound the scene
keeps per-tile bounds (:class:`ErrorTiles`, 10 m tiles, computed where needed) so that a verification can use the bound
that applies where the vehicle actually is.  A heightfield (``GEOM_HEIGHTFIELD``) of the
same grid is the option ``heightfield=True``.  Threats are primitives: vertical cylinders
(``GEOM_CYLINDER`` from ``z_min`` to ``z_max``) and spheres; they are exact, so the only geometric
error of a 3D scene is the terrain mesh's height error bound (a vertical bound ``e`` on
``|mesh - terrain|`` also bounds the difference of Euclidean distances to the two surfaces by ``e``).
A 2D world becomes a ground plane and one cylinder per circle (``obstacle_height_m`` tall).

Clearance probes (:meth:`Simulation.closest_distance`, :meth:`Simulation.ray_clearance`):
``getClosestPoints`` returns nothing beyond its distance cap and degrades when very many triangles
are in range (measured: a 0.05 m sphere 15 m above a 1 m mesh with a 120 m cap got ~95,000 pairs
and a minimum of 0.0, while a 20 m cap gave the right 15.47 m), so the cap stays a few metres
above the distances of interest and a result with too many pairs is rejected; ray casts
(``rayTestBatch``) are the fallback beyond the cap.
"""

from __future__ import annotations

import logging
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kernel.files import InputError
from sim._pybullet import pb
from worlds.model import Cylinder, Sphere, World2D, World3D

__all__ = [
    "Simulation",
    "SceneInfo",
    "ErrorTiles",
    "spacing_for_accuracy",
    "MAX_VERTICES",
    "MAX_INDICES",
    "DEFAULT_SPACING_M",
]

log = logging.getLogger(__name__)

MAX_VERTICES = 131_072  # PyBullet's limit for createCollisionShape(vertices=...)
MAX_INDICES = 524_288  # ... and for indices=
MAX_CLOSEST_PAIRS = 4_000  # more pairs than this from one getClosestPoints call: distrust it
OBJ_ROUNDING_M = 2e-6  # vertices written to an OBJ file with 6 decimals (half a unit per axis)
DEFAULT_SPACING_M = 2.0  # a direct (fast) mesh of a 500 m world: 63,001 vertices


@dataclass(frozen=True)
class SceneInfo:
    """What :meth:`Simulation.add_world` built.

    Attributes
    ----------
    obstacle_bodies : tuple of int
        Terrain and threat bodies (3D) or obstacle cylinders (2D): everything clearance and
        contacts are measured against.
    terrain_body : int or None
    ground_body : int or None
        The 2D ground plane (not an obstacle).
    spacing_m : float or None
        Terrain grid spacing.
    mesh_error_bound_m : float
        Bound on ``|mesh - analytic terrain|`` (0 for 2D worlds: the cylinders are exact).
    terrain_method : str or None
        ``"vertices"``, ``"obj"`` or ``"heightfield"``.
    n_vertices, n_triangles : int
    build_time_s : float
    tiles : ErrorTiles or None
        Per-tile bounds of the same mesh.
    mesh_bound_where_xy : (float, float) or None
        Where the largest face bound is (the centroid of that face).
    """

    obstacle_bodies: tuple[int, ...]
    terrain_body: int | None
    ground_body: int | None
    spacing_m: float | None
    mesh_error_bound_m: float
    terrain_method: str | None
    n_vertices: int
    n_triangles: int
    build_time_s: float
    tiles: ErrorTiles | None = None
    mesh_bound_where_xy: tuple[float, float] | None = None

    def error_bound_near(self, points, radius_m: float) -> np.ndarray:
        """Mesh error bound that applies to distances up to ``radius_m`` from ``points`` (N, 2+):
        the largest bound of the terrain tiles within that reach (``mesh_error_bound_m``
        without tiles)."""
        points = np.asarray(points, dtype=float)
        if self.tiles is None:
            return np.full(len(points), self.mesh_error_bound_m)
        return self.tiles.bound_near(points[:, :2], radius_m)


class ErrorTiles:
    """Per-tile terrain height error bounds, computed on demand and cached.

    Tile ``(i, j)`` covers ``cells`` grid cells per side from grid line ``(i cells, j cells)``;
    its bound is :func:`worlds.mesh.height_error_bound` of the world cut to that tile along grid
    lines, whose triangles are exactly the whole mesh's there.  Away from the creases between
    peaks (where the max of two peaks kinks and the mesh bridges it) the local bound is far
    smaller than the global one.

    Parameters
    ----------
    world : World3D
    xs, ys : ndarray
        Grid axes of the terrain mesh (uniform).
    tile_m : float
        Tile side (rounded to whole cells).
    """

    def __init__(self, world: World3D, xs: np.ndarray, ys: np.ndarray, tile_m: float = 10.0):
        self.world: World3D | None = world
        self.xs, self.ys = np.asarray(xs), np.asarray(ys)
        self.h = float(self.xs[1] - self.xs[0])
        self.cells = max(1, int(round(tile_m / self.h)))
        self.width_m = self.cells * self.h
        self.shape = (
            int(np.ceil((len(self.xs) - 1) / self.cells)),
            int(np.ceil((len(self.ys) - 1) / self.cells)),
        )
        self._cache: dict[tuple[int, int], float] = {}

    @classmethod
    def from_mesh(cls, tm, tile_m: float = 10.0, extra_m: float = 0.0) -> ErrorTiles:
        """Tiles of an adaptive :class:`worlds.terrain_mesh.TerrainMesh`: each tile's bound is
        the largest face bound of the base cells in it (computed at once)."""
        self = cls.__new__(cls)
        self.world, self.xs, self.ys = None, np.asarray(tm.xs), np.asarray(tm.ys)
        self.h = float(self.xs[1] - self.xs[0])
        self.cells = max(1, int(round(tile_m / self.h)))
        self.width_m = self.cells * self.h
        ncx, ncy = len(self.xs) - 1, len(self.ys) - 1
        self.shape = (int(np.ceil(ncx / self.cells)), int(np.ceil(ncy / self.cells)))
        cb = tm.cell_bounds()  # (ncy, ncx)
        out = np.zeros(self.shape)
        jj, ii = np.meshgrid(np.arange(ncy) // self.cells, np.arange(ncx) // self.cells, indexing="ij")
        np.maximum.at(out, (ii.ravel(), jj.ravel()), cb.ravel())
        self._cache = {
            (i, j): float(out[i, j]) + extra_m for i in range(self.shape[0]) for j in range(self.shape[1])
        }
        return self

    def tile_bound(self, i: int, j: int) -> float:
        """Height error bound of tile ``(i, j)``."""
        key = (i, j)
        if key not in self._cache:
            from dataclasses import replace

            from worlds.mesh import height_error_bound

            assert self.world is not None  # tiles made from a mesh are all computed
            xs, ys, c = self.xs, self.ys, self.cells
            x0, x1 = xs[i * c], xs[min((i + 1) * c, len(xs) - 1)]
            y0, y1 = ys[j * c], ys[min((j + 1) * c, len(ys) - 1)]
            sub = replace(
                self.world,
                bounds_min=(x0, y0, self.world.bounds_min[2]),
                bounds_max=(x1, y1, self.world.bounds_max[2]),
            )
            self._cache[key] = float(height_error_bound(sub, self.h))
        return self._cache[key]

    def all_bounds(self) -> np.ndarray:
        """Every tile's bound, shape ``self.shape``."""
        return np.array([[self.tile_bound(i, j) for j in range(self.shape[1])] for i in range(self.shape[0])])

    def bound_near(self, xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Largest tile bound within ``radius_m`` (a square reach) of each point ``xy`` (N, 2)."""
        origin = np.array([self.xs[0], self.ys[0]])
        top = np.array(self.shape) - 1
        lo = np.clip(np.floor((xy - origin - radius_m) / self.width_m).astype(int), 0, top)
        hi = np.clip(np.floor((xy - origin + radius_m) / self.width_m).astype(int), 0, top)
        out = np.empty(len(xy))
        memo: dict[tuple[int, int, int, int], float] = {}
        for n, ((a, b), (c, d)) in enumerate(zip(lo.tolist(), hi.tolist())):
            key = (a, b, c, d)
            if key not in memo:
                memo[key] = max(self.tile_bound(i, j) for i in range(a, c + 1) for j in range(b, d + 1))
            out[n] = memo[key]
        return out


def spacing_for_accuracy(world: World3D, accuracy_m: float, min_spacing_m: float = 0.25) -> float:
    """The largest grid spacing whose terrain height error bound is at most ``accuracy_m``.

    Bisection on :func:`worlds.mesh.height_error_bound` (non-decreasing in the spacing) between
    ``min_spacing_m`` and a quarter of the smaller horizontal box side; ``ValueError`` when even
    ``min_spacing_m`` does not reach it (the bound at the creases between peaks shrinks only
    linearly with the spacing).
    """
    from worlds.mesh import height_error_bound

    if not accuracy_m > 0:
        raise InputError(f"accuracy_m must be positive, got {accuracy_m}")
    extent = min(world.bounds_max[0] - world.bounds_min[0], world.bounds_max[1] - world.bounds_min[1])
    lo, hi = float(min_spacing_m), max(float(min_spacing_m), extent / 4.0)
    if height_error_bound(world, hi) <= accuracy_m:
        return hi
    if height_error_bound(world, lo) > accuracy_m:
        raise InputError(
            f"accuracy_m: {accuracy_m} m is out of reach (the bound is "
            f"{height_error_bound(world, lo):.3g} m at the finest spacing "
            f"{lo:g} m)"
        )
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if height_error_bound(world, mid) <= accuracy_m:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-3:
            break
    return lo


def _fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors, shape ``(n, 3)``."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    r = np.sqrt(1 - z**2)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


class Simulation:
    """A PyBullet DIRECT client with a fixed time step.

    Parameters
    ----------
    dt_s : float
        Physics step (default 1/240 s, PyBullet's native rate).
    gravity_mps2 : float
        Gravity along -z.

    Examples
    --------
    >>> with Simulation() as sim:          # doctest: +SKIP
    ...     info = sim.add_world(world, spacing_m=5.0)
    ...     sim.step()
    """

    def __init__(self, dt_s: float = 1.0 / 240.0, gravity_mps2: float = 9.81):
        if not dt_s > 0:
            raise InputError(f"dt_s must be positive, got {dt_s}")
        self.dt_s = float(dt_s)
        self.gravity_mps2 = float(gravity_mps2)
        self.client: int | None = None
        self._tmp: tempfile.TemporaryDirectory | None = None

    # -- lifetime ---------------------------------------------------------------------------
    def __enter__(self) -> Simulation:
        self.client = pb.connect(pb.DIRECT)
        if self.client < 0:  # pragma: no cover - PyBullet failure
            raise RuntimeError("pybullet: could not connect in DIRECT mode")
        self._tmp = tempfile.TemporaryDirectory(prefix="ibso-sim-")
        pb.setTimeStep(self.dt_s, physicsClientId=self.client)
        pb.setGravity(0, 0, -self.gravity_mps2, physicsClientId=self.client)
        return self

    def __exit__(self, *exc) -> None:
        if self.client is not None:
            pb.disconnect(physicsClientId=self.client)
            self.client = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    @property
    def tmp_dir(self) -> Path:
        """A temporary directory that lives as long as the connection."""
        if self._tmp is None:
            raise RuntimeError("Simulation is not open (use it as a context manager)")
        return Path(self._tmp.name)

    @property
    def cid(self) -> int:
        if self.client is None:
            raise RuntimeError("Simulation is not open (use it as a context manager)")
        return self.client

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.cid)

    # -- building ---------------------------------------------------------------------------
    def add_mesh(self, vertices, faces, position=(0.0, 0.0, 0.0)) -> tuple[int, str]:
        """A static concave triangle mesh.

        Parameters
        ----------
        vertices : array_like, shape (V, 3)
        faces : array_like of int, shape (F, 3)

        Returns
        -------
        body : int
        method : str
            ``"vertices"`` (passed directly) or ``"obj"`` (above PyBullet's direct limits).
        """
        vertices = np.asarray(vertices, dtype=float)
        faces = np.asarray(faces, dtype=np.int64)
        if len(vertices) <= MAX_VERTICES and faces.size <= MAX_INDICES:
            shape = pb.createCollisionShape(
                pb.GEOM_MESH,
                vertices=vertices.tolist(),
                indices=faces.ravel().tolist(),
                flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
                physicsClientId=self.cid,
            )
            method = "vertices"
        else:
            # a fresh name per mesh: PyBullet caches meshes by file name
            path = self.tmp_dir / f"mesh_{len(list(self.tmp_dir.glob('mesh_*.obj')))}.obj"
            with open(path, "w", encoding="ascii") as fh:
                np.savetxt(fh, vertices, fmt="v %.6f %.6f %.6f")
                np.savetxt(fh, faces + 1, fmt="f %d %d %d")
            shape = pb.createCollisionShape(
                pb.GEOM_MESH,
                fileName=str(path),
                flags=pb.GEOM_FORCE_CONCAVE_TRIMESH,
                physicsClientId=self.cid,
            )
            method = "obj"
        if shape < 0:  # pragma: no cover - PyBullet failure
            raise RuntimeError(f"pybullet: could not create a mesh of {len(vertices)} vertices")
        body = pb.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=shape, basePosition=list(position), physicsClientId=self.cid
        )
        return body, method

    def add_terrain_chunks(self, tm) -> tuple[tuple[int, ...], str]:
        """An adaptive terrain mesh as one or more static bodies, cut along base-cell columns
        so that each fits PyBullet's direct limits (faster to load than one OBJ file)."""
        ncx = len(tm.xs) - 1
        col = tm.face_cell % ncx
        order = np.argsort(col, kind="stable")
        n = max(
            1,
            int(
                np.ceil(max(len(tm.vertices) / (0.8 * MAX_VERTICES), 3 * len(tm.faces) / (0.8 * MAX_INDICES)))
            ),
        )
        while True:
            sc = col[order]  # equal face counts, cut at column boundaries
            cuts = np.searchsorted(sc, sc[(np.arange(1, n) * len(sc)) // n])
            groups = np.split(order, cuts)
            parts = []
            for g in groups:
                f = tm.faces[g]
                used, inv = np.unique(f, return_inverse=True)
                parts.append((tm.vertices[used], inv.reshape(-1, 3)))
            if all(len(v) <= MAX_VERTICES and f.size <= MAX_INDICES for v, f in parts) or n >= ncx:
                break
            n += 1
        bodies, methods = [], set()
        for v, f in parts:
            if len(f):
                body, method = self.add_mesh(v, f)
                bodies.append(body)
                methods.add(method)
        return tuple(bodies), ("obj" if "obj" in methods else "vertices")

    def add_heightfield(self, heights: np.ndarray, x0: float, y0: float, spacing_m: float) -> int:
        """A static heightfield; ``heights[i, j]`` is the height at ``(x0 + i dx, y0 + j dy)``."""
        heights = np.asarray(heights, dtype=float)
        nx, ny = heights.shape
        shape = pb.createCollisionShape(
            pb.GEOM_HEIGHTFIELD,
            meshScale=[spacing_m, spacing_m, 1.0],
            heightfieldData=heights.ravel(order="F").tolist(),
            numHeightfieldRows=nx,
            numHeightfieldColumns=ny,
            physicsClientId=self.cid,
        )
        # Bullet centres the field on its origin, in z on the middle of its height range
        centre = [
            x0 + 0.5 * (nx - 1) * spacing_m,
            y0 + 0.5 * (ny - 1) * spacing_m,
            0.5 * (heights.min() + heights.max()),
        ]
        return pb.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=shape, basePosition=centre, physicsClientId=self.cid
        )

    def add_threat(self, threat) -> int:
        """A static cylinder (``z_min`` .. ``z_max``) or sphere threat."""
        if isinstance(threat, Cylinder):
            shape = pb.createCollisionShape(
                pb.GEOM_CYLINDER,
                radius=threat.r,
                height=threat.z_max - threat.z_min,
                physicsClientId=self.cid,
            )
            pos = [threat.x, threat.y, 0.5 * (threat.z_min + threat.z_max)]
        elif isinstance(threat, Sphere):
            shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=threat.r, physicsClientId=self.cid)
            pos = [threat.x, threat.y, threat.z]
        else:
            raise ValueError(f"world: unknown threat type {type(threat).__name__}")
        return pb.createMultiBody(
            baseMass=0, baseCollisionShapeIndex=shape, basePosition=pos, physicsClientId=self.cid
        )

    def add_world(
        self,
        world,
        spacing_m: float | None = None,
        accuracy_m: float | None = None,
        heightfield: bool = False,
        obstacle_height_m: float = 2.0,
    ) -> SceneInfo:
        """Build ``world`` into this simulation.

        Parameters
        ----------
        world : World3D or World2D
        spacing_m : float, optional
            Base grid spacing of the terrain mesh (default :data:`DEFAULT_SPACING_M`).
        accuracy_m : float, optional
            The two-sided height error bound the mesh is refined to reach everywhere
            (default :data:`worlds.terrain_mesh.DEFAULT_TARGET_M`, 0.1 m;
            :func:`worlds.terrain_mesh.adaptive_terrain`).  With ``heightfield`` and no
            ``spacing_m``: the largest regular spacing whose (grid) bound is at most this.
        heightfield : bool
            Terrain as a ``GEOM_HEIGHTFIELD`` on a regular grid instead of the adaptive mesh
            (its bound is the regular grid's, metres at the creases).
        obstacle_height_m : float
            Height of the cylinders of a 2D world.
        """
        t0 = time.perf_counter()
        if isinstance(world, World2D):
            plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=self.cid)
            ground = pb.createMultiBody(0, plane, physicsClientId=self.cid)
            bodies = tuple(
                self.add_threat(Cylinder(c.x, c.y, c.r, 0.0, obstacle_height_m)) for c in world.obstacles
            )
            return SceneInfo(bodies, None, ground, None, 0.0, None, 0, 0, time.perf_counter() - t0)
        if not isinstance(world, World3D):
            raise ValueError(f"world: expected a World3D or World2D, got {type(world).__name__}")
        from worlds.mesh import height_error_bound, terrain_mesh
        from worlds.terrain_mesh import DEFAULT_TARGET_M, adaptive_terrain

        if spacing_m is None:
            spacing_m = (
                DEFAULT_SPACING_M
                if accuracy_m is None or not heightfield
                else spacing_for_accuracy(world, accuracy_m)
            )
        if not spacing_m > 0:
            raise InputError(f"spacing_m must be positive, got {spacing_m}")
        tiles, where = None, None
        if heightfield:  # a regular grid (PyBullet's heightfield) with the grid's bound
            mesh = terrain_mesh(world, spacing_m)
            vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
            xs, ys = np.unique(vertices[:, 0]), np.unique(vertices[:, 1])
            if len(xs) * len(ys) != len(vertices):
                raise ValueError("heightfield: the terrain mesh is not a regular grid")
            order = np.lexsort((vertices[:, 1], vertices[:, 0]))
            heights = vertices[order, 2].reshape(len(xs), len(ys))
            terrain = self.add_heightfield(heights, xs[0], ys[0], float(xs[1] - xs[0]))
            bodies, method = (terrain,), "heightfield"
            bound = float(height_error_bound(world, spacing_m))
        else:  # crease vertices + local refinement: the bound is <= the target everywhere
            target = DEFAULT_TARGET_M if accuracy_m is None else float(accuracy_m)
            tm = adaptive_terrain(world, spacing_m, target)
            vertices, faces = tm.vertices, tm.faces
            bodies, method = self.add_terrain_chunks(tm)
            bound = tm.bound_m + OBJ_ROUNDING_M * (method == "obj")
            tiles = ErrorTiles.from_mesh(tm, extra_m=OBJ_ROUNDING_M * (method == "obj"))
            where = tm.where_xy
            if accuracy_m is not None and tm.bound_m > accuracy_m:
                raise InputError(
                    f"--accuracy: {accuracy_m:g} m is out of reach: the mesh bound "
                    f"is {tm.bound_m:.3g} m at ({where[0]:.1f}, {where[1]:.1f}) "
                    f"at the finest refinement"
                )
        threats = tuple(self.add_threat(t) for t in world.threats)
        info = SceneInfo(
            bodies + threats,
            bodies[0],
            None,
            float(spacing_m),
            bound,
            method,
            len(vertices),
            len(faces),
            time.perf_counter() - t0,
            tiles,
            where,
        )
        log.info(
            "scene: %s terrain %d vertices on a %.3g m base grid (%s, %d bodies), bound "
            "%.3g m%s, %d threats, %.2f s",
            world.name,
            len(vertices),
            spacing_m,
            method,
            len(bodies),
            bound,
            "" if where is None else f" (largest at x={where[0]:.1f}, y={where[1]:.1f})",
            len(threats),
            info.build_time_s,
        )
        return info

    # -- measuring --------------------------------------------------------------------------
    def closest_distance(self, body: int, others, cap_m: float) -> float:
        """Smallest surface distance from ``body`` to any of ``others``.

        Returns ``inf`` when nothing is within ``cap_m`` and ``nan`` when a query returned more
        than ``MAX_CLOSEST_PAIRS`` pairs (a result PyBullet does not compute reliably).
        """
        best = np.inf
        for other in others:
            pts = pb.getClosestPoints(body, other, cap_m, physicsClientId=self.cid)
            if len(pts) > MAX_CLOSEST_PAIRS:
                return float("nan")
            for p in pts:
                if p[8] < best:
                    best = p[8]
        return float(best)

    def ray_clearance(
        self, position, others, max_range_m: float, n_rays: int = 400, start_offset_m: float = 0.0
    ) -> float:
        """Distance from ``position`` to the nearest hit among ``others`` by ray casts.

        A first batch of ``n_rays`` directions over the sphere, then a second batch in a cone
        around the best direction.  An upper bound on the true distance (a ray that misses the
        exact closest point hits farther away); ``inf`` when no ray hits within ``max_range_m``.
        Rays start ``start_offset_m`` out from the centre (outside the vehicle's own body).
        """
        others = set(others)
        position = np.asarray(position, dtype=float)

        def cast(dirs):
            origin = position + dirs * start_offset_m
            hits = pb.rayTestBatch(
                origin.tolist(), (position + dirs * max_range_m).tolist(), physicsClientId=self.cid
            )
            frac = np.array([h[2] if h[0] in others else np.inf for h in hits])
            dist = start_offset_m + frac * (max_range_m - start_offset_m)
            return dist

        dirs = _fibonacci_sphere(n_rays)
        dist = cast(dirs)
        k = int(np.argmin(dist))
        if not np.isfinite(dist[k]):
            return float("inf")
        # refine: a cone of half-angle ~ 1.5x the first batch's angular spacing
        spread = 1.5 * np.sqrt(4 * np.pi / n_rays)
        local = _fibonacci_sphere(16 * n_rays)
        local = local[local[:, 2] > np.cos(spread)]
        axis = dirs[k]
        helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
        e1 = np.cross(axis, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        fine = local[:, :1] * e1 + local[:, 1:2] * e2 + local[:, 2:] * axis
        return float(min(dist[k], cast(fine).min()))
