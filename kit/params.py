"""Checks of the parameters the equations take, shared by their modules.

:mod:`kit.equations` (the sensor and the map) and :mod:`kit.learning`
(back-propagation) take scalars or arrays and broadcast; these helpers check a
parameter's range with a fast path for plain numbers (the grid calls the
equations on every reading, where NumPy's checks on a scalar would cost more
than the arithmetic) and turn a 0-d result back into a Python float.
:func:`number`, :func:`count` and :func:`flag` check the scalar parameters
of :class:`kit.grid.OccupancyGrid` and its methods, whose messages show the
value as given, cut short by :func:`show` (every message of the kit does).

Examples
--------
>>> positive("x", 2), result(np.asarray(0.5)), result(np.zeros(2)).tolist()
(2.0, 0.5, [0.0, 0.0])
>>> positive("x", [1.0, 0.0])
Traceback (most recent call last):
...
ValueError: x must be > 0, got [1. 0.]
"""

from __future__ import annotations

import math
import reprlib
from collections.abc import Callable
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Real", "check", "positive", "non_negative", "anywhere", "result", "number",
    "count", "flag",
]  # fmt: skip

#: What the equations return: a Python float for a scalar, else an array.
Real: TypeAlias = float | NDArray[np.float64]


def check(name: str, value: ArrayLike, ok: Callable[[Any], Any], expected: str) -> Real:
    """``value`` as a float or float array once ``ok(value)`` holds everywhere.

    Raises ``ValueError("NAME must be EXPECTED, got VALUE")`` otherwise (NaN
    never passes: ``ok`` is a comparison).
    """
    if isinstance(value, int | float) and not isinstance(value, bool):
        if ok(value):
            return float(value)
        raise ValueError(f"{name} must be {expected}, got {value}")
    array = np.asarray(value, dtype=float)
    if not np.all(ok(array)):
        raise ValueError(f"{name} must be {expected}, got {array}")
    return array


def positive(name: str, value: ArrayLike) -> Real:
    """``value`` checked > 0 (:func:`check`)."""
    return check(name, value, lambda v: v > 0, "> 0")


def non_negative(name: str, value: ArrayLike) -> Real:
    """``value`` checked >= 0 (:func:`check`)."""
    return check(name, value, lambda v: v >= 0, ">= 0")


def anywhere(cond: bool | np.bool_ | NDArray[np.bool_]) -> bool:
    """Whether a comparison of parameters holds anywhere: a comparison of
    plain numbers is a bool already (``np.any`` would cost more than the
    equation it guards).

    >>> anywhere(2.0 >= 1.0), anywhere(np.array([1.0, 3.0]) >= 2.0)
    (True, True)
    """
    return cond if isinstance(cond, bool) else bool(np.any(cond))


def result(x: ArrayLike) -> Any:
    """A Python float for a 0-d float result, the array otherwise.

    Typed ``Any``: the equations' callers use the result as a float or as an
    array depending on what they passed, which a union would make them check.
    """
    x = np.asarray(x)
    return float(x) if x.ndim == 0 and x.dtype.kind == "f" else x


_repr = reprlib.Repr()
_repr.maxstring = _repr.maxother = 40
_repr.maxlist = _repr.maxdict = _repr.maxtuple = 4
_repr.maxlevel = 3
#: Bits of the integers too long to write (Python refuses str() of an integer
#: beyond 4300 digits; 13,000 bits are about 3,900).
LONG_BITS = 13_000


def show(value: object) -> str:
    """``repr(value)``, cut to about 60 characters, control characters escaped.

    >>> show(10**400)
    '100000000000000000...0000000000000000000'
    """
    if isinstance(value, int) and value.bit_length() >= LONG_BITS:
        return "an integer of over 3900 digits"  # (repr() would raise)
    text = _repr.repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def number(
    name: str,
    value: Any,
    ok: Callable[[float], bool] | None = None,
    expected: str = "",
) -> float:
    """``value`` (anything a user passed) as a finite float, for which ``ok``
    holds if given; else ``ValueError("NAME must be EXPECTED, got VALUE")``.

    >>> number("cell", "0.2", lambda v: v > 0, "> 0 m")
    0.2
    >>> number("cell", 0, lambda v: v > 0, "> 0 m")
    Traceback (most recent call last):
    ...
    ValueError: cell must be > 0 m, got 0
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {show(value)}") from None
    except OverflowError:  # an integer beyond float range
        x = math.inf
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {show(value)}")
    if ok is not None and not ok(x):
        raise ValueError(f"{name} must be {expected}, got {show(value)}")
    return x


def flag(name: str, value: object) -> bool:
    """``value`` checked to be a bool (NumPy's included)."""
    if not isinstance(value, bool | np.bool_):
        raise ValueError(f"{name} must be True or False, got {show(value)}")
    return bool(value)


def count(name: str, value: Any) -> int:
    """``value`` checked to be a whole number >= 1 (not a bool)."""
    try:
        ok = not isinstance(value, bool) and int(value) == value and value >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be a whole number >= 1, got {show(value)}")
    return int(value)
