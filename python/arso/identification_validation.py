"""How well an identified chain predicts the reaction force of a record, on held-out samples."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from ._common import FloatArray, positive_number
from .models import MassSpringChain
from .reaction_forces import Source, check_experiment, predicted_reaction_force, reaction_force

__all__ = ["IdentificationValidation", "validate_identification"]


@dataclass(frozen=True, eq=False)
class IdentificationValidation:
    """Prediction of the reaction force on a window of a record, by an identified chain.

    Returned by :func:`validate_identification`, and by :func:`identify` (as
    ``IdentificationResult.validation``) for the held-out part of the record.

    Parameters
    ----------
    t : ndarray, shape (m,)
        Sample instants of the window, s from the start of the record.
    measured : ndarray, shape (m,)
        Reaction force seen in the data through the filter (:func:`reaction_force`), N.
    predicted : ndarray, shape (m,)
        The chain's reaction force through the same filter
        (:func:`predicted_reaction_force`), N.
    start : int
        First sample of the window in the record.
    error_rms : float
        RMS of ``measured - predicted``, N.
    error_max : float
        Largest ``|measured - predicted|``, N.
    error_percent : float
        ``error_rms`` in % of the RMS of ``measured``.
    """

    t: FloatArray
    measured: FloatArray
    predicted: FloatArray
    start: int
    error_rms: float
    error_max: float
    error_percent: float

    @property
    def error(self) -> FloatArray:
        """``measured - predicted`` in N, the residual to plot."""
        return np.asarray(self.measured - self.predicted, dtype=np.float64)


def validate_identification(chain: MassSpringChain, x_a: ArrayLike, i_a: ArrayLike, dt: float, *, start: int = 0,
                            source: Source = "dob", mass: float | None = None, force_constant: float | None = None,
                            bandwidth: float = 628.0, rfob_bandwidth: float = 628.0,
                            order: Literal[2, 3] = 2) -> IdentificationValidation:
    """How well a chain predicts the reaction force of a record, from sample ``start`` on.

    The model is driven by the whole record (it starts at rest at sample 0, as in
    :func:`identify`), and its reaction force is compared with the data's through the same
    filter (:func:`predicted_reaction_force`, :func:`reaction_force`) on samples
    ``start ..`` only. Use it on data the chain was not fitted to: the end of the record
    that ``identify(..., holdout=...)`` left out, or another experiment.

    Parameters
    ----------
    chain : MassSpringChain
        Identified set-up.
    x_a : array_like, shape (n,)
        Encoder position in m, ``x_a[k]`` read at ``t_k``.
    i_a : array_like, shape (n,)
        Current in A commanded at ``t_k`` and held until ``t_{k+1}``.
    dt : float
        Sample time in s.
    start : int, optional
        First sample of the compared window. Default 0 (the whole record).
    source : {"dob", "actuator"}, optional
        Force filter (see :func:`reaction_force`). Default ``"dob"``.
    mass : float, optional
        Actuator mass the filter assumes, kg (default ``chain.actuator_mass``).
    force_constant : float, optional
        Force constant the filter assumes, N/A (default ``chain.force_constant``).
    bandwidth : float, optional
        DOB / low-pass bandwidth in rad/s. Default 628.
    rfob_bandwidth : float, optional
        RFOB bandwidth in rad/s (``"dob"``). Default 628.
    order : {2, 3}, optional
        DOB order (``"dob"``). Default 2.

    Returns
    -------
    IdentificationValidation
        Measured and predicted force on the window, the error in N and in % of the
        measured force's RMS.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    ValueError
        If the signals are invalid or ``start`` leaves fewer than 2 samples.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> from arso.simulate import Scenario, chirp, simulate_plant
    >>> chain = MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0, 250.0], [0.1, 0.08])
    >>> rec = simulate_plant(chain, Scenario(reference=chirp(0.002, 0.5, 60.0, 1.0), duration=1.0))
    >>> v = validate_identification(chain, rec.x_encoder, rec.i_command, 1e-3, start=750)
    >>> v.measured.shape, bool(v.error_rms < 0.01)  # N: encoder quantisation, nothing else
    ((250,), True)
    """
    x, i, dt = check_experiment(chain, "chain", x_a, i_a, dt)
    start = int(start)
    if not 0 <= start <= x.size - 2:
        raise ValueError(f"start must be a sample index leaving at least 2 samples of {x.size}, got {start}")
    f_mass = chain.actuator_mass if mass is None else positive_number(mass, "mass")
    f_kf = chain.force_constant if force_constant is None else positive_number(force_constant, "force_constant")
    measured = reaction_force(x, i, dt, f_mass, f_kf, source=source, bandwidth=bandwidth,
                              rfob_bandwidth=rfob_bandwidth, order=order)[start:]
    predicted = predicted_reaction_force(chain, x, i, dt, mass=f_mass, force_constant=f_kf, source=source,
                                         bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order)[start:]
    err = measured - predicted
    rms = float(np.sqrt(np.mean(err * err)))
    scale = float(np.sqrt(np.mean(measured * measured)))
    return IdentificationValidation(
        t=np.arange(start, x.size, dtype=np.float64) * dt, measured=measured, predicted=predicted, start=start, error_rms=rms,
        error_max=float(np.max(np.abs(err))), error_percent=100.0 * rms / scale if scale > 0.0 else math.inf,
    )
