"""World files: lossless round trip and one bad file per validation rule."""
from __future__ import annotations

import copy
import json

import pytest

import worlds
from kernel.files import InputError


def base3d() -> dict:
    return {"schema_version": 1, "kind": "peaks3d", "name": "t",
            "bounds": {"min": [0, 0, 0], "max": [500, 500, 500]},
            "terrain": {"combine": "max", "k1": 1.0, "k2": 1.0,
                        "peaks": [{"x": 250, "y": 250, "h": 200, "sx": 50, "sy": 60},
                                  {"x": 100, "y": 300, "h": 150, "sx": 40, "sy": 40}]},
            "threats": [{"type": "cylinder", "x": 200, "y": 100, "r": 40, "z_min": 0, "z_max": 500},
                        {"type": "sphere", "x": 100, "y": 400, "z": 150, "r": 30}],
            "start": [15, 30, 210], "goal": [450, 490, 330], "safe_distance_m": 10,
            "generator": {"seed": 7, "params": {"a": 1}}}


def base2d() -> dict:
    return {"schema_version": 1, "kind": "circles2d", "name": "m",
            "bounds": {"min": [0, 0], "max": [10, 10]},
            "obstacles": [{"x": 5, "y": 5, "r": 1.5}], "start": [0.5, 0.5], "goal": [9.5, 9.5],
            "safe_distance_m": 0.2}


@pytest.mark.parametrize("name", worlds.CASE_NAMES)
def test_round_trip_cases_lossless(tmp_path, name):
    w = worlds.case(name)
    path = worlds.save(w, tmp_path / f"{name}.json")
    back = worlds.load(path)
    assert back == w
    assert back.generator == w.generator
    assert worlds.to_dict(back) == worlds.to_dict(w)


def test_round_trip_floats_exact(tmp_path):
    d = base3d()
    d["terrain"]["peaks"][0]["sx"] = 0.1 + 0.2          # not representable in short decimal
    d["start"] = [15.123456789012345, 30.0, 210.00000000000003]
    w = worlds.from_dict(d)
    back = worlds.load(worlds.save(w, tmp_path / "w.json"))
    assert back.peaks[0].sx == 0.1 + 0.2
    assert back.start == w.start
    assert worlds.from_dict(base2d()) == worlds.load(worlds.save(worlds.from_dict(base2d()),
                                                                 tmp_path / "m.json"))


def _edit(d, path, value):
    """Set (or delete, when value is ...) the field at a dotted path like 'terrain.peaks[1].sx'."""
    import re
    keys = [int(k) if k.isdigit() else k for k in re.findall(r"[^.\[\]]+", path)]
    obj = d
    for k in keys[:-1]:
        obj = obj[k]
    if value is ...:
        del obj[keys[-1]]
    else:
        obj[keys[-1]] = value
    return d


BAD_3D = [
    ("schema_version", 2, "schema_version: must be 1"),
    ("schema_version", ..., "schema_version: missing"),
    ("kind", "peaks4d", "kind: must be one of"),
    ("extra", 1, "extra: unknown key"),
    ("terrain.peaks[1].sx", -2, "terrain.peaks[1].sx: must be > 0, got -2"),
    ("terrain.peaks[0].sy", 0, "terrain.peaks[0].sy: must be > 0, got 0"),
    ("terrain.peaks[0].h", -5, "terrain.peaks[0].h: must be > 0"),
    ("terrain.peaks[0].x", "1", "terrain.peaks[0].x: must be a number, got a string"),
    ("terrain.peaks[0].x", True, "terrain.peaks[0].x: must be a number, got a boolean"),
    ("terrain.peaks[0].x", 1e400, "terrain.peaks[0].x: must be finite"),
    ("terrain.peaks[0].q", 1, "terrain.peaks[0].q: unknown key"),
    ("terrain.peaks[0].sy", ..., "terrain.peaks[0].sy: missing"),
    ("terrain.k1", 0, "terrain.k1: must be > 0"),
    ("terrain.k2", -1, "terrain.k2: must be > 0"),
    ("terrain.combine", "min", "terrain.combine: must be one of"),
    ("terrain.peaks", {}, "terrain.peaks: must be a list"),
    ("threats[0].r", -1, "threats[0].r: must be > 0"),
    ("threats[1].r", 0, "threats[1].r: must be > 0"),
    ("threats[0].z_max", -1, "threats[0].z_max: must be > z_min"),
    ("threats[0].type", "cone", "threats[0].type: must be one of"),
    ("threats[0].type", ..., "threats[0].type: missing"),
    ("threats[1].z_min", 3, "threats[1].z_min: unknown key"),
    ("bounds.min", [0, 0], "bounds.min: must have 3 numbers"),
    ("bounds.max", [500, 0, 500], "bounds.max[1]: must be > bounds.min[1]"),
    ("bounds.lo", [0, 0, 0], "bounds.lo: unknown key"),
    ("start", [15, 30, 510], "start[2]: must lie inside the bounds"),
    ("goal", [-1, 30, 300], "goal[0]: must lie inside the bounds"),
    ("start", [250, 250, 205], "start: must be at least safe_distance_m = 10 clear"),   # over a peak
    ("goal", [200, 100, 300], "goal: must be at least safe_distance_m = 10 clear"),      # in a cylinder
    ("goal", [100, 400, 185], "goal: must be at least safe_distance_m = 10 clear"),      # near a sphere
    ("safe_distance_m", -1, "safe_distance_m: must be >= 0"),
    ("generator.seed", 1.5, "generator.seed: must be an integer or null"),
    ("generator.params", [], "generator.params: must be an object"),
    ("name", 3, "name: must be a non-empty string"),
]


@pytest.mark.parametrize("field,value,message", BAD_3D, ids=[f"{f}={v!r}" for f, v, _ in BAD_3D])
def test_bad_3d_file(tmp_path, field, value, message):
    path = tmp_path / "case.json"
    path.write_text(json.dumps(_edit(base3d(), field, value)))
    with pytest.raises(InputError) as info:
        worlds.load(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ")
    assert message in text
    assert "\n" not in text


BAD_2D = [
    ("obstacles[0].r", -1, "obstacles[0].r: must be > 0"),
    ("obstacles[0].z", 1, "obstacles[0].z: unknown key"),
    ("start", [5, 5], "start: must be at least safe_distance_m = 0.2 clear"),
    ("goal", [5, 6.6], "goal: must be at least safe_distance_m = 0.2 clear"),
    ("goal", [5, 6, 1], "goal: must have 2 numbers"),
    ("terrain", {}, "terrain: unknown key"),
]


@pytest.mark.parametrize("field,value,message", BAD_2D, ids=[f"{f}={v!r}" for f, v, _ in BAD_2D])
def test_bad_2d_file(tmp_path, field, value, message):
    path = tmp_path / "map.json"
    path.write_text(json.dumps(_edit(base2d(), field, value)))
    with pytest.raises(InputError, match="^" + str(path).replace(".", r"\.")) as info:
        worlds.load(path)
    assert message in str(info.value)


def test_not_json_and_not_object(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{\"schema_version\": 1,")
    with pytest.raises(InputError, match=r"x\.json: line 1 column \d+: invalid JSON"):
        worlds.load(p)
    p.write_text("[1, 2]")
    with pytest.raises(InputError, match="top level must be an object"):
        worlds.load(p)
    d = base3d()
    d["safe_distance_m"] = float("nan")
    p.write_text(json.dumps(d))
    with pytest.raises(InputError, match="safe_distance_m: must be finite, got nan"):
        worlds.load(p)
    with pytest.raises(InputError, match="no such file"):
        worlds.load(tmp_path / "missing.json")


def test_valid_files_load_and_edge_values():
    d = base3d()
    d["safe_distance_m"] = 0
    d["threats"] = []
    d["terrain"]["peaks"] = []
    d.pop("generator")
    d.pop("name")
    w = worlds.from_dict(d)
    assert w.peaks == () and w.threats == () and w.name == "world"
    assert w.generator == {"seed": None, "params": {}}


def test_save_is_atomic_and_leaves_no_temp(tmp_path):
    w = worlds.case("case1")
    worlds.save(w, tmp_path / "a.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    d = json.loads((tmp_path / "a.json").read_text())
    assert d["kind"] == "peaks3d" and d["schema_version"] == 1
    assert copy.deepcopy(d) == worlds.to_dict(w)
