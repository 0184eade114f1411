"""Type stubs of the compiled runtime (Rust, via PyO3). See docs/runtime.md for the equations.

Array arguments take anything numpy can turn into real numbers. ``run`` reads aligned,
C-contiguous inputs in the runtime's dtype in place and converts anything else once, before
the first sample: numpy makes it float64 (copying only when it must), and a float32 runtime
then rounds that into a new float32 array (4 bytes a sample for each such signal; for the
8-state observer of benches/compare_peers.py, float64 signals into a float32 runtime cost
186.1 instructions a sample for the whole ``run``, against 181.1 for float32 signals read in
place: callgrind, 2026-12-17). Results go into an output allocated by numpy
(``MemoryError`` if it does not fit), or, given ``out=`` (numpy's style), into the caller's
arrays: each a writeable, aligned, C-contiguous ``numpy.ndarray`` of the result's shape and
dtype that shares no memory with an input or another result (``TypeError`` for a wrong type
or dtype, ``ValueError`` for a wrong shape or layout, before any sample is processed). The
result is then bit for bit what the allocating call returns, and ``run`` returns those
arrays. A numpy masked array is refused with ``TypeError``, because its mask would be lost:
``arr.filled(np.nan)`` turns the masked samples into samples the runtime rejects (status
``RejectedInput``, previous output held).
"""

from typing import Literal, NamedTuple, Self, TypedDict, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "MAX_STATES",
    "ActionReactionEstimator",
    "DisturbanceObserver",
    "LinearObserver",
    "ReactionForceObserver",
    "Signals",
    "StateFeedback",
    "status_codes",
]

# Stub-only helpers (private, so stubtest does not look for them at run time).
_Dtype = Literal["float64", "float32", "f64", "f32", "double", "single"]
_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.floating]

MAX_STATES: int

class _RunResult(TypedDict):
    x_hat: _FloatArray
    v_a: _FloatArray
    d: _FloatArray
    f_reac: _FloatArray
    status: npt.NDArray[np.uint8]

class Signals(NamedTuple):
    """What the last step produced: velocity (m/s), disturbance (N), reaction_force (N), the
    rejected and clamped sample counters, and the status code (see status_codes())."""

    velocity: float
    disturbance: float
    reaction_force: float
    rejected: int
    clamped: int
    status: int

@final
class DisturbanceObserver:
    """Discrete disturbance observer; poles at exp(-bandwidth * sample_time)."""

    def __new__(
        cls,
        mass: float,
        force_constant: float,
        bandwidth: float,
        sample_time: float,
        order: Literal[2, 3] = 2,
        dtype: _Dtype = "float64",
    ) -> Self: ...
    def step(self, x_a: float, i_a: float) -> tuple[float, float]:
        """One sample; returns (velocity, disturbance). Keeps i_a for the next sample."""
    def run(
        self, x_a: _ArrayLike, i_a: _ArrayLike, *, out: tuple[_FloatArray, _FloatArray] | None = None
    ) -> tuple[_FloatArray, _FloatArray]:
        """Runs over arrays (GIL released); returns (velocity, disturbance), each (n,) in the
        observer's dtype, written into ``out=(velocity, disturbance)`` when given. Ctrl-C raises
        KeyboardInterrupt and leaves the state after the last processed sample."""
    def reset(self) -> None: ...
    @property
    def gain(self) -> list[float]: ...
    @property
    def beta(self) -> float: ...
    @property
    def gamma(self) -> float: ...
    @property
    def dtype(self) -> str: ...
    @property
    def order(self) -> int: ...
    @property
    def status(self) -> int:
        """Status code of the last step (status_codes()); rejected samples hold the output."""
    @property
    def rejected(self) -> int:
        """Samples rejected since construction or the last reset."""

@final
class ReactionForceObserver:
    """Reaction force observer (paper eq. 10) with an exact discrete pole."""

    def __new__(
        cls,
        bandwidth: float,
        sample_time: float,
        mass_error: float = 0.0,
        force_constant_error: float = 0.0,
        viscous: float = 0.0,
        coulomb: float = 0.0,
        coulomb_velocity: float = 0.0,
        dtype: _Dtype = "float64",
    ) -> Self: ...
    def step(self, disturbance: float, velocity: float, i_prev: float) -> float: ...
    def run(
        self, disturbance: _ArrayLike, velocity: _ArrayLike, i_prev: _ArrayLike, *, out: _FloatArray | None = None
    ) -> _FloatArray:
        """Runs over arrays (GIL released); returns the reaction force (n,) in the observer's
        dtype, written into ``out`` when given."""
    def reset(self) -> None: ...
    @property
    def dtype(self) -> str: ...
    @property
    def pole(self) -> float: ...
    @property
    def pseudo_derivative(self) -> float: ...

@final
class LinearObserver:
    """x̂[k+1] = Φx̂[k] + Γ₀u[k] + Γ₁u[k+1] + K(y[k] − Cx̂[k] − Du[k]); 1..16 states, 1..3 inputs, 1..2 outputs."""

    def __new__(
        cls,
        phi: _ArrayLike,
        gamma0: _ArrayLike,
        gamma1: _ArrayLike,
        c: _ArrayLike,
        d: _ArrayLike,
        k: _ArrayLike,
        form: Literal["predictor", "current", "filter"] = "predictor",
        x0: _ArrayLike | None = None,
        dtype: _Dtype = "float64",
        require_stable: bool = False,
    ) -> Self:
        """Raises ValueError naming the argument on a bad shape or value (x0 and the matrices
        are checked after the cast to ``dtype``), and on a design whose error matrix has
        spectral radius >= 1 when ``require_stable`` is true."""
    def spectral_radius(self) -> float:
        """Spectral radius of :meth:`error_matrix` (Gelfand's formula, computed by the runtime)."""
    def step(self, u: _ArrayLike, y: _ArrayLike) -> _FloatArray:
        """One sample; returns the estimate of x[k] (predictor: from y up to k-1; current: up to k)."""
    def run(self, u: _ArrayLike, y: _ArrayLike, *, out: _FloatArray | None = None) -> _FloatArray:
        """Runs over u (n, nu) and y (n, ny) with the GIL released; returns (n, nx) in the
        observer's dtype, written into ``out`` when given. Ctrl-C raises KeyboardInterrupt and
        leaves the state after the last processed sample."""
    def reset(self) -> None: ...
    def error_matrix(self) -> _FloatArray: ...
    @property
    def status(self) -> int:
        """Status code of the last step (status_codes()); rejected samples hold the estimate."""
    @property
    def rejected(self) -> int:
        """Samples rejected since construction or the last reset."""
    @property
    def nx(self) -> int: ...
    @property
    def nu(self) -> int: ...
    @property
    def ny(self) -> int: ...
    @property
    def form(self) -> str: ...
    @property
    def dtype(self) -> str: ...

@final
class ActionReactionEstimator:
    """DOB → RFOB → LinearObserver with u = [x_a, v̂_a, i_a] and y = f̂_reac."""

    def __new__(
        cls,
        dob: DisturbanceObserver,
        rfob: ReactionForceObserver,
        observer: LinearObserver,
        position_bounds: tuple[float, float] | None = None,
        current_bounds: tuple[float, float] | None = None,
        reprime_after: int | None = 10,
    ) -> Self:
        """``reprime_after``: re-prime after this many consecutive samples that would make the
        state non-finite (None: never)."""
    def step(self, x_a: float, i_a: float) -> _FloatArray:
        """One sample: x_a[k] read at t_k, i_a[k] commanded at t_k and held; returns the estimate."""
    def run(self, x_a: _ArrayLike, i_a: _ArrayLike, *, out: _RunResult | None = None) -> _RunResult:
        """Runs over arrays with the GIL released; written into ``out`` (a dict with the five
        keys of the result) when given. Ctrl-C raises KeyboardInterrupt and leaves the state
        (estimate, signals, counters) after the last processed sample."""
    def reset(self) -> None: ...
    def signals(self) -> Signals:
        """Signals(velocity, disturbance, reaction_force, rejected, clamped, status) of the last step."""
    @property
    def estimate(self) -> _FloatArray: ...
    @property
    def recoveries(self) -> int:
        """How many times the estimator re-primed itself (see ``reprime_after``)."""
    @property
    def nx(self) -> int: ...
    @property
    def dtype(self) -> str: ...

@final
class StateFeedback:
    """i = −(k_a·[x_a, v_a] + K x̂) − k_p·pending + N·reference + K_i·z, clipped to ±current_limit; 1..16 states.

    With integral action z[k+1] = z[k] + sample_time·(reference − integral_output·x̂), held while
    the command is saturated and the error pushes further (conditional integration), and
    clamped to |K_i z| ≤ integral_limit if given."""

    def __new__(
        cls,
        actuator_gain: _ArrayLike,
        gain: _ArrayLike,
        reference_gain: float,
        delay_gain: float = 0.0,
        current_limit: float | None = None,
        dtype: _Dtype = "float64",
        *,
        integral_output: _ArrayLike | None = None,
        integral_gain: float = 0.0,
        sample_time: float | None = None,
        integral_limit: float | None = None,
    ) -> Self:
        """Raises ValueError naming the argument on a bad shape or a non-finite gain, on a
        current_limit, sample_time or integral_limit that is not positive, and on integral
        arguments given without integral_output and sample_time."""
    def command(self, x_a: float, v_a: float, x_hat: _ArrayLike, pending: float = 0.0, reference: float = 0.0) -> float:
        """The command in A at zero integral; the pending command when the result would not be finite."""
    def update(
        self, x_a: float, v_a: float, x_hat: _ArrayLike, pending: float = 0.0, reference: float = 0.0, integral: float = 0.0
    ) -> tuple[float, float]:
        """(command in A, next integral in m s); a non-finite sample holds both."""
    @property
    def integral_gain(self) -> float: ...
    @property
    def nstates(self) -> int: ...
    @property
    def dtype(self) -> str: ...
    @property
    def current_limit(self) -> float | None: ...

def status_codes() -> dict[str, int]:
    """Names of the status codes in run(...)['status']."""
