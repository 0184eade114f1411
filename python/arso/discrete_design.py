"""The discrete ARSO design: poles placed on the runtime model, :func:`design_arso`."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from ._common import ComplexArray, Form, Hold, check_form
from .design_model import RuntimeModel, runtime_model
from .models import LinearModel, MassSpringChain
from .observability import observability
from .observer_design import ObserverDesign, check_realisable, default_filters, model_design
from .placement import check_stable, format_poles, match_poles, paired_poles, place_observer, pole_array
from .runtime import DOBParams, RFOBParams

__all__ = ["design_arso"]


def _discrete_poles(poles: ArrayLike, dt: float, pole_domain: str) -> tuple[ComplexArray, ComplexArray | None]:
    """Validate requested poles (finite, stable in their domain) and map them to ``z``."""
    if pole_domain not in ("s", "z"):
        raise ValueError(f"pole_domain must be 's' or 'z', got {pole_domain!r}")
    p = pole_array(poles)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"poles must be finite, got {format_poles(p[~np.isfinite(p)])}")
    paired_poles(p, p.size)  # conjugate pairs, checked on the poles as given (not after exp)
    if pole_domain == "s":
        check_stable(p, "continuous", discrete_remedy="for discrete poles pass pole_domain='z'")
        return np.exp(p * dt), p
    check_stable(p, "discrete", continuous_remedy="for continuous poles pass pole_domain='s' (the default)")
    return p, None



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
    UnstablePolesError
        If a pole is not stable in its domain (``Re >= 0`` for ``"s"``, ``|z| >= 1`` for
        ``"z"``); a ``ValueError`` carrying the poles and the domain.
    ValueError
        If ``form`` or ``pole_domain`` is unknown, the number of poles is wrong, a pole is
        not finite, or the model is unobservable (the message names the mode).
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
    return model_design(
        model, k, method=method, form=form, requested_poles=placement.requested, achieved_poles=placement.achieved,
        dob=dob, rfob=rfob, chain=chain, placement=placement,
        requested_poles_s=None if s_poles is None else match_poles(s_poles, np.log(placement.requested) / dt))


def design_arso(system: Any, poles: ArrayLike, dt: float, form: Form = "current", hold: Hold = "foh", *,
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
    form : {"current", "predictor"}, optional
        ``"current"`` (default, as in every design function): ``K = K_c`` is the filter
        gain (predictor gain ``Phi K_c``) and ``step`` returns the estimate of ``x[k]``
        using ``f_hat[k]``; ``"predictor"``: ``K`` is the predictor gain and ``step``
        returns the estimate of ``x[k]`` from data up to ``k-1``.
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
    UnstablePolesError
        If a pole is unstable (``Re >= 0`` for ``pole_domain="s"``, ``|z| >= 1`` for
        ``"z"``); a ``ValueError`` whose message lists them and, when every pole looks
        like the other domain's, names the ``pole_domain`` to pass.
    ValueError
        If an option is unknown, the number of poles is wrong, a pole is not finite,
        ``dob`` is missing for a plain model, or the pair ``(Phi, C)`` is unobservable
        (the message names the mode).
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
    >>> np.abs(design.achieved_poles).round(4)  # exp(-320 Ts), exp(-300 Ts)
    array([0.7261, 0.7408])
    """
    dob, rfob = default_filters(system, dob, rfob)
    check_realisable(dt, dob, rfob)  # first: a dt in ms would otherwise fail far from its cause
    model = runtime_model(system, dt, hold, view)
    return placed_design(model, poles, method="arso" if view == "plant" else "arso-full", form=form,
                         pole_domain=pole_domain, dob=dob, rfob=rfob,
                         chain=system if isinstance(system, MassSpringChain) else None)
