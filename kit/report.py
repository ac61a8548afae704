"""A run's report: the files ``kit run`` writes, figures included.

:func:`write_outputs` writes every file of :data:`OUTPUTS` for a
:class:`kit.sim.RunResult`, each atomically (:func:`kit.files.atomic_write`):
the map (``map.npz``, :func:`write_map`), the trajectory and the event log as
CSV, the metrics as strict JSON (:func:`strict`: NaN becomes ``null``), the
paper's (d)/(i) matrix of cell values (:func:`matrix_text` on the window of
:func:`busiest_window`) and the figures of :mod:`kit.figures`; after a run of
several scans, the paper's (f) for each scan but the last
(:data:`SCAN_OUTPUTS`).

The figures' functions (:func:`kit.figures.map2d` and the rest) and
:func:`kit.files.atomic_write` are importable from here as well
(``kit.report.map2d``), as they were before they had their own modules.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from kit.figures import (
    SYMBOLS,
    TIMELINE_ROWS,
    collisions,
    hysteresis_figure,
    literal,
    map2d,
    map3d,
    timeline,
    truth_figure,
)
from kit.files import PathLike, atomic_write

if TYPE_CHECKING:
    from kit.grid import OccupancyGrid
    from kit.sim import RunResult

__all__ = [
    "SYMBOLS",
    "TIMELINE_ROWS",
    "atomic_write",
    "write_map",
    "write_outputs",
    "literal",
    "strict",
    "map2d",
    "map3d",
    "truth_figure",
    "timeline",
    "timeline_slice",
    "trajectory_lines",
    "matrix_text",
    "matrix_window",
    "busiest_window",
    "collisions",
    "hysteresis_figure",
    "OUTPUTS",
    "SCAN_OUTPUTS",
]


def matrix_window(
    shape: tuple[int, int], centre: tuple[int, int], size: tuple[int, int] = (12, 16)
) -> tuple[slice, slice]:
    """Rows and columns of a ``size`` window around ``centre`` (row, col), clipped.

    Examples
    --------
    >>> matrix_window((45, 75), (10, 10), size=(4, 6))
    (slice(8, 12, None), slice(7, 13, None))
    """
    rows, cols = shape
    h, w = min(size[0], rows), min(size[1], cols)
    r0 = int(np.clip(centre[0] - h // 2, 0, rows - h))
    c0 = int(np.clip(centre[1] - w // 2, 0, cols - w))
    return slice(r0, r0 + h), slice(c0, c0 + w)


def busiest_window(
    classes: ArrayLike, size: tuple[int, int] = (12, 16), stride: int = 2
) -> tuple[slice, slice]:
    """The ``size`` window showing the most of the map: the most distinct classes,
    then the most cells called occupied (ties: the lowest, leftmost).

    Examples
    --------
    >>> c = np.full((20, 30), -3); c[15, 25] = 3; c[16, 24] = 1
    >>> rows, cols = busiest_window(c, size=(4, 6))
    >>> bool(c[rows, cols].max() == 3), (rows.stop - rows.start, cols.stop - cols.start)
    (True, (4, 6))
    """
    classes = np.asarray(classes)
    rows, cols = classes.shape
    h, w = min(size[0], rows), min(size[1], cols)
    best, where = None, (slice(0, h), slice(0, w))
    for r0 in range(0, rows - h + 1, stride):
        for c0 in range(0, cols - w + 1, stride):
            part = classes[r0 : r0 + h, c0 : c0 + w]
            score = (len(np.unique(part)), int((part > 0).sum()))
            if best is None or score > best:
                best, where = score, (slice(r0, r0 + h), slice(c0, c0 + w))
    return where


def matrix_text(
    v: ArrayLike,
    rows: slice,
    cols: slice,
    *,
    classes: ArrayLike | None = None,
    title: str | None = None,
) -> str:
    """The cell values of a part of the room, as the paper's (d)/(i).

    Rows are printed top (highest y) to bottom, each labelled with its row
    index; columns carry their index.  Values are the certainty values v =
    2p - 1 with two decimals, ``.`` for unknown cells (never updated).

    Examples
    --------
    >>> v = np.array([[0.0, -0.5], [0.25, 1.0]])
    >>> print(matrix_text(v, slice(0, 2), slice(0, 2)))
    # certainty values v = 2p - 1, rows 0-1 (top row first), columns 0-1
    row\\col     0     1
          1 +0.25 +1.00
          0     . -0.50
    """
    v = np.asarray(v, dtype=float)
    part = v[rows, cols]
    r_idx = np.arange(v.shape[0])[rows]
    c_idx = np.arange(v.shape[1])[cols]
    known = part != 0
    if classes is not None:
        known = known | (np.asarray(classes)[rows, cols] != 0)
    head = title or (
        f"# certainty values v = 2p - 1, rows {r_idx[0]}-{r_idx[-1]} "
        f"(top row first), columns {c_idx[0]}-{c_idx[-1]}"
    )
    lines = [head, "row\\col " + " ".join(f"{c:5d}" for c in c_idx)]
    for i in range(part.shape[0] - 1, -1, -1):
        cells = [
            f"{x:+5.2f}" if k else "    ."
            for x, k in zip(part[i], known[i], strict=True)
        ]
        lines.append(f"{r_idx[i]:7d} " + " ".join(cells))
    return "\n".join(lines)


#: The files ``kit run`` writes, in the order it writes them.
OUTPUTS = (
    "map.npz",
    "trajectory.csv",
    "events.csv",
    "metrics.json",
    "matrix.txt",
    "map2d.png",
    "map3d.png",
    "truth.png",
    "timeline.png",
    "hysteresis.png",
)

#: The files ``kit run`` writes after each scan but the last, N = 1, 2, ...
#: (only for a run of several scans): the paper's (f) and its matrix.
SCAN_OUTPUTS = ("map2d_scan{}.png", "matrix_scan{}.txt")


def strict(value: object) -> object:
    """``value`` with every non-finite float (NaN: a figure undefined, such as
    the free accuracy of a room with no free cell) replaced by None, for strict
    JSON (``null``).

    Examples
    --------
    >>> strict({"a": float("nan"), "b": [1.0, float("inf")]})
    {'a': None, 'b': [1.0, None]}
    """
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    return value


def _write_text(path: PathLike, text: str) -> Path:
    return atomic_write(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def trajectory_lines(trajectory: np.ndarray, cell: float) -> list[str]:
    """The trajectory as CSV lines (header first): one row per position.

    Columns ``t_us, t_s, x_m, y_m, heading_rad, scan, x_cells, y_cells``.
    """
    lines = ["t_us,t_s,x_m,y_m,heading_rad,scan,x_cells,y_cells"]
    for t, x, y, h, k in np.asarray(trajectory, dtype=float).reshape(-1, 5):
        lines.append(
            f"{int(t)},{t / 1e6:.6f},{x:.6f},{y:.6f},{h:.6f},{int(k) + 1},"
            f"{x / cell:.4f},{y / cell:.4f}"
        )
    return lines


def timeline_slice(
    result: RunResult, position: int | None = None
) -> tuple[int, int, int]:
    """Event-log index range ``[i0, i1)`` of one position's scan and move.

    ``position`` indexes the trajectory; by default the first position of
    the first scan after which the robot turns (else the second position).
    Returns ``(position, i0, i1)``.
    """
    traj = np.asarray(result.trajectory)
    ev = result.events.arrays()
    t, kind = ev["t"], ev["kind"]
    n = len(traj)
    if n < 2:
        return 0, 0, len(t)
    bounds = [int(x) for x in traj[:, 0]]
    from kit.rig.events import MOVE, TURN

    if position is None:
        position = 1 if n > 2 else 0

        for i in range(1, n - 1):
            if traj[i + 1, 4] != traj[i, 4]:
                continue
            sel = (t > bounds[i]) & (t <= bounds[i + 1])
            if np.any(kind[sel] == TURN):
                position = i
                break
    t0 = bounds[position]
    t1 = bounds[position + 1] if position + 1 < n else int(t[-1])
    i0 = int(np.searchsorted(t, t0, side="left"))
    i1 = int(np.searchsorted(t, t1, side="right"))
    # Leave out the move (or turn) that brought the robot here.
    while i0 < i1 and t[i0] == t0 and kind[i0] in (MOVE, TURN):
        i0 += 1
    return position, i0, i1


def write_map(path: PathLike, grid: OccupancyGrid, **arrays: ArrayLike) -> Path:
    """Write ``map.npz`` atomically: the grid's p, v, state, flips and ``arrays``."""

    # Any: np.savez_compressed's stub would take an array for its allow_pickle.
    fields: dict[str, Any] = {
        "p": np.asarray(grid.p),
        "v": np.asarray(grid.v),
        "state": np.asarray(grid.state),
        "flips": np.asarray(grid.flips),
    }
    if clash := sorted(fields.keys() & arrays.keys()):
        raise TypeError(f"write_map: {clash} are the grid's own layers")
    fields.update((k, np.asarray(a)) for k, a in arrays.items())

    def npz(tmp: str) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **fields)

    return atomic_write(path, npz)


def _scores(metrics: dict[str, Any]) -> str:
    """`` - coverage C, occupied F1 F`` for a title, or nothing."""
    cov = metrics.get("coverage")
    f1 = metrics.get("occupied_f1")
    if isinstance(cov, float) and isinstance(f1, float):
        return f" - coverage {cov:.2f}, occupied F1 {f1:.2f}"
    return ""


def write_outputs(result: RunResult, out: PathLike) -> dict[str, Path]:
    """Write a :class:`kit.sim.RunResult` to the folder ``out``: every file of
    :data:`OUTPUTS`, each atomically, and after a run of several scans those
    of :data:`SCAN_OUTPUTS` for each scan but the last.  Returns name -> path.
    """
    import json

    from kit.equations import certainty
    from kit.rig.events import EVENT_KINDS, HALF_PI

    out = Path(out)
    sc = result.scenario
    label = literal(sc.name)  # in the figures' titles, as written
    cell = float(sc.grid.cell)
    grid = result.grid
    paths: dict[str, Path] = {}

    paths["map.npz"] = write_map(
        out / "map.npz", grid, classes=result.classes, truth=result.truth, cell=cell
    )
    paths["trajectory.csv"] = _write_text(
        out / "trajectory.csv",
        "\n".join(trajectory_lines(result.trajectory, cell)) + "\n",
    )
    paths["events.csv"] = _write_text(
        out / "events.csv", "\n".join(result.events.csv_lines()) + "\n"
    )
    metrics = dict(result.metrics)
    paths["metrics.json"] = _write_text(
        out / "metrics.json",
        json.dumps(strict(metrics), indent=2, allow_nan=False) + "\n",
    )
    rs, cs = busiest_window(result.classes)
    paths["matrix.txt"] = _write_text(
        out / "matrix.txt",
        f"# {sc.name}: the part of the final map with the most classes\n"
        + matrix_text(np.asarray(grid.v), rs, cs, classes=result.classes)
        + "\n",
    )
    try:
        segments = np.asarray(sc.world.segments(), dtype=float)
    except (AttributeError, NotImplementedError):
        segments = None
    starts = [s.start for s in sc.robot.scans]
    ev = result.events.arrays()
    hits = collisions(result.trajectory, ev)
    paths["map2d.png"] = out / "map2d.png"
    map2d(
        result.classes,
        cell,
        trajectory=result.trajectory,
        starts=starts,
        stop=sc.robot.stop,
        segments=segments,
        collisions=hits,
        title=f"{label}: map after {metrics.get('scans')} scan(s){_scores(metrics)}",
        path=paths["map2d.png"],
    )
    # The paper's (f): the map after each scan but the last, and its matrix.
    scan_maps = list(getattr(result, "scan_maps", []))
    traj = np.asarray(result.trajectory, dtype=float).reshape(-1, 5)
    for k, snap in enumerate(scan_maps[:-1] if len(scan_maps) > 1 else []):
        n = k + 1
        m_k = result.scan_metrics[k] if k < len(result.scan_metrics) else {}
        png, txt = (name.format(n) for name in SCAN_OUTPUTS)
        paths[png] = out / png
        mine = traj[:, 4] <= k
        map2d(
            snap["classes"],
            cell,
            trajectory=traj[mine],
            starts=starts[:n],
            segments=segments,
            collisions=hits[hits[:, 4] <= k],
            title=f"{label}: map after scan {n} of {len(scan_maps)}{_scores(m_k)}",
            path=paths[png],
        )
        paths[txt] = _write_text(
            out / txt,
            f"# {sc.name}: the map after scan {n}, the window of matrix.txt\n"
            + matrix_text(certainty(snap["p"]), rs, cs, classes=snap["classes"])
            + "\n",
        )
    paths["map3d.png"] = out / "map3d.png"
    map3d(np.asarray(grid.v), title=f"{label}: 3D view", path=paths["map3d.png"])
    paths["truth.png"] = out / "truth.png"
    truth_figure(
        result.truth,
        cell,
        segments=segments,
        title=f"{label}: ground truth",
        path=paths["truth.png"],
    )
    held = grid.hysteresis  # False: plain thresholding (model.hysteresis)
    rule = "Fig 12's hysteresis comparator" if held else "plain thresholding at T_O"
    paths["hysteresis.png"] = out / "hysteresis.png"
    hysteresis_figure(
        result.classes,
        np.asarray(grid.state),
        np.asarray(grid.flips),
        cell,
        v=np.asarray(grid.v),
        t_o=grid.t_o if held else None,
        trajectory=result.trajectory,
        title=f"{label}: {rule}, T_O = {grid.t_o:g}, T_E = {grid.t_e:g}",
        path=paths["hysteresis.png"],
    )
    position, i0, i1 = timeline_slice(result)
    kinds = [EVENT_KINDS[k] for k in ev["kind"][i0:i1]]
    a = ev["a"][i0:i1]
    speed = float(sc.robot.speed)
    turn_time = float(sc.robot.turn_time)
    names = np.asarray(kinds)
    durations = {
        "move": np.abs(a[names == "move"]) / speed,
        "turn": turn_time * np.abs(a[names == "turn"]) / HALF_PI,
    }
    x, y = result.trajectory[position, 1:3] / cell if len(result.trajectory) else (0, 0)
    paths["timeline.png"] = out / "timeline.png"
    timeline(
        ev["t"][i0:i1],
        kinds,
        a,
        durations={k: v for k, v in durations.items() if len(v)},
        title=(
            f"{label}: the scan at position {position} "
            f"({x:.1f}, {y:.1f}) cells, then the move"
        ),
        path=paths["timeline.png"],
    )
    return paths
