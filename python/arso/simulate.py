"""Sampled-data simulation: a continuous flexible plant under a digital position loop, the
sensors it is seen through, and estimators run on what the sensors recorded.

The true plant (actuator + chain, possibly with parameters off the nominal ones and with
unmodelled friction) is integrated exactly between samples with the held current (matrix
exponential), or with a fine fixed-step RK4 when friction makes it nonlinear. The digital
side runs at ``Ts``: by default a PD position loop on the quantised encoder imposes the
reference motion; a current sequence of one's own (open loop, like python-control's
``forced_response``) or a controller object (:class:`Controller`) can replace it. The
current command is what the estimators receive (the current loop adds noise to what is
actually applied). Estimators run open loop on the recorded encoder and
current, so every estimator sees exactly the same data.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arso._common import FloatArray, zoh
from arso.models import MassSpringChain

__all__ = [
    "Reference",
    "multisine",
    "chirp",
    "steps",
    "PositionLoop",
    "Scenario",
    "Record",
    "perturb",
    "Sample",
    "Controller",
    "simulate_plant",
    "Metrics",
    "metrics",
    "EstimateTrace",
    "Estimator",
    "SimulationResult",
    "simulate",
]


# ---------------------------------------------------------------- reference motions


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


# ---------------------------------------------------------------- the digital position loop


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


# ---------------------------------------------------------------- scenarios and records


@dataclass(frozen=True)
class Scenario:
    """One simulated experiment: what the true plant is like and how it is driven and sensed.

    Parameters
    ----------
    name : str
        Label used in tables.
    reference : Reference
        Motion imposed on the actuator.
    duration : float
        Simulated time, s.
    sample_time : float
        Controller and estimator sample time ``Ts``, s.
    mismatch : float
        True parameters (every mass, spring, damper, actuator mass and force constant) are
        the nominal ones times ``1 + U(−mismatch, mismatch)``, drawn with ``seed``.
    viscous_friction : float
        Unmodelled viscous friction on the actuator, N s/m.
    coulomb_friction : float
        Unmodelled Coulomb friction on the actuator, N (smoothed over 1 mm/s).
    current_noise : float
        Standard deviation of white noise added by the current loop to the applied
        current, A (the estimators see the command).
    encoder_resolution : float
        Encoder quantum, m (0 for none).
    initial_offset : float
        Initial displacement of the plant masses from rest, m (mass ``j`` starts at
        ``offset · j / N``; the estimators start at zero).
    fade_in : float
        The reference is faded in over this time (raised cosine), s, so the loop does
        not start with a velocity step.
    seed : int
        Seed of the parameter draw and the noise.
    """

    name: str = "nominal"
    reference: Reference = field(default_factory=lambda: multisine([0.004, 0.0015, 0.0005], [1.5, 6.0, 17.0]))
    duration: float = 2.0
    sample_time: float = 1e-3
    mismatch: float = 0.0
    viscous_friction: float = 0.0
    coulomb_friction: float = 0.0
    current_noise: float = 0.0
    encoder_resolution: float = 1e-6
    initial_offset: float = 0.0
    fade_in: float = 0.1
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("duration", "sample_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        for name in ("mismatch", "viscous_friction", "fade_in", "coulomb_friction", "current_noise", "encoder_resolution"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a non-negative number, got {value}")
        if self.mismatch >= 1:
            raise ValueError(f"mismatch must be < 1 (a relative error), got {self.mismatch}")
        if not math.isfinite(self.initial_offset):
            raise ValueError(f"initial_offset must be finite, got {self.initial_offset}")

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (``dataclasses.replace``).

        Parameters
        ----------
        **changes
            Field names and new values.

        Returns
        -------
        Scenario
        """
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Record:
    """What happened in one simulated experiment.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample instants, s.
    x_true : ndarray, shape (n, 2N+2)
        True full state ``[x_a, v_a, x_1, v_1, ...]`` at the sample instants.
    x_encoder : ndarray, shape (n,)
        Quantised encoder reading, m.
    i_command : ndarray, shape (n,)
        Current commanded at each sample (held), A: what the estimators receive.
    i_applied : ndarray, shape (n,)
        Current actually applied over each interval, A.
    f_reac : ndarray, shape (n,)
        True reaction force of the plant on the actuator at the sample instants, N.
    reference : ndarray, shape (n,)
        Reference position, m.
    true_chain : MassSpringChain
        The plant that was simulated (nominal with the scenario's mismatch).
    scenario : Scenario
        The scenario.
    """

    t: FloatArray
    x_true: FloatArray
    x_encoder: FloatArray
    i_command: FloatArray
    i_applied: FloatArray
    f_reac: FloatArray
    reference: FloatArray
    true_chain: MassSpringChain
    scenario: Scenario

    @property
    def plant_states(self) -> FloatArray:
        """True plant states ``[x_1, v_1, ...]``, shape (n, 2N)."""
        return self.x_true[:, 2:]


def perturb(chain: MassSpringChain, mismatch: float, rng: np.random.Generator) -> MassSpringChain:
    """Every physical parameter times ``1 + U(−mismatch, mismatch)``.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal parameters.
    mismatch : float
        Relative half-width of the uniform draw, in [0, 1).
    rng : numpy.random.Generator
        Source of the draw.

    Returns
    -------
    MassSpringChain
        The perturbed chain (the same object when ``mismatch`` is 0).
    """
    if mismatch == 0:
        return chain

    def draw(values: Sequence[float]) -> tuple[float, ...]:
        return tuple(float(v * (1 + rng.uniform(-mismatch, mismatch))) for v in values)

    (ma, kf) = draw([chain.actuator_mass, chain.force_constant])
    return MassSpringChain(
        ma, kf, draw(chain.masses), draw(chain.stiffness), draw(chain.damping),
        ground_stiffness=draw([chain.ground_stiffness])[0], ground_damping=draw([chain.ground_damping])[0],
    )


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


def _open_loop_current(current: Any, n: int) -> FloatArray:
    sequence = np.asarray(current, dtype=np.float64)
    if sequence.shape != (n,):
        raise ValueError(f"current must be a 1-D sequence of {n} currents in A (one per sample), got shape {sequence.shape}")
    if not np.all(np.isfinite(sequence)):
        raise ValueError("current must be finite (A)")
    return sequence


def simulate_plant(chain: MassSpringChain, scenario: Scenario, loop: PositionLoop | None = None, substeps: int = 20, *,
                   current: ArrayLike | None = None, controller: Controller | None = None) -> Record:
    """Runs the sampled-data loop on the true plant and records what the sensors saw.

    The plant is driven by exactly one of: the actuator's PD position loop (the default),
    an open-loop current sequence (``current``) or a controller object (``controller``).

    Parameters
    ----------
    chain : MassSpringChain
        The nominal set-up; the true plant is ``perturb(chain, scenario.mismatch, rng)``.
    scenario : Scenario
        Motion, mismatch, friction, noise and initial offset.
    loop : PositionLoop, optional
        The actuator's position controller (default: ``PositionLoop.for_chain(chain)``).
    substeps : int, optional
        RK4 steps per sample when friction makes the plant nonlinear.
    current : array_like, shape (n,), optional
        Open loop: the current commanded at each of the ``n = round(duration / Ts)``
        samples, A (held over each interval; the scenario's current noise is added).
    controller : Controller, optional
        Closed loop with a controller of one's own (see :class:`Controller`).

    Returns
    -------
    Record

    Raises
    ------
    ValueError
        If more than one of ``loop``, ``current`` and ``controller`` is given, ``current``
        has the wrong length or is not finite, or ``controller`` returns a non-finite current.

    Examples
    --------
    >>> chain = MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> rec = simulate_plant(chain, Scenario(duration=0.01), current=np.full(10, 0.1))
    >>> rec.i_command.tolist() == [0.1] * 10
    True
    """
    drivers = [name for name, value in (("loop", loop), ("current", current), ("controller", controller)) if value is not None]
    if len(drivers) > 1:
        raise ValueError(f"give at most one of loop, current and controller, got {', '.join(drivers)}")
    rng = np.random.default_rng(scenario.seed)
    true = perturb(chain, scenario.mismatch, rng)
    loop = PositionLoop.for_chain(chain) if loop is None else loop
    ts = scenario.sample_time
    n = int(round(scenario.duration / ts))
    open_loop = None if current is None else _open_loop_current(current, n)
    t: FloatArray = np.arange(n, dtype=np.float64) * ts
    model = true.full_model(outputs=("f_reac",))
    a, b = model.A, model.B
    nx = a.shape[0]
    r, dr = scenario.reference.position(t), scenario.reference.velocity(t)
    if scenario.fade_in > 0:
        phase = np.clip(t / scenario.fade_in, 0.0, 1.0)
        window = 0.5 - 0.5 * np.cos(np.pi * phase)
        d_window = np.where(phase < 1.0, 0.5 * np.pi / scenario.fade_in * np.sin(np.pi * phase), 0.0)
        r, dr = window * r, window * dr + d_window * r
    noise = scenario.current_noise * rng.standard_normal(n)
    x = np.zeros(nx)
    for j in range(true.nmasses):
        x[2 + 2 * j] = scenario.initial_offset * (j + 1) / true.nmasses
    nonlinear = scenario.viscous_friction > 0 or scenario.coulomb_friction > 0
    if not nonlinear:
        phi, gamma = zoh(a, b, ts)
    inv_ma = 1.0 / true.actuator_mass

    def deriv(state: FloatArray, current: float) -> FloatArray:
        dx = a @ state + b[:, 0] * current
        v = state[1]
        friction = scenario.viscous_friction * v + scenario.coulomb_friction * math.tanh(v / 1e-3)
        dx[1] -= friction * inv_ma
        return dx

    x_true = np.empty((n, nx))
    x_enc = np.empty(n)
    i_cmd = np.empty(n)
    i_app = np.empty(n)
    q = scenario.encoder_resolution
    alpha = math.exp(-loop.velocity_bandwidth * ts)
    v_filt, x_prev = 0.0, None
    if controller is not None:
        controller.reset()
    for k in range(n):
        x_true[k] = x
        enc = float(np.round(x[0] / q) * q) if q > 0 else float(x[0])
        x_enc[k] = enc
        if open_loop is not None:
            command = float(open_loop[k])
        elif controller is not None:
            previous = float(i_cmd[k - 1]) if k > 0 else 0.0
            command = float(controller.step(Sample(k, float(t[k]), enc, float(r[k]), float(dr[k]), previous, x.copy())))
            if not math.isfinite(command):
                raise ValueError(f"controller returned a non-finite current ({command}) at sample {k}")
        else:
            raw_v = 0.0 if x_prev is None else (enc - x_prev) / ts
            v_filt = alpha * v_filt + (1 - alpha) * raw_v
            x_prev = enc
            command = loop.kp * (r[k] - enc) + loop.kd * (dr[k] - v_filt)
            command = float(np.clip(command, -loop.current_limit, loop.current_limit))
        i_cmd[k] = command
        applied = command + noise[k]
        i_app[k] = applied
        if nonlinear:
            h = ts / substeps
            for _ in range(substeps):
                k1 = deriv(x, applied)
                k2 = deriv(x + 0.5 * h * k1, applied)
                k3 = deriv(x + 0.5 * h * k2, applied)
                k4 = deriv(x + h * k3, applied)
                x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            x = phi @ x + gamma[:, 0] * applied
    f_reac = x_true @ true.reaction_row()[0]
    return Record(t, x_true, x_enc, i_cmd, i_app, f_reac, r, true, scenario)


# ---------------------------------------------------------------- metrics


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


# ---------------------------------------------------------------- estimators on a record


@dataclass(frozen=True)
class EstimateTrace:
    """An estimator's output over a record.

    Parameters
    ----------
    plant_states : ndarray, shape (n, 2N)
        Estimated ``[x_1, v_1, ...]``.
    reaction_force : ndarray or None, shape (n,)
        Estimated reaction force (ARSO variants), N.
    status : ndarray or None, shape (n,)
        Runtime status codes (ARSO variants).
    """

    plant_states: FloatArray
    reaction_force: FloatArray | None = None
    status: NDArray[np.uint8] | None = None


class Estimator(Protocol):
    """Anything that turns a record's encoder and current into plant-state estimates."""

    @property
    def name(self) -> str:
        """Label in tables and plots."""
        ...

    def estimate(self, record: Record) -> EstimateTrace:
        """Runs on ``record.x_encoder`` and ``record.i_command`` only.

        Parameters
        ----------
        record : Record
            The simulated experiment.

        Returns
        -------
        EstimateTrace
        """
        ...


@dataclass(frozen=True)
class SimulationResult:
    """A record plus every estimator's output and metrics.

    Parameters
    ----------
    record : Record
        The simulated experiment.
    estimates : dict of str to EstimateTrace
        Output of each estimator, by name.
    metrics : dict of str to Metrics
        Accuracy of each estimator, by name.
    """

    record: Record
    estimates: Mapping[str, EstimateTrace]
    metrics: Mapping[str, Metrics]

    @property
    def t(self) -> FloatArray:
        """Time, s."""
        return self.record.t

    def table(self) -> list[dict[str, float | str]]:
        """One row per estimator: name, worst position error % p2p, convergence time.

        Returns
        -------
        list of dict
        """
        return [
            {"method": name, "worst_position_pct": m.worst_position_pct, "convergence_time": m.convergence_time}
            for name, m in self.metrics.items()
        ]


def simulate(
    chain: MassSpringChain,
    estimators: Sequence[Estimator],
    scenario: Scenario,
    loop: PositionLoop | None = None,
    t_eval: float = 0.5,
    band: float = 5.0,
    *,
    current: ArrayLike | None = None,
    controller: Controller | None = None,
) -> SimulationResult:
    """Simulates a scenario and runs every estimator on the record.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up (estimators are designed on it; the plant may differ).
    estimators : sequence of Estimator
        Objects with a ``name`` and ``estimate(record)``.
    scenario : Scenario
        The experiment.
    loop : PositionLoop, optional
        Position controller (default for the chain).
    t_eval : float, optional
        Start of the error window, s.
    band : float, optional
        Convergence band, % of peak-to-peak.
    current : array_like, shape (n,), optional
        Open-loop current sequence instead of the position loop (see :func:`simulate_plant`).
    controller : Controller, optional
        A controller of one's own instead of the position loop (see :func:`simulate_plant`).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ValueError
        If two estimators share a name, or the plant's drive is ambiguous (see
        :func:`simulate_plant`).
    """
    names = [e.name for e in estimators]
    if len(set(names)) != len(names):
        raise ValueError(f"estimator names must be unique, got {names}")
    record = simulate_plant(chain, scenario, loop, current=current, controller=controller)
    traces = {e.name: e.estimate(record) for e in estimators}
    scores = {name: metrics(record.t, record.plant_states, tr.plant_states, t_eval, band) for name, tr in traces.items()}
    return SimulationResult(record, traces, scores)
