"""The renamed modules: ``arso.place`` is a function, and the old module names still work (warning)."""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterator

import numpy as np
import pytest

import arso
import arso.designs
import arso.kalman_design
import arso.placement
import arso.plotting

A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -3.0]])
C = np.array([[1.0, 0.0, 0.0]])
POLES = [-4.0, -5.0, -6.0]
OLD_TO_NEW = {"place": arso.placement, "design": arso.designs, "kalman": arso.kalman_design, "plot": arso.plotting}


@pytest.fixture
def fresh_shims() -> Iterator[None]:
    """Unimport the shims before and after, so each test sees (and leaves) a clean package."""
    saved_place = arso.__dict__["place"]

    def clear() -> None:
        for old in OLD_TO_NEW:
            sys.modules.pop(f"arso.{old}", None)
            if old != "place":
                arso.__dict__.pop(old, None)
        arso.__dict__["place"] = saved_place

    clear()
    yield
    clear()


def test_place_is_a_function_returning_the_gain() -> None:
    assert callable(arso.place) and arso.place is arso.placement.place
    gain = arso.place(A, C, POLES)
    assert gain.shape == (3, 1)
    np.testing.assert_allclose(np.sort(np.linalg.eigvals(A - gain @ C).real), sorted(POLES), rtol=1e-10)
    np.testing.assert_array_equal(gain, arso.place_observer(A, C, POLES).gain)


@pytest.mark.parametrize("old", sorted(OLD_TO_NEW))
def test_old_module_warns_and_forwards(old: str, fresh_shims: None) -> None:
    with pytest.warns(DeprecationWarning, match=rf"arso\.{old} is deprecated.*import {OLD_TO_NEW[old].__name__}"):
        module = importlib.import_module(f"arso.{old}")
    name = OLD_TO_NEW[old].__all__[0]
    assert getattr(module, name) is getattr(OLD_TO_NEW[old], name)


def test_from_old_module_import_name(fresh_shims: None) -> None:
    with pytest.warns(DeprecationWarning, match=r"arso\.kalman is deprecated"):
        from arso.kalman import kalman_gain
    assert kalman_gain is arso.kalman_design.kalman_gain


def test_old_names_as_package_attributes(fresh_shims: None) -> None:
    with pytest.warns(DeprecationWarning, match=r"arso\.design is deprecated"):
        design_arso = arso.design.design_arso  # type: ignore[attr-defined]
    assert design_arso is arso.designs.design_arso
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        arso.nonexistent  # type: ignore[attr-defined]  # noqa: B018


def test_importing_old_place_keeps_arso_place_callable(fresh_shims: None) -> None:
    # The import system rebinds arso.place to the module it imports: the module must then
    # still run the function, and keep giving the old module's names.
    with pytest.warns(DeprecationWarning, match=r"arso\.place is deprecated"):
        import arso.place
        from arso.place import place_observer
    assert place_observer is arso.placement.place_observer
    assert arso.place is sys.modules["arso.place"]
    np.testing.assert_array_equal(arso.place(A, C, POLES), arso.placement.place(A, C, POLES))


def test_other_shims_are_not_callable(fresh_shims: None) -> None:
    with pytest.warns(DeprecationWarning):
        module = importlib.import_module("arso.design")
    with pytest.raises(TypeError, match="module 'arso.design' is not callable"):
        module()


# --- lqe / dlqe: python-control's semantics, checked against python-control itself --------

CASE_A = np.array([[0.0, 1.0, 0.0], [-2.0, -0.3, 1.0], [0.5, 0.0, -1.0]])
CASE_G = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, 1.0]])
CASE_C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
CASE_Q = np.array([[1.0, 0.2], [0.2, 0.5]])
CASE_R = np.array([[0.1, 0.0], [0.0, 0.2]])
CASE_N = np.array([[0.01, 0.0], [0.0, 0.02]])


def _reference(function_name: str, phi: np.ndarray, cross: np.ndarray | None) -> tuple[np.ndarray, ...]:
    """python-control's gain; with a cross covariance (which python-control does not take),
    through the equivalent uncorrelated problem ``A - S R^-1 C``, ``Q - S R^-1 S^T``, whose
    gain plus ``S R^-1`` is the answer (``S = G NN``)."""
    control = pytest.importorskip("control")
    function = getattr(control, function_name)
    if cross is None:
        return tuple(function(phi, CASE_G, CASE_C, CASE_Q, CASE_R))
    s_over_r = CASE_G @ cross @ np.linalg.inv(CASE_R)
    q_bar = CASE_G @ (CASE_Q - cross @ np.linalg.inv(CASE_R) @ cross.T) @ CASE_G.T
    gain, cov, poles = function(phi - s_over_r @ CASE_C, np.eye(3), CASE_C, q_bar, CASE_R)
    return gain + s_over_r, cov, poles


@pytest.mark.parametrize("cross", [None, CASE_N])
@pytest.mark.parametrize("function_name", ["lqe", "dlqe"])
def test_lqe_dlqe_match_python_control(function_name: str, cross: np.ndarray | None) -> None:
    phi = CASE_A if function_name == "lqe" else np.eye(3) + 0.05 * CASE_A
    args = (phi, CASE_G, CASE_C, CASE_Q, CASE_R) + (() if cross is None else (cross,))
    gain, cov, poles = getattr(arso, function_name)(*args)
    ref_gain, ref_cov, ref_poles = _reference(function_name, phi, cross)
    np.testing.assert_allclose(gain, ref_gain, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cov, ref_cov, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref_poles), rtol=1e-9)
    if function_name == "dlqe" and cross is None:
        predictor, _, _ = arso.kalman_gain(phi, CASE_C, CASE_G @ CASE_Q @ CASE_G.T, CASE_R)
        np.testing.assert_allclose(gain, predictor, rtol=1e-10)


@pytest.mark.parametrize("function_name", ["lqe", "dlqe"])
def test_lqe_dlqe_read_scalars_and_rows_as_python_control_does(function_name: str) -> None:
    # python-control takes RN = 1.0 and C = [1, 0]; arso refused them as "must be 2-D".
    control = pytest.importorskip("control")
    a = [[0.0, 1.0], [0.0, 0.0]] if function_name == "lqe" else [[1.0, 1e-3], [0.0, 1.0]]
    ours = getattr(arso, function_name)(a, [[0.0], [1.0]], [1.0, 0.0], 1.0, 1.0)
    theirs = getattr(control, function_name)(a, [[0.0], [1.0]], [1.0, 0.0], 1.0, 1.0)
    np.testing.assert_allclose(ours[0], theirs[0], rtol=1e-9)
    np.testing.assert_allclose(ours[1], theirs[1], rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError, match=r"G must have shape \(2, m\) to match A, got \(1, 2\)"):
        getattr(arso, function_name)(a, [0.0, 1.0], [1.0, 0.0], 1.0, 1.0)  # a 1-D G is a row, as there


def test_lqe_names_the_bad_argument() -> None:
    with pytest.raises(ValueError, match=r"QN must have shape \(2, 2\)"):
        arso.lqe(CASE_A, CASE_G, CASE_C, np.eye(3), CASE_R)
    with pytest.raises(ValueError, match="RN must be positive definite"):
        arso.dlqe(CASE_A, CASE_G, CASE_C, CASE_Q, np.zeros((2, 2)))
