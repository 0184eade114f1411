"""``arso control``: a point-to-point move of the last mass under PD, PD + input shaping,
state feedback on the ARSO estimate, the encoder Kalman estimate and the true state, and
state feedback with integral action on the ARSO estimate."""

from __future__ import annotations

import argparse
import pathlib

from arso.cli._common import (Misuse, add_figures_option, add_output_options, best_arso_estimator, check_out_dir, existing_file, non_negative_int, positive_float,
                              positive_int, progress_bar, pyplot, say)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction) -> None:
    """Add the command to the ``arso`` parser."""
    p = sub.add_parser("control", help="vibration control: a move of the last mass under PD, input shaping and state "
                                       "feedback on the estimate")
    p.add_argument("--setup", type=existing_file, metavar="SETUP",
                   help="set-up file (TOML): its chain and sample time instead of the paper's")
    p.add_argument("--move", type=positive_float, default=0.002, help="move of the last mass, m (default 0.002)")
    p.add_argument("--move-time", type=positive_float, default=0.15, help="duration of the reference move, s (default 0.15)")
    p.add_argument("--duration", type=positive_float, default=1.5, help="simulated time, s (default 1.5)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the mismatch draw and the noise (default 0)")
    p.add_argument("--mismatch-set", type=positive_int, default=20,
                   help="±10%% plants for the robust-stability check (default 20)")
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/control"), help="where the figures go (default out/control)")
    add_figures_option(p, "move_nominal.png, move_mismatch.png, move_friction.png, move_noise.png")
    add_output_options(p)


def check(args: argparse.Namespace) -> None:
    """Refuse bad options before any work."""
    if not args.no_figures:  # --out holds the figures only
        check_out_dir(args.out)
    if args.duration <= args.move_time:
        raise Misuse(f"--duration {args.duration:g}: must exceed --move-time {args.move_time:g} s (the move must end within the run)")


def run(args: argparse.Namespace) -> int:
    """Run the command."""
    from arso.paper import BEST_ARSO
    from arso.vibration import format_table, plot_moves, vibration_runs, vibration_study

    chain, ts, best = best_arso_estimator(args)
    design = getattr(best, "design")  # noqa: B009 - a DesignEstimator; the Estimator protocol has no design
    say(args, f"moving the last mass {1e3 * args.move:g} mm in {args.move_time:g} s; state feedback on {BEST_ARSO} ...")
    with progress_bar(args, vibration_runs(args.mismatch_set), "arso control") as bar:
        study = vibration_study(chain, design, move=args.move, move_time=args.move_time, duration=args.duration,
                                sample_time=ts, seed=args.seed, mismatch_set=args.mismatch_set, on_run=lambda: bar.update(1))
    print(format_table(study["table"]))
    fb_i = study["integral_feedback"]
    print(f"SF + I: integral gain K_i = {fb_i.K_i:.4g} A/(m s) on the last mass's estimated position error, "
          "conditional integration while saturated")
    shaper = study["shaper"]
    print(f"ZVD shaper on the PD loop's longest-ringing mode: {shaper['frequency_hz']:.3g} Hz, damping {shaper['damping']:.3g}")
    for controller, r in study["robust"].items():
        print(f"{controller}: true closed loop stable on {100 * r['stable_fraction']:.0f}% of {args.mismatch_set} "
              f"±10% plants, worst spectral radius {r['worst_spectral_radius']:.6f}")
    if not args.no_figures:
        plt = pyplot()
        args.out.mkdir(parents=True, exist_ok=True)
        for scenario in ("nominal", "mismatch", "friction", "noise"):
            fig = plot_moves(study, scenario)
            fig.savefig(args.out / f"move_{scenario}.png", dpi=110)
            plt.close(fig)
        say(args, f"wrote move_{{nominal,mismatch,friction,noise}}.png to {args.out}")
    return 0
