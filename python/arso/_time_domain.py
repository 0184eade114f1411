"""A continuous state matrix given where a discrete design expects a transition matrix.

``Phi = expm(A Ts)`` of a motion system has its eigenvalues on or inside the unit circle
(a rigid-body mode exactly at 1, lightly damped modes just inside); the state matrix ``A``
of the same system has them at 0 and at ``+-j w`` with ``w`` of tens to thousands of rad/s.
A discrete plant whose state grows more than tenfold in one sample has no physical
sampled counterpart, so a spectral radius above :data:`CONTINUOUS_RADIUS` is taken as the
sign of the confusion. It is a warning, not a refusal: the matrix may be a deliberate
discrete example, and smaller continuous matrices (a bare double integrator has
eigenvalues 0, as a two-sample delay line has) cannot be told apart at all.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg

from ._common import FloatArray

__all__ = ["ContinuousMatrixWarning"]

#: Spectral radius above which a discrete transition matrix looks like a continuous state matrix.
CONTINUOUS_RADIUS = 10.0

#: How to turn a continuous state matrix into the transition matrix a discrete design needs.
#: ``{name}`` is replaced by the argument's name.
DISCRETISE = ("discretise it first ({name} = scipy.linalg.expm({name} * Ts); arso.c2d(model, Ts) or "
              "scipy.signal.cont2discrete also give the input matrices)")


class ContinuousMatrixWarning(UserWarning):
    """A matrix given to a discrete design looks like a continuous state matrix.

    Issued by :func:`arso.kalman_gain`, :func:`arso.dlqe` and
    :func:`arso.place_observer` (``domain="discrete"``) when the transition matrix has a
    spectral radius above 10: a discrete plant that grows more than tenfold per sample,
    which no sampled motion system does, while the state matrix of a flexible chain has
    eigenvalues ``+-j w`` with ``w`` in rad/s. The message names the fix. Turn it into an
    error with ``warnings.simplefilter("error", arso.ContinuousMatrixWarning)``.
    """


def warn_if_continuous(a: FloatArray, name: str, remedy: str, stacklevel: int = 3) -> None:
    """Warn (:class:`ContinuousMatrixWarning`) if the square ``a`` has spectral radius above 10.

    ``remedy`` says what to do if ``a`` is indeed continuous (``{name}`` in it becomes
    ``name``); ``stacklevel`` points the
    warning at the caller of the public function (3: that function calls this one). A
    non-finite ``a`` is left to the caller's own refusal.
    """
    if a.size == 0 or not np.all(np.isfinite(a)):
        return
    rho = float(np.max(np.abs(scipy.linalg.eigvals(a))))
    if rho > CONTINUOUS_RADIUS:
        warnings.warn(f"{name} has spectral radius {rho:.4g}: as a discrete transition matrix that is a plant "
                      f"growing {rho:.3g}-fold per sample, as a continuous state matrix a mode of {rho:.3g} rad/s; "
                      f"if {name} is continuous, {remedy.format(name=name)}", ContinuousMatrixWarning, stacklevel=stacklevel)
