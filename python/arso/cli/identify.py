"""``arso identify``: fit the chain (and the actuator mass) to a log; validate on its last 25 %; write the set-up."""

from __future__ import annotations

import argparse
import pathlib

from arso.cli._common import (Misuse, add_output_options, check_out_dir, check_out_file, existing_file, progress_bar, say,
                              say_log)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("identify", help="identify the chain from a log; write the identified set-up",
                       description="Fits m_a and every non-zero mass, spring and damper of the chain (k_f stays at the "
                                   "data sheet's value) to the first 75 %% of the log, validates on the last 25 %%, and "
                                   "writes the identified set-up.")
    p.add_argument("setup", type=existing_file, metavar="SETUP", help="set-up file (TOML): the starting point")
    p.add_argument("log", type=existing_file, metavar="LOG", help="log of an excitation experiment (.csv or .npz)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="identified set-up file to write (.toml)")
    p.add_argument("--report", type=pathlib.Path, metavar="DIR",
                   help="also write the parameter table and the residual and frequency-response plots here")
    p.add_argument("--free", nargs="+", metavar="NAME",
                   help="parameters to fit (m_a, m1.., k0.., c0.., k_g, c_g, k_f); default m_a and the chain")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_out_file(args.out, suffixes=(".toml",))
    check_out_dir(args.report, "--report")


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.identify import chain_parameters
    from arso.identify_rig import identify_setup
    from arso.rig_log import LogGapError, read_log
    from arso.setup_file import Setup

    setup = Setup.load(args.setup)
    if args.free is not None:
        known = chain_parameters(setup.chain)
        unknown = [n for n in args.free if n not in known]
        if unknown:
            raise Misuse(f"--free {unknown[0]}: unknown parameter; known: {', '.join(known)}")
    steps = 3 if args.report is not None else 2
    with progress_bar(args, steps, "arso identify") as bar:
        try:
            log = read_log(args.log, setup)
        except LogGapError as exc:
            # read_log suggests --allow-gaps, which identify does not have: the fit needs every sample.
            raise LogGapError(exc.path, exc.row, exc.column, exc.fault, samples=exc.samples, gap=exc.gap,
                              remedy="identification needs a complete log: cut the log there or record again") from None
        bar.update(1)
        say_log(args, log)
        ident = identify_setup(setup, log, args.free)
        bar.update(1)
        files = ident.write_report(args.report) if args.report is not None else []
        bar.update(len(files) > 0)
    for line in ident.lines():
        print(line)
    ident.setup.save(args.out)
    say(args, f"wrote {args.out}" + (f" and {', '.join(str(f) for f in files)}" if files else ""))
    return 0
