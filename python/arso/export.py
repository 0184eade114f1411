"""Export of a design: Rust source for a ``no_std`` firmware crate, and exact JSON.

``to_rust`` writes ``pub const`` arrays (row-major) and parameter structs plus a ``build()``
that constructs the estimator with the crate's public API, so the firmware carries no
design code and no matrix exponential (nalgebra's is std-only). Literals are written with
full round-trip precision in the chosen scalar: for ``f32`` the value is first rounded to
the nearest ``f32`` (as the Python runtime's ``dtype="float32"`` does) and printed with the
shortest decimal that reads back as that same ``f32``; for ``f64`` the shortest decimal
that reads back as the same ``f64`` (Python's ``repr``). Rust parses float literals
correctly rounded, so the firmware's constants are bit-identical to Python's.

``to_json`` / ``from_json`` serialise an :class:`~arso.designs.ObserverDesign` (every field,
including the placement report, the covariance and the chain), a
:class:`~arso.designs.PaperFormDesign` or a :class:`RuntimeConfig` so that reading gives
back bit-identical arrays and floats (floats via ``repr``; NaN and infinities, which JSON
lacks, as tagged strings). The document is ``{"format": "arso-design", "version": 1,
"kind": <class name>, "data": <fields>}``; values are JSON numbers, strings, booleans and
null, lists for tuples, and tagged objects ``{"ndarray": {"dtype", "shape", "data"}}``
(complex arrays with ``"real"``/``"imag"``), ``{"float": "nan" | "inf" | "-inf"}``,
``{"complex": [re, im]}``, ``{"dict": {...}}`` and ``{"dataclass": name, "fields": {...}}``.
Reading validates everything and raises a ``ValueError`` that names the missing or
corrupted field by its path (e.g. ``ObserverDesign.dob.mass``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .designs import DOBParams, ObserverDesign, PaperFormDesign, RFOBParams
from .models import MassSpringChain
from .placement import ObserverPlacement

__all__ = ["RuntimeConfig", "to_rust", "to_json", "from_json", "FORMAT", "VERSION"]

FloatArray = NDArray[np.float64]
Scalar = Literal["f32", "f64"]

#: The ``"format"`` field of every document.
FORMAT = "arso-design"
#: Version written by :func:`to_json`; :func:`from_json` reads this and older.
VERSION = 1

#: Number of input columns of the estimator's observer, ``u = [x_a, v_hat_a, i_a]``.
NU = 3
_FORMS = ("predictor", "current")
_META_TYPES = (str, int, float, bool, type(None))


def _matrix(value: Any, name: str, shape: tuple[int, int]) -> FloatArray:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real numeric array") from exc
    if arr.size != shape[0] * shape[1] or (arr.ndim == 2 and arr.shape != shape) or arr.ndim > 2:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    arr = arr.reshape(shape)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class RuntimeConfig:
    """The runtime's parameter set: what a firmware build needs, and nothing else.

    Parameters
    ----------
    phi : array_like, shape (n, n)
        Observer transition matrix.
    gamma0, gamma1 : array_like, shape (n, 3)
        Weights of ``u[k]`` and ``u[k+1]``, ``u = [x_a, v_hat_a, i_a]``.
    c : array_like, shape (1, n)
        Output row.
    d : array_like, shape (1, 3)
        Feed-through.
    k : array_like, shape (n, 1)
        Gain (predictor gain in ``"predictor"`` form, filter gain in ``"current"`` form).
    form : {"predictor", "current"}
        What ``step`` returns and what ``k`` means (docs/runtime.md).
    sample_time : float
        ``Ts`` in s, positive.
    dob : DOBParams or None
        Disturbance observer; ``None`` for an encoder-output design (``y = x_a``, no DOB
        or RFOB; then ``rfob`` must be ``None`` too).
    rfob : RFOBParams or None
        Reaction force observer.
    x0 : array_like, shape (n,), optional
        Initial estimate (default zero).
    state_names : tuple of str, optional
        Names of the observer states (default ``s0, s1, ...``).
    output : str, optional
        ``"f_reac"`` (default when there is a DOB) or ``"x_a"`` (encoder design).
    method : str, optional
        How the design was made (free text, default ``"custom"``).
    metadata : dict, optional
        Extra ``str`` keys to ``str``/``int``/``float``/``bool``/``None`` values, carried
        through JSON and written as comments into Rust.

    Raises
    ------
    ValueError
        If a shape does not match, a value is not finite, ``form`` or ``output`` is
        unknown, ``sample_time`` is not positive, only one of ``dob``/``rfob`` is given,
        or ``metadata`` holds other types.
    """

    phi: FloatArray
    gamma0: FloatArray
    gamma1: FloatArray
    c: FloatArray
    d: FloatArray
    k: FloatArray
    form: str
    sample_time: float
    dob: DOBParams | None
    rfob: RFOBParams | None
    x0: FloatArray | None = None
    state_names: tuple[str, ...] = ()
    output: str = ""
    method: str = "custom"
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        phi = np.array(self.phi, dtype=np.float64)
        if phi.ndim != 2 or phi.shape[0] != phi.shape[1] or phi.shape[0] == 0:
            raise ValueError(f"phi must be a non-empty square matrix, got shape {phi.shape}")
        n = phi.shape[0]
        set_ = object.__setattr__
        set_(self, "phi", _matrix(phi, "phi", (n, n)))
        set_(self, "gamma0", _matrix(self.gamma0, "gamma0", (n, NU)))
        set_(self, "gamma1", _matrix(self.gamma1, "gamma1", (n, NU)))
        set_(self, "c", _matrix(self.c, "c", (1, n)))
        set_(self, "d", _matrix(self.d, "d", (1, NU)))
        set_(self, "k", _matrix(self.k, "k", (n, 1)))
        if self.x0 is not None:
            set_(self, "x0", _matrix(self.x0, "x0", (n, 1)).reshape(n))
        if self.form not in _FORMS:
            raise ValueError(f"form must be 'predictor' or 'current', got {self.form!r}")
        ts = float(self.sample_time)
        if not (math.isfinite(ts) and ts > 0.0):
            raise ValueError(f"sample_time must be finite and positive, got {self.sample_time!r}")
        set_(self, "sample_time", ts)
        if (self.dob is None) != (self.rfob is None):
            raise ValueError("dob and rfob must both be given (reaction-force design) or both be None (encoder design)")
        if self.dob is not None and not isinstance(self.dob, DOBParams):
            raise ValueError(f"dob must be a DOBParams, got {type(self.dob).__name__}")
        if self.rfob is not None and not isinstance(self.rfob, RFOBParams):
            raise ValueError(f"rfob must be an RFOBParams, got {type(self.rfob).__name__}")
        names = tuple(str(s) for s in self.state_names) or tuple(f"s{j}" for j in range(n))
        if len(names) != n:
            raise ValueError(f"state_names must have {n} entries, got {len(names)}")
        set_(self, "state_names", names)
        output = self.output or ("f_reac" if self.dob is not None else "x_a")
        if output not in ("f_reac", "x_a"):
            raise ValueError(f"output must be 'f_reac' or 'x_a', got {output!r}")
        set_(self, "output", output)
        meta = dict(self.metadata)
        for key, val in meta.items():
            if not isinstance(key, str) or not isinstance(val, _META_TYPES):
                raise ValueError(f"metadata[{key!r}] must map a str to str, int, float, bool or None, "
                                 f"got {type(val).__name__}")
        set_(self, "metadata", meta)
        set_(self, "method", str(self.method))

    @property
    def nstates(self) -> int:
        """Number of observer states."""
        return int(self.phi.shape[0])

    @classmethod
    def from_design(cls, design: Any) -> RuntimeConfig:
        """The runtime parameter set of a design.

        Duck-typed on the attribute names of :class:`~arso.designs.ObserverDesign`:
        ``phi, gamma0, gamma1, c, d, k, form, sample_time, dob, rfob`` (required) and
        ``x0, state_names, output, method`` (optional). A mapping with those keys works
        too. A :class:`RuntimeConfig` is returned as is.

        Parameters
        ----------
        design : ObserverDesign, RuntimeConfig, mapping or object
            The design.

        Returns
        -------
        RuntimeConfig
            Validated copy of its runtime matrices and parameters.

        Raises
        ------
        ValueError
            If a required attribute is missing or a value is invalid (see the class).
        """
        if isinstance(design, RuntimeConfig):
            return design

        def get(name: str, default: Any = dataclasses.MISSING) -> Any:
            if isinstance(design, Mapping):
                if name in design:
                    return design[name]
            elif hasattr(design, name):
                return getattr(design, name)
            if default is dataclasses.MISSING:
                raise ValueError(f"design has no {name!r} (need phi, gamma0, gamma1, c, d, k, form, sample_time, "
                                 f"dob, rfob)")
            return default

        return cls(get("phi"), get("gamma0"), get("gamma1"), get("c"), get("d"), get("k"), str(get("form")),
                   get("sample_time"), get("dob"), get("rfob"), get("x0", None), tuple(get("state_names", ()) or ()),
                   str(get("output", "") or ""), str(get("method", "custom")),
                   dict(get("metadata", {}) or {}))

    def build(self, dtype: str = "float64") -> Any:
        """Construct the Python runtime (``arso._core``) for these parameters.

        Parameters
        ----------
        dtype : {"float64", "float32"}, optional
            Scalar type of the runtime.

        Returns
        -------
        arso._core.ActionReactionEstimator or arso._core.LinearObserver
            The estimator, or the bare observer of an encoder design.

        Raises
        ------
        ImportError
            If the compiled extension is not available.
        """
        import importlib

        core: Any = importlib.import_module("arso._core")
        obs = core.LinearObserver(self.phi, self.gamma0, self.gamma1, self.c, self.d, self.k, form=self.form,
                                  x0=self.x0, dtype=dtype)
        if self.dob is None or self.rfob is None:
            return obs
        dob = core.DisturbanceObserver(self.dob.mass, self.dob.force_constant, self.dob.bandwidth, self.sample_time,
                                       order=self.dob.order, dtype=dtype)
        r = self.rfob
        rfob = core.ReactionForceObserver(r.bandwidth, self.sample_time, mass_error=r.mass_error,
                                          force_constant_error=r.force_constant_error, viscous=r.viscous,
                                          coulomb=r.coulomb, coulomb_velocity=r.coulomb_velocity, dtype=dtype)
        return core.ActionReactionEstimator(dob, rfob, obs)


# ---------------------------------------------------------------------------------------
# Rust


def _literal(value: float, scalar: Scalar, what: str) -> str:
    """Shortest decimal literal that reads back as the same ``scalar`` value."""
    v = float(value)
    if scalar == "f32":
        with np.errstate(over="ignore"):
            f = np.float32(v)
        if not np.isfinite(f):
            raise ValueError(f"{what} = {v!r} is not finite in f32")
        text = str(f)
        if np.float32(float(text)) != f:  # pragma: no cover - numpy guarantees this
            raise ValueError(f"{what}: cannot write {v!r} exactly")
    else:
        if not math.isfinite(v):
            raise ValueError(f"{what} = {v!r} is not finite")
        text = repr(v)
    if not re.fullmatch(r"-?\d+(\.\d+)?(e[+-]?\d+)?", text):
        raise ValueError(f"{what}: unexpected literal {text!r}")  # pragma: no cover
    if "." not in text and "e" not in text:
        text += ".0"
    return text


def _array_const(name: str, values: ArrayLike, scalar: Scalar, doc: str) -> str:
    arr = np.atleast_2d(np.asarray(values, dtype=np.float64))
    lines = []
    for r, row in enumerate(arr):
        items = [_literal(v, scalar, f"{name}[{r * arr.shape[1] + j}]") for j, v in enumerate(row)]
        lines.append("    " + ", ".join(items) + ",")
    body = "\n".join(lines)
    return f"/// {doc}\npub const {name}: [{scalar}; {arr.size}] = [\n{body}\n];\n"


def _rust_ident(name: str) -> str:
    if not re.fullmatch(r"[A-Z][A-Z0-9_]*", name):
        raise ValueError(f"name must be an upper-case Rust identifier such as 'ESTIMATOR', got {name!r}")
    return name


def to_rust(design_or_matrices: Any, path: str | os.PathLike[str], scalar: Scalar = "f32", name: str = "ESTIMATOR",
            *, require_stable: bool = True) -> Path:
    """Write a Rust source file that builds the design's estimator in a ``no_std`` crate.

    The file holds ``pub const`` row-major arrays ``{name}_PHI, _GAMMA0, _GAMMA1, _C, _D,
    _K, _X0``, the parameters ``{name}_DOB`` (``arso::DobParams``) and ``{name}_RFOB``
    (``arso::RfobParams``), ``{name}_FORM``, ``{name}_NX`` and ``{name}_SAMPLE_TIME``, and

    * ``pub fn gains() -> Result<arso::EstimatorGains<T, NX>, arso::Error>`` and
      ``pub fn build() -> Result<arso::ActionReactionEstimator<T, NX>, arso::Error>``
      (starting from ``{name}_X0``) for a reaction-force design;
    * ``pub fn build() -> Result<arso::LinearObserver<T, NX, 3, 1>, arso::Error>`` and
      ``pub fn initial_state() -> arso::ObserverState<T, NX>`` for an encoder design
      (``dob is None``), to be stepped with ``u = [x_a, 0, i_a]`` and ``y = [x_a]``.

    It uses fully qualified paths and no inner attributes, so it can be a module or
    ``include!``-d; two designs need two modules (both define ``build``). It builds with
    ``arso`` with or without its default ``std`` feature (firmware uses
    ``default-features = false``), without warnings also as a private module. Written as
    ``src/estimator.rs``::

        mod estimator;

        let mut est = estimator::build()?; // arso::ActionReactionEstimator<f32, ESTIMATOR_NX>

    Parameters
    ----------
    design_or_matrices : ObserverDesign, RuntimeConfig, mapping or object
        The design (see :meth:`RuntimeConfig.from_design`).
    path : str or os.PathLike
        File to write (its directory must exist).
    scalar : {"f32", "f64"}, optional
        Scalar type of the firmware (default ``"f32"``).
    name : str, optional
        Upper-case prefix of the constants (default ``"ESTIMATOR"``).
    require_stable : bool, optional
        Make ``build()`` refuse an observer whose error matrix has spectral radius >= 1
        (``LinearObserver::require_stable``; default True).

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    ValueError
        If ``scalar`` or ``name`` is invalid, the design is incomplete or invalid, or a
        value does not fit the scalar type.
    """
    if scalar not in ("f32", "f64"):
        raise ValueError(f"scalar must be 'f32' or 'f64', got {scalar!r}")
    p = _rust_ident(name)
    cfg = RuntimeConfig.from_design(design_or_matrices)
    n = cfg.nstates
    T = scalar
    x0 = np.zeros(n) if cfg.x0 is None else cfg.x0
    lit = lambda v, what: _literal(v, T, f"{p}_{what}")  # noqa: E731
    head = [
        "// Generated by arso.export.to_rust: do not edit; regenerate from the design instead.",
        f"// method: {cfg.method}; form: {cfg.form}; output: {cfg.output}; scalar: {T}; "
        f"sample time: {cfg.sample_time!r} s",
        f"// states ({n}): {', '.join(cfg.state_names)}",
    ]
    for key, val in cfg.metadata.items():
        head.append(f"// {key}: {str(val).replace(chr(10), ' ')}")
    head.append("// Matrices are row-major. Builds with `arso` with or without default features (std or no_std).")
    head.append("// Use: `mod estimator;` (this file as src/estimator.rs), then `estimator::build()`.")
    parts = ["\n".join(head) + "\n"]
    parts.append(f"/// Number of observer states.\npub const {p}_NX: usize = {n};\n")
    # The DOB/RFOB read it; an encoder design does not, and a firmware need not either.
    unused_ok = "" if cfg.dob is not None else "#[allow(dead_code)]\n"
    parts.append(f"/// Sample time `Ts` in s.\n{unused_ok}"
                 f"pub const {p}_SAMPLE_TIME: {T} = {lit(cfg.sample_time, 'SAMPLE_TIME')};\n")
    form = "Predictor" if cfg.form == "predictor" else "Current"
    parts.append(f"/// What a step returns (and what `K` means).\npub const {p}_FORM: arso::Form = arso::Form::{form};\n")
    parts.append(_array_const(f"{p}_PHI", cfg.phi, T, f"`Phi`, {n} x {n}."))
    parts.append(_array_const(f"{p}_GAMMA0", cfg.gamma0, T, f"`Gamma0`, {n} x 3 (columns x_a, v_hat_a, i_a)."))
    parts.append(_array_const(f"{p}_GAMMA1", cfg.gamma1, T, f"`Gamma1`, {n} x 3."))
    parts.append(_array_const(f"{p}_C", cfg.c, T, f"`C`, 1 x {n}."))
    parts.append(_array_const(f"{p}_D", cfg.d, T, "`D`, 1 x 3."))
    parts.append(_array_const(f"{p}_K", cfg.k, T, f"`K`, {n} x 1."))
    parts.append(_array_const(f"{p}_X0", x0.reshape(1, n), T, "Initial estimate."))
    smat = "arso::nalgebra::SMatrix::from_row_slice"
    kind = "ArsoObserver" if cfg.dob is not None else "LinearObserver"
    generics = f"{T}, {p}_NX" if cfg.dob is not None else f"{T}, {p}_NX, 3, 1"
    observer = (f"arso::{kind}::<{generics}>::new(\n"
                f"        &arso::ObserverMatrices {{\n"
                f"            phi: {smat}(&{p}_PHI),\n            gamma0: {smat}(&{p}_GAMMA0),\n"
                f"            gamma1: {smat}(&{p}_GAMMA1),\n            c: {smat}(&{p}_C),\n"
                f"            d: {smat}(&{p}_D),\n            k: {smat}(&{p}_K),\n        }},\n        {p}_FORM,\n"
                f"    )?")
    if require_stable:
        observer += ".require_stable()?"
    if cfg.dob is not None and cfg.rfob is not None:
        dob, rfob = cfg.dob, cfg.rfob
        order = "Second" if dob.order == 2 else "Third"
        parts.append(
            f"/// Disturbance observer parameters.\npub const {p}_DOB: arso::DobParams<{T}> = arso::DobParams::new(\n"
            f"    {lit(dob.mass, 'DOB.mass')},\n    {lit(dob.force_constant, 'DOB.force_constant')},\n"
            f"    {lit(dob.bandwidth, 'DOB.bandwidth')},\n    {p}_SAMPLE_TIME,\n"
            f"    arso::DobOrder::{order},\n);\n")
        parts.append(
            f"/// Reaction force observer parameters.\npub const {p}_RFOB: arso::RfobParams<{T}> = arso::RfobParams {{\n"
            + f"    sample_time: {p}_SAMPLE_TIME,\n"
            + "".join(f"    {fld}: {lit(val, 'RFOB.' + fld)},\n" for fld, val in (
                ("bandwidth", rfob.bandwidth), ("mass_error", rfob.mass_error),
                ("force_constant_error", rfob.force_constant_error), ("viscous", rfob.viscous),
                ("coulomb", rfob.coulomb), ("coulomb_velocity", rfob.coulomb_velocity)))
            + "};\n")
        parts.append(
            f"/// The estimator's gains (DOB, RFOB, observer), validated by the crate's constructors.\n"
            f"pub fn gains() -> Result<arso::EstimatorGains<{T}, {p}_NX>, arso::Error> {{\n"
            f"    let dob = arso::Dob::new(&{p}_DOB)?;\n"
            f"    let rfob = arso::Rfob::new(&{p}_RFOB)?;\n"
            f"    let observer = {observer};\n"
            f"    arso::EstimatorGains::new(dob, rfob, observer)\n}}\n")
        parts.append(
            f"/// A fresh estimator whose observer starts from `{p}_X0`.\n"
            f"pub fn build() -> Result<arso::ActionReactionEstimator<{T}, {p}_NX>, arso::Error> {{\n"
            f"    arso::ActionReactionEstimator::with_initial(gains()?, "
            f"arso::nalgebra::SVector::from_row_slice(&{p}_X0))\n}}\n")
    else:
        parts.append(
            f"/// The encoder-output observer (no DOB/RFOB): step it with `u = [x_a, 0, i_a]`, `y = [x_a]`.\n"
            f"pub fn build() -> Result<arso::LinearObserver<{T}, {p}_NX, 3, 1>, arso::Error> {{\n"
            f"    Ok({observer})\n}}\n")
        parts.append(
            f"/// Its state, starting from `{p}_X0`.\n#[allow(dead_code)]\n"
            f"pub fn initial_state() -> arso::ObserverState<{T}, {p}_NX> {{\n"
            f"    arso::ObserverState::new(arso::nalgebra::SVector::from_row_slice(&{p}_X0))\n}}\n")
    out = Path(path)
    out.write_text("\n".join(parts), encoding="utf-8")
    return out


# ---------------------------------------------------------------------------------------
# JSON


_CLASSES: dict[str, type] = {
    cls.__name__: cls
    for cls in (ObserverDesign, PaperFormDesign, RuntimeConfig, DOBParams, RFOBParams, ObserverPlacement,
                MassSpringChain)
}
_TOP = ("ObserverDesign", "PaperFormDesign", "RuntimeConfig")
_DTYPES = ("float64", "complex128", "int64", "bool")


def _enc_float(v: float) -> Any:
    if math.isfinite(v):
        return v
    return {"float": "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")}


def _enc_scalar_list(values: np.ndarray) -> list[Any]:
    return [_enc_float(float(v)) for v in values.ravel()]


def _encode(value: Any, where: str) -> Any:
    if value is None or isinstance(value, (bool, np.bool_)):
        return None if value is None else bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _enc_float(float(value))
    if isinstance(value, (complex, np.complexfloating)):
        c = complex(value)
        return {"complex": [_enc_float(c.real), _enc_float(c.imag)]}
    if isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        shape = list(value.shape)
        if kind == "c":
            arr = value.astype(np.complex128)
            return {"ndarray": {"dtype": "complex128", "shape": shape, "real": _enc_scalar_list(arr.real),
                                "imag": _enc_scalar_list(arr.imag)}}
        if kind == "f":
            return {"ndarray": {"dtype": "float64", "shape": shape,
                                "data": _enc_scalar_list(value.astype(np.float64))}}
        if kind in "iu":
            return {"ndarray": {"dtype": "int64", "shape": shape, "data": [int(v) for v in value.ravel()]}}
        if kind == "b":
            return {"ndarray": {"dtype": "bool", "shape": shape, "data": [bool(v) for v in value.ravel()]}}
        raise ValueError(f"{where}: cannot serialise an array of dtype {value.dtype}")
    if isinstance(value, (tuple, list)):
        return [_encode(v, f"{where}[{j}]") for j, v in enumerate(value)]
    if isinstance(value, Mapping):
        out = {}
        for key, v in value.items():
            if not isinstance(key, str):
                raise ValueError(f"{where}: dictionary keys must be str, got {key!r}")
            out[key] = _encode(v, f"{where}[{key!r}]")
        return {"dict": out}
    if dataclasses.is_dataclass(value) and not isinstance(value, type) and type(value).__name__ in _CLASSES:
        return {"dataclass": type(value).__name__, "fields": _fields(value, where)}
    raise ValueError(f"{where}: cannot serialise a {type(value).__name__}")


def _fields(obj: Any, where: str) -> dict[str, Any]:
    return {f.name: _encode(getattr(obj, f.name), f"{where}.{f.name}") for f in dataclasses.fields(obj)}


def to_json(design: Any, *, indent: int | None = None) -> str:
    """Serialise a design exactly (see the module notes for the format).

    Parameters
    ----------
    design : ObserverDesign, PaperFormDesign or RuntimeConfig
        What to write.
    indent : int, optional
        Indentation of the JSON text (default: compact).

    Returns
    -------
    str
        The JSON document; ``from_json`` of it gives back bit-identical values, and
        ``to_json(from_json(text)) == text``.

    Raises
    ------
    TypeError
        If ``design`` is not one of the supported classes.
    ValueError
        If a field holds a value that cannot be serialised.
    """
    kind = type(design).__name__
    if kind not in _TOP or not isinstance(design, _CLASSES[kind]):
        raise TypeError(f"design must be an ObserverDesign, PaperFormDesign or RuntimeConfig, got {kind}")
    doc = {"format": FORMAT, "version": VERSION, "kind": kind, "data": _fields(design, kind)}
    return json.dumps(doc, indent=indent, allow_nan=False)


def _dec_float(value: Any, where: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, dict) and set(value) == {"float"} and value["float"] in ("nan", "inf", "-inf"):
        return float(value["float"])
    raise ValueError(f"{where}: expected a number, got {value!r}")


def _decode_array(spec: Any, where: str) -> np.ndarray:
    if not isinstance(spec, dict):
        raise ValueError(f"{where}: corrupted array description")
    dtype = spec.get("dtype")
    if dtype not in _DTYPES:
        raise ValueError(f"{where}.dtype: expected one of {', '.join(_DTYPES)}, got {dtype!r}")
    shape = spec.get("shape")
    if not isinstance(shape, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                              for s in shape):
        raise ValueError(f"{where}.shape: expected a list of non-negative integers, got {shape!r}")
    size = int(np.prod(shape)) if shape else 1
    keys = ("real", "imag") if dtype == "complex128" else ("data",)
    expected = {"dtype", "shape", *keys}
    if set(spec) != expected:
        missing = sorted(expected - set(spec))
        extra = sorted(set(spec) - expected)
        raise ValueError(f"{where}: " + (f"missing {', '.join(missing)}" if missing else f"unknown {', '.join(extra)}"))
    lists = []
    for key in keys:
        data = spec[key]
        if not isinstance(data, list) or len(data) != size:
            got = len(data) if isinstance(data, list) else type(data).__name__
            raise ValueError(f"{where}.{key}: expected {size} entries for shape {tuple(shape)}, got {got}")
        lists.append(data)
    if dtype == "complex128":
        re_ = [_dec_float(v, f"{where}.real[{j}]") for j, v in enumerate(lists[0])]
        im_ = [_dec_float(v, f"{where}.imag[{j}]") for j, v in enumerate(lists[1])]
        arr = (np.array(re_, dtype=np.float64) + 1j * np.array(im_, dtype=np.float64)).astype(np.complex128)
        # Keep signed zeros and NaN/inf exactly (avoid arithmetic on the parts).
        arr.real[:] = re_
        arr.imag[:] = im_
    elif dtype == "float64":
        arr = np.array([_dec_float(v, f"{where}.data[{j}]") for j, v in enumerate(lists[0])], dtype=np.float64)
    elif dtype == "int64":
        for j, v in enumerate(lists[0]):
            if not isinstance(v, int) or isinstance(v, bool):
                raise ValueError(f"{where}.data[{j}]: expected an integer, got {v!r}")
        arr = np.array(lists[0], dtype=np.int64)
    else:
        for j, v in enumerate(lists[0]):
            if not isinstance(v, bool):
                raise ValueError(f"{where}.data[{j}]: expected true or false, got {v!r}")
        arr = np.array(lists[0], dtype=bool)
    return arr.reshape(shape)


def _decode(value: Any, where: str) -> Any:
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, list):
        return tuple(_decode(v, f"{where}[{j}]") for j, v in enumerate(value))
    if isinstance(value, dict):
        if len(value) == 1 and "float" in value:
            return _dec_float(value, where)
        if len(value) == 1 and "complex" in value:
            parts = value["complex"]
            if not isinstance(parts, list) or len(parts) != 2:
                raise ValueError(f"{where}: corrupted complex number {value!r}")
            return complex(_dec_float(parts[0], f"{where}.real"), _dec_float(parts[1], f"{where}.imag"))
        if len(value) == 1 and "ndarray" in value:
            return _decode_array(value["ndarray"], where)
        if len(value) == 1 and "dict" in value and isinstance(value["dict"], dict):
            return {k: _decode(v, f"{where}[{k!r}]") for k, v in value["dict"].items()}
        if set(value) == {"dataclass", "fields"}:
            return _build(value["dataclass"], value["fields"], where)
    raise ValueError(f"{where}: corrupted value {value!r}")


def _check_type(value: Any, annotation: str, where: str) -> None:
    """Light check of a decoded value against its field's annotation (a string)."""
    options = [a.strip() for a in annotation.split("|")]
    if value is None:
        if "None" in options:
            return
        raise ValueError(f"{where}: must not be null")
    for opt in options:
        if opt in ("FloatArray", "ComplexArray") or opt.startswith("NDArray"):
            if isinstance(value, np.ndarray):
                return
        elif opt == "float":
            if isinstance(value, float):
                return
        elif opt == "int":
            if isinstance(value, int) and not isinstance(value, bool):
                return
        elif opt == "bool":
            if isinstance(value, bool):
                return
        elif opt == "str":
            if isinstance(value, str):
                return
        elif opt.startswith("tuple[str"):
            if isinstance(value, tuple) and all(isinstance(v, str) for v in value):
                return
        elif opt.startswith("tuple[float") or opt == "Sequence[float]":  # decoded sequences are tuples
            if isinstance(value, tuple) and all(isinstance(v, float) for v in value):
                return
        elif opt.startswith("dict"):
            if isinstance(value, dict):
                return
        elif opt in _CLASSES:
            if type(value).__name__ == opt:
                return
        elif opt == "Any":
            return
    raise ValueError(f"{where}: expected {annotation}, got {type(value).__name__}")


def _build(kind: Any, fields_: Any, where: str) -> Any:
    if not isinstance(kind, str) or kind not in _CLASSES:
        raise ValueError(f"{where}: unknown class {kind!r}")
    if not isinstance(fields_, dict):
        raise ValueError(f"{where}: the fields of {kind} must be an object")
    cls = _CLASSES[kind]
    known = {f.name: f for f in dataclasses.fields(cls)}
    extra = sorted(set(fields_) - set(known))
    if extra:
        raise ValueError(f"{where}.{extra[0]}: unknown field of {kind}")
    values = {}
    for name, f in known.items():
        path = f"{where}.{name}"
        if name not in fields_:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ValueError(f"{path}: missing field")
            continue
        value = _decode(fields_[name], path)
        annotation = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        if isinstance(value, int) and not isinstance(value, bool) and "float" in annotation and "int" not in annotation:
            value = float(value)  # JSON may write an integral float without a point
        _check_type(value, annotation, path)
        values[name] = value
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: invalid {kind}: {exc}") from exc


def from_json(text: str | bytes) -> Any:
    """Read a design written by :func:`to_json`.

    Parameters
    ----------
    text : str or bytes
        The JSON document.

    Returns
    -------
    ObserverDesign, PaperFormDesign or RuntimeConfig
        The design, with bit-identical arrays and floats. An ``ObserverDesign`` is also
        checked for consistent runtime matrices.

    Raises
    ------
    ValueError
        If the text is not JSON, not an arso design, of a newer version, or a field is
        missing or corrupted (the message names it by path, e.g.
        ``ObserverDesign.dob.mass``).
    """
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"text is not valid JSON: {exc}") from exc
    if not isinstance(doc, dict):
        raise ValueError("text must hold a JSON object")
    for key in ("format", "version", "kind", "data"):
        if key not in doc:
            raise ValueError(f"{key}: missing field of the document")
    if doc["format"] != FORMAT:
        raise ValueError(f"format: expected {FORMAT!r}, got {doc['format']!r}")
    version = doc["version"]
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise ValueError(f"version: expected a positive integer, got {version!r}")
    if version > VERSION:
        raise ValueError(f"version: {version} is newer than this arso reads ({VERSION}); upgrade arso")
    kind = doc["kind"]
    if kind not in _TOP:
        raise ValueError(f"kind: expected one of {', '.join(_TOP)}, got {kind!r}")
    extra = sorted(set(doc) - {"format", "version", "kind", "data"})
    if extra:
        raise ValueError(f"{extra[0]}: unknown field of the document")
    obj = _build(kind, doc["data"], kind)
    if isinstance(obj, ObserverDesign):
        try:
            RuntimeConfig.from_design(obj)
        except ValueError as exc:
            raise ValueError(f"{kind}.{exc}") from exc
    return obj
