"""The actuator's own digital PD position loop, the default drive of the simulated plant."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from arso.models import MassSpringChain

__all__ = ["PositionLoop"]


@dataclass(frozen=True)
class PositionLoop:
    """The actuator's own PD position controller (the paper's "actuator has its own controller").

    ``i[k] = kp (r − x_enc) + kd (ṙ − v_enc)`` with ``v_enc`` the encoder difference low-pass
    filtered at ``velocity_bandwidth``, clipped to ``±current_limit``.

    Parameters
    ----------
    kp : float
        Proportional gain, A/m.
    kd : float
        Derivative gain, A s/m.
    velocity_bandwidth : float
        Bandwidth of the encoder-difference velocity filter, rad/s.
    current_limit : float
        Current saturation, A.
    """

    kp: float = 160.0
    kd: float = 2.4
    velocity_bandwidth: float = 2000.0
    current_limit: float = 5.0

    @classmethod
    def for_chain(cls, chain: MassSpringChain, bandwidth_hz: float = 15.0, damping_ratio: float = 0.7) -> PositionLoop:
        """Gains for a given closed-loop bandwidth on the total moving mass.

        Parameters
        ----------
        chain : MassSpringChain
            The nominal set-up.
        bandwidth_hz : float, optional
            Closed-loop natural frequency in Hz.
        damping_ratio : float, optional
            Closed-loop damping ratio.

        Returns
        -------
        PositionLoop
        """
        total = chain.actuator_mass + sum(chain.masses)
        wn = 2 * np.pi * bandwidth_hz
        return cls(kp=total * wn**2 / chain.force_constant, kd=2 * damping_ratio * wn * total / chain.force_constant)
