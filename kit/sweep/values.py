"""The values of a sweep file: seeds, the values of an axis (without
repeats: :func:`distinct`), and a value's check by its row alone (:func:`alone`).

Examples
--------
>>> seeds_of("1..4", "seeds"), seeds_of(3, "seeds")
([1, 2, 3, 4], [3])
>>> values_of({"from": 20, "to": 30, "step": 5}, "axes.model.omega")
[20, 25, 30]
"""

from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING, Any

from kit.errors import KitError
from kit.scenario.fields import FIELD
from kit.scenario.values import Plain, check, describe
from kit.sweep.paths import value_key

if TYPE_CHECKING:
    from kit.sweep.reader import Problems

__all__ = ["seeds_of", "values_of", "alone", "distinct", "MAX_VALUES"]

#: Most values of one axis or seeds.
MAX_VALUES = 10_000

_kind = describe  # "a string ('x')", "a list", ... as the scenario checker says
_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")


def _int_range(value: str, path: str) -> list[int]:
    """The integers of ``"a..b"``, both ends included."""
    m = _RANGE.match(value)
    if not m:
        raise KitError(f'{path}: a range is written "1..8", got {value!r}')
    a, b = int(m.group(1)), int(m.group(2))
    if b < a:
        raise KitError(f"{path}: {value!r} is empty (the end is below the start)")
    if b - a + 1 > MAX_VALUES:
        raise KitError(
            f"{path}: {value!r} has {b - a + 1} values; at most {MAX_VALUES}"
        )
    return list(range(a, b + 1))


def seeds_of(value: object, path: str) -> list[int]:
    """Seeds from an integer, a list of integers or ``"a..b"`` (inclusive)."""
    if isinstance(value, str):
        value = _int_range(value, path)
    if isinstance(value, int) and not isinstance(value, bool):
        value = [value]
    if not isinstance(value, list) or not value:
        raise KitError(
            f'{path}: must be a list of integers, an integer or a range "1..8", '
            f"got {_kind(value) if value != [] else 'an empty list'}"
        )
    if len(value) > MAX_VALUES:
        raise KitError(f"{path}: has {len(value)} seeds; at most {MAX_VALUES}")
    for i, s in enumerate(value):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise KitError(f"{path}[{i}]: a seed is an integer >= 0, got {s!r}")
    seen: set[int] = set()
    for s in value:  # (one pass: a list.count per seed is quadratic)
        if s in seen:
            raise KitError(f"{path}: seed {s} is listed twice")
        seen.add(s)
    return list(value)


def _number(value: object, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise KitError(f"{what}: must be a number, got {_kind(value)}")
    if not math.isfinite(value):
        raise KitError(f"{what}: must be a finite number, got {value!r}")
    return value


def values_of(value: object, path: str) -> list[Plain]:
    """An axis's values: a list, ``"a..b"`` or ``{from:, to:, step: | num:}``.

    Ranges include both ends; ``step`` values are rounded to 12 decimals so that
    ``0.1`` steps give ``0.3``, not ``0.30000000000000004``.

    Examples
    --------
    >>> values_of({"from": 0.1, "to": 0.3, "step": 0.1}, "a")
    [0.1, 0.2, 0.3]
    >>> values_of({"from": 0, "to": 1, "num": 3}, "a")
    [0.0, 0.5, 1.0]
    """
    if isinstance(value, str) and _RANGE.match(value):
        return _int_range(value, path)
    if isinstance(value, dict):
        extra = set(value) - {"from", "to", "step", "num"}
        if extra or "from" not in value or "to" not in value:
            raise KitError(
                f"{path}: a range is {{from: A, to: B, step: S}} or "
                f"{{from: A, to: B, num: N}}, got keys {', '.join(map(str, value))}"
            )
        a = _number(value["from"], f"{path}.from")
        b = _number(value["to"], f"{path}.to")
        if ("step" in value) == ("num" in value):
            raise KitError(f"{path}: give one of step: or num:")
        if "num" in value:
            n = value["num"]
            if (
                isinstance(n, bool)
                or not isinstance(n, int)
                or not 1 <= n <= MAX_VALUES
            ):
                raise KitError(f"{path}.num: must be an integer in [1, {MAX_VALUES}]")
            if n == 1:
                return [float(a)]
            return [round(a + (b - a) * i / (n - 1), 12) for i in range(n)]
        step = _number(value["step"], f"{path}.step")
        if step == 0 or (b - a) / step < 0:
            raise KitError(f"{path}.step: {step!r} does not lead from {a!r} to {b!r}")
        n = math.floor((b - a) / step + 1e-9) + 1
        if n > MAX_VALUES:
            raise KitError(f"{path}: has {n} values; at most {MAX_VALUES}")
        out = [round(a + i * step, 12) for i in range(n)]
        ints = all(isinstance(v, int) for v in (a, b, step))
        return [int(v) for v in out] if ints else out
    if not isinstance(value, list) or not value:
        raise KitError(
            f"{path}: must be a list of values or a range ({{from:, to:, step:}}), "
            f"got {_kind(value) if value != [] else 'an empty list'} "
            "(a setting of every run goes under set:)"
        )
    if len(value) > MAX_VALUES:
        raise KitError(f"{path}: has {len(value)} values; at most {MAX_VALUES}")
    return list(value)


#: The scenario sections whose plain fields the builder checks by their row of
#: the table alone (:meth:`kit.scenario.build.Builder.section`).
BY_ROW = ("", "grid", "sensor", "model", "robot")
#: The kinds of field whose row's check (:func:`kit.scenario.values.check`) is
#: the builder's whole check of a value.
PLAIN = ("int", "float", "bool", "str", "choice")


def alone(path: str, value: object, label: str) -> str | None:
    """The problem of ``path: value`` by its row of the table alone, worded as
    the scenario checker words it, or None (then the whole scenario is
    checked): a bad value is refused without building a scenario."""
    f = FIELD.get(path)
    if f is None or f.kind not in PLAIN or f.section not in BY_ROW or value is None:
        return None
    _, problem = check(f, value)
    return None if problem is None else f"{value!r}: {label}: {path}: {problem}"


def distinct(
    problems: Problems,
    paths: list[str],
    steps: list[tuple[Any, ...]],
    wheres: list[tuple[str, ...]],
) -> tuple[list[tuple[Any, ...]], list[tuple[str, ...]]]:
    """The steps of an axis (or zip group) without repeats, and their fields.

    A step listed again (``20`` and ``20.0`` are the same) is one problem of
    the axis, named at its first repeat; the repeats are dropped, so that
    nothing is checked or reported twice."""
    first: dict[str, str] = {}
    keep: list[tuple[tuple[Any, ...], tuple[str, ...]]] = []
    repeats: list[tuple[tuple[Any, ...], str, str]] = []
    for step, ws in zip(steps, wheres, strict=True):
        key = value_key(list(step))
        if key in first:
            repeats.append((step, ws[0], first[key]))
        else:
            first[key] = ws[0]
            keep.append((step, ws))
    if repeats:
        step, here, there = repeats[0]
        pairs = zip(paths, step, strict=True)
        desc = (
            repr(step[0])
            if len(step) == 1
            else ", ".join(f"{p}={v!r}" for p, v in pairs)
        )
        also = "in the range" if here == there else f"also {there}"
        n = len(repeats)
        more = f"; {n} steps repeat an earlier one" if n > 1 else ""
        problems.add(here, f"{desc} is listed twice ({also}){more}")
    return [step for step, _ in keep], [ws for _, ws in keep]
