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


PI = LAW | {"integral_output": [1.0], "integral_gain": 200.0, "sample_time": 1e-3, "integral_limit": 0.3}


def test_reference_integral_by_hand() -> None:
    # The command uses z[k]: 0.18 + 200*0.001 = 0.38 A; e = 0.003 - 0.002 = 0.001 m → z += 1e-6.
    i, z = ref.state_feedback_update(0.001, 0.01, [0.002], 0.1, 0.003, 0.001, PI)
    assert math.isclose(i, 0.38, rel_tol=1e-12) and math.isclose(z, 0.001001, rel_tol=1e-12)
    # Unclipped 0.18 + 200*0.006 = 1.38 A > 1 A and e > 0 pushes further: z held (no clamp here).
    assert ref.state_feedback_update(0.001, 0.01, [0.002], 0.1, 0.003, 0.006, PI | {"integral_limit": None}) == (1.0, 0.006)
    # Unclipped 0.9 + 0.24 = 1.14 A, saturated, but the error (reference 0 now) pulls back: integrate.
    i, z = ref.state_feedback_update(-0.01, 0.0, [0.002], 0.0, 0.0, 0.0012, PI)
    assert i == 1.0 and math.isclose(z, 0.0012 - 2e-6, rel_tol=1e-12)
    # The clamp: |K_i z| <= 0.3 A, z <= 0.0015.
    assert ref.state_feedback_update(0.0, 0.0, [0.0], 0.0, 0.0001, 0.0015, PI | {"reference_gain": 0.0})[1] == 0.3 / 200
    # A NaN reading holds command and integral; a NaN integral restarts from 0.
    assert ref.state_feedback_update(math.nan, 0.0, [0.0], 0.3, 0.0, 0.001, PI) == (0.3, 0.001)
    assert ref.state_feedback_update(0.0, 0.0, [0.0], 0.0, 0.0, math.nan, PI) == (0.0, 0.0)


def test_integral_cases_visit_conditional_integration_and_the_clamp() -> None:
    """The golden vectors would not notice a broken anti-windup unless they exercise it."""
    cases = {c["name"]: c for c in json.loads((HERE / "data" / "feedback_golden.json").read_text())["cases"]}
    for name, what in (("controlled_integral_full_nx8_predictor_zoh", "hold"),
                       ("controlled_integral_plant_nx6_predictor_zoh", "clamp")):
        law, out = cases[name]["law"], cases[name]["outputs"]
        z = [0.0, *out["integral"]]
        saturated = [abs(p) >= law["current_limit"] for p in out["pending"]]
        if what == "hold":
            held = [saturated[k] and z[k + 1] == z[k] != 0.0 for k in range(len(saturated))]
            assert sum(held) >= 10
        else:
            bound = law["integral_limit"] / law["integral_gain"]
            assert sum(abs(v) == bound for v in z) >= 10


def test_checked_in_feedback_golden_is_current() -> None:
    spec = importlib.util.spec_from_file_location("make_feedback_golden", HERE / "data" / "make_feedback_golden.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    fresh = json.loads(json.dumps(module.build()))
    stored = json.loads((HERE / "data" / "feedback_golden.json").read_text())
    assert fresh == stored, "tests/data/feedback_golden.json is stale: run tests/data/make_feedback_golden.py"
