"""Rust source text for the exporters: literals that read back bit-identical, ``const`` arrays.

Internal to the package: :mod:`arso.export` and :mod:`arso.export_feedback` write with it.
"""

from __future__ import annotations

import math
import re
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Scalar", "rust_literal", "rust_array", "rust_identifier"]

Scalar = Literal["f32", "f64"]


def rust_literal(value: float, scalar: Scalar, what: str, *, positive: bool = False) -> str:
    """Shortest decimal literal that reads back as the same ``scalar`` value.

    ``positive``: the value is a parameter the runtime requires positive (a sample time, a
    mass, a bandwidth), so rounding it to zero or to a subnormal in f32 is refused.
    """
    v = float(value)
    if scalar == "f32":
        with np.errstate(over="ignore", under="ignore"):
            f = np.float32(v)
        if not np.isfinite(f):
            raise ValueError(f"{what} = {v!r} is not finite in f32")
        if positive and not f >= np.finfo(np.float32).tiny:
            raise ValueError(f"{what} = {v!r} underflows in f32 (smallest normal f32 is "
                             f"{float(np.finfo(np.float32).tiny):.6g}); export with scalar='f64'")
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


def rust_array(name: str, values: ArrayLike, scalar: Scalar, doc: str) -> str:
    """A documented ``pub const NAME: [scalar; n]`` of ``values`` (row-major), each exact."""
    arr = np.atleast_2d(np.asarray(values, dtype=np.float64))
    lines = []
    for r, row in enumerate(arr):
        items = [rust_literal(v, scalar, f"{name}[{r * arr.shape[1] + j}]") for j, v in enumerate(row)]
        lines.append("    " + ", ".join(items) + ",")
    body = "\n".join(lines)
    return f"/// {doc}\npub const {name}: [{scalar}; {arr.size}] = [\n{body}\n];\n"


def rust_identifier(name: str) -> str:
    """``name`` if it is an upper-case Rust identifier (it prefixes every generated item)."""
    if not re.fullmatch(r"[A-Z][A-Z0-9_]*", name):
        raise ValueError(f"name must be an upper-case Rust identifier such as 'ESTIMATOR', got {name!r}")
    return name
