"""The ``kit`` command.

Each sub-command lives in a module of this package that defines
``register(subparsers)``; it adds its parser and sets ``func`` to a function
taking the parsed arguments and returning an exit status.  Errors users can
cause are raised as :class:`kit.errors.KitError` and end here in one message
and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from pathlib import Path
from typing import NoReturn

from kit import __version__
from kit.errors import KitError
from kit.options import seed

#: Modules of ``kit.cli`` that define sub-commands, in the order ``--help`` lists them.
COMMANDS: list[str] = [
    "run",
    "grade",
    "scenario",
    "rig",
    "train",
    "sweep",
    "lab",
    "book",
]


def add_folder_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup, flag: str, help: str
) -> None:
    """Add the option ``flag DIR``: a folder (a Path), None when not given."""
    parser.add_argument(flag, type=Path, default=None, metavar="DIR", help=help)


#: The help of a rig's ``--seed`` (``kit rig emulate``, ``kit rig simavr``).
ECHO_SEED = "seed of the echoes (default: scenario's)"


def add_seed_option(
    parser: argparse.ArgumentParser | argparse._ArgumentGroup,
    help: str,
    default: int | None = None,
    metavar: str | None = None,
) -> None:
    """Add ``--seed`` (an integer >= 0, :func:`seed`)."""
    parser.add_argument(
        "--seed", type=seed, default=default, metavar=metavar, help=help
    )


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit status 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="kit",
        description=(
            "A teaching kit and simulator for sonar mapping robots, after Achour, "
            "Toumi and M'sirdi, 'Building environment maps using neural networks'."
        ),
        epilog="Run 'kit COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action="version", version=f"kit {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"kit.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    try:
        return int(args.func(args) or 0)
    except KitError as err:
        print(f"kit {args.command}: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"kit {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # `kit ... | head`: the reader left, nothing to say
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
