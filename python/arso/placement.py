"""Single-output observer pole placement that accepts repeated poles.

scipy's ``place_poles`` refuses to place a pole more often than ``rank(C)`` times, which
for the single reaction-force output means no repeated poles at all. This module balances
``A``, reduces the dual pair to controller Hessenberg form and applies Ackermann's formula
there, which works for any multiplicity (docs/observer-design.md, "Pole placement with
repeated poles", also on how to check repeated poles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ._common import ComplexArray, FloatArray, real_array
from ._time_domain import DISCRETISE, ContinuousMatrixWarning, warn_if_continuous
from .models import LinearModel
from .observability import observability

__all__ = ["ObserverPlacement", "UnstablePolesError", "ContinuousMatrixWarning", "place_observer", "place",
           "match_poles", "pole_error_bound"]


@dataclass(frozen=True, eq=False, repr=False)
class ObserverPlacement:
    """Result of :func:`place_observer`.

    Parameters
    ----------
    gain : ndarray, shape (n, 1)
        Observer gain ``L``: ``eig(A - L C)`` are the requested poles.
    requested : ndarray of complex, shape (n,)
        Requested poles (conjugate pairs made exact), sorted.
    achieved : ndarray of complex, shape (n,)
        Eigenvalues of ``A - L C``, paired one-to-one with ``requested``.
    pole_error : float
        Largest relative error ``|mean(achieved cluster) - requested| / scale`` over the
        clusters of equal requested poles, with ``scale = max(|requested|, 1e-300)``; for
        simple poles this is the plain relative error of each pole.
    spread : float
        Largest relative distance of an achieved eigenvalue from its requested pole; equal
        to ``pole_error`` for simple poles, of order ``eps^{1/m}`` for a pole of
        multiplicity ``m`` (docs/observer-design.md, "Pole placement with repeated poles").
    cond_obsv : float
        Condition number of the scaled observability matrix (how well the output sees the
        states; the gain's sensitivity grows with it).
    cond_eigvec : float
        Condition number of the eigenvector matrix of ``A - L C`` (the robustness of the
        placed poles; large for clustered or repeated poles).
    gain_norm : float
        2-norm of ``L``.
    """

    gain: FloatArray
    requested: ComplexArray
    achieved: ComplexArray
    pole_error: float
    spread: float
    cond_obsv: float
    cond_eigvec: float
    gain_norm: float

    def __repr__(self) -> str:
        # The gain and pole arrays would take several lines: the repr gives the placement's quality.
        return (f"ObserverPlacement({self.requested.size} poles, pole error {self.pole_error:.3g}, spread "
                f"{self.spread:.3g}, cond_obsv {self.cond_obsv:.3g}, cond_eigvec {self.cond_eigvec:.3g}, "
                f"gain norm {self.gain_norm:.3g})")


def format_poles(p: ArrayLike) -> str:
    """Short text of a pole list for error messages."""
    arr = np.atleast_1d(np.asarray(p, dtype=np.complex128)).ravel()
    arr = arr + 0.0  # no "-0" in the text
    items = [f"{complex(z).real:.6g}" if complex(z).imag == 0.0 else f"{complex(z):.6g}" for z in arr[:8]]
    more = f", ... ({arr.size} in all)" if arr.size > 8 else ""
    return "[" + ", ".join(items) + more + "]"


def pole_array(poles: ArrayLike, name: str = "poles") -> ComplexArray:
    """Flat complex array of ``poles``; TypeError naming ``name`` if they are not numbers."""
    try:
        return np.atleast_1d(np.asarray(poles, dtype=np.complex128)).ravel()
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be an array of real or complex numbers, got {poles!r}") from exc


class UnstablePolesError(ValueError):
    """Requested poles that are not strictly stable in the domain the design expects.

    A ``ValueError`` carrying the facts, so that a caller can word its own remedy (a
    function without a ``pole_domain`` argument says how the two kinds of pole relate
    instead of pointing at one): re-raise ``UnstablePolesError(exc.poles, exc.domain,
    name=..., remedy=...)``.

    Parameters
    ----------
    poles : array_like of complex
        All the requested poles.
    domain : {"continuous", "discrete"}
        The domain they were requested in: ``"continuous"`` needs every ``Re p < 0``,
        ``"discrete"`` every ``|z| < 1``.
    name : str, optional
        What the message calls them. Default ``"poles"``.
    remedy : str, optional
        Hint appended when every pole looks like the other domain's (see
        :attr:`looks_misplaced`).

    Attributes
    ----------
    poles : ndarray of complex
        All the requested poles.
    unstable : ndarray of complex
        The offending ones.
    domain, name, remedy
        As given.
    """

    def __init__(self, poles: ArrayLike, domain: str, *, name: str = "poles", remedy: str | None = None) -> None:
        self.poles = pole_array(poles, name)
        self.domain = domain
        self.name = name
        self.remedy = remedy
        self.unstable = self.poles[_unstable_mask(self.poles, domain)]
        if domain == "continuous":
            text = (f"{name} must be stable: got {format_poles(self.unstable)} with Re >= 0 "
                    "(continuous poles need Re < 0)")
            fit = "they lie inside the unit circle"
        else:
            text = (f"{name} must be stable: got {format_poles(self.unstable)} with |z| >= 1 "
                    "(discrete poles must lie inside the unit circle)")
            fit = "they all have Re < 0, like continuous poles in rad/s"
        if remedy is not None and self.looks_misplaced:
            text += f"; {fit}: {remedy}"
        super().__init__(text)

    @property
    def looks_misplaced(self) -> bool:
        """True if every pole looks like the other domain's, as poles given in the wrong units do.

        Continuous poles that all lie inside the unit circle with ``Re > 0`` look like
        discrete ones; discrete poles that all lie in the left half plane and none inside
        the circle look like continuous ones in rad/s.
        """
        p = self.poles
        if self.domain == "continuous":
            return bool(np.all((np.abs(p) < 1.0) & (p.real > 0.0)))
        return self.unstable.size == p.size and bool(np.all(p.real < 0.0))

    def __reduce__(self) -> tuple[object, ...]:
        # The keyword-only arguments are not in self.args: pickle (multiprocessing) rebuilds from the facts.
        return (_rebuild_unstable_poles, (self.poles, self.domain, self.name, self.remedy))


def _rebuild_unstable_poles(poles: ComplexArray, domain: str, name: str, remedy: str | None) -> UnstablePolesError:
    return UnstablePolesError(poles, domain, name=name, remedy=remedy)


def _unstable_mask(p: ComplexArray, domain: str) -> NDArray[np.bool_]:
    if domain == "continuous":
        return ~(p.real < 0.0)
    if domain == "discrete":
        return ~(np.abs(p) < 1.0)
    raise ValueError(f"domain must be 'continuous', 'discrete' or None, got {domain!r}")


def check_stable(poles: ArrayLike, domain: str, name: str = "poles",
                 continuous_remedy: str = "the discrete poles are z = exp(p Ts)",
                 discrete_remedy: str = "continuous poles in rad/s are s = ln(z)/Ts") -> None:
    """Raise :class:`UnstablePolesError` if ``poles`` are not strictly stable in ``domain``.

    ``domain`` is ``"continuous"`` (every ``Re p < 0``) or ``"discrete"`` (every
    ``|z| < 1``); the message lists the offending poles. Discrete poles that all lie in
    the left half plane outside the unit circle get ``continuous_remedy`` as a hint;
    continuous poles that all lie inside the unit circle with ``Re > 0``,
    ``discrete_remedy``.
    """
    p = pole_array(poles, name)
    if np.any(_unstable_mask(p, domain)):
        raise UnstablePolesError(p, domain, name=name,
                                 remedy=discrete_remedy if domain == "continuous" else continuous_remedy)


def paired_poles(poles: ArrayLike, n: int) -> ComplexArray:
    """``n`` finite poles with exact conjugate pairs, sorted with each pair adjacent.

    Sorted by real part, then by ``|imag|``, a pair always as ``(re + j im, re - j im)``:
    the Ackermann loop multiplies a pair as one real quadratic and steps over both, so a
    real pole with the pair's real part must not fall between them. ValueError if the
    count is not ``n``, a pole is not finite or a complex pole lacks its conjugate.
    """
    p = pole_array(poles)
    if p.size != n:
        raise ValueError(f"poles must have {n} entries (one per state), got {p.size}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite, got {format_poles(p[~np.isfinite(p)])}")
    out: list[complex] = []
    used = np.zeros(p.size, dtype=bool)
    scale = max(float(np.max(np.abs(p))), 1e-300)
    for i, lam in enumerate(p):
        if used[i]:
            continue
        used[i] = True
        if abs(lam.imag) <= 1e-14 * scale:
            out.append(complex(lam.real, 0.0))
            continue
        cands = [j for j in range(p.size) if not used[j] and abs(p[j] - np.conj(lam)) <= 1e-9 * scale]
        if not cands:
            raise ValueError(f"poles: complex pole {lam} has no conjugate; the gain must be real")
        used[cands[0]] = True
        out.append(complex(lam.real, abs(lam.imag)))
    # One entry per real pole or pair (the pair by its upper member), sorted, then expanded.
    out.sort(key=lambda z: (z.real, z.imag))
    expanded = [w for z in out for w in ((z,) if z.imag == 0.0 else (z, z.conjugate()))]
    return np.array(expanded, dtype=np.complex128)


def match_poles(achieved: ArrayLike, requested: ArrayLike) -> ComplexArray:
    """Reorder ``achieved`` to pair one-to-one with ``requested`` (least total distance).

    Parameters
    ----------
    achieved : array_like of complex
        Computed eigenvalues.
    requested : array_like of complex
        Reference poles, same length.

    Returns
    -------
    ndarray of complex
        ``achieved`` permuted so that entry ``i`` is the one paired with ``requested[i]``.

    Raises
    ------
    ValueError
        If the lengths differ.
    """
    a = np.asarray(achieved, dtype=np.complex128).ravel()
    r = np.asarray(requested, dtype=np.complex128).ravel()
    if a.size != r.size:
        raise ValueError(f"achieved and requested must have the same length, got {a.size} and {r.size}")
    cost = np.abs(r[:, None] - a[None, :])
    rows, cols = scipy.optimize.linear_sum_assignment(cost)
    out = np.empty_like(a)
    out[rows] = a[cols]
    return out


def _pole_errors(achieved: ComplexArray, requested: ComplexArray) -> tuple[float, float]:
    scale = np.maximum(np.abs(requested), 1e-300)
    spread = float(np.max(np.abs(achieved - requested) / scale)) if requested.size else 0.0
    err = 0.0
    done = np.zeros(requested.size, dtype=bool)
    for i, lam in enumerate(requested):
        if done[i]:
            continue
        same = np.abs(requested - lam) <= 1e-12 * scale[i]
        done |= same
        err = max(err, float(abs(np.mean(achieved[same]) - lam) / scale[i]))
    return err, spread


def place_observer(A: ArrayLike, C: ArrayLike, poles: ArrayLike, *, state_names: tuple[str, ...] | None = None,
                   shift: float | None = None, domain: str | None = None) -> ObserverPlacement:
    """Observer gain ``L`` with ``eig(A - L C)`` at ``poles``, for a single output.

    Works for continuous (``A`` a state matrix, poles in the left half plane) and discrete
    (``A = Phi``, poles inside the unit circle) problems alike; repeated and complex poles
    are accepted.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State (or transition) matrix.
    C : array_like, shape (1, n) or (n,)
        Output row.
    poles : array_like of complex, shape (n,)
        Desired eigenvalues of ``A - L C``; complex ones in conjugate pairs.
    state_names : tuple of str, optional
        State names, used to name an unobservable mode in the error message.
    shift : float, optional
        Real shift ``sigma`` applied before placing (``A - sigma I``, ``poles - sigma``);
        the result is the same in exact arithmetic. Default: the mean of the real parts of
        ``poles``, which keeps the factors ``(H - lambda I)`` small.
    domain : {"continuous", "discrete"}, optional
        What ``A`` is, for checking that the requested error dynamics are stable:
        ``"continuous"`` requires every ``Re(pole) < 0``, ``"discrete"`` every
        ``|pole| < 1`` (and names an unobservable mode in per-sample terms). Default
        ``None``: no stability requirement, any poles are placed (e.g. to check a gain
        formula), and modes are named as continuous ones.

    Returns
    -------
    ObserverPlacement
        Gain, requested and achieved poles, errors and conditioning.

    Raises
    ------
    ValueError
        If shapes do not match, ``A`` or ``C`` is not finite, ``C`` has more than one row,
        the number of poles is not ``n``, a pole is not finite, a complex pole lacks its
        conjugate, a pole is unstable for the given ``domain`` (an
        :class:`UnstablePolesError`, whose message lists the offending poles), ``domain``
        is unknown, ``(A, C)`` is unobservable (the
        message names the mode, whose eigenvalue no gain can move), or the achieved poles
        are further from the requested ones than the conditioning allows (see
        :func:`pole_error_bound`): no gain is returned silently wrong.
    TypeError
        If ``A`` or ``C`` is not real numbers (complex included) or ``poles`` are not
        numbers.

    Warns
    -----
    ContinuousMatrixWarning
        With ``domain="discrete"``, if ``A`` has a spectral radius above 10: it looks like
        a continuous state matrix (the message says what to pass instead).

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> result = arso.place_observer(np.array([[0.0, 1.0], [0.0, 0.0]]), [[1.0, 0.0]], [-2.0, -3.0])
    >>> result.gain.ravel()
    array([5., 6.])
    >>> bool(result.pole_error < 1e-12)
    True
    """
    a = np.atleast_2d(real_array(A, "A", finite=False))
    n = a.shape[0]
    if a.ndim != 2 or a.shape != (n, n):
        raise ValueError(f"A must be square, got shape {a.shape}")
    if n == 0:
        raise ValueError("A must have at least one state, got shape (0, 0)")
    c = np.atleast_2d(real_array(C, "C", finite=False))
    if c.shape != (1, n):
        raise ValueError(f"C must be a single output row of shape (1, {n}), got {c.shape}")
    if domain not in (None, "continuous", "discrete"):
        raise ValueError(f"domain must be 'continuous', 'discrete' or None, got {domain!r}")
    requested = paired_poles(poles, n)
    if domain is not None:
        check_stable(requested, domain)
    if domain == "discrete":
        warn_if_continuous(a, "A", f"pass domain='continuous' with poles in rad/s, or {DISCRETISE}")
    # A discrete A is tested (and its mode named) as one, on its part that moves (A - I).
    report = observability(LinearModel(a, np.zeros((n, 1)), c, np.zeros((1, 1)), 1.0 if domain == "discrete" else None,
                                       state_names))
    if not report.is_observable:
        mode = report.unobservable[0]
        raise ValueError(f"(A, C) is unobservable: the {mode.name} (eigenvalue {mode.eigenvalue:.6g}) "
                         "is invisible to the output, so no gain can move it")
    sigma = float(np.mean(requested.real)) if shift is None else float(shift)

    # Dual controller problem (A^T, C^T) in balanced, shifted, time-scaled coordinates:
    # Ab = D^-1 (A^T - sigma I) D / alpha, bb = D^-1 C^T.
    at = a.T - sigma * np.eye(n)
    _, (dscale, _perm) = scipy.linalg.matrix_balance(at, permute=False, separate=True)
    ab = at / dscale[:, None] * dscale[None, :]
    alpha = max(float(np.linalg.norm(ab, 2)), float(np.max(np.abs(requested - sigma))), 1e-300)
    ab = ab / alpha
    bb = c.ravel() / dscale
    ps = (requested - sigma) / alpha

    # Orthogonal T with T^T bb = beta e1 and T^T Ab T upper Hessenberg (gehrd keeps e1).
    q, r = scipy.linalg.qr(bb.reshape(n, 1))
    beta = float(r[0, 0])
    h, z = scipy.linalg.hessenberg(q.T @ ab @ q, calc_q=True)
    t = q @ z
    # Ackermann in Hessenberg form: the controllability matrix [b, Hb, ...] is upper
    # triangular with last diagonal entry beta * prod(subdiagonal), so only the last row
    # of p(H) is needed; conjugate pairs are multiplied as one real quadratic.
    row = np.zeros(n)
    row[-1] = 1.0
    i = 0
    eye = np.eye(n)
    while i < n:
        lam = ps[i]
        if lam.imag != 0.0:
            row = row @ (h @ h - 2.0 * lam.real * h + abs(lam) ** 2 * eye)
            i += 2
        else:
            row = row @ (h - lam.real * eye)
            i += 1
    sub = np.prod(np.diag(h, -1)) if n > 1 else 1.0
    k_h = row / (beta * sub)
    k_b = k_h @ t.T  # back to balanced coordinates: Ab - bb k_b has poles ps
    # Undo the time scale (alpha) and the balancing: L = (k_b D^-1)^T alpha.
    gain = (alpha * k_b / dscale).reshape(n, 1)

    closed = a - gain @ c
    w, v = scipy.linalg.eig(closed)
    achieved = match_poles(w, requested)
    err, spread = _pole_errors(achieved, requested)
    cond_v = float(np.linalg.cond(v))
    result = ObserverPlacement(gain=gain, requested=requested, achieved=achieved, pole_error=err, spread=spread,
                               cond_obsv=report.cond_scaled, cond_eigvec=cond_v, gain_norm=float(np.linalg.norm(gain)))
    bound = pole_error_bound(a, c, result)
    if not err <= bound:
        raise ValueError(f"poles: the computed gain places {format_poles(achieved)} for the requested "
                         f"{format_poles(requested)} (relative error {err:.3g}, more than the {bound:.3g} that the "
                         f"conditioning allows); the gain is wrong, not only inaccurate")
    return result


def pole_error_bound(A: FloatArray, C: FloatArray, placement: ObserverPlacement) -> float:
    """Largest ``pole_error`` that rounding can explain for a placement on ``(A, C)``.

    A backward-stable gain is exact for ``A, C`` perturbed by ``eps`` relative, amplified by
    the observability conditioning ``cond_obsv``; an eigenvalue of ``A - L C`` moves by at
    most ``cond_eigvec`` times a perturbation of that matrix (Bauer-Fike). Relative to the
    smallest requested pole, with a factor ``1e4 n`` of slack:
    ``1e4 n eps cond_eigvec cond_obsv (||A|| + ||L|| ||C||) / min |pole|``. A larger error
    means the gain itself is wrong (as the mis-ordered conjugate pairs once made it).

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix of the placement.
    C : ndarray, shape (1, n)
        Output row.
    placement : ObserverPlacement
        Its result.

    Returns
    -------
    float
        The bound on :attr:`ObserverPlacement.pole_error`.
    """
    n = A.shape[0]
    eps = float(np.finfo(np.float64).eps)
    size = float(np.linalg.norm(A, 2) + placement.gain_norm * np.linalg.norm(C, 2))
    smallest = max(float(np.min(np.abs(placement.requested))), 1e-300)
    bound = 1e4 * n * eps * placement.cond_eigvec * max(placement.cond_obsv, 1.0) * size / smallest
    return bound if np.isfinite(bound) else float("inf")


def place(A: ArrayLike, C: ArrayLike, poles: ArrayLike) -> FloatArray:
    """Observer gain ``L`` with ``eig(A - L C)`` at ``poles`` (single output).

    The observer counterpart of python-control's ``place(A, B, p)``, which returns ``K``
    with ``eig(A - B K) = p``: ``arso.place(A, C, p)`` equals
    ``control.place(A.T, C.T, p).T`` where both succeed, and unlike it accepts repeated
    poles. :func:`place_observer` returns the same gain with the achieved poles and the
    conditioning.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State (or transition) matrix.
    C : array_like, shape (1, n) or (n,)
        Output row.
    poles : array_like of complex, shape (n,)
        Desired eigenvalues of ``A - L C``; complex ones in conjugate pairs.

    Returns
    -------
    ndarray, shape (n, 1)
        The gain ``L``.

    Raises
    ------
    ValueError, TypeError
        As :func:`place_observer`.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> A = np.array([[0.0, 1.0], [0.0, 0.0]])
    >>> L = arso.place(A, [[1.0, 0.0]], [-2.0, -3.0])
    >>> L.ravel()
    array([5., 6.])
    >>> np.sort(np.linalg.eigvals(A - L @ [[1.0, 0.0]])).round(12)
    array([-3., -2.])
    """
    return place_observer(A, C, poles).gain
