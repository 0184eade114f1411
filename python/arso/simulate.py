"""Sampled-data simulation: the true flexible plant (possibly off nominal, with unmodelled
friction) integrated exactly between samples with the held current (matrix exponential), or
with a fine fixed-step RK4 when Coulomb friction makes it nonlinear, driven by the position loop, an
open-loop current or a :class:`Controller`; then estimators run open loop on the recorded
encoder and current command, so every estimator sees exactly the same data. The scenario,
reference motions, controller interface and metrics live in their own modules and are
re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from arso._common import FloatArray, zoh
from arso.accuracy import Metrics, metrics
from arso.controller_interface import Controller, Sample
from arso.models import MassSpringChain
from arso.position_loop import PositionLoop
from arso.reference_motion import Reference, chirp, multisine, steps
from arso.scenario import Record, Scenario, perturb, seeded_plant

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


# Velocity over which the Coulomb friction force is smoothed (tanh(v / v_s)), m/s.
_COULOMB_SMOOTHING = 1e-3
# Beyond 20 v_s, tanh(v / v_s) is 1.0 in double precision (1 − 8.5e-18 rounds to 1).
_SATURATED = 20.0


@dataclass(frozen=True)
class _CoulombRK4:
    """Classic RK4 substeps of ``x' = a x + b i + e_1 f(x_1)``, with ``f(v) = −(F_c / m_a) tanh(v / v_s)``
    the Coulomb friction on the actuator velocity ``x_1`` (everything linear is in ``a``).

    A substep is linear in the state, the held current and the four stage values of ``f``,
    and each stage's ``x_1`` is linear in the state, the current and the earlier stages'
    ``f``. Those maps are computed once, so a substep costs one small matrix product and
    four scalar ``tanh``. When every stage of a sample moves in one direction faster than
    ``20 v_s``, ``f`` is the constant ``∓F_c / m_a`` to the last bit and the whole sample is
    one linear map, tried first. Either way it is the same RK4, rounded differently.
    """

    bases: FloatArray  # (4, nx + 1): each stage's x_1 from [x, i], before the friction terms
    coupling: tuple[tuple[float, ...], ...]  # coupling[j][m]: stage j's x_1 per unit f of stage m < j
    substep: FloatArray  # (nx + 4, nx + 5): [new state, next substep's bases] from [x, i, f_1, ..., f_4]
    saturated_stages: FloatArray  # (4 substeps, nx + 2): every stage's x_1 in a sample from [x, i, f] at constant f
    saturated_sample: FloatArray  # (nx, nx + 2): the state after the sample from [x, i, f] at constant f
    friction: float  # F_c / m_a, m/s²
    substeps: int

    @classmethod
    def build(cls, a: FloatArray, b: FloatArray, sample_time: float, substeps: int, friction: float) -> _CoulombRK4:
        nx, h = a.shape[0], sample_time / substeps
        # Every stage as a linear map of z = [x, i, f_1, ..., f_4], a matrix (nx, nx + 5).
        y = np.zeros((nx, nx + 5))
        y[:, :nx] = np.eye(nx)
        drive = np.zeros((nx, nx + 5))
        drive[:, nx] = b
        stages, slopes = [y], []
        for j, weight in enumerate((0.5, 0.5, 1.0, None)):
            slope = a @ stages[j] + drive
            slope[1, nx + 1 + j] += 1.0  # f of stage j enters the actuator's acceleration
            slopes.append(slope)
            if weight is not None:
                stages.append(y + weight * h * slope)
        step = y + h / 6 * (slopes[0] + 2 * slopes[1] + 2 * slopes[2] + slopes[3])
        rows = np.array([stage[1] for stage in stages])
        bases = rows[:, :nx + 1]
        coupling = tuple(tuple(float(c) for c in rows[j, nx + 1:nx + 1 + j]) for j in range(4))
        substep = np.vstack([step, bases[:, :nx] @ step + np.pad(bases[:, nx:], ((0, 0), (nx, 4)))])
        # At a constant f: maps of w = [x, i, f], composed over the sample.
        fold = np.zeros((nx + 5, nx + 2))
        fold[:nx + 1, :nx + 1] = np.eye(nx + 1)
        fold[nx + 1:, nx + 1] = 1.0
        advance = np.eye(nx + 2)
        advance[:nx] = step @ fold
        power, saturated = np.eye(nx + 2), []
        for _ in range(substeps):
            saturated.append(rows @ fold @ power)
            power = advance @ power
        return cls(np.ascontiguousarray(bases), coupling, substep, np.vstack(saturated), power[:nx].copy(), friction, substeps)

    def advance(self, x: FloatArray, current: float) -> FloatArray:
        """The state one sample after ``x``, with the current held."""
        nx = x.shape[0]
        v = float(x[1])
        if v != 0.0:
            direction = math.copysign(1.0, v)
            w = np.empty(nx + 2)
            w[:nx] = x
            w[nx] = current
            w[nx + 1] = -direction * self.friction
            if float(np.min(direction * (self.saturated_stages @ w))) >= _SATURATED * _COULOMB_SMOOTHING:
                out: FloatArray = self.saturated_sample @ w
                return out
        z = np.empty(nx + 5)
        z[:nx] = x
        z[nx] = current
        gain, scale = -self.friction, 1.0 / _COULOMB_SMOOTHING
        (_, c1, c2, c3) = self.coupling
        s0, s1, s2, s3 = (self.bases @ z[:nx + 1]).tolist()
        for _ in range(self.substeps):
            f0 = gain * math.tanh(s0 * scale)
            f1 = gain * math.tanh((s1 + c1[0] * f0) * scale)
            f2 = gain * math.tanh((s2 + c2[0] * f0 + c2[1] * f1) * scale)
            f3 = gain * math.tanh((s3 + c3[0] * f0 + c3[1] * f1 + c3[2] * f2) * scale)
            z[nx + 1:] = (f0, f1, f2, f3)
            out = self.substep @ z
            z[:nx] = out[:nx]
            s0, s1, s2, s3 = out[nx:].tolist()
        return z[:nx].copy()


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
        RK4 steps per sample when Coulomb friction makes the plant nonlinear (viscous
        friction alone keeps it linear, and exact).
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
    true, rng = seeded_plant(chain, scenario)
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
    nonlinear = scenario.coulomb_friction > 0
    if scenario.viscous_friction > 0:  # linear: part of the plant matrix
        a = a.copy()
        a[1, 1] -= scenario.viscous_friction / true.actuator_mass
    if nonlinear:
        rk4 = _CoulombRK4.build(a, b[:, 0], ts, substeps, scenario.coulomb_friction / true.actuator_mass)
    else:
        phi, gamma = zoh(a, b, ts)
        gamma_column = gamma[:, 0]
    x_true = np.empty((n, nx))
    x_enc, i_cmd, i_app = [0.0] * n, [0.0] * n, [0.0] * n
    # Python floats in the loop: indexing NumPy arrays per sample costs more than the arithmetic.
    r_k, dr_k, noise_k, t_k = r.tolist(), dr.tolist(), noise.tolist(), t.tolist()
    drive = None if open_loop is None else open_loop.tolist()
    q = scenario.encoder_resolution
    alpha = math.exp(-loop.velocity_bandwidth * ts)
    kp, kd, limit = loop.kp, loop.kd, loop.current_limit
    v_filt, x_prev = 0.0, None
    if controller is not None:
        controller.reset()
    for k in range(n):
        x_true[k] = x
        position = float(x[0])
        enc = round(position / q) * q if q > 0 else position
        x_enc[k] = enc
        if drive is not None:
            command = drive[k]
        elif controller is not None:
            previous = i_cmd[k - 1] if k > 0 else 0.0
            command = float(controller.step(Sample(k, t_k[k], enc, r_k[k], dr_k[k], previous, x.copy())))
            if not math.isfinite(command):
                raise ValueError(f"controller returned a non-finite current ({command}) at sample {k}")
        else:
            raw_v = 0.0 if x_prev is None else (enc - x_prev) / ts
            v_filt = alpha * v_filt + (1 - alpha) * raw_v
            x_prev = enc
            command = min(max(kp * (r_k[k] - enc) + kd * (dr_k[k] - v_filt), -limit), limit)
        i_cmd[k] = command
        applied = command + noise_k[k]
        i_app[k] = applied
        x = rk4.advance(x, applied) if nonlinear else phi @ x + gamma_column * applied
    f_reac = x_true @ true.reaction_row()[0]
    return Record(t, x_true, np.array(x_enc), np.array(i_cmd), np.array(i_app), f_reac, r, true, scenario)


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
