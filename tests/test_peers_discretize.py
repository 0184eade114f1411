"""Peers' discretisation cases (scipy test_cont2discrete, python-control discrete_test) through ``arso.c2d``.

The data, its sources and the peers' tolerances are in
``tests/data/peers/discretization_cases.py``. Transfer functions and zero-pole-gain forms
are converted to state space and back with scipy.signal (tf2ss, ss2tf, zpk2ss, ss2zpk).
"""

from __future__ import annotations

import cmath
from typing import Any

import numpy as np
import pytest
import scipy.signal

import arso
from checks import raises_naming
from peers import case_ids, peer_cases

STATE_SPACE = peer_cases("discretization_cases", "STATE_SPACE")
TRANSFER_FUNCTIONS = peer_cases("discretization_cases", "TRANSFER_FUNCTIONS")
ZPK = peer_cases("discretization_cases", "ZPK")
MATCHED = peer_cases("discretization_cases", "MATCHED")
PREWARP = peer_cases("discretization_cases", "PREWARP")
REFUSED = peer_cases("discretization_cases", "REFUSED")
INVARIANTS = peer_cases("discretization_cases", "INVARIANTS")
XP_RTOL = 4.0 * float(np.finfo(np.float64).eps) ** 0.5  # scipy's xp_assert_close default


def assert_peer_close(got: Any, want: Any, case: dict[str, Any], what: str) -> None:
    """The peer's own check: ``decimal`` as assert_array_almost_equal, else rtol/atol."""
    if "decimal" in case:
        np.testing.assert_array_almost_equal(got, want, decimal=case["decimal"], err_msg=what)
    else:
        np.testing.assert_allclose(got, want, rtol=case.get("rtol", 0.0), atol=case.get("atol", 0.0),
                                   err_msg=what)


def tf_model(num: Any, den: Any) -> arso.LinearModel:
    return arso.LinearModel(*scipy.signal.tf2ss(num, den))


def dc_gain(model: arso.LinearModel) -> complex:
    n = model.nstates
    if model.isdiscrete:
        return complex((model.D + model.C @ np.linalg.solve(np.eye(n) - model.A, model.B))[0, 0])
    return complex((model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0])


@pytest.mark.parametrize("case", STATE_SPACE, ids=case_ids(STATE_SPACE))
def test_peer_state_space_case(case: dict[str, Any]) -> None:
    model = arso.LinearModel(case["A"], case["B"], case["C"], case["D"])
    d = arso.c2d(model, case["dt"], case["method"])
    assert d.isdiscrete and d.dt == case["dt"]
    for name, want in case["expected"].items():
        assert_peer_close(getattr(d, name), want, case, name)


@pytest.mark.parametrize("case", TRANSFER_FUNCTIONS, ids=case_ids(TRANSFER_FUNCTIONS))
def test_peer_transfer_function_case(case: dict[str, Any]) -> None:
    d = arso.c2d(tf_model(case["num"], case["den"]), case["dt"], case["method"])
    num, den = scipy.signal.ss2tf(d.A, d.B, d.C, d.D)
    assert_peer_close(num[0], case["expected_num"], case, "num")
    assert_peer_close(den, case["expected_den"], case, "den")


@pytest.mark.parametrize("case", ZPK, ids=case_ids(ZPK))
def test_peer_zero_pole_gain_case(case: dict[str, Any]) -> None:
    model = arso.LinearModel(*scipy.signal.zpk2ss(case["zeros"], case["poles"], case["gain"]))
    d = arso.c2d(model, case["dt"], "zoh")
    z, p, k = scipy.signal.ss2zpk(d.A, d.B, d.C, d.D)
    assert_peer_close(np.sort_complex(z), np.sort_complex(case["expected_zeros"]), case, "zeros")
    assert_peer_close(np.sort_complex(p), np.sort_complex(case["expected_poles"]), case, "poles")
    assert cmath.isclose(k, case["expected_gain"])


# ss2zpk warns about the numerator's tiny leading coefficients (a zero near infinity) when
# it reads the zeros back; the zeros compared are unaffected.
@pytest.mark.filterwarnings("ignore::scipy.signal.BadCoefficients")
@pytest.mark.parametrize("case", MATCHED, ids=case_ids(MATCHED))
def test_peer_matched_case(case: dict[str, Any]) -> None:
    model = tf_model(case["num"], case["den"])
    dt, method = case["dt"], case["method"]
    d = arso.c2d(model, dt, method)
    assert d.dt == dt
    assert cmath.isclose(dc_gain(model), dc_gain(d))
    if method in ("zoh", "matched"):
        zpoles = np.linalg.eigvals(d.A)
        for cpole in np.roots(case["den"]):
            want = cmath.exp(cpole * dt)
            assert cmath.isclose(want, zpoles[np.argmin(np.abs(zpoles - want))])
    if method == "matched":
        zzeros = scipy.signal.ss2zpk(d.A, d.B, d.C, d.D)[0]
        for czero in np.roots(case["num"]):
            want = cmath.exp(czero * dt)
            assert cmath.isclose(want, zzeros[np.argmin(np.abs(zzeros - want))])


@pytest.mark.parametrize("case", PREWARP, ids=case_ids(PREWARP))
def test_peer_prewarp_case(case: dict[str, Any]) -> None:
    model = tf_model(case["num"], case["den"])
    w, dt = case["prewarp"], case["dt"]
    d = arso.c2d(model, dt, "tustin", prewarp=w)
    n = model.nstates
    hc = model.C @ np.linalg.solve(1j * w * np.eye(n) - model.A, model.B) + model.D
    z = np.exp(1j * w * dt)
    hd = d.C @ np.linalg.solve(z * np.eye(n) - d.A, d.B) + d.D
    np.testing.assert_array_almost_equal(hc, hd, decimal=case["decimal"])


@pytest.mark.parametrize("case", REFUSED, ids=case_ids(REFUSED))
def test_peer_method_arso_does_not_offer_is_refused(case: dict[str, Any]) -> None:
    model = tf_model([1.0], [1.0, 1.0])
    raises_naming(ValueError, case["refuse"], lambda: arso.c2d(model, 0.1, case["method"]))


def test_peer_discretising_a_discrete_model_is_refused() -> None:
    # python-control discrete_test.py::test_sample_system_errors.
    d = arso.c2d(tf_model([1.0], [1.0, 1.0]), 0.1)
    raises_naming(ValueError, "continuous", lambda: arso.c2d(d, 1.0))


@pytest.mark.parametrize("case", INVARIANTS, ids=case_ids(INVARIANTS))
def test_peer_step_and_ramp_invariance(case: dict[str, Any]) -> None:
    sys = scipy.signal.tf2ss(case["num"], case["den"])
    dt, count = case["dt"], case["samples"]
    time = np.arange(count) * dt
    model = arso.LinearModel(*sys)
    zoh = arso.c2d(model, dt, "zoh")
    _, y_cont = scipy.signal.step(sys, T=time)
    _, y_disc = scipy.signal.dstep((zoh.A, zoh.B, zoh.C, zoh.D, dt), n=count)
    np.testing.assert_allclose(y_disc[0].ravel(), y_cont.ravel(), rtol=XP_RTOL)
    foh = arso.c2d(model, dt, "foh")
    _, y_cont, _ = scipy.signal.lsim(sys, T=time, U=time)
    _, y_disc, _ = scipy.signal.dlsim((foh.A, foh.B, foh.C, foh.D, dt), u=time)
    np.testing.assert_allclose(y_disc.ravel(), y_cont.ravel(), rtol=XP_RTOL)
