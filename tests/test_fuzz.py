"""Fuzzing (issue 13.4): random mutations of valid world, plan, TSPLIB, tour and routes files and
of command lines.  Each run either succeeds or gives one ``ibso: error: ...`` line and a
non-zero exit: never a traceback, never "internal error", never a half-written output file.

Deterministic (the ``ci`` profile of tests/conftest.py derandomizes) and small (a few dozen
examples per test) so that it stays fast.
"""
from __future__ import annotations

import contextlib
import io
import json
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ibso.main import main as ibso

FUZZ = settings(max_examples=25, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

HOSTILE = st.one_of(
    st.none(), st.booleans(), st.sampled_from(["", "x", "NaN", "1e400", "-1", "case1", "[]"]),
    st.integers(min_value=-(10 ** 45), max_value=10 ** 45),
    st.floats(allow_nan=True, allow_infinity=True),
    st.lists(st.integers(-5, 5), max_size=4), st.just({}), st.just({"a": [[[]]]}),
    st.just([[0.0, 0.0, 0.0]] * 3))


def _run(argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = ibso(argv)
        except SystemExit as exc:  # --help and the like
            code = int(exc.code or 0)
    return code, out.getvalue(), err.getvalue()


def _check(code: int, err: str, allowed=(0, 2)) -> None:
    assert "Traceback" not in err and "internal error" not in err, err
    assert code in allowed, (code, err)
    if code == 2:
        lines = [ln for ln in err.strip().splitlines() if ln.startswith("ibso: ")]
        assert len(lines) == 1 and lines[0].startswith("ibso: error: "), err


def _paths(obj, prefix=()):
    """Every (path, value) in a JSON tree."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:6]):
            yield from _paths(v, prefix + (i,))


def _mutate(obj, path, value):
    if not path:
        return value
    obj = json.loads(json.dumps(obj))
    cur = obj
    for key in path[:-1]:
        cur = cur[key]
    if value == "__delete__":
        del cur[path[-1]]
    else:
        cur[path[-1]] = value
    return obj


@st.composite
def mutated(draw, base):
    paths = list(_paths(base))
    n = draw(st.integers(1, 3))
    obj = base
    for _ in range(n):
        paths = list(_paths(obj))
        path = draw(st.sampled_from(paths))
        value = draw(st.one_of(HOSTILE, st.just("__delete__"))) if path else draw(HOSTILE)
        if value == "__delete__" and not path:
            value = None
        obj = _mutate(obj, path, value)
    return obj


def _dump(d: Path, name: str, obj) -> Path:
    p = d / name
    try:
        text = json.dumps(obj)
    except (ValueError, OverflowError):
        text = str(obj)
    p.write_text(text)
    return p


@pytest.fixture(scope="module")
def bases():
    from planner.paths.path3d import plan_path
    from worlds import case, to_dict

    w = case("case1")
    return {"world": to_dict(w), "plan": plan_path(w, "ibso", evals=60, rng=1).to_dict()}


def _world_case(draw_obj):
    return draw_obj


@FUZZ
@given(data=st.data())
def test_mutated_world_files(bases, data):
    obj = data.draw(mutated(bases["world"]))
    with tempfile.TemporaryDirectory() as d:
        code, _, err = _run(["world", "check", str(_dump(Path(d), "w.json", obj))])
    _check(code, err)


@FUZZ
@given(data=st.data())
def test_mutated_plan_files_export_or_fail_cleanly(bases, data):
    obj = data.draw(mutated(bases["plan"]))
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        out = d / "out" / "x.csv"
        code, _, err = _run(["plan", "export", str(_dump(d, "p.json", obj)), "--format", "csv",
                             "--out", str(out)])
        _check(code, err)
        if code != 0:
            assert not out.exists()
        assert not list(d.rglob("*.tmp"))


TSP = ("NAME: t6\nTYPE: TSP\nCOMMENT: fuzz base\nDIMENSION: 6\nEDGE_WEIGHT_TYPE: EUC_2D\n"
       "NODE_COORD_SECTION\n1 0 0\n2 10 0\n3 20 5\n4 20 20\n5 5 20\n6 0 10\nEOF\n")
TOUR = "NAME: t6.tour\nTYPE: TOUR\nDIMENSION: 6\nTOUR_SECTION\n1\n2\n3\n4\n5\n6\n-1\nEOF\n"
TOKENS = st.sampled_from(["", "-1", "0", "7", "1e400", "inf", "nan", "x", "EOF", "DIMENSION: 3",
                          "TOUR_SECTION", "1" * 40, "1e308", "-5.5", ":", "NODE_COORD_SECTION"])


@st.composite
def mutated_text(draw, text):
    toks = text.split("\n")
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(toks) - 1))
        op = draw(st.sampled_from(["replace", "delete", "insert", "word"]))
        if op == "replace":
            toks[i] = draw(TOKENS)
        elif op == "delete" and len(toks) > 1:
            del toks[i]
        elif op == "insert":
            toks.insert(i, draw(TOKENS))
        else:
            words = toks[i].split(" ")
            words[draw(st.integers(0, len(words) - 1))] = draw(TOKENS)
            toks[i] = " ".join(words)
    return "\n".join(toks)


@FUZZ
@given(tsp=mutated_text(TSP), tour=mutated_text(TOUR))
def test_mutated_tsplib_and_tour_files(tsp, tour):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "t.tsp").write_text(tsp)
        (d / "t.tour").write_text(tour)
        code, _, err = _run(["tour", "validate", str(d / "t.tsp"), str(d / "t.tour")])
    _check(code, err, allowed=(0, 1, 2))


@FUZZ
@given(routes=mutated({"routes": [[1, 2, 3], [4, 5, 6]]}))
def test_mutated_routes_files(routes):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "t.tsp").write_text(TSP)
        code, _, err = _run(["tour", "validate", str(d / "t.tsp"), str(_dump(d, "r.json", routes))])
    _check(code, err, allowed=(0, 1, 2))


VALUES = st.sampled_from(["0", "1", "-1", "3", "1e9", "nan", "inf", "-inf", "x", "", "2.5",
                          "1" * 30, "--out", "case1", "2d-a", "--seed"])
COMMANDS = st.sampled_from([
    ["world", "generate", "--kind", "circles2d", "--obstacles", "V", "--seed", "V", "--out", "OUT.json"],
    ["world", "generate", "--peaks", "V", "--threats", "V", "--seed", "V", "--out", "OUT.json"],
    ["world", "case", "V", "--out", "OUT.json"],
    ["tour", "validate", "TSP", "TOUR", "--salesmen", "V", "--optimum", "V"],
    ["tour", "validate", "TSP", "TOUR", "--depot", "V", "--min-size", "V"],
    ["tour", "solve", "TSP", "--evals", "V", "--seed", "V", "--no-plot", "--out", "OUT.tour"],
    ["plan", "function", "--name", "sphere", "--dim", "V", "--evals", "V", "--seed", "V"],
    ["verify", "TOUR", "--speed", "V"],
    ["nosuch", "V"],
])


@FUZZ
@given(cmd=COMMANDS, values=st.lists(VALUES, min_size=6, max_size=6),
       drop=st.integers(0, 12))
def test_random_command_lines(cmd, values, drop):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "t.tsp").write_text(TSP)
        (d / "t.tour").write_text(TOUR)
        it = iter(values)
        argv = []
        for a in cmd:
            a = next(it, "1") if a == "V" else a
            a = a.replace("OUT", str(d / "o")).replace("TSP", str(d / "t.tsp"))
            argv.append(a.replace("TOUR", str(d / "t.tour")))
        if drop < len(argv):
            del argv[drop]
        code, _, err = _run(argv)
        _check(code, err, allowed=(0, 1, 2))
        if code == 2:
            assert not list(d.glob("o*")) and not list(d.rglob("*.tmp"))
