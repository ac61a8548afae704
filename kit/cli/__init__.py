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
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn

from kit import __version__
from kit.errors import KitError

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


def seed(text: str) -> int:
    """The type of a ``--seed N`` option: an integer >= 0, as NumPy's generators
    take (argparse says what is wrong and exits 2)."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def finite_float(text: str, lo: float | None = None, hi: float | None = None) -> float:
    """The type of every float option: a finite number (``nan``, ``inf`` and
    numbers beyond float range refused: argparse says so and exits 2), within
    ``[lo, hi]`` when given (see :func:`bounded`).

    Examples
    --------
    >>> finite_float("2.5")
    2.5
    >>> finite_float("nan")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a finite number, got 'nan'
    """
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        raise argparse.ArgumentTypeError(f"must be in [{lo:g}, {hi:g}], got {text!r}")
    return value


def bounded(lo: float, hi: float) -> Callable[[str], float]:
    """A :func:`finite_float` type within ``[lo, hi]`` (``type=bounded(0, 60)``)."""

    def number(text: str) -> float:
        return finite_float(text, lo, hi)

    number.__name__ = "number"  # argparse names the type in its message
    return number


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
