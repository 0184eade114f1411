"""Identification of the chain's physical parameters from an actuator-side experiment.

From the encoder position ``x_a[k]`` and the commanded current ``i_a[k]`` (held over each
sample) of a rich excitation, :func:`identify` fits the actuator mass and the chain's masses,
springs and dampers (the force constant stays at its data-sheet value) by matching the
reaction force the data show through a known filter with the candidate chain's, seen through
the same filter (:mod:`arso.reaction_forces`), and refuses records that do not determine the
parameters. Parameter names are in :mod:`arso.parameter_names`, the check on held-out data in
:mod:`arso.identification_validation` (all re-exported here); the method: ``docs/identification.md``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, ParamSpec, TypeVar

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from ._common import FloatArray, positive_number
from ._prediction_error import _error_derivatives, _predictor, _Predictor
from .identification_validation import IdentificationValidation, validate_identification
from .models import MassSpringChain
from .parameter_names import chain_parameters, with_parameters
from .reaction_forces import Source, check_experiment, check_source, predicted_reaction_force, reaction_force

_P = ParamSpec("_P")
_R = TypeVar("_R")

__all__ = [
    "MAX_RELATIVE_STD",
    "PARAMETER_RANGE",
    "IdentificationResult",
    "IdentificationValidation",
    "UnexcitedRecordError",
    "chain_parameters",
    "with_parameters",
    "reaction_force",
    "predicted_reaction_force",
    "identify",
    "validate_identification",
]



@dataclass(frozen=True, eq=False)
class IdentificationResult:
    """Result of :func:`identify`.

    Parameters
    ----------
    chain : MassSpringChain
        The initial chain with the estimated parameters.
    names : tuple of str
        Names of the estimated parameters (see :func:`chain_parameters`).
    params : ndarray, shape (p,)
        Estimated values, SI units.
    std : ndarray, shape (p,)
        Standard deviations (first order: ``value * std(log value)``), finite:
        :func:`identify` refuses a record that leaves a parameter undetermined.
    correlation : ndarray, shape (p, p)
        Correlation matrix of the estimates.
    residual_rms : float
        RMS of the force residual at the solution on the fitted samples, N.
    success : bool
        Whether the optimiser reported convergence.
    message : str
        The optimisers' messages.
    nfev : int
        Number of residual evaluations of the output-error stage.
    singular_values : ndarray, shape (p,)
        Singular values of the Jacobian of the residual with respect to the log-parameters
        (N per unit relative change), descending: their spread is the conditioning of the
        fit.
    source : str
        Force filter used, ``"dob"`` or ``"actuator"``.
    initial : ndarray, shape (p,)
        Starting values.
    validation : IdentificationValidation or None
        Prediction on the held-out end of the record (``holdout``), else None.
    """

    chain: MassSpringChain
    names: tuple[str, ...]
    params: FloatArray
    std: FloatArray
    correlation: FloatArray
    residual_rms: float
    success: bool
    message: str
    nfev: int
    singular_values: FloatArray
    source: str
    initial: FloatArray
    validation: IdentificationValidation | None = None

    @property
    def relative_std(self) -> FloatArray:
        """Standard deviations relative to the estimates."""
        return np.asarray(self.std / np.abs(self.params), dtype=np.float64)

    @property
    def condition(self) -> float:
        """Condition number of the log-parameter Jacobian."""
        s = self.singular_values
        return float(s[0] / s[-1]) if s[-1] > 0.0 else math.inf

    def as_dict(self) -> dict[str, float]:
        """Estimated parameters by name.

        Returns
        -------
        dict of str to float
            ``{name: value}``.
        """
        return {n: float(v) for n, v in zip(self.names, self.params)}


#: Largest relative standard deviation of a fitted parameter :func:`identify` accepts by default.
MAX_RELATIVE_STD = 0.25

#: A fitted parameter stays within this factor of its starting value; one that ends on that bound
#: is not determined by the record (:func:`identify` refuses it).
PARAMETER_RANGE = 100.0

_ACTUATOR = ("m_a", "k_f")
#: Cost tolerance of the prediction-error stage (it only gives the output-error stage its start).
_PREDICTION_FTOL = 1e-4


def _log_bounds(theta0: FloatArray) -> tuple[FloatArray, FloatArray]:
    # Bounds keep an undetermined parameter from running away to a value whose model cannot
    # be discretised (overflow in expm); they are far from any plausible data-sheet error.
    span = math.log(PARAMETER_RANGE)
    return theta0 - span, theta0 + span


def _default_free(chain: MassSpringChain) -> tuple[str, ...]:
    """``m_a``, every plant mass, and every non-zero spring and damper (``k_f`` stays: docs/design.md, "Identifiability")."""
    n = chain.nmasses
    names = ["m_a"] + [f"m{j + 1}" for j in range(n)]
    names += [f"k{j}" for j in range(n) if chain.stiffness[j] > 0.0]
    names += [f"c{j}" for j in range(n) if chain.damping[j] > 0.0]
    if chain.ground_stiffness > 0.0:
        names.append("k_g")
    if chain.ground_damping > 0.0:
        names.append("c_g")
    return tuple(names)


class UnexcitedRecordError(ValueError):
    """A record that does not excite the set-up at all: the current is zero throughout or the encoder never moves.

    Raised by :func:`identify` before fitting (and by :func:`arso.identify_rig.identify_setup`,
    naming the log). A ``ValueError``; unlike a fit that leaves parameters undetermined, no
    scale, unit or timing of the log explains it, only a new recording.
    """


def _check_excited(x: FloatArray, i: FloatArray) -> None:
    if not np.any(i) or np.ptp(x) == 0.0:
        what = "the current i_a is zero throughout" if not np.any(i) else "the encoder x_a never moves"
        raise UnexcitedRecordError(f"x_a, i_a: the record does not excite the set-up ({what}); record an excitation "
                                   "that moves the actuator through the chain's resonances (for example a chirp, "
                                   "as `arso excite` writes)")


def _fraction(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v < 1.0):
        raise ValueError(f"{name} must be a fraction of the record in [0, 1), got {value!r}")
    return v


def _eliminated(e: FloatArray, derivatives: Callable[[FloatArray], FloatArray] | None, actuator: list[str],
                m: float, kf: float) -> tuple[FloatArray, float, float, FloatArray | None]:
    """Prediction errors ``kf e_i - m e_x + e_t`` with a free actuator parameter solved for.

    ``e`` (N, 3) holds ``(e_i, e_x, e_t)``; ``derivatives(W)``, if given, the derivatives of
    ``e @ W`` (N, q, p) for a (3, q) ``W``. The free one of ``m_a``, ``k_f`` (``actuator``)
    comes from linear least squares, kept positive (a non-positive solution means the plant
    guess is far off: the start is kept). Returns the errors, ``m``, ``kf`` and, with
    ``derivatives``, the errors' derivatives, the solved parameter moving with the plant's
    (its normal equation differentiated).
    """
    e_i, e_x, e_t = e[:, 0], e[:, 1], e[:, 2]
    den_m = den_kf = None
    if actuator == ["m_a"]:
        den = float(e_x @ e_x)
        sol = float(e_x @ (kf * e_i + e_t)) / den if den > 0.0 else m
        if sol > 0.0:
            m, den_m = sol, den
    elif actuator == ["k_f"]:
        den = float(e_i @ e_i)
        sol = float(e_i @ (m * e_x - e_t)) / den if den > 0.0 else kf
        if sol > 0.0:
            kf, den_kf = sol, den
    r = np.asarray(kf * e_i - m * e_x + e_t, dtype=np.float64)
    if derivatives is None:
        return r, m, kf, None
    # Only two combinations of the three parts are needed: the solved parameter's regressor
    # and the rest of the error.
    if den_m is not None:  # r = u - m e_x, u = kf e_i + e_t
        d = derivatives(np.array([[kf, 0.0], [0.0, 1.0], [1.0, 0.0]]))
        du, dx = d[:, 0], d[:, 1]
        u = kf * e_i + e_t
        dm = (u @ dx + e_x @ du - 2.0 * m * (e_x @ dx)) / den_m
        J = du - m * dx - np.outer(e_x, dm)
    elif den_kf is not None:  # r = kf e_i - v, v = m e_x - e_t
        d = derivatives(np.array([[1.0, 0.0], [0.0, m], [0.0, -1.0]]))
        di, dv = d[:, 0], d[:, 1]
        v = m * e_x - e_t
        dkf = (v @ di + e_i @ dv - 2.0 * kf * (e_i @ di)) / den_kf
        J = kf * di - dv + np.outer(e_i, dkf)
    else:
        J = derivatives(np.array([[kf], [-m], [1.0]]))[:, 0]
    return r, m, kf, np.asarray(J, dtype=np.float64)


def _prediction_stage(initial: MassSpringChain, names: tuple[str, ...], x: FloatArray, i: FloatArray, dt: float,
                      gain: float, bandwidth: float, skip: int, max_nfev: int | None) -> tuple[FloatArray, str]:
    """Prediction-error fit of the plant parameters, the actuator parameter (if free) eliminated linearly."""
    actuator = [n for n in names if n in _ACTUATOR]
    plant = tuple(n for n in names if n not in _ACTUATOR)
    values0 = chain_parameters(initial)

    runs: dict[bytes, _Predictor] = {}

    def predictor(theta: FloatArray) -> _Predictor:
        # least_squares asks for the Jacobian at the point it has just evaluated: keep that run.
        key = np.asarray(theta, dtype=np.float64).tobytes()
        if key not in runs:
            runs.clear()
            runs[key] = _predictor(with_parameters(initial, dict(zip(plant, np.exp(theta)))), x, i, dt, gain, bandwidth)
        return runs[key]

    def solve(theta: FloatArray, jacobian: bool = False) -> tuple[FloatArray, float, float, FloatArray | None]:
        run = predictor(theta)
        derivatives = functools.partial(_error_derivatives, run, plant, skip) if jacobian else None
        return _eliminated(run.e[skip:], derivatives, actuator, initial.actuator_mass, initial.force_constant)

    theta0 = np.log(np.array([values0[n] for n in plant]))
    # Only a start inside the output-error stage's basin is needed (its estimate is biased
    # anyway): stopping at a relative change of the cost of 1e-4 instead of 1e-8 takes
    # about 30 % fewer evaluations, and the output-error stage ends where it did to within its
    # own tolerance (parameters within 4e-5 relative on the paper's nine fits). The Jacobian
    # is exact (_error_derivatives).
    res = scipy.optimize.least_squares(lambda th: solve(th)[0], theta0, jac=lambda th: solve(th, True)[3],
                                       xtol=1e-8, ftol=_PREDICTION_FTOL, x_scale=1.0, method="trf",
                                       bounds=_log_bounds(theta0), max_nfev=None if max_nfev is None else int(max_nfev))
    _, m, kf, _ = solve(np.asarray(res.x, dtype=np.float64))
    found = {**dict(zip(plant, np.exp(res.x))), "m_a": m, "k_f": kf}
    start = np.log(np.array([found[n] for n in names]))
    return start, f"prediction-error stage: {res.message} ({res.nfev} evaluations); output-error stage: "



def _one_blas_thread(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """``function`` run with BLAS limited to one thread.

    The fit's matrices have tens of rows: BLAS threads cost more than they gain (on the
    loaded 2-core development machine, 27 s with OpenBLAS's threads against 2.3 s without).
    """

    @functools.wraps(function)
    def limited(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return function(*args, **kwargs)

    return limited


@_one_blas_thread
def identify(x_a: ArrayLike, i_a: ArrayLike, dt: float, initial: MassSpringChain, *,
             free: Sequence[str] | None = None, source: Source = "dob", mass: float | None = None,
             force_constant: float | None = None, bandwidth: float = 628.0, rfob_bandwidth: float = 628.0,
             order: Literal[2, 3] = 2, skip: int = 0, holdout: float = 0.0,
             max_relative_std: float | None = MAX_RELATIVE_STD, prediction_gain: float | None = 1.0,
             xtol: float = 1e-10, max_nfev: int | None = None, **least_squares_options: Any) -> IdentificationResult:
    """Fit the chain's physical parameters to an actuator-side experiment.

    Minimises ``sum_k (f_data[k] - f_model[k; theta])^2`` over ``theta = log(parameters)``
    with :func:`scipy.optimize.least_squares`, where ``f_data`` is
    :func:`reaction_force` of the record and ``f_model`` is
    :func:`predicted_reaction_force` of the candidate chain (same filter). The optimiser
    starts from the result of a prediction-error stage unless ``prediction_gain`` is None.
    The method, what is identifiable and how far to trust the standard deviations are in
    ``docs/identification.md``.

    Parameters
    ----------
    x_a : array_like, shape (n,)
        Encoder position in m, ``x_a[k]`` read at ``t_k``.
    i_a : array_like, shape (n,)
        Current in A commanded at ``t_k`` and held until ``t_{k+1}``.
    dt : float
        Sample time ``Ts`` in s.
    initial : MassSpringChain
        Starting point (the data sheet); its parameters not in ``free`` are held fixed.
    free : sequence of str, optional
        Names of the parameters to estimate (see :func:`chain_parameters`). Default: the
        actuator mass ``m_a``, every plant mass, and every stiffness and damping that is
        non-zero in ``initial`` (a zero cannot be log-parameterised). ``k_f`` stays at
        its data-sheet value: from actuator-side data, ``k_f`` and a common scale of every
        mass, spring and damper cannot be told apart (``docs/design.md``,
        "Identifiability"), so ``m_a`` and ``k_f`` are never fitted together.
    source : {"dob", "actuator"}, optional
        Force filter (see :func:`reaction_force`). Default ``"dob"``.
    mass : float, optional
        Actuator mass the filter assumes (default ``initial.actuator_mass``; with
        ``"dob"`` this is the firmware's nominal ``m_n``).
    force_constant : float, optional
        Force constant the filter assumes (default ``initial.force_constant``).
    bandwidth : float, optional
        DOB / low-pass bandwidth in rad/s. Default 628.
    rfob_bandwidth : float, optional
        RFOB bandwidth in rad/s (``"dob"``). Default 628.
    order : {2, 3}, optional
        DOB order (``"dob"``). Default 2.
    skip : int, optional
        Number of initial samples left out of the residual (start-up transients when the
        record does not start at rest). Default 0.
    holdout : float, optional
        Fraction of the record, at its end, left out of the fit and used to validate it
        (:func:`validate_identification`; the result's ``validation``). Default 0 (fit on
        everything, no validation); the ``arso identify`` command uses 0.25. Without
        ``mass`` and ``force_constant`` given, the validation's filter assumes the
        *identified* chain's actuator, as a runtime designed on the result does: a
        data-sheet mass that is off would add its inertial error to the "measured" force
        and shrink the error's percentage.
    max_relative_std : float or None, optional
        Refuse the fit (``ValueError``) when a parameter's standard deviation exceeds this
        fraction of its value, or the Jacobian is rank deficient: the record did not excite
        the modes enough to determine it. Default :data:`MAX_RELATIVE_STD` (0.25). ``None``
        refuses only a rank-deficient Jacobian.
    prediction_gain : float or None, optional
        Process-force to measurement-noise ratio (N/N) of the Kalman predictor of the
        prediction-error stage; larger forgets faster (wider basin, noisier). Results are
        insensitive to it over decades (0.1 to 10 recover a 20 %-off start on the tests'
        set-up). ``None`` skips the stage and starts the output-error fit from
        ``initial``. Default 1.
    xtol : float, optional
        Step tolerance of the optimiser (relative, on the log-parameters). Default 1e-10.
    max_nfev : int, optional
        Evaluation budget of the optimiser (default scipy's).
    **least_squares_options : dict
        Passed on to :func:`scipy.optimize.least_squares` (e.g. ``ftol``, ``loss``).

    Returns
    -------
    IdentificationResult
        Estimated chain, values, standard deviations, correlations, residual RMS, success
        flag, message and, with ``holdout``, the validation on the held-out samples.

    Raises
    ------
    TypeError
        If ``initial`` is not a :class:`~arso.models.MassSpringChain`.
    UnexcitedRecordError
        If the encoder never moves or the current is zero throughout (in the whole record
        or in the part before ``holdout``); a ``ValueError``.
    ValueError
        If the signals are invalid or do not excite the modes enough (a fitted parameter
        left undetermined: see ``max_relative_std``),
        ``free`` names an unknown parameter, a zero-valued one, or both ``m_a`` and
        ``k_f``, ``skip`` or ``holdout`` leaves too few samples, or ``source`` is unknown.

    Examples
    --------
    >>> from arso.identify import identify, with_parameters
    >>> from arso.models import MassSpringChain
    >>> from arso.simulate import Scenario, chirp, simulate_plant
    >>> true = MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0, 250.0], [0.1, 0.08])
    >>> rec = simulate_plant(true, Scenario(reference=chirp(0.002, 0.5, 60.0, 2.0), duration=2.0))
    >>> sheet = with_parameters(true, {"m_a": 0.055, "k0": 250.0, "k1": 300.0})
    >>> res = identify(rec.x_encoder, rec.i_command, 1e-3, sheet, holdout=0.25)
    >>> res.names
    ('m_a', 'm1', 'm2', 'k0', 'k1', 'c0', 'c1')
    >>> [round(k) for k in res.chain.stiffness]
    [300, 250]
    >>> bool(res.validation.error_rms < 1.5 * res.residual_rms)  # held out: at the fit's noise floor
    True
    """
    x, i, dt = check_experiment(initial, "initial", x_a, i_a, dt)
    check_source(source)
    _check_excited(x, i)
    values0 = chain_parameters(initial)
    names = _default_free(initial) if free is None else tuple(str(n) for n in free)
    if len(names) == 0:
        raise ValueError("free must name at least one parameter")
    if len(set(names)) != len(names):
        raise ValueError(f"free must not repeat a parameter, got {list(names)}")
    for n in names:
        if n not in values0:
            raise ValueError(f"free: unknown parameter {n!r}; known: {', '.join(values0)}")
        if values0[n] <= 0.0:
            raise ValueError(f"free: parameter {n!r} is zero in initial and cannot be fitted on a log scale")
    if "m_a" in names and "k_f" in names:
        raise ValueError("free: m_a and k_f cannot both be fitted: scaling them and every plant parameter by one "
                         "factor leaves x_a(i_a) unchanged; fix one of them")
    if max_relative_std is not None:
        max_relative_std = positive_number(max_relative_std, "max_relative_std")
    n_fit = x.size - int(round(_fraction(holdout, "holdout") * x.size))
    skip = int(skip)
    if skip < 0 or n_fit - skip < 2 * len(names):
        raise ValueError(f"skip and holdout must leave at least {2 * len(names)} samples to fit, got skip={skip}, "
                         f"holdout={holdout} of {x.size} samples")
    if n_fit < x.size and x.size - n_fit < 2:
        raise ValueError(f"holdout must leave at least 2 samples to validate on, got {holdout} of {x.size} samples")
    x_all, i_all = x, i
    x, i = x[:n_fit], i[:n_fit]
    _check_excited(x, i)
    f_mass = initial.actuator_mass if mass is None else positive_number(mass, "mass")
    f_kf = initial.force_constant if force_constant is None else positive_number(force_constant, "force_constant")
    data = reaction_force(x, i, dt, f_mass, f_kf, source=source, bandwidth=bandwidth,
                          rfob_bandwidth=rfob_bandwidth, order=order)[skip:]
    theta0 = np.log(np.array([values0[n] for n in names]))
    start = theta0
    stage_note = ""
    if prediction_gain is not None and any(n not in _ACTUATOR for n in names):
        gain = positive_number(prediction_gain, "prediction_gain")
        start, stage_note = _prediction_stage(initial, names, x, i, dt, gain, bandwidth, max(skip, 1), max_nfev)

    def residual(theta: FloatArray) -> FloatArray:
        chain = with_parameters(initial, dict(zip(names, np.exp(theta))))
        pred = predicted_reaction_force(chain, x, i, dt, source=source, mass=f_mass, force_constant=f_kf,
                                        bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order)
        return np.asarray(data - pred[skip:], dtype=np.float64)

    lower, upper = _log_bounds(theta0)
    start = np.clip(start, lower, upper)
    opts: dict[str, Any] = {"xtol": xtol, "x_scale": 1.0, "method": "trf", "bounds": (lower, upper)}
    if max_nfev is not None:
        opts["max_nfev"] = int(max_nfev)
    opts.update(least_squares_options)
    res = scipy.optimize.least_squares(residual, start, **opts)
    theta = np.asarray(res.x, dtype=np.float64)
    params = np.exp(theta)
    J = np.asarray(res.jac, dtype=np.float64)
    r = np.asarray(res.fun, dtype=np.float64)
    m, p = J.shape
    sigma2 = float(r @ r) / max(m - p, 1)
    _, s, vt = np.linalg.svd(J, full_matrices=False)
    tol = s[0] * max(m, p) * np.finfo(float).eps if s.size and s[0] > 0 else 0.0
    if not (s.size and s[-1] > tol):
        weakest = ", ".join(f"{n} {w:+.2f}" for n, w in zip(names, vt[-1]) if abs(w) > 0.1)
        raise ValueError(f"x_a, i_a: the record does not determine the parameters (rank-deficient Jacobian; "
                         f"undetermined combination: {weakest}); record a longer or larger excitation through "
                         "the chain's resonances, or fix some of them (free=...)")
    at_bound = [n for n, t, lo, hi in zip(names, theta, lower, upper) if t <= lo + 1e-6 or t >= hi - 1e-6]
    if at_bound:
        raise ValueError(f"x_a, i_a: the record does not determine {', '.join(at_bound)} (the fit ran to "
                         f"{PARAMETER_RANGE:g} times or 1/{PARAMETER_RANGE:g} of the start); record a longer or "
                         "larger excitation through the chain's resonances, or fix those parameters (free=...)")
    cov_log = (vt.T / s**2) @ vt * sigma2
    std_log = np.sqrt(np.diag(cov_log))
    if max_relative_std is not None and np.max(std_log) > max_relative_std:
        worst = ", ".join(f"{n} {100.0 * v:.3g} %" for n, v in zip(names, std_log) if v > max_relative_std)
        raise ValueError(f"x_a, i_a: the record does not excite the modes enough: relative standard deviation "
                         f"{worst} (limit {100.0 * max_relative_std:g} %, max_relative_std); record a longer or "
                         "larger excitation through the chain's resonances, or fix those parameters (free=...)")
    corr = cov_log / np.outer(std_log, std_log)
    chain = with_parameters(initial, dict(zip(names, params)))
    validation = None
    if n_fit < x_all.size:
        validation = validate_identification(chain, x_all, i_all, dt, start=n_fit, source=source, mass=mass,
                                             force_constant=force_constant, bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth,
                                             order=order)
    return IdentificationResult(
        chain=chain, names=names, params=params, std=params * std_log, correlation=corr,
        residual_rms=float(np.sqrt(np.mean(r * r))), success=bool(res.success), message=stage_note + str(res.message),
        nfev=int(res.nfev), singular_values=np.asarray(s, dtype=np.float64), source=source, initial=np.exp(theta0),
        validation=validation,
    )
