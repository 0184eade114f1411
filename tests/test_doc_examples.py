"""The examples of the README and docs/*.md run as printed.

``pycon`` blocks (``>>>`` lines with their output) are run as doctests, the blocks of one
file in one namespace, so a printed number that the code no longer gives fails here. The
README's ``python`` blocks have no printed output; they must run without an error (in a
temporary directory: they write files).
"""

from __future__ import annotations

import doctest
import pathlib
import re

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = pathlib.Path(__file__).resolve().parents[1]
FENCE = re.compile(r"^```(\w+)[^\n]*\n(.*?)^```", re.MULTILINE | re.DOTALL)


def blocks(path: pathlib.Path, language: str) -> list[str]:
    return [m.group(2) for m in FENCE.finditer(path.read_text(encoding="utf-8")) if m.group(1) == language]


PYCON = [p for p in sorted((REPO / "docs").glob("*.md")) + [REPO / "README.md"] if blocks(p, "pycon")]


def test_the_docs_have_pycon_examples() -> None:
    assert {p.name for p in PYCON} >= {"observer-design.md", "robustness.md"}


@pytest.mark.parametrize("path", PYCON, ids=lambda p: p.name)
def test_pycon_examples_print_what_the_docs_say(path: pathlib.Path, tmp_path: pathlib.Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    text = "\n".join(blocks(path, "pycon"))
    test = doctest.DocTestParser().get_doctest(text, {}, path.name, str(path), 0)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    report: list[str] = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
    assert runner.tries > 0


def test_a_wrong_printed_number_fails() -> None:
    test = doctest.DocTestParser().get_doctest(">>> 1 + 1\n3\n", {}, "x", "x", 0)
    runner = doctest.DocTestRunner()
    runner.run(test, out=lambda _: None)
    assert runner.failures == 1


@pytest.mark.parametrize("index", range(len(blocks(REPO / "README.md", "python"))))
def test_readme_python_examples_run(index: int, tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks(REPO / "README.md", "python")[index], f"README.md python block {index + 1}", "exec"), {})
