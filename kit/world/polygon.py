"""PolygonWorld: a polygonal room with polygonal obstacles (see :mod:`kit.world`)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from threading import get_ident
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.errors import KitError
from kit.scenario.fields import si_default
from kit.sensor import Sensor
from kit.world import echo as em
from kit.world.build import loops, split
from kit.world.cast import Caster, Hits, Surfaces
from kit.world.piston import piston_directivity
from kit.world.shapes import MATERIALS, Material, Obstacle, _real, as_polygon

__all__ = ["PolygonWorld"]

FloatArray = NDArray[np.float64]

#: The paper's sensor, the default of :class:`PolygonWorld` (a frozen dataclass).
_DEFAULT_SENSOR = Sensor()
#: The room's defaults, from the table of fields.
_ROOM_MATERIAL: str = si_default("room.material")
_ROOM_HEIGHT: float = si_default("room.height")


#: Poses whose ray ranges :meth:`PolygonWorld.echo` keeps (a few MB at most).
_RANGES_KEPT = 8192


class PolygonWorld:
    """A polygonal room with polygonal obstacles, each of a material and height.

    Parameters
    ----------
    boundary : (n, 2) array, m
        The room's outline (walls), either orientation.
    obstacles : sequence of Obstacle
        Solid obstacles inside the room.
    material : str
        Material of the walls (default ``"smooth"``, the paper's smooth walls).
    height : float, m
        Height of the room: of the walls, and of obstacles whose height is
        ``None`` (default 2.5 m, a room's ceiling).
    materials : mapping of str to Material, optional
        Materials added to, or overriding, the built-in :data:`MATERIALS`.
    sensor : kit.sensor.Sensor
        The sensor whose beam, noise and counter the echoes follow.

    Notes
    -----
    At construction the surfaces are split where polygons touch or cross, the
    parts outside the room or inside an obstacle at least as tall as them are
    dropped (the wall behind a low box stays: it shows above the box), and the
    concave corners found; the segment arrays the ray caster needs are
    precomputed.  Obstacles may touch the walls and each other, or overlap.
    See the module's docstring for the echo model.
    """

    #: Transducers' resonance, Hz (sec. 3-1): one wavelength is the corner's
    #: catch distance.
    frequency = 40e3
    #: Above this many surfaces, each fan first drops the surfaces out of its
    #: wedge (fewer ray-segment tests; not worth its own cost in small rooms).
    cull_above = 200
    #: The culled subsets are cast in sizes rounded up to a multiple of this.
    cull_block = 32

    def __init__(
        self,
        boundary: ArrayLike,
        obstacles: Sequence[Obstacle] = (),
        *,
        material: str | Material = _ROOM_MATERIAL,
        height: float = _ROOM_HEIGHT,
        materials: Mapping[str, Material] | None = None,
        sensor: Sensor = _DEFAULT_SENSOR,
    ) -> None:
        self.boundary = as_polygon(boundary, "room boundary")
        if not (_real(height) and height > 0):
            raise KitError(f"room height must be > 0 m, got {height!r}")
        self.height = float(height)
        self.sensor = sensor
        self.materials = dict(MATERIALS)
        for key, mat in (materials or {}).items():
            if not isinstance(mat, Material):
                raise KitError(f"materials.{key}: expected a Material, got {mat!r}")
            self.materials[key] = mat
        self.material = self._material(material, "room")
        self.obstacles = list(obstacles)
        mats, heights = [self.material], [self.height]
        for i, ob in enumerate(self.obstacles):
            if not isinstance(ob, Obstacle):
                raise KitError(f"obstacle #{i}: expected an Obstacle, got {ob!r}")
            label = f"obstacle {ob.name!r}" if ob.name else f"obstacle #{i}"
            mats.append(self._material(ob.material, label))
            heights.append(self.height if ob.height is None else float(ob.height))
        self._obstacle_materials = mats[1:]
        self._build(mats, heights)
        self._set_sensor(sensor)

    # --- construction ---------------------------------------------------------

    def _material(self, material: str | Material, where: str) -> Material:
        if isinstance(material, Material):
            return material
        if material not in self.materials:
            known = ", ".join(sorted(self.materials))
            raise KitError(f"{where}: unknown material {material!r} (known: {known})")
        return self.materials[material]

    def _build(self, mats: list[Material], heights: list[float]) -> None:
        rings = loops(self.boundary, self.obstacles)
        a = np.concatenate(rings)
        b = np.concatenate([np.roll(r, -1, axis=0) for r in rings])
        owner = np.concatenate([np.full(len(r), k) for k, r in enumerate(rings)])
        extent = float(np.ptp(np.concatenate([a, b]), axis=0).max())
        tol = 1e-9 * max(1.0, extent)
        a, b, owner = split(a, b, owner, tol)
        keep = self._visible(a, b, owner, tol, heights)
        self._a, self._b, self._owner = a[keep], b[keep], owner[keep]
        # The ends by coordinate, [[a_x, b_x], [a_y, b_y]] (2, 2, m), for the
        # wedge cull: both ends in each NumPy call, on contiguous rows.
        ends = np.stack([self._a, self._b]).transpose(2, 0, 1)
        self._ends_xy = np.ascontiguousarray(ends)
        self._crit = np.array([mats[k].critical_angle for k in self._owner])
        self._heights = np.array([heights[k] for k in self._owner], dtype=float)
        self._heights_of = list(heights)

    def _visible(
        self,
        a: FloatArray,
        b: FloatArray,
        owner: NDArray[np.intp],
        tol: float,
        heights: list[float],
    ) -> NDArray[np.bool_]:
        """Segments neither outside the room nor hidden inside a solid.

        A surface inside an obstacle at least as tall as itself is hidden; one
        inside a lower obstacle (the wall behind a low box) still shows above
        it.
        """
        from matplotlib.path import Path

        e = b - a
        n = np.column_stack([-e[:, 1], e[:, 0]]) / np.hypot(e[:, 0], e[:, 1])[:, None]
        probe = 0.5 * (a + b) + 1e3 * tol * n  # a hair into the free side
        keep = Path(self.boundary).contains_points(probe)
        own = np.asarray([heights[k] for k in owner], dtype=float)
        for i, ob in enumerate(self.obstacles):
            covers = heights[i + 1] >= own
            keep &= ~(Path(ob.polygon).contains_points(probe) & covers)
        return keep

    def _set_sensor(self, sensor: Sensor) -> None:
        if sensor.rays < 1:
            raise KitError(f"sensor.rays must be >= 1, got {sensor.rays!r}")
        if not sensor.fov >= 0:
            raise KitError(f"sensor.fov must be >= 0, got {sensor.fov!r}")
        if sensor.pattern not in ("rays", "piston"):
            raise KitError(
                f"sensor.pattern must be 'rays' or 'piston', got {sensor.pattern!r}"
            )
        half = 0.5 * sensor.fov
        self._offsets = (
            np.linspace(-half, half, sensor.rays) if sensor.rays > 1 else np.zeros(1)
        )
        self._half_spacing = (
            0.5 * sensor.fov / (sensor.rays - 1) if sensor.rays > 1 else 0.0
        )
        self._cullable = sensor.fov < math.pi * 0.9
        self._directivity: FloatArray | None = None
        if sensor.pattern == "piston" and half > 0:
            self._directivity = np.asarray(piston_directivity(self._offsets, half))
        self._surfaces = Surfaces.of(self._a, self._b, self._heights)
        # A level beam passes over the surfaces lower than the sensor.
        self._level = self._surfaces.level(sensor.height)
        self._tables = em.EchoTables.of(
            self._a,
            self._b,
            self._crit,
            self._heights,
            sensor,
            self._half_spacing,
            self.frequency,
        )
        # Obstacles lower than the sensor: a beam tilted down can meet their top.
        self._low = [
            em.LowTop(
                np.nonzero(self._owner == k + 1)[0] + 1,  # caster rows
                self._heights_of[k + 1],
                self._obstacle_materials[k].critical_angle,
            )
            for k in range(len(self.obstacles))
            if self._heights_of[k + 1] < sensor.height
        ]
        self._casters: dict[tuple[int, ...], Caster] = {}  # by thread, rays (, size)
        # The ray ranges of the poses read so far, (x, y, bearing, tilt) ->
        # (r, the nearest of r) (r read-only), at most _RANGES_KEPT of them.
        self._ranges_of: dict[
            tuple[float, float, float, float], tuple[FloatArray, float]
        ] = {}

    def __getstate__(self) -> dict[str, Any]:
        # Casters are rebuilt on first use: copies and pickles need not carry
        # their work arrays.
        state = self.__dict__.copy()
        state["_casters"] = {}
        state["_ranges_of"] = {}
        return state

    # --- the World protocol --------------------------------------------------

    def segments(self) -> FloatArray:
        """Every surface, ``(m, 2, 2)``, free space on the left of ``a -> b``."""
        return np.stack([self._a, self._b], axis=1)

    def solids(self) -> list[FloatArray]:
        """The obstacles' polygons (the inside of each is never seen)."""
        return [ob.polygon.copy() for ob in self.obstacles]

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the room's boundary, m."""
        lo, hi = self.boundary.min(axis=0), self.boundary.max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def corners(self) -> FloatArray:
        """The concave corners (corner reflectors), ``(k, 2)``, m."""
        at_a, at_b = self._tables.corner_any[:, 1:]
        pts = np.concatenate([self._a[at_a], self._b[at_b]])
        return np.unique(pts, axis=0) if len(pts) else pts.reshape(0, 2)

    def cast(
        self, x: float, y: float, angles: ArrayLike, tilt: float = 0.0
    ) -> tuple[FloatArray, NDArray[np.intp]]:
        """Nearest surface met by each ray (front faces, after the height test).

        Returns ``(t, j)``: horizontal distances (m, ``inf`` for none) and
        segment indices into :meth:`segments` (-1 for none).  Floor, ceiling
        and obstacle tops are not included (see :meth:`echo`).
        """
        alpha = np.asarray(angles, dtype=float)
        if alpha.ndim != 1:
            alpha = alpha.reshape(-1)
        cull = len(self._a) > self.cull_above and self._is_fan(alpha)
        hits = self._hits(x, y, alpha, tilt, cull=cull)
        return hits.t, hits.row - 1

    def _is_fan(self, alpha: FloatArray) -> bool:
        """Whether the wedge cull may be used for the rays ``alpha``: a fan of
        ascending angles spanning under 0.9 pi (asked only of a big world)."""
        if len(self._a) <= self.cull_above or not len(alpha):
            return False
        # (np.diff and np.all, without their Python wrappers: asked per fan)
        steps = np.subtract(alpha[1:], alpha[:-1])
        return bool((steps >= 0).all()) and alpha[-1] - alpha[0] < 0.9 * math.pi

    def _hits(
        self,
        x: float,
        y: float,
        alpha: FloatArray,
        tilt: float,
        every: bool = False,
        cull: bool = True,
        incidence: bool = False,
    ) -> Hits:
        """:meth:`Caster.cast` from ``(x, y)`` (``every`` and ``incidence`` as
        there), rows numbered as in ``self._surfaces``.  Above
        :attr:`cull_above` surfaces, a fan first drops the surfaces out of its
        wedge (:meth:`_in_fan`)."""
        h0 = self.sensor.height
        surfaces = self._surfaces if tilt else self._level
        big = len(self._a) > self.cull_above and self._cullable
        if not (cull and big and math.isfinite(x) and math.isfinite(y)):
            # A caster per thread, ray count and beam (level or tilted).
            key: tuple[int, ...] = (get_ident(), len(alpha), bool(tilt))
            caster = self._casters.get(key)
            if caster is None:
                caster = self._casters[key] = Caster(surfaces, len(alpha))
            return caster.cast(x, y, alpha, tilt, h0, every, incidence)
        idx = self._in_fan(x, y, alpha)
        # The same, and by subset size rounded up (the subset padded with row
        # 0, the sentinel that no ray meets).
        size = -(-(len(idx) + 1) // self.cull_block) * self.cull_block
        rows = np.zeros(size, dtype=np.intp)
        rows[1 : len(idx) + 1] = idx + 1
        key = (get_ident(), len(alpha), bool(tilt), size)
        caster = self._casters.get(key)
        if caster is None:
            caster = Caster(surfaces, len(alpha), rows=rows)
            self._casters[key] = caster
        else:
            caster.load(surfaces, rows)
        hits = caster.cast(x, y, alpha, tilt, h0, every, incidence)
        t_every = None
        if hits.t_every is not None:
            t_every = np.full((len(surfaces), len(alpha)), np.inf)
            t_every[rows[1 : len(idx) + 1]] = hits.t_every[1 : len(idx) + 1]
        return Hits(hits.t, rows[hits.row], hits.denom, hits.d, t_every)

    def _in_fan(self, x: float, y: float, alpha: FloatArray) -> NDArray[np.intp]:
        """Indices of the segments that may meet the fan (a conservative cull).

        The fan lies in the wedge between its edge rays, in front of the
        sensor; a segment with both ends beyond one of the wedge's two edge
        lines, or both behind the sensor, cannot meet it.
        """
        # [w_x; w_y] of both ends, w = C - (x, y): each test below is one
        # NumPy call for both ends, then one "and" of the two.
        wx, wy = self._ends_xy[0] - x, self._ends_xy[1] - y
        dx, dy = np.cos(alpha), np.sin(alpha)
        rx, ry, lx, ly = dx[0], dy[0], dx[-1], dy[-1]  # right and left edges
        cx, cy = rx + lx, ry + ly
        eps = -1e-9
        right = (rx * wy - ry * wx) < eps
        left = (wx * ly - wy * lx) < eps
        behind = (cx * wx + cy * wy) < eps
        out = right[0] & right[1]
        out |= left[0] & left[1]
        out |= behind[0] & behind[1]
        return np.flatnonzero(~out)

    # (The signature of the World protocol's echo, kit.world.shapes: the same
    # lines by design.)
    def echo(
        self,
        x: float,
        y: float,
        bearing: float,
        tilt: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> float | None:
        """The range the sensor reads, or ``None`` when no echo comes back.

        The model is the module's (see :mod:`kit.world`).  With a tilt, the
        beam can also meet the floor, the ceiling (both of the walls'
        material) or the top of an obstacle lower than the sensor; these are
        horizontal, so the incidence there is ``pi/2 - |tilt|``.

        Parameters
        ----------
        x, y, bearing : float, m, m, rad
            The sensor's pose: where it stands and where its beam's axis
            points (the world's bearing: 0 along +x, counter-clockwise).
        tilt : float, rad
            Elevation of the beam (motor M1), 0 = horizontal, in (-pi/2, pi/2).
        rng : numpy.random.Generator or None
            Source of the noise, misreadings and piston draws; ``None`` draws
            nothing (deterministic echo).

        Returns
        -------
        r : float or None, m
            Range along the beam (``horizontal / cos(tilt)``), quantised by the
            counter (eqs. 1-3), within ``[range_min, range_max]``.
        """
        sensor = self.sensor
        if rng is not None and sensor.misread > 0 and rng.random() < sensor.misread:
            return self._reading(rng.uniform(sensor.range_min, sensor.range_max))
        # A cone is read several times from one pose (sensor.pings), and a
        # run comes back to the poses of earlier scans: the rays' ranges
        # depend on the pose alone, so they are kept by pose.
        # (The nearest too: with no piston's draw, it is the echo's range.)
        pose = (x, y, bearing, tilt)
        kept = self._ranges_of.get(pose)
        if kept is None:
            r = self._ranges(x, y, bearing, tilt)
            kept = (r, float(r.min()))
            if len(self._ranges_of) >= _RANGES_KEPT:
                self._ranges_of.clear()
            self._ranges_of[pose] = kept
        r, best = kept
        if self._directivity is not None:
            d = self._directivity
            keep = d >= 0.5 if rng is None else rng.random(d.shape) < d
            best = float(np.where(keep, r, np.inf).min())
        if best == math.inf:
            return None
        best /= math.cos(tilt) if tilt else 1.0
        if rng is not None and sensor.noise > 0:
            best += sensor.noise * float(rng.standard_normal())
        return self._reading(best)

    def _ranges(self, x: float, y: float, bearing: float, tilt: float) -> FloatArray:
        """Each ray's horizontal range to the surface it returns from (inf: none),
        steps 1-5 of the echo model, before the piston's draw."""
        alpha = bearing + self._offsets
        # A beam tilted down may meet a low obstacle's top: it needs every
        # crossing of the obstacle's sides, not the nearest alone.
        every = tilt < 0.0 and bool(self._low)
        hits = self._hits(x, y, alpha, tilt, every=every, incidence=True)
        r = em.returning(hits, tilt, self._tables)
        r = em.corner_returns(r, x, y, hits, tilt, self._tables)
        if tilt:
            r = em.horizontal(
                r,
                hits,
                tilt,
                self.sensor.height,
                self.height,
                self.material.critical_angle,
                self._low,
            )
        r.flags.writeable = False  # kept for the next ping from this pose
        return r

    def _reading(self, r: float) -> float | None:
        """The counter's reading of a true range ``r`` (:func:`echo.reading`)."""
        return em.reading(self.sensor, r)

    # --- figures ---------------------------------------------------------------

    def draw(self, ax: Any, *, legend: bool = True) -> Any:
        """Draw the room and its obstacles, coloured by material, on ``ax``."""
        from matplotlib.patches import Polygon

        names = [self.material.name] + [m.name for m in self._obstacle_materials]
        palette = {"smooth": "#4c72b0", "rough": "#a0522d"}
        cycle = ["#55a868", "#c44e52", "#8172b2", "#ccb974", "#64b5cd"]
        colours: dict[str, str] = {}
        for name in names:
            if name not in colours:
                colours[name] = palette.get(name) or cycle[len(colours) % len(cycle)]
        ax.add_patch(
            Polygon(
                self.boundary,
                closed=True,
                fill=False,
                edgecolor=colours[self.material.name],
                linewidth=2.0,
            )
        )
        for ob, mat in zip(self.obstacles, self._obstacle_materials, strict=True):
            ax.add_patch(
                Polygon(
                    ob.polygon,
                    closed=True,
                    facecolor=colours[mat.name],
                    edgecolor="black",
                    linewidth=0.8,
                    alpha=0.8,
                )
            )
        if legend:
            from matplotlib.patches import Patch

            ax.legend(
                handles=[Patch(color=c, label=n) for n, c in colours.items()],
                loc="upper left",
                bbox_to_anchor=(1.01, 1.0),
                fontsize="small",
            )
        xmin, ymin, xmax, ymax = self.bounds()
        pad = 0.02 * max(xmax - xmin, ymax - ymin)
        ax.set_xlim(xmin - pad, xmax + pad)
        ax.set_ylim(ymin - pad, ymax + pad)
        ax.set_aspect("equal")
        return ax

    def __repr__(self) -> str:
        return (
            f"PolygonWorld({len(self.boundary)}-gon room, "
            f"{len(self.obstacles)} obstacles, {len(self._a)} surfaces)"
        )
