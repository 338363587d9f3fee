"""The 2D map families and the committed benchmark set (results/path2d/maps)."""
from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from kernel.files import InputError
from worlds.geometry import clearance_2d, segment_clearance_2d
from worlds.io import to_dict
from worlds.mapset2d import FAMILIES, generate_family2d, load_map_set

SET = Path(__file__).resolve().parents[2] / "results" / "path2d" / "maps"


@pytest.mark.parametrize("family", FAMILIES)
def test_families_are_seeded_and_valid(family):
    a, b, c = (generate_family2d(family, s) for s in (11, 11, 12))
    assert to_dict(a) == to_dict(b) and to_dict(a) != to_dict(c)
    for w in (a, c):
        assert 5 <= len(w.obstacles) <= 30 and 0 <= w.safe_distance_m <= 2
        ds = w.safe_distance_m
        assert np.all(clearance_2d(w, np.array([w.start, w.goal])) >= ds - 1e-9)
        assert segment_clearance_2d(w, np.array([w.start]), np.array([w.goal]))[0] < ds


def test_unknown_family_is_an_input_error():
    with pytest.raises(InputError, match="family"):
        generate_family2d("maze", 1)


def test_the_committed_set_loads_and_validates():
    maps = load_map_set(SET)
    assert len(maps) >= 200
    fam = Counter(m.family for m in maps)
    assert set(fam) == set(FAMILIES) and min(fam.values()) >= 40
    assert {m.split for m in maps} == {"tune", "test"}
    n = np.array([len(m.world.obstacles) for m in maps])
    ds = np.array([m.world.safe_distance_m for m in maps])
    assert n.min() >= 5 and n.max() <= 30 and n.max() >= 25
    assert ds.min() == 0 and 1.9 <= ds.max() <= 2
    assert len({m.name for m in maps}) == len(maps)
    assert all(m.encoding_optimum_m >= m.optimum_m for m in maps)
    test = load_map_set(SET, split="test", families=["wall"])
    assert test and all(m.split == "test" and m.family == "wall" for m in test)


def test_a_changed_file_or_manifest_is_rejected(tmp_path):
    d = tmp_path / "maps"
    shutil.copytree(SET, d)
    m = json.loads((d / "manifest.json").read_text())
    f = d / m["maps"][3]["file"]
    f.write_text(f.read_text().replace('"safe_distance_m"', ' "safe_distance_m"', 1))
    with pytest.raises(InputError, match=r"maps\[3\]\.sha256"):
        load_map_set(d)
    m["maps"][3]["sha256"] = __import__("hashlib").sha256(f.read_bytes()).hexdigest()
    m["maps"][5]["optimum_m"] = 1.0
    (d / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(InputError, match=r"maps\[5\]\.optimum_m"):
        load_map_set(d)
