"""Export of a design to C: a header and a source file for the firmware's C API.

:func:`to_c` writes, for one design, ``NAME.h`` (the state count as ``ARSO_NX``, the
declarations and the build line) and ``NAME.c`` (the matrices and parameters as ``const``
arrays and ``NAME_init()``, which checks the library's size and calls ``arso_init``);
:func:`feedback_to_c` writes a state-feedback law the same way, for ``arso_feedback_init``.
Floats are rounded to ``f32`` and written so that they read back bit-identical
(docs/observer-design.md, "Export").
"""

from __future__ import annotations

import math
import os
import re
import unicodedata
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .runtime import RuntimeConfig, warn_f32_range

__all__ = ["to_c", "feedback_to_c"]

_C_NAME = re.compile(r"[a-z][a-z0-9_]*")
_FIRMWARE_BUILD = "ARSO_NX={n} cargo build --release --manifest-path examples/firmware/Cargo.toml"


def _check_text(text: str, what: str) -> str:
    """``text`` if it is safe inside a C block comment, else ValueError.

    A control character (a newline above all) or ``*/`` would end the comment and turn the
    rest into live C.
    """
    bad = [ch for ch in text if unicodedata.category(ch) == "Cc"]
    if bad:
        raise ValueError(f"{what} must not contain control characters, got {bad[0]!r} in {text!r}")
    if "*/" in text:
        raise ValueError(f"{what} must not contain '*/', got {text!r}")
    return text


def _float(value: float, what: str) -> str:
    """Shortest C ``float`` literal that reads back as the ``f32`` nearest ``value``."""
    with np.errstate(over="ignore"):
        f = np.float32(float(value))
    if not np.isfinite(f):
        raise ValueError(f"{what} = {float(value)!r} is not finite in f32")
    text = repr(float(f)) if f == 0 else str(f)
    if np.float32(float(text)) != f:  # pragma: no cover - numpy's repr round-trips
        raise ValueError(f"{what}: cannot write {float(value)!r} exactly")
    if "." not in text and "e" not in text:
        text += ".0"
    return text + "f"


def _array(name: str, values: ArrayLike, what: str, doc: str) -> str:
    arr = np.atleast_2d(np.asarray(values, dtype=np.float64))
    rows = [", ".join(_float(v, f"{what}[{r * arr.shape[1] + j}]") for j, v in enumerate(row)) for r, row in
            enumerate(arr)]
    body = ",\n".join("    " + row for row in rows)
    return f"/* {doc} */\nconst float {name}[{arr.size}] = {{\n{body},\n}};\n"


def _bounds(bounds: Sequence[Sequence[float]]) -> tuple[float, float, float, float]:
    try:
        (p_lo, p_hi), (i_lo, i_hi) = bounds
        values = tuple(float(v) for v in (p_lo, p_hi, i_lo, i_hi))
    except (TypeError, ValueError) as exc:
        raise ValueError("bounds must be ((position_min, position_max), (current_min, current_max)) in m and A"
                         ) from exc
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f"bounds must be finite, got {bounds!r}")
    if values[0] > values[1] or values[2] > values[3]:
        raise ValueError(f"bounds: each lower end must be <= its upper end, got {bounds!r}")
    return values[0], values[1], values[2], values[3]


def _spectral_radius(cfg: RuntimeConfig) -> float:
    """Spectral radius of the error matrix the firmware checks, from the f32 matrices."""
    with np.errstate(over="ignore"):
        phi, k, c = (np.asarray(m, dtype=np.float32).astype(np.float64) for m in (cfg.phi, cfg.k, cfg.c))
    for name, m in (("phi", phi), ("k", k), ("c", c)):
        if not np.all(np.isfinite(m)):
            raise ValueError(f"{name} has an entry that is not finite in f32")
    kc = k @ c
    error = phi - kc if cfg.form == "predictor" else phi - phi @ kc
    return float(np.max(np.abs(np.linalg.eigvals(error))))


def _check_c_name(name: object, example: str) -> None:
    """Refuse a symbol prefix that is not a C identifier or whose ``_init`` is a library function."""
    if not isinstance(name, str) or not _C_NAME.fullmatch(name):
        raise ValueError(f"name must be a lower-case C identifier such as {example!r}, got {name!r}")
    if name in ("arso", "arso_feedback"):
        raise ValueError(f"name must not be {name!r}: {name}_init is a function of the C library")


def _output_directory(directory: str | os.PathLike[str]) -> Path:
    out = Path(directory)
    if not out.is_dir():
        raise ValueError(f"directory must be an existing directory, got {str(directory)!r}")
    return out


def _header(p: str, n: int, title: str, comment: list[str], mismatch: str, declarations: list[str],
            init_doc: list[str]) -> str:
    """``NAME.h``: include guard, ``ARSO_NX`` (checked if already defined), ``arso.h``, the
    declarations and ``NAME_init``."""
    upper = p.upper()
    return "\n".join([
        f"/*\n * {p}.h: {title}", *comment, " */",
        f"#ifndef {upper}_H", f"#define {upper}_H", "",
        "#ifdef ARSO_NX", f"#if ARSO_NX != {n}",
        f"#error \"{p}.h is {mismatch}, but ARSO_NX is defined to another value\"",
        "#endif", "#else", f"#define ARSO_NX {n}", "#endif", "#include \"arso.h\"", "",
        f"#define {upper}_NX {n}", *declarations, "", *init_doc, f"int32_t {p}_init(void);", "",
        f"#endif /* {upper}_H */", "",
    ])


def _init_function(p: str, call: str) -> str:
    """``NAME_init``: refuse a library built for another size, else return what ``call`` returns."""
    return (f"int32_t {p}_init(void) {{\n    if (arso_nx() != {p.upper()}_NX) return ARSO_ERR_SIZE_MISMATCH;\n"
            f"    return {call};\n}}\n")


def _write(out: Path, p: str, header: str, parts: list[str]) -> tuple[Path, Path]:
    header_path, source_path = out / f"{p}.h", out / f"{p}.c"
    header_path.write_text(header, encoding="utf-8")
    source_path.write_text("\n".join(parts), encoding="utf-8")
    return header_path, source_path


def to_c(design: object, directory: str | os.PathLike[str], *, name: str = "arso_design",
         bounds: Sequence[Sequence[float]] | None = None, require_stable: bool = True,
         check_on_target: bool = False) -> tuple[Path, Path]:
    """Write the C header and source that configure the firmware's estimator for a design.

    ``NAME.h`` defines ``ARSO_NX`` (the design's state count), includes ``arso.h`` and
    declares the arrays and ``int32_t NAME_init(void)``. ``NAME.c`` holds the row-major
    ``const float`` matrices ``NAME_phi, _gamma0, _gamma1, _c, _d, _k``, the DOB and RFOB
    parameters, the bounds, and ``NAME_init``, which returns ``ARSO_ERR_SIZE_MISMATCH`` if
    the library was built for another size and otherwise what ``arso_init`` returns. The
    library must be built for the same size: the header says how
    (``ARSO_NX=n cargo build --release --manifest-path examples/firmware/Cargo.toml``).

    Parameters
    ----------
    design : ObserverDesign, RuntimeConfig, mapping or object
        A reaction-force design (with a DOB and an RFOB) starting from a zero state; see
        :meth:`arso.export.RuntimeConfig.from_design`.
    directory : str or os.PathLike
        Existing directory to write the two files into.
    name : str, optional
        Lower-case C identifier used for the file names and as the prefix of every
        symbol (default ``"arso_design"``; not ``"arso"`` or ``"arso_feedback"``, whose
        ``_init`` is a library function).
    bounds : ((float, float), (float, float)), optional
        ``((position_min, position_max), (current_min, current_max))`` in m and A;
        samples outside are clamped and counted. Default: no bounds.
    require_stable : bool, optional
        Refuse here a design whose error matrix (``phi - k c``, or ``phi (I - k c)`` in
        current form, in f32) has spectral radius >= 1 (default True).
    check_on_target : bool, optional
        Pass ``ARSO_INIT_REQUIRE_STABLE`` so that ``NAME_init`` checks it again on the
        target (default False). Needs the library built with the cargo feature
        ``stability-check``; the default build returns ``ARSO_ERR_UNSUPPORTED`` for it.

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The header and the source written.

    Raises
    ------
    ValueError
        If the design is invalid or unstable (with ``require_stable``), has no DOB/RFOB,
        has a non-zero ``x0``, has a value
        that is not finite in f32 or a sample time that rounds to zero in f32, if a string
        that reaches the files (``method``, ``state_names``, ``metadata``) holds a control
        character or ``*/``, or if ``name``, ``bounds`` or ``directory`` is invalid.

    Warns
    -----
    UserWarning
        If the DOB runs below the float32 accuracy range (``bandwidth · Ts`` under
        :data:`arso.runtime.F32_MIN_BANDWIDTH_SAMPLE_TIME`), as ``build("float32")`` does:
        the firmware runs in float32 only.

    Examples
    --------
    >>> import tempfile
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> design = arso.design_lag_compensated(chain, arso.modal_poles(chain), 1e-3, form="current")
    >>> with tempfile.TemporaryDirectory() as out:
    ...     header, source = arso.to_c(design, out, bounds=((-0.1, 0.1), (-3.0, 3.0)))
    ...     print(header.name, source.name, "#define ARSO_NX 9" in header.read_text())
    arso_design.h arso_design.c True
    """
    _check_c_name(name, "arso_design")
    out = _output_directory(directory)
    cfg = RuntimeConfig.from_design(design)
    if cfg.dob is None or cfg.rfob is None:
        raise ValueError("design must be a reaction-force design (with dob and rfob): the C API runs the DOB and "
                         "RFOB")
    if cfg.x0 is not None and np.any(cfg.x0 != 0.0):
        raise ValueError("design.x0 must be zero (or None): the C API starts every estimator from the zero state")
    if not np.float32(cfg.sample_time) > 0:
        raise ValueError(f"sample_time = {cfg.sample_time!r} s rounds to zero in f32")
    warn_f32_range(cfg.dob, cfg.sample_time, "float32")  # the firmware runs in f32 only
    method = _check_text(cfg.method, "method")
    states = [_check_text(s, f"state_names[{j}]") for j, s in enumerate(cfg.state_names)]
    meta = [(_check_text(k, "metadata key"), _check_text(str(v), f"metadata[{k!r}]")) for k, v in
            cfg.metadata.items()]
    limits = None if bounds is None else _bounds(bounds)
    if require_stable:
        rho = _spectral_radius(cfg)
        if not rho < 1.0:
            raise ValueError(f"design is unstable: the error matrix, in f32, has spectral radius {rho:.6g} >= 1 "
                             f"(its estimate would diverge; pass require_stable=False to export it anyway)")
    n, p = cfg.nstates, name
    dob, rfob, ts = cfg.dob, cfg.rfob, cfg.sample_time
    form = "ARSO_FORM_PREDICTOR" if cfg.form == "predictor" else "ARSO_FORM_CURRENT"
    comment = [
        " * Generated by arso.to_c: do not edit; regenerate from the design instead.",
        f" * method: {method}; form: {cfg.form}; output: {cfg.output}; sample time: {ts!r} s",
        f" * states ({n}): {', '.join(states)}",
        *(f" * {key}: {val}" for key, val in meta),
        f" * The library must be built for {n} states: {_FIRMWARE_BUILD.format(n=n)}",
    ]
    header = _header(p, n, "one arso design for the firmware's C API (arso.h).", comment, f"a {n}-state design", [
        f"extern const float {p}_phi[{n * n}], {p}_gamma0[{n * 3}], {p}_gamma1[{n * 3}];",
        f"extern const float {p}_c[{n}], {p}_d[3], {p}_k[{n}];",
        f"extern const arso_dob_params_t {p}_dob;",
        f"extern const arso_rfob_params_t {p}_rfob;",
    ], [
        "/* Configures the estimator for this design (state zero, counters zero). Returns",
        " * ARSO_ERR_SIZE_MISMATCH if the library was built for another ARSO_NX, otherwise what",
        " * arso_init returns. */",
    ])
    f = _float
    parts = [
        "\n".join([f"/*\n * {p}.c: matrices and parameters of one arso design (row-major, f32).", *comment,
                   " */", f"#include \"{p}.h\"", ""]),
        _array(f"{p}_phi", cfg.phi, "phi", f"phi, {n} x {n}"),
        _array(f"{p}_gamma0", cfg.gamma0, "gamma0", f"gamma0, {n} x 3 (columns x_a, v_hat_a, i_a)"),
        _array(f"{p}_gamma1", cfg.gamma1, "gamma1", f"gamma1, {n} x 3"),
        _array(f"{p}_c", cfg.c, "c", f"c, 1 x {n}"),
        _array(f"{p}_d", cfg.d, "d", "d, 1 x 3"),
        _array(f"{p}_k", cfg.k, "k", f"k, {n} x 1"),
        f"const arso_dob_params_t {p}_dob = {{{f(dob.mass, 'dob.mass')}, {f(dob.force_constant, 'dob.force_constant')}"
        f", {f(dob.bandwidth, 'dob.bandwidth')}, {f(ts, 'sample_time')}, {dob.order}}};\n",
        f"const arso_rfob_params_t {p}_rfob = {{"
        + ", ".join(f(v, f"rfob.{k}") for k, v in (
            ("bandwidth", rfob.bandwidth), ("sample_time", ts), ("mass_error", rfob.mass_error),
            ("force_constant_error", rfob.force_constant_error), ("viscous", rfob.viscous),
            ("coulomb", rfob.coulomb), ("coulomb_velocity", rfob.coulomb_velocity)))
        + "};\n",
    ]
    if limits is not None:
        parts.append(f"/* Position range (m), then current range (A). */\nstatic const arso_bounds_t {p}_bounds = {{"
                     + ", ".join(f(v, "bounds") for v in limits) + "};\n")
    bounds_arg = f"&{p}_bounds" if limits is not None else "NULL"
    flags = "ARSO_INIT_REQUIRE_STABLE" if check_on_target else "0u"
    parts.append(_init_function(p, f"arso_init({p}_phi, {p}_gamma0, {p}_gamma1, {p}_c, {p}_d, {p}_k, {form}, &{p}_dob, "
                                   f"&{p}_rfob,\n                     {bounds_arg}, {flags})"))
    if limits is None:
        parts[0] += "#include <stddef.h>\n"
    return _write(out, p, header, parts)


def feedback_to_c(feedback: Any, design: object, directory: str | os.PathLike[str], *, name: str = "arso_law"
                  ) -> tuple[Path, Path]:
    """Write the C header and source that configure the firmware's state-feedback law.

    ``NAME.h`` includes ``arso.h`` (with ``ARSO_NX``, the design's state count) and declares
    ``int32_t NAME_init(void)``; ``NAME.c`` holds the gains as ``const float`` data
    (``NAME_actuator_gain[2]``, ``NAME_gain[ARSO_NX]``, ``NAME_reference_gain``,
    ``NAME_delay_gain``, with a saturation ``NAME_current_limit`` and, with integral
    action, ``NAME_integral_output[ARSO_NX]``, ``NAME_integral_gain``,
    ``NAME_sample_time`` and, with a clamp, ``NAME_integral_limit``), rounded to ``f32``
    as :func:`to_c` rounds the estimator, and ``NAME_init``, which returns
    ``ARSO_ERR_SIZE_MISMATCH`` if the library was built for another size and otherwise what
    ``arso_feedback_init`` (then ``arso_feedback_integral``) returns. Write the estimator with :func:`to_c` for the same
    design; firmware calls both ``_init`` functions, then ``arso_control_step`` once per
    sample.

    Parameters
    ----------
    feedback : StateFeedbackDesign
        The law (:func:`arso.lqr_design` with ``delay=True``: ``arso_control_step`` applies
        each command one sample after it is computed).
    design : ObserverDesign, RuntimeConfig or mapping
        The estimator design the law runs with (see
        :meth:`arso.feedback_design.StateFeedbackDesign.runtime_gains`).
    directory : str or os.PathLike
        Existing directory to write the two files into.
    name : str, optional
        Lower-case C identifier used for the file names and as the prefix of every symbol
        (default ``"arso_law"``; not ``"arso"`` or ``"arso_feedback"``, whose ``_init``
        is a library function, and not the estimator's).

    Returns
    -------
    (pathlib.Path, pathlib.Path)
        The header and the source written.

    Raises
    ------
    ValueError
        If the law was designed without the computation delay, the design does not
        estimate the states the law feeds back, a gain is not finite in f32, a string that
        reaches the files (the design's ``method`` and ``state_names``) holds a control
        character or ``*/``, or ``name`` or ``directory`` is invalid.

    Examples
    --------
    >>> import tempfile
    >>> import arso
    >>> chain = arso.paper_chain()
    >>> est = arso.design_arso(chain, list(arso.modal_poles(chain)) + [-628.0, -700.0], 1e-3,
    ...                        form="predictor", view="full")
    >>> law = arso.lqr_design(chain, 1e-3, delay=True, current_limit=2.0)
    >>> with tempfile.TemporaryDirectory() as out:
    ...     header, source = arso.feedback_to_c(law, est, out)
    ...     print(header.name, "arso_law_current_limit = 2.0f;" in source.read_text())
    arso_law.h True
    """
    _check_c_name(name, "arso_law")
    out = _output_directory(directory)
    if not getattr(feedback, "delay", False):
        raise ValueError("feedback must be designed with delay=True: arso_control_step applies each command one "
                         "sample after it is computed")
    cfg = RuntimeConfig.from_design(design)
    method = _check_text(cfg.method, "method")
    states = [_check_text(s, f"state_names[{j}]") for j, s in enumerate(cfg.state_names)]
    actuator, gain = feedback.runtime_gains(cfg)
    n, p = gain.size, name
    f = _float
    limit = feedback.current_limit
    comment = [
        " * Generated by arso.feedback_to_c: do not edit; regenerate from the design instead.",
        " * law: i = -(actuator_gain . [x_a, v_hat_a] + gain . x_hat) - delay_gain * p + reference_gain * r"
        + (" + integral_gain * z, z[k+1] = z[k] + sample_time * (r - integral_output . x_hat)" if feedback.integral else ""),
        f" * estimator: {method}; sample time: {float(feedback.sample_time)!r} s",
        f" * states ({n}): {', '.join(states)}",
        f" * The library must be built for {n} states: {_FIRMWARE_BUILD.format(n=n)}",
    ]
    header = _header(p, n, "a state-feedback law for the firmware's C API (arso.h).", comment, f"a law for {n} states", [
        f"extern const float {p}_actuator_gain[2], {p}_gain[{n}];",
        f"extern const float {p}_reference_gain, {p}_delay_gain;",
        *([f"extern const float {p}_integral_output[{n}], {p}_integral_gain, {p}_sample_time;"] if feedback.integral else []),
    ], [
        "/* Configures the law (no command pending). Returns ARSO_ERR_SIZE_MISMATCH if the library",
        " * was built for another ARSO_NX, otherwise what arso_feedback_init returns"
        + (" (and, once it succeeds, what arso_feedback_integral returns). */" if feedback.integral else ". */"),
    ])
    parts = [
        "\n".join([f"/*\n * {p}.c: gains of one arso state-feedback law (f32).", *comment, " */",
                   f"#include \"{p}.h\"", ""]),
        _array(f"{p}_actuator_gain", actuator.reshape(1, 2), "actuator_gain", "gains on [x_a, v_hat_a], A/m and A s/m"),
        _array(f"{p}_gain", gain.reshape(1, n), "gain", f"gains on the {n} estimated states"),
        f"/* reference gain N (A/m) and gain on the pending command */\n"
        f"const float {p}_reference_gain = {f(feedback.N, 'reference_gain')};\n"
        f"const float {p}_delay_gain = {f(feedback.k_delay, 'delay_gain')};\n",
    ]
    if limit is not None:
        parts.append(f"/* current saturation (A) */\nstatic const float {p}_current_limit = "
                     f"{f(limit, 'current_limit')};\n")
    else:
        parts[0] += "#include <stddef.h>\n"
    limit_arg = f"&{p}_current_limit" if limit is not None else "NULL"
    call = f"arso_feedback_init({p}_actuator_gain, {p}_gain, {p}_reference_gain, {p}_delay_gain, {limit_arg})"
    if feedback.integral:
        parts.append(_array(f"{p}_integral_output", feedback.runtime_integral_output(cfg).reshape(1, n),
                            "integral_output", "picks the integrated state (the last mass's position)"))
        parts.append(f"/* integral gain K_i (A/(m s)) and sample time (s) of z[k+1] = z[k] + Ts (r - x_N) */\n"
                     f"const float {p}_integral_gain = {f(feedback.K_i, 'integral_gain')};\n"
                     f"const float {p}_sample_time = {f(feedback.sample_time, 'sample_time')};\n")
        integral_limit = "NULL"
        if feedback.integral_limit is not None:
            parts.append(f"/* clamp of the integral term |K_i z| (A) */\nstatic const float {p}_integral_limit = "
                         f"{f(feedback.integral_limit, 'integral_limit')};\n")
            integral_limit = f"&{p}_integral_limit"
        elif limit is not None:
            parts[0] += "#include <stddef.h>\n"
        parts.append(f"/* the law, then its integral action */\nstatic int32_t {p}_configure(void) {{\n"
                     f"    int32_t code = {call};\n    if (code != ARSO_OK) return code;\n"
                     f"    return arso_feedback_integral({p}_integral_output, {p}_integral_gain, {p}_sample_time, "
                     f"{integral_limit});\n}}\n")
        call = f"{p}_configure()"
    parts.append(_init_function(p, call))
    return _write(out, p, header, parts)
