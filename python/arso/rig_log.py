"""Recorded logs of a rig: reading, unit conversion and the checks a log must pass.

A log holds, per sample ``k``, the time ``t_k``, the encoder position ``x_a[k]`` read at
``t_k`` and the current ``i_a[k]`` commanded at ``t_k`` and held until ``t_{k+1}`` (the
runtime's timing contract, docs/runtime.md). The set-up's ``[log]`` section says which
columns hold them and how to scale them to s, m and A, and which other columns (a
reference sensor, say) to scale to SI under which name; the remaining columns are kept
under their file names, in the file's units.
"""

from __future__ import annotations

import csv
import math
import os
import pathlib
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from arso._common import FloatArray
from arso.setup_file import LogColumn, Setup

__all__ = ["Log", "LogWarning", "MissingColumnError", "LogGapError", "read_log", "SAMPLE_TIME_TOLERANCE", "MIN_SAMPLES"]


#: Relative tolerance of the log's median sample interval against the set-up's sample time.
SAMPLE_TIME_TOLERANCE = 0.01
#: Fewest samples a log may have.
MIN_SAMPLES = 10
# An interval above this many median intervals is a gap (missing samples).
_GAP_FACTOR = 1.5
# Encoder unchanged this long (s) while the current moves: a stuck encoder.
_STUCK_SECONDS = 0.1
# Correlation of the encoder's acceleration with the current below this: a flipped sign.
_FLIPPED_CORRELATION = -0.5
# A log whose drive force and acceleration imply a mass this far outside m_a .. the whole chain: a unit error.
_MASS_FACTOR = 30.0
# Current at its extreme for this many consecutive samples: a saturation plateau.
_PLATEAU_SAMPLES = 5


class LogWarning(UserWarning):
    """A log passed its checks but looks suspicious (stuck encoder, current saturation, jitter)."""


class MissingColumnError(ValueError):
    """A log without a column that the set-up's ``[log]`` section reads.

    Raised by :func:`read_log`. A ``ValueError`` carrying the facts, so that a caller can
    word its own remedy (``arso estimate`` without ``--setup`` points to the set-up file):
    re-raise ``MissingColumnError(exc.path, exc.missing, exc.available, remedy=...)``.

    Parameters
    ----------
    path : str
        The log's file.
    missing : mapping of str to str
        ``{name: column}``: what the set-up reads (``t``, ``x_a``, ``i_a`` or an extra
        column's name) from which file column, for each column the file lacks.
    available : sequence of str
        The file's columns.
    remedy : str, optional
        What to do, in parentheses at the end of the message. Default: map them in the
        set-up's ``[log]`` section.

    Attributes
    ----------
    path, missing, available, remedy
        As given (``missing`` as a dict, ``available`` as a tuple).

    Examples
    --------
    >>> exc = MissingColumnError("log.csv", {"i_a": "iq"}, ["t", "enc", "current"])
    >>> print(exc)
    log.csv: no column 'iq' (i_a); the file has 't', 'enc', 'current' (map them in the set-up's [log] section)
    >>> exc.missing
    {'i_a': 'iq'}
    """

    def __init__(self, path: str, missing: Mapping[str, str], available: Sequence[str], *,
                 remedy: str = "map them in the set-up's [log] section") -> None:
        self.path = str(path)
        self.missing = dict(missing)
        self.available = tuple(available)
        self.remedy = remedy
        super().__init__(f"{self.path}: no column {', '.join(f'{c!r} ({n})' for n, c in self.missing.items())}; "
                         f"the file has {', '.join(repr(c) for c in self.available)} ({remedy})")

    def __reduce__(self) -> tuple[object, ...]:
        # The keyword-only argument is not in self.args: pickle (multiprocessing) rebuilds from the facts.
        return (_rebuild_missing_column, (self.path, self.missing, self.available, self.remedy))


def _rebuild_missing_column(path: str, missing: dict[str, str], available: tuple[str, ...],
                            remedy: str) -> MissingColumnError:
    return MissingColumnError(path, missing, available, remedy=remedy)


class LogGapError(ValueError):
    """Samples missing from a log: a gap in its time column, or an empty, NaN or non-numeric ``x_a`` or ``i_a`` cell.

    Raised by :func:`read_log` without ``allow_gaps``, which passes them to the runtime as
    rejected samples instead (docs/commissioning.md, "Gaps"). A ``ValueError`` carrying
    the facts, so that a caller without that option can word its own remedy (``arso
    identify``, whose fit needs every sample): re-raise ``LogGapError(exc.path, exc.row,
    exc.column, exc.fault, samples=exc.samples, gap=exc.gap, remedy=...)``. A bad cell of
    the time column is a plain ``ValueError``: no option passes it on.

    Parameters
    ----------
    path : str
        The log's file.
    row : int
        The file's line number (as an editor shows it) of the bad cell, or of the first
        sample after the gap.
    column : str
        The file column.
    fault : str
        What is wrong there (``"empty cell"``, ``"a gap of 0.004 s (3 missing samples)
        after t = 0.02 s"``).
    samples : int, optional
        Samples missing: 1 for a cell (default), the gap's count for a gap.
    gap : float, optional
        The gap's length in s; None (default) for a cell.
    remedy : str, optional
        What to do, in parentheses at the end of the message. Default: use
        ``--allow-gaps`` / ``allow_gaps=True``.

    Attributes
    ----------
    path, row, column, fault, samples, gap, remedy
        As given.

    Examples
    --------
    >>> exc = LogGapError("log.csv", 22, "enc", "empty cell")
    >>> print(exc)
    log.csv: row 22, column 'enc': empty cell (use --allow-gaps / allow_gaps=True to pass it to the runtime as a rejected sample)
    >>> print(LogGapError(exc.path, exc.row, exc.column, exc.fault, remedy="cut the log there"))
    log.csv: row 22, column 'enc': empty cell (cut the log there)
    """

    def __init__(self, path: str, row: int, column: str, fault: str, *, samples: int = 1, gap: float | None = None,
                 remedy: str | None = None) -> None:
        self.path = str(path)
        self.row = row
        self.column = column
        self.fault = fault
        self.samples = samples
        self.gap = gap
        if remedy is None:
            them = "it to the runtime as a rejected sample" if samples == 1 else "them to the runtime as rejected samples"
            remedy = f"use --allow-gaps / allow_gaps=True to pass {them}"
        self.remedy = remedy
        super().__init__(f"{self.path}: row {row}, column '{column}': {fault} ({remedy})")

    def __reduce__(self) -> tuple[object, ...]:
        # The keyword-only arguments are not in self.args: pickle (multiprocessing) rebuilds from the facts.
        return (_rebuild_log_gap, (self.path, self.row, self.column, self.fault, self.samples, self.gap, self.remedy))


def _rebuild_log_gap(path: str, row: int, column: str, fault: str, samples: int, gap: float | None,
                     remedy: str) -> LogGapError:
    return LogGapError(path, row, column, fault, samples=samples, gap=gap, remedy=remedy)


@dataclass(frozen=True, eq=False)
class Log:
    """A rig log in SI units.

    Parameters
    ----------
    path : str
        The file it was read from.
    t : ndarray, shape (n,)
        Sample instants, s.
    x_a : ndarray, shape (n,)
        Encoder position, m (NaN on rejected samples).
    i_a : ndarray, shape (n,)
        Commanded current, A (NaN on rejected samples).
    columns : dict of str to ndarray
        The file's other columns: those the set-up's ``[log]`` section declares
        (``NAME = { column = ..., scale = ... }``) under ``NAME`` in SI units, the rest
        under their file names, unscaled. Empty or non-numeric cells are NaN.
    sample_time : float
        Median sample interval, s.
    jitter : float
        Largest deviation of an interval from the median (gaps excluded), s.
    rejected : ndarray of bool, shape (n,)
        Samples that were missing, NaN or empty in the file (only with ``allow_gaps``);
        the runtime rejects them.
    warnings : tuple of str
        The :class:`LogWarning` messages issued while reading.
    si_columns : frozenset of str
        The names in ``columns`` that the ``[log]`` section scaled to SI (the others are
        in the file's units).
    current_shift : int
        The set-up's ``log.current_shift`` it was read with (rows by which ``i_a`` was
        moved up). Default 0.
    """

    path: str
    t: FloatArray
    x_a: FloatArray
    i_a: FloatArray
    columns: dict[str, FloatArray]
    sample_time: float
    jitter: float
    rejected: NDArray[np.bool_]
    warnings: tuple[str, ...] = field(default=())
    si_columns: frozenset[str] = field(default=frozenset())
    current_shift: int = 0

    @property
    def nsamples(self) -> int:
        """Number of samples."""
        return int(self.t.shape[0])

    @property
    def duration(self) -> float:
        """``nsamples * sample_time``, s."""
        return self.nsamples * self.sample_time

    def head(self, fraction: float) -> Log:
        """The first ``fraction`` of the samples (e.g. 0.75 for a fit that keeps the rest for validation).

        Parameters
        ----------
        fraction : float
            Share of the samples, 0 to 1.

        Returns
        -------
        Log
        """
        return self._part(slice(0, int(round(fraction * self.nsamples))))

    def tail(self, fraction: float) -> Log:
        """The last ``fraction`` of the samples.

        Parameters
        ----------
        fraction : float
            Share of the samples, 0 to 1.

        Returns
        -------
        Log
        """
        return self._part(slice(self.nsamples - int(round(fraction * self.nsamples)), None))

    def _part(self, s: slice) -> Log:
        return Log(self.path, self.t[s], self.x_a[s], self.i_a[s], {k: v[s] for k, v in self.columns.items()},
                   self.sample_time, self.jitter, self.rejected[s], self.warnings, self.si_columns, self.current_shift)


def read_log(path: str | os.PathLike[str], setup: Setup, *, allow_gaps: bool = False,
             min_duration: float | None = None, purpose: str = "this command") -> Log:
    """Read and check a CSV (with a header row) or ``.npz`` log of the rig.

    Parameters
    ----------
    path : str or path-like
        The log.
    setup : Setup
        The set-up: its ``[log]`` section maps and scales the columns (``t``, ``x_a``,
        ``i_a`` and any extra ones), its sample time is what the log's timing is checked
        against.
    allow_gaps : bool, optional
        Pass missing samples (a time gap), NaN and empty cells on to the runtime as
        rejected samples instead of refusing the log. Default False.
    min_duration : float, optional
        Refuse a log shorter than this, in s.
    purpose : str, optional
        What the log is for, named in the too-short message.

    Returns
    -------
    Log

    Raises
    ------
    MissingColumnError
        If a column the set-up reads is missing (a ``ValueError``).
    LogGapError
        Without ``allow_gaps``, if an ``x_a`` or ``i_a`` cell is empty, NaN or not a
        number, or there is a gap in time (a ``ValueError``; the message names row and
        column).
    ValueError
        If a ``t`` cell is empty, NaN or not a number; an extra column's name is also a
        column of the file; ``t`` does not increase strictly; the median interval differs
        from ``setup.sample_time`` by more than 1 %; or the log is too short.
    OSError
        If the file cannot be read.

    Warns
    -----
    LogWarning
        On a stuck encoder, on current plateaus that look like saturation, and on jitter
        above 10 % of the sample time.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from arso.models import MassSpringChain
    >>> setup = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019], [300.0], [0.1]), 1e-6)
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "log.csv"
    >>> _ = p.write_text("t,x_a,i_a\\n" + "".join(f"{k * 1e-3},{k * 1e-6},{(k % 5) * 0.01}\\n" for k in range(20)))
    >>> log = read_log(p, setup)
    >>> log.nsamples, log.sample_time
    (20, 0.001)
    """
    path = pathlib.Path(path)
    fmt = setup.log
    specs = {"t": fmt.t, "x_a": fmt.x_a, "i_a": fmt.i_a}
    raw, rows, table_notes = _read_table(path)
    extra = dict(fmt.columns)
    missing = {name: s.column for name, s in {**specs, **extra}.items() if s.column not in raw}
    if missing:
        raise MissingColumnError(str(path), missing, list(raw))
    n = len(raw[fmt.t.column])
    if n == 0:
        raise ValueError(f"{path}: the log has no samples")
    sig: dict[str, FloatArray] = {}
    bad = np.zeros(n, dtype=bool)
    for name, spec in specs.items():
        values, holes = _column(raw[spec.column], spec, rows)
        if holes.any() and (name == "t" or not allow_gaps):
            k = int(np.flatnonzero(holes)[0])
            fault = _describe(raw[spec.column][k])
            if name == "t":
                raise ValueError(f"{path}: row {rows[k]}, column '{spec.column}': {fault}")
            raise LogGapError(str(path), rows[k], spec.column, fault)
        sig[name] = values
        bad |= holes
    t = sig["t"]
    shift = fmt.current_shift
    if shift:
        if shift >= n:
            raise ValueError(f"{path}: current_shift = {shift} samples is not shorter than the log ({n} samples)")
        # The logger wrote i_a late: i_a[k] is on row k + shift; the last rows lose their encoder partner.
        sig["i_a"] = sig["i_a"][shift:]
        bad = bad[:-shift] | np.isnan(sig["i_a"])
        t, sig["x_a"] = t[:-shift], sig["x_a"][:-shift]
        rows = rows[:-shift]
    if len(t) < MIN_SAMPLES:
        raise ValueError(f"{path}: the log has {len(t)} samples; at least {MIN_SAMPLES} are needed")
    dt = np.diff(t)
    nonincreasing = np.flatnonzero(dt <= 0.0)
    if nonincreasing.size:
        k = int(nonincreasing[0]) + 1
        again = f" (row {rows[k - 1]} has the same time: a repeated row or timestamp? delete it)" if t[k] == t[k - 1] else ""
        raise ValueError(f"{path}: row {rows[k]}, column '{fmt.t.column}': time must increase strictly, "
                         f"got {t[k]:.9g} s after {t[k - 1]:.9g} s{again}")
    median = float(np.median(dt))
    ts = setup.sample_time
    if abs(median - ts) > SAMPLE_TIME_TOLERANCE * ts:
        raise ValueError(f"{path}: the median sample interval is {median:.6g} s, the set-up's sample_time is {ts:g} s "
                         f"(must agree within {100 * SAMPLE_TIME_TOLERANCE:g} %; "
                         f"{_time_unit_hint(median / ts, fmt.t.scale)})")
    gaps = np.flatnonzero(dt > _GAP_FACTOR * median)
    read = {s.column for s in (*specs.values(), *extra.values())}
    other = {c: _column(v, LogColumn(c), rows)[0][: len(t)] for c, v in raw.items() if c not in read}
    for name, spec in extra.items():
        if name in other:
            raise ValueError(f"{path}: the set-up's [log] section reads column '{spec.column}' as '{name}', but the "
                             f"file also has a column '{name}' (rename one of them)")
        other[name] = _column(raw[spec.column], spec, rows)[0][: len(t)]
    x, i = sig["x_a"], sig["i_a"]
    if gaps.size:
        k = int(gaps[0])
        lost = int(round(dt[k] / median)) - 1
        if not allow_gaps:
            raise LogGapError(str(path), rows[k + 1], fmt.t.column,
                              f"a gap of {dt[k]:.6g} s ({lost} missing sample{'s' if lost != 1 else ''}) "
                              f"after t = {t[k]:.9g} s", samples=lost, gap=float(dt[k]))
        t, x, i, bad, other = _fill_gaps(t, x, i, bad, other, gaps, median)
        rows = []  # sample indices no longer match file rows: name samples instead
    regular = np.delete(dt, gaps)
    jitter = float(np.max(np.abs(regular - median))) if regular.size else 0.0
    x = np.where(bad, np.nan, x)
    i = np.where(bad, np.nan, i)
    r, mass = _drive_response(x, i, setup)
    if r < _FLIPPED_CORRELATION:
        raise ValueError(f"{path}: column '{fmt.x_a.column}' accelerates against column '{fmt.i_a.column}' (correlation "
                         f"{r:.2f} of x_a's second difference with i_a): the encoder's or the current's sign is "
                         f"flipped; negate log.x_a.scale or log.i_a.scale so that a positive current pushes x_a up")
    chain = setup.chain
    total = chain.actuator_mass + float(np.sum(chain.masses))
    if r > -_FLIPPED_CORRELATION and not chain.actuator_mass / _MASS_FACTOR <= mass <= _MASS_FACTOR * total:
        raise ValueError(f"{path}: columns '{fmt.x_a.column}' and '{fmt.i_a.column}' imply a moving mass of {mass:.3g} kg "
                         f"(k_f i_a against x_a's acceleration), the set-up's actuator is {chain.actuator_mass:g} kg and "
                         f"the whole chain {total:.3g} kg: check log.x_a.scale = {fmt.x_a.scale:g} (to m) and "
                         f"log.i_a.scale = {fmt.i_a.scale:g} (to A)")
    notes = table_notes + _suspicions(t, x, i, bad, median, jitter, setup, rows, fmt.x_a.column, fmt.i_a.column)
    for note in notes:
        warnings.warn(f"{path}: {note}", LogWarning, stacklevel=2)
    log = Log(str(path), t, x, i, other, median, jitter, bad, tuple(notes), frozenset(extra), shift)
    if min_duration is not None and log.duration < min_duration:
        raise ValueError(f"{path}: the log is {log.duration:.3g} s long; {purpose} needs at least {min_duration:.3g} s")
    return log


def _read_table(path: pathlib.Path) -> tuple[dict[str, list[str] | FloatArray], list[int], list[str]]:
    """Columns of the file (CSV cells as text, ``.npz`` arrays as floats), the file row of each sample, notes."""
    if path.suffix.lower() == ".npz":
        with np.load(path, allow_pickle=False) as z:
            data: dict[str, list[str] | FloatArray] = {}
            for key in z.files:
                arr = np.asarray(z[key])
                if arr.ndim != 1:
                    raise ValueError(f"{path}: array '{key}' must be 1-D, got shape {arr.shape}")
                data[key] = arr.astype(np.float64)
        lengths = {len(v) for v in data.values()}
        if len(lengths) > 1:
            raise ValueError(f"{path}: the arrays have different lengths {sorted(lengths)}")
        return data, list(range(1, (lengths.pop() if lengths else 0) + 1)), []
    # utf-8-sig: a byte-order mark (spreadsheet exports) is not part of the first column's name.
    with path.open(newline="", encoding="utf-8-sig") as fh:
        # File line numbers (1-based) are kept so that messages name the line an editor shows.
        lines = [(n, line) for n, line in enumerate(fh, start=1) if not line.lstrip().startswith("#")]
    if not lines:
        raise ValueError(f"{path}: empty file (expected a header row)")
    # The header names the delimiter: ',' unless it holds ';' or tabs instead; then a
    # comma in a cell is a decimal comma.
    delimiter = max((",", ";", "\t"), key=lines[0][1].count)
    delimiter = delimiter if delimiter in lines[0][1] else ","
    notes: list[str] = []
    if len(lines) > 1 and not lines[-1][1].endswith(("\n", "\r")):
        # A logger stopped mid-write: the last line may hold a cut-off number.
        notes.append(f"the last line (row {lines[-1][0]}) has no line end (cut off while writing?); dropped it: "
                     f"{lines[-1][1].strip()!r}")
        lines = lines[:-1]
    header = [h.strip() for h in next(csv.reader([lines[0][1]], delimiter=delimiter))]
    if any(_is_number(h) for h in header):
        raise ValueError(f"{path}: the first row must be a header with column names, got {delimiter.join(header)}")
    cols: list[list[str]] = [[] for _ in header]
    rows: list[int] = []
    for line, text in lines[1:]:
        row = next(csv.reader([text], delimiter=delimiter), [])
        if not row:
            continue
        if len(row) != len(header):
            raise ValueError(f"{path}: row {line} has {len(row)} cells, the header has {len(header)} "
                             f"(delimiter {delimiter!r})")
        for col, cell in zip(cols, row):
            col.append(cell.strip() if delimiter == "," else cell.strip().replace(",", "."))
        rows.append(line)
    table: dict[str, list[str] | FloatArray] = {}
    for j, (name, col) in enumerate(zip(header, cols)):
        if not name:
            if any(col):
                raise ValueError(f"{path}: column {j + 1} has values but no name in the header (name it)")
            continue  # trailing delimiters: an empty column without a name
        if name in table:
            raise ValueError(f"{path}: the header names column '{name}' twice")
        table[name] = col
    return table, rows, notes


def _time_unit_hint(ratio: float, scale: float) -> str:
    """For a time column off by a power of ten (ms or µs read as s): the scale that fixes it."""
    power = round(math.log10(ratio)) if ratio > 0 else 0
    if power == 0 or abs(ratio / 10.0**power - 1.0) > SAMPLE_TIME_TOLERANCE:
        return f"is the time column in the unit its scale says, log.t.scale = {scale:g}?"
    return f"the time column reads 1e{power:+d} times the sample time: set log.t.scale = {scale * 10.0**-power:g}"


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _column(values: list[str] | FloatArray, spec: LogColumn, rows: list[int]) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Scaled column and the mask of empty / NaN / non-numeric cells."""
    if isinstance(values, np.ndarray):
        out = values.astype(np.float64)
    else:
        out = np.array([float(v) if _is_number(v) else math.nan for v in values], dtype=np.float64)
    holes = ~np.isfinite(out)
    return out * spec.scale, holes


def _describe(cell: str | float) -> str:
    if isinstance(cell, str):
        if not cell:
            return "empty cell"
        return "NaN" if cell.lower() in ("nan", "+nan", "-nan") else f"not a number: {cell!r}"
    return "NaN" if math.isnan(cell) else f"not finite: {cell!r}"


def _fill_gaps(t: FloatArray, x: FloatArray, i: FloatArray, bad: NDArray[np.bool_], other: dict[str, FloatArray],
               gaps: NDArray[np.intp], median: float) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_],
                                                            dict[str, FloatArray]]:
    """Insert the missing samples of each gap as NaN rows (one row per sample instant; the runtime rejects them).

    The runtime takes the next accepted sample as the next sample (docs/runtime.md,
    "Faults"): a gap while the axis moves reaches the DOB as a position jump
    (docs/commissioning.md, "Gaps").
    """
    pieces_t, pieces_x, pieces_i, pieces_b = [], [], [], []
    pieces_o: dict[str, list[FloatArray]] = {k: [] for k in other}
    start = 0
    for g in gaps:
        stop = int(g) + 1
        lost = int(round((t[stop] - t[stop - 1]) / median)) - 1
        pieces_t += [t[start:stop], t[stop - 1] + median * np.arange(1, lost + 1)]
        pieces_x += [x[start:stop], np.full(lost, np.nan)]
        pieces_i += [i[start:stop], np.full(lost, np.nan)]
        pieces_b += [bad[start:stop], np.ones(lost, dtype=bool)]
        for k, v in other.items():
            pieces_o[k] += [v[start:stop], np.full(lost, np.nan)]
        start = stop
    pieces_t.append(t[start:])
    pieces_x.append(x[start:])
    pieces_i.append(i[start:])
    pieces_b.append(bad[start:])
    for k, v in other.items():
        pieces_o[k].append(v[start:])
    return (np.concatenate(pieces_t), np.concatenate(pieces_x), np.concatenate(pieces_i), np.concatenate(pieces_b),
            {k: np.concatenate(v) for k, v in pieces_o.items()})


def _drive_response(x: FloatArray, i: FloatArray, setup: Setup) -> tuple[float, float]:
    """Correlation of ``x_a``'s acceleration with the drive force, and the mass that relates them (NaN-free samples).

    ``m_a`` times the actuator's acceleration is the drive force ``k_f i_a`` less the
    reaction force; over a log that moves the axis the two agree in sign, at low
    frequencies (the whole chain follows) and at high ones (the chain stays behind), and
    their ratio lies between ``m_a`` and the whole chain's mass (0.047 kg on the README's
    rig of 0.050 kg and 0.098 kg). ``x[k+1] - 2 x[k] + x[k-1]`` integrates the currents
    ``i[k-1]`` and ``i[k]``. Returns (0, nan) when either signal is constant.
    """
    ts = setup.sample_time
    acc = (x[2:] - 2.0 * x[1:-1] + x[:-2]) / ts**2
    force = 0.5 * setup.chain.force_constant * (i[:-2] + i[1:-1])
    ok = np.isfinite(acc) & np.isfinite(force)
    if not ok.any():
        return 0.0, math.nan
    acc, force = acc[ok] - acc[ok].mean(), force[ok] - force[ok].mean()
    cross = float(np.dot(acc, force))
    norm = math.sqrt(float(np.dot(acc, acc)) * float(np.dot(force, force)))
    if not norm > 0.0:
        return 0.0, math.nan
    return cross / norm, float(np.dot(force, force)) / cross


def _runs(mask: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """``(start, length)`` of each run of True in ``mask``."""
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, stops)]


def _where(rows: list[int], k: int) -> str:
    return f"row {rows[k]}" if k < len(rows) else f"sample {k}"


def _suspicions(t: FloatArray, x: FloatArray, i: FloatArray, bad: NDArray[np.bool_], ts: float, jitter: float,
                setup: Setup, rows: list[int], x_col: str, i_col: str) -> list[str]:
    notes = []
    if jitter > 0.1 * ts:
        notes.append(f"timing jitter up to {jitter:.3g} s ({100 * jitter / ts:.0f} % of the sample interval)")
    good = ~bad
    i_span = float(np.ptp(i[good])) if good.any() else 0.0
    # Stuck encoder: the reading does not change for a while although the current does.
    same = np.zeros(len(x), dtype=bool)
    same[1:] = (x[1:] == x[:-1]) & good[1:] & good[:-1]
    for start, length in _runs(same):
        a = start - 1
        if length * ts >= _STUCK_SECONDS and i_span > 0.0 and np.ptp(i[a:start + length]) > 0.05 * i_span:
            notes.append(f"column '{x_col}' is stuck at {x[a]:.9g} m for {length} samples from {_where(rows, a)} "
                         f"(t = {t[a]:.6g} s) while the current changes: encoder fault or lost counts?")
            break
    # Saturation: the current sits at its extreme magnitude (either sign, a drive limits
    # both) for several samples, in one stretch or in the short flats of a clipped oscillation.
    peak = float(np.max(np.abs(i[good]))) if good.any() else 0.0
    if peak > 0.0:
        limit = setup.max_current
        at_peak = good & (np.abs(np.abs(i) - peak) <= 1e-9 * peak)
        flats = [(start, length) for start, length in _runs(at_peak) if length >= 2]
        total = sum(length for _, length in flats)
        if total >= _PLATEAU_SAMPLES:
            start, length = max(flats, key=lambda run: run[1])
            known = f" (max_current = {limit:g} A)" if limit is not None else ""
            notes.append(f"column '{i_col}' stays at |i_a| = {peak:.6g} A for {total} samples in {len(flats)} "
                         f"stretch(es), the longest {length} from {_where(rows, start)} (t = {t[start]:.6g} s): "
                         f"looks like current saturation{known}")
    return notes
