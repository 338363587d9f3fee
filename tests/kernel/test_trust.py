"""Issue 13.3: every bad input is one line and a non-zero exit, refused before work, nothing
half-written; output files get the user's umask; interrupted runs are marked incomplete."""
from __future__ import annotations

import json
import os
import signal

import pytest

from ibso.main import main as ibso
from kernel.cli import guarded, run_folder
from kernel.files import InputError, atomic_write_text, read_json


def _one_error(capsys) -> str:
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if ln.startswith("ibso: ")]
    assert len(err) == 1 and err[0].startswith("ibso: error: ") and "internal" not in err[0], err
    return err[0]


def test_output_files_get_the_users_umask(tmp_path):
    old = os.umask(0o022)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
        os.umask(0o077)
        atomic_write_text(tmp_path / "b.txt", "x")
        assert (tmp_path / "b.txt").stat().st_mode & 0o777 == 0o600
    finally:
        os.umask(old)


def test_deep_json_and_huge_numbers_are_input_errors(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputError, match="nested too deeply"):
        read_json(deep)
    from worlds import case, to_dict

    w = to_dict(case("case1"))
    for name, world in (("big.json", {**w, "bounds": {"min": [0, 0, 0], "max": [1e308] * 3}}),
                        ("int.json", {**w, "safe_distance_m": 10 ** 400})):
        (tmp_path / name).write_text(json.dumps(world))
        assert ibso(["world", "check", str(tmp_path / name)]) == 2
        assert "magnitude" in _one_error(capsys)


@pytest.mark.parametrize("argv", [
    ["run", "--evals", "1e9"],
    ["plan", "path3d", "--world", "case1", "--evals", "1e9", "--out", "OUT"],
    ["plan", "path2d", "--world", "2d-a", "--evals", "1e9", "--out", "OUT"],
    ["plan", "function", "--name", "sphere", "--dim", "5", "--evals", "1e9"],
    ["tour", "solve", "TSP", "--evals", "1e9", "--out", "OUT/t.tour"],
])
def test_evals_beyond_the_limit_are_refused_the_same_way_by_every_command(argv, tmp_path, capsys):
    from kernel.limits import MAX_EVALS

    tsp = tmp_path / "m.tsp"
    tsp.write_text("NAME: m\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EUC_2D\n"
                   "NODE_COORD_SECTION\n1 0 0\n2 1 0\n3 1 1\n4 0 1\nEOF\n")
    argv = [a.replace("OUT", str(tmp_path / "o")).replace("TSP", str(tsp)) for a in argv]
    assert ibso(argv) == 2
    assert f"limit of {MAX_EVALS:,}" in _one_error(capsys)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv,what", [
    (["world", "generate", "--peaks", "100000", "--seed", "1", "--out", "OUT.json"], "limit"),
    (["world", "export", "WORLD", "--format", "obj", "--spacing", "0.001", "--out", "OUT"], "limit"),
    (["plan", "path3d", "--world", "case1", "--n-ctrl", "5000", "--out", "OUT"], "limit"),
    (["plan", "path2d", "--world", "2d-a", "--n-lines", "100000", "--out", "OUT"], "limit"),
    (["tour", "solve", "TSP", "--time-limit", "inf", "--out", "OUT.tour"], "finite"),
    (["tour", "solve", "TSP", "--seed", "-1", "--evals", "10", "--out", "OUT.tour"], ">= 0"),
    (["tour", "validate", "TSP", "TOUR", "--optimum", "nan"], "finite"),
])
def test_resource_limits_and_absurd_options_are_refused_before_work(argv, what, tmp_path, capsys):
    from worlds import case, save

    save(case("case1"), tmp_path / "w.json")
    tsp = tmp_path / "m.tsp"
    tsp.write_text("NAME: m\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EUC_2D\n"
                   "NODE_COORD_SECTION\n1 0 0\n2 1 0\n3 1 1\n4 0 1\nEOF\n")
    (tmp_path / "m.tour").write_text("NAME: m.tour\nTYPE: TOUR\nTOUR_SECTION\n1\n2\n3\n4\n-1\nEOF\n")
    subs = {"OUT": str(tmp_path / "o"), "WORLD": str(tmp_path / "w.json"), "TSP": str(tsp),
            "TOUR": str(tmp_path / "m.tour")}
    argv = [subs.get(a.split(".")[0], a) + ("." + a.split(".")[1] if a.split(".")[0] in subs
                                             and "." in a else "") for a in argv]
    assert ibso(argv) == 2
    assert what in _one_error(capsys)
    assert not list(tmp_path.glob("o*"))


def _tsp(tmp_path, weight="1"):
    p = tmp_path / "m4.tsp"
    p.write_text("NAME: m4\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
                 f"EDGE_WEIGHT_FORMAT: UPPER_ROW\nEDGE_WEIGHT_SECTION\n{weight} 2 3\n4 5\n6\nEOF\n")
    return p


def test_tour_validate_invalid_is_not_unreadable(tmp_path, capsys, shared_dir):
    tsp = _tsp(tmp_path)
    tour = tmp_path / "t.tour"
    for body, code in (("1\n2\n3\n", 1), ("1\n2\n2\n4\n", 1), ("1\n2\n3\n9\n", 1), ("x y\n", 2)):
        tour.write_text(f"NAME: m4.tour\nTYPE: TOUR\nTOUR_SECTION\n{body}-1\nEOF\n")
        assert ibso(["tour", "validate", str(tsp), str(tour)]) == code, body
        capsys.readouterr()
    assert ibso(["tour", "validate", str(_tsp(tmp_path, "1" * 40)), str(tour)]) == 2
    assert "limit" in _one_error(capsys)
    other = shared_dir / "tsplib" / "ulysses16.opt.tour"
    assert ibso(["tour", "validate", str(shared_dir / "tsplib" / "burma14.tsp"), str(other)]) == 1
    assert "another instance" in capsys.readouterr().out


def test_out_file_or_folder_is_checked_before_work(tmp_path, capsys):
    tsp = _tsp(tmp_path)
    (tmp_path / "adir").mkdir()
    assert ibso(["tour", "solve", str(tsp), "--evals", "10", "--out", str(tmp_path / "adir")]) == 2
    assert "folder" in _one_error(capsys)
    assert list((tmp_path / "adir").iterdir()) == []


def test_plan_export_leaves_nothing_when_the_manifest_is_bad(tmp_path, capsys):
    from planner.paths.path3d import plan_path, write_plan
    from worlds import case

    plan_file = write_plan(plan_path(case("case1"), "ibso", evals=60, rng=1), tmp_path / "p")
    target = tmp_path / "t"
    (target / "manifest.json").mkdir(parents=True)
    assert ibso(["plan", "export", str(plan_file), "--format", "csv",
                 "--out", str(target / "x.csv")]) == 2
    _one_error(capsys)
    assert sorted(p.name for p in target.iterdir()) == ["manifest.json"]


def test_run_folder_marks_interruptions_and_cleans_up(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        with run_folder(out, "ibso run", {"x": 1}):
            assert json.loads((out / "manifest.json").read_text())["complete"] is False
            raise KeyboardInterrupt
    m = json.loads((out / "manifest.json").read_text())
    assert m["complete"] is False and m["status"] == "interrupted"
    fresh = tmp_path / "fresh"
    with pytest.raises(RuntimeError):
        with run_folder(fresh, "ibso run", {}):
            (fresh / "half.json").write_text("{")
            raise RuntimeError("boom")
    assert not fresh.exists()                      # an error leaves nothing behind


def test_sigterm_removes_the_scratch_folder_and_leaves_no_tmp(tmp_path, capsys):
    scratch = tmp_path / "scratch"

    @guarded
    def main(argv=None):
        with run_folder(scratch, "ibso run", {}, scratch=True):
            (scratch / "plan").mkdir()
            os.kill(os.getpid(), signal.SIGTERM)
        return 0

    assert main([]) == 128 + signal.SIGTERM
    assert not scratch.exists() and not list(tmp_path.rglob("*.tmp"))


def test_polished_2d_wall_time_covers_the_polish():
    from planner.paths.path2d import plan_path2d
    from worlds import case

    # the plain optimizer then SLSQP (the corridor search times its own polish stage)
    p = plan_path2d(case("2d-a"), "ibso", evals=400, rng=1, reference=False, polish_result=True,
                    corridors=False)
    assert p.polish_time_s > 0
    assert p.wall_time_s == pytest.approx(p.result.wall_time_s + p.polish_time_s)
    assert p.to_plan().wall_time_s == pytest.approx(p.wall_time_s)
