"""How the sweeps' cost grows: `robustness` over 10^3, 10^4, 10^5 samples and `compare` over 3, 10, 30 seeds.

Each size runs in a fresh process (``--one``), which reports its wall time, its CPU time
(its own and its workers') and its peak resident memory (the largest of the process and its
workers). The work is what the commands do: the best ARSO design on the paper's set-up,
every parameter ±10 % (12 048 cases at 10^4 samples, the vertices included), and the full
comparison suite (six scenarios, 2 s runs) per seed.

    .venv/bin/python benches/sweep_scale.py [--jobs 2] [--robustness 1000 10000 100000]
                                            [--compare 3 10 30] [--no-identify]

For a quick check that it runs: ``--jobs 1 --robustness 100 --compare 1 --no-identify``
(a few seconds).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time


def _one(kind: str, size: int, jobs: int | None, identify: bool) -> dict[str, float]:
    from arso.compare import compare, estimators, scenario_suite
    from arso.paper import BEST_ARSO, identified_chain, paper_chain
    from arso.robustness import relative_intervals, robustness
    from arso.simulate import Scenario

    chain = paper_chain()
    t0, c0 = time.perf_counter(), time.process_time()
    if kind == "robustness":
        design = estimators(chain, include=[BEST_ARSO])[0].design  # type: ignore[attr-defined]
        cases = robustness(design, relative_intervals(chain, 0.1), nominal=chain, samples=size, jobs=jobs).radius.size
    else:
        methods = estimators(chain, identify=identified_chain if identify else None)
        cases = len(compare(chain, scenario_suite(Scenario(duration=2.0), range(size)), methods, jobs=jobs).results)
    wall = time.perf_counter() - t0
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return {"wall_s": wall, "cpu_s": time.process_time() - c0 + kids.ru_utime + kids.ru_stime,
            "peak_mb": max(own.ru_maxrss, kids.ru_maxrss) / 1024.0, "cases": cases}


def non_negative_int(text: str) -> int:
    """argparse type: an integer of at least 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {value}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer of at least 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=None, help="worker processes (default: the number of cores)")
    parser.add_argument("--robustness", type=non_negative_int, nargs="*", default=[1000, 10000, 100000],
                        metavar="SAMPLES", help="Monte Carlo sample counts of the robustness sweep, each run besides "
                                                "the 2048 vertices (default 1000 10000 100000; none: skip)")
    parser.add_argument("--compare", type=positive_int, nargs="*", default=[3, 10, 30], metavar="SEEDS",
                        help="seed counts of the comparison (default 3 10 30; none: skip)")
    parser.add_argument("--no-identify", action="store_true", help="compare without the identified methods")
    parser.add_argument("--one", nargs=2, metavar=("KIND", "SIZE"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(_one(args.one[0], int(args.one[1]), args.jobs, not args.no_identify)))
        return
    print(f"| sweep | size | cases | wall (s) | CPU (s) | peak memory (MB) |  jobs={args.jobs or 'cores'}")
    print("|---|---|---|---|---|---|")
    for kind, sizes in (("robustness", args.robustness), ("compare", args.compare)):
        for size in sizes:
            cmd = [sys.executable, __file__, "--one", kind, str(size)]
            cmd += ["--jobs", str(args.jobs)] if args.jobs else []
            cmd += ["--no-identify"] if args.no_identify else []
            r = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines()[-1])
            unit = "samples" if kind == "robustness" else "seeds"
            print(f"| {kind} | {size} {unit} | {r['cases']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | {r['peak_mb']:.0f} |",
                  flush=True)


if __name__ == "__main__":
    main()
