"""Linear models: a validated state-space container and the actuator + mass-spring chain.

Two state-space views of one physical set-up are needed (docs/design.md, "Models"):

* the **full system**, states ``[x_a, v_a, x_1, v_1, ..., x_N, v_N]`` driven by the
  actuator current ``i_a``;
* the **plant side**, states ``[x_1, v_1, ..., x_N, v_N]`` driven by the actuator motion
  ``u = [x_a, v_a]`` with the reaction force ``f_reac = C_f x + D_f u`` as output.

Sign convention: ``f_reac = k_0 (x_a - x_1) + c_0 (v_a - v_1)`` is the force of the first
spring/damper *on the actuator*, so ``m_a x_a'' = k_f i_a - f_reac``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._common import FloatArray, positive_value, real_array

__all__ = ["LinearModel", "MassSpringChain", "as_model"]


def _float_array(a: ArrayLike, name: str) -> FloatArray:
    """``a`` as a float array; TypeError naming ``name`` if it is not real numbers (complex included)."""
    return real_array(a, name, finite=False)


def _frozen(a: ArrayLike, name: str) -> FloatArray:
    """Return a read-only 2-D float copy of ``a``."""
    arr = _float_array(a, name)
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be 2-D, got an array of shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinearModel:
    """Linear time-invariant state-space model ``x' = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A : array_like, shape (n, n)
        State matrix.
    B : array_like, shape (n, m)
        Input matrix.
    C : array_like, shape (p, n)
        Output matrix.
    D : array_like, shape (p, m)
        Feed-through matrix.
    dt : float or None, optional
        Sample time in seconds for a discrete model (``x[k+1] = A x[k] + B u[k]``);
        ``None`` (default) for a continuous one.
    state_names, input_names, output_names : sequence of str, optional
        Labels, used in reports (e.g. to recognise a rigid-body mode by its positions,
        which are the states whose name starts with ``x``).

    Raises
    ------
    ValueError
        If a matrix has the wrong shape or is not finite, if ``dt`` is not positive, or if
        a list of names has the wrong length.
    TypeError
        If a matrix or ``dt`` is not numeric.

    Notes
    -----
    The arrays are stored as read-only float64 copies, so a model cannot be changed after
    construction.
    """

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray
    dt: float | None = None
    state_names: tuple[str, ...] | None = field(default=None)
    input_names: tuple[str, ...] | None = field(default=None)
    output_names: tuple[str, ...] | None = field(default=None)

    def __post_init__(self) -> None:
        A = _frozen(self.A, "A")
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"A must be square, got shape {A.shape}")
        B = _float_array(self.B, "B")
        if B.ndim == 1 and n > 0:
            B = B.reshape(n, 1) if B.shape[0] == n else B.reshape(1, -1)
        B = _frozen(B, "B")
        C = _float_array(self.C, "C")
        if C.ndim == 1:
            C = C.reshape(1, -1)
        C = _frozen(C, "C")
        if B.shape[0] != n:
            raise ValueError(f"B must have shape ({n}, m) to match A, got {B.shape}")
        if C.shape[1] != n:
            raise ValueError(f"C must have shape (p, {n}) to match A, got {C.shape}")
        p, m = C.shape[0], B.shape[1]
        D = _float_array(self.D, "D")
        if D.size == 0 or (D.ndim == 0 and float(D) == 0.0):
            D = np.zeros((p, m))
        elif D.ndim < 2:
            D = D.reshape(p, m) if D.size == p * m else D
        D = _frozen(D, "D")
        if D.shape != (p, m):
            raise ValueError(f"D must have shape ({p}, {m}) to match B and C, got {D.shape}")
        dt = self.dt
        if dt is not None:
            dt = positive_value(dt, "dt must be a positive sample time or None")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)
        object.__setattr__(self, "D", D)
        object.__setattr__(self, "dt", dt)
        for attr, size in (("state_names", n), ("input_names", m), ("output_names", p)):
            names = getattr(self, attr)
            if names is not None:
                names = tuple(str(s) for s in names)
                if len(names) != size:
                    raise ValueError(f"{attr} must have {size} entries, got {len(names)}")
                object.__setattr__(self, attr, names)

    @property
    def nstates(self) -> int:
        """Number of states ``n``."""
        return int(self.A.shape[0])

    @property
    def ninputs(self) -> int:
        """Number of inputs ``m``."""
        return int(self.B.shape[1])

    @property
    def noutputs(self) -> int:
        """Number of outputs ``p``."""
        return int(self.C.shape[0])

    @property
    def isdiscrete(self) -> bool:
        """True for a discrete-time model (``dt`` is set)."""
        return self.dt is not None

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``A``.

        Returns
        -------
        ndarray of complex, shape (n,)
            The model's poles.
        """
        return np.asarray(scipy.linalg.eigvals(self.A), dtype=np.complex128)

    def to_control(self) -> Any:
        """This model as a python-control ``StateSpace`` (with its signal names).

        Returns
        -------
        control.StateSpace
            Same matrices; ``dt`` is the sample time, or ``0`` for a continuous model.

        Raises
        ------
        ImportError
            If python-control is not installed (``pip install control``).

        Examples
        --------
        >>> sys = LinearModel([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1).to_control()
        >>> sys.dt, sys.input_labels
        (0.1, ['u[0]'])
        """
        try:
            import control
        except ImportError as exc:
            raise ImportError("LinearModel.to_control needs python-control (pip install control)") from exc
        names: dict[str, Any] = {}
        for key, labels in (("states", self.state_names), ("inputs", self.input_names),
                            ("outputs", self.output_names)):
            if labels is not None:
                names[key] = list(labels)
        return control.ss(self.A, self.B, self.C, self.D, 0 if self.dt is None else self.dt, **names)

    def to_scipy(self) -> Any:
        """This model as a ``scipy.signal.StateSpace`` (``dlti`` when discrete).

        Returns
        -------
        scipy.signal.StateSpace
            Same matrices and sample time; usable with ``scipy.signal.dlsim``,
            ``dstep``, ``dimpulse`` (or ``lsim`` for a continuous model).

        Examples
        --------
        >>> import scipy.signal
        >>> sys = LinearModel([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1)
        >>> scipy.signal.dlsim(sys.to_scipy(), [1.0, 0.0, 0.0])[1].ravel().tolist()
        [0.0, 1.0, 0.5]
        """
        import scipy.signal

        if self.dt is None:
            return scipy.signal.StateSpace(self.A, self.B, self.C, self.D)
        return scipy.signal.StateSpace(self.A, self.B, self.C, self.D, dt=self.dt)

    def select(self, outputs: Sequence[int] | None = None, inputs: Sequence[int] | None = None) -> LinearModel:
        """Return the sub-model with the given output rows and input columns.

        Parameters
        ----------
        outputs : sequence of int, optional
            Output rows to keep (default all).
        inputs : sequence of int, optional
            Input columns to keep (default all).

        Returns
        -------
        LinearModel
            Same states and ``dt``, fewer inputs or outputs.

        Raises
        ------
        ValueError
            If an index is out of range.
        """
        rows = list(range(self.noutputs)) if outputs is None else [int(i) for i in outputs]
        cols = list(range(self.ninputs)) if inputs is None else [int(i) for i in inputs]
        if any(not 0 <= r < self.noutputs for r in rows):
            raise ValueError(f"outputs must be indices below {self.noutputs}, got {rows}")
        if any(not 0 <= c < self.ninputs for c in cols):
            raise ValueError(f"inputs must be indices below {self.ninputs}, got {cols}")
        return LinearModel(
            self.A,
            self.B[:, cols],
            self.C[rows, :],
            self.D[np.ix_(rows, cols)],
            self.dt,
            self.state_names,
            None if self.input_names is None else tuple(self.input_names[c] for c in cols),
            None if self.output_names is None else tuple(self.output_names[r] for r in rows),
        )


def as_model(obj: Any, dt: float | None = None) -> LinearModel:
    """Convert ``obj`` to a :class:`LinearModel`.

    Parameters
    ----------
    obj : LinearModel, tuple or object
        A :class:`LinearModel` (returned as is unless ``dt`` is given); a tuple
        ``(A, B, C, D)`` or ``(A, B, C, D, dt)``; or any object with ``A``, ``B``, ``C``,
        ``D`` attributes, such as a python-control ``StateSpace`` or a scipy
        ``StateSpace`` (its ``dt`` attribute is used when present: python-control's
        ``0`` and scipy's ``None`` mean continuous); or a python-control
        ``TransferFunction`` or scipy ``TransferFunction``/``ZerosPolesGain``, realised
        by its own library (``control.ss``, ``to_ss``).
    dt : float, optional
        Sample time overriding the one found in ``obj``.

    Returns
    -------
    LinearModel
        The validated model.

    Raises
    ------
    TypeError
        If ``obj`` is none of the accepted kinds.
    ValueError
        If the matrices are inconsistent, or the object's time base is discrete but
        unspecified (python-control's ``dt=True``) and no ``dt`` is given.
    """
    if isinstance(obj, LinearModel):
        if dt is None:
            return obj
        return LinearModel(obj.A, obj.B, obj.C, obj.D, dt, obj.state_names, obj.input_names, obj.output_names)
    if isinstance(obj, (tuple, list)):
        if len(obj) not in (4, 5):
            raise TypeError(f"obj as a tuple must be (A, B, C, D) or (A, B, C, D, dt), got {len(obj)} items")
        own_dt = obj[4] if len(obj) == 5 else None
        return LinearModel(obj[0], obj[1], obj[2], obj[3], dt if dt is not None else own_dt)
    obj = _state_space_of_transfer_function(obj)
    if all(hasattr(obj, name) for name in ("A", "B", "C", "D")):
        own = getattr(obj, "dt", None)
        if isinstance(own, bool):
            if own and dt is None:
                raise ValueError("obj is discrete with an unspecified sample time (dt=True); pass dt")
            own = None
        elif own is not None and float(own) == 0.0:
            own = None
        return LinearModel(obj.A, obj.B, obj.C, obj.D, dt if dt is not None else own)
    raise TypeError(f"obj must be a LinearModel, an (A, B, C, D) tuple or have A, B, C, D attributes, got {type(obj).__name__}")


def _state_space_of_transfer_function(obj: Any) -> Any:
    """A python-control or scipy transfer function (or zeros-poles-gain) converted by its own library."""
    module = type(obj).__module__.split(".")[0]
    if module == "control" and hasattr(obj, "num") and not hasattr(obj, "A"):
        import control

        return control.ss(obj)  # python-control's realisation (tf2ss), dt kept
    if module == "scipy" and hasattr(obj, "to_ss") and not hasattr(obj, "A"):
        return obj.to_ss()  # scipy.signal's TransferFunction/ZerosPolesGain, dt kept
    return obj


def _positive(values: Sequence[float] | float, name: str, allow_zero: bool, scalar: bool = False) -> tuple[float, ...]:
    """Validated float values of a parameter; ``scalar``: a single number, else a 1-D sequence."""
    try:
        arr = real_array(values, name, finite=False)
    except TypeError:
        kind = "a real number" if scalar else "a sequence of real numbers"
        raise TypeError(f"{name} must be {kind}, got {values!r}") from None
    if scalar and arr.ndim != 0:
        raise ValueError(f"{name} must be a single number, got an array of shape {arr.shape}")
    if not scalar and arr.ndim > 1:
        raise ValueError(f"{name} must be a 1-D sequence (one value per mass), got an array of shape {arr.shape}")
    vals = tuple(float(v) for v in np.atleast_1d(arr))
    kind = "non-negative" if allow_zero else "positive"
    for i, v in enumerate(vals):
        if not np.isfinite(v) or v < 0.0 or (v == 0.0 and not allow_zero):
            if scalar:
                raise ValueError(f"{name} must be finite and {kind}, got {values!r}")
            raise ValueError(f"{name}[{i}] must be finite and {kind}, got {v!r} ({name} = {values!r})")
    return vals


_OUTPUT_NAME = re.compile(r"^(x|v)(\d+)$")


@dataclass(frozen=True)
class MassSpringChain:
    """An actuator driving a chain of ``N`` lumped masses through springs and dampers.

    ``stiffness[0]``/``damping[0]`` join the actuator to mass 1, ``stiffness[j]``/
    ``damping[j]`` join mass ``j`` to mass ``j+1``; the last mass is free, or tied to the
    ground by ``ground_stiffness``/``ground_damping``.

    Parameters
    ----------
    actuator_mass : float
        Actuator (moving part) mass ``m_a`` in kg, positive.
    force_constant : float
        Actuator force constant ``k_f`` in N/A, positive.
    masses : sequence of float
        Plant masses ``m_1 .. m_N`` in kg, positive, ``N >= 1``.
    stiffness : sequence of float
        Spring constants ``k_0 .. k_{N-1}`` in N/m, non-negative, ``k_0 > 0`` (the
        reaction force must see the plant).
    damping : sequence of float
        Damping constants ``c_0 .. c_{N-1}`` in N s/m, non-negative.
    ground_stiffness : float, optional
        Spring from the last mass to the ground, N/m (default 0: free end).
    ground_damping : float, optional
        Damper from the last mass to the ground, N s/m (default 0).

    Raises
    ------
    ValueError
        If a parameter is not finite, a mass is not positive, a spring or damper is
        negative, ``k_0`` is zero, ``masses`` is empty, a scalar parameter is an array or
        a sequence is not 1-D, or ``stiffness``/``damping`` do not have ``N`` entries. The
        message names the parameter (and the entry, e.g. ``masses[1]``).
    TypeError
        If a parameter is not numeric.

    Examples
    --------
    The paper's set-up (Table I; spring and damper values are not in the paper):

    >>> chain = MassSpringChain(0.059, 6.43, [0.019] * 3, [100.0] * 3, [0.05] * 3)
    >>> chain.full_model().nstates, chain.plant_model().nstates
    (8, 6)
    """

    actuator_mass: float
    force_constant: float
    masses: Sequence[float]
    stiffness: Sequence[float]
    damping: Sequence[float]
    ground_stiffness: float = 0.0
    ground_damping: float = 0.0

    def __post_init__(self) -> None:
        (ma,) = _positive(self.actuator_mass, "actuator_mass", False, scalar=True)
        (kf,) = _positive(self.force_constant, "force_constant", False, scalar=True)
        m = _positive(self.masses, "masses", False)
        k = _positive(self.stiffness, "stiffness", True)
        c = _positive(self.damping, "damping", True)
        (kg,) = _positive(self.ground_stiffness, "ground_stiffness", True, scalar=True)
        (cg,) = _positive(self.ground_damping, "ground_damping", True, scalar=True)
        if not m:
            raise ValueError("masses must have at least one entry (N >= 1), got an empty sequence")
        if len(k) != len(m):
            raise ValueError(f"stiffness must have {len(m)} entries (one per mass), got {len(k)}")
        if len(c) != len(m):
            raise ValueError(f"damping must have {len(m)} entries (one per mass), got {len(c)}")
        if k[0] == 0.0:
            raise ValueError("stiffness[0] must be positive: it joins the actuator to the plant")
        for name, value in (("actuator_mass", ma), ("force_constant", kf), ("masses", m), ("stiffness", k),
                            ("damping", c), ("ground_stiffness", kg), ("ground_damping", cg)):
            object.__setattr__(self, name, value)

    @property
    def nmasses(self) -> int:
        """Number of plant masses ``N``."""
        return len(self.masses)

    def _matrices(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Mass, stiffness and damping matrices of the full system (bodies a, 1, ..., N)."""
        n = self.nmasses + 1
        Mm = np.diag([self.actuator_mass, *self.masses])
        K = np.zeros((n, n))
        Cd = np.zeros((n, n))
        for j in range(self.nmasses):
            for mat, val in ((K, self.stiffness[j]), (Cd, self.damping[j])):
                mat[j, j] += val
                mat[j + 1, j + 1] += val
                mat[j, j + 1] -= val
                mat[j + 1, j] -= val
        K[-1, -1] += self.ground_stiffness
        Cd[-1, -1] += self.ground_damping
        return Mm, K, Cd

    def mass_matrix(self) -> FloatArray:
        """Mass matrix of the full system, bodies ordered actuator, mass 1, ..., mass N.

        Returns
        -------
        ndarray, shape (N+1, N+1)
            Diagonal mass matrix in kg.
        """
        return self._matrices()[0]

    def stiffness_matrix(self) -> FloatArray:
        """Stiffness matrix of the full system (bodies actuator, 1, ..., N).

        Returns
        -------
        ndarray, shape (N+1, N+1)
            Symmetric stiffness matrix in N/m.
        """
        return self._matrices()[1]

    def damping_matrix(self) -> FloatArray:
        """Damping matrix of the full system (bodies actuator, 1, ..., N).

        Returns
        -------
        ndarray, shape (N+1, N+1)
            Symmetric damping matrix in N s/m.
        """
        return self._matrices()[2]

    def _full_A(self) -> FloatArray:
        Mm, K, Cd = self._matrices()
        n = self.nmasses + 1
        A = np.zeros((2 * n, 2 * n))
        minv = 1.0 / np.diag(Mm)
        for i in range(n):
            A[2 * i, 2 * i + 1] = 1.0
            A[2 * i + 1, 0::2] = -minv[i] * K[i]
            A[2 * i + 1, 1::2] = -minv[i] * Cd[i]
        return A

    def reaction_row(self) -> FloatArray:
        """Row giving ``f_reac`` from the full state ``[x_a, v_a, x_1, v_1, ...]``.

        Returns
        -------
        ndarray, shape (1, 2N+2)
            ``[k_0, c_0, -k_0, -c_0, 0, ...]``.
        """
        row = np.zeros((1, 2 * self.nmasses + 2))
        row[0, :4] = [self.stiffness[0], self.damping[0], -self.stiffness[0], -self.damping[0]]
        return row

    def full_state_names(self) -> tuple[str, ...]:
        """Names of the full-system states.

        Returns
        -------
        tuple of str
            ``("x_a", "v_a", "x1", "v1", ..., "xN", "vN")``.
        """
        names = ["x_a", "v_a"]
        for j in range(1, self.nmasses + 1):
            names += [f"x{j}", f"v{j}"]
        return tuple(names)

    def full_model(self, outputs: Sequence[str] = ("x_a", "f_reac"), order: str = "actuator-first") -> LinearModel:
        """Full-system model: states ``[x_a, v_a, x_1, v_1, ...]``, input ``i_a``.

        Parameters
        ----------
        outputs : sequence of str, optional
            Output rows, by name: ``"x_a"`` (encoder), ``"v_a"``, ``"f_reac"`` (force of
            spring/damper 0 on the actuator), ``"xj"``/``"vj"`` for mass ``j`` (1-based).
            Default ``("x_a", "f_reac")``.
        order : {"actuator-first", "plant-first"}, optional
            State order. ``"plant-first"`` gives ``[x_1, v_1, ..., x_N, v_N, x_a, v_a]``,
            the order in which the paper's ``L = [1 0 ... 0]`` selects ``x_1`` on the
            8-state system.

        Returns
        -------
        LinearModel
            Continuous model with ``2N+2`` states, one input (A) and ``len(outputs)``
            outputs; ``D`` is zero.

        Raises
        ------
        ValueError
            If an output name or ``order`` is unknown.
        """
        A = self._full_A()
        n = A.shape[0]
        B = np.zeros((n, 1))
        B[1, 0] = self.force_constant / self.actuator_mass
        names = self.full_state_names()
        rows = []
        for out in outputs:
            if out == "f_reac":
                rows.append(self.reaction_row()[0])
                continue
            if out in ("x_a", "v_a"):
                idx = 0 if out == "x_a" else 1
            else:
                match = _OUTPUT_NAME.match(out)
                if match is None or not 1 <= int(match.group(2)) <= self.nmasses:
                    raise ValueError(f"outputs: unknown output {out!r}; use x_a, v_a, f_reac, x1..x{self.nmasses}, v1..v{self.nmasses}")
                idx = 2 * int(match.group(2)) + (0 if match.group(1) == "x" else 1)
            row = np.zeros(n)
            row[idx] = 1.0
            rows.append(row)
        C = np.array(rows).reshape(len(rows), n)
        if order == "plant-first":
            perm = list(range(2, n)) + [0, 1]
        elif order == "actuator-first":
            perm = list(range(n))
        else:
            raise ValueError(f"order must be 'actuator-first' or 'plant-first', got {order!r}")
        return LinearModel(A[np.ix_(perm, perm)], B[perm], C[:, perm], np.zeros((len(rows), 1)), None,
                           tuple(names[i] for i in perm), ("i_a",), tuple(outputs))

    def plant_model(self) -> LinearModel:
        """Plant-side model: states ``[x_1, v_1, ...]``, inputs ``[x_a, v_a]``, output ``f_reac``.

        Returns
        -------
        LinearModel
            Continuous model with ``2N`` states, inputs ``u = [x_a, v_a]`` and the single
            output ``f_reac = C_f x + D_f u`` with ``C_f = [-k_0, -c_0, 0, ...]`` and
            ``D_f = [k_0, c_0]``.
        """
        Afull = self._full_A()
        A = Afull[2:, 2:]
        B = Afull[2:, :2]
        C = self.reaction_row()[:, 2:]
        D = self.reaction_row()[:, :2]
        return LinearModel(A, B, C, D, None, self.full_state_names()[2:], ("x_a", "v_a"), ("f_reac",))

    def natural_frequencies(self, view: str = "full") -> FloatArray:
        """Undamped natural frequencies in rad/s, ascending.

        Parameters
        ----------
        view : {"full", "plant"}, optional
            ``"full"``: modes of actuator and chain together (a free chain has a zero for
            the rigid-body mode). ``"plant"``: modes of the chain with the actuator held
            still (``x_a = 0``), the poles of the plant-side model without damping.

        Returns
        -------
        ndarray
            ``N+1`` (full) or ``N`` (plant) frequencies in rad/s.

        Raises
        ------
        ValueError
            If ``view`` is unknown.
        """
        Mm, K, _ = self._matrices()
        if view == "plant":
            Mm, K = Mm[1:, 1:], K[1:, 1:]
        elif view != "full":
            raise ValueError(f"view must be 'full' or 'plant', got {view!r}")
        w2 = scipy.linalg.eigh(K, Mm, eigvals_only=True)
        if view == "full" and self.ground_stiffness == 0.0:
            # K is singular (every spring between bodies): the rigid-body mode is exactly 0,
            # which eigh returns as rounding of order eps ||K|| / m, 1e-6 rad/s after the root.
            w2[0] = 0.0
        return np.sqrt(np.clip(w2, 0.0, None))
