"""Independent NumPy reference of the state-feedback law and of the controlled estimator step.

Written from the law as ``src/feedback.rs``'s module docs state it (never from its code):

    i = -(k_a . [x_a, v_a] + K . x_hat) - k_p p + N r

clipped to ``±current_limit``; a non-finite command is replaced by the pending command
``p`` (by 0 if that is not finite either). The controlled step applies at sample ``k`` the
command computed at sample ``k-1`` (0 at the first sample), runs the estimator on
``(x_a[k], i[k])`` and computes the next command from its outputs. The estimator itself is
``reference.run_estimator``; the loop re-runs it on the growing record (quadratic, but
nothing is shared with the runtime's per-sample state).

This module must not import ``arso``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import reference

FloatArray = NDArray[np.float64]

__all__ = ["state_feedback_command", "run_controlled"]


def state_feedback_command(x_a: float, v_a: float, x_hat: ArrayLike, pending: float, r: float,
                           law: Mapping[str, Any]) -> float:
    """The law's command for one sample, A (see the module docstring)."""
    ka = np.asarray(law["actuator_gain"], dtype=np.float64)
    k = np.asarray(law["gain"], dtype=np.float64)
    raw = float(law["reference_gain"]) * r - (ka[0] * x_a + ka[1] * v_a + float(np.dot(k, x_hat))) \
        - float(law["delay_gain"]) * pending
    if not math.isfinite(raw):
        raw = pending if math.isfinite(pending) else 0.0
    limit = law.get("current_limit")
    if limit is not None:
        raw = min(max(raw, -float(limit)), float(limit))
    return raw


def run_controlled(x_a: ArrayLike, r: ArrayLike, estimator: Mapping[str, Mapping[str, Any]],
                   law: Mapping[str, Any]) -> dict[str, FloatArray]:
    """The controlled estimator over a record of encoder readings and references.

    Returns ``i_a`` (the current applied at each sample) and ``pending`` (the command
    computed at each sample, applied at the next).
    """
    x = np.asarray(x_a, dtype=np.float64)
    ref = np.asarray(r, dtype=np.float64)
    applied = np.zeros(x.size)
    pending = np.zeros(x.size)
    command = 0.0
    for k in range(x.size):
        applied[k] = command
        out = reference.run_estimator(x[:k + 1], applied[:k + 1], estimator["dob"], estimator["rfob"], estimator["observer"])
        command = state_feedback_command(x[k], out["v_a"][-1], out["x_hat"][-1], command, ref[k], law)
        pending[k] = command
    return {"i_a": applied, "pending": pending}
