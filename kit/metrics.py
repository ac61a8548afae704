"""Ground truth and the quality of a map.

:func:`rasterize` turns a world into the true map on the grid: which cells a
surface crosses (occupied), which lie inside a solid obstacle or outside the
room, where no sensor can see (excluded), and the rest (free).
:func:`evaluate` scores an occupancy grid against it.

Grid convention (as :class:`kit.grid.OccupancyGrid`): the origin is the room's
lower-left corner, cell ``[row, col]`` spans ``[col * cell, (col + 1) * cell]``
in x and ``[row * cell, (row + 1) * cell]`` in y, row 0 at the bottom.

Truth codes (int8) follow the hysteresis states of :mod:`kit.equations`, so
that ``grid.state == truth`` compares a map with the truth directly:

==========  =====  ===================================================
name        code   meaning
==========  =====  ===================================================
FREE        -1     free space (``EMPTY``)
EXCLUDED     0     inside a solid or outside the room: never scored
OCCUPIED    +1     a surface crosses the cell (``OCCUPIED``)
UNSEEABLE   +2     only surfaces below the beam cross the cell (a low
                   table under a sensor 1 m up): counted apart, never
                   scored as a missed wall
==========  =====  ===================================================

:func:`obstructed` is the truth of NN1's question at one position (is a
surface within the safety distance in each cone?), and :func:`nn1_scores`
scores NN1's decisions, and the rule "any input > 0", against it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from itertools import pairwise
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from kit.equations import EMPTY
from kit.equations import OCCUPIED as _OCCUPIED
from kit.errors import KitError

if TYPE_CHECKING:
    from kit.world import World

__all__ = [
    "FREE",
    "EXCLUDED",
    "OCCUPIED",
    "UNSEEABLE",
    "rasterize",
    "evaluate",
    "dilate",
    "obstructed",
    "surfaces_near",
    "nn1_scores",
]

# FREE and OCCUPIED are the hysteresis states, so that state == truth compares.
FREE, EXCLUDED, OCCUPIED, UNSEEABLE = EMPTY, 0, _OCCUPIED, 2


class Map(Protocol):
    """What :func:`evaluate` reads of a map (:class:`kit.grid.OccupancyGrid`)."""

    p: NDArray[np.float64]
    state: NDArray[np.int8]


#: A point (x, y), m.
Point = Sequence[float] | NDArray[np.float64]

#: Probabilities are clipped to [P_CLIP, 1 - P_CLIP] in the cross-entropy.
P_CLIP = 1e-6


def _crossed(
    a: Point, b: Point, cols: int, rows: int, cell: float
) -> NDArray[np.bool_]:
    """``(rows, cols)`` bool: the cells a segment ``a -> b`` passes through
    (:func:`_crossed_cells`)."""
    out = np.zeros((rows, cols), dtype=bool)
    for r, c in _crossed_cells(a, b, cols, rows, cell):
        out[r, c] = True
    return out


def _crossed_cells(
    a: Point, b: Point, cols: int, rows: int, cell: float
) -> list[tuple[int, int]]:
    """The cells ``(row, col)`` of the grid a segment ``a -> b`` passes through.

    The segment is cut at every grid line it crosses (once where it passes
    through a grid vertex); the cell of each piece's midpoint is crossed.  A
    piece lying on a grid line is moved a hair to the segment's left (its free
    side), so a wall on a cell border marks the cell on the room's side.

    Plain floats, not NumPy: a segment crosses a few grid lines (a move of
    the robot one or two), where NumPy's calls would cost more than their
    arithmetic, which is the same element by element.
    """
    p = (float(a[0]) / cell, float(a[1]) / cell)
    q = (float(b[0]) / cell, float(b[1]) / cell)
    d = (q[0] - p[0], q[1] - p[1])
    length = math.hypot(*d)
    if length == 0:
        return []
    cuts = [0.0, 1.0]
    for axis in (0, 1):
        if d[axis] != 0:
            lo, hi = sorted((p[axis], q[axis]))
            lines = range(math.ceil(lo), math.floor(hi) + 1)
            cuts.extend((float(k) - p[axis]) / d[axis] for k in lines)
    s = sorted(min(max(t, 0.0), 1.0) for t in cuts)
    s = [s[0]] + [t for t0, t in pairwise(s) if t - t0 > 1e-12]  # a vertex: one cut
    # A piece on a grid line goes to the cell on the segment's left.
    nudge = (1e-9 * -d[1] / length, 1e-9 * d[0] / length)
    out = []
    for s0, s1 in pairwise(s):
        mid = 0.5 * (s0 + s1)
        c = math.floor(p[0] + mid * d[0] + nudge[0])
        r = math.floor(p[1] + mid * d[1] + nudge[1])
        if 0 <= c < cols and 0 <= r < rows:
            out.append((r, c))
    return out


def rasterize(world: World, cols: int, rows: int, cell: float) -> NDArray[np.int8]:
    """The true map of ``world`` on a grid of ``rows`` x ``cols`` cells.

    A cell is OCCUPIED (+1) when a surface of ``world.segments()`` passes
    through it; otherwise UNSEEABLE (+2) when only surfaces of obstacles lower
    than the sensor (``world.obstacles`` with ``height`` below
    ``world.sensor.height``: the beam passes over them) pass through it;
    otherwise EXCLUDED (0) when its centre lies inside one of
    ``world.solids()`` or outside the room (``world.boundary``, when the world
    has one); otherwise FREE (-1).  Surfaces on a cell border count for the
    cell on their free (left) side.

    Parameters
    ----------
    world : kit.world.World
    cols, rows : int
        Grid size in cells.
    cell : float, m
        Side of a cell.

    Returns
    -------
    truth : (rows, cols) int8 array
        Row 0 at the bottom (y = 0).

    Examples
    --------
    >>> from kit.world import PolygonWorld
    >>> w = PolygonWorld([[0, 0], [4, 0], [4, 3], [0, 3]])
    >>> rasterize(w, 4, 3, 1.0)[::-1]          # printed top row first
    array([[ 1,  1,  1,  1],
           [ 1, -1, -1,  1],
           [ 1,  1,  1,  1]], dtype=int8)
    """
    cols, rows = int(cols), int(rows)
    if cols <= 0 or rows <= 0 or not cell > 0:
        raise KitError(
            f"rasterize: cols, rows and cell must be > 0, got {cols}, {rows}, {cell}"
        )
    from matplotlib.path import Path

    occupied = np.zeros((rows, cols), dtype=bool)
    low = np.zeros((rows, cols), dtype=bool)
    low_edges = _low_edges(world)
    for a, b in np.asarray(world.segments(), dtype=float).reshape(-1, 2, 2):
        crossed = _crossed(a, b, cols, rows, cell)
        if _edge_key(a, b) in low_edges:
            low |= crossed
        else:
            occupied |= crossed
    xc = (np.arange(cols) + 0.5) * cell
    yc = (np.arange(rows) + 0.5) * cell
    gx, gy = np.meshgrid(xc, yc)
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    excluded = np.zeros(rows * cols, dtype=bool)
    for poly in world.solids():
        excluded |= Path(np.asarray(poly, dtype=float)).contains_points(centres)
    boundary = getattr(world, "boundary", None)
    if boundary is not None:
        excluded |= ~Path(np.asarray(boundary, dtype=float)).contains_points(centres)
    truth = np.full((rows, cols), FREE, dtype=np.int8)
    truth[excluded.reshape(rows, cols)] = EXCLUDED
    truth[low & ~occupied] = UNSEEABLE
    truth[occupied] = OCCUPIED
    return truth


def _edge_key(a: ArrayLike, b: ArrayLike) -> tuple[tuple[float, ...], ...]:
    """An undirected segment, as a hashable key (rounded to 1e-9 m)."""
    pa, pb = (tuple(np.round(np.asarray(q, float), 9).tolist()) for q in (a, b))
    return (pa, pb) if pa <= pb else (pb, pa)


def _low_edges(world: World) -> set[tuple[tuple[float, ...], ...]]:
    """Edges of the obstacles whose top is below the sensor (unseen by the beam)."""
    sensor = getattr(world, "sensor", None)
    h = getattr(sensor, "height", None)
    out: set[tuple[tuple[float, ...], ...]] = set()
    if h is None:
        return out
    for ob in getattr(world, "obstacles", ()):
        top = getattr(ob, "height", None)
        if top is None or not top < h:
            continue
        poly = np.asarray(ob.polygon, dtype=float)
        for a, b in zip(poly, np.roll(poly, -1, axis=0), strict=True):
            out.add(_edge_key(a, b))
    return out


def dilate(mask: ArrayLike) -> NDArray[np.bool_]:
    """Cells within one cell (8-neighbourhood, Chebyshev distance 1) of ``mask``.

    Examples
    --------
    >>> m = np.zeros((3, 4), dtype=bool); m[0, 0] = True
    >>> dilate(m).astype(int)
    array([[1, 1, 0, 0],
           [1, 1, 0, 0],
           [0, 0, 0, 0]])
    """
    mask = np.asarray(mask, dtype=bool)
    pad = np.pad(mask, 1)
    out = np.zeros_like(mask)
    rows, cols = mask.shape
    for dr in (0, 1, 2):
        for dc in (0, 1, 2):
            out |= pad[dr : dr + rows, dc : dc + cols]
    return out


def _ratio(num: Any, den: Any) -> float:
    return float(num) / float(den) if den else float("nan")


def evaluate(grid: Map, truth: ArrayLike) -> dict[str, float]:
    """Scores of a map against the truth of :func:`rasterize`.

    Cells scored are the free and occupied cells of the truth
    (:math:`S = F \\cup O`, EXCLUDED cells never count).  With ``state`` the
    map's hysteresis state (-1 empty, 0 unknown, +1 occupied), ``p`` its
    occupancy probability, :math:`K = \\{state \\ne 0\\}` the known cells,
    :math:`\\hat O = \\{state = +1\\}` the cells it calls occupied and
    :math:`N(\\cdot)` the one-cell dilation (:func:`dilate`):

    - ``coverage`` :math:`= |K \\cap S| / |S|`
    - ``free_accuracy`` :math:`= |F \\cap \\{state = -1\\}| / |F \\cap K|`:
      of the free cells the map knows, the share it calls empty
    - ``precision`` :math:`= |\\hat O \\cap N(O)| / |\\hat O|`: a cell called
      occupied is right when a truly occupied cell is within one cell (any
      cell called occupied counts, excluded ones too)
    - ``recall`` :math:`= |O \\cap N(\\hat O)| / |O|`
    - ``f1`` :math:`= 2PR / (P + R)`
    - ``strict_precision``, ``strict_recall``, ``strict_f1``: the same without
      the one-cell tolerance, :math:`|\\hat O \\cap O| / |\\hat O|` and
      :math:`|\\hat O \\cap O| / |O|`
    - ``murphy`` :math:`= \\sum_{c \\in S} |t_c - p_c|`, with :math:`t_c = 1` on
      occupied and 0 on free cells (Murphy's map score; unknown cells,
      ``p = 0.5``, cost 0.5 each)
    - ``cross_entropy`` :math:`= -\\frac{1}{|S|} \\sum_{c \\in S}
      [t_c \\ln p_c + (1 - t_c) \\ln (1 - p_c)]`, ``p`` clipped to
      ``[P_CLIP, 1 - P_CLIP]`` (an unknown cell costs ln 2)

    A ratio whose denominator is empty is ``nan``; ``f1`` is 0 when
    ``precision + recall`` is 0.  The counts ``cells`` (:math:`|S|`),
    ``free``, ``occupied`` and ``unseeable`` (cells of surfaces below the
    beam, :data:`UNSEEABLE`: not scored) are included.

    Parameters
    ----------
    grid : kit.grid.OccupancyGrid or any object with ``p`` and ``state``
        ``(rows, cols)`` arrays.
    truth : (rows, cols) int array
        From :func:`rasterize`.

    Returns
    -------
    scores : dict of str to float

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> truth = np.array([[1, -1, -1, 0]], dtype=np.int8)
    >>> state = np.array([[1, -1, 0, 1]])
    >>> p = np.array([[0.9, 0.2, 0.5, 0.9]])
    >>> s = evaluate(SimpleNamespace(p=p, state=state), truth)
    >>> # cell 3 is called occupied but lies in an excluded cell two cells
    >>> # from the truly occupied cell 0: precision 1/2
    >>> round(s["coverage"], 4), s["precision"], s["recall"], round(s["murphy"], 4)
    (0.6667, 0.5, 1.0, 0.8)
    """
    truth = np.asarray(truth)
    p = np.asarray(grid.p, dtype=float)
    state = np.asarray(grid.state)
    if p.shape != truth.shape or state.shape != truth.shape:
        raise KitError(
            f"evaluate: the map is {p.shape} (rows, cols) but the truth is "
            f"{truth.shape}; rasterize the truth on the map's grid"
        )
    free = truth == FREE
    occ = truth == OCCUPIED
    scored = free | occ
    known = state != 0
    called = state == OCCUPIED
    n_scored = int(scored.sum())
    precision = _ratio((called & dilate(occ)).sum(), called.sum())
    recall = _ratio((occ & dilate(called)).sum(), occ.sum())
    f1 = _f1(precision, recall)
    strict_precision = _ratio((called & occ).sum(), called.sum())
    strict_recall = _ratio((called & occ).sum(), occ.sum())
    target = occ[scored].astype(float)
    ps = p[scored]
    pc = np.clip(ps, P_CLIP, 1.0 - P_CLIP)
    ce = -(target * np.log(pc) + (1.0 - target) * np.log1p(-pc))
    return {
        "coverage": _ratio((known & scored).sum(), n_scored),
        "free_accuracy": _ratio((free & (state == FREE)).sum(), (free & known).sum()),
        "precision": precision,
        "recall": recall,
        "f1": f1,
        "strict_precision": strict_precision,
        "strict_recall": strict_recall,
        "strict_f1": _f1(strict_precision, strict_recall),
        "murphy": float(np.abs(target - ps).sum()),
        "cross_entropy": float(ce.mean()) if n_scored else float("nan"),
        "cells": float(n_scored),
        "free": float(free.sum()),
        "occupied": float(occ.sum()),
        "unseeable": float((truth == UNSEEABLE).sum()),
    }


def _f1(precision: float, recall: float) -> float:
    if math.isnan(precision) or math.isnan(recall):
        return float("nan")
    if precision + recall == 0:
        return 0.0
    return 2.0 * precision * recall / (precision + recall)


# --- NN1 against the truth -------------------------------------------------------


def obstructed(
    world: World,
    x: float,
    y: float,
    bearings: ArrayLike,
    safety: float,
    fov: float,
    rays: int = 25,
    segments: ArrayLike | None = None,
    near: NDArray[np.bool_] | None = None,
) -> NDArray[np.bool_]:
    """The truth of NN1's question: is a surface within ``safety`` in each cone?

    For each cone, rays are cast from ``(x, y)`` across the sensor's fan
    (``rays`` bearings evenly spread over ``fov`` about the cone's axis)
    against every surface of ``world.segments()`` (:func:`kit.world.cast_rays`:
    geometry only, no noise, no specular dropout, no height test, so a wall
    the sonar cannot hear and a low table the beam passes over are obstacles
    too); the cone is obstructed when the nearest hit is within ``safety``.

    Parameters
    ----------
    world : kit.world.World
    x, y : float, m
    bearings : sequence of float, rad
        The cones' axes (NN1's order: ahead, left, right).
    safety : float, m
    fov : float, rad
        Width of the sensor's fan.
    rays : int
    segments : ndarray, shape (m, 2, 2), optional
        ``world.segments()``, when the caller has it already.
    near : ndarray of bool, shape (m,), optional
        :func:`surfaces_near` of ``(x, y)``, when the caller has it already
        (computed for many positions at once).

    Returns
    -------
    truth : ndarray of bool, shape (len(bearings),)

    Examples
    --------
    >>> from kit.world import PolygonWorld
    >>> w = PolygonWorld([[0, 0], [4, 0], [4, 3], [0, 3]])
    >>> obstructed(w, 1.0, 1.5, [0.0, np.pi / 2, -np.pi / 2], 1.6, 0.4).tolist()
    [False, True, True]
    """
    from kit.world import cast_rays

    seg = world.segments() if segments is None else segments
    seg = np.asarray(seg, dtype=float).reshape(-1, 2, 2)
    # Only surfaces within the safety distance of (x, y) can obstruct.
    if near is None:
        near = surfaces_near(seg, [x, y], safety)[0]
    b = np.asarray(bearings, dtype=float).ravel()
    if not near.any():
        return np.zeros(len(b), dtype=bool)
    seg = seg[near]
    angles = (b[:, None] + _fan(float(fov), int(rays))).ravel()
    t, _ = cast_rays(float(x), float(y), angles, seg[:, 0], seg[:, 1])
    return t.reshape(len(b), -1).min(axis=1) <= safety


@functools.lru_cache(maxsize=16)
def _fan(fov: float, rays: int) -> NDArray[np.float64]:
    """The rays' offsets from a cone's axis, ``rays`` evenly over ``fov`` rad
    (read-only: the same for every position of a run, so computed once)."""
    half = 0.5 * fov
    offsets = np.linspace(-half, half, rays) if rays > 1 else np.zeros(1)
    offsets.flags.writeable = False
    return offsets


def surfaces_near(
    segments: ArrayLike, points: ArrayLike, distance: float
) -> NDArray[np.bool_]:
    """Which segments come within ``distance`` (m) of each point.

    Parameters
    ----------
    segments : array, shape (m, 2, 2), m
    points : array, shape (n, 2) or (2,), m
    distance : float, m

    Returns
    -------
    near : ndarray of bool, shape (n, m)
        ``near[i, j]``: the point of segment j nearest point i lies within
        ``distance`` of it.  Element by element the same arithmetic for one
        point or many.

    Examples
    --------
    >>> surfaces_near([[[0, 0], [2, 0]], [[0, 3], [2, 3]]], [[1, 0.5]], 1.0).tolist()
    [[True, False]]
    """
    seg = np.asarray(segments, dtype=float).reshape(-1, 2, 2)
    p = np.asarray(points, dtype=float).reshape(-1, 1, 2)
    a = seg[:, 0]
    d = seg[:, 1] - a
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip(((p - a) * d).sum(axis=-1) / (d * d).sum(axis=1), 0, 1)
    gap = a + np.nan_to_num(s)[..., None] * d - p
    return np.hypot(gap[..., 0], gap[..., 1]) <= distance


def nn1_scores(
    inputs: ArrayLike, nn1: ArrayLike, threshold: ArrayLike, truth: ArrayLike
) -> dict[str, Any]:
    """NN1's decisions, and the rule "any input > 0", scored against the truth.

    Parameters
    ----------
    inputs : array, shape (n, 12)
        NN1's inputs at each decision.
    nn1, threshold, truth : arrays of bool, shape (n, 3)
        Obstructed ahead, left, right: NN1's answer, the rule's, the world's
        (:func:`obstructed`).

    Returns
    -------
    scores : dict
        ``decisions`` (n); ``accuracy`` and ``baseline_accuracy``: the share
        of the 3 n answers that match the truth, NN1's and the rule's;
        ``decision_accuracy``: the share of decisions with all three right;
        ``distinct_inputs``: distinct input vectors, rounded to 3 decimals;
        ``disagreements``: answers where NN1 and the rule differ, and
        ``nn1_right`` among them; ``confusion`` and ``baseline_confusion``:
        ``{truth: {answer: count}}`` with ``obstructed`` / ``free``.

    Examples
    --------
    >>> x = np.zeros((2, 12)); x[1, :4] = 0.02
    >>> nn, rule = [[0, 0, 0], [0, 0, 0]], [[0, 0, 0], [1, 0, 0]]
    >>> s = nn1_scores(x, nn, rule, [[0, 0, 0], [0, 0, 0]])
    >>> s["accuracy"], round(s["baseline_accuracy"], 4), s["distinct_inputs"]
    (1.0, 0.8333, 2)
    >>> s["disagreements"], s["nn1_right"]
    (1, 1)
    """
    x = np.asarray(inputs, dtype=float).reshape(-1, 12)
    nn = np.asarray(nn1, dtype=bool).reshape(-1, 3)
    rule = np.asarray(threshold, dtype=bool).reshape(-1, 3)
    t = np.asarray(truth, dtype=bool).reshape(-1, 3)
    n = len(x)

    def confusion(answer: NDArray[np.bool_]) -> dict[str, dict[str, int]]:
        return {
            ("obstructed" if tv else "free"): {
                "obstructed": int((t == tv)[answer].sum()),
                "free": int((t == tv)[~answer].sum()),
            }
            for tv in (True, False)
        }

    differ = nn != rule
    return {
        "decisions": n,
        "accuracy": _ratio((nn == t).sum(), t.size),
        "baseline_accuracy": _ratio((rule == t).sum(), t.size),
        "decision_accuracy": _ratio((nn == t).all(axis=1).sum(), n),
        "distinct_inputs": int(len(np.unique(np.round(x, 3), axis=0))) if n else 0,
        "disagreements": int(differ.sum()),
        "nn1_right": int((differ & (nn == t)).sum()),
        "confusion": confusion(nn),
        "baseline_confusion": confusion(rule),
    }


def path_cells(
    trajectory: ArrayLike, cols: int, rows: int, cell: float
) -> NDArray[np.bool_]:
    """``(rows, cols)`` bool: the cells the robot's centre passed through.

    ``trajectory`` rows are ``t, x, y, heading, scan`` (m), as
    :attr:`kit.sim.RunResult.trajectory`: each position's cell and the cells
    of the straight move to the next position of the same scan (a new scan
    starts where the operator puts the robot down: no path in between).

    Examples
    --------
    >>> traj = np.array([[0, 0.5, 0.5, 0, 0], [1, 2.5, 0.5, 0, 0], [2, 0.5, 2.5, 0, 1]])
    >>> path_cells(traj, 4, 3, 1.0).astype(int)[::-1]
    array([[1, 0, 0, 0],
           [0, 0, 0, 0],
           [1, 1, 1, 0]])
    """
    out = np.zeros((int(rows), int(cols)), dtype=bool)
    cols, rows = int(cols), int(rows)
    tr = np.asarray(trajectory, dtype=float).reshape(-1, 5).tolist()
    cells: list[tuple[int, int]] = []
    done: set[tuple[float, float, float, float]] = set()  # moves made again
    for i, (_, x, y, _, k) in enumerate(tr):
        c, r = math.floor(x / cell), math.floor(y / cell)
        if 0 <= c < cols and 0 <= r < rows:
            cells.append((r, c))
        if i + 1 < len(tr) and tr[i + 1][4] == k:
            nxt = tr[i + 1]
            move = (x, y, nxt[1], nxt[2])
            if move not in done:
                done.add(move)
                cells += _crossed_cells((x, y), nxt[1:3], cols, rows, cell)
    if cells:
        r, c = zip(*cells, strict=True)
        out[list(r), list(c)] = True
    return out
