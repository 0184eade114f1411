"""``arso paper``: the paper's experiment in simulation (figures, comparison table, report)."""

from __future__ import annotations

import argparse
import pathlib

from arso.cli._common import (add_experiment_options, add_figures_option, add_output_options, check_experiment_options, positive_int, progress_output,
                              say)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("paper", help="replicate the paper's experiment: figures, comparison table and report")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/paper"), help="output directory (default out/paper)")
    p.add_argument("--seeds", type=positive_int, default=3, help="seeds per comparison scenario (default 3)")
    add_experiment_options(p)
    add_figures_option(p, "fig4, fig5, reaction_force and summary_plot .png; the tables and report.md are still written")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_experiment_options(args)


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.paper import BEST_ARSO, TARGET_CONVERGENCE_S, TARGET_MAX_ERROR_PCT, replicate

    with progress_output(args) as progress:
        r = replicate(args.out, seeds=tuple(range(args.seeds)), duration=args.duration, identify=not args.no_identify,
                      figures=not args.no_figures, progress=progress, jobs=args.jobs)
    b = r.best
    print(f"{BEST_ARSO}: worst position error {b['worst_position_pct']:.3f}% of p2p (paper: <= {TARGET_MAX_ERROR_PCT}%), "
          f"converged in {b['convergence_time']:.3f} s (paper: <= {TARGET_CONVERGENCE_S} s)")
    print(r.comparison.to_markdown())
    say(args, f"wrote {len(r.files)} files to {args.out} in {r.seconds:.1f} s: " + ", ".join(sorted(p.name for p in r.files.values())))
    return 0
