"""The compiled runtime seen from Python: equal to the NumPy reference, step == run, shapes, dtypes, errors."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys
import textwrap
import threading
import time
import warnings

import numpy as np
import pytest

import arso
import reference

GOLDEN = json.loads((pathlib.Path(__file__).parent / "data" / "golden.json").read_text())
RTOL_F64 = 1e-9  # relative to each signal's peak, as in tests/golden.rs
RTOL_F32 = 1e-3


def case(name: str) -> dict:
    return next(c for c in GOLDEN["cases"] if c["name"] == name)


def assert_close_to_peak(got: np.ndarray, want: np.ndarray, rtol: float, what: str) -> None:
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    assert got.shape == want.shape, f"{what}: shape {got.shape} != {want.shape}"
    peak = np.max(np.abs(want), axis=0)
    err = np.max(np.abs(got - want), axis=0)
    assert np.all(err <= rtol * np.maximum(peak, np.finfo(float).tiny)), f"{what}: error {err} vs peak {peak}"


def random_motion(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A smooth encoder trace (µm-quantised) and a current; not physically consistent, which
    is fine here: both implementations see the same numbers."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    x = 0.01 * np.sin(2 * np.pi * rng.uniform(0.5, 5) * t) + 0.002 * np.sin(2 * np.pi * rng.uniform(5, 30) * t)
    x = np.round(x / 1e-6) * 1e-6
    i = 0.3 * np.sin(2 * np.pi * rng.uniform(0.5, 5) * t) + 0.02 * rng.standard_normal(n)
    return x, i


def blocks(params: dict, dtype: str = "float64") -> tuple[arso.DisturbanceObserver, arso.ReactionForceObserver, arso.LinearObserver]:
    dob = params["dob"]
    rf = params["rfob"]
    return (
        arso.DisturbanceObserver(dob["mass"], dob["force_constant"], dob["bandwidth"], dob["sample_time"], order=dob["order"], dtype=dtype),
        arso.ReactionForceObserver(
            rf["bandwidth"], rf["sample_time"], mass_error=rf["delta_mass"], force_constant_error=rf["delta_force_constant"],
            viscous=rf["viscous"], coulomb=rf["coulomb"], coulomb_velocity=rf["smoothing_velocity"], dtype=dtype,
        ),
        make_observer(params["observer"], dtype),
    )


def make_estimator(params: dict, dtype: str = "float64") -> arso.ActionReactionEstimator:
    return arso.ActionReactionEstimator(*blocks(params, dtype))


def make_observer(ob: dict, dtype: str = "float64") -> arso.LinearObserver:
    return arso.LinearObserver(ob["phi"], ob["gamma0"], ob["gamma1"], ob["c"], ob["d"], ob["k"], form=ob["form"], x0=ob["x0"], dtype=dtype)


def reference_params(params: dict) -> tuple[dict, dict, dict]:
    dob = {k: params["dob"][k] for k in ("mass", "force_constant", "bandwidth", "sample_time", "order")}
    rfob = {k: params["rfob"][k] for k in ("delta_mass", "delta_force_constant", "viscous", "coulomb", "smoothing_velocity", "bandwidth", "sample_time")}
    ob = {k: params["observer"][k] for k in ("phi", "gamma0", "gamma1", "c", "d", "k", "form", "x0")}
    return dob, rfob, ob


ESTIMATOR_CASES = [c["name"] for c in GOLDEN["cases"] if c["kind"] == "estimator"]


@pytest.mark.parametrize("name", ESTIMATOR_CASES)
@pytest.mark.parametrize("seed", [0, 1])
def test_run_equals_numpy_reference_loop(name: str, seed: int) -> None:
    params = case(name)["params"]
    x, i = random_motion(1500, seed)
    got = make_estimator(params).run(x, i)
    want = reference.run_estimator(x, i, *reference_params(params))
    for key in ("x_hat", "v_a", "d", "f_reac"):
        assert_close_to_peak(got[key], want[key], RTOL_F64, f"{name}/{key}")
    assert np.all(got["status"] == arso.status_codes()["Accepted"])


@pytest.mark.parametrize("name", ESTIMATOR_CASES)
def test_float32_runtime_within_stated_tolerance_of_reference(name: str) -> None:
    params = case(name)["params"]
    x, i = random_motion(1500, 7)
    got = make_estimator(params, "float32").run(x, i)
    want = reference.run_estimator(x, i, *reference_params(params))
    for key in ("x_hat", "v_a", "d", "f_reac"):
        assert got[key].dtype == np.float32
        assert_close_to_peak(got[key], want[key], RTOL_F32, f"{name}/{key} (f32)")


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_step_and_run_agree_exactly(dtype: str) -> None:
    params = case(ESTIMATOR_CASES[0])["params"]
    x, i = random_motion(300, 3)
    batch = make_estimator(params, dtype).run(x, i)
    single = make_estimator(params, dtype)
    steps = np.array([single.step(xk, ik) for xk, ik in zip(x, i)])
    np.testing.assert_array_equal(steps, batch["x_hat"])
    v, d, f, rejected, clamped, status = single.signals()
    assert (v, d, f) == (batch["v_a"][-1], batch["d"][-1], batch["f_reac"][-1])
    assert (rejected, clamped, status) == (0, 0, arso.status_codes()["Accepted"])


def test_observer_run_equals_reference_and_step() -> None:
    for c in (c for c in GOLDEN["cases"] if c["kind"] == "observer"):
        ob = c["params"]
        u, y = np.asarray(c["inputs"]["u"]), np.asarray(c["inputs"]["y"])
        got = make_observer(ob).run(u, y)
        want = reference.run_observer(u, y, ob["phi"], ob["gamma0"], ob["gamma1"], ob["c"], ob["d"], ob["k"], ob["form"], ob["x0"])
        assert_close_to_peak(got, want, RTOL_F64, c["name"])
        single = make_observer(ob)
        np.testing.assert_array_equal(np.array([single.step(uk, yk) for uk, yk in zip(u[:50], y[:50])]), got[:50])


def test_dob_and_rfob_classes_equal_reference() -> None:
    x, i = random_motion(1000, 5)
    for order in (2, 3):
        dob = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=order)
        v, d = dob.run(x, i)
        v_ref, d_ref = reference.run_dob(x, i, 0.059, 6.43, 628.0, 1e-3, order)
        assert_close_to_peak(v, v_ref, RTOL_F64, f"dob{order}/v")
        assert_close_to_peak(d, d_ref, RTOL_F64, f"dob{order}/d")
    i_prev = reference.previous_current(i)
    rfob = arso.ReactionForceObserver(628.0, 1e-3, mass_error=0.004, force_constant_error=-0.1, viscous=0.08, coulomb=0.015, coulomb_velocity=0.005)
    f = rfob.run(d, v, i_prev)
    f_ref = reference.run_rfob(d, v, i_prev, 0.004, -0.1, 0.08, 0.015, 0.005, 628.0, 1e-3)
    assert_close_to_peak(f, f_ref, RTOL_F64, "rfob")


def test_shapes_and_dtypes() -> None:
    params = case(ESTIMATOR_CASES[0])["params"]
    nx = params["observer"]["nx"]
    for dtype, np_dtype in (("float64", np.float64), ("float32", np.float32)):
        est = make_estimator(params, dtype)
        out = est.run(np.zeros(10), np.zeros(10))
        assert set(out) == {"x_hat", "v_a", "d", "f_reac", "status"}
        assert out["x_hat"].shape == (10, nx) and out["x_hat"].dtype == np_dtype
        assert out["v_a"].shape == (10,) and out["status"].dtype == np.uint8
        assert est.nx == nx and est.dtype == dtype
        assert est.step(0.0, 0.0).shape == (nx,)


def test_inputs_accept_lists_ints_and_non_contiguous_arrays() -> None:
    params = case(ESTIMATOR_CASES[0])["params"]
    x, i = random_motion(40, 9)
    want = make_estimator(params).run(x, i)["x_hat"]
    strided_x = np.repeat(x, 2)[::2]
    assert not strided_x.flags["C_CONTIGUOUS"] or strided_x.base is not None
    read_only = i.copy()
    read_only.setflags(write=False)
    np.testing.assert_array_equal(make_estimator(params).run(strided_x, read_only)["x_hat"], want)
    np.testing.assert_array_equal(make_estimator(params).run(list(x), list(i))["x_hat"], want)
    assert make_estimator(params).run(np.zeros(3, dtype=int), [0, 0, 0])["x_hat"].shape[0] == 3


@pytest.mark.parametrize(
    ("call", "exception", "message"),
    [
        (lambda e: e.run(np.zeros(5), np.zeros(4)), ValueError, "i_a must have the same length"),
        (lambda e: e.run(np.zeros((5, 2)), np.zeros(5)), ValueError, r"x_a must be 1-D with shape \(n,\), got \(5, 2\)"),
        (lambda e: e.run(np.array(["a", "b"]), np.zeros(2)), TypeError, "x_a must hold real numbers"),
        (lambda e: e.run(np.zeros(2, dtype=complex), np.zeros(2)), TypeError, "x_a must hold real numbers"),
    ],
)
def test_bad_signals_raise_naming_the_argument(call, exception, message) -> None:  # type: ignore[no-untyped-def]
    est = make_estimator(case(ESTIMATOR_CASES[0])["params"])
    with pytest.raises(exception, match=message):
        call(est)


def test_bad_construction_raises_naming_the_argument() -> None:
    eye, z = np.eye(2), np.zeros((2, 3))
    with pytest.raises(ValueError, match=r"gamma0 must have shape \(2, nu\)"):
        arso.LinearObserver(eye, np.zeros((3, 3)), z, np.ones((1, 2)), np.zeros((1, 3)), np.ones((2, 1)))
    with pytest.raises(ValueError, match=r"k must have shape \(2, 1\), got \(3,\)"):
        arso.LinearObserver(eye, z, z, np.ones((1, 2)), np.zeros((1, 3)), np.ones(3))
    with pytest.raises(ValueError, match="phi must be a square"):
        arso.LinearObserver(np.ones((2, 3)), z, z, np.ones((1, 2)), np.zeros((1, 3)), np.ones((2, 1)))
    with pytest.raises(ValueError, match="k must be finite"):
        arso.LinearObserver(eye, z, z, np.ones((1, 2)), np.zeros((1, 3)), np.array([[np.nan], [0.0]]))
    with pytest.raises(ValueError, match="at most 16 states"):
        arso.LinearObserver(np.eye(17), np.zeros((17, 3)), np.zeros((17, 3)), np.ones((1, 17)), np.zeros((1, 3)), np.ones((17, 1)))
    with pytest.raises(ValueError, match="sample_time must be > 0"):
        arso.DisturbanceObserver(0.059, 6.43, 628.0, 0.0)
    with pytest.raises(ValueError, match="mass must be > 0"):
        arso.DisturbanceObserver(-0.059, 6.43, 628.0, 1e-3)
    with pytest.raises(ValueError, match="order must be 2 or 3"):
        arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=4)
    with pytest.raises(ValueError, match="viscous must be >= 0"):
        arso.ReactionForceObserver(628.0, 1e-3, viscous=-1.0)
    with pytest.raises(ValueError, match="dtype must be"):
        arso.ReactionForceObserver(628.0, 1e-3, dtype="float16")
    obs = arso.LinearObserver(eye, np.zeros((2, 1)), np.zeros((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), np.ones((2, 1)))
    with pytest.raises(ValueError, match=r"nu = 3 inputs \[x_a, v_a, i_a\]"):
        arso.ActionReactionEstimator(arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3), arso.ReactionForceObserver(628.0, 1e-3), obs)
    obs3 = arso.LinearObserver(eye, z, z, np.ones((1, 2)), np.zeros((1, 3)), np.ones((2, 1)), dtype="float32")
    with pytest.raises(ValueError, match="share one dtype"):
        arso.ActionReactionEstimator(arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3), arso.ReactionForceObserver(628.0, 1e-3), obs3)


def test_separate_objects_in_threads_equal_serial_results() -> None:
    params = case(ESTIMATOR_CASES[0])["params"]
    inputs = [random_motion(20000, s) for s in range(4)]
    serial = [make_estimator(params).run(x, i)["x_hat"] for x, i in inputs]
    results: list[np.ndarray | None] = [None] * 4

    def work(j: int) -> None:
        results[j] = make_estimator(params).run(*inputs[j])["x_hat"]

    threads = [threading.Thread(target=work, args=(j,)) for j in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for j in range(4):
        np.testing.assert_array_equal(results[j], serial[j])


def test_concurrent_use_of_one_object_is_refused_not_corrupted() -> None:
    """While one thread is inside run() (GIL released), another call on the same object
    raises RuntimeError (pyo3's borrow check) instead of racing on the state."""
    params = case(ESTIMATOR_CASES[0])["params"]
    est = make_estimator(params)
    x, i = random_motion(3_000_000, 11)
    started = threading.Event()

    def long_run() -> None:
        started.set()
        est.run(x, i)

    t = threading.Thread(target=long_run)
    t.start()
    started.wait()
    time.sleep(0.02)  # run() over 3e6 samples lasts far longer than this
    with pytest.raises(RuntimeError, match="(?i)borrow"):
        est.step(0.0, 0.0)
    assert t.is_alive(), "the test needs run() to still be going when step() is called"
    t.join()
    # The refused call did not touch the state: the result equals a fresh serial run.
    fresh = make_estimator(params)
    fresh.run(x, i)
    np.testing.assert_array_equal(est.estimate, fresh.estimate)


def test_require_stable_refuses_an_unstable_design_and_reports_the_radius() -> None:
    z = np.zeros((2, 3))
    rotation = 1.05 * np.array([[np.cos(0.2), -np.sin(0.2)], [np.sin(0.2), np.cos(0.2)]])
    args = (rotation, z, z, np.zeros((1, 2)), np.zeros((1, 3)), np.zeros((2, 1)))
    assert abs(arso.LinearObserver(*args).spectral_radius() - 1.05) < 1e-9
    with pytest.raises(ValueError, match=r"unstable: spectral radius of the discrete error matrix is 1\.05"):
        arso.LinearObserver(*args, require_stable=True)
    stable = case(ESTIMATOR_CASES[0])["params"]["observer"]
    obs = make_observer(stable)
    assert abs(obs.spectral_radius() - max(abs(np.linalg.eigvals(obs.error_matrix())))) < 1e-9
    ob = stable
    arso.LinearObserver(ob["phi"], ob["gamma0"], ob["gamma1"], ob["c"], ob["d"], ob["k"], form=ob["form"], require_stable=True)


def test_wrong_argument_types_name_the_argument() -> None:
    with pytest.raises(TypeError, match="mass must be a real number, got str"):
        arso.DisturbanceObserver("x", 6.43, 628.0, 1e-3)
    with pytest.raises(TypeError, match="coulomb_velocity must be a real number, got list"):
        arso.ReactionForceObserver(628.0, 1e-3, coulomb_velocity=[1.0])
    with pytest.raises(TypeError, match="dob must be an arso.DisturbanceObserver, got int"):
        arso.ActionReactionEstimator(1, arso.ReactionForceObserver(628.0, 1e-3), None)
    with pytest.raises(TypeError, match="i_a must be a real number, got NoneType"):
        arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3).step(0.0, None)


@pytest.mark.parametrize(("dtype", "rtol"), [("float64", 1e-12), ("float32", 1e-6)])
@pytest.mark.parametrize("order", [2, 3])
def test_dob_and_rfob_coefficients_equal_the_independent_reference(order: int, dtype: str, rtol: float) -> None:
    """The coefficients the runtime holds (after the cast to its dtype) against the
    reference's numerical solve (Ackermann, steady-state error equations)."""
    dob = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=order, dtype=dtype)
    want = reference.dob_gains(0.059, 6.43, 628.0, 1e-3, order)
    np.testing.assert_allclose(dob.gain[:order], want.filter_gain, rtol=rtol)
    if order == 2:
        np.testing.assert_allclose([dob.beta, dob.gamma], [want.beta, want.gamma], rtol=rtol)
    else:
        assert (dob.beta, dob.gamma) == (0.0, 0.0)
    rfob = arso.ReactionForceObserver(628.0, 1e-3, mass_error=0.004, dtype=dtype)
    pole, g = reference.rfob_coefficients(628.0, 1e-3)
    np.testing.assert_allclose([rfob.pole, rfob.pseudo_derivative], [pole, g * 0.004], rtol=rtol)


def test_signals_is_a_named_tuple_of_the_last_step() -> None:
    params = case(ESTIMATOR_CASES[0])["params"]
    x, i = random_motion(50, 4)
    est = make_estimator(params)
    out = est.run(x, i)
    s = est.signals()
    assert isinstance(s, arso._core.Signals) and s._fields == (
        "velocity", "disturbance", "reaction_force", "rejected", "clamped", "status")
    assert (s.velocity, s.disturbance, s.reaction_force) == (out["v_a"][-1], out["d"][-1], out["f_reac"][-1])
    assert s.status == arso.status_codes()["Accepted"]


def test_float32_buffers_read_in_place_equal_the_same_values_as_float64() -> None:
    """An f32 runtime reads f32 buffers in place and f64 buffers with one rounding: the same
    numbers give the same result either way."""
    params = case(ESTIMATOR_CASES[0])["params"]
    x, i = (s.astype(np.float32) for s in random_motion(500, 6))
    from_f32 = make_estimator(params, "float32").run(x, i)
    from_f64 = make_estimator(params, "float32").run(x.astype(np.float64), i.astype(np.float64))
    for key in from_f32:
        np.testing.assert_array_equal(from_f32[key], from_f64[key])
    fortran = np.asfortranarray(np.column_stack([x, x]))[:, 0]  # strided view
    np.testing.assert_array_equal(make_estimator(params, "float32").run(fortran, i)["x_hat"], from_f32["x_hat"])


def test_float64_samples_beyond_float32_are_rejected_by_a_float32_runtime_without_warnings() -> None:
    """The one f64 -> f32 conversion rounds 1e300 to inf (numpy's cast would warn about the
    overflow); the runtime then rejects those samples and holds the previous output."""
    x, i = random_motion(50, 3)
    i[[10, 30]] = [1e300, -1e300]
    dob = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, dtype="float32")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v, _ = dob.run(x, i)
    assert dob.rejected == 2 and v.dtype == np.float32 and np.isfinite(v).all()
    assert v[10] == v[9] and v[30] == v[29]


def test_reset_restores_the_fresh_state_and_keeps_the_gains() -> None:
    x, i = random_motion(300, 8)
    for order in (2, 3):
        dob = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=order)
        first = dob.run(x, i)
        gain = dob.gain
        dob.reset()
        again = dob.run(x, i)
        np.testing.assert_array_equal(first[0], again[0])
        np.testing.assert_array_equal(first[1], again[1])
        assert dob.gain == gain
    rfob = arso.ReactionForceObserver(628.0, 1e-3, viscous=0.1)
    f = rfob.run(x, i, i)
    rfob.reset()
    np.testing.assert_array_equal(rfob.run(x, i, i), f)


def test_x0_is_checked_after_the_cast_to_float32() -> None:
    eye, z = np.eye(2), np.zeros((2, 3))
    args = (eye, z, z, np.ones((1, 2)), np.zeros((1, 3)), np.ones((2, 1)))
    arso.LinearObserver(*args, x0=[1e300, 0.0])  # fine in float64
    with pytest.raises(ValueError, match="x0 must fit in float32"):
        arso.LinearObserver(*args, x0=[1e300, 0.0], dtype="float32")
    with pytest.raises(ValueError, match="k must fit in float32"):
        arso.LinearObserver(eye, z, z, np.ones((1, 2)), np.zeros((1, 3)), np.full((2, 1), 1e39), dtype="float32")


@pytest.mark.parametrize(("order", "exception"), [(258, ValueError), (-1, ValueError), (2**70, ValueError), ("2", TypeError), (2.0, TypeError)])
def test_dob_order_out_of_range_names_the_argument(order: object, exception: type) -> None:
    with pytest.raises(exception, match="order must be"):
        arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=order)  # type: ignore[arg-type]


def test_masked_arrays_are_refused_rather_than_their_mask_dropped() -> None:
    est = make_estimator(case(ESTIMATOR_CASES[0])["params"])
    masked = np.ma.masked_array(np.zeros(4), mask=[0, 1, 0, 0])
    with pytest.raises(TypeError, match=r"x_a is a masked array.*filled\(np.nan\)"):
        est.run(masked, np.zeros(4))
    with pytest.raises(TypeError, match="u is a masked array"):
        arso.LinearObserver(np.eye(1), np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), np.ones((1, 1))).run(
            np.ma.masked_array(np.zeros((3, 1))), np.zeros(3))
    # The suggested remedy works: masked samples become rejected ones.
    out = est.run(masked.filled(np.nan), np.zeros(4))
    assert out["status"][1] == arso.status_codes()["RejectedInput"]


def _run_subprocess(code: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                          cwd=pathlib.Path(__file__).parent)


def test_running_out_of_memory_raises_memoryerror_not_abort() -> None:
    """Under an address-space limit, outputs that do not fit raise MemoryError in Python."""
    code = textwrap.dedent("""
        import resource, numpy as np, arso
        from test_bindings import case, make_estimator, ESTIMATOR_CASES
        est = make_estimator(case(ESTIMATOR_CASES[0])["params"])
        n = 30_000_000
        x = np.zeros(n)                      # 240 MB, fits
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        used = int(open("/proc/self/statm").read().split()[0]) * resource.getpagesize()
        resource.setrlimit(resource.RLIMIT_AS, (used + 400_000_000, hard))
        try:
            est.run(x, x)                    # x_hat alone needs n * nx * 8 bytes
        except MemoryError as e:
            print("MemoryError", type(e).__name__)
    """)
    done = _run_subprocess(code)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("MemoryError"), done.stdout + done.stderr


def test_ctrl_c_stops_run_and_leaves_the_state_after_the_last_processed_sample() -> None:
    """A SIGINT (interrupt_main from a timer thread) during repeated long runs raises
    KeyboardInterrupt inside a run; its note says how many samples that run processed, and
    the state equals that of a fresh estimator run over exactly the samples processed."""
    code = textwrap.dedent("""
        import _thread, json, re, threading, numpy as np
        from test_bindings import case, make_estimator, random_motion, ESTIMATOR_CASES
        params = case(ESTIMATOR_CASES[0])["params"]
        n = 1_000_000
        x, i = random_motion(n, 12)
        est = make_estimator(params)
        threading.Timer(0.05, _thread.interrupt_main).start()
        completed = 0
        try:
            for _ in range(50):  # seconds of work even on a fast machine
                est.run(x, i)
                completed += 1
            print(json.dumps({"interrupted": False}))
        except KeyboardInterrupt as e:
            note = " ".join(getattr(e, "__notes__", []))
            found = re.search(r"stopped after (\\d+) of", note)
            done = int(found.group(1)) if found else -1
            fresh = make_estimator(params)
            for _ in range(completed):
                fresh.run(x, i)
            fresh.run(x[:max(done, 0)], i[:max(done, 0)])
            same = bool(np.array_equal(est.estimate, fresh.estimate)) and est.signals() == fresh.signals()
            print(json.dumps({"interrupted": True, "done": done, "same": same}))
    """)
    done = _run_subprocess(code)
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result["interrupted"], "the runs finished before the interrupt was delivered"
    assert 0 < result["done"] < 1_000_000, "KeyboardInterrupt did not come from inside run()"
    assert result["same"], "the state after the interrupt is not the state after the processed samples"


def test_bare_dob_and_observer_reject_and_hold_bad_samples_with_status_and_counter() -> None:
    codes = arso.status_codes()
    dob = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3)
    assert (dob.status, dob.rejected) == (codes["Idle"], 0)
    dob.step(0.0, 0.1)
    held = dob.step(1e-6, 0.1)
    assert dob.step(np.nan, 0.1) == held and (dob.status, dob.rejected) == (codes["RejectedInput"], 1)
    v, d = dob.run([1e-6, np.inf, 2e-6], [0.1, 0.1, 0.1])
    assert np.all(np.isfinite(v)) and np.all(np.isfinite(d)) and dob.rejected == 2
    dob.reset()
    assert dob.rejected == 0
    obs = arso.LinearObserver(np.eye(1) * 0.5, np.zeros((1, 1)), np.zeros((1, 1)), np.ones((1, 1)), np.zeros((1, 1)), np.ones((1, 1)) * 0.1)
    x = obs.run(np.array([[0.0], [np.nan], [0.0]]), np.array([1.0, 1.0, np.nan]))
    assert np.all(np.isfinite(x)) and obs.rejected == 2 and obs.status == codes["RejectedInput"]


def test_bare_dob_rejected_sample_never_happened() -> None:
    """A rejected (x_a, i_a) pair leaves the held current alone, as in the estimator.

    Dropping the bad sample from the record must give bit for bit the same outputs for the
    remaining samples; a NaN current must not be integrated at the next sample either.
    """
    codes = arso.status_codes()
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.normal(0.0, 1e-6, 40))
    i = rng.normal(0.0, 0.2, 40)
    bad_x, bad_i = x.copy(), i.copy()
    bad_x[10] = np.nan          # encoder fault: the current of that sample must not be kept
    bad_i[20] = np.inf          # current fault: must not reach the next sample's prior
    keep = np.ones(40, dtype=bool)
    keep[[10, 20]] = False
    for dtype in ("float64", "float32"):
        faulty = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, dtype=dtype)
        clean = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, dtype=dtype)
        v_bad, d_bad = faulty.run(bad_x, bad_i)
        v_ok, d_ok = clean.run(x[keep], i[keep])
        assert faulty.rejected == 2 and faulty.status == codes["Accepted"]
        np.testing.assert_array_equal(v_bad[keep], v_ok)
        np.testing.assert_array_equal(d_bad[keep], d_ok)
        step = arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, dtype=dtype)
        assert step.step(0.0, 0.1) == (0.0, 0.0)
        step.step(1e-6, np.nan)
        assert (step.status, step.rejected) == (codes["RejectedInput"], 1)


def test_recovery_policy_reprimes_after_consecutive_state_rejections() -> None:
    """Finite but absurd encoder samples overflow the state; the default policy re-primes
    after 10 in a row, None never does, and a count below 1 is refused by name."""
    params = case(ESTIMATOR_CASES[0])["params"]
    absurd = np.full(25, 1e308)
    default = make_estimator(params)
    default.run(np.zeros(5), np.zeros(5))
    out = default.run(absurd, np.zeros(25))
    assert np.all(out["status"] == arso.status_codes()["RejectedState"])
    assert default.recoveries == 2
    never = arso.ActionReactionEstimator(*blocks(params), reprime_after=None)
    never.run(np.zeros(5), np.zeros(5))
    never.run(absurd, np.zeros(25))
    assert never.recoveries == 0
    for bad in (0, -1, 2**40, 1.5):
        with pytest.raises(ValueError, match="reprime_after must be a positive integer"):
            arso.ActionReactionEstimator(*blocks(params), reprime_after=bad)  # type: ignore[arg-type]
