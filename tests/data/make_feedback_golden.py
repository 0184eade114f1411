"""Write ``tests/data/feedback_golden.json``: golden vectors of the controlled estimator step
(``src/feedback.rs``: the state-feedback law and the estimator + law as one step).

Run from the repository root::

    .venv/bin/python tests/data/make_feedback_golden.py

The outputs come from the independent NumPy reference ``tests/reference_feedback.py``
(which runs the estimator through ``tests/reference.py``). The estimator parameters and the
encoder record are those of two estimator cases of ``tests/data/golden.json`` (a plant-side
6-state and a full-system 8-state design); the gains below are fixed numbers of a realistic
size, chosen so that the reference step drives the command into its saturation.
``tests/test_feedback_golden.py`` regenerates the file in memory and fails if it is stale.

Format: ``{"generator", "format_version": 2, "cases": [...]}``, each case
``{"name", "estimator": {"dob", "rfob", "observer"} (keyword arguments of
reference.run_estimator), "nx", "law": {"actuator_gain" (2), "gain" (nx), "delay_gain",
"reference_gain", "current_limit"} and, for the integral cases, {"integral_output" (nx),
"integral_gain", "sample_time", "integral_limit" (null: no clamp)}, "inputs": {"x_a",
"reference"}, "outputs": {"i_a", "pending", "integral"}}``. ``i_a[k]`` is the current the
step returns (applied over sample ``k``), ``pending[k]`` the command it computed for sample
``k + 1`` and ``integral[k]`` the integral that command will use at sample ``k + 1``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import reference_feedback  # noqa: E402

OUTPUT = HERE / "feedback_golden.json"
SAMPLES = 250
STEP_AT = 60  # sample of the 2 mm reference step

DOB_KEYS = ("mass", "force_constant", "bandwidth", "sample_time", "order")
RFOB_KEYS = ("delta_mass", "delta_force_constant", "viscous", "coulomb", "smoothing_velocity", "bandwidth", "sample_time")
OBSERVER_KEYS = ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "x0")

PLANT_LAW: dict[str, Any] = {
    "actuator_gain": [140.0, 1.8], "gain": [20.0, 0.5, -12.0, 0.3, 6.0, 0.2],
    "delay_gain": 0.3, "reference_gain": 150.0, "current_limit": 0.4,
}
FULL_LAW: dict[str, Any] = {
    "actuator_gain": [0.0, 0.0], "gain": [14.0, 0.18, 2.0, 0.05, -1.2, 0.03, 0.6, 0.02],
    "delay_gain": -0.2, "reference_gain": 15.0, "current_limit": 0.4,
}
# Integral action on the last mass's position (state 4 of the plant-side estimate, 6 of the
# full one). In the plant case the integral term reaches its clamp (0.1 A); in the full case
# the command reaches its limit while the error still pushes, so conditional integration
# holds z (tests/test_feedback_golden.py checks that both happen).
PLANT_INTEGRAL = {"integral_output": [0.0, 0.0, 0.0, 0.0, 1.0, 0.0], "integral_gain": 400.0,
                  "sample_time": 0.001, "integral_limit": 0.1}
FULL_INTEGRAL = {"integral_output": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0], "integral_gain": 6000.0,
                 "sample_time": 0.001, "integral_limit": None}

# (source case in golden.json, name of the feedback case, law)
LAWS: list[tuple[str, str, dict[str, Any]]] = [
    ("estimator_plant_nx6_predictor_zoh", "controlled_plant_nx6_predictor_zoh", PLANT_LAW),
    ("estimator_full_nx8_predictor_zoh", "controlled_full_nx8_predictor_zoh", FULL_LAW),
    ("estimator_plant_nx6_predictor_zoh", "controlled_integral_plant_nx6_predictor_zoh", PLANT_LAW | PLANT_INTEGRAL),
    ("estimator_full_nx8_predictor_zoh", "controlled_integral_full_nx8_predictor_zoh", FULL_LAW | FULL_INTEGRAL),
]


def build() -> dict[str, Any]:
    sources = {case["name"]: case for case in json.loads((HERE / "golden.json").read_text())["cases"]}
    cases = []
    for source_name, name, law in LAWS:
        source = sources[source_name]
        p = source["params"]
        estimator = {
            "dob": {key: p["dob"][key] for key in DOB_KEYS},
            "rfob": {key: p["rfob"][key] for key in RFOB_KEYS},
            "observer": {key: p["observer"][key] for key in OBSERVER_KEYS},
        }
        x_a = source["inputs"]["x_a"][:SAMPLES]
        r = [0.0] * STEP_AT + [0.002] * (SAMPLES - STEP_AT)
        out = reference_feedback.run_controlled(x_a, r, estimator, law)
        cases.append({
            "name": name,
            "nx": p["observer"]["nx"],
            "estimator": estimator,
            "law": law,
            "inputs": {"x_a": x_a, "reference": r},
            "outputs": {key: out[key].tolist() for key in ("i_a", "pending", "integral")},
        })
    return {"generator": "tests/data/make_feedback_golden.py", "format_version": 2, "cases": cases}


def main() -> None:
    OUTPUT.write_text(json.dumps(build()) + "\n")


if __name__ == "__main__":
    main()
