"""The designed observer, :class:`ObserverDesign`, ready for the runtime.

It holds the matrices of the runtime's generic linear observer (docs/runtime.md)
``x_hat[k+1] = Phi x_hat[k] + Gamma0 u[k] + Gamma1 u[k+1] + K (y[k] - C x_hat[k] - D u[k])``
with the estimator's three input columns ``u[k] = [x_a[k], v_hat_a[k], i_a[k]]`` and
output ``y[k] = f_hat_reac[k]``, plus the DOB and RFOB parameters, the sample time, the
form (``"predictor"``: ``K`` is the predictor gain; ``"current"``: ``K`` is the filter gain
``K_c``, the predictor gain being ``Phi K_c``), the input hold and the requested and
achieved poles. ``build()`` constructs the Rust runtime; ``to_rust`` and ``to_json``
export it (:mod:`arso.export`).
"""

from __future__ import annotations

import os
import pathlib
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ._common import ComplexArray, FloatArray, Form, Hold
from .design_model import RuntimeModel
from .export import json_class, to_json, to_rust
from .models import MassSpringChain
from .placement import ObserverPlacement
from .runtime import Bounds, DOBParams, Dtype, RFOBParams, Runtime, RuntimeConfig

__all__ = ["ObserverDesign"]


def default_filters(system: Any, dob: DOBParams | None, rfob: RFOBParams | None) -> tuple[DOBParams, RFOBParams]:
    """``dob`` and ``rfob``, or the defaults: the chain's actuator in the DOB, a 628 rad/s RFOB."""
    if dob is None:
        if not isinstance(system, MassSpringChain):
            raise ValueError("dob must be given when system is not a MassSpringChain (its mass and force constant "
                             "are unknown)")
        dob = DOBParams(system.actuator_mass, system.force_constant)
    return dob, rfob or RFOBParams()


@json_class
@dataclass(frozen=True, eq=False, repr=False)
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

    def __repr__(self) -> str:
        # Every matrix would run to dozens of lines: the repr says what the design is; the fields hold the data.
        poles = "Kalman gain" if self.requested_poles is None else f"{self.requested_poles.size} poles placed"
        radius = float(np.max(np.abs(np.linalg.eigvals(self.error_matrix)))) if self.nstates else 0.0
        return (f"ObserverDesign({self.method!r}, {self.nstates} states, {self.form} form, {self.hold} hold, "
                f"dt={self.sample_time:g} s, y={self.output}, {poles}, error spectral radius {radius:.6g})")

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
        return to_rust(self, path, scalar=scalar, name=name, bounds=bounds)

    def to_json(self) -> str:
        """Serialise this design exactly; :func:`arso.export.from_json` reads it back.

        Returns
        -------
        str
            JSON text.
        """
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


def model_design(model: RuntimeModel, k: FloatArray, *, method: str, form: Form, requested_poles: ComplexArray | None,
                 achieved_poles: ComplexArray, dob: DOBParams | None, rfob: RFOBParams | None,
                 chain: MassSpringChain | None, **extra: Any) -> ObserverDesign:
    """The design of gain ``k`` on the runtime model ``model``, its gain and filters checked.

    ``extra`` holds the optional fields of :class:`ObserverDesign` (``placement``,
    ``covariance``, ``output``, ...).
    """
    check_gain(k, model.dt)
    check_realisable(model.dt, dob, rfob)
    return ObserverDesign(
        method=method, form=form, hold=model.hold, sample_time=model.dt, phi=model.phi, gamma0=model.gamma0,
        gamma1=model.gamma1, c=model.c, d=model.d, k=k, requested_poles=requested_poles,
        achieved_poles=achieved_poles, state_names=model.state_names, dob=dob, rfob=rfob, chain=chain, **extra)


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

