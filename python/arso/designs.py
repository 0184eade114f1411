"""Observer designs for the runtime: the design object, the discrete ARSO and the paper's form.

Every design returns an :class:`ObserverDesign`: the matrices of the runtime's generic
linear observer (docs/runtime.md)
``x_hat[k+1] = Phi x_hat[k] + Gamma0 u[k] + Gamma1 u[k+1] + K (y[k] - C x_hat[k] - D u[k])``
with the estimator's three input columns ``u[k] = [x_a[k], v_hat_a[k], i_a[k]]`` and
output ``y[k] = f_hat_reac[k]``, plus the DOB and RFOB parameters, the sample time, the
form (``"predictor"``: ``K`` is the predictor gain; ``"current"``: ``K`` is the filter gain
``K_c``, the predictor gain being ``Phi K_c``), the input hold and the requested and
achieved poles. ``build()`` constructs the Rust runtime. The design model lives in
:mod:`arso.design_model`, the paper's error dynamics (eqs. 11-14) in
:mod:`arso.paper_error_dynamics`.
"""

from __future__ import annotations

import os
import pathlib

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._common import NU, ComplexArray, FloatArray, Form, Hold, check_form
from .design_model import RuntimeModel, full_system_model, plant_side_model, runtime_model
from .discretize import c2d_hold
from .models import LinearModel, MassSpringChain, as_model
from .observability import observability
from .paper_error_dynamics import (PAPER_M, _paper_setup, _signed, _unit_row, paper_error_matrix,
                                   paper_gain_to_state_gain, state_gain_to_paper_gain)
from .placement import ObserverPlacement, check_stable, format_poles, match_poles, place_observer, paired_poles, pole_array
from .runtime import Bounds, DOBParams, Dtype, RFOBParams, Runtime, RuntimeConfig

__all__ = [
    "RuntimeModel", "ObserverDesign", "PaperFormDesign",
    "runtime_model", "paper_error_matrix", "paper_gain_to_state_gain", "state_gain_to_paper_gain",
    "design_paper_form", "design_arso", "PAPER_M",
]


def default_dob(system: Any, dob: DOBParams | None) -> DOBParams:
    if dob is not None:
        return dob
    if isinstance(system, MassSpringChain):
        return DOBParams(system.actuator_mass, system.force_constant)
    raise ValueError("dob must be given when system is not a MassSpringChain (its mass and force constant are unknown)")


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """A designed observer, ready for the runtime.

    Parameters
    ----------
    method : str
        How the gain was obtained, e.g. ``"arso"``, ``"arso-lag-compensated"``,
        ``"kalman-reaction"``, ``"kalman-encoder"``.
    form : {"predictor", "current"}
        Meaning of ``k`` (see the module notes) and what ``step`` returns.
    hold : {"zoh", "foh"}
        Hold of the ``x_a, v_a`` inputs in the model.
    sample_time : float
        ``Ts`` in s.
    phi, gamma0, gamma1, c, d, k : ndarray
        Runtime observer matrices: ``phi (n, n)``, ``gamma0, gamma1 (n, 3)``, ``c (1, n)``,
        ``d (1, 3)``, ``k (n, 1)``.
    requested_poles : ndarray of complex or None
        Requested discrete poles (``None`` for a Kalman design).
    achieved_poles : ndarray of complex
        ``eig(phi - K_pred c)``, paired with the requested ones when there are any.
    state_names : tuple of str
        Names of the observer states.
    dob : DOBParams or None
        DOB of the estimator; ``None`` for an encoder-output baseline (no DOB/RFOB).
    rfob : RFOBParams or None
        RFOB of the estimator.
    output : str
        What ``y`` is: ``"f_reac"`` (the estimator's ``f_hat``) or ``"x_a"`` (encoder).
    x0 : ndarray or None
        Initial estimate (default zero in the runtime).
    placement : ObserverPlacement or None
        Pole-placement details when the gain was placed.
    covariance : ndarray or None
        Steady-state predictor error covariance of a Kalman design.
    chain : MassSpringChain or None
        The physical model the design came from, when known.
    requested_poles_s : ndarray of complex or None
        Continuous-time poles the discrete ones were mapped from, when given that way.
    """

    method: str
    form: Form
    hold: Hold
    sample_time: float
    phi: FloatArray
    gamma0: FloatArray
    gamma1: FloatArray
    c: FloatArray
    d: FloatArray
    k: FloatArray
    requested_poles: ComplexArray | None
    achieved_poles: ComplexArray
    state_names: tuple[str, ...]
    dob: DOBParams | None
    rfob: RFOBParams | None
    output: str = "f_reac"
    x0: FloatArray | None = None
    placement: ObserverPlacement | None = None
    covariance: FloatArray | None = None
    chain: MassSpringChain | None = None
    requested_poles_s: ComplexArray | None = None

    @property
    def nstates(self) -> int:
        """Number of observer states."""
        return int(self.phi.shape[0])

    def plant_columns(self) -> list[int]:
        """Indices of the chain's states ``[x1, v1, ..., xN, vN]`` in the observer state (and ``x_hat``).

        Returns
        -------
        list of int
            Column of ``x1``, ``v1``, ``x2``, ... in :attr:`state_names`, so that
            ``x_hat[:, design.plant_columns()]`` is the chain's state whatever else the
            design estimates (lag states, the actuator of an encoder design).

        Raises
        ------
        ValueError
            If a chain state is not among the observer states.
        """
        names = list(self.state_names)
        n = self.chain.nmasses if self.chain is not None else sum(1 for s in names if s[:1] == "x" and s[1:].isdigit())
        wanted = [f"{s}{j}" for j in range(1, n + 1) for s in ("x", "v")]
        missing = [w for w in wanted if w not in names]
        if missing:
            raise ValueError(f"design states {names} lack the chain states {missing}")
        return [names.index(w) for w in wanted]

    @property
    def predictor_gain(self) -> FloatArray:
        """Predictor gain ``K_pred`` (``k`` itself in predictor form, ``phi k`` in current form)."""
        return self.k if self.form == "predictor" else self.phi @ self.k

    @property
    def achieved_poles_s(self) -> ComplexArray:
        """Achieved poles as continuous-time equivalents ``log(z) / Ts`` in rad/s."""
        return np.asarray(np.log(self.achieved_poles.astype(np.complex128)) / self.sample_time, dtype=np.complex128)

    @property
    def error_matrix(self) -> FloatArray:
        """Error dynamics of the prior estimate, ``phi - K_pred c``."""
        return self.phi - self.predictor_gain @ self.c

    def to_rust(self, path: str | os.PathLike[str], scalar: Literal["f32", "f64"] = "f32", name: str = "ESTIMATOR", *,
                bounds: Bounds | None = None) -> pathlib.Path:
        """Write a Rust source file of ``const`` matrices that builds this estimator in a ``no_std`` crate.

        Parameters
        ----------
        path : str or path-like
            File to write.
        scalar : {"f32", "f64"}, optional
            Scalar type of the firmware.
        name : str, optional
            Prefix of the generated constants.
        bounds : Bounds, optional
            Sample ranges the firmware's estimator clamps to (see :class:`Bounds`).

        Returns
        -------
        pathlib.Path
            The file written (see :func:`arso.export.to_rust`).
        """
        # Deliberately lazy: export imports this module (the serialiser knows the designs).
        from arso.export import to_rust

        return to_rust(self, path, scalar=scalar, name=name, bounds=bounds)

    def to_json(self) -> str:
        """Serialise this design exactly; :func:`arso.export.from_json` reads it back.

        Returns
        -------
        str
            JSON text.
        """
        from arso.export import to_json  # lazy, as in to_rust

        return to_json(self)

    def build(self, dtype: Dtype = "float64", *, bounds: Bounds | None = None) -> Runtime:
        """Construct the Rust runtime for this design.

        Parameters
        ----------
        dtype : {"float64", "float32"}, optional
            Scalar type of the runtime.
        bounds : Bounds, optional
            Ranges the estimator clamps encoder and current samples to before use.

        Returns
        -------
        arso._core.ActionReactionEstimator or arso._core.LinearObserver
            The estimator (DOB + RFOB + observer) for a reaction-force design; the bare
            ``LinearObserver`` for an encoder-output baseline (``dob is None``), to be run
            with ``u = [x_a, v_a, i_a]`` and ``y = x_a``.

        Raises
        ------
        ValueError
            If ``bounds`` is given for an encoder-output baseline.
        """
        # One place builds runtimes from matrices: the runtime configuration.
        return RuntimeConfig.from_design(self).build(dtype, bounds=bounds)


def _discrete_poles(poles: ArrayLike, dt: float, pole_domain: str) -> tuple[ComplexArray, ComplexArray | None]:
    """Validate requested poles (finite, stable in their domain) and map them to ``z``."""
    if pole_domain not in ("s", "z"):
        raise ValueError(f"pole_domain must be 's' or 'z', got {pole_domain!r}")
    p = pole_array(poles)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite, got {format_poles(p[~np.isfinite(p)])}")
    paired_poles(p, p.size)  # conjugate pairs, checked on the poles as given (not after exp)
    if pole_domain == "s":
        try:
            check_stable(p, "continuous")
        except ValueError as exc:
            if np.all((np.abs(p) < 1.0) & (p.real > 0.0)):
                raise ValueError(f"{exc}; they lie inside the unit circle: for discrete poles pass "
                                 "pole_domain='z'") from None
            raise
        return np.exp(p * dt), p
    check_stable(p, "discrete")
    return p, None


def check_realisable(dt: float, dob: DOBParams | None, rfob: RFOBParams | None) -> None:
    """ValueError (with a units hint) if the DOB or RFOB bandwidth is above the Nyquist rate of ``dt``."""
    if dob is not None:
        dob.gains(dt)
    if rfob is not None:
        rfob.pole(dt)


def check_gain(k: FloatArray, dt: float) -> None:
    """ValueError if every entry of the gain ``k`` is zero: such a design estimates nothing.

    It is what a bandwidth or sample time so small that every ``1 - exp(-g Ts)`` rounds to
    zero gives (e.g. ``dt=1e-300``).
    """
    if not np.any(k):
        raise ValueError(f"k: every gain is zero at dt = {dt!r} s (the poles do not move the estimate); is the "
                         "sample time in seconds, and the bandwidth in rad/s?")


def _check_observable(model: RuntimeModel) -> None:
    """ValueError naming the first unobservable mode of ``(phi, c)``, in ``z`` and as ``s = log(z)/Ts``."""
    n = model.nstates
    report = observability(LinearModel(model.phi, np.zeros((n, 1)), model.c, np.zeros((1, 1)), model.dt,
                                       model.state_names))
    if report.is_observable:
        return
    mode = report.unobservable[0]
    z = complex(mode.eigenvalue)
    s_txt = f", s = log(z)/Ts = {np.log(z) / model.dt:.6g} rad/s" if z != 0 else ""
    more = len(report.unobservable) - 1
    tail = f" ({more} more unobservable mode{'s' if more > 1 else ''})" if more else ""
    if np.all(np.abs(model.phi - np.eye(n)) <= 4.0 * np.finfo(np.float64).eps):
        tail += f"; Phi is the identity to double precision: dt = {model.dt!r} s is too short"
    raise ValueError(f"system: the design model (Phi, C) is unobservable: the {mode.name} (eigenvalue z = {z:.6g}"
                     f"{s_txt}) is invisible to the output, so no gain can move it{tail}")


def placed_design(model: RuntimeModel, poles: ArrayLike, *, method: str, form: Form, pole_domain: str = "s",
                  dob: DOBParams | None, rfob: RFOBParams | None, chain: MassSpringChain | None) -> ObserverDesign:
    """Place the poles of ``phi - K_pred c`` on a runtime model and wrap the result.

    Parameters
    ----------
    model : RuntimeModel
        The discrete model.
    poles : array_like of complex
        Desired poles, continuous (mapped by ``exp(p Ts)``) or discrete per ``pole_domain``.
    method : str
        Name recorded in the design.
    form : {"predictor", "current"}
        Form of the returned gain.
    pole_domain : {"s", "z"}, optional
        Domain of ``poles``.
    dob : DOBParams or None
        DOB recorded in the design.
    rfob : RFOBParams or None
        RFOB recorded in the design.
    chain : MassSpringChain or None
        Physical model recorded in the design.

    Returns
    -------
    ObserverDesign
        The design.

    Raises
    ------
    ValueError
        If ``form`` or ``pole_domain`` is unknown, the number of poles is wrong, a pole is
        not finite or not stable in its domain (``Re >= 0`` for ``"s"``, ``|z| >= 1`` for
        ``"z"``), or the model is unobservable (the message names the mode).
    TypeError
        If ``poles`` are not numbers.
    """
    check_form(form)
    dt = model.dt
    z_poles, s_poles = _discrete_poles(poles, dt, pole_domain)
    if z_poles.size != model.nstates:
        raise ValueError(f"poles must have {model.nstates} entries (one per state), got {z_poles.size}")
    _check_observable(model)
    placement = place_observer(model.phi, model.c, z_poles, state_names=model.state_names, shift=1.0,
                               domain="discrete")
    predictor = placement.gain
    k = predictor if form == "predictor" else scipy.linalg.solve(model.phi, predictor)
    check_gain(k, dt)
    check_realisable(dt, dob, rfob)
    return ObserverDesign(
        method=method, form=form, hold=model.hold, sample_time=dt, phi=model.phi, gamma0=model.gamma0,
        gamma1=model.gamma1, c=model.c, d=model.d, k=k, requested_poles=placement.requested,
        achieved_poles=placement.achieved, state_names=model.state_names, dob=dob, rfob=rfob, placement=placement,
        chain=chain,
        requested_poles_s=None if s_poles is None else match_poles(s_poles, np.log(placement.requested) / dt))


def design_arso(system: Any, poles: ArrayLike, dt: float, form: Form = "predictor", hold: Hold = "foh", *,
                pole_domain: str = "s", view: str = "plant", dob: DOBParams | None = None,
                rfob: RFOBParams | None = None) -> ObserverDesign:
    """Action-reaction state observer designed in discrete time for the runtime.

    The gain places ``eig(Phi - K_pred C)`` at ``exp(poles Ts)`` on the model discretised
    with the chosen input hold; the innovation compares ``f_hat`` with the *unfiltered*
    model force (see :func:`arso.lag.design_lag_compensated` for the version that models
    the DOB/RFOB lag).

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous plant-side model (inputs ``[x_a, v_a]``, output
        ``f_reac``; then ``dob`` is required).
    poles : array_like of complex
        One pole per state (``2N`` plant side, ``2N+2`` full), continuous in rad/s by
        default; repeated and complex poles are fine.
    dt : float
        Sample time ``Ts`` in s.
    form : {"predictor", "current"}, optional
        ``"predictor"`` (default): ``K`` is the predictor gain and ``step`` returns the
        estimate of ``x[k]`` from data up to ``k-1``; ``"current"``: ``K = K_c`` is the
        filter gain (predictor gain ``Phi K_c``) and ``step`` uses ``f_hat[k]``.
    hold : {"zoh", "foh"}, optional
        Hold of the ``x_a, v_a`` inputs. Default ``"foh"`` (the input is the actuator's
        continuous motion).
    pole_domain : {"s", "z"}, optional
        ``"s"``: ``poles`` are continuous and mapped by ``exp(p Ts)``; ``"z"``: they are
        the discrete poles themselves.
    view : {"plant", "full"}, optional
        Plant-side model (default) or the full system of the paper's experiment.
    dob : DOBParams, optional
        DOB of the estimator (default: the chain's actuator mass and force constant, 628
        rad/s, second order).
    rfob : RFOBParams, optional
        RFOB of the estimator (default 628 rad/s, no corrections).

    Returns
    -------
    ObserverDesign
        ``method="arso"``.

    Raises
    ------
    ValueError
        If an option is unknown, the number of poles is wrong, a pole is not finite or is
        unstable (``Re >= 0`` for ``pole_domain="s"``, ``|z| >= 1`` for ``"z"``; the message
        lists them), ``dob`` is missing for a plain model, or the pair ``(Phi, C)`` is
        unobservable (the message names the mode).
    TypeError
        If ``poles`` are not numbers.

    Examples
    --------
    >>> import numpy as np
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_arso(chain, [-300.0, -320.0], dt=1e-3)
    >>> design.method, design.nstates
    ('arso', 2)
    >>> np.abs(design.achieved_poles).round(4)  # exp(-300 Ts), exp(-320 Ts)
    array([0.7261, 0.7408])
    """
    dob, rfob = default_dob(system, dob), rfob or RFOBParams()
    check_realisable(dt, dob, rfob)  # first: a dt in ms would otherwise fail far from its cause
    model = runtime_model(system, dt, hold, view)
    return placed_design(model, poles, method="arso" if view == "plant" else "arso-full", form=form,
                         pole_domain=pole_domain, dob=dob, rfob=rfob,
                         chain=system if isinstance(system, MassSpringChain) else None)


# ---------------------------------------------------------------------------------------
# The paper's form


@dataclass(frozen=True, eq=False)
class PaperFormDesign:
    """Continuous ARSO gain in the paper's form (eq. 11), from :func:`design_paper_form`.

    Parameters
    ----------
    M : ndarray, shape (n, 1)
        Paper-form gain.
    state_gain : ndarray, shape (n, 1)
        Equivalent state-form gain ``M'``.
    requested_poles : ndarray of complex
        Requested continuous poles.
    achieved_poles : ndarray of complex
        Eigenvalues of the paper's error matrix with ``M``, paired with the requested ones.
    placement : ObserverPlacement
        Placement of ``M'`` on ``(A, C)``.
    A : ndarray, shape (n, n)
        State matrix.
    C : ndarray, shape (1, n)
        Equivalent output row ``-k L - c L A`` (signed per convention).
    observed : int
        Index of the observed position.
    stiffness : float
        ``k`` used.
    damping : float
        ``c`` used.
    convention : str
        ``"paper"`` or ``"opposite"``.
    state_names : tuple of str or None
        State names.
    chain : MassSpringChain or None
        The chain, when the design came from one.
    """

    M: FloatArray
    state_gain: FloatArray
    requested_poles: ComplexArray
    achieved_poles: ComplexArray
    placement: ObserverPlacement
    A: FloatArray
    C: FloatArray
    observed: int
    stiffness: float
    damping: float
    convention: str
    state_names: tuple[str, ...] | None = None
    chain: MassSpringChain | None = None

    @property
    def method(self) -> str:
        """Always ``"arso-paper-form"``."""
        return "arso-paper-form"

    def discretize(self, dt: float, hold: Hold = "zoh", form: Form = "predictor", *, dob: DOBParams | None = None,
                   rfob: RFOBParams | None = None) -> ObserverDesign:
        """Discretise the continuous observer into a runtime design (continuous design path).

        The continuous observer ``x_hat' = (A - M' C) x_hat + (B - M' D) u + M' y`` is
        discretised with ``y = f_hat`` held and ``u`` per ``hold``; matching it to the
        runtime form gives ``K = Gamma_y``, ``Phi = Phi_obs + K C``,
        ``Gamma0 = Gamma_obs,0 + K D``, ``Gamma1 = Gamma_obs,1``, so that
        ``eig(Phi - K C) = exp(eig(A - M' C) Ts)`` exactly.

        Parameters
        ----------
        dt : float
            Sample time in s.
        hold : {"zoh", "foh"}, optional
            Hold of ``x_a, v_a``.
        form : {"predictor", "current"}, optional
            Form of the runtime gain.
        dob : DOBParams, optional
            DOB (default from the chain).
        rfob : RFOBParams, optional
            RFOB (default 628 rad/s).

        Returns
        -------
        ObserverDesign
            ``method="arso-paper-form-discretized"``.

        Raises
        ------
        ValueError
            If the design did not come from a chain with ``x_1`` observed, or an option is
            unknown.
        """
        check_form(form)
        ch = self.chain
        if ch is None:
            raise ValueError("discretize needs a design made from a MassSpringChain")
        n = self.A.shape[0]
        if n == 2 * ch.nmasses and self.observed == 0:
            cont = plant_side_model(ch)
        elif n == 2 * ch.nmasses + 2 and self.observed == 2:
            cont = full_system_model(ch)
        else:
            raise ValueError("discretize needs x_1 as the observed position")
        if self.convention != "paper":
            raise ValueError("discretize needs convention 'paper' (the runtime's innovation is f_hat - f_model)")
        mp = self.state_gain
        # Observer as a system with inputs [u (3), y]; y is sampled, hence held.
        a_obs = cont.A - mp @ cont.C
        b_obs = np.hstack([cont.B - mp @ cont.D, mp])
        obs = LinearModel(a_obs, b_obs, np.zeros((1, n)), np.zeros((1, NU + 1)))
        phi_o, g0, g1 = c2d_hold(obs, dt, hold)
        g0[:, 2:] += g1[:, 2:]  # current and y columns: zero-order hold
        g1[:, 2:] = 0.0
        predictor = g0[:, NU:NU + 1]
        phi = phi_o + predictor @ cont.C
        gamma0 = g0[:, :NU] + predictor @ cont.D
        gamma1 = g1[:, :NU]
        requested = np.exp(self.requested_poles * dt)
        achieved = match_poles(scipy.linalg.eigvals(phi - predictor @ cont.C), requested)
        k = predictor if form == "predictor" else scipy.linalg.solve(phi, predictor)
        names = cont.state_names or tuple(f"s{i}" for i in range(n))
        return ObserverDesign(
            method="arso-paper-form-discretized", form=form, hold=hold, sample_time=float(dt), phi=phi,
            gamma0=gamma0, gamma1=gamma1, c=cont.C.copy(), d=cont.D.copy(), k=k, requested_poles=requested,
            achieved_poles=achieved, state_names=names, dob=default_dob(ch, dob), rfob=rfob or RFOBParams(),
            chain=ch, requested_poles_s=self.requested_poles)


def design_paper_form(system: Any, poles: ArrayLike, *, view: str = "plant", stiffness: float | None = None,
                      damping: float | None = None, observed: int | None = None,
                      convention: str = "paper") -> PaperFormDesign:
    """Paper-form gain ``M`` whose error matrix (eq. 14) has the given eigenvalues.

    Places ``M'`` on the state form ``(A, C = -k L - c L A)`` with
    :func:`arso.placement.place_observer` and maps it back with ``M = M' / (1 + c L M')``.

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous model (then ``stiffness`` and ``damping`` are required).
    poles : array_like of complex
        Continuous poles, one per state.
    view : {"plant", "full"}, optional
        For a chain: plant side (``2N`` states, default) or full system (``2N+2``).
    stiffness : float, optional
        ``k`` (default the chain's ``stiffness[0]``).
    damping : float, optional
        ``c`` (default the chain's ``damping[0]``).
    observed : int, optional
        Index of the observed position (default ``x_1``).
    convention : {"paper", "opposite"}, optional
        Sign convention, as in :func:`paper_error_matrix`.

    Returns
    -------
    PaperFormDesign
        ``M``, ``M'`` and the achieved eigenvalues of the paper's error matrix.

    Raises
    ------
    ValueError
        If the observed position's derivative is not a state (``L A`` is not a unit row,
        so the paper form is not the state form), the number of poles is wrong, a pole is
        not finite or has ``Re >= 0`` (the error dynamics must be stable), the pair is
        unobservable (the message names the mode), or an option is unknown.
    TypeError
        If ``poles`` are not numbers.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_paper_form(chain, [-300.0, -320.0])
    >>> design.M.ravel().round(6)
    array([  -1.299663, -171.268238])
    """
    if isinstance(system, MassSpringChain):
        if view not in ("plant", "full"):
            raise ValueError(f"view must be 'plant' or 'full', got {view!r}")
        n = 2 * system.nmasses + (2 if view == "full" else 0)
    else:
        n = as_model(system).nstates
    A, k, c, obs, names = _paper_setup(system, n, stiffness, damping, observed)
    ks, cs = _signed(k, c, convention)
    row = _unit_row(obs, n)
    la = row @ A
    j = int(np.argmax(np.abs(la)))
    if not (np.isclose(la[j], 1.0, rtol=1e-12, atol=0.0) and np.count_nonzero(la) == 1):
        raise ValueError("observed: the derivative of the observed position must be a state (L A a unit row)")
    C = (-ks * row - cs * la).reshape(1, n)
    placement = place_observer(A, C, poles, state_names=names, domain="continuous")
    M = state_gain_to_paper_gain(placement.gain, cs, row)
    err = paper_error_matrix(system, M, stiffness=k, damping=c, observed=obs, convention=convention)
    achieved = match_poles(scipy.linalg.eigvals(err), placement.requested)
    return PaperFormDesign(M=M, state_gain=placement.gain, requested_poles=placement.requested,
                           achieved_poles=achieved, placement=placement, A=A, C=C, observed=obs, stiffness=k,
                           damping=c, convention=convention, state_names=names,
                           chain=system if isinstance(system, MassSpringChain) else None)
