"""``arso design``: an estimator for a set-up, saved as JSON (and Rust / C for the firmware)."""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

from arso.cli._common import Misuse, add_output_options, check_out_dir, check_out_file, existing_file, say

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    from arso.commission import METHODS

    p = sub.add_parser("design", help="design an estimator for a set-up; print its poles, conditioning and noise gain")
    p.add_argument("setup", type=existing_file, metavar="SETUP", help="set-up file (TOML)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="design file to write (.json)")
    p.add_argument("--method", choices=METHODS, default="lag-compensated", help="estimator design (default lag-compensated)")
    p.add_argument("--poles", default="modal", metavar="modal|paper|FILE",
                   help="error poles for the pole-placed methods: modal (default), paper, or a file of poles in rad/s")
    p.add_argument("--form", choices=("current", "predictor"), default="current", help="gain form (default current)")
    p.add_argument("--rust", type=pathlib.Path, metavar="FILE.rs", help="also write the firmware's Rust constants")
    p.add_argument("--c", type=pathlib.Path, metavar="FILE.h|DIR", dest="c_dir",
                   help="also write the firmware's C configuration, with the set-up's bounds: FILE.h and FILE.c "
                        "(symbols prefixed FILE, a lower-case C identifier), or arso_design.h and arso_design.c "
                        "into DIR")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_out_file(args.out, suffixes=(".json",))
    check_out_file(args.rust, "--rust", suffixes=(".rs",))
    if args.c_dir is not None and args.c_dir.suffix.lower() == ".h":
        check_out_file(args.c_dir, "--c", suffixes=(".h",))
    else:
        check_out_dir(args.c_dir, "--c")
    if args.poles not in ("modal", "paper") and not pathlib.Path(args.poles).is_file():
        raise Misuse(f"--poles {args.poles}: expected modal, paper or a file of poles (no such file)")
    if args.c_dir is not None and args.method.startswith("kalman-encoder"):
        raise Misuse(f"--c: the firmware runs reaction-force designs; {args.method} has no DOB/RFOB (use --rust)")
    if args.method.startswith("kalman") and args.poles != "modal":
        raise Misuse(f"--poles: the {args.method} design computes its gain from the noise model; give no poles")


def _bounds(setup: Any) -> tuple[tuple[float, float], tuple[float, float]] | None:
    """The set-up's encoder range and current limit as the firmware's bounds (an unset one stays open)."""
    if setup.position_bounds is None and setup.current_bounds is None:
        return None
    wide = (-1e30, 1e30)  # representable in the firmware's f32
    return (setup.position_bounds or wide, setup.current_bounds or wide)


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.commission import design_setup, design_summary
    from arso.setup_file import Setup

    setup = Setup.load(args.setup)
    design = design_setup(setup, args.method, args.poles, args.form)
    for line in design_summary(design).lines():
        print(line)
    written: list[pathlib.Path] = []
    if args.c_dir is not None:  # first: a C name it refuses leaves no other file behind
        from arso.export_c import to_c

        if design.dob is None:
            raise Misuse(f"--c: the firmware runs reaction-force designs; {args.method} has no DOB/RFOB (use --rust)")
        header = args.c_dir.suffix.lower() == ".h"
        directory = args.c_dir.parent if header else args.c_dir
        directory.mkdir(parents=True, exist_ok=True)
        named = {"name": args.c_dir.stem} if header else {}
        try:
            written.extend(to_c(design, directory, bounds=_bounds(setup), **named))
        except ValueError as exc:
            raise ValueError(f"--c {args.c_dir}: {exc}") from None
    args.out.write_text(design.to_json(), encoding="utf-8")
    written.insert(0, args.out)
    if args.rust is not None:
        written.append(design.to_rust(args.rust))
    say(args, f"{design.method} ({design.form} form, {design.nstates} states) for {args.setup}: wrote "
              + ", ".join(str(p) for p in written))
    return 0
