"""Figures: states with their estimates (the paper's Fig. 4 and 5), reaction force, comparison summary.

matplotlib is imported inside each function, so ``import arso`` never needs it; every
function returns its Figure and saves nothing unless asked to.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from arso.designs import DOBParams, RFOBParams

    from arso.compare import Comparison
    from arso.simulate import SimulationResult

__all__ = ["plot_estimates", "plot_experiments", "plot_reaction_force", "plot_summary"]

# Floor of the log-scale error panels, % of peak-to-peak (an exact zero has no logarithm).
_ERROR_FLOOR_PCT = 1e-4

# Mathtext: a combining hat (f̂) is lost in most fonts.
_F = r"$f_\mathrm{reac}$"
_F_HAT = r"$\hat{f}_\mathrm{reac}$"
# Truth solid black, the estimate dashed in its estimator's family colour (method_colours):
# told apart by the line style in grey-scale print too.
_TRUE = {"color": "black", "linewidth": 1.4, "label": "actual"}
_EST = {"linewidth": 1.3, "linestyle": "--", "label": "estimated"}
# The error panels' convergence time and evaluation window (the window of the worst error).
_CONVERGED: dict[str, Any] = {"color": "tab:purple", "linestyle": ":", "linewidth": 1.2}
_EVAL_WINDOW: dict[str, Any] = {"color": "0.85", "alpha": 0.5, "linewidth": 0}


def _pyplot() -> Any:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _fixed_layout(fig: Figure, *, left: float, right: float, bottom: float, top: float, wspace: float = 0.0,
                  hspace: float = 0.0) -> None:
    """Margins and gaps between the panels in inches, set once.

    Constrained layout measured every label again on each draw, about a quarter of the
    figures' drawing time; fixed margins in inches keep the same look at any figure size.
    """
    width, height = fig.get_size_inches()
    grid = fig.axes[0].get_gridspec()
    assert grid is not None  # every figure here is a grid of subplots
    nrows, ncols = grid.get_geometry()
    panel_w = (width - left - right - (ncols - 1) * wspace) / ncols
    panel_h = (height - top - bottom - (nrows - 1) * hspace) / nrows
    fig.subplots_adjust(left=left / width, right=1.0 - right / width, bottom=bottom / height, top=1.0 - top / height,
                        wspace=wspace / panel_w, hspace=hspace / panel_h)


def _title(ax: Axes, text: str, **kwargs: Any) -> None:
    """``ax.set_title`` at the top edge of the panel.

    Nothing is drawn above these panels, so matplotlib's automatic placement puts the titles
    there too, but it measures every tick label of the panel's y axis once more on each
    draw to find that out (8 % of the function calls that draw the paper's four figures).
    """
    ax.set_title(text, y=1.0, **kwargs)


def _state_label(index: int) -> tuple[str, str, float]:
    """Label, unit and scale of plant state ``index`` (positions in mm, velocities in mm/s)."""
    mass = index // 2 + 1
    if index % 2 == 0:
        return f"x{mass} (mass {mass} position)", "mm", 1e3
    return f"v{mass} (mass {mass} velocity)", "mm/s", 1e3


def _check_method(result: SimulationResult, method: str, label: str | None = None) -> None:
    """KeyError naming ``method`` and the methods ``result`` ran, if it is not one of them."""
    if method not in result.estimates:
        where = f"in {label!r} " if label is not None else ""
        raise KeyError(f"method {method!r} was not run {where}(the result has {', '.join(map(repr, result.estimates))})")


def _position_errors_pct(result: SimulationResult, method: str) -> tuple[np.ndarray, np.ndarray]:
    """|estimate - actual| of every mass position, % of its peak-to-peak after ``t_eval``
    (the normalisation of :func:`arso.simulate.metrics`), shape (n_samples, n_masses), and
    the masses' indices in the plant state."""
    t = result.t
    truth = result.record.plant_states
    est = result.estimates[method].plant_states
    window = t >= result.metrics[method].t_eval
    positions = np.arange(0, truth.shape[1], 2)
    p2p = np.ptp(truth[window][:, positions], axis=0)
    p2p = np.where(p2p > 0, p2p, 1.0)
    err = 100.0 * np.abs(est[:, positions] - truth[:, positions]) / p2p
    return np.maximum(np.where(np.isfinite(err), err, np.inf), _ERROR_FLOOR_PCT), positions


def _error_panel(ax: Axes, result: SimulationResult, method: str, legend: bool = True) -> None:
    """Log-scale position errors with the convergence band, the convergence time and the
    evaluation window of the metrics."""
    t = result.t
    m = result.metrics[method]
    err, positions = _position_errors_pct(result, method)
    for col, index in enumerate(positions):
        ax.semilogy(t, err[:, col], linewidth=0.7, alpha=0.85, color=f"C{col}", label=f"x{index // 2 + 1} error")
    ax.axhline(m.band, color="black", linestyle="--", linewidth=1.0, label=f"{m.band:g} % convergence band")
    if math.isfinite(m.convergence_time):
        ax.axvline(m.convergence_time, **_CONVERGED, label=f"converged at {m.convergence_time:.3f} s")
    ax.axvspan(m.t_eval, t[-1], **_EVAL_WINDOW, label=f"t ≥ {m.t_eval:g} s: worst {m.worst_position_pct:.2g} %")
    finite = err[np.isfinite(err)]
    top = max(float(np.max(finite)) if finite.size else 1.0, 2.0 * m.band)
    ax.set_ylim(_ERROR_FLOOR_PCT, 3.0 * top)
    ax.set(xlabel="time (s)", ylabel="|estimate − actual| (% of p2p)")
    ax.grid(alpha=0.3, which="both")
    if legend:
        ax.legend(fontsize=7, loc="upper right", ncol=2)


def _convergence_text(m: Any) -> str:
    if not math.isfinite(m.convergence_time):
        return f"position errors never stay within {m.band:g} % of peak-to-peak"
    return f"position errors within {m.band:g} % of peak-to-peak from {m.convergence_time:.3f} s on"


def plot_estimates(result: SimulationResult, method: str, transient: float = 0.3, title: str | None = None) -> Figure:
    """The paper's Fig. 4: first two masses' position and velocity with estimates, a
    magnified transient, and every position error on a log scale with the convergence band.

    Parameters
    ----------
    result : SimulationResult
        A simulation that ran ``method``.
    method : str
        Name of the estimator to show.
    transient : float, optional
        Length of the magnified start, s.
    title : str, optional
        Figure title (default names the method, the scenario and when the position errors
        entered the convergence band for good, as :func:`arso.simulate.metrics` defines it).

    Returns
    -------
    matplotlib.figure.Figure
        Six panels; the error panel (f) shows ``|estimate − actual|`` in % of each mass's
        peak-to-peak after ``t_eval``, the band, the convergence time and the window in
        which the worst error is measured.

    Raises
    ------
    KeyError
        If ``method`` was not run.

    Examples
    --------
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> result = arso.simulate(chain, arso.estimators(chain, include=["ARSO lag-compensated"]),
    ...                        arso.Scenario(duration=0.6))
    >>> fig = arso.plot_estimates(result, "ARSO lag-compensated")
    >>> fig.axes[5].get_yscale()
    'log'
    """
    _check_method(result, method)
    plt = _pyplot()
    t = result.t
    truth = result.record.plant_states
    est = result.estimates[method].plant_states
    m = result.metrics[method]
    colour = method_colours([method])[method]
    fig, axes = plt.subplots(3, 2, figsize=(12, 10.5))
    _fixed_layout(fig, left=0.68, right=0.1, bottom=1.28, top=0.5, wspace=0.8, hspace=0.73)
    panels = "abcdef"
    for n, index in enumerate((0, 1, 2, 3)):
        ax = axes.flat[n]
        label, unit, scale = _state_label(index)
        ax.plot(t, scale * truth[:, index], **_TRUE)
        ax.plot(t, scale * est[:, index], color=colour, **_EST)
        ax.set(xlabel="time (s)", ylabel=f"{label.split()[0]} ({unit})")
        _title(ax, f"({panels[n]}) {label}")
        ax.grid(alpha=0.3)
    ax = axes.flat[4]
    early = t <= transient
    for index in (0, 2, 4):
        if index < truth.shape[1]:
            label, unit, scale = _state_label(index)
            line = ax.plot(t[early], scale * truth[early, index], linewidth=1.4, label=f"x{index // 2 + 1} actual")[0]
            ax.plot(t[early], scale * est[early, index], linestyle="--", color=line.get_color(), label=f"x{index // 2 + 1} estimated")
    ax.set(xlabel="time (s)", ylabel="position (mm)")
    _title(ax, f"(e) magnified start (first {transient:g} s)")
    ax.legend(fontsize=9, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    ax.grid(alpha=0.3)
    ax = axes.flat[5]
    _error_panel(ax, result, method, legend=False)
    _title(ax, "(f) position errors (log scale)")
    ax.legend(fontsize=9, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.16))
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=9)
    fig.suptitle(title or f"{method}, {result.record.scenario.name}: {_convergence_text(m)}", fontsize=12, y=0.995)
    return fig


def plot_experiments(results: Sequence[tuple[str, SimulationResult]], method: str) -> Figure:
    """The paper's Fig. 5: each experiment (another amplitude or frequency) as a row of
    the masses' positions with their estimates, and the position errors (log scale).

    Parameters
    ----------
    results : sequence of (label, SimulationResult)
        One row per experiment.
    method : str
        Estimator to show.

    Returns
    -------
    matplotlib.figure.Figure
        One row per experiment: a panel per mass position (mm) and a last panel with every
        position error in % of peak-to-peak, the convergence band and the evaluation
        window. The legends are outside the panels, at the bottom of the figure.

    Raises
    ------
    KeyError
        If ``method`` was not run in one of ``results`` (the message names it).

    Examples
    --------
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> run = arso.simulate(chain, arso.estimators(chain, include=["ARSO lag-compensated"]),
    ...                     arso.Scenario(duration=0.6))
    >>> fig = arso.plot_experiments([("short", run)], "ARSO lag-compensated")
    >>> len(fig.axes)
    4
    """
    for label, res in results:
        _check_method(res, method, label)
    plt = _pyplot()
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    colour = method_colours([method])[method]
    rows = len(results)
    nmasses = max(r.record.true_chain.nmasses for _, r in results)
    # Narrow panels, short titles and 10 pt text: the README shows the figure about 9 in wide.
    fig, axes = plt.subplots(rows, nmasses + 1, figsize=(3.4 * (nmasses + 1), 2.6 * rows + 1.1), squeeze=False)
    _fixed_layout(fig, left=0.72, right=0.1, bottom=1.09, top=0.49, wspace=0.72, hspace=0.69)
    for i, (label, res) in enumerate(results):
        truth = res.record.plant_states
        est = res.estimates[method].plant_states
        m = res.metrics[method]
        for j in range(nmasses):
            ax = axes[i, j]
            ax.plot(res.t, 1e3 * truth[:, 2 * j], **_TRUE)
            ax.plot(res.t, 1e3 * est[:, 2 * j], color=colour, **_EST)
            ax.set(xlabel="time (s)", ylabel=f"x{j + 1} (mm)")
            _title(ax, f"{label}: x{j + 1}, worst {m.max_error_pct[2 * j]:.2g} %", fontsize=10)
            ax.grid(alpha=0.3)
        ax = axes[i, nmasses]
        _error_panel(ax, res, method, legend=False)
        conv = "never" if not math.isfinite(m.convergence_time) else f"{m.convergence_time:.3f} s"
        _title(ax, f"{label}: converged at {conv}", fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    err_handles, err_labels = axes[0, nmasses].get_legend_handles_labels()
    # Per-row labels (convergence time, worst error) are in the titles; the legend keeps the
    # kinds, with keys of their own (a row that never converged has no convergence line).
    kinds = [(h, lab) for h, lab in zip(err_handles, err_labels) if not lab.startswith(("converged", "t ≥"))]
    t_evals = {r.metrics[method].t_eval for _, r in results}
    window = f"t ≥ {t_evals.pop():g} s" if len(t_evals) == 1 else "t ≥ t_eval"
    kinds += [(Line2D([], [], **_CONVERGED), "convergence time (in the title)"),
              (Patch(**_EVAL_WINDOW), f"{window}: where the worst error (in the title) is measured")]
    fig.legend(handles + [h for h, _ in kinds], labels + [lab for _, lab in kinds], loc="lower center",
               ncol=math.ceil((len(handles) + len(kinds)) / 2), fontsize=10)
    fig.suptitle(f"{method}: other amplitudes and frequencies", fontsize=13, y=0.995)
    return fig


def _modelled_lag(result: SimulationResult, dob: DOBParams, rfob: RFOBParams | None) -> np.ndarray:
    """The true reaction force passed through the nominal DOB and RFOB: what ``f̂`` would be
    if the estimate lagged only by their dynamics (the lag lag compensation models).

    The nominal actuator (mass ``dob.mass``, no current) is driven by ``-f_reac`` held over
    each sample, and the runtime's own DOB and (uncorrected) RFOB estimate it back.
    """
    from arso._core import DisturbanceObserver, ReactionForceObserver

    t, f = result.t, np.asarray(result.record.f_reac, dtype=np.float64)
    dt = float(t[1] - t[0])
    x = np.zeros_like(f)
    pos = vel = 0.0
    for k in range(1, f.size):
        acc = -f[k - 1] / dob.mass
        pos, vel = pos + dt * vel + 0.5 * dt * dt * acc, vel + dt * acc
        x[k] = pos
    zero = np.zeros_like(f)
    v_hat, d_hat = DisturbanceObserver(dob.mass, dob.force_constant, dob.bandwidth, dt, 2 if dob.order == 2 else 3).run(x, zero)
    bandwidth = 628.0 if rfob is None else rfob.bandwidth
    return np.asarray(ReactionForceObserver(bandwidth, dt).run(d_hat, v_hat, zero), dtype=np.float64)


# Neutral grey, wide and light: no estimator family's colour, and apart from the estimate in grey-scale print.
_LAGGED: dict[str, Any] = {"color": "0.55", "linewidth": 4.0, "alpha": 0.4, "solid_capstyle": "butt", "zorder": 1.5}


def plot_reaction_force(result: SimulationResult, method: str, dob: DOBParams | None = None,
                        rfob: RFOBParams | None = None) -> Figure:
    """True reaction force against one method's estimate ``f̂_reac``, with the modelled lag.

    Parameters
    ----------
    result : SimulationResult
        A simulation.
    method : str
        Method with a reaction-force estimate.
    dob : DOBParams, optional
        Its disturbance observer. When given, the true force passed through this DOB and
        the RFOB (nominal actuator, no corrections) is drawn too: the lag that lag
        compensation puts into the model.
    rfob : RFOBParams, optional
        Its reaction force observer (only the bandwidth is used; default 628 rad/s).

    Returns
    -------
    matplotlib.figure.Figure
        (a) the forces (N) over the run; (b) the estimation error ``f̂ − f`` (N) and the
        part of it the modelled lag explains.

    Raises
    ------
    KeyError
        If ``method`` was not run.
    ValueError
        If ``method`` has no reaction-force estimate.

    Examples
    --------
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> result = arso.simulate(chain, arso.estimators(chain, include=["ARSO lag-compensated"]),
    ...                        arso.Scenario(duration=0.6))
    >>> fig = arso.plot_reaction_force(result, "ARSO lag-compensated", arso.DOBParams(0.059, 6.43))
    >>> len(fig.axes[0].lines), fig.axes[1].get_ylabel()
    (3, 'force error (N)')
    """
    _check_method(result, method)
    f_hat = result.estimates[method].reaction_force
    if f_hat is None:
        raise ValueError(f"method {method!r} has no reaction-force estimate")
    plt = _pyplot()
    t, f = result.t, result.record.f_reac
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    _fixed_layout(fig, left=0.8, right=0.1, bottom=0.76, top=0.25, hspace=0.71)
    top.plot(t, f, color="black", linewidth=1.6, label=f"actual {_F}")
    colour = method_colours([method])[method]
    top.plot(t, f_hat, color=colour, linewidth=1.2, linestyle="--", label=f"estimate {_F_HAT} ({method})")
    bottom.plot(t, f_hat - f, color=colour, linewidth=1.0, label=f"{_F_HAT} − {_F}")
    if dob is not None:
        lagged = _modelled_lag(result, dob, rfob)
        # It lies on the estimate almost everywhere: drawn wide and light beneath it, so both show.
        top.plot(t, lagged, **_LAGGED, label=f"actual {_F} through the modelled DOB + RFOB lag")
        bottom.plot(t, lagged - f, **_LAGGED, label=f"modelled lag − {_F}")
        bottom.plot(t, f_hat - lagged, color="black", linewidth=0.7, label=f"{_F_HAT} − modelled lag (not explained)")
    top.set(ylabel="reaction force (N)")
    _title(top, f"(a) Reaction force of the plant on the actuator: {result.record.scenario.name}")
    bottom.set(xlabel="time (s)", ylabel="force error (N)")
    _title(bottom, "(b) estimation error and the modelled lag" if dob is not None else "(b) estimation error")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.04 if ax is top else -0.22), ncol=3)
    return fig


def family_colour(name: str, shade: float = 0.5) -> Any:
    """Colour of an estimator by its family, the same in every figure that compares them:
    the open-loop model grey, Kalman filters on the encoder oranges, ARSO blues and greens.

    ``shade`` (0 to 1) picks a member within the family.

    Examples
    --------
    >>> family_colour("open-loop model")
    '0.55'
    >>> bool(family_colour("Kalman on encoder")[0] > family_colour("ARSO lag-compensated")[0])  # more red
    True
    """
    from matplotlib import colormaps

    if name.startswith("open-loop"):
        return "0.55"
    if "Kalman on encoder" in name:
        return colormaps["Oranges"](0.45 + 0.5 * shade)
    return colormaps["viridis"](0.05 + 0.85 * shade)


#: The standard estimators (:func:`arso.compare.estimators` with ``identify``), in table
#: order: each keeps one shade of its family, whichever of them a figure shows.
STANDARD_METHODS = ("open-loop model", "ARSO paper form (zoh)", "ARSO discrete (foh)", "ARSO lag-compensated",
                    "ARSO lag, paper's slowest poles", "ARSO lag + Kalman gain", "identified + ARSO lag/Kalman",
                    "Kalman on encoder", "Kalman on encoder + disturbance", "identified + Kalman on encoder + disturbance")


def _family(name: str) -> str:
    if name.startswith("open-loop"):
        return "open-loop"
    return "Kalman" if "Kalman on encoder" in name else "ARSO"


def method_colours(names: Sequence[str]) -> dict[str, Any]:
    """Colour of each estimator by :func:`family_colour`, the same in every figure.

    A standard name (:data:`STANDARD_METHODS`) takes its place in its family's table order
    as the shade, so "ARSO lag-compensated" is one colour in Fig. 4, Fig. 5, the
    reaction-force figure and the summary's bars. Other names share their family's
    shades evenly among themselves.

    Examples
    --------
    >>> best = "ARSO lag-compensated"
    >>> method_colours([best])[best] == method_colours(list(STANDARD_METHODS))[best]
    True
    """
    standard = {f: [n for n in STANDARD_METHODS if _family(n) == f] for f in ("ARSO", "Kalman")}
    others = {f: [n for n in dict.fromkeys(names) if _family(n) == f and n not in STANDARD_METHODS] for f in ("ARSO", "Kalman")}
    colours: dict[str, Any] = {}
    for name in names:
        family = _family(name)
        if family == "open-loop":
            colours[name] = family_colour(name)
        elif name in STANDARD_METHODS:
            colours[name] = family_colour(name, standard[family].index(name) / (len(standard[family]) - 1))
        else:
            colours[name] = family_colour(name, (others[family].index(name) + 0.5) / len(others[family]))
    return colours


def _method_style(name: str, colour: Any) -> dict[str, Any]:
    """Colour by family (:func:`method_colours`), hatched when the set-up was identified, so
    ten bars stay apart."""
    return {"color": colour, "hatch": "///" if name.startswith("identified") else None, "edgecolor": "white", "linewidth": 0.4}


def plot_summary(comparison: Comparison) -> Figure:
    """Worst position error per method and scenario (log scale), with the paper's 1.2% line.

    Parameters
    ----------
    comparison : Comparison
        Result of :func:`arso.compare.compare`.

    Returns
    -------
    matplotlib.figure.Figure
        Grouped bars (one group per scenario), coloured by estimator family; the legend is
        below the axes. A value beyond the axis (diverged) is drawn at the top with its
        number written on it.

    Examples
    --------
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> suite = arso.scenario_suite(arso.Scenario(duration=0.6), seeds=(0,), names=("nominal",))
    >>> c = arso.compare(chain, suite, arso.estimators(chain, include=["ARSO lag-compensated"]))
    >>> fig = arso.plot_summary(c)
    >>> fig.axes[0].get_yscale()
    'log'
    """
    plt = _pyplot()
    summary = comparison.summary()
    methods, scenarios = comparison.methods, comparison.scenarios
    t_evals = {m.t_eval for r in comparison.results for m in r.metrics.values()}
    after = f"after {t_evals.pop():g} s" if len(t_evals) == 1 else "after t_eval"
    # README width (about 9 in at 110 dpi) shows it unscaled: the legend goes below the bars.
    fig, ax = plt.subplots(figsize=(max(9.0, 1.2 * len(scenarios) + 2.0), 5.5))
    width = 0.8 / len(methods)
    x = np.arange(len(scenarios))
    colours = method_colours(methods)
    values = np.array([[summary[(m, s)][0] for s in scenarios] for m in methods], dtype=np.float64)
    finite = values[np.isfinite(values)]
    # The paper's 1.2 % line (in the legend) always in view, and at least 1.5 decades shown:
    # over less than a decade matplotlib labels the minor ticks (2x10^-1, ...), wider than
    # the fixed left margin.
    top = max(3.0 * float(np.max(finite[finite < 1e3])) if np.any(finite < 1e3) else 1e3, 3.0)
    bottom = min(0.3 * float(np.min(finite[finite > 0.0])) if np.any(finite > 0.0) else top, top / 30.0)
    for i, m in enumerate(methods):
        shown = np.where(np.isfinite(values[i]) & (values[i] <= top), values[i], top)
        xs = x + (i - (len(methods) - 1) / 2) * width
        ax.bar(xs, shown, width, label=m, **_method_style(m, colours[m]))
        for xi, v in zip(xs, values[i]):
            if not (np.isfinite(v) and v <= top):
                ax.text(xi, top, "diverged" if not np.isfinite(v) else f"{v:.3g} %", rotation=90, ha="center",
                        va="top", fontsize=7, color="white")
    ax.axhline(1.2, color="black", linestyle=":", linewidth=1.2, label="paper's claim: 1.2 %")
    ax.set_yscale("log")
    ax.set_ylim(bottom=bottom, top=top)
    ax.set_xticks(x, scenarios)
    ax.set(ylabel=f"worst position error {after} (% of peak-to-peak)")
    _title(ax, f"Every estimator on every scenario (worst over seeds, {after})")
    legend = fig.legend(loc="lower center", fontsize=8, borderaxespad=0.3, ncol=3)
    # The bottom margin is the legend's height (the number of methods), measured once, and
    # the scenario names above it.
    legend_h = legend.get_window_extent(fig.canvas.get_renderer()).height / fig.dpi
    fig.set_size_inches(fig.get_size_inches()[0], 4.6 + legend_h)
    _fixed_layout(fig, left=0.75, right=0.15, bottom=legend_h + 0.45, top=0.35)
    ax.grid(alpha=0.3, axis="y", which="both")
    return fig
