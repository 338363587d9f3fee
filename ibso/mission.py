"""``ibso mission SUBCOMMAND``: route to the layer that owns each mission command.

``plan`` and ``generate`` are planner commands (:mod:`planner.commands.mission`), ``verify`` flies
a plan in the simulator (:mod:`sim.cli`); each is imported only when called.
"""

from __future__ import annotations

import importlib
import sys

SUBCOMMANDS = {
    "plan": ("planner.commands.mission", "plan_main", "plan a mission: routes, legs, take-offs"),
    "generate": ("planner.commands.mission", "generate_main", "write a random valid mission"),
    "verify": ("sim.cli", "mission_verify_main", "fly a planned mission in PyBullet"),
}
USAGE = (
    "usage: ibso mission {"
    + ",".join(SUBCOMMANDS)
    + "} ...\n\n"
    + "\n".join(f"  {name:<9} {doc}" for name, (_, _, doc) in SUBCOMMANDS.items())
)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in {"-h", "--help"}:
        print(USAGE)
        return 0 if argv else 2
    if argv[0] not in SUBCOMMANDS:
        print(
            f"ibso mission: error: unknown subcommand {argv[0]!r}; choose from {', '.join(SUBCOMMANDS)}",
            file=sys.stderr,
        )
        return 2
    module, func, _ = SUBCOMMANDS[argv[0]]
    return int(getattr(importlib.import_module(module), func)(argv[1:]) or 0)
