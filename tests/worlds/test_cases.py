"""Built-in cases: valid, straight line blocked, and (3D) a peak and a threat actively constrain
the reference shortest path (removing either shortens it)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import worlds
from worlds import geometry, search
from worlds.cases import ACTIVE

SPACING = 12.5   # grid of the reference search (41^3 nodes)


@pytest.mark.parametrize("name", worlds.CASE_NAMES)
def test_case_valid_and_straight_line_blocked(name):
    w = worlds.case(name)
    assert worlds.from_dict(worlds.to_dict(w)) == w          # passes every validation rule
    s, g = np.array(w.start), np.array(w.goal)
    if w.dim == 3:
        line = s + np.linspace(0, 1, 4001)[:, None] * (g - s)
        assert geometry.clearance(w, line).min() < w.safe_distance_m
        assert 200 <= min(p.h for p in w.peaks) and max(p.h for p in w.peaks) <= 380
    else:
        assert geometry.segment_clearance_2d(w, s[None], g[None])[0] < w.safe_distance_m
        c = np.array([[o.x, o.y] for o in w.obstacles])
        r = np.array([o.r for o in w.obstacles])
        assert geometry.segment_circle_intersections(s[None], g[None], c, r)[0] >= 2


def test_paper_start_goal_and_counts():
    c1, c2 = worlds.case("case1"), worlds.case("case2")
    assert (c1.start, c1.goal, len(c1.peaks), len(c1.threats)) == \
        ((10, 30, 190), (420, 460, 320), 6, 4)
    assert (c2.start, c2.goal, len(c2.peaks), len(c2.threats)) == \
        ((15, 30, 210), (450, 490, 330), 12, 4)
    with pytest.raises(ValueError, match="unknown case"):
        worlds.case("case3")


@pytest.mark.parametrize("name", ["case1", "case2"])
def test_active_peak_and_threat(name):
    w = worlds.case(name)
    base = search.grid_shortest_path(w, SPACING)
    assert base is not None
    # the reference path is feasible, and weaving costs more than the straight segment
    dense = np.vstack([search._segment_samples(a, b, 0.5) for a, b in zip(base.points[:-1], base.points[1:])])
    assert geometry.clearance(w, dense).min() >= w.safe_distance_m - 1e-6
    straight = np.linalg.norm(np.subtract(w.goal, w.start))
    assert straight < base.length_m < 1000
    i, j = ACTIVE[name]["peak"], ACTIVE[name]["threat"]
    no_peak = dataclasses.replace(w, peaks=w.peaks[:i] + w.peaks[i + 1:])
    no_threat = dataclasses.replace(w, threats=w.threats[:j] + w.threats[j + 1:])
    for reduced in (no_peak, no_threat):
        r = search.grid_shortest_path(reduced, SPACING)
        assert r.grid_length_m < base.grid_length_m - 1.0     # graph optimum: monotone in obstacles
        assert r.length_m < base.length_m - 1.0               # and the taut path shortens too
