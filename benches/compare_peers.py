"""Side-by-side speed of one observer run by arso and by the tools people would otherwise use.

The observer is the 8-state encoder-output steady-state Kalman filter of the paper's set-up
(predictor form, so every peer computes exactly the same recursion). Each peer runs it over
the same samples in this one process; the script checks that they agree, then prints the
median ns/sample over repeats (wall and user-CPU time) and the ratios to arso writing into a
preallocated array (``run(..., out=...)``), with the machine's load average before and after.

    .venv/bin/python benches/compare_peers.py [--samples 1000000] [--repeats 5] [--slow-samples 200000]

For a quick check that it runs: ``--samples 20000 --repeats 1 --slow-samples 2000`` (a few
seconds; the per-sample times of such short runs are dominated by the fixed costs).
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import time
from collections.abc import Callable

import numpy as np
import scipy.signal

import arso
from arso.kalman_design import kalman_encoder
from arso.paper import paper_chain


def positive_int(text: str) -> int:
    """argparse type: an integer of at least 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=positive_int, default=1_000_000,
                        help="samples of the batch runs (arso, dlsim; default 1000000)")
    parser.add_argument("--repeats", type=positive_int, default=5,
                        help="timed runs of each peer; the median is printed (default 5)")
    parser.add_argument("--slow-samples", type=positive_int, default=200_000,
                        help="samples for the per-step Python peers (their ns/sample does not depend on it; "
                             "default 200000)")
    args = parser.parse_args()

    design = kalman_encoder(paper_chain(), 1e-3, form="predictor")
    phi, k, c = design.phi, design.k, design.c
    b = design.gamma0[:, 2:3]  # the current column; x_a, v_a columns are zero for this design
    nx = phi.shape[0]
    rng = np.random.default_rng(0)
    n = args.samples
    current = 0.3 * np.sin(np.arange(n) * 2e-3) + 0.01 * rng.standard_normal(n)
    encoder = 1e-3 * np.sin(np.arange(n) * 1e-3) + 1e-6 * rng.standard_normal(n)

    # The observer as a plain linear system with input [i, x_a]: what dlsim needs.
    a_obs = phi - k @ c
    b_obs = np.hstack([b, k])
    c_obs = np.eye(nx)
    d_obs = np.zeros((nx, 2))

    def run_arso(m: int) -> np.ndarray:
        obs = arso.LinearObserver(phi, b, np.zeros_like(b), c, np.zeros((1, 1)), k, form="predictor")
        return obs.run(current[:m].reshape(-1, 1), encoder[:m])

    # The same run writing into one preallocated, reused output (numpy's out= style): no page
    # faults on fresh memory, which the kernel would zero first.
    estimates = np.empty((n, nx))

    def run_arso_out(m: int) -> np.ndarray:
        obs = arso.LinearObserver(phi, b, np.zeros_like(b), c, np.zeros((1, 1)), k, form="predictor")
        return obs.run(current[:m].reshape(-1, 1), encoder[:m], out=estimates[:m])

    def run_dlsim(m: int) -> np.ndarray:
        _, y, _ = scipy.signal.dlsim((a_obs, b_obs, c_obs, d_obs, 1e-3), np.column_stack([current[:m], encoder[:m]]))
        return y

    def run_numpy(m: int) -> np.ndarray:
        out = np.empty((m, nx))
        x = np.zeros(nx)
        bb, kk, cc = b[:, 0], k[:, 0], c[0]
        for i in range(m):
            out[i] = x
            x = phi @ x + bb * current[i] + kk * (encoder[i] - cc @ x)
        return out

    # filterpy propagates the covariance every step; started at the steady state, with the
    # Q and R that make it the Riccati fixed point, it runs exactly the same filter.
    p_prior = design.covariance
    s_innov = float((phi @ p_prior @ c.T)[0, 0] / k[0, 0])
    r_meas = s_innov - float((c @ p_prior @ c.T)[0, 0])
    q_proc = p_prior - phi @ p_prior @ phi.T + s_innov * (k @ k.T)

    def run_filterpy(m: int) -> np.ndarray:
        from filterpy.kalman import KalmanFilter

        kf = KalmanFilter(dim_x=nx, dim_z=1, dim_u=1)
        kf.F, kf.H, kf.B, kf.Q, kf.R, kf.P = phi, c, b, q_proc, np.array([[r_meas]]), p_prior.copy()
        kf.x = np.zeros((nx, 1))
        out = np.empty((m, nx))
        for i in range(m):
            out[i] = kf.x[:, 0]
            kf.update(encoder[i])
            kf.predict(u=current[i])
        return out

    peers: dict[str, tuple[Callable[[int], np.ndarray], int]] = {
        "arso LinearObserver.run(out=) (Rust)": (run_arso_out, n),
        "arso LinearObserver.run (Rust)": (run_arso, n),
        "scipy.signal.dlsim": (run_dlsim, n),
        "NumPy per-step loop": (run_numpy, args.slow_samples),
        "filterpy KalmanFilter (predict+update)": (run_filterpy, args.slow_samples),
    }
    check = min(n, args.slow_samples, 20_000)
    reference = run_arso(check)
    for name, (fn, _) in peers.items():
        got = fn(check)
        err = np.max(np.abs(got - reference)) / np.max(np.abs(reference))
        assert err < 1e-9, f"{name} disagrees with arso: relative error {err:.2e}"

    # Wall time is what a user waits for; user-CPU time (this process, every thread) is what
    # the computation costs and stays meaningful on a shared, loaded machine. It leaves out the
    # kernel's time, such as zeroing fresh pages of a new output, which wall time includes.
    def user_cpu() -> float:
        return resource.getrusage(resource.RUSAGE_SELF).ru_utime

    load_before = os.getloadavg()[0]
    medians: dict[str, tuple[float, float]] = {}
    for name, (fn, m) in peers.items():
        wall, cpu = [], []
        for _ in range(args.repeats):
            t0, c0 = time.perf_counter(), user_cpu()
            fn(m)
            wall.append((time.perf_counter() - t0) / m * 1e9)
            cpu.append((user_cpu() - c0) / m * 1e9)
        medians[name] = (statistics.median(wall), statistics.median(cpu))

    print(f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")
    print(f"8-state observer, {n} samples (per-step Python peers: {args.slow_samples}), median of {args.repeats} repeats")
    print(f"load average (1 min) {load_before:.1f} before, {os.getloadavg()[0]:.1f} after, {os.cpu_count()} CPUs")
    base_wall, base_cpu = medians["arso LinearObserver.run(out=) (Rust)"]
    print(f"{'peer':40s} {'wall ns/sample':>15s} {'x arso':>8s} {'user ns/sample':>15s} {'x arso':>8s}")
    for name, (wall_ns, cpu_ns) in medians.items():
        print(f"{name:40s} {wall_ns:15.1f} {wall_ns / base_wall:8.1f} {cpu_ns:15.1f} {cpu_ns / base_cpu:8.1f}")


if __name__ == "__main__":
    main()
