"""The checked-in feedback golden vectors are what the NumPy reference produces now, and the
reference law does what its docstring says."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import reference_feedback as ref  # noqa: E402

LAW = {"actuator_gain": [100.0, 2.0], "gain": [50.0], "delay_gain": 0.5, "reference_gain": 150.0, "current_limit": 1.0}


def test_reference_law_by_hand() -> None:
    # -(100*0.001 + 2*0.01 + 50*0.002) - 0.5*0.1 + 150*0.003 = -0.22 - 0.05 + 0.45 = 0.18 A
    assert math.isclose(ref.state_feedback_command(0.001, 0.01, [0.002], 0.1, 0.003, LAW), 0.18, rel_tol=1e-12)
    assert ref.state_feedback_command(1.0, 0.0, [0.0], 0.0, 0.0, LAW) == -1.0
    assert ref.state_feedback_command(math.nan, 0.0, [0.0], 0.3, 0.0, LAW) == 0.3
    assert ref.state_feedback_command(math.nan, 0.0, [0.0], math.nan, 0.0, LAW) == 0.0


def test_checked_in_feedback_golden_is_current() -> None:
    spec = importlib.util.spec_from_file_location("make_feedback_golden", HERE / "data" / "make_feedback_golden.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fresh = json.loads(json.dumps(module.build()))
    stored = json.loads((HERE / "data" / "feedback_golden.json").read_text())
    assert fresh == stored, "tests/data/feedback_golden.json is stale: run tests/data/make_feedback_golden.py"
