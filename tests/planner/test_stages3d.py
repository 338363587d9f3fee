"""Stages after the 3D global search (seeds, polish, multistart, refine) and the lower bound."""
from __future__ import annotations

import numpy as np
import pytest

from kernel.files import InputError
from planner.paths import refine3d, seeds3d
from planner.paths.path3d import CorridorProblem, certify, plan_path
from planner.paths.reference3d import proven_lower_bound
from worlds.generate import generate_peaks3d
from worlds.model import Cylinder, Peak, World3D


@pytest.fixture(scope="module")
def small_world() -> World3D:
    return generate_peaks3d(5, 3, rng=11, sphere_fraction=0.5, full_height_fraction=0.5)


@pytest.mark.parametrize("stages", [refine3d.STAGES, ("polish", "multistart", "refine"),
                                    ("seeds", "multistart", "refine"),
                                    ("seeds", "polish", "refine"), ("seeds", "polish",
                                                                    "multistart"), ()])
def test_each_stage_off_still_gives_a_certified_plan(small_world, stages):
    plan = plan_path(small_world, "ibso", evals=300, rng=3, stages=stages)
    assert plan.feasible and certify(small_world, plan.control_points).feasible
    names = [s["name"] for s in plan.extra["stages"]]
    assert names[0] == "search"
    ran = {n.split("-")[0] for n in names[1:]}
    assert ran <= set(stages)                                 # a stage that is off never runs
    for s in plan.extra["stages"]:
        assert s["cpu_time_s"] >= 0 and s["length_m"] > 0
    # accepted stages only ever shorten the path; the plan is the last accepted curve
    lengths = [s["length_m"] for s in plan.extra["stages"]]
    assert all(b <= a + 1e-6 for a, b in zip(lengths, lengths[1:]))
    assert plan.length_m == pytest.approx(lengths[-1], rel=1e-9)
    assert plan.knots.size == plan.control_points.shape[0] + 4


def test_stages_shorten_a_seeded_plan_and_respect_the_lower_bound(small_world):
    alone = plan_path(small_world, "ibso", evals=300, rng=5, stages=())
    full = plan_path(small_world, "ibso", evals=300, rng=5)
    assert full.feasible and full.length_m <= alone.length_m + 1e-9
    bound, _ = proven_lower_bound(small_world)
    assert full.length_m >= bound


def test_a_stage_that_breaks_feasibility_is_rejected(small_world):
    good = plan_path(small_world, "ibso", evals=300, rng=1, stages=()).control_points
    through = np.linspace(small_world.start, small_world.goal, good.shape[0])  # straight: blocked
    reports: list = []
    kept = refine3d._try(small_world, "bad", good, lambda c: (through, {}), reports, certify)
    np.testing.assert_array_equal(kept, good)
    assert reports[0].accepted is False and reports[0].detail["certified"] is False


def test_unknown_stage_is_an_input_error(small_world):
    with pytest.raises(InputError, match="unknown stage"):
        plan_path(small_world, "ibso", evals=50, rng=1, stages=("seeds", "polsh"))


def test_polish_shortens_and_keeps_sampled_clearance():
    world = World3D(name="post", bounds_min=(0, 0, 0), bounds_max=(200, 200, 100), peaks=(),
                    threats=(Cylinder(100, 100, 20, 0, 100),), start=(10, 100, 50),
                    goal=(190, 100, 50), safe_distance_m=5.0)
    ctrl = np.array([[10, 100, 50], [60, 160, 50], [140, 160, 50], [190, 100, 50]], float)
    out, info = refine3d.polish(world, refine3d.refit(ctrl, 6), margin_m=0.2)
    assert certify(world, out).feasible
    L0, L1 = refine3d._arc_length(ctrl), refine3d._arc_length(out)
    # the taut detour: two tangents and an arc around the grown circle (R = 25 m)
    R, D = 25.0, 90.0
    t = np.sqrt(D * D - R * R)
    taut = 2 * t + 2 * R * (np.pi / 2 - np.arccos(R / D))
    assert L1 < L0 and taut <= L1 < taut * 1.01


def test_refit_reproduces_the_curve_closely():
    rng = np.random.default_rng(0)
    ctrl = np.cumsum(rng.uniform(0, 30, (5, 3)), axis=0)
    fine = refine3d.refit(ctrl, 12)
    u = np.linspace(0, 1, 200)
    from planner.paths.bspline import ClampedBSpline

    a = ClampedBSpline(5).evaluate(ctrl, u)
    b = ClampedBSpline(14).evaluate(fine, u)
    np.testing.assert_allclose(b[[0, -1]], a[[0, -1]])        # ends pinned exactly
    assert np.abs(a - b).max() < 0.05 * np.abs(np.diff(ctrl, axis=0)).max()


def test_corridor_seeds_cover_both_sides_of_a_blocking_threat():
    world = World3D(name="post", bounds_min=(0, 0, 0), bounds_max=(200, 200, 100), peaks=(),
                    threats=(Cylinder(100, 100, 20, 0, 100),), start=(10, 100, 50),
                    goal=(190, 100, 50), safe_distance_m=5.0)
    ctrl, labels = seeds3d.corridor_seeds(world, 3)
    assert set(labels) == {"threat 0 left", "threat 0 right"}  # full height: no "over"
    prob = CorridorProblem(world, n_ctrl=3)
    sig = prob.signature(prob.encode(ctrl))
    assert sorted(sig[:, 0].tolist()) == [-1, 1]               # two distinct corridors
    routes = seeds3d.slice_routes(world)
    assert routes and all(np.allclose(r[0], world.start) and np.allclose(r[-1], world.goal)
                          for r in routes)


def test_lower_bound_of_a_full_height_cylinder_is_the_2d_detour():
    world = World3D(name="post", bounds_min=(0, 0, 0), bounds_max=(200, 200, 100),
                    peaks=(Peak(150, 30, 20, 10, 10),),
                    threats=(Cylinder(100, 100, 20, 0, 100),), start=(10, 100, 30),
                    goal=(190, 100, 60), safe_distance_m=5.0)
    bound, kind = proven_lower_bound(world)
    R, D = 25.0, 90.0
    two_d = 2 * np.sqrt(D * D - R * R) + 2 * R * (np.pi / 2 - np.arccos(R / D))
    assert kind.startswith("2D") and bound == pytest.approx(np.hypot(two_d, 30.0), rel=1e-6)
    low = World3D(**{**world.__dict__, "threats": (Cylinder(100, 100, 20, 0, 90),)})
    assert proven_lower_bound(low)[1] == "straight line"       # can be overflown: no bound


def test_grid_slice_routes_read_the_terrain_where_circles_close_a_valley():
    # two long ridges (elongated peaks) side by side with a valley between them, the valley
    # along the start-goal line: each ridge's circle (its ellipse's long semi-axis) covers
    # the valley, its true cross-section does not
    ridges = (Peak(70, 100, 150, 12, 40), Peak(130, 100, 150, 12, 40))
    world = World3D(name="valley", bounds_min=(0, 0, 0), bounds_max=(200, 200, 200), peaks=ridges,
                    threats=(), start=(100, 5, 20), goal=(100, 195, 20), safe_distance_m=5.0)
    routes = seeds3d.grid_slice_routes(world)
    assert routes and all(np.allclose(r[0], world.start) and np.allclose(r[-1], world.goal)
                          for r in routes)
    low = routes[0]                                    # the lowest open level comes first
    from worlds.geometry import terrain_height
    assert np.all(low[:, 2] - terrain_height(world, low[:, :2]) >= 0.0)
    assert np.abs(low[:, 0] - 100).max() < 20          # through the valley, not around
    # the circles' routes go around the ridges or over them, none through the valley
    assert all(np.abs(r[:, 0] - 100).max() > 50 or r[:, 2].max() > 145 for r in seeds3d.slice_routes(world))
