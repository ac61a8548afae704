"""Field paths on a scenario's raw mapping: set, look up, resolve, hash.

A field path is dotted, with ``[i]`` for an item of a list
(``robot.scans[0].heading``), in the scenario file's units.  :func:`resolve`
is the one check of a sweep's overrides: it applies them and builds the
scenario with :func:`kit.scenario.from_dict`.
"""

from __future__ import annotations

import copy
import hashlib
import json
import re

from kit import scenario as ks
from kit.errors import KitError

__all__ = ["apply", "lookup", "resolve", "scenario_hash", "steps_of"]


def steps_of(path: str) -> list[str | int]:
    """The keys and list indices of a field path (``a.b[0]`` -> a, b, 0)."""
    return [
        int(p[1:-1]) if p.startswith("[") else p
        for p in re.findall(r"\[\d+\]|[^.\[\]]+", path)
    ]


def apply(raw: dict, path: str, value) -> dict:
    """A copy of the scenario mapping ``raw`` with ``path`` set to ``value``.

    Missing sections are created; ``[i]`` needs an existing list item.

    Examples
    --------
    >>> apply({"model": {"k": 0.9}}, "model.omega", 20)
    {'model': {'k': 0.9, 'omega': 20}}
    >>> apply({"robot": {"scans": [{"start": [1, 1]}]}}, "robot.scans[0].heading", 90)
    {'robot': {'scans': [{'start': [1, 1], 'heading': 90}]}}
    """
    out = copy.deepcopy(raw)
    node = out
    steps = steps_of(path)
    for i, step in enumerate(steps):
        last = i == len(steps) - 1
        where = _join(steps[:i]) or "the scenario"
        if isinstance(step, int):
            if not isinstance(node, list) or not -len(node) <= step < len(node):
                raise KitError(f"{where} has no item [{step}]")
            if last:
                node[step] = copy.deepcopy(value)
            else:
                node = node[step]
            continue
        if not isinstance(node, dict):
            raise KitError(f"{where} is not a mapping, cannot set {step!r} in it")
        if last:
            node[step] = copy.deepcopy(value)
        else:
            if node.get(step) is None:
                node[step] = {}
            node = node[step]
    return out


def lookup(raw: dict, path: str, default=None):
    """The value at ``path`` in ``raw``, else the scenario table's default."""
    node = raw
    for step in steps_of(path):
        try:
            node = node[step]
        except (KeyError, IndexError, TypeError):
            break
    else:
        return node
    f = ks.FIELD.get(path)
    return default if f is None or f.default is None else f.default


def _join(steps) -> str:
    out = ""
    for s in steps:
        out += f"[{s}]" if isinstance(s, int) else (f".{s}" if out else s)
    return out


def resolve(raw: dict, overrides: dict, source: str):
    """Apply ``overrides`` (path -> value) to ``raw`` and validate the result.

    The one place a sweep checks a scenario: it returns ``(mapping,
    scenario)``, the resolved raw mapping and the :class:`kit.scenario.Scenario`
    that :func:`kit.scenario.from_dict` builds from it, or raises
    :class:`KitError` with the scenario checker's messages (each
    ``"<source>: <field>: <problem>"``).
    """
    mapping = raw
    for path, value in overrides.items():
        if not _same(lookup(mapping, path, _UNSET), value):  # no-ops leave it as is
            mapping = apply(mapping, path, value)
    return mapping, ks.from_dict(mapping, source=source)


_UNSET = object()


def _same(a, b) -> bool:
    """Equal values (20 and 20.0 are; true and 1 are not)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    numbers = isinstance(a, int | float) and isinstance(b, int | float)
    return (numbers or type(a) is type(b)) and a == b


def scenario_hash(mapping: dict) -> str:
    """Content hash of a resolved scenario mapping (16 hex digits of SHA-256).

    Examples
    --------
    >>> scenario_hash({"a": 1, "b": [1.5]}) == scenario_hash({"b": [1.5], "a": 1})
    True
    """
    text = json.dumps(_canonical(mapping), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _canonical(value):
    """Plain JSON data with whole floats as integers (20.0 is 20)."""
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_canonical(v) for v in value]
    if isinstance(value, float) and value.is_integer():
        return int(value)
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)
