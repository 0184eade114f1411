"""Cross-references between the docs: every cited section exists.

The package's docstrings, the README and ``docs/*.md`` point readers at sections in two
ways: a link with an anchor (``docs/runtime.md#faults``) and a quoted section name after
the file (``docs/design.md, "Input hold"``, ``runtime.md ("Faults")`` or ``README, "..."``). Each must name a
heading of that file: the anchor GitHub's slug of one, the quoted name the heading itself or
its start before a parenthesis (``"Linear observer"`` for ``Linear observer
(`src/observer.rs`)``). Names split over lines are joined first.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
SOURCES = sorted((REPO / "python" / "arso").rglob("*.py")) + sorted(DOCS.glob("*.md")) + [REPO / "README.md"]

ANCHOR = re.compile(r"(?:docs/)?([\w\-]+\.md)#([\w\-]+)")
QUOTED = re.compile(r"([\w\-]+\.md|README)`?\)?,?\s*\(?\"([^\"]+)\"")


def headings(text: str) -> list[str]:
    """The Markdown headings of a file, fenced code blocks left out."""
    text = re.sub(r"^```.*?^```", "", text, flags=re.S | re.M)
    return [h.strip() for h in re.findall(r"^#{1,6}\s+(.+)$", text, flags=re.M)]


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces as hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.lower()).replace(" ", "-")


def names(heading: str) -> set[str]:
    """The names a citation may use for a heading: itself, and its part before a ``(``."""
    return {heading, heading.split(" (")[0].strip()}


def broken(text: str, known: dict[str, list[str]]) -> list[str]:
    """The citations in ``text`` of a file in ``known`` that name none of its headings."""
    flat = re.sub(r"\s+", " ", text)
    bad = [m.group(0) for m in ANCHOR.finditer(flat)
           if m.group(1) in known and m.group(2) not in {slug(h) for h in known[m.group(1)]}]
    for m in QUOTED.finditer(flat):
        name = "README.md" if m.group(1) == "README" else m.group(1)  # "the README ("...")"
        if name in known and not any(m.group(2) in names(h) for h in known[name]):
            bad.append(m.group(0))
    return bad


KNOWN = {p.name: headings(p.read_text(encoding="utf-8")) for p in [*DOCS.glob("*.md"), REPO / "README.md"]}


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(REPO)))
def test_cited_sections_exist(path: Path) -> None:
    assert broken(path.read_text(encoding="utf-8"), KNOWN) == []


def test_citations_are_found_and_a_wrong_one_is_caught() -> None:
    known = {"runtime.md": ["Linear observer (`src/observer.rs`)", "Faults"],
             "README.md": ["What we found in the paper"]}
    good = ('see docs/runtime.md, "Linear observer" and `docs/runtime.md`, "Faults";\n'
            "also runtime.md#faults and docs/runtime.md#linear-observer-srcobserverrs")
    assert broken(good, known) == []
    assert broken('the README ("What we found in the paper")', known) == []
    bad = ('docs/runtime.md, "Fault\n handling" or runtime.md ("Linear") or docs/runtime.md#fault '
           'or README, "What we found"')
    assert broken(bad, known) == ['docs/runtime.md#fault', 'runtime.md, "Fault handling"', 'runtime.md ("Linear"',
                                  'README, "What we found"']
    # Headings inside code blocks are not headings.
    assert headings("# A\n```text\n# not a heading\n```\n## B\n") == ["A", "B"]
