"""The docs' cross-references hold: every "sec. N" names a section that exists in the doc it
refers to, every relative link reaches a file (and its heading, if it names one), and no doc and
no code comment, docstring or message points a reader at an issue number or at a file outside
the repository (a reader of the checkout has neither).

What is read:
- docs/*.md and README.md, whole (a bare "sec. N" in a doc refers to that doc);
- the comments and string literals (docstrings, help texts, messages) of the .py files under
  model/, cad/, molds/ and dasper/ (a reference there counts when it names its doc:
  "docs/model.md sec. 7", "model.md (sec. 7)", "docs/model.md sec. 4, 6 and 8.3").

A section exists when a heading of the doc starts with its number ("## 7. ...", "### 7.2 ...").
Each check has a synthetic text that must trip it (the `*_trips` tests).
"""

from __future__ import annotations

import io
import os
import re
import tokenize
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from benchmarks.docs_toc import anchor, headings

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
DOC_FILES = [ROOT / "README.md", *sorted(DOCS.glob("*.md"))]
CODE_DIRS = ("model", "cad", "molds", "dasper")


def _code_files() -> list[Path]:
    """Every .py file of the code folders, once (os.walk does not follow dasper/'s links to
    model/, cad/ and molds/)."""
    out = []
    for top in CODE_DIRS:
        for folder, dirs, files in os.walk(ROOT / top):
            dirs[:] = sorted(d for d in dirs if not d.startswith((".", "__")))
            out += [Path(folder) / f for f in sorted(files) if f.endswith(".py")]
    return out


CODE_FILES = _code_files()


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


# ---------------------------------------------------------------------------------------------
# what a text says: its numbered sections, its section references, its links

#: a heading's section number: "7." or "7.2" at the start of its title
SECTION_NUMBER = re.compile(r"(\d+(?:\.\d+)*)\.?(?=\s)")
_NUM = r"\d+(?:\.\d+)?"
_ONE = rf"{_NUM}(?:\s*-\s*{_NUM})?"  # a number or a range "6-8"
_WORD = r"(?:secs?\.|sections?\b)"
#: a doc's name as a reference gives it: "docs/model.md", "model.md", a link's "(docs/model.md)"
_DOC = r"(?<![\w/.-])((?:\.\./)?(?:docs/)?[\w-]+\.md)"
SECTION_REF = re.compile(
    rf"(?:{_DOC}\)?,?\s*\(?\s*)?\b{_WORD}\s*"
    rf"({_ONE}(?:(?:\s*,\s*|\s+and\s+|\s*&\s*)(?:{_WORD}\s*)?{_ONE})*)",
    re.IGNORECASE)
LINK = re.compile(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
ISSUE = re.compile(r"\bissues?\s*#?\s*\d+", re.IGNORECASE)
#: "#12" meant as an issue (not an anchor "(#12-...)", not a colour "#555" in code)
HASH_ISSUE = re.compile(r"(?<![(\w/&#])#\d+(?![\w-])")
OUTSIDE = re.compile(r"\.\./shared|\b(?:fabrication|quad-helix|das-per-paper)\.md", re.IGNORECASE)


def numbered_sections(markdown: str) -> set[str]:
    """The section numbers of a page's headings ("7", "7.2")."""
    out = set()
    for _level, title in headings(markdown):
        m = SECTION_NUMBER.match(title)
        if m:
            out.add(m.group(1))
    return out


def heading_anchors(markdown: str) -> set[str]:
    """The anchors GitHub gives a page's headings (the table of contents' rule)."""
    seen: dict[str, int] = {}
    return {anchor(title, seen) for _level, title in headings(markdown)}


def _numbers(listing: str) -> list[str]:
    """Every section a reference's list names: "4, 6 and 8.3" -> 4, 6, 8.3; "6-8" -> 6, 7, 8."""
    out = []
    for a, b in re.findall(rf"({_NUM})(?:\s*-\s*({_NUM}))?", listing):
        if b and "." not in a and "." not in b and int(a) < int(b):
            out += [str(k) for k in range(int(a), int(b) + 1)]
        else:
            out += [a] + ([b] if b else [])
    return out


def section_refs(text: str) -> Iterator[tuple[int, str | None, str, str]]:
    """(offset, the doc named or None, the section number, the matched text) of every section
    reference in `text`."""
    for m in SECTION_REF.finditer(text):
        for n in _numbers(m.group(2)):
            yield m.start(), m.group(1), n, " ".join(m.group(0).split())


def _line(text: str, offset: int) -> int:
    return text.count("\n", 0, offset) + 1


def doc_path(name: str, where: Path) -> Path:
    """The file a doc name in `where` means: relative to `where`'s folder, else under docs/."""
    for base in (where.parent, DOCS, ROOT):
        p = (base / name).resolve()
        if p.exists():
            return p
    return (where.parent / name).resolve()


def _sections_on_disk(path: Path) -> set[str] | None:
    return numbered_sections(path.read_text()) if path.is_file() else None


def _line_of(text: str) -> Callable[[int], int]:
    return text.line_at if isinstance(text, Prose) else lambda offset: _line(text, offset)


def section_problems(text: str, where: Path, bare_is_self: bool,
                     sections_of: Callable[[Path], set[str] | None] = _sections_on_disk
                     ) -> list[str]:
    """Every reference in `text` (read from `where`) to a section its doc lacks. A bare
    "sec. N" refers to `where` itself when `bare_is_self` (a doc), and is not checked
    otherwise (code: a bare number may be a book's or the paper's section)."""
    out = []
    for offset, name, number, said in section_refs(text):
        if name is None and not bare_is_self:
            continue
        doc = where.resolve() if name is None else doc_path(name, where)
        have = sections_of(doc)
        line = _line_of(text)(offset)
        shown = doc.relative_to(ROOT).as_posix() if doc.is_relative_to(ROOT) else str(doc)
        if have is None:
            out.append(f"{rel_or(where)}:{line}: {said!r}: {shown} does not exist")
        elif number not in have:
            out.append(f"{rel_or(where)}:{line}: {said!r}: {shown} has no section {number}")
    return out


def rel_or(path: Path) -> str:
    return rel(path) if path.resolve().is_relative_to(ROOT) else str(path)


def _without_fences(markdown: str) -> str:
    """`markdown` with the lines of fenced code blocks blanked (line numbers kept)."""
    out, fenced = [], False
    for line in markdown.splitlines():
        if line.lstrip().startswith("```"):
            fenced = not fenced
            out.append("")
            continue
        out.append("" if fenced else line)
    return "\n".join(out)


def link_problems(markdown: str, where: Path,
                  read: Callable[[Path], str | None] = lambda p: p.read_text()
                  if p.is_file() else None) -> list[str]:
    """Every relative link of `markdown` (read from `where`) whose file is missing, lies outside
    the repository, or whose anchor names no heading of its page."""
    out = []
    text = _without_fences(markdown)
    for m in LINK.finditer(text):
        target = m.group(1)
        if re.match(r"[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):
            continue  # https:, mailto:
        line = _line(text, m.start())
        file, _, frag = target.partition("#")
        path = (where.parent / file).resolve() if file else where.resolve()
        if not path.is_relative_to(ROOT):
            out.append(f"{rel_or(where)}:{line}: {target}: outside the repository")
            continue
        page = read(path) if path.suffix == ".md" else None
        if page is None and not path.exists():
            out.append(f"{rel_or(where)}:{line}: {target}: no such file")
        elif frag and page is not None and frag not in heading_anchors(page):
            out.append(f"{rel_or(where)}:{line}: {target}: no heading with anchor #{frag}")
    return out


def pointer_problems(text: str, where: str, hashes: bool = False) -> list[str]:
    """Every issue number and every path outside the repository in `text`; with `hashes`, a
    bare "#12" too (docs: a number after a hash is an issue there)."""
    out = []
    patterns = [ISSUE, OUTSIDE] + ([HASH_ISSUE] if hashes else [])
    for pattern in patterns:
        for m in pattern.finditer(text):
            line = _line_of(text)(m.start())
            out.append(f"{where}:{line}: {m.group(0)!r}")
    return sorted(out, key=lambda s: (s.split(":")[0], int(s.split(":")[1])))


# ---------------------------------------------------------------------------------------------
# the prose of a .py file: its comments and its string literals


def _inner(token: str) -> str:
    """A string literal's text between its quotes (prefix and quotes dropped; escapes kept)."""
    m = re.match(r"(?is)^[a-z]*('''|\"\"\"|'|\")(.*)\1$", token)
    return m.group(2) if m else token


class Prose(str):
    """A run of comment lines or adjacent string literals, joined, that knows the source line
    of each of its characters."""

    starts: list[tuple[int, int]]  # (offset in the run, source line) of each piece

    def __new__(cls, pieces: list[tuple[int, str]], sep: str) -> Prose:
        self = super().__new__(cls, sep.join(text for _, text in pieces))
        self.starts = []
        offset = 0
        for line, text in pieces:
            self.starts.append((offset, line))
            offset += len(text) + len(sep)
        return self

    def line_at(self, offset: int) -> int:
        start, line = max((s for s in self.starts if s[0] <= offset), default=(0, 1))
        return line + self.count("\n", start, offset)


def prose(source: str) -> list[Prose]:
    """Every run of comment lines (the '#' and '#:' dropped, the lines joined) and every run of
    adjacent string literals (joined) in `source`."""
    out: list[Prose] = []
    comments: list[tuple[int, str]] = []
    strings: list[tuple[int, str]] = []

    def flush() -> None:
        if comments:
            out.append(Prose(comments, "\n"))
            comments.clear()
        if strings:
            out.append(Prose(strings, ""))
            strings.clear()

    string_kinds = {tokenize.STRING} | ({tokenize.FSTRING_MIDDLE}  # type: ignore[attr-defined]
                                        if hasattr(tokenize, "FSTRING_MIDDLE") else set())
    skip = {tokenize.NL, tokenize.INDENT, tokenize.DEDENT}
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            if strings:
                flush()
            if comments and tok.start[0] != comments[-1][0] + 1:
                flush()
            comments.append((tok.start[0], re.sub(r"^#+:?\s?", "", tok.string)))
        elif tok.type in string_kinds:
            if comments:
                flush()
            text = tok.string if tok.type != tokenize.STRING else _inner(tok.string)
            strings.append((tok.start[0], text))
        elif tok.type in skip or (tok.type == tokenize.OP and tok.string in "()" and strings):
            continue
        elif strings or comments:
            if tok.type == tokenize.NEWLINE and comments and not strings:
                continue
            flush()
    flush()
    return out


def code_section_problems(path: Path, **kw) -> list[str]:
    out = []
    for text in prose(path.read_text()):
        out += section_problems(text, path, bare_is_self=False, **kw)
    return out


def code_pointer_problems(path: Path) -> list[str]:
    out = []
    for text in prose(path.read_text()):
        out += pointer_problems(text, rel(path))
    return out


# ---------------------------------------------------------------------------------------------
# the checks on the checkout

#: code files that still name a section the docs no longer have, each with what it names (a
#: strict xfail: once fixed, the test passes and the entry must go). Empty: keep it so
STALE_SECTION_REFS: dict[str, str] = {}
#: code files whose comments or strings still name an issue number or a path outside the
#: repository (same rule: remove the file when it is fixed)
STALE_POINTERS: dict[str, str] = {}
#: docs generated from code that still carries a stale pointer (fix the code, regenerate)
STALE_GENERATED_DOCS: dict[str, str] = {}


def _marked(files: list[Path], stale: dict[str, str]) -> list:
    return [pytest.param(p, id=rel(p), marks=pytest.mark.xfail(strict=True, reason=stale[rel(p)]))
            if rel(p) in stale else pytest.param(p, id=rel(p)) for p in files]


@pytest.mark.parametrize("path", DOC_FILES, ids=rel)
def test_section_references_in_docs_exist(path):
    problems = section_problems(path.read_text(), path, bare_is_self=True)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", _marked(CODE_FILES, STALE_SECTION_REFS))
def test_section_references_in_code_exist(path):
    problems = code_section_problems(path)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", DOC_FILES, ids=rel)
def test_relative_links_reach_a_file_and_heading(path):
    problems = link_problems(path.read_text(), path)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", _marked(DOC_FILES, STALE_GENERATED_DOCS))
def test_docs_name_no_issue_and_no_path_outside_the_repository(path):
    problems = pointer_problems(path.read_text(), rel(path), hashes=True)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("path", _marked(CODE_FILES, STALE_POINTERS))
def test_code_names_no_issue_and_no_path_outside_the_repository(path):
    problems = code_pointer_problems(path)
    assert not problems, "\n".join(problems)


def test_the_code_files_are_found_once():
    names = [rel(p) for p in CODE_FILES]
    assert len(names) == len(set(names))
    assert "model/balance.py" in names and "dasper/cli/cmd_model.py" in names
    assert not any(n.startswith(("dasper/model/", "dasper/cad/", "dasper/molds/")) for n in names)


# ---------------------------------------------------------------------------------------------
# each check trips on a text made to trip it

PAGE = """# A page

## 1. First

### 1.1 Sub, part

```
## 9. not a heading
```

## 2. Second
"""


def _fake_sections(docs: dict[str, str]) -> Callable[[Path], set[str] | None]:
    def sections_of(path: Path) -> set[str] | None:
        text = docs.get(path.name)
        return None if text is None else numbered_sections(text)

    return sections_of


def test_numbered_sections_skip_fenced_code():
    assert numbered_sections(PAGE) == {"1", "1.1", "2"}


def test_section_references_are_parsed_with_their_doc_and_every_number():
    text = ("docs/model.md sec. 4, 6 and 8.3; model.md (sec. 2)'s table; "
            "[docs/model.md](docs/model.md) sec. 9; sec. 6-8; docs/model.md, sec. 6, sec. 8.3. "
            "sections 3, 5.7 and Sec. III")
    got = [(doc, n) for _, doc, n, _ in section_refs(text)]
    assert got == [("docs/model.md", "4"), ("docs/model.md", "6"), ("docs/model.md", "8.3"),
                   ("model.md", "2"), ("docs/model.md", "9"), (None, "6"), (None, "7"),
                   (None, "8"), ("docs/model.md", "6"), ("docs/model.md", "8.3"),
                   (None, "3"), (None, "5.7")]


def test_a_missing_section_trips_in_a_doc_and_in_code():
    sections_of = _fake_sections({"page.md": PAGE, "model.md": PAGE})
    page = DOCS / "page.md"
    ok = "See sec. 1.1 and sec. 2, docs/model.md sec. 1 and (sec. 1.1)."
    assert section_problems(ok, page, True, sections_of) == []
    bad = "See sec. 1.2, then docs/model.md sec. 9 and sec. 1-3; no_such.md sec. 1."
    problems = section_problems(bad, page, True, sections_of)
    assert len(problems) == 4 and "has no section 1.2" in problems[0]
    assert "docs/model.md has no section 9" in problems[1]
    assert "has no section 3" in problems[2] and "does not exist" in problems[3]
    # in code only references that name their doc count; comments join across lines
    source = ("x = 1  # a bare sec. 5.6 is a book's\n"
              "#: the law (docs/model.md\n#: sec. 9.9) and its range\n"
              "y = ('docs/model.md ' 'sec. 2')\n")
    found = []
    for text in prose(source):
        found += section_problems(text, ROOT / "model" / "x.py", False, sections_of)
    assert len(found) == 1 and "model/x.py:2:" in found[0] and "section 9.9" in found[0]


def test_a_broken_link_or_anchor_trips():
    pages = {DOCS / "page.md": PAGE, DOCS / "other.md": "# Other\n\n## Speed\n"}

    def read(path: Path) -> str | None:
        return pages.get(path)

    page = DOCS / "page.md"
    ok = "[a](other.md) [b](other.md#speed) [c](#11-sub-part) [d](https://x.org/#y)"
    assert link_problems(ok, page, read) == []
    bad = ("[a](missing.md)\n[b](other.md#sped)\n[c](#9-not-a-heading)\n"
           "[d](../../outside.md)\n```\n[e](in-a-fence.md)\n```\n")
    problems = link_problems(bad, page, read)
    assert [p.split(": ", 2)[-1] for p in problems] == [
        "no such file", "no heading with anchor #sped", "no heading with anchor "
        "#9-not-a-heading", "outside the repository"]


def test_issue_numbers_and_outside_paths_trip():
    text = ("## Checks (issue 12)\nIssue 15. See #12 and issues 11, then "
            "../shared/design/quad-helix.md sec. 2 and fabrication.md; das-per-paper.md.\n"
            "Not these: [toc](#12-speed), the issue warned, 12 issues.\n")
    problems = pointer_problems(text, "x.md", hashes=True)
    assert [p.split(": ", 1)[1] for p in problems] == [
        "'issue 12'", "'Issue 15'", "'issues 11'", "'../shared'", "'quad-helix.md'",
        "'fabrication.md'", "'das-per-paper.md'", "'#12'"]
    assert problems[0].startswith("x.md:1:") and problems[-1].startswith("x.md:2:")
    # in code: comments and strings, with their lines; a colour in CSS is no issue
    source = ("css = '.a { color: #555; }'\n"
              "def f():\n    \"\"\"Moved here\n    (issue 12).\"\"\"\n"
              "    return ('a '\n            'fabrication.md')  # das-per-paper.md says so\n")
    found = []
    for text in prose(source):
        found += pointer_problems(text, "m.py")
    assert found == ["m.py:4: 'issue 12'", "m.py:6: 'fabrication.md'",
                     "m.py:6: 'das-per-paper.md'"]
