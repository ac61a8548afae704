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
the row of a ray's nearest hit is then ``jj = argmin + 0`` with 0 for "none",
and the world's per-surface tables (with the same row 0) are indexed by
``jj`` without a test; the surface's own index is ``jj - 1``.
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
# ``-(1 + S_EPS) <= -s <= S_EPS`` written with a strict lower bound.
_NS_HI = S_EPS
_NS_LO = float(np.nextafter(-(1.0 + S_EPS), -np.inf))


@dataclass(frozen=True)
class Surfaces:
    """Segments ``a -> a + e`` ready for :class:`Caster`, sentinel at row 0.

    Attributes
    ----------
    ax, ay, ex, ey : (m + 1,) float arrays, m
        Start points and edge vectors (row 0: zeros).
    heights : (m + 1, 1) float array, m
        Tops of the surfaces, for a tilted beam's height test.
    level_t_min : (m + 1, 1) float array, m
        Smallest ``t`` a level beam keeps: :data:`T_MIN`, or ``inf`` on a
        surface lower than the sensor (a level beam passes over it).
    index : (m + 1,) int array
        Each row's index in the world's surfaces (row 0: -1).
    """

    ax: FloatArray
    ay: FloatArray
    ex: FloatArray
    ey: FloatArray
    heights: FloatArray
    level_t_min: FloatArray
    index: IntArray

    @classmethod
    def of(
        cls,
        a: ArrayLike,
        b: ArrayLike,
        heights: ArrayLike | None = None,
        h0: float = 0.0,
    ) -> Surfaces:
        """Surfaces from segment ends ``a``, ``b`` ``(m, 2)``; with ``heights``
        ``(m,)``, a level beam at ``h0`` passes over those lower than ``h0``."""
        a = np.asarray(a, dtype=float).reshape(-1, 2)
        e = np.asarray(b, dtype=float).reshape(-1, 2) - a
        if heights is None:
            tops = np.full(len(a), np.inf)
        else:
            tops = np.asarray(heights, dtype=float)
        zero = np.zeros(1)
        t_min = np.where(h0 <= tops, T_MIN, np.inf)
        return cls(
            ax=np.concatenate([zero, a[:, 0]]),
            ay=np.concatenate([zero, a[:, 1]]),
            ex=np.concatenate([zero, e[:, 0]]),
            ey=np.concatenate([zero, e[:, 1]]),
            heights=np.concatenate([zero, tops])[:, None],
            level_t_min=np.concatenate([[T_MIN], t_min])[:, None],
            index=np.arange(-1, len(a), dtype=np.intp),
        )

    def __len__(self) -> int:
        return len(self.ax)

    def take(self, rows: IntArray) -> Surfaces:
        """The surfaces of ``rows`` (indices of :attr:`index` + 1), after the
        sentinel."""
        rows = np.concatenate([[0], rows]).astype(np.intp)
        return Surfaces(
            ax=self.ax[rows],
            ay=self.ay[rows],
            ex=self.ex[rows],
            ey=self.ey[rows],
            heights=self.heights[rows],
            level_t_min=self.level_t_min[rows],
            index=self.index[rows],
        )


@dataclass(frozen=True)
class Hits:
    """What :meth:`Caster.cast` found, per ray.

    Attributes
    ----------
    t : (R,) float array, m
        Distance along the ray to its nearest hit, ``inf`` for none.
    row : (R,) int array
        Row of that surface in the caster's :class:`Surfaces` (0: none).
    denom : (R,) float array
        ``d x e`` of that surface (0 for none): ``|d x e| / |e|`` is the
        cosine of the horizontal incidence.
    t_every : (m + 1, R) float array or None
        With ``every``: the distance of every crossing (``inf`` for none),
        before the height test.
    """

    t: FloatArray
    row: IntArray
    denom: FloatArray
    t_every: FloatArray | None = None


class Caster:
    """Casts fans of ``rays`` rays against ``surfaces``.

    The arrays are allocated once and overwritten by each call, so one
    instance serves one thread; :meth:`cast` returns fresh arrays.

    Parameters
    ----------
    surfaces : Surfaces
    rays : int
        Rays per fan.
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

    def __init__(self, surfaces: Surfaces, rays: int, both_sides: bool = False):
        m = len(surfaces)
        self.surfaces = surfaces
        self.rays = rays
        self.both_sides = both_sides
        # [e_y; w_y] and [e_x; w_x], w = a - (x, y): one outer product each
        # with d_x and d_y gives [d x e; d x w] (the numerators).
        self.u = np.concatenate([surfaces.ey, np.empty(m)])
        self.v = np.concatenate([surfaces.ex, np.empty(m)])
        self.wy, self.wx = self.u[m:], self.v[m:]
        self.p = np.empty((2 * m, rays))
        self.q = np.empty((2 * m, rays))
        self.b = np.empty((2 * m, rays))
        self.denom, self.mns = self.b[:m], self.b[m:]  # d x e and -(w x d)
        self.nt = np.empty((m, 1))  # w x e
        self.ok = np.empty((m, rays), dtype=bool)
        self.test = np.empty((m, rays), dtype=bool)
        self.inv = np.empty((m, rays))
        self.ns = np.empty((m, rays))  # -s
        self.t = np.empty((m, rays))
        self.zt = np.empty((m, rays))
        self.columns = np.arange(rays)

    def cast(
        self,
        x: float,
        y: float,
        alpha: FloatArray,
        tilt: float = 0.0,
        h0: float = 0.0,
        every: bool = False,
    ) -> Hits:
        """Each ray's nearest surface, from ``(x, y)`` at angles ``alpha`` (R,).

        With ``tilt`` (rad, the beam's elevation) the ray at horizontal
        distance ``t`` is at height ``h0 + t tan(tilt)``, and meets only the
        surfaces whose height range holds it; a level beam meets the surfaces
        not lower than ``h0``.
        """
        s = self.surfaces
        dx, dy = np.cos(alpha), np.sin(alpha)
        np.subtract(s.ay, y, out=self.wy)
        np.subtract(s.ax, x, out=self.wx)
        nt = self.nt[:, 0]
        np.multiply(self.wx, s.ey, out=nt)
        nt -= self.wy * s.ex
        np.multiply.outer(self.u, dx, out=self.p)
        np.multiply.outer(self.v, dy, out=self.q)
        np.subtract(self.p, self.q, out=self.b)
        denom, ok, test, inv = self.denom, self.ok, self.test, self.inv
        np.greater_equal(denom, D_MIN, out=ok)
        if self.both_sides:
            ok |= denom <= -D_MIN
        inv.fill(0.0)  # t = 0 where not invertible: fails t > T_MIN
        np.reciprocal(denom, out=inv, where=ok)
        np.multiply(self.mns, inv, out=self.ns)
        t = np.multiply(self.nt, inv, out=self.t)
        np.less_equal(self.ns, _NS_HI, out=ok)
        ok &= np.greater(self.ns, _NS_LO, out=test)
        ok &= np.greater(t, T_MIN if tilt else s.level_t_min, out=test)
        t_every = np.where(ok, t, np.inf) if every else None
        if tilt:
            zt = np.multiply(t, math.tan(tilt), out=self.zt)
            zt += h0
            ok &= np.greater_equal(zt, 0.0, out=test)
            ok &= np.less_equal(zt, s.heights, out=test)
        np.logical_not(ok, out=test)
        np.putmask(t, test, np.inf)
        row = t.argmin(axis=0)
        best = t[row, self.columns]
        return Hits(best, row, denom[row, self.columns], t_every)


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
    hits = Caster(Surfaces.of(a, b), len(alpha), both_sides=True).cast(x, y, alpha)
    return hits.t, hits.row - 1
