"""``run(..., out=...)``: results written into the caller's arrays, bit for bit the arrays a
plain ``run`` returns, and every fault of ``out`` refused with a clear error before any sample."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import arso
from test_bindings import ESTIMATOR_CASES, case, make_estimator, random_motion

N = 400
NP_DTYPE = {"float64": np.float64, "float32": np.float32}


def signals(dtype: str) -> tuple[np.ndarray, np.ndarray]:
    x, i = random_motion(N, 11)
    return x.astype(dtype), i.astype(dtype)


def observer(dtype: str) -> arso.LinearObserver:
    phi = np.array([[1.0, 1e-3], [-0.02, 0.99]])
    gamma0 = np.array([[0.0, 1e-6], [0.0, 1e-3]])
    return arso.LinearObserver(phi, gamma0, 0.1 * gamma0, [[1.0, 0.0]], [[0.0, 0.0]], [[0.5], [3.0]], dtype=dtype)


def dob(dtype: str) -> arso.DisturbanceObserver:
    return arso.DisturbanceObserver(0.059, 6.43, 628.0, 1e-3, order=2, dtype=dtype)


def rfob(dtype: str) -> arso.ReactionForceObserver:
    return arso.ReactionForceObserver(628.0, 1e-3, mass_error=0.004, viscous=0.08, coulomb=0.015, coulomb_velocity=0.005, dtype=dtype)


def estimator(dtype: str) -> arso.ActionReactionEstimator:
    return make_estimator(case(ESTIMATOR_CASES[0])["params"], dtype)


def observer_inputs(dtype: str) -> tuple[np.ndarray, np.ndarray]:
    x, i = signals(dtype)
    return np.column_stack([i, x]), x


def rfob_inputs(dtype: str) -> tuple[np.ndarray, ...]:
    x, i = signals(dtype)
    return (np.asarray(5.0 * i), 100.0 * x, i)


def same_bits(got: np.ndarray, want: np.ndarray) -> None:
    assert got.dtype == want.dtype and got.shape == want.shape
    assert got.tobytes() == want.tobytes()


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_observer_out_is_the_returned_array_and_bit_identical(dtype: str) -> None:
    u, y = observer_inputs(dtype)
    want = observer(dtype).run(u, y)
    out = np.full((N, 2), np.nan, dtype=dtype)
    got = observer(dtype).run(u, y, out=out)
    assert got is out
    same_bits(out, want)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_dob_out_tuple_is_returned_and_bit_identical(dtype: str) -> None:
    x, i = signals(dtype)
    want = dob(dtype).run(x, i)
    out = (np.full(N, np.nan, dtype=dtype), np.full(N, np.nan, dtype=dtype))
    got = dob(dtype).run(x, i, out=out)
    assert got[0] is out[0] and got[1] is out[1]
    same_bits(out[0], want[0])
    same_bits(out[1], want[1])


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_rfob_out_is_the_returned_array_and_bit_identical(dtype: str) -> None:
    inputs = rfob_inputs(dtype)
    want = rfob(dtype).run(*inputs)
    out = np.full(N, np.nan, dtype=dtype)
    assert rfob(dtype).run(*inputs, out=out) is out
    same_bits(out, want)


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_estimator_out_dict_is_returned_and_bit_identical(dtype: str) -> None:
    x, i = signals(dtype)
    want = estimator(dtype).run(x, i)
    nx = want["x_hat"].shape[1]
    out = {key: np.full_like(value, 255 if key == "status" else np.nan) for key, value in want.items()}
    assert out["x_hat"].shape == (N, nx)
    got = estimator(dtype).run(x, i, out=out)
    for key, value in want.items():
        assert got[key] is out[key], key
        same_bits(out[key], value)


def test_out_reused_over_chunks_continues_the_run() -> None:
    """Views of one preallocated array, one chunk after another, hold the whole run."""
    u, y = observer_inputs("float64")
    want = observer("float64").run(u, y)
    out = np.empty((N, 2))
    obs = observer("float64")
    for start in range(0, N, 150):
        obs.run(u[start : start + 150], y[start : start + 150], out=out[start : start + 150])
    same_bits(out, want)


def readonly(shape: tuple[int, ...], dtype: Any = np.float64) -> np.ndarray:
    a = np.zeros(shape, dtype=dtype)
    a.setflags(write=False)
    return a


U, Y = observer_inputs("float64")
BAD_OBSERVER_OUT: list[tuple[object, type[Exception], str]] = [
    (np.empty((N, 3)), ValueError, r"out must have shape \(400, 2\), got \(400, 3\)"),
    (np.empty(2 * N), ValueError, r"out must have shape \(400, 2\), got \(800,\)"),
    (np.empty((N, 2), dtype=np.float32), TypeError, "out must have dtype float64, got float32"),
    (np.empty((N, 2), dtype=np.int64), TypeError, "out must have dtype float64, got int64"),
    (np.empty((N, 2), dtype=">f8"), TypeError, "out must have dtype float64"),
    (np.empty((N, 4))[:, ::2], ValueError, "out must be a C-contiguous array"),
    (np.empty((2, N)).T, ValueError, "out must be a C-contiguous array"),
    (np.frombuffer(bytearray(N * 16 + 1), dtype=np.uint8)[1:].view(np.float64).reshape(N, 2), ValueError, "out must be an aligned array"),
    (readonly((N, 2)), ValueError, "out must be a writeable array"),
    (np.empty((N, 2)).tolist(), TypeError, "out must be a numpy.ndarray, got list"),
    (U.reshape(N, 2), ValueError, "out shares memory with an input"),
]


@pytest.mark.parametrize(("out", "exception", "message"), BAD_OBSERVER_OUT)
def test_bad_observer_out_is_refused_before_any_sample(out: object, exception: type[Exception], message: str) -> None:
    obs = observer("float64")
    with pytest.raises(exception, match=message):
        obs.run(U, Y, out=out)
    # Nothing ran: the state is still the fresh one.
    same_bits(obs.run(U, Y), observer("float64").run(U, Y))


def test_float32_runtime_refuses_a_float64_out() -> None:
    u, y = observer_inputs("float32")
    with pytest.raises(TypeError, match="out must have dtype float32, got float64"):
        observer("float32").run(u, y, out=np.empty((N, 2)))


def test_float32_out_sharing_memory_with_a_float64_input_is_refused() -> None:
    """A float32 runtime converts float64 signals into new arrays but keeps the originals
    borrowed, so an ``out`` viewing an input's memory is still refused."""
    x, i = signals("float64")
    shared = x.view(np.float32)[:N]  # float32, C-contiguous, inside x's buffer
    with pytest.raises(ValueError, match=r"out\[0\] shares memory with an input"):
        dob("float32").run(x, i, out=(shared, np.empty(N, dtype=np.float32)))


X_A, I_A = signals("float64")
BAD_CONTAINERS: list[tuple[Callable[[], object], type[Exception], str]] = [
    (lambda: dob("float64").run(X_A, I_A, out=[np.empty(N), np.empty(N)]), TypeError,
     r"out must be a tuple of 2 arrays \(velocity, disturbance\), got list of length 2"),
    (lambda: dob("float64").run(X_A, I_A, out=(np.empty(N),)), TypeError, "out must be a tuple of 2 arrays"),
    (lambda: dob("float64").run(X_A, I_A, out=(np.empty(N), np.empty(N - 1))), ValueError,
     r"out\[1\] must have shape \(400,\), got \(399,\)"),
    (lambda: dob("float64").run(X_A, I_A, out=(X_A, np.empty(N))), ValueError, r"out\[0\] shares memory with an input"),
    (lambda: (lambda a: dob("float64").run(X_A, I_A, out=(a, a)))(np.empty(N)), ValueError,
     r"out\[1\] shares memory with an input or another output"),
    (lambda: estimator("float64").run(X_A, I_A, out={"x_hat": np.empty((N, 8))}), TypeError,
     r"out must be a dict with exactly the keys 'x_hat', 'v_a', 'd', 'f_reac', 'status', got a dict with the keys"),
    (lambda: estimator("float64").run(X_A, I_A, out=np.empty((N, 8))), TypeError, "out must be a dict"),
]


@pytest.mark.parametrize(("call", "exception", "message"), BAD_CONTAINERS)
def test_bad_out_containers_name_the_fault(call: Callable[[], object], exception: type[Exception], message: str) -> None:
    with pytest.raises(exception, match=message):
        call()


def test_estimator_out_checks_each_entry_by_key() -> None:
    est = estimator("float64")
    nx = est.nx
    out = {"x_hat": np.empty((N, nx)), "v_a": np.empty(N), "d": np.empty(N), "f_reac": np.empty(N), "status": np.empty(N)}
    with pytest.raises(TypeError, match=r"out\['status'\] must have dtype uint8, got float64"):
        est.run(X_A, I_A, out=out)
    out["status"] = np.empty(N, dtype=np.uint8)
    out["x_hat"] = np.empty((N, nx + 1))
    with pytest.raises(ValueError, match=rf"out\['x_hat'\] must have shape \(400, {nx}\), got \(400, {nx + 1}\)"):
        est.run(X_A, I_A, out=out)
    # Nothing ran: the state is still the fresh one.
    assert est.signals() == estimator("float64").signals()
