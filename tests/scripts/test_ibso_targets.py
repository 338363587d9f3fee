"""scripts/ibso_targets.py states each target from the results files, met or missed."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

from kernel.files import InputError

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def targets():
    spec = importlib.util.spec_from_file_location("ibso_targets", REPO / "scripts" / "ibso_targets.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["ibso_targets"] = module
    spec.loader.exec_module(module)
    return module


def _write(root: Path, abc_gap: float, n_first: int, ibso_5k: float, mealpy_us: float) -> None:
    ck = {
        o: {"all": {"1000": {"solved": 0.3}, "10000": {"solved": 0.6}}}
        for o in ("ibso", "ibso-no-local", "ipop-cma-es")
    }
    tg = {
        "ahead_of": {r: {"ahead": True, "min_gap": 0.1} for r in ("pso", "abc", "stoa", "alo", "de")},
        "groups_ibso_ahead_of_cma": {"1000": [], "10000": ["separable"]},
    }
    tg["ahead_of"]["abc"] = {"ahead": abc_gap > 0, "min_gap": abc_gap}
    (root / "bbob").mkdir(parents=True)
    (root / "bbob" / "summary.json").write_text(
        json.dumps({"targets": {"10": tg, "20": tg}, "checkpoints": {"10": ck, "20": ck}})
    )
    rivals = ["pso", "bas", "abc", "alo", "stoa"]
    for sub, ibso in (("rotated", 2.0), ("rotated5k", ibso_5k), ("rotated20k", 2.0)):
        (root / "functions" / sub).mkdir(parents=True)
        (root / "functions" / sub / "summary.json").write_text(
            json.dumps(
                {
                    "rotated": {
                        "mean_ranks": {
                            "ibso": ibso,
                            "pso": 3.0,
                            "de": 4.0,
                            "bas": 2.5,
                            "abc": 5,
                            "alo": 3,
                            "stoa": 6,
                        },
                        "targets": {
                            "n_first": n_first,
                            "n_functions": 10,
                            "rivals": rivals,
                            "ibso_first_among_rivals": ["sphere"] * n_first,
                        },
                    }
                }
            )
        )
    (root / "speed").mkdir()
    (root / "speed" / "speed.json").write_text(
        json.dumps(
            {
                "ibso": {"cpu_us_median": 2.0, "cpu_us_p95": 2.2, "best_median": 1e-27},
                "mealpy-pso": {"cpu_us_median": mealpy_us},
            }
        )
    )


def test_each_target_follows_its_figures(targets, tmp_path):
    _write(tmp_path / "a", abc_gap=0.02, n_first=8, ibso_5k=2.0, mealpy_us=52.0)
    md = targets.targets_markdown(tmp_path / "a")
    rows = [ln for ln in md.splitlines() if ln.startswith("| ") and "target" not in ln]
    assert len(rows) == 8 and all(r.endswith("**met** |") for r in rows)
    assert "26.0x" in md and "ibso-no-local 0.300 / 0.600" in md
    # each figure on the wrong side of its threshold turns its own row (and no other) to missed
    _write(tmp_path / "b", abc_gap=-0.01, n_first=7, ibso_5k=3.5, mealpy_us=48.0)
    md = targets.targets_markdown(tmp_path / "b")
    missed = [ln.split(" | ")[0] for ln in md.splitlines() if ln.endswith("**missed** |")]
    assert len(missed) == 5  # both ECDF rows, the rotated ten, 5k, speed
    assert any("5,000" in m for m in missed) and not any("20,000" in m for m in missed)
    assert not any("IPOP-CMA-ES" in m for m in missed)


def test_a_missing_results_file_is_one_line_naming_it(targets, tmp_path):
    with pytest.raises(InputError, match=r"bbob[/\\]summary.json"):
        targets.targets_markdown(tmp_path)
