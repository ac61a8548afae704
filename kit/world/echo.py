"""The echo model's steps after the ray caster (see :mod:`kit.world`).

Specular dropout (step 3), corner reflectors (step 4), the floor, ceiling and
low obstacles' tops a tilted beam meets (step 2), and the counter with the
range limits (step 6).  :class:`EchoTables` holds, per surface row of the
caster (row 0 the sentinel "no surface", :mod:`kit.world.cast`), what these
steps need, for one world and one sensor.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import NDArray

from kit.sensor import Sensor
from kit.world.cast import Hits

__all__ = ["EchoTables", "LowTop", "concave_corners", "returning", "corner_returns"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_A = TypeVar("_A", FloatArray, BoolArray)

# Rows of [d_x; d_y] that make [[d_x, d_x], [d_y, d_y]] and its swap.
_AT_BOTH_ENDS = np.array([0, 0, 1, 1, 1, 1, 0, 0])


def concave_corners(
    a: FloatArray, b: FloatArray, heights: FloatArray
) -> tuple[BoolArray, BoolArray, FloatArray, FloatArray]:
    """Concave corners at segment ends: ``(at_a, at_b, height_a, height_b)``.

    With free space on the left of every directed segment, the corner at a
    point where a segment arrives and another leaves is concave (less than
    180 deg of free space) when the path turns left there.  A corner is as
    tall as the lower of its two surfaces (``nan`` where there is none).
    """
    m = len(a)
    at_a = np.zeros(m, dtype=bool)
    at_b = np.zeros(m, dtype=bool)
    h_a = np.full(m, np.nan)
    h_b = np.full(m, np.nan)
    starts: dict[tuple[float, float], list[int]] = {}
    for j in range(m):
        starts.setdefault((a[j, 0], a[j, 1]), []).append(j)
    e = b - a
    for j in range(m):
        for k in starts.get((b[j, 0], b[j, 1]), ()):
            if e[j, 0] * e[k, 1] - e[j, 1] * e[k, 0] > 1e-12 * (
                np.hypot(*e[j]) * np.hypot(*e[k])
            ):
                h = min(heights[j], heights[k])
                at_b[j], at_a[k] = True, True
                h_b[j] = h if np.isnan(h_b[j]) else max(h_b[j], h)
                h_a[k] = h if np.isnan(h_a[k]) else max(h_a[k], h)
    return at_a, at_b, h_a, h_b


@dataclass(frozen=True)
class LowTop:
    """The top of an obstacle lower than the sensor, which a beam tilted down
    can meet: its sides' rows in the caster, its height (m) and the critical
    angle of its material (rad)."""

    rows: NDArray[np.intp]
    top: float
    critical_angle: float


def _rows(first: float | list[float] | list[bool], per: _A) -> _A:
    """``per`` (m, ...) with the sentinel row 0 (``first``) in front."""
    return np.concatenate([np.asarray([first], dtype=per.dtype), per])


def _by_end(per: _A) -> _A:
    """A table ``(m + 1, 2)`` by surface as ``(2, m + 1)``, by end."""
    return np.ascontiguousarray(per.T)


@dataclass(frozen=True)
class EchoTables:
    """Per-row tables of one world for one sensor, row 0 the sentinel.

    Attributes
    ----------
    cos_crit_len : (m + 1,) float
        ``|e| cos(critical angle)`` (``-|e|`` for a critical angle of 90 deg,
        so that every incidence returns; ``inf`` at row 0).
    corner_level, corner_any : (2, m + 1) bool
        Concave corners at the surface's ends ``a`` (row 0) and ``b`` (row
        1): those as tall as the sensor (for a level beam), and all of them.
    corner_height : (2, m + 1) float, m
        Their heights (``nan`` where none).
    crit : (m + 1,) float, rad
        Critical angle of the surface's material.
    ends : (2, 2, m + 1) float, m
        The surface's ends, ``[[a_x, b_x], [a_y, b_y]]``.  (In these tables
        the surfaces go along the last axis, which a fan's ``take`` turns
        into its rays: NumPy's loops run fastest along it.)
    h0 : float, m
        The sensor's height.
    tan_half_spacing : float
        ``tan`` of half the angle between two rays.
    wavelength : float, m
        ``c / frequency``: a ray landing this near a corner returns from it.
    """

    cos_crit_len: FloatArray
    corner_level: BoolArray
    corner_any: BoolArray
    corner_height: FloatArray
    crit: FloatArray
    ends: FloatArray
    h0: float
    tan_half_spacing: float
    wavelength: float

    @classmethod
    def of(
        cls,
        a: FloatArray,
        b: FloatArray,
        crit: FloatArray,
        heights: FloatArray,
        sensor: Sensor,
        half_spacing: float,
        frequency: float,
    ) -> EchoTables:
        """The tables of segments ``a -> b`` of critical angles ``crit`` and
        heights ``heights`` for ``sensor``."""
        length = np.hypot(*(b - a).T)
        cos_crit = np.where(crit >= math.pi / 2 - 1e-12, -1.0, np.cos(crit))
        at_a, at_b, h_a, h_b = concave_corners(a, b, heights)
        corner_any = np.column_stack([at_a, at_b])
        corner_height = np.column_stack([h_a, h_b])
        with np.errstate(invalid="ignore"):
            corner_level = corner_any & (sensor.height <= corner_height)
        ends = [np.column_stack([a[:, k], b[:, k]]) for k in (0, 1)]  # x, y
        return cls(
            cos_crit_len=_rows(math.inf, cos_crit * length),
            corner_level=_by_end(_rows([False, False], corner_level)),
            corner_any=_by_end(_rows([False, False], corner_any)),
            corner_height=_by_end(_rows([math.nan, math.nan], corner_height)),
            crit=_rows(0.0, crit),
            ends=np.stack([_by_end(_rows([0.0, 0.0], e)) for e in ends]),
            h0=sensor.height,
            tan_half_spacing=math.tan(half_spacing),
            wavelength=sensor.c / frequency,
        )


def returning(hits: Hits, tilt: float, tables: EchoTables) -> FloatArray:
    """Step 3, specular dropout: each ray's ``t`` where it returns, else inf.

    The incidence's cosine is ``|d x e| / |e| cos(tilt)``; the ray returns
    when it exceeds the cosine of the surface's critical angle.  ``hits``
    must come from a cast with ``incidence``.
    """
    if hits.denom is None:
        raise ValueError("returning() needs hits cast with incidence=True")
    ret = np.abs(hits.denom)
    if tilt:
        ret *= math.cos(tilt)
    return np.where(ret > tables.cos_crit_len.take(hits.row), hits.t, np.inf)


def corner_returns(
    r: FloatArray,
    x: float,
    y: float,
    hits: Hits,
    tilt: float,
    tables: EchoTables,
) -> FloatArray:
    """Step 4, corner reflectors: ``r`` with the rays that return from a corner.

    For the ends ``C`` of the surface a ray met, ``c = C - (x, y)``: the
    corner is in the ray's share of the beam when ``d . c > 0`` and
    ``|d x c| <= tan(half spacing) d . c``; the ray lands within a wavelength
    of it when ``|t d - c| <= wavelength``.  The ray then returns at the
    corner's distance ``|c|``.  A tilted beam's height at the corner must be
    on it, and a corner sends it back tilted the other way, so it returns
    only while ``|tilt|`` is below the critical angle.
    """
    row = hits.row
    flags = (tables.corner_any if tilt else tables.corner_level).take(row, axis=1)
    if not np.count_nonzero(flags):
        return r
    # c as [c_x; c_y] (2, 2 ends, R): both coordinates and both ends in each
    # NumPy call (at 25 rays the calls cost more than their arithmetic), the
    # rays last, along which NumPy's loops run.
    c = tables.ends.take(row, axis=2)
    c[0] -= x
    c[1] -= y
    cc = c * c
    dist = cc[0] + cc[1]
    np.sqrt(dist, out=dist)
    if tilt:
        z = dist * math.tan(tilt)
        z += tables.h0
        # (no height: nan, which compares False, without a warning)
        flags &= z >= 0
        flags &= z <= tables.corner_height.take(row, axis=1)
        flags &= abs(tilt) < tables.crit.take(row)
    # The rays' directions at both ends, [d_x; d_y] and [d_y; d_x], each
    # (2, 2, R) like c, from one take: products of same-shaped arrays are
    # the fastest (a broadcast costs as much as two).
    dd = hits.d.take(_AT_BOTH_ENDS, axis=0).reshape(2, 2, 2, len(row))
    dc = dd[0] * c  # [d_x c_x; d_y c_y]
    dot = dc[0] + dc[1]
    cross = dd[1] * c  # [d_y c_x; d_x c_y]
    at = cross[1] - cross[0]  # d x c
    np.abs(at, out=at)
    at = at <= tables.tan_half_spacing * dot
    h = hits.t * dd[0]
    h -= c  # t d - c
    h *= h
    at |= h[0] + h[1] <= tables.wavelength**2
    at &= flags
    if not np.count_nonzero(at):
        return r
    dist[~at] = np.inf
    return np.minimum(r, np.minimum(dist[0], dist[1]))


def horizontal(
    r: FloatArray,
    hits: Hits,
    tilt: float,
    h0: float,
    room_height: float,
    room_critical_angle: float,
    low: list[LowTop],
) -> FloatArray:
    """Step 2 for a tilted beam: rays that meet the floor, the ceiling or a low
    obstacle's top before any wall.  These are horizontal, so the incidence
    is ``pi/2 - |tilt|``; the floor and ceiling are of the walls' material.
    ``low`` is used only with ``hits.t_every`` (a beam tilted down)."""
    tan_t = math.tan(tilt)
    incidence = 0.5 * math.pi - abs(tilt)
    if tilt < 0.0:
        t_plane = h0 / -tan_t
    else:
        t_plane = max(room_height - h0, 0.0) / tan_t
    t_h = np.full(len(r), t_plane)
    back = np.full(len(r), incidence < room_critical_angle)
    if hits.t_every is not None:
        for ob in low:
            tt = (h0 - ob.top) / -tan_t
            # Inside the footprint at tt: an odd number of its sides crossed.
            inside = np.count_nonzero(hits.t_every[ob.rows] < tt, axis=0) % 2 == 1
            closer = inside & (tt < t_h)
            t_h = np.where(closer, tt, t_h)
            back = np.where(closer, incidence < ob.critical_angle, back)
    first = t_h < hits.t
    return np.where(first, np.where(back, t_h, np.inf), r)


def reading(sensor: Sensor, r: float) -> float | None:
    """Step 6: the range the counter reports for a true range ``r`` (eqs. 1-3,
    :meth:`Sensor.quantise`), or ``None`` outside ``[range_min, range_max]``."""
    if not r > 0:
        return None
    _, r = sensor.quantise(r)
    if r < sensor.range_min or r > sensor.range_max:
        return None
    return r
