"""State feedback on the estimated full state, and its closed loop with the real estimator.

The controller is ``i[k] = −K x̂[k] + N r[k]`` on the full state ``[x_a, v_a, x_1, v_1, ...]``
(``x_a`` from the encoder, ``v_a`` from the disturbance observer, the chain from the
observer), where ``r`` is the wanted position of the last mass. The gain is a discrete LQR
on the plant sampled the way the runtime drives it (current commanded at ``t_k`` and held
until ``t_{k+1}``, a zero-order hold), optionally with the one-sample computation delay
(the command computed at ``t_k`` is applied at ``t_{k+1}``) as a state of the design model.
``N`` puts the last mass at ``r`` in steady state.

Optional integral action (``lqr_design(integral=True)``) adds the state
``z[k+1] = z[k] + T_s (r[k] − x̂_N[k])``, the integral of the last mass's estimated position
error, to the design model and the law: ``i[k] = −K x̂[k] − k_delay p[k] + N r[k] + K_i z[k]``
(sign convention: ``K_i > 0`` pushes the current up while the last mass is short of its
target). It removes the steady error a constant disturbance (friction, a load) leaves. In
the runtime ``z`` is held while the command is saturated and the error would drive it
further into saturation (conditional integration), and optionally clamped to
``|K_i z| ≤ integral_limit``.

Separation does not hold exactly for this estimator (the reaction force reaches the
observer through the DOB and RFOB filters, and the plant may differ from the model), so
:func:`closed_loop` assembles plant, DOB, RFOB, observer (and lag filter states) and
controller as one matrix and reports its poles and the loop's stability margins.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from arso._common import ComplexArray, FloatArray, zoh
from arso.export import RuntimeConfig
from arso.frequency import dob_matrices, estimator_system
from arso.models import MassSpringChain
from arso.simulate import Sample

__all__ = ["StateFeedbackDesign", "INTEGRAL_WEIGHT", "lqr_design", "ClosedLoop", "closed_loop", "EstimateFeedback"]


def _plant_zoh(chain: MassSpringChain, dt: float) -> tuple[FloatArray, FloatArray]:
    """The chain's zero-order-hold transition and input matrices, ``(n, n)`` and ``(n, 1)``."""
    model = chain.full_model(outputs=("x_a",))
    return zoh(model.A, model.B, dt)


@dataclass(frozen=True, repr=False)
class StateFeedbackDesign:
    """A discrete state-feedback law ``i[k] = −K x̂[k] − k_delay p[k] + N r[k] + K_i z[k]``.

    Parameters
    ----------
    K : ndarray, shape (2N+2,)
        Gain on the full state ``[x_a, v_a, x_1, v_1, ...]``, A per state unit.
    k_delay : float
        Gain on the command ``p[k]`` being applied during this interval (computed at the
        last sample); 0 without the computation delay.
    N : float
        Reference gain, A/m: the last mass settles at ``r`` on the design model (with
        integral action: with ``z`` held at 0, so the integral only takes up what the model
        does not predict).
    sample_time : float
        Sample time, s.
    delay : bool
        Whether the command computed at ``t_k`` is applied at ``t_{k+1}``.
    current_limit : float or None
        Saturation of the command, A (``None``: none).
    poles : ndarray of complex
        Closed-loop poles of the design model with the true state fed back (z-plane).
    state_names : tuple of str
        Names of the state ``K`` multiplies.
    K_i : float, optional
        Gain on the integral ``z`` of the last mass's estimated position error, A/(m s)
        (0: no integral action).
    integral_limit : float or None, optional
        Clamp of the integral term ``|K_i z|``, A (``None``: none).
    """

    K: FloatArray
    k_delay: float
    N: float
    sample_time: float
    delay: bool
    current_limit: float | None
    poles: ComplexArray
    state_names: tuple[str, ...]
    K_i: float = 0.0
    integral_limit: float | None = None

    def __repr__(self) -> str:
        # K and the poles would take several lines: the repr says what the law is; the fields hold the data.
        radius = float(np.max(np.abs(self.poles))) if self.poles.size else 0.0
        limit = "no current limit" if self.current_limit is None else f"current limit {self.current_limit:g} A"
        integral = f", K_i={self.K_i:g} A/(m s)" if self.integral else ""
        return (f"StateFeedbackDesign({len(self.state_names)} states, dt={self.sample_time:g} s, "
                f"{'with' if self.delay else 'no'} computation delay, {limit}{integral}, N={self.N:.6g} A/m, "
                f"spectral radius {radius:.6g})")

    @property
    def integral(self) -> bool:
        """Whether the law has integral action."""
        return self.K_i != 0.0

    @property
    def integral_index(self) -> int:
        """Index of the integrated state (the last mass's position) in the full state."""
        return len(self.state_names) - 2

    def command(self, x_hat: ArrayLike, reference: float, pending: float = 0.0) -> float:
        """The (saturated) command ``−K x̂ − k_delay p + N r`` at zero integral.

        Parameters
        ----------
        x_hat : array_like, shape (2N+2,)
            Full-state estimate.
        reference : float
            Last-mass position wanted, m.
        pending : float, optional
            The command being applied this interval (delay only), A.

        Returns
        -------
        float
            The command, A: :meth:`update`'s command with ``integral=0``.
        """
        return self.update(x_hat, reference, pending)[0]

    def update(self, x_hat: ArrayLike, reference: float, pending: float = 0.0, integral: float = 0.0
               ) -> tuple[float, float]:
        """One sample of the law: the (saturated) command from ``integral`` and the next integral.

        The command uses ``z[k]`` = ``integral``; then ``z[k+1] = z[k] + T_s (r − x̂_N)``,
        except that ``z`` is held while the unclipped command is beyond the current limit and
        the error pushes it further (conditional integration), and clamped to
        ``|K_i z| ≤ integral_limit``.

        Parameters
        ----------
        x_hat : array_like, shape (2N+2,)
            Full-state estimate.
        reference : float
            Last-mass position wanted, m.
        pending : float, optional
            The command being applied this interval (delay only), A.
        integral : float, optional
            ``z[k]``, m s.

        Returns
        -------
        command : float
            A.
        integral : float
            ``z[k+1]``, m s.
        """
        x = np.asarray(x_hat, dtype=np.float64)
        u = float(-self.K @ x - self.k_delay * pending + self.N * reference + self.K_i * integral)
        limit = self.current_limit
        if self.integral:
            error = reference - float(x[self.integral_index])
            push = self.K_i * error
            if limit is None or not ((u > limit and push > 0) or (u < -limit and push < 0)):
                integral += self.sample_time * error
            if self.integral_limit is not None:
                bound = self.integral_limit / abs(self.K_i)
                integral = min(max(integral, -bound), bound)
        if limit is not None:
            u = min(max(u, -limit), limit)
        return u, integral

    def runtime_gains(self, design: Any) -> tuple[FloatArray, FloatArray]:
        """The law's gains as the runtime takes them for this estimator design.

        The observer's states are matched to the full state by name: the entries of ``K``
        on states the observer estimates multiply its estimate; ``x_a`` and ``v_a``, when
        the observer does not estimate them, come from the encoder and the DOB (the
        actuator gain); states of the observer outside the full state (lag filter states)
        get zero gain.

        Parameters
        ----------
        design : ObserverDesign, RuntimeConfig or mapping
            The estimator the law runs with.

        Returns
        -------
        actuator_gain : ndarray, shape (2,)
            Gains on ``[x_a, v̂_a]`` from the encoder and the DOB.
        gain : ndarray, shape (nx,)
            Gains on the observer's states.

        Raises
        ------
        ValueError
            If the design has no state names or does not cover the full state.
        """
        cfg = RuntimeConfig.from_design(design)
        names = tuple(cfg.state_names or ())
        if len(names) != cfg.nstates:
            raise ValueError("design must name its states (state_names) to map the law's gains onto them")
        by_name = dict(zip(self.state_names, self.K))
        gain = np.array([by_name.get(n, 0.0) for n in names])
        actuator = np.array([0.0 if n in names else by_name[n] for n in ("x_a", "v_a")])
        missing = [n for n in self.state_names[2:] if n not in names]
        if missing:
            raise ValueError(f"design does not estimate {missing}, which the law feeds back")
        return actuator, gain

    def build(self, design: Any, dtype: Literal["float64", "float32"] = "float64") -> Any:
        """The runtime law (``arso._core.StateFeedback``) for an estimator design.

        Parameters
        ----------
        design : ObserverDesign, RuntimeConfig or mapping
            The estimator the law runs with (see :meth:`runtime_gains`).
        dtype : {"float64", "float32"}, optional
            The runtime's scalar type.

        Returns
        -------
        arso._core.StateFeedback

        Examples
        --------
        >>> import arso
        >>> chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
        >>> est = arso.design_arso(chain, [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j,
        ...                                -100 + 150j, -100 - 150j], 1e-3)
        >>> law = lqr_design(chain, 1e-3, delay=True, current_limit=2.0).build(est)
        >>> law.nstates, law.current_limit
        (6, 2.0)
        """
        from arso._core import StateFeedback

        actuator, gain = self.runtime_gains(design)
        if not self.integral:
            return StateFeedback(actuator, gain, self.N, self.k_delay, self.current_limit, dtype)
        return StateFeedback(actuator, gain, self.N, self.k_delay, self.current_limit, dtype,
                             integral_output=self.runtime_integral_output(design), integral_gain=self.K_i,
                             sample_time=self.sample_time, integral_limit=self.integral_limit)

    def runtime_integral_output(self, design: Any) -> FloatArray:
        """The row that picks the integrated state (the last mass's position) out of the observer's estimate.

        Parameters
        ----------
        design : ObserverDesign, RuntimeConfig or mapping
            The estimator the law runs with.

        Returns
        -------
        ndarray, shape (nx,)
            One-hot on the observer state of that name.

        Raises
        ------
        ValueError
            If the design does not name its states or does not estimate that state.
        """
        cfg = RuntimeConfig.from_design(design)
        names = tuple(cfg.state_names or ())
        wanted = self.state_names[self.integral_index]
        if len(names) != cfg.nstates or wanted not in names:
            raise ValueError(f"design must estimate the integrated state {wanted!r} under that name")
        return (np.array(names) == wanted).astype(np.float64)


def _weights(chain: MassSpringChain, Q: ArrayLike | None, R: float | None) -> tuple[FloatArray, float]:
    nx = 2 * chain.nmasses + 2
    if Q is None:
        # Positions relative to 1 mm, velocities to 0.1 m/s, the last mass weighted most.
        diag = np.tile([1e6, 1e2], chain.nmasses + 1)
        diag[-2] *= 10.0
        q = np.diag(diag)
    else:
        q = np.asarray(Q, dtype=np.float64)
        if q.shape != (nx, nx) or not np.all(np.isfinite(q)):
            raise ValueError(f"Q must be a finite ({nx}, {nx}) matrix on the full state, got shape {q.shape}")
        if not np.allclose(q, q.T) or np.min(np.linalg.eigvalsh(0.5 * (q + q.T))) < -1e-12 * max(1.0, np.abs(q).max()):
            raise ValueError("Q must be symmetric positive semidefinite")
    r = 1e3 if R is None else float(R)
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"R must be a positive weight on the current in 1/A², got {R}")
    return q, r


def _design_model(phi: FloatArray, gam: FloatArray, dt: float, delay: bool, integral: bool
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The design model ``[x, p (delay), z (integral)]⁺ = A [x, p, z] + B i + E r``: ``A, B, E``.

    ``p`` is the command applied this interval (computed at the last sample) and ``z`` the
    integral ``z⁺ = z + dt (r − x_N)`` of the last mass's position error (``x_N`` is the
    second-to-last plant state).
    """
    nx = phi.shape[0]
    n = nx + int(delay) + int(integral)
    a, b, e = np.zeros((n, n)), np.zeros((n, 1)), np.zeros(n)
    a[:nx, :nx] = phi
    if delay:
        a[:nx, nx] = gam[:, 0]
        b[nx, 0] = 1.0
    else:
        b[:nx, 0] = gam[:, 0]
    if integral:
        a[n - 1, nx - 2] = -dt
        a[n - 1, n - 1] = 1.0
        e[n - 1] = dt
    return a, b, e


#: Default weight on the integral of the last mass's position error, 1/(m s)²: the weight of its
#: position (10⁷ in the default Q) over an integral time of about 60 ms, sqrt(10⁷ / 3·10⁹) s.
INTEGRAL_WEIGHT = 3e9


def lqr_design(chain: MassSpringChain, dt: float, Q: ArrayLike | None = None, R: float | None = None, *,
               delay: bool = False, current_limit: float | None = None, integral: bool = False,
               integral_weight: float | None = None, integral_limit: float | None = None) -> StateFeedbackDesign:
    """Discrete LQR state feedback on the full state, with the reference gain for the last mass.

    Parameters
    ----------
    chain : MassSpringChain
        The nominal set-up.
    dt : float
        Sample time, s.
    Q : array_like, shape (2N+2, 2N+2), optional
        State weight on ``[x_a, v_a, x_1, v_1, ...]`` (default: positions in 1/mm², velocities
        in 1/(0.1 m/s)², the last mass's position ten times more).
    R : float, optional
        Current weight, 1/A² (default 1000: on the paper's chain, closed-loop poles at
        60-90 rad/s with a modulus margin of about 0.7 through its ARSO).
    delay : bool, optional
        Include the one-sample computation delay in the design model.
    current_limit : float, optional
        Saturation of the command, A.
    integral : bool, optional
        Add integral action on the last mass's position error: the design model gets the
        state ``z[k+1] = z[k] + dt (r[k] − x_N[k])`` and the law the term ``+K_i z``.
    integral_weight : float, optional
        LQR weight on ``z``, 1/(m s)² (default :data:`INTEGRAL_WEIGHT`); only with ``integral``.
    integral_limit : float, optional
        Clamp of the integral term ``|K_i z|`` in the runtime, A; only with ``integral``.

    Returns
    -------
    StateFeedbackDesign

    Raises
    ------
    ValueError
        If a weight, a limit or the sample time is invalid, or the Riccati equation has no
        stabilising solution.

    Examples
    --------
    >>> import numpy as np, arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> fb = lqr_design(chain, 1e-3)
    >>> bool(np.max(np.abs(fb.poles)) < 1.0), fb.K.shape
    (True, (8,))
    >>> pi = lqr_design(chain, 1e-3, delay=True, integral=True)
    >>> bool(pi.K_i > 0), pi.poles.size
    (True, 10)
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive sample time in s, got {dt}")
    for value, what in ((current_limit, "current_limit"), (integral_limit, "integral_limit")):
        if value is not None and not (math.isfinite(value) and value > 0):
            raise ValueError(f"{what} must be a positive current in A, got {value}")
    if not integral and (integral_weight is not None or integral_limit is not None):
        raise ValueError("integral_weight and integral_limit need integral=True")
    w_z = INTEGRAL_WEIGHT if integral_weight is None else float(integral_weight)
    if integral and not (math.isfinite(w_z) and w_z > 0):
        raise ValueError(f"integral_weight must be a positive weight in 1/(m s)², got {integral_weight}")
    q, r = _weights(chain, Q, R)
    phi, gam = _plant_zoh(chain, dt)
    nx = phi.shape[0]
    a, b, _ = _design_model(phi, gam, dt, delay, integral)
    q = scipy.linalg.block_diag(q, *([0.0] if delay else []), *([w_z] if integral else []))
    try:
        p = scipy.linalg.solve_discrete_are(a, b, q, np.array([[r]]))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"the LQR Riccati equation has no stabilising solution for these Q and R ({exc})") from None
    gain = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)[0]
    a_cl = a - np.outer(b[:, 0], gain)
    # N with z held at 0: drop the integral's row and column.
    m = a.shape[0] - int(integral)
    c_last = np.zeros(m)
    c_last[nx - 2] = 1.0
    dc = float(c_last @ np.linalg.solve(np.eye(m) - a_cl[:m, :m], b[:m, 0]))
    if not (math.isfinite(dc) and abs(dc) > 0):
        raise ValueError("the closed loop has no DC gain to the last mass; no reference gain exists")
    names = chain.full_state_names()
    return StateFeedbackDesign(gain[:nx].copy(), float(gain[nx]) if delay else 0.0, 1.0 / dc, float(dt), bool(delay),
                               current_limit, np.linalg.eigvals(a_cl).astype(np.complex128), tuple(names),
                               float(-gain[-1]) if integral else 0.0, integral_limit)


# ---------------------------------------------------------------- the estimator as full-state rows


@dataclass(frozen=True)
class _FullEstimate:
    """The estimator as ``z⁺ = A z + B [x_a, i]``, ``x̂ = C z + D [x_a, i]`` with ``x̂`` the full state."""

    A: FloatArray
    B: FloatArray
    C: FloatArray
    D: FloatArray


def _full_estimate(design: Any, chain: MassSpringChain) -> _FullEstimate:
    system = estimator_system(design)
    cfg = RuntimeConfig.from_design(design)
    nz = system.A.shape[0]
    rows = {name.removesuffix("_hat"): np.concatenate([system.C[j], system.D[j]]) for j, name in enumerate(system.output_names or ())}
    encoder = np.zeros(nz + 2)
    encoder[nz] = 1.0
    rows.setdefault("x_a", encoder)
    if "v_a" not in rows and cfg.dob is not None:
        phi_d, gam_d, lc, _, gamma = dob_matrices(cfg)
        order = phi_d.shape[0]
        # DOB velocity output over [z, x_a, i] (state s at z[:order], i_prev at z[order]).
        s_prior = np.zeros((order, nz + 2))
        s_prior[:, :order] = phi_d
        s_prior[:, order] += gam_d
        e = encoder - s_prior[0]
        rows["v_a"] = s_prior[1] + (lc[1] + (gamma if order == 2 else 0.0)) * e
    names = chain.full_state_names()
    missing = [n for n in names if n not in rows]
    if missing:
        raise ValueError(f"design must estimate the full state {names}; it gives no estimate of {missing}")
    full = np.vstack([rows[n] for n in names])
    return _FullEstimate(system.A, system.B, full[:, :nz], full[:, nz:])


# ---------------------------------------------------------------- the true closed loop


@dataclass(frozen=True, repr=False)
class ClosedLoop:
    """Plant, estimator and controller as one discrete system driven by the reference.

    Parameters
    ----------
    A : ndarray
        Closed-loop matrix over ``[x (plant), z_est (estimator), p (pending command, delay
        only), z (integral of the last mass's estimated position error, integral action only)]``.
    B : ndarray, shape (n,)
        Input column of the reference ``r``, m.
    poles : ndarray of complex
        Eigenvalues of ``A`` (z-plane): the true closed-loop poles.
    design_poles : ndarray of complex
        What separation would predict: the state-feedback poles and the estimator's.
    spectral_radius : float
        Largest pole magnitude; the loop is stable when below 1.
    modulus_margin : float
        Smallest distance of the loop gain (broken at the plant's current input) from
        −1 over frequency; ``1/modulus_margin`` is the peak sensitivity.
    gain_margin_db : float
        Gain margin at the plant input, dB: the −180° crossing nearest 0 dB (negative when
        the loop goes unstable as its gain falls by that much; ``inf`` if none).
    phase_margin_deg : float
        Phase margin at the plant input, degrees (``inf`` if the gain never crosses 1).
    """

    A: FloatArray
    B: FloatArray
    poles: ComplexArray
    design_poles: ComplexArray
    spectral_radius: float
    modulus_margin: float
    gain_margin_db: float
    phase_margin_deg: float

    def __repr__(self) -> str:
        # A is the whole loop (over a hundred lines): the repr gives its stability and margins.
        return (f"ClosedLoop({self.A.shape[0]} states, spectral radius {self.spectral_radius:.6g} "
                f"({'stable' if self.spectral_radius < 1 else 'not stable'}), modulus margin {self.modulus_margin:.3g}, "
                f"gain margin {self.gain_margin_db:.3g} dB, phase margin {self.phase_margin_deg:.3g} deg)")

    @property
    def stable(self) -> bool:
        """Whether every true closed-loop pole is inside the unit circle."""
        return self.spectral_radius < 1.0


def _controller(feedback: StateFeedbackDesign, est: _FullEstimate) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The controller from ``[x_a, r]`` to the applied current: ``Ac, Bc, Cc, Dc``.

    Its state is ``[z_est (estimator), p (pending command, delay only), z (integral only)]``.
    The estimate is ``x̂ = C z_est + D [x_a, i]`` with ``i`` the applied current.
    """
    k, ts = feedback.K, feedback.sample_time
    nz = est.A.shape[0]
    c_int = np.eye(est.C.shape[0])[feedback.integral_index] if feedback.integral else np.zeros(est.C.shape[0])
    n = nz + int(feedback.delay) + int(feedback.integral)
    ac, bc = np.zeros((n, n)), np.zeros((n, 2))
    ac[:nz, :nz] = est.A
    bc[:nz, 0] = est.B[:, 0]
    # The command computed at this sample, as a row over [controller state, x_a, r] (the
    # current applied now enters through the pending state p, or not at all without delay).
    command = np.zeros(n + 2)
    command[:nz] = -k @ est.C
    command[n] = -k @ est.D[:, 0]
    command[n + 1] = feedback.N
    error = np.zeros(n + 2)  # r − x̂_N over the same columns
    error[:nz] = -c_int @ est.C
    error[n] = -c_int @ est.D[:, 0]
    error[n + 1] = 1.0
    if feedback.integral:
        command[n - 1] = feedback.K_i
    if feedback.delay:
        command[nz] = -k @ est.D[:, 1] - feedback.k_delay
        error[nz] = -c_int @ est.D[:, 1]
        ac[:nz, nz] = est.B[:, 1]
        ac[nz], bc[nz] = command[:n], command[n:]
        cc, dc = np.eye(n)[[nz]], np.zeros((1, 2))
    else:
        if max(abs(k @ est.D[:, 1]), abs(c_int @ est.D[:, 1])) > 1e-12 * (1.0 + np.abs(k).max()):
            raise ValueError("without the computation delay the estimate at sample k must not depend on the current of "
                             "sample k (it does here, through a first-order hold); use delay=True")
        cc, dc = command[:n].reshape(1, -1), command[n:].reshape(1, -1)
        ac[:nz] += np.outer(est.B[:, 1], cc[0])
        bc[:nz] += np.outer(est.B[:, 1], dc[0])
    if feedback.integral:
        ac[n - 1] = ts * error[:n]
        ac[n - 1, n - 1] += 1.0
        bc[n - 1] = ts * error[n:]
    return ac, bc, cc, dc


def _margins(phi: FloatArray, gam: FloatArray, ac: FloatArray, bc: FloatArray, cc: FloatArray, dc: FloatArray,
             dt: float) -> tuple[float, float, float]:
    """Modulus, gain and phase margins of ``L = −C(z) P(z)`` broken at the plant input."""
    w = np.pi / dt * np.logspace(-5, 0, 4000)
    z = np.exp(1j * w * dt)
    nx, nc = phi.shape[0], ac.shape[0]
    loop = np.empty(z.size, dtype=np.complex128)
    for j, zj in enumerate(z):
        plant = np.linalg.solve(zj * np.eye(nx) - phi, gam[:, 0])[0]
        ctrl = (cc @ np.linalg.solve(zj * np.eye(nc) - ac, bc[:, 0]))[0] + dc[0, 0]
        loop[j] = -ctrl * plant
    modulus = float(np.min(np.abs(1.0 + loop)))
    mag, phase = np.abs(loop), np.unwrap(np.angle(loop))
    gm = math.inf
    for j in np.flatnonzero(np.diff(np.floor((phase + np.pi) / (2 * np.pi))) != 0).tolist():
        crossing = -20 * math.log10(max(mag[j], 1e-300))
        gm = crossing if abs(crossing) < abs(gm) else gm
    pm = math.inf
    for j in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0).tolist():
        pm = min(pm, abs(math.degrees(((phase[j] + np.pi) + np.pi) % (2 * np.pi) - np.pi)))
    return modulus, gm, pm


def closed_loop(feedback: StateFeedbackDesign, design: Any, chain: MassSpringChain,
                plant: MassSpringChain | None = None) -> ClosedLoop:
    """The true closed loop of a plant, an estimator design and a state feedback.

    Parameters
    ----------
    feedback : StateFeedbackDesign
        From :func:`lqr_design`.
    design : ObserverDesign, RuntimeConfig or mapping
        The estimator (see :func:`arso.frequency.estimator_system`): its DOB, RFOB,
        observer and, for lag-compensated designs, the lag filter states are all states of
        the closed loop. Its Coulomb friction term must be zero (the loop must be linear;
        for the same reason the current limit and the anti-windup are not modelled: the
        matrix is the loop while the command stays unsaturated).
    chain : MassSpringChain
        The nominal set-up the designs were made for.
    plant : MassSpringChain, optional
        The true plant (default ``chain``): mismatch enters here.

    Returns
    -------
    ClosedLoop

    Raises
    ------
    ValueError
        If the design does not estimate the full state, the sample times differ, or the
        estimate depends on the current of its own sample without the computation delay.

    Examples
    --------
    >>> import arso
    >>> chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3)
    >>> est = arso.design_arso(chain, [-60 + 40j, -60 - 40j, -80 + 90j, -80 - 90j,
    ...                                -100 + 150j, -100 - 150j], 1e-3)
    >>> loop = closed_loop(lqr_design(chain, 1e-3, delay=True), est, chain)
    >>> loop.stable
    True
    """
    cfg = RuntimeConfig.from_design(design)
    if not math.isclose(cfg.sample_time, feedback.sample_time, rel_tol=1e-12):
        raise ValueError(f"design and feedback sample times differ: {cfg.sample_time} s and {feedback.sample_time} s")
    est = _full_estimate(design, chain)
    phi, gam = _plant_zoh(chain if plant is None else plant, feedback.sample_time)
    ac, bc, cc, dc = _controller(feedback, est)
    nx, nc = phi.shape[0], ac.shape[0]
    a = np.zeros((nx + nc, nx + nc))
    a[:nx, :nx] = phi + dc[0, 0] * np.outer(gam[:, 0], np.eye(nx)[0])
    a[:nx, nx:] = np.outer(gam[:, 0], cc[0])
    a[nx:, :nx] = np.outer(bc[:, 0], np.eye(nx)[0])
    a[nx:, nx:] = ac
    b = np.concatenate([gam[:, 0] * dc[0, 1], bc[:, 1]])
    poles = np.linalg.eigvals(a).astype(np.complex128)
    nominal_a, nominal_b, _ = _design_model(*_plant_zoh(chain, feedback.sample_time), feedback.sample_time,
                                            feedback.delay, feedback.integral)
    gain = np.concatenate([feedback.K, [feedback.k_delay] if feedback.delay else [], [-feedback.K_i] if feedback.integral else []])
    separated = np.concatenate([np.linalg.eigvals(nominal_a - np.outer(nominal_b[:, 0], gain)), np.linalg.eigvals(est.A)])
    modulus, gm, pm = _margins(phi, gam, ac, bc, cc, dc, feedback.sample_time)
    return ClosedLoop(a, b, poles, separated.astype(np.complex128), float(np.max(np.abs(poles))), modulus, gm, pm)


# ---------------------------------------------------------------- a controller for the simulator


class EstimateFeedback:
    """State feedback on an estimate, as a :class:`arso.simulate.Controller`.

    Each sample it does what the firmware step does: runs the estimator (the design's exact
    linear realisation, :func:`arso.frequency.estimator_system`) on the encoder and the
    command, and computes the command from it and the sample's reference (the wanted
    last-mass position, m). With ``source="true"`` it feeds back the simulated
    true state instead (the bound no estimator can beat).

    Parameters
    ----------
    feedback : StateFeedbackDesign
        The control law.
    design : ObserverDesign, RuntimeConfig or mapping, optional
        The estimator; required unless ``source="true"``.
    chain : MassSpringChain, optional
        The nominal set-up (required with ``design``).
    source : {"estimate", "true"}, optional
        What is fed back.
    """

    def __init__(self, feedback: StateFeedbackDesign, design: Any = None, chain: MassSpringChain | None = None, *,
                 source: str = "estimate") -> None:
        if source not in ("estimate", "true"):
            raise ValueError(f"source must be 'estimate' or 'true', got {source!r}")
        if source == "estimate" and (design is None or chain is None):
            raise ValueError("design and chain are required to feed back an estimate")
        self.feedback, self.source = feedback, source
        self._est = _full_estimate(design, chain) if chain is not None and source == "estimate" else None
        if self._est is not None and not feedback.delay and (
                np.any(np.abs(feedback.K @ self._est.D[:, 1]) > 0)
                or (feedback.integral and self._est.D[feedback.integral_index, 1] != 0)):
            raise ValueError("without the computation delay the estimate at sample k must not depend on the current of "
                             "sample k (it does here, through a first-order hold); use delay=True")
        self.reset()

    def reset(self) -> None:
        """Zero estimator state and integral, no pending command."""
        self._z = None if self._est is None else np.zeros(self._est.A.shape[0])
        self._pending = 0.0
        self._integral = 0.0

    def _estimate(self, sample: Sample, current: float) -> FloatArray:
        if self._est is None:
            return sample.true_state
        assert self._z is not None
        w = np.array([sample.encoder, current])
        x_hat = self._est.C @ self._z + self._est.D @ w
        self._z = self._est.A @ self._z + self._est.B @ w
        return x_hat

    def step(self, sample: Sample) -> float:
        """The command for this sample, A (see :class:`arso.simulate.Controller`).

        Parameters
        ----------
        sample : Sample
            What the firmware sees at this sample (the true state only with ``source="true"``).

        Returns
        -------
        float
        """
        fb = self.feedback
        if fb.delay:
            applied = self._pending
            self._pending, self._integral = fb.update(self._estimate(sample, applied), sample.reference, applied,
                                                      self._integral)
            return applied
        if self._est is None:
            command, self._integral = fb.update(sample.true_state, sample.reference, 0.0, self._integral)
            return command
        assert self._z is not None
        x_hat = self._est.C @ self._z + self._est.D[:, 0] * sample.encoder
        command, self._integral = fb.update(x_hat, sample.reference, 0.0, self._integral)
        self._z = self._est.A @ self._z + self._est.B @ np.array([sample.encoder, command])
        return command
