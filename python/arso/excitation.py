"""Excitation for identification: the reference trajectory a user plays through their own position loop.

The signal is a **linear chirp** ``a sin(2π (f0 t + (f1 − f0) t² / (2T)))`` from ``f0`` to
``f1`` Hz over the duration ``T``, with smooth tapers over the first and last 5 % so
that the axis starts and ends at rest. A chirp sweeps every frequency of the band once at
the same amplitude, which puts energy on each chain mode in turn; its crest factor is that
of a sine.
"""

from __future__ import annotations

import math
import os
import pathlib
from dataclasses import dataclass

import numpy as np

from arso._common import FloatArray
from arso.setup_file import Setup

__all__ = ["Excitation", "excitation"]


_TAPER = 0.05


@dataclass(frozen=True, eq=False)
class Excitation:
    """A sampled reference trajectory and what the model says it will cost.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample instants, s.
    position, velocity : ndarray, shape (n,)
        Reference position (m) and velocity (m/s).
    band : (float, float)
        Swept band, Hz.
    amplitude : float
        Chirp amplitude, m.
    peak_current : float
        Largest ``|i_a|`` in A the set-up's model needs to follow the reference exactly
        (actuator inertia plus the chain's reaction force). A position loop that tracks
        less well above its bandwidth needs less.
    peak_force : float
        The same as a force, N.
    """

    t: FloatArray
    position: FloatArray
    velocity: FloatArray
    band: tuple[float, float]
    amplitude: float
    peak_current: float
    peak_force: float

    @property
    def duration(self) -> float:
        """Length of the trajectory, s."""
        return float(len(self.t) * (self.t[1] - self.t[0])) if len(self.t) > 1 else 0.0

    def write(self, path: str | os.PathLike[str]) -> pathlib.Path:
        """Write the trajectory as CSV with the columns ``t`` (s), ``r`` (m) and ``v_r`` (m/s).

        Parameters
        ----------
        path : str or path-like
            File to write.

        Returns
        -------
        pathlib.Path
        """
        path = pathlib.Path(path)
        with path.open("w", encoding="utf-8") as fh:
            fh.write(f"# arso excitation: linear chirp {self.band[0]:g}-{self.band[1]:g} Hz, amplitude {self.amplitude:g} m, "
                     f"expected peak current {self.peak_current:.3g} A\n")
            fh.write("t,r,v_r\n")
            for row in zip(self.t, self.position, self.velocity):
                fh.write(",".join(repr(float(v)) for v in row) + "\n")
        return path


def excitation(setup: Setup, duration: float = 3.0, amplitude: float = 2e-3,
               band: tuple[float, float] = (0.5, 60.0)) -> Excitation:
    """A chirp reference for identifying the set-up (see the module notes).

    Parameters
    ----------
    setup : Setup
        The rig; its sample time sets the grid, its model the expected current.
    duration : float, optional
        Length in s. Default 3.
    amplitude : float, optional
        Amplitude in m. Default 2e-3.
    band : (float, float), optional
        Start and end frequency in Hz, ``0 < f0 < f1`` and ``f1`` below the Nyquist
        frequency. Default (0.5, 60).

    Returns
    -------
    Excitation

    Raises
    ------
    ValueError
        If ``duration`` is shorter than 20 samples or the band is not increasing, positive
        and below the Nyquist frequency.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> e = excitation(rig, duration=1.0, amplitude=1e-3, band=(1.0, 20.0))
    >>> len(e.t), e.peak_current > 0
    (1000, True)
    """
    ts = setup.sample_time
    duration, amplitude = float(duration), float(amplitude)
    if not (math.isfinite(duration) and duration >= 20 * ts):
        raise ValueError(f"duration must be at least 20 samples ({20 * ts:g} s) in s, got {duration!r}")
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise ValueError(f"amplitude must be a positive length in m, got {amplitude!r}")
    f0, f1 = (float(f) for f in band)
    nyquist = 0.5 / ts
    if not (0 < f0 < f1 < nyquist):
        raise ValueError(f"band must be (f0, f1) in Hz with 0 < f0 < f1 < {nyquist:g} (the Nyquist frequency), got {band!r}")
    t = np.arange(int(round(duration / ts)), dtype=np.float64) * ts
    phase = 2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * duration))
    phase_rate = 2 * np.pi * (f0 + (f1 - f0) * t / duration)
    w, w_dot = _taper(t, duration)
    position = amplitude * w * np.sin(phase)
    velocity = amplitude * (w_dot * np.sin(phase) + w * phase_rate * np.cos(phase))
    force = _tracking_force(setup, t, position, velocity)
    peak_force = float(np.max(np.abs(force)))
    return Excitation(t, position, velocity, (f0, f1), amplitude, peak_force / setup.chain.force_constant, peak_force)


def _taper(t: FloatArray, duration: float) -> tuple[FloatArray, FloatArray]:
    """Window rising over the first 5 % and falling over the last 5 %, and its derivative.

    The ramps are the quintic smoothstep ``10u^3 - 15u^4 + 6u^5``: with its first and second
    derivatives zero at both ends, the reference acceleration has no jump, so the taper
    itself does not ring the chain's modes.
    """
    ramp = _TAPER * duration
    u = np.clip(np.minimum(t, duration - t) / ramp, 0.0, 1.0)
    w = u**3 * (10 - 15 * u + 6 * u**2)
    du = np.where(t < duration / 2, 1.0, -1.0) * ((u > 0) & (u < 1)) / ramp
    dw = 30 * u**2 * (1 - u) ** 2 * du
    return w, dw


def _tracking_force(setup: Setup, t: FloatArray, position: FloatArray, velocity: FloatArray) -> FloatArray:
    """Actuator force for exact tracking: ``m_a a + f_reac``, ``f_reac`` from the chain driven by the reference."""
    plant = setup.chain.plant_model()
    import scipy.signal  # lazily: it imports scipy.stats, about 1 s of every start-up
    _, f_reac, _ = scipy.signal.lsim((plant.A, plant.B, plant.C, plant.D), np.column_stack([position, velocity]), t)
    acceleration = np.gradient(velocity, t)
    return setup.chain.actuator_mass * acceleration + np.asarray(f_reac, dtype=float).reshape(-1)
