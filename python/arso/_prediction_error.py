"""One-step prediction errors of the low-passed force under a chain's Kalman predictor (the start of :func:`arso.identify.identify`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ._common import ComplexArray, FloatArray
from ._model_derivatives import integrator_derivatives
from .models import MassSpringChain
from .reaction_forces import equilibrium_state, integrator_exponent, integrator_maps, padded_encoder


def _taps(x: FloatArray) -> FloatArray:
    """Rows ``[x[k-1], x[k], x[k+1], x[k+2]]`` for ``k = 0 .. n-2`` (at rest before ``t_0``; ``x[n]`` extrapolated)."""
    xp = padded_encoder(x)
    m = x.size - 1
    return np.column_stack([xp[0:m], xp[1:m + 1], xp[2:m + 2], xp[3:m + 3]])


@dataclass(frozen=True)
class _Predictor:
    """One candidate chain's steady-state Kalman predictor run over the record: what the
    errors and their derivatives (:func:`_error_derivatives`) share."""

    chain: MassSpringChain
    x: FloatArray
    dt: float
    gain: float
    a: float
    b: float
    big: FloatArray  # integrator_exponent(chain, dt)
    Pp: FloatArray
    Gp: FloatArray
    psi2: FloatArray
    T: FloatArray  # taps, rows 0 .. N
    Pa: FloatArray
    Ca: FloatArray
    Q: FloatArray
    X: FloatArray  # predicted state covariance
    K: FloatArray
    F: FloatArray  # Pa - K Ca
    lam: ComplexArray
    V: ComplexArray
    Vi: ComplexArray
    innov: FloatArray  # (N, 3)
    zhat: ComplexArray  # (N, na, 3), modal states
    e: FloatArray  # (N, 3): errors of the three right-hand sides


def _predictor(chain: MassSpringChain, x: FloatArray, i: FloatArray, dt: float, gain: float,
               bandwidth: float) -> _Predictor:
    """A chain's one-step prediction errors (N) of the low-passed tri-kernel force, and what made them.

    With ``q1[k] = int f``, ``q2[k] = int (t_{k+1} - t) f`` over interval ``k`` (linear in
    ``x_p[k]`` and the taps of the interval), the measurement
    ``Y[k] = k_f (i[k] + i[k+1])/2 - m_a (x[k+2] - 2 x[k+1] + x[k])/Ts^2`` equals
    ``(q2[k+1] + Ts q1[k] - q2[k]) / Ts^2 = C x_p[k] + d[k]`` exactly. ``Y`` is low-passed
    by two first-order sections with pole ``exp(-bandwidth Ts)`` (its noise is mostly near
    Nyquist) and the steady-state Kalman predictor of the chain's plant side carries the
    same two filter states. The predictor is linear in ``Y`` and its gain does not depend
    on ``m_a`` or ``k_f``, so the errors are ``k_f e_i - m_a e_x + e_t``; the run's ``e``
    holds the columns ``(e_i, e_x, e_t)`` (the chain's own ``m_a``, ``k_f`` are not used).
    """
    big = integrator_exponent(chain, dt)
    phi, G = integrator_maps(scipy.linalg.expm(big), dt)
    z1 = equilibrium_state(chain.stiffness_matrix())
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
    from scipy.signal import lfilter  # lazily: scipy.signal imports scipy.stats, about 1 s of every start-up
    y_i = lfilter(*lpf, 0.5 * (i[ks] + i[ks + 1]))
    y_x = lfilter(*lpf, (x[ks + 2] - 2.0 * x[ks + 1] + x[ks]) / dt**2)
    Pa, Ca = _augmented(Pp, C, a, b)
    na = n + 2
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
    F = Pa - np.outer(K, Ca)
    lam, V = np.linalg.eig(F)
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
        zhat[:, j, :] = lfilter([0.0, 1.0], [1.0, -lam[j]], w[:, j, :], axis=0, zi=zi)[0]
    # Output Ca s = (Ca V) z, summed over the modes.
    e = innov - np.real(np.tensordot(zhat, Ca @ V, axes=([1], [0])))
    return _Predictor(chain, x, dt, gain, a, b, big, Pp, Gp, psi2, T, Pa, Ca, Q, Pc, K, F, lam, V, Vi, innov, zhat, e)


def _augmented(Pp: FloatArray, C: FloatArray, a: float, b: float) -> tuple[FloatArray, FloatArray]:
    """Transition and output of ``s[k] = [x_p[k], y1[k-1], y2[k-1]]``, plant and the two
    low-pass sections, output ``y2[k]`` (linear in ``Pp`` and ``C``)."""
    n = Pp.shape[0]
    na = n + 2
    Pa = np.zeros((na, na))
    Pa[:n, :n] = Pp
    Pa[n, :n] = b * C
    Pa[n, n] = a
    Pa[n + 1, :n] = b * b * C
    Pa[n + 1, n] = b * a
    Pa[n + 1, n + 1] = a
    Ca = np.concatenate([b * b * C, [b * a, a]])
    return Pa, Ca


def _error_derivatives(run: _Predictor, names: tuple[str, ...], skip: int,
                       combinations: FloatArray | None = None) -> FloatArray:
    """Exact derivatives of ``run.e[skip:] @ combinations`` (default: of ``run.e[skip:]``)
    with respect to the log of the plant parameters ``names``, shape (N - skip, q, p) for
    ``combinations`` of shape (3, q).

    Every step of :func:`_predictor` is differentiated: the exponential of the integrator
    matrix by its Frechet derivative, the Riccati solution by the Stein equation its
    derivative satisfies, and the run by the same modal recursion driven by the derivative
    of its transition and inputs (a sensitivity equation).
    """
    chain, dt, a, b = run.chain, run.dt, run.a, run.b
    n = run.Pp.shape[0]
    na = n + 2
    p = len(names)
    N = run.e.shape[0]
    dphi, dG, dz1 = integrator_derivatives(chain, names, dt, run.big)
    dQ = np.zeros((p, na, na))
    for j, name in enumerate(names):
        if name[0] == "m":  # Q = gain^2 diag(dt / m)^2 on the velocities
            k = 2 * (int(name[1:]) - 1) + 1
            dQ[j, k, k] = -2.0 * run.Q[k, k]
    dPp = dphi[:, :n, :n]
    dpsi1, dpsi2 = dphi[:, n, :n], dphi[:, n + 1, :n]
    dGp, dl1, dl2 = dG[:, :, :n], dG[:, :, n], dG[:, :, n + 1]
    psi2, Pp, Gp = run.psi2, run.Pp, run.Gp
    dC = (dpsi2 @ Pp + np.einsum("i,jik->jk", psi2, dPp) + dt * dpsi1 - dpsi2) / dt**2
    dcoef1 = (np.einsum("jti,i->jt", dGp, psi2) + np.einsum("ti,ji->jt", Gp, dpsi2) + dt * dl1 - dl2) / dt**2
    T = run.T
    dd = T[:N] @ dcoef1.T + T[1:N + 1] @ (dl2.T / dt**2)  # (N, p)
    dPa = np.zeros((p, na, na))
    dCa = np.zeros((p, na))
    for j in range(p):
        dPa[j], dCa[j] = _augmented(dPp[j], dC[j], a, b)
        dPa[j, n, n] = dPa[j, n + 1, n] = dPa[j, n + 1, n + 1] = 0.0  # the filter's own entries are fixed
        dCa[j, n:] = 0.0
    # Riccati: X = F X F' + K K' + Q holds for the optimal K, and is stationary in K there,
    # so dX = F dX F' + E X F' + F X E' + dQ with E = dPa - K dCa'.
    X, K, F, Pa, Ca = run.X, run.K, run.F, run.Pa, run.Ca
    E = dPa - K[None, :, None] * dCa[:, None, :]
    M = E @ X @ F.T
    M = M + M.transpose(0, 2, 1) + dQ
    dX = np.linalg.solve(np.eye(na * na) - np.kron(F, F), M.reshape(p, na * na).T).T.reshape(p, na, na)
    S = Ca @ X @ Ca + 1.0
    dS = 2.0 * dCa @ (X @ Ca) + np.einsum("i,jik,k->j", Ca, dX, Ca)
    dKg = (dPa @ (X @ Ca) + (dX @ Ca) @ Pa.T + dCa @ (Pa @ X).T - np.outer(dS, K)) / S  # (p, na)
    dF = dPa - dKg[:, :, None] * Ca[None, None, :] - K[None, :, None] * dCa[:, None, :]
    # Sensitivity run: ds[k+1] = F ds[k] + dF s[k] + du[k], in the modes of F, layout
    # (mode, parameter, right-hand side, time). F is real: a complex mode's conjugate
    # carries the conjugate, so only the modes with Im(lam) >= 0 are run and a pair counts twice.
    lam, V, Vi = run.lam, run.V, run.Vi
    keep = np.flatnonzero(lam.imag >= 0.0)
    weight = np.where(lam[keep].imag > 0.0, 2.0, 1.0)
    Vk = Vi[keep]  # (modes, na)
    nm = keep.size
    W = np.eye(3) if combinations is None else np.asarray(combinations, dtype=np.float64)
    q = W.shape[1]
    st = np.real(V @ (run.zhat @ W).transpose(1, 2, 0).reshape(na, q * N))  # states s of the combinations
    # Modal forcing Vk (dF s + du) as one product, coefficients (mode, parameter) by signals:
    # the states, the innovations (through dK), and, in the third right-hand side only, the
    # derivative of the taps' force d and the taps themselves.
    dinnov2 = -b * b * dd.T  # (p, N)
    signals = np.concatenate([st, (run.innov @ W).T.reshape(1, q * N),
                              (dd.T[:, None, :] * W[2][None, :, None]).reshape(p, q * N),
                              (T[:N].T[:, None, :] * W[2][None, :, None]).reshape(4, q * N)])
    coef = np.zeros((nm, p, na + 1 + p + 4), dtype=np.complex128)
    coef[:, :, :na] = (Vk @ dF).transpose(1, 0, 2)
    coef[:, :, na] = Vk @ dKg.T
    coef[:, np.arange(p), na + 1 + np.arange(p)] = (-b * b * (Vk @ K) + b * Vk[:, n] + b * b * Vk[:, n + 1])[:, None]
    coef[:, :, na + 1 + p:] = (Vk[:, :n] @ dGp.transpose(0, 2, 1)).transpose(1, 0, 2)
    coef = coef.reshape(nm * p, -1)
    w = np.empty((nm, p, q, N), dtype=np.complex128)
    w.real = (coef.real @ signals).reshape(nm, p, q, N)
    w.imag = (coef.imag @ signals).reshape(nm, p, q, N)
    dz0 = (Vk @ dz1.T * run.x[0])[:, :, None] * W[2][None, None, :]  # (modes, p, q)
    from scipy.signal import lfilter

    dzhat = np.empty(w.shape, dtype=np.complex128)
    for m in range(nm):
        dzhat[m] = lfilter([0.0, 1.0], [1.0, -lam[keep[m]]], w[m], axis=-1, zi=dz0[m, :, :, None])[0]
    out = weight * (Ca @ V[:, keep])  # (modes,)
    de = -(dCa @ st).reshape(p, q, N) - np.real(out @ dzhat.reshape(nm, p * q * N)).reshape(p, q, N)
    de += dinnov2[:, None, :] * W[2][None, :, None]
    de = de.transpose(2, 1, 0)  # (N, q, p)
    return np.asarray(de[skip:], dtype=np.float64)
