"""``arso estimate``: run a design's Rust runtime on a log; write t, x1, v1, ..., xN, vN, f_reac, status in SI units."""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

from arso.cli._common import add_output_options, check_out_file, existing_file, progress_bar, pyplot, say

__all__ = ["register", "run", "load_inputs"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("estimate", help="run an estimator on a log; write the estimates as CSV (SI units)")
    p.add_argument("design", type=existing_file, metavar="DESIGN", help="design file (.json, from arso design)")
    p.add_argument("log", type=existing_file, metavar="LOG", help="log (.csv or .npz)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="estimates to write (.csv)")
    p.add_argument("--setup", type=existing_file, metavar="SETUP",
                   help="set-up file whose [log] section reads the log and whose bounds the runtime applies "
                        "(default: columns t, x_a, i_a in s, m, A)")
    p.add_argument("--plot", type=pathlib.Path, metavar="FILE.png", help="also plot the estimates")
    p.add_argument("--dtype", choices=("float64", "float32"), default="float64", help="runtime scalar (default float64)")
    p.add_argument("--all-states", action="store_true", help="also write the design's other observer states")
    p.add_argument("--allow-gaps", action="store_true",
                   help="pass gaps, NaN and empty cells to the runtime as rejected samples instead of refusing the log")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    check_out_file(args.out, suffixes=(".csv",))
    check_out_file(args.plot, "--plot", suffixes=(".png", ".pdf", ".svg"))


def load_inputs(args: argparse.Namespace) -> tuple[Any, Any, Any]:
    """The design, the set-up (given, or made from the design) and the log, as read_log checked it.

    The log's current is checked against the design's chain by :func:`arso.estimate` and
    :func:`arso.validate`, which the commands call.
    """
    from arso.export import from_json
    from arso.rig_log import MissingColumnError, read_log
    from arso.setup_file import Setup

    try:
        design = from_json(args.design.read_text(encoding="utf-8"))
    except ValueError as exc:
        raise ValueError(f"{args.design}: {exc} (expected a design file from arso design)") from None
    if not hasattr(design, "plant_columns"):
        raise ValueError(f"{args.design}: not an estimator design (from arso design)")
    if args.setup is not None:
        setup = Setup.load(args.setup)
    elif design.chain is not None:
        setup = Setup(design.sample_time, design.chain, encoder_resolution=1e-6)
    else:
        raise ValueError(f"{args.design}: the design carries no chain; give --setup")
    if abs(setup.sample_time - design.sample_time) > 0.01 * design.sample_time:
        raise ValueError(f"{args.setup}: sample_time {setup.sample_time:g} s, the design's is {design.sample_time:g} s")
    try:
        log = read_log(args.log, setup, allow_gaps=getattr(args, "allow_gaps", False))
    except MissingColumnError as exc:
        if args.setup is not None:
            raise
        raise MissingColumnError(exc.path, exc.missing, exc.available,
                                 remedy="no --setup was given: give the set-up file whose [log] section maps them") from None
    return design, setup, log


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.commission import estimate

    with progress_bar(args, 3 if args.plot is None else 4, "arso estimate") as bar:
        design, setup, log = load_inputs(args)
        bar.update(1)
        est = estimate(design, log, args.dtype, setup=setup if args.setup is not None else None)
        bar.update(1)
        est.write_csv(args.out, all_states=args.all_states)
        bar.update(1)
        written = [str(args.out)]
        if args.plot is not None:
            from arso.rig_plots import plot_estimate

            plt = pyplot()
            fig = plot_estimate(est)
            fig.savefig(args.plot, dpi=110)
            plt.close(fig)
            written.append(str(args.plot))
            bar.update(1)
    from arso import status_codes

    clamped = int((est.status == status_codes()["Clamped"]).sum())  # a wrong [log] scale shows here too
    bounds = f", {clamped} clamped to the set-up's bounds" if clamped else ""
    say(args, f"{log.nsamples} samples ({int(est.rejected.sum())} rejected{bounds}), timing jitter {log.jitter:.3g} s: "
              f"wrote {', '.join(written)}")
    return 0
