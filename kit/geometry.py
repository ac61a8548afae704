"""Plane geometry shared by the simulator, the emulator and the scenario checks.

The base of the robot may not come nearer than a clearance to any surface of
the world; :func:`path_clear` and :class:`Walls` answer that for a straight
move.  Both the simulated rig (:mod:`kit.rig.simulated`) and the serial rig's
emulator (:mod:`kit.rig.emulator`) use them, so the two refuse the same moves.
:func:`where`, :func:`crossings` and :func:`self_intersection` check a
scenario's polygons; they work in blocks of at most :data:`BLOCK` point-edge
pairs, so a polygon of 1000 vertices costs a few MB, not hundreds.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Walls", "path_clear", "where", "crossings", "self_intersection"]


class Walls:
    """The world's surfaces, ready for the base's collision test."""

    def __init__(self, segments: ArrayLike) -> None:
        segs = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
        self.n = len(segs)
        self.a = segs[:, 0, :]
        self.ab = segs[:, 1, :] - self.a
        self.ll = np.einsum("ij,ij->i", self.ab, self.ab)
        self.ends = np.concatenate([segs[:, 0, :], segs[:, 1, :]])
        self.lo, self.hi = segs.min(axis=1), segs.max(axis=1)  # bounding boxes

    def clear(self, p0: ArrayLike, p1: ArrayLike, clearance: float) -> bool:
        """True when the path p0 -> p1 stays ``clearance`` m from every surface.

        The path must cross no surface, its end must be ``clearance`` from
        every surface, and every surface's end ``clearance`` from the path.
        """
        if self.n == 0:
            return True
        if self.n <= _SMALL:
            # The same test, one surface at a time in plain Python: about 3x
            # faster than the NumPy below for a few surfaces (11 against 36 us
            # per move in the tiny room), which keeps the process model of
            # benchmarks/bench_sim.py (a 4-wall room) at its target; the two
            # agree on every shipped room (tests/test_geometry.py).
            surfaces = self.a.tolist(), self.ab.tolist(), self.ll.tolist()
            return _clear_loop(*surfaces, p0, p1, clearance)
        p = np.asarray(p0, dtype=float)
        q = np.asarray(p1, dtype=float)
        # A surface whose bounding box stays farther than the clearance from
        # the path's can neither cross the path nor come near it: most moves
        # of a run have no other, and are clear.
        reach = clearance + _SLACK
        near = (self.hi >= np.minimum(p, q) - reach) & (
            self.lo <= np.maximum(p, q) + reach
        )
        if not near.all(axis=1).any():
            return True
        a, ab, ll = self.a, self.ab, self.ll
        r = q - p
        # Crossing: p + t r = a + u ab with t, u in [0, 1].
        denom = r[0] * ab[:, 1] - r[1] * ab[:, 0]
        ap = a - p
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (ap[:, 0] * ab[:, 1] - ap[:, 1] * ab[:, 0]) / denom
            u = (ap[:, 0] * r[1] - ap[:, 1] * r[0]) / denom
        if np.any((denom != 0) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)):
            return False
        # The end point's distance to every surface.
        qa = q - a
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.clip(np.where(ll > 0, (qa * ab).sum(axis=1) / ll, 0.0), 0.0, 1.0)
        dq = qa - w[:, None] * ab
        if np.min((dq * dq).sum(axis=1)) < clearance * clearance:
            return False
        # The surfaces' ends' distance to the path.
        rr = float(r @ r)
        if rr > 0:
            e = self.ends - p
            w = np.clip((e @ r) / rr, 0.0, 1.0)
            de = e - w[:, None] * r
            if np.min((de * de).sum(axis=1)) < clearance * clearance:
                return False
        return True


#: Up to this many surfaces :meth:`Walls.clear` runs in plain Python.
_SMALL = 24
#: How far (m) beyond the clearance a surface's box counts as near the path's,
#: far more than the rounding of the tests it skips.
_SLACK = 1e-6


def _clear_loop(
    starts: list[list[float]],
    edges: list[list[float]],
    lengths2: list[float],
    p0: ArrayLike,
    p1: ArrayLike,
    clearance: float,
) -> bool:
    """:meth:`Walls.clear` for surfaces ``a -> a + e`` (``|e|^2``) as lists."""
    p, q = np.asarray(p0, dtype=float), np.asarray(p1, dtype=float)
    px, py, qx, qy = float(p[0]), float(p[1]), float(q[0]), float(q[1])
    rx, ry = qx - px, qy - py
    rr = rx * rx + ry * ry
    c2 = clearance * clearance
    for (ax, ay), (bx, by), ll in zip(starts, edges, lengths2, strict=True):
        denom = rx * by - ry * bx
        apx, apy = ax - px, ay - py
        if denom != 0:
            t = (apx * by - apy * bx) / denom
            u = (apx * ry - apy * rx) / denom
            if 0 <= t <= 1 and 0 <= u <= 1:
                return False
        qax, qay = qx - ax, qy - ay
        w = min(max((qax * bx + qay * by) / ll, 0.0), 1.0) if ll > 0 else 0.0
        dx, dy = qax - w * bx, qay - w * by
        if dx * dx + dy * dy < c2:
            return False
        if rr > 0:
            for ex, ey in ((ax - px, ay - py), (ax + bx - px, ay + by - py)):
                w = min(max((ex * rx + ey * ry) / rr, 0.0), 1.0)
                dx, dy = ex - w * rx, ey - w * ry
                if dx * dx + dy * dy < c2:
                    return False
    return True


def path_clear(
    segments: ArrayLike | None, p0: ArrayLike, p1: ArrayLike, clearance: float
) -> bool:
    """True when the path p0 -> p1 stays ``clearance`` m away from every segment.

    Examples
    --------
    >>> wall = np.array([[[1.0, -1.0], [1.0, 1.0]]])
    >>> path_clear(wall, (0, 0), (0.5, 0), 0.1), path_clear(wall, (0, 0), (2, 0), 0.1)
    (True, False)
    >>> path_clear(wall, (0, 0), (0.95, 0), 0.1)
    False
    """
    if segments is None:
        return True
    return Walls(segments).clear(p0, p1, clearance)


#: Most point-edge (or edge-edge) pairs handled at once.
BLOCK = 200_000


def _cross(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _blocks(n_rows: int, n_cols: int) -> Iterator[slice]:
    step = max(1, BLOCK // max(n_cols, 1))
    return (slice(i, i + step) for i in range(0, n_rows, step))


def tolerance(*polys: ArrayLike) -> float:
    """Distance below which two points of ``polys`` count as one, m or cells."""
    return 1e-9 * max(1.0, *(float(np.max(np.abs(p))) for p in polys))


def where(points: ArrayLike, poly: ArrayLike) -> NDArray[np.int_]:
    """-1 outside ``poly`` (n, 2), 0 on its outline, +1 strictly inside, for
    each of ``points`` (k, 2): the crossing-number test and edge distances.

    Examples
    --------
    >>> square = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], dtype=float)
    >>> where(np.array([[1, 1], [2, 1], [3, 1]], dtype=float), square)
    array([ 1,  0, -1])
    """
    points, poly = np.asarray(points, dtype=float), np.asarray(poly, dtype=float)
    tol = tolerance(poly)
    p0, p1 = poly, np.roll(poly, -1, axis=0)
    ab = p1 - p0
    den = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    out = np.empty(len(points), dtype=int)
    for b in _blocks(len(points), len(poly)):
        p = points[b, None, :]
        t = np.clip(np.sum((p - p0) * ab, axis=-1) / den, 0.0, 1.0)
        near = np.min(np.linalg.norm(p - p0 - t[..., None] * ab, axis=-1), axis=1)
        x, y = p[..., 0], p[..., 1]
        spans = (p0[:, 1] > y) != (p1[:, 1] > y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = p0[:, 0] + (y - p0[:, 1]) * ab[:, 0] / ab[:, 1]
        inside = np.count_nonzero(spans & (x < xs), axis=1) % 2 == 1
        out[b] = np.where(near <= tol, 0, np.where(inside, 1, -1))
    return out


def crossings(a: ArrayLike, b: ArrayLike, proper: bool) -> NDArray[np.bool_]:
    """Pairs (i, j) where edge i of polygon ``a`` crosses edge j of ``b``, a
    (len(a), len(b)) bool array; ``proper``: only through both interiors,
    else touching and collinear overlaps count too.  Only pairs whose boxes
    meet are tested exactly."""
    a0, a1 = np.asarray(a, dtype=float), np.roll(a, -1, axis=0)
    b0, b1 = np.asarray(b, dtype=float), np.roll(b, -1, axis=0)
    tol = tolerance(a0, b0) ** 2
    eps = tolerance(a0, b0)
    alo, ahi = np.minimum(a0, a1) - eps, np.maximum(a0, a1) + eps
    blo, bhi = np.minimum(b0, b1), np.maximum(b0, b1)
    hit = np.zeros((len(a0), len(b0)), dtype=bool)
    for k in _blocks(len(a0), len(b0)):
        meet = np.all((alo[k, None, :] <= bhi) & (ahi[k, None, :] >= blo), axis=-1)
        i, j = np.nonzero(meet)
        i += k.start
        p0, p1, q0, q1 = a0[i], a1[i], b0[j], b1[j]
        s1, s2, s3, s4 = (
            np.where(np.abs(d) <= tol, 0, np.sign(d))
            for d in (
                _cross(q1 - q0, p0 - q0),
                _cross(q1 - q0, p1 - q0),
                _cross(p1 - p0, q0 - p0),
                _cross(p1 - p0, q1 - p0),
            )
        )
        h = (s1 * s2 < 0) & (s3 * s4 < 0)
        if not proper:

            def on(p, r0, r1):  # p collinear with r0-r1: within its box?
                lo, hi = np.minimum(r0, r1) - 1e-12, np.maximum(r0, r1) + 1e-12
                return np.all((p >= lo) & (p <= hi), axis=-1)

            h |= (s1 == 0) & on(p0, q0, q1)
            h |= (s2 == 0) & on(p1, q0, q1)
            h |= (s3 == 0) & on(q0, p0, p1)
            h |= (s4 == 0) & on(q1, p0, p1)
        hit[i, j] = h
    return hit


def self_intersection(poly: NDArray[np.float64]) -> str | None:
    """None, or a sentence saying where ``poly`` (n, 2) crosses itself.

    Examples
    --------
    >>> self_intersection(np.array([[0, 0], [2, 0], [2, 2], [0, 2]], dtype=float))
    >>> self_intersection(np.array([[0, 0], [2, 2], [2, 0], [0, 2]], dtype=float))
    'is self-intersecting: edge 0 (0, 0)-(2, 2) crosses edge 2 (2, 0)-(0, 2)'
    """
    n, tol = len(poly), tolerance(poly)
    e0, e1 = poly, np.roll(poly, -1, axis=0)
    length = np.linalg.norm(e1 - e0, axis=1)
    if np.any(length <= tol):
        i = int(np.argmax(length <= tol))
        return f"repeats point {i} ({pt(poly[i])}) as point {(i + 1) % n}"
    hit = crossings(poly, poly, proper=False)
    rows, cols = np.ogrid[:n, :n]
    apart = np.abs(rows - cols)
    hit &= (apart > 1) & (apart != n - 1)  # adjacent edges touch
    if np.any(hit):
        a, b = np.argwhere(hit)[0]
        return (
            f"is self-intersecting: edge {a} ({pt(e0[a])})-({pt(e1[a])}) crosses "
            f"edge {b} ({pt(e0[b])})-({pt(e1[b])})"
        )
    if 0.5 * abs(float(np.sum(_cross(e0, e1)))) <= tol**2 * n:
        return "has zero area (its points are on one line)"
    # Adjacent edges overlap only if one turns back along the other.
    d, d_next = e1 - e0, np.roll(e1 - e0, -1, axis=0)
    back = (np.abs(_cross(d, d_next)) <= tol**2) & (np.sum(d * d_next, axis=1) < 0)
    if np.any(back):
        k = (int(np.argmax(back)) + 1) % n
        return f"is self-intersecting: it turns back at point {k} ({pt(poly[k])})"
    return None


def pt(p: ArrayLike) -> str:
    """A point for a message: ``"1.5, 2"``."""
    return ", ".join(f"{v:g}" for v in np.asarray(p, dtype=float))
