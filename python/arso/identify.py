"""Identification of the chain's physical parameters from an actuator-side experiment.

From the encoder position ``x_a[k]`` and the commanded current ``i_a[k]`` (held over each
sample) of a rich excitation, :func:`identify` fits the actuator mass and the chain's masses,
springs and dampers (the force constant stays at its data-sheet value) by matching the
reaction force the data show through a known filter (the runtime's DOB + RFOB, or the
actuator model) with the candidate chain's, seen through the same filter. It refuses
records that do not determine the parameters, and :func:`validate_identification` checks
a fit on held-out data. The method, why it compares like with like, what is identifiable
and how far the standard deviations can be trusted: ``docs/identification.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
import scipy.linalg
import scipy.optimize
import scipy.signal
from numpy.typing import ArrayLike

from ._common import FloatArray
from .models import MassSpringChain

__all__ = [
    "MAX_RELATIVE_STD",
    "PARAMETER_RANGE",
    "IdentificationResult",
    "IdentificationValidation",
    "chain_parameters",
    "with_parameters",
    "reaction_force",
    "predicted_reaction_force",
    "identify",
    "validate_identification",
]

Source = Literal["dob", "actuator"]

_SOURCES = ("dob", "actuator")


# ---------------------------------------------------------------------------------------
# parameter names


def chain_parameters(chain: MassSpringChain) -> dict[str, float]:
    """All physical parameters of a chain by name.

    Names: ``"m_a"`` (actuator mass), ``"k_f"`` (force constant), ``"m1" .. "mN"`` (plant
    masses), ``"k0" .. "k{N-1}"`` and ``"c0" .. "c{N-1}"`` (spring and damper ``j`` joins
    body ``j`` to body ``j+1``, body 0 being the actuator), ``"k_g"``, ``"c_g"`` (last mass to
    ground).

    Parameters
    ----------
    chain : MassSpringChain
        The set-up.

    Returns
    -------
    dict of str to float
        Parameter values in SI units (kg, N/A, N/m, N s/m), in the order above.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    out = {"m_a": chain.actuator_mass, "k_f": chain.force_constant}
    out.update({f"m{j + 1}": m for j, m in enumerate(chain.masses)})
    out.update({f"k{j}": k for j, k in enumerate(chain.stiffness)})
    out.update({f"c{j}": c for j, c in enumerate(chain.damping)})
    out["k_g"] = chain.ground_stiffness
    out["c_g"] = chain.ground_damping
    return out


def with_parameters(chain: MassSpringChain, values: Mapping[str, float]) -> MassSpringChain:
    """A copy of ``chain`` with some parameters replaced.

    Parameters
    ----------
    chain : MassSpringChain
        The set-up to start from.
    values : mapping of str to float
        New values by the names of :func:`chain_parameters`.

    Returns
    -------
    MassSpringChain
        The modified chain (validated by its constructor).

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    ValueError
        If a name is unknown or a value is invalid for the chain.
    """
    known = chain_parameters(chain)
    for name in values:
        if name not in known:
            raise ValueError(f"values: unknown parameter {name!r}; known: {', '.join(known)}")
    n = chain.nmasses
    p = {**known, **{k: float(v) for k, v in values.items()}}
    return replace(
        chain,
        actuator_mass=p["m_a"],
        force_constant=p["k_f"],
        masses=tuple(p[f"m{j + 1}"] for j in range(n)),
        stiffness=tuple(p[f"k{j}"] for j in range(n)),
        damping=tuple(p[f"c{j}"] for j in range(n)),
        ground_stiffness=p["k_g"],
        ground_damping=p["c_g"],
    )


# ---------------------------------------------------------------------------------------
# data checks


def _positive(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be finite and positive, got {value!r}")
    return v


def _signals(x_a: ArrayLike, i_a: ArrayLike) -> tuple[FloatArray, FloatArray]:
    x = np.ascontiguousarray(x_a, dtype=np.float64)
    i = np.ascontiguousarray(i_a, dtype=np.float64)
    if x.ndim != 1 or x.size < 4:
        raise ValueError(f"x_a must be a 1-D array of at least 4 samples, got shape {x.shape}")
    if i.shape != x.shape:
        raise ValueError(f"i_a must have the shape of x_a {x.shape}, got {i.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x_a must be finite")
    if not np.all(np.isfinite(i)):
        raise ValueError("i_a must be finite")
    return x, i


def _check_source(source: str) -> None:
    if source not in _SOURCES:
        raise ValueError(f"source must be 'dob' or 'actuator', got {source!r}")


# ---------------------------------------------------------------------------------------
# the two force signals


def reaction_force(x_a: ArrayLike, i_a: ArrayLike, dt: float, mass: float, force_constant: float, *,
                   source: Source = "dob", bandwidth: float = 628.0, rfob_bandwidth: float = 628.0,
                   order: Literal[2, 3] = 2, mass_error: float = 0.0,
                   force_constant_error: float = 0.0) -> FloatArray:
    """The reaction force seen from actuator data, through a known linear filter.

    Parameters
    ----------
    x_a : array_like, shape (n,)
        Encoder position in m, ``x_a[k]`` read at ``t_k``.
    i_a : array_like, shape (n,)
        Current in A commanded at ``t_k`` and held until ``t_{k+1}``.
    dt : float
        Sample time ``Ts`` in s.
    mass : float
        Actuator mass the filter assumes, kg (the DOB's nominal ``m_n`` for ``"dob"``).
    force_constant : float
        Force constant the filter assumes, N/A.
    source : {"dob", "actuator"}, optional
        ``"dob"`` (default): the runtime's disturbance observer and reaction force
        observer (``arso._core``), as the firmware computes ``f_hat``. ``"actuator"``:
        ``k_f i - m x_a''`` with the second difference of the encoder and the mean current
        over the two intervals, delayed one sample to be causal, then two first-order
        low-passes with the exact pole ``exp(-bandwidth Ts)``.
    bandwidth : float, optional
        DOB bandwidth (``"dob"``) or low-pass bandwidth (``"actuator"``) in rad/s.
        Default 628.
    rfob_bandwidth : float, optional
        RFOB bandwidth in rad/s (``"dob"`` only). Default 628.
    order : {2, 3}, optional
        DOB order (``"dob"`` only). Default 2.
    mass_error : float, optional
        RFOB ``Delta m`` in kg (``"dob"`` only). Default 0.
    force_constant_error : float, optional
        RFOB ``Delta k_f`` in N/A (``"dob"`` only). Default 0.

    Returns
    -------
    ndarray, shape (n,)
        Filtered reaction force in N.

    Raises
    ------
    ValueError
        If the signals are not finite 1-D arrays of equal length, a parameter is not
        positive, or ``source`` is unknown.
    """
    x, i = _signals(x_a, i_a)
    dt = _positive(dt, "dt")
    mass = _positive(mass, "mass")
    force_constant = _positive(force_constant, "force_constant")
    bandwidth = _positive(bandwidth, "bandwidth")
    _check_source(source)
    if source == "dob":
        import arso._core as core

        dob = core.DisturbanceObserver(mass, force_constant, bandwidth, dt, order=order)
        v, d = dob.run(x, i)
        rfob = core.ReactionForceObserver(_positive(rfob_bandwidth, "rfob_bandwidth"), dt, mass_error=mass_error,
                                          force_constant_error=force_constant_error)
        i_prev = np.concatenate([[0.0], i[:-1]])
        return np.asarray(rfob.run(d, v, i_prev), dtype=np.float64)
    # At rest before the record: x[-1] = x[-2] = x[0], no current.
    xp = np.concatenate([[x[0], x[0]], x])
    ip = np.concatenate([[0.0, 0.0], i])
    accel = (xp[2:] - 2.0 * xp[1:-1] + xp[:-2]) / (dt * dt)
    mean_current = 0.5 * (ip[:-2] + ip[1:-1])
    z = force_constant * mean_current - mass * accel
    a = math.exp(-bandwidth * dt)
    b = (1.0 - a) ** 2
    return np.asarray(scipy.signal.lfilter([b], [1.0, -2.0 * a, a * a], z), dtype=np.float64)


# ---------------------------------------------------------------------------------------
# the model side


def _lagrange_taps() -> FloatArray:
    """Coefficients ``L[j, r]`` of the cubic through nodes -1, 0, 1, 2: ``l_j(s) = sum_r L[j, r] s^r``."""
    nodes = np.array([-1.0, 0.0, 1.0, 2.0])
    vander = np.vander(nodes, 4, increasing=True)  # V[i, r] = node_i^r
    # l_j(node_i) = delta_ij  =>  V @ L^T = I.
    return np.asarray(np.linalg.solve(vander, np.eye(4)).T, dtype=np.float64)


_TAPS = _lagrange_taps()


def _plant_integrator_model(chain: MassSpringChain, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact map ``z[k+1] = Phi z[k] + sum_j G[j] x_a[k+j-1]`` of ``z = [x_p, Q, P]``.

    ``Q = int f``, ``P = int Q`` with ``f = C_f x_p + D_f [x_a, v_a]``; the plant is driven by
    the cubic through ``x_a[k-1..k+2]`` on ``[t_k, t_{k+1}]``. Returns ``Phi``, ``G`` (4, nz)
    and the initial state for a plant at rest in equilibrium with ``x_a = 1``.
    """
    pm = chain.plant_model()
    n = pm.nstates
    nz = n + 2
    A = np.zeros((nz, nz))
    A[:n, :n] = pm.A
    A[n, :n] = pm.C[0]
    A[n + 1, n] = 1.0
    B = np.zeros((nz, 2))
    B[:n] = pm.B
    B[n] = pm.D[0]
    # Normalised time s = t / Ts on [0, 1]; input u(s) = sum_r a_r s^r through the chain of
    # integrators e_0' = e_1, ..., e_3' = 0 whose block r answers u = s^r / r!.
    big = np.zeros((nz + 8, nz + 8))
    big[:nz, :nz] = A * dt
    big[:nz, nz:nz + 2] = B * dt
    for r in range(3):
        big[nz + 2 * r:nz + 2 * r + 2, nz + 2 * r + 2:nz + 2 * r + 4] = np.eye(2)
    ex = scipy.linalg.expm(big)
    phi = ex[:nz, :nz]
    H = [math.factorial(r) * ex[:nz, nz + 2 * r:nz + 2 * r + 2] for r in range(4)]  # response to s^r
    G = np.zeros((4, nz))
    for j in range(4):
        for r in range(4):
            dx = _TAPS[j, r]
            dv = (r + 1) * _TAPS[j, r + 1] / dt if r < 3 else 0.0
            G[j] += H[r] @ np.array([dx, dv])
    # Static equilibrium of the plant with the actuator at x_a = 1: K_pp x = -K_pa.
    K = chain.stiffness_matrix()
    pos = scipy.linalg.solve(K[1:, 1:], -K[1:, 0])
    z1 = np.zeros(nz)
    z1[0:n:2] = pos
    return phi, G, z1


def _simulate_taps(phi: FloatArray, G: FloatArray, z0: FloatArray, x: FloatArray) -> FloatArray:
    """States ``z[0..n-1]`` of ``z[k+1] = Phi z[k] + sum_j G[j] x[k+j-1]``."""
    n = x.size
    # Before the record the actuator was at rest at x[0]; one sample past the end by cubic
    # extrapolation (only the last interval uses it, and z[n] is not returned).
    ext = 4.0 * x[-1] - 6.0 * x[-2] + 4.0 * x[-3] - x[-4]
    xp = np.concatenate([[x[0]], x, [ext]])  # xp[k + 1] = x[k]
    nz = phi.shape[0]
    if nz <= 16:
        import arso._core as core

        gamma0 = np.ascontiguousarray(G[:3].T)
        gamma1 = np.zeros((nz, 3))
        gamma1[:, 2] = G[3]
        obs = core.LinearObserver(phi, gamma0, gamma1, np.zeros((1, nz)), np.zeros((1, 3)), np.zeros((nz, 1)),
                                  form="predictor", x0=z0)
        u = np.ascontiguousarray(np.column_stack([xp[0:n], xp[1:n + 1], xp[2:n + 2]]))
        return np.asarray(obs.run(u, np.zeros((n, 1))), dtype=np.float64)
    out = np.zeros((n, nz))
    z = z0.copy()
    for k in range(n):
        out[k] = z
        z = phi @ z + G.T @ xp[k:k + 4]
    return out


def _double_integral(i: FloatArray, dt: float) -> FloatArray:
    """``II[k]``: exact double integral of the held current from ``t_0`` (zero initial rate)."""
    n = i.size
    rate = np.concatenate([[0.0], np.cumsum(i[:-1])]) * dt  # I1[k] = Ts sum_{j<k} i[j]
    inc = dt * rate + 0.5 * dt * dt * i  # II[k+1] - II[k]
    return np.concatenate([[0.0], np.cumsum(inc[:-1])])[:n]


def _model_position(chain: MassSpringChain, x: FloatArray, i: FloatArray, dt: float) -> FloatArray:
    """Encoder trace of the candidate set-up: actuator under the current and the model force."""
    phi, G, z1 = _plant_integrator_model(chain, dt)
    z = _simulate_taps(phi, G, z1 * x[0], x)
    P = z[:, -1]
    m = chain.actuator_mass
    return np.asarray(x[0] + (chain.force_constant / m) * _double_integral(i, dt) - P / m, dtype=np.float64)


def predicted_reaction_force(chain: MassSpringChain, x_a: ArrayLike, i_a: ArrayLike, dt: float, *,
                             source: Source = "dob", mass: float | None = None, force_constant: float | None = None,
                             bandwidth: float = 628.0, rfob_bandwidth: float = 628.0, order: Literal[2, 3] = 2,
                             mass_error: float = 0.0, force_constant_error: float = 0.0) -> FloatArray:
    """The model's reaction force, seen through the same filter as :func:`reaction_force`.

    The plant side of ``chain`` is driven by the measured motion (the cubic through the
    encoder samples and its derivative), its force integrated twice through the actuator
    of ``chain`` together with the recorded current, and the resulting encoder trace is
    filtered exactly as the data are (``docs/identification.md``, "Comparing like with like").

    Parameters
    ----------
    chain : MassSpringChain
        Candidate set-up (its actuator mass and force constant are the true ones of the
        candidate).
    x_a : array_like, shape (n,)
        Measured encoder position in m.
    i_a : array_like, shape (n,)
        Recorded current in A (held over each sample).
    dt : float
        Sample time in s.
    source : {"dob", "actuator"}, optional
        Filter, as in :func:`reaction_force`.
    mass : float, optional
        Actuator mass the filter assumes (default the chain's).
    force_constant : float, optional
        Force constant the filter assumes (default the chain's).
    bandwidth : float, optional
        Filter bandwidth in rad/s (see :func:`reaction_force`).
    rfob_bandwidth : float, optional
        RFOB bandwidth in rad/s.
    order : {2, 3}, optional
        DOB order.
    mass_error : float, optional
        RFOB ``Delta m`` in kg.
    force_constant_error : float, optional
        RFOB ``Delta k_f`` in N/A.

    Returns
    -------
    ndarray, shape (n,)
        Predicted filtered reaction force in N; equal to ``reaction_force(x_a, i_a, ...)``
        with the same filter arguments when ``chain`` is the true set-up.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    ValueError
        If the signals or parameters are invalid.
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    x, i = _signals(x_a, i_a)
    dt = _positive(dt, "dt")
    _check_source(source)
    xm = _model_position(chain, x, i, dt)
    return reaction_force(xm, i, dt, chain.actuator_mass if mass is None else mass,
                          chain.force_constant if force_constant is None else force_constant, source=source,
                          bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order, mass_error=mass_error,
                          force_constant_error=force_constant_error)


def _taps(x: FloatArray) -> FloatArray:
    """Rows ``[x[k-1], x[k], x[k+1], x[k+2]]`` for ``k = 0 .. n-2`` (at rest before ``t_0``; ``x[n]`` extrapolated)."""
    n = x.size
    ext = 4.0 * x[-1] - 6.0 * x[-2] + 4.0 * x[-3] - x[-4]
    xp = np.concatenate([[x[0]], x, [ext]])  # xp[k + 1] = x[k]
    m = n - 1
    return np.column_stack([xp[0:m], xp[1:m + 1], xp[2:m + 2], xp[3:m + 3]])


def _prediction_error_parts(chain: MassSpringChain, x: FloatArray, i: FloatArray, dt: float, gain: float,
                            bandwidth: float, skip: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Parts of the one-step prediction errors (N) of the low-passed tri-kernel force.

    With ``q1[k] = int f``, ``q2[k] = int (t_{k+1} - t) f`` over interval ``k`` (linear in
    ``x_p[k]`` and the taps of the interval), the measurement
    ``Y[k] = k_f (i[k] + i[k+1])/2 - m_a (x[k+2] - 2 x[k+1] + x[k])/Ts^2`` equals
    ``(q2[k+1] + Ts q1[k] - q2[k]) / Ts^2 = C x_p[k] + d[k]`` exactly. ``Y`` is low-passed
    by two first-order sections with pole ``exp(-bandwidth Ts)`` (its noise is mostly near
    Nyquist) and the steady-state Kalman predictor of the chain's plant side carries the
    same two filter states. The predictor is linear in ``Y`` and its gain does not depend
    on ``m_a`` or ``k_f``, so the errors are ``k_f e_i - m_a e_x + e_t``; returns
    ``(e_i, e_x, e_t)`` (the chain's own ``m_a``, ``k_f`` are not used).
    """
    phi, G, z1 = _plant_integrator_model(chain, dt)
    nz = phi.shape[0]
    n = nz - 2
    Pp, Gp = phi[:n, :n], G[:, :n]
    psi1, psi2 = phi[n, :n], phi[n + 1, :n]
    l1, l2 = G[:, n], G[:, n + 1]
    C = (psi2 @ Pp + dt * psi1 - psi2) / dt**2
    T = _taps(x)  # T[k]: taps of interval k
    N = x.size - 2
    ks = np.arange(N)
    d = T[ks] @ ((Gp @ psi2 + dt * l1 - l2) / dt**2) + T[ks + 1] @ (l2 / dt**2)
    a = math.exp(-bandwidth * dt)
    b = 1.0 - a
    lpf = ([b * b], [1.0, -2.0 * a, a * a])
    y_i = scipy.signal.lfilter(*lpf, 0.5 * (i[ks] + i[ks + 1]))
    y_x = scipy.signal.lfilter(*lpf, (x[ks + 2] - 2.0 * x[ks + 1] + x[ks]) / dt**2)
    # State s[k] = [x_p[k], y1[k-1], y2[k-1]] of plant and the two sections; output y2[k].
    na = n + 2
    Pa = np.zeros((na, na))
    Pa[:n, :n] = Pp
    Pa[n, :n] = b * C
    Pa[n, n] = a
    Pa[n + 1, :n] = b * b * C
    Pa[n + 1, n] = b * a
    Pa[n + 1, n + 1] = a
    Ca = np.concatenate([b * b * C, [b * a, a]])
    # Process noise: a force of standard deviation `gain` (N, relative to a 1 N measurement
    # noise) on every plant mass, held over the sample; the filters are exact.
    Gw = np.zeros((na, chain.nmasses))
    for j, mj in enumerate(chain.masses):
        Gw[2 * j + 1, j] = dt / mj
    Q = gain**2 * (Gw @ Gw.T)
    Pc = scipy.linalg.solve_discrete_are(Pa.T, Ca.reshape(na, 1), Q, np.eye(1))
    K = Pa @ Pc @ Ca / (Ca @ Pc @ Ca + 1.0)
    # s[k+1] = (Pa - K Ca) s[k] + drive[k] + K innov[k], innov = Yf - b^2 d; run mode by mode
    # for three right-hand sides: Yf = LPF(mean current), Yf = LPF(second difference), and
    # the taps and initial state with Yf = 0.
    lam, V = np.linalg.eig(Pa - np.outer(K, Ca))
    Vi = np.linalg.inv(V)
    drive = np.zeros((N, na))
    drive[:, :n] = T[ks] @ Gp
    drive[:, n] = b * d
    drive[:, n + 1] = b * b * d
    innov = np.column_stack([y_i, y_x, -b * b * d])
    # Modal right-hand sides, shape (N, na, 3): matmul per column (einsum was the hot spot).
    w = np.stack([np.outer(innov[:, 0], K) @ Vi.T, np.outer(innov[:, 1], K) @ Vi.T,
                  (drive + np.outer(innov[:, 2], K)) @ Vi.T], axis=2)
    s0 = np.zeros(na)
    s0[:n] = z1[:n] * x[0]
    z0 = Vi @ s0
    zhat = np.empty((N, na, 3), dtype=np.complex128)
    for j in range(na):
        zi = np.array([[0.0, 0.0, z0[j]]], dtype=np.complex128)
        zhat[:, j, :] = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[j]], w[:, j, :], axis=0, zi=zi)[0]
    # Output Ca s = (Ca V) z, summed over the modes.
    e = innov - np.real(np.tensordot(zhat, Ca @ V, axes=([1], [0])))
    e = e[skip:]
    return (np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1]), np.ascontiguousarray(e[:, 2]))


# ---------------------------------------------------------------------------------------
# the fit


@dataclass(frozen=True, eq=False)
class IdentificationValidation:
    """Prediction of the reaction force on a window of a record, by an identified chain.

    Returned by :func:`validate_identification`, and by :func:`identify` (as
    ``IdentificationResult.validation``) for the held-out part of the record.

    Parameters
    ----------
    t : ndarray, shape (m,)
        Sample instants of the window, s from the start of the record.
    measured : ndarray, shape (m,)
        Reaction force seen in the data through the filter (:func:`reaction_force`), N.
    predicted : ndarray, shape (m,)
        The chain's reaction force through the same filter
        (:func:`predicted_reaction_force`), N.
    start : int
        First sample of the window in the record.
    error_rms : float
        RMS of ``measured - predicted``, N.
    error_max : float
        Largest ``|measured - predicted|``, N.
    error_percent : float
        ``error_rms`` in % of the RMS of ``measured``.
    """

    t: FloatArray
    measured: FloatArray
    predicted: FloatArray
    start: int
    error_rms: float
    error_max: float
    error_percent: float

    @property
    def error(self) -> FloatArray:
        """``measured - predicted`` in N, the residual to plot."""
        return np.asarray(self.measured - self.predicted, dtype=np.float64)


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


def _check_excited(x: FloatArray, i: FloatArray) -> None:
    if not np.any(i) or np.ptp(x) == 0.0:
        what = "the current i_a is zero throughout" if not np.any(i) else "the encoder x_a never moves"
        raise ValueError(f"x_a, i_a: the record does not excite the set-up ({what}); record an excitation "
                         "that moves the actuator through the chain's resonances (for example a chirp, "
                         "as `arso excite` writes)")


def _fraction(value: float, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v < 1.0):
        raise ValueError(f"{name} must be a fraction of the record in [0, 1), got {value!r}")
    return v


def _prediction_stage(initial: MassSpringChain, names: tuple[str, ...], x: FloatArray, i: FloatArray, dt: float,
                      gain: float, bandwidth: float, skip: int, max_nfev: int | None) -> tuple[FloatArray, str]:
    """Prediction-error fit of the plant parameters, the actuator parameter (if free) eliminated linearly."""
    actuator = [n for n in names if n in _ACTUATOR]
    plant = tuple(n for n in names if n not in _ACTUATOR)
    values0 = chain_parameters(initial)

    def solve(theta: FloatArray) -> tuple[FloatArray, float, float]:
        chain = with_parameters(initial, dict(zip(plant, np.exp(theta))))
        e_i, e_x, e_t = _prediction_error_parts(chain, x, i, dt, gain, bandwidth, skip)
        m, kf = initial.actuator_mass, initial.force_constant
        # e = kf e_i - m e_x + e_t; a free actuator parameter by linear least squares (kept
        # positive: a non-positive solution means the plant guess is far off, keep the start).
        if actuator == ["m_a"]:
            den = float(e_x @ e_x)
            sol = float(e_x @ (kf * e_i + e_t)) / den if den > 0.0 else m
            m = sol if sol > 0.0 else m
        elif actuator == ["k_f"]:
            den = float(e_i @ e_i)
            sol = float(e_i @ (m * e_x - e_t)) / den if den > 0.0 else kf
            kf = sol if sol > 0.0 else kf
        return np.asarray(kf * e_i - m * e_x + e_t, dtype=np.float64), m, kf

    theta0 = np.log(np.array([values0[n] for n in plant]))
    res = scipy.optimize.least_squares(lambda th: solve(th)[0], theta0, xtol=1e-8, x_scale=1.0, method="trf",
                                       bounds=_log_bounds(theta0), max_nfev=None if max_nfev is None else int(max_nfev))
    _, m, kf = solve(np.asarray(res.x, dtype=np.float64))
    found = {**dict(zip(plant, np.exp(res.x))), "m_a": m, "k_f": kf}
    start = np.log(np.array([found[n] for n in names]))
    return start, f"prediction-error stage: {res.message} ({res.nfev} evaluations); output-error stage: "


def validate_identification(chain: MassSpringChain, x_a: ArrayLike, i_a: ArrayLike, dt: float, *, start: int = 0,
                            source: Source = "dob", mass: float | None = None, force_constant: float | None = None,
                            bandwidth: float = 628.0, rfob_bandwidth: float = 628.0,
                            order: Literal[2, 3] = 2) -> IdentificationValidation:
    """How well a chain predicts the reaction force of a record, from sample ``start`` on.

    The model is driven by the whole record (it starts at rest at sample 0, as in
    :func:`identify`), and its reaction force is compared with the data's through the same
    filter (:func:`predicted_reaction_force`, :func:`reaction_force`) on samples
    ``start ..`` only. Use it on data the chain was not fitted to: the end of the record
    that ``identify(..., holdout=...)`` left out, or another experiment.

    Parameters
    ----------
    chain : MassSpringChain
        Identified set-up.
    x_a : array_like, shape (n,)
        Encoder position in m, ``x_a[k]`` read at ``t_k``.
    i_a : array_like, shape (n,)
        Current in A commanded at ``t_k`` and held until ``t_{k+1}``.
    dt : float
        Sample time in s.
    start : int, optional
        First sample of the compared window. Default 0 (the whole record).
    source : {"dob", "actuator"}, optional
        Force filter (see :func:`reaction_force`). Default ``"dob"``.
    mass : float, optional
        Actuator mass the filter assumes, kg (default ``chain.actuator_mass``).
    force_constant : float, optional
        Force constant the filter assumes, N/A (default ``chain.force_constant``).
    bandwidth : float, optional
        DOB / low-pass bandwidth in rad/s. Default 628.
    rfob_bandwidth : float, optional
        RFOB bandwidth in rad/s (``"dob"``). Default 628.
    order : {2, 3}, optional
        DOB order (``"dob"``). Default 2.

    Returns
    -------
    IdentificationValidation
        Measured and predicted force on the window, the error in N and in % of the
        measured force's RMS.

    Raises
    ------
    TypeError
        If ``chain`` is not a :class:`~arso.models.MassSpringChain`.
    ValueError
        If the signals are invalid or ``start`` leaves fewer than 2 samples.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> from arso.simulate import Scenario, chirp, simulate_plant
    >>> chain = MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0, 250.0], [0.1, 0.08])
    >>> rec = simulate_plant(chain, Scenario(reference=chirp(0.002, 0.5, 60.0, 1.0), duration=1.0))
    >>> v = validate_identification(chain, rec.x_encoder, rec.i_command, 1e-3, start=750)
    >>> v.measured.shape, bool(v.error_rms < 0.01)  # N: encoder quantisation, nothing else
    ((250,), True)
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    x, i = _signals(x_a, i_a)
    dt = _positive(dt, "dt")
    start = int(start)
    if not 0 <= start <= x.size - 2:
        raise ValueError(f"start must be a sample index leaving at least 2 samples of {x.size}, got {start}")
    f_mass = chain.actuator_mass if mass is None else _positive(mass, "mass")
    f_kf = chain.force_constant if force_constant is None else _positive(force_constant, "force_constant")
    measured = reaction_force(x, i, dt, f_mass, f_kf, source=source, bandwidth=bandwidth,
                              rfob_bandwidth=rfob_bandwidth, order=order)[start:]
    predicted = predicted_reaction_force(chain, x, i, dt, mass=f_mass, force_constant=f_kf, source=source,
                                         bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order)[start:]
    err = measured - predicted
    rms = float(np.sqrt(np.mean(err * err)))
    scale = float(np.sqrt(np.mean(measured * measured)))
    return IdentificationValidation(
        t=np.arange(start, x.size, dtype=np.float64) * dt, measured=measured, predicted=predicted, start=start, error_rms=rms,
        error_max=float(np.max(np.abs(err))), error_percent=100.0 * rms / scale if scale > 0.0 else math.inf,
    )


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
        everything, no validation); the ``arso identify`` command uses 0.25.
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
    ValueError
        If the signals are invalid or do not excite the set-up (constant encoder, zero
        current, or a fitted parameter left undetermined: see ``max_relative_std``),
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
    from threadpoolctl import threadpool_limits

    # The fit's matrices have tens of rows: BLAS threads cost more than they gain (on the
    # loaded 2-core development machine, 27 s with OpenBLAS's threads against 2.3 s without).
    with threadpool_limits(limits=1, user_api="blas"):
        return _identify(x_a, i_a, dt, initial, free=free, source=source, mass=mass, force_constant=force_constant,
                         bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order, skip=skip, holdout=holdout,
                         max_relative_std=max_relative_std, prediction_gain=prediction_gain, xtol=xtol,
                         max_nfev=max_nfev, **least_squares_options)


def _identify(x_a: ArrayLike, i_a: ArrayLike, dt: float, initial: MassSpringChain, *,
             free: Sequence[str] | None = None, source: Source = "dob", mass: float | None = None,
             force_constant: float | None = None, bandwidth: float = 628.0, rfob_bandwidth: float = 628.0,
             order: Literal[2, 3] = 2, skip: int = 0, holdout: float = 0.0,
             max_relative_std: float | None = MAX_RELATIVE_STD, prediction_gain: float | None = 1.0,
             xtol: float = 1e-10, max_nfev: int | None = None, **least_squares_options: Any) -> IdentificationResult:
    if not isinstance(initial, MassSpringChain):
        raise TypeError(f"initial must be a MassSpringChain, got {type(initial).__name__}")
    x, i = _signals(x_a, i_a)
    dt = _positive(dt, "dt")
    _check_source(source)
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
        max_relative_std = _positive(max_relative_std, "max_relative_std")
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
    f_mass = initial.actuator_mass if mass is None else _positive(mass, "mass")
    f_kf = initial.force_constant if force_constant is None else _positive(force_constant, "force_constant")
    data = reaction_force(x, i, dt, f_mass, f_kf, source=source, bandwidth=bandwidth,
                          rfob_bandwidth=rfob_bandwidth, order=order)[skip:]
    theta0 = np.log(np.array([values0[n] for n in names]))
    start = theta0
    stage_note = ""
    if prediction_gain is not None and any(n not in _ACTUATOR for n in names):
        gain = _positive(prediction_gain, "prediction_gain")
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
        validation = validate_identification(chain, x_all, i_all, dt, start=n_fit, source=source, mass=f_mass,
                                             force_constant=f_kf, bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth,
                                             order=order)
    return IdentificationResult(
        chain=chain, names=names, params=params, std=params * std_log, correlation=corr,
        residual_rms=float(np.sqrt(np.mean(r * r))), success=bool(res.success), message=stage_note + str(res.message),
        nfev=int(res.nfev), singular_values=np.asarray(s, dtype=np.float64), source=source, initial=np.exp(theta0),
        validation=validation,
    )
