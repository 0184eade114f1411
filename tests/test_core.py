"""Tests of arso._core, the compiled runtime blocks, over random valid and invalid input (hypothesis).

Results that must be bit-identical (same numbers in another memory layout, or in a dtype that
converts exactly) are compared with ``array_equal``; against the NumPy loop of
``tests/reference.py``, ``1e-12`` (float64) and ``1e-4`` (float32) relative to the peak.
Invalid input must raise ``ValueError`` or ``TypeError`` whose message names the argument
(and, for arrays, the expected shape).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import arso
import reference
from checks import message, raises_naming
from strategies import FAST, LAYOUTS, QUICK, SAMPLE_TIMES, finite, physical_chains, relayout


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
    # Against the NumPy loop of docs/runtime.md (tests/reference.py).
    ref = reference.run_observer(o["u"], o["y"], *(o[n] for n in NAMES), o["form"], o["x0"])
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
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["float64", "float32"]), st.integers(0, 1000),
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


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_estimator_refuses_a_dob_rfob_sample_time_mismatch(dtype: str) -> None:
    lo = arso.LinearObserver(0.5 * np.eye(2), np.zeros((2, 3)), np.zeros((2, 3)), np.ones((1, 2)),
                             np.zeros((1, 3)), np.zeros((2, 1)), dtype=dtype)
    rfob = arso.ReactionForceObserver(628.0, 1e-3, dtype=dtype)
    arso.ActionReactionEstimator(arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, dtype=dtype), rfob, lo)
    # float32 reports the values it holds (0.01 as 0.009999999776...).
    raises_naming(ValueError, r"DOB sample time \(0\.0(1|0999999\d*) s\) differs from the RFOB sample time "
                  r"\(0\.001(00000\d*)? s\)",
                  lambda: arso.ActionReactionEstimator(
                      arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-2, dtype=dtype), rfob, lo))


@pytest.mark.parametrize(("bandwidth", "sample_time"), [(1e-300, 1e-3), (628.0, 1e-300)])
def test_dob_refuses_gains_that_underflow_to_zero(bandwidth: float, sample_time: float) -> None:
    raises_naming(ValueError, r"derived DOB gain underflows to zero",
                  lambda: arso.DisturbanceObserver(0.059, 6.43, bandwidth, sample_time))


@FAST
@given(physical_chains(), SAMPLE_TIMES, st.sampled_from(["arso", "lag", "kalman"]),
       st.sampled_from(["predictor", "current"]), st.sampled_from(["float64", "float32"]), st.booleans(),
       st.integers(0, 1000), st.lists(st.integers(0, 80), max_size=4), st.lists(st.integers(0, 79), max_size=5))
def test_estimator_batch_equals_steps_in_any_chunks(chain: arso.MassSpringChain, dt: float, which: str, form: str,
                                                   dtype: str, bounded: bool, seed: int, cuts: list[int],
                                                   bad_at: list[int]) -> None:
    # The runtime keeps its state between calls: one run, runs over consecutive chunks,
    # run(out=) and step by step are the same computation, to the bit, non-finite and
    # clamped samples included; reset() gives back a fresh estimator.
    poles = [-150.0 * 1.3**j for j in range(2 * chain.nmasses)]
    if which == "arso":
        design = arso.design_arso(chain, poles, dt, form)  # type: ignore[arg-type]
    elif which == "lag":
        design = arso.design_lag_compensated(chain, poles, dt, form)  # type: ignore[arg-type]
    else:
        design = arso.kalman_reaction(chain, dt, form)  # type: ignore[arg-type]
    bounds = arso.Bounds((-1e-3, 1e-3), (-0.5, 0.5)) if bounded else None
    x, i = signals(seed, 80)
    i[bad_at] = np.nan
    want = design.build(dtype, bounds=bounds).run(x, i)
    for key in ("x_hat", "v_a", "d", "f_reac"):
        assert np.all(np.isfinite(want[key])), key

    est = design.build(dtype, bounds=bounds)
    edges = [0, *sorted(cuts), 80]
    parts = [est.run(x[a:b], i[a:b]) for a, b in zip(edges[:-1], edges[1:])]
    for key in want:
        np.testing.assert_array_equal(np.concatenate([p[key] for p in parts]), want[key], err_msg=key)

    est.reset()
    out = {key: np.full_like(value, 7) for key, value in want.items()}
    returned = est.run(x, i, out=out)  # type: ignore[arg-type]
    for key in want:
        np.testing.assert_array_equal(out[key], want[key], err_msg=key)
        assert returned[key] is out[key] or np.shares_memory(returned[key], out[key]), key

    stepper = design.build(dtype, bounds=bounds)
    rows = []
    for j in range(80):
        rows.append(stepper.step(float(x[j]), float(i[j])))
        v, d, f, _, _, status = stepper.signals()
        assert (v, d, f, status) == (want["v_a"][j], want["d"][j], want["f_reac"][j], want["status"][j]), j
    np.testing.assert_array_equal(np.array(rows), want["x_hat"])
