"""docs/figures has a documented way to be made: ``make figures`` copies each one from the command that draws it."""

from __future__ import annotations

import pathlib
import re

REPO = pathlib.Path(__file__).resolve().parents[1]
FIGURES = REPO / "docs" / "figures"


def recipe(target: str) -> list[str]:
    lines = (REPO / "Makefile").read_text(encoding="utf-8").splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"{target}:"))
    body = []
    for line in lines[start + 1:]:
        if not line.startswith("\t"):
            break
        body.append(line.strip())
    return body


def test_make_figures_makes_every_figure_the_docs_show() -> None:
    body = recipe("figures")
    copies = dict(reversed(m.groups()) for m in (re.fullmatch(r"cp (out/\S+\.png) (docs/figures/\S+\.png)", c) for c in body) if m)
    on_disk = {f"docs/figures/{p.name}" for p in FIGURES.glob("*.png")}
    shown = {m for doc in [REPO / "README.md", *(REPO / "docs").glob("*.md")]
             for m in re.findall(r"docs/figures/[\w.-]+\.png|(?<=\()figures/[\w.-]+\.png", doc.read_text(encoding="utf-8"))}
    shown = {s if s.startswith("docs/") else f"docs/{s}" for s in shown}
    assert shown <= on_disk, shown - on_disk
    assert set(copies) == on_disk, set(copies) ^ on_disk
    # ... and no figure is made that no page shows.
    assert set(copies) <= shown, set(copies) - shown
    # Each source is written by a command the recipe (or the target it depends on) runs.
    runs = " ".join(body + recipe("paper"))
    for source in copies.values():
        assert f"--out {pathlib.PurePosixPath(source).parent}" in runs, source
