"""The grid's cells: where they are, and which of them a sonar cone covers.

The geometry half of :class:`kit.grid.OccupancyGrid`: the grid holds the map
and applies eqs. (4)-(13) and Fig 12; :class:`Cells` converts between points
and cells (the origin at the room's lower-left corner, row 0 at the bottom,
cells half-open), finds the cells a reading reaches and gives each its
distance delta and angle theta from the sensor, the coordinates of sec. 4's
pattern.

**Which cells are in the cone (the kit's reading).**  A cell is represented
by its centre.  Seen from the sensor at ``(x, y)`` with the beam's axis along
``bearing``, the centre is at distance delta and angle theta (wrapped to
[-pi, pi[).  The cells a reading can reach are those whose centre lies in the
circular sector of aperture omega and radius ``r_out`` (the range plus eps, or
``rmax`` for a reading without an echo); the grid keeps those that get some
evidence from the pattern.

**Cost.**  The cell centres are computed once, with the grid.  One reading
visits only the cells of its sector's bounding box (:meth:`Cells._one`); many
readings at once visit, row by row, only the interval where each row of their
boxes cuts the sector (:meth:`Cells._many`), so the cost of a reading does not
grow with the grid.

Examples
--------
>>> import math
>>> cells = Cells(20, 10, 0.2, math.radians(30))
>>> cells._box(0.1, 1.1, 0.0, 2.2)        # columns [0, 12[, rows [3, 8[
(0, 12, 3, 8)
>>> index, delta, theta = cells._one(0.1, 1.1, 0.0, 2.2)
>>> index.shape == delta.shape == theta.shape == (5, 12)
True
"""

from __future__ import annotations

import functools
import math
from typing import Any, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Cells", "MARGIN", "sector_middles"]

MARGIN = 1e-9  # m, widens bounding boxes against rounding at their edges

Floats = NDArray[np.float64]
Ints = NDArray[np.int64]
#: The four axis directions, where an arc can reach its extreme x or y, with
#: their cosines and sines (as math computes them).
_AXES = tuple(
    (a, math.cos(a), math.sin(a)) for a in (0.0, math.pi / 2, math.pi, -math.pi / 2)
)


class Cells:
    """The cells of a ``rows`` x ``cols`` grid of side ``cell``, and the cones'.

    :class:`kit.grid.OccupancyGrid` is one: it adds the map.  The coordinate
    conversions are public; the cone methods (``_box``, ``_one``, ``_many``,
    ``_arc``) take checked values and serve the grid's readings.

    Parameters
    ----------
    cols, rows : int
        Size of the grid in cells.
    cell : float, m
        Side of a square cell.
    omega : float, rad
        Aperture of the cones, in (0, pi).
    """

    def __init__(self, cols: int, rows: int, cell: float, omega: float) -> None:
        self.cols, self.rows, self.cell, self.omega = cols, rows, cell, omega
        self.xc: Floats = (
            np.arange(cols, dtype=np.float64) + 0.5
        ) * cell  # the cells' centres
        self.yc: Floats = (np.arange(rows, dtype=np.float64) + 0.5) * cell
        self.index: Ints = np.arange(rows * cols).reshape(rows, cols)
        self.xcf: Floats = np.tile(self.xc, rows)  # x of each cell, by flat index

    @overload
    def w2g(self, x: float, y: float) -> tuple[int, int]: ...
    @overload
    def w2g(self, x: ArrayLike, y: ArrayLike) -> tuple[Ints, Ints]: ...
    def w2g(self, x: ArrayLike, y: ArrayLike) -> tuple[int, int] | tuple[Ints, Ints]:
        """Cell ``(col, row)`` holding the point ``(x, y)`` (m).

        Cells are half-open: ``col = floor(x / cell)``.  Points outside the grid
        give indices outside ``[0, cols[`` x ``[0, rows[`` (:meth:`contains`).

        >>> Cells(75, 45, 0.19812, 0.5).w2g(10.5 * 0.19812, 10.5 * 0.19812)
        (10, 10)
        """
        col = np.floor(np.asarray(x, dtype=float) / self.cell).astype(np.int64)
        row = np.floor(np.asarray(y, dtype=float) / self.cell).astype(np.int64)
        if col.ndim == 0 and row.ndim == 0:
            return int(col), int(row)
        return col, row

    @overload
    def g2w(self, col: int, row: int) -> tuple[float, float]: ...
    @overload
    def g2w(self, col: ArrayLike, row: ArrayLike) -> tuple[Floats, Floats]: ...
    def g2w(
        self, col: ArrayLike, row: ArrayLike
    ) -> tuple[float, float] | tuple[Floats, Floats]:
        """Centre ``(x, y)`` in metres of the cell ``(col, row)``.

        >>> Cells(10, 10, 0.5, 0.5).g2w(0, 3)
        (0.25, 1.75)
        """
        x = (np.asarray(col, dtype=float) + 0.5) * self.cell
        y = (np.asarray(row, dtype=float) + 0.5) * self.cell
        if x.ndim == 0 and y.ndim == 0:
            return float(x), float(y)
        return x, y

    @overload
    def contains(self, col: int, row: int) -> bool: ...
    @overload
    def contains(self, col: ArrayLike, row: ArrayLike) -> NDArray[np.bool_]: ...
    def contains(self, col: ArrayLike, row: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``(col, row)`` is a cell of the grid (bool or array of bool).

        >>> c = Cells(20, 10, 0.2, 0.5)
        >>> c.contains(*c.w2g(3.9, 1.9)), c.contains(*c.w2g(4.1, 1.0))
        (True, False)
        """
        col = np.asarray(col)
        row = np.asarray(row)
        inside = (col >= 0) & (col < self.cols) & (row >= 0) & (row < self.rows)
        return bool(inside) if inside.ndim == 0 else inside

    @overload
    def _span(self, lo: float, hi: float, n: int) -> tuple[int, int]: ...
    @overload
    def _span(self, lo: Floats, hi: Floats, n: int) -> tuple[Ints, Ints]: ...
    def _span(
        self, lo: float | Floats, hi: float | Floats, n: int
    ) -> tuple[int, int] | tuple[Ints, Ints]:
        """Cells [i0, i1[ whose centre (i + 1/2) * cell lies in [lo, hi] (m), in [0, n].

        Plain floats take a fast path, arrays NumPy's: the same arithmetic.

        >>> Cells(20, 10, 0.2, 0.5)._span(0.3, 0.9, 20)
        (1, 5)
        """
        if isinstance(lo, float) and isinstance(hi, float):
            i0 = math.ceil(lo / self.cell - 0.5)
            i1 = math.floor(hi / self.cell + 0.5)
            return min(max(i0, 0), n), min(max(i1, 0), n)
        c0 = np.clip(np.ceil(lo / self.cell - 0.5), 0, n).astype(np.int64)
        c1 = np.clip(np.floor(hi / self.cell + 0.5), 0, n).astype(np.int64)
        return c0, c1

    @overload
    def _box(
        self, x: float, y: float, b: float, r_out: float
    ) -> tuple[int, int, int, int]: ...
    @overload
    def _box(
        self, x: Floats, y: Floats, b: Floats, r_out: Floats
    ) -> tuple[Ints, Ints, Ints, Ints]: ...
    def _box(
        self,
        x: float | Floats,
        y: float | Floats,
        b: float | Floats,
        r_out: float | Floats,
    ) -> tuple[int, int, int, int] | tuple[Ints, Ints, Ints, Ints]:
        """Cells [c0, c1[ x [r0, r1[ whose centres may lie in the cone(s).

        The sector with its apex at ``(x, y)`` (m), its axis along ``b`` (rad)
        and radius ``r_out`` (m) lies within the box of its apex, the ends of
        its arc and the arc's extremes in the axis directions it spans,
        widened by :data:`MARGIN`.  Floats for one cone, arrays for many.
        """
        half = self.omega / 2
        scalar = isinstance(b, float)
        cos, sin = (math.cos, math.sin) if scalar else (np.cos, np.sin)
        # Floats or arrays, as the arguments (min and max reduce either).
        px: list[Any] = [x, x + r_out * cos(b - half), x + r_out * cos(b + half)]
        py: list[Any] = [y, y + r_out * sin(b - half), y + r_out * sin(b + half)]
        for a, cos_a, sin_a in _AXES:
            # The arc reaches its extreme in direction a if a is inside the beam;
            # otherwise the apex stands in (it is in the box already).
            off: Any = (a - b + math.pi) % (2 * math.pi) - math.pi  # float or array
            if scalar:  # (the apex, x + 0 cos_a, is in the box: nothing to add)
                if abs(off) <= half:
                    px.append(x + r_out * cos_a)
                    py.append(y + r_out * sin_a)
                continue
            reach = (abs(off) <= half) * r_out  # r_out or 0, exactly
            px.append(x + reach * cos_a)
            py.append(y + reach * sin_a)
        if scalar:
            lo_x, hi_x = min(px) - MARGIN, max(px) + MARGIN
            lo_y, hi_y = min(py) - MARGIN, max(py) + MARGIN
        else:
            lo_x, hi_x = np.min(px, axis=0) - MARGIN, np.max(px, axis=0) + MARGIN
            lo_y, hi_y = np.min(py, axis=0) - MARGIN, np.max(py, axis=0) + MARGIN
        return (*self._span(lo_x, hi_x, self.cols), *self._span(lo_y, hi_y, self.rows))

    def _one(
        self, x: float, y: float, b: float, r_out: float
    ) -> tuple[Ints, Floats, Floats] | None:
        """The cells of one cone's box: flat indices, delta (m) and theta (rad).

        Arrays of the box's shape (rows, cols); None when the box is empty
        (the cone lies outside the grid).  theta is wrapped to [-pi, pi[.
        """
        c0, c1, r0, r1 = self._box(x, y, b, r_out)
        if c0 >= c1 or r0 >= r1:
            return None
        dx = self.xc[c0:c1] - x
        dy = self.yc[r0:r1] - y
        # (Each step in place: the same arithmetic, without a new array each.)
        delta = (dy * dy)[:, None] + dx * dx
        np.sqrt(delta, out=delta)
        theta = np.arctan2(dy[:, None], dx)
        theta += np.pi - b
        theta %= 2 * np.pi
        theta -= np.pi
        return self.index[r0:r1, c0:c1], delta, theta

    def _many(
        self, xs: Floats, ys: Floats, bs: Floats, r_out: Floats, r0: Ints, r1: Ints
    ) -> tuple[Ints, Ints, Floats, Floats]:
        """The cells of many cones, cone by cone: flat index, cone, delta, theta.

        Each row [r0, r1[ of a cone's box (:meth:`_box`) cuts the cone (a
        convex sector) along one interval, found from the arc's circle and the
        two edges' half-planes (widened by :data:`MARGIN`); only the cells of
        these intervals are returned, in the order of the cones, then of the
        rows.  delta and theta are computed as :meth:`_one` does, element by
        element.
        """
        h = np.maximum(r1 - r0, 0)
        k = np.repeat(np.arange(xs.size), h)  # the reading of each row
        row = r0[k] + np.arange(k.size) - np.repeat(np.cumsum(h) - h, h)
        dy_row = self.yc[row] - ys[k]
        # The interval [lo, hi] of X = x - x_s inside the sector on this row.
        reach = r_out[k] + MARGIN
        chord2 = reach * reach - dy_row * dy_row
        chord = np.sqrt(np.maximum(chord2, 0.0))
        lo, hi, empty = -chord, chord, chord2 < 0
        right, left = bs[k] - self.omega / 2, bs[k] + self.omega / 2
        with np.errstate(divide="ignore", invalid="ignore"):
            # Inside the right edge: sin(a1) X <= cos(a1) dy + margin; inside the
            # left edge: -sin(a2) X <= margin - cos(a2) dy.  Both are s X <= t.
            for s, t in (
                (np.sin(right), np.cos(right) * dy_row + MARGIN),
                (-np.sin(left), MARGIN - np.cos(left) * dy_row),
            ):
                q = t / s
                hi = np.where(s > 0, np.minimum(hi, q), hi)
                lo = np.where(s < 0, np.maximum(lo, q), lo)
                empty |= (s == 0) & (t < 0)
        x0 = xs[k]
        c_lo, c_hi = self._span(x0 + lo, x0 + hi, self.cols)
        length = np.where(empty, 0, np.maximum(c_hi - c_lo, 0))
        start = row * self.cols + c_lo
        # All the cells of all the intervals, interval after interval.
        first = np.cumsum(length) - length
        flat = np.arange(int(length.sum())) + np.repeat(start - first, length)
        which = np.repeat(k, length)
        dy = np.repeat(dy_row, length)
        dx = self.xcf[flat] - xs[which]
        d2 = (dy * dy) + dx * dx
        delta = np.sqrt(d2)
        theta = (np.arctan2(dy, dx) + (np.pi - bs)[which]) % (2 * np.pi) - np.pi
        return flat, which, delta, theta

    def _arc(self, x: float, y: float, b: float, r: float, n: int) -> tuple[Ints, Ints]:
        """Rows and columns of the cells holding the middles of ``n`` equal
        sectors of the arc at range ``r``, from the beam's right to its left,
        moved to the nearest border cell when outside the grid.

        >>> Cells(20, 10, 0.2, math.radians(30))._arc(0.1, 1.1, 0.0, 2.0, 4)[1].tolist()
        [10, 10, 10, 10]
        """
        a = b + sector_middles(self.omega, n)
        col, row = self.w2g(x + r * np.cos(a), y + r * np.sin(a))
        # np.clip, in two ufuncs (np.clip's wrappers cost more on 4 cells).
        row = np.minimum(np.maximum(row, 0), self.rows - 1)
        return row, np.minimum(np.maximum(col, 0), self.cols - 1)


@functools.lru_cache(maxsize=64)
def sector_middles(omega: float, n: int) -> Floats:
    """The angles theta (rad) of the middles of ``n`` equal sectors across
    ``[-omega/2, omega/2]``, from the beam's right to its left (read-only:
    the same for every reading of a grid, so computed once).

    >>> sector_middles(1.0, 4).tolist()
    [-0.375, -0.125, 0.125, 0.375]
    """
    theta = -omega / 2 + (np.arange(n) + 0.5) * omega / n
    theta.flags.writeable = False
    return theta
