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
    from matplotlib.figure import Figure

    from arso.compare import Comparison
    from arso.simulate import SimulationResult

__all__ = ["plot_estimates", "plot_experiments", "plot_reaction_force", "plot_summary"]

_TRUE = {"color": "black", "linewidth": 1.4, "label": "actual"}
_EST = {"color": "tab:red", "linewidth": 1.1, "linestyle": "--", "label": "estimated"}


def _pyplot() -> Any:
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _state_label(index: int) -> tuple[str, str, float]:
    """Label, unit and scale of plant state ``index`` (positions in mm, velocities in mm/s)."""
    mass = index // 2 + 1
    if index % 2 == 0:
        return f"x{mass} (mass {mass} position)", "mm", 1e3
    return f"v{mass} (mass {mass} velocity)", "mm/s", 1e3


def plot_estimates(result: SimulationResult, method: str, transient: float = 0.3, title: str | None = None) -> Figure:
    """The paper's Fig. 4: first two masses' position and velocity with estimates, a
    magnified transient, and every position error.

    Parameters
    ----------
    result : SimulationResult
        A simulation that ran ``method``.
    method : str
        Name of the estimator to show.
    transient : float, optional
        Length of the magnified start, s.
    title : str, optional
        Figure title (default names the method and scenario).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    KeyError
        If ``method`` was not run.
    """
    plt = _pyplot()
    t = result.t
    truth = result.record.plant_states
    est = result.estimates[method].plant_states
    m = result.metrics[method]
    fig, axes = plt.subplots(3, 2, figsize=(12, 10), constrained_layout=True)
    panels = "abcdef"
    for n, index in enumerate((0, 1, 2, 3)):
        ax = axes.flat[n]
        label, unit, scale = _state_label(index)
        ax.plot(t, scale * truth[:, index], **_TRUE)
        ax.plot(t, scale * est[:, index], **_EST)
        ax.set(title=f"({panels[n]}) {label}", xlabel="time (s)", ylabel=f"{label.split()[0]} ({unit})")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(alpha=0.3)
    ax = axes.flat[4]
    early = t <= transient
    for index in (0, 2, 4):
        if index < truth.shape[1]:
            label, unit, scale = _state_label(index)
            line = ax.plot(t[early], scale * truth[early, index], linewidth=1.4, label=f"x{index // 2 + 1} actual")[0]
            ax.plot(t[early], scale * est[early, index], linestyle="--", color=line.get_color(), label=f"x{index // 2 + 1} estimated")
    ax.set(title=f"(e) magnified start (first {transient:g} s)", xlabel="time (s)", ylabel="position (mm)")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)
    ax = axes.flat[5]
    for index in range(0, truth.shape[1], 2):
        ax.plot(t, 1e6 * (est[:, index] - truth[:, index]), linewidth=0.9, label=f"x{index // 2 + 1}")
    ax.set(title=f"(f) position error (worst after {m.t_eval:g} s: {m.worst_position_pct:.2f}% of p2p)", xlabel="time (s)", ylabel="estimate − actual (µm)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    conv = "never" if not math.isfinite(m.convergence_time) else f"{m.convergence_time:.3f} s"
    fig.suptitle(title or f"{method}: {result.record.scenario.name} (converged in {conv})", fontsize=13)
    return fig


def plot_experiments(results: Sequence[tuple[str, SimulationResult]], method: str) -> Figure:
    """The paper's Fig. 5: each experiment (another amplitude or frequency) as a row of
    the three masses' positions with their estimates.

    Parameters
    ----------
    results : sequence of (label, SimulationResult)
        One row per experiment.
    method : str
        Estimator to show.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    rows = len(results)
    ncols = max(r.record.true_chain.nmasses for _, r in results)
    fig, axes = plt.subplots(rows, ncols, figsize=(4.2 * ncols, 2.8 * rows), squeeze=False, constrained_layout=True)
    for i, (label, res) in enumerate(results):
        truth = res.record.plant_states
        est = res.estimates[method].plant_states
        m = res.metrics[method]
        for j in range(ncols):
            ax = axes[i, j]
            ax.plot(res.t, 1e3 * truth[:, 2 * j], **_TRUE)
            ax.plot(res.t, 1e3 * est[:, 2 * j], **_EST)
            ax.set(xlabel="time (s)", ylabel=f"x{j + 1} (mm)")
            ax.set_title(f"{label}: x{j + 1} (max error {m.max_error_pct[2 * j]:.2f}% p2p)", fontsize=9)
            ax.grid(alpha=0.3)
        axes[i, 0].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{method}: other amplitudes and frequencies", fontsize=13)
    return fig


def plot_reaction_force(result: SimulationResult, methods: Sequence[str]) -> Figure:
    """True reaction force and each method's estimate ``f̂_reac``.

    Parameters
    ----------
    result : SimulationResult
        A simulation.
    methods : sequence of str
        Methods with a reaction-force estimate.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4), constrained_layout=True)
    ax.plot(result.t, result.record.f_reac, color="black", linewidth=1.4, label="actual f_reac")
    for name in methods:
        f = result.estimates[name].reaction_force
        if f is not None:
            ax.plot(result.t, f, linewidth=1.0, linestyle="--", label=f"f̂_reac ({name})")
    ax.set(xlabel="time (s)", ylabel="reaction force (N)", title=f"Reaction force of the plant on the actuator: {result.record.scenario.name}")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return fig


def plot_summary(comparison: Comparison) -> Figure:
    """Worst position error per method and scenario (log scale), with the paper's 1.2% line.

    Parameters
    ----------
    comparison : Comparison
        Result of :func:`arso.compare.compare`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _pyplot()
    summary = comparison.summary()
    methods, scenarios = comparison.methods, comparison.scenarios
    fig, ax = plt.subplots(figsize=(max(10, 1.6 * len(scenarios) + 4), 5.5), constrained_layout=True)
    width = 0.8 / len(methods)
    x = np.arange(len(scenarios))
    cap = 1e3
    for i, m in enumerate(methods):
        values = np.array([min(summary[(m, s)][0], cap) for s in scenarios])
        ax.bar(x + (i - (len(methods) - 1) / 2) * width, values, width, label=m)
    ax.axhline(1.2, color="black", linestyle=":", linewidth=1.2, label="paper's claim: 1.2%")
    ax.set_yscale("log")
    ax.set_xticks(x, scenarios)
    ax.set(ylabel="worst position error after convergence (% of peak-to-peak)", title=f"Every estimator on every scenario (worst over seeds; bars capped at {cap:g}%)")
    ax.legend(fontsize=8, ncol=2)
    ax.grid(alpha=0.3, axis="y", which="both")
    return fig
