"""scripts/make_maps2d.py regenerates the committed map set from its seeds."""
from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from worlds.io import to_dict

REPO = Path(__file__).resolve().parents[2]
SET = REPO / "results" / "path2d" / "maps"


@pytest.fixture(scope="module")
def script():
    spec = importlib.util.spec_from_file_location("make_maps2d", REPO / "scripts" / "make_maps2d.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_maps_are_regenerated_bit_for_bit_from_the_manifest(script):
    man = json.loads((SET / "manifest.json").read_text())
    by_family = {}
    for e in man["maps"]:
        by_family.setdefault(e["family"], e)       # the first map of each family
    redrawn = [e for e in man["maps"] if e["draw"] > 0][:1]
    for e in list(by_family.values()) + redrawn:
        assert e["seed"] == script.map_seed(man["root_seed"], e["family"],
                                            int(e["name"].rsplit("-", 1)[1]))
        w, ex, enc, draw = script.make_map(e["family"], e["seed"], e["name"])
        assert draw == e["draw"]
        assert to_dict(w) == json.loads((SET / e["file"]).read_text())
        assert ex.length_m == pytest.approx(e["optimum_m"], rel=1e-12)
        assert enc.length_m == pytest.approx(e["encoding_optimum_m"], rel=1e-6)
