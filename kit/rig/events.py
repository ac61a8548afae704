"""The rig's shared vocabulary: pan angles, headings, event kinds, the event log.

The simulated rig (:mod:`kit.rig.simulated`), the serial rig
(:mod:`kit.rig.serial`), its emulator and the controller (:mod:`kit.controller`)
all speak it, so it sits below all of them and imports none of them.
"""

from __future__ import annotations

import math

import numpy as np
from simpy.core import SimTime

from kit.rig import US

__all__ = [
    "HALF_PI",
    "TWO_PI",
    "PAN",
    "EVENT_KINDS",
    "EventLog",
    "snap_heading",
]

HALF_PI = 0.5 * math.pi
TWO_PI = 2.0 * math.pi

#: Pan angles (motor M2) of the three cones the paper keeps, rad (sec. 3-3).
PAN = {"right": 0.0, "ahead": HALF_PI, "left": math.pi}

#: Names of the event kinds in the log, by code.
EVENT_KINDS = (
    "emit",  # transmitter fired; a = pan rad, b = tilt rad
    "burst",  # end of the 1.5 ms emission burst; a = burst s
    "echo",  # first echo received; a = counter N, b = range m
    "silence",  # no echo before the counter's range_max; a = counts at range_max
    "pan",  # one step of M2; a = pan angle after the step, rad
    "tilt",  # one step of M1; a = tilt angle after the step, rad
    "move",  # base moved straight ahead; a = distance m, b = heading rad
    "turn",  # base turned in place; a = angle rad (ccw > 0), b = heading after
    "blocked",  # a move refused: the world would be entered; a = distance m
    "place",  # the operator placed the robot at a scan's start; a = x m, b = y m
)
(
    EMIT,
    BURST,
    ECHO,
    SILENCE,
    PAN_STEP,
    TILT_STEP,
    MOVE,
    TURN,
    BLOCKED,
    PLACE,
) = range(len(EVENT_KINDS))


class EventLog:
    """Every emission, echo, stepper step, move and turn, with its time.

    A compact list of tuples ``(t, kind, a, b)``: ``t`` in integer
    microseconds, ``kind`` a code of :data:`EVENT_KINDS`, and two values ``a``,
    ``b`` whose meaning depends on the kind (listed in :data:`EVENT_KINDS`;
    NaN where unused).  :meth:`arrays` gives it as a structure of arrays.

    Examples
    --------
    >>> log = EventLog()
    >>> log.append(0, ECHO, 343.0, 3.43)
    >>> len(log), log.names()[0]
    (1, 'echo')
    """

    __slots__ = ("rows",)

    def __init__(self) -> None:
        # t is simpy's clock (typed int | float), integer ticks in the kit.
        self.rows: list[tuple[SimTime, int, float, float]] = []

    def append(
        self, t: SimTime, kind: int, a: float = math.nan, b: float = math.nan
    ) -> None:
        """Log one event of ``kind`` at ``t`` us (``a``, ``b``: see EVENT_KINDS)."""
        self.rows.append((t, kind, a, b))

    def __len__(self) -> int:
        return len(self.rows)

    def names(self) -> list[str]:
        """The kind of each event, by name."""
        return [EVENT_KINDS[r[1]] for r in self.rows]

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as NumPy arrays ``t`` (int64 us), ``kind`` (int8), ``a``, ``b``."""
        t: tuple[SimTime, ...] = ()
        k: tuple[int, ...] = ()
        a: tuple[float, ...] = ()
        b: tuple[float, ...] = ()
        if self.rows:
            t, k, a, b = zip(*self.rows, strict=True)
        return {
            "t": np.asarray(t, dtype=np.int64),
            "kind": np.asarray(k, dtype=np.int8),
            "a": np.asarray(a, dtype=float),
            "b": np.asarray(b, dtype=float),
        }

    def count(self, kind: int | str) -> int:
        """How many events of one kind (code or name)."""
        if isinstance(kind, str):
            kind = EVENT_KINDS.index(kind)
        return sum(1 for r in self.rows if r[1] == kind)

    def csv_lines(self) -> list[str]:
        """The log as CSV lines: ``t_us,t_s,event,a,b`` (header first)."""
        lines = ["t_us,t_s,event,a,b"]
        names = EVENT_KINDS
        for t, k, a, b in self.rows:
            sa = "" if a != a else f"{a:.9g}"
            sb = "" if b != b else f"{b:.9g}"
            lines.append(f"{t},{t / US:.6f},{names[k]},{sa},{sb}")
        return lines


def snap_heading(h: float) -> float:
    """Heading in [0, 2 pi), snapped to a multiple of pi/2 when within 1e-9.

    The simulated rig (:class:`kit.rig.simulated.SimRig`), the serial rig and
    the emulator all use it, so the three keep identical poses.

    >>> snap_heading(-math.pi / 2) == 1.5 * math.pi
    True
    """
    h = math.fmod(h, TWO_PI)
    if h < 0:
        h += TWO_PI
    q = round(h / HALF_PI)
    if abs(h - q * HALF_PI) < 1e-9:
        h = (q % 4) * HALF_PI
    return h
