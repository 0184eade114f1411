"""The set-up file: one TOML file that describes a rig (actuator, chain, sensors, observers, logs).

The keys, with their units::

    sample_time = 0.001            # s
    [actuator]
    mass = 0.059                   # kg (nominal, data sheet)
    force_constant = 6.43          # N/A
    [chain]
    masses = [0.019, 0.019, 0.019] # kg
    stiffness = [300.0, 300.0, 300.0]   # N/m, k_0 joins the actuator to mass 1
    damping = [0.1, 0.1, 0.1]      # N s/m
    ground_stiffness = 0.0         # N/m, optional
    ground_damping = 0.0           # N s/m, optional
    [sensors]
    encoder_resolution = 1e-6      # m
    current_noise = 0.005          # A rms, optional
    max_current = 5.0              # A, optional: the runtime's current bounds
    encoder_range = [-0.1, 0.1]    # m, optional: the runtime's position bounds
    [observers]
    dob_bandwidth = 628.0          # rad/s
    rfob_bandwidth = 628.0         # rad/s
    dob_order = 2
    [log]                          # optional: how to read the rig's own log files
    t = { column = "time", scale = 1.0 }
    x_a = { column = "enc", scale = 1e-6 }
    i_a = { column = "iq_ref", scale = 1e-3 }
    current_shift = 0              # samples, if the logger writes i_a late
    laser3 = { column = "L3", scale = 1e-6 }  # any other NAME: an extra column, to SI

Any other key of ``[log]`` names an extra column: ``NAME = { column = "...", scale = ... }``
reads the file's column ``column``, multiplies it by ``scale`` (to its SI unit) and puts
it in :attr:`arso.rig_log.Log.columns` under ``NAME``. Columns that no entry names are
kept under their file name, with the file's values (unscaled).

Reading uses :mod:`tomllib`; writing uses ``tomli-w`` (a small, maintained TOML writer:
the standard library only reads TOML).
"""

from __future__ import annotations

import math
import os
import pathlib
import tomllib
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from arso._common import MAX_SAMPLE_TIME, positive_value
from arso.designs import DOBParams, RFOBParams
from arso.kalman_design import NoiseModel
from arso.models import MassSpringChain

__all__ = ["LogColumn", "LogFormat", "Setup", "MAX_SAMPLE_TIME"]

# Largest plausible encoder resolution, m: above it the value is usually micrometres typed as metres.
_MAX_ENCODER_RESOLUTION = 1e-3
# Keys of [log] that are not extra columns.
_LOG_KEYS = ("t", "x_a", "i_a", "current_shift")


@dataclass(frozen=True)
class LogColumn:
    """Where one signal is in a log file, and the factor to its SI unit.

    Parameters
    ----------
    column : str
        Column name in the CSV header (or array name in an ``.npz`` file).
    scale : float, optional
        Factor from the file's unit to the SI unit (for example 1e-6 for µm), non-zero; a
        negative factor also flips the sign (an encoder or a current logged the other way
        round). Default 1.
    """

    column: str
    scale: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.column, str) or not self.column:
            raise ValueError(f"column must be a non-empty column name, got {self.column!r}")
        scale = self.scale
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not math.isfinite(scale) or scale == 0:
            raise ValueError(f"scale must be a non-zero number in SI unit per file unit (negative flips the sign), "
                             f"got {scale!r}")
        object.__setattr__(self, "scale", float(scale))


@dataclass(frozen=True)
class LogFormat:
    """The ``[log]`` section: column names, scales, the current shift and extra columns.

    Parameters
    ----------
    t, x_a, i_a : LogColumn
        Time (to s), encoder position (to m) and commanded current (to A).
    current_shift : int, optional
        Samples by which the logger writes ``i_a`` late: ``i_a[k]`` is read from row
        ``k + current_shift``. Default 0.
    columns : mapping of str to LogColumn, optional
        Extra columns: ``{NAME: LogColumn(column, scale)}`` puts the file's column
        ``column``, times ``scale`` (to SI), in the log's ``columns`` under ``NAME`` (for
        example a reference laser logged in µm). Columns no entry names keep their file
        name and values. Default none.

    Raises
    ------
    ValueError
        If a ``columns`` name is one of ``t``, ``x_a``, ``i_a``, ``current_shift``, or
        one file column is read twice.

    Examples
    --------
    >>> fmt = LogFormat(x_a=LogColumn("enc", 1e-6), columns={"laser3": LogColumn("L3", 1e-6)})
    >>> fmt.columns["laser3"].scale, fmt.is_default
    (1e-06, False)
    """

    t: LogColumn = field(default_factory=lambda: LogColumn("t"))
    x_a: LogColumn = field(default_factory=lambda: LogColumn("x_a"))
    i_a: LogColumn = field(default_factory=lambda: LogColumn("i_a"))
    current_shift: int = 0
    columns: Mapping[str, LogColumn] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("t", "x_a", "i_a"):
            if not isinstance(getattr(self, name), LogColumn):
                raise ValueError(f"{name} must be a LogColumn, got {getattr(self, name)!r}")
        if self.t.scale < 0:
            raise ValueError(f"t.scale must be a positive number in s per file unit, got {self.t.scale!r}")
        if isinstance(self.current_shift, bool) or not isinstance(self.current_shift, int) or self.current_shift < 0:
            raise ValueError(f"current_shift must be a whole number of samples >= 0, got {self.current_shift!r}")
        if not isinstance(self.columns, Mapping):
            raise ValueError(f"columns must map names to LogColumn, got {self.columns!r}")
        extra = dict(self.columns)
        read = {self.t.column: "t", self.x_a.column: "x_a", self.i_a.column: "i_a"}
        if len(read) < 3:
            raise ValueError(f"t, x_a and i_a must be read from three different columns, got "
                             f"{self.t.column!r}, {self.x_a.column!r}, {self.i_a.column!r}")
        for name, col in extra.items():
            if not isinstance(name, str) or not name or name in _LOG_KEYS:
                raise ValueError(f"an extra column needs a name other than {', '.join(_LOG_KEYS)}, got {name!r}")
            if not isinstance(col, LogColumn):
                raise ValueError(f"columns[{name!r}] must be a LogColumn, got {col!r}")
            if col.column in read:
                raise ValueError(f"columns[{name!r}] reads column {col.column!r}, which {read[col.column]} already "
                                 f"reads")
            read[col.column] = name
        # Read-only, so that the frozen format (and its hash) cannot change.
        object.__setattr__(self, "columns", types.MappingProxyType(extra))

    def __hash__(self) -> int:
        return hash((self.t, self.x_a, self.i_a, self.current_shift, tuple(sorted(self.columns.items()))))

    @property
    def is_default(self) -> bool:
        """True when the file needs no ``[log]`` section (SI columns ``t``, ``x_a``, ``i_a``)."""
        return self == LogFormat()


@dataclass(frozen=True)
class Setup:
    """A rig: its physical model, sample time, sensors, observer settings and log format.

    Parameters
    ----------
    sample_time : float
        ``Ts`` in s.
    chain : MassSpringChain
        Actuator and chain parameters (nominal, data sheet; or identified).
    encoder_resolution : float
        Encoder count in m.
    current_noise : float or None, optional
        Current noise in A rms (None: not given).
    max_current : float or None, optional
        Current limit in A: the runtime clamps ``|i_a|`` to it.
    encoder_range : (float, float) or None, optional
        Encoder range ``(min, max)`` in m: the runtime clamps ``x_a`` to it.
    dob_bandwidth, rfob_bandwidth : float, optional
        DOB and RFOB bandwidths in rad/s. Default 628.
    dob_order : {2, 3}, optional
        DOB order. Default 2.
    log : LogFormat, optional
        How to read the rig's logs (default: SI columns ``t``, ``x_a``, ``i_a``).
    comment : str, optional
        Written as ``#`` lines at the top of the file by :meth:`save` (for example what was
        identified from which log); read back by :meth:`load`.

    Raises
    ------
    ValueError
        If a value is not plausible (the message names the field and its unit).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> s = Setup(0.001, MassSpringChain(0.059, 6.43, [0.019] * 2, [300.0] * 2, [0.1] * 2), 1e-6)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rig.toml"
    >>> Setup.load(s.save(path)) == s
    True
    >>> s.dob.bandwidth, s.chain.nmasses
    (628.0, 2)
    """

    sample_time: float
    chain: MassSpringChain
    encoder_resolution: float
    current_noise: float | None = None
    max_current: float | None = None
    encoder_range: tuple[float, float] | None = None
    dob_bandwidth: float = 628.0
    rfob_bandwidth: float = 628.0
    dob_order: int = 2
    log: LogFormat = field(default_factory=LogFormat)
    comment: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        _check_setup(self)

    # ------------------------------------------------------------------ derived settings

    @property
    def dob(self) -> DOBParams:
        """The runtime's DOB: the data sheet's actuator mass and force constant, the set-up's bandwidth and order."""
        return DOBParams(self.chain.actuator_mass, self.chain.force_constant, self.dob_bandwidth, self.dob_order)

    @property
    def rfob(self) -> RFOBParams:
        """The runtime's RFOB at the set-up's bandwidth."""
        return RFOBParams(self.rfob_bandwidth)

    @property
    def noise(self) -> NoiseModel:
        """Noise model of the Kalman designs: encoder resolution and, when given, current noise."""
        if self.current_noise is None:
            return NoiseModel(encoder_resolution=self.encoder_resolution)
        return NoiseModel(encoder_resolution=self.encoder_resolution, current_noise=self.current_noise)

    @property
    def position_bounds(self) -> tuple[float, float] | None:
        """The runtime's encoder bounds in m, or None."""
        return self.encoder_range

    @property
    def current_bounds(self) -> tuple[float, float] | None:
        """The runtime's current bounds ``(-max_current, max_current)`` in A, or None."""
        return None if self.max_current is None else (-self.max_current, self.max_current)

    # ------------------------------------------------------------------ files

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Setup:
        """Read a set-up file.

        Parameters
        ----------
        path : str or path-like
            The TOML file.

        Returns
        -------
        Setup

        Raises
        ------
        ValueError
            If a key is missing, has the wrong type or an implausible value; the message
            names the file, the key path (e.g. ``chain.masses[1]``) and the expected unit.
        OSError
            If the file cannot be read.
        """
        path = pathlib.Path(path)
        text = path.read_text(encoding="utf-8")
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not valid TOML: {exc}") from None
        comment = "\n".join(line[1:].strip() for line in _leading_comments(text))
        return _from_dict(data, str(path), comment)

    def save(self, path: str | os.PathLike[str]) -> pathlib.Path:
        """Write this set-up as TOML (the keys of the module notes; ``comment`` as leading ``#`` lines).

        Parameters
        ----------
        path : str or path-like
            File to write.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        import tomli_w

        path = pathlib.Path(path)
        head = "".join(f"# {line}\n".replace("# \n", "#\n") for line in self.comment.splitlines())
        path.write_text(head + tomli_w.dumps(self.to_dict()), encoding="utf-8")
        return path

    def to_dict(self) -> dict[str, Any]:
        """The set-up as the nested dict of its TOML file (optional keys left out when unset).

        Returns
        -------
        dict
            ``{"sample_time": ..., "actuator": {...}, "chain": {...}, ...}``.
        """
        c = self.chain
        chain: dict[str, Any] = {"masses": list(c.masses), "stiffness": list(c.stiffness), "damping": list(c.damping)}
        if c.ground_stiffness:
            chain["ground_stiffness"] = c.ground_stiffness
        if c.ground_damping:
            chain["ground_damping"] = c.ground_damping
        sensors: dict[str, Any] = {"encoder_resolution": self.encoder_resolution}
        if self.current_noise is not None:
            sensors["current_noise"] = self.current_noise
        if self.max_current is not None:
            sensors["max_current"] = self.max_current
        if self.encoder_range is not None:
            sensors["encoder_range"] = list(self.encoder_range)
        out: dict[str, Any] = {
            "sample_time": self.sample_time,
            "actuator": {"mass": c.actuator_mass, "force_constant": c.force_constant},
            "chain": chain,
            "sensors": sensors,
            "observers": {"dob_bandwidth": self.dob_bandwidth, "rfob_bandwidth": self.rfob_bandwidth,
                          "dob_order": self.dob_order},
        }
        if not self.log.is_default:
            lg = self.log
            out["log"] = {name: {"column": col.column, "scale": col.scale}
                          for name, col in (("t", lg.t), ("x_a", lg.x_a), ("i_a", lg.i_a))}
            out["log"]["current_shift"] = lg.current_shift
            out["log"].update({name: {"column": col.column, "scale": col.scale} for name, col in lg.columns.items()})
        return out


# ---------------------------------------------------------------------- validation


def _leading_comments(text: str) -> list[str]:
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        lines.append(line)
    return lines


class _Reader:
    """Typed look-ups in the parsed TOML, with errors naming the file, the key path and the unit."""

    def __init__(self, data: dict[str, Any], where: str) -> None:
        self.data = data
        self.where = where

    def fail(self, key: str, expected: str, got: Any = None, missing: bool = False) -> ValueError:
        if missing:
            return ValueError(f"{self.where}: missing key '{key}' ({expected})")
        return ValueError(f"{self.where}: '{key}' must be {expected}, got {got!r}")

    def table(self, key: str, required: bool = True) -> dict[str, Any]:
        if key not in self.data:
            if required:
                raise self.fail(key, "a table", missing=True)
            return {}
        value = self.data[key]
        if not isinstance(value, dict):
            raise self.fail(key, "a table ([" + key + "])", value)
        return value

    def number(self, table: dict[str, Any], path: str, unit: str, *, positive: bool = True, required: bool = True,
               default: float | None = None) -> float | None:
        key = path.rsplit(".", 1)[-1]
        if key not in table:
            if required:
                raise self.fail(path, f"a number in {unit}", missing=True)
            return default
        return self.value(table[key], path, unit, positive=positive)

    def value(self, value: Any, path: str, unit: str, *, positive: bool = True) -> float:
        kind = f"a positive number in {unit}" if positive else f"a non-negative number in {unit}"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(path, kind, value)
        v = float(value)
        if not math.isfinite(v) or v < 0.0 or (positive and v == 0.0):
            raise self.fail(path, kind, value)
        return v

    def numbers(self, table: dict[str, Any], path: str, unit: str, *, positive: bool) -> list[float]:
        key = path.rsplit(".", 1)[-1]
        if key not in table:
            raise self.fail(path, f"a list of numbers in {unit}", missing=True)
        values = table[key]
        if not isinstance(values, list) or not values:
            raise self.fail(path, f"a non-empty list of numbers in {unit}", values)
        return [self.value(v, f"{path}[{j}]", unit, positive=positive) for j, v in enumerate(values)]


def _from_dict(data: dict[str, Any], where: str, comment: str = "") -> Setup:
    r = _Reader(data, where)
    known = {"sample_time", "actuator", "chain", "sensors", "observers", "log"}
    unknown = sorted(set(data) - known)
    if unknown:
        raise ValueError(f"{where}: unknown key '{unknown[0]}' (expected {', '.join(sorted(known))})")
    if "sample_time" not in data:
        raise r.fail("sample_time", "a number in s", missing=True)
    ts = r.value(data["sample_time"], "sample_time", "s")
    if ts > MAX_SAMPLE_TIME:
        raise ValueError(f"{where}: 'sample_time' must be in s (at most {MAX_SAMPLE_TIME} s), got {data['sample_time']!r}"
                         f" (milliseconds typed as seconds? 1 kHz is 0.001)")
    act, ch, sens, obs = r.table("actuator"), r.table("chain"), r.table("sensors"), r.table("observers", required=False)
    for name, table, keys in (("actuator", act, {"mass", "force_constant"}),
                              ("chain", ch, {"masses", "stiffness", "damping", "ground_stiffness", "ground_damping"}),
                              ("sensors", sens, {"encoder_resolution", "current_noise", "max_current", "encoder_range"}),
                              ("observers", obs, {"dob_bandwidth", "rfob_bandwidth", "dob_order"})):
        extra = sorted(set(table) - keys)
        if extra:
            raise ValueError(f"{where}: unknown key '{name}.{extra[0]}' (expected one of {', '.join(sorted(keys))})")
    masses = r.numbers(ch, "chain.masses", "kg", positive=True)
    stiffness = r.numbers(ch, "chain.stiffness", "N/m", positive=False)
    damping = r.numbers(ch, "chain.damping", "N s/m", positive=False)
    for key, values in (("chain.stiffness", stiffness), ("chain.damping", damping)):
        if len(values) != len(masses):
            raise ValueError(f"{where}: '{key}' must have {len(masses)} entries (one per mass in chain.masses), "
                             f"got {len(values)}")
    if stiffness[0] == 0.0:
        raise ValueError(f"{where}: 'chain.stiffness[0]' must be a positive number in N/m (it joins the actuator to "
                         f"mass 1), got 0")
    chain = MassSpringChain(
        _req(r.number(act, "actuator.mass", "kg")), _req(r.number(act, "actuator.force_constant", "N/A")),
        masses, stiffness, damping,
        _req(r.number(ch, "chain.ground_stiffness", "N/m", positive=False, required=False, default=0.0)),
        _req(r.number(ch, "chain.ground_damping", "N s/m", positive=False, required=False, default=0.0)),
    )
    encoder_range = None
    if "encoder_range" in sens:
        rng = sens["encoder_range"]
        if (not isinstance(rng, list) or len(rng) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float))
                                                              for v in rng) or not float(rng[0]) < float(rng[1])):
            raise r.fail("sensors.encoder_range", "[min, max] in m with min < max", rng)
        encoder_range = (float(rng[0]), float(rng[1]))
    resolution = _req(r.number(sens, "sensors.encoder_resolution", "m"))
    if resolution > _MAX_ENCODER_RESOLUTION:
        raise ValueError(f"{where}: 'sensors.encoder_resolution' must be in m (at most {_MAX_ENCODER_RESOLUTION:g} m), "
                         f"got {sens['encoder_resolution']!r} (micrometres typed as metres? 1 um is 1e-6)")
    order = obs.get("dob_order", 2)
    if isinstance(order, bool) or order not in (2, 3):
        raise r.fail("observers.dob_order", "2 or 3", order)
    return Setup(
        sample_time=ts, chain=chain,
        encoder_resolution=resolution,
        current_noise=r.number(sens, "sensors.current_noise", "A rms", positive=False, required=False),
        max_current=r.number(sens, "sensors.max_current", "A", required=False),
        encoder_range=encoder_range,
        dob_bandwidth=_req(r.number(obs, "observers.dob_bandwidth", "rad/s", required=False, default=628.0)),
        rfob_bandwidth=_req(r.number(obs, "observers.rfob_bandwidth", "rad/s", required=False, default=628.0)),
        dob_order=int(order),
        log=_log_format(r, r.table("log", required=False)),
        comment=comment,
    )


def _req(value: float | None) -> float:
    assert value is not None  # required keys raise before this
    return value


def _log_format(r: _Reader, table: dict[str, Any]) -> LogFormat:
    units = {"t": "s", "x_a": "m", "i_a": "A"}
    extra = [name for name in table if name not in _LOG_KEYS]
    cols: dict[str, LogColumn] = {}
    for name in (*units, *extra):
        spec = table.get(name, {"column": name})
        if isinstance(spec, str):
            spec = {"column": spec}
        what = "" if name in units else " (an extra column, read into the log under this name)"
        if not isinstance(spec, dict) or not isinstance(spec.get("column"), str) or not spec["column"]:
            raise r.fail(f"log.{name}", '{ column = "NAME", scale = FACTOR }' + what, spec)
        bad = sorted(set(spec) - {"column", "scale"})
        if bad:
            raise ValueError(f"{r.where}: unknown key 'log.{name}.{bad[0]}' (expected column, scale)")
        unit = units.get(name, "SI unit")
        scale = spec.get("scale", 1.0)
        if name == "t":
            scale = r.value(scale, "log.t.scale", "s per file unit")
        elif isinstance(scale, bool) or not isinstance(scale, (int, float)) or not math.isfinite(scale) or scale == 0:
            raise r.fail(f"log.{name}.scale", f"a non-zero number in {unit} per file unit (negative flips the sign)",
                         scale)
        cols[name] = LogColumn(spec["column"], float(scale))
    shift = table.get("current_shift", 0)
    if isinstance(shift, bool) or not isinstance(shift, int) or shift < 0:
        raise r.fail("log.current_shift", "a whole number of samples >= 0", shift)
    read: dict[str, str] = {}
    for name, col in cols.items():
        if col.column in read:
            raise ValueError(f"{r.where}: 'log.{name}' reads column '{col.column}', which 'log.{read[col.column]}' "
                             f"already reads")
        read[col.column] = name
    return LogFormat(cols["t"], cols["x_a"], cols["i_a"], shift, {name: cols[name] for name in extra})


def _check_setup(s: Setup) -> None:
    """Validation of a directly constructed Setup (a file's values were checked with their key paths)."""
    if not isinstance(s.chain, MassSpringChain):
        raise ValueError(f"chain must be a MassSpringChain, got {type(s.chain).__name__}")
    ts = _positive_number(s.sample_time, "sample_time", "s")
    if ts > MAX_SAMPLE_TIME:
        raise ValueError(f"sample_time must be in s (at most {MAX_SAMPLE_TIME} s), got {s.sample_time!r} "
                         f"(milliseconds typed as seconds? 1 kHz is 0.001)")
    object.__setattr__(s, "sample_time", ts)
    resolution = _positive_number(s.encoder_resolution, "encoder_resolution", "m")
    if resolution > _MAX_ENCODER_RESOLUTION:
        raise ValueError(f"encoder_resolution must be in m (at most {_MAX_ENCODER_RESOLUTION:g} m), got "
                         f"{s.encoder_resolution!r} (micrometres typed as metres? 1 um is 1e-6)")
    object.__setattr__(s, "encoder_resolution", resolution)
    if s.current_noise is not None:
        v = _positive_number(s.current_noise, "current_noise", "A rms", allow_zero=True)
        object.__setattr__(s, "current_noise", v)
    if s.max_current is not None:
        object.__setattr__(s, "max_current", _positive_number(s.max_current, "max_current", "A"))
    if s.encoder_range is not None:
        lo, hi = (float(v) for v in s.encoder_range)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ValueError(f"encoder_range must be (min, max) in m with min < max, got {s.encoder_range!r}")
        object.__setattr__(s, "encoder_range", (lo, hi))
    for name in ("dob_bandwidth", "rfob_bandwidth"):
        object.__setattr__(s, name, _positive_number(getattr(s, name), name, "rad/s"))
    if isinstance(s.dob_order, bool) or s.dob_order not in (2, 3):
        raise ValueError(f"dob_order must be 2 or 3, got {s.dob_order!r}")
    if not isinstance(s.log, LogFormat):
        raise ValueError(f"log must be a LogFormat, got {type(s.log).__name__}")


def _positive_number(value: Any, name: str, unit: str, allow_zero: bool = False) -> float:
    """A set-up value through :func:`arso._common.positive_value`, as ValueError only (a bad file)."""
    kind = "a non-negative" if allow_zero else "a positive"
    expected = f"{name} must be {kind} number in {unit}"
    if isinstance(value, bool):
        raise ValueError(f"{expected}, got {value!r}")
    try:
        return positive_value(value, expected, allow_zero=allow_zero)
    except TypeError as exc:
        raise ValueError(str(exc)) from None
