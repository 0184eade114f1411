"""Wall time of `arso.identify` on the 4-mass, 3 s, 1 kHz chirp log, every parameter 20 % off.

The log comes from ``tests/rigsim.py`` (solve_ivp plant, the drive's PD loop, 1 µm encoder).
Runs the fit ``--repeat`` times and prints every wall time, the medians of the wall and of
the process CPU time (the fit is single-threaded, so on a shared machine the CPU time is
what it costs on an idle core), the evaluations and the largest error on masses and
springs, so a speed change that costs accuracy shows.

    .venv/bin/python benches/identify_speed.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import sys
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))

import rigsim  # noqa: E402

from arso.identify import chain_parameters, identify, with_parameters  # noqa: E402
from arso.models import MassSpringChain  # noqa: E402

DT = 1e-3
MASSES, STIFFNESS, DAMPING = (0.019,) * 4, (300.0, 250.0, 350.0, 280.0), (0.10, 0.08, 0.15, 0.12)


def positive_int(text: str) -> int:
    """argparse type: an integer of at least 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=positive_int, default=5, help="fits to time; medians are printed (default 5)")
    args = parser.parse_args()
    run = rigsim.run(rigsim.Rig(0.059, 6.43, MASSES, STIFFNESS, DAMPING), rigsim.chirp(2e-3, 0.5, 60.0, 3.0, DT))
    true = MassSpringChain(0.059, 6.43, MASSES, STIFFNESS, DAMPING)
    p = chain_parameters(true)
    names = ["m_a"] + [f"m{j + 1}" for j in range(4)] + [f"k{j}" for j in range(4)] + [f"c{j}" for j in range(4)]
    sheet = with_parameters(true, {n: p[n] * (1.0 + 0.2 * (-1) ** j) for j, n in enumerate(names)})
    times, cpu = [], []
    for _ in range(args.repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = identify(run.x_enc, run.i_cmd, DT, sheet)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    err = max(abs(v / p[n] - 1.0) for n, v in res.as_dict().items() if n[0] in "mk")
    print("times s:", " ".join(f"{t:.3f}" for t in times))
    print(f"median {statistics.median(times):.3f} s wall, {statistics.median(cpu):.3f} s CPU over {args.repeat} runs; "
          f"output-error evaluations {res.nfev}; "
          f"largest mass/spring error {100 * err:.4f} %")


if __name__ == "__main__":
    main()
