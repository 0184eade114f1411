"""Loads the peers' test cases transcribed under ``tests/data/peers/``."""

from __future__ import annotations

import importlib.util
import pathlib
from typing import Any

PEERS = pathlib.Path(__file__).parent / "data" / "peers"


def peer_cases(name: str, group: str = "CASES") -> list[dict[str, Any]]:
    """The list ``group`` of ``tests/data/peers/<name>.py``."""
    spec = importlib.util.spec_from_file_location(f"peer_{name}", PEERS / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return list(getattr(module, group))


def case_ids(cases: list[dict[str, Any]]) -> list[str]:
    return [str(c["name"]) for c in cases]
