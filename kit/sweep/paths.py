"""Field paths on a scenario's raw mapping: set, look up, resolve, hash.

A field path is dotted, with ``[i]`` for an item of a list
(``robot.scans[0].heading``), in the scenario file's units.  :func:`resolve`
is the one check of a sweep's overrides: it applies them and builds the
scenario with :func:`kit.scenario.from_dict`.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from kit import scenario as ks
from kit.scenario.values import Plain, set_path, steps_of

__all__ = ["apply", "lookup", "resolve", "scenario_hash", "steps_of"]


#: A copy of a scenario mapping with one field path set: the scenario's one
#: setter (:func:`kit.scenario.values.set_path`; missing sections created,
#: ``[i]`` an existing item).  The sweep sets values unchecked: :func:`resolve`
#: checks the whole scenario, so each message names the sweep file's line.
apply = set_path


def lookup(raw: dict[str, Any], path: str, default: object = None) -> Plain:
    """The value at ``path`` in ``raw``, else the scenario table's default."""
    node: Any = raw
    for step in steps_of(path):
        try:
            node = node[step]
        except (KeyError, IndexError, TypeError):
            break
    else:
        return node
    f = ks.FIELD.get(path)
    return default if f is None or f.default is None else f.default


def resolve(
    raw: dict[str, Any], overrides: dict[str, Plain], source: str
) -> tuple[dict[str, Any], ks.Scenario]:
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


def _same(a: object, b: object) -> bool:
    """Equal values (20 and 20.0 are; true and 1 are not)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    numbers = isinstance(a, int | float) and isinstance(b, int | float)
    return (numbers or type(a) is type(b)) and a == b


def scenario_hash(mapping: dict[str, Any]) -> str:
    """Content hash of a resolved scenario mapping (16 hex digits of SHA-256).

    Examples
    --------
    >>> scenario_hash({"a": 1, "b": [1.5]}) == scenario_hash({"b": [1.5], "a": 1})
    True
    """
    text = json.dumps(_canonical(mapping), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _canonical(value: object) -> Plain:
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
