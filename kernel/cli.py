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
import errno
import functools
import logging
import os
import platform
import signal
import sys
import time
import traceback
from pathlib import Path
from typing import Callable

from kernel.files import InputError, atomic_write_json

__all__ = ["guarded", "write_manifest", "fail", "setup_logging", "ArgumentParser", "UsageError",
           "Interrupted", "EXIT_BAD_INPUT", "EXIT_BUG", "EXIT_INTERRUPTED"]

EXIT_BAD_INPUT = 2
EXIT_BUG = 70  # sysexits.h EX_SOFTWARE: an internal software error
EXIT_INTERRUPTED = 130  # 128 + SIGINT; SIGTERM gives 128 + 15

# OS errors that say something about the path the user named (or the disk it is on),
# not about our code: one line, exit 2.
_USER_OS_ERRNOS = {errno.ENOENT, errno.EACCES, errno.EPERM, errno.EISDIR, errno.ENOTDIR,
                   errno.EEXIST, errno.ENOSPC, errno.EROFS, errno.ENAMETOOLONG, errno.ELOOP,
                   errno.EDQUOT, errno.ENOTEMPTY, errno.EXDEV, errno.EFBIG}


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

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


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
            return fail("interrupted" + (f" ({exc})" if isinstance(exc, Interrupted) else ""),
                        128 + int(signum))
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
    print(f"ibso: internal error (a bug in ibso, not in your input): {detail}{hint}",
          file=sys.stderr)
    return EXIT_BUG


def setup_logging(quiet: bool = False) -> None:
    logging.basicConfig(level=logging.WARNING if quiet else logging.INFO,
                        format="%(message)s", stream=sys.stderr)


def write_manifest(out_dir, command: str, args: dict, seed=None, extra: dict | None = None) -> Path:
    """``out_dir/manifest.json``: the command, its arguments, seed, versions, time."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        ver = version("ibso-planner")
    except PackageNotFoundError:  # running from a source tree
        ver = "unknown"
    manifest = {"command": command, "args": {k: (str(v) if isinstance(v, Path) else v)
                                              for k, v in args.items()},
                "seed": seed, "version": ver, "python": platform.python_version(),
                "platform": platform.platform(),
                "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if extra:
        manifest.update(extra)
    return atomic_write_json(Path(out_dir) / "manifest.json", manifest)
