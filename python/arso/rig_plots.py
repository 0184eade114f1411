"""Plots of a rig's estimates: what ``arso estimate --plot`` and ``arso validate --plot`` draw (no truth needed for the first)."""

from __future__ import annotations

from typing import Any

import numpy as np

from arso.commission import CONVERGENCE_BAND_PCT, Estimate, Validation

__all__ = ["plot_estimate", "plot_validation"]

# Floor of the log-scale error panel, % of peak-to-peak (the simulation figures' floor).
_ERROR_FLOOR_PCT = 1e-4
# Legends beside the panels, where no data is (a log's last samples reach any corner).
_BESIDE = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "borderaxespad": 0.0, "fontsize": 8}


def _mark_rejected(ax: Any, est: Estimate) -> None:
    bad = est.rejected
    if bad.any():
        ts = float(est.t[1] - est.t[0]) if len(est.t) > 1 else 0.0
        for j, k in enumerate(np.flatnonzero(bad)):
            ax.axvspan(est.t[k], est.t[k] + ts, color="0.7", alpha=0.6, lw=0, label="rejected sample" if j == 0 else None)


def plot_estimate(est: Estimate) -> Any:
    """Estimated positions, velocities and reaction force over time; rejected samples shaded.

    Parameters
    ----------
    est : Estimate
        From :func:`arso.commission.estimate`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True, layout="constrained")
    n = est.states.shape[1] // 2
    for j in range(n):
        ax[0].plot(est.t, 1e3 * est.states[:, 2 * j], label=f"x{j + 1}")
        ax[1].plot(est.t, 1e3 * est.states[:, 2 * j + 1], label=f"v{j + 1}")
    # Mathtext: a combining hat (f̂) is lost in most fonts.
    ax[2].plot(est.t, est.f_reac, color="C3", label=r"$\hat{f}_\mathrm{reac}$")
    ax[0].set_ylabel("position (mm)")
    ax[1].set_ylabel("velocity (mm/s)")
    ax[2].set_ylabel("reaction force (N)")
    ax[2].set_xlabel("time (s)")
    for a in ax:
        _mark_rejected(a, est)
        a.legend(**_BESIDE)
        a.grid(alpha=0.3)
    ax[0].set_title(f"Estimates from the log ({int(est.rejected.sum())} rejected samples)")
    return fig


def plot_validation(v: Validation) -> Any:
    """Reference against estimate, and the error in % of peak-to-peak (log scale) with the convergence band.

    Parameters
    ----------
    v : Validation
        From :func:`arso.commission.validate`.

    Returns
    -------
    matplotlib.figure.Figure
        The error panel draws ``|estimate − reference|`` on a log scale, as the simulation
        figures do: an error of 0.05 % and the 5 % band both show (on a linear axis
        zoomed to the error the band filled the panel; zoomed to the band the error was
        a flat line).
    """
    import matplotlib.pyplot as plt

    est = v.estimate
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True, layout="constrained")
    top = 2.0 * CONVERGENCE_BAND_PCT
    for j, (col, (state, ref)) in enumerate(v.references.items()):
        ax[0].plot(est.t, 1e3 * ref, color=f"C{j}", label=f"{col} (reference)")
        ax[0].plot(est.t, 1e3 * est.state(state), "--", color=f"C{j}", label=f"{state} estimate")
        err = np.abs(100.0 * v.errors[col] / float(np.nanmax(ref) - np.nanmin(ref)))
        # An exact zero has no logarithm: drawn at the floor; a NaN (a rejected sample) stays a gap.
        ax[1].semilogy(est.t, np.maximum(err, _ERROR_FLOOR_PCT), color=f"C{j}", lw=0.8,
                       label=f"{state}: {v.error_pct[col]:.3f} %, converged at {v.convergence_time[col]:.3f} s")
        if np.isfinite(err).any():
            top = max(top, 3.0 * float(np.nanmax(err)))
    ax[1].axhline(CONVERGENCE_BAND_PCT, color="black", ls="--", lw=1.0, label=f"{CONVERGENCE_BAND_PCT:g} % convergence band")
    if v.after is not None:
        ax[1].axvline(est.t[0] + v.after, color="k", lw=0.8, ls=":", label=f"errors judged after {v.after:g} s")
    ax[1].set_ylim(_ERROR_FLOOR_PCT, top)
    ax[0].set_ylabel("position (mm)")
    ax[1].set_ylabel("|estimate − reference| (% of peak-to-peak)")
    ax[1].set_xlabel("time (s)")
    ax[0].legend(**_BESIDE)
    ax[1].legend(**_BESIDE)
    window = " after convergence" if v.after is None else f" after {v.after:g} s"
    ax[0].set_title(f"Validation against reference sensors: worst error {v.worst_error_pct:.3f} % of peak-to-peak{window}")
    ax[0].grid(alpha=0.3)
    ax[1].grid(alpha=0.3, which="both")
    return fig
