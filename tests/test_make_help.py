"""``make help``: each documented target, its description in one column."""

from __future__ import annotations

import pathlib
import re
import shutil
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
def test_make_help_lists_every_target_with_its_description_in_one_column() -> None:
    lines = subprocess.run(["make", "--no-print-directory", "help"], cwd=REPO, capture_output=True, text=True,
                           check=True, timeout=60).stdout.splitlines()
    assert len(lines) >= 10
    # Before: a target longer than the column (firmware-arm-table) ran into its text.
    starts = {m.start(2) for m in (re.match(r"^  (\S+)\s{2,}(\S)", line) for line in lines) if m}
    assert all(re.match(r"^  \S+\s{2,}\S", line) for line in lines), lines
    assert len(starts) == 1
