"""Independent NumPy reference of the state-feedback law and of the controlled estimator step.

Written from the law as ``src/feedback.rs``'s module docs state it (never from its code):

    i = -(k_a . [x_a, v_a] + K . x_hat) - k_p p + N r + K_i z

clipped to ``±current_limit``; a non-finite command is replaced by the pending command
``p`` (by 0 if that is not finite either) and the integral is held. With integral action
(law keys ``integral_output`` c, ``integral_gain`` K_i, ``sample_time`` Ts and optionally
``integral_limit``), ``e = r - c . x_hat`` and ``z' = z + Ts e`` unless the unclipped
command is beyond the current limit with ``K_i e`` pushing it further (then ``z' = z``);
``z'`` is then clamped to ``|K_i z'| <= integral_limit``. The command uses ``z``, not ``z'``. The controlled step applies at sample ``k`` the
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

__all__ = ["state_feedback_update", "state_feedback_command", "run_controlled"]


def state_feedback_update(x_a: float, v_a: float, x_hat: ArrayLike, pending: float, r: float, z: float,
                          law: Mapping[str, Any]) -> tuple[float, float]:
    """The law's command for one sample (A) and the next integral (m s); see the module docstring."""
    ka = np.asarray(law["actuator_gain"], dtype=np.float64)
    k = np.asarray(law["gain"], dtype=np.float64)
    x = np.asarray(x_hat, dtype=np.float64)
    ki = float(law.get("integral_gain", 0.0))
    limit = law.get("current_limit")
    z = z if math.isfinite(z) else 0.0
    unclipped = float(law["reference_gain"]) * r - (ka[0] * x_a + ka[1] * v_a + float(np.dot(k, x))) \
        - float(law["delay_gain"]) * pending + ki * z
    z_next = z
    if not math.isfinite(unclipped):
        command = pending if math.isfinite(pending) else 0.0
    else:
        command = unclipped
        if ki != 0.0:
            e = r - float(np.dot(np.asarray(law["integral_output"], dtype=np.float64), x))
            beyond = limit is not None and ((unclipped > limit and ki * e > 0) or (unclipped < -limit and ki * e < 0))
            if not beyond:
                z_next = z + float(law["sample_time"]) * e
            if law.get("integral_limit") is not None:
                bound = float(law["integral_limit"]) / abs(ki)
                z_next = min(max(z_next, -bound), bound)
            if not math.isfinite(z_next):
                z_next = z
    if limit is not None:
        command = min(max(command, -float(limit)), float(limit))
    return command, z_next


def state_feedback_command(x_a: float, v_a: float, x_hat: ArrayLike, pending: float, r: float,
                           law: Mapping[str, Any]) -> float:
    """The law's command for one sample with no integral accumulated (z = 0), A."""
    return state_feedback_update(x_a, v_a, x_hat, pending, r, 0.0, law)[0]


def run_controlled(x_a: ArrayLike, r: ArrayLike, estimator: Mapping[str, Mapping[str, Any]],
                   law: Mapping[str, Any]) -> dict[str, FloatArray]:
    """The controlled estimator over a record of encoder readings and references.

    Returns ``i_a`` (the current applied at each sample), ``pending`` (the command
    computed at each sample, applied at the next) and ``integral`` (the integral after
    each sample, used by the next command).
    """
    x = np.asarray(x_a, dtype=np.float64)
    ref = np.asarray(r, dtype=np.float64)
    applied = np.zeros(x.size)
    pending = np.zeros(x.size)
    integral = np.zeros(x.size)
    command, z = 0.0, 0.0
    for k in range(x.size):
        applied[k] = command
        out = reference.run_estimator(x[:k + 1], applied[:k + 1], estimator["dob"], estimator["rfob"], estimator["observer"])
        command, z = state_feedback_update(x[k], out["v_a"][-1], out["x_hat"][-1], command, ref[k], z, law)
        pending[k], integral[k] = command, z
    return {"i_a": applied, "pending": pending, "integral": integral}
