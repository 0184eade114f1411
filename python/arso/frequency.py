"""The whole estimator as one discrete LTI system, and its frequency response.

The runtime chain (disturbance observer, reaction force observer, linear observer; see
``docs/runtime.md``) is linear in ``[x_a, i_a]`` once the RFOB's Coulomb term is zero, so
it is exactly a discrete state-space system from the encoder position and the commanded
current to the estimates. Its frequency response shows how encoder quantisation and
current noise reach each estimate, and lets designs be compared in the frequency domain.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from arso._common import FloatArray, ComplexArray
from arso.runtime import RuntimeConfig
from arso.models import LinearModel

__all__ = ["estimator_system", "frequency_response", "plot_estimator_bode"]


INPUT_NAMES = ("x_a", "i_a")
INPUT_UNITS = {"x_a": "m", "i_a": "A"}


class _Affine:
    """Signals as rows of a linear map of ``z = [X[k]; w[k]]`` (state, then input).

    Composing the blocks' per-sample equations on these rows gives the state-space
    matrices directly, in the same order of operations as the runtime.
    """

    def __init__(self, nz: int) -> None:
        self.nz = nz

    def unit(self, index: int) -> FloatArray:
        row = np.zeros(self.nz)
        row[index] = 1.0
        return row

    def block(self, start: int, size: int) -> FloatArray:
        return np.eye(self.nz)[start:start + size]


def dob_matrices(cfg: RuntimeConfig) -> tuple[FloatArray, FloatArray, FloatArray, float, float]:
    """The runtime DOB's nominal model and gains: ``Phi, Gamma_i, Lc, beta, gamma``."""
    assert cfg.dob is not None
    phi, gam = cfg.dob.model(cfg.sample_time)
    gains = cfg.dob.gains(cfg.sample_time)
    return phi, gam, np.array(gains.filter_gain, dtype=np.float64), gains.beta, gains.gamma


def estimator_system(design: Any) -> LinearModel:
    """The estimator (DOB, RFOB and observer) as a discrete LTI system.

    Parameters
    ----------
    design : ObserverDesign, RuntimeConfig or mapping
        The design (see :meth:`arso.export.RuntimeConfig.from_design`). An encoder-output
        design (``dob is None``) gives its observer fed ``u = [x_a, 0, i_a]``, ``y = x_a``.

    Returns
    -------
    LinearModel
        Discrete model (``dt`` = the sample time) with inputs ``x_a`` (m) and ``i_a``
        (A) at sample ``k`` and outputs the estimates the runtime returns at sample ``k``
        (named ``<state>_hat``). Its states are the DOB state, ``i_a[k-1]``, the RFOB
        filter and the observer's state. Its response from zero state equals the
        runtime's for inputs that start at zero (``x_a[0] = 0``: the runtime's first
        sample sets the DOB position to ``x_a[0]``) and a zero initial estimate ``x0``;
        otherwise they differ by the runtime's free response.

    Raises
    ------
    ValueError
        If the design's RFOB has Coulomb friction (not linear), or the design is invalid.

    Examples
    --------
    >>> import numpy as np, arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> design = arso.design_arso(chain, [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j,
    ...                                   -100 + 150j, -100 - 150j], 1e-3)
    >>> sys = estimator_system(design)
    >>> sys.input_names, sys.output_names[:2], sys.dt
    (('x_a', 'i_a'), ('x1_hat', 'v1_hat'), 0.001)
    >>> bool(np.max(np.abs(np.linalg.eigvals(sys.A))) < 1.0)
    True
    """
    cfg = RuntimeConfig.from_design(design)
    n = cfg.nstates
    names = tuple(cfg.state_names) if cfg.state_names else tuple(f"s{j}" for j in range(n))
    outputs = tuple(f"{name}_hat" for name in names)
    if cfg.dob is None:
        return _encoder_system(cfg, outputs)
    assert cfg.rfob is not None
    rfob = cfg.rfob
    if rfob.coulomb != 0.0:
        raise ValueError(f"design.rfob.coulomb must be 0 for a linear system (Coulomb friction is not linear), "
                         f"got {rfob.coulomb!r} N")
    phi_d, gam_d, lc, beta, gamma = dob_matrices(cfg)
    order = phi_d.shape[0]
    ts = cfg.sample_time
    # z = [s (order), i_prev, y_rfob, xi (n) | x_a, i_a]
    i_s, i_q, i_y, i_xi = 0, order, order + 1, order + 2
    nx_total = order + 2 + n
    z = _Affine(nx_total + 2)
    s_old, q, y_old = z.block(i_s, order), z.unit(i_q), z.unit(i_y)
    xi, x_a, i_a = z.block(i_xi, n), z.unit(nx_total), z.unit(nx_total + 1)

    # DOB (docs/runtime.md): prior, innovation, posterior.
    s_prior = phi_d @ s_old + np.outer(gam_d, q)
    e = x_a - s_prior[0]
    s_new = s_prior + np.outer(lc, e)
    if order == 2:
        v_hat, d_hat = s_new[1] + gamma * e, beta * e
    else:
        v_hat, d_hat = s_new[1], s_new[2]

    # RFOB: low-pass of d + dkf i_prev - b v + G dm v, minus G dm v.
    a = float(np.exp(-rfob.bandwidth * ts))
    momentum = (1.0 - a) / (a * ts) * rfob.mass_error * v_hat
    w = d_hat + rfob.force_constant_error * q - rfob.viscous * v_hat + momentum
    y_new = a * y_old + (1.0 - a) * w
    f_hat = y_new - momentum

    u = np.vstack([x_a, v_hat, i_a])
    estimate, xi_new = _observer(cfg, xi, u, f_hat)
    nxt = np.vstack([s_new, i_a, y_new, xi_new])
    states = tuple(f"dob_{j}" for j in range(order)) + ("i_prev", "rfob") + tuple(f"obs_{name}" for name in names)
    return LinearModel(nxt[:, :nx_total], nxt[:, nx_total:], estimate[:, :nx_total], estimate[:, nx_total:], ts,
                       states, INPUT_NAMES, outputs)


def _observer(cfg: RuntimeConfig, xi: FloatArray, u: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The linear observer's returned estimate and next state (rows over ``z``)."""
    x_prior = xi + cfg.gamma1 @ u
    r = y - cfg.c @ x_prior - cfg.d @ u
    if cfg.form == "predictor":
        return x_prior, cfg.phi @ x_prior + cfg.gamma0 @ u + cfg.k @ r.reshape(1, -1)
    x_post = x_prior + cfg.k @ r.reshape(1, -1)
    return x_post, cfg.phi @ x_post + cfg.gamma0 @ u


def _encoder_system(cfg: RuntimeConfig, outputs: tuple[str, ...]) -> LinearModel:
    n = cfg.nstates
    z = _Affine(n + 2)
    xi, x_a, i_a = z.block(0, n), z.unit(n), z.unit(n + 1)
    u = np.vstack([x_a, np.zeros(n + 2), i_a])
    estimate, xi_new = _observer(cfg, xi, u, x_a)
    names = tuple(f"obs_{name[:-4]}" for name in outputs)
    return LinearModel(xi_new[:, :n], xi_new[:, n:], estimate[:, :n], estimate[:, n:], cfg.sample_time,
                       names, INPUT_NAMES, outputs)


def _estimate_unit(name: str) -> str:
    """Unit of an estimate from its state name: positions ``x...``/``e_x``, velocities
    ``v...``/``e_v``, forces ``f...``."""
    base = name.removesuffix("_hat").removeprefix("e_")
    return {"x": "m", "v": "(m/s)", "f": "N"}.get(base[:1], "unit")


def _is_plant_estimate(name: str) -> bool:
    return re.fullmatch(r"[xv]\d+_hat", name) is not None


def frequency_response(system: LinearModel, frequencies: ArrayLike) -> ComplexArray:
    """Frequency response ``H(e^{j w Ts})`` of a discrete model at frequencies in Hz.

    Parameters
    ----------
    system : LinearModel
        Discrete model (``dt`` set), e.g. from :func:`estimator_system`.
    frequencies : array_like, shape (nf,)
        Frequencies in Hz, positive (up to the Nyquist frequency ``1 / (2 dt)``).

    Returns
    -------
    ndarray of complex, shape (nf, p, m)
        ``C (zI - A)^-1 B + D`` at ``z = exp(2j pi f dt)``.

    Raises
    ------
    ValueError
        If ``system`` is continuous or a frequency is not positive and finite.

    Examples
    --------
    >>> import numpy as np
    >>> from arso.models import LinearModel
    >>> lowpass = LinearModel([[0.5]], [[0.5]], [[1.0]], [[0.0]], dt=1e-3)
    >>> abs(frequency_response(lowpass, [1e-3])[0, 0, 0]).round(6)
    np.float64(1.0)
    """
    if system.dt is None:
        raise ValueError("system must be discrete (dt set), got a continuous model")
    f = np.asarray(frequencies, dtype=np.float64).reshape(-1)
    if f.size == 0 or not np.all(np.isfinite(f) & (f > 0.0)):
        raise ValueError("frequencies must be positive finite values in Hz")
    z = np.exp(2j * np.pi * f * system.dt)
    n = system.A.shape[0]
    # Direct solves: scipy.signal's freqresp handles single-input single-output systems only.
    eye = np.eye(n)
    out = np.empty((f.size, system.C.shape[0], system.B.shape[1]), dtype=np.complex128)
    for j, zj in enumerate(z):
        out[j] = system.C @ np.linalg.solve(zj * eye - system.A, system.B) + system.D
    return out


def plot_estimator_bode(design: Any, outputs: Sequence[str] | None = None, *,
                        frequencies: ArrayLike | None = None, ax: Any = None) -> Any:
    """Bode magnitude plots of the estimator from ``x_a`` and ``i_a`` to its estimates.

    Parameters
    ----------
    design : ObserverDesign, RuntimeConfig or LinearModel
        A design (passed to :func:`estimator_system`) or an already built system.
    outputs : sequence of str, optional
        Output names to draw (default: the plant's positions and velocities, ``x1_hat``,
        ``v1_hat``, ...; all outputs when there are none of those).
    frequencies : array_like, optional
        Frequencies in Hz (default 300 log-spaced points from 0.1 Hz to Nyquist).
    ax : sequence of two matplotlib Axes, optional
        Axes for the ``x_a`` and ``i_a`` panels (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure: one panel per input, gain in dB of (estimate unit) per (input unit)
        against frequency in Hz.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> design = arso.design_arso(chain, [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j,
    ...                                   -100 + 150j, -100 - 150j], 1e-3)
    >>> fig = plot_estimator_bode(design, ["x1_hat", "x3_hat"])
    >>> [a.get_xlabel() for a in fig.axes]
    ['frequency (Hz)', 'frequency (Hz)']
    """
    import matplotlib.pyplot as plt

    system = design if isinstance(design, LinearModel) else estimator_system(design)
    if system.dt is None:
        raise ValueError("design must give a discrete system (dt set)")
    names = tuple(system.output_names or (f"y{j}" for j in range(system.C.shape[0])))
    if outputs is None:
        chosen = [name for name in names if _is_plant_estimate(name)] or list(names)
    else:
        chosen = list(outputs)
    unknown = [name for name in chosen if name not in names]
    if unknown:
        raise ValueError(f"outputs must be among {list(names)}, got {unknown}")
    nyquist = 0.5 / system.dt
    f = np.geomspace(0.1, nyquist * 0.999, 300) if frequencies is None else np.asarray(frequencies, dtype=np.float64)
    h = frequency_response(system, f)
    inputs = tuple(system.input_names or INPUT_NAMES)
    if ax is None:
        fig, axes = plt.subplots(1, len(inputs), figsize=(5.0 * len(inputs), 3.8), constrained_layout=True)
        axes = np.atleast_1d(axes)
    else:
        axes = np.atleast_1d(ax)
        fig = axes[0].figure
    for col, (panel, name_in) in enumerate(zip(axes, inputs)):
        unit_in = INPUT_UNITS.get(name_in, "unit")
        for name in chosen:
            row = names.index(name)
            mag = np.abs(h[:, row, col])
            panel.semilogx(f, 20.0 * np.log10(np.maximum(mag, 1e-300)),
                           label=f"{name} ({_estimate_unit(name)}/{unit_in})")
        panel.set_xlabel("frequency (Hz)")
        panel.set_ylabel("gain (dB)")
        panel.set_title(f"from {name_in} ({unit_in})")
        panel.grid(True, which="both", alpha=0.3)
        # Outside the axes: the curves fill the panel.
        panel.legend(fontsize="small", loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3)
    return fig
