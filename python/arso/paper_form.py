"""The ARSO gain in the paper's form (eq. 11): :func:`design_paper_form` and its discretisation."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._common import NU, ComplexArray, FloatArray, Form, Hold, check_form
from .design_model import full_system_model, plant_side_model
from .discretize import c2d_hold
from .export import json_class
from .models import LinearModel, MassSpringChain, as_model
from .observer_design import ObserverDesign, default_filters
from .paper_error_dynamics import (paper_setup, signed_coefficients, unit_row, paper_error_matrix, state_gain_to_paper_gain)
from .placement import ObserverPlacement, match_poles, place_observer
from .runtime import DOBParams, RFOBParams

__all__ = ["PaperFormDesign", "design_paper_form"]


@json_class
@dataclass(frozen=True, eq=False, repr=False)
class PaperFormDesign:
    """Continuous ARSO gain in the paper's form (eq. 11), from :func:`design_paper_form`.

    Parameters
    ----------
    M : ndarray, shape (n, 1)
        Paper-form gain.
    state_gain : ndarray, shape (n, 1)
        Equivalent state-form gain ``M'``.
    requested_poles : ndarray of complex
        Requested continuous poles.
    achieved_poles : ndarray of complex
        Eigenvalues of the paper's error matrix with ``M``, paired with the requested ones.
    placement : ObserverPlacement
        Placement of ``M'`` on ``(A, C)``.
    A : ndarray, shape (n, n)
        State matrix.
    C : ndarray, shape (1, n)
        Equivalent output row ``-k L - c L A`` (signed per convention).
    observed : int
        Index of the observed position.
    stiffness : float
        ``k`` used.
    damping : float
        ``c`` used.
    convention : str
        ``"paper"`` or ``"opposite"``.
    state_names : tuple of str or None
        State names.
    chain : MassSpringChain or None
        The chain, when the design came from one.
    """

    M: FloatArray
    state_gain: FloatArray
    requested_poles: ComplexArray
    achieved_poles: ComplexArray
    placement: ObserverPlacement
    A: FloatArray
    C: FloatArray
    observed: int
    stiffness: float
    damping: float
    convention: str
    state_names: tuple[str, ...] | None = None
    chain: MassSpringChain | None = None

    @property
    def method(self) -> str:
        """Always ``"arso-paper-form"``."""
        return "arso-paper-form"

    def __repr__(self) -> str:
        # The matrices would run to dozens of lines: the repr says what the design is; the fields hold the data.
        slowest = float(np.max(self.achieved_poles.real)) if self.achieved_poles.size else float("nan")
        return (f"PaperFormDesign({self.method!r}, {self.A.shape[0]} states, {self.requested_poles.size} poles placed, "
                f"slowest achieved real part {slowest:.6g} rad/s, observed={self.observed}, "
                f"k={self.stiffness:g} N/m, c={self.damping:g} N s/m, convention={self.convention!r})")

    def discretize(self, dt: float, hold: Hold = "zoh", form: Form = "current", *, dob: DOBParams | None = None,
                   rfob: RFOBParams | None = None) -> ObserverDesign:
        """Discretise the continuous observer into a runtime design (continuous design path).

        The continuous observer ``x_hat' = (A - M' C) x_hat + (B - M' D) u + M' y`` is
        discretised with ``y = f_hat`` held and ``u`` per ``hold``; matching it to the
        runtime form gives ``K = Gamma_y``, ``Phi = Phi_obs + K C``,
        ``Gamma0 = Gamma_obs,0 + K D``, ``Gamma1 = Gamma_obs,1``, so that
        ``eig(Phi - K C) = exp(eig(A - M' C) Ts)`` exactly.

        Parameters
        ----------
        dt : float
            Sample time in s.
        hold : {"zoh", "foh"}, optional
            Hold of ``x_a, v_a``.
        form : {"current", "predictor"}, optional
            Form of the runtime gain. Default ``"current"``, as in every design
            function. ``"predictor"`` is the continuous observer sampled as it is
            (``x_hat[k+1]`` from ``f_hat[k]``, gain ``Gamma_y``); ``"current"`` gives
            the same error poles with the filter gain ``Phi^-1 Gamma_y``, so that the
            estimate of ``x[k]`` uses ``f_hat[k]``.
        dob : DOBParams, optional
            DOB (default from the chain).
        rfob : RFOBParams, optional
            RFOB (default 628 rad/s).

        Returns
        -------
        ObserverDesign
            ``method="arso-paper-form-discretized"``.

        Raises
        ------
        ValueError
            If the design did not come from a chain with ``x_1`` observed, or an option is
            unknown.
        """
        check_form(form)
        ch = self.chain
        if ch is None:
            raise ValueError("discretize needs a design made from a MassSpringChain")
        n = self.A.shape[0]
        if n == 2 * ch.nmasses and self.observed == 0:
            cont = plant_side_model(ch)
        elif n == 2 * ch.nmasses + 2 and self.observed == 2:
            cont = full_system_model(ch)
        else:
            raise ValueError("discretize needs x_1 as the observed position")
        if self.convention != "paper":
            raise ValueError("discretize needs convention 'paper' (the runtime's innovation is f_hat - f_model)")
        dob, rfob = default_filters(ch, dob, rfob)
        mp = self.state_gain
        # Observer as a system with inputs [u (3), y]; y is sampled, hence held.
        a_obs = cont.A - mp @ cont.C
        b_obs = np.hstack([cont.B - mp @ cont.D, mp])
        obs = LinearModel(a_obs, b_obs, np.zeros((1, n)), np.zeros((1, NU + 1)))
        phi_o, g0, g1 = c2d_hold(obs, dt, hold)
        g0[:, 2:] += g1[:, 2:]  # current and y columns: zero-order hold
        g1[:, 2:] = 0.0
        predictor = g0[:, NU:NU + 1]
        phi = phi_o + predictor @ cont.C
        gamma0 = g0[:, :NU] + predictor @ cont.D
        gamma1 = g1[:, :NU]
        requested = np.exp(self.requested_poles * dt)
        achieved = match_poles(scipy.linalg.eigvals(phi - predictor @ cont.C), requested)
        k = predictor if form == "predictor" else scipy.linalg.solve(phi, predictor)
        names = cont.state_names or tuple(f"s{i}" for i in range(n))
        return ObserverDesign(
            method="arso-paper-form-discretized", form=form, hold=hold, sample_time=float(dt), phi=phi,
            gamma0=gamma0, gamma1=gamma1, c=cont.C.copy(), d=cont.D.copy(), k=k, requested_poles=requested,
            achieved_poles=achieved, state_names=names, dob=dob, rfob=rfob,
            chain=ch, requested_poles_s=self.requested_poles)


def design_paper_form(system: Any, poles: ArrayLike, *, view: str = "plant", stiffness: float | None = None,
                      damping: float | None = None, observed: int | None = None,
                      convention: str = "paper") -> PaperFormDesign:
    """Paper-form gain ``M`` whose error matrix (eq. 14) has the given eigenvalues.

    Places ``M'`` on the state form ``(A, C = -k L - c L A)`` with
    :func:`arso.placement.place_observer` and maps it back with ``M = M' / (1 + c L M')``.

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous model (then ``stiffness`` and ``damping`` are required).
    poles : array_like of complex
        Continuous poles, one per state.
    view : {"plant", "full"}, optional
        For a chain: plant side (``2N`` states, default) or full system (``2N+2``).
    stiffness : float, optional
        ``k`` (default the chain's ``stiffness[0]``).
    damping : float, optional
        ``c`` (default the chain's ``damping[0]``).
    observed : int, optional
        Index of the observed position (default ``x_1``).
    convention : {"paper", "opposite"}, optional
        Sign convention, as in :func:`paper_error_matrix`.

    Returns
    -------
    PaperFormDesign
        ``M``, ``M'`` and the achieved eigenvalues of the paper's error matrix.

    Raises
    ------
    ValueError
        If the observed position's derivative is not a state (``L A`` is not a unit row,
        so the paper form is not the state form), the number of poles is wrong, a pole is
        not finite or has ``Re >= 0`` (the error dynamics must be stable), a pole lies on
        the zero ``s = -k/c`` of the observed link's force (no paper-form gain exists), the
        pair is unobservable (the message names the mode), or an option is unknown.
    TypeError
        If ``poles`` are not numbers.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_paper_form(chain, [-300.0, -320.0])
    >>> design.M.ravel().round(6)
    array([  -1.299663, -171.268238])
    """
    if isinstance(system, MassSpringChain):
        if view not in ("plant", "full"):
            raise ValueError(f"view must be 'plant' or 'full', got {view!r}")
        n = 2 * system.nmasses + (2 if view == "full" else 0)
    else:
        n = as_model(system).nstates
    A, k, c, obs, names = paper_setup(system, n, stiffness, damping, observed)
    ks, cs = signed_coefficients(k, c, convention)
    row = unit_row(obs, n)
    la = row @ A
    j = int(np.argmax(np.abs(la)))
    if not (np.isclose(la[j], 1.0, rtol=1e-12, atol=0.0) and np.count_nonzero(la) == 1):
        raise ValueError("observed: the derivative of the observed position must be a state (L A a unit row)")
    C = (-ks * row - cs * la).reshape(1, n)
    placement = place_observer(A, C, poles, state_names=names, domain="continuous")
    try:
        M = state_gain_to_paper_gain(placement.gain, cs, row)
    except ValueError:
        # 1 + c L M' = prod(z - p_i) / prod(z - eig A) at z = -k/c, the zero of the force
        # -(k x + c v) of the observed link: it vanishes when a pole is placed on that zero.
        raise ValueError(f"poles: a pole at s = -k/c = {-ks / cs:.6g} rad/s, the zero of the observed link's force "
                         "k x + c v, leaves no paper-form gain (1 + c L M' = 0); move that pole") from None
    err = paper_error_matrix(system, M, stiffness=k, damping=c, observed=obs, convention=convention)
    achieved = match_poles(scipy.linalg.eigvals(err), placement.requested)
    return PaperFormDesign(M=M, state_gain=placement.gain, requested_poles=placement.requested,
                           achieved_poles=achieved, placement=placement, A=A, C=C, observed=obs, stiffness=k,
                           damping=c, convention=convention, state_names=names,
                           chain=system if isinstance(system, MassSpringChain) else None)
