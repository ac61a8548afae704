"""The paper's figures (sec. 8): the symbol map, the 3D view, and the kit's own.

Achour et al. show each run as (a)/(e) the room with the robot's trajectory,
(b)/(g) the final map drawn with symbols, three levels each of emptiness and
occupancy with unknown cells left white, (c)/(h) a 3D view where occupancy
makes peaks, emptiness valleys and unknown cells a flat surface, and (d)/(i) a
matrix of the cell values of a part of the room (text, :func:`kit.report.matrix_text`).
This module draws them from plain arrays (so a notebook can call it on any
grid), plus figures of the kit's own: the ground truth, a timeline of one
position's scan and the hysteresis comparator's state beside NN2's classes.
(f), the cluttered room's map after its first scan, is the map drawn after
each scan but the last (``map2d_scanN.png``, :mod:`kit.report` writes them).

Collisions are the kit's own too: the paper's robot has no bumper, the
kit's refuses a move that would bring its base within half a cell of a
surface (a ``blocked`` event, :data:`kit.rig.events.BLOCKED`).  The symbol
map marks each one where the robot stood, with the refused move.

Every function draws on a new :class:`matplotlib.figure.Figure` (no pyplot
state) and, given a ``path``, saves it atomically
(:func:`kit.files.atomic_write`).  Axes are in cells, as the paper's
(1 unit = 1 cell).  Every name is importable from :mod:`kit.report` too.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from kit.files import PathLike, atomic_write

__all__ = [
    "SYMBOLS",
    "TIMELINE_ROWS",
    "literal",
    "map2d",
    "map3d",
    "truth_figure",
    "timeline",
    "collisions",
    "hysteresis_figure",
]


#: How the 2D map draws each class of NN2 (marker, colour, size, label).
SYMBOLS = {
    3: ("s", "black", 16, "highly occupied"),
    2: ("x", "firebrick", 14, "fairly occupied"),
    1: ("+", "orange", 12, "weakly occupied"),
    -1: (".", "lightskyblue", 6, "weakly empty"),
    -2: ("o", "cornflowerblue", 5, "fairly empty"),
    -3: ("o", "navy", 9, "highly empty"),
}


def _save(fig: Figure, path: PathLike | None, dpi: int = 110) -> Path | None:
    if path is None:
        return None
    FigureCanvasAgg(fig)
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda tmp: fig.savefig(tmp, format=fmt, dpi=dpi))


def _cells(points: ArrayLike, cell: float) -> NDArray[np.float64]:
    """Metres to cell units (1 unit = 1 cell side)."""
    return np.asarray(points, dtype=float) / float(cell)


def literal(text: str) -> str:
    r"""``text`` drawn as it is: matplotlib reads ``$...$`` as mathtext (and
    fails on ``room $x^$``), so each ``$`` is escaped; control characters
    (which no font draws) are shown escaped, as ``\x1b``.

    Examples
    --------
    >>> print(literal("room $x^$\x1b"))
    room \$x^\$\x1b
    """
    shown = (c if c.isprintable() or c == "\n" else repr(c)[1:-1] for c in str(text))
    return "".join(shown).replace("$", r"\$")


def map2d(
    classes: np.ndarray,
    cell: float,
    *,
    trajectory: np.ndarray | None = None,
    starts: Sequence[tuple[float, float]] = (),
    stop: tuple[float, float] | None = None,
    segments: np.ndarray | None = None,
    collisions: np.ndarray | None = None,
    title: str | None = None,
    path: PathLike | None = None,
) -> Figure:
    """The paper's symbol map (Fig (b)/(g)) with the trajectory (Fig (a)/(e)).

    Parameters
    ----------
    classes : ndarray of int, shape (rows, cols)
        NN2's class of each cell: -3/-2/-1 highly/fairly/weakly empty,
        1/2/3 weakly/fairly/highly occupied, 0 unknown (left white).
    cell : float, m
        Cell side; positions below are in metres and drawn in cells.
    trajectory : ndarray, shape (n, >= 3), optional
        Rows ``(t, x, y, ...)``; drawn as a solid line, one per scan when a
        fifth column holds the scan index.
    starts : sequence of (x, y), m
        Each scan's start, marked with a triangle and its number.
    stop : (x, y), m, optional
        The stop point, marked with a star.
    segments : ndarray, shape (m, 2, 2), m, optional
        The room's surfaces, drawn thin and grey for reference.
    collisions : ndarray, shape (n, >= 4), m and rad, optional
        Rows ``(x, y, heading, distance, ...)`` of :func:`collisions`: each is
        marked with a red cross where the robot stood, and the move it was
        refused is drawn as a short red line.
    path : str or Path, optional
        Where to save the figure (PNG).

    Examples
    --------
    >>> c = np.zeros((5, 8), dtype=int); c[0, :] = 3; c[2, 2:6] = -3
    >>> fig = map2d(c, 0.2, trajectory=np.array([[0, 0.5, 0.5], [1, 1.1, 0.5]]))
    >>> len(fig.axes[0].collections) >= 2
    True
    >>> fig = map2d(c, 0.2, collisions=np.array([[1.0, 0.5, 0.0, 0.2]]))
    >>> [ln.get_label() for ln in fig.axes[0].lines if ln.get_marker() == "X"]
    ['collision (1)']
    """
    classes = np.asarray(classes)
    rows, cols = classes.shape
    fig = Figure(figsize=(9.0, 9.0 * rows / cols + 1.2))
    ax = fig.add_subplot(1, 1, 1)
    if segments is not None and len(segments):
        s = _cells(segments, cell)
        for a, b in s:
            ax.plot([a[0], b[0]], [a[1], b[1]], color="0.8", lw=0.8, zorder=1)
    for k, (marker, colour, size, label) in SYMBOLS.items():
        r, c = np.nonzero(classes == k)
        if r.size == 0:
            continue
        filled = not (k == -2)
        ax.scatter(
            c + 0.5,
            r + 0.5,
            s=size,
            marker=marker,
            c=colour if filled else "none",
            edgecolors=None if filled or marker in "x+." else colour,
            linewidths=0.8,
            label=f"{label} ({r.size})",
            zorder=2,
        )
    if trajectory is not None and len(trajectory):
        traj = np.asarray(trajectory, dtype=float)
        scan = traj[:, 4] if traj.shape[1] > 4 else np.zeros(len(traj))
        first = True
        for k in np.unique(scan):
            part = traj[scan == k]
            xy = _cells(part[:, 1:3], cell)
            ax.plot(
                xy[:, 0],
                xy[:, 1],
                "-",
                color="green",
                lw=1.4,
                zorder=3,
                label="trajectory" if first else None,
            )
            first = False
    if collisions is not None and len(collisions):
        hit = np.asarray(collisions, dtype=float)[:, :4]
        xy = _cells(hit[:, :2], cell)
        to = xy + _cells(
            hit[:, 3:4] * np.c_[np.cos(hit[:, 2]), np.sin(hit[:, 2])], cell
        )
        for a, b in zip(xy, to, strict=True):
            ax.plot([a[0], b[0]], [a[1], b[1]], "-", color="red", lw=2.0, zorder=5)
        ax.plot(
            xy[:, 0],
            xy[:, 1],
            "X",
            color="red",
            ms=10,
            mec="black",
            ls="none",
            zorder=6,
            label=f"collision ({len(hit)})",
        )
    for i, st in enumerate(starts):
        x, y = _cells(st[:2], cell)
        ax.plot(x, y, "^", color="green", ms=9, mec="black", zorder=4)
        ax.annotate(str(i + 1), (x, y), xytext=(4, 4), textcoords="offset points")
    if stop is not None:
        x, y = _cells(stop, cell)
        ax.plot(x, y, "*", color="gold", ms=14, mec="black", zorder=4, label="stop")
    ax.set_xlim(0, cols)
    ax.set_ylim(0, rows)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.set_title(title or "Map (NN2 classes); unknown cells white")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=4, fontsize=7)
    fig.tight_layout()
    _save(fig, path)
    return fig


def map3d(
    v: np.ndarray, *, title: str | None = None, path: PathLike | None = None
) -> Figure:
    """The 3D view (Fig (c)/(h)): peaks occupied, valleys empty, flat unknown.

    Parameters
    ----------
    v : ndarray, shape (rows, cols)
        Certainty values in [-1, 1] (0 unknown).

    Examples
    --------
    >>> fig = map3d(np.zeros((4, 6)))
    >>> fig.axes[0].name
    '3d'
    """
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import LightSource, Normalize

    v = np.asarray(v, dtype=float)
    rows, cols = v.shape
    fig = Figure(figsize=(10.0, 6.0))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    X, Y = np.meshgrid(np.arange(cols) + 0.5, np.arange(rows) + 0.5)
    # Lit from above-left, a diverging map (white = unknown), seen from high up
    # over a low relief: the walls read as red ridges, free space as blue floor.
    cmap, norm = colormaps["RdBu_r"], Normalize(-1.0, 1.0)
    light = LightSource(azdeg=315, altdeg=60)
    rgb = light.shade(v, cmap=cmap, norm=norm, blend_mode="soft", vert_exag=4)
    ax.plot_surface(X, Y, v, facecolors=rgb, rstride=1, cstride=1, lw=0, shade=False)
    ax.set_zlim(-1, 1)
    ax.set_zticks([-1, 0, 1])
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.set_zlabel("v")
    ax.view_init(elev=58, azim=-70)
    ax.set_box_aspect((cols, rows, 0.18 * max(rows, cols)))
    fig.colorbar(
        ScalarMappable(norm, cmap),
        ax=ax,
        shrink=0.55,
        pad=0.1,
        label="v: empty (blue), unknown (white, 0), occupied (red)",
    )
    ax.set_title(title or "3D view: peaks occupied, valleys empty, flat unknown")
    _save(fig, path)
    return fig


def truth_figure(
    truth: np.ndarray,
    cell: float,
    *,
    segments: np.ndarray | None = None,
    title: str | None = None,
    path: PathLike | None = None,
) -> Figure:
    """The ground truth raster (what :func:`kit.metrics.rasterize` gives).

    Examples
    --------
    >>> fig = truth_figure(np.eye(4, dtype=int), 0.2)
    >>> tuple(float(x) for x in fig.axes[0].get_xlim())
    (0.0, 4.0)
    """
    truth = np.asarray(truth)
    rows, cols = truth.shape
    fig = Figure(figsize=(9.0, 9.0 * rows / cols + 0.8))
    ax = fig.add_subplot(1, 1, 1)
    t = truth.astype(float)
    ax.imshow(
        t,
        origin="lower",
        extent=(0, cols, 0, rows),
        cmap="Greys",
        vmin=min(0.0, float(t.min())),
        vmax=max(1.0, float(t.max())),
        interpolation="nearest",
    )
    if segments is not None and len(segments):
        for a, b in _cells(segments, cell):
            ax.plot([a[0], b[0]], [a[1], b[1]], color="tab:red", lw=1.0)
    ax.set_xlim(0, cols)
    ax.set_ylim(0, rows)
    ax.set_aspect("equal")
    ax.set_xlabel("x (cells)")
    ax.set_ylabel("y (cells)")
    ax.set_title(title or "Ground truth (occupied cells dark; surfaces red)")
    fig.tight_layout()
    _save(fig, path)
    return fig


#: Rows of the timeline, top to bottom.
TIMELINE_ROWS = ("emit", "echo", "silence", "burst", "pan", "tilt", "move", "turn")


def timeline(
    t: np.ndarray,
    kind: Sequence[str],
    a: np.ndarray | None = None,
    *,
    durations: dict[str, np.ndarray] | None = None,
    title: str | None = None,
    path: PathLike | None = None,
) -> Figure:
    """One position's scan on a time axis: emissions, echoes, steps, moves.

    Parameters
    ----------
    t : ndarray of int, us
        Event times (a slice of the event log).
    kind : sequence of str
        Event kind names (``kit.sim.EVENT_KINDS``).
    a : ndarray, optional
        The events' first value (for echoes the counter's N), used for labels.
    durations : dict, optional
        For ``move`` and ``turn`` events, their durations in s (the bar is
        drawn ending at the event, which is logged when the motion ends).

    Examples
    --------
    >>> fig = timeline(np.array([0, 17500, 100000]), ["emit", "echo", "pan"])
    >>> [lab.get_text() for lab in fig.axes[0].get_yticklabels()][-2:]
    ['echo', 'emit']
    """
    t = np.asarray(t, dtype=float) / 1e6
    names = np.asarray(kind)
    t0 = float(t.min()) if t.size else 0.0
    t = t - t0
    fig = Figure(figsize=(10.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    rows = list(TIMELINE_ROWS)
    colours = dict(
        zip(rows, ["tab:red", "tab:green", "0.5", "tab:pink", "tab:blue",
                   "tab:cyan", "tab:orange", "tab:purple"], strict=True)
    )  # fmt: skip
    durations = durations or {}
    for i, name in enumerate(rows):
        sel = names == name
        if not np.any(sel):
            continue
        times = t[sel]
        y = len(rows) - 1 - i
        if name in durations:
            d = np.broadcast_to(np.asarray(durations[name], dtype=float), times.shape)
            ax.broken_barh(
                list(zip(times - d, d, strict=True)),
                (y - 0.3, 0.6),
                color=colours[name],
            )
        else:
            ax.vlines(times, y - 0.3, y + 0.3, color=colours[name], lw=1.0)
    # Time of flight: a bar from each emission to its echo (or silence).
    em = np.nonzero(names == "emit")[0]
    ends = np.nonzero((names == "echo") | (names == "silence"))[0]
    y = len(rows) - 1
    for e in em:
        later = ends[ends > e]
        if later.size:
            ax.plot([t[e], t[later[0]]], [y, y], color="tab:red", lw=0.8, alpha=0.6)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels(rows[::-1])
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xlabel(f"time (s) from t = {t0:.3f} s")
    ax.set_title(title or "One position's scan")
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return fig


def collisions(trajectory: np.ndarray, events: dict) -> np.ndarray:
    """Where the robot was refused a move: rows ``(x, y, heading, distance, scan)``.

    Each ``blocked`` event of the log (:data:`kit.rig.events.BLOCKED`; its
    ``a`` is the move's distance, ``b`` the heading it faced) happens at the
    position the robot stood on, the last trajectory row at or before it;
    ``scan`` is that row's scan index (0-based; 0 without a fifth column).

    Parameters
    ----------
    trajectory : ndarray, shape (n, >= 3)
        Rows ``(t_us, x, y, ...)`` (:attr:`kit.sim.RunResult.trajectory`).
    events : dict
        :meth:`kit.rig.events.EventLog.arrays`: ``t``, ``kind``, ``a``, ``b``.

    Returns
    -------
    ndarray, shape (k, 5)
        m, m, rad, m, index.

    Examples
    --------
    >>> from kit.rig.events import BLOCKED, MOVE
    >>> traj = np.array([[0, 1.0, 1.0], [50, 1.2, 1.0]])
    >>> ev = dict(t=np.array([40, 60]), kind=np.array([MOVE, BLOCKED]),
    ...           a=np.array([0.2, 0.2]), b=np.array([0.0, 1.5]))
    >>> collisions(traj, ev).tolist()
    [[1.2, 1.0, 1.5, 0.2, 0.0]]
    """
    from kit.rig.events import BLOCKED

    traj = np.asarray(trajectory, dtype=float)
    sel = np.asarray(events["kind"]) == BLOCKED
    if not np.any(sel) or len(traj) == 0:
        return np.zeros((0, 5))
    t = np.asarray(events["t"])[sel]
    at = np.clip(np.searchsorted(traj[:, 0], t, side="right") - 1, 0, len(traj) - 1)
    scan = traj[at, 4] if traj.shape[1] > 4 else np.zeros(at.size)
    b = np.asarray(events["b"], dtype=float)[sel]
    a = np.asarray(events["a"], dtype=float)[sel]
    return np.c_[traj[at, 1], traj[at, 2], b, a, scan]


#: Colours of NN2's classes -3 .. 3 in the hysteresis figure (0 unknown white),
#: those of :data:`SYMBOLS`.
_CLASS_COLOURS = ["navy", "cornflowerblue", "lightskyblue", "white", "orange",
                  "firebrick", "black"]  # fmt: skip


def hysteresis_figure(
    classes: np.ndarray,
    state: np.ndarray,
    flips: np.ndarray,
    cell: float,
    *,
    v: np.ndarray | None = None,
    t_o: float | None = None,
    trajectory: np.ndarray | None = None,
    title: str | None = None,
    path: PathLike | None = None,
) -> Figure:
    """Fig 12's comparator made visible: its state beside NN2's classes.

    Three panels in cells: NN2's classes (-3 .. 3, unknown white); the
    comparator's state (-1 empty, 0 unknown, +1 occupied), with the cells it
    holds occupied although v <= T_O (occupied only because of the
    hysteresis: plain thresholding of v at T_O would call them empty) ringed
    in red; and how many times each cell's state flipped between empty and
    occupied during the run (:attr:`kit.grid.OccupancyGrid.flips`).

    Parameters
    ----------
    classes, state, flips : ndarray of int, shape (rows, cols)
    cell : float, m
    v : ndarray, optional
        The certainty values; with ``t_o``, to find the held cells.
    t_o : float, optional
        The occupancy threshold T_O.
    trajectory : ndarray, shape (n, >= 3), optional
        Rows ``(t, x, y, ...)`` in metres, drawn on each panel.

    Examples
    --------
    >>> st = np.array([[1, 1, -1], [0, -1, 1]])
    >>> v = np.array([[0.2, 0.9, -0.5], [0, -0.3, 0.5]])
    >>> flips = np.array([[0, 3, 1], [0, 0, 0]])
    >>> fig = hysteresis_figure(st * 2, st, flips, 0.2, v=v, t_o=0.25)
    >>> [ax.get_title().split(":")[0] for ax in fig.axes[:3]]
    ['NN2 classes', 'Hysteresis state', 'State flips']
    >>> fig.axes[1].get_legend().get_texts()[0].get_text()
    'held occupied, v <= T_O (1)'
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap

    classes = np.asarray(classes)
    state = np.asarray(state)
    flips = np.asarray(flips)
    rows, cols = classes.shape
    fig = Figure(figsize=(17.0, 17.0 / 3 * rows / cols + 1.6))
    axes = [fig.add_subplot(1, 3, i + 1) for i in range(3)]
    extent = (0, cols, 0, rows)

    def show(ax, data, cmap, norm):
        return ax.imshow(
            data, origin="lower", extent=extent, cmap=cmap, norm=norm,
            interpolation="nearest",
        )  # fmt: skip

    im = show(
        axes[0],
        classes,
        ListedColormap(_CLASS_COLOURS),
        BoundaryNorm(np.arange(-3.5, 4.5), 7),
    )
    key = fig.colorbar(im, cax=axes[0].inset_axes((1.03, 0.0, 0.04, 1.0)))
    key.set_ticks(range(-3, 4))
    key.ax.set_yticklabels(["high E", "fair E", "weak E", "unknown", "weak O", "fair O",
                            "high O"], fontsize=7)  # fmt: skip
    axes[0].set_title("NN2 classes: blue empty, red to black occupied")
    show(
        axes[1],
        state,
        ListedColormap(["cornflowerblue", "white", "black"]),
        BoundaryNorm([-1.5, -0.5, 0.5, 1.5], 3),
    )
    n_occ, n_emp = int((state > 0).sum()), int((state < 0).sum())
    axes[1].set_title(f"Hysteresis state: {n_occ} occupied (black), {n_emp} empty")
    if v is not None and t_o is not None:
        held = (state > 0) & (np.asarray(v) <= t_o)
        r, c = np.nonzero(held)
        axes[1].scatter(
            c + 0.5, r + 0.5, s=30, facecolors="none", edgecolors="red", lw=1.2,
            label=f"held occupied, v <= T_O ({r.size})", zorder=3,
        )  # fmt: skip
        axes[1].legend(loc="upper center", bbox_to_anchor=(0.5, -0.12), fontsize=8)
    top = max(int(flips.max()) if flips.size else 0, 1)
    im = show(
        axes[2],
        np.where(flips > 0, flips, np.nan),
        "viridis",
        BoundaryNorm(np.arange(0.5, top + 1.5), 256) if top < 12 else None,
    )
    # The colour bar in an inset, so that the three panels keep one size.
    bar = fig.colorbar(
        im, cax=axes[2].inset_axes((1.03, 0.0, 0.04, 1.0)), label="flips"
    )
    if top < 12:
        bar.set_ticks(range(1, top + 1))
    axes[2].set_title(
        f"State flips: {int(flips.sum())} in {int(np.count_nonzero(flips))} cells"
    )
    for ax in axes:
        if trajectory is not None and len(trajectory):
            xy = _cells(np.asarray(trajectory, dtype=float)[:, 1:3], cell)
            ax.plot(xy[:, 0], xy[:, 1], "-", color="green", lw=0.9, alpha=0.8)
        ax.set_xlim(0, cols)
        ax.set_ylim(0, rows)
        ax.set_aspect("equal")
        ax.set_xlabel("x (cells)")
    axes[0].set_ylabel("y (cells)")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    return fig
