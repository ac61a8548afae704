"""Scenario files: a room, a sensor, a map model and a robot, read from YAML.

A scenario file is what a user writes to describe one run.  At the edges the
file speaks the user's units: coordinates in **cells** with the origin at the
room's lower-left corner, lengths that are not coordinates in metres, angles in
degrees.  Every field, its default (the paper's value, with its source), unit,
limits and conversion to SI is one row of :data:`FIELDS`
(:mod:`kit.scenario.fields`; the table of ``docs/ARCHITECTURE.md`` is made
from it).  :func:`load` checks the whole file, collects every problem and
raises one :class:`kit.errors.KitError` listing them, each naming the file,
the line (when YAML gives one) and the field path (``robot.scans[0].start``).
What it returns is a :class:`Scenario` in SI units (m, s, rad).

The modules: :mod:`~kit.scenario.fields` (the table and the limits),
:mod:`~kit.scenario.values` (one value against its row; dotted overrides),
:mod:`~kit.scenario.read` (the file and its YAML), :mod:`~kit.scenario.rules`
(rules between fields), :mod:`~kit.scenario.build` (the whole scenario).
A scenario file never runs code; the one way a scenario runs code is by naming
a world class by a dotted path (``world: pkg.module:Class``), which
:func:`load` imports and :func:`validate` does not.

Examples
--------
>>> s = from_dict({"name": "Box", "grid": {"cols": 20, "rows": 15, "cell": 0.2},
...                "robot": {"scans": [{"start": [5, 5], "heading": 90}]}})
>>> s.grid
Grid(cols=20, rows=15, cell=0.2)
>>> s.robot.scans[0].start, round(s.robot.scans[0].heading, 4)
((1.0, 1.0), 1.5708)
>>> round(s.model["omega"], 4), s.model["rmax"], s.model["update"]
(0.5236, 8.0, 'bayes')
"""

from __future__ import annotations

import os
from pathlib import Path

from kit.errors import KitError
from kit.scenario.fields import (
    FIELD,
    FIELDS,
    LIMITS,
    MAX_ALIASES,
    MAX_CELLS,
    MAX_EDGE_PAIRS,
    MAX_EMISSIONS,
    MAX_FILE_BYTES,
    MAX_OBSTACLES,
    MAX_RAYS,
    MAX_RUN_BYTES,
    MAX_SCANS,
    MAX_SIDES,
    MAX_TOTAL_VERTICES,
    MAX_VERTICES,
    MIN_MOVE,
    SECTIONS,
    Field,
    si_default,
)
from kit.scenario.objects import Grid, Robot, Room, Scan, Scenario, Shape
from kit.scenario.read import Loader
from kit.scenario.values import apply_overrides, check_override

__all__ = [
    "Grid", "Scan", "Robot", "Shape", "Room", "Scenario", "load", "from_dict",
    "validate", "check_override", "apply_overrides", "FIELDS", "FIELD", "Field",
    "LIMITS", "SECTIONS", "Loader", "MAX_FILE_BYTES", "MAX_CELLS", "MAX_RUN_BYTES",
    "MAX_VERTICES", "MAX_TOTAL_VERTICES", "MAX_EDGE_PAIRS", "MAX_OBSTACLES",
    "MAX_RAYS", "MAX_SCANS", "MAX_SIDES", "MAX_ALIASES", "MAX_EMISSIONS", "MIN_MOVE",
    "si_default",
]  # fmt: skip


def load(path: str | os.PathLike[str]) -> Scenario:
    """Read, check and build the scenario in the YAML file ``path``; the
    world named by a dotted path is imported.

    Raises
    ------
    KitError
        Listing every problem found, each with the file, line and field.
    """
    from kit.scenario.build import Builder
    from kit.scenario.read import read

    path = Path(path)
    data, lines = read(path, str(path))
    scenario = Builder(str(path), lines, path.stem).build(data)
    scenario.path = path
    return scenario


def from_dict(
    data: object, source: str = "<dict>", build_world: bool = True
) -> Scenario:
    """Check and build a scenario from an already-parsed mapping.

    ``source`` names it in messages.  Raises :class:`KitError` like :func:`load`.
    ``build_world=False`` checks it as :func:`validate` does: its world is not
    built (None), and a world named by a dotted path is not imported.
    """
    from kit.scenario.build import Builder
    from kit.scenario.values import describe

    if not isinstance(data, dict):
        raise KitError(
            f"{source}: a scenario must be a mapping of sections "
            f"(name:, grid:, room:, ...), got {describe(data)}"
        )
    return Builder(source, {}, "unnamed", build_world).build(data)


def validate(path: str | os.PathLike[str]) -> list[str]:
    """Every problem of the scenario file ``path``, one message each ([] if
    valid).  A world named by a dotted path is not imported: validating a
    file runs no code of anyone's."""
    from kit.scenario.build import Builder
    from kit.scenario.read import read

    path = Path(path)
    try:
        data, lines = read(path, str(path))
        Builder(str(path), lines, path.stem, build_world=False).build(data)
    except KitError as err:
        return list(getattr(err, "problems", [str(err)]))
    return []
