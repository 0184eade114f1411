"""Reference motions for the actuator (position and velocity as functions of time): sums
of sines, linear chirps and smoothed steps, as the simulated position loop follows them.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from arso._common import FloatArray

__all__ = ["Reference", "multisine", "chirp", "steps"]


@dataclass(frozen=True)
class Reference:
    """A reference motion for the actuator, as position and velocity functions of time.

    Parameters
    ----------
    name : str
        Short description used in plots and tables.
    position : callable
        ``position(t) -> ndarray`` in m, vectorised over ``t`` in s.
    velocity : callable
        ``velocity(t) -> ndarray`` in m/s, vectorised.
    """

    name: str
    position: Callable[[FloatArray], FloatArray]
    velocity: Callable[[FloatArray], FloatArray]


def multisine(amplitudes: Sequence[float], frequencies: Sequence[float], phases: Sequence[float] | None = None) -> Reference:
    """Sum of sines, ``Σ a_j sin(2π f_j t + φ_j)``.

    Parameters
    ----------
    amplitudes : sequence of float
        Amplitudes in m.
    frequencies : sequence of float
        Frequencies in Hz, same length as ``amplitudes``.
    phases : sequence of float, optional
        Phases in rad (default zero).

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        If the lengths differ or a value is not finite.

    Examples
    --------
    >>> r = multisine([0.01], [2.0])
    >>> float(r.position(np.array([0.125]))[0])
    0.01
    """
    a = np.asarray(amplitudes, dtype=float)
    f = np.asarray(frequencies, dtype=float)
    p = np.zeros_like(a) if phases is None else np.asarray(phases, dtype=float)
    if not (a.shape == f.shape == p.shape) or a.ndim != 1:
        raise ValueError(f"amplitudes, frequencies and phases must be 1-D of one length, got {a.shape}, {f.shape}, {p.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(f)) and np.all(np.isfinite(p))):
        raise ValueError("multisine parameters must be finite")
    w = 2 * np.pi * f

    def position(t: FloatArray) -> FloatArray:
        return np.sum(a[:, None] * np.sin(w[:, None] * np.atleast_1d(t)[None, :] + p[:, None]), axis=0)

    def velocity(t: FloatArray) -> FloatArray:
        return np.sum((a * w)[:, None] * np.cos(w[:, None] * np.atleast_1d(t)[None, :] + p[:, None]), axis=0)

    label = " + ".join(f"{1e3 * aj:g} mm @ {fj:g} Hz" for aj, fj in zip(a, f))
    return Reference(f"multisine ({label})", position, velocity)


def chirp(amplitude: float, f0: float, f1: float, duration: float) -> Reference:
    """Linear chirp ``a sin(2π (f0 t + (f1 − f0) t² / (2T)))`` from ``f0`` to ``f1`` Hz over ``duration`` s.

    Parameters
    ----------
    amplitude : float
        Amplitude in m.
    f0, f1 : float
        Start and end frequency in Hz.
    duration : float
        Sweep time ``T`` in s (positive); the frequency keeps rising past it.

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        If ``duration`` is not positive.
    """
    if not duration > 0:
        raise ValueError(f"duration must be > 0, got {duration}")
    rate = (f1 - f0) / duration

    def phase(t: FloatArray) -> FloatArray:
        return 2 * np.pi * (f0 * t + 0.5 * rate * t * t)

    def position(t: FloatArray) -> FloatArray:
        return amplitude * np.sin(phase(np.asarray(t, dtype=float)))

    def velocity(t: FloatArray) -> FloatArray:
        t = np.asarray(t, dtype=float)
        return amplitude * 2 * np.pi * (f0 + rate * t) * np.cos(phase(t))

    return Reference(f"chirp ({1e3 * amplitude:g} mm, {f0:g}-{f1:g} Hz in {duration:g} s)", position, velocity)


def steps(amplitude: float, period: float, rise_time: float = 0.02) -> Reference:
    """Square wave of ``±amplitude`` with period ``period``, edges smoothed over ``rise_time`` (raised cosine).

    Parameters
    ----------
    amplitude : float
        Step height from the mean, m.
    period : float
        Period in s (positive).
    rise_time : float, optional
        Duration of each smoothed edge in s (positive, less than half the period).

    Returns
    -------
    Reference

    Raises
    ------
    ValueError
        If ``period`` or ``rise_time`` are out of range.
    """
    if not (period > 0 and 0 < rise_time < period / 2):
        raise ValueError(f"need period > 0 and 0 < rise_time < period/2, got {period}, {rise_time}")
    half = period / 2

    def shape(t: FloatArray) -> tuple[FloatArray, FloatArray]:
        t = np.asarray(t, dtype=float)
        phase = np.mod(t, period)
        local = np.mod(t, half)
        sign = np.where(phase < half, 1.0, -1.0)  # direction of the current half period's edge
        edge = np.clip(local / rise_time, 0.0, 1.0)
        pos = -sign * amplitude * np.cos(np.pi * edge)
        vel = np.where(local < rise_time, sign * amplitude * np.pi / rise_time * np.sin(np.pi * edge), 0.0)
        return pos, vel

    return Reference(f"steps (±{1e3 * amplitude:g} mm, {period:g} s)", lambda t: shape(t)[0], lambda t: shape(t)[1])
