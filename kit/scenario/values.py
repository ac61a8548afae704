"""Checking one value against its row of the table, and dotted overrides.

Every message describes a value in at most about 60 characters
(:func:`describe`), so a huge or deeply aliased value never builds a huge
string.

Examples
--------
>>> check_override("model.omega", 25)
25
>>> apply_overrides({"model": {"k": 0.5}}, {"model.omega": 25, "seed": 3})
{'model': {'k': 0.5, 'omega': 25}, 'seed': 3}
>>> check_override("model.omega", 500)
Traceback (most recent call last):
...
kit.errors.KitError: model.omega=500: must be in [1, 120] deg, got 500 (kit.scenario...
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from collections.abc import Mapping
from typing import Any

from kit.errors import KitError
from kit.params import LONG_BITS, show
from kit.scenario.fields import FIELD, MAX_MAGNITUDE, MAX_TEXT, Field, bounds

__all__ = [
    "Bad",
    "check",
    "describe",
    "show",
    "text",
    "check_override",
    "apply_overrides",
    "set_path",
    "steps_of",
    "Plain",
]

#: A value of parsed YAML (None, bool, int, float, str, list, dict) or of a
#: dotted override: what :func:`check` narrows to the kind of its field.
Plain = Any


class Bad:
    """A YAML scalar that is no plain value (``!!int abc``, 5000 digits)."""

    def __init__(self, what: str):
        self.what = what

    def __repr__(self) -> str:
        return self.what


def text(value: object, n: int = 200) -> str:
    """``str(value)`` for a message: cut to ``n`` characters, control
    characters escaped (``\\x1b``), so no escape sequence reaches a terminal."""
    s = str(value)
    s = s if len(s) <= n else s[: n - 3] + "..."
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in s)


def describe(value: object) -> str:
    """What ``value`` is, in words, for a message."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({str(value).lower()})"
    if isinstance(value, Bad):
        return value.what
    for types, word in ((dict, "a mapping"), (list, "a list"), (str, "a string")):
        if isinstance(value, types):
            return f"{word} ({show(value)})" if types is str else word
    if isinstance(value, int | float):
        return f"a number ({show(value)})"
    return f"a {type(value).__name__}"


def check(f: Field, value: object, quoted: bool = True) -> tuple[Plain, str | None]:
    """``(value, None)`` if ``value`` suits field ``f``, else ``(None, message)``.

    ``quoted``: the value was written in quotes (or may have been), which
    earns a string that reads as a number the hint to drop them.
    """
    if f.kind in ("int", "float"):
        return _number(f, value, quoted)
    if f.kind == "bool":
        ok = isinstance(value, bool)
        return (
            (value, None)
            if ok
            else (None, f"must be true or false, got {describe(value)}")
        )
    if not isinstance(value, str):
        hint = ""
        if isinstance(value, bool):
            hint = " (YAML reads yes/no/on/off as booleans: put the word in quotes)"
        return None, f"must be a string, got {describe(value)}{hint}"
    if len(value) > MAX_TEXT:
        return None, f"is {len(value)} characters long; at most {MAX_TEXT}"
    if any("\ud800" <= c <= "\udfff" for c in value):
        return None, "holds a lone surrogate (not text): write the name in UTF-8"
    if f.kind == "choice":
        value = dict(f.aliases).get(value, value)
        if value not in f.choices:
            close = difflib.get_close_matches(value, list(f.choices), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            return None, (
                f"must be one of {', '.join(f.choices)}, got {show(value)}{hint}"
            )
    return value, None


def _number(f: Field, value: object, quoted: bool) -> tuple[Plain, str | None]:
    want = "an integer" if f.kind == "int" else "a number"
    if isinstance(value, bool) or not isinstance(value, int | float):
        hint = ""
        if isinstance(value, str) and quoted:
            try:
                float(value)
                hint = " (write it without quotes)"
            except ValueError:
                pass
        return None, f"must be {want}, got {describe(value)}{hint}"
    if f.kind == "int" and not isinstance(value, int):
        return None, f"must be an integer, got {show(value)}"
    if isinstance(value, int) and abs(value) > 2**63:
        if value.bit_length() >= LONG_BITS:  # (str() of it would raise)
            return None, f"must be {want} of at most 19 digits, got {show(value)}"
        n = len(str(abs(value)))
        return None, f"must be {want} of at most 19 digits, got one of {n} digits"
    if not math.isfinite(value):
        return None, f"must be a finite number, got {value!r}"
    lo_x, hi_x = "lo" in f.open, "hi" in f.open
    below = f.lo is not None and (value <= f.lo if lo_x else value < f.lo)
    above = f.hi is not None and (value >= f.hi if hi_x else value > f.hi)
    if below or above:
        unit = f" {f.unit}" if f.unit else ""
        note = " (kit.scenario.LIMITS)" if f.limit else ""
        return None, f"must be {bounds(f)}{unit}, got {value!r}{note}"
    if abs(value) > MAX_MAGNITUDE:
        return None, f"must be within +-{MAX_MAGNITUDE:g}, got {value!r}"
    return value, None


def _field(path: str) -> Field:
    template = re.sub(r"\[\d+\]", "[]", path)
    if template not in FIELD or FIELD[template].kind in ("list", "mapping"):
        close = difflib.get_close_matches(template, list(FIELD), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise KitError(f"{path}: not a field of a scenario that can be set{hint}")
    return FIELD[template]


def check_override(path: str, value: object) -> Plain:
    """Check ``value`` for the dotted field ``path`` (``"model.omega"``) alone;
    the value, or :class:`KitError` ``"path=value: what is wrong"``.

    Points and polygons are checked as lists of numbers; the rules between
    fields are checked when the whole scenario is built
    (:func:`apply_overrides`, then :func:`kit.scenario.from_dict`).
    """
    f = _field(path)
    if f.kind in ("point", "polygon"):
        points = [value] if f.kind == "point" else value
        ok = isinstance(points, list) and all(
            isinstance(p, list | tuple)
            and len(p) == 2
            and all(_number(Field(path, "float"), v, False)[1] is None for v in p)
            for p in points
        )
        if not ok:
            raise KitError(f"{path}={show(value)}: must be a {f.kind} of numbers")
        return value
    if f.kind == "material":
        f = Field(path, "str")
    checked, problem = check(f, value)
    if problem:
        raise KitError(f"{path}={show(value)}: {problem}")
    return checked


def apply_overrides(data: dict[str, Any], overrides: Mapping[str, object]) -> dict:
    """A copy of the scenario mapping ``data`` with each dotted override set
    (``{"model.omega": 25}``) by :func:`set_path`, each value checked first by
    :func:`check_override` (a sweep sets its values unchecked and checks the
    whole scenario instead: :func:`kit.sweep.paths.resolve`)."""
    out = data if isinstance(data, dict) else {}
    for path, value in overrides.items():
        check_override(str(path), value)
        out = set_path(out, str(path), value)
    return out if overrides else copy.deepcopy(out)


def steps_of(path: str) -> list[str | int]:
    """The keys and list indices of a field path (``a.b[0]`` -> a, b, 0).

    >>> steps_of("robot.scans[0].heading")
    ['robot', 'scans', 0, 'heading']
    """
    return [
        int(p[1:-1]) if p.startswith("[") else p
        for p in re.findall(r"\[\d+\]|[^.\[\]]+", path)
    ]


def _join(steps: list[str | int]) -> str:
    """The field path of ``steps`` (:func:`steps_of` undone)."""
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out


def set_path(data: dict[str, Any], path: str, value: object) -> dict[str, Any]:
    """A copy of the scenario mapping ``data`` with the field ``path`` set to
    ``value`` (a copy too); ``data`` is left as it was.

    The one setter of a dotted path, for :func:`apply_overrides` and a sweep's
    overrides (:func:`kit.sweep.paths.apply`).  Missing (or null) sections are
    created; ``[i]`` needs an existing list item; a step into something that
    is not a mapping (``model: 5``) is a :class:`KitError`.  The value is not
    checked here: :func:`check_override` checks one value alone,
    :func:`kit.scenario.from_dict` the whole scenario.

    Examples
    --------
    >>> set_path({"model": {"k": 0.9}}, "model.omega", 20)
    {'model': {'k': 0.9, 'omega': 20}}
    >>> set_path({"robot": {"scans": [{"start": [1, 1]}]}}, "robot.scans[0].heading", 9)
    {'robot': {'scans': [{'start': [1, 1], 'heading': 9}]}}
    >>> set_path({}, "robot.scans[0].heading", 90)
    Traceback (most recent call last):
    ...
    kit.errors.KitError: robot.scans has no item [0]
    >>> set_path({"model": 5}, "model.omega", 20)
    Traceback (most recent call last):
    ...
    kit.errors.KitError: model is not a mapping, cannot set 'omega' in it
    """
    out = copy.deepcopy(data)
    node: Any = out
    steps = steps_of(path)
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        where = _join(steps[:i]) or "the scenario"
        if isinstance(step, int):
            if not isinstance(node, list) or not -len(node) <= step < len(node):
                raise KitError(f"{where} has no item [{step}]")
        elif not isinstance(node, dict):
            raise KitError(f"{where} is not a mapping, cannot set {step!r} in it")
        elif not last and node.get(step) is None:
            node[step] = {}
        if last:
            node[step] = copy.deepcopy(value)
        else:
            node = node[step]
    return out
