"""Property tests (hypothesis) over the public functions, with random valid and invalid inputs (issue 5).

Valid inputs must give results of the right shapes, finite and meeting the function's
promise (placed poles where requested, stable error dynamics, discretisations that agree
with scipy and map poles by ``exp(s Ts)``); invalid inputs must raise ``ValueError`` or
``TypeError`` whose message names the argument (and, for arrays, the expected shape).

Tolerances, and where they come from:

* ``REL = 1e-8``: the issue's tolerance on placed poles (relative; for a repeated pole the
  centroid of its cluster, see ``arso.place``). A *simple* pole is only as accurate as the
  eigenvalue problem of ``A - L C`` allows -- any correct gain gives the same closed loop,
  and rounding alone moves eigenvalue ``i`` by about ``eps * kappa_i * ||A - L C||``
  (``kappa_i`` its condition number) -- so a simple pole is checked to
  ``max(REL, eps * kappa_i * ||A - L C|| / |p_i|)``. Pole sets are drawn with clusters
  (repeated poles, the DOB/RFOB filter poles) at least a factor 1.3 apart -- closer clusters
  are the caveat documented in ``arso.place``, where even the centroid is not defined.
* ``DISC = 1e-9``: agreement with ``scipy.signal.cont2discrete`` (relative to the matrix
  norm), for models whose state matrix is normal with ``||A dt|| <= 2``; discrete poles of
  such models to ``1e-12`` absolute. The matched transform: DC gain to ``1e-6`` relative.
* A defective eigenvalue (the free chain's rigid-body double zero) is computed split by
  ``~sqrt(eps ||A||)``; where a sign matters, that is the allowance.
* Runtime: results that must be bit-identical (same numbers in another memory layout or
  dtype that converts exactly) are compared with ``array_equal``; against the NumPy
  reference loop below, ``1e-12`` (float64) and ``1e-4`` (float32) relative to the peak.
"""

from __future__ import annotations

import re
from typing import Any, Callable

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
import scipy.signal
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import arso
from arso.place import match_poles

EPS = float(np.finfo(np.float64).eps)
REL = 1e-8
DISC = 1e-9
FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
QUICK = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FILTER_BANDWIDTH = 628.0  # default DOB and RFOB bandwidth, rad/s


def message(exc: BaseException) -> str:
    """Exception text including notes (pyo3 names a bad argument in a note: "while processing 'mass'")."""
    return "\n".join([str(exc), *getattr(exc, "__notes__", [])])


def raises_naming(exc_types: type[BaseException] | tuple[type[BaseException], ...], pattern: str,
                  call: Callable[[], Any]) -> None:
    with pytest.raises(exc_types) as info:
        call()
    text = message(info.value)
    assert re.search(pattern, text), f"{type(info.value).__name__} {text!r} does not match {pattern!r}"


def finite(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


# ---------------------------------------------------------------------------------------
# Strategies


@st.composite
def chains(draw: st.DrawFn, max_n: int = 3) -> arso.MassSpringChain:
    """Physically sensible chains: masses 10-100 g, springs 50-2000 N/m, dampers 0-0.5 N s/m."""
    n = draw(st.integers(1, max_n))
    return arso.MassSpringChain(
        draw(finite(0.02, 0.2)), draw(finite(1.0, 10.0)),
        draw(st.lists(finite(0.01, 0.1), min_size=n, max_size=n)),
        draw(st.lists(finite(50.0, 2000.0), min_size=n, max_size=n)),
        draw(st.lists(finite(0.0, 0.5), min_size=n, max_size=n)),
        ground_stiffness=draw(st.sampled_from([0.0, 100.0])),
        ground_damping=draw(st.sampled_from([0.0, 0.1])),
    )


SAMPLE_TIMES = st.sampled_from([1e-4, 2.5e-4, 1e-3])


@st.composite
def pole_sets(draw: st.DrawFn, count: int, top: float = 1500.0) -> tuple[str, list[complex]]:
    """Stable continuous pole sets in rad/s, all of modulus <= ``top``: one repeated real
    pole, distinct real poles a factor r >= 1.3 apart, or complex pairs r apart."""
    kind = draw(st.sampled_from(["repeated", "distinct", "complex"]))
    r = draw(finite(1.3, 1.6))
    if kind == "repeated":
        return kind, [-draw(finite(50.0, top))] * count
    if kind == "distinct":
        base = draw(finite(30.0, max(30.0, top / r ** (count - 1))))
        return kind, [complex(-base * r**j) for j in range(count)]
    pairs = count // 2
    base = draw(finite(30.0, max(30.0, top / (1.2 * r ** max(pairs - 1, 0)))))
    ratio = draw(finite(0.1, 0.6))  # imaginary / real part
    out: list[complex] = []
    for j in range(pairs):
        out += [complex(-base * r**j, ratio * base * r**j), complex(-base * r**j, -ratio * base * r**j)]
    if count % 2:
        out.append(complex(-base * r**pairs))
    return kind, out


def eigenvalue_conditions(closed: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Condition number ``kappa_i = ||x_i|| ||y_i|| / |y_i^H x_i|`` of the eigenvalue of
    ``closed`` paired with each entry of ``values``."""
    w, vl, vr = scipy.linalg.eig(closed, left=True, right=True)
    kappa = np.linalg.norm(vl, axis=0) * np.linalg.norm(vr, axis=0) / np.maximum(
        np.abs(np.sum(vl.conj() * vr, axis=0)), 1e-300)
    rows, cols = scipy.optimize.linear_sum_assignment(np.abs(values[:, None] - w[None, :]))
    out = np.empty(values.size)
    out[rows] = kappa[cols]
    return out


def assert_placed(pl: arso.ObserverPlacement, closed: np.ndarray) -> None:
    """Eigenvalues of ``closed = A - L C``, computed here, near the requested poles (module
    notes): the centroid of a repeated pole to ``REL``; a simple pole to
    ``max(REL, eps kappa_i ||A - L C|| / |p_i|)``. Also the placement's own report agrees."""
    req = pl.requested
    ach = match_poles(scipy.linalg.eigvals(closed), req)
    kappa = eigenvalue_conditions(closed, ach)
    norm = float(np.linalg.norm(closed, 2))
    for lam in np.unique(req):
        same = req == lam
        err = abs(complex(np.mean(ach[same])) - lam) / abs(lam)
        if np.count_nonzero(same) > 1:
            tol = REL
        else:
            tol = max(REL, EPS * float(kappa[same][0]) * norm / abs(lam))
        assert err <= tol, f"pole {lam:.6g}: relative error {err:.3g} > {tol:.3g} (kappa {kappa[same].max():.3g})"
    assert np.all(np.isfinite(pl.gain)) and np.isfinite(pl.gain_norm)
    assert pl.cond_eigvec >= 1.0 and pl.spread >= 0.0 and pl.pole_error >= 0.0


# ---------------------------------------------------------------------------------------
# Models


@QUICK
@given(chains(max_n=4))
def test_chain_models_have_the_right_shapes_and_are_finite(chain: arso.MassSpringChain) -> None:
    n = chain.nmasses
    full = chain.full_model()
    plant = chain.plant_model()
    assert (full.nstates, full.ninputs, full.noutputs) == (2 * n + 2, 1, 2)
    assert (plant.nstates, plant.ninputs, plant.noutputs) == (2 * n, 2, 1)
    for m in (full, plant):
        for mat in (m.A, m.B, m.C, m.D):
            assert np.all(np.isfinite(mat))
    k0, c0 = chain.stiffness[0], chain.damping[0]
    np.testing.assert_array_equal(plant.D, [[k0, c0]])
    np.testing.assert_array_equal(plant.C[0, :2], [-k0, -c0])
    assert chain.mass_matrix().shape == chain.stiffness_matrix().shape == (n + 1, n + 1)
    np.testing.assert_array_equal(chain.stiffness_matrix(), chain.stiffness_matrix().T)
    # A passive mechanical system: no pole in the open right half plane. The free chain's
    # rigid-body double zero is a 2x2 Jordan block, computed split by +-sqrt(eps ||A||).
    for m in (full, plant):
        p = m.poles()
        assert np.all(p.real <= 10.0 * np.sqrt(EPS * float(np.linalg.norm(m.A, 2))))
    w_full, w_plant = chain.natural_frequencies("full"), chain.natural_frequencies("plant")
    assert w_full.shape == (n + 1,) and w_plant.shape == (n,)
    assert np.all(np.isfinite(w_full)) and np.all(w_full >= 0.0) and np.all(np.diff(w_full) >= 0.0)
    if chain.ground_stiffness == 0.0:  # free end: the rigid-body mode has zero frequency
        assert w_full[0] <= 1e-6 * w_full[-1]


BAD_NUMBERS = st.sampled_from([0.0, -1.0, -1e-9, float("nan"), float("inf"), float("-inf")])


@QUICK
@given(chains(), st.data())
def test_chain_rejects_invalid_parameters_naming_them(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    kwargs: dict[str, Any] = dict(actuator_mass=chain.actuator_mass, force_constant=chain.force_constant,
                                  masses=list(chain.masses), stiffness=list(chain.stiffness),
                                  damping=list(chain.damping), ground_stiffness=chain.ground_stiffness,
                                  ground_damping=chain.ground_damping)
    n = chain.nmasses
    what = data.draw(st.sampled_from(["scalar", "entry", "length", "type", "empty"]))
    if what == "scalar":
        name = data.draw(st.sampled_from(["actuator_mass", "force_constant", "ground_stiffness", "ground_damping"]))
        bad = data.draw(BAD_NUMBERS)
        assume(not (name.startswith("ground") and bad == 0.0))  # a free end is valid
        kwargs[name] = bad
        raises_naming(ValueError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    elif what == "entry":
        name = data.draw(st.sampled_from(["masses", "stiffness", "damping"]))
        i = data.draw(st.integers(0, n - 1))
        bad = data.draw(BAD_NUMBERS)
        # Zero is allowed for springs and dampers except the first spring.
        assume(not (bad == 0.0 and (name == "damping" or (name == "stiffness" and i > 0))))
        kwargs[name][i] = bad
        raises_naming(ValueError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    elif what == "length":
        name = data.draw(st.sampled_from(["stiffness", "damping"]))
        size = data.draw(st.sampled_from([n - 1, n + 1]))
        assume(size >= 1)
        kwargs[name] = [1.0] * size
        raises_naming(ValueError, rf"{name} must have {n} entries", lambda: arso.MassSpringChain(**kwargs))
    elif what == "type":
        name = data.draw(st.sampled_from(["actuator_mass", "masses", "stiffness"]))
        kwargs[name] = "heavy" if name == "actuator_mass" else ["heavy"] * n
        raises_naming(TypeError, re.escape(name), lambda: arso.MassSpringChain(**kwargs))
    else:
        kwargs.update(masses=[], stiffness=[], damping=[])
        raises_naming(ValueError, "masses must have at least one entry", lambda: arso.MassSpringChain(**kwargs))


# ---------------------------------------------------------------------------------------
# Discretisation


@st.composite
def stable_models(draw: st.DrawFn, siso: bool = False) -> tuple[arso.LinearModel, float]:
    """A normal, stable A (orthogonal similarity of real and 2x2 rotation blocks), random B, C, D."""
    n = draw(st.integers(1, 5))
    m, p = (1, 1) if siso else (draw(st.integers(1, 2)), draw(st.integers(1, 2)))
    seed = draw(st.integers(0, 2**32 - 1))
    dt = draw(st.sampled_from([1e-3, 5e-3, 1e-2]))
    rng = np.random.default_rng(seed)
    blocks = []
    i = 0
    while i < n:
        re_ = -rng.uniform(1.0, 100.0)
        if i + 1 < n and rng.random() < 0.5:
            im = rng.uniform(1.0, 100.0)
            blocks.append(np.array([[re_, im], [-im, re_]]))
            i += 2
        else:
            blocks.append(np.array([[re_]]))
            i += 1
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    A = q @ scipy.linalg.block_diag(*blocks) @ q.T
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) * draw(st.sampled_from([0.0, 1.0]))
    return arso.LinearModel(A, B, C, D), dt


def assert_close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    scale = max(1.0, float(np.max(np.abs(b))) if b.size else 1.0)
    assert a.shape == b.shape, f"{what}: shape {a.shape} != {b.shape}"
    assert np.max(np.abs(a - b), initial=0.0) <= DISC * scale, f"{what}: differs from scipy"


@FAST
@given(stable_models(), st.sampled_from(["zoh", "foh", "tustin", "bilinear"]))
def test_c2d_matches_scipy_and_maps_poles(model_dt: tuple[arso.LinearModel, float], method: str) -> None:
    model, dt = model_dt
    d = arso.c2d(model, dt, method)
    n, m, p = model.nstates, model.ninputs, model.noutputs
    assert d.isdiscrete and d.dt == dt
    assert (d.A.shape, d.B.shape, d.C.shape, d.D.shape) == ((n, n), (n, m), (p, n), (p, m))
    ref = scipy.signal.cont2discrete((model.A, model.B, model.C, model.D), dt,
                                     method="bilinear" if method == "tustin" else method)
    for got, want, name in zip((d.A, d.B, d.C, d.D), ref[:4], "ABCD"):
        assert_close(got, np.asarray(want), f"{method} {name}")
    s = model.poles()
    z = np.exp(s * dt) if method in ("zoh", "foh") else (1 + s * dt / 2) / (1 - s * dt / 2)
    ach = match_poles(scipy.linalg.eigvals(d.A), z)
    assert np.max(np.abs(ach - z)) <= 1e-12  # |z| < 1 and normal matrices: eigenvalues to ~n eps
    assert np.all(np.abs(ach) < 1.0)


@FAST
@given(stable_models(), finite(0.05, 0.9))
def test_c2d_tustin_prewarp_matches_the_response_at_the_warped_frequency(
        model_dt: tuple[arso.LinearModel, float], frac: float) -> None:
    model, dt = model_dt
    w = frac * np.pi / dt
    d = arso.c2d(model, dt, "tustin", prewarp=w)
    n = model.nstates
    hc = model.C @ np.linalg.solve(1j * w * np.eye(n) - model.A, model.B) + model.D
    z = np.exp(1j * w * dt)
    hd = d.C @ np.linalg.solve(z * np.eye(n) - d.A, d.B) + d.D
    scale = max(float(np.max(np.abs(hc))), 1e-300)
    assert np.max(np.abs(hd - hc)) <= 1e-8 * max(scale, float(np.linalg.norm(model.D)))


@FAST
@given(stable_models(siso=True))
def test_c2d_matched_keeps_the_dc_gain_and_the_poles(model_dt: tuple[arso.LinearModel, float]) -> None:
    model, dt = model_dt
    n = model.nstates
    h0 = (model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0]
    bound = float(np.linalg.norm(model.C) * np.linalg.norm(np.linalg.inv(model.A)) * np.linalg.norm(model.B)
                  + abs(model.D[0, 0]))
    assume(abs(h0) > 1e-6 * bound)  # a (near) zero DC gain is not matched relative to itself
    d = arso.c2d(model, dt, "matched")
    assert d.isdiscrete and d.ninputs == d.noutputs == 1 and np.all(np.isfinite(d.A))
    hd = (d.D + d.C @ np.linalg.solve(np.eye(d.nstates) - d.A, d.B))[0, 0]
    assert abs(hd - h0) <= 1e-6 * abs(h0)
    # Poles of the realisation map by z = exp(s dt); a companion form, so checked through
    # its characteristic polynomial rather than its (sensitive) eigenvalues.
    assert d.nstates == n
    want = np.poly(np.exp(model.poles() * dt)).real
    np.testing.assert_allclose(np.poly(d.A), want, rtol=0, atol=1e-9 * float(np.max(np.abs(want))))


@pytest.mark.parametrize("dt", [1e-3, 1e-4])
def test_c2d_matched_three_mass_plant_at_servo_rates(dt: float) -> None:
    """Found while writing the test above: with every pole near ``z = 1`` (fast sampling) the
    matched model, built through polynomial coefficients, loses the DC gain and the poles.
    The paper-like 3-mass plant (f_reac from x_a) at 1 kHz and 10 kHz: DC gain to 1e-6 relative
    as above, poles to 1e-9 absolute (they are simple and well separated)."""
    chain = arso.MassSpringChain(0.059, 6.43, [0.019] * 3, [300.0] * 3, [0.1] * 3, ground_stiffness=100.0)
    model = chain.plant_model().select(inputs=[0])
    h0 = (model.D - model.C @ np.linalg.solve(model.A, model.B))[0, 0]
    d = arso.c2d(model, dt, "matched")
    hd = (d.D + d.C @ np.linalg.solve(np.eye(d.nstates) - d.A, d.B))[0, 0]
    z = np.exp(model.poles() * dt)
    ach = match_poles(scipy.linalg.eigvals(d.A), z)
    assert abs(hd - h0) <= 1e-6 * abs(h0), f"DC gain {hd:.9g} vs {h0:.9g}"
    assert np.max(np.abs(ach - z)) <= 1e-9, f"poles off by {np.max(np.abs(ach - z)):.3g}"


@QUICK
@given(stable_models(), st.sampled_from(["zoh", "foh", "tustin", "matched"]),
       st.sampled_from([0.0, -1e-3, float("nan"), float("inf"), "fast"]))
def test_c2d_rejects_bad_sample_time(model_dt: tuple[arso.LinearModel, float], method: str, dt: Any) -> None:
    model, _ = model_dt
    exc = TypeError if isinstance(dt, str) else ValueError
    raises_naming(exc, r"\bdt\b", lambda: arso.c2d(model, dt, method))


@QUICK
@given(stable_models())
def test_c2d_rejects_discrete_models_and_unknown_methods(model_dt: tuple[arso.LinearModel, float]) -> None:
    model, dt = model_dt
    disc = arso.c2d(model, dt)
    raises_naming(ValueError, "continuous", lambda: arso.c2d(disc, dt))
    raises_naming(ValueError, "method must be", lambda: arso.c2d(model, dt, "euler"))
    if model.ninputs * model.noutputs > 1:
        raises_naming(ValueError, "SISO", lambda: arso.c2d(model, dt, "matched"))


# ---------------------------------------------------------------------------------------
# Observability


@QUICK
@given(chains(max_n=4))
def test_observability_of_random_chains(chain: arso.MassSpringChain) -> None:
    n = chain.nmasses
    plant = arso.observability(chain.plant_model())
    assert plant.is_observable and plant.rank == 2 * n and not plant.unobservable
    full = arso.observability(chain.full_model(outputs=("f_reac",)))
    if chain.ground_stiffness > 0.0:
        assert full.is_observable, full.summary()
    else:
        # Free end: the uniform translation does not stretch the first spring.
        assert not full.is_observable
        assert [m.name for m in full.unobservable] == ["rigid-body translation"]
        mode = full.unobservable[0]
        assert abs(mode.eigenvalue) <= 1e-6 * float(np.max(np.abs(chain.full_model().poles())))
        positions = np.abs(mode.shape[0::2])
        np.testing.assert_allclose(positions, positions[0], rtol=1e-6)
        np.testing.assert_allclose(np.abs(mode.shape[1::2]), 0.0, atol=1e-6)
        # The unobservable subspace: position and velocity of the translation, unless the
        # ground damper makes the uniform velocity decay (then only the position).
        expected_rank = 2 * n + 2 - (1 if chain.ground_damping > 0.0 else 2)
        assert full.rank == expected_rank, full.summary()


# ---------------------------------------------------------------------------------------
# Pole placement


@FAST
@given(chains(), SAMPLE_TIMES, st.booleans(), st.data())
def test_place_observer_places_random_stable_poles(chain: arso.MassSpringChain, dt: float, discrete: bool,
                                                   data: st.DataObject) -> None:
    model = chain.plant_model()
    _, poles = data.draw(pole_sets(model.nstates))
    A = arso.c2d_hold(model, dt, "foh")[0] if discrete else model.A
    req = np.exp(np.asarray(poles) * dt) if discrete else np.asarray(poles)
    pl = arso.place_observer(A, model.C, req, domain="discrete" if discrete else "continuous")
    assert pl.gain.shape == (model.nstates, 1)
    assert_placed(pl, A - pl.gain @ model.C)
    np.testing.assert_allclose(np.sort_complex(pl.requested), np.sort_complex(req.astype(complex)), rtol=1e-15)


@QUICK
@given(chains(), st.data())
def test_place_observer_rejects_invalid_pole_sets(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    model = chain.plant_model()
    n = model.nstates
    good = [-200.0 - 10.0 * j for j in range(n)]
    what = data.draw(st.sampled_from(["count", "nan", "unstable-s", "unstable-z", "conjugate", "type"]))
    if what == "count":
        count = data.draw(st.sampled_from([n - 1, n + 1, 0]))
        raises_naming(ValueError, rf"poles must have {n} entries", lambda: arso.place_observer(model.A, model.C,
                                                                                             good[:1] * count))
    elif what == "nan":
        bad = list(good)
        bad[data.draw(st.integers(0, n - 1))] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        raises_naming(ValueError, "poles must be finite", lambda: arso.place_observer(model.A, model.C, bad))
    elif what == "unstable-s":
        bad = list(good)
        bad[data.draw(st.integers(0, n - 1))] = data.draw(finite(0.0, 1e3))
        raises_naming(ValueError, r"poles must be stable: got .* with Re >= 0",
                      lambda: arso.place_observer(model.A, model.C, bad, domain="continuous"))
    elif what == "unstable-z":
        phi = arso.c2d_hold(model, 1e-3)[0]
        bad = list(np.exp(np.asarray(good) * 1e-3))
        bad[data.draw(st.integers(0, n - 1))] = data.draw(st.sampled_from([1.0, -1.0, 1.5, -2.0]))
        raises_naming(ValueError, r"poles must be stable: got .* with \|z\| >= 1",
                      lambda: arso.place_observer(phi, model.C, bad, domain="discrete"))
    elif what == "conjugate":
        bad = list(good)
        bad[0] = complex(-100.0, data.draw(finite(1.0, 100.0)))
        raises_naming(ValueError, "conjugate", lambda: arso.place_observer(model.A, model.C, bad))
    else:
        raises_naming(TypeError, "poles must be", lambda: arso.place_observer(model.A, model.C, ["fast"] * n))


@QUICK
@given(chains())
def test_place_observer_names_the_unobservable_mode(chain: arso.MassSpringChain) -> None:
    full = chain.full_model(outputs=("f_reac",))
    poles = [-300.0] * full.nstates
    if chain.ground_stiffness > 0.0:
        assert arso.place_observer(full.A, full.C, poles).pole_error <= REL
    else:
        raises_naming(ValueError, r"unobservable: the rigid-body translation",
                      lambda: arso.place_observer(full.A, full.C, poles, state_names=full.state_names))


# ---------------------------------------------------------------------------------------
# Designs: ARSO (discrete and paper form), lag-compensated, Kalman


def run_design(design: arso.ObserverDesign, dtype: str, samples: int = 40) -> None:
    """build() works and a short run on random small signals stays finite."""
    rng = np.random.default_rng(0)
    x = 1e-5 * np.cumsum(rng.standard_normal(samples))
    i = 0.3 * rng.standard_normal(samples)
    est = design.build(dtype)
    if design.dob is None:  # encoder baseline: the bare observer, y = x_a
        u = np.column_stack([x, np.zeros(samples), i])
        out = est.run(u, x.reshape(-1, 1))
        assert out.shape == (samples, design.nstates) and np.all(np.isfinite(out))
        return
    res = est.run(x, i)
    assert res["x_hat"].shape == (samples, design.nstates)
    for key in ("x_hat", "v_a", "d", "f_reac"):
        assert np.all(np.isfinite(res[key])), key
    assert np.all(res["status"] == arso.status_codes()["Accepted"])


def assert_stable_design(design: arso.ObserverDesign) -> None:
    assert np.all(np.isfinite(design.k)) and design.k.shape == (design.nstates, 1)
    rho = float(np.max(np.abs(scipy.linalg.eigvals(design.error_matrix))))
    assert rho < 1.0
    assert np.max(np.abs(design.achieved_poles)) < 1.0


@FAST
@given(chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["zoh", "foh"]),
       st.sampled_from(["s", "z"]), st.sampled_from(["float64", "float32"]), st.data())
def test_design_arso_random_chains(chain: arso.MassSpringChain, dt: float, form: str, hold: str, domain: str,
                                   dtype: str, data: st.DataObject) -> None:
    _, poles = data.draw(pole_sets(2 * chain.nmasses))
    given_poles = poles if domain == "s" else list(np.exp(np.asarray(poles) * dt))
    d = arso.design_arso(chain, given_poles, dt, form, hold, pole_domain=domain)  # type: ignore[arg-type]
    assert d.method == "arso" and d.form == form and d.nstates == 2 * chain.nmasses
    assert d.placement is not None
    assert_placed(d.placement, d.phi - d.placement.gain @ d.c)
    assert_stable_design(d)
    run_design(d, dtype)


@FAST
@given(chains(), st.data())
def test_design_paper_form_random_chains(chain: arso.MassSpringChain, data: st.DataObject) -> None:
    _, poles = data.draw(pole_sets(2 * chain.nmasses))
    d = arso.design_paper_form(chain, poles)
    assert_placed(d.placement, d.A - d.placement.gain @ d.C)
    assert np.all(d.achieved_poles.real < 0.0)
    # Paper form and state form have the same error dynamics (eq. 14).
    err = arso.paper_error_matrix(chain, d.M)
    lam = match_poles(scipy.linalg.eigvals(err), d.requested_poles)
    assert np.all(np.isfinite(lam)) and np.all(lam.real < 0.0)


@FAST
@given(chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]),
       st.booleans(), st.data())
def test_design_lag_compensated_random_chains(chain: arso.MassSpringChain, dt: float, form: str, dtype: str,
                                              augmented: bool, data: st.DataObject) -> None:
    # Plant poles at most half the filter bandwidth, so they stay a cluster apart from the
    # DOB/RFOB poles (at 628 rad/s when only the plant poles are given).
    nplant = 2 * chain.nmasses
    _, poles = data.draw(pole_sets(nplant, top=FILTER_BANDWIDTH / 2))
    if augmented:
        # All 2N + 3 poles given: the filter states get distinct poles of their own.
        poles = poles + [complex(-FILTER_BANDWIDTH * 1.4**j) for j in range(3)]
    d = arso.design_lag_compensated(chain, poles, dt, form)  # type: ignore[arg-type]
    assert d.nstates == nplant + 3 and d.method == "arso-lag-compensated"
    assert d.placement is not None
    assert_placed(d.placement, d.phi - d.placement.gain @ d.c)
    assert_stable_design(d)
    run_design(d, dtype)


@FAST
@given(chains(), SAMPLE_TIMES, st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]),
       st.sampled_from(["reaction", "reaction-lag", "encoder", "encoder-disturbance"]))
def test_kalman_designs_random_chains(chain: arso.MassSpringChain, dt: float, form: str, dtype: str,
                                      which: str) -> None:
    if which.startswith("reaction"):
        d = arso.kalman_reaction(chain, dt, form, lag=which.endswith("lag"))  # type: ignore[arg-type]
    else:
        d = arso.kalman_encoder(chain, dt, form, disturbance=which.endswith("disturbance"))  # type: ignore[arg-type]
    assert d.covariance is not None
    P = d.covariance
    assert P.shape == (d.nstates, d.nstates) and np.all(np.isfinite(P))
    np.testing.assert_allclose(P, P.T, rtol=0, atol=1e-12 * float(np.max(np.abs(P))))
    assert float(np.min(scipy.linalg.eigvalsh(P))) >= -1e-9 * float(np.max(np.abs(P)))
    assert_stable_design(d)
    run_design(d, dtype)


@QUICK
@given(chains(), SAMPLE_TIMES, st.data())
def test_designs_reject_invalid_pole_sets(chain: arso.MassSpringChain, dt: float, data: st.DataObject) -> None:
    n = 2 * chain.nmasses
    good = [-200.0 * 1.3**j for j in range(n)]
    fn = data.draw(st.sampled_from(["arso", "lag", "paper"]))
    what = data.draw(st.sampled_from(["count", "nan", "unstable-s", "unstable-z"]))
    if fn == "paper" and what == "unstable-z":
        what = "unstable-s"  # the paper form takes continuous poles only

    def call(poles: Any, domain: str = "s") -> Callable[[], Any]:
        if fn == "arso":
            return lambda: arso.design_arso(chain, poles, dt, pole_domain=domain)
        if fn == "lag":
            return lambda: arso.design_lag_compensated(chain, poles, dt, pole_domain=domain)
        return lambda: arso.design_paper_form(chain, poles)

    j = data.draw(st.integers(0, n - 1))
    if what == "count":
        wrong = data.draw(st.sampled_from([n - 1, n + 1]))
        raises_naming(ValueError, r"poles must have", call(good[:1] * wrong))
    elif what == "nan":
        bad = list(good)
        bad[j] = data.draw(st.sampled_from([np.nan, np.inf, -np.inf, complex(np.nan, 1.0)]))
        raises_naming(ValueError, r"poles must be finite", call(bad))
    elif what == "unstable-s":
        bad = list(good)
        bad[j] = data.draw(st.sampled_from([0.0, 1e-6, 50.0, 0.0 + 0.0j]))
        raises_naming(ValueError, r"poles must be stable: got .* with Re >= 0", call(bad))
    else:
        bad = list(np.exp(np.asarray(good) * dt))
        bad[j] = data.draw(st.sampled_from([1.0, 1.0 + 1e-12, -1.0, 3.0]))
        raises_naming(ValueError, r"poles must be stable: got .* with \|z\| >= 1", call(bad, "z"))


@QUICK
@given(chains(max_n=3), SAMPLE_TIMES, st.data())
def test_designs_name_the_unobservable_mode(chain: arso.MassSpringChain, dt: float, data: st.DataObject) -> None:
    # Cut the chain after mass 1: masses 2..N move without the reaction force seeing them.
    assume(chain.nmasses >= 2)
    cut = arso.MassSpringChain(chain.actuator_mass, chain.force_constant, chain.masses,
                               (chain.stiffness[0], 0.0, *chain.stiffness[2:]),
                               (chain.damping[0], 0.0, *chain.damping[2:]), chain.ground_stiffness,
                               chain.ground_damping)
    poles = [-200.0 * 1.3**j for j in range(2 * cut.nmasses)]
    fn = data.draw(st.sampled_from(["arso", "lag", "paper", "kalman"]))
    if fn == "arso":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_arso(cut, poles, dt))
    elif fn == "lag":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_lag_compensated(cut, poles, dt))
    elif fn == "paper":
        raises_naming(ValueError, r"unobservable: the .*mode", lambda: arso.design_paper_form(cut, poles))
    else:
        # A Kalman filter needs only detectability: it fails exactly when an invisible mode
        # does not decay (no ground spring/damper on a cut-off part, or an undamped one).
        sub = cut.plant_model()
        rep = arso.observability(sub)
        undetectable = any(m.eigenvalue.real >= -1e-9 * max(1.0, abs(m.eigenvalue)) for m in rep.unobservable)
        if undetectable:
            raises_naming(ValueError, r"not detectable: the .*mode", lambda: arso.kalman_reaction(cut, dt))
        else:
            assert_stable_design(arso.kalman_reaction(cut, dt))


@QUICK
@given(st.sampled_from(["mass", "force_constant", "bandwidth"]),
       st.sampled_from([0.0, -1.0, float("nan"), float("inf"), "x", None]))
def test_dob_params_reject_bad_values_naming_them(name: str, bad: Any) -> None:
    kwargs: dict[str, Any] = dict(mass=0.06, force_constant=6.0, bandwidth=628.0)
    kwargs[name] = bad
    exc = TypeError if isinstance(bad, str) or bad is None else ValueError
    raises_naming(exc, re.escape(name), lambda: arso.DOBParams(**kwargs))


@QUICK
@given(st.integers(1, 6), st.data())
def test_kalman_gain_rejects_bad_matrices_naming_them(n: int, data: st.DataObject) -> None:
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    phi = 0.5 * np.eye(n) + 0.1 * rng.standard_normal((n, n)) / n
    c = rng.standard_normal((1, n))
    Q = np.eye(n)
    R = np.eye(1)
    kp, kc, P = arso.kalman_gain(phi, c, Q, R)
    assert np.max(np.abs(scipy.linalg.eigvals(phi - kp @ c))) < 1.0
    np.testing.assert_allclose(kp, phi @ kc, rtol=1e-12, atol=1e-14)
    what = data.draw(st.sampled_from(["phi-shape", "c-shape", "Q-shape", "R-shape", "Q-nan", "R-neg", "Q-neg",
                                      "type"]))
    args: list[Any] = [phi, c, Q, R]
    if what == "phi-shape":
        args[0] = np.ones((n, n + 1))
        pattern = r"phi must be square"
    elif what == "c-shape":
        args[1] = np.ones((1, n + 1))
        pattern = rf"c must have shape \(p, {n}\)"
    elif what == "Q-shape":
        args[2] = np.eye(n + 1)
        pattern = rf"Q must have shape \({n}, {n}\)"
    elif what == "R-shape":
        args[3] = np.eye(2)
        pattern = r"R must have shape \(1, 1\)"
    elif what == "Q-nan":
        args[2] = Q * np.nan
        pattern = r"Q must be finite"
    elif what == "R-neg":
        args[3] = -R
        pattern = r"R must be positive definite"
    elif what == "Q-neg":
        args[2] = -Q
        pattern = r"Q must be positive semi-definite"
    else:
        args[0] = [["a"] * n] * n
        raises_naming(TypeError, r"phi must be a real numeric array", lambda: arso.kalman_gain(*args))
        return
    raises_naming(ValueError, pattern, lambda: arso.kalman_gain(*args))


# ---------------------------------------------------------------------------------------
# The compiled runtime


def reference_observer(phi: np.ndarray, g0: np.ndarray, g1: np.ndarray, c: np.ndarray, d: np.ndarray,
                       k: np.ndarray, form: str, x0: np.ndarray, u: np.ndarray, y: np.ndarray) -> np.ndarray:
    """docs/runtime.md, "Linear observer", in NumPy."""
    xi = None
    out = np.zeros((u.shape[0], phi.shape[0]))
    for j in range(u.shape[0]):
        prior = x0 if xi is None else xi + g1 @ u[j]
        r = y[j] - c @ prior - d @ u[j]
        if form == "predictor":
            out[j] = prior
            xi = phi @ prior + g0 @ u[j] + k @ r
        else:
            post = prior + k @ r
            out[j] = post
            xi = phi @ post + g0 @ u[j]
    return out


LAYOUTS = ["C", "F", "strided", "readonly", "list"]


def relayout(a: np.ndarray, layout: str) -> Any:
    """Same values, another memory layout (or a nested list)."""
    if layout == "C":
        return np.ascontiguousarray(a)
    if layout == "F":
        return np.asfortranarray(a)
    if layout == "strided":
        big = np.repeat(a, 2, axis=0)
        return big[::2]
    if layout == "readonly":
        b = np.array(a)
        b.setflags(write=False)
        return b
    return a.tolist()


@st.composite
def observer_data(draw: st.DrawFn) -> dict[str, Any]:
    n = draw(st.integers(1, 8))
    nu = draw(st.integers(1, 3))
    ny = draw(st.integers(1, 2))
    seed = draw(st.integers(0, 2**32 - 1))
    ints = draw(st.booleans())  # small integers convert exactly to either float type
    rng = np.random.default_rng(seed)

    def mat(r: int, c: int, scale: float = 1.0) -> np.ndarray:
        if ints:  # -1, 0, 1: exact in float32 and int64 too (12 samples cannot overflow)
            return rng.integers(-1, 2, size=(r, c)).astype(np.float64)
        return rng.uniform(-1.0, 1.0, size=(r, c)) * scale

    return dict(n=n, nu=nu, ny=ny, phi=mat(n, n, 1.0 / n), gamma0=mat(n, nu), gamma1=mat(n, nu), c=mat(ny, n),
                d=mat(ny, nu), k=mat(n, ny, 0.1), x0=mat(n, 1)[:, 0], ints=ints,
                form=draw(st.sampled_from(["predictor", "current"])),
                dtype=draw(st.sampled_from(["float64", "float32"])),
                layouts=draw(st.lists(st.sampled_from(LAYOUTS), min_size=7, max_size=7)),
                array_dtype=draw(st.sampled_from([np.float64, np.float32, np.int64])),
                u=rng.uniform(-1.0, 1.0, size=(12, nu)), y=rng.uniform(-1.0, 1.0, size=(12, ny)))


NAMES = ("phi", "gamma0", "gamma1", "c", "d", "k")


def make_linear(o: dict[str, Any], **override: Any) -> arso.LinearObserver:
    args = {name: override.get(name, o[name]) for name in NAMES}
    return arso.LinearObserver(*(args[n] for n in NAMES), form=override.get("form", o["form"]),
                               x0=override.get("x0", o["x0"]), dtype=override.get("dtype", o["dtype"]))


@FAST
@given(observer_data())
def test_linear_observer_any_layout_and_dtype_gives_the_same_result(o: dict[str, Any]) -> None:
    base = make_linear(o)
    assert (base.nx, base.nu, base.ny, base.form, base.dtype) == (o["n"], o["nu"], o["ny"], o["form"], o["dtype"])
    want = base.run(o["u"], o["y"])
    assert want.shape == (o["u"].shape[0], o["n"]) and np.all(np.isfinite(want))
    # The same matrices in other layouts (and, when the values are small integers, other
    # array dtypes that convert exactly) give bit-identical results.
    cast = o["array_dtype"] if o["ints"] else np.float64
    over = {name: relayout(np.asarray(o[name]).astype(cast), lay) for name, lay in zip(NAMES, o["layouts"])}
    over["x0"] = relayout(np.asarray(o["x0"]).astype(cast), o["layouts"][6])
    other = make_linear(o, **over)
    got = other.run(relayout(o["u"], o["layouts"][0]), relayout(o["y"], o["layouts"][1]))
    np.testing.assert_array_equal(got, want)
    # Against the NumPy loop of docs/runtime.md.
    ref = reference_observer(*(np.asarray(o[n], dtype=np.float64) for n in NAMES), o["form"], o["x0"], o["u"], o["y"])
    peak = max(float(np.max(np.abs(ref))), 1.0)
    tol = 1e-12 if o["dtype"] == "float64" else 1e-4
    assert np.max(np.abs(np.asarray(want, dtype=np.float64) - ref)) <= tol * peak
    # step() over the same samples gives run()'s rows.
    stepper = make_linear(o)
    rows = np.array([stepper.step(o["u"][j], o["y"][j]) for j in range(o["u"].shape[0])])
    np.testing.assert_array_equal(rows, want)
    # error_matrix: phi - K_pred c, with K_pred = phi k in current form.
    kp = o["k"] if o["form"] == "predictor" else o["phi"] @ o["k"]
    np.testing.assert_allclose(base.error_matrix(), o["phi"] - kp @ o["c"], rtol=0,
                               atol=(1e-12 if o["dtype"] == "float64" else 1e-5) * max(1.0, float(np.max(np.abs(kp)))))


def _resize(a: np.ndarray, axis: int, delta: int) -> np.ndarray:
    shape = list(a.shape)
    shape[axis] += delta
    return np.zeros(shape)


@QUICK
@given(observer_data(), st.data())
def test_linear_observer_wrong_shapes_name_the_argument_and_expected_shape(o: dict[str, Any],
                                                                          data: st.DataObject) -> None:
    n, nu, ny = o["n"], o["nu"], o["ny"]
    which = data.draw(st.sampled_from(["gamma0", "gamma1", "c", "d", "k", "x0", "3d"]))
    delta = data.draw(st.sampled_from([1, -1]))
    if which == "gamma0":  # phi fixes n
        assume(n + delta >= 1)
        bad, pattern = _resize(o["gamma0"], 0, delta), rf"gamma0 must have shape \({n}, "
    elif which == "gamma1":
        axis = data.draw(st.integers(0, 1))
        assume(o["gamma1"].shape[axis] + delta >= 1)
        bad, pattern = _resize(o["gamma1"], axis, delta), rf"gamma1 must have shape \({n}, {nu}\)"
    elif which == "c":  # columns must match phi
        assume(n + delta >= 1)
        bad, pattern = _resize(o["c"], 1, delta), rf"c must have shape \(ny, {n}\)"
    elif which == "d":
        axis = data.draw(st.integers(0, 1))
        assume(o["d"].shape[axis] + delta >= 1)
        bad, pattern = _resize(o["d"], axis, delta), rf"d must have shape \({ny}, {nu}\)"
    elif which == "k":
        axis = data.draw(st.integers(0, 1))
        assume(o["k"].shape[axis] + delta >= 1)
        bad, pattern = _resize(o["k"], axis, delta), rf"k must have shape \({n}, {ny}\)"
    elif which == "x0":
        assume(n + delta >= 1)
        bad, pattern = np.zeros(n + delta), rf"x0 must have shape \({n}"
    else:
        which = data.draw(st.sampled_from(["phi", "gamma0", "gamma1", "d", "k"]))
        bad = np.zeros((n, n, 2))
        pattern = rf"{which} must (be a square 2-D array|have shape)"
    raises_naming(ValueError, pattern, lambda: make_linear(o, **{which: bad}))

    obs = make_linear(o)
    kk = o["u"].shape[0]
    raises_naming(ValueError, rf"u must have shape \(n, {nu}\)", lambda: obs.run(np.zeros((kk, nu + 1)), o["y"]))
    raises_naming(ValueError, rf"y must have shape \(n, {ny}\)", lambda: obs.run(o["u"], np.zeros((kk, ny + 1))))
    raises_naming(ValueError, rf"y must have {kk} rows", lambda: obs.run(o["u"], o["y"][:-1]))
    raises_naming(ValueError, rf"u must have shape \({nu}", lambda: obs.step(np.zeros(nu + 1), o["y"][0]))
    raises_naming(ValueError, rf"y must have shape \({ny}", lambda: obs.step(o["u"][0], np.zeros(ny + 1)))


@QUICK
@given(observer_data(), st.sampled_from(NAMES + ("x0",)), st.sampled_from(["nan", "inf", "complex", "str", "object"]))
def test_linear_observer_bad_values_and_dtypes_name_the_argument(o: dict[str, Any], name: str, bad: str) -> None:
    a = np.array(o[name], dtype=np.float64)
    if bad in ("nan", "inf"):
        a.flat[0] = np.nan if bad == "nan" else -np.inf
        raises_naming(ValueError, rf"{name} must be finite", lambda: make_linear(o, **{name: a}))
        return
    if bad == "complex":
        arr: np.ndarray = a.astype(np.complex128)
    elif bad == "str":
        arr = a.astype(str)
    else:
        arr = a.astype(object)
    raises_naming(TypeError, rf"{name} must hold real numbers", lambda: make_linear(o, **{name: arr}))
    # Signals too.
    obs = make_linear(o)
    raises_naming(TypeError, r"u must hold real numbers", lambda: obs.run(o["u"].astype(np.complex128), o["y"]))


@QUICK
@given(observer_data(), st.sampled_from(["form", "dtype"]), st.sampled_from(["", "Predictor", "float16", "int"]))
def test_linear_observer_bad_options_name_them(o: dict[str, Any], option: str, value: str) -> None:
    raises_naming(ValueError, rf"{option} must be", lambda: make_linear(o, **{option: value}))


@st.composite
def dob_args(draw: st.DrawFn) -> dict[str, Any]:
    return dict(mass=draw(finite(0.01, 1.0)), force_constant=draw(finite(0.5, 20.0)),
                bandwidth=draw(finite(10.0, 3000.0)), sample_time=draw(st.sampled_from([1e-4, 1e-3])),
                order=draw(st.sampled_from([2, 3])), dtype=draw(st.sampled_from(["float64", "float32"])))


@st.composite
def rfob_args(draw: st.DrawFn) -> dict[str, Any]:
    return dict(bandwidth=draw(finite(10.0, 3000.0)), sample_time=draw(st.sampled_from([1e-4, 1e-3])),
                mass_error=draw(finite(-0.01, 0.01)), force_constant_error=draw(finite(-0.5, 0.5)),
                viscous=draw(finite(0.0, 1.0)), coulomb=draw(finite(0.0, 0.5)),
                coulomb_velocity=draw(finite(0.0, 0.01)), dtype=draw(st.sampled_from(["float64", "float32"])))


def signals(seed: int, count: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return 1e-4 * np.cumsum(rng.standard_normal(count)), 0.3 * rng.standard_normal(count)


@FAST
@given(dob_args(), rfob_args(), st.integers(0, 1000), st.sampled_from(LAYOUTS), st.sampled_from(LAYOUTS))
def test_dob_and_rfob_runs_are_finite_and_layout_independent(dob: dict[str, Any], rfob: dict[str, Any], seed: int,
                                                             lay_x: str, lay_i: str) -> None:
    rfob["dtype"] = dob["dtype"]
    x, i = signals(seed, 30)
    v, dist = arso.DisturbanceObserver(**dob).run(x, i)
    assert v.shape == dist.shape == (30,) and np.all(np.isfinite(v)) and np.all(np.isfinite(dist))
    v2, d2 = arso.DisturbanceObserver(**dob).run(relayout(x, lay_x), relayout(i, lay_i))
    np.testing.assert_array_equal(v2, v)
    np.testing.assert_array_equal(d2, dist)
    f = arso.ReactionForceObserver(**rfob).run(dist, v, np.concatenate([[0.0], i[:-1]]))
    assert f.shape == (30,) and np.all(np.isfinite(f))
    ob = arso.DisturbanceObserver(**dob)
    rows = np.array([ob.step(float(x[j]), float(i[j])) for j in range(30)])
    np.testing.assert_array_equal(rows[:, 0], v)
    np.testing.assert_array_equal(rows[:, 1], dist)


@pytest.mark.parametrize(("dtype", "v_eps"), [("float64", 5e-324), ("float64", 1e-310), ("float32", 1e-39)])
def test_rfob_subnormal_smoothing_velocity_is_refused_or_harmless(dtype: str, v_eps: float) -> None:
    """Found by the test above: a positive but subnormal ``coulomb_velocity`` (whose inverse
    overflows) must be refused naming it, or give finite output -- not NaN on every sample."""
    try:
        rfob = arso.ReactionForceObserver(628.0, 1e-3, coulomb=0.1, coulomb_velocity=v_eps, dtype=dtype)
    except ValueError as exc:
        assert "coulomb_velocity" in message(exc)
        return
    f = rfob.run(np.full(3, 0.1), np.array([0.0, 1e-3, -1e-3]), np.zeros(3))
    assert np.all(np.isfinite(f)), f"coulomb_velocity={v_eps!r} ({dtype}) gives {f}"


BAD_BLOCK_VALUES: dict[str, list[Any]] = {
    # name -> values the runtime must refuse (ValueError for numbers, TypeError for the rest)
    "mass": [0.0, -1.0, float("nan"), float("inf"), "x", None],
    "force_constant": [float("nan"), float("inf"), float("-inf"), "x", None],  # any finite sign is allowed
    "bandwidth": [0.0, -1.0, float("nan"), float("inf"), "x"],
    "sample_time": [0.0, -1e-3, float("nan"), float("inf"), "x"],
    "order": [0, 1, 4, 2.5, "x"],
    "dtype": ["float16", "int", "", 3],
    "mass_error": [float("nan"), float("inf"), "x"],
    "force_constant_error": [float("nan"), float("-inf"), "x"],
    "viscous": [-1.0, -1e-12, float("nan"), float("inf"), "x"],
    "coulomb": [-1.0, float("nan"), "x"],
    "coulomb_velocity": [-1.0, float("nan"), "x"],
}


def _expected_exception(name: str, value: Any) -> type[Exception]:
    """ValueError for a value of the right type out of range, TypeError for a wrong type."""
    if name == "dtype":
        return ValueError if isinstance(value, str) else TypeError
    if name == "order":
        return ValueError if isinstance(value, int) else TypeError
    return ValueError if isinstance(value, float) else TypeError


@QUICK
@given(dob_args(), st.sampled_from(["mass", "force_constant", "bandwidth", "sample_time", "order", "dtype"]),
       st.data())
def test_dob_rejects_bad_parameters_naming_them(dob: dict[str, Any], name: str, data: st.DataObject) -> None:
    bad = data.draw(st.sampled_from(BAD_BLOCK_VALUES[name]))
    dob[name] = bad
    raises_naming(_expected_exception(name, bad), rf"\b{name}\b", lambda: arso.DisturbanceObserver(**dob))


@QUICK
@given(rfob_args(), st.sampled_from(["bandwidth", "sample_time", "mass_error", "force_constant_error", "viscous",
                                     "coulomb", "coulomb_velocity", "dtype"]), st.data())
def test_rfob_rejects_bad_parameters_naming_them(rfob: dict[str, Any], name: str, data: st.DataObject) -> None:
    bad = data.draw(st.sampled_from(BAD_BLOCK_VALUES[name]))
    rfob[name] = bad
    raises_naming(_expected_exception(name, bad), rf"\b{name}\b", lambda: arso.ReactionForceObserver(**rfob))


@QUICK
@given(dob_args(), st.integers(1, 40), st.sampled_from(["dob", "rfob", "estimator"]))
def test_block_signal_lengths_and_dtypes_name_the_argument(dob: dict[str, Any], count: int, which: str) -> None:
    ob: Any
    if which == "dob":
        ob, names = arso.DisturbanceObserver(**dob), ("x_a", "i_a")
    elif which == "rfob":
        ob, names = arso.ReactionForceObserver(628.0, 1e-3), ("disturbance", "velocity", "i_prev")
    else:
        ob, names = paper_like_estimator(arso.MassSpringChain(0.06, 6.0, [0.02], [100.0], [0.05]), 1e-3,
                                         "float64"), ("x_a", "i_a")
    good = [np.zeros(count)] * len(names)
    for j, name in enumerate(names):
        if j > 0:  # the first signal sets the length
            args = list(good)
            args[j] = np.zeros(count + 1)
            raises_naming(ValueError, rf"{name} must have the same length as the first signal \({count},\)",
                          lambda: ob.run(*args))
        args = list(good)
        args[j] = np.zeros((count, 2))
        raises_naming(ValueError, rf"{name} must be 1-D with shape \(n,\)", lambda: ob.run(*args))
        args = list(good)
        args[j] = np.zeros(count, dtype=np.complex128)
        raises_naming(TypeError, rf"{name} must hold real numbers", lambda: ob.run(*args))
        args = [0.0] * len(names)
        args[j] = np.zeros(2)  # step takes numbers
        raises_naming(TypeError, rf"'{name}'", lambda: ob.step(*args))


def paper_like_estimator(chain: arso.MassSpringChain, dt: float, dtype: str) -> Any:
    return arso.design_arso(chain, [-150.0 * 1.3**j for j in range(2 * chain.nmasses)], dt).build(dtype)


@FAST
@given(chains(), SAMPLE_TIMES, st.sampled_from(["float64", "float32"]), st.integers(0, 1000),
       st.sampled_from(LAYOUTS), st.lists(st.integers(0, 59), max_size=6, unique=True),
       st.sampled_from([float("nan"), float("inf"), float("-inf")]), st.sampled_from(["x_a", "i_a"]))
def test_estimator_layouts_and_rejected_samples(chain: arso.MassSpringChain, dt: float, dtype: str, seed: int,
                                                layout: str, bad_at: list[int], bad: float, where: str) -> None:
    x, i = signals(seed, 60)
    want = paper_like_estimator(chain, dt, dtype).run(x, i)
    got = paper_like_estimator(chain, dt, dtype).run(relayout(x, layout), relayout(i, layout))
    for key in ("x_hat", "v_a", "d", "f_reac", "status"):
        np.testing.assert_array_equal(got[key], want[key])
        assert np.all(np.isfinite(want[key])), key
    # Non-finite samples are rejected without touching the state: the other samples get
    # exactly the outputs of a run in which the bad samples never happened.
    xb, ib = x.copy(), i.copy()
    (xb if where == "x_a" else ib)[bad_at] = bad
    faulty = paper_like_estimator(chain, dt, dtype).run(xb, ib)
    keep = np.setdiff1d(np.arange(60), bad_at)
    clean = paper_like_estimator(chain, dt, dtype).run(x[keep], i[keep])
    codes = arso.status_codes()
    assert np.all(faulty["status"][bad_at] == codes["RejectedInput"])
    assert np.all(faulty["status"][keep] == codes["Accepted"])
    assert np.all(np.isfinite(faulty["x_hat"]))
    for key in ("x_hat", "v_a", "d", "f_reac"):
        np.testing.assert_array_equal(faulty[key][keep], clean[key], err_msg=key)
    # A rejected sample returns the last good estimate.
    for j in bad_at:
        before = int(np.sum(keep < j))
        if before:
            np.testing.assert_array_equal(faulty["x_hat"][j], clean["x_hat"][before - 1])


@QUICK
@given(dob_args(), st.integers(1, 6), st.data())
def test_estimator_construction_errors_name_the_cause(dob: dict[str, Any], n: int, data: st.DataObject) -> None:
    dtype = dob["dtype"]
    d_obs = arso.DisturbanceObserver(**dob)
    r_obs = arso.ReactionForceObserver(628.0, dob["sample_time"], dtype=dtype)
    nu = data.draw(st.integers(1, 3))
    ny = data.draw(st.integers(1, 2))
    lo = arso.LinearObserver(0.5 * np.eye(n), np.zeros((n, nu)), np.zeros((n, nu)), np.ones((ny, n)),
                             np.zeros((ny, nu)), np.zeros((n, ny)), dtype=dtype)
    if (nu, ny) == (3, 1):
        est = arso.ActionReactionEstimator(d_obs, r_obs, lo)
        assert est.nx == n and est.dtype == dtype
        other = "float32" if dtype == "float64" else "float64"
        lo2 = arso.LinearObserver(0.5 * np.eye(n), np.zeros((n, 3)), np.zeros((n, 3)), np.ones((1, n)),
                                  np.zeros((1, 3)), np.zeros((n, 1)), dtype=other)
        raises_naming(ValueError, "share one dtype", lambda: arso.ActionReactionEstimator(d_obs, r_obs, lo2))
        # Bounds on a 1/64 grid, distinct in float32 too (the runtime keeps them in its dtype).
        lo_b, hi_b = sorted(v / 64.0 for v in data.draw(st.lists(st.integers(-64, 64), min_size=2, max_size=2,
                                                                unique=True)))
        raises_naming(ValueError, r"position: lower bound must be <= upper bound",
                      lambda: arso.ActionReactionEstimator(d_obs, r_obs, lo, position_bounds=(hi_b, lo_b),
                                                           current_bounds=(-1.0, 1.0)))
        raises_naming(ValueError, r"position_bounds and current_bounds must be given together",
                      lambda: arso.ActionReactionEstimator(d_obs, r_obs, lo, position_bounds=(lo_b, hi_b)))
    else:
        raises_naming(ValueError, rf"observer must have nu = 3 inputs .* got nu = {nu}, ny = {ny}",
                      lambda: arso.ActionReactionEstimator(d_obs, r_obs, lo))
    raises_naming(TypeError, r"dob must be an arso.DisturbanceObserver", lambda: arso.ActionReactionEstimator(r_obs, d_obs, lo))  # type: ignore[arg-type]
    raises_naming(TypeError, r"observer must be an arso.LinearObserver", lambda: arso.ActionReactionEstimator(d_obs, r_obs, None))  # type: ignore[arg-type]
