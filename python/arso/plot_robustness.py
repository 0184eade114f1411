"""Plots of a :class:`arso.robustness.RobustnessResult`: a histogram and an eigenvalue cloud.

matplotlib is imported inside the functions; each returns its Figure (created without
pyplot when no axes are given, so nothing is left open in a global figure manager).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from .robustness import RobustnessResult

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["plot_histogram", "plot_eigenvalue_cloud"]

Quantity = Literal["radius", "abscissa", "estimator_radius", "error_gain"]

_LABELS = {
    "radius": ("spectral radius of the true loop (-)", "Spectral radius of the true loop"),
    "abscissa": ("spectral abscissa ln(radius)/Ts (rad/s)", "Spectral abscissa of the true loop"),
    "estimator_radius": ("spectral radius of the estimator block (-)", "Spectral radius of the estimator block"),
    "error_gain": ("worst relative steady-state error of a state (%)", "Estimation error gain under mismatch"),
}


def _axes(ax: Axes | None) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure()
        if fig is None:
            raise ValueError("ax must belong to a figure")
        return fig, ax  # type: ignore[return-value]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    return fig, fig.add_subplot()


def plot_histogram(result: RobustnessResult, quantity: Quantity = "radius", *, bins: int = 40,
                   ax: Axes | None = None) -> Figure:
    """Histogram of one robustness quantity over the evaluated cases.

    Monte Carlo draws and interval vertices are stacked in two colours; the nominal value
    and the worst case are marked by vertical lines.

    Parameters
    ----------
    result : RobustnessResult
        Output of :func:`arso.robustness.robustness`.
    quantity : {"radius", "abscissa", "estimator_radius", "error_gain"}, optional
        What to histogram (default ``"radius"``). For a cascade (no estimate feedback) the
        estimator radius is the same in every case and the spread of ``"radius"`` is the
        plant's own; ``"error_gain"`` (plotted in %) is then the informative one.
    bins : int, optional
        Number of bins (default 40).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in (default: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        If ``quantity`` is unknown, ``bins`` is not positive, or ``ax`` has no figure.
    """
    if quantity not in _LABELS:
        raise ValueError(f"quantity must be one of {', '.join(_LABELS)}, got {quantity!r}")
    if int(bins) < 1:
        raise ValueError(f"bins must be positive, got {bins!r}")
    scale = 100.0 if quantity == "error_gain" else 1.0
    values = np.asarray(getattr(result, quantity), dtype=np.float64) * scale
    nominal = {"radius": result.nominal_radius, "abscissa": float(np.log(result.nominal_radius) / result.dt),
               "estimator_radius": float(np.median(result.estimator_radius)) if result.cascade else float("nan"),
               "error_gain": result.nominal_error_gain}[quantity] * scale
    fig, ax = _axes(ax)
    finite = np.isfinite(values)
    groups = [values[finite & ~result.is_vertex], values[finite & result.is_vertex]]
    lo, hi = (float(np.min(values[finite])), float(np.max(values[finite]))) if finite.any() else (0.0, 1.0)
    if hi <= lo:
        pad = max(abs(lo) * 1e-9, 1e-12)
        lo, hi = lo - pad, hi + pad
    ax.hist(groups, bins=int(bins), range=(lo, hi), stacked=True,
            label=[f"Monte Carlo ({groups[0].size})", f"vertices ({groups[1].size})"], color=["0.6", "C0"])
    if np.isfinite(nominal):
        ax.axvline(nominal, color="k", linestyle="--", label=f"nominal {nominal:.6g}")
    if finite.any():
        worst = float(np.max(values[finite]))
        ax.axvline(worst, color="C3", linestyle=":", label=f"worst {worst:.6g}")
    if quantity in ("radius", "estimator_radius") and hi >= 1.0:
        ax.axvline(1.0, color="C3", linewidth=2.0, label="stability limit")
    label, title = _LABELS[quantity]
    ax.set_xlabel(label)
    ax.set_ylabel("number of cases")
    ax.set_title(f"{title} ({100.0 * result.fraction_stable:.1f} % stable)")
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_eigenvalue_cloud(result: RobustnessResult, *, domain: Literal["z", "s"] = "z", ax: Axes | None = None,
                          **scatter: Any) -> Figure:
    """Eigenvalues of the true loop over all cases, with the nominal ones marked.

    Parameters
    ----------
    result : RobustnessResult
        Output of :func:`arso.robustness.robustness`.
    domain : {"z", "s"}, optional
        ``"z"`` (default): discrete eigenvalues with the unit circle. ``"s"``: their
        continuous equivalents ``ln(z) / Ts`` in rad/s (eigenvalues at ``z = 0``, from
        pure delays, are left out there).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in (default: a new figure).
    **scatter : dict
        Passed to ``Axes.scatter`` for the cloud (e.g. ``s``, ``alpha``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Raises
    ------
    ValueError
        If ``domain`` is unknown or ``ax`` has no figure.
    """
    if domain not in ("z", "s"):
        raise ValueError(f"domain must be 'z' or 's', got {domain!r}")

    def mapped(z: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=np.complex128).ravel()
        if domain == "z":
            return z
        z = z[np.abs(z) > 1e-12]
        return np.log(z) / result.dt

    fig, ax = _axes(ax)
    mc = mapped(result.eigenvalues[~result.is_vertex])
    vx = mapped(result.eigenvalues[result.is_vertex])
    nom = mapped(result.nominal_eigenvalues)
    opts = {"s": 4.0, "alpha": 0.3, "linewidths": 0.0, **scatter}
    if mc.size:
        ax.scatter(mc.real, mc.imag, color="0.5", label="Monte Carlo", **opts)
    if vx.size:
        ax.scatter(vx.real, vx.imag, color="C0", label="vertices", **opts)
    ax.scatter(nom.real, nom.imag, marker="x", color="k", s=30.0, label="nominal")
    if domain == "z":
        t = np.linspace(0.0, 2.0 * np.pi, 721)
        ax.plot(np.cos(t), np.sin(t), color="C3", linewidth=0.8, label="unit circle")
        ax.set_xlabel("Re z (-)")
        ax.set_ylabel("Im z (-)")
        ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.axvline(0.0, color="C3", linewidth=0.8, label="stability limit")
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
    ax.set_title(f"Eigenvalues of the true loop over {result.radius.size} cases")
    ax.legend(loc="best", fontsize="small")
    return fig
