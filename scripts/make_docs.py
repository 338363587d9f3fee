"""Regenerate the result tables in docs/ from the files under results/.

A table in a docs page is never pasted by hand: it stands between two markers that name the
results file, the section heading in it and the table's position in that section::

    <!-- results: results/sim/bench_sim.md | Tracking error (2 m mesh) | 1 -->
    | follower | speed (m/s) | ...
    <!-- /results -->

``python scripts/make_docs.py`` rewrites every marked block from its source (atomically);
``--check`` changes nothing and exits 1 naming each stale block (CI runs it), so a number is
written in one place: the results file its benchmark script wrote.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from kernel.files import atomic_write_text  # noqa: E402

MARKER = re.compile(r"^<!-- results: (?P<file>[^|]+?) \| (?P<head>.*?) \| (?P<n>\d+) -->$")
END = "<!-- /results -->"


def tables_under(md_text: str, heading: str) -> list[list[str]]:
    """The markdown tables (lists of lines) of the section titled ``heading`` ('' = the whole file)."""
    lines = md_text.splitlines()
    if heading:
        starts = [i for i, ln in enumerate(lines)
                  if ln.startswith("#") and ln.lstrip("#").strip() == heading]
        if not starts:
            raise KeyError(f"no section {heading!r}")
        level = len(lines[starts[0]]) - len(lines[starts[0]].lstrip("#"))
        body = []
        for ln in lines[starts[0] + 1:]:
            if ln.startswith("#") and len(ln) - len(ln.lstrip("#")) <= level:
                break
            body.append(ln)
        lines = body
    tables, cur = [], []
    for ln in lines + [""]:
        if ln.startswith("|"):
            cur.append(ln)
        elif cur:
            tables.append(cur)
            cur = []
    return tables


def render(page: Path) -> tuple[str, list[str]]:
    """The page with every marked block regenerated, and the problems found."""
    out, problems, src_lines = [], [], page.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(src_lines):
        line = src_lines[i]
        out.append(line)
        m = MARKER.match(line)
        i += 1
        if not m:
            continue
        j = i
        while j < len(src_lines) and src_lines[j] != END:
            j += 1
        if j == len(src_lines):
            problems.append(f"{page}:{i}: results marker without {END}")
            continue
        source = REPO / m["file"]
        try:
            table = tables_under(source.read_text(encoding="utf-8"), m["head"])[int(m["n"]) - 1]
        except (OSError, KeyError, IndexError) as exc:
            problems.append(f"{page}:{i}: {m['file']}: {m['head']!r} table {m['n']}: not found ({exc})")
            table = src_lines[i:j]
        out.extend(table)
        out.append(END)
        i = j + 1
    return "\n".join(out) + "\n", problems


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="change nothing; exit 1 if a table is stale")
    ap.add_argument("pages", nargs="*", type=Path, help="default: docs/*.md")
    args = ap.parse_args(argv)
    pages = args.pages or sorted((REPO / "docs").glob("*.md"))
    bad = 0
    for page in pages:
        text, problems = render(page)
        for p in problems:
            print(f"make_docs: error: {p}", file=sys.stderr)
        bad += len(problems)
        if text != page.read_text(encoding="utf-8"):
            if args.check:
                print(f"make_docs: {page}: result tables are stale; run python scripts/make_docs.py",
                      file=sys.stderr)
                bad += 1
            else:
                atomic_write_text(page, text)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
