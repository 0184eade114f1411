"""``arso robustness``: the best ARSO design under parameter intervals (loop radius and error gain)."""

from __future__ import annotations

import argparse
import contextlib
import pathlib
from typing import Any

from arso.cli._common import (add_figures_option, add_output_options, best_arso_estimator, check_out_dir, existing_file, fraction, non_negative_int,
                              positive_int, progress_bar, pyplot, say)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("robustness", help="the best ARSO design under parameter intervals: loop radius and error gain")
    p.add_argument("--setup", type=existing_file, metavar="SETUP",
                   help="set-up file (TOML): its chain and sample time instead of the paper's")
    p.add_argument("--samples", type=non_negative_int, default=1000,
                   help="Monte Carlo samples besides the interval vertices, 0 for the vertices only (default 1000)")
    p.add_argument("--spread", type=fraction, default=0.1, help="relative half-width of every parameter interval (default 0.1)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="Monte Carlo seed (default 0)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/robustness"), help="where the figures go (default out/robustness)")
    p.add_argument("--jobs", type=positive_int, default=None,
                   help="worker processes (default: the number of cores); results do not depend on it")
    add_figures_option(p, "error_gain_histogram.png, eigenvalue_cloud.png")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    if not args.no_figures:  # --out holds the figures only
        check_out_dir(args.out)


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.compare import DesignEstimator
    from arso.paper import BEST_ARSO
    from arso.robustness import relative_intervals, robustness

    chain, _, best = best_arso_estimator(args)
    assert isinstance(best, DesignEstimator)
    intervals = relative_intervals(chain, args.spread)
    say(args, f"{BEST_ARSO}: {len(intervals)} parameters ±{100 * args.spread:g}%, {args.samples} random cases plus the "
              f"interval vertices ...")
    with contextlib.ExitStack() as stack:
        bar: Any = None

        def on_case(done: int, total: int) -> None:
            # The bar is made at the first call, which gives the total (the vertices are counted
            # by then), so the total it shows never changes.
            nonlocal bar
            if bar is None:
                bar = stack.enter_context(progress_bar(args, total, "arso robustness"))
            bar.update(done - bar.n)

        r = robustness(best.design, intervals, nominal=chain, samples=args.samples, seed=args.seed, on_case=on_case,
                       jobs=args.jobs)
    print(r.summary())
    if not args.no_figures:
        from arso.plot_robustness import plot_eigenvalue_cloud, plot_histogram

        plt = pyplot()
        args.out.mkdir(parents=True, exist_ok=True)
        for name, fig in (("error_gain_histogram.png", plot_histogram(r, "error_gain")),
                          ("eigenvalue_cloud.png", plot_eigenvalue_cloud(r))):
            fig.savefig(args.out / name, dpi=110)
            plt.close(fig)
        say(args, f"wrote {args.out / 'error_gain_histogram.png'} and {args.out / 'eigenvalue_cloud.png'}")
    return 0
