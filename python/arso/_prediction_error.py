"""One-step prediction errors of the low-passed force under a chain's Kalman predictor (the start of :func:`arso.identify.identify`)."""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ._common import FloatArray
from .models import MassSpringChain
from .reaction_forces import padded_encoder, plant_integrator_model


def _taps(x: FloatArray) -> FloatArray:
    """Rows ``[x[k-1], x[k], x[k+1], x[k+2]]`` for ``k = 0 .. n-2`` (at rest before ``t_0``; ``x[n]`` extrapolated)."""
    xp = padded_encoder(x)
    m = x.size - 1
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
    phi, G, z1 = plant_integrator_model(chain, dt)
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
        zhat[:, j, :] = lfilter([0.0, 1.0], [1.0, -lam[j]], w[:, j, :], axis=0, zi=zi)[0]
    # Output Ca s = (Ca V) z, summed over the modes.
    e = innov - np.real(np.tensordot(zhat, Ca @ V, axes=([1], [0])))
    e = e[skip:]
    return (np.ascontiguousarray(e[:, 0]), np.ascontiguousarray(e[:, 1]), np.ascontiguousarray(e[:, 2]))

