"""State feedback design and its true closed loop with the estimator in it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.signal

import arso
from arso.feedback_design import EstimateFeedback, closed_loop, lqr_design
from arso.simulate import Reference, Scenario, perturb, simulate_plant

CHAIN = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0, 250.0, 350.0], [0.1, 0.08, 0.12])
POLES = [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j, -100 + 150j, -100 - 150j]
TS = 1e-3


def _step(height: float) -> Reference:
    return Reference("step", lambda t: np.full_like(np.asarray(t, dtype=float), height), lambda t: np.zeros_like(np.asarray(t, dtype=float)))


def test_lqr_gain_satisfies_the_discrete_riccati_optimality_against_python_control() -> None:
    control = pytest.importorskip("control")
    fb = lqr_design(CHAIN, TS)
    model = CHAIN.full_model(outputs=("x_a",))
    sysd = control.c2d(control.ss(model.A, model.B, np.eye(8), np.zeros((8, 1))), TS, method="zoh")
    q = np.diag(np.tile([1e6, 1e2], 4))
    q[6, 6] *= 10
    k, _, _ = control.dlqr(sysd.A, sysd.B, q, 1e3)
    np.testing.assert_allclose(fb.K, np.asarray(k)[0], rtol=1e-6)


def test_integral_gain_is_the_lqr_gain_of_the_augmented_model_against_python_control() -> None:
    control = pytest.importorskip("control")
    fb = lqr_design(CHAIN, TS, delay=True, integral=True, integral_weight=2e9)
    model = CHAIN.full_model(outputs=("x_a",))
    sysd = control.c2d(control.ss(model.A, model.B, np.eye(8), np.zeros((8, 1))), TS, method="zoh")
    # [x, p, z]: p the pending command, z⁺ = z + Ts (r − x_3).
    a = np.zeros((10, 10))
    a[:8, :8], a[:8, 8] = sysd.A, np.asarray(sysd.B)[:, 0]
    a[9, 6], a[9, 9] = -TS, 1.0
    b = np.eye(10)[:, [8]]
    q = np.diag(np.concatenate([np.tile([1e6, 1e2], 4), [0.0, 2e9]]))
    q[6, 6] *= 10
    k, _, _ = control.dlqr(a, b, q, 1e3)
    k = np.asarray(k)[0]
    np.testing.assert_allclose(fb.K, k[:8], rtol=1e-6)
    assert fb.k_delay == pytest.approx(k[8], rel=1e-6) and fb.K_i == pytest.approx(-k[9], rel=1e-6) and fb.K_i > 0


def test_reference_gain_puts_the_last_mass_at_the_reference_on_the_true_state() -> None:
    for delay, integral in ((False, False), (True, False), (True, True)):
        fb = lqr_design(CHAIN, TS, delay=delay, integral=integral)
        rec = simulate_plant(CHAIN, Scenario(reference=_step(0.01), duration=3.0, fade_in=0.0, encoder_resolution=0.0),
                             controller=EstimateFeedback(fb, source="true"))
        assert abs(rec.x_true[-1, 6] - 0.01) < 1e-6
        assert np.max(np.abs(rec.x_true[-200:, 1::2])) < 1e-6


@pytest.mark.parametrize(("delay", "integral"), [(False, False), (True, False), (False, True), (True, True)])
def test_augmented_matrix_equals_the_time_domain_simulation(delay: bool, integral: bool) -> None:
    """The closed-loop matrix, iterated, reproduces the simulator running the estimator and controller."""
    design = arso.design_arso(CHAIN, POLES, TS, hold="zoh" if not delay else "foh")
    fb = lqr_design(CHAIN, TS, delay=delay, integral=integral, integral_weight=1e11 if integral else None)
    true = perturb(CHAIN, 0.1, np.random.default_rng(5))
    loop = closed_loop(fb, design, CHAIN, plant=true)
    scenario = Scenario(reference=_step(0.005), duration=0.4, fade_in=0.0, encoder_resolution=0.0)

    rec = simulate_plant(true, scenario, controller=EstimateFeedback(fb, design, CHAIN))
    n = len(rec.t)
    _, _, states = scipy.signal.dlsim((loop.A, loop.B.reshape(-1, 1), np.eye(loop.A.shape[0]), np.zeros((loop.A.shape[0], 1)), TS),
                                      np.full(n, 0.005))
    np.testing.assert_allclose(states[:, :8], rec.x_true, rtol=0, atol=1e-9 * np.abs(rec.x_true).max())
    if integral:  # the matrix's last state is the integral, and it moved
        assert np.abs(states[:, -1]).max() > 1e-6


def test_integral_action_is_a_state_of_the_true_loop_and_decides_its_stability() -> None:
    design = arso.design_arso(CHAIN, POLES, TS)
    plain = closed_loop(lqr_design(CHAIN, TS, delay=True), design, CHAIN)
    pi = lqr_design(CHAIN, TS, delay=True, integral=True)
    loop = closed_loop(pi, design, CHAIN)
    assert loop.A.shape[0] == plain.A.shape[0] + 1 and loop.poles.size == loop.design_poles.size
    assert loop.stable and loop.modulus_margin > 0.5
    # The separated prediction holds the augmented design's poles, the integral's among them.
    np.testing.assert_allclose(np.sort_complex(pi.poles), np.sort_complex(loop.design_poles[:pi.poles.size]))
    # The integral alone (a huge K_i) destabilises the true loop though K is unchanged.
    hot = dataclasses.replace(pi, K_i=1e3 * pi.K_i)
    assert not closed_loop(hot, design, CHAIN).stable


def test_conditional_integration_limits_the_overshoot_after_saturation() -> None:
    """A long move against a tight current limit: plain integration winds up, conditional does not."""

    class Plain(type(lqr_design(CHAIN, TS))):  # type: ignore[misc]
        def update(self, x_hat, reference, pending=0.0, integral=0.0):  # type: ignore[no-untyped-def]
            u, _ = super().update(x_hat, reference, pending, integral)
            return u, integral + self.sample_time * (reference - float(np.asarray(x_hat)[self.integral_index]))

    pi = lqr_design(CHAIN, TS, delay=True, current_limit=0.05, integral=True)
    plain = Plain(**{f.name: getattr(pi, f.name) for f in dataclasses.fields(pi)})
    scenario = Scenario(reference=_step(0.02), duration=2.0, fade_in=0.0, encoder_resolution=0.0)
    overshoot = {}
    for name, law in (("conditional", pi), ("plain", plain)):
        rec = simulate_plant(CHAIN, scenario, controller=EstimateFeedback(law, source="true"))
        assert np.max(np.abs(rec.i_command)) == pytest.approx(0.05)  # the move saturates
        overshoot[name] = np.max(rec.x_true[:, 6]) - 0.02
    assert overshoot["conditional"] < 0.1 * overshoot["plain"]


def test_closed_loop_stability_is_decided_by_the_true_augmented_matrix() -> None:
    design = arso.design_arso(CHAIN, POLES, TS)
    fb = lqr_design(CHAIN, TS, delay=True)
    loop = closed_loop(fb, design, CHAIN)
    assert loop.stable and loop.spectral_radius < 1
    assert loop.modulus_margin > 0.5 and loop.phase_margin_deg > 30 and abs(loop.gain_margin_db) > 6
    # Separation is not exact: the true poles differ from the two designs' poles.
    assert loop.poles.size == loop.design_poles.size
    assert np.max(np.abs(np.sort_complex(loop.poles) - np.sort_complex(loop.design_poles))) > 1e-6
    # An aggressive law: stable on the nominal plant through the estimator and with the true
    # state fed back on a 10 % mismatched plant, yet unstable with the estimator on that plant.
    hot = lqr_design(CHAIN, TS, R=1.0, delay=True)
    true = perturb(CHAIN, 0.1, np.random.default_rng(1))
    assert closed_loop(hot, design, CHAIN).stable
    phi, gam = scipy.signal.cont2discrete((true.full_model().A, true.full_model().B, np.eye(8), np.zeros((8, 1))), TS)[:2]
    a = np.block([[phi, gam], [-hot.K.reshape(1, -1), np.array([[-hot.k_delay]])]])
    assert np.max(np.abs(np.linalg.eigvals(a))) < 1
    assert not closed_loop(hot, design, CHAIN, plant=true).stable


def test_bad_input_is_refused_with_the_argument_named() -> None:
    with pytest.raises(ValueError, match="dt must be a positive sample time"):
        lqr_design(CHAIN, 0.0)
    with pytest.raises(ValueError, match="integral_weight must be a positive weight"):
        lqr_design(CHAIN, TS, integral=True, integral_weight=-1.0)
    with pytest.raises(ValueError, match="integral_limit must be a positive current"):
        lqr_design(CHAIN, TS, integral=True, integral_limit=0.0)
    with pytest.raises(ValueError, match="need integral=True"):
        lqr_design(CHAIN, TS, integral_limit=1.0)
    with pytest.raises(ValueError, match=r"Q must be a finite \(8, 8\) matrix"):
        lqr_design(CHAIN, TS, Q=np.eye(3))
    with pytest.raises(ValueError, match="R must be a positive weight"):
        lqr_design(CHAIN, TS, R=-1.0)
    with pytest.raises(ValueError, match="current_limit must be a positive current"):
        lqr_design(CHAIN, TS, current_limit=0.0)
    with pytest.raises(ValueError, match="sample times differ"):
        closed_loop(lqr_design(CHAIN, 2e-3), arso.design_arso(CHAIN, POLES, TS), CHAIN)
