"""Assertions shared by the property tests: errors that name their cause, placed poles.

Tolerance on placed poles: ``REL = 1e-8`` relative, for a repeated pole on the centroid of
its cluster (see ``arso.placement``). A *simple* pole is only as accurate as the eigenvalue
problem of ``A - L C`` allows -- any correct gain gives the same closed loop, and rounding
alone moves eigenvalue ``i`` by about ``eps * kappa_i * ||A - L C||`` (``kappa_i`` its
condition number) -- so a simple pole is checked to
``max(REL, eps * kappa_i * ||A - L C|| / |p_i|)``, with ``kappa_i`` and the norm taken on the
balanced matrix (see :func:`simple_pole_tolerances`).
"""

from __future__ import annotations

import re
from typing import Any, Callable

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import arso
from arso.placement import match_poles

EPS = float(np.finfo(np.float64).eps)
REL = 1e-8


def message(exc: BaseException) -> str:
    """Exception text including notes (pyo3 names a bad argument in a note: "while processing 'mass'")."""
    return "\n".join([str(exc), *getattr(exc, "__notes__", [])])


def raises_naming(exc_types: type[BaseException] | tuple[type[BaseException], ...], pattern: str,
                  call: Callable[[], Any]) -> None:
    """``call()`` raises one of ``exc_types`` whose text (with notes) matches ``pattern``."""
    with pytest.raises(exc_types) as info:
        call()
    text = message(info.value)
    assert re.search(pattern, text), f"{type(info.value).__name__} {text!r} does not match {pattern!r}"


def eigenvalue_conditions(closed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Condition number ``kappa_i = ||x_i|| ||y_i|| / |y_i^H x_i|`` of the eigenvalue of
    ``closed`` paired with each entry of ``values``."""
    w, vl, vr = scipy.linalg.eig(closed, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.maximum(
        np.abs(np.sum(vl.conj() * vr, axis=0)), 1e-300)
    rows, cols = scipy.optimize.linear_sum_assignment(np.abs(values[:, None] - w[None, :]))
    out = np.empty(values.size)
    out[rows] = kappa[cols]
    return out


def simple_pole_tolerances(closed: np.ndarray, achieved: np.ndarray) -> np.ndarray:
    """Relative tolerance of each simple eigenvalue ``achieved`` of ``closed = A - L C``:
    ``max(REL, eps kappa_i ||M|| / |p_i|)`` on the balanced ``M = D^-1 (A - L C) D``.

    The condition number is not invariant under a diagonal similarity; the balanced one is
    what rounding sees (arso places on balanced data, LAPACK balances before its eigenvalue
    iteration), and it can be orders of magnitude below the unbalanced one."""
    balanced, _ = scipy.linalg.matrix_balance(closed, permute=False)
    kappa = eigenvalue_conditions(balanced, achieved)
    norm = float(np.linalg.norm(balanced, 2))
    return np.maximum(REL, EPS * kappa * norm / np.maximum(np.abs(achieved), 1e-300))


def assert_placed(placement: arso.ObserverPlacement, closed: np.ndarray) -> None:
    """Eigenvalues of ``closed = A - L C``, computed here, near the requested poles (module
    notes): the centroid of a repeated pole to ``REL``; a simple pole to
    :func:`simple_pole_tolerances`. Also the placement's own report is sane."""
    requested = placement.requested
    achieved = match_poles(scipy.linalg.eigvals(closed), requested)
    tolerances = simple_pole_tolerances(closed, achieved)
    for lam in np.unique(requested):
        same = requested == lam
        err = abs(complex(np.mean(achieved[same])) - lam) / abs(lam)
        tol = REL if np.count_nonzero(same) > 1 else float(tolerances[same][0])
        assert err <= tol, f"pole {lam:.6g}: relative error {err:.3g} > {tol:.3g}"
    assert np.all(np.isfinite(placement.gain)) and np.isfinite(placement.gain_norm)
    assert placement.cond_eigvec >= 1.0 and placement.spread >= 0.0 and placement.pole_error >= 0.0
