"""Derivatives of the candidate chain's discretisation (:func:`~arso.reaction_forces.plant_integrator_model`)
with respect to the log of its parameters, for the exact Jacobian of :func:`arso.identify.identify`'s
prediction-error stage."""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._common import FloatArray
from .models import LinearModel, MassSpringChain
from .parameter_names import chain_parameters
from .reaction_forces import equilibrium_state, integrator_exponent, integrator_exponent_part, integrator_maps

__all__ = ["integrator_derivatives"]


def integrator_derivatives(chain: MassSpringChain, names: tuple[str, ...], dt: float,
                           big: FloatArray | None = None) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Derivatives of :func:`~arso.reaction_forces.plant_integrator_model`'s ``Phi``, ``G`` and
    initial state with respect to the log of the plant parameters ``names``: shapes
    (p, nz, nz), (p, 4, nz), (p, nz). ``big``: the chain's integrator matrix, if at hand."""
    big = integrator_exponent(chain, dt) if big is None else big
    values = chain_parameters(chain)
    stiffness = chain.stiffness_matrix()
    pm = chain.plant_model()
    n = pm.nstates
    pos = equilibrium_state(stiffness)[0:n:2]
    p = len(names)
    dbig = np.empty((p, *big.shape))
    dz1 = np.zeros((p, n + 2))
    for j, name in enumerate(names):
        dA, dB, dC, dD, dK = _plant_model_derivative(pm, chain, name, values[name])
        dbig[j] = integrator_exponent_part(dA, dB, dC, dD, dt)
        if dK is not None:  # the equilibrium moves with the springs only
            dz1[j, 0:n:2] = scipy.linalg.solve(stiffness[1:, 1:], -(dK[1:, 1:] @ pos + dK[1:, 0]))
    dphi, dG = integrator_maps(_expm_frechet_directions(big, dbig), dt)
    return dphi, dG, dz1


def _plant_model_derivative(pm: LinearModel, chain: MassSpringChain, name: str,
                            value: float) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray | None]:
    """Derivatives of ``chain.plant_model()`` (``pm``: ``A``, ``B``, force row ``C``, ``D``)
    with respect to ``log(name)``, and of the full stiffness matrix for a spring (else None).

    A mass scales its velocity row by ``1/m``; a spring or damper of value ``v`` enters the
    rows of the bodies it joins, divided by their masses, linearly in ``v``.
    """
    A, B = pm.A, pm.B
    dA, dB = np.zeros_like(A), np.zeros_like(B)
    dC, dD = np.zeros(A.shape[0]), np.zeros(2)
    N = chain.nmasses
    if name[0] == "m":
        r = 2 * (int(name[1:]) - 1) + 1
        dA[r], dB[r] = -A[r], -B[r]
        return dA, dB, dC, dD, None
    parity = 0 if name[0] == "k" else 1  # springs act on positions, dampers on velocities
    dK = np.zeros((N + 1, N + 1))  # of the full stiffness or damping matrix, bodies a, 1 .. N
    if name in ("k_g", "c_g"):
        dK[N, N] = value
    else:
        j = int(name[1:])
        dK[j, j] = dK[j + 1, j + 1] = value
        dK[j, j + 1] = dK[j + 1, j] = -value
        if j == 0:  # the force row [k0, c0, -k0, -c0, 0, ...] of the full state
            dD[parity] = value
            dC[parity] = -value
    for body in range(1, N + 1):
        row = np.zeros(2 * N + 2)
        row[parity::2] = -dK[body] / chain.masses[body - 1]
        dA[2 * body - 1], dB[2 * body - 1] = row[2:], row[:2]
    return dA, dB, dC, dD, dK if parity == 0 else None


#: Coefficients of the degree-13 Pade approximant, and the largest 1-norm it serves for the
#: Frechet derivative (Al-Mohy and Higham 2009, as in ``scipy.linalg.expm_frechet``).
_PADE13 = (64764752532480000., 32382376266240000., 7771770303897600., 1187353796428800., 129060195264000.,
           10559470521600., 670442572800., 33522128640., 1323241920., 40840800., 960960., 16380., 182., 1.)
_PADE13_NORM = 4.74


def _expm_frechet_directions(A: FloatArray, E: FloatArray) -> FloatArray:
    """Frechet derivatives of ``expm`` at ``A`` in the directions ``E`` (p, n, n), at once.

    The degree-13 scaling-and-squaring algorithm of ``scipy.linalg.expm_frechet``, with the
    powers of ``A`` and the factorisation shared by every direction.
    """
    b = _PADE13
    norm = float(np.linalg.norm(A, 1))
    s = max(0, int(np.ceil(np.log2(norm / _PADE13_NORM)))) if norm > 0.0 else 0
    A = A * 2.0**-s
    E = E * 2.0**-s
    ident = np.eye(A.shape[0])
    A2 = A @ A
    M2 = A @ E + E @ A
    A4 = A2 @ A2
    M4 = A2 @ M2 + M2 @ A2
    A6 = A2 @ A4
    M6 = A4 @ M2 + M4 @ A2
    W1 = b[13] * A6 + b[11] * A4 + b[9] * A2
    W2 = b[7] * A6 + b[5] * A4 + b[3] * A2 + b[1] * ident
    Z1 = b[12] * A6 + b[10] * A4 + b[8] * A2
    Z2 = b[6] * A6 + b[4] * A4 + b[2] * A2 + b[0] * ident
    W = A6 @ W1 + W2
    U = A @ W
    V = A6 @ Z1 + Z2
    Lw = A6 @ (b[13] * M6 + b[11] * M4 + b[9] * M2) + M6 @ W1 + (b[7] * M6 + b[5] * M4 + b[3] * M2)
    Lu = A @ Lw + E @ W
    Lv = A6 @ (b[12] * M6 + b[10] * M4 + b[8] * M2) + M6 @ Z1 + (b[6] * M6 + b[4] * M4 + b[2] * M2)
    lu = scipy.linalg.lu_factor(V - U)
    R = scipy.linalg.lu_solve(lu, U + V)
    rhs = Lu + Lv + (Lu - Lv) @ R
    p, n = E.shape[0], A.shape[0]
    L = scipy.linalg.lu_solve(lu, rhs.transpose(1, 0, 2).reshape(n, p * n)).reshape(n, p, n).transpose(1, 0, 2)
    for _ in range(s):
        L = R @ L + L @ R
        R = R @ R
    return np.asarray(L, dtype=np.float64)
