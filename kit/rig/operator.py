"""What the operator does for a rig that cannot, and where the robot may be.

A rig without a base is carried by the operator: :func:`prompt_operator` asks
on the terminal, :func:`trust_operator` takes the scenario's positions as done.
:class:`Room` is the scenario's room as the serial rig checks poses against it.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from kit.errors import KitError

if TYPE_CHECKING:
    from kit.scenario import Scenario

__all__ = ["Room", "prompt_operator", "trust_operator"]


class Room:
    """Where the robot may be: the scenario's room and walls.

    ``bounds`` is ``(xmin, ymin, xmax, ymax)``, m; ``segments`` the walls and
    obstacles ``(m, 2, 2)`` a move may not come within ``clearance`` of.
    """

    def __init__(
        self,
        bounds: Sequence[float],
        segments: np.ndarray | None = None,
        clearance: float = 0.0,
    ) -> None:
        x0, y0, x1, y1 = (float(b) for b in bounds)
        self.bounds = (x0, y0, x1, y1)
        self.segments = segments
        self.clearance = float(clearance)

    @classmethod
    def of(cls, scenario: Scenario) -> Room:
        """The room of ``scenario``'s world (clearance: half a cell)."""
        w = scenario.world
        return cls(w.bounds(), w.segments(), 0.5 * float(scenario.grid.cell))

    def inside(self, x: float, y: float) -> bool:
        """Whether ``(x, y)`` m is strictly inside the bounds."""
        x0, y0, x1, y1 = self.bounds
        return x0 < x < x1 and y0 < y < y1

    def can_go(self, p0: tuple[float, float], p1: tuple[float, float]) -> bool:
        """Whether the robot may go straight from ``p0`` to ``p1`` (m)."""
        from kit.geometry import path_clear

        return self.inside(*p1) and path_clear(self.segments, p0, p1, self.clearance)


def prompt_operator(action: str, pose: tuple[float, float, float], detail: str) -> bool:
    """Ask the operator on the terminal to do what the rig cannot (no base).

    Returns ``False`` when the operator answers ``b`` (blocked: the robot
    cannot go there).
    """
    x, y, h = pose
    print(
        f"[operator] {detail}: put the rig at x={x:.3f} m, y={y:.3f} m, facing "
        f"{math.degrees(h):.0f} deg; press Enter when done, or b then Enter if "
        "it cannot go there",
        file=sys.stderr,
        flush=True,
    )
    try:
        answer = input()
    except EOFError:
        why = (
            "the rig has no base"
            if action in ("move", "turn")
            else "the rig must be put at the scan's start"
        )
        raise KitError(
            f"{why} and no operator answered on standard input (use --operator "
            "trust to take the positions from the scenario, or --start X,Y,HEADING "
            "to say where the rig stands)"
        ) from None
    return answer.strip().lower() != "b"


def trust_operator(action: str, pose: tuple[float, float, float], detail: str) -> bool:
    """Take every position as done (positions come from the scenario)."""
    return True
