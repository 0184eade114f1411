"""Accuracy of a plant-state estimate against the truth: errors in % of peak-to-peak and
convergence time (the paper's figures of merit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from arso._common import FloatArray

__all__ = ["Metrics", "metrics"]


@dataclass(frozen=True)
class Metrics:
    """Accuracy of one estimate against the truth.

    Parameters
    ----------
    max_error_pct : ndarray, shape (m,)
        Per state, the largest absolute error for ``t ≥ t_eval`` as % of that state's
        peak-to-peak over the same window (the paper's figure of merit).
    rms_error_pct : ndarray, shape (m,)
        Per state, the RMS error for ``t ≥ t_eval`` as % of peak-to-peak.
    convergence_time : float
        First time after which every position error stays within ``band`` % of that
        position's peak-to-peak until the end (``inf`` if it never does), s. Positions
        only, like the table's error column (velocity estimates are noisier by nature).
    worst_position_pct : float
        Largest ``max_error_pct`` over the position states.
    t_eval : float
        Start of the evaluation window, s.
    band : float
        Convergence band, % of peak-to-peak.
    """

    max_error_pct: FloatArray
    rms_error_pct: FloatArray
    convergence_time: float
    worst_position_pct: float
    t_eval: float
    band: float


def metrics(t: FloatArray, truth: FloatArray, estimate: FloatArray, t_eval: float = 0.5, band: float = 5.0) -> Metrics:
    """Accuracy metrics of an estimate of the plant states ``[x_1, v_1, ...]``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Time, s.
    truth, estimate : ndarray, shape (n, 2N)
        True and estimated plant states, positions at even columns.
    t_eval : float, optional
        Start of the window in which errors are measured (after convergence), s.
    band : float, optional
        Convergence band in % of peak-to-peak.

    Returns
    -------
    Metrics

    Raises
    ------
    ValueError
        If ``t`` is empty, the shapes disagree or the window is empty.
    """
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"t must be a non-empty 1-D array of sample times in s, got shape {t.shape} (an empty "
                         "signal: is the run shorter than one sample?)")
    truth, estimate = np.asarray(truth, dtype=np.float64), np.asarray(estimate, dtype=np.float64)
    if truth.shape != estimate.shape or truth.ndim != 2 or truth.shape[0] != len(t):
        raise ValueError(f"truth and estimate must both have shape ({len(t)}, m), got {truth.shape} and {estimate.shape}")
    window = t >= t_eval
    if not np.any(window):
        raise ValueError(f"t_eval={t_eval} leaves no samples to evaluate (t ends at {t[-1]})")
    p2p = np.ptp(truth[window], axis=0)
    p2p = np.where(p2p > 0, p2p, 1.0)
    err = np.abs(estimate - truth)
    if not np.all(np.isfinite(err)):
        err = np.where(np.isfinite(err), err, np.inf)
    normalised = 100 * err / p2p
    max_pct = np.max(normalised[window], axis=0)
    rms_pct = 100 * np.sqrt(np.mean(err[window] ** 2, axis=0)) / p2p
    outside = np.any(normalised[:, 0::2] > band, axis=1)
    if not outside.any():
        conv = float(t[0])
    elif outside[-1]:
        conv = math.inf
    else:
        conv = float(t[np.flatnonzero(outside)[-1] + 1])
    return Metrics(max_pct, rms_pct, conv, float(np.max(max_pct[0::2])), t_eval, band)
