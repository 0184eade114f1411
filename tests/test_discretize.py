"""Tests of arso.discretize against scipy.signal.cont2discrete and against direct integration."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.signal
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

import arso
from arso.discretize import c2d, c2d_hold, hold_integrals
from arso.models import LinearModel, MassSpringChain
from checks import raises_naming
from strategies import FAST, QUICK, example_count, finite

DT = 1e-3
CHAIN = MassSpringChain(0.059, 6.43, [0.019] * 3, [100.0] * 3, [0.05] * 3)
TOL = 1e-12  # relative to the largest entry of the compared matrix


def close(a: np.ndarray, b: np.ndarray, tol: float = TOL) -> None:
    scale = max(float(np.max(np.abs(b))), 1e-300)
    np.testing.assert_allclose(a, b, rtol=0, atol=tol * scale)


MODELS = {
    "plant": CHAIN.plant_model(),
    "full": CHAIN.full_model(outputs=("x_a", "f_reac")),
    "grounded": MassSpringChain(0.05, 5.0, [0.02, 0.03], [300.0, 200.0], [0.1, 0.2], 40.0).plant_model(),
}


@pytest.mark.parametrize("name", list(MODELS))
@pytest.mark.parametrize("method, scipy_method", [("zoh", "zoh"), ("foh", "foh"), ("tustin", "bilinear")])
def test_equals_scipy(name: str, method: str, scipy_method: str) -> None:
    m = MODELS[name]
    ours = c2d(m, DT, method)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((m.A, m.B, m.C, m.D), DT, method=scipy_method)
    for a, b in ((ours.A, ad), (ours.B, bd), (ours.C, cd), (ours.D, dd)):
        close(a, b)
    assert ours.dt == DT


@pytest.mark.parametrize("name", list(MODELS))
def test_foh_runtime_form_relates_to_scipy_shifted_state(name: str) -> None:
    # scipy's foh state is xi = x - Gamma1 u: Ad = Phi, Bd = Gamma0 + Phi Gamma1, Dd = D + C Gamma1.
    m = MODELS[name]
    phi, g0, g1 = c2d_hold(m, DT, "foh")
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((m.A, m.B, m.C, m.D), DT, method="foh")
    close(phi, ad)
    close(g0 + phi @ g1, bd)
    close(cd, m.C)
    close(m.D + m.C @ g1, dd)
    # and the zoh matrix is Gamma0 + Gamma1
    _, bz, _, _, _ = scipy.signal.cont2discrete((m.A, m.B, m.C, m.D), DT, method="zoh")
    close(g0 + g1, bz)
    phz, gz0, gz1 = c2d_hold(m, DT, "zoh")
    close(gz0, bz)
    assert not np.any(gz1)


def test_foh_is_exact_for_ramp_input() -> None:
    # Integrate x' = A x + B u(t) with u linear between u0 and u1 to 1e-12; compare.
    m = MODELS["plant"]
    x0 = np.array([1e-3, -0.1, 2e-3, 0.05, -1e-3, 0.2])
    u0, u1 = np.array([2e-3, 0.3]), np.array([2.5e-3, 0.1])

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        return m.A @ x + m.B @ (u0 + (u1 - u0) * t / DT)

    sol = scipy.integrate.solve_ivp(rhs, (0.0, DT), x0, method="DOP853", rtol=1e-13, atol=1e-16)
    phi, g0, g1 = c2d_hold(m, DT, "foh")
    np.testing.assert_allclose(phi @ x0 + g0 @ u0 + g1 @ u1, sol.y[:, -1], rtol=1e-9, atol=1e-14)


def test_hold_integrals_match_quadrature() -> None:
    m = MODELS["plant"]
    x0 = np.array([1e-3, -0.1, 2e-3, 0.05, -1e-3, 0.2])
    u0, u1, w = np.array([2e-3, 0.3]), np.array([2.5e-3, 0.1]), np.array([0.4])
    G = np.zeros((6, 1))
    G[3, 0] = 1.0 / 0.019

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        u = u0 + (u1 - u0) * t / DT
        x = z[:6]
        f = m.C @ x + m.D @ u
        return np.concatenate([m.A @ x + m.B @ u + G @ w, f, [z[6]]])

    sol = scipy.integrate.solve_ivp(rhs, (0.0, DT), np.concatenate([x0, [0.0, 0.0]]), method="DOP853",
                                    rtol=1e-13, atol=1e-18)
    h = hold_integrals(m, DT, "foh", zoh_inputs=G)
    q1 = h["psi1"] @ x0 + h["lam1_0"] @ u0 + h["lam1_1"] @ u1 + h["lw1"] @ w
    q2 = h["psi2"] @ x0 + h["lam2_0"] @ u0 + h["lam2_1"] @ u1 + h["lw2"] @ w
    np.testing.assert_allclose(q1, sol.y[6:7, -1], rtol=1e-8)
    np.testing.assert_allclose(q2, sol.y[7:8, -1], rtol=1e-8)
    xk = h["phi"] @ x0 + h["gamma0"] @ u0 + h["gamma1"] @ u1 + h["gw"] @ w
    np.testing.assert_allclose(xk, sol.y[:6, -1], rtol=1e-9, atol=1e-14)


def _freqresp(m: LinearModel, z: complex) -> np.ndarray:
    return m.C @ np.linalg.solve(z * np.eye(m.nstates) - m.A, m.B) + m.D


def test_tustin_prewarp_matches_at_prewarp_frequency() -> None:
    m = MODELS["grounded"].select(inputs=[0])
    w = 400.0
    d = c2d(m, DT, "tustin", prewarp=w)
    hc = m.C @ np.linalg.solve(1j * w * np.eye(m.nstates) - m.A, m.B) + m.D
    hd = _freqresp(d, np.exp(1j * w * DT))
    np.testing.assert_allclose(hd, hc, rtol=1e-10)
    # and plain Tustin does not match there (so the test can fail)
    plain = _freqresp(c2d(m, DT, "tustin"), np.exp(1j * w * DT))
    assert abs(plain - hc).max() > 1e-4 * abs(hc).max()


def test_matched_poles_zeros_gain() -> None:
    # Grounded chain, x_a -> f_reac: finite DC gain, relative degree 0 (D != 0).
    m = MODELS["grounded"].select(inputs=[0])
    d = c2d(m, DT, "matched")
    np.testing.assert_allclose(np.sort_complex(d.poles()), np.sort_complex(np.exp(m.poles() * DT)), rtol=1e-10)
    dc_c = (m.C @ np.linalg.solve(-m.A, m.B) + m.D)[0, 0]
    dc_d = _freqresp(d, 1.0)[0, 0]
    assert dc_d == pytest.approx(dc_c, rel=1e-9)


def test_matched_against_python_control() -> None:
    import control

    # Relative degree 1 and finite DC gain: python-control's matched needs no zeros at -1.
    m = LinearModel([[0.0, 1.0], [-400.0, -4.0]], [[0.0], [1.0]], [[3.0, 1.0]], [[0.0]])
    ours = c2d(m, DT, "matched")
    theirs = control.sample_system(control.tf(control.ss(m.A, m.B, m.C, m.D)), DT, method="matched")
    for z in (1.0, np.exp(1j * 100.0 * DT), np.exp(1j * 900.0 * DT)):
        np.testing.assert_allclose(_freqresp(ours, z), control.evalfr(theirs, z), rtol=1e-9)


def test_matched_integrators_and_zeros_at_minus_one() -> None:
    # Double integrator with a pole: 1 / (s^2 (s + 50)): three zeros at infinity -> two at z = -1.
    m = LinearModel([[0, 1, 0], [0, 0, 1], [0, 0, -50.0]], [[0], [0], [1.0]], [[1.0, 0, 0]], [[0.0]])
    d = c2d(m, DT, "matched")
    # Expected: g (z + 1)^2 / ((z - 1)^2 (z - e^{-50 dt})), g from s^2 H(s) -> 1/50 at s -> 0
    # matched by ((z - 1)/dt)^2 H(z) at z -> 1: g * 4 / (1 - e^{-50 dt}) / dt^2 = 1/50.
    p3 = np.exp(-50.0 * DT)
    g = DT**2 * (1.0 - p3) / 200.0
    for z in (np.exp(1j * 10.0 * DT), np.exp(1j * 700.0 * DT), -1.0 + 0j, 0.3 + 0.2j):
        expected = g * (z + 1.0) ** 2 / ((z - 1.0) ** 2 * (z - p3))
        np.testing.assert_allclose(_freqresp(d, z)[0, 0], expected, rtol=1e-8, atol=1e-14 * abs(g))


def test_errors() -> None:
    m = MODELS["plant"]
    with pytest.raises(ValueError, match="SISO"):
        c2d(m, DT, "matched")
    with pytest.raises(ValueError, match="method must be"):
        c2d(m, DT, "euler")
    with pytest.raises(ValueError, match="prewarp applies"):
        c2d(m, DT, "zoh", prewarp=10.0)
    with pytest.raises(ValueError, match="dt must be"):
        c2d(m, 0.0)
    with pytest.raises(ValueError, match="continuous"):
        c2d(c2d(m, DT), DT)
    with pytest.raises(ValueError, match="hold must be"):
        c2d_hold(m, DT, "triangle")  # type: ignore[arg-type]


@settings(max_examples=example_count(25), deadline=None)
@given(st.integers(1, 3), st.floats(50.0, 3000.0), st.floats(0.0, 2.0), st.floats(1e-4, 5e-3))
def test_random_chains_equal_scipy(n: int, k: float, c: float, dt: float) -> None:
    ch = MassSpringChain(0.05, 5.0, [0.02] * n, [k] * n, [c] * n)
    m = ch.plant_model()
    for method in ("zoh", "foh"):
        ours = c2d(m, dt, method)
        ad, bd, cd, dd, _ = scipy.signal.cont2discrete((m.A, m.B, m.C, m.D), dt, method=method)
        close(ours.A, ad)
        close(ours.B, bd)
        close(ours.D, dd)

# ---------------------------------------------------------------------------------------
# Properties over random valid and invalid input (hypothesis)
#
# Agreement with scipy.signal.cont2discrete to DISC relative to the matrix norm, for models
# whose state matrix is normal with ||A dt|| <= 2; discrete poles of such models to 1e-12
# absolute. The matched transform: DC gain to 1e-6 relative.

DISC = 1e-9


@st.composite
def stable_models(draw: st.DrawFn, siso: bool = False) -> tuple[arso.LinearModel, float]:
    """A normal, stable A (orthogonal similarity of real and 2x2 rotation blocks), random B, C, D."""
    n = draw(st.integers(1, 5))
    m, p = (1, 1) if siso else (draw(st.integers(1, 2)), draw(st.integers(1, 2)))
    seed = draw(st.integers(0, 2**32 - 1))
    dt = draw(st.sampled_from([1e-3, 5e-3, 1e-2]))
    rng = np.random.default_rng(seed)
    blocks = []
    i = 0
    while i < n:
        re_ = -rng.uniform(1.0, 100.0)
        if i + 1 < n and rng.random() < 0.5:
            im = rng.uniform(1.0, 100.0)
            blocks.append(np.array([[re_, im], [-im, re_]]))
            i += 2
        else:
            blocks.append(np.array([[re_]]))
            i += 1
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = q @ scipy.linalg.block_diag(*blocks) @ q.T
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * draw(st.sampled_from([0.0, 1.0]))
    return arso.LinearModel(A, B, C, D), dt


def assert_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    assert np.max(np.abs(a - b), initial=0.0) <= DISC * scale, f"{what}: differs from scipy"


@FAST
@given(stable_models(), st.sampled_from(["zoh", "foh", "tustin", "bilinear"]))
def test_c2d_matches_scipy_and_maps_poles(model_dt: tuple[arso.LinearModel, float], method: str) -> None:
    model, dt = model_dt
    d = arso.c2d(model, dt, method)
    n, m, p = model.nstates, model.ninputs, model.noutputs
    assert d.isdiscrete and d.dt == dt
    assert (d.A.shape, d.B.shape, d.C.shape, d.D.shape) == ((n, n), (n, m), (p, n), (p, m))
    ref = scipy.signal.cont2discrete((model.A, model.B, model.C, model.D), dt,
                                     method="bilinear" if method == "tustin" else method)
    for got, want, name in zip((d.A, d.B, d.C, d.D), ref[:4], "ABCD"):
        assert_close(got, np.asarray(want), f"{method} {name}")
    s = model.poles()
    z = np.exp(s * dt) if method in ("zoh", "foh") else (1 + s * dt / 2) / (1 - s * dt / 2)
    ach = arso.match_poles(scipy.linalg.eigvals(d.A), z)
    assert np.max(np.abs(ach - z)) <= 1e-12  # |z| < 1 and normal matrices: eigenvalues to ~n eps
    assert np.all(np.abs(ach) < 1.0)


@FAST
@given(stable_models(), finite(0.05, 0.9))
def test_c2d_tustin_prewarp_matches_the_response_at_the_warped_frequency(
        model_dt: tuple[arso.LinearModel, float], frac: float) -> None:
    model, dt = model_dt
    w = frac * np.pi / dt
    d = arso.c2d(model, dt, "tustin", prewarp=w)
    n = model.nstates
    hc = model.C @ np.linalg.solve(1j * w * np.eye(n) - model.A, model.B) + model.D
    z = np.exp(1j * w * dt)
    hd = d.C @ np.linalg.solve(z * np.eye(n) - d.A, d.B) + d.D
    scale = max(float(np.max(np.abs(hc))), 1e-300)
    assert np.max(np.abs(hd - hc)) <= 1e-8 * max(scale, float(np.linalg.norm(model.D)))


@FAST
@given(stable_models(siso=True))
# A zero at s = +4083 maps to z = 7.3e8, and the matched model took the complex zero pair
# exp((-31 +- 15.5j) dt) for two real zeros (the pair tolerance came from the largest root):
# DC gain 17 % off.
@example(model_dt=(arso.LinearModel(
    [[-36.53990126, 31.70946138, -0.57610681, 17.06823865], [-18.17093749, -31.95790413, 30.27889563, -6.23140545],
     [26.2855439, -5.91533894, -27.35095191, -17.99888804], [-16.61426565, -15.66345199, 11.52118066, -32.28140039]],
    [[0.39565025], [0.33609922], [-0.02504845], [0.16223357]], [[-0.88699059, -0.21555417, -0.71543933, 2.56433424]],
    [[0.0]]), 0.005))
# A zero at s = +1.5e5 rad/s: exp(s dt) = exp(738) overflows, and the model came out as "A must be finite".
@example(model_dt=(arso.LinearModel(
    [[-71.38805979, 66.64114078, -27.46239855], [-67.10532539, -65.95624512, 12.38889872],
     [26.30779889, 14.68222952, -37.72997983]],
    [[-0.20674448], [0.25196372], [0.30171283]], [[-0.87619196, -1.33801268, 0.51763044]], [[0.0]]), 0.005))
def test_c2d_matched_keeps_the_dc_gain_and_the_poles(model_dt: tuple[arso.LinearModel, float]) -> None:
    model, dt = model_dt
    n = model.nstates
    h0 = (model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0]
    bound = float(np.linalg.norm(model.C) * np.linalg.norm(np.linalg.inv(model.A)) * np.linalg.norm(model.B)
                  + abs(model.D[0, 0]))
    assume(abs(h0) > 1e-6 * bound)  # a (near) zero DC gain is not matched relative to itself
    try:
        d = arso.c2d(model, dt, "matched")
    except ValueError as exc:
        # Zeros so far in the right half plane that exp(s dt) leaves the floating-point
        # range have no matched model: refused, naming the zero.
        assert "beyond the floating-point range" in str(exc)
        zeros = np.roots(np.trim_zeros(scipy.signal.ss2tf(model.A, model.B, model.C, model.D)[0][0], "f"))
        assert float(np.sum(np.maximum(zeros.real, 0.0))) * dt > 700.0
        return
    assert d.isdiscrete and d.ninputs == d.noutputs == 1 and np.all(np.isfinite(d.A))
    hd = (d.D + d.C @ np.linalg.solve(np.eye(d.nstates) - d.A, d.B))[0, 0]
    assert abs(hd - h0) <= 1e-6 * abs(h0)
    # Poles of the realisation map by z = exp(s dt); a companion form, so checked through
    # its characteristic polynomial rather than its (sensitive) eigenvalues.
    assert d.nstates == n
    want = np.poly(np.exp(model.poles() * dt)).real
    np.testing.assert_allclose(np.poly(d.A), want, rtol=0, atol=1e-9 * float(np.max(np.abs(want))))


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_c2d_matched_three_mass_plant_at_servo_rates(dt: float) -> None:
    """Found while writing the test above: with every pole near ``z = 1`` (fast sampling) the
    matched model, built through polynomial coefficients, loses the DC gain and the poles.
    The paper-like 3-mass plant (f_reac from x_a) at 1 kHz and 10 kHz: DC gain to 1e-6 relative
    as above, poles to 1e-9 absolute (they are simple and well separated)."""
    chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3, ground_stiffness=100.0)
    model = chain.plant_model().select(inputs=[0])
    h0 = (model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0]
    d = arso.c2d(model, dt, "matched")
    hd = (d.D + d.C @ np.linalg.solve(np.eye(d.nstates) - d.A, d.B))[0, 0]
    z = np.exp(model.poles() * dt)
    ach = arso.match_poles(scipy.linalg.eigvals(d.A), z)
    assert abs(hd - h0) <= 1e-6 * abs(h0), f"DC gain {hd:.9g} vs {h0:.9g}"
    assert np.max(np.abs(ach - z)) <= 1e-9, f"poles off by {np.max(np.abs(ach - z)):.3g}"


@QUICK
@given(stable_models(), st.sampled_from(["zoh", "foh", "tustin", "matched"]),
       st.sampled_from([0.0, -1e-3, float("nan"), float("inf"), "fast"]))
def test_c2d_rejects_bad_sample_time(model_dt: tuple[arso.LinearModel, float], method: str, dt: Any) -> None:
    model, _ = model_dt
    exc = TypeError if isinstance(dt, str) else ValueError
    raises_naming(exc, r"\bdt\b", lambda: arso.c2d(model, dt, method))


@QUICK
@given(stable_models())
def test_c2d_rejects_discrete_models_and_unknown_methods(model_dt: tuple[arso.LinearModel, float]) -> None:
    model, dt = model_dt
    disc = arso.c2d(model, dt)
    raises_naming(ValueError, "continuous", lambda: arso.c2d(disc, dt))
    raises_naming(ValueError, "method must be", lambda: arso.c2d(model, dt, "euler"))
    if model.ninputs * model.noutputs > 1:
        raises_naming(ValueError, "SISO", lambda: arso.c2d(model, dt, "matched"))
