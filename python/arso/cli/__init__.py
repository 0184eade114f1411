"""The ``arso`` command, one module per sub-command.

Simulation: ``paper``, ``compare``, ``robustness``, ``control``. Commissioning a rig: ``excite``,
``identify``, ``design``, ``estimate``, ``validate``.

Every command has ``--quiet`` and ``--progress`` (a bar is drawn on a terminal, or with
``--progress``; never into a redirected stream as ``\\r`` frames). Exit status: 0 done, 1 the
work failed (a bad log or set-up file, a design that cannot be made; one line on standard
error), 2 misuse (one line on standard error, checked before any work), 3 ``validate``
found an error above ``--max-error``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings
from collections.abc import Callable, Sequence
from types import ModuleType
from typing import Any

from arso.cli import compare, control, design, estimate, excite, identify, paper, robustness, validate
from arso.cli._common import Misuse, Parser

__all__ = ["main", "COMMANDS"]

#: The sub-commands, in help order.
COMMANDS: dict[str, ModuleType] = {
    "paper": paper, "compare": compare, "robustness": robustness, "excite": excite, "identify": identify,
    "design": design, "estimate": estimate, "validate": validate, "control": control,
}


#: Options naming an output file (or directory) whose parent directory may not exist yet.
_OUTPUT_FILES = ("out", "plot", "rust", "c_dir", "report")


def _version() -> str:
    import arso

    version = getattr(arso, "__version__", None)
    if version is None:
        from importlib.metadata import version as installed_version

        version = installed_version("arso")
    return str(version)


def _parser() -> argparse.ArgumentParser:
    parser = Parser(prog="arso", description="Sensorless state estimation of flexible plants: the paper's experiment "
                                             "in simulation, and commissioning on your own rig.")
    parser.add_argument("--version", action="version", version=f"arso {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="{" + ",".join(COMMANDS) + "}")
    for module in COMMANDS.values():
        module.register(sub)
    return parser


def _one_line_warning(command: str) -> Callable[..., None]:
    """A ``warnings.showwarning`` that writes one line naming the command, not the source line that warned."""

    def show(message: Warning | str, category: type[Warning], filename: str, lineno: int, file: Any = None,
             line: str | None = None) -> None:
        print(f"arso {command}: warning: {message}", file=sys.stderr if file is None else file)

    return show


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``arso`` console script.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        Exit status (see the module notes).
    """
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version and argparse's one-line misuse errors
        return exc.code if isinstance(exc.code, int) else 2
    command = COMMANDS[args.command]
    try:
        command.check(args)
    except Misuse as exc:
        print(f"arso {args.command}: error: {exc}", file=sys.stderr)
        return 2
    # The checks let a missing directory pass as creatable; create it now, not before a refusal.
    for option in _OUTPUT_FILES:
        path = getattr(args, option, None)
        if isinstance(path, pathlib.Path):
            path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warning(args.command)
            return int(command.run(args))
    except Misuse as exc:
        print(f"arso {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as exc:
        print(f"arso {args.command}: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
