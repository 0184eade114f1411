"""Peers' Riccati cases (scipy's DAREX benchmarks, python-control lqe/dlqe) through arso's Kalman functions.

The data, its sources and scipy's per-case tolerances are in
``tests/data/peers/riccati_cases.py``. ``kalman_gain(phi, c, Q, R)`` solves the filter
Riccati equation, the dual of the control one: with ``phi = A^T`` and ``c = B^T`` its
covariance ``P`` is the solution ``X`` of the benchmark's equation in ``(A, B, Q, R)``.
python-control's cases go through ``arso.lqe``/``arso.dlqe`` (its own calling convention)
and, for dlqe, through ``kalman_gain`` with ``Q = G QN G^T``; SLICOT's continuous examples
through ``arso.lqe``.
"""

from __future__ import annotations

import builtins
import warnings
from typing import Any

import numpy as np
import pytest
import scipy.linalg

import arso
from checks import raises_naming
from peers import case_ids, peer_cases

DARE = peer_cases("riccati_cases", "DARE")
DLQE = peer_cases("riccati_cases", "DLQE")
LQE = peer_cases("riccati_cases", "LQE")
CARE = peer_cases("riccati_cases", "CARE")

FIXED_HINT = " (known bug; once fixed, delete its known_bug key in tests/data/peers/riccati_cases.py)"

def known_bug(case: dict[str, Any]) -> Any:
    """A strict xfail for a case arso fails today (no refusal, or a misleading ValueError):
    once fixed, the xfail fails and the ``known_bug`` key goes."""
    if "known_bug" not in case:
        return case
    return pytest.param(case, marks=pytest.mark.xfail(strict=True, raises=(pytest.fail.Exception, ValueError),
                                                      reason=case["known_bug"] + FIXED_HINT))


@pytest.mark.parametrize("case", [known_bug(c) for c in DARE], ids=case_ids(DARE))
def test_peer_dare_case(case: dict[str, Any]) -> None:
    a, b, q, r = case["a"], case["b"], case["q"], case["r"]
    if "refuse" in case:
        exc = getattr(builtins, case.get("exception", "ValueError"))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", np.exceptions.ComplexWarning)  # the refusal is what counts
            raises_naming(exc, case["refuse"], lambda: arso.kalman_gain(a.T, b.T, q, r))
        return
    _, _, x = arso.kalman_gain(a.T, b.T, q, r)
    # scipy's residual check, verbatim in meaning.
    bh = b.conj().T
    xa, xb = x @ a, x @ b
    res = a.conj().T @ xa - x + q
    res -= a.conj().T @ xb @ (scipy.linalg.solve(r + bh @ xb, bh) @ xa)
    np.testing.assert_allclose(res, np.zeros_like(res), atol=case["max_tol"])


def assert_lqe_result(L: np.ndarray, P: np.ndarray, poles: np.ndarray, case: dict[str, Any]) -> None:
    np.testing.assert_almost_equal(P, case["expected_P"], decimal=case["decimal"])
    np.testing.assert_almost_equal(L, case["expected_L"], decimal=case["decimal"])
    np.testing.assert_almost_equal(poles, case["expected_poles"], decimal=case["decimal"])


@pytest.mark.parametrize("case", LQE, ids=case_ids(LQE))
def test_peer_lqe_case(case: dict[str, Any]) -> None:
    assert_lqe_result(*arso.lqe(case["A"], case["G"], case["C"], case["QN"], case["RN"]), case)


@pytest.mark.parametrize("case", DLQE, ids=case_ids(DLQE))
def test_peer_dlqe_case(case: dict[str, Any]) -> None:
    assert_lqe_result(*arso.dlqe(case["A"], case["G"], case["C"], case["QN"], case["RN"]), case)
    G = case["G"]
    k_pred, _, P = arso.kalman_gain(case["A"], case["C"], G @ case["QN"] @ G.T, case["RN"])
    poles = np.linalg.eigvals(case["A"] - k_pred @ case["C"])
    assert_lqe_result(k_pred, P, poles, case)


@pytest.mark.parametrize("case", CARE, ids=case_ids(CARE))
def test_peer_care_case(case: dict[str, Any]) -> None:
    n = case["A"].shape[0]
    _, P, _ = arso.lqe(case["A"].T, np.eye(n), case["C"], case["Q"], case["RN"])
    np.testing.assert_allclose(P, case["expected_X"], rtol=0, atol=case["atol"])
