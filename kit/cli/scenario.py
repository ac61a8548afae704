"""``kit validate FILE...`` (check scenario files) and ``kit show FILE`` (draw one).

``kit validate`` prints ``FILE: ok`` for each valid file and every problem of
the others, one line each (``FILE:LINE: field.path: what is wrong``); it exits 0
when all are valid and 2 otherwise.  ``kit show`` draws the room in cell
coordinates: the walls, the obstacles coloured by material, each scan's start
with an arrow along its heading, and the stop point, to a PNG.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from kit import scenario as ks
from kit.errors import KitError
from kit.scenario.values import text

if TYPE_CHECKING:
    from matplotlib.artist import Artist
    from matplotlib.figure import Figure


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "validate",
        help="check scenario files and list every problem",
        description=(
            "Check each scenario FILE and print 'FILE: ok' or each of its problems "
            "with its line and field. Exit status 0 when all are valid, 2 otherwise. "
            "It runs no code: a world named by a dotted path (world: pkg.mod:Class) "
            "is looked for but not imported; kit run and kit show import it."
        ),
    )
    p.add_argument("files", nargs="+", type=Path, metavar="FILE", help="scenario file")
    p.set_defaults(func=validate_command)

    p = subparsers.add_parser(
        "show",
        help="draw a scenario's room, obstacles, starts and stop to a PNG",
        description=(
            "Draw the room of scenario FILE in cell coordinates: walls, obstacles "
            "coloured by material, each scan's start with its heading, the stop."
        ),
    )
    p.add_argument(
        "file",
        type=Path,
        metavar="FILE",
        help="scenario file (a world named by a dotted path is imported)",
    )
    p.add_argument(
        "--out",
        "-o",
        type=Path,
        default=None,
        metavar="PNG",
        help="image to write (default: FILE's name with .png, here)",
    )
    p.set_defaults(func=show_command)


def validate_command(args: argparse.Namespace) -> int:
    status = 0
    for path in args.files:
        problems = ks.validate(path)
        if problems:
            status = 2
            for message in problems:
                print(text(message, 10_000))
        else:
            print(f"{text(path)}: ok")
    return status


def show_command(args: argparse.Namespace) -> int:
    scenario = ks.load(args.file)
    out = args.out if args.out is not None else Path(args.file.stem + ".png")
    if out.suffix.lower() != ".png":
        raise KitError(f"--out {out}: kit show writes PNG images (use a .png name)")
    fig = draw(scenario)
    try:
        fig.savefig(out, dpi=120, bbox_inches="tight")
    except OSError as err:
        raise KitError(
            f"--out {out}: cannot be written ({err.strerror or err})"
        ) from None
    print(f"wrote {text(out)}")
    return 0


def draw(scenario: ks.Scenario) -> Figure:
    """A :class:`matplotlib.figure.Figure` of the scenario's room, in cells."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch, Polygon

    from kit.report import literal

    g, room, cell = scenario.grid, scenario.room, scenario.grid.cell
    fig = Figure(figsize=(9, 9 * g.rows / g.cols + 1.2))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_facecolor("#d4d4d4")  # outside the room
    ax.add_patch(
        Polygon(
            room.boundary / cell,
            closed=True,
            facecolor="#f7f7f2",
            edgecolor="black",
            linewidth=2.0,
        )
    )
    names = sorted({room.material, *(s.material for s in room.obstacles)})
    colours = _colours(names)
    for shape in room.obstacles:
        ax.add_patch(
            Polygon(
                shape.polygon / cell,
                closed=True,
                facecolor=colours[shape.material],
                edgecolor="black",
                linewidth=0.8,
                alpha=0.85,
            )
        )
        centre = shape.polygon.mean(axis=0) / cell
        label = shape.name
        if shape.height < scenario.sensor.height:  # under the beam: not seen
            label += f"\n({shape.height:g} m, under the beam)"
        ax.annotate(literal(label), centre, ha="center", va="center", fontsize=7)
    arrow = 0.06 * max(g.cols, g.rows)
    for i, scan in enumerate(scenario.robot.scans):
        x, y = scan.start[0] / cell, scan.start[1] / cell
        ax.plot(x, y, "o", color="tab:green", markersize=7, zorder=5)
        ax.annotate(
            "",
            (x + arrow * math.cos(scan.heading), y + arrow * math.sin(scan.heading)),
            xytext=(x, y),
            arrowprops={"arrowstyle": "->", "color": "tab:green", "lw": 2},
            zorder=5,
        )
        ax.annotate(
            f"{i + 1}",
            (x, y),
            xytext=(4, -12),
            textcoords="offset points",
            color="tab:green",
            fontsize=9,
        )
    handles: list[Artist] = [
        Patch(facecolor=colours[m], edgecolor="black", label=literal(m)) for m in names
    ]
    handles.append(ax.plot([], [], "o", color="tab:green", label="start, heading")[0])
    if scenario.robot.stop is not None:
        sx, sy = (v / cell for v in scenario.robot.stop)
        handles.append(
            ax.plot(
                sx, sy, "X", color="tab:red", markersize=10, label="stop", zorder=5
            )[0]
        )
    ax.set_xlim(0, g.cols)
    ax.set_ylim(0, g.rows)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x (cells of {cell:g} m)")
    ax.set_ylabel(f"y (cells of {cell:g} m)")
    ax.set_xticks(np.arange(0, g.cols + 1, _tick(g.cols)))
    ax.set_yticks(np.arange(0, g.rows + 1, _tick(g.rows)))
    ax.grid(True, color="#dddddd", linewidth=0.5)
    ax.set_axisbelow(True)
    ax.set_title(literal(f"{scenario.name}: {g.cols} x {g.rows} cells"))
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize=8,
        title=literal("walls: " + room.material),
    )
    fig.tight_layout()
    return fig


def _colours(names: Iterable[str]) -> dict[str, tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cmap = colormaps["tab10"]
    return {m: cmap(i % 10) for i, m in enumerate(names)}


def _tick(n: int) -> int:
    for step in (1, 2, 5, 10, 20, 50, 100, 200, 500):
        if n / step <= 15:
            return step
    return 1000
