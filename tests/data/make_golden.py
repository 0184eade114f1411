"""Write ``tests/data/golden.json``: golden vectors of the runtime contract (docs/runtime.md).

Run from the repository root::

    .venv/bin/python tests/data/make_golden.py

The outputs come from the independent NumPy reference ``tests/reference.py``; the inputs
from an exact simulation of an actuator driving a chain of lumped masses (Table I of the
paper for the masses and the actuator; the springs, dampers and actuator deviations are
assumptions, see ``CHAIN`` below). ``tests/test_reference.py`` regenerates the file in
memory and fails if the checked-in copy is stale.

Format
------
A JSON object::

    {
      "generator": "tests/data/make_golden.py",
      "format_version": 1,
      "environment": {"numpy": "...", "scipy": "..."},      # informative only
      "conventions": {...},                                   # short reminders, text
      "cases": [
        {"name": str, "kind": "dob" | "rfob" | "observer" | "estimator",
         "description": str,
         "params": {...}, "inputs": {...}, "outputs": {...}},
        ...
      ]
    }

Numbers are IEEE doubles written with Python's ``repr`` (shortest string that reads back
to the same double, i.e. full precision). Matrices are nested lists, row-major
(``m[i][j]`` is row ``i``). A scalar signal is a flat list with one entry per sample; a
vector signal is a list of samples, each a list (``u[k][j]``). Times: sample ``k`` is at
``t_k = k Ts``; ``x_a[k]`` is read at ``t_k`` and ``i_a[k]`` is commanded at ``t_k`` and held
until ``t_{k+1}``.

``kind = "dob"``
    params: ``mass, force_constant, bandwidth, sample_time, order`` (the keyword arguments
    of ``reference.run_dob``), plus ``derived`` (informative: ``pole``, ``phi``,
    ``gamma_input``, ``filter_gain``, ``predictor_gain``, ``beta``, ``gamma``).
    inputs: ``x_a``, ``i_a``. outputs: ``v_a``, ``d`` (v_hat[k], d_hat[k]).
``kind = "rfob"``
    params: ``delta_mass, delta_force_constant, viscous, coulomb, smoothing_velocity,
    bandwidth, sample_time`` plus ``derived`` (``a``, ``G``).
    inputs: ``d``, ``v`` (the DOB outputs), ``i_a`` and ``i_prev`` (``i_prev[k] =
    i_a[k-1]``, ``i_prev[0] = 0``; the block is specified to keep ``i_prev`` itself, so a
    runtime fed ``i_a`` must reproduce the same output as one fed ``i_prev``).
    outputs: ``f_reac`` (f_hat[k]).
``kind = "observer"``
    params: ``phi`` (nx x nx), ``gamma0``, ``gamma1`` (nx x nu), ``c`` (ny x nx), ``d``
    (ny x nu), ``k`` (nx x ny), ``form`` ("predictor" | "current"), ``x0`` (nx), ``nx``,
    ``nu``, ``ny``, ``hold`` ("zoh" | "foh"), ``design`` (text) and ``spectral_radius`` of the
    error matrix (``phi - k c`` for predictor, ``phi - phi k c`` for current).
    inputs: ``u`` (n x nu), ``y`` (n x ny). outputs: ``x_hat`` (n x nx).
``kind = "estimator"``
    params: ``dob`` (as kind dob), ``rfob`` (as kind rfob), ``observer`` (as kind observer,
    ``nu = 3``, ``u[k] = [x_a[k], v_hat_a[k], i_a[k]]``, ``y[k] = f_hat[k]``).
    inputs: ``x_a``, ``i_a``. outputs: ``x_hat`` (n x nx), ``v_a``, ``d``, ``f_reac``.

Every case also carries ``params["model"]``: the physical parameters used to build its
inputs and matrices, so a reader can rebuild them.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
import scipy
import scipy.linalg
import scipy.signal
from numpy.typing import NDArray

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import reference as ref  # noqa: E402

FloatArray = NDArray[np.float64]
OUTPUT = HERE / "golden.json"

# --------------------------------------------------------------------------------------
# physical set-up
# --------------------------------------------------------------------------------------

TS = 1e-3  # s, Table I
G_DOB = 628.0  # rad/s, Table I
G_RFOB = 628.0  # rad/s, Table I
M_N = 0.059  # kg, nominal actuator mass, Table I
KF_N = 6.43  # N/A, nominal force constant, Table I

# ASSUMPTIONS (the paper gives neither the springs/dampers nor the actuator deviations):
# springs k0 (actuator-m1), k1 (m1-m2), k2 (m2-m3), k3 (m3-ground), dampers likewise.
# The far end is tied to ground so that the full 8-state system is observable from the
# reaction force (a free chain hides its rigid-body translation from f_reac).
CHAIN: dict[str, Any] = {
    "masses": [0.019, 0.019, 0.019],  # kg, Table I
    "springs": [300.0, 250.0, 350.0, 200.0],  # N/m, assumption
    "dampers": [0.1, 0.05, 0.15, 0.08],  # N s/m, assumption
}
# true actuator (assumption): m_a = m_n + dm, k_f = k_fn + dkf, viscous friction b.
DM_TRUE = 0.004  # kg, assumption
DKF_TRUE = -0.12  # N/A, assumption
ACTUATOR_TRUE: dict[str, float] = {
    "mass": M_N + DM_TRUE,
    "force_constant": KF_N + DKF_TRUE,
    "viscous": 0.08,  # N s/m, assumption
}
ENCODER_RESOLUTION = 1e-6  # m
CURRENT_NOISE = 5e-4  # A, standard deviation of the measured current
FORCE_NOISE = 2e-3  # N, standard deviation added to f_reac for the observer cases
SEED = 20100707


# --------------------------------------------------------------------------------------
# models
# --------------------------------------------------------------------------------------


def chain_model(
    actuator_mass: float,
    force_constant: float,
    viscous: float,
    masses: list[float],
    springs: list[float],
    dampers: list[float],
) -> dict[str, FloatArray]:
    """Continuous models of actuator + chain.

    Full system: state ``[x_a, v_a, x_1, v_1, ...]``, input ``i_a``. Plant side: state
    ``[x_1, v_1, ...]``, inputs ``[x_a, v_a, i_a]`` (the ``i_a`` column is zero), output
    ``f_reac = k0 (x_a - x_1) + c0 (v_a - v_1) = C_f x + D_f u``.

    ``springs``/``dampers`` have one more entry than ``masses``: the last one ties the far
    end to ground (0 leaves it free).
    """
    n = len(masses)
    assert len(springs) == len(dampers) == n + 1
    nf = 2 * n + 2
    a = np.zeros((nf, nf))
    mass_all = [actuator_mass, *masses]
    # bodies 0..n (0 = actuator); link j joins body j and body j+1 (body n+1 = ground)
    for j in range(n + 1):
        kj, cj = springs[j], dampers[j]
        left = j
        right = j + 1 if j + 1 <= n else None
        for body, sign in ((left, 1.0), (right, -1.0)):
            if body is None:
                continue
            row = 2 * body + 1
            mb = mass_all[body]
            # force on `left` is -(kj (x_l - x_r) + cj (v_l - v_r)), on `right` the opposite
            a[row, 2 * left] += -sign * kj / mb
            a[row, 2 * left + 1] += -sign * cj / mb
            if right is not None:
                a[row, 2 * right] += sign * kj / mb
                a[row, 2 * right + 1] += sign * cj / mb
    for body in range(n + 1):
        a[2 * body, 2 * body + 1] = 1.0
    a[1, 1] -= viscous / actuator_mass
    b = np.zeros((nf, 1))
    b[1, 0] = force_constant / actuator_mass
    c_full = np.zeros((1, nf))
    c_full[0, :4] = [springs[0], dampers[0], -springs[0], -dampers[0]]

    a_p = a[2:, 2:].copy()
    b_p = np.zeros((2 * n, 3))
    b_p[:, :2] = a[2:, :2]
    c_p = c_full[:, 2:].copy()
    d_p = np.zeros((1, 3))
    d_p[0, :2] = c_full[0, :2]
    return {"a": a, "b": b, "c": c_full, "a_p": a_p, "b_p": b_p, "c_p": c_p, "d_p": d_p}


def zoh(a: FloatArray, b: FloatArray, ts: float) -> tuple[FloatArray, FloatArray]:
    """Zero-order hold: ``expm([[A, B], [0, 0]] Ts) = [[Phi, Gamma], [0, I]]``."""
    n, m = b.shape
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = scipy.linalg.expm(aug * ts)
    return e[:n, :n], e[:n, n:]


def foh(a: FloatArray, b: FloatArray, ts: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Triangle (first-order) hold ``x[k+1] = Phi x[k] + G0 u[k] + G1 u[k+1]``.

    Derivation: with ``u(t_k + tau) = u[k] + (tau/Ts)(u[k+1] - u[k])`` on ``0 <= tau <= Ts``,

        x[k+1] = Phi x[k] + int_0^Ts e^{A (Ts - tau)} B (u[k] + tau/Ts (u[k+1] - u[k])) dtau
               = Phi x[k] + (Gz - Lam) u[k] + Lam u[k+1],

    ``Gz = int_0^Ts e^{A s} ds B`` (the ZOH input matrix) and
    ``Lam = int_0^Ts e^{A (Ts - tau)} B tau/Ts dtau``. Both come out of one exponential of
    the augmented generator of ``x' = A x + B u``, ``u' = w / Ts``, ``w' = 0``::

        expm([[A, B, 0], [0, 0, I/Ts], [0, 0, 0]] Ts) = [[Phi, Gz, Lam], [0, I, I], [0, 0, I]]

    (started from ``u(0) = u[k]``, ``w = u[k+1] - u[k]``), so ``G0 = Gz - Lam``,
    ``G1 = Lam``.
    """
    n, m = b.shape
    aug = np.zeros((n + 2 * m, n + 2 * m))
    aug[:n, :n] = a
    aug[:n, n : n + m] = b
    aug[n : n + m, n + m :] = np.eye(m) / ts
    e = scipy.linalg.expm(aug * ts)
    phi = e[:n, :n]
    gz = e[:n, n : n + m]
    lam = e[:n, n + m :]
    return phi, gz - lam, lam


def simulate(
    a: FloatArray, b: FloatArray, z0: FloatArray, u: FloatArray, ts: float
) -> FloatArray:
    """Exact sampled response with each ``u[k]`` held over ``[t_k, t_{k+1})``.

    Returns the state at ``t_0 ... t_{n-1}`` (shape (n, nx)).
    """
    phi, gam = zoh(a, b, ts)
    n = u.shape[0]
    z = np.zeros((n, a.shape[0]))
    z[0] = z0
    for k in range(n - 1):
        z[k + 1] = phi @ z[k] + gam @ u[k]
    return z


def current_profile(n: int, ts: float) -> FloatArray:
    """Commanded current: a few sines through the chain's first resonances plus a step."""
    t = np.arange(n) * ts
    return (
        0.04 * np.sin(2 * np.pi * 3.0 * t)
        + 0.03 * np.sin(2 * np.pi * 11.0 * t + 0.3)
        + 0.02 * np.sin(2 * np.pi * 23.0 * t + 1.1)
        + 0.05 * (t >= 0.3 * n * ts)
    )


def quantise(x: FloatArray, resolution: float) -> FloatArray:
    """Encoder quantisation to the nearest count."""
    return np.round(x / resolution) * resolution


def run_plant(
    n: int, chain: dict[str, Any], z0_scale: float, rng: np.random.Generator
) -> dict[str, Any]:
    """Simulate the true actuator + chain and produce the measured signals."""
    model = chain_model(
        ACTUATOR_TRUE["mass"],
        ACTUATOR_TRUE["force_constant"],
        ACTUATOR_TRUE["viscous"],
        chain["masses"],
        chain["springs"],
        chain["dampers"],
    )
    nf = model["a"].shape[0]
    # displaced, slowly moving initial state so that u[0] != 0 (exercises first-sample rules)
    z0 = z0_scale * np.array([3e-4, 2e-3, 2e-4, 1e-3, 1e-4, -1e-3, 0.5e-4, 0.0])[:nf]
    i_cmd = current_profile(n, TS)
    z = simulate(model["a"], model["b"], z0, i_cmd[:, None], TS)
    f_reac = (model["c"] @ z.T).ravel()
    return {
        "z": z,
        "f_reac": f_reac,
        "i_cmd": i_cmd,
        "x_a": quantise(z[:, 0], ENCODER_RESOLUTION),
        "i_meas": i_cmd + CURRENT_NOISE * rng.standard_normal(n),
        "model": model,
    }


# --------------------------------------------------------------------------------------
# observer designs
# --------------------------------------------------------------------------------------


def error_matrix(phi: FloatArray, c: FloatArray, k: FloatArray, form: str) -> FloatArray:
    """``Phi - K C`` (predictor) or ``Phi - Phi K C`` (current)."""
    return phi - k @ c if form == "predictor" else phi - phi @ k @ c


def spectral_radius(m: FloatArray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(m))))


# The observer gains are the one part of a case that a solver computes, and one of them
# (the encoder baseline's DARE, its noise regularised at 1e-16) is so
# ill-conditioned that LAPACK builds on different CPUs agree on it to only ~1e-5 relative.
# The vectors downstream only need *a* gain, used consistently: the freshness test pins the
# checked-in gains (``build_golden(pinned_gains=...)``) and checks everything computed from
# them to 1e-10, and checks the freshly designed gains (``DESIGNED_GAINS``) apart, to a
# tolerance a changed design recipe would still break.
DESIGNED_GAINS: dict[str, FloatArray] = {}
_PINNED_GAINS: dict[str, FloatArray] = {}


def designed_gain(case_name: str, k: FloatArray) -> FloatArray:
    """Record the freshly designed gain of a case; return the pinned one when there is one."""
    DESIGNED_GAINS[case_name] = k
    return _PINNED_GAINS.get(case_name, k)


def design_place(phi: FloatArray, c: FloatArray, a_cont: FloatArray, form: str) -> FloatArray:
    """Pole placement: each continuous mode ``w_n`` moved to damping 0.6 at ``1.3 w_n``.

    The discrete poles are ``exp(lambda Ts)``; for the current form the filter gain is
    ``Phi^{-1} L``.
    """
    lam = np.linalg.eigvals(a_cont)
    lam = lam[np.imag(lam) >= 0]
    poles: list[complex] = []
    zeta = 0.6
    for li in lam:
        wn = 1.3 * max(abs(li), 30.0)
        s = complex(-zeta * wn, wn * math.sqrt(1 - zeta**2))
        poles += [s, s.conjugate()] if abs(li.imag) > 0 else [complex(-wn, 0.0)]
    zpoles = np.exp(np.array(poles) * TS)
    res = scipy.signal.place_poles(phi.T, c.T, zpoles)
    l_pred = res.gain_matrix.T
    achieved = np.sort_complex(np.linalg.eigvals(phi - l_pred @ c))
    assert np.allclose(achieved, np.sort_complex(zpoles), atol=1e-6), (achieved, zpoles)
    return l_pred if form == "predictor" else np.linalg.solve(phi, l_pred)


def design_kalman(
    phi: FloatArray, c: FloatArray, q: FloatArray, r: FloatArray, form: str
) -> FloatArray:
    """Steady-state Kalman gain from the DARE; predictor ``Phi P C' S^-1``, filter ``P C' S^-1``."""
    p = scipy.linalg.solve_discrete_are(phi.T, c.T, q, r)
    s = c @ p @ c.T + r
    kf = np.linalg.solve(s.T, (p @ c.T).T).T
    return phi @ kf if form == "predictor" else kf


PLACE_TEXT = "place_poles: each continuous mode to zeta 0.6 at 1.3 w_n, z = exp(s Ts)"
KALMAN_TEXT = "steady-state Kalman gain (solve_discrete_are), noise through the inputs"


def error_pct(est: FloatArray, truth: FloatArray) -> list[float]:
    """Diagnostics only (not written): rms error / peak-to-peak per state, second half, %."""
    h = est.shape[0] // 2
    rms = np.sqrt(np.mean((est[h:] - truth[h:]) ** 2, axis=0))
    return [round(float(x), 2) for x in 100 * rms / np.ptp(truth[h:], axis=0)]


def check_design(phi: FloatArray, c: FloatArray, k: FloatArray, form: str) -> float:
    rho = spectral_radius(error_matrix(phi, c, k, form))
    assert rho < 1.0, rho
    return rho


# --------------------------------------------------------------------------------------
# JSON helpers
# --------------------------------------------------------------------------------------


def tolist(x: Any) -> Any:
    """numpy -> plain Python (floats stay doubles), with a finiteness check."""
    if isinstance(x, dict):
        return {k: tolist(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [tolist(v) for v in x]
    if isinstance(x, np.ndarray):
        assert np.all(np.isfinite(x))
        return tolist(x.tolist())
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        assert math.isfinite(float(x))
        return float(x)
    return x


def dumps(obj: Any, indent: int = 0) -> str:
    """JSON text: objects one key a line, a list of scalars on one line, a matrix/vector
    signal one row a line. Floats via ``repr`` (exact round trip)."""
    pad = " " * indent
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [
            f'{pad}  {json.dumps(k)}: {dumps(v, indent + 2).lstrip()}' for k, v in obj.items()
        ]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list):
        if obj and all(isinstance(v, list) for v in obj):
            rows = [pad + "  " + dumps(v, 0) for v in obj]
            return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
        if all(not isinstance(v, (list, dict)) for v in obj):
            return "[" + ",".join(dumps(v) for v in obj) + "]"
        rows = [pad + "  " + dumps(v, indent + 2) for v in obj]
        return "[\n" + ",\n".join(rows) + "\n" + pad + "]"
    if isinstance(obj, float):
        assert math.isfinite(obj)
        return repr(obj)
    return json.dumps(obj)


# --------------------------------------------------------------------------------------
# cases
# --------------------------------------------------------------------------------------


def dob_params(order: int) -> dict[str, Any]:
    return {
        "mass": M_N,
        "force_constant": KF_N,
        "bandwidth": G_DOB,
        "sample_time": TS,
        "order": order,
    }


def dob_derived(p: dict[str, Any]) -> dict[str, Any]:
    g = ref.dob_gains(**p)
    out: dict[str, Any] = {
        "pole": g.pole,
        "phi": g.phi,
        "gamma_input": g.gamma_input,
        "filter_gain": g.filter_gain,
        "predictor_gain": g.predictor_gain,
    }
    if g.order == 2:
        out["beta"] = g.beta
        out["gamma"] = g.gamma
    return out


def rfob_derived(p: dict[str, Any]) -> dict[str, Any]:
    a, g = ref.rfob_coefficients(p["bandwidth"], p["sample_time"])
    return {"a": a, "G": g}


def plant_info(chain: dict[str, Any]) -> dict[str, Any]:
    return {
        "sample_time": TS,
        "actuator_true": ACTUATOR_TRUE,
        "chain": chain,
        "encoder_resolution": ENCODER_RESOLUTION,
        "current_noise_std": CURRENT_NOISE,
        "current_profile": "0.04 sin(2 pi 3 t) + 0.03 sin(2 pi 11 t + 0.3) "
        "+ 0.02 sin(2 pi 23 t + 1.1) + 0.05 step(t >= 0.3 n Ts)  [A]",
        "seed": SEED,
    }


def observer_matrices(
    model: dict[str, FloatArray], view: str, hold: str
) -> dict[str, FloatArray]:
    """Discrete ``Phi, Gamma0, Gamma1, C, D`` with ``nu = 3`` inputs ``[x_a, v_a, i_a]``."""
    if view == "plant":
        a, b, c, d = model["a_p"], model["b_p"], model["c_p"], model["d_p"]
        if hold == "zoh":
            phi, g0 = zoh(a, b, TS)
            g1 = np.zeros_like(g0)
        else:
            phi, g0, g1 = foh(a, b, TS)
        return {"phi": phi, "gamma0": g0, "gamma1": g1, "c": c, "d": d, "a_cont": a}
    assert view == "full" and hold == "zoh"
    a = model["a"]
    phi, gi = zoh(a, model["b"], TS)
    g0 = np.zeros((a.shape[0], 3))
    g0[:, 2] = gi[:, 0]
    return {
        "phi": phi,
        "gamma0": g0,
        "gamma1": np.zeros_like(g0),
        "c": model["c"],
        "d": np.zeros((1, 3)),
        "a_cont": a,
    }


def kalman_noise(mats: dict[str, FloatArray], view: str) -> tuple[FloatArray, FloatArray]:
    """Process noise through the inputs, small white floor; force noise as measurement."""
    phi, g0, g1 = mats["phi"], mats["gamma0"], mats["gamma1"]
    gsum = g0 + g1
    if view == "plant":
        w = np.diag([(2e-5) ** 2, (2e-3) ** 2, 0.0])
    else:
        w = np.diag([0.0, 0.0, (5e-3) ** 2])
    q = gsum @ w @ gsum.T + 1e-16 * np.eye(phi.shape[0])
    r = np.array([[(5e-3) ** 2]])
    return q, r


def observer_case(
    name: str,
    view: str,
    hold: str,
    form: str,
    design: str,
    n: int,
    chain: dict[str, Any],
    rng: np.random.Generator,
    x0_nonzero: bool,
) -> dict[str, Any]:
    plant = run_plant(n, chain, 1.0, rng)
    model = plant["model"]
    mats = observer_matrices(model, view, hold)
    phi, c = mats["phi"], mats["c"]
    if design == "place":
        k = design_place(phi, c, mats["a_cont"], form)
        design_text = PLACE_TEXT
    else:
        q, r = kalman_noise(mats, view)
        k = design_kalman(phi, c, q, r, form)
        design_text = KALMAN_TEXT
    k = designed_gain(name, k)
    rho = check_design(phi, c, k, form)
    z = plant["z"]
    # u = [x_a, v_a, i_a]: quantised encoder, true actuator velocity, measured current
    u = np.column_stack([plant["x_a"], z[:, 1], plant["i_meas"]])
    y = (plant["f_reac"] + FORCE_NOISE * rng.standard_normal(n))[:, None]
    nx = phi.shape[0]
    x0 = np.zeros(nx)
    if x0_nonzero:
        x0 = 0.5 * (z[0, 2:] if view == "plant" else z[0])
    params: dict[str, Any] = {
        "phi": phi,
        "gamma0": mats["gamma0"],
        "gamma1": mats["gamma1"],
        "c": c,
        "d": mats["d"],
        "k": k,
        "form": form,
        "x0": x0,
    }
    x_hat = ref.run_observer(u, y, **params)
    truth = z[:, 2:] if view == "plant" else z
    return {
        "name": name,
        "kind": "observer",
        "description": f"{view}-side model of actuator + {len(chain['masses'])}-mass chain, "
        f"{hold.upper()}, {form} form; u = [quantised x_a, true v_a, measured i_a], "
        "y = true f_reac + noise",
        "params": {
            **params,
            "nx": nx,
            "nu": 3,
            "ny": 1,
            "hold": hold,
            "design": design_text,
            "spectral_radius": rho,
            "model": {**plant_info(chain), "view": view, "force_noise_std": FORCE_NOISE},
        },
        "inputs": {"u": u, "y": y},
        "outputs": {"x_hat": x_hat},
        "_error_pct": error_pct(x_hat, truth),
    }


BASELINE_NAME = "observer_baseline_encoder_nx8_nu1_current_zoh"


def baseline_case(n: int, rng: np.random.Generator) -> dict[str, Any]:
    """Encoder-output baseline: full 8-state system, u = [i_a], y = x_a, current form."""
    plant = run_plant(n, CHAIN, 1.0, rng)
    model = plant["model"]
    phi, gi = zoh(model["a"], model["b"], TS)
    c = np.zeros((1, phi.shape[0]))
    c[0, 0] = 1.0
    q = gi @ gi.T * (2e-3) ** 2 + 1e-16 * np.eye(phi.shape[0])
    r = np.array([[ENCODER_RESOLUTION**2 / 12.0]])
    form = "current"
    k = designed_gain(BASELINE_NAME, design_kalman(phi, c, q, r, form))
    rho = check_design(phi, c, k, form)
    params: dict[str, Any] = {
        "phi": phi,
        "gamma0": gi,
        "gamma1": np.zeros_like(gi),
        "c": c,
        "d": np.zeros((1, 1)),
        "k": k,
        "form": form,
        "x0": np.zeros(phi.shape[0]),
    }
    u = plant["i_meas"][:, None]
    y = plant["x_a"][:, None]
    x_hat = ref.run_observer(u, y, **params)
    z = plant["z"]
    return {
        "name": BASELINE_NAME,
        "kind": "observer",
        "description": "encoder-output baseline: full system, u = [i_a], y = x_a (quantised), "
        "steady-state Kalman filter, current form",
        "params": {
            **params,
            "nx": 8,
            "nu": 1,
            "ny": 1,
            "hold": "zoh",
            "design": "steady-state Kalman gain (solve_discrete_are), R = q^2/12",
            "spectral_radius": rho,
            "model": {**plant_info(CHAIN), "view": "full"},
        },
        "inputs": {"u": u, "y": y},
        "outputs": {"x_hat": x_hat},
        "_error_pct": error_pct(x_hat, z),
    }


def build_cases() -> list[dict[str, Any]]:
    """All golden cases, deterministic (one seeded generator, fixed order)."""
    rng = np.random.default_rng(SEED)
    cases: list[dict[str, Any]] = []
    chain1 = {"masses": [0.019], "springs": [300.0, 250.0], "dampers": [0.1, 0.05]}

    # a. DOB alone --------------------------------------------------------------------
    n_dob = 1500
    plant = run_plant(n_dob, CHAIN, 1.0, rng)
    dob_out: dict[int, tuple[FloatArray, FloatArray]] = {}
    for order in (2, 3):
        p = dob_params(order)
        v, d = ref.run_dob(plant["x_a"], plant["i_meas"], **p)
        dob_out[order] = (v, d)
        cases.append(
            {
                "name": f"dob_order{order}",
                "kind": "dob",
                "description": f"order-{order} DOB on the quantised encoder and measured "
                "current of the simulated actuator + 3-mass chain",
                "params": {**p, "derived": dob_derived(p), "model": plant_info(CHAIN)},
                "inputs": {"x_a": plant["x_a"], "i_a": plant["i_meas"]},
                "outputs": {"v_a": v, "d": d},
            }
        )

    # b. RFOB alone -------------------------------------------------------------------
    v2, d2 = dob_out[2]
    i_prev = ref.previous_current(plant["i_meas"])
    for name, eps in (("rfob_smooth_coulomb", 5e-3), ("rfob_sign_coulomb", 0.0)):
        p = {
            "delta_mass": DM_TRUE,
            "delta_force_constant": DKF_TRUE,
            "viscous": ACTUATOR_TRUE["viscous"],
            # the simulated truth has no Coulomb friction (it would not be linear); the
            # value here only exercises the formula
            "coulomb": 0.015,
            "smoothing_velocity": eps,
            "bandwidth": G_RFOB,
            "sample_time": TS,
        }
        f = ref.run_rfob(d2, v2, i_prev, **p)
        cases.append(
            {
                "name": name,
                "kind": "rfob",
                "description": "RFOB on the outputs of case dob_order2, non-zero dm, dkf, "
                f"viscous and Coulomb friction, v_eps = {eps}",
                "params": {**p, "derived": rfob_derived(p), "model": plant_info(CHAIN)},
                "inputs": {"d": d2, "v": v2, "i_a": plant["i_meas"], "i_prev": i_prev},
                "outputs": {"f_reac": f},
            }
        )

    # c. generic linear observer ------------------------------------------------------
    n_obs = 600
    cases.append(observer_case("observer_plant_nx2_predictor_foh", "plant", "foh",
                               "predictor", "place", n_obs, chain1, rng, True))
    cases.append(observer_case("observer_plant_nx2_current_zoh", "plant", "zoh",
                               "current", "kalman", n_obs, chain1, rng, False))
    for hold in ("zoh", "foh"):
        for form, design in (("predictor", "place"), ("current", "kalman")):
            cases.append(observer_case(f"observer_plant_nx6_{form}_{hold}", "plant", hold,
                                       form, design, n_obs, CHAIN, rng, hold == "foh"))
    cases.append(observer_case("observer_full_nx8_predictor_zoh", "full", "zoh",
                               "predictor", "kalman", n_obs, CHAIN, rng, True))
    cases.append(observer_case("observer_full_nx8_current_zoh", "full", "zoh",
                               "current", "place", n_obs, CHAIN, rng, False))
    cases.append(baseline_case(n_obs, rng))

    # d. full action-reaction estimator -----------------------------------------------
    n_est = 1000
    plant = run_plant(n_est, CHAIN, 1.0, rng)
    model = plant["model"]
    for name, view, hold, form, design, order in (
        ("estimator_plant_nx6_current_foh", "plant", "foh", "current", "kalman", 2),
        ("estimator_plant_nx6_predictor_zoh", "plant", "zoh", "predictor", "place", 3),
        ("estimator_full_nx8_predictor_zoh", "full", "zoh", "predictor", "kalman", 2),
    ):
        mats = observer_matrices(model, view, hold)
        phi, c = mats["phi"], mats["c"]
        if design == "place":
            k = design_place(phi, c, mats["a_cont"], form)
            design_text = PLACE_TEXT
        else:
            q, r = kalman_noise(mats, view)
            k = design_kalman(phi, c, q, r, form)
            design_text = KALMAN_TEXT
        k = designed_gain(name, k)
        rho = check_design(phi, c, k, form)
        obs: dict[str, Any] = {
            "phi": phi,
            "gamma0": mats["gamma0"],
            "gamma1": mats["gamma1"],
            "c": c,
            "d": mats["d"],
            "k": k,
            "form": form,
            "x0": np.zeros(phi.shape[0]),
        }
        dp = dob_params(order)
        rp = {
            "delta_mass": DM_TRUE,
            "delta_force_constant": DKF_TRUE,
            "viscous": ACTUATOR_TRUE["viscous"],
            "coulomb": 0.0,
            "smoothing_velocity": 0.0,
            "bandwidth": G_RFOB,
            "sample_time": TS,
        }
        out = ref.run_estimator(plant["x_a"], plant["i_meas"], dp, rp, obs)
        truth = plant["z"][:, 2:] if view == "plant" else plant["z"]
        cases.append(
            {
                "name": name,
                "kind": "estimator",
                "description": f"action-reaction estimator, {view}-side observer, "
                f"{hold.upper()}, {form} form, order-{order} DOB",
                "params": {
                    "dob": {**dp, "derived": dob_derived(dp)},
                    "rfob": {**rp, "derived": rfob_derived(rp)},
                    "observer": {
                        **obs,
                        "nx": phi.shape[0],
                        "nu": 3,
                        "ny": 1,
                        "hold": hold,
                        "design": design_text,
                        "spectral_radius": rho,
                    },
                    "model": {**plant_info(CHAIN), "view": view},
                },
                "inputs": {"x_a": plant["x_a"], "i_a": plant["i_meas"]},
                "outputs": out,
                "_error_pct": error_pct(out["x_hat"], truth),
                "_f_error_pct": error_pct(out["f_reac"][:, None], plant["f_reac"][:, None]),
            }
        )
    return cases


def build_golden(
    cases: list[dict[str, Any]] | None = None,
    pinned_gains: dict[str, FloatArray] | None = None,
) -> dict[str, Any]:
    """The whole golden document as plain Python (what is written to disk).

    ``pinned_gains`` (case name → observer gain) replaces the designed gains of those cases,
    so that everything else can be compared exactly across machines (see ``designed_gain``).
    """
    _PINNED_GAINS.clear()
    _PINNED_GAINS.update({name: np.asarray(k, dtype=float) for name, k in (pinned_gains or {}).items()})
    try:
        cases = build_cases() if cases is None else [dict(c) for c in cases]
    finally:
        _PINNED_GAINS.clear()
    for case in cases:
        for key in [k for k in case if k.startswith("_")]:
            del case[key]
    return tolist(
        {
            "generator": "tests/data/make_golden.py",
            "format_version": 1,
            "environment": {"numpy": np.__version__, "scipy": scipy.__version__},
            "conventions": {
                "contract": "docs/runtime.md",
                "timing": "x_a[k] read at t_k; i_a[k] commanded at t_k, held to t_{k+1}; "
                "blocks use i_prev = i_a[k-1], i_prev = 0 before the first sample",
                "matrices": "nested lists, row-major",
                "signals": "scalar signal: list over samples; vector signal: list over "
                "samples of lists",
            },
            "cases": cases,
        }
    )


def main() -> None:
    cases = build_cases()
    print("diagnostics against the simulated truth (not part of the golden file):")
    for case in cases:
        if "_error_pct" in case:
            extra = f", f_hat {case['_f_error_pct']}" if "_f_error_pct" in case else ""
            print(f"  {case['name']:<46s} rms error / p-p (%, 2nd half): "
                  f"{case['_error_pct']}{extra}")
    text = dumps(build_golden(cases)) + "\n"
    OUTPUT.write_text(text)
    print(f"wrote {OUTPUT} ({len(text) / 1e6:.2f} MB, {len(cases)} cases)")


if __name__ == "__main__":
    main()
