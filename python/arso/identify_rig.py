"""Identification of a rig from its log: fit, refusal of uninformative data, held-out validation, report.

The function behind ``arso identify``. The fit itself is :func:`arso.identify.identify`
on the first 75 % of the log, which also refuses a log that leaves a parameter
undetermined; the last 25 % is kept for validation: the identified model's reaction force
(:func:`arso.identify.predicted_reaction_force`) against the one the DOB and RFOB extract
from the data (:func:`arso.identify.reaction_force`), in N and in % of its rms. ``k_f`` stays at the data sheet's value: scaling ``m_a``, ``k_f`` and every
plant parameter by one factor leaves ``x_a(i_a)`` unchanged (docs/design.md,
"Identifiability").
"""

from __future__ import annotations

import dataclasses
import datetime
import os
import pathlib
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from arso._common import FloatArray
from arso._log_duration import identification_duration
from arso.identify import (IdentificationResult, IdentificationValidation, chain_parameters, identify)
from arso.parameter_names import parameter_unit
from arso.rig_log import Log, LogWarning
from arso.setup_file import Setup

__all__ = ["RigIdentification", "identify_setup", "HOLDOUT", "HOLDOUT_WARN_PERCENT"]


#: Fraction of the log kept for validation (its end).
HOLDOUT = 0.25
#: Held-out reaction-force error (% of its rms) above which the fit is warned about.
HOLDOUT_WARN_PERCENT = 5.0
# Mean current above this share of its rms: a constant force the chain model does not have.
_OFFSET_SHARE = 0.005
# The actuator is at rest at an end of the log when its speed there stays below this share of its peak.
_REST_SHARE = 0.02


@dataclass(frozen=True, eq=False)
class RigIdentification:
    """An identified set-up and how well it predicts held-out data.

    Parameters
    ----------
    setup : Setup
        The set-up with the identified chain (its ``comment`` says what was fitted from which file).
    result : IdentificationResult
        The fit on the first 75 % of the log, with its held-out validation.
    log : Log
        The whole log.
    """

    setup: Setup
    result: IdentificationResult
    log: Log

    @property
    def validation(self) -> IdentificationValidation:
        """Reaction force measured and predicted on the held-out end of the log."""
        assert self.result.validation is not None  # identify_setup always holds data out
        return self.result.validation

    @property
    def split(self) -> int:
        """First sample of the held-out part."""
        return self.validation.start

    @property
    def measured(self) -> FloatArray:
        """Held-out reaction force from the data (DOB + RFOB), N."""
        return self.validation.measured

    @property
    def predicted(self) -> FloatArray:
        """Held-out reaction force of the identified model through the same filter, N."""
        return self.validation.predicted

    @property
    def validation_error(self) -> float:
        """Rms of the held-out reaction-force error, N."""
        return self.validation.error_rms

    @property
    def validation_error_pct(self) -> float:
        """The same in % of the held-out reaction force's rms."""
        return self.validation.error_percent

    def table(self) -> list[tuple[str, float, float, float, float]]:
        """The parameter table.

        Returns
        -------
        list of tuple
            ``(name, initial, identified, std, relative std in %)`` per fitted parameter, SI units.
        """
        r = self.result
        return [(n, float(a), float(b), float(s), 100.0 * float(rs))
                for n, a, b, s, rs in zip(r.names, r.initial, r.params, r.std, r.relative_std)]

    def lines(self) -> list[str]:
        """The parameter table and the validation, as printed by ``arso identify``.

        Returns
        -------
        list of str
        """
        out = [f"{'parameter':<10}{'initial':>12}{'identified':>14}{'std':>12}{'std %':>8}"]
        for n, a, b, s, rs in self.table():
            out.append(f"{n + ' (' + parameter_unit(n) + ')':<10}{a:>12.6g}{b:>14.6g}{s:>12.3g}{rs:>8.3f}")
        out.append(f"held-out validation (last {100 * len(self.measured) / self.log.nsamples:.3g} %, {len(self.measured)} samples): reaction-force error "
                   f"{self.validation_error:.4g} N rms = {self.validation_error_pct:.3f} % of its rms")
        return out

    def write_report(self, directory: str | os.PathLike[str]) -> list[pathlib.Path]:
        """Write ``parameters.md`` (table with uncertainties), ``residual.png`` and ``frequency_response.png``.

        The figures are :func:`arso.rig_plots.plot_held_out` and
        :func:`arso.rig_plots.plot_frequency_response`.

        Parameters
        ----------
        directory : str or path-like
            Created if needed.

        Returns
        -------
        list of pathlib.Path
            The files written.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out = pathlib.Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        md = out / "parameters.md"
        rows = ["| parameter | unit | initial | identified | std | std % |", "|---|---|---:|---:|---:|---:|"]
        rows += [f"| {n} | {parameter_unit(n)} | {a:.6g} | {b:.6g} | {s:.3g} | {rs:.3f} |" for n, a, b, s, rs in self.table()]
        md.write_text(f"# Identification of {self.log.path}\n\n" + "\n".join(rows) + "\n\n"
                      + "\n".join(self.lines()[-1:]) + "\n\n" + f"Optimiser: {self.result.message}\n", encoding="utf-8")

        from arso.rig_plots import plot_frequency_response, plot_held_out

        files = [md]
        for name, plot in (("residual.png", plot_held_out), ("frequency_response.png", plot_frequency_response)):
            fig = plot(self)
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
            files.append(out / name)
        return files


def _order(setup: Setup) -> Literal[2, 3]:
    return 3 if setup.dob_order == 3 else 2


_LATE = "the logger writes the current a sample late, set log.current_shift = 1"


def _fit_shifted(fit: Callable[[FloatArray, FloatArray], IdentificationResult], log: Log) -> IdentificationResult | None:
    """The fit with ``i_a`` read one row later (``log.current_shift = 1``), or None if it fails too."""
    try:
        return fit(log.x_a[:-1], log.i_a[1:])
    except ValueError:
        return None


def _warn_on_offset(log: Log) -> None:
    """Warn when the current of a log that starts and ends at rest has a mean that the model cannot explain.

    Over a log that starts and ends at rest (``arso excite``'s reference does), the drive
    force averages the momentum change over the duration, zero; the chain model has no
    constant force, so a current offset (or gravity, or a friction bias) goes into the
    fitted parameters and the held-out error.
    """
    v = np.diff(log.x_a)
    ends = max(2, round(0.01 / log.sample_time))  # 10 ms at each end
    peak = float(np.max(np.abs(v)))
    if not peak > 0.0 or max(np.max(np.abs(v[:ends])), np.max(np.abs(v[-ends:]))) > _REST_SHARE * peak:
        return  # not at rest at both ends: the mean drive force is the momentum change, not zero
    mean, rms = float(np.mean(log.i_a)), float(np.std(log.i_a))
    if rms > 0.0 and abs(mean) > _OFFSET_SHARE * rms:
        warnings.warn(f"{log.path}: i_a averages {mean:+.3g} A ({100 * abs(mean) / rms:.2g} % of its rms) over a log "
                      f"that should average about 0 when it starts and ends at rest: a current offset (zero it in the "
                      f"drive, or subtract it from the log) or a constant force biases the fit", LogWarning, stacklevel=3)


def identify_setup(setup: Setup, log: Log, free: Sequence[str] | None = None, *, holdout: float = HOLDOUT,
                   max_relative_std: float | None = None) -> RigIdentification:
    """Identify a set-up's chain from a log, validate on the held-out end of the log.

    Parameters
    ----------
    setup : Setup
        Starting point (data sheet); its DOB/RFOB settings are the filter of the fit.
    log : Log
        An excitation experiment (for example the reference of :func:`arso.excitation`
        played through the rig's position loop).
    free : sequence of str, optional
        Parameters to fit (names of :func:`arso.identify.chain_parameters`). Default:
        :func:`arso.identify.identify`'s, ``m_a`` and every non-zero mass, spring and
        damper of the chain (``k_f`` stays at the data sheet's value).
    holdout : float, optional
        Fraction at the end of the log kept for validation. Default 0.25.
    max_relative_std : float, optional
        Refuse the fit when a parameter's relative standard deviation exceeds this
        (default :data:`arso.identify.MAX_RELATIVE_STD`).

    Returns
    -------
    RigIdentification
        The set-up with the identified chain (its ``comment`` says what was fitted from
        which file and how well it predicts the held-out data), the fit and the log.

    Warns
    -----
    LogWarning
        When ``i_a`` averages more than 0.5 % of its rms (a current offset or a constant
        force, which the chain model does not have), and when the held-out error exceeds
        :data:`HOLDOUT_WARN_PERCENT` (naming ``log.current_shift = 1`` if the fit with the
        current one row later halves it).

    Raises
    ------
    UnexcitedRecordError
        If the current is zero throughout or the encoder never moves (a ``ValueError``;
        the message starts with the log's path and, as no scale or timing explains it,
        suggests none).
    ValueError
        If the log has rejected samples, is too short, or does not excite the modes; the
        message starts with the log's path. Too short is shorter than
        ``3 / f_1 + settling`` in the fitted part, ``(3 / f_1 + settling) / (1 - holdout)``
        in all, with ``f_1`` the lowest natural frequency (Hz) of the set-up's chain with
        the actuator held and ``settling = 5 (dob_order / dob_bandwidth + 1 /
        rfob_bandwidth)`` (docs/commissioning.md).

    Examples
    --------
    See ``arso identify`` in the README, section "Using arso on your own rig".
    """
    from arso.identify import MAX_RELATIVE_STD, UnexcitedRecordError

    if log.rejected.any():
        k = int(np.flatnonzero(log.rejected)[0])
        raise ValueError(f"{log.path}: identification needs a log without gaps or NaN (first rejected sample {k}, "
                         f"t = {log.t[k]:.6g} s)")
    if not 0.0 < holdout < 0.9:
        raise ValueError(f"holdout must be a fraction between 0 and 0.9, got {holdout!r}")
    identification_duration(setup, holdout).check(log)
    peak = float(np.max(np.abs(log.i_a)))
    if setup.max_current is not None and peak > 10.0 * setup.max_current:
        raise ValueError(f"{log.path}: |i_a| peaks at {peak:.3g} A, {peak / setup.max_current:.3g} times "
                         f"sensors.max_current ({setup.max_current:g} A): check the scale of i_a in the set-up's "
                         "[log] section (a current logged in mA needs scale = 1e-3)")
    _warn_on_offset(log)
    ts = setup.sample_time
    limit = MAX_RELATIVE_STD if max_relative_std is None else max_relative_std

    def fit(x_a: FloatArray, i_a: FloatArray) -> IdentificationResult:
        return identify(x_a, i_a, ts, setup.chain, free=free, holdout=holdout, bandwidth=setup.dob_bandwidth,
                        rfob_bandwidth=setup.rfob_bandwidth, order=_order(setup), max_relative_std=limit)

    try:
        result = fit(log.x_a, log.i_a)
    except UnexcitedRecordError as exc:  # a flat signal is not a scale or timing error
        raise UnexcitedRecordError(f"{log.path}: {exc}") from None
    except ValueError as exc:
        # A current logged a sample late fails the fit as an uninformative log does: say so if shifting cures it.
        late = (f"; the fit succeeds with i_a read one row later: {_LATE}"
                if setup.log.current_shift == 0 and _fit_shifted(fit, log) is not None else "")
        # A log read in the wrong units (um as m, mA as A) fails the fit too: show the magnitudes to judge.
        units = (f"; if the log's units are off (x_a spans {np.ptp(log.x_a):.3g} m peak-to-peak, |i_a| peaks at "
                 f"{np.max(np.abs(log.i_a)):.3g} A), fix the scales in the set-up's [log] section")
        raise ValueError(f"{log.path}: {exc}{late or units}") from None
    assert result.validation is not None
    error = result.validation.error_percent
    if error > HOLDOUT_WARN_PERCENT:
        # Or a fit that went wrong quietly: at 2 kHz a current one row late still converges, to masses 6-19 % off.
        shifted = _fit_shifted(fit, log) if setup.log.current_shift == 0 else None
        cause = (f"with i_a read one row later it is {shifted.validation.error_percent:.3g} %: {_LATE}"
                 if shifted is not None and shifted.validation is not None
                 and shifted.validation.error_percent < 0.5 * error else
                 "a saturated or offset current, a current logged late (log.current_shift) or a chain "
                 "with other modes than the set-up's does this")
        warnings.warn(f"{log.path}: the held-out reaction-force error is {error:.3g} % of its rms (above "
                      f"{HOLDOUT_WARN_PERCENT:g} %): the identified model does not predict the rest of the log; "
                      f"{cause}", LogWarning, stacklevel=2)
    chain = result.chain
    values = chain_parameters(chain)
    kept = ", ".join(n for n in values if n not in result.names and values[n] > 0)
    split = result.validation.start
    comment = (f"Identified by arso identify on {datetime.date.today().isoformat()} from {log.path} "
               f"(first {100 * (1 - holdout):g} %, {split} samples at {ts:g} s).\n"
               f"Fitted: {', '.join(result.names)}. Kept from the data sheet: {kept}.\n"
               f"Held-out validation (last {100 * holdout:g} %): reaction-force error "
               f"{result.validation.error_rms:.4g} N rms = {result.validation.error_percent:.3f} % of its rms.")
    return RigIdentification(dataclasses.replace(setup, chain=chain, comment=comment), result, log)
