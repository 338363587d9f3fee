"""Atomic file output shared by every layer: write to a temporary file, then rename.

Nothing half-written is ever left at the destination: a failure while writing
removes the temporary file and leaves any previous file untouched.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = [
    "atomic_write",
    "atomic_write_text",
    "atomic_write_json",
    "read_json",
    "loads_json",
    "InputError",
    "UnknownNameError",
]


class InputError(ValueError):
    """Bad user input (a file, a field, an argument); the message names it."""


class UnknownNameError(InputError, KeyError):
    """A name that is not in a registry (optimizer, function, ...): bad input, and still a
    ``KeyError`` for callers that look names up."""

    __str__ = BaseException.__str__  # the message, not KeyError's repr of it


def atomic_write(path, write: Callable[[Path], object]) -> Path:
    """Call ``write(tmp_path)`` then rename the temporary file onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:  # mkstemp makes the file 0600: give it the user's umask, as open() would
        os.fchmod(fd, 0o666 & ~_umask())
    finally:
        os.close(fd)
    tmp = Path(tmp_name)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0o022)  # read it (the only portable way), then put it back
    os.umask(mask)
    return mask


def atomic_write_text(path, text: str) -> Path:
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))


def _jsonable(obj: Any):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if hasattr(obj, "tolist"):  # numpy arrays and scalars
        return _jsonable(obj.tolist())
    return obj


def atomic_write_json(path, obj: Any, indent: int | None = 1) -> Path:
    """Write JSON atomically; non-finite floats become ``null``, numpy becomes lists."""
    return atomic_write_text(path, json.dumps(_jsonable(obj), indent=indent, allow_nan=False) + "\n")


def read_json(path, what: str = "file"):
    """Parse a JSON file; a missing, unreadable, non-UTF-8 or malformed file raises
    :class:`InputError` with one line naming the file (and the line and column for bad JSON).
    ``what`` names the expected content in the messages ("world file", "plan", ...)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: cannot read the {what}: no such file") from None
    except IsADirectoryError:
        raise InputError(f"{path}: is a directory, expected a {what}") from None
    except UnicodeDecodeError as exc:
        raise InputError(f"{path}: not UTF-8 text ({exc.reason})") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot read the {what} ({exc.strerror or exc})") from None
    return loads_json(text, path)


def loads_json(text: str, source="input"):
    """``json.loads`` whose failures (malformed, nested too deeply for the parser) raise
    :class:`InputError` naming ``source``."""
    path = source
    try:
        return json.loads(text)  # NaN/Infinity parse as floats; validation names their field
    except RecursionError:
        raise InputError(f"{path}: JSON nested too deeply to read") from None
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: line {exc.lineno} column {exc.colno}: invalid JSON: {exc.msg}") from None
