"""``ibso plan path2d``: the files it writes, their content, and one-line errors."""
from __future__ import annotations

import json

import numpy as np
import pytest

from planner.commands.plan import main
from worlds.io import save
from worlds.model import Circle, World2D


@pytest.fixture(scope="module")
def world_file(tmp_path_factory):
    w = World2D("cli", (0, 0), (100, 100),
                (Circle(50, 50, 12), Circle(30, 25, 8), Circle(70, 72, 9)), (5, 5), (95, 92), 1.0)
    path = tmp_path_factory.mktemp("w") / "world.json"
    save(w, path)
    return path


@pytest.fixture(scope="module")
def run_dir(world_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("plan") / "out"
    rc = main(["path2d", "--world", str(world_file), "--optimizer", "ibso", "--evals", "2000",
               "--seed", "3", "--out", str(out), "--quiet"])
    assert rc == 0
    return out


def test_writes_plan_pngs_and_manifest(run_dir):
    names = {p.name for p in run_dir.iterdir()}
    assert {"plan.json", "path2d.png", "convergence.png", "manifest.json"} <= names
    assert not [n for n in names if n.endswith(".tmp")]
    for png in ("path2d.png", "convergence.png"):
        assert (run_dir / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    man = json.loads((run_dir / "manifest.json").read_text())
    assert man["seed"] == 3 and man["args"]["evals"] == 2000


def test_plan_json_has_the_agreed_fields_and_consistent_values(run_dir):
    d = json.loads((run_dir / "plan.json").read_text())
    for key in ("world", "waypoints", "length_m", "min_clearance_m", "feasible", "optimizer",
                "seed", "n_evals", "history", "optimum_length_m", "gap_percent",
                "encoding_optimum_m"):
        assert key in d, key
    assert d["kind"] == "path2d" and d["optimizer"] == "ibso" and d["seed"] == 3
    # the corridor stages (default) keep to the budget; the history ends at the swarm rounds
    assert d["n_evals"] <= 2000 and d["history"]["n_evals"][-1] <= d["n_evals"]
    W = np.asarray(d["waypoints"])
    assert W.shape == (32, 2)
    assert d["length_m"] == pytest.approx(np.hypot(*np.diff(W, axis=0).T).sum())
    assert d["gap_percent"] == pytest.approx(100 * (d["length_m"] / d["optimum_length_m"] - 1))
    assert d["optimum_length_m"] <= d["encoding_optimum_m"]
    assert d["world"]["kind"] == "circles2d" and len(d["world"]["obstacles"]) == 3


def test_same_seed_same_plan(run_dir, world_file, tmp_path):
    rc = main(["path2d", "--world", str(world_file), "--evals", "2000", "--seed", "3",
               "--out", str(tmp_path / "again"), "--quiet", "--no-plots"])
    assert rc == 0
    a = json.loads((run_dir / "plan.json").read_text())
    b = json.loads((tmp_path / "again" / "plan.json").read_text())
    assert a["waypoints"] == b["waypoints"]
    assert not (tmp_path / "again" / "path2d.png").exists()


@pytest.mark.parametrize("argv, needle", [
    (["--world", "no-such-case"], "neither a file nor a case"),
    (["--world", "missing.json"], "does not exist"),
    (["--world", "case1"], "circles2d"),
    (["--evals", "0"], "--evals"),
    (["--hyper", "pop_size"], "KEY=VALUE"),
    (["--optimizer", "nope"], "unknown optimizer"),
])
def test_errors_are_one_line_and_exit_2(argv, needle, world_file, tmp_path, capsys):
    base = {"--world": str(world_file), "--out": str(tmp_path / "o"), "--evals": "100"}
    args = ["path2d"]
    given = dict(zip(argv[::2], argv[1::2]))
    for k, v in {**base, **given}.items():
        args += [k, v]
    if argv[0] == "--world" and argv[1] == "missing.json":
        args[args.index("missing.json")] = str(tmp_path / "missing.json")
    rc = main(args + ["--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert needle in err and len(err.splitlines()) == 1 and err.startswith("ibso: error:")
    assert not (tmp_path / "o" / "plan.json").exists()
