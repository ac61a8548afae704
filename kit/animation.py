"""The run as an animation: the map filling in, position by position.

Nothing is recorded for it during the run: :func:`replay` feeds the run's own
readings (:attr:`kit.sim.RunResult.readings`), position by position, into a
fresh grid of the run's model, as the controller does (each cone's pings
averaged, no-echo pings left out; the cones integrated right, ahead, left),
and reads NN1's decision from the trajectory (the heading's change from one
position to the next).  :func:`animate` draws one frame every ``every``
positions (at most ``max_frames`` frames): the map's certainty values, the
room's surfaces, the trajectory so far, the robot, its three cones (to the
echo; dashed where none came back) and the way NN1 sent it.  :func:`write`
saves ``run.gif`` (Pillow), and ``run.mp4`` too when ffmpeg is present.
``kit run --animate`` calls it; lesson 09 shows it inline.
"""

from __future__ import annotations

import math
import re
from collections.abc import Collection, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from kit.controller import TURN_OF
from kit.rig.events import HALF_PI, PAN

if TYPE_CHECKING:
    from matplotlib.animation import FuncAnimation
    from matplotlib.artist import Artist

    from kit.rig import Reading
    from kit.sim import RunResult

#: A cone of one position: its bearing (rad) and averaged range (m, None: no echo).
Cone = tuple[float, float | None]

#: The cones' colours (right, ahead, left), as lesson 00 draws them.
CONE_COLOURS = {"right": "tab:orange", "ahead": "tab:green", "left": "tab:purple"}
#: Frames of an animation at most (the cluttered room's 875 positions: one
#: frame every 12; written in well under 20 s, see docs/benchmarks.md).
MAX_FRAMES = 80
#: Length (m) of a cone drawn where no echo came back.
NO_ECHO_LENGTH = 1.0


@dataclass
class Position:
    """One position of a run, replayed.

    Attributes
    ----------
    index : int
        The row of the run's trajectory.
    x, y, heading : float
        The pose (m, m, rad).
    scan : int
        The scan it belongs to (0 first).
    cones : dict
        ``name -> (bearing, range or None)``, averaged as the controller does.
    decision : str
        Where NN1 sent the robot: ahead, left, right, back, or the end of
        the scan (``"end of scan"``) where no move followed.
    v : numpy.ndarray or None
        The map's certainty values after this position's cones (kept only
        for the positions asked for).
    """

    index: int
    x: float
    y: float
    heading: float
    scan: int
    cones: dict[str, Cone]
    decision: str
    v: np.ndarray | None = None


def decision_of(h0: float, h1: float) -> str:
    """The move NN1 chose, from the heading before and after it (rad).

    Examples
    --------
    >>> [decision_of(0.0, h) for h in (0.0, HALF_PI, -HALF_PI, math.pi)]
    ['ahead', 'left', 'right', 'back']
    """
    turn = (h1 - h0 + math.pi) % (2 * math.pi) - math.pi  # in [-pi, pi)
    quarter = round(turn / HALF_PI)
    return {0: "ahead", 1: "left", -1: "right", 2: "back", -2: "back"}[quarter]


def _cones(readings: Sequence[Reading]) -> dict[str, Cone]:
    """The three cones of one position, as the controller averages them."""
    cones: dict[str, Cone] = {}
    for name, pan in PAN.items():
        pings = [r for r in readings if abs(r.pan - pan) < 1e-6]
        if not pings:
            continue
        rs = [r.range for r in pings if r.range is not None]
        bearing = ([r for r in pings if r.range is not None] or pings)[-1].bearing
        cones[name] = (bearing, sum(rs) / len(rs) if rs else None)
    return cones


def replay(result: RunResult, keep: Collection[int] | None = None) -> list[Position]:
    """The positions of ``result`` (a :class:`kit.sim.RunResult`), replayed
    into a fresh grid of the run's model; ``keep`` (a set of trajectory rows,
    default all) are the positions whose map is kept in ``Position.v``."""
    from kit.grid import OccupancyGrid

    g = result.grid
    model = result.scenario.model
    grid = OccupancyGrid(g.cols, g.rows, g.cell, **dict(model))
    traj = np.asarray(result.trajectory, dtype=float)
    times = [r.t for r in result.readings]
    starts = np.searchsorted(times, traj[:, 0], side="left")
    ends = np.append(starts[1:], len(times))
    out = []
    for i, (_, x, y, h, scan) in enumerate(traj):
        cones = _cones(result.readings[starts[i] : ends[i]])
        for name in ("right", "ahead", "left"):
            if name in cones:
                grid.integrate(x, y, *cones[name])
        if i + 1 < len(traj) and traj[i + 1, 4] == scan:
            decision = decision_of(h, traj[i + 1, 3])
        else:
            decision = "end of scan"
        v = grid.v.copy() if keep is None or i in keep else None
        out.append(Position(i, x, y, h, int(scan), cones, decision, v))
    return out


def frame_rows(
    n: int, max_frames: int = MAX_FRAMES, every: int | None = None
) -> list[int]:
    """The trajectory rows drawn: every ``every`` positions (default: enough
    to keep ``max_frames`` frames at most), and always the last.

    Examples
    --------
    >>> frame_rows(10, max_frames=4)
    [0, 3, 6, 9]
    >>> len(frame_rows(871, max_frames=100)) <= 100
    True
    """
    if n <= 0:
        return []
    step = every or max(1, math.ceil((n - 1) / max(1, max_frames - 1)))
    rows = list(range(0, n, step))
    if rows[-1] != n - 1:
        rows.append(n - 1)
    return rows


class Scene:
    """The figure of the run at one frame: ``draw(k)`` moves every artist
    that changes (the map, the trajectory, the robot, its cones, NN1's
    arrow, the title) to frame ``k``; ``moving`` lists them, in drawing
    order."""

    def __init__(self, result: RunResult, rows: list[int]) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Polygon, Wedge

        self.result, self.rows, self.n = result, rows, len(result.trajectory)
        self.positions = {p.index: p for p in replay(result, keep=set(rows))}
        self.traj = np.asarray(result.trajectory, dtype=float)
        g = result.grid
        scenario = result.scenario
        self.name = scenario.name
        width, height = g.cols * g.cell, g.rows * g.cell
        self.omega = math.degrees(g.omega)
        self.size = 1.2 * g.cell
        self.fig = Figure(
            figsize=(8.0, 6.4 * height / width + 0.7), dpi=72, layout="constrained"
        )
        self.canvas = FigureCanvasAgg(self.fig)
        ax = self.ax = self.fig.add_subplot(1, 1, 1)
        self.image = ax.imshow(
            np.zeros((g.rows, g.cols)),
            origin="lower",
            cmap="RdBu_r",
            vmin=-1,
            vmax=1,
            extent=(0, width, 0, height),
            interpolation="nearest",
        )
        self.walls = ax.add_collection(
            LineCollection(scenario.world.segments(), colors="k", lw=0.8)
        )
        (self.path,) = ax.plot([], [], "-", color="gold", lw=1.5)
        self.cones = {
            name: Wedge((0, 0), 1, 0, 1, facecolor=colour, edgecolor=colour, alpha=0.45)
            for name, colour in CONE_COLOURS.items()
        }
        for wedge in self.cones.values():
            ax.add_patch(wedge)
        self.robot = Polygon(
            np.zeros((3, 2)), closed=True, facecolor="gold", edgecolor="k"
        )
        ax.add_patch(self.robot)
        self.arrow = ax.annotate(
            "",
            (0, 0),
            (0, 0),
            arrowprops={"arrowstyle": "-|>", "lw": 2.5, "color": "gold"},
        )
        ax.set_xlim(0, width)
        ax.set_ylim(0, height)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        self.fig.colorbar(self.image, ax=ax, shrink=0.8, label="v = 2p - 1")
        self.moving: list[Artist] = [
            self.image,
            self.walls,
            self.path,
            *self.cones.values(),
            self.robot,
            self.arrow,
            ax.title,
        ]

    def draw(self, k: int) -> list[Artist]:
        p = self.positions[self.rows[k]]
        self.image.set_data(p.v)
        self.path.set_data(self.traj[: p.index + 1, 1], self.traj[: p.index + 1, 2])
        c, s = math.cos(p.heading), math.sin(p.heading)
        shape = np.array([[1.0, 0.0], [-0.6, 0.55], [-0.6, -0.55]]) * self.size
        self.robot.set_xy(np.c_[p.x + shape @ [c, s], p.y + shape @ [-s, c]])
        for name, wedge in self.cones.items():
            bearing, r = p.cones.get(name, (p.heading + PAN[name] - HALF_PI, None))
            wedge.set_center((p.x, p.y))
            wedge.set_radius(r if r is not None else NO_ECHO_LENGTH)
            wedge.set_theta1(math.degrees(bearing) - self.omega / 2)
            wedge.set_theta2(math.degrees(bearing) + self.omega / 2)
            wedge.set_linestyle("-" if r is not None else "--")
            wedge.set_fill(r is not None)
        if p.decision in TURN_OF:
            h = p.heading + TURN_OF[p.decision]
            reach = 2.5 * self.size
            self.arrow.xy = (p.x + reach * math.cos(h), p.y + reach * math.sin(h))
            self.arrow.set_position((p.x, p.y))
        self.arrow.set_visible(p.decision in TURN_OF)
        self.ax.set_title(
            f"{self.name}: position {p.index + 1} of {self.n}, "
            f"scan {p.scan + 1}; NN1: {p.decision}"
        )
        return self.moving


def animate(
    result: RunResult,
    *,
    max_frames: int = MAX_FRAMES,
    every: int | None = None,
    fps: float = 8,
) -> FuncAnimation:
    """A :class:`matplotlib.animation.FuncAnimation` of the run ``result``
    (for a notebook: ``HTML(animate(result).to_jshtml())``)."""
    from matplotlib.animation import FuncAnimation

    scene = Scene(result, frame_rows(len(result.trajectory), max_frames, every))
    return FuncAnimation(
        scene.fig, scene.draw, frames=len(scene.rows), interval=1000 / fps
    )


#: The player's buttons as plain characters (Matplotlib's player draws them
#: with Font Awesome, from a CDN: a page that must work offline cannot).
BUTTONS = {
    "minus": "\u2212",
    "fast-backward": "\u23ee",
    "step-backward": "\u23f4\u2759",
    "play fa-flip-horizontal": "\u25c0",
    "pause": "\u23f8",
    "play": "\u25b6",
    "step-forward": "\u2759\u23f5",
    "fast-forward": "\u23ed",
    "plus": "+",
}


def to_html(result: RunResult, *, max_frames: int = MAX_FRAMES, fps: int = 8) -> str:
    """The run as an HTML player (Matplotlib's ``to_jshtml``), working offline:
    its Font Awesome stylesheet, loaded from a CDN, is left out and the
    buttons' icons are plain characters.  In a notebook:
    ``IPython.display.HTML(to_html(result))``."""
    html = animate(result, max_frames=max_frames, fps=fps).to_jshtml()
    html = re.sub(r'<link rel="stylesheet"\s+href="https?://[^"]*"\s*/?>', "", html)
    for icon, text in BUTTONS.items():
        html = html.replace(f'<i class="fa fa-{icon}"></i>', text)
    return html


def frames(
    result: RunResult, *, max_frames: int = MAX_FRAMES, every: int | None = None
) -> Iterator[NDArray[np.uint8]]:
    """The frames of the run, as RGB arrays: the still parts of the figure
    drawn once, the moving ones drawn on them frame by frame (blitting)."""
    scene = Scene(result, frame_rows(len(result.trajectory), max_frames, every))
    canvas = scene.canvas
    scene.draw(0)
    for artist in scene.moving:
        artist.set_animated(True)
    canvas.draw()
    background = canvas.copy_from_bbox(scene.fig.bbox)
    for k in range(len(scene.rows)):
        scene.draw(k)
        canvas.restore_region(background)
        for artist in scene.moving:
            scene.fig.draw_artist(artist)
        yield np.asarray(canvas.buffer_rgba())[..., :3].copy()


def write(
    result: RunResult, out: str | Path, *, max_frames: int = MAX_FRAMES, fps: int = 8
) -> list[Path]:
    """Write ``run.gif`` (Pillow) into the folder ``out``, and ``run.mp4``
    too when ffmpeg is on the PATH; return their paths."""
    import shutil
    import subprocess

    from PIL import Image

    out = Path(out)
    shots = list(frames(result, max_frames=max_frames))
    fast = Image.Quantize.FASTOCTREE
    pictures = [Image.fromarray(f).quantize(255, method=fast) for f in shots]
    gif = out / "run.gif"
    pictures[0].save(
        gif,
        save_all=True,
        append_images=pictures[1:],
        duration=round(1000 / fps),
        loop=0,
    )
    paths = [gif]
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg:
        h, w, _ = shots[0].shape
        mp4 = out / "run.mp4"
        subprocess.run(
            [ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt"]
            + ["rgb24", "-s", f"{w}x{h}", "-r", str(fps), "-i", "-"]
            + ["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", str(mp4)],
            input=b"".join(f.tobytes() for f in shots),
            check=True,
        )
        paths.append(mp4)
    return paths
