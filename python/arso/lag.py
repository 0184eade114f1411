"""Lag compensation: the model augmented with the exact discrete DOB + RFOB dynamics.

``f_hat`` is ``f_reac`` seen through the DOB and the RFOB (three poles near 628 rad/s,
about 5 ms of lag). An ARSO that compares ``f_hat`` with the *unfiltered* model force
injects that lag as an error. Both filters are linear and known, so the observer's model
carries them: the augmented state ``[x, zeta, y]`` (plant, DOB error, RFOB) follows the
runtime's form exactly. Derivation: docs/design.md, "Lag compensation".
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._common import NU, FloatArray, Form, Hold
from .design_model import RuntimeModel, full_system_model, plant_side_model
from .discrete_design import placed_design
from .observer_design import ObserverDesign, default_filters
from .runtime import DOBParams, RFOBParams
from .discretize import hold_integrals
from .models import LinearModel, MassSpringChain
from .placement import pole_array

__all__ = ["DOBErrorModel", "dob_error_model", "lag_model", "design_lag_compensated"]



@dataclass(frozen=True, eq=False, repr=False)
class DOBErrorModel:
    """Error recursion of the runtime's DOB, driven by the reaction force only.

    ``zeta_prior = F zeta - W``, ``e = cz zeta_prior``, ``zeta_new = jz zeta_prior``,
    ``d_hat = hd zeta_prior``; a measurement noise ``n`` adds ``n`` to ``e``,
    ``-lc n`` to ``zeta_new`` and ``dn n`` to ``d_hat``.

    Parameters
    ----------
    F : ndarray, shape (nz, nz)
        Error transition.
    cz : ndarray, shape (1, nz)
        Innovation row ``[1, 0 (, 0)]``.
    jz : ndarray, shape (nz, nz)
        Posterior update ``I - lc cz``.
    hd : ndarray, shape (1, nz)
        Row giving ``d_hat`` from the prior error.
    lc : ndarray, shape (nz,)
        Signed filter gain in error coordinates.
    dn : float
        Weight of encoder noise in ``d_hat``.
    gains : dict of str to float or ndarray
        The runtime's DOB constants (``Lc``, ``beta``, ``gamma``, ``p``).
    """

    F: FloatArray
    cz: FloatArray
    jz: FloatArray
    hd: FloatArray
    lc: FloatArray
    dn: float
    gains: dict[str, Any]

    @property
    def nz(self) -> int:
        """Number of DOB error states (2 or 3)."""
        return int(self.F.shape[0])

    def __repr__(self) -> str:
        # The matrices and gains would take several lines: the repr says what the recursion is.
        return (f"DOBErrorModel({self.nz} error states, encoder-noise weight dn={self.dn:.6g}, "
                f"DOB constants {', '.join(self.gains)})")


def dob_error_model(dob: DOBParams, dt: float) -> DOBErrorModel:
    """Error recursion of the runtime's DOB (docs/runtime.md) for nominal parameters.

    Parameters
    ----------
    dob : DOBParams
        The DOB.
    dt : float
        Sample time in s.

    Returns
    -------
    DOBErrorModel
        Matrices of the recursion; its poles are all at ``exp(-g Ts)``.

    Raises
    ------
    ValueError
        If ``dt`` is not positive.
    """
    gains = dob.gains(dt)
    dt = float(dt)
    m = dob.mass
    lc = gains.filter_gain
    runtime = {"Lc": lc, "beta": gains.beta, "gamma": gains.gamma, "p": gains.pole}
    if dob.order == 2:
        F = np.array([[1.0, dt], [0.0, 1.0]])
        cz = np.array([[1.0, 0.0]])
        jz = np.eye(2) - np.outer(lc, cz)
        hd = gains.beta * cz
        return DOBErrorModel(F, cz, jz, hd, lc, gains.beta, runtime)
    F = np.array([[1.0, dt, dt * dt / (2.0 * m)], [0.0, 1.0, dt / m], [0.0, 0.0, 1.0]])
    cz = np.array([[1.0, 0.0, 0.0]])
    lcs = np.array([lc[0], lc[1], -lc[2]])  # d_hat is a state, not an error: its update has + sign
    jz = np.eye(3) - np.outer(lcs, cz)
    hd = (np.array([[0.0, 0.0, 1.0]]) @ jz).reshape(1, 3)
    return DOBErrorModel(F, cz, jz, hd, lcs, float(lc[2]), {"Lc": lc, "p": gains.pole})


def chain_force_inputs(chain: MassSpringChain | None, n: int, view: str) -> tuple[FloatArray, tuple[str, ...]]:
    """Force-noise input columns: one per plant mass (per body in the full view)."""
    if chain is None:
        return np.zeros((n, 0)), ()
    off = 2 if view == "full" else 0
    cols = []
    names = []
    for j, mj in enumerate(chain.masses):
        col = np.zeros(n)
        col[off + 2 * j + 1] = 1.0 / mj
        cols.append(col)
        names.append(f"F{j + 1}")
    return np.array(cols).T.reshape(n, len(cols)), tuple(names)


def lag_model(system: Any, dt: float, hold: Hold = "foh", dob: DOBParams | None = None,
              rfob: RFOBParams | None = None, *, view: str = "plant", minimal: bool = True) -> RuntimeModel:
    """The model augmented with the exact discrete DOB + RFOB dynamics from ``f_reac`` to ``f_hat``.

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous plant-side model (inputs ``[x_a, v_a]``, output
        ``f_reac``; ``dob`` required).
    dt : float
        Sample time in s.
    hold : {"zoh", "foh"}, optional
        Hold of the ``x_a, v_a`` inputs (plant view).
    dob : DOBParams, optional
        DOB (default from the chain). Its nominal mass and force constant are taken as the
        true actuator's.
    rfob : RFOBParams, optional
        RFOB (default 628 rad/s). Only its bandwidth enters: the model assumes that
        identified corrections cancel the deviations they compensate.
    view : {"plant", "full"}, optional
        ``"plant"``: states ``[x_1, v_1, ..., zeta, y]``, inputs ``x_a, v_a``.
        ``"full"`` (chain only): states ``[x_a, v_a, x_1, ..., zeta, y]``, input ``i_a``
        (zero-order hold, exact) -- the model in which the derivation can be checked
        against the runtime without any hold approximation.
    minimal : bool, optional
        True (default): the minimal realisation (docs/design.md, "Lag compensation").
        False: the cascade with the actuator's double integrator and the DOB state (two
        more states, at ``z = 1`` and unobservable), for checking.

    Returns
    -------
    RuntimeModel
        Output ``f_hat`` (``c = [0, ..., 0, 1]``, ``d = 0``); noise inputs ``gw`` with
        columns force on each plant mass (N, held over the sample; chains only), encoder
        noise ``n_x`` (m, added to ``x_a[k+1]``) and current noise ``n_i`` (A, added to
        the current applied over the sample).

    Raises
    ------
    ValueError
        If ``view`` is unknown, ``"full"`` is asked of a model that is not a chain, or
        ``dob`` is missing for a plain model.
    """
    chain = system if isinstance(system, MassSpringChain) else None
    dob, rfob = default_filters(system, dob, rfob)
    if view == "plant":
        cont = plant_side_model(system)
        f_c, f_d = cont.C, cont.D  # f_reac = C_f x + D_f u
    elif view == "full":
        if chain is None:
            raise ValueError("view 'full' needs a MassSpringChain as system")
        cont = full_system_model(chain)
        f_c = chain.reaction_row()
        f_d = np.zeros((1, NU))
        hold = "zoh"  # the only input is the held current
    else:
        raise ValueError(f"view must be 'plant' or 'full', got {view!r}")
    n = cont.nstates
    gf, fnames = chain_force_inputs(chain, n, view)
    # Current noise acts on the actuator where the actuator is modelled (full view).
    gi = np.zeros((n, 1))
    if view == "full":
        gi[1, 0] = dob.force_constant / dob.mass
    force_model = LinearModel(cont.A, cont.B, f_c, f_d)
    hi = hold_integrals(force_model, dt, hold, zoh_inputs=np.hstack([gf, gi]))
    g0, g1 = hi["gamma0"].copy(), hi["gamma1"].copy()
    l10, l11, l20, l21 = hi["lam1_0"].copy(), hi["lam1_1"].copy(), hi["lam2_0"].copy(), hi["lam2_1"].copy()
    if view == "full":
        for mat0, mat1 in ((g0, g1), (l10, l11), (l20, l21)):
            mat0[:, 2] += mat1[:, 2]
            mat1[:, 2] = 0.0
    dm = dob_error_model(dob, dt)
    nz = dm.nz
    m = dob.mass
    # W = [q2, q1, (0)] / m as a function of x[k], u[k], u[k+1], noise.
    def wrow(a2: FloatArray, a1: FloatArray) -> FloatArray:
        out = np.zeros((nz, a2.shape[1]))
        out[0] = a2[0] / m
        out[1] = a1[0] / m
        return out
    Wx = wrow(hi["psi2"], hi["psi1"])
    W0 = wrow(l20, l10)
    W1 = wrow(l21, l11)
    Ww = wrow(hi["lw2"], hi["lw1"])
    # Current noise on the true actuator: the prior error gains +Gamma_i n_i.
    dob_phi, dob_gamma = dob.model(dt)
    gam_i = dob_gamma.reshape(nz, 1)
    Ww[:, -1:] -= gam_i  # zeta_prior = F zeta - W, so subtract
    a = rfob.pole(dt)
    names = tuple(cont.state_names or ())
    nf = gf.shape[1]
    noise_names = fnames + ("n_x", "n_i")

    if minimal:
        na = n + nz + 1
        iz, iy = slice(n, n + nz), n + nz
        phi = np.zeros((na, na))
        phi[:n, :n] = hi["phi"]
        phi[iz, :n] = -dm.jz @ Wx
        phi[iz, iz] = dm.jz @ dm.F
        phi[iy, :n] = -(1.0 - a) * (dm.hd @ Wx)[0]
        phi[iy, iz] = (1.0 - a) * (dm.hd @ dm.F)[0]
        phi[iy, iy] = a
        gam0 = np.vstack([g0, -dm.jz @ W0, -(1.0 - a) * dm.hd @ W0])
        gam1 = np.vstack([g1, -dm.jz @ W1, -(1.0 - a) * dm.hd @ W1])
        gw_x = np.hstack([hi["gw"], np.zeros((n, 1))])[:, [*range(nf), nf + 1, nf]]  # order F.., n_x, n_i
        # Encoder noise n: e += n, zeta_new -= lc n, d_hat += dn n.
        gz = -dm.jz @ Ww
        gzw = np.hstack([gz[:, :nf], -dm.lc.reshape(nz, 1), gz[:, nf:]])
        gyw = np.hstack([-(1.0 - a) * (dm.hd @ Ww)[:, :nf], [[(1.0 - a) * dm.dn]], -(1.0 - a) * (dm.hd @ Ww)[:, nf:]])
        gw = np.vstack([gw_x, gzw, gyw])
        zn = ("e_x", "e_v") if nz == 2 else ("e_x", "e_v", "d_hat")
        c = np.zeros((1, na))
        c[0, -1] = 1.0
        return RuntimeModel(phi, gam0, gam1, c, np.zeros((1, NU)), float(dt), hold, names + zn + ("f_hat",), gw,
                            noise_names)

    # Cascade: actuator integrators [xs, vs] driven by -W, DOB state s measuring xs, RFOB y.
    na = n + 2 + nz + 1
    ia, isl, iy = slice(n, n + 2), slice(n + 2, n + 2 + nz), n + 2 + nz
    Fa = np.array([[1.0, dt], [0.0, 1.0]])
    Fs = dob_phi  # the DOB's own model
    lc_run = dm.gains["Lc"]
    dsel = None if nz == 2 else np.array([0.0, 0.0, 1.0])
    phi = np.zeros((na, na))
    gam0 = np.zeros((na, NU))
    gam1 = np.zeros((na, NU))
    phi[:n, :n] = hi["phi"]
    gam0[:n], gam1[:n] = g0, g1
    # xs[k+1] = Fa xs - W2 (rows x, v of W)
    phi[ia, :n] = -Wx[:2]
    phi[ia, ia] = Fa
    gam0[ia], gam1[ia] = -W0[:2], -W1[:2]
    # e = xs[k+1]_0 - (Fs s)_0 ; s_new = Fs s + Lc e
    e_x = np.zeros(na)
    e_x[:n] = -Wx[0]
    e_x[ia] = Fa[0]
    e_x[isl] = -Fs[0]
    e_0, e_1 = -W0[0], -W1[0]
    s_x = np.zeros((nz, na))
    s_x[:, isl] = Fs
    s_x += np.outer(lc_run, e_x)
    phi[isl] = s_x
    gam0[isl] = np.outer(lc_run, e_0)
    gam1[isl] = np.outer(lc_run, e_1)
    if dsel is None:
        beta = dm.gains["beta"]
        d_x, d_0, d_1 = beta * e_x, beta * e_0, beta * e_1
    else:
        d_x, d_0, d_1 = dsel @ s_x, dsel @ gam0[isl], dsel @ gam1[isl]
    phi[iy] = (1.0 - a) * d_x
    phi[iy, iy] += a
    gam0[iy], gam1[iy] = (1.0 - a) * d_0, (1.0 - a) * d_1
    c = np.zeros((1, na))
    c[0, -1] = 1.0
    sn = ("s_x", "s_v") if nz == 2 else ("s_x", "s_v", "s_d")
    return RuntimeModel(phi, gam0, gam1, c, np.zeros((1, NU)), float(dt), hold,
                        names + ("xs_a", "vs_a") + sn + ("f_hat",), np.zeros((na, 0)), ())


def design_lag_compensated(system: Any, poles: ArrayLike, dt: float, form: Form = "current", hold: Hold = "foh", *,
                           pole_domain: str = "s", dob: DOBParams | None = None,
                           rfob: RFOBParams | None = None) -> ObserverDesign:
    """Lag-compensated ARSO: poles placed on the model augmented with the DOB + RFOB dynamics.

    The innovation then compares ``f_hat`` with the model's *filtered* force, like with
    like. The observer state is ``[plant states, DOB error states, RFOB state]`` and the
    runtime returns all of them.

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous plant-side model (``dob`` required).
    poles : array_like of complex
        Either one pole per augmented state (``2N + order + 1``), or one per plant state
        (``2N``); in the latter case the filter states keep their own poles
        ``exp(-g Ts)`` (DOB, ``order`` times) and ``exp(-g_r Ts)`` (RFOB). Continuous in
        rad/s unless ``pole_domain="z"``.
    dt : float
        Sample time in s.
    form : {"current", "predictor"}, optional
        Form of the gain. Default ``"current"`` (see :func:`arso.designs.design_arso`).
    hold : {"zoh", "foh"}, optional
        Hold of the ``x_a, v_a`` inputs.
    pole_domain : {"s", "z"}, optional
        Domain of ``poles``.
    dob : DOBParams, optional
        DOB (default from the chain).
    rfob : RFOBParams, optional
        RFOB (default 628 rad/s).

    Returns
    -------
    ObserverDesign
        ``method="arso-lag-compensated"``.

    Raises
    ------
    ValueError
        If the number of poles fits neither count, a pole is not finite or is unstable
        (``Re >= 0`` for ``pole_domain="s"``, ``|z| >= 1`` for ``"z"``; the message lists
        them), an option is unknown, or the augmented pair is unobservable (the message
        names the mode).
    TypeError
        If ``poles`` are not numbers.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_lag_compensated(chain, [-300.0, -320.0], dt=1e-3)
    >>> design.method, design.nstates  # 2 plant states, 2 DOB and 1 RFOB state
    ('arso-lag-compensated', 5)
    """
    dob, rfob = default_filters(system, dob, rfob)
    model = lag_model(system, dt, hold, dob, rfob)
    p = pole_array(poles)
    nplant = model.nstates - dob.order - 1
    if p.size == nplant:
        extra_s = np.array([-dob.bandwidth] * dob.order + [-rfob.bandwidth], dtype=np.complex128)
        p = np.concatenate([p, extra_s if pole_domain == "s" else np.exp(extra_s * dt)])
    elif p.size != model.nstates:
        raise ValueError(f"poles must have {model.nstates} (augmented) or {nplant} (plant) entries, got {p.size}")
    return placed_design(model, p, method="arso-lag-compensated", form=form, pole_domain=pole_domain, dob=dob,
                         rfob=rfob, chain=system if isinstance(system, MassSpringChain) else None)
