"""Building a :class:`~kit.scenario.Scenario` from parsed data, by the table.

:class:`Builder` walks the sections in the order of :data:`FIELDS`, checks
each plain value by its row (:func:`~kit.scenario.values.check`), builds the
room's polygons (checked with :mod:`kit.geometry`), runs the rules between
fields (:data:`kit.scenario.rules.RULES`) and collects every problem, each
with its field path and line.
"""

from __future__ import annotations

import difflib
import importlib.util
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

import kit.scenario.fields as kf
from kit import geometry as geo
from kit import world as kw
from kit.errors import KitError
from kit.scenario.fields import FIELD
from kit.scenario.objects import Grid, Robot, Room, Scan, Scenario, Shape
from kit.scenario.read import Problems
from kit.scenario.rules import RULES
from kit.scenario.values import Plain, check, describe, show, text
from kit.sensor import Sensor

_MISSING = object()
_KINDS = ("polygon", "rect", "circle")


class Builder:
    """Collects problems (``.problems``: (path, message)) while it builds."""

    def __init__(
        self,
        source: str,
        lines: Mapping[str, int],
        default_name: str,
        build_world: bool = True,
    ):
        self.source, self.lines, self.default_name = source, lines, default_name
        self.quoted = getattr(lines, "quoted", None)  # None: unknown (from_dict)
        self.build_world = build_world
        self.problems: list[tuple[str, str]] = []
        self.vertices = self.pairs = 0

    # -- messages
    def error(self, path: str, message: str) -> None:
        self.problems.append((path, message))

    def line_of(self, path: str) -> int | None:
        """Line of ``path``, else of the nearest enclosing field that has one."""
        while path:
            if path in self.lines:
                return self.lines[path]
            parent = re.sub(r"(\[\d+\]|\.[^.\[\]]*|^[^.\[\]]*)$", "", path)
            path = parent if parent != path else path[:-1]
        return None

    def messages(self) -> list[str]:
        out = []
        for path, message in self.problems:
            line = self.line_of(path)
            where = f"{self.source}:{line}" if line else self.source
            shown = text(path)
            out.append(
                f"{where}: {shown}: {message}" if path else f"{where}: {message}"
            )
        order = sorted(
            range(len(out)), key=lambda i: self.line_of(self.problems[i][0]) or 0
        )
        return [out[i] for i in order]

    # -- plain values, by the table
    def mapping(self, data: object, key: str, path: str) -> dict[Any, Plain]:
        """The sub-mapping ``data[key]`` ({} if absent or not a mapping)."""
        value = data.get(key) if isinstance(data, dict) else None
        if value is not None and not isinstance(value, dict):
            self.error(
                path, f"must be a mapping (key: value, ...), got {describe(value)}"
            )
        return value if isinstance(value, dict) else {}

    def keys(self, data: Iterable[object], allowed: Sequence[str], path: str) -> None:
        for key in data:
            if key not in allowed:
                sub = f"{path}.{key}" if path else str(key)
                close = difflib.get_close_matches(str(key), list(allowed), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                self.error(
                    sub, f"unknown key {show(key)}{hint} (known: {', '.join(allowed)})"
                )

    def value(
        self,
        data: Mapping[Any, Plain],
        key: str,
        path: str,
        template: str,
        default: Plain = _MISSING,
    ) -> Plain:
        """``data[key]`` checked by the row ``template`` (its default if absent
        or wrong; ``default`` replaces the row's)."""
        f = FIELD[template]
        default = f.default if default is _MISSING else default
        value = data.get(key, None)
        if value is None:
            return default
        sub = f"{path}.{key}" if path else key
        quoted = self.quoted is None or sub in self.quoted
        checked, problem = check(f, value, quoted)
        if problem:
            self.error(sub, problem)
            return default
        return checked

    def section(self, data: Mapping[Any, Plain], name: str) -> dict[str, Plain]:
        """Every plain field of section ``name``, in the file's units."""
        rows = kf.section(name)
        sub = self.mapping(data, name, name) if name else data
        if name:
            self.keys(sub, [f.key for f in rows], name)
        return {
            f.key: self.value(sub, f.key, name, f.path)
            for f in rows
            if f.kind not in ("list", "mapping", "point", "polygon", "material")
        }

    def point(self, value: object, path: str) -> tuple[float, float] | None:
        """An (x, y) pair of numbers, or None."""
        if not isinstance(value, list | tuple) or len(value) != 2:
            self.error(
                path, f"must be a point [x, y] of two numbers, got {show(value)}"
            )
            return None
        if any(check(FIELD["robot.scans[].heading"], v, False)[1] for v in value):
            self.error(
                path, f"must be a point of two finite numbers, got {show(value)}"
            )
            return None
        return float(value[0]), float(value[1])

    def budget(self, n: int, path: str) -> bool:
        """Count ``n`` more vertices; False (and one message, the first time)
        beyond MAX_TOTAL_VERTICES: each costs the checks time and memory."""
        self.vertices += n
        if self.vertices <= kf.MAX_TOTAL_VERTICES:
            return True
        if self.vertices - n <= kf.MAX_TOTAL_VERTICES:
            self.error(
                path,
                f"brings the room to {self.vertices} vertices; at most "
                f"{kf.MAX_TOTAL_VERTICES} in all (kit.scenario.MAX_TOTAL_VERTICES)",
            )
        return False

    def polygon(self, value: object, path: str) -> NDArray[np.float64] | None:
        """An (n, 2) array of a simple polygon, or None."""
        if not isinstance(value, list):
            self.error(
                path, f"must be a list of points [[x, y], ...], got {describe(value)}"
            )
            return None
        if len(value) < 3:
            self.error(path, f"a polygon needs at least 3 points, got {len(value)}")
            return None
        if len(value) > kf.MAX_VERTICES:
            self.error(
                path,
                f"has {len(value)} points; at most {kf.MAX_VERTICES} "
                "(kit.scenario.MAX_VERTICES)",
            )
            return None
        self.pairs += len(value) ** 2
        if self.pairs > kf.MAX_EDGE_PAIRS:
            self.error(
                path,
                f"with the polygons before it, {self.pairs} pairs of edges "
                f"to check for crossings; at most {kf.MAX_EDGE_PAIRS} "
                "(kit.scenario.MAX_EDGE_PAIRS: fewer points, or rect:/circle:)",
            )
            self.vertices = kf.MAX_TOTAL_VERTICES + 1  # said once: build no more
            return None
        if not self.budget(len(value), path):
            return None
        points = [self.point(p, f"{path}[{i}]") for i, p in enumerate(value)]
        if any(p is None for p in points):
            return None
        poly = np.array(points, dtype=float)
        if len(poly) > 3 and np.allclose(poly[0], poly[-1]):
            poly = poly[:-1]  # a closed ring: drop the repeated first point
        problem = geo.self_intersection(poly)
        if problem:
            self.error(path, f"polygon {problem}")
            return None
        return poly

    def material(
        self,
        data: Mapping[Any, Plain],
        key: str,
        path: str,
        default: str,
        materials: Mapping[str, float],
    ) -> str:
        name = self.value(data, key, path, "room.obstacles[].name", default)
        if name not in materials:
            close = difflib.get_close_matches(name, list(materials), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            self.error(
                f"{path}.{key}",
                f"unknown material {show(name)}{hint} (known: "
                f"{', '.join(materials)}; add one under materials:)",
            )
            return default
        return name

    # -- the scenario
    def build(self, data: Mapping[Any, Plain]) -> Scenario:
        self.keys(data, kf.SECTIONS, "")
        top = self.section(data, "")
        g = self.section(data, "grid")
        materials = self.materials(data)
        room = self.room(data, g, materials)
        s = self.section(data, "sensor")
        m = self.section(data, "model")
        r = self.section(data, "robot")
        values = {"grid": g, "sensor": s, "model": m, "robot": r}
        for rule in RULES:
            for path, message in rule(values):
                self.error(path, message)
        robot = self.mapping(data, "robot", "robot")
        scans = self.scans(robot, room)
        stop = None
        if robot.get("stop") is not None:
            stop = self.point(robot["stop"], "robot.stop")
            if stop is not None and not self.free(stop, "robot.stop", room):
                stop = None
        cell = g["cell"]
        room = room.scaled(cell)
        sensor = Sensor(**{k: kf.to_si(FIELD[f"sensor.{k}"], v) for k, v in s.items()})
        world = None
        if not self.problems:
            world = self.world(top["world"], room, sensor)
        if self.problems:
            raise Problems(self.source, self.messages())
        si = {k: kf.to_si(FIELD[f"robot.{k}"], v, cell) for k, v in r.items()}
        heading = FIELD["robot.scans[].heading"]
        name = top["name"] if top["name"] and top["name"].strip() else self.default_name
        return Scenario(
            name=name,
            seed=top["seed"],
            world=world,
            world_name=top["world"],
            grid=Grid(g["cols"], g["rows"], float(cell)),
            sensor=sensor,
            model={k: kf.to_si(FIELD[f"model.{k}"], v) for k, v in m.items()}
            | {"rmin": sensor.range_min, "rmax": sensor.range_max},
            robot=Robot(
                **si,
                scans=[
                    Scan((x * cell, y * cell), kf.to_si(heading, h))
                    for (x, y), h in scans
                ],
                stop=None if stop is None else (stop[0] * cell, stop[1] * cell),
            ),
            room=room,
        )

    def materials(self, data: Mapping[Any, Plain]) -> dict[str, float]:
        known = {n: math.degrees(m.critical_angle) for n, m in kw.MATERIALS.items()}
        for name, spec in self.mapping(data, "materials", "materials").items():
            path = f"materials.{name}"
            if not isinstance(name, str):
                self.error(
                    path, f"a material's name must be a string, got {describe(name)}"
                )
            elif not isinstance(spec, dict):
                self.error(
                    path,
                    f"must be a mapping {{critical_angle: deg}}, got {describe(spec)}",
                )
            elif "critical_angle" not in spec and name not in known:
                self.keys(spec, ("critical_angle",), path)
                self.error(path, "a new material needs critical_angle (degrees)")
            else:
                self.keys(spec, ("critical_angle",), path)
                angle = self.value(
                    spec,
                    "critical_angle",
                    path,
                    "materials.*.critical_angle",
                    known.get(name, 90.0),
                )
                known[name] = float(angle)
        return known

    def room(
        self,
        data: Mapping[Any, Plain],
        g: Mapping[str, Plain],
        materials: dict[str, float],
    ) -> Room:
        r = self.mapping(data, "room", "room")
        self.keys(r, [f.key for f in kf.section("room")], "room")
        cols, rows = g["cols"], g["rows"]
        boundary = np.array([[0, 0], [cols, 0], [cols, rows], [0, rows]], dtype=float)
        if r.get("boundary") is not None:
            poly = self.polygon(r["boundary"], "room.boundary")
            if poly is not None:
                out = (poly < 0) | (poly > [cols, rows])
                if np.any(out):
                    i = int(np.argmax(np.any(out, axis=1)))
                    self.error(
                        f"room.boundary[{i}]",
                        f"point ({geo.pt(poly[i])}) is outside "
                        f"the grid (0..{cols}, 0..{rows} cells)",
                    )
                else:
                    boundary = poly
        material = self.material(r, "material", "room", "smooth", materials)
        height = self.value(r, "height", "room", "room.height")
        items = r.get("obstacles") or []
        if not isinstance(items, list):
            self.error(
                "room.obstacles", f"must be a list of obstacles, got {describe(items)}"
            )
            items = []
        if len(items) > kf.MAX_OBSTACLES:
            self.error(
                "room.obstacles",
                f"has {len(items)} obstacles; at most "
                f"{kf.MAX_OBSTACLES} (kit.scenario.MAX_OBSTACLES)",
            )
            items = []
        shapes: list[Shape] = []
        for i, spec in enumerate(items):
            if self.vertices > kf.MAX_TOTAL_VERTICES:
                break  # said once; the rest would only cost time
            shape = self.obstacle(spec, i, material, height, materials, boundary)
            if shape is not None:
                shapes.append(shape)
        return Room(boundary, material, float(height), shapes, materials)

    def obstacle(
        self,
        spec: object,
        i: int,
        material: str,
        height: float,
        materials: Mapping[str, float],
        boundary: NDArray[np.float64],
    ) -> Shape | None:
        path = f"room.obstacles[{i}]"
        if not isinstance(spec, dict):
            self.error(
                path,
                "must be a mapping with one of polygon:, rect:, circle:, "
                f"got {describe(spec)}",
            )
            return None
        self.keys(spec, [f.key for f in kf.section("room.obstacles[]")], path)
        kinds = [k for k in _KINDS if k in spec]
        if len(kinds) != 1:
            got = f"got {', '.join(kinds)}" if kinds else "got none"
            self.error(path, f"needs exactly one of polygon:, rect:, circle: ({got})")
            return None
        kind = kinds[0]
        name = self.value(spec, "name", path, "room.obstacles[].name", f"{kind} {i}")
        sub, value = f"{path}.{kind}", spec[kind]
        poly = self.shape(kind, value, sub)
        mat = self.material(spec, "material", path, material, materials)
        h = self.value(spec, "height", path, "room.obstacles[].height", height)
        if poly is None:
            return None
        where = geo.where(poly, boundary)
        if np.any(where < 0):
            k = int(np.argmax(where < 0))
            self.error(
                sub,
                f"{show(name)}: point ({geo.pt(poly[k])}) is outside the room boundary",
            )
            return None
        mids = (poly + np.roll(poly, -1, axis=0)) / 2
        if np.any(geo.crossings(poly, boundary, proper=True)) or np.any(
            geo.where(mids, boundary) < 0
        ):
            self.error(sub, f"{show(name)} crosses the room boundary")
            return None
        return Shape(name, kind, poly, mat, float(h))

    def shape(self, kind: str, value: object, sub: str) -> NDArray[np.float64] | None:
        """The outline (cells) of a polygon:, rect: or circle: value, or None."""
        if kind == "polygon":
            return self.polygon(value, sub)
        if not isinstance(value, dict):
            self.error(sub, f"must be a mapping, got {describe(value)}")
            return None
        rows = kf.section(f"room.obstacles[].{kind}")
        self.keys(value, [f.key for f in rows], sub)
        for f in rows:
            if f.default is None and f.key not in value:
                self.error(sub, f"needs {f.key}")
        if kind == "circle":
            c = (
                self.point(value["center"], f"{sub}.center")
                if "center" in value
                else None
            )
            rad = self.value(value, "radius", sub, f"room.obstacles[].{kind}.radius")
            sides = self.value(value, "sides", sub, f"room.obstacles[].{kind}.sides")
            if c is None or rad is None or not self.budget(sides, sub):
                return None
            return kw.circle(c, rad, sides)
        v = {f.key: self.value(value, f.key, sub, f.path) for f in rows}
        if None in v.values() or not self.budget(4, sub):
            return None
        return kw.rect(v["x"], v["y"], v["w"], v["h"], math.radians(v["angle"]))

    def scans(
        self, r: Mapping[Any, Plain], room: Room
    ) -> list[tuple[tuple[float, float], float]]:
        items = r.get("scans")
        default = items is None
        if default:
            items = FIELD["robot.scans"].default
        if not isinstance(items, list) or not items:
            got = describe(items) if items != [] else "an empty list"
            self.error(
                "robot.scans",
                "must be a non-empty list of {start: [x, y], heading: "
                f"deg}}, got {got}",
            )
            return []
        if len(items) > kf.MAX_SCANS:
            self.error(
                "robot.scans",
                f"has {len(items)} scans; at most {kf.MAX_SCANS} "
                "(kit.scenario.MAX_SCANS)",
            )
            return []
        out = []
        for i, scan in enumerate(items):
            path = f"robot.scans[{i}]"
            if not isinstance(scan, dict):
                self.error(
                    path,
                    "must be a mapping {start: [x, y], heading: deg}, "
                    f"got {describe(scan)}",
                )
                continue
            self.keys(scan, ("start", "heading"), path)
            if "start" not in scan:
                self.error(path, "needs start: [x, y] (cells)")
                continue
            start = self.point(scan["start"], f"{path}.start")
            heading = self.value(scan, "heading", path, "robot.scans[].heading")
            note = " (the default start; give robot.scans)" if default else ""
            if start is not None and self.free(start, f"{path}.start", room, note):
                out.append((start, heading))
        return out

    def free(
        self, p: tuple[float, float], path: str, room: Room, note: str = ""
    ) -> bool:
        """Is ``p`` (cells) strictly inside the room and outside every obstacle?"""
        pt = np.array([p], dtype=float)
        where = geo.where(pt, room.boundary)[0]
        if where <= 0:
            self.error(
                path,
                f"({geo.pt(p)}) is {'outside' if where < 0 else 'on'} the "
                f"room{' boundary' if where == 0 else ''}{note}",
            )
            return False
        for shape in room.obstacles:
            lo, hi = shape.polygon.min(axis=0), shape.polygon.max(axis=0)
            if np.all(pt[0] >= lo - 1e-9) and np.all(pt[0] <= hi + 1e-9):
                if geo.where(pt, shape.polygon)[0] >= 0:
                    self.error(
                        path,
                        f"({geo.pt(p)}) is inside obstacle {show(shape.name)}{note}",
                    )
                    return False
        return True

    def world(self, world_name: str, room: Room, sensor: Sensor) -> kw.World | None:
        """The world (in metres) by :func:`kit.world.make_world`, built only
        with ``build_world`` (:func:`kit.scenario.validate` checks the name
        alone: a dotted path ``package.module:Class`` is not imported, and
        the built-in world, whose checks are all made here, is not built)."""
        names = list(kw.WORLDS)
        if ":" in world_name:
            module, _, cls = world_name.partition(":")
            ok = all(p.isidentifier() for p in module.split(".")) and cls.isidentifier()
            if not ok:
                self.error("world", f"{show(world_name)} is not package.module:Class")
            elif not self.build_world:  # find the package, run none of its code
                top = module.split(".")[0]
                if importlib.util.find_spec(top) is None:
                    self.error(
                        "world",
                        f"cannot import {module!r}: ModuleNotFoundError: "
                        f"No module named {top!r}",
                    )
            if not ok or not self.build_world:
                return None
        elif world_name not in names:
            close = difflib.get_close_matches(world_name, names, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            self.error(
                "world",
                f"unknown world {show(world_name)}{hint} (known: "
                f"{', '.join(names)}; or a dotted path package.module:Class)",
            )
            return None
        if not self.build_world:
            return None
        try:
            return kw.make_world(
                world_name,
                boundary=room.boundary,
                obstacles=[
                    kw.Obstacle(s.polygon, s.material, s.height, s.name)
                    for s in room.obstacles
                ],
                material=room.material,
                height=room.height,
                materials={
                    n: kw.Material(n, math.radians(a))
                    for n, a in room.materials.items()
                },
                sensor=sensor,
            )
        except KitError as err:
            self.error("world", text(str(err).removeprefix(f"world {world_name!r}: ")))
        except Exception as err:  # noqa: BLE001 - a user's class may raise anything
            self.error(
                "world",
                f"building world {show(world_name)} failed "
                f"({type(err).__name__}: {text(err)})",
            )
        return None
