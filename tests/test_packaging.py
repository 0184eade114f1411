"""Package metadata: one version number (Cargo.toml's), ``python -m arso``."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import arso

REPO = Path(__file__).resolve().parents[1]


def test_version_is_cargo_toml_version() -> None:
    cargo = tomllib.loads((REPO / "Cargo.toml").read_text())["package"]["version"]
    assert arso.__version__ == cargo
    assert "version" not in tomllib.loads((REPO / "pyproject.toml").read_text())["project"]


def test_python_dash_m_runs_the_cli() -> None:
    proc = subprocess.run([sys.executable, "-m", "arso", "--help"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("usage: arso")


def test_licence_files_exist() -> None:
    mit = (REPO / "LICENSE-MIT").read_text()
    apache = (REPO / "LICENSE-APACHE").read_text()
    assert "Copyright (c) 2026 the arso developers" in mit and "Permission is hereby granted" in mit
    assert "Apache License" in apache and "Version 2.0, January 2004" in apache


def test_package_description_renders_without_the_repository() -> None:
    """PyPI and crates.io show docs/package.md: no image or relative link may break there."""
    import re

    assert tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["readme"] == "docs/package.md"
    assert tomllib.loads((REPO / "Cargo.toml").read_text())["package"]["readme"] == "docs/package.md"
    text = (REPO / "docs" / "package.md").read_text()
    assert not re.search(r"!\[[^\]]*\]\(", text), "images need an absolute URL, which the project does not have"
    assert not re.search(r"\]\((?!https?://)", text), "relative links break on PyPI and crates.io"


def test_package_description_example_runs(tmp_path: Path) -> None:
    import re

    text = (REPO / "docs" / "package.md").read_text()
    (code,) = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "estimator.rs").read_text().count("pub fn build") == 1
