"""Shared fixtures.  ``../shared`` (TSPLIB, MTSP data, the paper) exists in CI and here, not in a
user's clone: tests that read it use the ``shared_dir`` fixture and skip cleanly without it."""
from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

try:  # deterministic property tests
    from hypothesis import settings

    settings.register_profile("ci", derandomize=True, deadline=None, max_examples=50,
                              print_blob=True)
    settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
except ImportError:  # pragma: no cover
    pass


def _shared() -> Path | None:
    env = os.environ.get("IBSO_SHARED")
    candidates = [Path(env)] if env else []
    candidates.append(REPO.parent / "shared")
    for c in candidates:
        if c.is_dir():
            return c
    return None


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    path = _shared()
    if path is None:
        pytest.skip("../shared is not present (it exists only in CI and the developers' machines)")
    return path


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return DATA


@pytest.fixture(scope="session")
def small_mission():
    """A 4-target, 2-vehicle mission on case2, planned at a small leg budget (shared by the
    planner and simulator tests): ``(Mission, mission.json dict)``."""
    import worlds
    from planner.missions.mission import generate_mission
    from planner.missions.plan import plan_mission

    mission = generate_mission(worlds.case("case2"), 4, 2, rng=3, world_ref="case2")
    return mission, plan_mission(mission, seed=1, leg_evals=300).to_dict()
