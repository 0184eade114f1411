"""The ``arso`` command: ``arso paper``, ``arso compare`` and ``arso robustness``.

Bad options give one line on standard error and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import math
import pathlib
import sys

import numpy as np
from collections.abc import Sequence
from typing import NoReturn

__all__ = ["main"]


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def _fraction(text: str) -> float:
    value = _positive_float(text)
    if value >= 1:
        raise argparse.ArgumentTypeError(f"expected a fraction between 0 and 1, got {text!r}")
    return value


def _parser() -> argparse.ArgumentParser:
    from arso.compare import SCENARIOS

    parser = _Parser(prog="arso", description="Sensorless state estimation of flexible plants: the paper's experiment in simulation.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="{paper,compare,robustness}")

    paper = sub.add_parser("paper", help="replicate the paper's experiment: figures, comparison table and report")
    paper.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/paper"), help="output directory (default out/paper)")
    paper.add_argument("--seeds", type=_positive_int, default=3, help="seeds per comparison scenario (default 3)")
    paper.add_argument("--duration", type=_positive_float, default=2.0, help="length of each run in s (default 2)")
    paper.add_argument("--no-identify", action="store_true", help="leave out the identified-then-ARSO method (faster)")
    paper.add_argument("--quiet", action="store_true", help="no progress bar")
    paper.add_argument("--jobs", type=_positive_int, default=None, help="worker processes (default: the number of cores); results do not depend on it")

    comp = sub.add_parser("compare", help="every estimator on a scenario suite; prints the table")
    comp.add_argument("--seeds", type=_positive_int, default=3, help="seeds per scenario (default 3)")
    comp.add_argument("--scenarios", nargs="+", choices=SCENARIOS, default=list(SCENARIOS), metavar="NAME",
                      help=f"scenarios to run (default all: {', '.join(repr(s) for s in SCENARIOS)})")
    comp.add_argument("--duration", type=_positive_float, default=2.0, help="length of each run in s (default 2)")
    comp.add_argument("--out", type=pathlib.Path, help="also write table.md and table.csv here")
    comp.add_argument("--no-identify", action="store_true", help="leave out the identified-then-ARSO method (faster)")
    comp.add_argument("--quiet", action="store_true", help="no progress bar")
    comp.add_argument("--jobs", type=_positive_int, default=None, help="worker processes (default: the number of cores); results do not depend on it")

    rob = sub.add_parser("robustness", help="the best ARSO design under parameter intervals: loop radius and error gain")
    rob.add_argument("--samples", type=_positive_int, default=1000, help="Monte Carlo samples besides the interval vertices (default 1000)")
    rob.add_argument("--spread", type=_fraction, default=0.1, help="relative half-width of every parameter interval (default 0.1)")
    rob.add_argument("--seed", type=int, default=0, help="Monte Carlo seed (default 0)")
    rob.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/robustness"), help="where the plots go (default out/robustness)")
    rob.add_argument("--jobs", type=_positive_int, default=None, help="worker processes (default: the number of cores); results do not depend on it")
    return parser


def _paper(args: argparse.Namespace) -> int:
    from arso.paper import BEST_ARSO, TARGET_CONVERGENCE_S, TARGET_MAX_ERROR_PCT, replicate

    r = replicate(args.out, seeds=tuple(range(args.seeds)), duration=args.duration, identify=not args.no_identify, progress=not args.quiet,
                  jobs=args.jobs)
    b = r.best
    print(f"{BEST_ARSO}: worst position error {b['worst_position_pct']:.3f}% of p2p (paper: <= {TARGET_MAX_ERROR_PCT}%), "
          f"converged in {b['convergence_time']:.3f} s (paper: <= {TARGET_CONVERGENCE_S} s)")
    print(r.comparison.to_markdown())
    print(f"wrote {len(r.files)} files to {args.out} in {r.seconds:.1f} s: " + ", ".join(sorted(p.name for p in r.files.values())))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from arso.compare import compare, estimators, scenario_suite
    from arso.paper import identified_chain, paper_chain
    from arso.simulate import Scenario

    chain = paper_chain()
    c = compare(chain, scenario_suite(Scenario(duration=args.duration), range(args.seeds), args.scenarios),
                estimators(chain, identify=None if args.no_identify else identified_chain), progress=not args.quiet,
                jobs=args.jobs)
    print(c.to_markdown())
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "table.md").write_text(c.to_markdown())
        (args.out / "table.csv").write_text(c.to_csv())
        print(f"wrote {args.out / 'table.md'} and {args.out / 'table.csv'}")
    return 0


def _robustness(args: argparse.Namespace) -> int:
    import matplotlib.pyplot as plt

    from arso.compare import DesignEstimator, estimators
    from arso.paper import BEST_ARSO, paper_chain
    from arso.plot_robustness import plot_eigenvalue_cloud, plot_histogram
    from arso.robustness import relative_intervals, robustness

    chain = paper_chain()
    best = estimators(chain, include=[BEST_ARSO])[0]
    assert isinstance(best, DesignEstimator)
    intervals = relative_intervals(chain, args.spread)
    print(f"{BEST_ARSO}: {len(intervals)} parameters ±{100 * args.spread:g}%, {args.samples} random cases plus the interval vertices ...", flush=True)
    r = robustness(best.design, intervals, nominal=chain, samples=args.samples, seed=args.seed, jobs=args.jobs)
    print(f"cases: {len(r.radius)}, loop stable in {100 * r.fraction_stable:.1f}%")
    print(f"estimator error matrix spectral radius: {r.estimator_radius.max():.6f} (mismatch cannot move it: the estimator does not act on the plant)")
    print(f"loop spectral radius: nominal {r.nominal_radius:.6f}, worst {r.worst_radius:.6f}")
    print(f"error gain (worst steady-state estimation error / response): nominal {r.nominal_error_gain:.4f}, "
          f"median {float(np.median(r.error_gain)):.4f}, worst {r.worst_error_gain:.4f}")
    print("worst error-gain case: " + ", ".join(f"{k}={v:.4g}" for k, v in r.worst_error_parameters.items()))
    args.out.mkdir(parents=True, exist_ok=True)
    for name, fig in (("error_gain_histogram.png", plot_histogram(r, "error_gain")), ("eigenvalue_cloud.png", plot_eigenvalue_cloud(r))):
        fig.savefig(args.out / name, dpi=110)
        plt.close(fig)
    print(f"wrote {args.out / 'error_gain_histogram.png'} and {args.out / 'eigenvalue_cloud.png'}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``arso`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status.
    """
    args = _parser().parse_args(argv)
    try:
        if args.command == "paper":
            return _paper(args)
        if args.command == "compare":
            return _compare(args)
        return _robustness(args)
    except (OSError, ValueError) as exc:
        print(f"arso {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
