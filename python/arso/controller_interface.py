"""The interface of a digital controller driving the simulated plant: the :class:`Sample`
it sees once per sample and the :class:`Controller` protocol it implements.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from arso._common import FloatArray

__all__ = ["Sample", "Controller"]


@dataclass(frozen=True)
class Sample:
    """What a digital controller sees at sample ``k``: what firmware would see, plus the
    true state for bounds that only a simulation can give.

    Parameters
    ----------
    k : int
        Sample index.
    t : float
        Sample instant, s.
    encoder : float
        Quantised encoder position read at ``t``, m.
    reference : float
        Reference position at ``t``, m (faded in as the scenario says).
    reference_velocity : float
        Reference velocity at ``t``, m/s.
    previous_current : float
        Current commanded at the last sample (held until ``t``), A; 0 at the first sample.
    true_state : ndarray, shape (2N+2,)
        True full state ``[x_a, v_a, x_1, v_1, ...]`` at ``t``: simulation only (for the
        true-state bound); a controller meant for firmware must not read it.
    """

    k: int
    t: float
    encoder: float
    reference: float
    reference_velocity: float
    previous_current: float
    true_state: FloatArray


class Controller(Protocol):
    """A digital controller: once per sample, a :class:`Sample` in, a current command out.

    ``step`` is called at every sample in order, starting at ``k = 0``; whatever it needs
    between samples (an estimator's state, a pending command for a computation delay) it
    keeps itself. The returned current, in A, is held until the next sample; the
    simulator refuses a non-finite one. ``reset`` is called once before the first sample.
    """

    def reset(self) -> None:
        """Forgets every state kept between samples."""
        ...

    def step(self, sample: Sample) -> float:
        """The current command for this sample, A.

        Parameters
        ----------
        sample : Sample
            What the controller sees at this sample.

        Returns
        -------
        float
        """
        ...
