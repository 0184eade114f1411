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
_Corner = Literal["upper right", "upper left", "lower left", "lower right"]

_LABELS = {
    "radius": ("spectral radius of the true loop (-)", "Spectral radius of the true loop"),
    "abscissa": ("spectral abscissa ln(radius)/Ts (rad/s)", "Spectral abscissa of the true loop"),
    "estimator_radius": ("spectral radius of the estimator block (-)", "Spectral radius of the estimator block"),
    "error_gain": ("worst relative steady-state error of a state (fraction, -)", "Estimation error gain under mismatch"),
}

# Number formats of the nominal/worst markers: the ones `arso robustness` prints.
_FORMATS = {"radius": ".6f", "abscissa": ".2f", "estimator_radius": ".6f", "error_gain": ".4f"}


def _axes(ax: Axes | None) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure()
        if fig is None:
            raise ValueError("ax must belong to a figure")
        return fig, ax  # type: ignore[return-value]
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), layout="constrained")
    return fig, fig.add_subplot()


def _spread(result: RobustnessResult) -> str:
    """How far the cases depart from the nominal parameters, for the titles ("11 parameters within ±10 %")."""
    nominal = np.asarray(result.nominal, dtype=np.float64)
    samples = np.asarray(result.samples, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.abs(samples / nominal - 1.0)
    finite = rel[np.isfinite(rel)]
    count = f"{len(result.names)} parameter{'s' if len(result.names) != 1 else ''}"
    return f"{count} within ±{100.0 * float(np.max(finite)):.3g} %" if finite.size else count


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
        plant's own; ``"error_gain"`` (a fraction, as ``arso robustness`` prints it) is then
        the informative one.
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
    values = np.asarray(getattr(result, quantity), dtype=np.float64)
    nominal = {"radius": result.nominal_radius, "abscissa": float(np.log(result.nominal_radius) / result.dt),
               "estimator_radius": float(np.median(result.estimator_radius)) if result.cascade else float("nan"),
               "error_gain": result.nominal_error_gain}[quantity]
    fmt = _FORMATS[quantity]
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
        ax.axvline(nominal, color="k", linestyle="--", label=f"nominal {nominal:{fmt}}")
    if finite.any():
        worst = float(np.max(values[finite]))
        ax.axvline(worst, color="C3", linestyle=":", label=f"worst {worst:{fmt}}")
    if quantity in ("radius", "estimator_radius") and hi >= 1.0:
        ax.axvline(1.0, color="C3", linewidth=2.0, label="stability limit")
    label, title = _LABELS[quantity]
    ax.set_xlabel(label)
    ax.set_ylabel("number of cases")
    ax.set_title(f"{title}, {_spread(result)}\n({result.radius.size} cases, {100.0 * result.fraction_stable:.1f} % stable)")
    ax.legend(loc="best", fontsize="small")
    return fig


def plot_eigenvalue_cloud(result: RobustnessResult, *, domain: Literal["z", "s"] = "z", zoom: bool = True,
                          ax: Axes | None = None, **scatter: Any) -> Figure:
    """Eigenvalues of the true loop over all cases, with the nominal ones marked.

    Parameters
    ----------
    result : RobustnessResult
        Output of :func:`arso.robustness.robustness`.
    domain : {"z", "s"}, optional
        ``"z"`` (default): discrete eigenvalues with the unit circle. ``"s"``: their
        continuous equivalents ``ln(z) / Ts`` in rad/s (eigenvalues at ``z = 0``, from
        pure delays, are left out there).
    zoom : bool, optional
        Limit the view to the slow eigenvalues, the ones that decide stability and
        convergence (default True): in ``"z"`` the part of the plane with ``|z| >= 0.5``
        that holds eigenvalues, with the unit-circle arc through it; in ``"s"`` real parts
        down to ten times the slowest nominal one. Eigenvalues outside the view are counted
        in the title.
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

    from matplotlib.collections import PathCollection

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
    everything = np.concatenate([mc, vx, nom])
    view = _zoomed(everything, nom, domain) if zoom else None
    if domain == "z":
        t = np.linspace(0.0, 2.0 * np.pi, 4001)
        ax.plot(np.cos(t), np.sin(t), color="C3", linewidth=0.8, label="unit circle")
        ax.set_xlabel("Re z (-)")
        ax.set_ylabel("Im z (-)")
        if view is None:
            ax.set_aspect("equal", adjustable="datalim")
    else:
        ax.axvline(0.0, color="C3", linewidth=0.8, label="stability limit")
        ax.set_xlabel("Re s (1/s)")
        ax.set_ylabel("Im s (rad/s)")
    title = f"Eigenvalues of the true loop, {_spread(result)}"
    cases = f"{result.radius.size} cases"
    if view is not None:
        (x0, x1), (y0, y1) = view
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        hidden = int(np.sum((everything.real < x0) | (everything.real > x1) | (everything.imag < y0)
                            | (everything.imag > y1)))
        cases += f"; zoomed to the slow ones, {hidden} of {everything.size} outside"
    ax.set_title(f"{title}\n({cases})")
    drawn = everything if domain == "s" else np.concatenate([everything, np.exp(1j * t)])
    legend = ax.legend(loc=_emptiest_corner(ax, drawn.real, drawn.imag), fontsize="small")
    # The cloud's faint 4-point dots would make faint keys: draw the keys opaque and larger.
    for handle in legend.legend_handles:
        if isinstance(handle, PathCollection):
            handle.set_alpha(1.0)
            handle.set_sizes([20.0])
    return fig


def _emptiest_corner(ax: Axes, x: np.ndarray, y: np.ndarray) -> _Corner:
    """The legend corner of ``ax`` (in its current view) that covers the fewest of the points ``(x, y)``.

    Matplotlib's ``loc="best"`` makes the same choice by testing every vertex of every
    artist against each candidate box, once per draw: with the ~10⁵ eigenvalues of
    ``arso robustness --samples 10000`` that took 1.3 s of the command's 5.5 s. Counting
    the points in four corner boxes of 40 % x 35 % of the axes takes milliseconds. Ties go
    to the first of upper right, upper left, lower left, lower right (``"best"``'s order).

    Examples
    --------
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().add_subplot()
    >>> ax.set_xlim(0, 1); ax.set_ylim(0, 1)  # doctest: +ELLIPSIS
    (...)
    >>> _emptiest_corner(ax, np.array([0.9, 0.1]), np.array([0.9, 0.9]))
    'lower left'
    """
    ax.autoscale_view()
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    u = (np.asarray(x, dtype=np.float64) - x0) / (x1 - x0)
    v = (np.asarray(y, dtype=np.float64) - y0) / (y1 - y0)
    right, left, top, bottom = u >= 0.6, u <= 0.4, v >= 0.65, v <= 0.35
    inside = (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (v <= 1.0)
    corners: dict[_Corner, np.ndarray] = {"upper right": right & top, "upper left": left & top, "lower left": left & bottom,
               "lower right": right & bottom}
    return min(corners, key=lambda corner: int(np.count_nonzero(corners[corner] & inside)))


def _zoomed(points: np.ndarray, nominal: np.ndarray, domain: str) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """Axis limits around the slow eigenvalues (see :func:`plot_eigenvalue_cloud`)."""
    if domain == "z":
        slow = points[np.abs(points) >= 0.5]
    else:
        reference = float(np.max(np.abs(nominal.real))) if nominal.size else 0.0
        slowest = float(np.min(np.abs(nominal.real))) if nominal.size else 0.0
        limit = 10.0 * slowest if slowest > 0.0 else reference
        slow = points[points.real >= -limit]
    if slow.size == 0:
        return None
    xr = (float(np.min(slow.real)), float(np.max(slow.real)))
    if domain == "z":
        xr = (xr[0], max(xr[1], 1.0))  # keep the stability limit z = 1 in view
    else:
        xr = (xr[0], max(xr[1], 0.0))
    yr = (float(np.min(slow.imag)), float(np.max(slow.imag)))
    pad_x = 0.08 * max(xr[1] - xr[0], 1e-6)
    pad_y = 0.08 * max(yr[1] - yr[0], 1e-6)
    return (xr[0] - pad_x, xr[1] + pad_x), (yr[0] - pad_y, yr[1] + pad_y)
