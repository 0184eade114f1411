"""Shared types and argument checkers of the Python package (internal).

One checker per kind of argument, each raising one exception type per fault: a value that
is not a real number (a string, ``None``, a complex number) is a ``TypeError``; a real value
that is out of range (wrong shape, not finite, not positive) is a ``ValueError``. Every
message names the argument and says what was expected.
"""

from __future__ import annotations

import unicodedata
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FloatArray", "ComplexArray", "Form", "Hold", "NU", "FORMS", "HOLDS",
    "real_number", "finite_number", "positive_number", "positive_value", "sample_time", "check_nyquist", "real_array", "check_form", "check_hold", "plain_text",
    "zoh",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
#: What the runtime's ``step`` returns and what its gain ``K`` means (docs/runtime.md).
Form = Literal["predictor", "current"]
#: Hold assumed for the encoder inputs between samples (docs/design.md, "Input hold").
Hold = Literal["zoh", "foh"]
FORMS: tuple[Form, ...] = ("predictor", "current")
HOLDS: tuple[Hold, ...] = ("zoh", "foh")

#: Number of input columns of the estimator's observer, ``u = [x_a, v_hat_a, i_a]``.
NU = 3

def real_number(value: Any, name: str) -> float:
    """``value`` as a float; TypeError naming ``name`` if it is not a real number."""
    if isinstance(value, (complex, np.complexfloating)) or isinstance(value, (str, bytes)):
        raise TypeError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real number, got {value!r}") from exc


def finite_number(value: Any, name: str) -> float:
    """``value`` as a finite float (TypeError if not a real number, ValueError if not finite)."""
    v = real_number(value, name)
    if not np.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def positive_number(value: Any, name: str, unit: str = "") -> float:
    """``value`` as a finite positive float; ``unit`` (e.g. ``"rad/s"``) goes into the message."""
    v = real_number(value, name)
    if not (np.isfinite(v) and v > 0.0):
        what = f" (in {unit})" if unit else ""
        raise ValueError(f"{name} must be finite and positive{what}, got {value!r}")
    return v


def positive_value(value: Any, expected: str, *, allow_zero: bool = False) -> float:
    """``float(value)`` if it is finite and positive; else an error ``"{expected}, got {value!r}"``.

    TypeError if ``float()`` refuses ``value``, ValueError if the number is not finite or
    not positive (``allow_zero``: or negative). Unlike :func:`positive_number`, a numeric
    string such as ``"1e-3"`` is accepted, as ``float()`` accepts it.
    """
    try:
        number = float(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{expected}, got {value!r}") from exc
    if not (np.isfinite(number) and (number > 0.0 or (allow_zero and number == 0.0))):
        raise ValueError(f"{expected}, got {value!r}")
    return number


def sample_time(value: Any, name: str = "dt") -> float:
    """A sample time in s: a finite, positive real number."""
    return positive_number(value, name, "s")


#: Largest plausible sample time, s: above it the value is usually milliseconds typed as seconds.
MAX_SAMPLE_TIME = 0.1


def check_plausible_sample_time(value: float, name: str = "dt") -> None:
    """ValueError with a units hint if the sample time ``value`` (s) exceeds :data:`MAX_SAMPLE_TIME`."""
    if value > MAX_SAMPLE_TIME:
        raise ValueError(f"{name} must be in s (at most {MAX_SAMPLE_TIME} s), got {value!r} "
                         "(milliseconds typed as seconds? 1 kHz is 0.001)")


def check_nyquist(bandwidth: float, dt: float, what: str, name: str = "dt") -> None:
    """ValueError with a units hint if ``bandwidth`` (rad/s) is above the Nyquist rate ``pi / dt``.

    A discrete filter cannot have a bandwidth above ``pi / dt``; the usual cause is a sample
    time typed in milliseconds (``dt=0.5`` for 0.5 ms), which would otherwise surface far
    from its cause (overflowing exponentials, modes reported unobservable).
    """
    if bandwidth * dt > np.pi:
        raise ValueError(f"{name} = {dt!r} s puts the {what} bandwidth {bandwidth:.6g} rad/s above the Nyquist rate "
                         f"pi/{name} = {np.pi / dt:.6g} rad/s; sample times are in seconds "
                         f"(for {dt!r} ms pass {name}={dt / 1000.0!r})")


def real_array(value: ArrayLike, name: str, *, ndim: int | None = None, shape: tuple[int, ...] | None = None,
               finite: bool = True) -> FloatArray:
    """``value`` as a float64 array (a copy), checked.

    Raises TypeError if it is not real numbers (complex included), ValueError if ``ndim``
    or ``shape`` does not match or (with ``finite``) an entry is NaN or infinite.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError) as exc:  # ragged nested sequences
        raise TypeError(f"{name} must be a real numeric array") from exc
    if raw.dtype.kind == "c":
        raise TypeError(f"{name} must be a real numeric array, got a complex array")
    if raw.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be a real numeric array, got dtype {raw.dtype}")
    arr = np.array(raw, dtype=np.float64)
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must be {ndim}-D, got an array of shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def check_form(form: Any) -> Form:
    """``form`` if it is ``"predictor"`` or ``"current"``, else ValueError."""
    if form not in FORMS:
        raise ValueError(f"form must be 'predictor' or 'current', got {form!r}")
    return form


def check_hold(hold: Any) -> Hold:
    """``hold`` if it is ``"zoh"`` or ``"foh"``, else ValueError."""
    if hold not in HOLDS:
        raise ValueError(f"hold must be 'zoh' or 'foh', got {hold!r}")
    return hold


def plain_text(value: Any, name: str) -> str:
    """``value`` as a str without control characters, else ValueError naming ``name``.

    Such strings are written into comments of generated Rust and C source: a line break
    (or any other control or format character, Unicode line separators included) would end
    the comment and turn the rest of the string into code.
    """
    text = value if isinstance(value, str) else str(value)
    for position, char in enumerate(text):
        if unicodedata.category(char)[0] == "C" or unicodedata.category(char) in ("Zl", "Zp"):
            raise ValueError(f"{name} must not contain control characters, got {char!r} at position {position} "
                             f"of {text[:40]!r}")
    return text


def zoh(a: FloatArray, b: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order-hold discretisation ``(exp(a dt), int_0^dt exp(a s) ds b)`` of ``x' = a x + b u``.

    ``b`` may be a vector (one input) or a matrix; the input matrix is returned in the same
    shape. One matrix exponential of the block ``[[a, b], [0, 0]] dt`` (Van Loan).
    """
    column = b.ndim == 1
    bm = b.reshape(-1, 1) if column else b
    n, m = bm.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a * dt
    block[:n, n:] = bm * dt
    ex = scipy.linalg.expm(block)
    gamma = ex[:n, n:]
    return ex[:n, :n], gamma[:, 0] if column else gamma
