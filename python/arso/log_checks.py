"""A log against the chain it is estimated with: a current logged a sample late, a current offset.

``arso identify`` sees a late or offset current in its held-out error. ``arso estimate`` and
``arso validate`` run an estimator designed on an identified chain, so the log can be
compared with that chain instead: the chain's reaction force, driven by the measured
encoder and integrated through the actuator together with the logged current
(:func:`arso.reaction_forces.predicted_reaction_force`), against the one the DOB and RFOB
extract from the same log (:func:`arso.reaction_forces.reaction_force`). Their difference,
the force residual, is what the chain does not explain. A current logged one row late puts
``k_f`` times the current's step from one sample to the next into it, so reading the current
one row later shrinks it; a constant current offset ``delta`` puts a constant
``k_f delta`` into it, which its mean shows (docs/commissioning.md, "What the log may look
like").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from arso._common import FloatArray
from arso._log_duration import observers_settling
from arso.models import MassSpringChain
from arso.reaction_forces import predicted_reaction_force, reaction_force
from arso.rig_log import Log
from arso.setup_file import Setup

__all__ = ["CurrentCheck", "check_current", "SHIFT_RATIO", "OFFSET_SHARE", "OFFSET_DOMINANCE"]

#: A shift of the current by one row is named when it leaves at most this share of the force residual's rms.
SHIFT_RATIO = 0.75
#: A mean force residual over ``k_f`` above this share of the current's rms is named as a current offset ...
OFFSET_SHARE = 0.01
#: ... when the mean is also at least this share of the residual's rms (it stands out of the residual's noise).
OFFSET_DOMINANCE = 0.1


@dataclass(frozen=True)
class CurrentCheck:
    """The chain's force residual on a log, with the current as read and one row later or earlier.

    Parameters
    ----------
    path : str
        The log's file.
    shift : int
        The ``log.current_shift`` the log was read with.
    residual_rms : float
        Rms of the force residual with the current as read, N.
    residual_rms_later : float
        The same with ``i_a`` read one row later (``current_shift + 1``), N.
    residual_rms_earlier : float
        The same with ``i_a`` one row earlier (``current_shift - 1``; NaN when the log was
        read with ``current_shift = 0``), N.
    residual_mean : float
        Mean of the force residual with the current as read, N.
    offset : float
        ``residual_mean`` over ``k_f``: the current the chain does not take up, A.
    current_rms : float
        Standard deviation of ``i_a``, A.
    """

    path: str
    shift: int
    residual_rms: float
    residual_rms_later: float
    residual_rms_earlier: float
    residual_mean: float
    offset: float
    current_rms: float

    @property
    def suggested_shift(self) -> int:
        """The ``log.current_shift`` that the residual favours (the one read with unless a neighbour is clearly better)."""
        best = min((self.residual_rms_later, self.shift + 1), (self.residual_rms_earlier, self.shift - 1),
                   key=lambda pair: pair[0] if np.isfinite(pair[0]) else np.inf)
        return best[1] if best[0] <= SHIFT_RATIO * self.residual_rms else self.shift

    @property
    def offset_share(self) -> float:
        """``|offset|`` in parts of the current's rms."""
        return abs(self.offset) / self.current_rms

    def notes(self) -> list[str]:
        """The warnings the check gives, without the path (empty on a log that fits the chain).

        Returns
        -------
        list of str
        """
        out = []
        shift = self.suggested_shift
        if shift != self.shift:
            later = shift > self.shift
            rms = self.residual_rms_later if later else self.residual_rms_earlier
            cause = ("the logger writes the current a sample late" if later else
                     "the current is read a row early (the logger no longer writes it late?)")
            out.append(f"the chain's force residual falls from {self.residual_rms:.3g} N to {rms:.3g} N rms with i_a "
                       f"read one row {'later' if later else 'earlier'}: {cause}, set log.current_shift = {shift}")
        elif self.offset_share > OFFSET_SHARE and abs(self.residual_mean) >= OFFSET_DOMINANCE * self.residual_rms:
            out.append(f"i_a carries {self.offset:+.3g} A ({100 * self.offset_share:.2g} % of its rms) that the "
                       f"chain does not take up (the mean force residual over k_f): a current offset (zero it in the "
                       f"drive, or subtract it from the log) or a constant force the chain lacks (gravity, a friction "
                       f"bias) biases the estimates")
        return out


def _residual(chain: MassSpringChain, x: FloatArray, i: FloatArray, ts: float, setup: Setup, skip: int) -> FloatArray:
    order: Literal[2, 3] = 3 if setup.dob_order == 3 else 2
    measured = reaction_force(x, i, ts, chain.actuator_mass, chain.force_constant, bandwidth=setup.dob_bandwidth,
                              rfob_bandwidth=setup.rfob_bandwidth, order=order)
    predicted = predicted_reaction_force(chain, x, i, ts, bandwidth=setup.dob_bandwidth,
                                         rfob_bandwidth=setup.rfob_bandwidth, order=order)
    return np.asarray((measured - predicted)[skip:], dtype=np.float64)


def check_current(setup: Setup, log: Log, chain: MassSpringChain | None = None) -> CurrentCheck | None:
    """Compare a log with the chain: is the current one row late (or early), does it carry an offset?

    Parameters
    ----------
    setup : Setup
        Its DOB/RFOB settings are the filter both reaction forces go through; its
        ``log.current_shift`` is the one the log was read with.
    log : Log
        The log, as :func:`arso.read_log` read it.
    chain : MassSpringChain, optional
        The chain the estimator was designed on (default ``setup.chain``).

    Returns
    -------
    CurrentCheck or None
        None when the log cannot be checked: it has rejected samples, :func:`arso.read_log`
        warned about it (a stuck encoder, a saturated current and jitter leave a residual
        of their own), its current or the force residual is constant, or it is not longer
        than the DOB/RFOB settling (which the residual skips) by at least 10 samples.

    Notes
    -----
    On logs of the tests' simulated rigs (1 and 2 kHz, 2 to 4 masses, slow runs and chirps,
    2026-12-17), reading the current of a correct log one row later or earlier left at
    least 0.965 times its residual (the chain true, 2 % or 20 % off), reading a current
    logged one row late one row later at most 0.61 times with the true chain
    (:data:`SHIFT_RATIO` is 0.75). A correct log's mean residual over ``k_f`` reached 2.2 %
    of the current's rms on a gentle one-way move (0.8 mA rms: the unlogged current noise's
    own mean), but at most 0.05 of the residual's rms; a 3 % offset on the tests' runs read
    2.3 to 3.7 % of the current's rms and at least 0.11 of the residual's rms
    (:data:`OFFSET_SHARE` 1 %, :data:`OFFSET_DOMINANCE` 0.1). docs/commissioning.md has the
    tables.

    Examples
    --------
    >>> from arso.models import MassSpringChain
    >>> rig = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> t = np.arange(300) * 1e-3
    >>> still = Log("mem", t, np.zeros(300), np.zeros(300), {}, 1e-3, 0.0, np.zeros(300, bool))
    >>> check_current(rig, still) is None  # a log without current says nothing
    True
    """
    chain = setup.chain if chain is None else chain
    ts = setup.sample_time
    skip = int(np.ceil(observers_settling(setup.dob, setup.rfob) / ts))
    x, i = log.x_a, log.i_a
    # A stuck encoder, a saturated current or jitter (read_log warned) leave a residual of their own.
    if log.rejected.any() or log.warnings or log.nsamples < skip + 10 + 1:
        return None
    rms = float(np.std(i))
    if not rms > 0.0:
        return None
    r = _residual(chain, x, i, ts, setup, skip)
    r_rms = float(np.sqrt(np.mean(r**2)))
    if not r_rms > 0.0:
        return None
    later = _residual(chain, x[:-1], i[1:], ts, setup, skip)
    shift = setup.log.current_shift
    earlier = _residual(chain, x[1:], i[:-1], ts, setup, skip) if shift > 0 else np.array([np.nan])
    mean = float(np.mean(r))
    return CurrentCheck(log.path, shift, r_rms, float(np.sqrt(np.mean(later**2))), float(np.sqrt(np.mean(earlier**2))),
                        mean, mean / chain.force_constant, rms)
