"""Plots of a rig's logs: what ``arso estimate --plot`` and ``arso validate --plot`` draw (no truth needed for the
first), and the figures of ``arso identify --report``."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from arso.commission import CONVERGENCE_BAND_PCT, Estimate, Validation

if TYPE_CHECKING:
    from arso.identify_rig import RigIdentification

__all__ = ["plot_estimate", "plot_validation", "plot_held_out", "plot_frequency_response", "EXCITED_DB"]

#: The current excites a frequency when its power there is within this many dB of its peak.
EXCITED_DB = 40.0
_F = r"f_\mathrm{reac}"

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


def plot_held_out(ident: RigIdentification) -> Any:
    """The held-out reaction force, measured and predicted, and their difference (``residual.png``).

    Parameters
    ----------
    ident : RigIdentification
        From :func:`arso.identify_setup`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    t = ident.log.t[ident.split:]
    fig, ax = plt.subplots(2, 1, figsize=(10, 5.5), sharex=True, layout="constrained")
    ax[0].plot(t, ident.measured, color="C0", label="from the data (DOB + RFOB)")
    ax[0].plot(t, ident.predicted, "--", color="C1", label="identified model")
    ax[1].plot(t, ident.measured - ident.predicted, color="C3", lw=0.8, label="data − model")
    ax[0].set_ylabel(f"reaction force ${_F}$ (N)")
    ax[1].set_ylabel("residual (N)")
    ax[1].set_xlabel("time (s)")
    ax[0].set_title(f"Held-out validation (last {100 * len(ident.measured) / ident.log.nsamples:.3g} % of the log): error "
                    f"{ident.validation_error:.3g} N rms, {ident.validation_error_pct:.2f} % of its rms")
    for a in ax:
        a.legend(**_BESIDE)
        a.grid(alpha=0.3)
    return fig


def _spans(mask: np.ndarray) -> list[tuple[int, int]]:
    """``(first, last)`` index of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], mask.astype(np.int8), [0]))))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def plot_frequency_response(ident: RigIdentification) -> Any:
    """Frequency response from current to reaction force, measured against the identified model
    (``frequency_response.png``), with the frequencies the current does not excite shaded.

    Both responses are estimated from the whole log with :func:`scipy.signal.csd` /
    :func:`scipy.signal.welch` (``H = P_if / P_ii``): the data's reaction force (DOB + RFOB)
    and the identified model's through the same filter; the model's exact continuous
    response (no filter) is drawn for its resonances. The measured phase is drawn as the
    model's (unwrapped) plus the wrapped difference, so a 360° wrap is never a discrepancy.

    Where the current is more than :data:`EXCITED_DB` dB below its peak, the "measured"
    response is not the plant's: a drive that logs its commanded current in closed loop
    there commands the position loop's answer to its own encoder noise, and ``P_if / P_ii``
    estimates that loop's ``k_f + m_a s^2 / C(s)`` (through the filter), coherently, so
    the coherence does not flag it (docs/commissioning.md, "The identification report").

    Parameters
    ----------
    ident : RigIdentification
        From :func:`arso.identify_setup`.

    Returns
    -------
    matplotlib.figure.Figure
        Magnitude (N/A), phase (deg) and the current's power spectrum relative to its
        peak (dB), with the threshold.
    """
    import matplotlib.pyplot as plt
    import scipy.signal

    from arso.identify import predicted_reaction_force, reaction_force

    s, log = ident.setup, ident.log
    ts, x, i = log.sample_time, log.x_a, log.i_a
    order: Literal[2, 3] = 3 if s.dob_order == 3 else 2
    meas = reaction_force(x, i, ts, s.chain.actuator_mass, s.chain.force_constant, bandwidth=s.dob_bandwidth,
                          rfob_bandwidth=s.rfob_bandwidth, order=order)
    pred = predicted_reaction_force(s.chain, x, i, ts, mass=s.chain.actuator_mass, force_constant=s.chain.force_constant,
                                    bandwidth=s.dob_bandwidth, rfob_bandwidth=s.rfob_bandwidth, order=order)
    nper = min(len(i), max(256, int(2 ** round(math.log2(len(i) / 4)))))
    f, pii = scipy.signal.welch(i, fs=1 / ts, nperseg=nper)
    _, pim = scipy.signal.csd(i, meas, fs=1 / ts, nperseg=nper)
    _, pip = scipy.signal.csd(i, pred, fs=1 / ts, nperseg=nper)
    level = 10.0 * np.log10(np.maximum(pii, 1e-300) / pii.max())
    excited = level > -EXCITED_DB
    # The excited band and a little beyond, where the shading shows what happens there.
    f_top = 1.5 * f[np.flatnonzero(excited)[-1]] if excited.any() else f[-1]
    # From the second bin: the first lies in the Hann window's main lobe around DC, which
    # each segment's mean removal distorts (measured and model part there on short logs).
    keep = (f >= 2.0 * f[1]) & (f <= f_top)
    f, level, excited = f[keep], level[keep], excited[keep]
    h_meas, h_model = pim[keep] / pii[keep], pip[keep] / pii[keep]
    full = s.chain.full_model()
    names = list(full.output_names or ())
    fig, ax = plt.subplots(3, 1, figsize=(10, 7.5), sharex=True, layout="constrained",
                           gridspec_kw={"height_ratios": [3, 2, 1.4]})
    ax[0].loglog(f, np.abs(h_meas), color="C0", label="measured (scipy.signal.csd / welch)")
    ax[0].loglog(f, np.abs(h_model), "--", color="C1", label="identified model, same estimator")
    if "f_reac" in names:
        row = names.index("f_reac")
        # C (jwI - A)^-1 B + D directly: scipy.signal.freqresp goes through a badly conditioned polynomial.
        eye = np.eye(full.nstates)
        h = np.array([full.C[row] @ np.linalg.solve(2j * np.pi * fk * eye - full.A, full.B[:, 0]) + full.D[row, 0] for fk in f])
        ax[0].loglog(f, np.abs(h), ":", color="k", label="identified model, exact\n(continuous, open loop, no filter)")
    model_phase = np.degrees(np.unwrap(np.angle(h_model)))
    ax[1].semilogx(f, model_phase + np.degrees(np.angle(h_meas / h_model)), color="C0", label="measured")
    ax[1].semilogx(f, model_phase, "--", color="C1", label="identified model, same estimator")
    ax[2].semilogx(f, level, color="0.3", label="current $i_a$")
    ax[2].axhline(-EXCITED_DB, color="k", ls=":", lw=1.0, label=f"−{EXCITED_DB:g} dB: excited above")
    df = float(f[1] - f[0])
    for j, (a, b) in enumerate(_spans(~excited)):
        for k, axis in enumerate(ax):
            axis.axvspan(max(f[a] - df / 2, f[0]), min(f[b] + df / 2, f[-1]), color="0.85", lw=0, zorder=0,
                         label=(f"not excited (current < −{EXCITED_DB:g} dB): the\nmeasured curve may be the drive's\nloop answering encoder noise"
                                if j == 0 and k == 0 else None))
    ax[0].set_ylabel(f"$|{_F} / i_a|$ (N/A)")
    ax[1].set_ylabel(f"$\\angle({_F} / i_a)$ (deg)")
    ax[2].set_ylabel("power re peak (dB)")
    ax[2].set_xlabel("frequency (Hz)")
    ax[2].set_ylim(max(float(level.min()), -2.5 * EXCITED_DB) - 5.0, 5.0)
    ax[0].set_title("Frequency response from current to reaction force (whole log), and the band the current excites")
    # 1-2-5 ticks in plain numbers: over less than two decades matplotlib labels the minor
    # ticks as 2 x 10^0, 3 x 10^0, ... on top of each other.
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullFormatter

    decades = 10.0 ** np.arange(math.floor(math.log10(f[0])), math.ceil(math.log10(f[-1])) + 1)
    ticks = [v for v in np.outer(decades, (1.0, 2.0, 5.0)).ravel() if f[0] <= v <= f[-1]]
    ax[2].xaxis.set_major_locator(FixedLocator(ticks))
    ax[2].xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax[2].xaxis.set_minor_formatter(NullFormatter())
    for a in ax:
        a.legend(**_BESIDE)
        a.grid(alpha=0.3, which="both")
    return fig
