"""Import pybullet without its ``pybullet build time: ...`` banner on stderr (C-level, fd 2),
so that ``--quiet`` commands are quiet.  Everything in ``sim`` imports ``pb`` from here."""

from __future__ import annotations

import os
import sys


def _quiet_import():
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):  # no usable fd 2: import normally
        import pybullet

        return pybullet
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        import pybullet
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)
    return pybullet


pb = _quiet_import()

__all__ = ["pb"]
