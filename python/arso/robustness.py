"""Robustness of an observer design to parameter mismatch: the true loop, sampled over intervals.

:func:`augmented_system` builds the exact linear discrete-time loop of a design running on a
set-up whose parameters differ from the nominal ones (physics, the actuator's PD loop, DOB,
RFOB and observer, sample by sample); :func:`robustness` evaluates it over parameter
intervals (Monte Carlo and vertices), batched and spread over processes. What the loop
is, why mismatch cannot move the estimator's eigenvalues in a cascade, what the error
gain measures and how the cases are drawn: ``docs/robustness.md``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._common import ComplexArray, FloatArray, zoh
from .identify import chain_parameters
from .runtime import DOBParams
from .models import MassSpringChain
from .parallel import check_jobs, parallel_map

__all__ = [
    "AugmentedSystem",
    "RobustnessResult",
    "augmented_system",
    "pd_loop",
    "relative_intervals",
    "robustness",
]


#: Largest number of parameters whose 2^p vertices are all evaluated.
MAX_FULL_VERTICES = 12
#: Number of vertices evaluated when p exceeds MAX_FULL_VERTICES.
VERTEX_SUBSET = 4096


@dataclass(frozen=True, eq=False)
class AugmentedSystem:
    """The true loop ``Z[k+1] = A Z[k] + B r[k]``, ``eps[k] = C_e Z[k] + D_e r[k]``.

    Parameters
    ----------
    A : ndarray, shape (nz, nz)
        Transition matrix of the complete loop.
    B : ndarray, shape (nz, 1)
        Weight of the reference current ``r`` (A).
    C_err : ndarray, shape (ne, nz)
        Estimation error ``x - x_hat`` of the shared states.
    D_err : ndarray, shape (ne, 1)
        Feed-through of ``r`` into the error.
    C_true : ndarray, shape (ne, nz)
        The true shared states themselves.
    D_true : ndarray, shape (ne, 1)
        Feed-through of ``r`` into them (zero).
    names : tuple of str
        Names of the shared states (rows of ``C_err``).
    blocks : dict of str to slice
        Where each part lives in ``Z``: ``"physics"``, ``"loop"`` (register ``x_a[k-1]``),
        ``"current"`` (register ``i_a[k-1]``), ``"dob"``, ``"rfob"``, ``"observer"``
        (absent parts have empty slices).
    physical : slice
        The physical side (physics and registers): ``Z[physical]`` does not depend on the
        estimator unless ``cascade`` is False.
    cascade : bool
        True when the estimate does not act on the plant (no feedback): ``A`` is then
        block lower-triangular (physical side first).
    dt : float
        Sample time in s.
    """

    A: FloatArray
    B: FloatArray
    C_err: FloatArray
    D_err: FloatArray
    C_true: FloatArray
    D_true: FloatArray
    names: tuple[str, ...]
    blocks: dict[str, slice]
    physical: slice
    cascade: bool
    dt: float

    @property
    def nstates(self) -> int:
        """Number of loop states."""
        return int(self.A.shape[0])

    def eigenvalues(self) -> ComplexArray:
        """Eigenvalues of ``A``.

        Returns
        -------
        ndarray of complex, shape (nz,)
            The loop's discrete poles.
        """
        return np.asarray(scipy.linalg.eigvals(self.A), dtype=np.complex128)

    def estimator_eigenvalues(self) -> ComplexArray:
        """Eigenvalues of the estimator block of ``A`` (DOB, RFOB, observer).

        In a cascade these are the eigenvalues that govern the error's homogeneous part,
        and they do not depend on the true parameters (``docs/robustness.md``).

        Returns
        -------
        ndarray of complex
            Eigenvalues of ``A[est, est]``.
        """
        est = slice(self.physical.stop, self.nstates)
        return np.asarray(scipy.linalg.eigvals(self.A[est, est]), dtype=np.complex128)

    def frequency_response(self, frequencies: ArrayLike) -> tuple[ComplexArray, ComplexArray]:
        """Frequency responses from the reference current to the error and to the true states.

        Parameters
        ----------
        frequencies : array_like, shape (nf,)
            Frequencies in Hz, below the Nyquist frequency ``1 / (2 Ts)``.

        Returns
        -------
        G_err : ndarray of complex, shape (nf, ne)
            Error per unit reference current (state units per A).
        G_true : ndarray of complex, shape (nf, ne)
            True shared states per unit reference current.

        Raises
        ------
        ValueError
            If a frequency is negative, not finite or above the Nyquist frequency.
        """
        f = np.atleast_1d(np.asarray(frequencies, dtype=np.float64)).ravel()
        if not np.all(np.isfinite(f)) or np.any(f < 0.0) or np.any(f > 0.5 / self.dt):
            raise ValueError(f"frequencies must be finite, in Hz, between 0 and the Nyquist frequency {0.5 / self.dt:g}")
        z = np.exp(2j * np.pi * f * self.dt)
        n = self.nstates
        M = z[:, None, None] * np.eye(n)[None] - self.A[None]
        X = np.linalg.solve(M, np.broadcast_to(self.B.astype(np.complex128), (f.size, n, 1)))[..., 0]
        G_err = X @ self.C_err.T + self.D_err[:, 0][None, :]
        G_true = X @ self.C_true.T + self.D_true[:, 0][None, :]
        return np.asarray(G_err, dtype=np.complex128), np.asarray(G_true, dtype=np.complex128)


def _attr(design: Any, name: str) -> Any:
    if not hasattr(design, name):
        raise TypeError(f"design must have attribute {name!r} (an ObserverDesign or RuntimeConfig), "
                        f"got {type(design).__name__}")
    return getattr(design, name)


def _dob_matrices(mass: float, force_constant: float, bandwidth: float, order: int,
                  dt: float) -> dict[str, Any]:
    """The runtime's DOB (docs/runtime.md): model, filter gain and output weights."""
    g = force_constant / mass
    if order == 2:
        gains = DOBParams(mass, force_constant, bandwidth, 2).gains(dt)
        phi = np.array([[1.0, dt], [0.0, 1.0]])
        gam = g * np.array([dt * dt / 2.0, dt])
        return {"phi": phi, "gamma": gam, "lc": gains.filter_gain, "beta": gains.beta, "gamma_v": gains.gamma}
    if order == 3:
        gains = DOBParams(mass, force_constant, bandwidth, 3).gains(dt)
        phi = np.array([[1.0, dt, -dt * dt / (2.0 * mass)], [0.0, 1.0, -dt / mass], [0.0, 0.0, 1.0]])
        gam = g * np.array([dt * dt / 2.0, dt, 0.0])
        return {"phi": phi, "gamma": gam, "lc": gains.filter_gain}
    raise ValueError(f"design.dob.order must be 2 or 3, got {order!r}")


def pd_loop(chain: MassSpringChain, bandwidth_hz: float = 15.0, damping_ratio: float = 0.7) -> tuple[float, float]:
    """PD gains ``(k_p, k_d)`` in A/m and A s/m placing the rigid-body loop at a bandwidth.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up (its total moving mass and force constant are used).
    bandwidth_hz : float, optional
        Closed-loop natural frequency in Hz (default 15, as
        :meth:`arso.simulate.PositionLoop.for_chain`).
    damping_ratio : float, optional
        Closed-loop damping ratio (default 0.7).

    Returns
    -------
    tuple of float
        ``(k_p, k_d)``.

    Raises
    ------
    ValueError
        If ``bandwidth_hz`` or ``damping_ratio`` is not positive.
    """
    if not (math.isfinite(bandwidth_hz) and bandwidth_hz > 0.0):
        raise ValueError(f"bandwidth_hz must be positive, got {bandwidth_hz!r}")
    if not (math.isfinite(damping_ratio) and damping_ratio > 0.0):
        raise ValueError(f"damping_ratio must be positive, got {damping_ratio!r}")
    total = chain.actuator_mass + sum(chain.masses)
    wn = 2.0 * math.pi * bandwidth_hz
    return total * wn * wn / chain.force_constant, 2.0 * damping_ratio * wn * total / chain.force_constant


def augmented_system(design: Any, chain: MassSpringChain, *,
                     loop: tuple[float, float] | None | Literal["auto"] = "auto",
                     feedback: ArrayLike | None = None) -> AugmentedSystem:
    """The exact linear loop of a design running on a (possibly perturbed) set-up.

    Parameters
    ----------
    design : ObserverDesign or RuntimeConfig
        Any object with ``phi, gamma0, gamma1, c, d, k`` (runtime matrices, three input
        columns ``[x_a, v_hat_a, i_a]``), ``form``, ``sample_time``, ``dob`` and ``rfob``
        (``None`` for an encoder-output design, whose ``y`` is ``x_a``) and
        ``state_names``.
    chain : MassSpringChain
        The true set-up.
    loop : (float, float), None or "auto", optional
        PD position loop gains ``(k_p, k_d)`` in A/m and A s/m on the encoder (backward
        difference velocity). ``"auto"`` (default): :func:`pd_loop` of the design's nominal
        chain (``design.chain``) or, without one, of ``chain``. ``None``: no loop (a free
        chain then keeps its rigid-body poles at ``z = 1``).
    feedback : array_like, shape (nx,), optional
        Estimate feedback ``i = ... - feedback @ x_hat`` in A per state unit.

    Returns
    -------
    AugmentedSystem
        Matrices of the loop and of the estimation error.

    Raises
    ------
    TypeError
        If ``design`` lacks a needed attribute or ``chain`` is not a MassSpringChain.
    ValueError
        If shapes are inconsistent, no observer state is shared with the physics, an
        encoder-output design uses the velocity input column, or the loop through the
        estimate is algebraic and singular.
    """
    return _augmented(design, chain, loop, feedback)[0]


def _augmented(design: Any, chain: MassSpringChain, loop: tuple[float, float] | None | Literal["auto"],
               feedback: ArrayLike | None) -> tuple[AugmentedSystem, FloatArray]:
    """:func:`augmented_system`, and the current's linear form over ``[Z, r]``.

    Only the physics rows of the loop depend on the true chain: ``A[physics] = [Phi_t 0 ..] +
    outer(Gamma_t, i_form[:nz])``, ``B[physics] = Gamma_t i_form[nz]`` with ``(Phi_t,
    Gamma_t)`` the zero-order hold of the chain; :func:`robustness` reuses the rest.
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    dt = float(_attr(design, "sample_time"))
    phi = np.asarray(_attr(design, "phi"), dtype=np.float64)
    nx = phi.shape[0]
    g0 = np.asarray(_attr(design, "gamma0"), dtype=np.float64).reshape(nx, 3)
    g1 = np.asarray(_attr(design, "gamma1"), dtype=np.float64).reshape(nx, 3)
    c = np.asarray(_attr(design, "c"), dtype=np.float64).reshape(1, nx)
    d = np.asarray(_attr(design, "d"), dtype=np.float64).reshape(1, 3)
    k = np.asarray(_attr(design, "k"), dtype=np.float64).reshape(nx, 1)
    form = str(_attr(design, "form"))
    if form not in ("predictor", "current"):
        raise ValueError(f"design.form must be 'predictor' or 'current', got {form!r}")
    dob = _attr(design, "dob")
    rfob = _attr(design, "rfob")
    names = tuple(_attr(design, "state_names") or ())
    if len(names) != nx:
        raise ValueError(f"design.state_names must have {nx} entries to name the observer states, got {len(names)}")
    true_names = chain.full_state_names()
    shared = [(j, true_names.index(nm)) for j, nm in enumerate(names) if nm in true_names]
    if not shared:
        raise ValueError(f"design.state_names {names} share no state with the chain {true_names}")
    if dob is None and (np.any(g0[:, 1]) or np.any(g1[:, 1]) or np.any(d[:, 1])):
        raise ValueError("design has no DOB but uses the velocity input column v_hat_a")
    if loop == "auto":
        nominal = getattr(design, "chain", None)
        kp, kd = pd_loop(nominal if isinstance(nominal, MassSpringChain) else chain)
    elif loop is None:
        kp = kd = 0.0
    else:
        kp, kd = (float(v) for v in loop)
    F = np.zeros(nx) if feedback is None else np.asarray(feedback, dtype=np.float64).ravel()
    if F.size != nx:
        raise ValueError(f"feedback must have {nx} entries (one per observer state), got {F.size}")
    cascade = not np.any(F)

    # Layout of Z.
    ns = 2 * chain.nmasses + 2
    sizes = [("physics", ns), ("loop", 1 if loop is not None else 0), ("current", 1 if dob is not None else 0)]
    dm: dict[str, Any] | None = None
    if dob is not None:
        dm = _dob_matrices(float(dob.mass), float(dob.force_constant), float(dob.bandwidth), int(dob.order), dt)
        sizes += [("dob", int(dob.order)), ("rfob", 1)]
    else:
        sizes += [("dob", 0), ("rfob", 0)]
    sizes.append(("observer", nx))
    blocks: dict[str, slice] = {}
    pos = 0
    for name, size in sizes:
        blocks[name] = slice(pos, pos + size)
        pos += size
    nz = pos
    # Linear forms over [Z (nz), r, i] (i: the current of this sample, eliminated below).
    ncol = nz + 2
    R, I = nz, nz + 1  # noqa: E741 - the column of the current i, as in the formulas
    eye = np.eye(ncol)

    def rows(block: str) -> FloatArray:
        return eye[blocks[block]]

    s = rows("physics")
    xa = s[0]
    if dob is not None and rfob is not None and dm is not None:
        iota = rows("current")[0]
        sigma = rows("dob")
        prior = dm["phi"] @ sigma + np.outer(dm["gamma"], iota)
        e = xa - prior[0]
        post = prior + np.outer(dm["lc"], e)
        if int(dob.order) == 2:
            dhat = dm["beta"] * e
            vhat = post[1] + dm["gamma_v"] * e
        else:
            dhat = post[2]
            vhat = post[1]
        a = math.exp(-float(rfob.bandwidth) * dt)
        pseudo = -math.expm1(-float(rfob.bandwidth) * dt) / (a * dt) * float(rfob.mass_error)
        w = dhat + float(rfob.force_constant_error) * iota - float(rfob.viscous) * vhat + pseudo * vhat
        yr = rows("rfob")[0]
        yr_new = a * yr + (1.0 - a) * w
        y = yr_new - pseudo * vhat
    else:
        vhat = np.zeros(ncol)
        y = xa
    u = np.vstack([xa, vhat, eye[I]])
    xi = rows("observer")
    xprior = xi + g1 @ u
    resid = y - c[0] @ xprior - d[0] @ u
    if form == "predictor":
        ret = xprior
        xi_new = phi @ xprior + g0 @ u + np.outer(k[:, 0], resid)
    else:
        ret = xprior + np.outer(k[:, 0], resid)
        xi_new = phi @ ret + g0 @ u
    current = eye[R] - kp * xa - F @ ret
    if loop is not None:
        current = current - kd * (xa - rows("loop")[0]) / dt
    # current = base + coef * i  =>  i = base / (1 - coef)
    coef = float(current[I])
    if abs(1.0 - coef) < 1e-12:
        raise ValueError("feedback makes the current depend on itself with gain 1 (singular algebraic loop)")
    i_form = current.copy()
    i_form[I] = 0.0
    i_form /= 1.0 - coef

    def subst(f: FloatArray) -> FloatArray:
        f = np.atleast_2d(f)
        return np.asarray(f[:, :I] + np.outer(f[:, I], i_form[:I]), dtype=np.float64)

    fm = chain.full_model(outputs=("x_a",))
    phys_phi, phys_gam = zoh(fm.A, fm.B[:, 0], dt)
    new = np.zeros((nz, nz + 1))
    new[blocks["physics"]] = subst(phys_phi @ s + np.outer(phys_gam, eye[I]))
    if loop is not None:
        new[blocks["loop"]] = subst(xa)
    if dob is not None:
        new[blocks["current"]] = subst(eye[I])
        new[blocks["dob"]] = subst(post)
        new[blocks["rfob"]] = subst(yr_new)
    new[blocks["observer"]] = subst(xi_new)
    obs_idx = [j for j, _ in shared]
    true_idx = [t for _, t in shared]
    err = subst(s[true_idx] - ret[obs_idx])
    truth = subst(s[true_idx])
    physical = slice(0, blocks["observer"].start if dob is None else blocks["dob"].start)
    system = AugmentedSystem(
        A=new[:, :nz], B=new[:, nz:nz + 1], C_err=err[:, :nz], D_err=err[:, nz:nz + 1], C_true=truth[:, :nz],
        D_true=truth[:, nz:nz + 1], names=tuple(names[j] for j in obs_idx), blocks=blocks, physical=physical,
        cascade=cascade, dt=dt,
    )
    return system, np.asarray(i_form[:nz + 1], dtype=np.float64)


def relative_intervals(chain: MassSpringChain, fraction: float = 0.1,
                       names: Sequence[str] | None = None) -> dict[str, tuple[float, float]]:
    """Intervals ``value * (1 -+ fraction)`` around a chain's parameters.

    Parameters
    ----------
    chain : MassSpringChain
        Nominal set-up.
    fraction : float, optional
        Relative half-width, in ``(0, 1)``. Default 0.1 (±10 %).
    names : sequence of str, optional
        Parameters (see :func:`arso.identify.chain_parameters`). Default: ``m_a``, ``k_f``
        and every plant mass, stiffness and damping that is non-zero.

    Returns
    -------
    dict of str to (float, float)
        ``{name: (low, high)}``.

    Raises
    ------
    ValueError
        If ``fraction`` is not in ``(0, 1)`` or a name is unknown.
    """
    if not (math.isfinite(fraction) and 0.0 < fraction < 1.0):
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    values = chain_parameters(chain)
    if names is None:
        names = [n for n, v in values.items() if v > 0.0]
    out = {}
    for n in names:
        if n not in values:
            raise ValueError(f"names: unknown parameter {n!r}; known: {', '.join(values)}")
        v = values[n]
        out[n] = (v * (1.0 - fraction), v * (1.0 + fraction))
    return out


@dataclass(frozen=True, eq=False)
class RobustnessResult:
    """Result of :func:`robustness`: one row per evaluated parameter set.

    Parameters
    ----------
    names : tuple of str
        Perturbed parameters.
    nominal : ndarray, shape (p,)
        Their nominal values.
    samples : ndarray, shape (ns, p)
        Parameter values of every case: the Monte Carlo draws first, then the vertices.
    is_vertex : ndarray of bool, shape (ns,)
        Which rows are interval vertices.
    radius : ndarray, shape (ns,)
        Spectral radius of the complete true loop.
    abscissa : ndarray, shape (ns,)
        ``ln(radius) / Ts``: continuous-equivalent spectral abscissa in rad/s.
    estimator_radius : ndarray, shape (ns,)
        Spectral radius of the estimator block (constant for a cascade, ``docs/robustness.md``).
    error_gain : ndarray, shape (ns,)
        Worst steady-state relative error of a shared state (``docs/robustness.md``), dimensionless.
    eigenvalues : ndarray of complex, shape (ns, nz)
        Eigenvalues of the complete loop, for the eigenvalue cloud.
    nominal_radius : float
        Radius at the nominal parameters.
    nominal_error_gain : float
        Error gain at the nominal parameters (not zero: model simplifications such as the
        DOB/RFOB lag of a design that does not compensate it).
    nominal_eigenvalues : ndarray of complex, shape (nz,)
        Eigenvalues at the nominal parameters.
    cascade : bool
        True when the estimate does not act on the plant.
    dt : float
        Sample time in s.
    frequencies : ndarray, shape (nf,)
        Frequency grid (Hz) of the error gain.
    """

    names: tuple[str, ...]
    nominal: FloatArray
    samples: FloatArray
    is_vertex: NDArray[np.bool_]
    radius: FloatArray
    abscissa: FloatArray
    estimator_radius: FloatArray
    error_gain: FloatArray
    eigenvalues: ComplexArray
    nominal_radius: float
    nominal_error_gain: float
    nominal_eigenvalues: ComplexArray
    cascade: bool
    dt: float
    frequencies: FloatArray

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Whether each case's loop is asymptotically stable (``radius < 1``)."""
        return np.asarray(self.radius < 1.0)

    @property
    def fraction_stable(self) -> float:
        """Fraction of evaluated cases with a stable loop."""
        return float(np.mean(self.stable))

    @property
    def worst_index(self) -> int:
        """Row of the largest ``radius``."""
        return int(np.argmax(self.radius))

    @property
    def worst_radius(self) -> float:
        """Largest ``radius`` over all cases."""
        return float(self.radius[self.worst_index])

    @property
    def worst_parameters(self) -> dict[str, float]:
        """Parameters of the case with the largest ``radius``."""
        return self._parameters_of(self.worst_index)

    @property
    def worst_error_index(self) -> int:
        """Row of the largest ``error_gain``."""
        return int(np.argmax(self.error_gain))

    @property
    def worst_error_gain(self) -> float:
        """Largest ``error_gain`` over all cases."""
        return float(self.error_gain[self.worst_error_index])

    @property
    def worst_error_parameters(self) -> dict[str, float]:
        """Parameters of the case with the largest ``error_gain``."""
        return self._parameters_of(self.worst_error_index)

    def _parameters_of(self, case: int) -> dict[str, float]:
        """Parameter name to value of row ``case`` of ``samples``."""
        return dict(zip(self.names, (float(v) for v in self.samples[case])))


def _vertices(p: int, rng: np.random.Generator) -> NDArray[np.bool_]:
    """Corners as booleans (True = high end); see ``docs/robustness.md``, "Sampling", for p > MAX_FULL_VERTICES."""
    if p <= MAX_FULL_VERTICES:
        return np.array(list(itertools.product([False, True], repeat=p)), dtype=bool).reshape(-1, p)
    rows = [np.zeros(p, dtype=bool), np.ones(p, dtype=bool)]
    for j in range(p):
        one = np.zeros(p, dtype=bool)
        one[j] = True
        rows += [one, ~one]
    seen = {r.tobytes() for r in rows}
    while len(rows) < VERTEX_SUBSET:
        r = rng.random(p) < 0.5
        if r.tobytes() not in seen:
            seen.add(r.tobytes())
            rows.append(r)
    return np.array(rows, dtype=bool)


#: Cases per task of :func:`robustness` (fixed, so the results do not depend on ``jobs``).
CHUNK = 256
#: Eigenvector conditioning above which a case's frequency response is solved directly.
_MAX_EIGENVECTOR_CONDITION = 1e8


@dataclass(frozen=True, eq=False)
class _Template:
    """What every case of a sweep shares: the loop with the nominal chain, and its frequency grid.

    Only the physics rows of ``A``/``B`` change from case to case (:func:`_augmented`). In a
    cascade the estimator block is downstream of the physical side, so with
    ``P = physical.stop`` the error response is ``H(z) x_p(z) + g0(z)``, where ``x_p`` is the
    physical side's response and ``H = C_p + C_e (zI - A_ee)^-1 A_ep``,
    ``g0 = C_e (zI - A_ee)^-1 B_e + D`` do not depend on the case.
    """

    A: FloatArray
    B: FloatArray
    C_err: FloatArray
    D_err: FloatArray
    C_true: FloatArray
    D_true: FloatArray
    i_form: FloatArray
    nphysics: int
    nphysical: int
    cascade: bool
    dt: float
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
    return _Template(A=system.A, B=system.B[:, 0], C_err=system.C_err, D_err=system.D_err[:, 0],
                     C_true=system.C_true, D_true=system.D_true[:, 0], i_form=i_form,
                     nphysics=system.blocks["physics"].stop, nphysical=P, cascade=system.cascade, dt=system.dt,
                     z=z, estimator_eigenvalues=eig_e, H=H, g0=g0, nominal=nominal, columns=tuple(columns),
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
    big[:, :ns, :ns] = Ac * t.dt
    big[:, :ns, ns] = Bc * t.dt
    ex = scipy.linalg.expm(big)
    phi, gam = ex[:, :ns, :ns], ex[:, :ns, ns]
    A = np.repeat(t.A[None, :size, :size], samples.shape[0], axis=0)
    B = np.repeat(t.B[None, :size], samples.shape[0], axis=0)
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
    nc = samples.shape[0]
    rho_e = float(np.max(np.abs(t.estimator_eigenvalues))) if t.estimator_eigenvalues.size else 0.0
    gain = np.full(nc, math.inf)
    if t.cascade:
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
            G_true = xp @ t.C_true[:, :P].T + t.D_true[None, None, :]
            gain[modal] = _gain(G_err, G_true)
        for c in np.flatnonzero(stable & ~modal):
            M = t.z[:, None, None] * np.eye(P)[None] - A[c][None]
            xp = np.linalg.solve(M, np.broadcast_to(B[c].astype(np.complex128), (t.z.size, P))[..., None])[..., 0]
            G_err = (t.H @ xp[..., None])[..., 0] + t.g0
            gain[c] = _gain(G_err, xp @ t.C_true[:, :P].T + t.D_true[None, :])
        return radius, np.full(nc, rho_e), gain, eigs
    nz = t.A.shape[0]
    A, B = _loop_matrices(t, samples, nz)
    eigs = np.linalg.eigvals(A)
    radius = np.max(np.abs(eigs), axis=1)
    est = slice(t.nphysical, nz)
    eig_e = np.linalg.eigvals(A[:, est, est])
    est_radius = np.max(np.abs(eig_e), axis=1) if eig_e.shape[1] else np.zeros(nc)
    for c in np.flatnonzero(radius < 1.0):
        M = t.z[:, None, None] * np.eye(nz)[None] - A[c][None]
        X = np.linalg.solve(M, np.broadcast_to(B[c].astype(np.complex128), (t.z.size, nz))[..., None])[..., 0]
        gain[c] = _gain(X @ t.C_err.T + t.D_err[None, :], X @ t.C_true.T + t.D_true[None, :])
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
        ``on_case(done, total)`` each time a chunk of cases is evaluated (for a progress
        display).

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
        If an interval is empty, non-positive or names an unknown parameter, or ``samples``
        is negative, or nothing would be evaluated.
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
    dt = float(_attr(design, "sample_time"))
    freqs = (np.geomspace(0.5, 0.25 / dt, 200) if frequencies is None
             else np.atleast_1d(np.asarray(frequencies, dtype=np.float64)).ravel())
    names = tuple(bounds)
    low = np.array([bounds[n][0] for n in names])
    high = np.array([bounds[n][1] for n in names])
    rng = np.random.default_rng(seed)
    draws = low + (high - low) * rng.random((samples, len(names)))
    if vertices:
        corners = _vertices(len(names), rng)
        vals = np.where(corners, high, low)
        table = np.vstack([draws, vals])
    else:
        table = draws
    is_vertex = np.arange(table.shape[0]) >= samples
    if loop == "auto":
        loop = pd_loop(chain)

    system, i_form = _augmented(design, chain, loop, feedback)
    order = list(known)
    template = _template(system, i_form, freqs, np.array([known[n] for n in order]), [order.index(n) for n in names],
                         chain.nmasses)
    nominal_values = template.nominal[list(template.columns)][None]
    chunks = [table[a:a + CHUNK] for a in range(0, table.shape[0], CHUNK)]
    _share(template)
    nom = _evaluate(nominal_values)
    parts = []
    for part in parallel_map(_evaluate, chunks, jobs, initializer=_share, initargs=(template,)):
        parts.append(part)
        if on_case is not None:
            on_case(sum(len(q[0]) for q in parts), table.shape[0])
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
