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
