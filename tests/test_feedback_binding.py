"""The runtime's StateFeedback (through the bindings) against the NumPy reference law."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

import arso
from arso._core import StateFeedback
from arso.feedback_design import lqr_design

sys.path.insert(0, str(Path(__file__).resolve().parent))

import reference_feedback as ref  # noqa: E402


def test_binding_equals_the_reference_law_on_random_inputs() -> None:
    rng = np.random.default_rng(7)
    for nx in (1, 6, 16):
        law = {"actuator_gain": rng.normal(0, 100, 2).tolist(), "gain": rng.normal(0, 20, nx).tolist(),
               "delay_gain": float(rng.normal()), "reference_gain": 150.0, "current_limit": 0.5}
        runtime = StateFeedback(law["actuator_gain"], law["gain"], 150.0, law["delay_gain"], 0.5)
        for _ in range(50):
            x_a, v_a, pending, r = rng.normal(0, 1e-3), rng.normal(0, 1e-2), rng.normal(0, 0.3), rng.normal(0, 1e-3)
            x_hat = rng.normal(0, 1e-3, nx)
            want = ref.state_feedback_command(x_a, v_a, x_hat, pending, r, law)
            assert math.isclose(runtime.command(x_a, v_a, x_hat, pending, r), want, rel_tol=1e-12, abs_tol=1e-15)
        assert runtime.command(math.nan, 0.0, np.zeros(nx), 0.125, 0.0) == 0.125


def test_binding_integral_equals_the_reference_on_random_inputs() -> None:
    rng = np.random.default_rng(11)
    for nx, limit in ((1, None), (6, 0.2), (16, 0.05)):
        law = {"actuator_gain": rng.normal(0, 100, 2).tolist(), "gain": rng.normal(0, 20, nx).tolist(),
               "delay_gain": float(rng.normal()), "reference_gain": 150.0, "current_limit": 0.5,
               "integral_output": np.eye(nx)[nx - 1].tolist(), "integral_gain": 300.0, "sample_time": 1e-3,
               "integral_limit": limit}
        runtime = StateFeedback(law["actuator_gain"], law["gain"], 150.0, law["delay_gain"], 0.5,
                                integral_output=law["integral_output"], integral_gain=300.0, sample_time=1e-3,
                                integral_limit=limit)
        branches = set()
        for _ in range(200):
            x_a, v_a, pending, r = rng.normal(0, 1e-3), rng.normal(0, 1e-2), rng.normal(0, 0.3), rng.normal(0, 1e-3)
            x_hat, z = rng.normal(0, 1e-3, nx), rng.normal(0, 1e-3)
            want = ref.state_feedback_update(x_a, v_a, x_hat, pending, r, z, law)
            got = runtime.update(x_a, v_a, x_hat, pending, r, z)
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
            branches.add("held" if want[1] == z else "clamped" if limit and abs(want[1]) == limit / 300.0 else "integrated")
        assert {"held", "integrated"} <= branches and (limit is None or "clamped" in branches)
        assert runtime.update(math.nan, 0.0, np.zeros(nx), 0.125, 0.0, 1e-4) == (0.125, 1e-4)
        assert runtime.integral_gain == 300.0


def test_design_builds_the_runtime_law_for_both_views() -> None:
    chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    fb = lqr_design(chain, 1e-3, delay=True)
    x = np.linspace(-1e-3, 1e-3, 8)
    poles = [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j]
    plant = fb.build(arso.design_arso(chain, poles, 1e-3))
    full = fb.build(arso.kalman_encoder(chain, 1e-3), dtype="float32")
    assert math.isclose(plant.command(x[0], x[1], x[2:], 0.1, 2e-3), fb.command(x, 2e-3, 0.1), rel_tol=1e-12)
    assert math.isclose(full.command(0.0, 0.0, x, 0.1, 2e-3), fb.command(x, 2e-3, 0.1), rel_tol=1e-5)
    assert full.dtype == "float32" and full.nstates == 8


def test_binding_refuses_bad_gains_naming_them() -> None:
    with pytest.raises(ValueError, match="gain must be a 1-D array of 1 to 16 gains"):
        StateFeedback([0.0, 0.0], np.zeros(17), 1.0)
    with pytest.raises(ValueError, match=r"actuator_gain must have shape \(2, 1\)"):
        StateFeedback([0.0], np.zeros(2), 1.0)
    with pytest.raises(ValueError, match="gain must be finite"):
        StateFeedback([0.0, 0.0], [math.nan], 1.0)
    with pytest.raises(ValueError, match="current_limit must be > 0"):
        StateFeedback([0.0, 0.0], [1.0], 1.0, current_limit=0.0)
    with pytest.raises(TypeError, match="reference_gain must be a real number"):
        StateFeedback([0.0, 0.0], [1.0], "1")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="integral action needs integral_output, integral_gain and sample_time"):
        StateFeedback([0.0, 0.0], [1.0], 1.0, integral_gain=3.0)
    with pytest.raises(ValueError, match="sample_time must be > 0"):
        StateFeedback([0.0, 0.0], [1.0], 1.0, integral_output=[1.0], integral_gain=3.0, sample_time=0.0)
    with pytest.raises(ValueError, match="integral_limit must be > 0"):
        StateFeedback([0.0, 0.0], [1.0], 1.0, integral_output=[1.0], integral_gain=3.0, sample_time=1e-3,
                      integral_limit=-1.0)
    with pytest.raises(ValueError, match=r"x_hat must have shape \(1, 1\)"):
        StateFeedback([0.0, 0.0], [1.0], 1.0).command(0.0, 0.0, [1.0, 2.0])


def test_lag_states_get_zero_gain() -> None:
    chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    fb = lqr_design(chain, 1e-3, delay=True)
    design = arso.design_lag_compensated(chain, [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j],
                                         1e-3)
    names = design.state_names
    actuator, gain = fb.runtime_gains(design)
    np.testing.assert_array_equal(actuator, fb.K[:2])
    for name, g in zip(names, gain):
        assert g == (fb.K[fb.state_names.index(name)] if name in fb.state_names else 0.0)
    assert len(gain) > 6 and np.count_nonzero(gain) == 6
