"""Peers' pole-placement cases (python-control, scipy, SLICOT) through ``arso.place_observer``.

The data and its sources are in ``tests/data/peers/placement_cases.py``; the tolerances are
the peers' own. Observer duality: ``eig(A - B K)`` is placed as ``eig(A^T - B^T K^T)``.
Below them, two families from the literature whose exact gain has a closed form: clustered
poles on an integrator chain, and the Mehrmann-Xu family ``A = diag(1..n)``, ``b = 1``.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
import pytest
import scipy.linalg

import arso
from checks import raises_naming, simple_pole_tolerances
from peers import case_ids, peer_cases

CASES = peer_cases("placement_cases")


def assert_poles_close(achieved: np.ndarray, requested: np.ndarray, rtol: float, atol: float) -> None:
    """Each requested pole within ``atol + rtol |p|`` of its achieved eigenvalue; a pole of
    multiplicity >= 3 on the centroid of its cluster (its eigenvalues are split by
    ``(eps ||A||)^(1/m)`` under any rounding, see ``arso.place``)."""
    matched = arso.match_poles(achieved, requested)
    for lam in np.unique(requested):
        same = requested == lam
        got = matched[same] if np.count_nonzero(same) < 3 else np.array([np.mean(matched[same])])
        err = float(np.max(np.abs(got - lam)))
        assert err <= atol + rtol * abs(lam), f"pole {lam}: off by {err:.3g} (achieved {matched[same]})"

FIXED_HINT = " (known bug; once fixed, delete its known_bug key in tests/data/peers/placement_cases.py)"

def known_bug(case: dict[str, Any]) -> Any:
    """The case as a parameter; a strict xfail when it carries a ``known_bug``: once the
    defect is fixed the xfail fails, and the marker (or the ``known_bug`` key) goes."""
    if "known_bug" not in case:
        return case
    return pytest.param(case, marks=pytest.mark.xfail(strict=True, raises=AssertionError,
                                                      reason=case["known_bug"] + FIXED_HINT))


@pytest.mark.parametrize("case", [known_bug(c) for c in CASES], ids=case_ids(CASES))
def test_peer_placement_case(case: dict[str, Any]) -> None:
    A, B = np.asarray(case["A"], dtype=float), np.asarray(case["B"], dtype=float)
    poles = np.asarray(case["poles"], dtype=complex)
    domain = case.get("domain", "continuous")
    if "refuse" in case:
        raises_naming(ValueError, case["refuse"], lambda: arso.place_observer(A.T, B.T, poles, domain=domain))
        return
    K = arso.place_observer(A.T, B.T, poles, domain=domain).gain.T
    achieved = scipy.linalg.eigvals(A - B @ K)
    assert_poles_close(achieved, poles, case["rtol"], case["atol"])
    if "expected_gain" in case:
        np.testing.assert_allclose(K, case["expected_gain"], rtol=0, atol=case["gain_atol"])


# ---------------------------------------------------------------------------------------
# Clustered poles on an integrator chain. With A the upper shift and C = e_1, A - L C is a
# companion matrix whose characteristic polynomial is s^n + l_1 s^(n-1) + ... + l_n, so the
# exact gain is numpy's np.poly(poles)[1:] (independent of arso's Hessenberg/Ackermann).


@pytest.mark.parametrize("n", [3, 4, 6, 8])
@pytest.mark.parametrize("spread", [1e-2, 1e-4, 1e-6])
def test_clustered_poles_on_an_integrator_chain(n: int, spread: float) -> None:
    poles = -1.0 - spread * np.arange(n)
    gain = arso.place_observer(np.eye(n, k=1), np.eye(1, n), poles).gain.ravel()
    want = np.poly(poles)[1:]
    np.testing.assert_allclose(gain, want, rtol=1e-13, atol=0)


def test_real_pole_sharing_the_real_part_of_a_complex_pair() -> None:
    # (s + 2)(s^2 + 4 s + 5) = s^3 + 6 s^2 + 13 s + 10.
    gain = arso.place_observer(np.eye(3, k=1), np.eye(1, 3), [-2 + 1j, -2 - 1j, -2]).gain.ravel()
    np.testing.assert_allclose(gain, [6.0, 13.0, 10.0], rtol=1e-13)


# ---------------------------------------------------------------------------------------
# Mehrmann and Xu, "An analysis of the pole placement problem I: the single-input case",
# Electron. Trans. Numer. Anal. 4 (1996) 89-105: A = diag(1..n), b = (1, ..., 1), poles
# -1..-n. The gain has the closed form k_i = prod_j (a_i - p_j) / prod_{j != i} (a_i - a_j)
# (partial fractions of the closed-loop characteristic polynomial), while the closed-loop
# eigenvalues grow as ill-conditioned as any method can make them: from n of about 8 the
# requested poles cannot be recovered from eig(A - b k) in floating point at all.


def mehrmann_xu_gain(n: int) -> np.ndarray:
    a = np.arange(1.0, n + 1.0)
    return np.array([np.prod(a[i] + a) / np.prod(np.delete(a[i] - a, i)) for i in range(n)])


@pytest.mark.parametrize("n", range(2, 16))
def test_mehrmann_xu_family(n: int) -> None:
    a = np.arange(1.0, n + 1.0)
    A, b, poles = np.diag(a), np.ones((n, 1)), -a
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a conditioning warning is an allowed answer
        try:
            placement = arso.place_observer(A.T, b.T, poles)
        except ValueError as exc:  # so is a refusal, if it names the conditioning
            assert "condition" in str(exc), str(exc)
            return
    k = placement.gain.ravel()
    want = mehrmann_xu_gain(n)
    assert np.max(np.abs(k - want)) <= 1e-13 * np.max(np.abs(want))
    # The reported pole error is what the eigenvalues of the placed (dual) matrix give.
    achieved = arso.match_poles(scipy.linalg.eigvals(A.T - placement.gain @ b.T), poles.astype(complex))
    err = float(np.max(np.abs(achieved - poles) / np.abs(poles)))
    assert placement.pole_error == pytest.approx(err, rel=1e-3, abs=1e-14)
    # And each pole is as close as its eigenvalue condition number allows, while that
    # first-order bound means anything (all below 1: n <= 8 here).
    closed = A.T - placement.gain @ b.T
    tolerances = simple_pole_tolerances(closed, achieved)
    if np.max(tolerances) < 1.0:
        errors = np.abs(achieved - poles) / np.abs(poles)
        assert np.all(errors <= tolerances), (errors, tolerances)
