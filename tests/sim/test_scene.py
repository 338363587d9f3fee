"""PyBullet scenes: connection lifetime, terrain meshes (direct, OBJ, heightfield), probes."""
from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

import sim.scene as scene_mod
from sim.scene import Simulation, spacing_for_accuracy
from worlds import geometry
from worlds.mesh import height_error_bound


def test_simulation_connects_directly_and_disconnects():
    with Simulation() as sim:
        cid = sim.cid
        assert pb.isConnected(physicsClientId=cid)
        assert pb.getConnectionInfo(physicsClientId=cid)["connectionMethod"] == pb.DIRECT
        tmp = sim.tmp_dir
        assert tmp.is_dir()
    assert not pb.isConnected(physicsClientId=cid)
    assert not tmp.exists()
    with pytest.raises(RuntimeError, match="not open"):
        sim.step()


def _probe_points(world, rng, n=40, lo=0.5, hi=9.0):
    """Points ``lo..hi`` m above the terrain, away from the box edges."""
    xy = rng.uniform(20, 180, size=(n, 2))
    z = geometry.terrain_height(world, xy) + rng.uniform(lo, hi, n)
    return np.column_stack([xy, z])


def _measure(sim, info, points, cap=15.0, radius=0.05):
    shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=sim.cid)
    probe = pb.createMultiBody(0, shape, basePosition=[0, 0, -100], physicsClientId=sim.cid)
    out = []
    for p in points:
        pb.resetBasePositionAndOrientation(probe, p.tolist(), [0, 0, 0, 1], physicsClientId=sim.cid)
        out.append(sim.closest_distance(probe, info.obstacle_bodies, cap) + radius)
    return np.array(out)


@pytest.mark.parametrize("spacing", [5.0, 2.0])
def test_measured_clearance_agrees_with_analytic_within_the_mesh_bound(hills, spacing):
    from worlds.terrain_mesh import adaptive_terrain

    pts = _probe_points(hills, np.random.default_rng(3))
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=spacing)
        measured = _measure(sim, info, pts)
    analytic = geometry.clearance(hills, pts)
    bound = adaptive_terrain(hills, spacing).bound_m
    # the stated bound is the tight mesh's (<= 0.1 m), far below the regular grid's
    assert info.mesh_error_bound_m == pytest.approx(bound) and bound <= 0.1
    assert bound < height_error_bound(hills, spacing) / 5
    assert info.mesh_bound_where_xy is not None
    assert info.terrain_method == "vertices"
    assert np.abs(measured - analytic).max() <= bound + 2e-3


def test_threat_primitives_are_exact(hills):
    cyl, sph = hills.threats
    pts = np.array([[cyl.x + cyl.r + 3.0, cyl.y, 40.0], [cyl.x, cyl.y + cyl.r + 7.5, 60.0],
                    [sph.x, sph.y, sph.z + sph.r + 4.0], [sph.x + 12, sph.y + 9, sph.z + 6]])
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=5.0)
        measured = _measure(sim, info, pts)
    np.testing.assert_allclose(measured, geometry.clearance(hills, pts), atol=1e-3)


def test_large_meshes_go_through_an_obj_file_with_the_same_geometry(hills, monkeypatch):
    pts = _probe_points(hills, np.random.default_rng(5), n=15)
    with Simulation() as sim:
        direct = _measure(sim, sim.add_world(hills, spacing_m=5.0), pts)
    monkeypatch.setattr(scene_mod, "MAX_VERTICES", 100)
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=5.0)
        assert info.terrain_method == "obj"
        assert any(sim.tmp_dir.glob("*.obj"))
        via_obj = _measure(sim, info, pts)
    np.testing.assert_allclose(via_obj, direct, atol=1e-4)


def test_a_large_tight_mesh_is_cut_into_bodies_within_the_direct_limits(hills, monkeypatch):
    pts = _probe_points(hills, np.random.default_rng(6), n=15)
    with Simulation() as sim:
        one = sim.add_world(hills, spacing_m=5.0)
        whole = _measure(sim, one, pts)
    monkeypatch.setattr(scene_mod, "MAX_VERTICES", one.n_vertices // 3)
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=5.0)
        assert info.terrain_method == "vertices"
        assert len(info.obstacle_bodies) - len(hills.threats) >= 3
        cut = _measure(sim, info, pts)
    np.testing.assert_allclose(cut, whole, atol=1e-6)


def test_heightfield_terrain_is_within_the_bound(hills):
    pts = _probe_points(hills, np.random.default_rng(11), n=25)
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=4.0, heightfield=True)
        assert info.terrain_method == "heightfield"
        measured = _measure(sim, info, pts)
    assert np.abs(measured - geometry.clearance(hills, pts)).max() <= info.mesh_error_bound_m + 2e-3


def test_spacing_from_accuracy(hills):
    for acc in (2.0, 1.0, 0.5):
        s = spacing_for_accuracy(hills, acc)
        assert height_error_bound(hills, s) <= acc
        assert height_error_bound(hills, s * 1.05) > acc or s >= 50.0 - 1e-9
    with pytest.raises(ValueError, match="accuracy"):
        spacing_for_accuracy(hills, 0.0)
    with pytest.raises(ValueError, match="out of reach"):
        spacing_for_accuracy(hills, 1e-4)


def test_local_bounds_are_the_tiles_of_the_same_mesh(hills):
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=4.0)
    bounds = info.tiles.all_bounds()
    assert bounds.max() == pytest.approx(info.mesh_error_bound_m)
    assert bounds.min() < info.mesh_error_bound_m  # the crease does not reach every tile
    # a point's local bound covers every tile within reach
    far = info.error_bound_near(np.array([[5.0, 5.0]]), 1.0)[0]
    everywhere = info.error_bound_near(np.array([[100.0, 100.0]]), 500.0)[0]
    assert far <= everywhere == pytest.approx(info.mesh_error_bound_m)


def test_closest_points_beyond_the_cap_and_the_ray_fallback(hills):
    with Simulation() as sim:
        info = sim.add_world(hills, spacing_m=5.0)
        p = np.array([30.0, 180.0, 60.0])  # over flat ground, 60 m up, far from threats
        true = float(geometry.clearance(hills, p[None])[0])
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=0.05, physicsClientId=sim.cid)
        probe = pb.createMultiBody(0, shape, basePosition=p.tolist(), physicsClientId=sim.cid)
        assert sim.closest_distance(probe, info.obstacle_bodies, 10.0) == np.inf
        rays = sim.ray_clearance(p, info.obstacle_bodies, max_range_m=500.0)
    assert true - 1e-3 <= rays <= true * 1.002 + info.mesh_error_bound_m


def test_2d_world_is_a_plane_and_cylinders(arena):
    with Simulation() as sim:
        info = sim.add_world(arena)
        assert info.ground_body is not None and info.ground_body not in info.obstacle_bodies
        assert len(info.obstacle_bodies) == len(arena.obstacles)
        pts = np.array([[20.0, 30.0, 0.3], [47.0, 14.0, 0.3]])
        measured = _measure(sim, info, pts)
    np.testing.assert_allclose(measured, geometry.clearance_2d(arena, pts[:, :2]), atol=1e-3)
