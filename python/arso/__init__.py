"""arso: sensorless state estimation of flexible plants from actuator encoder and current.

The runtime (disturbance observer, reaction force observer, linear observer and the
action-reaction estimator) is compiled Rust, the same code that runs in firmware; the
design toolkit around it is Python.
"""

from arso._core import (
    MAX_STATES,
    ActionReactionEstimator,
    DisturbanceObserver,
    LinearObserver,
    ReactionForceObserver,
    status_codes,
)

__all__ = [
    "MAX_STATES",
    "ActionReactionEstimator",
    "DisturbanceObserver",
    "LinearObserver",
    "ReactionForceObserver",
    "status_codes",
]
