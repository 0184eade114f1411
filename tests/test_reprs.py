"""The designs' reprs: one short line that says what the object is (the fields keep the data)."""

from __future__ import annotations

import numpy as np
import pytest

import arso

CHAIN = arso.paper_chain()
POLES = [-300.0 - 20.0 * j for j in range(2 * CHAIN.nmasses)]


def one_line(obj: object) -> str:
    text = repr(obj)
    assert "\n" not in text and len(text) < 200, text
    assert text.startswith(type(obj).__name__ + "("), text
    return text


@pytest.mark.parametrize("make", [
    lambda: arso.design_arso(CHAIN, POLES, dt=1e-3),
    lambda: arso.design_lag_compensated(CHAIN, POLES, dt=1e-3),
    lambda: arso.kalman_reaction(CHAIN, 1e-3),
    lambda: arso.kalman_encoder(CHAIN, 1e-3),
    lambda: arso.design_paper_form(CHAIN, POLES).discretize(1e-3),
])
def test_observer_design(make) -> None:
    design = make()
    text = one_line(design)
    radius = np.max(np.abs(np.linalg.eigvals(design.phi - design.predictor_gain @ design.c)))
    assert f"{design.method!r}, {design.phi.shape[0]} states, {design.form} form, {design.hold} hold" in text
    assert f"error spectral radius {radius:.6g}" in text
    assert ("Kalman gain" in text) == (design.requested_poles is None)
    assert design.phi.shape == (design.nstates, design.nstates)  # the data is still there


def test_paper_form_design_and_placement() -> None:
    paper = arso.design_paper_form(CHAIN, POLES)
    assert "6 states, 6 poles placed, slowest achieved real part -300 rad/s" in one_line(paper)
    assert "k=300 N/m, c=0.1 N s/m" in repr(paper)
    placement = arso.design_arso(CHAIN, POLES, dt=1e-3).placement
    assert placement is not None
    text = one_line(placement)
    assert text.startswith("ObserverPlacement(6 poles, pole error ")
    assert f"gain norm {np.linalg.norm(placement.gain, 2):.3g}" in text


def test_runtime_and_dob_error_models() -> None:
    assert one_line(arso.runtime_model(CHAIN, 1e-3)) == \
        "RuntimeModel(6 states x1, v1, x2, v2, x3, v3, dt=0.001 s, foh hold)"
    dob = arso.design_arso(CHAIN, POLES, dt=1e-3).dob
    assert dob is not None
    assert one_line(arso.dob_error_model(dob, 1e-3)).startswith("DOBErrorModel(2 error states")


def test_state_feedback_and_closed_loop() -> None:
    law = arso.lqr_design(CHAIN, 1e-3, current_limit=0.5, integral=True)
    text = one_line(law)
    assert "8 states, dt=0.001 s, no computation delay, current limit 0.5 A, K_i=" in text
    assert f"spectral radius {np.max(np.abs(law.poles)):.6g}" in text
    loop = arso.closed_loop(law, arso.design_arso(CHAIN, POLES, dt=1e-3), CHAIN)
    text = one_line(loop)
    radius = np.max(np.abs(np.linalg.eigvals(loop.A)))
    assert f"{loop.A.shape[0]} states, spectral radius {radius:.6g} " in text
    assert ("(stable)" in text) == (radius < 1)
