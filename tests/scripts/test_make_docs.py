"""Docs result tables are generated from results/: a stale or hand-edited table fails here."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def make_docs():
    spec = importlib.util.spec_from_file_location("make_docs", REPO / "scripts" / "make_docs.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_docs"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("page", sorted((REPO / "docs").glob("*.md")), ids=lambda p: p.name)
def test_docs_tables_match_their_results_files(make_docs, page):
    text, problems = make_docs.render(page)
    assert not problems
    assert text == page.read_text(encoding="utf-8"), (
        f"{page.name}: a result table differs from its results file; run python scripts/make_docs.py")


def test_render_replaces_a_stale_table_and_reports_a_missing_source(make_docs, tmp_path, monkeypatch):
    monkeypatch.setattr(make_docs, "REPO", tmp_path)
    (tmp_path / "r.md").write_text("# Top\n\n## Speed\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\n"
                                   "| c |\n|---|\n| 3 |\n")
    page = tmp_path / "p.md"
    page.write_text("intro\n<!-- results: r.md | Speed | 2 -->\n| c |\n|---|\n| 9 |\n"
                    "<!-- /results -->\nafter\n")
    text, problems = make_docs.render(page)
    assert not problems
    assert text == "intro\n<!-- results: r.md | Speed | 2 -->\n| c |\n|---|\n| 3 |\n<!-- /results -->\nafter\n"
    page.write_text("<!-- results: r.md | Nowhere | 1 -->\n| x |\n<!-- /results -->\n")
    text, problems = make_docs.render(page)
    assert len(problems) == 1 and "Nowhere" in problems[0]
    assert text == page.read_text()  # a block whose source is missing is kept as it was
