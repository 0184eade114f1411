"""The paper's error dynamics (eqs. 11-14): the error matrix ``(I - c M L)^{-1} (A + k M L)``,
the maps between the paper's gain ``M`` and the state-form gain ``M'``, and the gain of the
paper's experiment."""

# The derivation (the "module notes" the docstrings refer to). With
# ``f = k (x_a - x_1) + c (v_a - v_1)`` the force on the actuator, the innovation
# ``f_hat - f_model`` and a model force that uses the derivative of the estimate,
# ``f_model = k (x_a - L x_hat) + c (v_a - L dx_hat/dt)``, the error ``e = x - x_hat`` obeys
# ``e' = A e - M (f - f_model) = A e + k M L e + c M L e'``, i.e. eq. 14,
#
#     e' = (I - c M L)^{-1} (A + k M L) e.
#
# Because ``L A = L_v`` (the derivative of the observed position is a state) this is the
# ordinary state form ``e' = (A - M' C) e`` with ``C = -k L - c L A`` and
# ``M' = M / (1 - c L M)`` (Sherman-Morrison), back ``M = M' / (1 + c L M')``. The opposite
# sign convention (force on the plant, or innovation ``f_model - f_hat``) flips ``k`` and
# ``c``: ``(I + c M L)^{-1} (A - k M L)``.

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._common import FloatArray
from .models import MassSpringChain, as_model

__all__ = ["paper_error_matrix", "paper_gain_to_state_gain", "state_gain_to_paper_gain", "PAPER_M"]

#: The observer gain of the paper's experiment (8 entries: the full 8-state system).
PAPER_M: FloatArray = np.array([0.3, 0.1, 0.3, 0.3, 0.1, 0.2, 3.0, 3.0])


def unit_row(L: ArrayLike | int, n: int) -> FloatArray:
    if isinstance(L, (int, np.integer)):
        if not 0 <= int(L) < n:
            raise ValueError(f"L as an index must be in [0, {n}), got {L}")
        row = np.zeros(n)
        row[int(L)] = 1.0
        return row
    row = np.asarray(L, dtype=np.float64).ravel()
    if row.size != n:
        raise ValueError(f"L must have {n} entries, got {row.size}")
    return row


def paper_gain_to_state_gain(M: ArrayLike, c: float, L: ArrayLike | int = 0) -> FloatArray:
    """Map the paper's gain ``M`` (eq. 11) to the state-form gain ``M' = M / (1 - c L M)``.

    Parameters
    ----------
    M : array_like, shape (n,)
        Paper-form gain.
    c : float
        Damping of the observed link (N s/m), with the sign of the convention used
        (``+c`` for the paper's).
    L : array_like of shape (n,) or int, optional
        Selection row of the observed position, or its index (default 0, the paper's
        ``L = [1 0 ... 0]``).

    Returns
    -------
    ndarray, shape (n, 1)
        ``M'``, the gain of ``x_hat' = A x_hat + B u + M' (y - C x_hat - D u)``.

    Raises
    ------
    ValueError
        If ``1 - c L M = 0`` (the paper form is then not defined).
    """
    m = np.asarray(M, dtype=np.float64).ravel()
    row = unit_row(L, m.size)
    den = 1.0 - float(c) * float(row @ m)
    if abs(den) <= 1e-14:
        raise ValueError("M: 1 - c L M is zero, so (I - c M L) is singular")
    return (m / den).reshape(-1, 1)


def state_gain_to_paper_gain(M_state: ArrayLike, c: float, L: ArrayLike | int = 0) -> FloatArray:
    """Inverse of :func:`paper_gain_to_state_gain`: ``M = M' / (1 + c L M')``.

    Parameters
    ----------
    M_state : array_like, shape (n,)
        State-form gain ``M'``.
    c : float
        Damping of the observed link with the convention's sign.
    L : array_like of shape (n,) or int, optional
        Selection row or index of the observed position (default 0).

    Returns
    -------
    ndarray, shape (n, 1)
        Paper-form gain ``M``.

    Raises
    ------
    ValueError
        If ``1 + c L M' = 0`` (no paper-form gain gives this state gain).
    """
    m = np.asarray(M_state, dtype=np.float64).ravel()
    row = unit_row(L, m.size)
    den = 1.0 + float(c) * float(row @ m)
    if abs(den) <= 1e-14:
        raise ValueError("M_state: 1 + c L M' is zero; no paper-form gain maps to it")
    return (m / den).reshape(-1, 1)


def paper_setup(system: Any, n: int, stiffness: float | None, damping: float | None,
                 observed: int | None) -> tuple[FloatArray, float, float, int, tuple[str, ...] | None]:
    if isinstance(system, MassSpringChain):
        nn = system.nmasses
        if n == 2 * nn:
            model = system.plant_model()
            default_obs = 0
        elif n == 2 * nn + 2:
            model = system.full_model()
            default_obs = 2  # x_1 in [x_a, v_a, x_1, v_1, ...]
        else:
            raise ValueError(f"M must have {2 * nn} (plant side) or {2 * nn + 2} (full system) entries, got {n}")
        k = system.stiffness[0] if stiffness is None else float(stiffness)
        c = system.damping[0] if damping is None else float(damping)
        A = model.A
        names = model.state_names
    else:
        model = as_model(system)
        if stiffness is None or damping is None:
            raise ValueError("stiffness and damping must be given when system is not a MassSpringChain")
        k, c = float(stiffness), float(damping)
        A = model.A
        names = model.state_names
        default_obs = 0
        if model.nstates != n:
            raise ValueError(f"M must have {model.nstates} entries to match the model, got {n}")
    obs = default_obs if observed is None else int(observed)
    if not 0 <= obs < n:
        raise ValueError(f"observed must be a state index in [0, {n}), got {observed}")
    return A, k, c, obs, names


def signed_coefficients(k: float, c: float, convention: str) -> tuple[float, float]:
    if convention == "paper":
        return k, c
    if convention == "opposite":
        return -k, -c
    raise ValueError(f"convention must be 'paper' or 'opposite', got {convention!r}")


def paper_error_matrix(system: Any, M: ArrayLike, *, stiffness: float | None = None, damping: float | None = None,
                       observed: int | None = None, convention: str = "paper") -> FloatArray:
    """The paper's error matrix ``(I - c M L)^{-1} (A + k M L)`` (eq. 14).

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain (the view follows from ``len(M)``: ``2N`` the plant side, ``2N+2`` the
        full system, states ``[x_a, v_a, x_1, v_1, ...]``), or a continuous model whose
        ``A`` is used (then ``stiffness`` and ``damping`` are required).
    M : array_like, shape (n,)
        Paper-form gain, in the model's state order.
    stiffness : float, optional
        ``k`` of the link between actuator and the observed mass (default the chain's
        ``stiffness[0]``).
    damping : float, optional
        ``c`` of that link (default the chain's ``damping[0]``).
    observed : int, optional
        Index of the observed position, the 1 of ``L``. Default: ``x_1``, index 0 on the
        plant side (the paper's ``L = [1 0 ... 0]``) and 2 on the full system (where the
        paper's ``L = [1 0 ... 0]`` can only select ``x_1`` if its state order puts the
        plant first; see ``MassSpringChain.full_model(order="plant-first")``).
    convention : {"paper", "opposite"}, optional
        ``"paper"``: ``(I - c M L)^{-1} (A + k M L)``, derived in the module notes for
        ``f`` the force on the actuator and innovation ``f_hat - f_model``.
        ``"opposite"``: ``(I + c M L)^{-1} (A - k M L)``.

    Returns
    -------
    ndarray, shape (n, n)
        The error matrix; the observer converges when it is Hurwitz.

    Raises
    ------
    ValueError
        If sizes do not match, an option is unknown, or ``I - c M L`` is singular.
    """
    m = np.asarray(M, dtype=np.float64).ravel()
    A, k, c, obs, _ = paper_setup(system, m.size, stiffness, damping, observed)
    ks, cs = signed_coefficients(k, c, convention)
    n = m.size
    row = unit_row(obs, n)
    pivot = 1.0 - cs * float(row @ m)
    if abs(pivot) <= 1e-14:
        raise ValueError("M: I - c M L is singular (c L M = 1)")
    # I - c M L is the identity less a rank-one term, so its inverse is exact in closed form
    # (Sherman-Morrison): I + c M L / (1 - c L M). Its only ill-conditioning is a small
    # 1 - c L M, refused above; a general solve instead saw the large entries of M (1e8 for
    # fast poles) as an ill-conditioned matrix and printed scipy's LinAlgWarning.
    right = A + ks * np.outer(m, row)
    return np.asarray(right + np.outer(cs * m / pivot, row @ right), dtype=np.float64)
