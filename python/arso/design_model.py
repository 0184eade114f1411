"""The discrete model an ARSO design is placed on: the runtime's form, with the estimator's
three input columns ``u = [x_a, v_a, i_a]`` (plant side or full system), from a chain or a
continuous plant-side model."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ._common import NU, FloatArray, Hold, check_hold
from .discretize import c2d_hold
from .models import LinearModel, MassSpringChain, as_model

__all__ = ["RuntimeModel", "runtime_model"]


@dataclass(frozen=True, eq=False, repr=False)
class RuntimeModel:
    """A discrete model in the runtime's form, with the estimator's input columns.

    ``x[k+1] = phi x[k] + gamma0 u[k] + gamma1 u[k+1] + gw w[k]``,
    ``y[k] = c x[k] + d u[k]``, ``u = [x_a, v_a, i_a]``.

    Parameters
    ----------
    phi : ndarray, shape (n, n)
        Transition matrix.
    gamma0, gamma1 : ndarray, shape (n, 3)
        Weights of ``u[k]`` and ``u[k+1]``.
    c : ndarray, shape (1, n)
        Output row.
    d : ndarray, shape (1, 3)
        Feed-through.
    dt : float
        Sample time in s.
    hold : {"zoh", "foh"}
        Hold assumed for the ``x_a, v_a`` columns (the current column is always a
        zero-order hold: the current really is held).
    state_names : tuple of str
        State names.
    gw : ndarray, shape (n, r)
        Weights of noise inputs ``w`` (may have zero columns).
    noise_names : tuple of str
        Names of the noise inputs.
    """

    phi: FloatArray
    gamma0: FloatArray
    gamma1: FloatArray
    c: FloatArray
    d: FloatArray
    dt: float
    hold: Hold
    state_names: tuple[str, ...]
    gw: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    noise_names: tuple[str, ...] = ()

    def __repr__(self) -> str:
        # The matrices would run to dozens of lines: the repr names the states; the fields hold the data.
        noise = f", noise inputs {', '.join(self.noise_names)}" if self.noise_names else ""
        return (f"RuntimeModel({self.phi.shape[0]} states {', '.join(self.state_names)}, dt={self.dt:g} s, "
                f"{self.hold} hold{noise})")

    @property
    def nstates(self) -> int:
        """Number of states."""
        return int(self.phi.shape[0])

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None, w: ArrayLike | None = None) -> tuple[FloatArray, FloatArray]:
        """Simulate the model.

        Parameters
        ----------
        u : array_like, shape (K, 3)
            Inputs ``u[0..K-1]``.
        x0 : array_like, shape (n,), optional
            Initial state (default zero).
        w : array_like, shape (K, r), optional
            Noise inputs (default zero).

        Returns
        -------
        x : ndarray, shape (K, n)
            States ``x[0..K-1]``.
        y : ndarray, shape (K,)
            Outputs.

        Raises
        ------
        ValueError
            If the shapes do not match.
        """
        uu = np.asarray(u, dtype=np.float64)
        if uu.ndim != 2 or uu.shape[1] != NU:
            raise ValueError(f"u must have shape (K, {NU}), got {uu.shape}")
        n, kk = self.nstates, uu.shape[0]
        x = np.zeros(n) if x0 is None else np.asarray(x0, dtype=np.float64).copy()
        if x.shape != (n,):
            raise ValueError(f"x0 must have shape ({n},), got {x.shape}")
        ww = None if w is None else np.asarray(w, dtype=np.float64)
        if ww is not None and ww.shape != (kk, self.gw.shape[1]):
            raise ValueError(f"w must have shape ({kk}, {self.gw.shape[1]}), got {ww.shape}")
        xs = np.zeros((kk, n))
        for k in range(kk):
            xs[k] = x
            if k + 1 < kk:
                x = self.phi @ x + self.gamma0 @ uu[k] + self.gamma1 @ uu[k + 1]
                if ww is not None:
                    x = x + self.gw @ ww[k]
        y = xs @ self.c[0] + uu @ self.d[0]
        return xs, y


def _runtime_from_continuous(model: LinearModel, dt: float, hold: Hold, current_column: bool) -> RuntimeModel:
    """Discretise a continuous 3-input model; the current column (2) always zero-order hold."""
    check_hold(hold)
    phi, g0, g1 = c2d_hold(model, dt, hold)
    if current_column:
        g0[:, 2] += g1[:, 2]
        g1[:, 2] = 0.0
    names = model.state_names or tuple(f"s{i}" for i in range(model.nstates))
    return RuntimeModel(phi, g0, g1, model.C.copy(), model.D.copy(), float(dt), hold, names, np.zeros((model.nstates, 0)))


def plant_side_model(system: Any) -> LinearModel:
    """Plant-side continuous model with the 3 estimator input columns."""
    if isinstance(system, MassSpringChain):
        p = system.plant_model()
    else:
        p = as_model(system)
        if p.isdiscrete:
            raise ValueError("system must be a continuous plant-side model (dt=None)")
        if p.ninputs != 2 or p.noutputs != 1:
            raise ValueError(f"system must be a plant-side model with inputs [x_a, v_a] and output f_reac, got "
                             f"{p.ninputs} inputs and {p.noutputs} outputs")
    n = p.nstates
    names = p.state_names or tuple(f"s{i}" for i in range(n))
    return LinearModel(p.A, np.hstack([p.B, np.zeros((n, 1))]), p.C, np.hstack([p.D, np.zeros((1, 1))]),
                       None, names, ("x_a", "v_a", "i_a"), ("f_reac",))


def full_system_model(chain: MassSpringChain) -> LinearModel:
    """Full-system model with the paper's measured-x_a force: y = f_reac, D on [x_a, v_a]."""
    f = chain.full_model(outputs=("f_reac",))
    n = f.nstates
    row = f.C.copy()
    d = np.zeros((1, NU))
    d[0, :2] = row[0, :2]
    row[0, :2] = 0.0  # the actuator part of f_reac uses the measured x_a, v_hat_a
    return LinearModel(f.A, np.hstack([np.zeros((n, 2)), f.B]), row, d, None, f.state_names,
                       ("x_a", "v_a", "i_a"), ("f_reac",))


def runtime_model(system: Any, dt: float, hold: Hold = "foh", view: str = "plant") -> RuntimeModel:
    """The discrete model an ARSO design is placed on, in the runtime's form.

    Parameters
    ----------
    system : MassSpringChain or model-like
        A chain, or a continuous plant-side model (inputs ``[x_a, v_a]``, output
        ``f_reac``).
    dt : float
        Sample time in s.
    hold : {"zoh", "foh"}, optional
        Hold of the ``x_a, v_a`` inputs (docs/design.md, "Input hold"). Default ``"foh"``.
    view : {"plant", "full"}, optional
        ``"plant"``: ``2N`` plant states, inputs ``x_a, v_a`` (columns 0, 1), output
        ``f_reac = C_f x + D_f u``. ``"full"`` (chain only): the ``2N+2`` states of the
        paper's experiment, input ``i_a`` (column 2), output ``f_reac`` with the measured
        ``x_a, v_hat_a`` in ``D`` (eq. 13 read literally).

    Returns
    -------
    RuntimeModel
        ``phi, gamma0, gamma1, c, d`` with three input columns.

    Raises
    ------
    ValueError
        If ``view`` is unknown, ``"full"`` is asked of a model that is not a chain, or the
        model has the wrong inputs/outputs.
    """
    if view == "plant":
        return _runtime_from_continuous(plant_side_model(system), dt, hold, current_column=False)
    if view == "full":
        if not isinstance(system, MassSpringChain):
            raise ValueError("view 'full' needs a MassSpringChain as system")
        return _runtime_from_continuous(full_system_model(system), dt, hold, current_column=True)
    raise ValueError(f"view must be 'plant' or 'full', got {view!r}")
