"""Continuous-to-discrete conversion, including the runtime's first-order-hold form.

The runtime's linear observer (docs/runtime.md) propagates

    x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1],

which is the exact discretisation when ``u`` is linear between samples (first-order or
"triangle" hold) and reduces to the zero-order hold with ``Gamma1 = 0``. On the plant side
the input ``u = [x_a, v_a]`` is the actuator's continuous motion, so the triangle hold is
the better approximation (docs/design.md, "Input hold").
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

from ._common import FloatArray, check_hold, positive_value
from .models import LinearModel, as_model

__all__ = ["c2d", "c2d_hold", "hold_integrals"]

Hold = Literal["zoh", "foh"]


def _check_dt(dt: float) -> float:
    return positive_value(dt, "dt must be a positive sample time")


def _continuous(model: Any) -> LinearModel:
    m = as_model(model)
    if m.isdiscrete:
        raise ValueError("model must be continuous (dt=None)")
    return m


def c2d_hold(model: Any, dt: float, hold: Hold = "foh") -> tuple[FloatArray, FloatArray, FloatArray]:
    """Discretise in the runtime's form ``x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1]``.

    All three matrices come from one matrix exponential of the augmented matrix
    ``[[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]``, whose block (1, 2) is
    ``int_0^dt e^{A s} ds B`` (the zero-order-hold input matrix) and whose block (1, 3) is
    ``(1/dt) int_0^dt e^{A (dt - s)} s ds B`` (the weight of ``u[k+1]`` under a linear
    ramp from ``u[k]`` to ``u[k+1]``).

    Parameters
    ----------
    model : model-like
        Continuous model (anything :func:`arso.models.as_model` accepts); ``C`` and ``D``
        are not used.
    dt : float
        Sample time in seconds.
    hold : {"zoh", "foh"}, optional
        ``"foh"`` (default): first-order (triangle) hold, the input linear between samples.
        ``"zoh"``: zero-order hold, ``Gamma1 = 0``.

    Returns
    -------
    Phi : ndarray, shape (n, n)
        ``exp(A dt)``.
    Gamma0 : ndarray, shape (n, m)
        Weight of ``u[k]``.
    Gamma1 : ndarray, shape (n, m)
        Weight of ``u[k+1]``; zero for ``"zoh"``. ``Gamma0 + Gamma1`` is the zero-order
        hold input matrix in both cases.

    Raises
    ------
    ValueError
        If the model is discrete, ``dt`` is not positive or ``hold`` is unknown.
    TypeError
        If ``dt`` is not a number.

    Notes
    -----
    scipy's ``cont2discrete(..., method="foh")`` returns the same dynamics in the shifted
    state ``xi = x - Gamma1 u``: ``Ad = Phi``, ``Bd = Gamma0 + Phi Gamma1``, ``Cd = C``,
    ``Dd = D + C Gamma1``. That ``xi`` is exactly the state the runtime keeps between
    samples.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> phi, gamma0, gamma1 = arso.c2d_hold(chain.plant_model(), 1e-3, "foh")
    >>> phi.shape, gamma0.shape, gamma1.shape
    ((2, 2), (2, 2), (2, 2))
    """
    m = _continuous(model)
    dt = _check_dt(dt)
    check_hold(hold)
    n, nu = m.nstates, m.ninputs
    big = np.zeros((n + 2 * nu, n + 2 * nu))
    big[:n, :n] = m.A * dt
    big[:n, n:n + nu] = m.B * dt
    big[n:n + nu, n + nu:] = np.eye(nu)
    ex = scipy.linalg.expm(big)
    phi = ex[:n, :n]
    gzoh = ex[:n, n:n + nu]
    if hold == "zoh":
        return phi, gzoh, np.zeros((n, nu))
    g1 = ex[:n, n + nu:]
    return phi, gzoh - g1, g1


def hold_integrals(model: Any, dt: float, hold: Hold = "foh", zoh_inputs: Any = None) -> dict[str, FloatArray]:
    """Exact sample-to-sample map of the state and of two integrals of the output.

    Over one interval ``[t_k, t_k + dt]`` with the input held (``"zoh"``) or ramped
    (``"foh"``) from ``u[k]`` to ``u[k+1]`` and optional extra inputs ``w`` held constant,
    returns the matrices of

    * ``x[k+1] = Phi x[k] + Gamma0 u[k] + Gamma1 u[k+1] + Gw w[k]``,
    * ``q1 = int y dt``, ``q2 = int (t_{k+1} - t) y(t) dt`` over the interval, each
      ``= Psi x[k] + Lambda0 u[k] + Lambda1 u[k+1] + Lw w[k]``,

    all from one matrix exponential of the model augmented with the two integrators. These
    integrals are what a sampled observer of a double integrator (the DOB) sees of a
    continuous force.

    Parameters
    ----------
    model : model-like
        Continuous model with output ``y = C x + D u`` (``p`` outputs).
    dt : float
        Sample time in seconds.
    hold : {"zoh", "foh"}, optional
        Hold assumed for ``u``.
    zoh_inputs : array_like, shape (n, r), optional
        Input matrix of extra inputs ``w`` held constant over the interval (e.g. force
        disturbances); they do not enter ``y`` directly.

    Returns
    -------
    dict of str to ndarray
        Keys ``"phi", "gamma0", "gamma1", "gw"`` (state map) and ``"psi1", "lam1_0",
        "lam1_1", "lw1"`` (``q1``), ``"psi2", "lam2_0", "lam2_1", "lw2"`` (``q2``).

    Raises
    ------
    ValueError
        If the model is discrete, ``dt`` is not positive, ``hold`` is unknown or
        ``zoh_inputs`` has the wrong number of rows or is not finite.
    TypeError
        If ``dt`` or ``zoh_inputs`` is not numeric.
    """
    m = _continuous(model)
    dt = _check_dt(dt)
    check_hold(hold)
    n, nu, p = m.nstates, m.ninputs, m.noutputs
    try:
        G = np.zeros((n, 0)) if zoh_inputs is None else np.atleast_2d(np.asarray(zoh_inputs, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise TypeError("zoh_inputs must be a real numeric array") from exc
    if G.ndim != 2 or G.shape[0] != n:
        raise ValueError(f"zoh_inputs must have shape ({n}, r), got shape {G.shape}")
    if not np.all(np.isfinite(G)):
        raise ValueError("zoh_inputs must be finite")
    r = G.shape[1]
    # Augmented state z = [x, q1, q2]: q1' = C x + D u, q2' = q1.
    na = n + 2 * p
    Aa = np.zeros((na, na))
    Aa[:n, :n] = m.A
    Aa[n:n + p, :n] = m.C
    Aa[n + p:, n:n + p] = np.eye(p)
    Ba = np.zeros((na, nu))
    Ba[:n] = m.B
    Ba[n:n + p] = m.D
    Ga = np.zeros((na, r))
    Ga[:n] = G
    aug = LinearModel(Aa, np.hstack([Ba, Ga]), np.zeros((1, na)), np.zeros((1, nu + r)))
    phi, g0, g1 = c2d_hold(aug, dt, hold)
    # The extra inputs are held constant: their weight is Gamma0 + Gamma1 of their columns.
    gw = g0[:, nu:] + g1[:, nu:]
    g0, g1 = g0[:, :nu], g1[:, :nu]
    s1, s2 = slice(n, n + p), slice(n + p, na)
    return {
        "phi": phi[:n, :n], "gamma0": g0[:n], "gamma1": g1[:n], "gw": gw[:n],
        "psi1": phi[s1, :n], "lam1_0": g0[s1], "lam1_1": g1[s1], "lw1": gw[s1],
        "psi2": phi[s2, :n], "lam2_0": g0[s2], "lam2_1": g1[s2], "lw2": gw[s2],
    }


def _tustin(m: LinearModel, dt: float) -> LinearModel:
    # Bilinear transform s = (2/dt)(z-1)/(z+1) in state space (scipy's gbt with alpha=1/2).
    n = m.nstates
    eye = np.eye(n)
    left = eye - 0.5 * dt * m.A
    lu = scipy.linalg.lu_factor(left)
    ad = scipy.linalg.lu_solve(lu, eye + 0.5 * dt * m.A)
    bd = scipy.linalg.lu_solve(lu, dt * m.B)
    cd = scipy.linalg.lu_solve(lu, m.C.T, trans=1).T
    dd = m.D + 0.5 * m.C @ bd
    return LinearModel(ad, bd, cd, dd, dt, m.state_names, m.input_names, m.output_names)


def _matched(m: LinearModel, dt: float) -> LinearModel:
    if m.ninputs != 1 or m.noutputs != 1:
        raise ValueError(f"method 'matched' needs a SISO model, got {m.noutputs} outputs and {m.ninputs} inputs")
    # Transmission zeros as the finite generalised eigenvalues of the system pencil
    # (ss2tf + roots loses them for integrators), gain from the response at a test point.
    n = m.nstates
    pencil_a = np.block([[m.A, m.B], [m.C, m.D]])
    pencil_b = scipy.linalg.block_diag(np.eye(n), np.zeros((1, 1)))
    gen = scipy.linalg.eigvals(pencil_a, pencil_b)
    z = gen[np.isfinite(gen) & (np.abs(gen) < 1e12 * max(1.0, float(np.linalg.norm(m.A))))]
    p = scipy.linalg.eigvals(m.A)
    s0 = 1j * (1.0 + float(np.max(np.abs(np.concatenate([p, z, [0.0]])))))
    h0 = (m.C @ np.linalg.solve(s0 * np.eye(n) - m.A, m.B) + m.D)[0, 0]
    k = complex(h0 * np.prod(s0 - p) / np.prod(s0 - z)).real
    # Zeros far in the right half plane map to z = exp(s dt) whose product of (1 - z) (the
    # gain, up to exp(sum of Re s dt)) or the zero itself overflows: not representable.
    growth = float(np.sum(np.maximum(z.real, 0.0))) * dt
    if growth >= np.log(np.finfo(np.float64).max):
        worst = complex(z[np.argmax(z.real)])
        raise ValueError(f"method 'matched': the zero at s = {worst:.6g} rad/s maps to z = exp(s dt) = "
                         f"exp({worst.real * dt:.4g}), beyond the floating-point range; use 'zoh', 'foh' or 'tustin'")
    zd = np.exp(z * dt)
    pd = np.exp(p * dt)
    # Zeros at infinity go to z = -1 (Nyquist), all but one, so a strictly proper model
    # keeps its one-sample delay.
    excess = len(p) - len(z)
    if excess > 1:
        zd = np.concatenate([zd, -np.ones(excess - 1)])
    # Gain: match the low-frequency behaviour. With r net integrators (poles minus zeros
    # at s = 0), s^r H(s) at s -> 0 is matched by ((z - 1)/dt)^r H(z) at z -> 1.
    tol = 1e-9 / dt
    nz0 = int(np.sum(np.abs(z) < tol))
    np0 = int(np.sum(np.abs(p) < tol))
    zc = z[np.abs(z) >= tol]
    pc = p[np.abs(p) >= tol]
    cont_low = k * np.prod(-zc) / np.prod(-pc)
    # 1 - exp(x dt) via expm1: at fast sampling every pole is near z = 1.
    one_minus_zd = np.concatenate([-np.expm1(z * dt), 1.0 - zd[len(z):]])
    one_minus = np.concatenate([one_minus_zd[np.concatenate([np.abs(z) >= tol, np.ones(len(zd) - len(z), dtype=bool)])]])
    disc_low = np.prod(one_minus) / np.prod(-np.expm1(pc * dt)) * dt ** (nz0 - np0)
    gain = float(np.real(cont_low / disc_low))
    return _cascade(_sections(zd, pd), gain, dt)


def _groups(roots: NDArray[np.complex128]) -> list[NDArray[np.complex128]]:
    """Roots as conjugate pairs, then real roots two by two (a lone real root last)."""
    # A real model's complex roots come in conjugate pairs: keep the upper ones, pair each
    # with its exact conjugate. "Real" is judged relative to each root's own size: a tolerance
    # from the largest root (a fast zero maps to z ~ 1e8) took small pairs for real roots.
    tol = 1e-9 * np.maximum(1.0, np.abs(roots))
    groups = [np.array([r, np.conj(r)]) for r, t in zip(roots, tol) if r.imag > t]
    real = np.sort(np.real(roots[np.abs(roots.imag) <= tol]))
    groups += [real[i:i + 2].astype(np.complex128) for i in range(0, len(real), 2)]
    return groups


def _sections(zd: NDArray[np.complex128], pd: NDArray[np.complex128]) -> list[tuple[FloatArray, FloatArray]]:
    """Proper sections of order <= 2: each pole group takes the nearest zero group that fits."""
    poles = _groups(pd)
    capacity = [len(g) for g in poles]
    zeros: list[list[complex]] = [[] for _ in poles]
    for group in sorted(_groups(zd), key=len, reverse=True):
        fits = [i for i, cap in enumerate(capacity) if cap >= len(group)]
        if not fits:  # two lone real zeros split over sections
            for zero in group:
                i = max(range(len(poles)), key=lambda j: capacity[j])
                zeros[i].append(complex(zero))
                capacity[i] -= 1
            continue
        i = min(fits, key=lambda j: float(np.min(np.abs(poles[j][:, None] - group[None, :]))))
        zeros[i] += [complex(v) for v in group]
        capacity[i] -= len(group)
    return [(np.real(np.poly(zeros[i])) if zeros[i] else np.ones(1), np.real(np.poly(poles[i]))) for i in range(len(poles))]


def _cascade(sections: list[tuple[FloatArray, FloatArray]], gain: float, dt: float) -> LinearModel:
    """State space of low-order sections in series, times ``gain``.

    One high-order polynomial (``zpk2tf`` then ``tf2ss``) is hopelessly ill-conditioned
    when every pole sits near ``z = 1`` (fast sampling); sections of order two are not.
    """
    import scipy.signal  # lazily: it imports scipy.stats, about 1 s of every start-up

    a = np.zeros((0, 0))
    b = np.zeros((0, 1))
    c = np.zeros((1, 0))
    d = np.full((1, 1), gain)
    for num, den in sections:
        ai, bi, ci, di = scipy.signal.tf2ss(num, den)
        n, ni = a.shape[0], ai.shape[0]
        a = np.block([[a, np.zeros((n, ni))], [bi @ c, ai]])
        b = np.vstack([b, bi @ d])
        c = np.hstack([di @ c, ci])
        d = di @ d
    return LinearModel(a, b, c, d, dt)


def c2d(model: Any, dt: float, method: str = "zoh", prewarp: float | None = None) -> LinearModel:
    """Discretise a continuous model.

    Parameters
    ----------
    model : model-like
        Continuous model (anything :func:`arso.models.as_model` accepts).
    dt : float
        Sample time in seconds.
    method : {"zoh", "foh", "tustin", "bilinear", "matched"}, optional
        ``"zoh"`` zero-order hold (default). ``"foh"`` first-order (triangle) hold in the
        state-shifted realisation scipy uses (see :func:`c2d_hold` for the runtime's
        ``Phi, Gamma0, Gamma1`` form). ``"tustin"`` (alias ``"bilinear"``) bilinear
        transform, optionally prewarped. ``"matched"`` pole-zero matching, SISO only:
        poles and finite zeros map by ``z = exp(s dt)``, zeros at infinity (all but one)
        to ``z = -1``, and the gain matches the low-frequency behaviour (the DC gain, or the
        gain of the integrators when there are poles at ``s = 0``).
    prewarp : float, optional
        Tustin only: frequency in rad/s at which the discrete frequency response equals the
        continuous one exactly (uses ``dt' = 2 tan(prewarp dt / 2) / prewarp`` in the
        transform).

    Returns
    -------
    LinearModel
        Discrete model with ``dt`` set. ``"matched"`` returns a new (controllable
        canonical) realisation; the others keep the state.

    Raises
    ------
    ValueError
        If the model is discrete, ``dt`` or ``prewarp`` is not positive, ``prewarp`` is
        given for a method other than Tustin, the method is unknown, or ``"matched"`` is
        asked of a model that is not SISO, whose transfer function is zero, or with a zero
        so far in the right half plane that ``exp(s dt)`` overflows.
    TypeError
        If ``dt`` or ``prewarp`` is not a number.
    """
    m = _continuous(model)
    dt = _check_dt(dt)
    if prewarp is not None and method not in ("tustin", "bilinear"):
        raise ValueError(f"prewarp applies to method 'tustin' only, got method {method!r}")
    if method == "zoh":
        phi, g0, _ = c2d_hold(m, dt, "zoh")
        return LinearModel(phi, g0, m.C, m.D, dt, m.state_names, m.input_names, m.output_names)
    if method == "foh":
        phi, g0, g1 = c2d_hold(m, dt, "foh")
        return LinearModel(phi, g0 + phi @ g1, m.C, m.D + m.C @ g1, dt, None, m.input_names, m.output_names)
    if method in ("tustin", "bilinear"):
        if prewarp is None:
            return _tustin(m, dt)
        w = positive_value(prewarp, "prewarp must be a positive frequency in rad/s")
        if w * dt >= np.pi:
            raise ValueError(f"prewarp must be below the Nyquist frequency pi/dt = {np.pi / dt:g} rad/s, got {w:g}")
        warped = _tustin(m, 2.0 * np.tan(w * dt / 2.0) / w)
        return LinearModel(warped.A, warped.B, warped.C, warped.D, dt, m.state_names, m.input_names, m.output_names)
    if method == "matched":
        return _matched(m, dt)
    raise ValueError(f"method must be one of 'zoh', 'foh', 'tustin', 'bilinear', 'matched', got {method!r}")
