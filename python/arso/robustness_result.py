"""The result of a robustness sweep: one row per evaluated parameter set, and its worst cases."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ._common import ComplexArray, FloatArray
from .parameter_names import parameter_unit

__all__ = ["RobustnessResult"]


@dataclass(frozen=True, eq=False, repr=False)
class RobustnessResult:
    """Result of :func:`robustness`: one row per evaluated parameter set.

    Parameters
    ----------
    names : tuple of str
        Perturbed parameters.
    nominal : ndarray, shape (p,)
        Their nominal values.
    samples : ndarray, shape (ns, p)
        Parameter values of every case: the Monte Carlo draws first, then the vertices.
    is_vertex : ndarray of bool, shape (ns,)
        Which rows are interval vertices.
    radius : ndarray, shape (ns,)
        Spectral radius of the complete true loop.
    abscissa : ndarray, shape (ns,)
        ``ln(radius) / Ts``: continuous-equivalent spectral abscissa in rad/s.
    estimator_radius : ndarray, shape (ns,)
        Spectral radius of the estimator block (constant for a cascade, ``docs/robustness.md``).
    error_gain : ndarray, shape (ns,)
        Worst steady-state relative error of a shared state (``docs/robustness.md``), dimensionless.
    eigenvalues : ndarray of complex, shape (ns, nz)
        Eigenvalues of the complete loop, for the eigenvalue cloud.
    nominal_radius : float
        Radius at the nominal parameters.
    nominal_error_gain : float
        Error gain at the nominal parameters (not zero: model simplifications such as the
        DOB/RFOB lag of a design that does not compensate it).
    nominal_eigenvalues : ndarray of complex, shape (nz,)
        Eigenvalues at the nominal parameters.
    cascade : bool
        True when the estimate does not act on the plant.
    dt : float
        Sample time in s.
    frequencies : ndarray, shape (nf,)
        Frequency grid (Hz) of the error gain.
    """

    names: tuple[str, ...]
    nominal: FloatArray
    samples: FloatArray
    is_vertex: NDArray[np.bool_]
    radius: FloatArray
    abscissa: FloatArray
    estimator_radius: FloatArray
    error_gain: FloatArray
    eigenvalues: ComplexArray
    nominal_radius: float
    nominal_error_gain: float
    nominal_eigenvalues: ComplexArray
    cascade: bool
    dt: float
    frequencies: FloatArray

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Whether each case's loop is asymptotically stable (``radius < 1``)."""
        return np.asarray(self.radius < 1.0)

    @property
    def fraction_stable(self) -> float:
        """Fraction of evaluated cases with a stable loop."""
        return float(np.mean(self.stable))

    @property
    def worst_index(self) -> int:
        """Row of the largest ``radius``."""
        return int(np.argmax(self.radius))

    @property
    def worst_radius(self) -> float:
        """Largest ``radius`` over all cases."""
        return float(self.radius[self.worst_index])

    @property
    def worst_parameters(self) -> dict[str, float]:
        """Parameters of the case with the largest ``radius``."""
        return self._parameters_of(self.worst_index)

    @property
    def worst_error_index(self) -> int:
        """Row of the largest ``error_gain``."""
        return int(np.argmax(self.error_gain))

    @property
    def worst_error_gain(self) -> float:
        """Largest ``error_gain`` over all cases."""
        return float(self.error_gain[self.worst_error_index])

    @property
    def worst_error_parameters(self) -> dict[str, float]:
        """Parameters of the case with the largest ``error_gain``."""
        return self._parameters_of(self.worst_error_index)

    def summary(self) -> str:
        """What ``arso robustness`` prints: stability, radii, error gain and its worst case.

        Returns
        -------
        str
            Five lines; the worst case's parameters with their units.

        Examples
        --------
        >>> import arso
        >>> chain = arso.MassSpringChain(0.059, 6.43, masses=[0.03], stiffness=[700.0], damping=[0.5])
        >>> design = arso.design_lag_compensated(chain, [-300.0, -320.0], dt=1e-3)
        >>> print(arso.robustness(design, 0.1, samples=0, jobs=1).summary().splitlines()[0])
        cases: 32, loop stable in 100.0%
        """
        moved = ("mismatch cannot move it: the estimator does not act on the plant" if self.cascade
                 else "the estimate acts on the plant: largest over the cases")
        worst = ", ".join(f"{k}={v:.4g} {parameter_unit(k)}" for k, v in self.worst_error_parameters.items())
        return "\n".join([
            f"cases: {self.radius.size}, loop stable in {100 * self.fraction_stable:.1f}%",
            f"estimator error matrix spectral radius: {float(self.estimator_radius.max()):.6f} ({moved})",
            f"loop spectral radius: nominal {self.nominal_radius:.6f}, worst {self.worst_radius:.6f}",
            f"error gain (worst steady-state estimation error / response): nominal {self.nominal_error_gain:.4f}, "
            f"median {float(np.median(self.error_gain)):.4f}, worst {self.worst_error_gain:.4f}",
            f"worst error-gain case: {worst}",
        ])

    def __repr__(self) -> str:
        # The arrays run to thousands of rows: the repr says what was evaluated and the worst.
        return (f"RobustnessResult({self.radius.size} cases ({int(np.sum(self.is_vertex))} vertices) of "
                f"{len(self.names)} parameters {', '.join(self.names)}; stable {100 * self.fraction_stable:.1f}%, "
                f"worst radius {self.worst_radius:.6g}, worst error gain {self.worst_error_gain:.4g})")

    def _parameters_of(self, case: int) -> dict[str, float]:
        """Parameter name to value of row ``case`` of ``samples``."""
        return dict(zip(self.names, (float(v) for v in self.samples[case])))
