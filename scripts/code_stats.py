"""Size of the house: lines per package, the largest files and functions, import cycles.

    python scripts/code_stats.py [--rev REV] [--out results/code/stats.md]

Reads the tracked ``*.py`` files of the working tree (or of git revision ``REV``), counts
non-blank lines, measures every function with ``ast`` and looks for cycles in the graph of
imports between our own modules (module-level and function-level imports alike).
"""
from __future__ import annotations

import argparse
import ast
import importlib.util
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
PACKAGES = ("kernel", "worlds", "planner", "sim", "ibso")


def sources(rev: str | None) -> dict[str, str]:
    """``{path: text}`` of the library's tracked Python files."""
    names = subprocess.check_output(["git", "ls-files", "--", *[f"{p}/*.py" for p in PACKAGES]]
                                    if rev is None else
                                    ["git", "ls-tree", "-r", "--name-only", rev, "--", *PACKAGES],
                                    cwd=REPO, text=True).split()
    names = [n for n in names if n.endswith(".py")]
    if rev is None:
        return {n: (REPO / n).read_text(encoding="utf-8") for n in names if (REPO / n).exists()}
    return {n: subprocess.check_output(["git", "show", f"{rev}:{n}"], cwd=REPO, text=True)
            for n in names}


def module_name(path: str) -> str:
    parts = path[:-3].split("/")
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(tree: ast.AST, mod: str, is_pkg: bool, known: set[str]) -> set[str]:
    """Our modules that ``mod`` imports; ``from pkg import sub`` depends on ``pkg.sub`` only."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = mod.split(".") if is_pkg else mod.split(".")[:-1]
            if node.level:
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            subs = {f"{target}.{a.name}" for a in node.names} & known
            out.update(subs)
            if len(subs) < len(node.names):
                out.add(target)
    return out


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The cycle finder of ``tests/test_import_cycles.py`` (one Tarjan for the test and this report)."""
    spec = importlib.util.spec_from_file_location("test_import_cycles",
                                                  REPO / "tests" / "test_import_cycles.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.cycles(graph)


def stats(files: dict[str, str]) -> dict:
    per_pkg: dict[str, int] = defaultdict(int)
    funcs, file_lines, graph = [], [], {}
    mods = {module_name(p): p for p in files}
    for path, text in files.items():
        n = sum(1 for ln in text.splitlines() if ln.strip())
        per_pkg[path.split("/")[0]] += n
        file_lines.append((n, path))
        tree = ast.parse(text)
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                funcs.append((node.end_lineno - node.lineno + 1, f"{path}:{node.lineno} {node.name}"))
        mod = module_name(path)
        # a module depends on its parent packages' __init__ only through explicit imports
        graph[mod] = {t for t in imports_of(tree, mod, path.endswith("__init__.py"), set(mods))
                      if t in mods and t != mod}
    return {"per_pkg": dict(per_pkg), "files": sorted(file_lines, reverse=True),
            "funcs": sorted(funcs, reverse=True), "cycles": cycles(graph)}


def report(s: dict, title: str) -> str:
    total = sum(s["per_pkg"].values())
    lines = [f"## {title}", "", "| package | lines (non-blank) | share |", "|---|---|---|"]
    lines += [f"| {p} | {n} | {100 * n / total:.0f} % |" for p, n in sorted(s["per_pkg"].items())]
    lines += ["", "| largest files | lines |", "|---|---|"]
    lines += [f"| {p} | {n} |" for n, p in s["files"][:8]]
    lines += ["", "| largest functions | lines |", "|---|---|"]
    lines += [f"| {f} | {n} |" for n, f in s["funcs"][:8]]
    over = sum(1 for n, _ in s["funcs"] if n > 80)
    lines += ["", f"Functions over 80 lines: {over}. Import cycles: {len(s['cycles'])}"
              + ("".join(f"\n- {' <-> '.join(c)}" for c in s["cycles"]))]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rev", action="append", default=[],
                    help="git revision to measure as well (repeatable); the working tree always")
    ap.add_argument("--out", type=Path, help="write the markdown here (default: stdout)")
    args = ap.parse_args(argv)
    parts = ["# Code size and structure\n"]
    for rev in args.rev:
        parts.append(report(stats(sources(rev)), f"at {rev}"))
    parts.append(report(stats(sources(None)), "working tree"))
    text = "\n".join(parts)
    if args.out:
        from kernel.files import atomic_write_text
        atomic_write_text(args.out, text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
