"""Steady-state Kalman gains: reaction-force output (plain and lag-compensated) and encoder baselines.

Every gain comes from the discrete Riccati equation (scipy ``solve_discrete_are``) for the
prior covariance ``P``, with ``K_pred = Phi K_c`` as the runtime's current form requires.
The noise levels are physical, each a documented default of :class:`NoiseModel`; the
noise model is described in docs/observer-design.md, "Kalman gains and their noise model".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._common import NU, FloatArray, Form, Hold, check_form, check_plausible_sample_time, real_array, sample_time
from ._time_domain import DISCRETISE, warn_if_continuous
from .design_model import RuntimeModel, runtime_model
from .discretize import c2d_hold
from .lag import chain_force_inputs, lag_model
from .models import LinearModel, MassSpringChain
from .observability import observability
from .observer_design import ObserverDesign, default_filters, model_design
from .placement import match_poles
from .runtime import DOBParams, RFOBParams

__all__ = ["NoiseModel", "kalman_gain", "lqe", "dlqe", "kalman_reaction", "kalman_encoder", "reaction_noise_variance"]


@dataclass(frozen=True)
class NoiseModel:
    """Physical noise levels for the Kalman designs (docs/observer-design.md).

    Parameters
    ----------
    encoder_resolution : float, optional
        Encoder resolution ``q`` in m; variance ``q^2/12``. Default 1e-6.
    current_noise : float, optional
        Current noise in A rms per sample. Default 0.01.
    process_force : float, optional
        Unknown force on each plant mass, N rms, held over a sample. Default 0.05.
    force_floor : float, optional
        Unmodelled white error on ``f_hat``, N rms. Default 1e-3.
    disturbance_step : float, optional
        Random-walk increment of the actuator disturbance per sample, N rms. Default 0.01.

    Raises
    ------
    ValueError
        If a value is negative or not finite, or ``encoder_resolution`` or
        ``force_floor`` is zero (the Riccati equation needs a positive measurement noise).
    """

    encoder_resolution: float = 1e-6
    current_noise: float = 0.01
    process_force: float = 0.05
    force_floor: float = 1e-3
    disturbance_step: float = 0.01

    def __post_init__(self) -> None:
        for name in ("encoder_resolution", "current_noise", "process_force", "force_floor", "disturbance_step"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0.0:
                raise ValueError(f"{name} must be finite and non-negative, got {v!r}")
            if v == 0.0 and name in ("encoder_resolution", "force_floor"):
                raise ValueError(f"{name} must be positive")
            object.__setattr__(self, name, v)

    @property
    def encoder_variance(self) -> float:
        """Encoder quantisation variance ``q^2 / 12`` in m^2."""
        return self.encoder_resolution**2 / 12.0


def _matrix(value: Any, name: str) -> FloatArray:
    """A finite real 2-D array (TypeError for complex or non-numeric input).

    As python-control reads its matrices: a scalar is 1 x 1, a 1-D sequence one row.
    """
    arr = real_array(value, name)
    return np.atleast_2d(arr) if arr.ndim < 2 else real_array(arr, name, ndim=2)


def _noise_problem(names: tuple[str, str, str, str, str, str], A: Any, C: Any, G: Any, Q: Any, R: Any,
                   N: Any) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Checked ``A, C, G, Q, R, N`` of a Kalman problem, named ``names`` in the messages.

    ``G`` defaults to the identity (then ``Q`` is the state noise), ``N`` to zero.
    """
    a_name, c_name, g_name, q_name, r_name, n_name = names
    a = _matrix(A, a_name)
    n = a.shape[0]
    if a.shape != (n, n) or n == 0:
        raise ValueError(f"{a_name} must be square with at least one state, got shape {a.shape}")
    c = _matrix(C, c_name)
    if c.shape[1] != n or c.shape[0] == 0:
        raise ValueError(f"{c_name} must have shape (p, {n}) to match {a_name}, got {c.shape}")
    g = np.eye(n) if G is None else _matrix(G, g_name)
    if g.shape[0] != n:
        raise ValueError(f"{g_name} must have shape ({n}, m) to match {a_name}, got {g.shape}")
    m, p = g.shape[1], c.shape[0]
    q = _matrix(Q, q_name)
    r = _matrix(R, r_name)
    if q.shape != (m, m):
        raise ValueError(f"{q_name} must have shape ({m}, {m}){f' to match {g_name}' if G is not None else ''}, "
                         f"got {q.shape}")
    if r.shape != (p, p):
        raise ValueError(f"{r_name} must have shape ({p}, {p}) to match {c_name}, got {r.shape}")
    cross = np.zeros((m, p)) if N is None else _matrix(N, n_name)
    if cross.shape != (m, p):
        raise ValueError(f"{n_name} must have shape ({m}, {p}), got {cross.shape}")
    return a, c, g, q, r, cross


def _undetectable(phi: FloatArray, c: FloatArray, state_names: tuple[str, ...] | None, *,
                  discrete: bool = True, subject: str = "phi, c: the pair") -> str | None:
    """Text naming the first mode of ``phi`` that ``c`` cannot see and that does not decay.

    Discrete: a mode on or outside the unit circle; continuous (``discrete=False``, ``phi``
    a state matrix): a mode with ``Re >= 0``. ``subject`` starts the text, naming the
    argument it blames.
    """
    n = phi.shape[0]
    labels = state_names if state_names is not None and len(state_names) == n else None
    report = observability(LinearModel(phi, np.zeros((n, 1)), c, np.zeros((c.shape[0], 1)), 1.0 if discrete else None,
                                       labels))
    if discrete:
        bad = [m for m in report.unobservable if abs(m.eigenvalue) >= 1.0 - 1e-9]
    else:
        scale = max(float(np.linalg.norm(phi, 2)), 1.0)
        bad = [m for m in report.unobservable if complex(m.eigenvalue).real >= -1e-9 * scale]
    if not bad:
        return None
    m = bad[0]
    where = (f"eigenvalue z = {complex(m.eigenvalue):.6g} (|z| = {abs(m.eigenvalue):.6g} >= 1)" if discrete
             else f"eigenvalue s = {complex(m.eigenvalue):.6g} (Re >= 0)")
    return (f"{subject} is not detectable: the {m.name}, {where}, is invisible to the output and does not "
            "decay by itself, so no gain makes the estimation error converge")


def kalman_gain(phi: FloatArray, c: FloatArray, Q: FloatArray, R: FloatArray, *,
                G: ArrayLike | None = None, N: ArrayLike | None = None,
                state_names: tuple[str, ...] | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Steady-state Kalman gains of ``x[k+1] = phi x[k] + G w``, ``y = c x + v``.

    ``G`` and ``N`` follow python-control's ``dlqe``: ``E[w w^T] = Q``, ``E[v v^T] = R``,
    ``E[w v^T] = N``; so does the reading of a scalar (1 x 1) and a 1-D sequence (a row).

    Parameters
    ----------
    phi : ndarray, shape (n, n)
        Transition matrix.
    c : ndarray, shape (p, n)
        Output matrix.
    Q : ndarray, shape (n, n), or (m, m) with ``G``
        Process noise covariance (symmetric, positive semi-definite).
    R : ndarray, shape (p, p)
        Measurement noise covariance (positive definite).
    G : array_like, shape (n, m), optional
        Process noise input matrix (default identity: ``Q`` is the state noise).
    N : array_like, shape (m, p), optional
        Cross covariance of process and measurement noise (default zero).
    state_names : tuple of str, optional
        State names, used to name an undetectable mode in the error message.

    Returns
    -------
    K_pred : ndarray, shape (n, p)
        Predictor gain ``(phi P c^T + G N) S^{-1}`` (python-control's ``dlqe`` gain).
    K_c : ndarray, shape (n, p)
        Filter gain ``P c^T S^{-1}`` (the estimate of ``x[k]`` given ``y[k]``; with a
        non-zero ``N`` the predictor gain is no longer ``phi K_c``).
    P : ndarray, shape (n, n)
        Steady-state prior covariance.

    Raises
    ------
    ValueError
        If a matrix is not finite or has the wrong shape, ``Q`` is not positive
        semi-definite, ``R`` is not symmetric positive definite, the pair ``(phi, c)`` is
        not detectable (a mode on or outside the unit circle is invisible to the output;
        the message names it), or the Riccati equation has no stabilising solution for
        another reason (e.g. an undisturbed mode on the unit circle).
    TypeError
        If a matrix is not numeric.

    Warns
    -----
    ContinuousMatrixWarning
        If ``phi`` has a spectral radius above 10, as a continuous state matrix of a
        flexible chain has (modes in rad/s) and no sampled motion system does (a plant
        growing tenfold per sample); the message says how to discretise it.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> phi = np.array([[1.0, 1e-3], [0.0, 1.0]])
    >>> k_pred, k_c, P = arso.kalman_gain(phi, [[1.0, 0.0]], np.diag([0.0, 1e-6]), [[1e-6]])
    >>> bool(np.allclose(k_pred, phi @ k_c))
    True
    """
    phi, c, g, Q, R, cross = _noise_problem(("phi", "c", "G", "Q", "R", "N"), phi, c, G, Q, R, N)
    warn_if_continuous(phi, "phi", DISCRETISE)
    Qs = 0.5 * (Q + Q.T)
    qeig = scipy.linalg.eigvalsh(Qs)
    if qeig[0] < -1e-9 * max(float(np.max(np.abs(qeig))), 1e-300):
        raise ValueError(f"Q must be positive semi-definite, got smallest eigenvalue {qeig[0]:.6g}")
    if not np.allclose(R, R.T, rtol=1e-12, atol=0.0):
        raise ValueError("R must be symmetric")
    reig = scipy.linalg.eigvalsh(R)
    if not reig[0] > 0.0:
        raise ValueError(f"R must be positive definite, got smallest eigenvalue {reig[0]:.6g}")
    Qs, cross = g @ Qs @ g.T, g @ cross
    c_w, r_w, cross_w = _whitened(c, R, cross)
    try:
        P = scipy.linalg.solve_discrete_are(phi.T, c_w.T, Qs, r_w, s=None if N is None else cross_w)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(_undetectable(phi, c, state_names)
                         or f"Q, R: the Riccati equation has no stabilising solution ({exc})") from exc
    P = 0.5 * (P + P.T)
    S = c @ P @ c.T + R
    filter_gain = scipy.linalg.solve(S.T, (P @ c.T).T).T
    predictor = phi @ filter_gain if N is None else scipy.linalg.solve(S.T, (phi @ P @ c.T + cross).T).T
    rho = float(np.max(np.abs(scipy.linalg.eigvals(phi - predictor @ c))))
    if not (np.all(np.isfinite(P)) and rho < 1.0 - 1e-6):
        # An unobservable mode keeps its eigenvalue under any gain: when the error has a
        # pole this close to the unit circle, say whether it is one.
        why = _undetectable(phi, c, state_names)
        if why is not None:
            raise ValueError(why)
        if not (np.all(np.isfinite(P)) and rho < 1.0):
            raise ValueError(f"Q, R: the Riccati solution does not stabilise the error (spectral radius {rho:.6g})")
    return predictor, filter_gain, P


def _whitened(c: FloatArray, r: FloatArray, cross: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``c, r, cross`` with the outputs whitened (``r = W W^T``: ``W^-1 c``, ``I``,
    ``cross W^-T``), which leaves the Riccati solution as it is (a non-symmetric ``r`` is
    left alone). scipy's solvers lose digits when ``r`` is far from unit size: an encoder's
    ``q^2/12`` of 8e-14 m^2 left a residual of 3e-8 of the DARE's terms and gains 3e-6 off.
    """
    if not np.array_equal(r, r.T):
        return c, r, cross
    w = np.linalg.cholesky(r)
    return (scipy.linalg.solve_triangular(w, c, lower=True), np.eye(r.shape[0]),
            scipy.linalg.solve_triangular(w, cross.T, lower=True).T)


def _lqe_riccati(solve_are: Callable[..., FloatArray], A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike,
                 NN: ArrayLike | None) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
    """Checked ``A, C, RN, G NN`` of :func:`lqe` or :func:`dlqe`, and the Riccati solution ``P``."""
    a, c, g, q, r, cross = _noise_problem(("A", "C", "G", "QN", "RN", "NN"), A, C, G, QN, RN, NN)
    discrete = solve_are is scipy.linalg.solve_discrete_are
    if discrete:
        warn_if_continuous(a, "A", f"{DISCRETISE}; or design the continuous filter with arso.lqe", stacklevel=4)
    if not scipy.linalg.eigvalsh(0.5 * (r + r.T))[0] > 0.0:
        raise ValueError("RN must be positive definite")
    s = g @ cross
    c_w, r_w, s_w = _whitened(c, r, s)
    try:
        P = solve_are(a.T, c_w.T, g @ q @ g.T, r_w, s=s_w)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(_undetectable(a, c, None, discrete=discrete, subject="A, C: the pair")
                         or f"QN, RN: the Riccati equation has no stabilising solution ({exc})") from exc
    return a, c, r, s, P


def _check_stabilising(a: FloatArray, c: FloatArray, P: FloatArray, poles: NDArray[np.complex128], *,
                       discrete: bool) -> None:
    """ValueError unless the Riccati solution is finite and ``poles`` (of ``a - L c``) are stable.

    scipy's Riccati solvers can return a finite-looking ``P`` for an undetectable pair
    (a mode at ``s = 0`` invisible to the output): the gain then leaves that mode in place.
    """
    if discrete:
        margin = float(np.max(np.abs(poles))) - 1.0
        near = margin > -1e-6
    else:
        margin = float(np.max(poles.real))
        near = margin > -1e-6 * max(float(np.linalg.norm(a, 2)), 1.0)
    finite = bool(np.all(np.isfinite(P)))
    if finite and not near:
        return
    why = _undetectable(a, c, None, discrete=discrete, subject="A, C: the pair")
    if why is not None:
        raise ValueError(why)
    if not (finite and margin < 0.0):
        what = f"spectral radius {margin + 1.0:.6g}" if discrete else f"largest real part {margin:.6g}"
        raise ValueError(f"QN, RN: the Riccati solution does not stabilise the error ({what})")


def lqe(A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike,
        NN: ArrayLike | None = None) -> tuple[FloatArray, FloatArray, NDArray[np.complex128]]:
    """Continuous steady-state Kalman gain, with python-control's ``lqe`` semantics.

    For ``dx/dt = A x + G w``, ``y = C x + v`` with ``E[w w^T] = QN``, ``E[v v^T] = RN`` and
    ``E[w v^T] = NN`` (white, intensities), ``L = (P C^T + G NN) RN^{-1}`` where ``P``
    solves the filter Riccati equation (scipy ``solve_continuous_are``). As in
    python-control, a scalar is read as a 1 x 1 matrix and a 1-D sequence as one row.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    G : array_like, shape (n, m)
        Process noise input matrix.
    C : array_like, shape (p, n)
        Output matrix.
    QN : array_like, shape (m, m)
        Process noise intensity.
    RN : array_like, shape (p, p)
        Measurement noise intensity (positive definite).
    NN : array_like, shape (m, p), optional
        Cross intensity of process and measurement noise. Default zero.

    Returns
    -------
    L : ndarray, shape (n, p)
        Kalman gain.
    P : ndarray, shape (n, n)
        Steady-state error covariance.
    E : ndarray of complex, shape (n,)
        Eigenvalues of ``A - L C``.

    Raises
    ------
    ValueError
        If a matrix is not finite, shapes do not match, ``RN`` is not positive definite,
        the pair ``(A, C)`` is not detectable (a mode with ``Re >= 0`` is invisible to the
        output; the message names it) or the Riccati equation has no stabilising solution.
    TypeError
        If a matrix is not real numbers.

    Notes
    -----
    A discrete transition matrix given here by mistake cannot be told from a continuous
    state matrix (which may have any eigenvalues), so ``lqe`` does not try; :func:`dlqe`
    and :func:`kalman_gain` warn in the converse case.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> L, P, E = arso.lqe([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[1.0]], [[1.0]])
    >>> L.round(6).ravel()
    array([1.414214, 1.      ])
    """
    a, c, r, s, P = _lqe_riccati(scipy.linalg.solve_continuous_are, A, G, C, QN, RN, NN)
    gain = scipy.linalg.solve(r, (P @ c.T + s).T, assume_a="pos").T
    poles = scipy.linalg.eigvals(a - gain @ c)
    _check_stabilising(a, c, P, poles, discrete=False)
    return gain, P, poles


def dlqe(A: ArrayLike, G: ArrayLike, C: ArrayLike, QN: ArrayLike, RN: ArrayLike,
         NN: ArrayLike | None = None) -> tuple[FloatArray, FloatArray, NDArray[np.complex128]]:
    """Discrete steady-state Kalman (predictor) gain, with python-control's ``dlqe`` semantics.

    For ``x[k+1] = A x[k] + G w[k]``, ``y[k] = C x[k] + v[k]`` with covariances ``QN``,
    ``RN`` and cross covariance ``NN``:
    ``L = (A P C^T + G NN)(C P C^T + RN)^{-1}``, the gain of the predictor
    ``x[k+1|k] = A x[k|k-1] + L (y[k] - C x[k|k-1])``, with ``P`` the prior covariance from
    scipy ``solve_discrete_are``. Without ``NN`` this is the ``K_pred`` of
    :func:`kalman_gain` with ``Q = G QN G^T``. As in python-control, a scalar is read as a
    1 x 1 matrix and a 1-D sequence as one row.

    Parameters
    ----------
    A : array_like, shape (n, n)
        Transition matrix.
    G : array_like, shape (n, m)
        Process noise input matrix.
    C : array_like, shape (p, n)
        Output matrix.
    QN : array_like, shape (m, m)
        Process noise covariance.
    RN : array_like, shape (p, p)
        Measurement noise covariance (positive definite).
    NN : array_like, shape (m, p), optional
        Cross covariance of process and measurement noise. Default zero.

    Returns
    -------
    L : ndarray, shape (n, p)
        Predictor gain.
    P : ndarray, shape (n, n)
        Steady-state prior covariance.
    E : ndarray of complex, shape (n,)
        Eigenvalues of ``A - L C``.

    Raises
    ------
    ValueError
        If a matrix is not finite, shapes do not match, ``RN`` is not positive definite,
        the pair ``(A, C)`` is not detectable (a mode on or outside the unit circle is
        invisible to the output; the message names it) or the Riccati equation has no
        stabilising solution.
    TypeError
        If a matrix is not real numbers.

    Warns
    -----
    ContinuousMatrixWarning
        If ``A`` has a spectral radius above 10: it looks like a continuous state matrix
        (the message says how to discretise it, or to use :func:`lqe`).

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> L, P, E = arso.dlqe([[1.0, 0.1], [0.0, 1.0]], np.eye(2), [[1.0, 0.0]], 0.01 * np.eye(2), [[1.0]])
    >>> bool(np.all(np.abs(E) < 1.0))
    True
    """
    a, c, r, s, P = _lqe_riccati(scipy.linalg.solve_discrete_are, A, G, C, QN, RN, NN)
    innovation = c @ P @ c.T + r
    gain = scipy.linalg.solve(innovation.T, (a @ P @ c.T + s).T).T
    poles = scipy.linalg.eigvals(a - gain @ c)
    _check_stabilising(a, c, P, poles, discrete=True)
    return gain, P, poles


def reaction_noise_variance(model: RuntimeModel, noise: NoiseModel) -> float:
    """Variance of ``f_hat`` produced by encoder and current noise, from a lag model.

    Parameters
    ----------
    model : RuntimeModel
        A :func:`arso.lag.lag_model` (plant view), whose filter block and noise columns
        ``n_x``, ``n_i`` are used.
    noise : NoiseModel
        Noise levels.

    Returns
    -------
    float
        Stationary variance of ``f_hat`` in N^2 (discrete Lyapunov equation of the filter
        states driven by the two noises).

    Raises
    ------
    ValueError
        If the model has no ``n_x``/``n_i`` noise columns.
    """
    if "n_x" not in model.noise_names or "n_i" not in model.noise_names:
        raise ValueError("model must be a lag model with noise columns n_x and n_i")
    ix, ii = model.noise_names.index("n_x"), model.noise_names.index("n_i")
    nf = model.nstates - next(i for i, s in enumerate(model.state_names) if s == "e_x")
    blk = slice(model.nstates - nf, model.nstates)
    a = model.phi[blk, blk]
    g = model.gw[blk][:, [ix, ii]]
    w = np.diag([noise.encoder_variance, noise.current_noise**2])
    # Bilinear: the direct (Kronecker) solve is ill-conditioned for these filter states (a
    # DOB at hundreds of rad/s over a millisecond) and warns on some physical chains.
    X = scipy.linalg.solve_discrete_lyapunov(a, g @ w @ g.T, method="bilinear")
    return float(X[-1, -1])


def _kalman_design(model: RuntimeModel, Q: FloatArray, R: float, *, method: str, form: Form, dob: DOBParams | None,
                   rfob: RFOBParams | None, chain: MassSpringChain | None, output: str) -> ObserverDesign:
    check_form(form)
    try:
        predictor, filter_gain, P = kalman_gain(model.phi, model.c, Q, np.array([[R]]), state_names=model.state_names)
    except ValueError:
        # Named as the designs name an unobservable model: the caller passed a system, not phi, c.
        why = _undetectable(model.phi, model.c, model.state_names, subject="system: the design model (Phi, C)")
        if why is not None:
            raise ValueError(why) from None
        raise
    poles = scipy.linalg.eigvals(model.phi - predictor @ model.c)
    poles = match_poles(poles, np.sort_complex(poles))
    k = predictor if form == "predictor" else filter_gain
    return model_design(model, k, method=method, form=form, requested_poles=None, achieved_poles=poles, dob=dob,
                        rfob=rfob, chain=chain, output=output, covariance=P)


def kalman_reaction(system: Any, dt: float, form: Form = "current", hold: Hold = "foh", *, lag: bool = False,
                    noise: NoiseModel | None = None, dob: DOBParams | None = None,
                    rfob: RFOBParams | None = None) -> ObserverDesign:
    """Steady-state Kalman filter on the reaction-force output ``f_hat``.

    Parameters
    ----------
    system : MassSpringChain
        The chain (its masses set where the process force acts).
    dt : float
        Sample time in s.
    form : {"predictor", "current"}, optional
        Form of the gain. Default ``"current"``.
    hold : {"zoh", "foh"}, optional
        Hold of the ``x_a, v_a`` inputs.
    lag : bool, optional
        False (default): the plain plant-side model, ``f_hat`` treated as ``f_reac`` plus
        white noise. True: the lag-compensated model of :func:`arso.lag.lag_model`.
    noise : NoiseModel, optional
        Noise levels (default :class:`NoiseModel` ()).
    dob : DOBParams, optional
        DOB (default from the chain).
    rfob : RFOBParams, optional
        RFOB (default 628 rad/s).

    Returns
    -------
    ObserverDesign
        ``method="kalman-reaction"`` or ``"kalman-lag-compensated"``, with ``covariance``.

    Raises
    ------
    TypeError
        If ``system`` is not a MassSpringChain.
    ValueError
        If an option is unknown, the plant-side model is not detectable from ``f_hat``
        (the message names the mode) or the Riccati equation has no stabilising solution.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.kalman_reaction(chain, 1e-3)
    >>> design.method, bool(np.all(np.abs(design.achieved_poles) < 1.0))
    ('kalman-reaction', True)
    """
    if not isinstance(system, MassSpringChain):
        raise TypeError(f"system must be a MassSpringChain (the noise model needs its masses), got {type(system).__name__}")
    noise = noise or NoiseModel()
    dob, rfob = default_filters(system, dob, rfob)
    lagm = lag_model(system, dt, hold, dob, rfob)
    nf = system.nmasses
    wf = np.eye(nf) * noise.process_force**2
    if lag:
        g = lagm.gw
        w = scipy.linalg.block_diag(wf, [[noise.encoder_variance]], [[noise.current_noise**2]])
        Q = g @ w @ g.T
        return _kalman_design(lagm, Q, noise.force_floor**2, method="kalman-lag-compensated", form=form, dob=dob,
                              rfob=rfob, chain=system, output="f_reac")
    model = runtime_model(system, dt, hold)
    gf = lagm.gw[:model.nstates, :nf]  # force columns of the plant block (same discretisation)
    Q = gf @ wf @ gf.T
    R = reaction_noise_variance(lagm, noise) + noise.force_floor**2
    return _kalman_design(model, Q, R, method="kalman-reaction", form=form, dob=dob, rfob=rfob, chain=system,
                          output="f_reac")


def kalman_encoder(system: MassSpringChain, dt: float, form: Form = "current", *, disturbance: bool = False,
                   noise: NoiseModel | None = None) -> ObserverDesign:
    """Encoder-output baseline: steady-state Kalman filter on the full system with ``y = x_a``.

    The model is the full system (``2N+2`` states, plus the actuator disturbance ``d`` with
    ``m_a x_a'' = k_f i_a - f_reac - d`` as a random walk when ``disturbance`` is True),
    input ``i_a`` in column 2 of ``u = [x_a, v_a, i_a]`` (zero-order hold, exact: the current
    is held), output ``x_a``. No DOB or RFOB: ``build()`` returns the bare observer, to be
    run with ``y = x_a``.

    Parameters
    ----------
    system : MassSpringChain
        The chain.
    dt : float
        Sample time in s.
    form : {"predictor", "current"}, optional
        Form of the gain. Default ``"current"``.
    disturbance : bool, optional
        Add the actuator disturbance state (default False).
    noise : NoiseModel, optional
        Noise levels: encoder variance as ``R``; current noise on the actuator and process
        force on each plant mass as ``Q``; ``disturbance_step`` for ``d``.

    Returns
    -------
    ObserverDesign
        ``method="kalman-encoder"`` or ``"kalman-encoder-disturbance"``, ``output="x_a"``,
        ``dob = rfob = None``.

    Raises
    ------
    TypeError
        If ``system`` is not a MassSpringChain.
    ValueError
        If an option is unknown, ``dt`` is not a plausible sample time in s (above 0.1 s), or
        the Riccati equation has no stabilising solution.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.kalman_encoder(chain, 1e-3)
    >>> design.method, design.output
    ('kalman-encoder', 'x_a')
    """
    if not isinstance(system, MassSpringChain):
        raise TypeError(f"system must be a MassSpringChain, got {type(system).__name__}")
    # Without a DOB there is no bandwidth to check against Nyquist: dt=1 (1 ms typed as 1 s)
    # designed a filter of the aliased chain.
    check_plausible_sample_time(sample_time(dt))
    noise = noise or NoiseModel()
    full = system.full_model(outputs=("x_a",))
    n = full.nstates
    A, B = full.A, np.hstack([np.zeros((n, 2)), full.B])
    names = full.state_names or ()
    gf, _ = chain_force_inputs(system, n, "full")
    gi = full.B.copy()  # current noise enters like the current
    if disturbance:
        A = np.block([[A, np.zeros((n, 1))], [np.zeros((1, n + 1))]])
        A[1, n] = -1.0 / system.actuator_mass
        B = np.vstack([B, np.zeros((1, NU))])
        gf = np.vstack([gf, np.zeros((1, gf.shape[1]))])
        gi = np.vstack([gi, [[0.0]]])
        names = (*names, "d")
        n += 1
    c = np.zeros((1, n))
    c[0, 0] = 1.0
    # Noise inputs as extra held inputs: one exponential gives their exact weights.
    ext = LinearModel(A, np.hstack([B, gf, gi]), c, np.zeros((1, B.shape[1] + gf.shape[1] + 1)))
    phi, g0, g1 = c2d_hold(ext, dt, "zoh")
    gw = g0[:, NU:]
    wq = scipy.linalg.block_diag(np.eye(gf.shape[1]) * noise.process_force**2, [[noise.current_noise**2]])
    Q = gw @ wq @ gw.T
    if disturbance:
        Q[-1, -1] += noise.disturbance_step**2
    model = RuntimeModel(phi, g0[:, :NU], np.zeros((n, NU)), c, np.zeros((1, NU)), float(dt), "zoh", tuple(names))
    return _kalman_design(model, Q, noise.encoder_variance, method="kalman-encoder-disturbance" if disturbance
                          else "kalman-encoder", form=form, dob=None, rfob=None, chain=system, output="x_a")
