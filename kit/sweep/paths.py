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

__all__ = [
    "apply",
    "lookup",
    "overridden",
    "resolve",
    "scenario_hash",
    "steps_of",
    "value_key",
]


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
    ``"<source>: <field>: <problem>"``).  It checks as ``kit validate`` does:
    the world is not built, so checking a sweep runs no code of a world named
    by a dotted path (its runs import it).
    """
    mapping = overridden(raw, overrides)
    return mapping, ks.from_dict(mapping, source=source, build_world=False)


def overridden(raw: dict[str, Any], overrides: dict[str, Plain]) -> dict[str, Any]:
    """``raw`` with ``overrides`` applied, unchecked (an override that leaves a
    field as it is leaves the mapping as it is: the same content hash)."""
    mapping = raw
    for path, value in overrides.items():
        if not _same(lookup(mapping, path, _UNSET), value):
            mapping = apply(mapping, path, value)
    return mapping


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
    return hashlib.sha256(value_key(mapping).encode()).hexdigest()[:16]


def value_key(value: object) -> str:
    """A value as :func:`scenario_hash` sees it: equal keys, the same setting.

    Examples
    --------
    >>> value_key(20) == value_key(20.0), value_key(True) == value_key(1)
    (True, False)
    """
    return json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"))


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
