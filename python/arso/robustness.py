"""Robustness of an observer design to parameter mismatch: the true loop, sampled over intervals.

:func:`robustness` evaluates the loop of :func:`arso.augmented_loop.augmented_system` over
parameter intervals (Monte Carlo and vertices, :mod:`arso.parameter_intervals`), batched and
spread over processes, into a :class:`arso.robustness_result.RobustnessResult`; the moved
names are re-exported here. What the error gain measures and how the cases are drawn:
``docs/robustness.md``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._common import ComplexArray, FloatArray
from .augmented_loop import AugmentedSystem, augmented_system, augmented_system_and_current, design_attribute, pd_loop
from .identify import chain_parameters
from .models import MassSpringChain
from .parallel import check_jobs, parallel_map
from .parameter_intervals import MAX_FULL_VERTICES, VERTEX_SUBSET, interval_vertices, relative_intervals  # noqa: F401 - kept importable from here
from .robustness_result import RobustnessResult

__all__ = [
    "AugmentedSystem",
    "RobustnessResult",
    "augmented_system",
    "pd_loop",
    "relative_intervals",
    "robustness",
]


#: Cases per task of :func:`robustness` (fixed, so the results do not depend on ``jobs``).
CHUNK = 256
#: Eigenvector conditioning above which a case's frequency response is solved directly.
_MAX_EIGENVECTOR_CONDITION = 1e8


@dataclass(frozen=True, eq=False)
class _Template:
    """What every case of a sweep shares: the loop with the nominal chain, and its frequency grid.

    Only the physics rows of ``A``/``B`` change from case to case (:func:`augmented_system_and_current`). In a
    cascade the estimator block is downstream of the physical side, so with
    ``P = physical.stop`` the error response is ``H(z) x_p(z) + g0(z)``, where ``x_p`` is the
    physical side's response and ``H = C_p + C_e (zI - A_ee)^-1 A_ep``,
    ``g0 = C_e (zI - A_ee)^-1 B_e + D`` do not depend on the case.
    """

    system: AugmentedSystem
    i_form: FloatArray
    nphysics: int
    nphysical: int
    z: ComplexArray
    estimator_eigenvalues: ComplexArray
    H: NDArray[Any] | None
    g0: NDArray[Any] | None
    nominal: FloatArray
    columns: tuple[int, ...]
    nmasses: int


def _template(system: AugmentedSystem, i_form: FloatArray, frequencies: FloatArray, nominal: FloatArray,
              columns: Sequence[int], nmasses: int) -> _Template:
    P = system.physical.stop
    est = slice(P, system.nstates)
    z = np.exp(2j * np.pi * frequencies * system.dt)
    eig_e = np.asarray(scipy.linalg.eigvals(system.A[est, est]), dtype=np.complex128)
    H = g0 = None
    if system.cascade:
        ne = system.nstates - P
        M = np.linalg.inv(z[:, None, None] * np.eye(ne)[None] - system.A[None, est, est])
        W = system.C_err[None, :, est] @ M
        H = system.C_err[None, :, :P] + W @ system.A[None, est, :P]
        g0 = (W @ system.B[None, est])[..., 0] + system.D_err[:, 0][None, :]
    return _Template(system=system, i_form=i_form, nphysics=system.blocks["physics"].stop, nphysical=P, z=z, estimator_eigenvalues=eig_e, H=H, g0=g0, nominal=nominal, columns=tuple(columns),
                     nmasses=nmasses)


def _full_models(values: FloatArray, nmasses: int) -> tuple[FloatArray, FloatArray]:
    """``A, B`` of :meth:`MassSpringChain.full_model` (states ``[x_a, v_a, x_1, v_1, ...]``) for rows of parameters.

    ``values[c]`` holds every parameter in :func:`arso.identify.chain_parameters` order;
    written for stacks of cases (one ``MassSpringChain`` per case costs more than its loop).
    """
    nc = values.shape[0]
    n = nmasses + 1
    masses = values[:, [0, *range(2, 2 + nmasses)]]
    k = values[:, 2 + nmasses:2 + 2 * nmasses]
    c = values[:, 2 + 2 * nmasses:2 + 3 * nmasses]
    K = np.zeros((nc, n, n))
    Cd = np.zeros((nc, n, n))
    for j in range(nmasses):
        for mat, val in ((K, k[:, j]), (Cd, c[:, j])):
            mat[:, j, j] += val
            mat[:, j + 1, j + 1] += val
            mat[:, j, j + 1] -= val
            mat[:, j + 1, j] -= val
    K[:, -1, -1] += values[:, 2 + 3 * nmasses]
    Cd[:, -1, -1] += values[:, 3 + 3 * nmasses]
    A = np.zeros((nc, 2 * n, 2 * n))
    minv = 1.0 / masses
    for i in range(n):
        A[:, 2 * i, 2 * i + 1] = 1.0
        A[:, 2 * i + 1, 0::2] = -minv[:, i, None] * K[:, i]
        A[:, 2 * i + 1, 1::2] = -minv[:, i, None] * Cd[:, i]
    B = np.zeros((nc, 2 * n))
    B[:, 1] = values[:, 1] / values[:, 0]
    return A, B


def _loop_matrices(t: _Template, samples: FloatArray, size: int) -> tuple[FloatArray, FloatArray]:
    """The first ``size`` rows and columns of ``A`` and ``B`` of the true loop for each case."""
    values = np.repeat(t.nominal[None], samples.shape[0], axis=0)
    values[:, list(t.columns)] = samples
    Ac, Bc = _full_models(values, t.nmasses)
    ns = t.nphysics
    big = np.zeros((samples.shape[0], ns + 1, ns + 1))
    big[:, :ns, :ns] = Ac * t.system.dt
    big[:, :ns, ns] = Bc * t.system.dt
    ex = scipy.linalg.expm(big)
    phi, gam = ex[:, :ns, :ns], ex[:, :ns, ns]
    A = np.repeat(t.system.A[None, :size, :size], samples.shape[0], axis=0)
    B = np.repeat(t.system.B[None, :size, 0], samples.shape[0], axis=0)
    A[:, :ns, :] = 0.0
    A[:, :ns, :ns] = phi
    A[:, :ns, :] += gam[:, :, None] * t.i_form[None, None, :size]
    B[:, :ns] = gam * t.i_form[-1]
    return A, B


def _gain(G_err: NDArray[Any], G_true: NDArray[Any]) -> FloatArray:
    """Worst relative error over states: ``max_j max_w |G_err| / max_w |G_true|`` per case."""
    peak_true = np.max(np.abs(G_true), axis=-2)
    peak_err = np.max(np.abs(G_err), axis=-2)
    return np.asarray(np.max(peak_err / np.maximum(peak_true, np.finfo(float).tiny), axis=-1), dtype=np.float64)


_SHARED: dict[str, _Template] = {}


def _share(template: _Template) -> None:
    _SHARED["template"] = template


def _evaluate(samples: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, ComplexArray]:
    """Radius, estimator radius, error gain and eigenvalues of a stack of cases (one task)."""
    t = _SHARED["template"]
    loop = t.system
    d_err, d_true = loop.D_err[:, 0], loop.D_true[:, 0]
    nc = samples.shape[0]
    rho_e = float(np.max(np.abs(t.estimator_eigenvalues))) if t.estimator_eigenvalues.size else 0.0
    gain = np.full(nc, math.inf)
    if loop.cascade:
        assert t.H is not None and t.g0 is not None
        P = t.nphysical
        A, B = _loop_matrices(t, samples, P)
        lam, V = np.linalg.eig(A)
        radius = np.maximum(np.max(np.abs(lam), axis=1), rho_e)
        eigs = np.concatenate([lam, np.repeat(t.estimator_eigenvalues[None], nc, axis=0)], axis=1)
        stable = radius < 1.0
        # x_p(z) = V diag(1 / (z - lam)) V^-1 B, mode by mode; cases whose eigenvectors are
        # nearly parallel are solved directly instead.
        modal = stable & (np.linalg.cond(V) < _MAX_EIGENVECTOR_CONDITION)
        if np.any(modal):
            Vm = V[modal]
            w = np.linalg.solve(Vm, B[modal].astype(np.complex128)[..., None])[..., 0]
            U = Vm * w[:, None, :]
            R = 1.0 / (t.z[None, :, None] - lam[modal][:, None, :])
            xp = R @ np.swapaxes(U, 1, 2)  # (case, frequency, state)
            # Frequency-major products: one (cases x P) @ (P x ne) matmul per frequency.
            G_err = np.swapaxes(np.swapaxes(xp, 0, 1) @ np.swapaxes(t.H, 1, 2) + t.g0[:, None, :], 0, 1)
            G_true = xp @ loop.C_true[:, :P].T + d_true[None, None, :]
            gain[modal] = _gain(G_err, G_true)
        for c in np.flatnonzero(stable & ~modal):
            M = t.z[:, None, None] * np.eye(P)[None] - A[c][None]
            xp = np.linalg.solve(M, np.broadcast_to(B[c].astype(np.complex128), (t.z.size, P))[..., None])[..., 0]
            G_err = (t.H @ xp[..., None])[..., 0] + t.g0
            gain[c] = _gain(G_err, xp @ loop.C_true[:, :P].T + d_true[None, :])
        return radius, np.full(nc, rho_e), gain, eigs
    nz = loop.A.shape[0]
    A, B = _loop_matrices(t, samples, nz)
    eigs = np.linalg.eigvals(A)
    radius = np.max(np.abs(eigs), axis=1)
    est = slice(t.nphysical, nz)
    eig_e = np.linalg.eigvals(A[:, est, est])
    est_radius = np.max(np.abs(eig_e), axis=1) if eig_e.shape[1] else np.zeros(nc)
    for c in np.flatnonzero(radius < 1.0):
        M = t.z[:, None, None] * np.eye(nz)[None] - A[c][None]
        X = np.linalg.solve(M, np.broadcast_to(B[c].astype(np.complex128), (t.z.size, nz))[..., None])[..., 0]
        gain[c] = _gain(X @ loop.C_err.T + d_err[None, :], X @ loop.C_true.T + d_true[None, :])
    return (np.asarray(radius, dtype=np.float64), np.asarray(est_radius, dtype=np.float64), gain,
            np.asarray(eigs, dtype=np.complex128))


def robustness(design: Any, intervals: Mapping[str, tuple[float, float]] | float, *,
               nominal: MassSpringChain | None = None, samples: int = 1000, seed: int = 0, vertices: bool = True,
               loop: tuple[float, float] | None | Literal["auto"] = "auto", feedback: ArrayLike | None = None,
               frequencies: ArrayLike | None = None, jobs: int | None = None,
               on_case: Callable[[int, int], None] | None = None) -> RobustnessResult:
    """Evaluate a design on set-ups whose parameters range over intervals.

    Parameters
    ----------
    design : ObserverDesign or RuntimeConfig
        The design (see :func:`augmented_system` for the attributes used).
    intervals : mapping of str to (float, float), or float
        ``{name: (low, high)}`` in SI units, names as in
        :func:`arso.identify.chain_parameters`; or a relative half-width applied to the
        default parameters of :func:`relative_intervals` (e.g. ``0.1`` for ±10 %).
    nominal : MassSpringChain, optional
        Nominal set-up (default ``design.chain``).
    samples : int, optional
        Number of Monte Carlo draws (uniform in the intervals). Default 1000.
    seed : int, optional
        Seed of the ``numpy.random.Generator``. Default 0.
    vertices : bool, optional
        Also evaluate the interval vertices (``docs/robustness.md``). Default True.
    loop : (float, float), None or "auto", optional
        PD position loop of the set-up (see :func:`augmented_system`).
    feedback : array_like, shape (nx,), optional
        Estimate feedback gain (observer-based control), A per state unit.
    frequencies : array_like, optional
        Frequency grid in Hz for the error gain (default 200 points from 0.5 Hz to a
        quarter of the sampling rate, log-spaced).
    jobs : int, optional
        Worker processes (default: the number of cores, :func:`arso.parallel.default_jobs`).
        The cases are split into fixed tasks of :data:`CHUNK`, so the result is the same,
        bit for bit, for any ``jobs``.
    on_case : callable, optional
        For a progress display: ``on_case(0, total)`` once the cases are drawn, before any
        is evaluated, then ``on_case(done, total)`` each time a chunk of them is; ``total``
        (the samples plus the vertices) is the same in every call.

    Returns
    -------
    RobustnessResult
        Per-case radius, abscissa, estimator radius, error gain and eigenvalues; worst
        cases and the fraction of stable cases as properties.

    Raises
    ------
    TypeError
        If ``design`` lacks a needed attribute, or no nominal chain is available.
    ValueError
        If an interval is empty, non-positive or names an unknown parameter, ``samples``
        is negative, nothing would be evaluated, a frequency is outside 0 to the Nyquist
        frequency ``1/(2 Ts)`` Hz, or ``loop`` is not two finite gains.
    """
    chain = nominal if nominal is not None else getattr(design, "chain", None)
    if not isinstance(chain, MassSpringChain):
        raise TypeError("nominal must be a MassSpringChain (the design carries none)")
    if isinstance(intervals, (int, float)):
        bounds = relative_intervals(chain, float(intervals))
    else:
        bounds = {str(n): (float(lo), float(hi)) for n, (lo, hi) in intervals.items()}
    known = chain_parameters(chain)
    for n, (lo, hi) in bounds.items():
        if n not in known:
            raise ValueError(f"intervals: unknown parameter {n!r}; known: {', '.join(known)}")
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi):
            raise ValueError(f"intervals[{n!r}] must be finite with 0 <= low <= high, got {(lo, hi)}")
    if not bounds:
        raise ValueError("intervals must name at least one parameter")
    samples = int(samples)
    if samples < 0:
        raise ValueError(f"samples must be non-negative, got {samples}")
    if samples == 0 and not vertices:
        raise ValueError("nothing to evaluate: samples is 0 and vertices is False")
    jobs = check_jobs(jobs)
    dt = float(design_attribute(design, "sample_time"))
    freqs = (np.geomspace(0.5, 0.25 / dt, 200) if frequencies is None
             else np.atleast_1d(np.asarray(frequencies, dtype=np.float64)).ravel())
    nyquist = 0.5 / dt
    if freqs.size == 0 or not np.all(np.isfinite(freqs) & (freqs >= 0.0) & (freqs <= nyquist)):
        bad = freqs[~(np.isfinite(freqs) & (freqs >= 0.0) & (freqs <= nyquist))][:3] if freqs.size else freqs
        raise ValueError(f"frequencies must be in Hz, from 0 to the Nyquist frequency 1/(2 Ts) = {nyquist:g} Hz, got "
                         f"{', '.join(f'{f:g}' for f in bad) or 'none'} (rad/s given as Hz? divide by 2 pi)")
    names = tuple(bounds)
    low = np.array([bounds[n][0] for n in names])
    high = np.array([bounds[n][1] for n in names])
    rng = np.random.default_rng(seed)
    draws = low + (high - low) * rng.random((samples, len(names)))
    if vertices:
        corners = interval_vertices(len(names), rng)
        vals = np.where(corners, high, low)
        table = np.vstack([draws, vals])
    else:
        table = draws
    is_vertex = np.arange(table.shape[0]) >= samples
    if on_case is not None:
        on_case(0, table.shape[0])
    if loop == "auto":
        loop = pd_loop(chain)

    system, i_form = augmented_system_and_current(design, chain, loop, feedback)
    order = list(known)
    template = _template(system, i_form, freqs, np.array([known[n] for n in order]), [order.index(n) for n in names],
                         chain.nmasses)
    nominal_values = template.nominal[list(template.columns)][None]
    chunks = [table[a:a + CHUNK] for a in range(0, table.shape[0], CHUNK)]
    _share(template)
    nom = _evaluate(nominal_values)
    parts = []
    done = 0
    for part in parallel_map(_evaluate, chunks, jobs, initializer=_share, initargs=(template,)):
        parts.append(part)
        done += len(part[0])
        if on_case is not None:
            on_case(done, table.shape[0])
    radius = np.concatenate([q[0] for q in parts])
    est = np.concatenate([q[1] for q in parts])
    gain = np.concatenate([q[2] for q in parts])
    eigs = np.concatenate([q[3] for q in parts])
    with np.errstate(divide="ignore"):
        abscissa = np.log(radius) / dt
    return RobustnessResult(
        names=names, nominal=np.array([known[n] for n in names]), samples=table, is_vertex=is_vertex,
        radius=radius, abscissa=abscissa, estimator_radius=est, error_gain=gain, eigenvalues=eigs,
        nominal_radius=float(nom[0][0]), nominal_error_gain=float(nom[2][0]), nominal_eigenvalues=nom[3][0],
        cascade=system.cascade,
        dt=dt, frequencies=freqs,
    )
