"""Commissioning a rig: design an estimator from a set-up file, run it on a log, validate it
against a reference sensor.

These are the functions behind ``arso design``, ``arso estimate`` and ``arso validate``.
"""

from __future__ import annotations

import json
import math
import os
import pathlib
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from arso._common import FloatArray
from arso._log_duration import estimation_duration, validation_duration
from arso.designs import ObserverDesign
from arso.log_checks import check_current
from arso.rig_log import SAMPLE_TIME_TOLERANCE, Log, LogWarning
from arso.setup_file import LogFormat, Setup

__all__ = ["METHODS", "DesignSummary", "Estimate", "Validation", "design_setup", "design_summary", "estimate",
           "validate", "CONVERGENCE_BAND_PCT"]


#: Estimator designs :func:`design_setup` makes, in the order of the CLI's help.
METHODS = ("lag-compensated", "kalman-lag", "kalman-encoder", "kalman-encoder-disturbance", "arso")
#: A reference is converged once its error stays within this % of its peak-to-peak.
CONVERGENCE_BAND_PCT = 5.0


def _read_poles(path: pathlib.Path) -> list[complex]:
    """Poles in rad/s from a text file: one per line (``-20``, ``-18.5+3j``), or a JSON list of numbers or [re, im] pairs."""
    text = path.read_text(encoding="utf-8")
    try:
        data = json.loads(text)
    except json.JSONDecodeError:
        data = [line.split("#")[0].strip() for line in text.splitlines()]
        data = [d for d in data if d]
    poles = []
    for j, p in enumerate(data):
        try:
            poles.append(complex(*p) if isinstance(p, list) else complex(str(p).replace(" ", "")))
        except (TypeError, ValueError):
            raise ValueError(f"{path}: entry {j + 1} must be a pole in rad/s such as -20 or -18.5+3j, got {p!r}") from None
    if not poles:
        raise ValueError(f"{path}: no poles (one per line in rad/s, e.g. -18.5+3j)")
    return poles


def design_setup(setup: Setup, method: str = "lag-compensated", poles: str | Sequence[complex] = "modal",
                 form: Literal["current", "predictor"] = "current") -> ObserverDesign:
    """Design an estimator for a set-up.

    Parameters
    ----------
    setup : Setup
        The rig (chain, sample time, DOB/RFOB, noise model).
    method : str, optional
        ``"lag-compensated"`` (default: ARSO on the model that includes the DOB/RFOB lag),
        ``"kalman-lag"`` (the same model, Kalman gain from the noise model), ``"kalman-encoder"``
        and ``"kalman-encoder-disturbance"`` (encoder-output Kalman baselines, no DOB/RFOB) or
        ``"arso"`` (pole placement on the plant-side model, no lag model).
    poles : {"modal", "paper"}, path or sequence of complex, optional
        Continuous-time error poles in rad/s for the pole-placed methods: ``"modal"`` (the
        chain's modes moved left), ``"paper"`` (the paper's slowest pair first), a file (one
        pole per line, or a JSON list) or the poles themselves. For ``"lag-compensated"`` the
        filter states' poles at the DOB bandwidth are appended when ``2N`` poles are given.
        Not used by the Kalman methods.
    form : {"current", "predictor"}, optional
        Form of the gain. Default ``"current"``.

    Returns
    -------
    ObserverDesign

    Raises
    ------
    UnstablePolesError
        If a pole has ``Re >= 0`` (a ``ValueError``; poles that all look discrete get a
        hint on units instead of the designs' ``pole_domain``; with a pole file the
        message starts with its path).
    ValueError
        If ``method`` or ``form`` is unknown, a pole file is unreadable, poles are given
        to a Kalman method, or the design itself fails (the message says why).

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0] * 2, [0.1] * 2), 1e-6)
    >>> d = design_setup(rig)
    >>> d.form, d.plant_columns()
    ('current', [0, 1, 2, 3])
    """
    from arso.compare import modal_poles, paper_poles
    from arso.designs import design_arso
    from arso.kalman_design import kalman_encoder, kalman_reaction
    from arso.lag import design_lag_compensated
    from arso.placement import UnstablePolesError, check_stable

    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if form not in ("current", "predictor"):
        raise ValueError(f"form must be 'current' or 'predictor', got {form!r}")
    chain, ts = setup.chain, setup.sample_time
    if method.startswith("kalman"):
        if not (isinstance(poles, str) and poles == "modal"):
            raise ValueError(f"poles: the {method} design computes its gain from the noise model; give no poles")
        if method == "kalman-lag":
            return kalman_reaction(chain, ts, form=form, lag=True, noise=setup.noise, dob=setup.dob, rfob=setup.rfob)
        return kalman_encoder(chain, ts, form=form, disturbance=method.endswith("disturbance"), noise=setup.noise)
    pole_file = isinstance(poles, str) and poles not in ("modal", "paper")
    if isinstance(poles, str):
        if poles == "modal":
            p = list(modal_poles(chain))
        elif poles == "paper":
            p = list(paper_poles(chain))
        else:
            p = _read_poles(pathlib.Path(poles))
    else:
        p = [complex(v) for v in poles]
    try:
        if method == "arso":
            return design_arso(chain, p, ts, form=form, hold="foh", dob=setup.dob, rfob=setup.rfob)
        if len(p) == 2 * chain.nmasses:
            if np.all(np.isfinite(p)):  # judged before the filter poles join them, which would hide a units mistake
                check_stable(p, "continuous")
            p += [complex(-setup.dob_bandwidth)] * (setup.dob_order + 1)
        return design_lag_compensated(chain, p, ts, form=form, hold="foh", dob=setup.dob, rfob=setup.rfob)
    except UnstablePolesError as exc:
        # design_setup has no pole_domain: discrete-looking poles are a units mistake here.
        remedy = (f"poles here are continuous, in rad/s (a discrete pole z is s = ln(z)/Ts, Ts = {ts:g} s)"
                  if exc.domain == "continuous" else exc.remedy)
        raise UnstablePolesError(exc.poles, exc.domain, name=f"{poles}: {exc.name}" if pole_file else exc.name,
                                 remedy=remedy) from None
    except ValueError as exc:
        if pole_file:  # name the file whose poles were refused
            raise ValueError(f"{poles}: {exc}") from None
        raise


@dataclass(frozen=True)
class DesignSummary:
    """What ``arso design`` prints about a design.

    Parameters
    ----------
    achieved_poles_s : ndarray of complex
        Achieved error poles as continuous equivalents, rad/s.
    spectral_radius : float
        Largest ``|z|`` of the error dynamics.
    cond_eigvec : float
        Condition number of the error dynamics' eigenvector matrix (large: poles that move
        much under small model errors).
    noise_gain : float
        Steady-state rms position-estimate error per unit rms white noise on the
        estimator's output ``y`` (m per N for reaction-force designs, m per m for encoder
        designs), the worst chain mass: how measurement noise reaches the estimates.
    output_unit : str
        ``"N"`` or ``"m"``: unit of the noise on ``y``.
    """

    achieved_poles_s: NDArray[np.complex128]
    spectral_radius: float
    cond_eigvec: float
    noise_gain: float
    output_unit: str

    def lines(self) -> list[str]:
        """Human-readable lines.

        Returns
        -------
        list of str
            Achieved poles, conditioning and noise gain.
        """
        # Slowest first; a conjugate pair together (rounding keeps the pair's real parts equal).
        order = sorted(self.achieved_poles_s, key=lambda z: (-round(z.real, 6), abs(round(z.imag, 6)), z.imag))
        poles = ", ".join(_fmt_pole(p) for p in order)
        return [f"achieved poles (rad/s): {poles}",
                f"spectral radius {self.spectral_radius:.6f}, eigenvector condition number {self.cond_eigvec:.3g}",
                f"noise-to-estimate gain: {self.noise_gain:.3g} m rms position error per {self.output_unit} rms of "
                f"white noise on the observer output (worst mass)"]


def _fmt_pole(p: complex) -> str:
    if abs(p.imag) < 1e-9 * max(1.0, abs(p)):
        return f"{p.real:.4g}"
    return f"{p.real:.4g}{p.imag:+.4g}j"


def design_summary(design: ObserverDesign) -> DesignSummary:
    """Achieved poles, conditioning and noise-to-estimate gain of a design.

    Parameters
    ----------
    design : ObserverDesign
        The design.

    Returns
    -------
    DesignSummary
    """
    err = design.error_matrix
    eigvals, vecs = np.linalg.eig(err)
    k = design.predictor_gain
    # Error covariance of the prior estimate under unit white output noise: P = E P E' + K K'.
    # Bilinear: the direct (Kronecker) solve warns of ill-conditioning on the encoder Kalman designs
    # (states in m and m/s); both agree to 1e-12 there.
    cov = scipy.linalg.solve_discrete_lyapunov(err, k @ k.T, method="bilinear")
    positions = [design.state_names.index(f"x{j}") for j in range(1, _nmasses(design) + 1)]
    gain = float(np.sqrt(max(cov[i, i] for i in positions)))
    return DesignSummary(np.asarray(design.achieved_poles_s, dtype=np.complex128), float(np.max(np.abs(eigvals))),
                         float(np.linalg.cond(vecs)), gain, "N" if design.output == "f_reac" else "m")


def _nmasses(design: ObserverDesign) -> int:
    return sum(1 for n in design.state_names if n.startswith("x") and n[1:].isdigit())


@dataclass(frozen=True, eq=False)
class Estimate:
    """The runtime's estimates on a log, in SI units.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample instants, s.
    states : ndarray, shape (n, 2N)
        ``[x1, v1, ..., xN, vN]`` (m, m/s).
    f_reac : ndarray, shape (n,)
        Estimated reaction force, N.
    status : ndarray of uint8, shape (n,)
        Runtime status of each sample (see :func:`arso.status_codes`).
    names : tuple of str
        Column names of ``states``.
    extra : ndarray, shape (n, m)
        The design's other observer states (lag-model states, the actuator states of an
        encoder design), in ``extra_names`` order.
    extra_names : tuple of str
        Their names.
    """

    t: FloatArray
    states: FloatArray
    f_reac: FloatArray
    status: NDArray[np.uint8]
    names: tuple[str, ...]
    extra: FloatArray
    extra_names: tuple[str, ...]

    @property
    def rejected(self) -> NDArray[np.bool_]:
        """Samples the runtime rejected (their state was left unchanged)."""
        return np.asarray(self.status >= 3)

    def state(self, name: str) -> FloatArray:
        """One estimated state by name.

        Parameters
        ----------
        name : str
            ``"x3"``, ``"v1"``, or an extra state's name.

        Returns
        -------
        ndarray, shape (n,)

        Raises
        ------
        ValueError
            If the estimate has no such state.
        """
        if name in self.names:
            return self.states[:, self.names.index(name)]
        if name in self.extra_names:
            return self.extra[:, self.extra_names.index(name)]
        raise ValueError(f"unknown state {name!r}; the estimate has {', '.join(self.names + self.extra_names)}")

    def write_csv(self, path: str | os.PathLike[str], all_states: bool = False) -> pathlib.Path:
        """Write ``t, x1, v1, ..., xN, vN, f_reac, status`` (SI units), then the extra states if ``all_states``.

        Parameters
        ----------
        path : str or path-like
            File to write.
        all_states : bool, optional
            Append the design's other observer states.

        Returns
        -------
        pathlib.Path
        """
        path = pathlib.Path(path)
        header = ["t", *self.names, "f_reac", "status"] + (list(self.extra_names) if all_states else [])
        with path.open("w", encoding="utf-8") as fh:
            fh.write(",".join(header) + "\n")
            for k in range(len(self.t)):
                row = [repr(float(self.t[k]))] + [repr(float(v)) for v in self.states[k]]
                row += [repr(float(self.f_reac[k])), str(int(self.status[k]))]
                if all_states:
                    row += [repr(float(v)) for v in self.extra[k]]
                fh.write(",".join(row) + "\n")
        return path


def _check_timing(design: ObserverDesign, log: Log) -> None:
    if abs(log.sample_time - design.sample_time) > SAMPLE_TIME_TOLERANCE * design.sample_time:
        raise ValueError(f"{log.path}: the log's sample time is {log.sample_time:.6g} s, the design's is "
                         f"{design.sample_time:g} s: design for the log's rate (or log at the design's)")


def _warn_of_current(design: ObserverDesign, log: Log, setup: Setup | None) -> None:
    """Warn of a current a row late or early, or offset, against the design's chain (docs/commissioning.md).

    The estimator cannot tell them from the log; its chain can. Without a set-up the check
    filters with the design's DOB/RFOB and takes the shift the log was read with.
    """
    if design.chain is None:
        return
    if setup is None:
        default = Setup(design.sample_time, design.chain, 1e-6)  # an encoder design has no DOB/RFOB: the defaults
        setup = replace(
            default, dob_bandwidth=design.dob.bandwidth if design.dob is not None else default.dob_bandwidth,
            dob_order=design.dob.order if design.dob is not None else default.dob_order,
            rfob_bandwidth=design.rfob.bandwidth if design.rfob is not None else default.rfob_bandwidth,
            log=LogFormat(current_shift=log.current_shift))
    check = check_current(setup, log, design.chain)
    for note in check.notes() if check is not None else ():
        # stacklevel 3: the caller of estimate or validate.
        warnings.warn(f"{log.path}: {note}", LogWarning, stacklevel=3)


def estimate(design: ObserverDesign, log: Log, dtype: Literal["float64", "float32"] = "float64",
             setup: Setup | None = None) -> Estimate:
    """Run the Rust runtime of a design on a log.

    Parameters
    ----------
    design : ObserverDesign
        The estimator.
    log : Log
        The log (rejected samples are NaN and are passed to the runtime as such).
    dtype : {"float64", "float32"}, optional
        Runtime scalar.
    setup : Setup, optional
        When given, its ``max_current`` and ``encoder_range`` become the runtime's bounds,
        and its DOB/RFOB settings and ``log.current_shift`` are what the log's current is
        checked with (default: the design's DOB/RFOB and the shift the log was read with).

    Returns
    -------
    Estimate

    Raises
    ------
    ValueError
        If the log's sample time differs from the design's by more than 1 %, or the log
        is shorter than the estimator's convergence: ``5 (dob_order / dob_bandwidth + 1 /
        rfob_bandwidth)`` for the DOB/RFOB to settle (none for an encoder design), then
        ``ln(100 / CONVERGENCE_BAND_PCT)`` time constants ``-Ts / ln(rho)`` of the slowest
        error mode, ``rho = max |eig(design.error_matrix)|`` (docs/commissioning.md).

    Warns
    -----
    LogWarning
        When the log's current looks a row late or early, or offset, against the chain the
        design was made on (:func:`arso.log_checks.check_current`; the CLI prints the same
        line). Not checked: a design without a chain, a log with rejected samples or one
        that :func:`arso.read_log` warned about.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> from arso.rig_log import Log
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> t = np.arange(300) * 1e-3
    >>> log = Log("mem", t, np.zeros(300), np.zeros(300), {}, 1e-3, 0.0, np.zeros(300, bool))
    >>> e = estimate(design_setup(rig), log)
    >>> e.names, float(np.abs(e.states).max())
    (('x1', 'v1'), 0.0)
    """
    _check_timing(design, log)
    estimation_duration(design, CONVERGENCE_BAND_PCT).check(log)
    _warn_of_current(design, log, setup)
    return _run(design, log, dtype, setup)


def _run(design: ObserverDesign, log: Log, dtype: Literal["float64", "float32"], setup: Setup | None) -> Estimate:
    """:func:`estimate` without the duration check (:func:`validate` applies its own)."""
    from arso.runtime import RuntimeConfig

    cols = design.plant_columns()
    other = [j for j in range(design.nstates) if j not in cols]
    n = log.nsamples
    cfg = RuntimeConfig.from_design(design)
    if design.output == "x_a":
        runtime = cfg.build(dtype)
        u = np.column_stack([log.x_a, np.zeros(n), log.i_a])
        x_hat = _run_encoder(runtime, u, log.x_a)
        status = np.where(np.isfinite(log.x_a) & np.isfinite(log.i_a), 1, 3).astype(np.uint8)
        f_reac = _reaction_from_states(design, x_hat)
    else:
        runtime = _with_bounds(cfg, dtype, setup)
        out = runtime.run(log.x_a, log.i_a)
        x_hat = np.asarray(out["x_hat"], dtype=np.float64)
        f_reac = np.asarray(out["f_reac"], dtype=np.float64)
        status = np.asarray(out["status"], dtype=np.uint8)
    names = tuple(design.state_names[j] for j in cols)
    return Estimate(log.t, x_hat[:, cols], f_reac, status, names, x_hat[:, other],
                    tuple(design.state_names[j] for j in other))


def _run_encoder(runtime: Any, u: FloatArray, y: FloatArray) -> FloatArray:
    """Encoder designs have no fault screening of their own: hold the state over a rejected sample."""
    bad = ~np.all(np.isfinite(u), axis=1) | ~np.isfinite(y)
    if not bad.any():
        return np.asarray(runtime.run(u, y), dtype=np.float64)
    out = np.empty((len(y), runtime.nx))
    last = np.asarray(runtime.estimate if hasattr(runtime, "estimate") else np.zeros(runtime.nx), dtype=np.float64)
    for k in range(len(y)):
        if not bad[k]:
            last = np.asarray(runtime.step(u[k], [y[k]]), dtype=np.float64)
        out[k] = last
    return out


def _reaction_from_states(design: ObserverDesign, x_hat: FloatArray) -> FloatArray:
    """``f_reac = k_0 (x_a - x_1) + c_0 (v_a - v_1)`` from an encoder design's full-state estimate."""
    chain = design.chain
    names = design.state_names
    if chain is None or "x_a" not in names:
        return np.full(len(x_hat), np.nan)
    col = names.index
    return np.asarray(chain.stiffness[0] * (x_hat[:, col("x_a")] - x_hat[:, col("x1")])
                      + chain.damping[0] * (x_hat[:, col("v_a")] - x_hat[:, col("v1")]), dtype=np.float64)


def _with_bounds(cfg: Any, dtype: Literal["float64", "float32"], setup: Setup | None) -> Any:
    runtime = cfg.build(dtype)
    if setup is None or (setup.position_bounds is None and setup.current_bounds is None):
        return runtime
    import arso._core as core

    r = cfg.rfob
    dob = core.DisturbanceObserver(cfg.dob.mass, cfg.dob.force_constant, cfg.dob.bandwidth, cfg.sample_time,
                                   order=cfg.dob.order, dtype=dtype)
    rfob = core.ReactionForceObserver(r.bandwidth, cfg.sample_time, mass_error=r.mass_error,
                                      force_constant_error=r.force_constant_error, viscous=r.viscous,
                                      coulomb=r.coulomb, coulomb_velocity=r.coulomb_velocity, dtype=dtype)
    obs = core.LinearObserver(cfg.phi, cfg.gamma0, cfg.gamma1, cfg.c, cfg.d, cfg.k, form=cfg.form, x0=cfg.x0,
                              dtype=dtype)
    big = 1e30  # an unset range stays open (and representable in float32)
    pos = setup.position_bounds or (-big, big)
    cur = setup.current_bounds or (-big, big)
    return core.ActionReactionEstimator(dob, rfob, obs, position_bounds=pos, current_bounds=cur)


@dataclass(frozen=True, eq=False)
class Validation:
    """An estimate checked against reference sensors.

    Parameters
    ----------
    estimate : Estimate
        The runtime's estimates on the log.
    references : dict of str to (str, ndarray)
        For each reference column: the state it measures and its values in SI units.
    errors : dict of str to ndarray
        Estimate minus reference, per column, SI units.
    error_pct : dict of str to float
        Worst ``|error|`` after ``after`` s, in % of the reference's peak-to-peak.
    convergence_time : dict of str to float
        Time after which ``|error|`` stays within :data:`CONVERGENCE_BAND_PCT` % of the
        peak-to-peak (``inf`` if it never does).
    after : float or None
        Start of the error window, s after the first sample (None: each reference's
        convergence time).
    """

    estimate: Estimate
    references: dict[str, tuple[str, FloatArray]]
    errors: dict[str, FloatArray]
    error_pct: dict[str, float]
    convergence_time: dict[str, float]
    after: float | None

    @property
    def worst_error_pct(self) -> float:
        """Largest of :attr:`error_pct`."""
        return max(self.error_pct.values())

    def lines(self) -> list[str]:
        """One line per reference.

        Returns
        -------
        list of str
            Worst error and convergence time of each reference.
        """
        window = "after convergence" if self.after is None else f"after {self.after:g} s"
        return [f"{col} vs {state}: worst error {self.error_pct[col]:.3f} % of peak-to-peak {window}, "
                f"converged (within {CONVERGENCE_BAND_PCT:g} %) after {self.convergence_time[col]:.3f} s"
                for col, (state, _) in self.references.items()]


def validate(design: ObserverDesign, log: Log, references: Mapping[str, str], *, after: float | None = None,
             scale: float | None = None, setup: Setup | None = None) -> Validation:
    """Compare the estimates on a log with reference-sensor columns of the same log.

    Parameters
    ----------
    design : ObserverDesign
        The estimator.
    log : Log
        The log, with the reference columns among its other columns.
    references : mapping of str to str
        ``{column: state}``, e.g. ``{"laser3": "x3"}``: the log column measures that
        estimated mass position (``x1`` to ``xN``; a velocity or another state is refused). A column the set-up's ``[log]`` section declares
        (``laser3 = { column = ..., scale = ... }``, listed in ``log.si_columns``) is
        already in SI and used as it is.
    after : float, optional
        Errors are judged from this many seconds after the first sample (default: each
        reference's convergence time; the whole log for a reference that never converges).
    scale : float, optional
        Factor from the unit of the reference columns that ``[log]`` does not declare to
        SI (default: the encoder column's scale from the set-up, 1 without a set-up).
    setup : Setup, optional
        The set-up (bounds, default scale, and the current check's settings as in
        :func:`estimate`).

    Returns
    -------
    Validation

    Raises
    ------
    ValueError
        If a column is not in the log, a state is not estimated or is not a mass
        position, the reference does not
        move, the window after ``after`` is empty, ``scale`` is given but every
        reference is declared in ``[log]`` (it would apply to none of them), the log's
        sample time is not the design's, or the log is too short: shorter than the window
        validation skips (``after``, or the estimator's convergence as in
        :func:`estimate`) plus one period of the slowest mode of the chain with the
        actuator held, to score (docs/commissioning.md).

    Warns
    -----
    LogWarning
        When the log's current looks a row late or early, or offset, against the design's
        chain, as :func:`estimate` does.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> from arso.rig_log import Log
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> t = np.arange(100) * 1e-3
    >>> log = Log("mem", t, np.zeros(100), np.zeros(100), {"laser": np.sin(t)}, 1e-3, 0.0, np.zeros(100, bool))
    >>> v = validate(design_setup(rig), log, {"laser": "x1"}, after=0.0)
    >>> round(v.error_pct["laser"])
    100
    """
    if not references:
        raise ValueError("references must name at least one COLUMN=STATE pair")
    declared = [col for col in references if col in log.si_columns]
    if scale is not None and len(declared) == len(references):
        raise ValueError(f"a reference scale applies only to columns the set-up's [log] section does not declare; "
                         f"{', '.join(repr(c) for c in declared)} {'is' if len(declared) == 1 else 'are'} read in SI "
                         f"there already")
    _check_timing(design, log)
    validation_duration(design, CONVERGENCE_BAND_PCT, setup.chain if setup is not None else None, after).check(log)
    # Every pair is checked before the runtime runs: a typo fails at once.
    positions = [design.state_names[i] for i in design.plant_columns()[::2]]
    for col, state in references.items():
        if col not in log.columns:
            renamed = [name for name, c in (setup.log.columns.items() if setup is not None else ()) if c.column == col]
            hint = f"; the set-up's [log] section reads it as '{renamed[0]}'" if renamed else ""
            raise ValueError(f"{log.path}: no column '{col}' for the reference (other columns: "
                             f"{', '.join(log.columns) or 'none'}{hint})")
        if state not in design.state_names:
            raise ValueError(f"reference {col}={state}: unknown state '{state}'; the design estimates "
                             f"{', '.join(design.state_names)}")
        if state not in positions:
            # Scaled like the encoder and judged against a position's peak-to-peak: a velocity or
            # a filter state would score a large error that says nothing.
            raise ValueError(f"reference {col}={state}: '{state}' is not a mass position; a reference sensor "
                             f"measures one of {', '.join(positions)}")
    _warn_of_current(design, log, setup)
    est = _run(design, log, "float64", setup)
    if scale is None:
        # The encoder's unit, not its sign: a reference sensor has its own direction.
        scale = abs(setup.log.x_a.scale) if setup is not None else 1.0
    refs, errors, pct, conv = {}, {}, {}, {}
    t_rel = log.t - log.t[0]
    for col, state in references.items():
        # A declared column is in SI already: scaling it again would be wrong by the factor.
        ref = np.asarray(log.columns[col], dtype=np.float64) * (1.0 if col in log.si_columns else scale)
        err = est.state(state) - ref
        ok = np.isfinite(err)
        span = float(np.ptp(ref[ok])) if ok.any() else 0.0
        if not span > 0.0:
            raise ValueError(f"{log.path}: reference column '{col}' does not move: no peak-to-peak to judge against")
        rel = 100.0 * np.abs(err) / span
        # A sample without reference or estimate (NaN) is neither inside nor outside the band.
        outside = np.flatnonzero(ok & (rel > CONVERGENCE_BAND_PCT))
        last = int(np.flatnonzero(ok)[-1])
        t_conv = 0.0 if outside.size == 0 else (math.inf if outside[-1] == last else float(t_rel[outside[-1] + 1]))
        # Not converged: judge the whole log rather than nothing.
        start = (t_conv if math.isfinite(t_conv) else 0.0) if after is None else float(after)
        window = (t_rel >= start) & ok
        if not window.any():
            raise ValueError(f"{log.path}: no samples of '{col}' after {start:g} s to judge the error on")
        refs[col], errors[col] = (state, ref), err
        pct[col], conv[col] = float(rel[window].max()), t_conv
    return Validation(est, refs, errors, pct, conv, None if after is None else float(after))
