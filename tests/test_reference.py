"""Tests of the NumPy reference (tests/reference.py) and of the golden file it produces.

These tests check the reference against the physics and against the closed forms printed in
docs/runtime.md; they do not import ``arso``.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import reference as ref  # noqa: E402
from strategies import example_count  # noqa: E402

GOLDEN = HERE / "data" / "golden.json"
M_N, KF_N, G, TS = 0.059, 6.43, 628.0, 1e-3
EPS = np.finfo(float).eps


def load_make_golden() -> ModuleType:
    spec = importlib.util.spec_from_file_location("make_golden", HERE / "data" / "make_golden.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


# --------------------------------------------------------------------------------------
# closed forms of docs/runtime.md (typed in from the document, used only here)
# --------------------------------------------------------------------------------------


def closed_form(m: float, kf: float, g: float, ts: float, order: int) -> dict[str, Any]:
    p = np.exp(-g * ts)
    q = -np.expm1(-g * ts)  # = 1 - p without cancellation
    if order == 2:
        phi = np.array([[1.0, ts], [0.0, 1.0]])
        gam = kf / m * np.array([ts**2 / 2, ts])
        lc = np.array([1 - p**2, q**2 / ts])
        l1, l2 = 2 * q, q**2 / ts
        return {
            "phi": phi,
            "gamma_input": gam,
            "filter_gain": lc,
            "predictor_gain": np.array([l1, l2]),
            "beta": -m * l2 / ts,
            "beta_alt": -m * q**2 / ts**2,
            "gamma": l1 / ts - 3 * l2 / 2,
        }
    phi = np.array([[1.0, ts, -(ts**2) / (2 * m)], [0.0, 1.0, -ts / m], [0.0, 0.0, 1.0]])
    gam = kf / m * np.array([ts**2 / 2, ts, 0.0])
    a, b, c = 3 * q, 3 * q**2 - q**3 / 2, -(q**3)
    lc_scaled = np.array([a - b - c / 2, b + c, c])
    lc = np.array([lc_scaled[0], lc_scaled[1] / ts, lc_scaled[2] * m / ts**2])
    scale = np.diag([1.0, ts, ts**2 / m])
    return {
        "phi": phi,
        "gamma_input": gam,
        "filter_gain": lc,
        "predictor_gain_scaled": np.array([a, b, c]),
        "scale": scale,
    }


def rel_err(a: Any, b: Any) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


GRID = [
    (M_N, KF_N, G, TS),
    (1.0, 2.0, 200.0, 1e-3),
    (0.005, 0.3, 2000.0, 1e-4),
    (3.0, 40.0, 20.0, 1e-2),
    (0.059, 6.43, 5000.0, 1e-3),
    (0.059, 6.43, 400.0, 2.5e-4),
]


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("m,kf,g,ts", GRID)
def test_dob_gains_equal_closed_forms(order: int, m: float, kf: float, g: float, ts: float) -> None:
    """Ackermann / numerical steady state == the closed forms of runtime.md (1e-12 rel)."""
    got = ref.dob_gains(m, kf, g, ts, order)
    want = closed_form(m, kf, g, ts, order)
    # the model itself (exp of the continuous model vs the printed matrices)
    np.testing.assert_allclose(got.phi, want["phi"], rtol=1e-14, atol=1e-14 * ts**2 / m)
    assert rel_err(got.gamma_input[:2], want["gamma_input"][:2]) < 1e-12
    assert rel_err(got.filter_gain, want["filter_gain"]) < 1e-12
    if order == 2:
        assert rel_err(got.predictor_gain, want["predictor_gain"]) < 1e-12
        assert got.beta is not None and got.gamma is not None
        assert rel_err(got.beta, want["beta"]) < 1e-12
        assert rel_err(got.beta, want["beta_alt"]) < 1e-12
        assert rel_err(got.gamma, want["gamma"]) < 1e-12
    else:
        # the scaled predictor gain [3q, 3q^2 - q^3/2, -q^3] in coordinates [x, Ts v, Ts^2 d/m]
        scaled = want["scale"] @ got.predictor_gain
        assert rel_err(scaled, want["predictor_gain_scaled"]) < 1e-12
    # all poles of Phi - Phi Lc C at p (compare characteristic polynomials, not eigenvalues:
    # a triple eigenvalue is only determined to ~eps^(1/3))
    err = got.phi - np.outer(got.phi @ got.filter_gain, got.c)
    np.testing.assert_allclose(np.poly(err), np.poly([got.pole] * order), atol=1e-12)


@settings(max_examples=example_count(200), deadline=None)
@given(
    order=st.sampled_from([2, 3]),
    m=st.floats(1e-3, 1e2),
    kf=st.floats(1e-2, 1e2),
    gts=st.floats(1e-3, 6.0),
    ts=st.floats(1e-5, 1e-1),
)
def test_dob_gains_closed_forms_property(
    order: int, m: float, kf: float, gts: float, ts: float
) -> None:
    """Same check over a wide range; Ackermann via np.poly loses ~eps/q^order when g Ts is
    small (the coefficients of (z - p)^n cancel), so the tolerance is scaled by that."""
    got = ref.dob_gains(m, kf, gts / ts, ts, order)
    want = closed_form(m, kf, gts / ts, ts, order)
    q = -np.expm1(-gts)
    tol = max(1e-12, 200 * EPS / q**order)
    assert rel_err(got.filter_gain, want["filter_gain"]) < tol
    if order == 2:
        assert rel_err(got.beta, want["beta"]) < tol
        assert rel_err(got.gamma, want["gamma"]) < tol


def test_dob_gain_limits() -> None:
    """As Ts -> 0, beta -> -m g^2 and gamma -> 2 g (runtime.md); at 1 kHz they are far off."""
    small = ref.dob_gains(M_N, KF_N, G, 1e-7, 2)
    assert small.beta is not None and small.gamma is not None
    assert rel_err(small.beta, -M_N * G**2) < 1e-3
    assert rel_err(small.gamma, 2 * G) < 1e-3
    paper = ref.dob_gains(M_N, KF_N, G, TS, 2)
    assert paper.gamma is not None
    assert paper.gamma < 0.5 * 2 * G  # gamma = 606 at g Ts = 0.628, not 2 g = 1256


# --------------------------------------------------------------------------------------
# exact actuator simulation
# --------------------------------------------------------------------------------------


def simulate_actuator(
    mass: float,
    kf: float,
    viscous: float,
    const_force: float,
    i_a: np.ndarray,
    x0: float,
    v0: float,
    ts: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Exact samples of ``m x'' = kf i - b x' - F`` with ``i`` held, ``F`` constant."""
    a = np.array([[0.0, 1.0], [0.0, -viscous / mass]])
    b = np.array([[0.0, 0.0], [kf / mass, -const_force / mass]])
    aug = np.zeros((4, 4))
    aug[:2, :2] = a
    aug[:2, 2:] = b
    e = scipy.linalg.expm(aug * ts)
    phi, gam = e[:2, :2], e[:2, 2:]
    n = len(i_a)
    z = np.zeros((n, 2))
    z[0] = [x0, v0]
    for k in range(n - 1):
        z[k + 1] = phi @ z[k] + gam @ np.array([i_a[k], 1.0])
    return z[:, 0], z[:, 1]


def test_simulator_matches_closed_form() -> None:
    """Sanity of the test simulator: constant current, no friction -> parabola."""
    n = 400
    i = np.full(n, 0.02)
    x, v = simulate_actuator(M_N, KF_N, 0.0, 0.05, i, 1e-3, 0.1, TS)
    t = np.arange(n) * TS
    acc = (KF_N * 0.02 - 0.05) / M_N
    np.testing.assert_allclose(v, 0.1 + acc * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, 1e-3 + 0.1 * t + acc * t**2 / 2, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("order", [2, 3])
def test_dob_recovers_constant_disturbance(order: int) -> None:
    """Exact nominal actuator, varying current, constant disturbance: d_hat = d, v_hat = v."""
    n = 1200
    t = np.arange(n) * TS
    i_a = 0.05 * np.sin(2 * np.pi * 5 * t) + 0.03 * np.sin(2 * np.pi * 31 * t) + 0.02 * (t > 0.4)
    dist = 0.37
    x, v = simulate_actuator(M_N, KF_N, 0.0, dist, i_a, 1.234e-2, 0.05, TS)
    v_hat, d_hat = ref.run_dob(x, i_a, M_N, KF_N, G, TS, order)
    assert v_hat[0] == 0.0 and d_hat[0] == 0.0
    settled = slice(300, None)
    assert np.max(np.abs(d_hat[settled] - dist)) <= 1e-9 * dist
    assert np.max(np.abs(v_hat[settled] - v[settled])) <= 1e-9 * np.max(np.abs(v))
    # and the transient is there at the start (the DOB really had to converge)
    assert np.max(np.abs(d_hat[:20] - dist)) > 1e-2 * dist


def test_dob_second_order_velocity_bias_without_gamma() -> None:
    """Without the gamma e term the posterior velocity is biased (runtime.md: ~2d/(m g))."""
    gains = ref.dob_gains(M_N, KF_N, G, TS, 2)
    assert gains.gamma is not None and gains.beta is not None
    dist = 0.5
    e_ss = dist / gains.beta  # steady-state innovation
    bias = gains.gamma * e_ss  # v - s[1]
    approx = 2 * dist / (M_N * G)
    assert abs(bias) == pytest.approx(approx, rel=0.2)
    assert bias < 0  # posterior velocity reads high for a positive (braking) disturbance
    # exact expression: (Ts/m)(2/q - 3/2) d
    q = -np.expm1(-G * TS)
    assert abs(bias) == pytest.approx(TS / M_N * (2 / q - 1.5) * dist, rel=1e-12)


def test_dob_first_sample_and_current_timing() -> None:
    """The first sample only initialises; i_a[k] acts from sample k+1 on (i_prev)."""
    n = 50
    x = np.full(n, 0.01)
    i = np.zeros(n)
    i[10] = 1.0  # a one-sample pulse commanded at t_10
    for order in (2, 3):
        v_hat, d_hat = ref.run_dob(x, i, M_N, KF_N, G, TS, order)
        # at rest, position constant, no current: nothing happens until sample 11
        assert np.all(v_hat[:11] == 0.0) and np.all(d_hat[:11] == 0.0)
        # at sample 11 the model expected motion from the pulse that did not come: d_hat > 0
        assert d_hat[11] > 0.0


# --------------------------------------------------------------------------------------
# reaction force observer
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize(
    "viscous,smoothing,n",
    [(0.0, 0.0, 800), (0.0, 0.01, 800), (0.5, 0.0, 4000), (0.5, 0.02, 4000)],
)
def test_rfob_steady_state_exact_parameters(
    order: int, viscous: float, smoothing: float, n: int
) -> None:
    """True actuator with dm, dkf, friction, constant reaction force; exact identified
    parameters -> f_hat = f_reac in steady state (ramp velocity when b = 0)."""
    dm, dkf, fc, f_reac, i0 = 0.004, -0.12, 0.015, 0.1, 0.05
    m_true, kf_true = M_N + dm, KF_N + dkf
    i_a = np.full(n, i0)
    # Coulomb friction acts as a constant force while v > v_eps (checked below)
    x, v = simulate_actuator(m_true, kf_true, viscous, f_reac + fc, i_a, 2e-3, 0.1, TS)
    assert np.min(v) > max(smoothing, 0.0)
    v_hat, d_hat = ref.run_dob(x, i_a, M_N, KF_N, G, TS, order)
    f_hat = ref.run_rfob(
        d_hat, v_hat, ref.previous_current(i_a), dm, dkf, viscous, fc, smoothing, G, TS
    )
    settled = slice(n - 200, None)
    assert np.max(np.abs(f_hat[settled] - f_reac)) <= 1e-9 * f_reac
    if viscous == 0.0:
        # the velocity really ramps: the pseudo-derivative removes dm * acceleration exactly
        acc = (kf_true * i0 - f_reac - fc) / m_true
        assert abs(dm * acc) > 0.1 * f_reac
        np.testing.assert_allclose(np.diff(v[settled]) / TS, acc, rtol=1e-6)


def test_rfob_acceleration_path_unit_gain() -> None:
    """A velocity ramp of slope A gives f_hat -> -dm A exactly (unit DC gain of the
    pseudo-derivative with G = (1 - a)/(a Ts))."""
    n, slope, dm = 300, 3.0, 0.01
    v = slope * np.arange(n) * TS
    f = ref.run_rfob(np.zeros(n), v, np.zeros(n), dm, 0.0, 0.0, 0.0, 0.0, G, TS)
    np.testing.assert_allclose(f[-50:], -dm * slope, rtol=1e-10)
    a, g_pd = ref.rfob_coefficients(G, TS)
    assert a == pytest.approx(np.exp(-G * TS), rel=1e-15)
    # backward Euler would be 1/(1 + g Ts): bandwidth ~490 rad/s instead of 628
    assert -np.log(1 / (1 + G * TS)) / TS == pytest.approx(487.3, abs=0.5)
    assert g_pd == pytest.approx((1 - a) / (a * TS), rel=1e-15)


def test_rfob_friction_and_first_sample() -> None:
    """sign(0) = 0, saturation, y[-1] = 0, i_prev weighting."""
    assert ref.friction(0.0, 0.3, 0.2, 0.0) == 0.0
    assert ref.friction(-1e-9, 0.0, 0.2, 0.0) == -0.2
    assert ref.friction(0.005, 0.0, 0.2, 0.01) == pytest.approx(0.1)
    assert ref.friction(0.5, 0.1, 0.2, 0.01) == pytest.approx(0.25)
    a, _ = ref.rfob_coefficients(G, TS)
    f = ref.run_rfob(np.array([1.0, 0.0]), np.zeros(2), np.array([0.0, 2.0]),
                     0.0, 0.5, 0.0, 0.0, 0.0, G, TS)
    assert f[0] == pytest.approx(1 - a, rel=1e-15)
    assert f[1] == pytest.approx(a * (1 - a) + (1 - a) * 0.5 * 2.0, rel=1e-15)


# --------------------------------------------------------------------------------------
# linear observer
# --------------------------------------------------------------------------------------


def random_system(seed: int, nx: int = 4, nu: int = 3, ny: int = 1) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((nx, nx))
    a = a - (np.max(np.real(np.linalg.eigvals(a))) + 0.5) * np.eye(nx)  # stable-ish plant
    phi = scipy.linalg.expm(a * 0.05)
    g0 = 0.1 * rng.standard_normal((nx, nu))
    g1 = 0.1 * rng.standard_normal((nx, nu))
    c = rng.standard_normal((ny, nx))
    d = rng.standard_normal((ny, nu))
    poles = np.linspace(0.2, 0.7, nx)
    l_pred = scipy.signal.place_poles(phi.T, c.T, poles).gain_matrix.T
    return {"phi": phi, "gamma0": g0, "gamma1": g1, "c": c, "d": d, "l_pred": l_pred,
            "u": rng.standard_normal((200, nu)), "x_true0": rng.standard_normal(nx)}


def simulate_discrete(s: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """True x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1], y = C x + D u."""
    u = s["u"]
    n = u.shape[0]
    x = np.zeros((n, s["phi"].shape[0]))
    x[0] = s["x_true0"]
    for k in range(n - 1):
        x[k + 1] = s["phi"] @ x[k] + s["gamma0"] @ u[k] + s["gamma1"] @ u[k + 1]
    y = x @ s["c"].T + u @ s["d"].T
    return x, y


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_observer_error_decays(hold: str, seed: int) -> None:
    """Exact model: error of the predictor is (Phi - K C)^k e0, of the current form
    (I - K C)(Phi (I - K C))^k... and both vanish."""
    s = random_system(seed)
    if hold == "zoh":
        s["gamma1"] = np.zeros_like(s["gamma1"])
    x, y = simulate_discrete(s)
    phi, c = s["phi"], s["c"]
    x0 = np.zeros(phi.shape[0])
    common = {k: s[k] for k in ("phi", "gamma0", "gamma1", "c", "d")}

    xp = ref.run_observer(s["u"], y, **common, k=s["l_pred"], form="predictor", x0=x0)
    e = x - xp
    a_err = phi - s["l_pred"] @ c
    assert np.max(np.abs(np.linalg.eigvals(a_err))) < 1
    for k in (0, 1, 5, 20):
        np.testing.assert_allclose(e[k], np.linalg.matrix_power(a_err, k) @ e[0], atol=1e-12)
    assert np.linalg.norm(e[-1]) < 1e-12 * np.linalg.norm(e[0])

    kc = np.linalg.solve(phi, s["l_pred"])  # filter gain with the same poles
    xc = ref.run_observer(s["u"], y, **common, k=kc, form="current", x0=x0)
    ec = x - xc
    i_kc = np.eye(phi.shape[0]) - kc @ c
    np.testing.assert_allclose(ec[0], i_kc @ e[0], atol=1e-12)
    for k in (1, 5, 20):
        np.testing.assert_allclose(
            ec[k], np.linalg.matrix_power(i_kc @ phi, k) @ ec[0], atol=1e-12
        )
    assert np.linalg.norm(ec[-1]) < 1e-12 * np.linalg.norm(ec[0])


@pytest.mark.parametrize("seed", [4, 5])
def test_observer_forms_satisfy_definitions(seed: int) -> None:
    """Predictor: x[k+1] = Phi x + G0 u[k] + G1 u[k+1] + K(y - Cx - Du), x[0] = x0.
    Current: x+ = x- + K(y - C x- - D u), x-[k+1] = Phi x+[k] + G0 u[k] + G1 u[k+1],
    x-[0] = x0; its priors are the predictor with gain Phi K."""
    s = random_system(seed, nx=5, nu=2, ny=2)
    rng = np.random.default_rng(seed + 100)
    n = s["u"].shape[0]
    y = rng.standard_normal((n, 2))
    x0 = rng.standard_normal(5)
    phi, g0, g1, c, d = s["phi"], s["gamma0"], s["gamma1"], s["c"], s["d"]
    u = s["u"]
    k = 0.3 * rng.standard_normal((5, 2))
    common = {"phi": phi, "gamma0": g0, "gamma1": g1, "c": c, "d": d, "x0": x0}

    xp = ref.run_observer(u, y, **common, k=k, form="predictor")
    assert np.array_equal(xp[0], x0)
    for j in range(n - 1):
        rhs = phi @ xp[j] + g0 @ u[j] + g1 @ u[j + 1] + k @ (y[j] - c @ xp[j] - d @ u[j])
        np.testing.assert_allclose(xp[j + 1], rhs, rtol=1e-12, atol=1e-12)

    xc = ref.run_observer(u, y, **common, k=k, form="current")
    prior = x0.copy()
    for j in range(n):
        post = prior + k @ (y[j] - c @ prior - d @ u[j])
        np.testing.assert_allclose(xc[j], post, rtol=1e-12, atol=1e-12)
        if j + 1 < n:
            prior = phi @ xc[j] + g0 @ u[j] + g1 @ u[j + 1]

    xcp = ref.run_observer(u, y, **common, k=phi @ k, form="predictor")
    priors = xc - (k @ (y.T - c @ xcp.T - d @ u.T)).T
    np.testing.assert_allclose(priors, xcp, rtol=1e-10, atol=1e-10)

    # causality: y[j] reaches the predictor at j+1, the current form at j
    j = 37
    y2 = y.copy()
    y2[j] += 1.0
    xp2 = ref.run_observer(u, y2, **common, k=k, form="predictor")
    xc2 = ref.run_observer(u, y2, **common, k=k, form="current")
    assert np.array_equal(xp2[: j + 1], xp[: j + 1]) and not np.allclose(xp2[j + 1], xp[j + 1])
    assert np.array_equal(xc2[:j], xc[:j]) and not np.allclose(xc2[j], xc[j])
    # u[j] enters the prior at j through Gamma1 (but not at the first sample: x0)
    u3 = u.copy()
    u3[0] += 1.0
    xp3 = ref.run_observer(u3, y, **common, k=k, form="predictor")
    assert np.array_equal(xp3[0], x0)


def case_gains(golden: dict[str, Any]) -> dict[str, np.ndarray]:
    """Case name → observer gain (observer cases: params.k; estimators: params.observer.k)."""
    gains: dict[str, np.ndarray] = {}
    for case in golden["cases"]:
        params = case["params"]
        if case["kind"] == "observer":
            gains[case["name"]] = np.asarray(params["k"], dtype=float)
        elif case["kind"] == "estimator":
            gains[case["name"]] = np.asarray(params["observer"]["k"], dtype=float)
    return gains


@pytest.fixture(scope="module")
def fresh_golden(golden_on_disk: dict[str, Any]) -> dict[str, Any]:
    """make_golden.py's document, with the checked-in observer gains pinned (the solver
    part that differs between LAPACK builds; the designs are checked on their own below)."""
    return load_make_golden().build_golden(pinned_gains=case_gains(golden_on_disk))


def test_estimator_is_the_chain_of_blocks(fresh_golden: dict[str, Any]) -> None:
    """u[k] = [x_a[k], v_hat[k], i_a[k]], y = f_hat, RFOB on i_prev (all estimator cases,
    including the full-system one, where the i_a column matters)."""
    cases = [c for c in fresh_golden["cases"] if c["kind"] == "estimator"]
    assert len(cases) >= 3
    for case in cases:
        p, inp = case["params"], case["inputs"]
        x_a, i_a = np.asarray(inp["x_a"]), np.asarray(inp["i_a"])
        dob = {k: v for k, v in p["dob"].items() if k != "derived"}
        rfob = {k: v for k, v in p["rfob"].items() if k != "derived"}
        keys = ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "x0")
        obs = {k: p["observer"][k] for k in keys}
        out = ref.run_estimator(x_a, i_a, dob, rfob, obs)
        v, d = ref.run_dob(x_a, i_a, **dob)
        i_prev = np.concatenate([[0.0], i_a[:-1]])
        f = ref.run_rfob(d, v, i_prev, **rfob)
        x = ref.run_observer(np.column_stack([x_a, v, i_a]), f[:, None], **obs)
        assert np.array_equal(out["v_a"], v) and np.array_equal(out["d"], d)
        assert np.array_equal(out["f_reac"], f) and np.array_equal(out["x_hat"], x)


# --------------------------------------------------------------------------------------
# golden-file helpers and the file itself
# --------------------------------------------------------------------------------------


def test_foh_discretisation() -> None:
    """G0 + G1 = ZOH Gamma, and G1 = int_0^Ts e^{A(Ts - t)} B t/Ts dt by quadrature."""
    mg = load_make_golden()
    model = mg.chain_model(0.063, 6.31, 0.08, [0.019] * 3, [300.0, 250.0, 350.0, 200.0],
                           [0.1, 0.05, 0.15, 0.08])
    a, b = model["a_p"], model["b_p"]
    phi, g0, g1 = mg.foh(a, b, TS)
    phi_z, gz = mg.zoh(a, b, TS)
    np.testing.assert_allclose(phi, phi_z, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(g0 + g1, gz, rtol=1e-12, atol=1e-15)
    lam, _ = scipy.integrate.quad_vec(
        lambda t: scipy.linalg.expm(a * (TS - t)) @ b * (t / TS), 0.0, TS, epsabs=1e-16
    )
    np.testing.assert_allclose(g1, lam, rtol=1e-9, atol=1e-14)
    # exact for a linear input: compare with the exponential of the input-augmented system
    u0, u1 = np.array([1e-3, 0.02, 0.0]), np.array([3e-3, -0.01, 0.0])
    x0 = np.arange(6) * 1e-4
    aug = np.zeros((12, 12))
    aug[:6, :6], aug[:6, 6:9] = a, b
    aug[6:9, 9:12] = np.eye(3)
    z = scipy.linalg.expm(aug * TS) @ np.concatenate([x0, u0, (u1 - u0) / TS])
    np.testing.assert_allclose(phi @ x0 + g0 @ u0 + g1 @ u1, z[:6], rtol=1e-10, atol=1e-16)


def test_chain_model_reaction_force() -> None:
    """Actuator row of the full model is (k_f i - b v - f_reac)/m; plant side is its block."""
    mg = load_make_golden()
    m = mg.chain_model(0.063, 6.31, 0.08, [0.019] * 3, [300.0, 250.0, 350.0, 200.0],
                       [0.1, 0.05, 0.15, 0.08])
    rng = np.random.default_rng(0)
    z = rng.standard_normal(8)
    i = 0.3
    f = 300.0 * (z[0] - z[2]) + 0.1 * (z[1] - z[3])
    assert (m["c"] @ z)[0] == pytest.approx(f)
    assert (m["a"] @ z + m["b"][:, 0] * i)[1] == pytest.approx((6.31 * i - 0.08 * z[1] - f) / 0.063)
    u = np.array([z[0], z[1], 123.0])
    np.testing.assert_allclose(m["a_p"] @ z[2:] + m["b_p"] @ u, (m["a"] @ z)[2:], rtol=1e-12)
    assert (m["c_p"] @ z[2:] + m["d_p"] @ u)[0] == pytest.approx(f)
    # masses see the reaction: m1 x1'' = f - k1 (x1 - x2) - c1 (v1 - v2)
    acc1 = (f - 250.0 * (z[2] - z[4]) - 0.05 * (z[3] - z[5])) / 0.019
    assert (m["a"] @ z)[3] == pytest.approx(acc1)
    # the far end is grounded: m3 x3'' = k2 (x2 - x3) + c2 (v2 - v3) - k3 x3 - c3 v3
    acc3 = (350.0 * (z[4] - z[6]) + 0.15 * (z[5] - z[7]) - 200.0 * z[6] - 0.08 * z[7]) / 0.019
    assert (m["a"] @ z)[7] == pytest.approx(acc3)


@pytest.fixture(scope="module")
def golden_on_disk() -> dict[str, Any]:
    with GOLDEN.open() as fh:
        return json.load(fh)


def compare(a: Any, b: Any, path: str = "") -> None:
    """Structures equal; numeric arrays to 1e-10 of their largest entry (exact on the same
    machine; the slack only absorbs LAPACK/BLAS differences between machines)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), path
        for k in a:
            compare(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, list) and a and any(isinstance(v, (dict, str)) for v in a):
        assert isinstance(b, list) and len(a) == len(b), path
        for i, (va, vb) in enumerate(zip(a, b)):
            compare(va, vb, f"{path}[{i}]")
    elif isinstance(a, (list, float)) or (isinstance(a, int) and isinstance(b, float)):
        xa, xb = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        assert xa.shape == xb.shape, path
        scale = max(float(np.max(np.abs(xb), initial=0.0)), 1e-300)
        assert np.max(np.abs(xa - xb), initial=0.0) <= 1e-10 * scale, path
    else:
        assert a == b, path


def test_golden_gains_are_the_designs(golden_on_disk: dict[str, Any]) -> None:
    """The checked-in gains are what the generator's designs give here. Loose on purpose:
    the baseline DARE (noise regularised at 1e-16) moves by ~1e-5 relative between LAPACK
    builds; a changed design recipe (poles, noise model, form) moves them by far more."""
    generator = load_make_golden()
    generator.build_cases()
    designed = dict(generator.DESIGNED_GAINS)
    on_disk = case_gains(golden_on_disk)
    assert set(designed) == set(on_disk)
    for name, k in on_disk.items():
        np.testing.assert_allclose(designed[name], k, rtol=1e-3, atol=1e-3 * np.abs(k).max(),
                                   err_msg=name)


def test_golden_file_is_up_to_date(
    golden_on_disk: dict[str, Any], fresh_golden: dict[str, Any]
) -> None:
    """The checked-in golden.json equals what make_golden.py produces now."""
    disk = dict(golden_on_disk)
    fresh = dict(fresh_golden)
    disk.pop("environment", None)
    fresh.pop("environment", None)
    compare(fresh, disk)


def test_golden_file_shape(golden_on_disk: dict[str, Any]) -> None:
    """Required cases exist, sizes are bounded, every observer design is stable."""
    cases = golden_on_disk["cases"]
    names = [c["name"] for c in cases]
    assert len(set(names)) == len(names)
    kinds = {c["kind"] for c in cases}
    assert kinds == {"dob", "rfob", "observer", "estimator"}
    assert GOLDEN.stat().st_size < 3.2e6
    seen = set()
    for c in cases:
        n = len(next(iter(c["inputs"].values())))
        assert n <= 2000
        obs = c["params"] if c["kind"] == "observer" else c["params"].get("observer")
        if obs is not None:
            phi, k, cm = (np.asarray(obs[key]) for key in ("phi", "k", "c"))
            err = phi - k @ cm if obs["form"] == "predictor" else phi - phi @ k @ cm
            assert np.max(np.abs(np.linalg.eigvals(err))) < 1
            g1 = np.asarray(obs["gamma1"])
            seen.add((c["kind"], phi.shape[0], np.asarray(obs["gamma0"]).shape[1],
                      obs["form"], bool(np.any(g1 != 0))))
    for nx in (2, 6):
        for form in ("predictor", "current"):
            assert any(s[:2] == ("observer", nx) and s[3] == form for s in seen)
    assert ("observer", 6, 3, "predictor", True) in seen
    assert ("observer", 6, 3, "current", True) in seen
    assert ("observer", 6, 3, "current", False) in seen
    assert ("observer", 8, 1, "current", False) in seen
    assert ("estimator", 6, 3, "current", True) in seen
    assert ("estimator", 6, 3, "predictor", False) in seen
    assert ("estimator", 8, 3, "predictor", False) in seen
    orders = {c["params"]["order"] for c in cases if c["kind"] == "dob"}
    assert orders == {2, 3}
    eps = {c["params"]["smoothing_velocity"] for c in cases if c["kind"] == "rfob"}
    assert 0.0 in eps and any(e > 0 for e in eps)


def test_golden_replay_from_json(golden_on_disk: dict[str, Any]) -> None:
    """Every case can be rebuilt from the JSON alone (what the Rust tests will do)."""
    for c in golden_on_disk["cases"]:
        p, inp, out = c["params"], c["inputs"], c["outputs"]
        if c["kind"] == "dob":
            args = {k: p[k] for k in ("mass", "force_constant", "bandwidth", "sample_time", "order")}
            v, d = ref.run_dob(inp["x_a"], inp["i_a"], **args)
            got = {"v_a": v, "d": d}
        elif c["kind"] == "rfob":
            args = {k: v for k, v in p.items() if k not in ("derived", "model")}
            got = {"f_reac": ref.run_rfob(inp["d"], inp["v"], inp["i_prev"], **args)}
            assert inp["i_prev"] == [0.0] + inp["i_a"][:-1]
        elif c["kind"] == "observer":
            keys = ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "x0")
            got = {"x_hat": ref.run_observer(inp["u"], inp["y"], **{k: p[k] for k in keys})}
        else:
            dob = {k: v for k, v in p["dob"].items() if k != "derived"}
            rfob = {k: v for k, v in p["rfob"].items() if k != "derived"}
            keys = ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "x0")
            obs = {k: p["observer"][k] for k in keys}
            got = ref.run_estimator(inp["x_a"], inp["i_a"], dob, rfob, obs)
        assert set(got) == set(out), c["name"]
        for key, val in got.items():
            want = np.asarray(out[key])
            scale = np.max(np.abs(want))
            assert np.max(np.abs(val - want)) <= 1e-13 * scale, (c["name"], key)
