"""Tests of arso.designs, arso.lag and arso.kalman_design.

The lag-compensation derivation is checked against the runtime's equations in NumPy
(``tests/reference.py``, which needs no compiled extension); the build() tests then check
the extension against the same reference.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any, Callable

import numpy as np
import pytest
import scipy.linalg
from hypothesis import assume, example, given, reject
from hypothesis import strategies as st

import arso
import reference
from arso.designs import (PAPER_M, DOBParams, ObserverDesign, RFOBParams, design_arso, design_paper_form,
                         paper_error_matrix, paper_gain_to_state_gain, runtime_model, state_gain_to_paper_gain)
from arso.discretize import c2d_hold
from arso.kalman_design import NoiseModel, kalman_encoder, kalman_gain, kalman_reaction, reaction_noise_variance
from arso.lag import dob_error_model, design_lag_compensated, lag_model
from arso.models import LinearModel, MassSpringChain
from arso.observability import observability
from arso.placement import match_poles
from checks import assert_placed, raises_naming
from strategies import FAST, FILTER_BANDWIDTH, QUICK, SAMPLE_TIMES, physical_chains, stable_pole_sets

TS = 1e-3
REL = 1e-8


def chain(n: int = 3, damping: float = 0.05) -> MassSpringChain:
    # Paper's Table I masses and force constant; springs/dampers are not in the paper.
    return MassSpringChain(0.059, 6.43, [0.019] * n, [100.0] * n, [damping] * n)


# --------------------------------------------------------------------------------------
# The runtime's equations in NumPy: tests/reference.py (docs/runtime.md)


def reference_observer(design: ObserverDesign, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The design's linear observer from a zero prior, as the runtime runs it."""
    return reference.run_observer(u, y, design.phi, design.gamma0, design.gamma1, design.c, design.d, design.k,
                                  design.form, np.zeros(design.nstates))


def reference_estimator(design: ObserverDesign, x_a: np.ndarray, i_a: np.ndarray) -> dict[str, np.ndarray]:
    """DOB -> RFOB -> observer of a design, as the runtime runs them."""
    assert design.dob is not None and design.rfob is not None
    return reference.run_estimator(x_a, i_a, dob_reference_params(design.dob, design.sample_time),
                                   rfob_reference_params(design.rfob, design.sample_time),
                                   dict(phi=design.phi, gamma0=design.gamma0, gamma1=design.gamma1, c=design.c,
                                        d=design.d, k=design.k, form=design.form, x0=np.zeros(design.nstates)))


def dob_reference_params(p: DOBParams, ts: float) -> dict[str, Any]:
    return dict(mass=p.mass, force_constant=p.force_constant, bandwidth=p.bandwidth, sample_time=ts, order=p.order)


def rfob_reference_params(p: RFOBParams, ts: float) -> dict[str, Any]:
    return dict(delta_mass=p.mass_error, delta_force_constant=p.force_constant_error, viscous=p.viscous,
                coulomb=p.coulomb, smoothing_velocity=p.coulomb_velocity, bandwidth=p.bandwidth, sample_time=ts)


def truth(ch: MassSpringChain, n: int = 1500, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact samples of the full chain driven by a held current (a chirp through the resonances)."""
    full = ch.full_model(outputs=("x_a",))
    phi, g, _ = c2d_hold(full, TS, "zoh")
    t = np.arange(n) * TS
    f = 2.0 + 28.0 * t / t[-1]
    i_a = 0.2 * np.sin(2 * np.pi * np.cumsum(f) * TS) + 0.05 * np.random.default_rng(seed).standard_normal(n)
    X = np.zeros((n, full.nstates))
    x = np.zeros(full.nstates)
    x[0::2] = 1e-3  # a displaced start, so the estimates start wrong
    x[1] = 0.02
    for k in range(n):
        X[k] = x
        x = phi @ x + g[:, 0] * i_a[k]
    return X, i_a, t


# --------------------------------------------------------------------------------------
# Paper form


@pytest.mark.parametrize("convention", ["paper", "opposite"])
@pytest.mark.parametrize("view", ["plant", "full"])
def test_paper_form_equals_state_form(convention: str, view: str) -> None:
    ch = chain(3)
    n = 6 if view == "plant" else 8
    M = np.random.default_rng(1).uniform(-0.5, 0.5, n)
    E = paper_error_matrix(ch, M, convention=convention)
    k, c = (100.0, 0.05) if convention == "paper" else (-100.0, -0.05)
    obs = 0 if view == "plant" else 2
    A = ch.plant_model().A if view == "plant" else ch.full_model().A
    L = np.eye(n)[obs]
    Mp = paper_gain_to_state_gain(M, c, obs)
    C = (-k * L - c * L @ A).reshape(1, n)
    np.testing.assert_allclose(E, A - Mp @ C, rtol=1e-12, atol=1e-12 * np.abs(A).max())
    # and back
    np.testing.assert_allclose(state_gain_to_paper_gain(Mp, c, obs).ravel(), M, rtol=1e-14, atol=1e-16)


@pytest.mark.filterwarnings("error::scipy.linalg.LinAlgWarning")
def test_paper_error_matrix_with_a_large_gain_is_exact_and_quiet() -> None:
    """Fast poles on a soft chain give M entries of 1e8, so I - c M L has a condition number of
    7e15 although 1 - c L M = 0.18: a general solve printed scipy's LinAlgWarning (rcond 1.4e-16)
    for this chain, found by the random-chain test below."""
    ch = MassSpringChain(0.08, 5.004567604971146, (0.05736126991895466, 0.059, 0.04428592671349045), (50.0,) * 3,
                         (0.20894200580604722, 2.1469187818419696e-52, 0.13840424868316428))
    s = np.array([-395.07168232065885, -566.1894268994602, -811.4235504040732])
    poles = np.concatenate([s + 0.1571121j * s, s - 0.1571121j * s])
    d = design_paper_form(ch, poles)
    assert float(np.max(np.abs(d.M))) > 1e8
    E = paper_error_matrix(ch, d.M)
    np.testing.assert_allclose(E, d.A - d.state_gain @ d.C, rtol=0, atol=1e-14 * np.abs(E).max())
    lam = match_poles(scipy.linalg.eigvals(E), poles)
    np.testing.assert_allclose(lam, poles, rtol=1e-9)


def test_gain_transform_round_trip_numerically() -> None:
    rng = np.random.default_rng(2)
    for _ in range(50):
        M = rng.normal(size=8)
        c = rng.uniform(0.0, 1.0)
        if abs(1 - c * M[0]) < 1e-3:
            continue
        np.testing.assert_allclose(state_gain_to_paper_gain(paper_gain_to_state_gain(M, c), c).ravel(), M, rtol=1e-12)
        np.testing.assert_allclose(paper_gain_to_state_gain(state_gain_to_paper_gain(M, c), c).ravel(), M, rtol=1e-12)
    with pytest.raises(ValueError, match="singular"):
        paper_gain_to_state_gain([2.0, 0.0], 0.5)


def test_paper_M_is_not_hurwitz_for_plausible_springs() -> None:
    # The paper reports slowest eigenvalues -18.51 +- 1.92i for its M but gives no springs.
    # With k = 100 N/m, c = 0.05 N s/m on every link the error matrix is unstable under both
    # sign conventions and both readings of L (x_1 of our order; x_a, the literal
    # L = [1 0 ... 0] of the actuator-first order; x_1 of the plant-first order).
    ch = chain(3)
    worst = {}
    for conv in ("paper", "opposite"):
        for label, kw in (("x1", {}), ("literal", {"observed": 0})):
            e = np.linalg.eigvals(paper_error_matrix(ch, PAPER_M, convention=conv, **kw))
            worst[(conv, label)] = e.real.max()
        pf = ch.full_model(order="plant-first")
        e = np.linalg.eigvals(paper_error_matrix(pf, PAPER_M, stiffness=100.0, damping=0.05, convention=conv))
        worst[(conv, "plant-first")] = e.real.max()
        assert not np.any(np.abs(e - (-18.51 + 1.92j)) < 1.0)
    assert all(v > 0 for v in worst.values())
    assert worst[("paper", "x1")] == pytest.approx(57.47, abs=0.01)
    assert worst[("paper", "plant-first")] == pytest.approx(99.59, abs=0.01)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_design_paper_form_places_paper_matrix_poles(n: int) -> None:
    ch = chain(n)
    poles = -np.linspace(80.0, 300.0, 2 * n)
    d = design_paper_form(ch, poles)
    E = paper_error_matrix(ch, d.M)
    ach = match_poles(np.linalg.eigvals(E), d.requested_poles)
    np.testing.assert_allclose(ach, d.requested_poles, rtol=REL)
    np.testing.assert_allclose(d.achieved_poles, d.requested_poles, rtol=REL)
    # continuous design + discretisation: runtime error poles at exp(p Ts) exactly
    for hold in ("zoh", "foh"):
        dd = d.discretize(TS, hold)
        z = match_poles(np.linalg.eigvals(dd.error_matrix), np.exp(d.requested_poles * TS))
        np.testing.assert_allclose(z, np.exp(d.requested_poles * TS), rtol=REL)


def test_design_paper_form_full_view() -> None:
    ch = chain(3)
    poles = [-150 + 50j, -150 - 50j] + list(-np.linspace(100.0, 300.0, 6))
    d = design_paper_form(ch, poles, view="full")
    # The 8-state closed loop is sensitive (eigenvector condition ~1.5e9, |M| ~ 1e5-1e6):
    # the state-form placement meets 1e-8 (6e-9), but forming (I - cML)^-1 (A + kML) from
    # the large M costs two more digits, so the paper-form check is at 1e-6.
    assert d.placement.pole_error < REL
    np.testing.assert_allclose(d.achieved_poles, d.requested_poles, rtol=1e-6)
    with pytest.raises(ValueError, match="derivative of the observed position"):
        design_paper_form(ch, [-100.0] * 8, view="full", observed=1)  # L = v_a: L A is no state


# --------------------------------------------------------------------------------------
# Discrete ARSO


@pytest.mark.parametrize("n", [1, 2, 3])
@pytest.mark.parametrize("form", ["predictor", "current"])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_design_arso_poles_and_error_dynamics(n: int, form: str, hold: str) -> None:
    ch = chain(n)
    poles = [-200 + 80j, -200 - 80j] + list(-np.linspace(150.0, 350.0, 2 * n - 2))
    d = design_arso(ch, poles, TS, form, hold)  # type: ignore[arg-type]
    z = np.exp(np.asarray(poles) * TS)
    ach = match_poles(np.linalg.eigvals(d.phi - d.predictor_gain @ d.c), z)
    np.testing.assert_allclose(ach, z, rtol=REL)
    assert d.k.shape == (2 * n, 1) and d.gamma0.shape == (2 * n, 3) and d.d.shape == (1, 3)
    assert not np.any(d.gamma0[:, 2]) and (hold == "foh") == bool(np.any(d.gamma1))
    # Run the runtime's observer equations on data from the same discrete model: the prior
    # error follows (Phi - K_pred C)^k exactly, whatever the hold.
    rm = runtime_model(ch, TS, hold)  # type: ignore[arg-type]
    rng = np.random.default_rng(n)
    u = np.column_stack([1e-3 * np.cumsum(rng.normal(size=300)) * 0.01, rng.normal(size=300) * 0.01, np.zeros(300)])
    x0 = rng.normal(size=2 * n) * 1e-3
    xs, ys = rm.simulate(u, x0)
    est = reference_observer(d, u, ys)
    # predictor: x - x_hat = (Phi - K C)^k x0; current: posterior error
    # ((I - K C) Phi)^k (I - K C) x0 (the first prior is x0 = 0 against x[0]).
    ikc = np.eye(2 * n) - d.k @ d.c
    F = d.error_matrix if form == "predictor" else ikc @ d.phi
    e = x0.copy() if form == "predictor" else ikc @ x0
    for k in range(40):
        np.testing.assert_allclose(xs[k] - est[k], e, atol=1e-9 * np.abs(x0).max())
        e = F @ e


def test_design_arso_options() -> None:
    ch = chain(2)
    d = design_arso(ch, np.exp(-np.array([100.0, 200, 300, 400]) * TS), TS, pole_domain="z")
    np.testing.assert_allclose(np.sort(d.achieved_poles.real), np.sort(np.exp(-np.array([100.0, 200, 300, 400]) * TS)),
                               rtol=REL)
    assert d.requested_poles_s is None
    d = design_arso(ch, [-300.0] * 6, TS, view="full")
    assert d.nstates == 6 and np.any(d.gamma0[:, 2]) and not np.any(d.gamma1[:, 2])
    assert d.dob == DOBParams(0.059, 6.43) and d.rfob == RFOBParams()
    with pytest.raises(ValueError, match="form must be"):
        design_arso(ch, [-300.0] * 4, TS, "filter")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="poles must have 4"):
        design_arso(ch, [-300.0] * 5, TS)
    with pytest.raises(ValueError, match="dob must be given"):
        design_arso(ch.plant_model(), [-300.0] * 4, TS)
    with pytest.raises(ValueError, match="order"):
        DOBParams(0.05, 5.0, order=4)
    with pytest.raises(ValueError, match="viscous"):
        RFOBParams(viscous=-1.0)


# --------------------------------------------------------------------------------------
# Lag compensation


@pytest.mark.parametrize("order", [2, 3])
def test_dob_error_poles_at_exp_minus_g_ts(order: int) -> None:
    dm = dob_error_model(DOBParams(0.059, 6.43, 628.0, order), TS)
    ev = np.linalg.eigvals(dm.jz @ dm.F)
    # a Jordan block of size 'order': centroid exact, spread ~ eps^(1/order)
    assert abs(np.mean(ev) - np.exp(-628.0 * TS)) < 1e-12
    assert np.max(np.abs(ev - np.exp(-628.0 * TS))) < 1e-4


@pytest.mark.parametrize("order", [2, 3])
def test_lag_model_equals_runtime_exactly(order: int) -> None:
    # Full view: the chain is driven by the held current, so the sampled model is exact and
    # the augmented model must reproduce the runtime's f_hat to rounding.
    ch = chain(3)
    X, i_a, _ = truth(ch)
    dob = DOBParams(0.059, 6.43, 628.0, order)
    design = design_arso(ch, [-300.0] * 6, TS, dob=dob)
    ref = reference_estimator(design, X[:, 0], i_a)
    lm = lag_model(ch, TS, dob=dob, view="full")
    z0 = np.zeros(lm.nstates)
    z0[:8] = X[0]
    z0[9] = X[0, 1]  # DOB starts with x_hat = x_a[0], v_hat = 0: error [0, v_a[0] (, 0)]
    u = np.column_stack([np.zeros((len(i_a), 2)), i_a])
    _, fhat = lm.simulate(u, z0)
    scale = np.abs(ref["f_reac"]).max()
    assert scale > 0.05
    np.testing.assert_allclose(fhat, ref["f_reac"], rtol=0, atol=1e-9 * scale)
    # the plain (unfiltered) model force is visibly different: the lag is real
    assert np.abs(X @ ch.reaction_row()[0] - ref["f_reac"]).max() > 0.1 * scale


@pytest.mark.parametrize("order", [2, 3])
def test_lag_model_is_minimal_and_cascade_cancels_at_one(order: int) -> None:
    ch = chain(2)
    dob = DOBParams(0.059, 6.43, 628.0, order)
    m = lag_model(ch, TS, "foh", dob)
    cas = lag_model(ch, TS, "foh", dob, minimal=False)
    assert m.nstates == 4 + order + 1 and cas.nstates == m.nstates + 2
    rep_m = observability(LinearModel(m.phi, m.gamma0, m.c, m.d, TS))
    rep_c = observability(LinearModel(cas.phi, cas.gamma0, cas.c, cas.d, TS))
    assert rep_m.is_observable
    assert rep_c.rank == m.nstates
    assert [abs(u.eigenvalue - 1.0) < 1e-9 for u in rep_c.unobservable] == [True]
    for z in (np.exp(1j * w * TS) for w in (5.0, 60.0, 300.0, 1500.0)):
        h = [r.c @ np.linalg.solve(z * np.eye(r.nstates) - r.phi, r.gamma0 + z * r.gamma1) for r in (m, cas)]
        np.testing.assert_allclose(h[0], h[1], rtol=1e-9, atol=1e-12 * np.abs(h[1]).max())


def test_lag_model_plant_view_tracks_runtime() -> None:
    # Plant view: inputs x_a and the true v_a with a first-order hold. The augmented model's
    # f_hat follows the runtime's f_hat closely; the unfiltered model force does not.
    ch = chain(3)
    X, i_a, _ = truth(ch)
    design = design_arso(ch, [-300.0] * 6, TS)
    ref = reference_estimator(design, X[:, 0], i_a)
    u = np.column_stack([X[:, 0], X[:, 1], i_a])
    errs = {}
    for hold in ("zoh", "foh"):
        lm = lag_model(ch, TS, hold)
        z0 = np.zeros(lm.nstates)
        z0[:6] = X[0, 2:]
        z0[7] = X[0, 1]
        _, fhat = lm.simulate(u, z0)
        errs[hold] = np.abs(fhat - ref["f_reac"])[200:].max()
    plain = np.abs(X @ ch.reaction_row()[0] - ref["f_reac"])[200:].max()
    scale = np.abs(ref["f_reac"]).max()
    assert errs["foh"] < 0.01 * scale
    assert errs["foh"] < errs["zoh"] < plain
    assert plain > 0.1 * scale


@pytest.mark.parametrize("form", ["predictor", "current"])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_design_lag_compensated_places(form: str, hold: str) -> None:
    ch = chain(3)
    d = design_lag_compensated(ch, [-250.0 + 50j, -250.0 - 50j, -200.0, -220.0, -240.0, -260.0], TS, form, hold)  # type: ignore[arg-type]
    assert d.nstates == 9 and d.state_names[-3:] == ("e_x", "e_v", "f_hat")
    z = np.exp(np.array([-250.0 + 50j, -250.0 - 50j, -200.0, -220.0, -240.0, -260.0, -628.0, -628.0, -628.0]) * TS)
    # 1e-8 relative, except where the pole's own condition number kappa (balanced
    # coordinates) makes that unrepresentable in double precision: one rounding of the
    # closed-loop matrix moves a simple pole by kappa eps ||A||. Here the pole at
    # exp(-240 Ts) has kappa ~3e7, i.e. a floor of 2.4e-8; the others are below 1e-8.
    Ab, _ = scipy.linalg.matrix_balance(d.error_matrix, permute=False, separate=True)
    w, vl, vr = scipy.linalg.eig(Ab, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.abs(np.sum(vl.conj() * vr, axis=0))
    floor = kappa * np.finfo(float).eps * np.linalg.norm(Ab, 2)
    order = [int(np.argmin(np.abs(w - a))) for a in match_poles(w, z)]
    ach = w[order]
    for lam in np.unique(z):
        same = z == lam
        tol = REL * abs(lam) if same.sum() > 1 else max(REL * abs(lam), 2.0 * floor[order][same][0])
        assert abs(np.mean(ach[same]) - lam) <= tol
    with pytest.raises(ValueError, match="poles must have 9"):
        design_lag_compensated(ch, [-100.0] * 7, TS)


# --------------------------------------------------------------------------------------
# Kalman


def riccati_residual(d: ObserverDesign, Q: np.ndarray | None = None) -> None:
    P = d.covariance
    assert P is not None
    np.testing.assert_allclose(P, P.T, atol=1e-15 * np.abs(P).max())
    assert np.linalg.eigvalsh(P).min() > -1e-9 * np.abs(P).max()
    assert np.abs(d.achieved_poles).max() < 1.0


@pytest.mark.parametrize("lag", [False, True])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_kalman_reaction(lag: bool, hold: str) -> None:
    ch = chain(3)
    dc = kalman_reaction(ch, TS, "current", hold, lag=lag)  # type: ignore[arg-type]
    dp = kalman_reaction(ch, TS, "predictor", hold, lag=lag)  # type: ignore[arg-type]
    np.testing.assert_allclose(dp.k, dc.phi @ dc.k, rtol=1e-10, atol=1e-14 * np.abs(dp.k).max())
    riccati_residual(dc)
    assert dc.nstates == (9 if lag else 6)
    assert dc.method == ("kalman-lag-compensated" if lag else "kalman-reaction")


def test_kalman_gain_solves_the_riccati_equation() -> None:
    ch = chain(2)
    rm = runtime_model(ch, TS, "foh")
    G = np.zeros((4, 2))
    G[1, 0] = G[3, 1] = TS / 0.019
    Q = G @ G.T * 0.05**2
    R = np.array([[1e-4]])
    kp, kc, P = kalman_gain(rm.phi, rm.c, Q, R)
    S = rm.c @ P @ rm.c.T + R
    lhs = rm.phi @ P @ rm.phi.T - rm.phi @ P @ rm.c.T @ np.linalg.solve(S, rm.c @ P @ rm.phi.T) + Q
    np.testing.assert_allclose(lhs, P, atol=1e-10 * np.abs(P).max())
    np.testing.assert_allclose(kp, rm.phi @ kc, rtol=1e-12)


@pytest.mark.parametrize(("function", "a", "where"), [
    # A velocity output cannot see the position of a double integrator: the mode at s = 0
    # (z = 1) keeps its eigenvalue under any gain. scipy's continuous solver returned a
    # finite P (1e15 on the position) and lqe a gain that left the pole at 0.
    (arso.lqe, [[0.0, 1.0], [0.0, 0.0]], r"eigenvalue s = 0\+0j \(Re >= 0\)"),
    (arso.dlqe, [[1.0, 1e-3], [0.0, 1.0]], r"eigenvalue z = 1\+0j \(\|z\| = 1 >= 1\)"),
])
def test_lqe_and_dlqe_refuse_an_undetectable_pair_naming_the_mode(function: Callable[..., Any], a: list[list[float]],
                                                                  where: str) -> None:
    raises_naming(ValueError, r"^A, C: the pair is not detectable: the static mode, " + where,
                  lambda: function(a, [[0.0], [1.0]], [[0.0, 1.0]], [[1.0]], [[1.0]]))
    # The same pair with the position seen is detectable and the gain stabilises.
    _, _, poles = function(a, [[0.0], [1.0]], [[1.0, 0.0]], [[1.0]], [[1.0]])
    assert np.all(poles.real < 0.0) if function is arso.lqe else np.all(np.abs(poles) < 1.0)


@pytest.mark.parametrize("disturbance", [False, True])
def test_kalman_encoder(disturbance: bool) -> None:
    ch = chain(3)
    d = kalman_encoder(ch, TS, disturbance=disturbance)
    assert d.dob is None and d.rfob is None and d.output == "x_a"
    assert d.nstates == 8 + int(disturbance)
    assert not np.any(d.gamma0[:, :2]) and not np.any(d.gamma1) and np.any(d.gamma0[:, 2])
    riccati_residual(d)
    if disturbance:
        # a constant force on the actuator is estimated without bias: run on exact data
        full = ch.full_model(outputs=("x_a",))
        phi, g, _ = c2d_hold(LinearModel(full.A, np.hstack([full.B, -np.eye(8)[:, [1]] / 0.059]), full.C,
                                         np.zeros((1, 2))), TS, "zoh")
        x = np.zeros(8)
        u, y = np.zeros((3000, 3)), np.zeros(3000)
        for k in range(3000):
            u[k, 2] = 0.1 * np.sin(2 * np.pi * 3 * k * TS)
            y[k] = x[0]
            x = phi @ x + g @ np.array([u[k, 2], 0.2])
        est = reference_observer(d, u, y)[-1]
        assert est[-1] == pytest.approx(0.2, rel=1e-3)


def test_reaction_noise_variance_monte_carlo() -> None:
    # A free actuator (f_reac = 0) with encoder quantisation-like noise and current noise:
    # the variance of the runtime's f_hat equals the lag model's prediction.
    ch = chain(3)
    noise = NoiseModel(encoder_resolution=1e-6, current_noise=0.01)
    pred = reaction_noise_variance(lag_model(ch, TS), noise)
    rng = np.random.default_rng(5)
    n = 60000
    x, v = 0.0, 0.0
    x_a = np.zeros(n)
    for k in range(n):
        x_a[k] = x + rng.uniform(-0.5e-6, 0.5e-6)
        ni = 0.01 * rng.standard_normal()
        acc = 6.43 * ni / 0.059
        x, v = x + TS * v + acc * TS * TS / 2, v + acc * TS
    zero = np.zeros(n)  # no commanded current: the current noise moves the motor only
    vv, dh = reference.run_dob(x_a, zero, **dob_reference_params(DOBParams(0.059, 6.43), TS))
    f = reference.run_rfob(dh, vv, zero, **rfob_reference_params(RFOBParams(), TS))
    assert np.var(f[1000:]) == pytest.approx(pred, rel=0.06)


# --------------------------------------------------------------------------------------
# build(): needs the compiled extension


def test_build_estimator_matches_reference() -> None:
    import arso._core  # noqa: F401  (fails loudly when the extension is not built)

    ch = chain(3)
    X, i_a, _ = truth(ch, 600)
    for design in (design_arso(ch, [-300.0] * 6, TS, "current", "foh"),
                   design_lag_compensated(ch, [-250.0] * 6, TS, "predictor", "zoh",
                                          dob=DOBParams(0.059, 6.43, order=3)),
                   kalman_reaction(ch, TS, lag=True)):
        est = design.build()
        out = est.run(X[:, 0], i_a)
        ref = reference_estimator(design, X[:, 0], i_a)
        # The rounding floor of this comparison: the reference's own change when its inputs
        # move by one ulp. The repeated-pole lag design amplifies rounding to a few 1e-12 of
        # the peak, so a fixed 1e-12 passes or fails with the BLAS kernel numpy picks for the
        # CPU; ten times the floor still catches any real discrepancy (those are O(1)).
        one_ulp = float(np.finfo(float).eps)
        nudged = reference_estimator(design, X[:, 0] * (1 + one_ulp), i_a * (1 + one_ulp))
        for key in ("x_hat", "v_a", "d", "f_reac"):
            floor = float(np.abs(nudged[key] - ref[key]).max())
            atol = max(1e-12 * np.abs(ref[key]).max(), 10 * floor)
            np.testing.assert_allclose(out[key], ref[key], rtol=1e-9, atol=atol)


def test_build_encoder_baseline_is_linear_observer() -> None:
    import arso._core as core

    ch = chain(2)
    d = kalman_encoder(ch, TS, "current", disturbance=True)
    obs = d.build()
    assert isinstance(obs, core.LinearObserver)
    X, i_a, _ = truth(ch, 400)
    u = np.column_stack([X[:, 0], np.zeros(len(i_a)), i_a])
    out = obs.run(u, X[:, :1])
    expected = reference_observer(d, u, X[:, 0])
    np.testing.assert_allclose(out, expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())

# ---------------------------------------------------------------------------------------
# Properties over random valid and invalid input (hypothesis)


def run_design(design: arso.ObserverDesign, dtype: str, samples: int = 40) -> None:
    """build() works and a short run on random small signals stays finite."""
    rng = np.random.default_rng(0)
    x = 1e-5 * np.cumsum(rng.standard_normal(samples))
    i = 0.3 * rng.standard_normal(samples)
    est = design.build(dtype)
    if design.dob is None:  # encoder baseline: the bare observer, y = x_a
        u = np.column_stack([x, np.zeros(samples), i])
        out = est.run(u, x.reshape(-1, 1))
        assert out.shape == (samples, design.nstates) and np.all(np.isfinite(out))
        return
    res = est.run(x, i)
    assert res["x_hat"].shape == (samples, design.nstates)
    for key in ("x_hat", "v_a", "d", "f_reac"):
        assert np.all(np.isfinite(res[key])), key
    assert np.all(res["status"] == arso.status_codes()["Accepted"])


def assert_stable_design(design: arso.ObserverDesign) -> None:
    assert np.all(np.isfinite(design.k)) and design.k.shape == (design.nstates, 1)
    rho = float(np.max(np.abs(scipy.linalg.eigvals(design.error_matrix))))
    assert rho < 1.0
    assert np.max(np.abs(design.achieved_poles)) < 1.0


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["zoh", "foh"]),
       st.sampled_from(["s", "z"]), st.sampled_from(["float64", "float32"]), st.data())
def test_design_arso_random_chains(chain: arso.MassSpringChain, dt: float, form: str, hold: str, domain: str,
                                   dtype: str, data: st.DataObject) -> None:
    _, poles = data.draw(stable_pole_sets(2 * chain.nmasses))
    given_poles = poles if domain == "s" else list(np.exp(np.asarray(poles) * dt))
    d = arso.design_arso(chain, given_poles, dt, form, hold, pole_domain=domain)  # type: ignore[arg-type]
    assert d.method == "arso" and d.form == form and d.nstates == 2 * chain.nmasses
    if domain == "s":  # the same poles given as z = exp(p Ts) make the same design
        same = arso.design_arso(chain, np.exp(np.asarray(poles) * dt), dt, form, hold,  # type: ignore[arg-type]
                                pole_domain="z")
        np.testing.assert_array_equal(same.k, d.k)
    assert d.placement is not None
    assert_placed(d.placement, d.phi - d.placement.gain @ d.c)
    assert_stable_design(d)
    run_design(d, dtype)


@FAST
@given(physical_chains(), st.data())
@pytest.mark.filterwarnings("error::scipy.linalg.LinAlgWarning")  # 45 of 3000 chains printed it before the closed form
def test_design_paper_form_random_chains(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    _, poles = data.draw(stable_pole_sets(2 * chain.nmasses))
    d = arso.design_paper_form(chain, poles)
    assert_placed(d.placement, d.A - d.placement.gain @ d.C)
    assert np.all(d.achieved_poles.real < 0.0)
    # Paper form and state form have the same error dynamics (eq. 14).
    err = arso.paper_error_matrix(chain, d.M)
    lam = arso.match_poles(scipy.linalg.eigvals(err), d.requested_poles)
    assert np.all(np.isfinite(lam)) and np.all(lam.real < 0.0)


def test_paper_form_pole_on_the_links_zero_is_named() -> None:
    # Found by test_units_of_mass_and_force_scale_the_forces_only: 1 + c L M' =
    # prod(z - p) / prod(z - eig A) at z = -k1/c1 (here -100 rad/s), so a pole there leaves no
    # paper-form gain; the message named the internal M_state instead of the pole.
    chain = MassSpringChain(0.125, 1.0, (0.0625,) * 3, (50.0,) * 3, (0.5, 0.0, 0.0))
    raises_naming(ValueError, r"^poles: a pole at s = -k/c = -100 rad/s, the zero of the observed link's force",
                  lambda: design_paper_form(chain, [-100.0] * 6))
    model = chain.plant_model()
    for other in ([-150.0] * 6, [-50.0, -60 + 10j, -60 - 10j, -220.0, -285.0, -371.0]):
        d = design_paper_form(chain, other)
        den = np.prod(-100.0 - np.asarray(other)) / np.prod(-100.0 - scipy.linalg.eigvals(model.A))
        assert abs(den) > 1e-2  # far from the zero: the gain's rounding is far below 1e-9 of it
        np.testing.assert_allclose(1.0 + 0.5 * d.state_gain[0, 0], den.real, rtol=1e-9)


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]),
       st.booleans(), st.data())
def test_design_lag_compensated_random_chains(chain: arso.MassSpringChain, dt: float, form: str, dtype: str,
                                              augmented: bool, data: st.DataObject) -> None:
    # Plant poles at most half the filter bandwidth, so they stay a cluster apart from the
    # DOB/RFOB poles (at 628 rad/s when only the plant poles are given).
    nplant = 2 * chain.nmasses
    _, poles = data.draw(stable_pole_sets(nplant, top=FILTER_BANDWIDTH / 2))
    if augmented:
        # All 2N + 3 poles given: the filter states get distinct poles of their own.
        poles = poles + [complex(-FILTER_BANDWIDTH * 1.4**j) for j in range(3)]
    d = arso.design_lag_compensated(chain, poles, dt, form)  # type: ignore[arg-type]
    assert d.nstates == nplant + 3 and d.method == "arso-lag-compensated"
    assert d.placement is not None
    assert_placed(d.placement, d.phi - d.placement.gain @ d.c)
    assert_stable_design(d)
    run_design(d, dtype)


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]),
       st.sampled_from(["reaction", "reaction-lag", "encoder", "encoder-disturbance"]))
@pytest.mark.filterwarnings("error::scipy.linalg.LinAlgWarning")  # the noise model solves well on every chain
def test_kalman_designs_random_chains(chain: arso.MassSpringChain, dt: float, form: str, dtype: str,
                                      which: str) -> None:
    if which.startswith("reaction"):
        d = arso.kalman_reaction(chain, dt, form, lag=which.endswith("lag"))  # type: ignore[arg-type]
    else:
        d = arso.kalman_encoder(chain, dt, form, disturbance=which.endswith("disturbance"))  # type: ignore[arg-type]
    assert d.covariance is not None
    P = d.covariance
    assert P.shape == (d.nstates, d.nstates) and np.all(np.isfinite(P))
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-12 * float(np.max(np.abs(P))))
    assert float(np.min(scipy.linalg.eigvalsh(P))) >= -1e-9 * float(np.max(np.abs(P)))
    assert_stable_design(d)
    run_design(d, dtype)


@QUICK
@given(physical_chains(), SAMPLE_TIMES, st.data())
def test_designs_reject_invalid_pole_sets(chain: arso.MassSpringChain, dt: float, data: st.DataObject) -> None:
    n = 2 * chain.nmasses
    good = [-200.0 * 1.3**j for j in range(n)]
    fn = data.draw(st.sampled_from(["arso", "lag", "paper"]))
    what = data.draw(st.sampled_from(["count", "nan", "unstable-s", "unstable-z"]))
    if fn == "paper" and what == "unstable-z":
        what = "unstable-s"  # the paper form takes continuous poles only

    def call(poles: Any, domain: str = "s") -> Callable[[], Any]:
        if fn == "arso":
            return lambda: arso.design_arso(chain, poles, dt, pole_domain=domain)
        if fn == "lag":
            return lambda: arso.design_lag_compensated(chain, poles, dt, pole_domain=domain)
        return lambda: arso.design_paper_form(chain, poles)

    j = data.draw(st.integers(0, n - 1))
    if what == "count":
        wrong = data.draw(st.sampled_from([n - 1, n + 1]))
        raises_naming(ValueError, r"poles must have", call(good[:1] * wrong))
    elif what == "nan":
        bad = list(good)
        bad[j] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf, complex(np.nan, 1.0)]))
        raises_naming(ValueError, r"poles must be finite", call(bad))
    elif what == "unstable-s":
        bad = list(good)
        bad[j] = data.draw(st.sampled_from([0.0, 1e-6, 50.0, 0.0 + 0.0j]))
        raises_naming(ValueError, r"poles must be stable: got .* with Re >= 0", call(bad))
    else:
        bad = list(np.exp(np.asarray(good) * dt))
        bad[j] = data.draw(st.sampled_from([1.0, 1.0 + 1e-12, -1.0, 3.0]))
        raises_naming(ValueError, r"poles must be stable: got .* with \|z\| >= 1", call(bad, "z"))


@QUICK
@given(physical_chains(max_n=3), SAMPLE_TIMES, st.sampled_from(["arso", "lag", "paper", "kalman"]))
# An invisible mode decaying by 9.99e-10 per sample (damping 2^-9 N s/m, Ts = 1e-4 s): the test
# judged it by its continuous damping ratio (4e-7, "decays"), the Kalman design by |z| (refused).
@example(chain=MassSpringChain(0.125, 1.0, (0.0625, 0.0625, 0.09375), (50.0, 50.0, 1008.0), (0.0, 0.0, 0.001953125),
                               ground_stiffness=100.0, ground_damping=0.0), dt=1e-4, fn="kalman")
def test_designs_name_the_unobservable_mode(chain: arso.MassSpringChain, dt: float, fn: str) -> None:
    # Cut the chain after mass 1: masses 2..N move without the reaction force seeing them.
    assume(chain.nmasses >= 2)
    cut = arso.MassSpringChain(chain.actuator_mass, chain.force_constant, chain.masses,
                               (chain.stiffness[0], 0.0, *chain.stiffness[2:]),
                               (chain.damping[0], 0.0, *chain.damping[2:]), chain.ground_stiffness,
                               chain.ground_damping)
    poles = [-200.0 * 1.3**j for j in range(2 * cut.nmasses)]
    if fn == "arso":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_arso(cut, poles, dt))
    elif fn == "lag":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_lag_compensated(cut, poles, dt))
    elif fn == "paper":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_paper_form(cut, poles))
    else:
        # A Kalman filter needs only detectability: it fails exactly when an invisible mode
        # does not decay (no ground spring/damper on a cut-off part, or an undamped one).
        # "Does not decay" is judged per sample, as the design does: |z| = |exp(s Ts)| >=
        # 1 - 1e-9. Within rounding of that threshold either answer is right.
        rep = arso.observability(cut.plant_model())
        decay = [1.0 - abs(np.exp(m.eigenvalue * dt)) for m in rep.unobservable]
        assume(all(abs(x - 1e-9) > 1e-12 for x in decay))
        undetectable = any(x <= 1e-9 for x in decay)
        if undetectable:
            raises_naming(ValueError, r"not detectable: the .*mode", lambda: arso.kalman_reaction(cut, dt))
        else:
            assert_stable_design(arso.kalman_reaction(cut, dt))


@QUICK
@given(st.sampled_from(["mass", "force_constant", "bandwidth"]),
       st.sampled_from([0.0, -1.0, float("nan"), float("inf"), "x", None]))
def test_dob_params_reject_bad_values_naming_them(name: str, bad: Any) -> None:
    kwargs: dict[str, Any] = dict(mass=0.06, force_constant=6.0, bandwidth=628.0)
    kwargs[name] = bad
    exc = TypeError if isinstance(bad, str) or bad is None else ValueError
    raises_naming(exc, re.escape(name), lambda: arso.DOBParams(**kwargs))


@QUICK
@given(st.integers(1, 6), st.data())
def test_kalman_gain_rejects_bad_matrices_naming_them(n: int, data: st.DataObject) -> None:
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    phi = 0.5 * np.eye(n) + 0.1 * rng.standard_normal((n, n)) / n
    c = rng.standard_normal((1, n))
    Q = np.eye(n)
    R = np.eye(1)
    kp, kc, P = arso.kalman_gain(phi, c, Q, R)
    assert np.max(np.abs(scipy.linalg.eigvals(phi - kp @ c))) < 1.0
    np.testing.assert_allclose(kp, phi @ kc, rtol=1e-12, atol=1e-14)
    what = data.draw(st.sampled_from(["phi-shape", "c-shape", "Q-shape", "R-shape", "Q-nan", "R-neg", "Q-neg",
                                      "type"]))
    args: list[Any] = [phi, c, Q, R]
    if what == "phi-shape":
        args[0] = np.ones((n, n + 1))
        pattern = r"phi must be square"
    elif what == "c-shape":
        args[1] = np.ones((1, n + 1))
        pattern = rf"c must have shape \(p, {n}\)"
    elif what == "Q-shape":
        args[2] = np.eye(n + 1)
        pattern = rf"Q must have shape \({n}, {n}\)"
    elif what == "R-shape":
        args[3] = np.eye(2)
        pattern = r"R must have shape \(1, 1\)"
    elif what == "Q-nan":
        args[2] = Q * np.nan
        pattern = r"Q must be finite"
    elif what == "R-neg":
        args[3] = -R
        pattern = r"R must be positive definite"
    elif what == "Q-neg":
        args[2] = -Q
        pattern = r"Q must be positive semi-definite"
    else:
        args[0] = [["a"] * n] * n
        raises_naming(TypeError, r"phi must be a real numeric array", lambda: arso.kalman_gain(*args))
        return
    raises_naming(ValueError, pattern, lambda: arso.kalman_gain(*args))


# --- misuse that used to fail far from its cause -------------------------------------------

SMALL = MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])


@pytest.mark.parametrize("design", [
    lambda dt: design_arso(SMALL, [-300.0, -320.0], dt),
    lambda dt: design_lag_compensated(SMALL, [-300.0, -320.0], dt),
    lambda dt: kalman_reaction(SMALL, dt),
])
def test_a_sample_time_in_milliseconds_gets_a_units_hint(design: Callable[[float], Any]) -> None:
    with pytest.raises(ValueError, match=r"dt = 0.5 s puts the DOB bandwidth 628 rad/s above the Nyquist rate "
                                         r".*sample times are in seconds \(for 0.5 ms pass dt=0.0005\)"):
        design(0.5)


def test_the_encoder_kalman_filter_refuses_a_sample_time_in_milliseconds() -> None:
    # It has no DOB bandwidth to check against Nyquist: dt=1 designed a filter of the chain
    # aliased at 1 Hz, without a word.
    with pytest.raises(ValueError, match=r"^dt must be in s \(at most 0.1 s\), got 1.0 \(milliseconds typed as "
                                         r"seconds\? 1 kHz is 0.001\)$"):
        kalman_encoder(SMALL, 1.0)
    with pytest.raises(ValueError, match=r"^dt must be finite and positive \(in s\), got 0.0$"):
        kalman_encoder(SMALL, 0.0)
    assert kalman_encoder(SMALL, 0.1).sample_time == 0.1


def test_discrete_poles_without_pole_domain_get_a_hint() -> None:
    with pytest.raises(ValueError, match=r"inside the unit circle: for discrete poles pass pole_domain='z'"):
        design_arso(SMALL, [0.9, 0.8], TS)
    # Unstable continuous poles that are not plausible z-poles get no such hint.
    with pytest.raises(ValueError, match=r"poles must be stable: got \[300\] with Re >= 0 \(continuous poles "
                                         r"need Re < 0\)$"):
        design_arso(SMALL, [300.0, -320.0], TS)
    # And the reverse: continuous poles in rad/s given with pole_domain="z".
    with pytest.raises(ValueError, match=r"with \|z\| >= 1 \(discrete poles must lie inside the unit circle\); they "
                                         r"all have Re < 0, like continuous poles in rad/s: for continuous poles "
                                         r"pass pole_domain='s' \(the default\)$"):
        design_arso(SMALL, [-300.0, -320.0], TS, pole_domain="z")


def test_a_sample_time_too_short_for_double_precision() -> None:
    with pytest.raises(ValueError, match=r"bandwidth \* dt = 6.28e-298 is too small: the RFOB's pole rounds to 1"):
        design_arso(SMALL, [-300.0, -320.0], 1e-300)
    from arso.designs import placed_design, runtime_model

    with pytest.raises(ValueError, match=r"Phi is the identity to double precision: dt = 1e-300 s is too short"):
        placed_design(runtime_model(SMALL, 1e-300), [-300.0, -320.0], method="arso", form="predictor", dob=None,
                      rfob=None, chain=None)


def test_all_zero_gains_are_refused() -> None:
    from arso.designs import check_gain

    with pytest.raises(ValueError, match=r"k: every gain is zero at dt = 0.001 s"):
        check_gain(np.zeros((2, 1)), 1e-3)
    check_gain(np.array([[0.0], [1e-300]]), 1e-3)
    with pytest.raises(ValueError, match=r"the DOB's gain underflows to zero"):
        design_arso(SMALL, [-300.0, -320.0], TS, dob=DOBParams(0.059, 6.43, bandwidth=1e-300))
    with pytest.raises(ValueError, match=r"the RFOB's pole rounds to 1"):
        design_arso(SMALL, [-300.0, -320.0], TS, rfob=RFOBParams(bandwidth=1e-300))


@pytest.mark.parametrize("argument", ["phi", "c", "Q", "R"])
def test_kalman_gain_refuses_complex_input(argument: str) -> None:
    args = {"phi": 0.5 * np.eye(2), "c": np.array([[1.0, 0.0]]), "Q": np.eye(2), "R": np.eye(1)}
    args[argument] = args[argument] * (1 + 1j)
    with pytest.raises(TypeError, match=rf"^{argument} must be a real numeric array, got a complex array$"):
        kalman_gain(args["phi"], args["c"], args["Q"], args["R"])


def test_objects_are_built_with_keywords() -> None:
    design = design_arso(SMALL, [-300.0, -320.0], TS, form="current")
    assert design.form == "current" and design.hold == "foh" and design.sample_time == TS
    assert design.placement is not None and design.requested_poles is not None
    np.testing.assert_array_equal(design.requested_poles, design.placement.requested)


def test_the_default_form_is_current_in_every_design_function() -> None:
    import inspect

    ch = chain(2)
    poles = [-300.0, -320.0, -340.0, -360.0]
    made = {
        "design_arso": design_arso(ch, poles, TS),
        "design_lag_compensated": design_lag_compensated(ch, poles, TS),
        "PaperFormDesign.discretize": design_paper_form(ch, poles).discretize(TS),
        "kalman_reaction": kalman_reaction(ch, TS),
        "kalman_encoder": kalman_encoder(ch, TS),
        "design_setup": arso.design_setup(arso.Setup(TS, ch, 1e-6)),
    }
    assert {name: d.form for name, d in made.items()} == dict.fromkeys(made, "current")
    # And every Python function or method of the public API that takes a form defaults to it.
    found = {}
    for name in arso.__all__:
        obj = getattr(arso, name)
        if not getattr(obj, "__module__", "").startswith("arso.") or obj.__module__ == "arso._core":
            continue
        members = [obj] if inspect.isfunction(obj) else [m for _, m in inspect.getmembers(obj, inspect.isfunction)]
        for f in members:
            p = inspect.signature(f).parameters.get("form")
            if p is not None and p.default is not inspect.Parameter.empty:
                found[f.__qualname__] = p.default
    assert {"design_arso", "design_lag_compensated", "PaperFormDesign.discretize", "kalman_reaction"} <= set(found)
    assert found == dict.fromkeys(found, "current")



def chain_in_other_units(chain: arso.MassSpringChain, scale: float) -> arso.MassSpringChain:
    """The same chain with mass and force in other units: every mass, force constant,
    stiffness and damping times ``scale`` (positions, time and current unchanged)."""
    return arso.MassSpringChain(scale * chain.actuator_mass, scale * chain.force_constant,
                                [scale * m for m in chain.masses], [scale * k for k in chain.stiffness],
                                [scale * c for c in chain.damping], ground_stiffness=scale * chain.ground_stiffness,
                                ground_damping=scale * chain.ground_damping)


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["arso", "lag", "paper"]),
       st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]), st.integers(-12, 12),
       st.integers(0, 1000), st.data())
def test_units_of_mass_and_force_scale_the_forces_only(chain: arso.MassSpringChain, dt: float, which: str,
                                                       form: str, dtype: str, power: int, seed: int,
                                                       data: st.DataObject) -> None:
    # Masses and forces in units 2^-power as large leave every motion the same and scale every
    # force by s = 2^power. A power of two scales IEEE arithmetic exactly, so a design whose
    # every step is homogeneous in those units changes exactly by the state scaling
    # S = diag(1 for motion, s for the force state f_hat): Phi' = S Phi S^-1, Gamma' = S Gamma,
    # C' = s C S^-1, D' = s D and K' = S K / s; and the estimator's motion estimates are
    # bit-identical and its forces exactly s times as large. A unit-dependent threshold or
    # constant anywhere would show.
    scale = 2.0**power
    # Exact only while nothing underflows: a subnormal damper (which physical_chains may draw)
    # times 2^-12 loses its digits.
    assume(all(v == 0.0 or v >= 2.0**12 * np.finfo(float).tiny
               for v in (*chain.damping, chain.ground_damping, *chain.stiffness, *chain.masses)))
    _, poles = data.draw(stable_pole_sets(2 * chain.nmasses, top=FILTER_BANDWIDTH / 2))
    if which == "paper":
        # The continuous design: A unchanged, C' = s C and both gains M' = M / s. (Its
        # discretisation takes expm of [[A - M C, M], [0, 0]], whose scaling-and-squaring
        # depends on the norm, which the gain column changes, so that agrees to rounding only.)
        try:
            cont = design_paper_form(chain, poles)
        except ValueError as exc:  # a pole on the link's zero -k/c (test_paper_form_pole_on_the_links_zero)
            assert "the zero of the observed link's force" in str(exc)
            reject()
        cont_other = design_paper_form(chain_in_other_units(chain, scale), poles)
        np.testing.assert_array_equal(cont_other.A, cont.A)
        np.testing.assert_array_equal(cont_other.C, scale * cont.C)
        np.testing.assert_array_equal(cont_other.M, cont.M / scale)
        np.testing.assert_array_equal(cont_other.state_gain, cont.state_gain / scale)
        return

    def design(ch: arso.MassSpringChain) -> ObserverDesign:
        if which == "arso":
            return design_arso(ch, poles, dt, form)  # type: ignore[arg-type]
        return design_lag_compensated(ch, poles, dt, form)  # type: ignore[arg-type]

    base, other = design(chain), design(chain_in_other_units(chain, scale))
    forces = np.array([name == "f_hat" for name in base.state_names])
    S = np.where(forces, scale, 1.0)
    scaled = dict(phi=S[:, None] * base.phi / S, gamma0=S[:, None] * base.gamma0, gamma1=S[:, None] * base.gamma1,
                  c=scale * base.c / S, d=scale * base.d, k=S[:, None] * base.k / scale)
    if forces.any():
        # The lag model's expm (and pole placement) mix the force state with the motion
        # states, and a similarity that scales only some states changes their rounding:
        # that design agrees to rounding only, and its placed poles are checked by
        # test_design_lag_compensated_random_chains. Here its runtime is checked, with the
        # exactly scaled matrices and the DOB and RFOB of the chain in the other units.
        other = dataclasses.replace(other, **scaled)
    else:
        for name, want in scaled.items():
            np.testing.assert_array_equal(getattr(other, name), want, err_msg=name)
    rng = np.random.default_rng(seed)
    x = 1e-4 * np.cumsum(rng.standard_normal(50))
    i = 0.3 * rng.standard_normal(50)
    want, got = base.build(dtype).run(x, i), other.build(dtype).run(x, i)
    np.testing.assert_array_equal(got["v_a"], want["v_a"])
    np.testing.assert_array_equal(got["d"], scale * want["d"])
    np.testing.assert_array_equal(got["f_reac"], scale * want["f_reac"])
    np.testing.assert_array_equal(got["x_hat"], S * want["x_hat"])


@QUICK
@given(st.integers(1, 6), st.integers(1, 2), st.integers(1, 3), st.booleans(), st.integers(0, 2**32 - 1),
       st.integers(-7, 2))
# The outputs in units 1e7 times as large (R ~ 1e-14, like an encoder's q^2/12 in m^2): scipy's
# solver, given R unwhitened, left a residual of 1e-8 of the terms.
@example(n=4, p=1, m=2, cross=False, seed=0, unit=-7)
def test_kalman_gain_solves_the_riccati_equation_and_stabilises(n: int, p: int, m: int, cross: bool,
                                                                 seed: int, unit: int) -> None:
    # The DARE P = phi P phi^T + G Q G^T - (phi P c^T + G N) S^-1 (...)^T, S = c P c^T + R, has
    # one stabilising solution: a P that solves it with phi - K_pred c stable is the right
    # one, whatever the solver. The residual of a backward-stable solution, evaluated in
    # floating point, is a few n eps (n <= 6: ~1e-15) of the terms' size; the bound allows
    # the solver's conditioning a factor of 1000 on top.
    rng = np.random.default_rng(seed)
    phi = rng.standard_normal((n, n))
    phi *= 0.9 / max(float(np.max(np.abs(scipy.linalg.eigvals(phi)))), 0.9)  # spectral radius <= 0.9
    c = rng.standard_normal((p, n))
    g = rng.standard_normal((n, m))
    root = rng.standard_normal((m + p, m + p))
    joint = root @ root.T + np.diag([0.0] * m + [1.0] * p)  # [[Q, N], [N^T, R]] >= 0, R > 0
    Q, N, R = joint[:m, :m], joint[:m, m:], joint[m:, m:]
    # The outputs in other units: y -> 10^unit y scales c and N by 10^unit, R by 10^(2 unit).
    c, N, R = 10.0**unit * c, 10.0**unit * N, 10.0 ** (2 * unit) * R
    kp, kc, P = kalman_gain(phi, c, Q, R, G=g, N=N if cross else None)
    gn = g @ N if cross else np.zeros((n, p))
    s = c @ P @ c.T + R
    top = phi @ P @ c.T + gn
    terms = [phi @ P @ phi.T, g @ Q @ g.T, top @ np.linalg.solve(s, top.T), P]
    residual = terms[0] + terms[1] - terms[2] - terms[3]
    assert np.max(np.abs(residual)) <= 1e-12 * sum(float(np.max(np.abs(t))) for t in terms)
    np.testing.assert_array_equal(P, P.T)
    assert float(np.min(scipy.linalg.eigvalsh(P))) >= -1e-12 * float(np.max(np.abs(P)))
    assert float(np.max(np.abs(scipy.linalg.eigvals(phi - kp @ c)))) < 1.0
    scale = float(np.max(np.abs(kp))) + float(np.max(np.abs(kc)))
    np.testing.assert_allclose(kp, np.linalg.solve(s.T, top.T).T, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(kc, np.linalg.solve(s.T, (P @ c.T).T).T, rtol=0, atol=1e-12 * scale)
