"""Meshes (analytic vertex heights, error bound, exports load back), generators, CLI, layering."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import worlds
from kernel.files import InputError
from worlds import geometry, mesh
from worlds.cli import main
from worlds.generate import generate_circles2d, generate_peaks3d


@pytest.mark.parametrize("name,combine", [("case1", "max"), ("case2", "max"), ("case2", "sum")])
def test_mesh_vertices_analytic_and_error_within_bound(name, combine):
    import dataclasses
    w = dataclasses.replace(worlds.case(name), combine=combine)
    spacing = 5.0
    m = mesh.terrain_mesh(w, spacing)
    np.testing.assert_allclose(m.vertices[:, 2], geometry.terrain_height(w, m.vertices[:, :2]), atol=1e-12)
    xs, ys, _ = mesh.terrain_grid(w, spacing)
    assert len(m.faces) == 2 * (len(xs) - 1) * (len(ys) - 1)
    pts = np.random.default_rng(0).uniform(0, 500, (100_000, 2))
    err = mesh.mesh_height(w, spacing, pts) - geometry.terrain_height(w, pts)
    # the interpolation is the mesh's own: exact at the vertices, and at face centroids
    np.testing.assert_allclose(mesh.mesh_height(w, spacing, m.vertices[:, :2]), m.vertices[:, 2], atol=1e-9)
    c = m.triangles_center[::97]
    np.testing.assert_allclose(mesh.mesh_height(w, spacing, c[:, :2]), c[:, 2], atol=1e-9)
    assert np.abs(err).max() <= mesh.height_error_bound(w, spacing)
    assert -err.min() <= mesh.height_error_bound_below(w, spacing)
    assert mesh.height_error_bound(w, 2.0) < mesh.height_error_bound(w, spacing)


def test_threat_meshes_contain_threats_and_solid_is_closed():
    w = worlds.case("case2")
    for t, m in zip(w.threats, mesh.threat_meshes(w)):
        assert m.is_watertight
        P = np.random.default_rng(1).normal(size=(400, 3))
        P = P / np.linalg.norm(P, axis=1)[:, None] * t.r * 0.999
        if t.type == "cylinder":
            P[:, 2] = np.random.default_rng(2).uniform(t.z_min + 0.01, t.z_max - 0.01, 400)
            P[:, :2] = P[:, :2] / np.linalg.norm(P[:, :2], axis=1)[:, None] * t.r * 0.999
            P += [t.x, t.y, 0]
        else:
            P += [t.x, t.y, t.z]
        # convex mesh: inside iff on the inner side of every face plane
        side = np.einsum("fj,pfj->pf", m.face_normals, P[:, None, :] - m.triangles[None, :, 0, :])
        assert (side <= 1e-9).all()
    solid = mesh.terrain_solid(w, 10.0, target_m=1.0)
    assert solid.is_watertight and solid.volume > 0


@pytest.mark.parametrize("fmt", ["obj", "stl", "glb", "urdf"])
def test_exports_load_back(tmp_path, fmt):
    w = worlds.case("case1")
    files = mesh.export(w, fmt, tmp_path, spacing_m=10.0, target_m=1.0)
    assert all(f.parent == tmp_path for f in files)
    ref = mesh.tight_terrain_mesh(w, 10.0, 1.0)   # exports carry the tight adaptive mesh
    if fmt == "glb":
        sc = trimesh.load(files[0])
        assert {"terrain", "threat_0", "threat_3"} <= set(sc.geometry)
        got = sc.geometry["terrain"]
        assert len(got.faces) == len(ref.faces)
    elif fmt == "urdf":
        text = files[1].read_text()
        assert 'filename="terrain_solid.obj"' in text
        solid = trimesh.load(files[0], force="mesh")
        assert solid.is_watertight
    else:
        got = trimesh.load(files[0], force="mesh")
        assert np.allclose(np.sort(got.vertices[:, 2])[-50:], np.sort(ref.vertices[:, 2])[-50:], atol=1e-4)
        threats = trimesh.load(files[1], force="mesh")
        assert len(threats.faces) == sum(len(m.faces) for m in mesh.threat_meshes(w))


def test_geojson_export(tmp_path):
    w = worlds.case("2d-b")
    (f,) = mesh.export(w, "geojson", tmp_path)
    d = json.loads(f.read_text())
    polys = [ft for ft in d["features"] if ft["geometry"]["type"] == "Polygon"]
    assert len(polys) == len(w.obstacles)
    ring = np.array(polys[0]["geometry"]["coordinates"][0])
    assert np.allclose(np.linalg.norm(ring - [w.obstacles[0].x, w.obstacles[0].y], axis=1), w.obstacles[0].r)
    with pytest.raises(InputError, match="only for circles2d"):
        mesh.export(worlds.case("case1"), "geojson", tmp_path)


@settings(max_examples=25)
@given(st.integers(0, 2**31 - 1), st.integers(1, 12), st.integers(0, 5))
def test_generate_peaks3d_valid_and_deterministic(seed, n_peaks, n_threats):
    w = generate_peaks3d(n_peaks, n_threats, seed)
    assert w == generate_peaks3d(n_peaks, n_threats, seed)
    assert worlds.from_dict(worlds.to_dict(w)) == w
    assert len(w.peaks) == n_peaks and len(w.threats) == n_threats
    assert w.generator["seed"] == seed and w.generator["params"]["n_peaks"] == n_peaks
    s, g = np.array(w.start), np.array(w.goal)
    line = s + np.linspace(0, 1, 800)[:, None] * (g - s)
    assert geometry.clearance(w, line).min() < w.safe_distance_m
    # the guaranteed escape route: up, across at z_max - d_s, down
    z = w.bounds_max[2] - w.safe_distance_m
    route = np.vstack([np.linspace(s, [*s[:2], z], 100), np.linspace([*s[:2], z], [*g[:2], z], 400),
                       np.linspace([*g[:2], z], g, 100)])
    assert geometry.clearance(w, route).min() >= w.safe_distance_m - 1e-9
    for a in range(len(w.threats)):
        for b in range(a):
            ta, tb = w.threats[a], w.threats[b]
            assert np.hypot(ta.x - tb.x, ta.y - tb.y) >= ta.r + tb.r + 2 * w.safe_distance_m


@given(st.integers(0, 2**31 - 1), st.integers(1, 10))
def test_generate_circles2d_valid_and_deterministic(seed, n):
    w = generate_circles2d(n, seed, safe_distance_m=0.1)
    assert w == generate_circles2d(n, seed, safe_distance_m=0.1)
    assert worlds.from_dict(worlds.to_dict(w)) == w
    s, g = np.array(w.start), np.array(w.goal)
    assert geometry.segment_clearance_2d(w, s[None], g[None])[0] < w.safe_distance_m
    c = w.obstacles
    for a in range(len(c)):
        assert c[a].r + 0.2 <= c[a].x <= w.bounds_max[0] - c[a].r - 0.2
        for b in range(a):
            assert np.hypot(c[a].x - c[b].x, c[a].y - c[b].y) >= c[a].r + c[b].r + 0.2


def test_generators_differ_across_seeds_and_reject_bad_params():
    assert generate_peaks3d(6, 3, 1) != generate_peaks3d(6, 3, 2)
    with pytest.raises(InputError, match="unknown parameter"):
        generate_peaks3d(3, 1, 0, wobble=2)
    with pytest.raises(InputError, match="z_max - 2 d_s"):
        generate_peaks3d(3, 1, 0, height_m=(200, 499))


def test_cli_end_to_end(tmp_path, capsys):
    f = tmp_path / "c.json"
    assert main(["case", "2d-a", "--out", str(f), "--quiet"]) == 0
    assert worlds.load(f) == worlds.case("2d-a")
    assert main(["check", str(f)]) == 0
    assert "blocked" in capsys.readouterr().out
    g = tmp_path / "g.json"
    assert main(["generate", "--peaks", "5", "--threats", "2", "--seed", "4", "--out", str(g), "--quiet"]) == 0
    assert worlds.load(g) == generate_peaks3d(5, 2, 4)
    assert main(["show", str(g), "--png", str(tmp_path / "g.png"), "--quiet"]) == 0
    assert (tmp_path / "g.png").read_bytes()[:4] == b"\x89PNG"
    out = tmp_path / "exp"
    assert main(["export", str(g), "--format", "obj", "--spacing", "10", "--out", str(out), "--quiet"]) == 0
    assert json.loads((out / "manifest.json").read_text())["files"] == ["terrain.obj", "threats.obj"]


@pytest.mark.parametrize("argv,needle", [
    (["check", "{tmp}/missing.json"], "no such file"),
    (["check", "{tmp}/bad.json"], "terrain.peaks[0].sx: must be > 0"),
    (["export", "{tmp}/good.json", "--format", "geojson", "--out", "{tmp}/o"], "only for circles2d"),
    (["export", "{tmp}/good.json", "--format", "obj", "--spacing", "0", "--out", "{tmp}/o"], "--spacing"),
    (["case", "case1", "--out", "{tmp}/x.txt"], "expected a .json file"),
])
def test_cli_errors_one_line_nonzero(tmp_path, capsys, argv, needle):
    good = worlds.to_dict(worlds.case("case1"))
    (tmp_path / "good.json").write_text(json.dumps(good))
    good["terrain"]["peaks"][0]["sx"] = -1
    (tmp_path / "bad.json").write_text(json.dumps(good))
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("ibso: error: ") and needle in err


def test_worlds_never_imports_upward_or_matplotlib():
    code = ("import sys, worlds, worlds.io, worlds.geometry, worlds.mesh, worlds.generate, worlds.cases, "
            "worlds.plotting, worlds.cli, worlds.search\n"
            "bad = [m for m in sys.modules if m.split('.')[0] in ('planner', 'sim', 'pybullet', 'matplotlib')]\n"
            "print(bad); sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_plots_draw_on_given_axes_and_return_figure():
    from matplotlib.figure import Figure

    from worlds.plotting import plot_world_2d, plot_world_3d, plot_world_top

    fig = Figure()
    ax = fig.add_subplot(121)
    assert plot_world_top(worlds.case("case1"), ax=ax) is fig
    assert len(ax.patches) == len(worlds.case("case1").threats)
    ax3 = fig.add_subplot(122, projection="3d")
    assert plot_world_3d(worlds.case("case2"), ax=ax3) is fig
    f2 = plot_world_2d(worlds.case("2d-b"))
    assert isinstance(f2, Figure) and len(f2.axes[0].patches) == 2 * len(worlds.case("2d-b").obstacles)


# -- the tight adaptive mesh (issue 13): bound <= 0.1 m at 2 m everywhere, creases included --
@pytest.mark.parametrize("combine", ["max", "sum"])
def test_tight_mesh_bound_is_within_target_and_holds(combine):
    import dataclasses

    from worlds.terrain_mesh import adaptive_terrain

    w = dataclasses.replace(worlds.case("case2"), combine=combine)
    tm = adaptive_terrain(w, 2.0)
    assert tm.bound_m <= 0.1 and tm.bound_below_m <= tm.bound_m
    # the regular grid's stated bound at the same spacing is metres (max) or > 0.1 m (sum)
    assert mesh.height_error_bound(w, 2.0) > 2 * tm.bound_m
    np.testing.assert_allclose(tm.vertices[:, 2], geometry.terrain_height(w, tm.vertices[:, :2]),
                               atol=1e-9)
    # conforming: every interior edge is shared by exactly two faces, the faces tile the box
    F = tm.faces
    e = np.sort(np.vstack([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    _, count = np.unique(e, axis=0, return_counts=True)
    assert count.max() == 2
    p = tm.vertices[F][:, :, :2]
    area = 0.5 * ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                  - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    assert area.min() > 0 and area.sum() == pytest.approx(500.0 * 500.0)
    # measured error: random points, plus points inside the faces where peaks meet (creases)
    rng = np.random.default_rng(4)
    special = tm.face_bound_m > np.quantile(tm.face_bound_m, 0.99)
    w8 = rng.dirichlet(np.ones(3), size=int(special.sum()))
    near = np.einsum("fk,fkd->fd", w8, p[special])
    pts = np.vstack([rng.uniform(0, 500, (30_000, 2)), near])
    err = tm.height(pts) - geometry.terrain_height(w, pts)
    assert np.isfinite(err).all()
    assert np.abs(err).max() <= tm.bound_m
    assert -err.min() <= tm.bound_below_m
    # per face: the error at each face's sample is within that face's own bound
    f_near = np.nonzero(special)[0]
    assert (np.abs(err[-len(f_near):]) <= tm.face_bound_m[f_near]).all()


def test_tight_mesh_refines_only_where_the_bound_is_loose():
    from worlds.terrain_mesh import adaptive_terrain

    w = worlds.case("case1")
    tm = adaptive_terrain(w, 2.0, target_m=0.5)
    assert tm.bound_m <= 0.5 and (tm.levels == 0).mean() > 0.9
    # a loose target leaves the grid as it is but for the creases (a few more faces)
    assert len(tm.faces) < 1.1 * 2 * tm.levels.size
    fine = adaptive_terrain(w, 2.0, target_m=0.1)
    assert fine.bound_m <= 0.1 and len(fine.faces) > 1.5 * len(tm.faces)
    with pytest.raises(InputError, match="target_m"):
        adaptive_terrain(w, 2.0, target_m=float("nan"))
