"""How long a log must be for what is asked of it: the one rule behind identify, estimate and validate.

Every minimum is derived from the set-up or the design, never a fixed number of seconds:

- **Observers' settling** ``SETTLING_TIME_CONSTANTS * (dob_order / dob_bandwidth + 1 /
  rfob_bandwidth)``: the DOB has ``dob_order`` poles at its bandwidth and the RFOB one at
  its own, so that sum is the cascade's time constant; ``f_reac`` is transient before.
- **Slowest mode**: the lowest natural frequency of the chain with the actuator held
  (:meth:`arso.models.MassSpringChain.natural_frequencies` ``("plant")``), the poles of
  the plant-side model that is fitted and estimated from ``x_a``.
- **Estimator convergence**: the observers' settling, then the time the slowest error
  mode of the design (the largest ``|eig(phi - K_pred c)|``) takes to fall to the
  convergence band that validation uses (``ln(100 / band)`` time constants; at least
  one sample per observer state, which bounds a dead-beat design).

Identification needs ``IDENTIFICATION_PERIODS`` periods of the slowest mode plus the
observers' settling in the fitted part, and the held-out share on top. Estimation needs
the estimator's convergence. Validation needs the window it skips (``after``, or the
estimator's convergence) plus one period of the slowest mode to score.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from arso.models import MassSpringChain
    from arso.observer_design import ObserverDesign
    from arso.rig_log import Log
    from arso.runtime import DOBParams, RFOBParams
    from arso.setup_file import Setup

__all__ = ["LogDuration", "IDENTIFICATION_PERIODS", "SETTLING_TIME_CONSTANTS", "identification_duration",
           "estimation_duration", "validation_duration", "observers_settling"]

#: Periods of the chain's slowest mode that the fitted part of an identification log must hold.
IDENTIFICATION_PERIODS = 3
#: Time constants of the DOB/RFOB cascade after which ``f_reac`` counts as settled (e^-5 < 1 %).
SETTLING_TIME_CONSTANTS = 5


@dataclass(frozen=True)
class LogDuration:
    """The shortest log a task accepts, and why.

    Parameters
    ----------
    purpose : str
        The task, e.g. ``"identification"``.
    seconds : float
        The shortest duration (``nsamples * sample_time``), s.
    reason : str
        How ``seconds`` is made up, for the message.
    """

    purpose: str
    seconds: float
    reason: str

    def check(self, log: Log) -> None:
        """Refuse a log shorter than :attr:`seconds`.

        Parameters
        ----------
        log : Log
            The log.

        Raises
        ------
        ValueError
            One line naming the file, the log's duration, the needed duration and why.
        """
        if log.duration < self.seconds:
            raise ValueError(f"{log.path}: the log is {log.duration:.3g} s long ({log.nsamples} samples); "
                             f"{self.purpose} needs at least {self.seconds:.3g} s: {self.reason}")


def observers_settling(dob: DOBParams | None, rfob: RFOBParams | None) -> float:
    """Settling of the DOB/RFOB cascade, s (0 for an estimator without them)."""
    tau = (dob.order / dob.bandwidth if dob is not None else 0.0) + (1.0 / rfob.bandwidth if rfob is not None else 0.0)
    return SETTLING_TIME_CONSTANTS * tau


def _slowest_mode(chain: MassSpringChain) -> float:
    """Lowest non-zero natural frequency of the chain with the actuator held, Hz."""
    w = chain.natural_frequencies("plant")
    return float(w[w > 0.0].min()) / (2.0 * math.pi)


def _convergence(design: ObserverDesign, band_pct: float) -> tuple[float, str]:
    """Time the estimator takes to converge into ``band_pct`` % and how it is made up."""
    settle = observers_settling(design.dob, design.rfob)
    rho = float(np.max(np.abs(np.linalg.eigvals(design.error_matrix))))
    ts = design.sample_time
    nconst = math.log(100.0 / band_pct)
    if not rho < 1.0:
        # An error mode that does not decay: no convergence to wait for beyond the filters.
        return settle, f"the DOB/RFOB settling ({settle:.3g} s; the slowest error mode does not decay)"
    tau = -ts / math.log(rho) if rho > 0.0 else 0.0
    decay = max(nconst * tau, design.nstates * ts)
    text = f"{nconst:.2g} time constants of its slowest error mode (to {band_pct:g} %, {decay:.3g} s)"
    if settle > 0.0:
        text = f"the DOB/RFOB settling ({settle:.3g} s) + {text}"
    return settle + decay, text


def identification_duration(setup: Setup, holdout: float) -> LogDuration:
    """The shortest log :func:`arso.identify_setup` accepts.

    The fitted part, ``1 - holdout`` of the log, must hold
    :data:`IDENTIFICATION_PERIODS` periods of the slowest mode of the set-up's chain (with
    the actuator held) plus the DOB/RFOB settling.

    Parameters
    ----------
    setup : Setup
        The set-up (its nominal chain and observers).
    holdout : float
        Share of the log kept for validation (:data:`arso.identify_rig.HOLDOUT`).

    Returns
    -------
    LogDuration

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> from arso.setup_file import Setup
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> print(identification_duration(rig, 0.25).reason)
    3 periods of the slowest mode (20 Hz, 0.15 s) + the DOB/RFOB settling (0.0239 s) in the fitted 75 %, + 25 % held out
    """
    f = _slowest_mode(setup.chain)
    periods = IDENTIFICATION_PERIODS / f
    settle = observers_settling(setup.dob, setup.rfob)
    reason = (f"{IDENTIFICATION_PERIODS} periods of the slowest mode ({f:.3g} Hz, {periods:.3g} s) + the DOB/RFOB "
              f"settling ({settle:.3g} s) in the fitted {100 * (1 - holdout):g} %, + {100 * holdout:g} % held out")
    return LogDuration("identification", (periods + settle) / (1.0 - holdout), reason)


def estimation_duration(design: ObserverDesign, band_pct: float) -> LogDuration:
    """The shortest log :func:`arso.estimate` accepts: the estimator's convergence.

    Parameters
    ----------
    design : ObserverDesign
        The estimator.
    band_pct : float
        Convergence band, % (:data:`arso.commission.CONVERGENCE_BAND_PCT`).

    Returns
    -------
    LogDuration
    """
    seconds, how = _convergence(design, band_pct)
    return LogDuration("estimation", seconds, f"the estimator's convergence, {how}")


def validation_duration(design: ObserverDesign, band_pct: float, chain: MassSpringChain | None = None,
                        after: float | None = None) -> LogDuration:
    """The shortest log :func:`arso.validate` accepts.

    The window validation skips (``after``, or the estimator's convergence) plus a stretch
    to score: one period of the slowest mode of the chain (the design's, else ``chain``),
    or, with no chain known, as long again as the estimator's convergence.

    Parameters
    ----------
    design : ObserverDesign
        The estimator.
    band_pct : float
        Convergence band, % (:data:`arso.commission.CONVERGENCE_BAND_PCT`).
    chain : MassSpringChain, optional
        The chain, when the design carries none.
    after : float, optional
        Start of the scored window, s (default: the estimator's convergence).

    Returns
    -------
    LogDuration
    """
    converged, _ = _convergence(design, band_pct)
    model = design.chain if design.chain is not None else chain
    if model is not None:
        f = _slowest_mode(model)
        stretch = 1.0 / f
        scored = f"one period of the slowest mode ({f:.3g} Hz, {stretch:.3g} s) to score"
    else:
        stretch = converged
        scored = f"the estimator's convergence time ({stretch:.3g} s) again to score"
    if after is None:
        skipped, why = converged, f"the estimator's convergence ({converged:.3g} s)"
    else:
        skipped, why = float(after), f"after = {after:g} s"
    return LogDuration("validation", skipped + stretch, f"{why} + {scored}")
