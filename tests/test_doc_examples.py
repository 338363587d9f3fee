"""The Python examples, source paths and links in README.md and docs/*.md name things that exist.

Code moves (the house issue moved ``planner.path3d`` to ``planner.paths.path3d``); an example that
still imports the old name fails here instead of failing a reader.  Only the import lines run:
the examples' other lines use placeholders (``world``, ``pts``) and write files.
"""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
_BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def _imports(page: Path) -> list[tuple[str, str | None]]:
    """``(module, name)`` for every import line of every Python block (name None: a module)."""
    found: list[tuple[str, str | None]] = []
    for block in _BLOCK.findall(page.read_text(encoding="utf-8")):
        lines = [ln for ln in block.splitlines() if re.match(r"\s*(import|from)\s", ln)]
        for node in ast.walk(ast.parse("\n".join(ln.strip() for ln in lines))):
            if isinstance(node, ast.Import):
                found += [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                found += [(node.module, a.name) for a in node.names]
    return found


def test_the_pages_have_examples():
    assert sum(len(_imports(p)) for p in PAGES) >= 10


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_example_import_resolves(page):
    missing = []
    for module, name in _imports(page):
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:
            missing.append(f"import {module}: {exc}")
            continue
        if name is not None and not hasattr(mod, name):
            try:
                importlib.import_module(f"{module}.{name}")
            except ImportError:
                missing.append(f"from {module} import {name}")
    assert not missing, f"{page.name}: " + "; ".join(missing)


_SOURCE_PATH = re.compile(r"`((?:kernel|worlds|planner|sim|ibso|scripts|tests)/[\w/]+\.py)`")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_source_file_a_page_names_exists(page):
    named = set(_SOURCE_PATH.findall(page.read_text(encoding="utf-8")))
    assert not [f for f in sorted(named) if not (ROOT / f).is_file()], page.name


_LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_relative_link_of_a_page_resolves(page):
    links = [u.split("#")[0] for u in _LINK.findall(page.read_text(encoding="utf-8"))]
    local = [u for u in links if u and not re.match(r"[a-z]+:", u)]
    assert not [u for u in local if not (page.parent / u).exists()], page.name
