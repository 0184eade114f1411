"""The runtime's parameter sets: DOB, RFOB, sample bounds and the full :class:`RuntimeConfig`.

These are what a firmware build needs, and nothing else: :meth:`RuntimeConfig.build`
constructs the compiled runtime from them, :mod:`arso.designs` produces them and
:mod:`arso.export` writes them to Rust and JSON.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike

from ._common import (NU, FloatArray, Form, check_form, check_nyquist, finite_number, plain_text, positive_number,
                      real_array, sample_time)
from ._core import ActionReactionEstimator, DisturbanceObserver, LinearObserver, ReactionForceObserver

__all__ = ["DOBParams", "DOBGains", "RFOBParams", "Bounds", "RuntimeConfig", "F32_MIN_BANDWIDTH_SAMPLE_TIME",
           "warn_f32_range"]

#: Smallest ``g·Ts`` at which the float32 DOB velocity stays within 1e-3 of its float64 peak
#: (measured, docs/runtime.md "f32 range"; the Rust ``DobParams::f32_in_range`` flags the same).
F32_MIN_BANDWIDTH_SAMPLE_TIME = 3e-3


def warn_f32_range(dob: DOBParams | None, sample_time: float, scalar: str) -> bool:
    """Warn when a float32 runtime would run its DOB outside the documented accuracy range.

    Parameters
    ----------
    dob : DOBParams or None
        The design's DOB (None for encoder designs, which have no DOB: nothing to check).
    sample_time : float
        Sample time ``Ts`` in s.
    scalar : str
        ``"float32"``/``"f32"`` or ``"float64"``/``"f64"``.

    Returns
    -------
    bool
        True if a warning was issued.

    Examples
    --------
    >>> import warnings
    >>> from arso.runtime import DOBParams, warn_f32_range
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("ignore")
    ...     warn_f32_range(DOBParams(0.059, 6.43, 628.0), 1e-6, "float32")
    True
    >>> warn_f32_range(DOBParams(0.059, 6.43, 628.0), 1e-3, "float32")
    False
    """
    if dob is None or scalar not in ("float32", "f32"):
        return False
    product = dob.bandwidth * sample_time
    if product >= F32_MIN_BANDWIDTH_SAMPLE_TIME:
        return False
    warnings.warn(f"float32 DOB at g·Ts = {product:.3g} (below {F32_MIN_BANDWIDTH_SAMPLE_TIME:g}): its velocity "
                  "may differ from float64 by more than 1e-3 of peak (docs/runtime.md, 'f32 range'); use float64 "
                  "or a lower sample rate", UserWarning, stacklevel=3)
    return True

#: Scalar type names the runtime accepts.
Dtype = Literal["float64", "float32", "f64", "f32", "double", "single"]
#: What :meth:`RuntimeConfig.build` returns.
Runtime: TypeAlias = "ActionReactionEstimator | LinearObserver"

_META_TYPES = (str, int, float, bool, type(None))


def _matrix(value: ArrayLike, name: str, shape: tuple[int, int]) -> FloatArray:
    """Read-only ``shape`` float copy of ``value`` (a flat sequence of the right size is reshaped)."""
    arr = real_array(value, name)
    if arr.size != shape[0] * shape[1] or (arr.ndim == 2 and arr.shape != shape) or arr.ndim > 2:
        raise ValueError(f"{name} must have shape {shape}, got {arr.shape}")
    arr = arr.reshape(shape)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class DOBGains:
    """The DOB coefficients at one sample time (from :meth:`DOBParams.gains`).

    Parameters
    ----------
    pole : float
        Discrete pole ``p = exp(-g Ts)`` (all the DOB's poles are there).
    q : float
        ``1 - p``, computed without cancellation.
    filter_gain : ndarray, shape (order,)
        Filter gain ``Lc`` of the DOB's observer (docs/runtime.md).
    beta : float
        Second order: ``d_hat = beta e`` with ``e`` the position innovation; 0 for third.
    gamma : float
        Second order: ``v_hat = v_post + gamma e``; 0 for third.
    """

    pole: float
    q: float
    filter_gain: FloatArray
    beta: float
    gamma: float


@dataclass(frozen=True)
class Bounds:
    """Ranges the estimator clamps its samples to before use (the runtime's ``Bounds``).

    A sample outside them (a glitching encoder, a current far beyond the amplifier's) is
    clamped and counted, so a finite but absurd value cannot drive the estimate out of the
    scalar type's range.

    Parameters
    ----------
    position : tuple of float
        ``(low, high)`` encoder range in m.
    current : tuple of float
        ``(low, high)`` current range in A.

    Raises
    ------
    ValueError
        If a limit is not finite or a range has ``low > high``.
    TypeError
        If a limit is not a real number or a range is not a pair.

    Examples
    --------
    >>> import arso
    >>> arso.Bounds.from_limits(encoder_range=(-0.1, 0.2), max_current=3.0)
    Bounds(position=(-0.1, 0.2), current=(-3.0, 3.0))
    """

    position: tuple[float, float]
    current: tuple[float, float]

    def __post_init__(self) -> None:
        for name, unit in (("position", "m"), ("current", "A")):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 2:
                raise TypeError(f"{name} must be a (low, high) pair in {unit}, got {value!r}")
            low, high = (finite_number(v, f"{name}[{j}]") for j, v in enumerate(value))
            if low > high:
                raise ValueError(f"{name} must be a (low, high) range in {unit} with low <= high, got {value!r}")
            object.__setattr__(self, name, (low, high))

    @classmethod
    def from_limits(cls, encoder_range: tuple[float, float], max_current: float) -> Bounds:
        """Bounds from a set-up's encoder range (m) and symmetric current limit (A).

        Parameters
        ----------
        encoder_range : tuple of float
            ``(low, high)`` encoder range in m.
        max_current : float
            Largest current magnitude in A (positive).

        Returns
        -------
        Bounds
            ``position = encoder_range``, ``current = (-max_current, max_current)``.
        """
        limit = positive_number(max_current, "max_current", "A")
        return cls(position=encoder_range, current=(-limit, limit))


@dataclass(frozen=True)
class DOBParams:
    """Parameters of the runtime's disturbance observer (docs/runtime.md).

    Parameters
    ----------
    mass : float
        Nominal actuator mass ``m_n`` in kg.
    force_constant : float
        Nominal force constant ``k_fn`` in N/A.
    bandwidth : float, optional
        Bandwidth ``g`` in rad/s; the discrete poles are at ``exp(-g Ts)``. Default 628
        (the paper's ``g_dist``).
    order : {2, 3}, optional
        2: the paper's structure (state ``[x, v]``, ``d`` from the innovation); 3:
        augmented state ``[x, v, d]``.

    Raises
    ------
    ValueError
        If a value is not positive and finite or ``order`` is not 2 or 3.
    TypeError
        If a value is not a number.
    """

    mass: float
    force_constant: float
    bandwidth: float = 628.0
    order: int = 2

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", positive_number(self.mass, "mass", "kg"))
        object.__setattr__(self, "force_constant", positive_number(self.force_constant, "force_constant", "N/A"))
        object.__setattr__(self, "bandwidth", positive_number(self.bandwidth, "bandwidth", "rad/s"))
        if isinstance(self.order, bool) or self.order not in (2, 3):
            raise ValueError(f"order must be 2 or 3, got {self.order!r}")
        object.__setattr__(self, "order", int(self.order))  # 3.0 -> 3: the runtime takes an int

    def model(self, dt: float) -> tuple[FloatArray, FloatArray]:
        """The DOB's nominal actuator model in discrete time, ``s[k+1] = Phi s[k] + Gamma i[k]``.

        The model the runtime's DOB predicts with (docs/runtime.md): state ``[x, v]``
        (order 2) or ``[x, v, d]`` (order 3, ``d`` a constant force against the actuator),
        the current held over the sample. The one Python source of these matrices.

        Parameters
        ----------
        dt : float
            Sample time ``Ts`` in s.

        Returns
        -------
        Phi : ndarray, shape (order, order)
            Transition matrix.
        Gamma : ndarray, shape (order,)
            Weight of the held current.

        Raises
        ------
        ValueError
            If ``dt`` is not finite and positive.
        TypeError
            If ``dt`` is not a real number.

        Examples
        --------
        >>> import arso
        >>> phi, gamma = arso.DOBParams(mass=0.05, force_constant=5.0).model(1e-3)
        >>> phi.tolist(), gamma.round(9).tolist()
        ([[1.0, 0.001], [0.0, 1.0]], [5e-05, 0.1])
        """
        ts = sample_time(dt)
        m, accel = self.mass, self.force_constant / self.mass
        if self.order == 2:
            return np.array([[1.0, ts], [0.0, 1.0]]), accel * np.array([ts * ts / 2.0, ts])
        phi = np.array([[1.0, ts, -ts * ts / (2.0 * m)], [0.0, 1.0, -ts / m], [0.0, 0.0, 1.0]])
        return phi, accel * np.array([ts * ts / 2.0, ts, 0.0])

    def gains(self, dt: float) -> DOBGains:
        """The runtime's DOB coefficients at sample time ``dt`` (docs/design.md, "DOB in discrete time").

        The one Python source of these numbers (the error models of :mod:`arso.lag` and
        :mod:`arso.robustness` use it); they equal what the Rust runtime computes, with
        ``q = 1 - exp(-g Ts)`` formed by ``expm1`` so that no digits cancel at fast
        sampling.

        Parameters
        ----------
        dt : float
            Sample time ``Ts`` in s.

        Returns
        -------
        DOBGains
            Pole, filter gain and the second-order output weights.

        Raises
        ------
        ValueError
            If ``dt`` is not finite and positive, the bandwidth is above the Nyquist
            rate ``pi / dt`` (the message suggests a sample time typed in ms), or so low
            that a gain underflows to zero.
        TypeError
            If ``dt`` is not a real number.

        Examples
        --------
        >>> import arso
        >>> g = arso.DOBParams(mass=0.059, force_constant=6.43, bandwidth=628.0).gains(1e-3)
        >>> round(g.pole, 6), g.filter_gain.shape
        (0.533658, (2,))
        """
        ts = sample_time(dt)
        check_nyquist(self.bandwidth, ts, "DOB")
        q = -math.expm1(-self.bandwidth * ts)
        pole = 1.0 - q
        m = self.mass
        rate = q / ts  # (1 - p) / Ts, finite even where Ts^2 underflows
        if self.order == 2:
            # Predictor gain [2q, q^2/Ts]; the filter gain is Phi^-1 of it. q (2 - q) = 1 - p^2
            # without the cancellation of 1 - p^2 near p = 1.
            filter_gain = np.array([q * (2.0 - q), q * rate])
            beta = -m * rate * rate
            gamma = rate * (2.0 - 1.5 * q)
        else:
            # Scaled coordinates [x, Ts v, Ts^2 d / m]: predictor gain (a, b, c), then Phi'^-1.
            a, b, c = 3.0 * q, 3.0 * q * q - q**3 / 2.0, -(q**3)
            filter_gain = np.array([a - b - c / 2.0, rate * (3.0 * q - 1.5 * q * q), -m * rate * rate * q])
            beta = gamma = 0.0
        if not np.all(filter_gain != 0.0):
            raise ValueError(f"bandwidth * dt = {self.bandwidth * ts:.3g} is too small: the DOB's gain underflows to "
                             "zero, so it would never follow the encoder (bandwidth in rad/s, dt in s?)")
        filter_gain.setflags(write=False)
        return DOBGains(pole=pole, q=q, filter_gain=filter_gain, beta=beta, gamma=gamma)


@dataclass(frozen=True)
class RFOBParams:
    """Parameters of the runtime's reaction force observer (eq. 10, docs/runtime.md).

    Parameters
    ----------
    bandwidth : float, optional
        Low-pass bandwidth ``g_r`` in rad/s (pole ``exp(-g_r Ts)``). Default 628.
    mass_error : float, optional
        Identified ``Delta m = m - m_n`` in kg.
    force_constant_error : float, optional
        Identified ``Delta k_f = k_f - k_fn`` in N/A.
    viscous : float, optional
        Viscous friction ``b`` in N s/m, non-negative.
    coulomb : float, optional
        Coulomb friction ``F_c`` in N, non-negative.
    coulomb_velocity : float, optional
        Smoothing velocity ``v_eps`` in m/s, non-negative (0: sign function).

    Raises
    ------
    ValueError
        If a value is not finite, ``bandwidth`` is not positive, or a friction value is
        negative.
    TypeError
        If a value is not a number.
    """

    bandwidth: float = 628.0
    mass_error: float = 0.0
    force_constant_error: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0
    coulomb_velocity: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "bandwidth", positive_number(self.bandwidth, "bandwidth", "rad/s"))
        for name in ("mass_error", "force_constant_error", "viscous", "coulomb", "coulomb_velocity"):
            v = finite_number(getattr(self, name), name)
            if name in ("viscous", "coulomb", "coulomb_velocity") and v < 0.0:
                raise ValueError(f"{name} must be non-negative, got {v!r}")
            object.__setattr__(self, name, v)

    @property
    def is_nominal(self) -> bool:
        """True when no parameter deviation or friction is compensated."""
        return self.mass_error == 0.0 and self.force_constant_error == 0.0 and self.viscous == 0.0 and self.coulomb == 0.0

    def pole(self, dt: float) -> float:
        """The RFOB low-pass pole ``exp(-g_r Ts)`` at sample time ``dt`` in s.

        Parameters
        ----------
        dt : float
            Sample time in s.

        Returns
        -------
        float
            The discrete pole.

        Raises
        ------
        ValueError
            If ``dt`` is not positive, the bandwidth is above the Nyquist rate, or
            ``bandwidth * dt`` is so small that the pole rounds to 1.
        """
        ts = sample_time(dt)
        check_nyquist(self.bandwidth, ts, "RFOB")
        pole = math.exp(-self.bandwidth * ts)
        if pole == 1.0:
            raise ValueError(f"bandwidth * dt = {self.bandwidth * ts:.3g} is too small: the RFOB's pole rounds to 1, "
                             "so its output never moves (bandwidth in rad/s, dt in s?)")
        return pole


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
    form: Form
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
        check_form(self.form)
        set_(self, "sample_time", sample_time(self.sample_time, "sample_time"))
        if (self.dob is None) != (self.rfob is None):
            raise ValueError("dob and rfob must both be given (reaction-force design) or both be None (encoder design)")
        if self.dob is not None and not isinstance(self.dob, DOBParams):
            raise ValueError(f"dob must be a DOBParams, got {type(self.dob).__name__}")
        if self.rfob is not None and not isinstance(self.rfob, RFOBParams):
            raise ValueError(f"rfob must be an RFOBParams, got {type(self.rfob).__name__}")
        names = (tuple(plain_text(s, f"state_names[{j}]") for j, s in enumerate(self.state_names))
                 or tuple(f"s{j}" for j in range(n)))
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
            # Keys and values are written into comments of generated code.
            plain_text(key, f"metadata key {key[:40]!r}")
            if isinstance(val, str):
                plain_text(val, f"metadata[{key[:40]!r}]")
        set_(self, "metadata", meta)
        set_(self, "method", plain_text(self.method, "method"))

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

        return cls(phi=get("phi"), gamma0=get("gamma0"), gamma1=get("gamma1"), c=get("c"), d=get("d"), k=get("k"),
                   form=check_form(get("form")), sample_time=get("sample_time"), dob=get("dob"), rfob=get("rfob"),
                   x0=get("x0", None), state_names=tuple(get("state_names", ()) or ()),
                   output=str(get("output", "") or ""), method=str(get("method", "custom")),
                   metadata=dict(get("metadata", {}) or {}))

    def build(self, dtype: Dtype = "float64", *, bounds: Bounds | None = None) -> Runtime:
        """Construct the Python runtime (``arso._core``) for these parameters.

        Parameters
        ----------
        dtype : {"float64", "float32"}, optional
            Scalar type of the runtime.
        bounds : Bounds, optional
            Ranges the estimator clamps encoder and current samples to before use (counted
            as clamped samples); needs a reaction-force design.

        Returns
        -------
        arso._core.ActionReactionEstimator or arso._core.LinearObserver
            The estimator, or the bare observer of an encoder design.

        Raises
        ------
        ValueError
            If ``bounds`` is given for an encoder design (it has no estimator to clamp).
        """
        warn_f32_range(self.dob, self.sample_time, dtype)
        observer = LinearObserver(self.phi, self.gamma0, self.gamma1, self.c, self.d, self.k, form=self.form,
                                  x0=self.x0, dtype=dtype)
        if self.dob is None or self.rfob is None:
            if bounds is not None:
                raise ValueError("bounds: an encoder design builds a bare LinearObserver, which has no bounds")
            return observer
        dob = DisturbanceObserver(self.dob.mass, self.dob.force_constant, self.dob.bandwidth, self.sample_time,
                                  order=2 if self.dob.order == 2 else 3, dtype=dtype)
        r = self.rfob
        rfob = ReactionForceObserver(r.bandwidth, self.sample_time, mass_error=r.mass_error,
                                     force_constant_error=r.force_constant_error, viscous=r.viscous,
                                     coulomb=r.coulomb, coulomb_velocity=r.coulomb_velocity, dtype=dtype)
        if bounds is None:
            return ActionReactionEstimator(dob, rfob, observer)
        return ActionReactionEstimator(dob, rfob, observer, position_bounds=bounds.position,
                                       current_bounds=bounds.current)
