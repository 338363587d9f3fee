"""What every command layer shares: one-line errors, non-zero exits, manifests.

Library code raises; only commands turn exceptions into ``ibso: error: ...`` on
stderr and an exit code (2 for bad input, as argparse does).
"""
from __future__ import annotations

import functools
import json
import logging
import platform
import sys
import time
from pathlib import Path
from typing import Callable

from kernel.files import InputError, atomic_write_json

__all__ = ["guarded", "write_manifest", "fail", "setup_logging"]

EXIT_BAD_INPUT = 2


def fail(message: str, code: int = EXIT_BAD_INPUT) -> int:
    print(f"ibso: error: {message}", file=sys.stderr)
    return code


def guarded(main: Callable[..., int]) -> Callable[..., int]:
    """Wrap a command's ``main(argv)``: expected errors become one line and exit 2."""
    @functools.wraps(main)
    def wrapper(*args, **kwargs):
        try:
            return main(*args, **kwargs) or 0
        except (InputError, ValueError, KeyError, FileNotFoundError, IsADirectoryError,
                NotADirectoryError, PermissionError, json.JSONDecodeError) as exc:
            msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
            return fail(" ".join(str(msg).split()))
        except KeyboardInterrupt:
            return fail("interrupted", 130)
    return wrapper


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
