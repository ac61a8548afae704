"""The scenario format as one table: every field's path, type, default, unit,
limits and conversion to SI, in :data:`FIELDS`.

The table drives the loader (which keys are known), the defaults (the paper's
values, with their source), the checks of each value, the conversion to SI
(``si="rad"``: degrees to radians; ``si="cell"``: cells to metres) and the
table of fields in ``docs/ARCHITECTURE.md`` (:func:`markdown`).  The same rows
check a dotted override such as ``model.omega=25`` (:func:`check_override`).
This module imports nothing of the kit, so the modules whose objects take
these defaults (:mod:`kit.sensor`, :mod:`kit.grid`) import it.

Adding a field is one line of :data:`TABLE`, e.g. for a switch of the map
model ``model.hysteresis | bool | true | | | | Fig 12: ...``, or for a choice
``robot.navigator | nn1/threshold | nn1 | | | | ...``: the builder reads,
checks and returns it with its section (``Scenario.model["hysteresis"]``,
``Scenario.robot.navigator``), and the documentation lists it, with no other
change (a ``sensor.`` field also needs its attribute in :class:`kit.sensor.Sensor`).
``python -m kit.scenario`` rewrites the table of ``docs/ARCHITECTURE.md``.

Examples
--------
>>> FIELD["sensor.fov"].default, FIELD["sensor.fov"].unit, si_default("sensor.fov")
(25.0, 'deg', 0.4363323129985824)
>>> LIMITS["grid.cell"]
(0.001, 10.0, 'm')
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

import yaml

#: Largest scenario file read, bytes (the shipped ones are 1-2 kB; YAML takes
#: about 0.3 s of CPU per 100 kB of dense numbers).
MAX_FILE_BYTES = 100_000
#: Largest grid, cols * rows.
MAX_CELLS = 1_000_000
#: Memory a run may need, bytes, estimated before anything is allocated as
#: :data:`RUN_BASE_BYTES` plus :data:`BYTES_PER_CELL` per cell: the peak of
#: ``kit run`` (arrays, truth, figures) was 210 MB for 500 x 250 cells and
#: 469 MB for 1000 x 500 (``/usr/bin/time -f %M kit run``).
MAX_RUN_BYTES = 1_000_000_000
RUN_BASE_BYTES = 150_000_000
BYTES_PER_CELL = 700
#: Most vertices in one polygon, and in the whole room (each polygon's edges
#: are checked pairwise for self-intersection).
MAX_VERTICES = 1_000
MAX_TOTAL_VERTICES = 10_000
#: Most pairs of edges checked for crossings, the sum of n**2 over the
#: polygons given by their points (about 0.1 s per million).
MAX_EDGE_PAIRS = 2_000_000
#: Most obstacles in one room, rays in one beam, scans in one scenario.
MAX_OBSTACLES = 500
MAX_RAYS = 1_000
MAX_SCANS = 100
#: Most sides of the polygon that approximates a circle.
MAX_SIDES = 720
#: Most YAML aliases (``*name``) in one file: each may stand for a large value.
MAX_ALIASES = 1_000
#: Deepest nesting of lists and mappings in a scenario or sweep file (the
#: shipped ones nest 5 deep).
MAX_DEPTH = 50
#: Most emissions of one run, robot.max_time / sensor.period (one SimPy event
#: per period; ten million take some 40 s of simulation on one core).
MAX_EMISSIONS = 10_000_000
#: Largest magnitude of a number the table gives no bound (a coordinate, a
#: heading): far beyond any room, small enough that squares stay finite.
MAX_MAGNITUDE = 1e9
#: Longest text (a name, a world's dotted path), characters.
MAX_TEXT = 200
#: Shortest move, m (``robot.step`` cells times ``grid.cell``).
MIN_MOVE = 0.001
#: The paper's cell (sec. 8): 0.65 ft.
PAPER_CELL = 0.19812


@dataclass(frozen=True)
class Field:
    """One field of a scenario file.

    ``path`` is dotted, ``[]`` standing for any item of a list; ``kind`` one
    of int, float, str, bool, choice (one of ``choices``; ``aliases`` maps old
    names to them), material, point, polygon, list, mapping; ``default`` and
    the limits ``lo``/``hi`` are in the file's ``unit`` (``open``: "lo", "hi"
    or "lohi", the ends excluded); ``si`` converts to SI; ``limit``: a
    physical limit, listed in :data:`LIMITS`.
    """

    path: str
    kind: str
    #: The table's YAML value, whose type ``kind`` gives (int, float, str,
    #: bool, a list or mapping for the structured kinds, None): ``Any`` so
    #: that each reader states the type it takes.
    default: Any = None
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    open: str = ""
    choices: tuple[str, ...] = ()
    aliases: tuple[tuple[str, str], ...] = ()
    si: str = ""
    limit: bool = False
    notes: str = ""

    @property
    def section(self) -> str:
        return self.path.rpartition(".")[0]

    @property
    def key(self) -> str:
        return self.path.rpartition(".")[2]


#: Every field of a scenario file, in the order they are checked and documented:
#: path (``[]``: any item of a list, ``*``: any name) | kind (a choice lists its
#: words, ``old=new`` an alias) | default, in the file's unit | unit | limits (in
#: interval notation, ``L``: a physical limit, listed in :data:`LIMITS`) | to SI
#: (``rad``: degrees to radians, ``cell``: cells to metres) | source, notes.
TABLE = """
name                         | str     |         |         |            |      | shown in figures and messages (default: the file's stem)
seed                         | int     | 0       |         | [0, 9223372036854775807] | | seed of the run's random draws
world                        | str     | polygon |         |            |      | a built-in world, or package.module:Class (imported by kit run and kit show, never by kit validate)
grid.cols                    | int     | 75      | cells   | > 0        |      | sec. 8
grid.rows                    | int     | 45      | cells   | > 0        |      | sec. 8
grid.cell                    | float   | 0.19812 | m       | [0.001, 10] L |   | sec. 8: 0.65 ft
materials                    | mapping |         |         |            |      | name -> {critical_angle}, added to the built-in smooth and rough (kit.world.MATERIALS), or replacing them
materials.*.critical_angle   | float   | 90      | deg     | (0, 90]    |      | beyond it a surface sends no echo back
room.boundary                | polygon |         | cells   |            | cell | default: the grid's rectangle
room.material                | material| smooth  |         |            |      | of the walls
room.height                  | float   | 2.5     | m       | [0.001, 100] L |  |
room.obstacles               | list    | []      |         |            |      | each with one of polygon:, rect:, circle:
room.obstacles[].name        | str     |         |         |            |      | default: its kind and index
room.obstacles[].polygon     | polygon |         | cells   |            | cell |
room.obstacles[].rect        | mapping |         |         |            |      | x, y: the lower-left corner before rotation, turned about it
room.obstacles[].rect.x      | float   |         | cells   |            | cell |
room.obstacles[].rect.y      | float   |         | cells   |            | cell |
room.obstacles[].rect.w      | float   |         | cells   | > 0        | cell |
room.obstacles[].rect.h      | float   |         | cells   | > 0        | cell |
room.obstacles[].rect.angle  | float   | 0       | deg     |            | rad  |
room.obstacles[].circle      | mapping |         |         |            |      | a regular polygon of sides sides
room.obstacles[].circle.center | point |         | cells   |            | cell |
room.obstacles[].circle.radius | float |         | cells   | > 0        | cell |
room.obstacles[].circle.sides | int    | 24      |         | [3, 720]   |      |
room.obstacles[].material    | material|         |         |            |      | default: the room's
room.obstacles[].height      | float   |         | m       | [0.001, 100] |    | default: the room's
sensor.fov                   | float   | 25      | deg     | [1, 120] L | rad  | sec. 3-3: a total view of 20-25 deg
sensor.rays                  | int     | 25      |         | [1, 1000] L |     | rays cast across the beam
sensor.range_min             | float   | 0.00945 | m       | >= 0       |      | sec. 3-2: R_min
sensor.range_max             | float   | 8       | m       | [0.01, 50] L |    | sec. 3: the amplifier's range
sensor.noise                 | float   | 0.01    | m       | [0, 1] L   |      | sec. 3-3: two readings differ by < 5 cm
sensor.height                | float   | 1       | m       | [0.001, 100] L |  | sec. 3-3: one metre up
sensor.temperature           | float   | 20      | degC    | [-50, 70] L |     | sec. 3-2: c = 343 m/s
sensor.misread               | float   | 0       |         | [0, 1]     |      | probability that a reading is a random range
sensor.pattern               | rays/piston | rays |        |            |      | a fan of rays, or one kept by the piston directivity
sensor.period                | float   | 0.1     | s       | [0.001, 10] L |   | emission-reception period
sensor.burst                 | float   | 0.0015  | s       | [2.5e-05, 1] L |  | emission duration
sensor.pings                 | int     | 2       |         | [1, 100] L |      | sec. 3-3: each cone is read twice
sensor.resolution            | float   | 0.01    | m       | [0.0001, 0.1] L | | eq. (1): one count = 1 cm
model.omega                  | float   | 30      | deg     | [1, 120] L | rad  | eqs (4)-(9): aperture; sec. 4's 2-D projection, "about 30 deg"
model.eps                    | float   |         | m       | [0.001, 10] L |   | half-width of the occupied band; the paper gives none (default: one cell side)
model.k                      | float   | 0.9     |         | (0, 1)     |      | eq. (13)
model.update                 | bayes/logodds paper=bayes | bayes | |  |      | eq. (13) and Fig 12, or log-odds with clamping
model.no_echo                | skip/clear | skip |         |            |      | a ping without an echo: skipped, or clears the cone
model.t_o                    | float   | 0.25    |         | [-1, 1]    |      | Fig 12: hysteresis thresholds
model.t_e                    | float   | 0.1     |         | [-1, 1]    |      | Fig 12
model.hysteresis             | bool    | true    |         |            |      | Fig 12's comparator; false: plain thresholding of v at t_o
model.free_footprint         | bool    | false   |         |            |      | the kit's own: cells the robot's centre drove through are kept empty
model.k_e                    | float   |         |         | (0, 1)     |      | the kit's own: confidence in empty evidence (default: k)
robot.step                   | float   | 1       | cells   | > 0        | cell | one move
robot.safety                 | float   | 3       | cells   | > 0        | cell | an echo nearer blocks a way
robot.speed                  | float   | 0.2     | m/s     | [0.001, 10] L |   |
robot.turn_time              | float   | 1       | s       | [0.001, 600] L |  | per 90 deg turn
robot.pan_step               | float   | 1.8     | deg     | [0.05, 90] L | rad | a 200-step motor
robot.pan_rate               | float   | 200     | steps/s | [1, 100000] L |   |
robot.tilt_step              | float   | 1.8     | deg     | [0.05, 90] L | rad |
robot.tilt_rate              | float   | 200     | steps/s | [1, 100000] L |   |
robot.max_time               | float   | 3600    | s       | [1, 86400] L |    | simulated time after which a run stops
robot.scans                  | list    | [{start: [10.5, 10.5], heading: 0}] | | | | sec. 8: one scan from (10.5, 10.5)
robot.scans[].start          | point   |         | cells   |            | cell |
robot.scans[].heading        | float   | 0       | deg     |            | rad  |
robot.stop                   | point   |         | cells   |            | cell | where the last scan stops (default: when the trajectory repeats)
robot.nn1_inputs             | map/cone/pings/constant | pings | | |    | sec. 1, 3-3, 5-1, 8: what NN1 reads on each cone's arc, each ping a probability profile (kit.controller.nn1_inputs; docs/PAPER.md 4.4)
robot.navigator              | nn1/threshold | nn1 |       |            |      | who decides the obstructed ways: NN1, or the rule "any input > 0"
"""  # noqa: E501


def _row(line: str) -> Field:
    path, kind, default, unit, limits, si, notes = (c.strip() for c in line.split("|"))
    choices: tuple[str, ...] = ()
    aliases: tuple[tuple[str, str], ...] = ()
    if "/" in kind:
        words, *old = kind.split()
        choices, aliases = (
            tuple(words.split("/")),
            tuple((a.split("=")[0], a.split("=")[1]) for a in old),
        )
        kind = "choice"
    num = int if kind == "int" else float
    value = yaml.safe_load(default) if default else None
    if kind in ("int", "float") and value is not None:
        value = num(value)
    lo = hi = None
    m = re.fullmatch(r"([\[(])(\S+), (\S+)([\])])", limits.removesuffix(" L"))
    if m:
        lo, hi = num(m[2]), num(m[3])
        opens = ("lo" if m[1] == "(" else "") + ("hi" if m[4] == ")" else "")
    else:
        op, bound = limits.split() if limits else ("", None)
        lo, opens = (None if bound is None else num(bound)), ("lo" if op == ">" else "")
    return Field(path, kind, value, unit, lo, hi, opens, choices, aliases, si,
                 limits.endswith(" L"), notes)  # fmt: skip


FIELDS: tuple[Field, ...] = tuple(_row(line) for line in TABLE.strip().splitlines())
FIELD: dict[str, Field] = {f.path: f for f in FIELDS}
#: The top-level keys of a scenario file.
SECTIONS = tuple(dict.fromkeys(f.path.split(".")[0] for f in FIELDS))
#: Physical limits of sizes and rates: ``path -> (lowest, highest, unit)``.
LIMITS = {f.path: (f.lo, f.hi, f.unit) for f in FIELDS if f.limit}


def section(name: str) -> tuple[Field, ...]:
    """The plain fields directly in section ``name`` (``"sensor"``)."""
    return tuple(f for f in FIELDS if f.section == name)


def to_si(f: Field, value: Any, cell: float = PAPER_CELL) -> Any:
    """``value`` of field ``f`` in SI units (``cell``: the grid's, for cells)."""
    if value is None or f.si == "":
        return float(value) if f.kind == "float" and value is not None else value
    scale = math.radians(1.0) if f.si == "rad" else cell
    if f.kind == "point":
        return (value[0] * scale, value[1] * scale)
    return math.radians(value) if f.si == "rad" else value * scale


def si_default(path: str) -> Any:
    """The default of ``path`` in SI units (cells of the paper's grid)."""
    return to_si(FIELD[path], FIELD[path].default)


def bounds(f: Field) -> str:
    """The limits of ``f`` in words: ``in [1, 120]``, ``> 0``, or ``""``."""
    lo_x, hi_x = "lo" in f.open, "hi" in f.open
    if f.lo is not None and f.hi is not None:
        return f"in {'(' if lo_x else '['}{f.lo:g}, {f.hi:g}{')' if hi_x else ']'}"
    if f.lo is not None:
        return f"{'>' if lo_x else '>='} {f.lo:g}"
    if f.hi is not None:
        return f"{'<' if hi_x else '<='} {f.hi:g}"
    return ""


def markdown() -> str:
    """The table of fields for ``docs/ARCHITECTURE.md``."""
    rows = ["| field | type | default | unit | limits | source, notes |"]
    rows.append("|---|---|---|---|---|---|")
    for f in FIELDS:
        kind = "/".join(f.choices) if f.kind == "choice" else f.kind
        if f.aliases:
            kind += " (" + ", ".join(f"{a} = {b}" for a, b in f.aliases) + ")"
        default = "" if f.default is None else f"`{_plain(f.default)}`"
        si = {"rad": " (to rad)", "cell": " (to m)"}.get(f.si, "")
        notes = f.notes
        limits = bounds(f) + (" (LIMITS)" if f.limit else "")
        rows.append(
            f"| `{f.path}` | {kind} | {default} | {f.unit}{si} | {limits} | {notes} |"
        )
    return "\n".join(rows)


def _plain(value) -> str:
    if isinstance(value, list | dict):
        import json

        return json.dumps(value).replace('"', "")
    return f"{value:g}" if isinstance(value, float) else str(value)


DOC_BEGIN = "<!-- fields: made by python -m kit.scenario -->"
DOC_END = "<!-- fields: end -->"


def docs_with_table(text: str) -> str:
    """``text`` (docs/ARCHITECTURE.md) with the table between its markers remade."""
    head, _, rest = text.partition(DOC_BEGIN)
    _, _, tail = rest.partition(DOC_END)
    return f"{head}{DOC_BEGIN}\n{markdown()}\n{DOC_END}{tail}"
