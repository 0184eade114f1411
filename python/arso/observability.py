"""Observability: rank test, PBH test with the unobservable modes named, conditioning.

The abstract of the paper promises necessary and sufficient conditions for observability;
for a linear model they are the rank of the observability matrix or, equivalently and
numerically better, the Popov-Belevitch-Hautus test: the mode ``(lambda, v)`` of ``A`` is
unobservable exactly when ``C v = 0``. The PBH test also says *which* mode fails, which is
what an engineer needs (e.g. the rigid-body translation of a free chain is invisible to the
reaction force, because the spring between actuator and plant does not stretch).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._common import FloatArray
from .models import as_model

__all__ = ["UnobservableMode", "ObservabilityReport", "obsv", "observability"]


def obsv(A: ArrayLike, C: ArrayLike) -> FloatArray:
    """Observability matrix ``[C; C A; ...; C A^{n-1}]``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    C : array_like, shape (p, n)
        Output matrix.

    Returns
    -------
    ndarray, shape (n p, n)
        The observability matrix.

    Raises
    ------
    ValueError
        If the shapes do not match.
    """
    a = np.atleast_2d(np.asarray(A, dtype=np.float64))
    c = np.atleast_2d(np.asarray(C, dtype=np.float64))
    n = a.shape[0]
    if a.shape != (n, n):
        raise ValueError(f"A must be square, got shape {a.shape}")
    if c.shape[1] != n:
        raise ValueError(f"C must have {n} columns to match A, got shape {c.shape}")
    blocks = [c]
    for _ in range(n - 1):
        blocks.append(blocks[-1] @ a)
    return np.vstack(blocks)


@dataclass(frozen=True, eq=False)
class UnobservableMode:
    """A mode of ``A`` that the output cannot see (PBH test).

    Parameters
    ----------
    eigenvalue : complex
        The eigenvalue of ``A``.
    shape : ndarray
        Right eigenvector ``v`` (``A v = lambda v``, ``C v = 0``), scaled to unit norm with
        its largest entry real and positive.
    name : str
        Description, e.g. ``"rigid-body translation"``.
    residual : float
        Smallest singular value of the scaled PBH matrix ``[lambda I - A; C]`` relative to
        its largest: 0 for an exactly unobservable mode.
    """

    eigenvalue: complex
    shape: NDArray[np.complex128]
    name: str
    residual: float


@dataclass(frozen=True, eq=False)
class ObservabilityReport:
    """Result of :func:`observability`.

    Parameters
    ----------
    nstates : int
        Number of states ``n``.
    rank : int
        Dimension of the observable subspace: the numerical rank found by the orthogonal
        staircase of the balanced pair, which stays reliable where the powers of ``A`` in
        the observability matrix span too many decades for its rank (a slow mode beside
        fast ones).
    is_observable : bool
        True when the PBH test finds no unobservable mode.
    cond : float
        2-norm condition number of the raw observability matrix ``obsv(A, C)``.
    cond_scaled : float
        Condition number after scaling time (``A / alpha``, ``alpha`` the largest
        eigenvalue modulus, or 1 over ``dt`` for a discrete model shifted by ``I``), the
        output rows, and equilibrating the columns; this is the conditioning that is
        intrinsic to the model rather than to its units.
    unobservable : tuple of UnobservableMode
        The modes that fail the PBH test.
    """

    nstates: int
    rank: int
    is_observable: bool
    cond: float
    cond_scaled: float
    unobservable: tuple[UnobservableMode, ...]

    def summary(self) -> str:
        """One-line human-readable summary.

        Returns
        -------
        str
            Verdict, rank, both condition numbers and the unobservable modes, if any.

        Examples
        --------
        >>> import arso
        >>> arso.observability(arso.paper_chain().plant_model()).summary()
        'observable (rank 6/6, cond 1.31e+12, scaled 3.95)'
        >>> free = arso.observability(arso.paper_chain().full_model(outputs=("f_reac",)))
        >>> free.summary().split(";")[1].split(" (")[0]  # its condition numbers are rounding: infinite
        ' unobservable: rigid-body translation'
        """
        head = "observable" if self.is_observable else "NOT observable"
        text = f"{head} (rank {self.rank}/{self.nstates}, cond {self.cond:.3g}, scaled {self.cond_scaled:.3g})"
        if self.unobservable:
            text += "; unobservable: " + ", ".join(f"{m.name} (eigenvalue {m.eigenvalue:.6g})" for m in self.unobservable)
        return text


def _position_indices(names: tuple[str, ...] | None, n: int) -> list[int] | None:
    if names is None:
        return None
    pos = [i for i, s in enumerate(names) if s.startswith("x")]
    return pos or None


def _mode_name(lam: complex, v: NDArray[np.complex128], names: tuple[str, ...] | None, scale: float,
               discrete: bool) -> str:
    n = v.size
    pos = _position_indices(names, n)
    s = np.log(lam) if discrete and lam != 0 else lam  # continuous-time equivalent (per sample)
    at_rest = abs(s) <= 1e-9 * max(scale, 1.0) if not discrete else abs(lam - 1.0) <= 1e-9
    if pos is not None and at_rest:
        xs = v[pos]
        others = np.delete(v, pos)
        big = np.max(np.abs(xs))
        if big > 0 and np.allclose(xs, xs[0], rtol=1e-6, atol=1e-9 * big) and np.all(np.abs(others) <= 1e-6 * big):
            return "rigid-body translation"
        if big > 0 and np.all(np.abs(others) <= 1e-6 * big) and names is not None:
            # Part of the chain at rest with nothing holding it (a spring of zero stiffness).
            moving = [names[i] for i, x in zip(pos, xs) if abs(x) > 1e-6 * big]
            return f"static mode moving {', '.join(moving)} only"
    if at_rest:
        return "static mode"
    if abs(np.imag(s)) > 1e-12 * abs(s):
        wn = abs(s)
        zeta = -np.real(s) / wn
        unit = " per sample" if discrete else " rad/s"
        return f"oscillatory mode (wn {wn:.4g}{unit}, zeta {zeta:.3g})"
    return "real mode"


def _cluster(eigs: NDArray[np.complex128], tol: float) -> list[complex]:
    # A defective eigenvalue (e.g. the rigid-body double zero of a free chain, a Jordan
    # block) is computed split by ~sqrt(eps); the mean of the cluster is accurate to eps.
    groups: list[list[complex]] = []
    for lam in eigs:
        for g in groups:
            if abs(lam - np.mean(g)) <= tol:
                g.append(complex(lam))
                break
        else:
            groups.append([complex(lam)])
    return [complex(np.mean(g)) for g in groups]


def _staircase_rank(A: FloatArray, C: FloatArray, tol: float) -> int:
    # Observable-subspace dimension by the orthogonal staircase of the dual pair (A^T, C^T):
    # each step adds the numerical rank of the block coupling the part found so far into the
    # rest. Unlike the rank of obsv(A, C), no power of A is formed, so a mode much slower than
    # the others is not lost below the rounding of the fast ones.
    n = A.shape[0]
    a, b = A.T.copy(), C.T.copy()
    scale = max(float(np.linalg.norm(np.hstack([a, b]), 2)), 1e-300)
    found = 0
    while found < n and b.size:
        u, s, _ = scipy.linalg.svd(b)
        r = int(np.sum(s > tol * scale))
        if r == 0:
            break
        found += r
        t = u.T @ a @ u
        a, b = t[r:, r:], t[r:, :r]
    return found


def observability(model: Any, tol: float = 1e-9) -> ObservabilityReport:
    """Rank and PBH observability test with the unobservable modes named.

    Parameters
    ----------
    model : model-like
        Continuous or discrete model (anything :func:`arso.models.as_model` accepts). Only
        ``A`` and ``C`` are used; state names, when the model has them, let a rigid-body
        mode be recognised (positions are the states whose name starts with ``x``).
    tol : float, optional
        Relative tolerance: a mode is unobservable when the smallest singular value of its
        scaled PBH matrix is below ``tol`` times the largest; also the rank tolerance
        of each step of the staircase that gives ``rank``. Default ``1e-9``.

    Returns
    -------
    ObservabilityReport
        Rank, observability, conditioning and unobservable modes.

    Raises
    ------
    ValueError
        If ``tol`` is not in (0, 1).

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> arso.observability(chain.plant_model()).is_observable
    True
    """
    if not 0.0 < tol < 1.0:
        raise ValueError(f"tol must be in (0, 1), got {tol!r}")
    m = as_model(model)
    A, C = m.A, m.C
    n = m.nstates
    discrete = m.isdiscrete
    raw = obsv(A, C)
    sv_raw = scipy.linalg.svdvals(raw)
    cond = float(sv_raw[0] / sv_raw[-1]) if sv_raw[-1] > 0 else float("inf")
    # Scale out units: time (so powers of A do not grow), output rows, state columns.
    As = A - np.eye(n) if discrete else A.copy()
    eigs = scipy.linalg.eigvals(A)
    rad = float(np.max(np.abs(scipy.linalg.eigvals(As)))) if n else 1.0
    alpha = rad if rad > 0 else max(float(np.linalg.norm(As, 2)), 1.0)
    rownorm = np.linalg.norm(C, axis=1)
    Cs = C / np.where(rownorm > 0, rownorm, 1.0)[:, None]
    scaled = obsv(As / alpha, Cs)
    colnorm = np.linalg.norm(scaled, axis=0)
    scaled = scaled / np.where(colnorm > 0, colnorm, 1.0)
    sv = scipy.linalg.svdvals(scaled)
    cond_scaled = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")

    # PBH in balanced coordinates (same eigenvectors up to the diagonal scaling).
    # A discrete A ~ I is balanced on A - I, its part that moves (I itself needs no balancing).
    _, (sc, _perm) = scipy.linalg.matrix_balance(A - np.eye(n) if discrete else A, permute=False, separate=True)
    Ab = A / sc[:, None] * sc[None, :]
    Cb = C * sc[None, :]
    cn = np.linalg.norm(Cb, axis=1)
    Cb = Cb / np.where(cn > 0, cn, 1.0)[:, None]
    shifted = Ab - np.eye(n) if discrete else Ab  # a discrete A near I: its part that moves
    anorm = max(float(np.linalg.norm(shifted, 2)), 1e-300)
    if discrete:
        # The moving part is known to eps ||A|| only: below eps ||A|| / tol it is rounding.
        anorm = max(anorm, float(np.finfo(np.float64).eps) * float(np.linalg.norm(Ab, 2)) / tol)
    rank = _staircase_rank(shifted / anorm, Cb, tol)
    modes: list[UnobservableMode] = []
    # The PBH test on the same moving part, lam I - A = (lam - 1) I - (A - I) for a discrete
    # A: scaled by ||A|| ~ 1 instead, a weakly seen mode of a fast-sampled model was called
    # unobservable at Ts = 1e-4 s and observable at 2.5e-4 s (and the rank said n).
    for lam in _cluster(np.asarray(eigs), 1e-6 * anorm):
        pbh = np.vstack([((lam - 1.0 if discrete else lam) * np.eye(n) - shifted) / anorm, Cb])
        _, s, vh = scipy.linalg.svd(pbh)
        resid = float(s[-1] / max(s[0], 1e-300))
        if resid < tol:
            v = vh[-1].conj() * sc  # back to the model's coordinates
            v = v / np.linalg.norm(v)
            k = int(np.argmax(np.abs(v)))
            v = v * (abs(v[k]) / v[k])
            modes.append(UnobservableMode(lam, v, _mode_name(lam, v, m.state_names, rad, discrete), resid))
    return ObservabilityReport(n, rank, not modes, cond, cond_scaled, tuple(modes))
