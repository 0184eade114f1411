"""An independent rig simulator for the tests: the logs a real drive would write.

The continuous plant (actuator + chain of ``N`` masses joined by springs and dampers,
optional Coulomb + viscous friction on the actuator) is integrated by
``scipy.integrate.solve_ivp`` from one sample instant to the next with the current held.
The drive's own digital PD position loop reads a quantised encoder at ``t_k``, commands
``i_a[k]`` at ``t_k`` and holds it until ``t_{k+1}``; the current loop applies it with
white noise added. What is logged is what a drive logger sees: time, encoder (in m, µm
or counts) and the commanded current (in A or mA), plus optional reference-sensor columns
(a laser on a mass: the true position).

Independence: this module does not import ``arso`` and shares no code with
``arso.simulate`` (which integrates with the matrix exponential), so identification and
estimation are never checked against the simulator they were built with.

It can also be run as a script, to play a reference trajectory (for example the one
``arso excite`` writes) through the simulated rig::

    python tests/rigsim.py rig.toml ref.csv --out log.csv [--seed 0] [--scale 0.9] [--laser 3]
                           [--position-unit um] [--current-unit mA] [--counts] [--names time enc iq_ref]

where ``rig.toml`` uses the keys of an arso set-up file (``sample_time``, ``[actuator]``,
``[chain]``, ``[sensors]``); the log has the columns ``t``, ``x_a``, ``i_a`` (or the
``--names`` given, and ``laser<j>``) in the chosen units.
"""

from __future__ import annotations

import argparse
import csv
import math
import pathlib
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

FloatArray = NDArray[np.float64]

__all__ = ["Rig", "RigRun", "chirp", "multisine", "run", "write_log", "log_section", "main"]

# Log units this simulator writes: name -> factor from SI to the unit (value_in_unit = factor * si).
POSITION_UNITS = {"m": 1.0, "mm": 1e3, "um": 1e6}
CURRENT_UNITS = {"A": 1.0, "mA": 1e3}
TIME_UNITS = {"s": 1.0, "ms": 1e3}


@dataclass(frozen=True)
class Rig:
    """The true rig: plant parameters, friction, sensors and the drive's position loop.

    ``stiffness[0]``/``damping[0]`` join the actuator to mass 1, ``stiffness[j]`` joins mass
    ``j`` to mass ``j+1``; the last mass is free or tied to the ground.

    Parameters
    ----------
    actuator_mass : float
        kg.
    force_constant : float
        N/A.
    masses, stiffness, damping : sequence of float
        kg, N/m, N s/m; ``N`` entries each.
    ground_stiffness, ground_damping : float
        N/m, N s/m from the last mass to the ground.
    coulomb_friction : float
        Coulomb friction force on the actuator, N (smoothed by ``tanh(v / friction_velocity)``).
    viscous_friction : float
        Viscous friction on the actuator, N s/m (not in the linear model).
    friction_velocity : float
        Velocity scale of the Coulomb smoothing, m/s.
    encoder_resolution : float
        Encoder count, m.
    current_noise : float
        Rms of the white noise the current loop adds to the commanded current, A.
    sample_time : float
        Drive sample time, s.
    loop_bandwidth_hz, loop_damping : float
        The PD position loop is tuned for this natural frequency (Hz) and damping ratio on
        the total moving mass.
    velocity_bandwidth : float
        Bandwidth of the loop's encoder-difference velocity filter, rad/s.
    current_limit : float
        The drive clips its current command to ``±current_limit``, A.
    """

    actuator_mass: float
    force_constant: float
    masses: tuple[float, ...]
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    ground_stiffness: float = 0.0
    ground_damping: float = 0.0
    coulomb_friction: float = 0.0
    viscous_friction: float = 0.0
    friction_velocity: float = 1e-3
    encoder_resolution: float = 1e-6
    current_noise: float = 0.0
    sample_time: float = 1e-3
    loop_bandwidth_hz: float = 15.0
    loop_damping: float = 0.7
    velocity_bandwidth: float = 2000.0
    current_limit: float = 5.0

    def __post_init__(self) -> None:
        for name in ("masses", "stiffness", "damping"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        n = len(self.masses)
        if n < 1 or len(self.stiffness) != n or len(self.damping) != n:
            raise ValueError("masses, stiffness and damping must have the same length N >= 1")

    @property
    def n(self) -> int:
        """Number of chain masses ``N``."""
        return len(self.masses)

    def scaled(self, factor: float) -> Rig:
        """The same rig with every mass, spring and damper (actuator mass included) times ``factor``."""
        return replace(self, actuator_mass=factor * self.actuator_mass, masses=tuple(factor * m for m in self.masses),
                       stiffness=tuple(factor * k for k in self.stiffness), damping=tuple(factor * c for c in self.damping))

    def loop_gains(self) -> tuple[float, float]:
        """``(kp, kd)`` of the PD loop, in A/m and A s/m."""
        total = self.actuator_mass + sum(self.masses)
        wn = 2 * math.pi * self.loop_bandwidth_hz
        return total * wn**2 / self.force_constant, 2 * self.loop_damping * wn * total / self.force_constant

    def linear_matrix(self) -> FloatArray:
        """``A`` of the frictionless plant ``y' = A y + e f / m_a``, state ``[x_a, x_1..x_N, v_a, v_1..v_N]``."""
        n = self.n
        m = np.array((self.actuator_mass, *self.masses))
        # Stiffness matrix assembled element by element: link j joins body j (0 = actuator) to body j+1.
        stiff, damp = np.zeros((n + 1, n + 1)), np.zeros((n + 1, n + 1))
        for j, (k, c) in enumerate(zip(self.stiffness, self.damping)):
            for mat, val in ((stiff, k), (damp, c)):
                mat[j, j] += val
                mat[j + 1, j + 1] += val
                mat[j, j + 1] -= val
                mat[j + 1, j] -= val
        stiff[n, n] += self.ground_stiffness
        damp[n, n] += self.ground_damping
        damp[0, 0] += self.viscous_friction
        a = np.zeros((2 * (n + 1), 2 * (n + 1)))
        a[: n + 1, n + 1 :] = np.eye(n + 1)
        a[n + 1 :, : n + 1] = -stiff / m[:, None]
        a[n + 1 :, n + 1 :] = -damp / m[:, None]
        return a

    def derivative(self) -> Callable[[float, FloatArray, float], FloatArray]:
        """Right-hand side ``f(t, y, force)`` of the plant with friction; ``force`` is the actuator's, N."""
        a = self.linear_matrix()
        n, ma = self.n, self.actuator_mass
        coulomb, v_scale = self.coulomb_friction, self.friction_velocity

        def rhs(_t: float, y: FloatArray, force: float) -> FloatArray:
            dy = a @ y
            f = force - coulomb * math.tanh(y[n + 1] / v_scale) if coulomb else force
            dy[n + 1] += f / ma
            return dy

        return rhs


@dataclass(frozen=True)
class RigRun:
    """One recorded experiment, in SI units.

    Attributes
    ----------
    t : ndarray, shape (K,)
        Sample instants, s.
    x_enc : ndarray, shape (K,)
        Quantised encoder reading at ``t_k``, m.
    i_cmd : ndarray, shape (K,)
        Current commanded at ``t_k`` and held until ``t_{k+1}``, A.
    i_applied : ndarray, shape (K,)
        What the current loop applied over the same interval (command + noise), A.
    positions, velocities : ndarray, shape (K, N + 1)
        True positions (m) and velocities (m/s) at ``t_k``, actuator first.
    reference : ndarray, shape (K,)
        The position reference of the loop, m.
    rig : Rig
        The rig that produced it.
    """

    t: FloatArray
    x_enc: FloatArray
    i_cmd: FloatArray
    i_applied: FloatArray
    positions: FloatArray
    velocities: FloatArray
    reference: FloatArray
    rig: Rig

    @property
    def reaction_force(self) -> FloatArray:
        """True ``f_reac = k_0 (x_a - x_1) + c_0 (v_a - v_1)`` at ``t_k``, N."""
        k0, c0 = self.rig.stiffness[0], self.rig.damping[0]
        return k0 * (self.positions[:, 0] - self.positions[:, 1]) + c0 * (self.velocities[:, 0] - self.velocities[:, 1])

    def plant_states(self) -> FloatArray:
        """True chain states ``[x1, v1, ..., xN, vN]`` at ``t_k``, shape (K, 2N)."""
        out = np.empty((len(self.t), 2 * self.rig.n))
        out[:, 0::2] = self.positions[:, 1:]
        out[:, 1::2] = self.velocities[:, 1:]
        return out


def chirp(amplitude: float, f0: float, f1: float, duration: float, sample_time: float) -> FloatArray:
    """Linear chirp position reference from ``f0`` to ``f1`` Hz, amplitude in m, sampled at ``sample_time``.

    A half-cosine ramp over the first and last 5 % keeps the start and the end at rest.
    """
    t = np.arange(int(round(duration / sample_time))) * sample_time
    phase = 2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * duration))
    return amplitude * np.sin(phase) * _taper(t, duration)


def multisine(amplitudes: Sequence[float], frequencies: Sequence[float], duration: float, sample_time: float,
              phases: Sequence[float] | None = None) -> FloatArray:
    """Sum of sines (amplitudes in m, frequencies in Hz) with the same end tapers as :func:`chirp`."""
    t = np.arange(int(round(duration / sample_time))) * sample_time
    p = np.zeros(len(amplitudes)) if phases is None else np.asarray(phases, dtype=float)
    r = sum(a * np.sin(2 * np.pi * f * t + ph) for a, f, ph in zip(amplitudes, frequencies, p))
    return np.asarray(r, dtype=float) * _taper(t, duration)


def _taper(t: FloatArray, duration: float) -> FloatArray:
    ramp = 0.05 * duration
    w = np.ones_like(t)
    head, tail = t < ramp, t > duration - ramp
    w[head] = 0.5 - 0.5 * np.cos(np.pi * t[head] / ramp)
    w[tail] = 0.5 - 0.5 * np.cos(np.pi * (duration - t[tail]) / ramp)
    return w


def run(rig: Rig, reference: Sequence[float] | FloatArray, seed: int = 0, rtol: float = 1e-9) -> RigRun:
    """Play a sampled position reference through the rig's own PD loop.

    Parameters
    ----------
    rig : Rig
        The true rig.
    reference : array_like, shape (K,)
        Position reference in m at ``t_k = k * rig.sample_time``.
    seed : int
        Seed of the current noise.
    rtol : float
        Relative tolerance of ``solve_ivp`` (absolute tolerance: 1e-6 of the encoder count).

    Returns
    -------
    RigRun
    """
    r = np.asarray(reference, dtype=float)
    ts, n = rig.sample_time, rig.n
    kp, kd = rig.loop_gains()
    # Reference velocity by central difference: the drive knows its trajectory.
    r_dot = np.gradient(r, ts) if len(r) > 1 else np.zeros_like(r)
    # First-order filter on the encoder difference, discretised by its exact pole.
    a_v = math.exp(-rig.velocity_bandwidth * ts)
    noise = np.random.default_rng(seed).normal(0.0, rig.current_noise, len(r)) if rig.current_noise else np.zeros(len(r))
    y = np.zeros(2 * (n + 1))
    k_total = len(r)
    positions, velocities = np.empty((k_total, n + 1)), np.empty((k_total, n + 1))
    x_enc, i_cmd, i_app = np.empty(k_total), np.empty(k_total), np.empty(k_total)
    v_filt, x_prev = 0.0, 0.0
    atol = 1e-6 * rig.encoder_resolution
    rhs = rig.derivative()
    # The plant is time-invariant, so each interval is integrated over (0, Ts). Without friction
    # one DOP853 step per sample meets the tolerance for modes well below the Nyquist rate;
    # the smoothed Coulomb term is stiff, so LSODA then picks its own steps.
    method = "LSODA" if rig.coulomb_friction else "DOP853"
    for k in range(k_total):
        positions[k], velocities[k] = y[: n + 1], y[n + 1 :]
        xe = rig.encoder_resolution * round(y[0] / rig.encoder_resolution)
        v_filt = a_v * v_filt + (1 - a_v) * (xe - x_prev) / ts if k else 0.0
        x_prev = xe
        i = kp * (r[k] - xe) + kd * (r_dot[k] - v_filt)
        i = min(max(i, -rig.current_limit), rig.current_limit)
        x_enc[k], i_cmd[k], i_app[k] = xe, i, i + noise[k]
        sol = solve_ivp(rhs, (0.0, ts), y, method=method, rtol=rtol, atol=atol,
                        args=(rig.force_constant * i_app[k],), first_step=ts)
        y = sol.y[:, -1]
    t = np.arange(k_total) * ts
    return RigRun(t, x_enc, i_cmd, i_app, positions, velocities, r, rig)


def write_log(rr: RigRun, path: str | pathlib.Path, position_unit: str = "m", current_unit: str = "A",
              time_unit: str = "s", columns: Mapping[str, str] | None = None,
              laser: Sequence[int] = (), counts: bool = False) -> pathlib.Path:
    """Write a run as a drive logger would: CSV with a header row, or ``.npz`` (by the suffix).

    Parameters
    ----------
    rr : RigRun
        The run.
    path : path
        ``.csv`` or ``.npz``.
    position_unit : {"m", "mm", "um"}
        Unit of the encoder column (ignored when ``counts``).
    current_unit : {"A", "mA"}
        Unit of the current column.
    time_unit : {"s", "ms"}
        Unit of the time column.
    columns : mapping, optional
        Column names for ``"t"``, ``"x_a"`` and ``"i_a"`` (default those names).
    laser : sequence of int
        Chain masses (1-based) whose true position is also written, as ``laser<j>`` in the
        encoder's length unit (m when ``counts``).
    counts : bool
        Write the encoder as integer counts.

    Returns
    -------
    pathlib.Path
    """
    path = pathlib.Path(path)
    names = {"t": "t", "x_a": "x_a", "i_a": "i_a", **(columns or {})}
    pos_scale = POSITION_UNITS[position_unit]
    data: dict[str, FloatArray] = {
        names["t"]: rr.t * TIME_UNITS[time_unit],
        names["x_a"]: np.round(rr.x_enc / rr.rig.encoder_resolution) if counts else rr.x_enc * pos_scale,
        names["i_a"]: rr.i_cmd * CURRENT_UNITS[current_unit],
    }
    laser_scale = 1.0 if counts else pos_scale
    for j in laser:
        data[f"laser{j}"] = rr.positions[:, j] * laser_scale
    if path.suffix == ".npz":
        np.savez(path, **data)  # type: ignore[arg-type]
        return path
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(list(data))
        int_cols = {names["x_a"]} if counts else set()
        for row in zip(*data.values()):
            w.writerow([str(int(v)) if name in int_cols else repr(float(v)) for name, v in zip(data, row)])
    return path


def log_section(rig: Rig, position_unit: str = "m", current_unit: str = "A", time_unit: str = "s",
                columns: Mapping[str, str] | None = None, counts: bool = False,
                laser: Sequence[int] = ()) -> dict[str, Any]:
    """The ``[log]`` section of a set-up file that reads what :func:`write_log` wrote with these options.

    ``laser`` declares the ``laser<j>`` columns too (to m, under their own names).
    """
    names = {"t": "t", "x_a": "x_a", "i_a": "i_a", **(columns or {})}
    x_scale = rig.encoder_resolution if counts else 1.0 / POSITION_UNITS[position_unit]
    laser_scale = 1.0 if counts else 1.0 / POSITION_UNITS[position_unit]
    return {
        "t": {"column": names["t"], "scale": 1.0 / TIME_UNITS[time_unit]},
        "x_a": {"column": names["x_a"], "scale": x_scale},
        "i_a": {"column": names["i_a"], "scale": 1.0 / CURRENT_UNITS[current_unit]},
        **{f"laser{j}": {"column": f"laser{j}", "scale": laser_scale} for j in laser},
    }


# ---------------------------------------------------------------- script


def _rig_from_toml(path: pathlib.Path, overrides: Mapping[str, Any]) -> Rig:
    import tomllib

    with path.open("rb") as fh:
        d = tomllib.load(fh)
    chain, sensors = d["chain"], d.get("sensors", {})
    return Rig(
        actuator_mass=d["actuator"]["mass"], force_constant=d["actuator"]["force_constant"],
        masses=chain["masses"], stiffness=chain["stiffness"], damping=chain["damping"],
        ground_stiffness=chain.get("ground_stiffness", 0.0), ground_damping=chain.get("ground_damping", 0.0),
        encoder_resolution=sensors.get("encoder_resolution", 1e-6), current_noise=sensors.get("current_noise", 0.0),
        current_limit=sensors.get("max_current", 5.0), sample_time=d["sample_time"], **overrides,
    )


def _read_reference(path: pathlib.Path) -> FloatArray:
    with path.open(newline="") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    key = next(k for k in rows[0] if k.strip() in ("r", "x_ref", "position", "reference"))
    return np.array([float(row[key]) for row in rows])


def main(argv: Sequence[str] | None = None) -> int:
    """Play a reference CSV (column ``r`` or ``x_ref``, in m) through a rig described by a TOML file."""
    p = argparse.ArgumentParser(prog="rigsim", description=__doc__.splitlines()[0])
    p.add_argument("rig", type=pathlib.Path, help="set-up TOML describing the true rig")
    p.add_argument("reference", type=pathlib.Path, help="CSV with a position reference column r (m)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="log to write (.csv or .npz)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--scale", type=float, default=1.0, help="true masses/springs/dampers = scale x the file's")
    p.add_argument("--laser", type=int, nargs="*", default=[], help="also log the true position of these masses")
    p.add_argument("--position-unit", choices=sorted(POSITION_UNITS), default="m")
    p.add_argument("--current-unit", choices=sorted(CURRENT_UNITS), default="A")
    p.add_argument("--counts", action="store_true", help="log the encoder in counts")
    p.add_argument("--names", nargs=3, default=["t", "x_a", "i_a"], metavar=("T", "X_A", "I_A"),
                   help="column names of time, encoder and current (default t x_a i_a)")
    args = p.parse_args(argv)
    rig = _rig_from_toml(args.rig, {}).scaled(args.scale)
    rr = run(rig, _read_reference(args.reference), seed=args.seed)
    write_log(rr, args.out, position_unit=args.position_unit, current_unit=args.current_unit, laser=args.laser,
              counts=args.counts, columns=dict(zip(("t", "x_a", "i_a"), args.names)))
    print(f"wrote {len(rr.t)} samples to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
