"""Type stubs of the compiled runtime (Rust, via PyO3). See docs/runtime.md for the equations."""

from typing import Literal, TypedDict

import numpy as np
import numpy.typing as npt

Dtype = Literal["float64", "float32", "f64", "f32", "double", "single"]
ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.floating]

MAX_STATES: int

class RunResult(TypedDict):
    x_hat: FloatArray
    v_a: FloatArray
    d: FloatArray
    f_reac: FloatArray
    status: npt.NDArray[np.uint8]

class DisturbanceObserver:
    """Discrete disturbance observer; poles at exp(-bandwidth * sample_time)."""

    def __init__(
        self,
        mass: float,
        force_constant: float,
        bandwidth: float,
        sample_time: float,
        order: Literal[2, 3] = 2,
        dtype: Dtype = "float64",
    ) -> None: ...
    def step(self, x_a: float, i_a: float) -> tuple[float, float]:
        """One sample; returns (velocity, disturbance). Keeps i_a for the next sample."""
    def run(self, x_a: ArrayLike, i_a: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Runs over arrays (GIL released); returns (velocity, disturbance)."""
    def reset(self) -> None: ...
    @property
    def gain(self) -> list[float]: ...
    @property
    def dtype(self) -> str: ...
    @property
    def order(self) -> int: ...

class ReactionForceObserver:
    """Reaction force observer (paper eq. 10) with an exact discrete pole."""

    def __init__(
        self,
        bandwidth: float,
        sample_time: float,
        mass_error: float = 0.0,
        force_constant_error: float = 0.0,
        viscous: float = 0.0,
        coulomb: float = 0.0,
        coulomb_velocity: float = 0.0,
        dtype: Dtype = "float64",
    ) -> None: ...
    def step(self, disturbance: float, velocity: float, i_prev: float) -> float: ...
    def run(self, disturbance: ArrayLike, velocity: ArrayLike, i_prev: ArrayLike) -> FloatArray: ...
    def reset(self) -> None: ...
    @property
    def dtype(self) -> str: ...
    @property
    def pole(self) -> float: ...

class LinearObserver:
    """x̂[k+1] = Φx̂[k] + Γ₀u[k] + Γ₁u[k+1] + K(y[k] − Cx̂[k] − Du[k]); 1..16 states, 1..3 inputs, 1..2 outputs."""

    def __init__(
        self,
        phi: ArrayLike,
        gamma0: ArrayLike,
        gamma1: ArrayLike,
        c: ArrayLike,
        d: ArrayLike,
        k: ArrayLike,
        form: Literal["predictor", "current", "filter"] = "predictor",
        x0: ArrayLike | None = None,
        dtype: Dtype = "float64",
        require_stable: bool = False,
    ) -> None:
        """Raises ValueError naming the argument on a bad shape or value, and on a design whose
        error matrix has spectral radius >= 1 when ``require_stable`` is true."""
    def spectral_radius(self) -> float:
        """Spectral radius of :meth:`error_matrix` (Gelfand's formula, computed by the runtime)."""
    def step(self, u: ArrayLike, y: ArrayLike) -> FloatArray:
        """One sample; returns the estimate of x[k] (predictor: from y up to k-1; current: up to k)."""
    def run(self, u: ArrayLike, y: ArrayLike) -> FloatArray:
        """Runs over u (n, nu) and y (n, ny) with the GIL released; returns (n, nx)."""
    def reset(self) -> None: ...
    def error_matrix(self) -> FloatArray: ...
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

class ActionReactionEstimator:
    """DOB → RFOB → LinearObserver with u = [x_a, v̂_a, i_a] and y = f̂_reac."""

    def __init__(
        self,
        dob: DisturbanceObserver,
        rfob: ReactionForceObserver,
        observer: LinearObserver,
        position_bounds: tuple[float, float] | None = None,
        current_bounds: tuple[float, float] | None = None,
    ) -> None: ...
    def step(self, x_a: float, i_a: float) -> FloatArray:
        """One sample: x_a[k] read at t_k, i_a[k] commanded at t_k and held; returns the estimate."""
    def run(self, x_a: ArrayLike, i_a: ArrayLike) -> RunResult:
        """Runs over arrays with the GIL released."""
    def reset(self) -> None: ...
    def signals(self) -> tuple[float, float, float, int, int, int]:
        """(velocity, disturbance, reaction_force, rejected, clamped, status) of the last step."""
    @property
    def estimate(self) -> FloatArray: ...
    @property
    def nx(self) -> int: ...
    @property
    def dtype(self) -> str: ...

def status_codes() -> dict[str, int]:
    """Names of the status codes in run(...)['status']."""
