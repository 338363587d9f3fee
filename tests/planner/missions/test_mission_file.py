"""Mission files: validation with one-line errors naming the target, round trips, generation."""
from __future__ import annotations

import json

import numpy as np
import pytest

import worlds
from kernel.files import InputError
from planner.missions.mission import from_dict, generate_mission, load_mission, save_mission, to_dict


def _mission(**over) -> dict:
    d = {"schema_version": 1, "world": "case2", "depot": [20, 40, 250],
         "targets": [[100, 60, 250], {"name": "mast", "position": [300, 80, 330]}],
         "vehicles": 2, "objective": "minsum"}
    d.update(over)
    return d


def test_bare_targets_are_named_and_defaults_apply():
    m = from_dict(_mission())
    assert [t.name for t in m.targets] == ["T1", "mast"]
    assert m.separation_m == 5.0 and m.speed_mps == 10.0
    assert m.points().shape == (3, 3)


def test_round_trip_through_a_file(tmp_path):
    m = generate_mission(worlds.case("case1"), 6, 3, rng=4, objective="minmax",
                         world_ref="case1")
    path = save_mission(m, tmp_path / "m.json")
    back = load_mission(path)
    assert back == m
    assert to_dict(back) == to_dict(m)
    embedded = save_mission(m, tmp_path / "e.json", embed_world=True)
    assert isinstance(json.loads(embedded.read_text())["world"], dict)
    assert load_mission(embedded) == m


@pytest.mark.parametrize("target, words", [
    ([205, 225, 200], "inside the terrain"),           # under the summit of case2's peak 3
    ([110, 215, 100], "inside threat 0"),              # in case2's first cylinder
    ([250, 250, 520], "outside the world box"),
    ([140, 215, 400], "closer than the world's safe_distance_m"),  # 5 m beside the cylinder
])
def test_a_bad_target_is_an_input_error_naming_it(target, words):
    d = _mission(targets=[[100, 60, 250], {"name": "bad one", "position": target}])
    with pytest.raises(InputError) as exc:
        from_dict(d, source="m.json")
    msg = str(exc.value)
    assert msg.startswith("m.json: targets[1]: target 'bad one'") and words in msg
    assert "\n" not in msg


@pytest.mark.parametrize("field, value, words", [
    ("vehicles", 3, "at most one vehicle per target"),
    ("vehicles", 0, "integer >= 1"),
    ("objective", "fastest", "must be one of"),
    ("schema_version", 2, "must be 1"),
    ("separation_m", -1, ">= 0"),
    ("world", "nowhere", "neither a built-in case"),
    ("targets", [], "at least one target"),
    ("colour", "red", "unknown key"),
])
def test_bad_fields(field, value, words):
    with pytest.raises(InputError, match=words):
        from_dict(_mission(**{field: value}), source="m.json")


def test_targets_too_close_to_each_other():
    d = _mission(targets=[[100, 60, 250], [100.2, 60, 250]])
    with pytest.raises(InputError, match=r"targets\[1\]: target 'T2' is 0.200 m from target 'T1'"):
        from_dict(d, source="m.json")


def test_generated_missions_are_valid_and_seeded():
    w = worlds.case("case2")
    a = generate_mission(w, 12, 3, rng=7)
    assert a == generate_mission(w, 12, 3, rng=7)
    assert a != generate_mission(w, 12, 3, rng=8)
    assert from_dict(to_dict(a, embed_world=True)) == a     # passes every check
    xy = np.array([t.position[:2] for t in a.targets])
    gap = np.linalg.norm(xy[:, None] - xy[None], axis=2) + np.eye(len(xy)) * 1e9
    assert gap.min() >= 30.0
