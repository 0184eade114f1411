"""The reaction force of an actuator-side record through a known filter (:func:`reaction_force`), and a
candidate chain's through the same filter (:func:`predicted_reaction_force`); the record's argument checks."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._common import FloatArray, positive_number
from .models import MassSpringChain

__all__ = ["reaction_force", "predicted_reaction_force"]

Source = Literal["dob", "actuator"]

_SOURCES = ("dob", "actuator")


# ---------------------------------------------------------------------------------------
# data checks


def check_signals(x_a: ArrayLike, i_a: ArrayLike) -> tuple[FloatArray, FloatArray]:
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


def check_experiment(chain: object, name: str, x_a: ArrayLike, i_a: ArrayLike,
                     dt: float) -> tuple[FloatArray, FloatArray, float]:
    """The checks every fit to a record starts with: ``chain`` (named ``name``) a chain, the
    signals (:func:`check_signals`) and a positive ``dt``."""
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"{name} must be a MassSpringChain, got {type(chain).__name__}")
    x, i = check_signals(x_a, i_a)
    return x, i, positive_number(dt, "dt")


def check_source(source: str) -> None:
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
    x, i = check_signals(x_a, i_a)
    dt = positive_number(dt, "dt")
    mass = positive_number(mass, "mass")
    force_constant = positive_number(force_constant, "force_constant")
    bandwidth = positive_number(bandwidth, "bandwidth")
    check_source(source)
    if source == "dob":
        import arso._core as core

        dob = core.DisturbanceObserver(mass, force_constant, bandwidth, dt, order=order)
        v, d = dob.run(x, i)
        rfob = core.ReactionForceObserver(positive_number(rfob_bandwidth, "rfob_bandwidth"), dt, mass_error=mass_error,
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
    import scipy.signal  # lazily: it imports scipy.stats, about 1 s of every start-up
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


def plant_integrator_model(chain: MassSpringChain, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact map ``z[k+1] = Phi z[k] + sum_j G[j] x_a[k+j-1]`` of ``z = [x_p, Q, P]``.

    ``Q = int f``, ``P = int Q`` with ``f = C_f x_p + D_f [x_a, v_a]``; the plant is driven by
    the cubic through ``x_a[k-1..k+2]`` on ``[t_k, t_{k+1}]``. Returns ``Phi``, ``G`` (4, nz)
    and the initial state for a plant at rest in equilibrium with ``x_a = 1``.
    """
    phi, G = integrator_maps(scipy.linalg.expm(integrator_exponent(chain, dt)), dt)
    return phi, G, equilibrium_state(chain.stiffness_matrix())


def integrator_exponent(chain: MassSpringChain, dt: float) -> FloatArray:
    """The matrix whose exponential holds :func:`plant_integrator_model`'s ``Phi`` and ``G``.

    Its entries are affine in each spring and damper and in each inverse mass.
    """
    pm = chain.plant_model()
    big = integrator_exponent_part(pm.A, pm.B, pm.C[0], pm.D[0], dt)
    n = pm.nstates
    nz = n + 2
    big[n + 1, n] = dt
    # Normalised time s = t / Ts on [0, 1]; input u(s) = sum_r a_r s^r through the chain of
    # integrators e_0' = e_1, ..., e_3' = 0 whose block r answers u = s^r / r!.
    for r in range(3):
        big[nz + 2 * r:nz + 2 * r + 2, nz + 2 * r + 2:nz + 2 * r + 4] = np.eye(2)
    return big


def integrator_exponent_part(A: FloatArray, B: FloatArray, C: FloatArray, D: FloatArray, dt: float) -> FloatArray:
    """The part of :func:`integrator_exponent` that holds the plant model ``A, B, C, D``
    (``C``, ``D`` the force row); linear in them, so their derivatives give its derivative."""
    n = A.shape[0]
    nz = n + 2
    big = np.zeros((nz + 8, nz + 8))
    big[:n, :n] = A * dt
    big[n, :n] = C * dt
    big[:n, nz:nz + 2] = B * dt
    big[n, nz:nz + 2] = D * dt
    return big


def integrator_maps(ex: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """``Phi`` and ``G`` from the exponential of :func:`integrator_exponent` (linear in it,
    so a derivative of the exponential gives theirs); ``ex`` may be a stack (..., m, m)."""
    nz = ex.shape[-1] - 8
    phi = ex[..., :nz, :nz]
    H = [math.factorial(r) * ex[..., :nz, nz + 2 * r:nz + 2 * r + 2] for r in range(4)]  # response to s^r
    G = np.zeros((*ex.shape[:-2], 4, nz))
    for j in range(4):
        for r in range(4):
            dx = _TAPS[j, r]
            dv = (r + 1) * _TAPS[j, r + 1] / dt if r < 3 else 0.0
            G[..., j, :] += H[r] @ np.array([dx, dv])
    return phi, G


def equilibrium_state(stiffness: FloatArray) -> FloatArray:
    """``z`` of a plant at rest in equilibrium with the actuator at ``x_a = 1``, from the full
    stiffness matrix: ``K_pp x = -K_pa``."""
    pos = scipy.linalg.solve(stiffness[1:, 1:], -stiffness[1:, 0])
    z1 = np.zeros(2 * pos.size + 2)
    z1[0:2 * pos.size:2] = pos
    return z1


def padded_encoder(x: FloatArray) -> FloatArray:
    """``xp`` with ``xp[k + 1] = x[k]``: at rest at ``x[0]`` before the record, and one sample
    past its end by cubic extrapolation (only the last interval uses it)."""
    ext = 4.0 * x[-1] - 6.0 * x[-2] + 4.0 * x[-3] - x[-4]
    return np.concatenate([[x[0]], x, [ext]])


def _simulate_taps(phi: FloatArray, G: FloatArray, z0: FloatArray, x: FloatArray) -> FloatArray:
    """States ``z[0..n-1]`` of ``z[k+1] = Phi z[k] + sum_j G[j] x[k+j-1]``."""
    n = x.size
    xp = padded_encoder(x)  # z[n] is not returned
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
    phi, G, z1 = plant_integrator_model(chain, dt)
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
    x, i, dt = check_experiment(chain, "chain", x_a, i_a, dt)
    check_source(source)
    xm = _model_position(chain, x, i, dt)
    return reaction_force(xm, i, dt, chain.actuator_mass if mass is None else mass,
                          chain.force_constant if force_constant is None else force_constant, source=source,
                          bandwidth=bandwidth, rfob_bandwidth=rfob_bandwidth, order=order, mass_error=mass_error,
                          force_constant_error=force_constant_error)
