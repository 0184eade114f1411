"""The estimator as one LTI system (arso.frequency), checked against the time-domain runtime.

The compiled runtime (``design.build()``) is stepped with an impulse on ``x_a`` or on
``i_a``; its response minus its free response (same run with zero input) must equal the
impulse response of :func:`estimator_system` from zero state to 1e-9 of each estimate's
peak. Both are float64; the only differences are the order of floating-point operations.
The impulse is applied at sample 1 because the runtime's first sample initialises the DOB
position to ``x_a[0]`` (not an LTI operation).
"""

from __future__ import annotations

import dataclasses

import matplotlib
import numpy as np
import pytest
import scipy.signal

from arso.designs import DOBParams, RFOBParams, design_arso
from arso.frequency import estimator_system, frequency_response, plot_estimator_bode
from arso.kalman_design import kalman_encoder
from arso.lag import design_lag_compensated
from arso.models import LinearModel, MassSpringChain

matplotlib.use("Agg")

DT = 1e-3
CHAIN = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.10, 0.08, 0.15])
POLES = np.array([-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j])
STEPS = 400
RFOB = RFOBParams(bandwidth=500.0, mass_error=0.002, force_constant_error=0.1, viscous=0.05)


def designs() -> dict[str, object]:
    return {
        "predictor-dob2": design_arso(CHAIN, POLES, DT, form="predictor"),
        "current-dob3-rfob": design_lag_compensated(CHAIN, POLES, DT, form="current",
                                                    dob=DOBParams(0.059, 6.43, 628.0, 3), rfob=RFOB),
        "predictor-dob2-rfob-x0": dataclasses.replace(design_arso(CHAIN, POLES, DT, form="predictor", rfob=RFOB),
                                                      x0=np.linspace(-1e-3, 1e-3, 6)),
        "encoder-kalman": kalman_encoder(CHAIN, DT),
    }


def runtime_response(design, x_a: np.ndarray, i_a: np.ndarray) -> np.ndarray:
    runtime = design.build()
    if design.dob is None:
        u = np.column_stack([x_a, np.zeros_like(x_a), i_a])
        return np.asarray(runtime.run(u, x_a.reshape(-1, 1)), dtype=np.float64)
    return np.asarray(runtime.run(x_a, i_a)["x_hat"], dtype=np.float64)


@pytest.mark.parametrize("name", list(designs()))
@pytest.mark.parametrize("channel", [0, 1], ids=["x_a", "i_a"])
def test_impulse_response_matches_runtime(name: str, channel: int) -> None:
    design = designs()[name]
    system = estimator_system(design)
    scale = (1e-3, 0.1)[channel]  # 1 mm, 0.1 A
    w = np.zeros((STEPS, 2))
    w[1, channel] = scale
    free = runtime_response(design, np.zeros(STEPS), np.zeros(STEPS))
    forced = runtime_response(design, w[:, 0], w[:, 1]) - free
    _, lti, _ = scipy.signal.dlsim(system.to_scipy(), w)
    peak = np.max(np.abs(lti), axis=0)
    assert np.all(peak > 0.0), "every estimate responds"
    err = np.max(np.abs(forced - lti), axis=0) / peak
    assert np.max(err) <= 1e-9, f"worst relative error {np.max(err):.3g}"


def test_system_names_and_stability() -> None:
    design = design_arso(CHAIN, POLES, DT)
    system = estimator_system(design)
    assert system.dt == DT
    assert system.input_names == ("x_a", "i_a")
    assert system.output_names == tuple(f"{s}_hat" for s in design.state_names)
    assert np.max(np.abs(system.poles())) < 1.0


def test_static_gain_from_x_a_is_rigid_body_motion() -> None:
    """A constant encoder offset is a rigid shift of the whole chain: positions follow 1:1."""
    design = design_arso(CHAIN, POLES, DT)
    system = estimator_system(design)
    h = frequency_response(system, [1e-4])[0]
    positions = [j for j, s in enumerate(design.state_names) if s.startswith("x")]
    velocities = [j for j, s in enumerate(design.state_names) if s.startswith("v")]
    assert positions and velocities
    np.testing.assert_allclose(h[positions, 0].real, 1.0, atol=1e-3)
    np.testing.assert_allclose(np.abs(h[velocities, 0]), 0.0, atol=1e-2)


def test_frequency_response_of_first_order_lowpass() -> None:
    a = 0.9
    system = LinearModel([[a]], [[1.0 - a]], [[1.0]], [[0.0]], dt=DT)
    f = np.array([1.0, 50.0, 400.0])
    z = np.exp(2j * np.pi * f * DT)
    np.testing.assert_allclose(frequency_response(system, f)[:, 0, 0], (1.0 - a) / (z - a), rtol=1e-12)


def test_errors() -> None:
    coulomb = design_arso(CHAIN, POLES, DT, rfob=RFOBParams(coulomb=0.1, coulomb_velocity=1e-3))
    with pytest.raises(ValueError, match="coulomb"):
        estimator_system(coulomb)
    with pytest.raises(ValueError, match="discrete"):
        frequency_response(LinearModel([[-1.0]], [[1.0]], [[1.0]], [[0.0]]), [1.0])
    with pytest.raises(ValueError, match="frequencies"):
        frequency_response(estimator_system(design_arso(CHAIN, POLES, DT)), [0.0, 1.0])
    with pytest.raises(ValueError, match="outputs must be among"):
        plot_estimator_bode(design_arso(CHAIN, POLES, DT), ["nope"])


def test_bode_plot_axes_units_and_legend() -> None:
    import matplotlib.pyplot as plt

    design = design_arso(CHAIN, POLES, DT)
    fig = plot_estimator_bode(design, ["x1_hat", "v3_hat"])
    try:
        assert len(fig.axes) == 2
        for ax, unit in zip(fig.axes, ("m", "A")):
            assert ax.get_xlabel() == "frequency (Hz)"
            assert ax.get_ylabel() == "gain (dB)"
            assert ax.get_xscale() == "log"
            labels = [t.get_text() for t in ax.get_legend().get_texts()]
            assert labels == [f"x1_hat (m/{unit})", f"v3_hat ((m/s)/{unit})"]
            assert unit in ax.get_title()
    finally:
        plt.close(fig)


def test_bode_plot_defaults_to_the_plant_estimates() -> None:
    import matplotlib.pyplot as plt

    design = design_lag_compensated(CHAIN, POLES, DT)
    assert len(design.state_names) > 6  # lag states besides the plant's
    fig = plot_estimator_bode(design)
    try:
        labels = [t.get_text().split()[0] for t in fig.axes[0].get_legend().get_texts()]
        assert labels == ["x1_hat", "v1_hat", "x2_hat", "v2_hat", "x3_hat", "v3_hat"]
    finally:
        plt.close(fig)
