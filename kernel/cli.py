"""What every command layer shares: one-line errors, exit codes, manifests.

Library code raises; only commands turn exceptions into one line on stderr and an
exit code:

* bad input (:class:`~kernel.files.InputError`, an argparse usage error, or an OS
  error on a file the user named): ``ibso: error: <file>: <field>: <what>``, exit 2
  (as argparse does);
* an interruption (Ctrl-C, SIGTERM): ``ibso: error: interrupted``, exit 130 / 143;
  the exception unwinds, so temporary files and scratch folders are removed;
* anything else is a bug in our code: ``ibso: internal error (a bug in ibso): ...``,
  exit 70 (``EX_SOFTWARE``), and the traceback with ``--debug`` anywhere on the
  command line or ``IBSO_DEBUG=1`` in the environment.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import functools
import logging
import math
import os
import platform
import shutil
import signal
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from kernel.files import InputError, atomic_write_json

__all__ = [
    "guarded",
    "write_manifest",
    "fail",
    "setup_logging",
    "ArgumentParser",
    "UsageError",
    "Interrupted",
    "run_folder",
    "count",
    "finite",
    "EXIT_BAD_INPUT",
    "EXIT_BUG",
    "EXIT_INTERRUPTED",
]

EXIT_BAD_INPUT = 2
EXIT_BUG = 70  # sysexits.h EX_SOFTWARE: an internal software error
EXIT_INTERRUPTED = 130  # 128 + SIGINT; SIGTERM gives 128 + 15

# OS errors that say something about the path the user named (or the disk it is on),
# not about our code: one line, exit 2.
_USER_OS_ERRNOS = {
    errno.ENOENT,
    errno.EACCES,
    errno.EPERM,
    errno.EISDIR,
    errno.ENOTDIR,
    errno.EEXIST,
    errno.ENOSPC,
    errno.EROFS,
    errno.ENAMETOOLONG,
    errno.ELOOP,
    errno.EDQUOT,
    errno.ENOTEMPTY,
    errno.EXDEV,
    errno.EFBIG,
}


class UsageError(InputError):
    """A malformed command line (what argparse reports)."""


class Interrupted(KeyboardInterrupt):
    """Raised by the SIGTERM handler: unwinds like Ctrl-C, so cleanups run."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors raise :class:`UsageError` (one line through :func:`guarded`)
    instead of printing the usage block and exiting."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


def count(low: int = 1, high: int | None = None, what: str = "") -> Callable[[str], int]:
    """An argparse type for counts: an integer (``20000``, or written ``2e4``) ``>= low`` and,
    when ``high`` is given, at most that (the resource limit, named in the error)."""

    def parse(text: str) -> int:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not math.isfinite(value) or value != int(value):
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}")
        n = int(value)
        if n < low:
            raise argparse.ArgumentTypeError(f"must be >= {low}, got {text!r}")
        if high is not None and n > high:
            raise argparse.ArgumentTypeError(
                f"{n:,} {what} is above the limit of {high:,} (kernel.limits)".replace("  ", " ")
            )
        return n

    parse.__name__ = "count"
    return parse


def finite(low: float | None = 0.0, high: float | None = None, strict: bool = True) -> Callable[[str], float]:
    """An argparse type for a finite number ``> low`` (``>= low`` unless ``strict``), at most
    ``high``: ``nan`` and ``inf`` are refused."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
        if low is not None and (value <= low if strict else value < low):
            raise argparse.ArgumentTypeError(f"must be {'>' if strict else '>='} {low:g}, got {text!r}")
        if high is not None and value > high:
            raise argparse.ArgumentTypeError(f"{text} is above the limit of {high:g} (kernel.limits)")
        return value

    parse.__name__ = "number"
    return parse


def fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
    print(f"ibso: error: {message}", file=sys.stderr)
    return code


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _os_error_line(exc: OSError) -> str:
    what = exc.strerror or _one_line(exc)
    names = [str(f) for f in (exc.filename, exc.filename2) if f is not None]
    return ": ".join(names + [what.lower() if exc.strerror else what])


def _take_debug(args: tuple) -> tuple[tuple, bool]:
    """Remove ``--debug`` from the argv list (before any ``--``); report whether it was there."""
    debug = os.environ.get("IBSO_DEBUG", "") not in ("", "0")
    if args and isinstance(args[0], (list, tuple)):
        argv = list(args[0])
    elif not args:
        argv = sys.argv[1:]
    else:
        return args, debug
    cut = argv.index("--") if "--" in argv else len(argv)
    if "--debug" in argv[:cut]:
        debug = True
        argv = [a for a in argv[:cut] if a != "--debug"] + argv[cut:]
    return (argv,) + tuple(args[1:]), debug


def _on_sigterm(signum, frame):
    raise Interrupted(signum)


def guarded(main: Callable[..., int]) -> Callable[..., int]:
    """Wrap a command's ``main(argv)``: bad input is one line and exit 2, a bug is a short
    message and exit 70 (traceback with ``--debug``), SIGTERM unwinds and exits 143."""

    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        args, debug = _take_debug(args)
        previous = None
        try:
            previous = signal.signal(signal.SIGTERM, _on_sigterm)
        except ValueError:  # not the main thread: leave signals alone
            pass
        try:
            return main(*args, **kwargs) or 0
        except InputError as exc:
            if debug:
                traceback.print_exc()
            return fail(_one_line(exc))
        except OSError as exc:
            if exc.errno in _USER_OS_ERRNOS or (exc.errno is None and exc.filename):
                if debug:
                    traceback.print_exc()
                return fail(_os_error_line(exc))
            return _bug(exc, debug)
        except KeyboardInterrupt as exc:
            signum = getattr(exc, "signum", signal.SIGINT)
            return fail(
                "interrupted" + (f" ({exc})" if isinstance(exc, Interrupted) else ""), 128 + int(signum)
            )
        except Exception as exc:  # noqa: BLE001 - the last line of defence
            return _bug(exc, debug)
        finally:
            if previous is not None:
                signal.signal(signal.SIGTERM, previous)

    return wrapper


def _bug(exc: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    detail = _one_line(f"{type(exc).__name__}: {exc}")[:300]
    hint = "" if debug else "; rerun with --debug for the traceback"
    print(f"ibso: internal error (a bug in ibso, not in your input): {detail}{hint}", file=sys.stderr)
    return EXIT_BUG


def setup_logging(quiet: bool = False) -> None:
    logging.basicConfig(
        level=logging.WARNING if quiet else logging.INFO, format="%(message)s", stream=sys.stderr
    )


@contextlib.contextmanager
def run_folder(out, command: str, args: dict, scratch: bool = False):
    """The output folder of a long command, marked while it runs.

    ``manifest.json`` says ``"complete": false, "status": "running"`` from the start (so a
    killed run is recognisable); the command's final :func:`write_manifest` says
    ``"complete": true``.  On an interruption (Ctrl-C, SIGTERM) the folder is marked
    ``"status": "interrupted"``; on an error a folder this call created is removed (nothing
    half-written is left), an existing one is marked ``"failed"``.  A ``scratch`` folder (one the
    command made for itself) is removed on an interruption or an error.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out: {out} exists and is not a folder")
    created = scratch or not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    write_manifest(out, command, args, extra={"complete": False, "status": "running"})
    try:
        yield out
    except BaseException as exc:
        interrupted = isinstance(exc, KeyboardInterrupt)
        if scratch or (created and not interrupted):
            shutil.rmtree(out, ignore_errors=True)
        else:
            try:
                write_manifest(
                    out,
                    command,
                    args,
                    extra={"complete": False, "status": "interrupted" if interrupted else "failed"},
                )
            except OSError:  # pragma: no cover - the folder went away
                pass
        raise


def write_manifest(out_dir, command: str, args: dict, seed=None, extra: dict | None = None) -> Path:
    """``out_dir/manifest.json``: the command, its arguments, seed, versions, time, and
    ``"complete": true`` unless ``extra`` says otherwise (see :func:`run_folder`)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("ibso-planner")
    except PackageNotFoundError:  # running from a source tree
        ver = "unknown"
    manifest = {
        "command": command,
        "args": {k: (str(v) if isinstance(v, Path) else v) for k, v in args.items()},
        "seed": seed,
        "version": ver,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    manifest["complete"] = True
    if extra:
        manifest.update(extra)
    return atomic_write_json(Path(out_dir) / "manifest.json", manifest)
