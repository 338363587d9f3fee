"""The command error guard: bad input is one line and exit 2, a bug says it is a bug (exit 70,
traceback only with --debug), argparse errors are one line, SIGTERM unwinds and cleans up."""
from __future__ import annotations

import os
import signal

import pytest

from kernel.cli import EXIT_BUG, guarded
from kernel.files import InputError, atomic_write_text


def _command(exc: BaseException):
    @guarded
    def main(argv=None):
        raise exc
    return main


def _lines(text: str) -> list[str]:
    return text.strip().splitlines()


def test_input_error_is_one_line_exit_2(capsys):
    assert _command(InputError("w.json: peaks[0].h: must be > 0, got -1"))([]) == 2
    assert _lines(capsys.readouterr().err) == ["ibso: error: w.json: peaks[0].h: must be > 0, got -1"]


@pytest.mark.parametrize("exc", [ValueError("math domain error"), KeyError("start"),
                                 ZeroDivisionError("division by zero"), TypeError("bad operand"),
                                 OSError(5, "Input/output error")])
def test_a_bug_is_not_bad_input(exc, capsys):
    # plain ValueError/KeyError from our own code used to be reported as bad input (exit 2)
    assert _command(exc)([]) == EXIT_BUG
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith("ibso: internal error") and "bug" in err[0], err
    assert type(exc).__name__ in err[0] and "--debug" in err[0]


def test_debug_flag_and_env_show_the_traceback(capsys, monkeypatch):
    assert _command(ZeroDivisionError("boom"))(["--debug"]) == EXIT_BUG
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "ZeroDivisionError: boom" in err
    monkeypatch.setenv("IBSO_DEBUG", "1")
    assert _command(ZeroDivisionError("boom"))([]) == EXIT_BUG
    assert "Traceback" in capsys.readouterr().err


def test_debug_flag_is_removed_before_the_command_parses(capsys):
    seen = []

    @guarded
    def main(argv=None):
        seen.append(list(argv))
        return 0

    assert main(["check", "--debug", "w.json", "--", "--debug"]) == 0
    assert seen == [["check", "w.json", "--", "--debug"]]


def test_os_error_on_a_user_path_is_bad_input(tmp_path, capsys):
    missing = tmp_path / "nope" / "w.json"
    exc = FileNotFoundError(2, "No such file or directory", str(missing))
    assert _command(exc)([]) == 2
    err = _lines(capsys.readouterr().err)
    assert len(err) == 1 and err[0].startswith(f"ibso: error: {missing}: ") and "no such file" in err[0]


def test_argparse_errors_are_one_line(capsys):
    from ibso.main import main

    for argv in (["world", "generate", "--out", "x.json"],           # missing --seed
                 ["tour", "solve", "x.tsp", "--out", "t.tour", "--evals", "ten"],
                 ["verify", "plan.json", "--follower", "bicycle"],
                 ["plan", "nosuch"]):
        assert main(argv) == 2, argv
        err = _lines(capsys.readouterr().err)
        assert len(err) == 1 and err[0].startswith("ibso: error: ibso "), (argv, err)
        assert "usage:" not in err[0]


def test_help_still_exits_zero(capsys):
    from ibso.main import main

    with pytest.raises(SystemExit) as exc:
        main(["world", "check", "--help"])
    assert exc.value.code == 0 and "usage:" in capsys.readouterr().out


def test_sigterm_unwinds_and_leaves_no_temporary_file(tmp_path, capsys):
    target = tmp_path / "out.json"

    def write(path):
        path.write_text("half")
        os.kill(os.getpid(), signal.SIGTERM)  # delivered before the rename
        path.write_text("never")

    @guarded
    def main(argv=None):
        from kernel.files import atomic_write

        atomic_write(target, write)
        return 0

    before = signal.getsignal(signal.SIGTERM)
    assert main([]) == 128 + signal.SIGTERM
    assert "interrupted" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []          # no out.json, no .out.json.*.tmp
    assert signal.getsignal(signal.SIGTERM) is before  # the handler is restored
    atomic_write_text(target, "ok")                 # and writing works again afterwards
    assert target.read_text() == "ok"


def test_library_bad_input_raises_are_input_errors():
    """The audited library raises reach the user as bad input, not as a bug."""
    from planner.core.termination import Termination
    from planner.optimizers.registry import get
    from sim.followers import make_follower
    from worlds.cases import case

    for call in (lambda: Termination(max_evals=0), lambda: get("nope"), lambda: case("case9"),
                 lambda: make_follower("pointmass", radius_m=-1.0)):
        with pytest.raises(InputError):
            call()
    with pytest.raises(KeyError):  # unknown names stay KeyErrors for callers that look up
        get("nope")
