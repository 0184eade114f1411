"""``arso compare``: every estimator on a scenario suite; prints the table."""

from __future__ import annotations

import argparse
import pathlib

from arso.cli._common import (add_experiment_options, add_output_options, check_experiment_options, existing_file,
                              positive_int, progress_bar, say)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    from arso.compare import SCENARIOS

    p = sub.add_parser("compare", help="every estimator on a scenario suite; prints the table")
    p.add_argument("--setup", type=existing_file, metavar="SETUP",
                   help="set-up file (TOML) to compare on, instead of the paper's chain at 1 kHz; friction and "
                        "noise are set relative to it")
    p.add_argument("--seeds", type=positive_int, default=3, help="seeds per scenario (default 3)")
    p.add_argument("--scenarios", nargs="+", choices=SCENARIOS, default=list(SCENARIOS), metavar="NAME",
                   help=f"scenarios to run (default all: {', '.join(repr(s) for s in SCENARIOS)})")
    p.add_argument("--out", type=pathlib.Path, help="also write table.md and table.csv here")
    add_experiment_options(p)
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_experiment_options(args)


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.compare import compare, estimators, scenario_suite
    from arso.paper import identified_chain, paper_chain
    from arso.simulate import Scenario

    identify = None if args.no_identify else identified_chain
    if args.setup is not None:
        from arso.setup_file import Setup

        setup = Setup.load(args.setup)
        chain = setup.chain
        # Friction and noise levels relative to the set-up (arso.compare.scenario_levels), at its own rate and encoder.
        base = Scenario(duration=args.duration, sample_time=setup.sample_time, encoder_resolution=setup.encoder_resolution)
        suite = scenario_suite(base, range(args.seeds), args.scenarios, chain=chain)
        methods = estimators(chain, setup.sample_time, noise=setup.noise, dob=setup.dob, rfob=setup.rfob, identify=identify)
    else:
        chain = paper_chain()
        suite = scenario_suite(Scenario(duration=args.duration), range(args.seeds), args.scenarios)
        methods = estimators(chain, identify=identify)
    with progress_bar(args, len(suite), "arso compare") as bar:
        c = compare(chain, suite, methods, on_run=lambda: bar.update(1), jobs=args.jobs)
    print(c.to_markdown())
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "table.md").write_text(c.to_markdown())
        (args.out / "table.csv").write_text(c.to_csv())
        say(args, f"wrote {args.out / 'table.md'} and {args.out / 'table.csv'}")
    return 0
