"""``arso excite``: the reference trajectory to play through the rig's own position loop for identification."""

from __future__ import annotations

import argparse
import math
import pathlib
import warnings

from arso.cli._common import Misuse, add_output_options, check_out_file, existing_file, positive_float, progress_bar, say

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("excite", help="write a chirp reference (t, r, v_r) for identification; print the peak current it needs",
                       description="Writes a linear chirp with smooth 5 %% end tapers, sampled at the set-up's sample time, as CSV "
                                   "with the columns t (s), r (m) and v_r (m/s). Play it through the drive's own position "
                                   "loop and log t, encoder and commanded current.")
    p.add_argument("setup", type=existing_file, metavar="SETUP", help="set-up file (TOML)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="reference file to write (.csv)")
    p.add_argument("--duration", type=positive_float, default=3.0, help="length in s (default 3)")
    p.add_argument("--amplitude", type=positive_float, default=2e-3, help="amplitude in m (default 2e-3)")
    p.add_argument("--band", type=positive_float, nargs=2, default=[0.5, 60.0], metavar=("F0", "F1"),
                   help="swept band in Hz (default 0.5 60)")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_out_file(args.out, suffixes=(".csv",))
    if not args.band[0] < args.band[1]:
        raise Misuse(f"--band {args.band[0]:g} {args.band[1]:g}: the start frequency must be below the end frequency")


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso._log_duration import identification_duration
    from arso.excitation import excitation
    from arso.identify_rig import HOLDOUT
    from arso.setup_file import Setup

    setup = Setup.load(args.setup)
    with progress_bar(args, 2, "arso excite") as bar:
        try:
            e = excitation(setup, args.duration, args.amplitude, (args.band[0], args.band[1]))
        except ValueError as exc:
            raise Misuse(str(exc)) from None
        bar.update(1)
        e.write(args.out)
        bar.update(1)
    print(f"peak current if the loop tracks the reference exactly: {e.peak_current:.3g} A ({e.peak_force:.3g} N)")
    if setup.max_current is not None and e.peak_current > setup.max_current:
        warnings.warn(f"above the set-up's max_current {setup.max_current:g} A: lower --amplitude or the band's top",
                      stacklevel=1)
    needed = identification_duration(setup, HOLDOUT)
    if e.duration < needed.seconds:
        warnings.warn(f"{e.duration:g} s is too short: {needed.purpose} needs at least {needed.seconds:.3g} s "
                      f"({needed.reason}); raise --duration", stacklevel=1)
    modes = setup.chain.natural_frequencies("plant") / (2 * math.pi)
    missed = [f for f in modes if not e.band[0] <= f <= e.band[1]]
    if missed:
        warnings.warn(f"the band {e.band[0]:g}-{e.band[1]:g} Hz misses the chain's mode(s) at "
                      f"{', '.join(f'{f:.3g}' for f in missed)} Hz (data sheet, actuator held): identification may not "
                      f"determine them; widen --band", stacklevel=1)
    say(args, f"wrote {len(e.t)} samples ({e.duration:g} s, chirp {e.band[0]:g}-{e.band[1]:g} Hz, "
              f"{1e3 * e.amplitude:g} mm) to {args.out}")
    return 0
