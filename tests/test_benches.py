"""The Python benches' command lines: every option explained in --help, counts checked.

Only ``--help`` and refused arguments are run here (argparse exits before any work);
the benches themselves are measurements, run by hand.
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import pytest

BENCHES = pathlib.Path(__file__).resolve().parents[1] / "benches"


def _run(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(BENCHES / script), *args], capture_output=True, text=True,
                          timeout=120, check=False)


def _options_without_help(text: str) -> list[str]:
    """Options of an argparse --help text that have no help line."""
    lines = text.split("options:", 1)[1].splitlines()
    missing = []
    for i, line in enumerate(lines):
        m = re.match(r"^  (-\S+(?: \S+)*?)(?:\s{2,}(\S.*))?$", line)
        if not m or m.group(1).startswith("-h"):
            continue
        follows = i + 1 < len(lines) and re.match(r"^ {8,}\S", lines[i + 1]) is not None
        if m.group(2) is None and not follows:
            missing.append(m.group(1))
    return missing


@pytest.mark.parametrize("script", ["compare_peers.py", "identify_speed.py", "sweep_scale.py"])
def test_every_option_of_a_bench_has_help(script: str) -> None:
    done = _run(script, "--help")
    assert done.returncode == 0, done.stderr
    assert _options_without_help(done.stdout) == []


def test_the_help_check_sees_a_bare_option() -> None:
    text = "usage: x\n\noptions:\n  -h, --help  show this help\n  --samples SAMPLES\n  --repeats N  runs\n"
    assert _options_without_help(text) == ["--samples SAMPLES"]


@pytest.mark.parametrize(("script", "option"), [
    ("compare_peers.py", "--samples"), ("compare_peers.py", "--repeats"), ("compare_peers.py", "--slow-samples"),
    ("identify_speed.py", "--repeat"), ("sweep_scale.py", "--compare"),
])
def test_a_zero_count_is_refused_naming_the_option(script: str, option: str) -> None:
    # Before: --repeat 0 ran the set-up and died in a traceback (UnboundLocalError),
    # --samples 0 in numpy's "zero-size array".
    done = _run(script, option, "0")
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].endswith(f"error: argument {option}: must be at least 1, got 0")
