"""The true loop of an observer design on a mismatched set-up, as one linear discrete-time system.

:func:`augmented_system` builds the exact loop of a design running on a set-up whose
parameters differ from the nominal ones (physics, the actuator's PD loop, DOB, RFOB and
observer, sample by sample); :func:`pd_loop` gives the PD gains of that loop. What the loop
is and why mismatch cannot move the estimator's eigenvalues in a cascade: ``docs/robustness.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._common import ComplexArray, FloatArray, zoh
from .models import MassSpringChain
from .runtime import DOBParams

__all__ = ["AugmentedSystem", "augmented_system", "pd_loop"]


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


def design_attribute(design: Any, name: str) -> Any:
    if not hasattr(design, name):
        raise TypeError(f"design must have attribute {name!r} (an ObserverDesign or RuntimeConfig), "
                        f"got {type(design).__name__}")
    return getattr(design, name)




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
        If shapes are inconsistent, ``loop`` is not ``"auto"``, None or two finite gains,
        no observer state is shared with the physics, an encoder-output design uses the
        velocity input column, or the loop through the estimate is algebraic and singular.
    """
    return augmented_system_and_current(design, chain, loop, feedback)[0]


def augmented_system_and_current(design: Any, chain: MassSpringChain, loop: tuple[float, float] | None | Literal["auto"],
               feedback: ArrayLike | None) -> tuple[AugmentedSystem, FloatArray]:
    """:func:`augmented_system`, and the current's linear form over ``[Z, r]``.

    Only the physics rows of the loop depend on the true chain: ``A[physics] = [Phi_t 0 ..] +
    outer(Gamma_t, i_form[:nz])``, ``B[physics] = Gamma_t i_form[nz]`` with ``(Phi_t,
    Gamma_t)`` the zero-order hold of the chain; :func:`robustness` reuses the rest.
    """
    if not isinstance(chain, MassSpringChain):
        raise TypeError(f"chain must be a MassSpringChain, got {type(chain).__name__}")
    dt = float(design_attribute(design, "sample_time"))
    phi = np.asarray(design_attribute(design, "phi"), dtype=np.float64)
    nx = phi.shape[0]
    g0 = np.asarray(design_attribute(design, "gamma0"), dtype=np.float64).reshape(nx, 3)
    g1 = np.asarray(design_attribute(design, "gamma1"), dtype=np.float64).reshape(nx, 3)
    c = np.asarray(design_attribute(design, "c"), dtype=np.float64).reshape(1, nx)
    d = np.asarray(design_attribute(design, "d"), dtype=np.float64).reshape(1, 3)
    k = np.asarray(design_attribute(design, "k"), dtype=np.float64).reshape(nx, 1)
    form = str(design_attribute(design, "form"))
    if form not in ("predictor", "current"):
        raise ValueError(f"design.form must be 'predictor' or 'current', got {form!r}")
    dob = design_attribute(design, "dob")
    rfob = design_attribute(design, "rfob")
    names = tuple(design_attribute(design, "state_names") or ())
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
        try:
            kp, kd = (float(v) for v in loop)
        except (TypeError, ValueError):
            raise ValueError(f"loop must be 'auto', None or the PD gains (k_p, k_d) in A/m and A s/m, got {loop!r}") from None
        if not (math.isfinite(kp) and math.isfinite(kd)):
            raise ValueError(f"loop gains (k_p, k_d) must be finite, got {loop!r}")
    F = np.zeros(nx) if feedback is None else np.asarray(feedback, dtype=np.float64).ravel()
    if F.size != nx:
        raise ValueError(f"feedback must have {nx} entries (one per observer state), got {F.size}")
    cascade = not np.any(F)

    # Layout of Z.
    ns = 2 * chain.nmasses + 2
    sizes = [("physics", ns), ("loop", 1 if loop is not None else 0), ("current", 1 if dob is not None else 0)]
    if dob is not None:
        # The runtime's DOB (docs/runtime.md): its nominal model and gains.
        nominal_dob = DOBParams(float(dob.mass), float(dob.force_constant), float(dob.bandwidth), int(dob.order))
        dob_phi, dob_gamma = nominal_dob.model(dt)
        dob_gains = nominal_dob.gains(dt)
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
    if dob is not None and rfob is not None:
        iota = rows("current")[0]
        sigma = rows("dob")
        prior = dob_phi @ sigma + np.outer(dob_gamma, iota)
        e = xa - prior[0]
        post = prior + np.outer(dob_gains.filter_gain, e)
        if int(dob.order) == 2:
            dhat = dob_gains.beta * e
            vhat = post[1] + dob_gains.gamma * e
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
