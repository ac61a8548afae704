"""What a scenario is once read: its grid, scans, robot, room and the
:class:`Scenario` itself, in SI units; each default from the table of fields
(:mod:`kit.scenario.fields`)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from kit.scenario.fields import FIELD, FIELDS, si_default

if TYPE_CHECKING:
    from kit.sensor import Sensor

__all__ = ["Grid", "Scan", "Robot", "Shape", "Room", "Scenario"]


@dataclass(frozen=True)
class Grid:
    """The map's grid: ``cols`` x ``rows`` square cells of side ``cell`` metres."""

    cols: int = FIELD["grid.cols"].default
    rows: int = FIELD["grid.rows"].default
    cell: float = FIELD["grid.cell"].default

    @property
    def width(self) -> float:
        """Width of the grid, m."""
        return self.cols * self.cell

    @property
    def height(self) -> float:
        """Height (extent along y) of the grid, m."""
        return self.rows * self.cell


@dataclass(frozen=True)
class Scan:
    """One scan: where the robot starts, (x, y) in metres, and its heading, rad."""

    start: tuple[float, float]
    heading: float = 0.0


def _paper_scans() -> list[Scan]:
    c = FIELD["grid.cell"].default
    return [
        Scan((s["start"][0] * c, s["start"][1] * c), math.radians(s["heading"]))
        for s in FIELD["robot.scans"].default
    ]


#: The robot and its motors in SI units: one attribute per plain field of the
#: ``robot`` section (step, safety in m; speed m/s; turn_time s per 90 deg turn;
#: pan_step, tilt_step rad; pan_rate, tilt_rate steps/s; max_time s), then
#: ``scans`` (a list of :class:`Scan`) and ``stop`` ((x, y) m, or None: stop
#: when the trajectory repeats).  Made from the table, so a new robot field is
#: a new row of :data:`FIELDS`.
Robot = dataclasses.make_dataclass(
    "Robot",
    [
        (f.key, Any, field(default=si_default(f.path)))
        for f in FIELDS
        if f.section == "robot" and f.kind not in ("list", "point")
    ]
    + [("scans", list, field(default_factory=_paper_scans)), ("stop", Any, None)],
    frozen=True,
)
Robot.__module__ = __name__


@dataclass(frozen=True)
class Shape:
    """One obstacle as the scenario gave it: ``kind`` is ``"polygon"``,
    ``"rect"`` or ``"circle"``; ``polygon`` its (n, 2) outline."""

    name: str
    kind: str
    polygon: NDArray[np.float64]
    material: str
    height: float


@dataclass(frozen=True)
class Room:
    """The room as the scenario gave it, in metres: what ``kit show`` draws."""

    boundary: NDArray[np.float64]
    material: str = FIELD["room.material"].default
    height: float = FIELD["room.height"].default
    obstacles: list[Shape] = field(default_factory=list)
    #: name -> critical angle in degrees, built-in and the scenario's.
    materials: dict[str, float] = field(default_factory=dict)

    def scaled(self, cell: float) -> Room:
        """The room with every outline multiplied by ``cell`` (cells to m)."""
        shapes = [
            dataclasses.replace(s, polygon=s.polygon * cell) for s in self.obstacles
        ]
        return dataclasses.replace(
            self, boundary=self.boundary * cell, obstacles=shapes
        )


@dataclass
class Scenario:
    """A validated scenario, in SI units (see the module docstring).

    ``room`` is what the file says (what ``kit show`` draws); ``world`` what
    the simulator casts rays in, built from the room (or a class named by a
    dotted path, given the room).  Every scenario :func:`kit.scenario.load`
    and :func:`kit.scenario.from_dict` return has both.
    """

    name: str
    seed: int
    world: Any  # a kit.world.World (None inside validate(), which returns none)
    world_name: str
    grid: Grid
    sensor: Sensor
    model: dict[str, Any]
    robot: Any  # a Robot: made from the table, a type mypy cannot see
    room: Room
    path: Path | None = None
