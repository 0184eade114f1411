"""Tests of arso.runtime: DOB coefficients, Bounds, RuntimeConfig.build()."""

from __future__ import annotations

import math

import numpy as np
import pytest

import arso
from arso.runtime import Bounds, DOBParams, RFOBParams, RuntimeConfig
from reference import dob_gains

CHAIN = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("bandwidth, dt", [(628.0, 1e-3), (2000.0, 1e-4), (50.0, 1e-3)])
def test_dob_gains_match_the_reference(order: int, bandwidth: float, dt: float) -> None:
    # tests/reference.py derives them independently: Ackermann on the ZOH model, and beta,
    # gamma from the steady state under a constant disturbance.
    gains = DOBParams(0.059, 6.43, bandwidth, order).gains(dt)
    ref = dob_gains(0.059, 6.43, bandwidth, dt, order)
    assert gains.pole == pytest.approx(ref.pole, rel=1e-14)
    np.testing.assert_allclose(gains.filter_gain, ref.filter_gain, rtol=1e-8)
    if order == 2:
        assert gains.beta == pytest.approx(ref.beta, rel=1e-8)
        assert gains.gamma == pytest.approx(ref.gamma, rel=1e-8)
    else:
        assert gains.beta == gains.gamma == 0.0


@pytest.mark.parametrize("order", [2, 3])
def test_dob_gains_match_the_rust_runtime(order: int) -> None:
    dob = DOBParams(0.059, 6.43, 628.0, order)
    gains = dob.gains(1e-3)
    runtime = arso.DisturbanceObserver(dob.mass, dob.force_constant, dob.bandwidth, 1e-3, order=order)
    np.testing.assert_allclose(runtime.gain[:order], gains.filter_gain, rtol=1e-13)
    # The coefficients the runtime reports.
    assert runtime.beta == pytest.approx(gains.beta, rel=1e-13, abs=0.0)
    assert runtime.gamma == pytest.approx(gains.gamma, rel=1e-13, abs=0.0)
    if order == 2:
        # At rest, a position step delta is the innovation e: d_hat = beta e and
        # v_hat = Lc[1] e + gamma e.
        delta = 1e-3
        runtime.step(0.0, 0.0)  # the first sample primes the state at the measured position
        velocity, disturbance = runtime.step(delta, 0.0)
        assert disturbance == pytest.approx(gains.beta * delta, rel=1e-13)
        assert velocity == pytest.approx((gains.filter_gain[1] + gains.gamma) * delta, rel=1e-13)


def test_dob_gain_keeps_its_digits_at_fast_sampling() -> None:
    # 1 - p^2 cancels when p -> 1; the gain must equal 1 - exp(-2 g Ts) (expm1) to rounding.
    x = 1e-9
    gains = DOBParams(0.059, 6.43, 1.0, 2).gains(x)
    assert gains.filter_gain[0] == pytest.approx(-math.expm1(-2.0 * x), rel=1e-14)


def test_dob_gains_hint_at_a_sample_time_in_milliseconds() -> None:
    with pytest.raises(ValueError, match=r"dt = 0.5 s puts the DOB bandwidth 628 rad/s above the Nyquist.*dt=0.0005"):
        DOBParams(0.059, 6.43).gains(0.5)
    with pytest.raises(ValueError, match=r"dt = 0.5 s puts the RFOB bandwidth"):
        RFOBParams().pole(0.5)


def test_rfob_pole() -> None:
    assert RFOBParams(bandwidth=300.0).pole(1e-3) == pytest.approx(math.exp(-0.3), rel=1e-15)


@pytest.mark.parametrize("value, kind, pattern", [
    ("a", TypeError, "mass must be a real number"),
    (1 + 2j, TypeError, "mass must be a real number"),
    (-1.0, ValueError, r"mass must be finite and positive \(in kg\)"),
    (math.nan, ValueError, "mass must be finite and positive"),
])
def test_dob_params_reject_bad_mass(value: object, kind: type[Exception], pattern: str) -> None:
    with pytest.raises(kind, match=pattern):
        DOBParams(value, 6.43)  # type: ignore[arg-type]


def test_bounds() -> None:
    bounds = Bounds.from_limits(encoder_range=(-0.1, 0.2), max_current=3.0)
    assert bounds == Bounds(position=(-0.1, 0.2), current=(-3.0, 3.0))
    with pytest.raises(ValueError, match=r"position must be a \(low, high\) range in m with low <= high"):
        Bounds(position=(0.2, -0.1), current=(-1.0, 1.0))
    with pytest.raises(ValueError, match=r"current\[1\] must be finite"):
        Bounds(position=(0.0, 1.0), current=(-1.0, math.inf))
    with pytest.raises(TypeError, match=r"current must be a \(low, high\) pair in A"):
        Bounds(position=(0.0, 1.0), current=3.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"max_current must be finite and positive \(in A\)"):
        Bounds.from_limits((0.0, 1.0), -3.0)


def test_build_with_bounds_clamps_absurd_samples() -> None:
    design = arso.design_arso(CHAIN, [-300.0, -320.0], dt=1e-3)
    bounds = Bounds(position=(-0.1, 0.1), current=(-3.0, 3.0))
    bounded = design.build(bounds=bounds)
    free = design.build()
    x_a = np.full(50, 0.05)
    x_a[10] = 3e34  # finite, absurd: an encoder glitch
    i_a = np.zeros(50)
    out = bounded.run(x_a, i_a)
    assert np.all(np.isfinite(out["x_hat"]))
    clamped = bounded.signals()[4]
    assert clamped == 1
    # Without bounds the same glitch is not clamped.
    free.run(x_a, i_a)
    assert free.signals()[4] == 0


def test_build_refuses_bounds_for_an_encoder_design() -> None:
    design = arso.kalman_encoder(CHAIN, 1e-3)
    with pytest.raises(ValueError, match="bounds: an encoder design builds a bare LinearObserver"):
        design.build(bounds=Bounds((-1.0, 1.0), (-1.0, 1.0)))


def test_build_returns_the_runtime_types() -> None:
    assert isinstance(arso.design_arso(CHAIN, [-300.0, -320.0], dt=1e-3).build(), arso.ActionReactionEstimator)
    assert isinstance(arso.kalman_encoder(CHAIN, 1e-3).build(), arso.LinearObserver)


def test_runtime_config_is_built_with_keywords_and_checks_form() -> None:
    config = RuntimeConfig.from_design(arso.design_arso(CHAIN, [-300.0, -320.0], dt=1e-3))
    with pytest.raises(ValueError, match="form must be 'predictor' or 'current', got 'pred'"):
        RuntimeConfig.from_design({**{f: getattr(config, f) for f in ("phi", "gamma0", "gamma1", "c", "d", "k",
                                                                        "sample_time", "dob", "rfob")},
                                   "form": "pred"})


def test_float32_outside_the_documented_g_ts_range_warns_in_build_and_to_rust(tmp_path) -> None:
    """g·Ts below the measured f32 range (docs/runtime.md) warns; at 1 kHz nothing is said."""
    import warnings

    chain = arso.paper_chain()
    poles = arso.modal_poles(chain) + [-628.0] * 3
    slow = arso.design_lag_compensated(chain, poles, 1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        slow.build("float32")
        slow.build("float64")
    fast_dt = 2e-6  # g·Ts = 1.3e-3 < 3e-3
    fast = arso.design_arso(chain, [complex(p) for p in arso.modal_poles(chain)], fast_dt)
    with pytest.warns(UserWarning, match="float32 DOB at g·Ts"):
        fast.build("float32")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fast.build("float64")
    with pytest.warns(UserWarning, match="float32 DOB at g·Ts"):
        arso.to_rust(fast, tmp_path / "fast.rs", scalar="f32", require_stable=False)
