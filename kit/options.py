"""The types of the command line's numbers, for argparse.

One reading of a number for every option of ``kit`` and of the graders'
pytest plugin (which must not import the command line): a bad value is
argparse's one-line message and exit 2, never a traceback or a hang
(``nan``, ``inf`` and numbers beyond float range are refused).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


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


def seconds(text: str) -> float:
    """A time limit from the command line: a positive, finite number of seconds.

    Examples
    --------
    >>> seconds("2.5")
    2.5
    >>> seconds("0")
    Traceback (most recent call last):
    ...
    argparse.ArgumentTypeError: must be a positive number of seconds, got '0'
    """
    try:
        value = finite_float(text)
    except argparse.ArgumentTypeError:
        value = math.nan
    if not value > 0:
        raise argparse.ArgumentTypeError(
            f"must be a positive number of seconds, got {text!r}"
        )
    return value
