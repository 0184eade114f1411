"""``arso validate``: an estimator against a reference sensor carried during commissioning (e.g. a laser on a mass)."""

from __future__ import annotations

import argparse
import pathlib
import re

from arso.cli._common import (Misuse, add_output_options, check_out_file, existing_file, positive_float, progress_bar,
                              pyplot, say, say_log)
from arso.cli.estimate import load_inputs

__all__ = ["register", "run", "FAILED"]

#: Exit status when the error is above ``--max-error``.
FAILED = 3


def _pair(text: str) -> tuple[str, str]:
    column, sep, state = text.partition("=")
    if not sep or not column or not state:
        raise argparse.ArgumentTypeError(f"expected COLUMN=STATE such as laser3=x3, got {text!r}")
    return column, state


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("validate", help="compare the estimates with reference-sensor columns of a log",
                       description="Runs the estimator on the log and compares each estimated state with a reference "
                                   "column of the same log: in SI when the set-up's [log] section declares it "
                                   "(NAME = { column = ..., scale = ... }), otherwise in the encoder column's unit "
                                   "or --reference-scale. "
                                   f"Exit status {FAILED} when the worst error is above --max-error.")
    p.add_argument("design", type=existing_file, metavar="DESIGN", help="design file (.json, from arso design)")
    p.add_argument("log", type=existing_file, metavar="LOG", help="log with reference columns (.csv or .npz)")
    p.add_argument("--reference", type=_pair, nargs="+", required=True, metavar="COLUMN=STATE",
                   help="a log column and the mass position it measures, e.g. laser3=x3")
    p.add_argument("--max-error", type=positive_float, metavar="PCT",
                   help="fail (exit status 3) when the worst error exceeds this, in %% of peak-to-peak")
    p.add_argument("--after", type=float, metavar="S",
                   help="judge errors from this time on, s after the first sample (default: after convergence)")
    p.add_argument("--reference-scale", type=positive_float, metavar="FACTOR",
                   help="factor to SI for the reference columns that the set-up's [log] section does not declare "
                        "(default: the encoder column's scale); declared ones are in SI already")
    p.add_argument("--setup", type=existing_file, metavar="SETUP",
                   help="set-up file whose [log] section reads the log (default: columns t, x_a, i_a in s, m, A)")
    p.add_argument("--plot", type=pathlib.Path, metavar="FILE.png", help="also draw reference, estimate and error")
    p.add_argument("--allow-gaps", action="store_true",
                   help="pass gaps, NaN and empty cells to the runtime as rejected samples instead of refusing the log")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_out_file(args.plot, "--plot", suffixes=(".png", ".pdf", ".svg"))
    if args.after is not None and not args.after >= 0:
        raise Misuse(f"--after {args.after:g}: expected a time >= 0 in s")
    columns = [c for c, _ in args.reference]
    if len(set(columns)) != len(columns):
        raise Misuse("--reference: a column is given twice")
    for column, state in args.reference:
        # The reference is read in the encoder's unit and judged against its peak-to-peak.
        if not re.fullmatch(r"x[1-9][0-9]*", state):
            raise Misuse(f"--reference {column}={state}: expected a mass position x1, x2, ... as the state "
                         f"(a reference sensor measures a position), got '{state}'")


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.commission import validate

    with progress_bar(args, 2 if args.plot is None else 3, "arso validate") as bar:
        design, setup, log = load_inputs(args)
        bar.update(1)
        if args.reference_scale is not None and all(c in log.si_columns for c, _ in args.reference):
            raise Misuse(f"--reference-scale: every reference column is declared in {args.setup}'s [log] section, "
                         f"which reads it in SI already; drop --reference-scale (or the [log] entry)")
        say_log(args, log)
        v = validate(design, log, dict(args.reference), after=args.after, scale=args.reference_scale,
                     setup=setup if args.setup is not None else None)
        bar.update(1)
        if args.plot is not None:
            from arso.rig_plots import plot_validation

            plt = pyplot()
            fig = plot_validation(v)
            fig.savefig(args.plot, dpi=110)
            plt.close(fig)
            bar.update(1)
    for line in v.lines():
        print(line)
    if args.plot is not None:
        say(args, f"wrote {args.plot}")
    if args.max_error is not None and v.worst_error_pct > args.max_error:
        print(f"arso validate: worst error {v.worst_error_pct:.3f} % is above --max-error {args.max_error:g} %")
        return FAILED
    return 0
