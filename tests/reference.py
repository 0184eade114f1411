"""Independent NumPy reference of the arso runtime contract.

Every function here implements one block of ``docs/runtime.md`` literally, in float64,
with an explicit per-sample loop, so that the Rust runtime in ``src/`` can be checked
against it through the golden vectors written by ``tests/data/make_golden.py``.

Independence: this module was written from ``docs/runtime.md`` only, never from the Rust
code. The disturbance-observer gains are *not* copied from the closed forms of the
document: the discrete model comes from the matrix exponential of the continuous model,
the predictor gain from Ackermann's formula, the filter gain from ``Lc = Phi^-1 L`` and the
second-order output gains ``beta``, ``gamma`` from a numerical solve of the steady-state
error for a unit constant disturbance. ``tests/test_reference.py`` then checks that these
agree with the closed forms printed in the document.

Timing (the contract of every ``step``): at sample ``k`` the caller passes ``x_a[k]`` (read
at ``t_k``) and ``i_a[k]`` (commanded at ``t_k``, held until ``t_{k+1}``). Each block keeps
``i_prev = i_a[k-1]`` itself (``0`` before the first sample). The batch functions below take
the whole ``i_a`` sequence and form ``i_prev`` internally, except :func:`run_rfob`, which
takes the already shifted ``i_prev`` sequence (see :func:`previous_current`).

This module must not import ``arso``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Mapping

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Form = Literal["predictor", "current"]

__all__ = [
    "DobGains",
    "ackermann_observer_gain",
    "discrete_pole",
    "dob_gains",
    "friction",
    "previous_current",
    "rfob_coefficients",
    "run_dob",
    "run_estimator",
    "run_observer",
    "run_rfob",
]


# --------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------


def discrete_pole(bandwidth: float, sample_time: float) -> float:
    """Discrete pole of a continuous bandwidth.

    Parameters
    ----------
    bandwidth : float
        Bandwidth ``g`` in rad/s.
    sample_time : float
        Sample time ``Ts`` in s.

    Returns
    -------
    float
        ``p = exp(-g Ts)``.
    """
    return float(np.exp(-bandwidth * sample_time))


def previous_current(i_a: ArrayLike) -> FloatArray:
    """Shift a current sequence by one sample: ``i_prev[k] = i_a[k-1]``, ``i_prev[0] = 0``.

    Parameters
    ----------
    i_a : array_like, shape (n,)
        Current commanded at each sample instant.

    Returns
    -------
    ndarray, shape (n,)
        Current applied during the interval that ends at each sample instant.
    """
    i_a = np.asarray(i_a, dtype=np.float64)
    out = np.zeros_like(i_a)
    out[1:] = i_a[:-1]
    return out


def ackermann_observer_gain(phi: ArrayLike, c: ArrayLike, poles: ArrayLike) -> FloatArray:
    """Predictor gain ``L`` of a single-output system by Ackermann's formula.

    The gain places the eigenvalues of ``phi - L c`` at ``poles``:
    ``L = alpha(phi) O^{-1} e_n`` with ``alpha`` the desired characteristic polynomial and
    ``O = [c; c phi; ...; c phi^{n-1}]`` the observability matrix.

    Parameters
    ----------
    phi : array_like, shape (n, n)
        Transition matrix.
    c : array_like, shape (n,)
        Output row.
    poles : array_like, shape (n,)
        Desired poles (repeated poles allowed).

    Returns
    -------
    ndarray, shape (n,)
        Predictor gain ``L``.
    """
    phi = np.asarray(phi, dtype=np.float64)
    c = np.asarray(c, dtype=np.float64).reshape(-1)
    n = phi.shape[0]
    coeffs = np.real(np.poly(np.asarray(poles)))  # [1, a_1, ..., a_n]
    alpha = np.zeros((n, n))
    for power, coeff in zip(range(n, -1, -1), coeffs):
        alpha += coeff * np.linalg.matrix_power(phi, power)
    obs = np.vstack([c @ np.linalg.matrix_power(phi, i) for i in range(n)])
    e_n = np.zeros(n)
    e_n[-1] = 1.0
    return np.asarray(alpha @ np.linalg.solve(obs, e_n), dtype=np.float64)


def _zoh(a: FloatArray, b: FloatArray, sample_time: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order-hold discretisation through the exponential of ``[[A, B], [0, 0]]``."""
    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = scipy.linalg.expm(aug * sample_time)
    return e[:n, :n], e[:n, n:]


# --------------------------------------------------------------------------------------
# disturbance observer
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class DobGains:
    """Discrete model and gains of the disturbance observer.

    Attributes
    ----------
    order : int
        2 (state ``[x, v]``) or 3 (state ``[x, v, d]``).
    pole : float
        Discrete pole ``p = exp(-g Ts)`` (all observer poles are placed there).
    phi : ndarray, shape (order, order)
        Transition matrix of the nominal actuator ``m_n x'' = k_fn i - d``.
    gamma_input : ndarray, shape (order,)
        Input vector of the held current.
    c : ndarray, shape (order,)
        Measurement row ``[1, 0, ...]``.
    predictor_gain : ndarray, shape (order,)
        ``L``, placing all eigenvalues of ``phi - L c`` at ``pole``.
    filter_gain : ndarray, shape (order,)
        ``Lc = phi^{-1} L`` (the gain applied to the innovation).
    beta : float or None
        Second order only: ``d_hat = beta e``.
    gamma : float or None
        Second order only: ``v_hat = s[1] + gamma e``.
    """

    order: int
    pole: float
    phi: FloatArray
    gamma_input: FloatArray
    c: FloatArray
    predictor_gain: FloatArray
    filter_gain: FloatArray
    beta: float | None
    gamma: float | None


def dob_gains(
    mass: float, force_constant: float, bandwidth: float, sample_time: float, order: int
) -> DobGains:
    """Compute the disturbance-observer model and gains independently of the closed forms.

    Parameters
    ----------
    mass : float
        Nominal actuator mass ``m_n`` (kg).
    force_constant : float
        Nominal force constant ``k_fn`` (N/A).
    bandwidth : float
        Bandwidth ``g`` (rad/s); all poles go to ``exp(-g Ts)``.
    sample_time : float
        ``Ts`` (s).
    order : int
        2 or 3.

    Returns
    -------
    DobGains
        Model and gains.

    Notes
    -----
    * ``phi``, ``gamma_input`` are the zero-order-hold discretisation (matrix exponential) of
      ``x' = v``, ``v' = (k_fn i - d)/m_n`` (and ``d' = 0`` for the third order).
    * ``L`` by Ackermann's formula with ``np.poly`` of the repeated pole, ``Lc = phi^{-1} L``.
    * Second order: with a constant disturbance ``d`` the true sampled state obeys
      ``x[k] = phi x[k-1] + Gamma i[k-1] + Gamma_d d``, so the prior error
      ``eps^-`` and posterior error ``eps = (I - Lc c) eps^-`` satisfy, in steady state,
      ``(I - phi (I - Lc c)) eps^- = Gamma_d d``. Solving this for ``d = 1`` gives the
      innovation ``e = c eps^-`` and the posterior velocity error ``eps[1]``; then
      ``beta = d / e`` and ``gamma = eps[1] / e`` make ``d_hat = d`` and
      ``v_hat = s[1] + gamma e = v`` in steady state.
    """
    if order not in (2, 3):
        raise ValueError("order must be 2 or 3")
    if mass <= 0 or sample_time <= 0 or bandwidth <= 0:
        raise ValueError("mass, sample_time and bandwidth must be positive")
    m, kf, ts = float(mass), float(force_constant), float(sample_time)
    # continuous model; columns of b: [current, disturbance]
    a = np.zeros((order, order))
    a[0, 1] = 1.0
    b = np.zeros((order, 2))
    b[1, 0] = kf / m
    b[1, 1] = -1.0 / m
    if order == 3:
        a[1, 2] = -1.0 / m  # the disturbance is a state
        b[1, 1] = 0.0
    phi, gam = _zoh(a, b, ts)
    gamma_input = gam[:, 0]
    gamma_dist = gam[:, 1]
    c = np.zeros(order)
    c[0] = 1.0

    p = discrete_pole(bandwidth, ts)
    l_pred = ackermann_observer_gain(phi, c, [p] * order)
    l_filt = np.asarray(np.linalg.solve(phi, l_pred), dtype=np.float64)

    beta: float | None = None
    gamma: float | None = None
    if order == 2:
        i_lc = np.eye(order) - np.outer(l_filt, c)
        eps_prior = np.linalg.solve(np.eye(order) - phi @ i_lc, gamma_dist * 1.0)
        e = float(c @ eps_prior)
        eps_post = i_lc @ eps_prior
        beta = 1.0 / e
        gamma = float(eps_post[1]) / e
    return DobGains(order, p, phi, gamma_input, c, l_pred, l_filt, beta, gamma)


def run_dob(
    x_a: ArrayLike,
    i_a: ArrayLike,
    mass: float,
    force_constant: float,
    bandwidth: float,
    sample_time: float,
    order: int,
) -> tuple[FloatArray, FloatArray]:
    """Run the disturbance observer over a record.

    Parameters
    ----------
    x_a : array_like, shape (n,)
        Encoder position at each sample instant.
    i_a : array_like, shape (n,)
        Current commanded at each sample instant (held until the next one). The observer
        uses ``i_prev = i_a[k-1]`` at sample ``k``.
    mass, force_constant, bandwidth, sample_time, order
        See :func:`dob_gains`.

    Returns
    -------
    v_hat : ndarray, shape (n,)
        Velocity estimate at each sample.
    d_hat : ndarray, shape (n,)
        Disturbance estimate at each sample.

    Notes
    -----
    First sample: ``s = [x_a[0], 0(, 0)]`` and the outputs are ``0``. Afterwards::

        s- = Phi s + Gamma i_prev;  e = x_a[k] - s-[0];  s = s- + Lc e
        order 2: d_hat = beta e,  v_hat = s[1] + gamma e   (gamma e is output only)
        order 3: v_hat = s[1],    d_hat = s[2]
    """
    x_a = np.asarray(x_a, dtype=np.float64)
    i_a = np.asarray(i_a, dtype=np.float64)
    if x_a.shape != i_a.shape or x_a.ndim != 1:
        raise ValueError("x_a and i_a must be 1-D of equal length")
    gains = dob_gains(mass, force_constant, bandwidth, sample_time, order)
    n = x_a.shape[0]
    v_hat = np.zeros(n)
    d_hat = np.zeros(n)
    s = np.zeros(order)
    i_prev = 0.0
    for k in range(n):
        if k == 0:
            s = np.zeros(order)
            s[0] = x_a[0]
            v_hat[k] = 0.0
            d_hat[k] = 0.0
        else:
            s_prior = gains.phi @ s + gains.gamma_input * i_prev
            e = x_a[k] - s_prior[0]
            s = s_prior + gains.filter_gain * e
            if order == 2:
                assert gains.beta is not None and gains.gamma is not None
                d_hat[k] = gains.beta * e
                v_hat[k] = s[1] + gains.gamma * e
            else:
                v_hat[k] = s[1]
                d_hat[k] = s[2]
        i_prev = float(i_a[k])
    return v_hat, d_hat


# --------------------------------------------------------------------------------------
# reaction force observer
# --------------------------------------------------------------------------------------


def friction(v: float, viscous: float, coulomb: float, smoothing_velocity: float) -> float:
    """Friction model ``b v + F_c sat(v / v_eps)``.

    Parameters
    ----------
    v : float
        Velocity.
    viscous : float
        Viscous coefficient ``b`` (N s/m).
    coulomb : float
        Coulomb level ``F_c`` (N).
    smoothing_velocity : float
        ``v_eps >= 0``; ``0`` gives the sign function with ``sign(0) = 0``.

    Returns
    -------
    float
        Friction force.
    """
    if smoothing_velocity < 0:
        raise ValueError("smoothing_velocity must be >= 0")
    if smoothing_velocity == 0.0:
        s = float(np.sign(v))
    else:
        s = float(np.clip(v / smoothing_velocity, -1.0, 1.0))
    return viscous * v + coulomb * s


def rfob_coefficients(bandwidth: float, sample_time: float) -> tuple[float, float]:
    """Low-pass pole and pseudo-derivative gain of the reaction force observer.

    Parameters
    ----------
    bandwidth : float
        ``g_r`` (rad/s).
    sample_time : float
        ``Ts`` (s).

    Returns
    -------
    a : float
        ``exp(-g_r Ts)``.
    G : float
        ``(1 - a) / (a Ts)``.
    """
    a = discrete_pole(bandwidth, sample_time)
    return a, (1.0 - a) / (a * sample_time)


def run_rfob(
    d: ArrayLike,
    v: ArrayLike,
    i_prev: ArrayLike,
    delta_mass: float,
    delta_force_constant: float,
    viscous: float,
    coulomb: float,
    smoothing_velocity: float,
    bandwidth: float,
    sample_time: float,
) -> FloatArray:
    """Run the reaction force observer (eq. 10 of the paper, discrete form of the contract).

    Parameters
    ----------
    d : array_like, shape (n,)
        Disturbance estimate ``d_hat[k]``.
    v : array_like, shape (n,)
        Velocity estimate ``v_hat[k]``.
    i_prev : array_like, shape (n,)
        Current applied during the interval ending at sample ``k``, ``i_a[k-1]``
        (``0`` at ``k = 0``); see :func:`previous_current`.
    delta_mass : float
        ``Delta m = m - m_n`` (kg).
    delta_force_constant : float
        ``Delta k_f = k_f - k_fn`` (N/A).
    viscous, coulomb, smoothing_velocity : float
        Friction model, see :func:`friction`.
    bandwidth : float
        ``g_r`` (rad/s).
    sample_time : float
        ``Ts`` (s).

    Returns
    -------
    ndarray, shape (n,)
        ``f_hat[k]``.

    Notes
    -----
    ::

        w[k] = d[k] + dkf i_prev[k] - friction(v[k]) + G dm v[k]
        y[k] = a y[k-1] + (1 - a) w[k],  y[-1] = 0
        f[k] = y[k] - G dm v[k]
    """
    d = np.asarray(d, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    i_prev = np.asarray(i_prev, dtype=np.float64)
    if not (d.shape == v.shape == i_prev.shape) or d.ndim != 1:
        raise ValueError("d, v, i_prev must be 1-D of equal length")
    a, g = rfob_coefficients(bandwidth, sample_time)
    n = d.shape[0]
    f = np.zeros(n)
    y = 0.0
    for k in range(n):
        w = (
            d[k]
            + delta_force_constant * i_prev[k]
            - friction(float(v[k]), viscous, coulomb, smoothing_velocity)
            + g * delta_mass * v[k]
        )
        y = a * y + (1.0 - a) * w
        f[k] = y - g * delta_mass * v[k]
    return f


# --------------------------------------------------------------------------------------
# generic linear observer
# --------------------------------------------------------------------------------------


def run_observer(
    u: ArrayLike,
    y: ArrayLike,
    phi: ArrayLike,
    gamma0: ArrayLike,
    gamma1: ArrayLike,
    c: ArrayLike,
    d: ArrayLike,
    k: ArrayLike,
    form: Form,
    x0: ArrayLike,
) -> FloatArray:
    """Run the linear observer ``x[k+1] = Phi x + G0 u[k] + G1 u[k+1] + K (y - C x - D u)``.

    Parameters
    ----------
    u : array_like, shape (n, nu)
        Inputs ``u[k]``.
    y : array_like, shape (n, ny) or (n,) when ``ny = 1``
        Outputs ``y[k]``.
    phi : array_like, shape (nx, nx)
    gamma0 : array_like, shape (nx, nu)
        Weight of ``u[k]`` in ``x[k+1]``.
    gamma1 : array_like, shape (nx, nu)
        Weight of ``u[k+1]`` in ``x[k+1]`` (zero for a zero-order hold).
    c : array_like, shape (ny, nx)
    d : array_like, shape (ny, nu)
    k : array_like, shape (nx, ny)
        Predictor gain (``form="predictor"``) or filter gain (``form="current"``).
    form : {"predictor", "current"}
        Predictor returns the estimate of ``x[k]`` from ``y`` up to ``k-1``; current returns
        the estimate of ``x[k]`` using ``y[k]``.
    x0 : array_like, shape (nx,)
        Prior estimate of ``x[0]`` (``Gamma1 u[0]`` is *not* added to it).

    Returns
    -------
    ndarray, shape (n, nx)
        Estimates of ``x[k]``.

    Notes
    -----
    ::

        x- = xi + G1 u[k]           (first sample: x- = x0)
        r  = y[k] - C x- - D u[k]
        predictor: return x-;        xi = Phi x- + G0 u[k] + K r
        current:   x+ = x- + K r;    return x+;  xi = Phi x+ + G0 u[k]
    """
    if form not in ("predictor", "current"):
        raise ValueError("form must be 'predictor' or 'current'")
    phi = np.atleast_2d(np.asarray(phi, dtype=np.float64))
    nx = phi.shape[0]
    u = np.asarray(u, dtype=np.float64)
    if u.ndim == 1:
        u = u[:, None]
    n, nu = u.shape
    y = np.asarray(y, dtype=np.float64)
    if y.ndim == 1:
        y = y[:, None]
    ny = y.shape[1]
    gamma0 = np.asarray(gamma0, dtype=np.float64).reshape(nx, nu)
    gamma1 = np.asarray(gamma1, dtype=np.float64).reshape(nx, nu)
    c = np.asarray(c, dtype=np.float64).reshape(ny, nx)
    d = np.asarray(d, dtype=np.float64).reshape(ny, nu)
    k = np.asarray(k, dtype=np.float64).reshape(nx, ny)
    x0 = np.asarray(x0, dtype=np.float64).reshape(nx)
    if y.shape[0] != n:
        raise ValueError("u and y must have the same number of samples")

    x_hat = np.zeros((n, nx))
    xi = np.zeros(nx)
    for j in range(n):
        x_prior = x0.copy() if j == 0 else xi + gamma1 @ u[j]
        r = y[j] - c @ x_prior - d @ u[j]
        if form == "predictor":
            x_hat[j] = x_prior
            xi = phi @ x_prior + gamma0 @ u[j] + k @ r
        else:
            x_post = x_prior + k @ r
            x_hat[j] = x_post
            xi = phi @ x_post + gamma0 @ u[j]
    return x_hat


# --------------------------------------------------------------------------------------
# action-reaction estimator
# --------------------------------------------------------------------------------------


def run_estimator(
    x_a: ArrayLike,
    i_a: ArrayLike,
    dob_params: Mapping[str, Any],
    rfob_params: Mapping[str, Any],
    observer_params: Mapping[str, Any],
) -> dict[str, FloatArray]:
    """Run the chain DOB -> RFOB -> linear observer.

    Parameters
    ----------
    x_a : array_like, shape (n,)
        Encoder position.
    i_a : array_like, shape (n,)
        Current commanded at each sample (held until the next one).
    dob_params : mapping
        Keyword arguments of :func:`run_dob` (``mass, force_constant, bandwidth,
        sample_time, order``).
    rfob_params : mapping
        Keyword arguments of :func:`run_rfob` except the signals (``delta_mass,
        delta_force_constant, viscous, coulomb, smoothing_velocity, bandwidth,
        sample_time``).
    observer_params : mapping
        Keyword arguments of :func:`run_observer` except the signals (``phi, gamma0,
        gamma1, c, d, k, form, x0``), with ``nu = 3``.

    Returns
    -------
    dict
        ``x_hat`` (n, nx), ``v_a`` (n,), ``d`` (n,), ``f_reac`` (n,).

    Notes
    -----
    Per sample: DOB on ``(x_a[k], i_prev)``, RFOB on ``(d_hat[k], v_hat[k], i_prev)``,
    observer on ``u[k] = [x_a[k], v_hat[k], i_a[k]]``, ``y[k] = f_hat[k]``. Nothing flows
    backwards, so running each block over the whole record in turn gives the same numbers
    as interleaving them sample by sample.
    """
    x_a = np.asarray(x_a, dtype=np.float64)
    i_a = np.asarray(i_a, dtype=np.float64)
    v_hat, d_hat = run_dob(x_a, i_a, **dob_params)
    f_hat = run_rfob(d_hat, v_hat, previous_current(i_a), **rfob_params)
    u = np.column_stack([x_a, v_hat, i_a])
    x_hat = run_observer(u, f_hat, **observer_params)
    return {"x_hat": x_hat, "v_a": v_hat, "d": d_hat, "f_reac": f_hat}
