"""The ray caster: the nearest surface each ray of a fan meets.

One implementation serves the echo model (front faces only, with the beam's
height test), :meth:`PolygonWorld.cast` and the lessons' :func:`cast_rays`
(both faces, no height).  A ray from ``(x, y)`` in direction ``d`` meets the
segment ``a + s e`` where

.. math:: (x, y) + t\\,d = a + s\\,e, \\quad t > 0, \\; 0 \\le s \\le 1

solved by Cramer's rule with :math:`w = a - (x, y)`:
:math:`t = (w \\times e) / (d \\times e)`, :math:`s = (w \\times d) / (d \\times e)`.
Every array is ``(m + 1, R)``: surfaces along the rows, rays along the
columns.  Row 0 is a *sentinel*, a surface of zero length that no ray meets:
the row of a ray's nearest hit (its ``argmin``) is then 0 for "none", the
world's per-surface tables (which have the same row 0) are indexed by it
without a test, and the surface's own index is ``row - 1``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["cast_rays", "Surfaces", "Caster", "Hits"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

# Tolerance on the segment parameter s, so that a ray through a shared vertex
# of two surfaces cannot slip between them.
S_EPS = 1e-9
# Rays start a hair beyond the sensor, so that a sensor touching a wall does
# not see that wall at range 0.
T_MIN = 1e-9


def _smallest_invertible() -> float:
    """The smallest positive double whose reciprocal is finite."""
    x = 1.0 / np.finfo(float).max
    with np.errstate(divide="ignore", over="ignore"):
        while np.isfinite(1.0 / np.nextafter(x, 0.0)):
            x = np.nextafter(x, 0.0)
        while not np.isfinite(1.0 / x):
            x = np.nextafter(x, 1.0)
    return float(x)


# Below this, ``1 / denom`` overflows, and such a crossing never passes the
# ``s`` test (``s`` is then infinite or nan): treating it as parallel changes
# nothing, and keeps every quotient finite.
D_MIN = _smallest_invertible()
# A ray meets a surface where ``-(1 + S_EPS) <= -s <= S_EPS``: it misses
# where ``-s <= _NS_LO`` or ``_NS_HI <= -s``, the bounds the next doubles
# out (the same outcome for every double, nan included, as the strict test).
_NS_LO = float(np.nextafter(-(1.0 + S_EPS), -np.inf))
_NS_HI = float(np.nextafter(S_EPS, np.inf))


class Surfaces:
    """Segments ``a -> a + e`` ready for :class:`Caster`, sentinel at row 0.

    The rows of one ``(5, m + 1)`` table, so that a subset of the surfaces
    is one ``take`` (:meth:`Caster.load`).

    Attributes
    ----------
    ay, ax, ex, ey : (m + 1,) float arrays, m
        Start points and edge vectors (row 0: zeros).
    heights : (m + 1,) float array, m
        Tops of the surfaces, for a tilted beam's height test.
    """

    def __init__(self, table: FloatArray):
        self.table = table
        self.a_yx = table[0:2]  # [a_y; a_x]
        self.ay, self.ax, self.ex, self.ey = table[0], table[1], table[2], table[3]
        self.heights = table[4]

    @classmethod
    def of(
        cls,
        a: ArrayLike,
        b: ArrayLike,
        heights: ArrayLike | None = None,
    ) -> Surfaces:
        """Surfaces from segment ends ``a``, ``b`` ``(m, 2)`` of tops
        ``heights`` ``(m,)`` (m, default infinite)."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        e = np.asarray(b, dtype=float).reshape(-1, 2) - a
        m = len(a)
        tops = np.full(m, np.inf) if heights is None else np.asarray(heights, float)
        table = np.zeros((5, m + 1))
        table[:4, 1:] = a[:, 1], a[:, 0], e[:, 0], e[:, 1]
        table[4, 1:] = tops
        return cls(table)

    def level(self, h0: float) -> Surfaces:
        """The surfaces a level beam at height ``h0`` can meet: the others
        (lower than ``h0``, passed over) become zero-length, like row 0."""
        table = self.table.copy()
        table[2:4, self.heights < h0] = 0.0
        return Surfaces(table)

    def __len__(self) -> int:
        return self.table.shape[1]


@dataclass(slots=True)
class Hits:
    """What :meth:`Caster.cast` found, per ray.

    (A slotted dataclass: made once per fan, it costs half a NamedTuple.)

    Attributes
    ----------
    t : (R,) float array, m
        Distance along the ray to its nearest hit, ``inf`` for none.
    row : (R,) int array
        Row of that surface in the caster's :class:`Surfaces` (0: none).
    denom : (R,) float array or None
        With ``incidence``: ``d x e`` of that surface (0 for none);
        ``|d x e| / |e|`` is the cosine of the horizontal incidence.
    d : (2, R) float array
        The rays' directions ``[cos alpha; sin alpha]``: the caster's own
        array, overwritten by its next cast.
    t_every : (m + 1, R) float array or None
        With ``every``: the distance of every crossing (``inf`` for none),
        before the height test.
    """

    t: FloatArray
    row: IntArray
    denom: FloatArray | None
    d: FloatArray
    t_every: FloatArray | None = None


class Caster:
    """Casts fans of ``rays`` rays against ``surfaces``.

    The work arrays are allocated once and overwritten by each call (so one
    instance serves one thread); :meth:`cast` returns fresh arrays.  Every
    step is one NumPy call on a whole ``(m + 1, R)`` array, written into
    those arrays: at the kit's sizes (tens of surfaces, 25 rays) a call's
    overhead costs as much as its arithmetic.

    Parameters
    ----------
    surfaces : Surfaces
    rays : int
        Rays per fan.
    rows : (k,) int array, optional
        Cast against these rows of ``surfaces`` only (see :meth:`load`).
    both_sides : bool
        Meet a surface from either side; otherwise (the echo model) only its
        front, ``d x e > 0``, the side with the free space on the left.

    Examples
    --------
    >>> s = Surfaces.of([[2.0, -1.0]], [[2.0, 1.0]])
    >>> hits = Caster(s, 2).cast(0.0, 0.0, np.array([0.0, np.pi]))
    >>> hits.t.tolist(), hits.row.tolist()
    ([2.0, inf], [1, 0])
    """

    def __init__(
        self,
        surfaces: Surfaces,
        rays: int,
        both_sides: bool = False,
        rows: IntArray | None = None,
    ):
        m = len(surfaces) if rows is None else len(rows)
        self.rays = rays
        self.both_sides = both_sides
        # cols @ [d_x; d_y] = [e_y d_x; w_y d_x; e_x d_y; w_x d_y], (4m, R), each
        # entry one product plus an exact zero, in one BLAS call (w = a - (x, y)):
        # cols is, by columns, [e_y, w_y, 0, 0] and [0, 0, e_x, w_x].  Both
        # columns lie in one buffer, padded so that [w_y; w_x], 6m apart, is
        # also a plain (2, m) view of it: one subtraction per call writes both.
        buf = np.zeros(13 * m)
        self.cols = buf[: 8 * m].reshape(2, 4 * m).T
        self.w = buf[m : 13 * m].reshape(2, 6 * m)[:, :m]  # [w_y; w_x]
        self.table = np.empty((len(surfaces.table), m))  # the surfaces: load()
        self.a_yx, self.e_xy = self.table[0:2], self.table[2:4]
        self.e_y, self.e_x = self.cols[:m, 0], self.cols[2 * m : 3 * m, 1]
        self.pos = np.empty((2, 1))  # [y; x] of the sensor
        self.cross = np.empty((2, m))  # [w_y e_x; w_x e_y]
        self.nt = np.empty((m, 1))  # w x e, the numerator of t
        self.d = np.empty((2, rays))  # [d_x; d_y]
        self.pq = np.empty((4 * m, rays))
        self.p, self.q = self.pq[: 2 * m], self.pq[2 * m :]
        self.b = np.empty((2 * m, rays))  # [d x e; -(w x d)]
        self.denom, self.mns = self.b[:m], self.b[m:]
        self.invertible = np.empty((m, rays), dtype=bool)
        # A ray misses where -s > eps, t <= T_MIN or -s < -(1 + eps): all three
        # tests are one comparison, lhs <= rhs, of two overlapping windows of
        # one buffer, [hi, t, -s, T_MIN, lo] (the constant planes full-sized:
        # comparing same-shaped arrays is the fastest).
        tests = np.empty((5, m, rays))
        tests[0], tests[3], tests[4] = _NS_HI, T_MIN, _NS_LO
        self.lhs, self.rhs = tests[0:3], tests[2:5]  # [hi, t, -s], [-s, T_MIN, lo]
        self.t, self.ns = tests[1], tests[2]
        # A tilted beam misses where z < 0 or the surface's top < z: likewise
        # one comparison, of [z, heights] < [0, z] in [0, z, heights].
        beam = np.zeros((3, m, rays))
        self.zt, self.heights = beam[1], beam[2]
        self.z_lhs, self.z_rhs = beam[1:3], beam[0:2]  # [z, heights], [0, z]
        self.heights_loaded = False  # whether load() has filled self.heights
        # The tests' outcomes: -s above eps, t too near, -s below -(1 + eps),
        # then the tilted beam's z under the floor, z over the surface.
        failed = np.empty((5, m, rays), dtype=bool)
        self.failed_ray, self.failed_beam = failed[:3], failed[3:]
        self.failed_each = tuple(failed)  # (ORed one by one: a reduction over
        # the first axis is slower, and much slower for large m)
        self.fail = np.empty((m, rays), dtype=bool)
        # Views made once (making a view costs as much as a small operation).
        self.dx, self.dy = self.d
        self.wy_ex, self.wx_ey = self.cross
        self.nt_m = self.nt[:, 0]
        self.columns = np.arange(rays)
        self.load(surfaces, rows)

    def load(self, surfaces: Surfaces, rows: IntArray | None = None) -> None:
        """Cast against ``surfaces`` from now on, or against their ``rows``:
        as many rows as the caster was made for, row 0 first (pad a subset
        with row 0, the sentinel, which no ray meets).  The wedge-culled
        worlds reuse one caster this way: arrays this size, allocated anew
        for every fan, would cost more than the arithmetic."""
        if rows is None:
            self.table[...] = surfaces.table
        else:
            np.take(surfaces.table, rows, axis=1, out=self.table)
        self.e_y[...] = self.table[3]
        self.e_x[...] = self.table[2]
        self.heights_loaded = False  # copied into self.heights by a tilted cast

    def cast(
        self,
        x: float,
        y: float,
        alpha: FloatArray,
        tilt: float = 0.0,
        h0: float = 0.0,
        every: bool = False,
        incidence: bool = False,
    ) -> Hits:
        """Each ray's nearest surface, from ``(x, y)`` at angles ``alpha`` (R,).

        ``every`` keeps :attr:`Hits.t_every`, ``incidence``
        :attr:`Hits.denom` (left out by default: a cast alone needs only
        ``t`` and ``row``, and the copy costs one NumPy call).

        With ``tilt`` (rad, the beam's elevation) the ray at horizontal
        distance ``t`` is at height ``h0 + t tan(tilt)``, and meets only the
        surfaces whose height range holds it; a level beam meets them all
        (cast it against :meth:`Surfaces.level`).  A ray from a non-finite
        position meets nothing.
        """
        if not (math.isfinite(x) and math.isfinite(y)):
            return self._nowhere(alpha, every, incidence)
        fail, denom, ok = self.fail, self.denom, self.invertible
        # (The out arrays passed by position: a keyword costs a little per call,
        # and a fan's arithmetic, a few microseconds, is spread over twenty.)
        np.cos(alpha, self.dx)
        np.sin(alpha, self.dy)
        self.pos[0, 0], self.pos[1, 0] = y, x
        np.subtract(self.a_yx, self.pos, self.w)
        np.multiply(self.w, self.e_xy, self.cross)
        np.subtract(self.wx_ey, self.wy_ex, self.nt_m)
        np.dot(self.cols, self.d, self.pq)
        np.subtract(self.p, self.q, self.b)
        np.greater_equal(denom, D_MIN, ok)
        if self.both_sides:
            ok |= denom <= -D_MIN
        # 1 / denom goes where t will be, then becomes t in place (an array
        # fewer to stream through, which the large worlds feel).
        inv = t = self.t
        inv.fill(0.0)  # t = 0 where not invertible: fails t > T_MIN
        np.reciprocal(denom, out=inv, where=ok)
        np.multiply(self.mns, inv, self.ns)
        np.multiply(self.nt, inv, t)
        np.less_equal(self.lhs, self.rhs, self.failed_ray)
        above, near, below, under, over = self.failed_each
        np.logical_or(above, near, fail)
        fail |= below
        t_every = np.where(fail, np.inf, t) if every else None
        if tilt:
            if not self.heights_loaded:
                self.heights[...] = self.table[4][:, None]
                self.heights_loaded = True
            zt = np.multiply(t, math.tan(tilt), self.zt)
            zt += h0
            np.less(self.z_lhs, self.z_rhs, self.failed_beam)
            fail |= under
            fail |= over
        np.putmask(t, fail, np.inf)
        row = t.argmin(axis=0)
        # (one fancy index: faster than a flat index's three NumPy calls)
        hit_denom = denom[row, self.columns] if incidence else None
        return Hits(t[row, self.columns], row, hit_denom, self.d, t_every)

    def _nowhere(self, alpha: FloatArray, every: bool, incidence: bool) -> Hits:
        """The hits of rays from a non-finite position: none."""
        rays = self.rays
        none = np.zeros(rays, dtype=np.intp)
        t_none = np.full((len(self.table[0]), rays), np.inf) if every else None
        d = np.array([np.cos(alpha), np.sin(alpha)])
        denom = np.zeros(rays) if incidence else None
        return Hits(np.full(rays, np.inf), none, denom, d, t_none)


def cast_rays(
    x: float, y: float, angles: ArrayLike, a: ArrayLike, b: ArrayLike
) -> tuple[FloatArray, IntArray]:
    """Nearest intersection of each ray with a set of segments.

    A ray from ``(x, y)`` at angle ``alpha`` meets segment ``(a, b)`` where

    .. math:: (x, y) + t\\,d = a + s\\,(b - a), \\quad d = (\\cos\\alpha,
              \\sin\\alpha), \\; t > 0, \\; 0 \\le s \\le 1

    solved by Cramer's rule, :math:`t = (w \\times e)/(d \\times e)`,
    :math:`s = (w \\times d)/(d \\times e)` with :math:`w = a - (x, y)`,
    :math:`e = b - a`; parallel segments are never met.  Vectorised over rays x
    segments (:class:`Caster`, both faces).

    Parameters
    ----------
    x, y : float, m
        Origin of the rays.
    angles : (R,) array, rad
    a, b : (m, 2) arrays, m
        Segment ends.

    Returns
    -------
    t : (R,) array, m
        Distance to the nearest segment, ``inf`` when a ray meets none.
    j : (R,) int array
        Index of that segment, -1 when none.

    Examples
    --------
    >>> t, j = cast_rays(0.0, 0.0, [0.0, 3.0], [[2.0, -1.0]], [[2.0, 1.0]])
    >>> t.tolist(), j.tolist()
    ([2.0, inf], [0, -1])
    """
    alpha = np.asarray(angles, dtype=float).reshape(-1)
    caster = Caster(Surfaces.of(a, b), len(alpha), both_sides=True)
    with np.errstate(over="ignore"):  # (a near-parallel crossing: inf, never met)
        hits = caster.cast(x, y, alpha)
    return hits.t, hits.row - 1
