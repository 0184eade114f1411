"""What every ``arso`` command shares: one-line misuse errors, argument types, progress and output checks."""

from __future__ import annotations

import argparse
import math
import os
import pathlib
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, NoReturn, TypeVar

if TYPE_CHECKING:
    from types import ModuleType

    from arso.models import MassSpringChain
    from arso.rig_log import Log
    from arso.simulate import Estimator

__all__ = ["T_EVAL", "Misuse", "Parser", "add_output_options", "add_experiment_options", "add_figures_option", "best_arso_estimator", "check_experiment_options", "check_out_dir", "check_out_file", "existing_file",
           "fraction", "non_negative_int", "positive_float", "positive_int", "progress_bar", "progress_output", "pyplot", "show_progress", "say", "say_log"]

_Number = TypeVar("_Number", int, float)

#: Errors are measured after this time, so a run must be longer.
T_EVAL = 0.5


class Misuse(Exception):
    """A command was called wrongly (reported in one line, exit status 2)."""


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit status 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _number(text: str, convert: Callable[[str], _Number], accept: Callable[[_Number], bool], expected: str) -> _Number:
    """``convert(text)`` if ``accept`` takes it; else ArgumentTypeError ``"expected {expected}, got {text!r}"``."""
    try:
        value = convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
    if not accept(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    return _number(text, int, lambda value: value >= 1, "a positive whole number")


def non_negative_int(text: str) -> int:
    """A whole number >= 0."""
    return _number(text, int, lambda value: value >= 0, "a whole number >= 0")


def positive_float(text: str) -> float:
    """A finite number > 0."""
    return _number(text, float, lambda value: math.isfinite(value) and value > 0, "a positive number")


def fraction(text: str) -> float:
    """A number strictly between 0 and 1."""
    value = positive_float(text)
    if value >= 1:
        raise argparse.ArgumentTypeError(f"expected a fraction between 0 and 1, got {text!r}")
    return value


def existing_file(text: str) -> pathlib.Path:
    """A path to a file that exists."""
    path = pathlib.Path(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"no such file: {text!r}" if not path.exists() else f"not a file: {text!r}")
    return path


def _writable_parent(path: pathlib.Path, option: str) -> None:
    parent = path.parent if str(path.parent) else pathlib.Path(".")
    probe = parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise Misuse(f"{option} {path}: {probe} is a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise Misuse(f"{option} {path}: cannot write in {probe}")
    _can_create_in(probe, path, option)


def _can_create_in(directory: pathlib.Path, path: pathlib.Path, option: str) -> None:
    """Create and remove a scratch directory in ``directory``: ``os.access`` says yes to root everywhere,
    also on ``/proc`` or a read-only mount, and the command would then fail only after its work."""
    try:
        tempfile.TemporaryDirectory(dir=directory, prefix=".arso-probe-").cleanup()
    except OSError as exc:
        raise Misuse(f"{option} {path}: cannot create anything in {directory} ({exc.strerror or exc})") from None


def check_out_file(path: pathlib.Path | None, option: str = "--out", suffixes: tuple[str, ...] = ()) -> None:
    """Refuse, before any work, an output file that cannot be written (or has the wrong suffix).

    A missing parent directory passes as creatable: ``arso.cli.main`` creates it once every
    check has passed, so that every writer can open the file.
    """
    if path is None:
        return
    if path.is_dir():
        raise Misuse(f"{option} {path}: is a directory, expected a file name")
    if suffixes and path.suffix.lower() not in suffixes:
        raise Misuse(f"{option} {path}: expected a file ending in {' or '.join(suffixes)}")
    _writable_parent(path, option)


def check_out_dir(path: pathlib.Path | None, option: str = "--out") -> None:
    """Refuse, before any work, an output directory that cannot be created or written."""
    if path is None:
        return
    if path.exists() and not path.is_dir():
        raise Misuse(f"{option} {path}: is a file, expected a directory")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise Misuse(f"{option} {path}: cannot write in this directory")
        _can_create_in(path, path, option)
        return
    _writable_parent(path, option)


def add_output_options(parser: argparse.ArgumentParser) -> None:
    """``--quiet`` and ``--progress``, on every command."""
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no notes; only results and errors")
    parser.add_argument("--progress", action="store_true",
                        help="draw a progress bar even when standard error is not a terminal")


def add_figures_option(parser: argparse.ArgumentParser, figures: str) -> None:
    """``--no-figures``, one name on every command that draws figures by default (``figures`` says which)."""
    parser.add_argument("--no-figures", action="store_true",
                        help=f"draw and write no figures ({figures}); the printed results are the same")


def add_experiment_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--duration``, ``--no-identify`` and ``--jobs`` of the commands that run the comparison experiment."""
    parser.add_argument("--duration", type=positive_float, default=2.0,
                        help=f"length of each run in s, more than {T_EVAL:g} (default 2)")
    parser.add_argument("--no-identify", action="store_true", help="leave out the identified-then-ARSO method (faster)")
    parser.add_argument("--jobs", type=positive_int, default=None,
                        help="worker processes (default: the number of cores); results do not depend on it")


def check_experiment_options(args: argparse.Namespace) -> None:
    """Refuse ``--out`` that cannot be written and a ``--duration`` not longer than :data:`T_EVAL`."""
    check_out_dir(args.out)
    if args.duration <= T_EVAL:
        raise Misuse(f"--duration {args.duration:g}: must exceed {T_EVAL:g} s (errors are measured after {T_EVAL:g} s)")


def best_arso_estimator(args: argparse.Namespace) -> tuple[MassSpringChain, float, Estimator]:
    """The chain, sample time and best ARSO estimator of ``--setup``, or of the paper's chain at 1 kHz without it."""
    from arso.compare import estimators
    from arso.paper import BEST_ARSO, paper_chain

    if args.setup is not None:
        from arso.setup_file import Setup

        setup = Setup.load(args.setup)
        best = estimators(setup.chain, setup.sample_time, noise=setup.noise, dob=setup.dob, rfob=setup.rfob,
                          include=[BEST_ARSO])[0]
        return setup.chain, setup.sample_time, best
    chain = paper_chain()
    return chain, 1e-3, estimators(chain, include=[BEST_ARSO])[0]


def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the non-interactive Agg backend (the commands only write files)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def show_progress(args: argparse.Namespace) -> bool:
    """A progress bar is drawn on a terminal, or when asked with ``--progress``; never with ``--quiet``."""
    if getattr(args, "quiet", False):
        return False
    return bool(getattr(args, "progress", False) or sys.stderr.isatty())


def say(args: argparse.Namespace, text: str) -> None:
    """A note on standard output, left out with ``--quiet``."""
    if not getattr(args, "quiet", False):
        print(text, flush=True)


def say_log(args: argparse.Namespace, log: Log) -> None:
    """The log's size and timing as :func:`say` notes them: samples, sample time and jitter."""
    say(args, f"{log.path}: {log.nsamples} samples at {log.sample_time:.6g} s, "
              f"timing jitter {log.jitter:.3g} s (largest deviation from the median interval)")


class _LineFrames:
    """A stderr stand-in for redirected output: tqdm's ``\\r`` frames become whole lines, at most one every few seconds."""

    def __init__(self, stream: Any, interval: float = 2.0) -> None:
        self.stream = stream
        self.interval = interval
        self.pending = ""
        self.last = -math.inf

    def write(self, text: str) -> int:
        import time

        if "\r" not in text:
            self.flush_frame()
            return int(self.stream.write(text))
        frame = text.replace("\r", "").strip()
        if frame:
            self.pending = frame
            now = time.monotonic()
            if now - self.last >= self.interval:
                self.flush_frame()
                self.last = now
        return len(text)

    def flush_frame(self) -> None:
        if self.pending:
            self.stream.write(self.pending + "\n")
            self.pending = ""

    def flush(self) -> None:
        self.stream.flush()

    def isatty(self) -> bool:
        return False


@contextmanager
def progress_output(args: argparse.Namespace) -> Iterator[bool]:
    """Whether to draw progress bars; with ``--progress`` on a redirected stderr, bars are written as lines."""
    enabled = show_progress(args)
    if not enabled or sys.stderr.isatty():
        yield enabled
        return
    frames = _LineFrames(sys.stderr)
    saved, sys.stderr = sys.stderr, frames
    try:
        yield True
    finally:
        frames.flush_frame()
        sys.stderr = saved


@contextmanager
def progress_bar(args: argparse.Namespace, total: int, desc: str) -> Iterator[Any]:
    """A tqdm bar on standard error (see :func:`show_progress`); ``bar.update(n)`` is a no-op when hidden."""
    from tqdm import tqdm

    with progress_output(args) as enabled:
        bar = tqdm(total=total, desc=desc, disable=not enabled, file=sys.stderr, leave=False, dynamic_ncols=True)
        try:
            yield bar
        finally:
            if enabled:
                bar.refresh()  # fast updates are throttled: the last line written must show where it stopped
            bar.close()
