"""``ibso GROUP ...``: dispatch to the command layer of the package that owns the group.

Each group's code lives in its own layer (``worlds.cli``, ``planner.commands.plan``,
``planner.commands.tour``, ``sim.cli``); this module only routes, importing the
group lazily so that ``ibso world`` never loads PyBullet.
"""

from __future__ import annotations

import importlib
import sys

GROUPS = {
    "plan": ("planner.commands.plan", "main", "plan: optimize a function, a 2D or a 3D path"),
    "world": ("worlds.cli", "main", "world: built-in cases, generate, show, export, check"),
    "tour": ("planner.commands.tour", "main", "tour: TSP/MTSP solve and validate"),
    "verify": ("sim.cli", "verify_main", "verify: fly a plan in PyBullet and check clearance"),
    "run": ("sim.cli", "run_main", "run: plan with IBSO, then verify in simulation"),
    "mission": ("ibso.mission", "main", "mission: plan, generate and verify fleet missions"),
}

USAGE = (
    "usage: ibso {"
    + ",".join(GROUPS)
    + "} ...\n\n"
    + "\n".join(f"  {name:<8} {doc.split(': ', 1)[1]}" for name, (_, _, doc) in GROUPS.items())
)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in {"-h", "--help"}:
        print(USAGE)
        return 0 if argv else 2
    if argv[0] == "--version":
        from planner import __version__

        print(f"ibso {__version__}")
        return 0
    group = argv[0]
    if group not in GROUPS:
        print(f"ibso: error: unknown command {group!r}; choose from {', '.join(GROUPS)}", file=sys.stderr)
        return 2
    module, func, _ = GROUPS[group]
    entry = getattr(importlib.import_module(module), func)
    return int(entry(argv[1:]) or 0)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
