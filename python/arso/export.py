"""Export of a design: Rust source for a ``no_std`` firmware crate, and exact JSON.

``to_rust`` writes ``const`` arrays and a ``build()`` that constructs the estimator with the
crate's public API, with literals that read back bit-identical in the chosen scalar.
``to_json`` / ``from_json`` serialise a design so that reading gives back bit-identical
values, and name a corrupted field by its path. Both formats: docs/observer-design.md,
"Export".
"""

from __future__ import annotations

import collections.abc
import dataclasses
import json
import math
import os
import types
import typing
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

import numpy as np

from .models import MassSpringChain
from .placement import ObserverPlacement
from ._common import plain_text
from ._rust_source import Scalar, rust_array, rust_identifier, rust_literal
from .runtime import Bounds, DOBParams, RFOBParams, RuntimeConfig, warn_f32_range

__all__ = ["to_rust", "to_json", "from_json", "FORMAT", "VERSION"]



#: The ``"format"`` field of every document.
FORMAT = "arso-design"
#: Version written by :func:`to_json`; :func:`from_json` reads this and older.
VERSION = 1


# ---------------------------------------------------------------------------------------
# Rust


def _error_radius(cfg: RuntimeConfig) -> float:
    """Spectral radius of the prior estimate's error dynamics ``phi - K_pred c``."""
    predictor = cfg.k if cfg.form == "predictor" else cfg.phi @ cfg.k
    return float(np.max(np.abs(np.linalg.eigvals(cfg.phi - predictor @ cfg.c))))


def to_rust(design_or_matrices: Any, path: str | os.PathLike[str], scalar: Scalar = "f32", name: str = "ESTIMATOR",
            *, require_stable: bool = True,
            bounds: Bounds | tuple[tuple[float, float], tuple[float, float]] | None = None) -> Path:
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
        Make ``build()`` refuse an observer whose error matrix ``phi - K_pred c`` has
        spectral radius >= 1 (``LinearObserver::require_stable``; default True). Such a
        design is flagged at export in any case: a ``UserWarning`` and a warning line in the
        file's header comment.
    bounds : Bounds or tuple of two (low, high) pairs, optional
        Sample ranges (position in m, current in A) written as ``{name}_POSITION_BOUNDS`` / ``{name}_CURRENT_BOUNDS`` and
        applied by ``gains()`` (``EstimatorGains::with_bounds``); reaction-force designs
        only.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    ValueError
        If ``scalar`` or ``name`` is invalid, the design is incomplete or invalid (a string
        with a control character included: it would end a comment), a value does not fit
        the scalar type (a sample time that underflows in f32 included), or ``bounds`` is
        given for an encoder design.

    Warns
    -----
    UserWarning
        If the design is unstable (see ``require_stable``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_arso(chain, [-300.0, -320.0], dt=1e-3)
    >>> out = arso.to_rust(design, pathlib.Path(tempfile.mkdtemp()) / "estimator.rs")
    >>> "pub fn build()" in out.read_text()
    True
    """
    if scalar not in ("f32", "f64"):
        raise ValueError(f"scalar must be 'f32' or 'f64', got {scalar!r}")
    p = rust_identifier(name)
    cfg = RuntimeConfig.from_design(design_or_matrices)
    if isinstance(bounds, tuple) and len(bounds) == 2:  # ((x_lo, x_hi), (i_lo, i_hi)), as arso.to_c takes
        bounds = Bounds(position=bounds[0], current=bounds[1])
    if bounds is not None and not isinstance(bounds, Bounds):
        raise TypeError(f"bounds must be an arso.Bounds or ((x_low, x_high), (i_low, i_high)), got "
                        f"{type(bounds).__name__}")
    if bounds is not None and cfg.dob is None:
        raise ValueError("bounds: an encoder design builds a bare LinearObserver, which has no bounds")
    warn_f32_range(cfg.dob, cfg.sample_time, scalar)
    radius = _error_radius(cfg)
    unstable = not radius < 1.0
    if unstable:
        consequence = ("the firmware's build() will refuse it" if require_stable else
                       "exported with require_stable=False, so the firmware will run it")
        warnings.warn(f"design is unstable: the error dynamics phi - K_pred c have spectral radius {radius:.6g} >= 1; "
                      f"{consequence}", UserWarning, stacklevel=2)
    n = cfg.nstates
    T = scalar
    x0 = np.zeros(n) if cfg.x0 is None else cfg.x0
    def lit(value: float, what: str, positive: bool = True) -> str:
        return rust_literal(value, T, f"{p}_{what}", positive=positive)

    head = [
        "// Generated by arso.export.to_rust: do not edit; regenerate from the design instead.",
        f"// method: {cfg.method}; form: {cfg.form}; output: {cfg.output}; scalar: {T}; "
        f"sample time: {cfg.sample_time!r} s",
        f"// states ({n}): {', '.join(cfg.state_names)}",
    ]
    for key, val in cfg.metadata.items():
        head.append(f"// {key}: {val}")
    if unstable:
        head.append(f"// WARNING: unstable design: the spectral radius of phi - K_pred c is {radius!r} (>= 1).")
    head.append("// Matrices are row-major. Builds with `arso` with or without default features (std or no_std).")
    head.append("// Use: `mod estimator;` (this file as src/estimator.rs), then `estimator::build()`.")
    for line in head:  # RuntimeConfig refuses control characters; this guards the comment lines themselves
        plain_text(line, "a comment line of the generated file")
    parts = ["\n".join(head) + "\n"]
    parts.append(f"/// Number of observer states.\npub const {p}_NX: usize = {n};\n")
    # The DOB/RFOB read it; an encoder design does not, and a firmware need not either.
    unused_ok = "" if cfg.dob is not None else "#[allow(dead_code)]\n"
    parts.append(f"/// Sample time `Ts` in s.\n{unused_ok}"
                 f"pub const {p}_SAMPLE_TIME: {T} = {lit(cfg.sample_time, 'SAMPLE_TIME')};\n")
    form = "Predictor" if cfg.form == "predictor" else "Current"
    parts.append(f"/// What a step returns (and what `K` means).\npub const {p}_FORM: arso::Form = arso::Form::{form};\n")
    parts.append(rust_array(f"{p}_PHI", cfg.phi, T, f"`Phi`, {n} x {n}."))
    parts.append(rust_array(f"{p}_GAMMA0", cfg.gamma0, T, f"`Gamma0`, {n} x 3 (columns x_a, v_hat_a, i_a)."))
    parts.append(rust_array(f"{p}_GAMMA1", cfg.gamma1, T, f"`Gamma1`, {n} x 3."))
    parts.append(rust_array(f"{p}_C", cfg.c, T, f"`C`, 1 x {n}."))
    parts.append(rust_array(f"{p}_D", cfg.d, T, "`D`, 1 x 3."))
    parts.append(rust_array(f"{p}_K", cfg.k, T, f"`K`, {n} x 1."))
    parts.append(rust_array(f"{p}_X0", x0.reshape(1, n), T, "Initial estimate."))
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
        with_bounds = ""
        if bounds is not None:
            for what, (low, high), unit in (("POSITION", bounds.position, "m"), ("CURRENT", bounds.current, "A")):
                parts.append(f"/// Range the estimator clamps {what.lower()} samples to, in {unit}.\n"
                             f"pub const {p}_{what}_BOUNDS: ({T}, {T}) = ({lit(low, what, False)}, "
                             f"{lit(high, what, False)});\n")
            with_bounds = f".with_bounds(arso::Bounds::new({p}_POSITION_BOUNDS, {p}_CURRENT_BOUNDS)?)"
        parts.append(
            f"/// Disturbance observer parameters.\npub const {p}_DOB: arso::DobParams<{T}> = arso::DobParams::new(\n"
            f"    {lit(dob.mass, 'DOB.mass')},\n    {lit(dob.force_constant, 'DOB.force_constant')},\n"
            f"    {lit(dob.bandwidth, 'DOB.bandwidth')},\n    {p}_SAMPLE_TIME,\n"
            f"    arso::DobOrder::{order},\n);\n")
        parts.append(
            f"/// Reaction force observer parameters.\npub const {p}_RFOB: arso::RfobParams<{T}> = arso::RfobParams {{\n"
            + f"    sample_time: {p}_SAMPLE_TIME,\n"
            + "".join(f"    {fld}: {lit(val, 'RFOB.' + fld, fld == 'bandwidth')},\n" for fld, val in (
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
            + (f"    Ok(arso::EstimatorGains::new(dob, rfob, observer)?{with_bounds})\n}}\n" if with_bounds else
               "    arso::EstimatorGains::new(dob, rfob, observer)\n}\n"))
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


# The classes a document may hold, by name. The two design classes add themselves with
# json_class when arso.designs is imported (as ``import arso`` does), so that this module
# does not import the designs and the designs may import it.
_CLASSES: dict[str, type] = {
    cls.__name__: cls for cls in (RuntimeConfig, DOBParams, RFOBParams, ObserverPlacement, MassSpringChain)
}
_TOP = ("ObserverDesign", "PaperFormDesign", "RuntimeConfig")

_T = typing.TypeVar("_T", bound=type)


def json_class(cls: _T) -> _T:
    """Class decorator: let documents hold instances of the dataclass ``cls`` (by its name)."""
    if not dataclasses.is_dataclass(cls):
        raise TypeError(f"{cls.__name__} is not a dataclass")
    _CLASSES[cls.__name__] = cls
    return cls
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
    """Serialise a design exactly (the format: docs/observer-design.md, "Export").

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

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
    >>> design = arso.design_arso(chain, [-300.0, -320.0], dt=1e-3)
    >>> text = arso.to_json(design)
    >>> back = arso.from_json(text)
    >>> back.method, bool((back.k == design.k).all()), arso.to_json(back) == text
    ('arso', True, True)
    """
    kind = type(design).__name__
    if kind not in _TOP or kind not in _CLASSES or not isinstance(design, _CLASSES[kind]):
        raise TypeError(f"design must be an ObserverDesign, PaperFormDesign or RuntimeConfig, got {kind}")
    doc = {"format": FORMAT, "version": VERSION, "kind": kind, "data": _fields(design, kind)}
    return json.dumps(doc, indent=indent, allow_nan=False)


def _dec_float(value: Any, where: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{where}: expected a number, got {value!r}")
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:
            raise ValueError(f"{where}: {str(value)[:20]}... is outside the float range") from None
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
    size = math.prod(shape)  # Python ints: no overflow, compared with the data's length below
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
            if not -(2**63) <= v < 2**63:
                raise ValueError(f"{where}.data[{j}]: {str(v)[:20]}... does not fit in int64")
        arr = np.array(lists[0], dtype=np.int64)
    else:
        for j, v in enumerate(lists[0]):
            if not isinstance(v, bool):
                raise ValueError(f"{where}.data[{j}]: expected true or false, got {v!r}")
        arr = np.array(lists[0], dtype=bool)
    try:
        return arr.reshape(shape)
    except (ValueError, OverflowError) as exc:  # e.g. a dimension beyond numpy's index range
        raise ValueError(f"{where}.shape: {shape!r} is not a valid array shape ({exc})") from exc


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


_NO_MATCH = object()


def _coerce(value: Any, hint: Any) -> Any:
    """``value`` if it has the type ``hint`` (a resolved annotation), else ``_NO_MATCH``.

    JSON writes an integral float without a point, so an int is taken where a float is
    expected (and converted). Decoded JSON lists are tuples.
    """
    if hint is Any:
        return value
    if hint is None or hint is type(None):
        return value if value is None else _NO_MATCH
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if origin is typing.Union or origin is types.UnionType:
        for option in args:
            out = _coerce(value, option)
            if out is not _NO_MATCH:
                return out
        return _NO_MATCH
    if origin is Literal:
        return value if any(type(value) is type(option) and value == option for option in args) else _NO_MATCH
    if origin is np.ndarray or hint is np.ndarray:
        return value if isinstance(value, np.ndarray) else _NO_MATCH
    if origin is tuple:
        if not isinstance(value, tuple):
            return _NO_MATCH
        items = args[:1] * len(value) if len(args) == 2 and args[1] is Ellipsis else args
        if len(items) != len(value):
            return _NO_MATCH
        out = tuple(_coerce(v, h) for v, h in zip(value, items))
        return _NO_MATCH if any(v is _NO_MATCH for v in out) else out
    if origin is collections.abc.Sequence:
        if not isinstance(value, tuple):
            return _NO_MATCH
        out = tuple(_coerce(v, args[0] if args else Any) for v in value)
        return _NO_MATCH if any(v is _NO_MATCH for v in out) else out
    if origin is dict:
        return value if isinstance(value, dict) and all(isinstance(k, str) for k in value) else _NO_MATCH
    if hint is float:
        if isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        return value if isinstance(value, float) else _NO_MATCH
    if hint is int:
        return value if isinstance(value, int) and not isinstance(value, bool) else _NO_MATCH
    if isinstance(hint, type):
        return value if type(value) is hint or (hint in (str, bool) and isinstance(value, hint)) else _NO_MATCH
    raise TypeError(f"unsupported field annotation {hint!r}")  # pragma: no cover - a new field type


def _type_text(hint: Any) -> str:
    """Short text of an annotation for error messages (``float | None``, ``ndarray``)."""
    args = typing.get_args(hint)
    origin = typing.get_origin(hint)
    if origin is typing.Union or origin is types.UnionType:
        return " | ".join(_type_text(a) for a in args)
    if origin is np.ndarray:
        return "ndarray"
    if origin is Literal:
        return " or ".join(repr(a) for a in args)
    if hint is type(None):
        return "None"
    return getattr(hint, "__name__", str(hint))


def _build(kind: Any, fields_: Any, where: str) -> Any:
    if not isinstance(kind, str) or kind not in _CLASSES:
        raise ValueError(f"{where}: unknown class {kind!r}")
    if not isinstance(fields_, dict):
        raise ValueError(f"{where}: the fields of {kind} must be an object")
    cls = _CLASSES[kind]
    known = {f.name: f for f in dataclasses.fields(cls)}
    hints = typing.get_type_hints(cls)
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
        try:
            value = _coerce(_decode(fields_[name], path), hints[name])
        except OverflowError:  # an integer too large for a float field
            raise ValueError(f"{path}: {str(fields_[name])[:20]}... is outside the float range") from None
        if value is _NO_MATCH:
            got = "null" if fields_[name] is None else type(_decode(fields_[name], path)).__name__
            raise ValueError(f"{path}: expected {_type_text(hints[name])}, got {got}")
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

    Examples
    --------
    >>> import arso
    >>> arso.from_json('{"format": "arso-design", "version": 1, "kind": "RuntimeConfig"}')
    Traceback (most recent call last):
        ...
    ValueError: data: missing field of the document
    """
    try:
        doc = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"text is not valid JSON: {exc}") from exc
    except RecursionError:
        raise ValueError("text: the JSON is nested too deeply to be an arso design") from None
    except (TypeError, OverflowError) as exc:
        raise ValueError(f"text: cannot read it as JSON ({exc})") from exc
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
    try:
        obj = _build(kind, doc["data"], kind)
    except RecursionError:
        raise ValueError(f"{kind}: the document is nested too deeply to be an arso design") from None
    if kind == "ObserverDesign":
        try:
            RuntimeConfig.from_design(obj)
        except ValueError as exc:
            raise ValueError(f"{kind}.{exc}") from exc
    return obj
