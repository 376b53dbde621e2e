"""The docs stay true to the tree: generated tables of contents are current, relative links
resolve, the index names every page, and no result is kept twice."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from benchmarks.docs_toc import PAGES, TOC_END, TOC_START, toc, with_toc

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
LINK = re.compile(r"\]\(([^)\s]+)\)")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_table_of_contents_is_current(page):
    text = page.read_text()
    assert with_toc(text) == text, (f"{page.name}: run `python -m benchmarks.docs_toc` to "
                                    "update its table of contents")


def test_toc_follows_the_headings_and_trips_when_stale():
    page = (f"# Title\n\n{TOC_START}\n- [old](#old)\n{TOC_END}\n\n## 1. First `code`\n\n"
            "### 1.1 Sub, part\n\n```\n## not a heading\n```\n## Speed\n### Speed\n")
    new = with_toc(page)
    assert new != page
    assert toc(new) == ("- [1. First code](#1-first-code)\n"
                        "  - [1.1 Sub, part](#11-sub-part)\n"
                        "- [Speed](#speed)\n"
                        "  - [Speed](#speed-1)")
    assert with_toc(new) == new
    with pytest.raises(ValueError, match="exactly one"):
        with_toc("## no markers\n")


def _relative_links(path: Path) -> list[str]:
    return [t for t in LINK.findall(path.read_text())
            if not re.match(r"[a-z]+:", t) and not t.startswith("#")]


@pytest.mark.parametrize("path", [ROOT / "README.md", *sorted(DOCS.glob("*.md"))],
                         ids=lambda p: p.name)
def test_relative_links_resolve(path):
    broken = [t for t in _relative_links(path) if not (path.parent / t.split("#")[0]).exists()]
    assert not broken, f"{path.name}: broken links {broken}"


def test_the_index_names_every_page():
    linked = {(DOCS / t).resolve() for t in _relative_links(DOCS / "README.md")}
    pages = {p.resolve() for p in DOCS.glob("*.md") if p.name != "README.md"}
    assert pages <= linked, f"docs/README.md does not name {sorted(p.name for p in pages - linked)}"


def test_no_benchmark_result_is_copied_into_docs():
    results = {p.read_bytes(): p.name for p in (ROOT / "benchmarks" / "results").iterdir()
               if p.is_file()}
    copies = [p.name for p in DOCS.iterdir() if p.is_file() and p.read_bytes() in results]
    assert not copies, f"docs/ holds copies of benchmarks/results/: {copies}; link to them"
